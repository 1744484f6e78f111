//! The shields behind the rams, for a face of many shears: each support's base in the advance
//! direction, and whether the shield is lowered.
//!
//! A ram's state is its stroke y; its pan stands at b + y, with b the shield's base. The pan
//! chain sees the pans. While a shield is set, the ram pushes its pan from the base (Eq. (1) as
//! before). While it is lowered the ram pulls the shield towards its pan: the pan is held where
//! it was (by its own friction and its neighbours' rams: the chain sees it fixed), and the
//! ram's equation carries the shield instead,
//! ```text
//! M ÿ = A1 P1 − A2 P2 − b ẏ − F_μ tanh(ẏ/v_μ) + F_bind,    b = pan − y,
//! F_bind = max(0, k (y_bind − y) − c ẏ),
//! ```
//! with M the shield's mass, F_μ its sliding friction, and y_bind the stroke at which the
//! floor stops it (the floor field's shortfall above `start.position_m`, the stroke a full pull
//! returns to). When
//! the shield is set again its base is b = pan − y. docs/shears.md gives the model's sources.

use crate::cylinder::CylinderState;

/// The shield and its floor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShieldParams {
    pub mass_kg: f64,
    /// Sliding friction of the lowered shield, N.
    pub friction_n: f64,
}

/// The speed over which the sliding friction builds up (tanh), m/s: small against the pull's
/// tens of mm/s, large enough for RK4 at 0.1 ms (F_μ/(v_μ M) ≈ 2 000 s⁻¹ at 25 t and μ = 0.4,
/// so h·rate ≈ 0.2, inside RK4's region). Assumed: no source gives a shield's break-away.
const FRICTION_SPEED_MPS: f64 = 2e-3;
/// The floor's stop: stiff against the pull (a 600 kN pull presses it by 0.6 mm) and critically
/// damped for a 25 t shield. Assumed: a stop, not a measured floor stiffness.
const BIND_STIFFNESS_N_PER_M: f64 = 1e9;
const BIND_DAMPING_RATIO: f64 = 1.0;

#[derive(Debug, Clone, PartialEq)]
pub struct Shields {
    params: ShieldParams,
    inv_mass: f64,
    bind_damping_n_s_per_m: f64,
    /// b of each set shield, m.
    base_m: Vec<f64>,
    lowered: Vec<bool>,
    /// The pan of each lowered shield, held, m.
    held_pan_m: Vec<f64>,
    /// y_bind of each ram's next or current advance, m.
    binding_stroke_m: Vec<f64>,
}

impl Shields {
    /// `n` shields set on a straight base line at 0, none bound above the ram's end stop.
    pub fn new(params: ShieldParams, n: usize, lowest_stroke_m: f64) -> Self {
        Self {
            params,
            inv_mass: 1.0 / params.mass_kg,
            bind_damping_n_s_per_m: 2.0
                * BIND_DAMPING_RATIO
                * (BIND_STIFFNESS_N_PER_M * params.mass_kg).sqrt(),
            base_m: vec![0.0; n],
            lowered: vec![false; n],
            held_pan_m: vec![0.0; n],
            binding_stroke_m: vec![lowest_stroke_m; n],
        }
    }

    pub fn is_lowered(&self, i: usize) -> bool {
        self.lowered.get(i).copied().unwrap_or(false)
    }

    /// 1/M of a lowered shield.
    pub fn inv_mass(&self) -> f64 {
        self.inv_mass
    }

    /// Where ram i's pan is, at stroke `stroke_m`, m.
    pub fn pan_m(&self, i: usize, stroke_m: f64) -> f64 {
        if self.lowered[i] {
            self.held_pan_m[i]
        } else {
            self.base_m[i] + stroke_m
        }
    }

    /// Where shield i's base is, at stroke `stroke_m`, m.
    pub fn base_m(&self, i: usize, stroke_m: f64) -> f64 {
        if self.lowered[i] {
            self.held_pan_m[i] - stroke_m
        } else {
            self.base_m[i]
        }
    }

