//! What a support is built from its config: its controller, today's practice on a push, the
//! conveyor as its governor sees it, and the parts each pass of many shears builds afresh
//! (shared by the in-process engine and the support process).

use control::{
    AnyController, CustomError, Governor, Nnoc, PanGeometry, Pi, Registry, SensorTiming,
    SensorWatch, Setup, StallWatch, TargetStroke, Trajectory,
};
use scenario::ValidConfig;

use crate::sleep::{SleepRule, WAKE_BAND_M};
use scenario::config::{ControllerKind, CooperationMode, ShearerPlan};

/// Build support j's controller from the config (shared with the support process): a
/// built-in one, or (`controller.kind = "custom"`) the one `registry` holds under the
/// config's name. None for open loop.
pub fn build_controller(
    config: &ValidConfig,
    support: usize,
    registry: &Registry,
) -> Result<Option<AnyController>, CustomError> {
    build_controller_on(config, support, registry, false)
}

/// As [`build_controller`], for a face in lockstep or (`realtime`) on the wall clock.
pub fn build_controller_on(
    config: &ValidConfig,
    support: usize,
    registry: &Registry,
    realtime: bool,
) -> Result<Option<AnyController>, CustomError> {
    match config.controller.kind {
        ControllerKind::Custom | ControllerKind::External => {
            custom_setup(config, support, realtime, |name, setup| {
                registry.build(name, setup)
            })
            .map(|c| Some(AnyController::Custom(c)))
        }
        _ => Ok(built_in_controller(config, support)),
    }
}

