//! The right-hand side of the whole face at one RK4 stage, and the stage arithmetic.
//!
//! Two paths, chosen once per face: the paper's Eqs. (1)–(4) with the dead-zone coupling,
//! exactly as before the full-scale parts existed, and the full-scale path that adds the spool,
//! the dead band and flow limit, the push resistance F_r, the pan chain's f_c and the shared
//! supply:
//! ```text
//! x_e     = dz(spool, d)                      valve opening past the overlap
//! Q1, Q2  = limit(k_t x_e R1(P_s,j), k_t x_e R2(P_s,j))           Eq. (2)
//! m ÿ     = A1 P1 − A2 P2 − b ẏ + F_d − f_c − F_r                 Eq. (1)
//! Ṗ1, Ṗ2                                                          Eq. (3)
//! ```

use crate::coupling::CouplingParams;
use crate::cylinder::{CylinderLoad, CylinderParams, CylinderRates, CylinderState};
use crate::disturbance::{CylinderDisturbance, Phasor, Steady};
use crate::shield::Shields;
use crate::state::{AuxState, FaceState, PlantParts};

/// Time derivative of an [`AuxState`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AuxRates {
    pub spool_v_s: f64,
    pub spool_accel_v_s2: f64,
    pub bristle_mps: f64,
}

/// What the face's right-hand side is made of.
#[derive(Debug, Clone)]
pub(crate) struct Model {
    pub params: Vec<CylinderParams>,
    pub coupling: CouplingParams,
    pub parts: PlantParts,
    /// Ps_j / set pressure of each cylinder (the supply's share of its own Ps).
    pub supply_ratio: Vec<f64>,
    /// Any full-scale part on: take the full-scale path.
    pub full_scale: bool,
    /// 1/m of each cylinder (the full-scale path multiplies).
    pub inv_mass: Vec<f64>,
    /// The shields behind the rams, on a face of many shears (module `shield`).
    pub shields: Option<Shields>,
}

impl Model {
    pub fn new(params: Vec<CylinderParams>, coupling: CouplingParams) -> Self {
        Self {
            params,
            coupling,
            parts: PlantParts::default(),
            supply_ratio: Vec::new(),
            full_scale: false,
            inv_mass: Vec::new(),
            shields: None,
        }
    }

    pub fn set_parts(&mut self, parts: PlantParts) {
        self.supply_ratio = match parts.supply {
            Some(s) => self
                .params
                .iter()
                .map(|p| p.supply_pressure_pa / s.set_pressure_pa)
                .collect(),
            None => Vec::new(),
        };
        self.full_scale = !parts.is_ideal();
        self.inv_mass = self.params.iter().map(|p| 1.0 / p.mass_kg).collect();
        self.parts = parts;
    }