    /// The pans as the chain sees them: a lowered shield's pan stands still.
    pub fn pans(&self, rams: &[CylinderState]) -> Vec<CylinderState> {
        rams.iter()
            .enumerate()
            .map(|(i, s)| {
                if self.lowered[i] {
                    CylinderState {
                        position_m: self.held_pan_m[i],
                        velocity_mps: 0.0,
                        ..*s
                    }
                } else {
                    CylinderState {
                        position_m: self.base_m[i] + s.position_m,
                        ..*s
                    }
                }
            })
            .collect()
    }

    /// The force on a lowered shield's ram besides its pressures: friction and the floor, N.
    pub fn lowered_force_n(&self, i: usize, s: &CylinderState) -> f64 {
        let friction = -self.params.friction_n * (s.velocity_mps / FRICTION_SPEED_MPS).tanh();
        let into_floor = self.binding_stroke_m[i] - s.position_m;
        let bind = if into_floor > 0.0 {
            (BIND_STIFFNESS_N_PER_M * into_floor - self.bind_damping_n_s_per_m * s.velocity_mps)
                .max(0.0)
        } else {
            0.0
        };
        friction + bind
    }

    /// Lower shield i (its pan is held where it is) or set it (its base is where the pan less
    /// the stroke puts it); nothing if it is so already.
    pub fn set_lowered(&mut self, i: usize, lowered: bool, stroke_m: f64) {
        if self.lowered[i] == lowered {
            return;
        }
        if lowered {
            self.held_pan_m[i] = self.base_m[i] + stroke_m;
        } else {
            self.base_m[i] = self.held_pan_m[i] - stroke_m;
        }
        self.lowered[i] = lowered;
    }

    /// The stroke at which ram i's next advance meets its floor, m.
    pub fn set_binding_stroke(&mut self, i: usize, stroke_m: f64) {
        self.binding_stroke_m[i] = stroke_m;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const PARAMS: ShieldParams = ShieldParams {
        mass_kg: 25_000.0,
        friction_n: 98_000.0,
    };

    fn ram(y: f64, v: f64) -> CylinderState {
        CylinderState {
            position_m: y,
            velocity_mps: v,
            cap_pressure_pa: 1e6,
            rod_pressure_pa: 1e6,
        }
    }

    /// Lowering holds the pan, the pull moves the base, and setting keeps the pan where it was.
    #[test]
    fn a_lowered_shield_moves_its_base_under_a_held_pan() {
        let mut s = Shields::new(PARAMS, 2, -0.48);
        assert_eq!(s.pan_m(0, 0.4), 0.4);
        s.set_lowered(0, true, 0.4);
        assert_eq!(s.pan_m(0, -0.35), 0.4, "the pan is held");
        assert!((s.base_m(0, -0.35) - 0.75).abs() < 1e-12);
        s.set_lowered(0, false, -0.35);
        assert!((s.pan_m(0, -0.35) - 0.4).abs() < 1e-12);
        assert!((s.base_m(0, 0.0) - 0.75).abs() < 1e-12);
        let pans = s.pans(&[ram(-0.35, 0.0), ram(0.1, 0.01)]);
        assert!((pans[0].position_m - 0.4).abs() < 1e-12);
        assert_eq!((pans[1].position_m, pans[1].velocity_mps), (0.1, 0.01));
    }

    /// Friction opposes the pull; the floor pushes back only below its stroke.
    #[test]
    fn friction_and_the_floor_resist_the_pull() {
        let mut s = Shields::new(PARAMS, 1, -0.48);
        s.set_binding_stroke(0, -0.39);
        let pulling = s.lowered_force_n(0, &ram(-0.2, -0.05));
        assert!((pulling - PARAMS.friction_n).abs() < 1.0, "{pulling}");
        assert_eq!(s.lowered_force_n(0, &ram(-0.2, 0.0)), 0.0);
        let bound = s.lowered_force_n(0, &ram(-0.391, 0.0));
        assert!((bound - 1e6).abs() < 1.0, "{bound}");
    }
}
