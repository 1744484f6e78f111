//! The whole line: N cylinders (each with its own parameters), what couples neighbours (the
//! rig's dead-zone spring or the pan chain), their disturbances, the optional parts of a
//! full-scale face (valve as built, push resistance, shared supply), and the fixed-step RK4
//! integrator that advances them over one control tick with the commands held (zero-order hold):
//! every cylinder, or on a face that holds rams at rest (`rest`) those still awake, in order.
//!
//! A face without the optional parts runs exactly the paper's Eqs. (1)–(4), the same floating
//! point operations as before the parts existed (the paper presets' traces are pinned): every
//! new term is skipped by a branch, never added as a zero.

use crate::chain::ChainParams;
use crate::coupling::CouplingParams;
use crate::cylinder::{CylinderLoad, CylinderParams, CylinderRates, CylinderState};
use crate::disturbance::{CylinderDisturbance, Phasor, Steady};
use crate::rest::{RestParams, RestWatch};
use crate::shield::{ShieldParams, Shields};
use crate::stage::{self, AuxRates, Model};
pub use crate::state::{AuxState, CylinderObservation, FaceState, PlantParts, Supply};
use crate::valve::OnOffPilot;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FaceError {
    #[error("a face needs at least one cylinder")]
    NoCylinders,
    #[error("{what}: expected {expected} entries, got {got}")]
    LengthMismatch {
        what: &'static str,
        expected: usize,
        got: usize,
    },
    #[error(
        "time step must be positive and finite with substeps >= 1 (dt_control_s = {dt_control_s}, substeps = {substeps})"
    )]
    BadTimeStep { dt_control_s: f64, substeps: u32 },
    #[error("a face has either the dead-zone coupling or the pan chain, not both")]
    TwoCouplings,
    #[error(
        "shields advance only on a full-scale face (a valve as built, push resistance, a pan chain or a supply)"
    )]
    ShieldsOnPaperFace,
    #[error(
        "rams at rest can be held only on a full-scale face (a valve as built, push resistance, a pan chain or a supply)"
    )]
    RestOnPaperFace,
}

/// The face's cylinders and everything needed to advance them.
#[derive(Debug, Clone)]
pub struct Face {
    pub(crate) model: Model,
    pub(crate) disturbances: Vec<CylinderDisturbance>,
    /// Per cylinder, each channel's value and rate where they are the same at every t ≥ 0
    /// ([`Waveform::steady`]; in the order force, Δ1, Δ2).
    pub(crate) steady: Vec<[Option<Steady>; 3]>,
    state: FaceState,
    dt_control_s: f64,
    substeps: u32,
    scratch: Scratch,
    /// Which rams are held at rest (None: every ram is integrated).
    pub(crate) rest: Option<RestWatch>,
    /// 0..n: the cylinders a step integrates without `rest`.
    every: Vec<usize>,
}

#[derive(Debug, Clone, Default)]
struct Scratch {
    stage: FaceState,
    k: [Vec<CylinderRates>; 4],
    k_aux: [Vec<AuxRates>; 4],
    k_supply: [f64; 4],
    phasors: Vec<[Phasor; 3]>,
    loads: Vec<CylinderLoad>,
    joint_forces: Vec<f64>,
    /// What each spool is driven towards in a substep (on/off valves only).
    spool_targets: Vec<f64>,
}

