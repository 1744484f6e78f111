//! The whole line: N cylinders, the pans that couple neighbours, their disturbances, and the
//! fixed-step RK4 integrator that advances them over one control tick with the commands held
//! (zero-order hold).

use crate::coupling::CouplingParams;
use crate::cylinder::{CylinderLoad, CylinderParams, CylinderRates, CylinderState};
use crate::disturbance::{CylinderDisturbance, Phasor};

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
}

/// What the plant knows about one cylinder at a tick instant beyond its state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CylinderObservation {
    pub acceleration_mps2: f64,
    /// d³y/dt³ just after the tick's command is applied, m/s³.
    pub jerk_mps3: f64,
    /// f_c: the coupling force subtracted in Eq. (1), N.
    pub coupling_force_n: f64,
}

/// The face's cylinders and everything needed to advance them.
#[derive(Debug, Clone)]
pub struct Face {
    params: CylinderParams,
    coupling: CouplingParams,
    disturbances: Vec<CylinderDisturbance>,
    states: Vec<CylinderState>,
    dt_control_s: f64,
    substeps: u32,
    scratch: Scratch,
}

#[derive(Debug, Clone, Default)]
struct Scratch {
    stage: Vec<CylinderState>,
    k: [Vec<CylinderRates>; 4],
    phasors: Vec<[Phasor; 3]>,
    loads: Vec<CylinderLoad>,
    joint_forces: Vec<f64>,
}

impl Face {
    pub fn new(
        params: CylinderParams,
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
        if disturbances.len() != n {
            return Err(FaceError::LengthMismatch {
                what: "disturbances",
                expected: n,
                got: disturbances.len(),
            });
        }
        if !(dt_control_s.is_finite() && dt_control_s > 0.0) || substeps == 0 {
            return Err(FaceError::BadTimeStep {
                dt_control_s,
                substeps,
            });
        }
        let scratch = Scratch {
            stage: initial.clone(),
            k: std::array::from_fn(|_| vec![CylinderRates::default(); n]),
            phasors: disturbances
                .iter()
                .map(|d| {
                    let half = 0.5 * dt_control_s / f64::from(substeps);
                    [
                        d.force_n.phasor(0.0, half),
                        d.cap_uncertainty_pa_s.phasor(0.0, half),
                        d.rod_uncertainty_pa_s.phasor(0.0, half),
                    ]
                })
                .collect(),
            loads: vec![CylinderLoad::default(); n],
            joint_forces: vec![0.0; n],
        };
        Ok(Self {
            params,
            coupling,
            disturbances,
            states: initial,
            dt_control_s,
            substeps,
            scratch,
        })
    }

    pub fn len(&self) -> usize {
        self.states.len()
    }

    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    pub fn params(&self) -> &CylinderParams {
        &self.params
    }

    pub fn states(&self) -> &[CylinderState] {
        &self.states
    }

    /// Advance every cylinder from t_k to t_k + dt_control with `commands_v` held, by `substeps`
    /// classic RK4 steps. Limits (end stops, pressure bounds) are enforced after each substep.
    pub fn step(&mut self, commands_v: &[f64], t_k_s: f64) -> Result<(), FaceError> {
        let n = self.states.len();
        if commands_v.len() != n {
            return Err(FaceError::LengthMismatch {
                what: "commands",
                expected: n,
                got: commands_v.len(),
            });
        }
        let h = self.dt_control_s / f64::from(self.substeps);
        let half = 0.5 * h;
        for (phasors, d) in self.scratch.phasors.iter_mut().zip(&self.disturbances) {
            d.force_n.restart(&mut phasors[0], t_k_s);
            d.cap_uncertainty_pa_s.restart(&mut phasors[1], t_k_s);
            d.rod_uncertainty_pa_s.restart(&mut phasors[2], t_k_s);
        }
        let Self {
            params,
            coupling,
            states,
            scratch,
            ..
        } = self;
        let Scratch {
            stage,
            k,
            phasors,
            loads,
            joint_forces,
        } = scratch;
        let [k1, k2, k3, k4] = k;
        for _ in 0..self.substeps {
            sample_loads(phasors, loads);
            face_rates(
                params,
                coupling,
                states,
                commands_v,
                loads,
                joint_forces,
                k1,
            );
            advance_phasors(phasors);
            sample_loads(phasors, loads);
            euler_into(stage, states, k1, half);
            face_rates(params, coupling, stage, commands_v, loads, joint_forces, k2);
            euler_into(stage, states, k2, half);
            face_rates(params, coupling, stage, commands_v, loads, joint_forces, k3);
            advance_phasors(phasors);
            sample_loads(phasors, loads);
            euler_into(stage, states, k3, h);
            face_rates(params, coupling, stage, commands_v, loads, joint_forces, k4);
            for (i, s) in states.iter_mut().enumerate() {
                let w = |f: fn(&CylinderRates) -> f64| {
                    (f(&k1[i]) + 2.0 * f(&k2[i]) + 2.0 * f(&k3[i]) + f(&k4[i])) * (h / 6.0)
                };
                s.position_m += w(|r| r.velocity_mps);
                s.velocity_mps += w(|r| r.acceleration_mps2);
                s.cap_pressure_pa += w(|r| r.cap_pressure_pa_s);
                s.rod_pressure_pa += w(|r| r.rod_pressure_pa_s);
                params.enforce_limits(s);
            }
        }
        Ok(())
    }