/// Run `with` on the custom controller's name and its setup for support j.
pub fn custom_setup<T>(
    config: &ValidConfig,
    support: usize,
    realtime: bool,
    with: impl FnOnce(&str, &Setup<'_>) -> Result<T, CustomError>,
) -> Result<T, CustomError> {
    let external = config
        .controller
        .external
        .as_ref()
        .filter(|_| config.controller.kind == ControllerKind::External);
    let named = match external {
        // An external controller is the runtime's own (`control::custom::EXTERNAL`), built
        // from its table.
        Some(e) => toml::Table::try_from(e)
            .ok()
            .map(|table| (control::custom::EXTERNAL, table)),
        None => config.controller.custom_controller(),
    };
    // Validation refuses a custom kind without a named table.
    let Some((name, table)) = named else {
        return Err(CustomError::Unnamed);
    };
    with(
        name,
        &Setup {
            support,
            supports: config.face.supports,
            dt_s: config.timing.dt_control_s,
            command_limit_v: config.command_limit_v(),
            realtime,
            table: &table,
        },
    )
}

/// Support j's built-in controller (None for open loop and custom).
fn built_in_controller(config: &ValidConfig, support: usize) -> Option<AnyController> {
    let dt = config.timing.dt_control_s;
    // Only the paper's law couples to the previous support's plan.
    let previous = support
        .checked_sub(1)
        .filter(|_| config.cooperation.mode == CooperationMode::Paper)
        .map(|i| config.trajectory(i));
    match config.controller.kind {
        ControllerKind::Nnoc => Some(AnyController::Nnoc(
            Nnoc::new(
                config
                    .controller
                    .nnoc
                    .for_sensor_delay(config.sensor.period_s, config.sensor.latency_s),
                config.cooperation.paper_law(),
                previous,
                dt,
            )
            .on_sensor(SensorTiming::of(
                config.sensor.period_s,
                config.sensor.latency_s,
                dt,
            )),
        )),
        ControllerKind::Pi => Some(AnyController::Pi(Pi::new(config.controller.pi, dt))),
        ControllerKind::TargetStroke => {
            Some(AnyController::TargetStroke(target_stroke(config, support)))
        }
        ControllerKind::OpenLoop | ControllerKind::Custom | ControllerKind::External => None,
    }
}

/// Support j's push to its target stroke: started behind the shearer (or at its plan's start
/// on a single-push schedule), towards the given share of its plan's stroke.
fn target_stroke(config: &ValidConfig, support: usize) -> TargetStroke {
    target_stroke_on(config, support, config.trajectory(support), 0)
}

/// Today's practice on `plan`, the push of pass `pass` (the shearer's order in it decides when
/// the bank starts).
fn target_stroke_on(
    config: &ValidConfig,
    support: usize,
    plan: Trajectory,
    pass: u32,
) -> TargetStroke {
    let params = config.controller.target_stroke_params();
    let n = config.face.supports;
    let (origin_m, stroke_m, plan_start_s) = match plan {
        Trajectory::Push {
            origin_m,
            stroke_m,
            start_s,
            ..
        } => (origin_m, stroke_m, start_s),
        // Validation refuses the practice on a schedule without a push.
        _ => (plan.sample(0.0).position_m, 0.0, 0.0),
    };
    let start_s = match ShearerPlan::from_schedule(&config.schedule) {
        Some(s) => {
            let order = ShearerPlan::order_in_pass(pass, support, n);
            let pass_start = match config.pass_period_s() {
                Some(period) if pass > 0 => f64::from(pass) * period,
                _ => 0.0,
            };
            params.start_s(
                order,
                n,
                pass_start + s.first_start_s,
                s.interval_s(),
                s.speed_mps,
            )
        }
        None => plan_start_s,
    };
    TargetStroke::new(
        params,
        start_s,
        origin_m + params.target_web_fraction * stroke_m,
        [support > 0, support + 1 < n],
        config.timing.dt_control_s,
    )
}

/// The conveyor as a cooperating governor sees it; none outside `governor` mode (validation
/// makes sure that mode has a `[conveyor]`).
pub(crate) fn pan_geometry(config: &ValidConfig) -> Option<PanGeometry> {
    let chain = config
        .conveyor
        .filter(|_| config.cooperation.mode == CooperationMode::Governor)?;
    Some(PanGeometry {
        pan_length_m: chain.pan_length_m,
        free_angle_rad: chain.joint_limit_rad(),
        stop_stiffness_n_m_per_rad: chain.stop_stiffness_n_m_per_rad,
        drag_limit_n: chain
            .rated_connector_load_n
            .zip(chain.drag_share_of_rating)
            .map(|(rated, share)| rated * share),
    })
}

/// The parts of a support that each pass builds afresh on its own plan.
#[derive(Debug, Clone)]
pub(crate) struct Renew {
    governor: control::GovernorParams,
    geometry: Option<PanGeometry>,
    watch: control::SensorWatchParams,
    resolution_m: f64,
    stall: control::StallParams,
    dt_s: f64,
    /// Today's practice is built anew on each pass's push (a face of many shears only).
    practice: Option<ValidConfig>,
}

impl Renew {
    pub(crate) fn of(config: &ValidConfig) -> Self {
        Self {
            governor: config
                .cooperation
                .governor
                .for_sensor(config.sensor.resolution_m()),
            geometry: pan_geometry(config),
            watch: config.controller.sensor_watch,
            resolution_m: config.sensor.resolution_m(),
            stall: config.controller.stall_params(),
            dt_s: config.timing.dt_control_s,
            practice: (config.advance.is_some()
                && config.controller.kind == ControllerKind::TargetStroke)
                .then(|| config.clone()),
        }
    }

    pub(crate) fn governor(&self, plan: Trajectory) -> Governor {
        Governor::new(self.governor, self.geometry, plan, self.dt_s)
    }

    pub(crate) fn watch(&self, plan: Trajectory) -> SensorWatch {
        SensorWatch::new(self.watch, plan, self.resolution_m, self.dt_s)
    }

    pub(crate) fn stall(&self) -> StallWatch {
        StallWatch::new(self.stall, self.dt_s)
    }

    /// Today's practice on pass `pass`'s push (None for a metering controller, which keeps its
    /// state from pass to pass).
    pub(crate) fn practice(
        &self,
        support: usize,
        plan: Trajectory,
        pass: u32,
    ) -> Option<TargetStroke> {
        let config = self.practice.as_ref()?;
        Some(target_stroke_on(config, support, plan, pass))
    }
}

/// Support j's sleep between pushes, where the economy holds rams at rest: a metering controller
/// (today's practice keeps its own state machine awake) on a link without injected losses.
pub(crate) fn sleep_rule(config: &ValidConfig, support: usize) -> Option<SleepRule> {
    config.economy.rest_params()?;
    let metering = matches!(
        config.controller.kind,
        ControllerKind::Nnoc | ControllerKind::Pi
    );
    (metering && config.link_loss(support) == 0.0).then(|| SleepRule {
        band_m: WAKE_BAND_M,
        dt_s: config.timing.dt_control_s,
        bend_limit_rad: config.conveyor.map(|c| 0.5 * c.joint_limit_rad()),
    })
}