impl Face {
    /// A face of the paper's cylinders (`params[j]` for cylinder j) with a dead-zone coupling
    /// (or none); add the optional parts with [`Self::with_parts`].
    pub fn new(
        params: Vec<CylinderParams>,
        coupling: CouplingParams,
        disturbances: Vec<CylinderDisturbance>,
        initial: Vec<CylinderState>,
        dt_control_s: f64,
        substeps: u32,
    ) -> Result<Self, FaceError> {
        let n = initial.len();
        if n == 0 {
            return Err(FaceError::NoCylinders);
        }
        for (what, got) in [
            ("disturbances", disturbances.len()),
            ("params", params.len()),
        ] {
            if got != n {
                return Err(FaceError::LengthMismatch {
                    what,
                    expected: n,
                    got,
                });
            }
        }
        if !(dt_control_s.is_finite() && dt_control_s > 0.0) || substeps == 0 {
            return Err(FaceError::BadTimeStep {
                dt_control_s,
                substeps,
            });
        }
        let half = 0.5 * dt_control_s / f64::from(substeps);
        let scratch = Scratch {
            stage: FaceState {
                cylinders: initial.clone(),
                ..FaceState::default()
            },
            k: std::array::from_fn(|_| vec![CylinderRates::default(); n]),
            phasors: disturbances
                .iter()
                .map(|d| {
                    [
                        d.force_n.phasor(0.0, half),
                        d.cap_uncertainty_pa_s.phasor(0.0, half),
                        d.rod_uncertainty_pa_s.phasor(0.0, half),
                    ]
                })
                .collect(),
            loads: vec![CylinderLoad::default(); n],
            joint_forces: vec![0.0; n],
            ..Scratch::default()
        };
        Ok(Self {
            model: Model::new(params, coupling),
            steady: disturbances
                .iter()
                .map(|d| d.channels().map(|w| w.steady()))
                .collect(),
            disturbances,
            state: FaceState {
                cylinders: initial,
                ..FaceState::default()
            },
            dt_control_s,
            substeps,
            scratch,
            rest: None,
            every: (0..n).collect(),
        })
    }

    /// Hold rams at rest instead of integrating them (module `rest`: an approximation). Only
    /// on a full-scale face; call after [`Self::with_parts`].
    pub fn with_rest(mut self, params: RestParams) -> Result<Self, FaceError> {
        if !self.model.full_scale {
            return Err(FaceError::RestOnPaperFace);
        }
        self.rest = Some(RestWatch::new(params, self.len(), self.dt_control_s));
        Ok(self)
    }

    /// The cylinders the last step integrated (all of them without rest holding).
    pub fn awake(&self) -> &[usize] {
        self.rest.as_ref().map_or(&self.every, RestWatch::awake)
    }

    /// Cylinder i was held at rest over the last step.
    pub fn is_held(&self, i: usize) -> bool {
        self.rest.as_ref().is_some_and(|r| r.is_held(i))
    }

    /// Switch on the parts of a full-scale face. The spools start centred, the bristles
    /// relaxed and the main at the pumps' set pressure.
    pub fn with_parts(mut self, parts: PlantParts) -> Result<Self, FaceError> {
        let n = self.len();
        if !parts.resistance.is_empty() && parts.resistance.len() != n {
            return Err(FaceError::LengthMismatch {
                what: "resistance",
                expected: n,
                got: parts.resistance.len(),
            });
        }
        if parts.chain.is_some() && self.model.coupling.is_active() {
            return Err(FaceError::TwoCouplings);
        }
        if parts.is_ideal() {
            return Ok(self);
        }
        self.state.aux = vec![AuxState::default(); n];
        self.state.supply_pa = parts.supply.map_or(0.0, |s| s.set_pressure_pa);
        if parts.valve.is_on_off() {
            let valve = parts.valve;
            self.state.pilots = self
                .model
                .params
                .iter()
                .map(|p| OnOffPilot::new(valve.full_opening_v(p.valve_gain)))
                .collect();
            self.scratch.spool_targets = vec![0.0; n];
        }
        self.scratch.stage = self.state.clone();
        self.scratch.k_aux = std::array::from_fn(|_| vec![AuxRates::default(); n]);
        self.model.set_parts(parts);
        Ok(self)
    }

    pub fn len(&self) -> usize {
        self.state.cylinders.len()
    }

    pub fn is_empty(&self) -> bool {
        self.state.cylinders.is_empty()
    }

    /// Cylinder j's parameters.
    pub fn params(&self, cylinder: usize) -> Option<&CylinderParams> {
        self.model.params.get(cylinder)
    }

    pub fn states(&self) -> &[CylinderState] {
        &self.state.cylinders
    }

    /// Every state, for a snapshot ([`Self::observe_state`] reads it back).
    pub fn state(&self) -> &FaceState {
        &self.state
    }

