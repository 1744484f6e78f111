//! What the face shows at a tick instant beyond its states: each cylinder's acceleration, its
//! jerk (the trace's Φ = y⃛ − g1·u needs it), the coupling force f_c and the chain's bend.
//!
//! The jerk is exact, by the chain rule on Eq. (1):
//! m y⃛ = A1 Ṗ1 − A2 Ṗ2 − b ÿ + Ḟ_d − ḟ_c − Ḟ_r,
//! with Ṗ1, Ṗ2 from Eq. (3) at the current spool and supply state (the spool's own rate enters
//! only the fourth derivative), ḟ_c from the chain's or the coupling's analytic rate once every
//! acceleration is known, and Ḟ_r from the LuGre model's rate (the bristle's ż and z̈).

use crate::cylinder::{CylinderLoad, CylinderRates};
use crate::disturbance::Steady;
use crate::face::Face;
use crate::stage::{self, AuxRates};
use crate::state::{CylinderObservation, FaceState};

impl Face {
    /// [`Self::observe`] for a given state of this face (e.g. a snapshot taken before a step),
    /// into `out` (one entry per cylinder).
    pub fn observe_state(
        &self,
        state: &FaceState,
        commands_v: &[f64],
        t_s: f64,
        out: &mut Vec<CylinderObservation>,
    ) {
        let n = state.cylinders.len().min(self.len());
        let loads: Vec<CylinderLoad> = self.disturbances[..n]
            .iter()
            .map(|d| CylinderLoad {
                force_n: d.force_n.value(t_s),
                cap_uncertainty_pa_s: d.cap_uncertainty_pa_s.value(t_s),
                rod_uncertainty_pa_s: d.rod_uncertainty_pa_s.value(t_s),
            })
            .collect();
        // An on/off valve's spool is driven by its main stage's switch as it stood at t_s.
        let commands: Vec<f64> = (0..n)
            .map(|i| state.spool_target_v(i, commands_v.get(i).copied().unwrap_or(0.0)))
            .collect();
        out.clear();
        if self.model.full_scale {
            self.observe_full_scale(state, &commands, &loads, t_s, out);
        } else {
            self.observe_paper(state, &commands, &loads, t_s, out);
        }
    }

    /// The paper's face: exactly the arithmetic the pinned traces were made with.
    fn observe_paper(
        &self,
        state: &FaceState,
        commands: &[f64],
        loads: &[CylinderLoad],
        t_s: f64,
        out: &mut Vec<CylinderObservation>,
    ) {
        let n = commands.len();
        let states = &state.cylinders[..n];
        let coupling = &self.model.coupling;
        let mut joints = vec![0.0; n];
        let mut rates = vec![CylinderRates::default(); n];
        stage::paper_rates(
            &self.model.params,
            coupling,
            states,
            commands,
            loads,
            &mut joints,
            &mut rates,
        );
        let coupling_force = |i: usize| joints[i] - joints.get(i + 1).copied().unwrap_or(0.0);
        // d f_joint/dt needs the relative acceleration, known now that every cylinder's rates are.
        let joint_rate = |i: usize| {
            if i == 0 {
                return 0.0;
            }
            let (a, b) = (&states[i], &states[i - 1]);
            coupling.joint_force_rate_n_s(
                a.position_m - b.position_m,
                a.velocity_mps - b.velocity_mps,
                rates[i].acceleration_mps2 - rates[i - 1].acceleration_mps2,
            )
        };
        out.extend((0..n).map(|i| {
            let p = &self.model.params[i];
            let r = &rates[i];
            let coupling_rate = joint_rate(i) - if i + 1 < n { joint_rate(i + 1) } else { 0.0 };
            let jerk = (p.piston_area_m2 * r.cap_pressure_pa_s
                - p.annulus_area_m2 * r.rod_pressure_pa_s
                - p.viscous_friction_n_s_per_m * r.acceleration_mps2
                + self.disturbances[i].force_n.rate(t_s)
                - coupling_rate)
                / p.mass_kg;
            CylinderObservation {
                acceleration_mps2: r.acceleration_mps2,
                jerk_mps3: jerk,
                coupling_force_n: coupling_force(i),
                joint_angle_rad: 0.0,
            }
        }));
    }