    /// Acceleration, jerk (with `commands_v` applied from now on) and coupling force of every
    /// cylinder at time `t_s`, from the exact derivatives of Eqs. (1)–(3).
    pub fn observe(&self, commands_v: &[f64], t_s: f64) -> Vec<CylinderObservation> {
        self.observe_states(&self.states, commands_v, t_s)
    }

    /// [`Self::observe`] for given states of this face (e.g. a snapshot taken before a step).
    pub fn observe_states(
        &self,
        states: &[CylinderState],
        commands_v: &[f64],
        t_s: f64,
    ) -> Vec<CylinderObservation> {
        let n = states.len().min(self.states.len());
        let states = &states[..n];
        let loads: Vec<CylinderLoad> = self
            .disturbances
            .iter()
            .map(|d| CylinderLoad {
                force_n: d.force_n.value(t_s),
                cap_uncertainty_pa_s: d.cap_uncertainty_pa_s.value(t_s),
                rod_uncertainty_pa_s: d.rod_uncertainty_pa_s.value(t_s),
            })
            .collect();
        let mut joints = vec![0.0; n];
        let mut rates = vec![CylinderRates::default(); n];
        let commands: Vec<f64> = (0..n)
            .map(|i| commands_v.get(i).copied().unwrap_or(0.0))
            .collect();
        face_rates(
            &self.params,
            &self.coupling,
            states,
            &commands,
            &loads,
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
            self.coupling.joint_force_rate_n_s(
                a.position_m - b.position_m,
                a.velocity_mps - b.velocity_mps,
                rates[i].acceleration_mps2 - rates[i - 1].acceleration_mps2,
            )
        };
        let p = &self.params;
        (0..n)
            .map(|i| {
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
                }
            })
            .collect()
    }
}

#[inline]
fn sample_loads(phasors: &[[Phasor; 3]], loads: &mut [CylinderLoad]) {
    for (l, p) in loads.iter_mut().zip(phasors) {
        *l = CylinderLoad {
            force_n: p[0].value(),
            cap_uncertainty_pa_s: p[1].value(),
            rod_uncertainty_pa_s: p[2].value(),
        };
    }
}

#[inline]
fn advance_phasors(phasors: &mut [[Phasor; 3]]) {
    for p in phasors.iter_mut().flatten() {
        p.advance();
    }
}

#[inline]
fn euler_into(out: &mut [CylinderState], base: &[CylinderState], rates: &[CylinderRates], h: f64) {
    for ((o, b), r) in out.iter_mut().zip(base).zip(rates) {
        *o = CylinderState {
            position_m: b.position_m + h * r.velocity_mps,
            velocity_mps: b.velocity_mps + h * r.acceleration_mps2,
            cap_pressure_pa: b.cap_pressure_pa + h * r.cap_pressure_pa_s,
            rod_pressure_pa: b.rod_pressure_pa + h * r.rod_pressure_pa_s,
        };
    }
}