    /// Replace every state (e.g. to continue from a snapshot); the shape must match this face.
    pub fn set_state(&mut self, state: FaceState) -> Result<(), FaceError> {
        let n = self.len();
        for (what, got, expected) in [
            ("cylinder states", state.cylinders.len(), n),
            ("aux states", state.aux.len(), self.state.aux.len()),
            ("valve pilots", state.pilots.len(), self.state.pilots.len()),
        ] {
            if got != expected {
                return Err(FaceError::LengthMismatch {
                    what,
                    expected,
                    got,
                });
            }
        }
        self.state = state;
        // Rest is decided afresh from the new state: every ram is integrated until it has been
        // at rest for the dwell again.
        if let Some(r) = &mut self.rest {
            *r = RestWatch::new(r.params(), n, self.dt_control_s);
        }
        Ok(())
    }

    /// Put shields behind the rams (a face of many shears: module `shield`), set on a straight
    /// base line at 0. Only on a full-scale face; call after [`Self::with_parts`].
    pub fn with_shields(mut self, params: ShieldParams) -> Result<Self, FaceError> {
        if !self.model.full_scale {
            return Err(FaceError::ShieldsOnPaperFace);
        }
        let lowest = -self.model.params[0].half_stroke_m;
        self.model.shields = Some(Shields::new(params, self.len(), lowest));
        Ok(self)
    }

    pub fn shields(&self) -> Option<&Shields> {
        self.model.shields.as_ref()
    }

    /// Lower shield i or set it (nothing without shields). Setting it, the ram's chambers
    /// are relieved to the balance of a ram at rest: the valve floats the ram while the legs
    /// set, so the pull's pressure, trapped against the floor, does not drag the pan back
    /// towards the shield (docs/shears.md states this assumption).
    pub fn set_lowered(&mut self, i: usize, lowered: bool) {
        let ram = self.state.cylinders[i];
        let Some(sh) = &mut self.model.shields else {
            return;
        };
        if sh.is_lowered(i) && !lowered {
            let rest = self.model.params[i].balanced_state(ram.position_m);
            self.state.cylinders[i] = CylinderState {
                velocity_mps: 0.0,
                ..rest
            };
            if let Some(r) = &mut self.rest {
                r.wake(i);
            }
        }
        sh.set_lowered(i, lowered, ram.position_m);
    }

    /// The stroke at which ram i's advance meets its floor, m (nothing without shields).
    pub fn set_binding_stroke(&mut self, i: usize, stroke_m: f64) {
        if let Some(sh) = &mut self.model.shields {
            sh.set_binding_stroke(i, stroke_m);
        }
    }

    /// Where pan i stands, m: the ram's stroke without shields.
    pub fn pan_m(&self, i: usize) -> f64 {
        let y = self.state.cylinders[i].position_m;
        self.model.shields.as_ref().map_or(y, |sh| sh.pan_m(i, y))
    }

    /// Where shield i's base stands, m: 0 without shields.
    pub fn base_m(&self, i: usize) -> f64 {
        let y = self.state.cylinders[i].position_m;
        self.model
            .shields
            .as_ref()
            .map_or(0.0, |sh| sh.base_m(i, y))
    }

    /// The pan chain, when the face has one.
    pub fn chain(&self) -> Option<&ChainParams> {
        self.model.parts.chain.as_ref()
    }