    fn observe_full_scale(
        &self,
        state: &FaceState,
        commands: &[f64],
        loads: &[CylinderLoad],
        t_s: f64,
        out: &mut Vec<CylinderObservation>,
    ) {
        let n = commands.len();
        let model = &self.model;
        let states = &state.cylinders[..n];
        let mut forces = vec![0.0; n];
        let mut rates = vec![CylinderRates::default(); n];
        let mut aux_rates = vec![AuxRates::default(); n];
        let all: Vec<usize> = (0..n).collect();
        model.rates(
            &all,
            state,
            commands,
            loads,
            &mut forces,
            &mut rates,
            &mut aux_rates,
        );
        let mut accelerations: Vec<f64> = rates.iter().map(|r| r.acceleration_mps2).collect();
        let mut coupling_rates = vec![0.0; n];
        let mut bends = vec![0.0; n];
        let pans = model.shields.as_ref().map(|sh| {
            // A lowered shield's pan stands still.
            for (i, a) in accelerations.iter_mut().enumerate() {
                if sh.is_lowered(i) {
                    *a = 0.0;
                }
            }
            sh.pans(states)
        });
        let chain_states = pans.as_deref().unwrap_or(states);
        if let Some(chain) = &model.parts.chain {
            chain.force_rates(chain_states, &accelerations, &mut coupling_rates);
            chain.bends(chain_states, &mut bends);
        } else if model.coupling.is_active() {
            for i in 1..n {
                let (a, b) = (&states[i], &states[i - 1]);
                let rate = model.coupling.joint_force_rate_n_s(
                    a.position_m - b.position_m,
                    a.velocity_mps - b.velocity_mps,
                    accelerations[i] - accelerations[i - 1],
                );
                coupling_rates[i] += rate;
                coupling_rates[i - 1] -= rate;
            }
        }
        out.extend((0..n).map(|i| CylinderObservation {
            acceleration_mps2: rates[i].acceleration_mps2,
            jerk_mps3: self.full_scale_jerk(i, state, &rates[i], coupling_rates[i], t_s),
            coupling_force_n: forces[i],
            joint_angle_rad: bends[i],
        }));
    }

    /// y⃛ of cylinder i by the chain rule on Eq. (1), from its rates and ḟ_c (module doc).
    fn full_scale_jerk(
        &self,
        i: usize,
        state: &FaceState,
        r: &CylinderRates,
        coupling_rate: f64,
        t_s: f64,
    ) -> f64 {
        let p = &self.model.params[i];
        let s = &state.cylinders[i];
        let force_rate_n_s = match Steady::at(self.steady[i][0], t_s) {
            Some(steady) => steady.rate,
            None => self.disturbances[i].force_n.rate(t_s),
        };
        let mut force_rate = force_rate_n_s - coupling_rate;
        if let Some(res) = self.model.parts.resistance.get(i) {
            force_rate -= res.force_rate_n_s(
                s.velocity_mps,
                r.acceleration_mps2,
                s.position_m,
                state.aux[i].bristle_m,
            );
        }
        (p.piston_area_m2 * r.cap_pressure_pa_s
            - p.annulus_area_m2 * r.rod_pressure_pa_s
            - p.viscous_friction_n_s_per_m * r.acceleration_mps2
            + force_rate)
            / p.mass_kg
    }

