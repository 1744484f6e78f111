//! A PID with velocity feed-forward as a longwall controller of one's own: what a user writes
//! (the law, its config table, its saved state, its takeover) and the registry entry that
//! names it. docs/custom.md walks through it.
//!
//! u = kp·e + ki·∫e dt + kd·(ṙ − v̂) + kff·ṙ, e = r − y, limited to ±command_limit_v, where v̂
//! is the measured position's derivative through a first-order filter of time constant
//! `derivative_filter_s`. The integral stops while the valve saturates in the error's
//! direction (no wind-up). Outside its push the valve is centred.

use control::controller::{ControlInput, ControlOutput, Controller, Estimate, Takeover};
use control::controller::{ResumeBlend, limit_command};
use control::{Registry, Setup, SupportController};
use serde::{Deserialize, Serialize};

/// The name the config gives in `[controller.custom] name`.
pub const NAME: &str = "pid-ff";

/// The registry this example's binary passes to `longwall::main_with`.
pub fn registry() -> Registry {
    Registry::new().with(NAME, build)
}

/// `[controller.custom]` (besides `name`): every key required, none unknown.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidFfParams {
    pub kp_v_per_m: f64,
    pub ki_v_per_m_s: f64,
    pub kd_v_s_per_m: f64,
    /// Volts per m/s of the reference's speed.
    pub kff_v_s_per_m: f64,
    pub derivative_filter_s: f64,
    pub command_limit_v: f64,
}

impl PidFfParams {
    /// Refuse what cannot be a PID, naming the key.
    fn check(&self) -> Result<(), String> {
        let gains = [
            ("kp_v_per_m", self.kp_v_per_m),
            ("ki_v_per_m_s", self.ki_v_per_m_s),
            ("kd_v_s_per_m", self.kd_v_s_per_m),
            ("kff_v_s_per_m", self.kff_v_s_per_m),
        ];
        for (key, v) in gains {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{key} = {v}: a gain is finite and not negative"));
            }
        }
        for (key, v) in [
            ("derivative_filter_s", self.derivative_filter_s),
            ("command_limit_v", self.command_limit_v),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{key} = {v}: must be positive"));
            }
        }
        Ok(())
    }
}

/// Build one support's controller from its table.
fn build(setup: &Setup<'_>) -> Result<Box<dyn SupportController>, String> {
    let params: PidFfParams = setup
        .table
        .clone()
        .try_into()
        .map_err(|e: toml::de::Error| e.message().to_owned())?;
    params.check()?;
    // The wrapper clamps every command to the valve's limit: the law must know the smaller of
    // the two, or its integral winds up behind a clamp it does not see.
    let params = PidFfParams {
        command_limit_v: params.command_limit_v.min(setup.command_limit_v),
        ..params
    };
    Ok(Box::new(PidFf::new(params, setup.dt_s)))
}

/// The controller's whole state (what a checkpoint saves).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PidFf {
    params: PidFfParams,
    dt_s: f64,
    integral_m_s: f64,
    /// The filtered speed v̂ and the last measurement it was computed from.
    speed_mps: f64,
    last_position_m: Option<f64>,
    resume_blend: Option<ResumeBlend>,
}

impl PidFf {
    pub fn new(params: PidFfParams, dt_s: f64) -> Self {
        Self {
            params,
            dt_s,
            integral_m_s: 0.0,
            speed_mps: 0.0,
            last_position_m: None,
            resume_blend: None,
        }
    }

    /// v̂ from this tick's measurement: a first-order filter of the difference quotient.
    fn track_speed(&mut self, y: f64) {
        if let Some(last) = self.last_position_m {
            let raw = (y - last) / self.dt_s;
            let keep = (-self.dt_s / self.params.derivative_filter_s).exp();
            self.speed_mps = raw + (self.speed_mps - raw) * keep;
        }
        self.last_position_m = Some(y);
    }
}