    /// Advance every cylinder from t_k to t_k + dt_control with `commands_v` held, by `substeps`
    /// classic RK4 steps. Limits (end stops, pressure bounds) are enforced after each substep.
    pub fn step(&mut self, commands_v: &[f64], t_k_s: f64) -> Result<(), FaceError> {
        let n = self.len();
        if commands_v.len() != n {
            return Err(FaceError::LengthMismatch {
                what: "commands",
                expected: n,
                got: commands_v.len(),
            });
        }
        let h = self.dt_control_s / f64::from(self.substeps);
        let half = 0.5 * h;
        let Self {
            model,
            disturbances,
            steady,
            state,
            scratch,
            rest,
            every,
            ..
        } = self;
        let Scratch {
            stage,
            k,
            k_aux,
            k_supply,
            phasors,
            loads,
            joint_forces,
            spool_targets,
        } = scratch;
        for (pilot, &u) in state.pilots.iter_mut().zip(commands_v) {
            pilot.command(&model.parts.valve, u, t_k_s);
        }
        let awake: &[usize] = match rest {
            Some(r) => {
                let pans = model.shields.as_ref().map(|sh| sh.pans(&state.cylinders));
                r.update(
                    &model.parts.valve,
                    model.parts.chain.as_ref(),
                    commands_v,
                    state,
                    pans.as_deref(),
                    stage,
                );
                r.awake()
            }
            None => every,
        };
        stage::restart_phasors(awake, disturbances, steady, phasors, t_k_s);
        let [k1, k2, k3, k4] = k;
        let [a1, a2, a3, a4] = k_aux;
        let on_off = !state.pilots.is_empty();
        for substep in 0..self.substeps {
            // On/off valves: the spools are driven by their switched main stages, not by the
            // commands; a switch falls on a substep's start.
            let commands_v: &[f64] = if on_off {
                let t_s = t_k_s + f64::from(substep) * h;
                for &i in awake {
                    let pilot = &mut state.pilots[i];
                    pilot.advance(t_s);
                    spool_targets[i] = pilot.target_v();
                }
                spool_targets
            } else {
                commands_v
            };
            stage::sample_loads(awake, phasors, loads);
            k_supply[0] = model.rates(awake, state, commands_v, loads, joint_forces, k1, a1);
            stage::advance_phasors(awake, phasors);
            stage::sample_loads(awake, phasors, loads);
            stage::euler_into(awake, stage, state, k1, a1, k_supply[0], half);
            k_supply[1] = model.rates(awake, stage, commands_v, loads, joint_forces, k2, a2);
            stage::euler_into(awake, stage, state, k2, a2, k_supply[1], half);
            k_supply[2] = model.rates(awake, stage, commands_v, loads, joint_forces, k3, a3);
            stage::advance_phasors(awake, phasors);
            stage::sample_loads(awake, phasors, loads);
            stage::euler_into(awake, stage, state, k3, a3, k_supply[2], h);
            k_supply[3] = model.rates(awake, stage, commands_v, loads, joint_forces, k4, a4);
            for &i in awake {
                let s = &mut state.cylinders[i];
                let w = |f: fn(&CylinderRates) -> f64| {
                    (f(&k1[i]) + 2.0 * f(&k2[i]) + 2.0 * f(&k3[i]) + f(&k4[i])) * (h / 6.0)
                };
                s.position_m += w(|r| r.velocity_mps);
                s.velocity_mps += w(|r| r.acceleration_mps2);
                s.cap_pressure_pa += w(|r| r.cap_pressure_pa_s);
                s.rod_pressure_pa += w(|r| r.rod_pressure_pa_s);
                model.params[i].enforce_limits(s);
            }
            // Empty (no work) on a face of the paper's cylinders.
            if !state.aux.is_empty() {
                for &i in awake {
                    let x = &mut state.aux[i];
                    let w = |f: fn(&AuxRates) -> f64| {
                        (f(&a1[i]) + 2.0 * f(&a2[i]) + 2.0 * f(&a3[i]) + f(&a4[i])) * (h / 6.0)
                    };
                    x.spool_v += w(|r| r.spool_v_s);
                    x.spool_rate_v_s += w(|r| r.spool_accel_v_s2);
                    x.bristle_m += w(|r| r.bristle_mps);
                    model.parts.valve.settle_spool(
                        commands_v[i],
                        &mut x.spool_v,
                        &mut x.spool_rate_v_s,
                    );
                }
            }
            if model.parts.supply.is_some() {
                state.supply_pa +=
                    (k_supply[0] + 2.0 * k_supply[1] + 2.0 * k_supply[2] + k_supply[3]) * (h / 6.0);
                state.supply_pa = state.supply_pa.max(0.0);
            }
        }
        Ok(())
    }

    /// Acceleration, jerk (with `commands_v` applied from now on), coupling force and bend of
    /// every cylinder at time `t_s`, from the exact derivatives of the model.
    pub fn observe(&self, commands_v: &[f64], t_s: f64) -> Vec<CylinderObservation> {
        let mut out = Vec::new();
        self.observe_state(&self.state, commands_v, t_s, &mut out);
        out
    }
}

#[cfg(test)]
#[path = "face_tests.rs"]
mod tests;