/// Rates of the whole face. `joint_forces[i]` receives the force of the joint between cylinder
/// i and i−1 (0 for i = 0); cylinder i feels f_c = joint[i] − joint[i+1].
#[inline]
fn face_rates(
    params: &CylinderParams,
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
        out[i] = params.rates(&states[i], commands_v[i], &load);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lone(
        initial: CylinderState,
        disturbance: CylinderDisturbance,
        params: CylinderParams,
        substeps: u32,
    ) -> Face {
        Face::new(
            params,
            CouplingParams::default(),
            vec![disturbance],
            vec![initial],
            1e-3,
            substeps,
        )
        .expect("valid face")
    }

    #[test]
    fn zero_command_without_leakage_or_disturbance_keeps_the_rod_still() {
        let params = CylinderParams {
            leakage_m3_per_s_pa: 0.0,
            ..CylinderParams::default()
        };
        let mut face = lone(
            params.balanced_state(0.0),
            CylinderDisturbance::default(),
            params,
            10,
        );
        for k in 0..5000 {
            face.step(&[0.0], f64::from(k) * 1e-3).expect("step");
        }
        let s = face.states()[0];
        assert_eq!(s.position_m, 0.0);
        assert_eq!(s.velocity_mps, 0.0);
    }

    #[test]
    fn zero_command_with_leakage_creeps_no_faster_than_the_leak() {
        // The cross-port leak Ct·|P1 − P2| can move the rod at most Q/A2 while the valve is shut.
        let params = CylinderParams::default();
        let start = params.balanced_state(0.0);
        let mut face = lone(start, CylinderDisturbance::default(), params, 10);
        for k in 0..5000 {
            face.step(&[0.0], f64::from(k) * 1e-3).expect("step");
        }
        let bound = params.leakage_m3_per_s_pa * (start.rod_pressure_pa - start.cap_pressure_pa)
            / params.annulus_area_m2
            * 5.0;
        assert!(
            face.states()[0].position_m.abs() <= bound,
            "{} > {bound}",
            face.states()[0].position_m
        );
    }

    #[test]
    fn coupling_is_equal_and_opposite_and_absent_for_a_uniform_face() {
        let params = CylinderParams::default();
        let coupling = CouplingParams {
            stiffness_n_per_m: 1e6,
            clearance_m: 0.01,
            damping_n_s_per_m: 1e3,
        };
        let mut states = vec![params.balanced_state(0.05); 3];
        let face = Face::new(
            params,
            coupling,
            vec![CylinderDisturbance::default(); 3],
            states.clone(),
            1e-3,
            10,
        )
        .expect("face");
        assert!(
            face.observe(&[0.0; 3], 0.0)
                .iter()
                .all(|o| o.coupling_force_n == 0.0)
        );
        states[1].position_m = 0.1;
        let face = Face::new(
            params,
            coupling,
            vec![CylinderDisturbance::default(); 3],
            states,
            1e-3,
            10,
        )
        .expect("face");
        let obs = face.observe(&[0.0; 3], 0.0);
        let total: f64 = obs.iter().map(|o| o.coupling_force_n).sum();
        assert!(total.abs() < 1e-9, "net coupling force {total}");
        assert!(
            obs[1].coupling_force_n > 0.0
                && obs[0].coupling_force_n < 0.0
                && obs[2].coupling_force_n < 0.0
        );
    }

    #[test]
    fn observed_jerk_matches_a_finite_difference_of_acceleration() {
        let params = CylinderParams::default();
        let mut face = lone(
            params.unbalanced_state(0.0),
            CylinderDisturbance::paper_sine(),
            params,
            10,
        );
        for k in 0..300 {
            face.step(&[0.3], f64::from(k) * 1e-3).expect("step");
        }
        let t = 0.3;
        let before = face.observe(&[0.3], t)[0];
        let mut fine = Face::new(
            params,
            CouplingParams::default(),
            vec![CylinderDisturbance::paper_sine()],
            face.states().to_vec(),
            1e-6,
            10,
        )
        .expect("face");
        fine.step(&[0.3], t).expect("step");
        let after = fine.observe(&[0.3], t + 1e-6)[0];
        let fd = (after.acceleration_mps2 - before.acceleration_mps2) / 1e-6;
        assert!(
            (fd - before.jerk_mps3).abs() < 1e-3 * before.jerk_mps3.abs().max(1.0),
            "fd {fd} vs {}",
            before.jerk_mps3
        );
    }
}