impl Controller for PidFf {
    fn step(&mut self, input: &ControlInput) -> ControlOutput {
        let y = input.measured_position_m;
        self.track_speed(y);
        let estimate = Estimate {
            z: [y, self.speed_mps, 0.0, 0.0],
            phi_hat: 0.0,
        };
        let r = input.reference;
        let mut out = ControlOutput {
            estimate,
            active: input.active,
            reference_m: Some(r.position_m),
            ..ControlOutput::default()
        };
        if !input.active {
            return out;
        }
        let p = self.params;
        let e = r.position_m - y;
        let candidate = self.integral_m_s + e * self.dt_s;
        let raw = p.kp_v_per_m * e
            + p.ki_v_per_m_s * candidate
            + p.kd_v_s_per_m * (r.velocity_mps - self.speed_mps)
            + p.kff_v_s_per_m * r.velocity_mps;
        let (mut command_v, saturated) = limit_command(raw, p.command_limit_v);
        if !(saturated && raw.signum() == e.signum()) {
            self.integral_m_s = candidate;
        }
        if let Some(blend) = &mut self.resume_blend {
            match blend.apply(command_v) {
                Some(u) => command_v = u,
                None => self.resume_blend = None,
            }
        }
        out.command_v = command_v;
        out.saturated = saturated;
        out
    }

    /// After a restart: the speed filter starts from the reference's speed (the best guess of
    /// the ram's), and the command blends from the plant's last valid one.
    fn resume(&mut self, takeover: &Takeover) {
        self.speed_mps = takeover.reference.velocity_mps;
        self.last_position_m = Some(takeover.measured_position_m);
        self.resume_blend = ResumeBlend::new(takeover.last_command_v, takeover.blend_ticks);
    }

    fn nominal_input_gain(&self) -> Option<f64> {
        None
    }
}

impl SupportController for PidFf {
    fn save(&self) -> Vec<u8> {
        bincode::serde::encode_to_vec(self, bincode::config::standard()).unwrap_or_default()
    }

    fn restore(&mut self, state: &[u8]) -> Result<(), String> {
        let (saved, _): (PidFf, usize) =
            bincode::serde::decode_from_slice(state, bincode::config::standard())
                .map_err(|e| e.to_string())?;
        *self = saved;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> toml::Table {
        text.parse().expect("toml")
    }

    const GOOD: &str = "kp_v_per_m = 800.0\nki_v_per_m_s = 20.0\nkd_v_s_per_m = 5.0\nkff_v_s_per_m = 60.0\nderivative_filter_s = 0.01\ncommand_limit_v = 10.0";

    fn setup(t: &toml::Table) -> Setup<'_> {
        Setup {
            support: 0,
            supports: 3,
            dt_s: 1e-3,
            command_limit_v: 10.0,
            realtime: false,
            table: t,
        }
    }

    #[test]
    fn a_bad_table_is_refused_naming_the_key() {
        let missing = table("kp_v_per_m = 800.0");
        let e = registry()
            .build(NAME, &setup(&missing))
            .expect_err("missing keys");
        assert!(e.to_string().contains("ki_v_per_m_s"), "{e}");
        let negative = table(&GOOD.replace("kd_v_s_per_m = 5.0", "kd_v_s_per_m = -1.0"));
        let e = registry()
            .build(NAME, &setup(&negative))
            .expect_err("negative");
        assert!(e.to_string().contains("kd_v_s_per_m = -1"), "{e}");
        let unknown = table(&format!("{GOOD}\nkq = 1.0"));
        let e = registry()
            .build(NAME, &setup(&unknown))
            .expect_err("unknown");
        assert!(e.to_string().contains("kq"), "{e}");
    }

    #[test]
    fn feed_forward_pushes_at_the_plan_s_speed_with_no_error() {
        let t = table(GOOD);
        let mut c = registry().build(NAME, &setup(&t)).expect("built");
        let out = c.step(&ControlInput {
            t_s: 0.0,
            measured_position_m: 0.1,
            reference: control::Reference {
                position_m: 0.1,
                velocity_mps: 0.02,
                ..control::Reference::default()
            },
            active: true,
            neighbour: None,
            next: None,
        });
        // kff·ṙ + kd·(ṙ − 0): 60·0.02 + 5·0.02
        assert!((out.command_v - 1.3).abs() < 1e-12, "{}", out.command_v);
    }
}
