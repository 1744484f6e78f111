//! What every preset shares: the base config and the defaults the named presets start from.

use control::{NnocTuning, PiTuning};
use hydraulics::{CouplingParams, CylinderDisturbance, CylinderParams, SensorModel};

use crate::config::{
    Config, ControllerConfig, ControllerKind, CooperationConfig, CooperationMode,
    DisturbanceConfig, FaceConfig, RandomLoad, Record, Schedule, ShearerPlan, Start, StartKind,
    Timing, TuningName,
};

/// The paper's law with the default weights (justified in docs/results.md, "Cooperation").
pub fn paper_cooperation() -> CooperationConfig {
    CooperationConfig {
        mode: CooperationMode::Paper,
        beta: 0.1,
        gamma: 0.1,
        blend_s: 0.05,
        governor: control::GovernorParams::default(),
    }
}

/// How long a schedule needs for N supports: up to the end of the last push plus the settle
/// time, or 40 s for the sine (PI's worst error appears near t = 23.5 s).
pub fn natural_duration_s(schedule: &Schedule, supports: usize) -> f64 {
    match *schedule {
        Schedule::Sine { .. } => 40.0,
        Schedule::Push {
            push_duration_s,
            first_start_s,
            interval_s,
            settle_s,
            ..
        } => {
            first_start_s
                + supports.saturating_sub(1) as f64 * interval_s
                + push_duration_s
                + settle_s
        }
        Schedule::Shearer { .. } => ShearerPlan::from_schedule(schedule)
            .map_or(0.0, |plan| plan.natural_duration_s(supports)),
    }
}

pub(crate) fn base(preset: &str, supports: usize, schedule: Schedule) -> Config {
    Config {
        preset: preset.to_owned(),
        seed: 1,
        timing: Timing {
            dt_control_s: 1e-3,
            substeps: 10,
            duration_s: natural_duration_s(&schedule, supports),
        },
        face: FaceConfig {
            supports,
            max_supports: 1024,
        },
        schedule,
        start: Start {
            kind: StartKind::Balanced,
            position_m: 0.0,
        },
        cylinder: CylinderParams::default(),
        coupling: CouplingParams::default(),
        sensor: SensorModel::default(),
        disturbance: DisturbanceConfig {
            common: CylinderDisturbance::default(),
            random_load: RandomLoad::default(),
        },
        controller: ControllerConfig {
            kind: ControllerKind::Nnoc,
            tuning: TuningName::Robust,
            nnoc: NnocTuning::robust(),
            pi: PiTuning::default(),
            sensor_watch: control::SensorWatchParams::default(),
            target_stroke: None,
            stall_watch: None,
            custom: None,
            external: None,
        },
        cooperation: paper_cooperation(),
        record: Record {
            every: 1,
            every_pass: 1,
            pass_tolerance_m: None,
        },
        runtime: crate::config::RuntimeConfig::default(),
        economy: crate::config::EconomyConfig::default(),
        valve: None,
        resistance: None,
        conveyor: None,
        supply: None,
        advance: None,
        alignment: None,
        overrides: Vec::new(),
        faults: Vec::new(),
        hosts: Vec::new(),
        hosts_link: None,
    }
}