    /// [`Self::observe_state`] on a face that holds rams at rest, reusing `out` from the tick
    /// before (the plant records every tick): exactly `observe_state` for every ram the last
    /// step integrated; a held ram's acceleration, jerk and coupling force are 0 (it stands,
    /// its joints are free), and its bend is kept while it and both neighbours have been held
    /// since the tick before (their positions have not changed), computed otherwise.
    pub fn observe_recorded(
        &self,
        state: &FaceState,
        commands_v: &[f64],
        t_s: f64,
        out: &mut Vec<CylinderObservation>,
        scratch: &mut ObserveScratch,
    ) {
        let n = self.len();
        let Some(rest) = self.rest.as_ref().filter(|_| self.model.full_scale) else {
            return self.observe_state(state, commands_v, t_s, out);
        };
        if out.len() != n || state.cylinders.len() != n || commands_v.len() != n {
            return self.observe_state(state, commands_v, t_s, out);
        }
        let model = &self.model;
        let awake = rest.awake();
        let states = &state.cylinders;
        scratch.fit(n);
        let ObserveScratch {
            loads,
            commands,
            forces,
            rates,
            aux_rates,
            accelerations,
            coupling_rates,
        } = scratch;
        // Only the awake entries are read below but for the accelerations, which the chain
        // reads at every node: a held ram's is 0.
        accelerations.fill(0.0);
        for &i in awake {
            let [force_n, cap_uncertainty_pa_s, rod_uncertainty_pa_s] = self.channel_values(i, t_s);
            loads[i] = CylinderLoad {
                force_n,
                cap_uncertainty_pa_s,
                rod_uncertainty_pa_s,
            };
            commands[i] = state.spool_target_v(i, commands_v[i]);
        }
        model.rates(awake, state, commands, loads, forces, rates, aux_rates);
        for &i in awake {
            accelerations[i] = rates[i].acceleration_mps2;
        }
        let pans = model.shields.as_ref().map(|sh| {
            for (i, a) in accelerations.iter_mut().enumerate() {
                if sh.is_lowered(i) {
                    *a = 0.0;
                }
            }
            sh.pans(states)
        });
        let states = pans.as_deref().unwrap_or(states);
        if let Some(chain) = &model.parts.chain {
            chain.force_rates(states, accelerations, coupling_rates);
        }
        let steady = |i: usize| rest.is_held_steady(i);
        for i in 0..n {
            if !rest.is_held(i) {
                continue;
            }
            let keep = (i.saturating_sub(1)..=(i + 1).min(n - 1)).all(steady);
            out[i] = CylinderObservation {
                acceleration_mps2: 0.0,
                jerk_mps3: 0.0,
                coupling_force_n: 0.0,
                joint_angle_rad: match &model.parts.chain {
                    Some(_) if keep => out[i].joint_angle_rad,
                    Some(chain) if i > 0 && i + 1 < n => chain.bend_rad(
                        states[i - 1].position_m,
                        states[i].position_m,
                        states[i + 1].position_m,
                    ),
                    _ => 0.0,
                },
            };
        }
        for &i in awake {
            let r = &rates[i];
            let jerk = self.full_scale_jerk(i, state, r, coupling_rates[i], t_s);
            let bend = match &model.parts.chain {
                Some(chain) if i > 0 && i + 1 < n => chain.bend_rad(
                    states[i - 1].position_m,
                    states[i].position_m,
                    states[i + 1].position_m,
                ),
                _ => 0.0,
            };
            out[i] = CylinderObservation {
                acceleration_mps2: r.acceleration_mps2,
                jerk_mps3: jerk,
                coupling_force_n: forces[i],
                joint_angle_rad: bend,
            };
        }
    }
}

impl Face {
    /// Cylinder i's three disturbance values at `t_s` (force, Δ1, Δ2), a steady channel's
    /// without its sine.
    fn channel_values(&self, i: usize, t_s: f64) -> [f64; 3] {
        let waves = self.disturbances[i].channels();
        std::array::from_fn(|c| match Steady::at(self.steady[i][c], t_s) {
            Some(steady) => steady.value,
            None => waves[c].value(t_s),
        })
    }
}

/// What [`Face::observe_recorded`] works in, kept from tick to tick by its caller so that a
/// recorded tick allocates nothing.
#[derive(Debug, Clone, Default)]
pub struct ObserveScratch {
    loads: Vec<CylinderLoad>,
    commands: Vec<f64>,
    forces: Vec<f64>,
    rates: Vec<CylinderRates>,
    aux_rates: Vec<AuxRates>,
    accelerations: Vec<f64>,
    coupling_rates: Vec<f64>,
}

impl ObserveScratch {
    fn fit(&mut self, n: usize) {
        self.loads.resize(n, CylinderLoad::default());
        self.commands.resize(n, 0.0);
        self.forces.resize(n, 0.0);
        self.rates.resize(n, CylinderRates::default());
        self.aux_rates.resize(n, AuxRates::default());
        self.accelerations.resize(n, 0.0);
        self.coupling_rates.resize(n, 0.0);
    }
}
