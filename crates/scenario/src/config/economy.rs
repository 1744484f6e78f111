//! `[economy]`: what the engine may leave out of a step, and how much of it is exact. Nothing
//! here changes a trace while it is off; `rest = "hold"` and `step = "coarse"` are
//! approximations with measured bounds (docs/architecture.md, "Economies").

use hydraulics::RestParams;
use serde::{Deserialize, Serialize};

use super::checks::positive;
use super::error::{ConfigError, invalid};

/// What becomes of a ram and its controller at rest.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum RestMode {
    /// Every ram and every controller is stepped every tick.
    #[default]
    Off,
    /// A ram at rest behind its closed valve is held where it stands (hydraulics::rest), and a
    /// support with nothing to do between pushes sleeps until its push, a neighbour or its
    /// reading wakes it (engine::support).
    Hold,
}

/// The plant's integration step.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum StepMode {
    /// RK4 with `timing.substeps` per control tick (the full solution).
    #[default]
    Exact,
    /// RK4 with steps of about [`COARSE_STEP_S`] (never more than `timing.substeps`): the
    /// full-scale face's fastest mode, a connector on its stop at about 1000 rad/s, still has
    /// ω·h ≈ 0.5, and the validation's checks of every mode hold at this step.
    Coarse,
}

/// The coarse step, s: 2 RK4 substeps per 1 ms control tick instead of the presets' 10.
pub const COARSE_STEP_S: f64 = 5e-4;

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct EconomyConfig {
    pub rest: RestMode,
    /// When a ram counts as at rest: speed, dwell, joints' share of the free angle.
    #[serde(skip_serializing_if = "is_default_rest")]
    pub at_rest: RestParams,
    /// The plant's integration step: `exact` (`timing.substeps`) or `coarse`.
    #[serde(skip_serializing_if = "is_exact")]
    pub step: StepMode,
}

fn is_exact(s: &StepMode) -> bool {
    *s == StepMode::Exact
}

fn is_default_rest(p: &RestParams) -> bool {
    *p == RestParams::default()
}

impl EconomyConfig {
    pub fn is_off(&self) -> bool {
        self.rest == RestMode::Off && self.step == StepMode::Exact
    }

    /// RK4 substeps per control tick of `dt_control_s`: the timing's, or fewer on the coarse
    /// step.
    pub fn substeps(&self, dt_control_s: f64, timing_substeps: u32) -> u32 {
        match self.step {
            StepMode::Exact => timing_substeps,
            StepMode::Coarse => {
                let coarse = (dt_control_s / COARSE_STEP_S).ceil().max(1.0) as u32;
                coarse.min(timing_substeps)
            }
        }
    }

    /// What is on, as `--economy` names it (`hold`, `coarse`, `hold,coarse`); None when off.
    pub fn label(&self) -> Option<String> {
        let parts: Vec<&str> = [
            (self.rest == RestMode::Hold).then_some("hold"),
            (self.step == StepMode::Coarse).then_some("coarse"),
        ]
        .into_iter()
        .flatten()
        .collect();
        (!parts.is_empty()).then(|| parts.join(","))
    }

    /// The rule of held rams, when it is on.
    pub fn rest_params(&self) -> Option<RestParams> {
        (self.rest == RestMode::Hold).then_some(self.at_rest)
    }
}

/// Ranges, and holding only where there is a valve that closes: on a face of the paper's ideal
/// cylinders a ram is never behind a closed valve.
pub(super) fn check(e: &EconomyConfig, full_scale: bool) -> Result<(), ConfigError> {
    if e.step == StepMode::Coarse && !full_scale {
        return Err(invalid(
            "economy.step",
            "\"coarse\" needs a full-scale face (a [valve], [resistance], [conveyor] or [supply]); the paper's cylinders keep their own step",
        ));
    }
    if e.rest == RestMode::Off {
        return Ok(());
    }
    if !full_scale {
        return Err(invalid(
            "economy.rest",
            "\"hold\" needs a full-scale face (a [valve], [resistance], [conveyor] or [supply]); the paper's cylinders are never behind a closed valve",
        ));
    }
    let p = e.at_rest;
    positive("economy.at_rest.speed_mps", p.speed_mps)?;
    positive("economy.at_rest.dwell_s", p.dwell_s)?;
    if !(p.joint_share > 0.0 && p.joint_share < 1.0) {
        return Err(invalid(
            "economy.at_rest.joint_share",
            format!("must be in (0, 1), got {}", p.joint_share),
        ));
    }
    Ok(())
}