    /// Rates of every state at `state`; returns Ṗ_f of the supply (0 without one).
    /// `node_forces[i]` receives f_c of cylinder i on the full-scale path, the joint force
    /// between i and i−1 on the paper's. On the full-scale path only the cylinders in `awake`
    /// (ascending) get rates, and the supply only their demand (a ram held at rest meters
    /// none); the paper's path computes every cylinder.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn rates(
        &self,
        awake: &[usize],
        state: &FaceState,
        commands_v: &[f64],
        loads: &[CylinderLoad],
        node_forces: &mut [f64],
        out: &mut [CylinderRates],
        out_aux: &mut [AuxRates],
    ) -> f64 {
        if self.full_scale {
            self.full_scale_rates(awake, state, commands_v, loads, node_forces, out, out_aux)
        } else {
            paper_rates(
                &self.params,
                &self.coupling,
                &state.cylinders,
                commands_v,
                loads,
                node_forces,
                out,
            );
            0.0
        }
    }

    /// f_c of every cylinder (the chain's, or the dead-zone joints' difference).
    #[inline]
    pub fn coupling_forces(&self, states: &[CylinderState], node_forces: &mut [f64]) {
        if let Some(chain) = &self.parts.chain {
            chain.forces(states, node_forces);
        } else if self.coupling.is_active() && states.len() > 1 {
            // f_c,i = joint(i, i−1) − joint(i+1, i), accumulated in one pass.
            node_forces.iter_mut().for_each(|f| *f = 0.0);
            for i in 1..states.len() {
                let (a, b) = (&states[i], &states[i - 1]);
                let f = self
                    .coupling
                    .joint_force_n(a.position_m - b.position_m, a.velocity_mps - b.velocity_mps);
                node_forces[i] += f;
                node_forces[i - 1] -= f;
            }
        } else {
            node_forces.iter_mut().for_each(|f| *f = 0.0);
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn full_scale_rates(
        &self,
        awake: &[usize],
        state: &FaceState,
        commands_v: &[f64],
        loads: &[CylinderLoad],
        node_forces: &mut [f64],
        out: &mut [CylinderRates],
        out_aux: &mut [AuxRates],
    ) -> f64 {
        let states = &state.cylinders;
        let shields = self.shields.as_ref();
        match (&self.parts.chain, shields) {
            (Some(chain), Some(sh)) => chain.forces_at(&sh.pans(states), awake, node_forces),
            (Some(chain), None) => chain.forces_at(states, awake, node_forces),
            (None, _) => self.coupling_forces(states, node_forces),
        }
        let valve = &self.parts.valve;
        let supply = self.parts.supply.as_ref();
        let mut demand = 0.0;
        for &i in awake {
            let p = &self.params[i];
            let s = &states[i];
            let x = &state.aux[i];
            let opening =
                valve.effective_opening_v(valve.spool_position_v(commands_v[i], x.spool_v));
            let supply_pa = match supply {
                Some(_) => state.supply_pa * self.supply_ratio[i],
                None => p.supply_pressure_pa,
            };
            let (q1, q2) = p.valve_flows_from_m3_s(opening, supply_pa, s);
            let (q1, q2) = valve.limit_flows(q1, q2);
            let lowered = shields.filter(|sh| sh.is_lowered(i));
            let (mut force, inv_mass) = match lowered {
                // The shield slides under its held pan: no pan load on the ram.
                Some(sh) => (sh.lowered_force_n(i, s), sh.inv_mass()),
                None => (loads[i].force_n - node_forces[i], self.inv_mass[i]),
            };
            let mut bristle_rate = 0.0;
            if let Some(r) = self.parts.resistance.get(i).filter(|_| lowered.is_none()) {
                let rr = r.rates(s.velocity_mps, s.position_m, x.bristle_m);
                force -= rr.force_n;
                bristle_rate = rr.bristle_rate_mps;
            }
            let load = CylinderLoad {
                force_n: force,
                ..loads[i]
            };
            out[i] = ram_rates(p, inv_mass, s, q1, q2, &load);
            let (spool_v_s, spool_accel_v_s2) =
                valve.spool_rates(commands_v[i], x.spool_v, x.spool_rate_v_s);
            out_aux[i] = AuxRates {
                spool_v_s,
                spool_accel_v_s2,
                bristle_mps: bristle_rate,
            };
            if supply.is_some() {
                // The supply feeds the cap side when extending, the rod side when retracting.
                demand += if opening > 0.0 {
                    q1
                } else if opening < 0.0 {
                    -q2
                } else {
                    0.0
                };
            }
        }
        match supply {
            Some(s) => s.params.pressure_rate_pa_s(
                s.set_pressure_pa,
                state.supply_pa,
                demand,
                &self.params[0],
            ),
            None => 0.0,
        }
    }
}

/// Eqs. (1) and (3) as [`CylinderParams::rates_from_flows`] computes them, with two divisions
/// fewer per stage (1/m precomputed, one reciprocal for both chambers): the full-scale path's
/// rounding, not the paper path's.
#[inline]
fn ram_rates(
    p: &CylinderParams,
    inv_mass: f64,
    s: &CylinderState,
    q1: f64,
    q2: f64,
    load: &CylinderLoad,
) -> CylinderRates {
    let (v1, v2) = p.chamber_volumes_m3(s.position_m);
    let beta_over_both = p.bulk_modulus_pa / (v1 * v2);
    let (p1, p2) = (s.cap_pressure_pa, s.rod_pressure_pa);
    let v = s.velocity_mps;
    let leak = p.leakage_m3_per_s_pa * (p1 - p2);
    CylinderRates {
        velocity_mps: v,
        acceleration_mps2: (p.piston_area_m2 * p1
            - p.annulus_area_m2 * p2
            - p.viscous_friction_n_s_per_m * v
            + load.force_n)
            * inv_mass,
        cap_pressure_pa_s: beta_over_both * v2 * (q1 - p.piston_area_m2 * v - leak)
            + load.cap_uncertainty_pa_s,
        rod_pressure_pa_s: beta_over_both * v1 * (-q2 + p.annulus_area_m2 * v + leak)
            + load.rod_uncertainty_pa_s,
    }
}

/// Rates of the paper's face. `joint_forces[i]` receives the force of the joint between
/// cylinder i and i−1 (0 for i = 0); cylinder i feels f_c = joint[i] − joint[i+1].
#[inline]
pub(crate) fn paper_rates(
    params: &[CylinderParams],
    coupling: &CouplingParams,
    states: &[CylinderState],
    commands_v: &[f64],
    loads: &[CylinderLoad],
    joint_forces: &mut [f64],
    out: &mut [CylinderRates],
) {
    let n = states.len();
    if coupling.is_active() && n > 1 {
        joint_forces[0] = 0.0;
        for i in 1..n {
            let (a, b) = (&states[i], &states[i - 1]);
            joint_forces[i] = coupling
                .joint_force_n(a.position_m - b.position_m, a.velocity_mps - b.velocity_mps);
        }
    } else {
        joint_forces.iter_mut().for_each(|f| *f = 0.0);
    }
    for i in 0..n {
        let coupling_force = joint_forces[i] - if i + 1 < n { joint_forces[i + 1] } else { 0.0 };
        let load = CylinderLoad {
            force_n: loads[i].force_n - coupling_force,
            ..loads[i]
        };
        out[i] = params[i].rates(&states[i], commands_v[i], &load);
    }
}

#[inline]
pub(crate) fn sample_loads(awake: &[usize], phasors: &[[Phasor; 3]], loads: &mut [CylinderLoad]) {
    for &i in awake {
        let p = &phasors[i];
        loads[i] = CylinderLoad {
            force_n: p[0].value(),
            cap_uncertainty_pa_s: p[1].value(),
            rod_uncertainty_pa_s: p[2].value(),
        };
    }
}

/// Each awake cylinder's phasors at the tick's start `t_s`. A steady channel's stands where
/// it was made at t = 0: its rotation (sin ±0, cos 1) leaves its sine and cosine as they are,
/// to the bit, so it needs no `sin_cos`.
pub(crate) fn restart_phasors(
    awake: &[usize],
    disturbances: &[CylinderDisturbance],
    steady: &[[Option<Steady>; 3]],
    phasors: &mut [[Phasor; 3]],
    t_s: f64,
) {
    for &i in awake {
        let waves = disturbances[i].channels();
        for ((wave, p), steady) in waves.iter().zip(&mut phasors[i]).zip(&steady[i]) {
            if Steady::at(*steady, t_s).is_none() {
                wave.restart(p, t_s);
            }
        }
    }
}

#[inline]
pub(crate) fn advance_phasors(awake: &[usize], phasors: &mut [[Phasor; 3]]) {
    for &i in awake {
        phasors[i].iter_mut().for_each(Phasor::advance);
    }
}

/// out = base + h·rates, for the states of the cylinders in `awake` (and the supply).
#[inline]
pub(crate) fn euler_into(
    awake: &[usize],
    out: &mut FaceState,
    base: &FaceState,
    rates: &[CylinderRates],
    aux_rates: &[AuxRates],
    supply_rate: f64,
    h: f64,
) {
    for &i in awake {
        let (b, r) = (&base.cylinders[i], &rates[i]);
        out.cylinders[i] = CylinderState {
            position_m: b.position_m + h * r.velocity_mps,
            velocity_mps: b.velocity_mps + h * r.acceleration_mps2,
            cap_pressure_pa: b.cap_pressure_pa + h * r.cap_pressure_pa_s,
            rod_pressure_pa: b.rod_pressure_pa + h * r.rod_pressure_pa_s,
        };
    }
    if !base.aux.is_empty() {
        for &i in awake {
            let (b, r) = (&base.aux[i], &aux_rates[i]);
            out.aux[i] = AuxState {
                spool_v: b.spool_v + h * r.spool_v_s,
                spool_rate_v_s: b.spool_rate_v_s + h * r.spool_accel_v_s2,
                bristle_m: b.bristle_m + h * r.bristle_mps,
            };
        }
    }
    out.supply_pa = base.supply_pa + h * supply_rate;
}
