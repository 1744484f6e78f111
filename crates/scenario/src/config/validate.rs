//! [`Config::validate`]: every range checked, the offending field named, before anything runs.
//! One function per part of the config; the full-scale sections are checked in `full_scale`.

use sha2::{Digest, Sha256};

use super::checks::{finite, non_negative, positive};
use super::error::{ConfigError, invalid};
use super::faults::FaultSpec;
use super::schema::{Config, SUPPORTS_CEILING};
use super::sections::{PushProfile, Schedule};
use super::valid::ValidConfig;

impl Config {
    /// Whether the plant has any part the paper's does not (a valve as built, push resistance,
    /// a pan chain, a supply): what the plant calls a full-scale face.
    pub fn is_full_scale(&self) -> bool {
        self.valve.is_some_and(|v| !v.is_ideal())
            || self.resistance.is_some()
            || self.conveyor.is_some()
            || self.supply.is_some()
    }

    /// Check every range; on success the config is frozen with its fingerprint.
    pub fn validate(self) -> Result<ValidConfig, ConfigError> {
        let c = &self;
        check_timing(c)?;
        check_face(c)?;
        check_cylinder(c)?;
        // The full-scale sections before the schedule: a shearer is planned against the chain.
        super::full_scale::check(c)?;
        check_schedule(c)?;
        super::validate_shears::check(c)?;
        check_disturbance(c)?;
        super::validate_controller::check_controller(c)?;
        check_runtime(c)?;
        super::economy::check(&c.economy, c.is_full_scale())?;
        super::hosts::check(&c.hosts, c.face.supports)?;
        super::hosts::check_link(&c.hosts, c.hosts_link.as_ref())?;

        // Where each host keeps its certificates is its own affair: the hosts of one face
        // agree on everything else.
        let canonical = match &self.hosts_link {
            Some(link) => Config {
                hosts_link: Some(super::HostsLink {
                    transport: link.transport,
                    ..Default::default()
                }),
                ..self.clone()
            }
            .to_toml(),
            None => self.to_toml(),
        };
        let digest = Sha256::digest(canonical.as_bytes());
        let mut first = [0u8; 8];
        first.copy_from_slice(&digest[..8]);
        Ok(ValidConfig {
            config: self,
            fingerprint: u64::from_be_bytes(first),
        })
    }
}

/// The control period, substeps and duration.
fn check_timing(c: &Config) -> Result<(), ConfigError> {
    positive("timing.dt_control_s", c.timing.dt_control_s)?;
    if c.timing.dt_control_s > 0.1 {
        return Err(invalid(
            "timing.dt_control_s",
            format!(
                "{} s is not a control period (at most 0.1 s)",
                c.timing.dt_control_s
            ),
        ));
    }
    if c.timing.substeps == 0 || c.timing.substeps > 10_000 {
        return Err(invalid(
            "timing.substeps",
            format!("must be in 1..=10000, got {}", c.timing.substeps),
        ));
    }
    positive("timing.duration_s", c.timing.duration_s)?;
    let ticks = c.timing.duration_s / c.timing.dt_control_s;
    if ticks > 1e10 {
        return Err(invalid(
            "timing.duration_s",
            format!("{ticks:.0} ticks is more than this simulator runs (1e10)"),
        ));
    }
    if ticks.round() < 1.0 {
        return Err(invalid(
            "timing.duration_s",
            "shorter than one control tick",
        ));
    }
    Ok(())
}

/// The face size against the deployment limits.
fn check_face(c: &Config) -> Result<(), ConfigError> {
    if c.face.max_supports == 0 || c.face.max_supports > SUPPORTS_CEILING {
        return Err(invalid(
            "face.max_supports",
            format!(
                "must be in 1..={SUPPORTS_CEILING}, got {}",
                c.face.max_supports
            ),
        ));
    }
    if c.face.supports == 0 {
        return Err(invalid(
            "face.supports",
            "a face needs at least one support (N >= 1)",
        ));
    }
    if c.face.supports > c.face.max_supports {
        return Err(invalid(
            "face.supports",
            format!(
                "N = {} exceeds face.max_supports = {}; raise max_supports (and the deployment's limits) first",
                c.face.supports, c.face.max_supports
            ),
        ));
    }
    Ok(())
}

/// The cylinder, the dead-zone coupling and the sensor.
fn check_cylinder(c: &Config) -> Result<(), ConfigError> {
    let p = &c.cylinder;
    for (f, v) in [
        ("cylinder.piston_area_m2", p.piston_area_m2),
        ("cylinder.annulus_area_m2", p.annulus_area_m2),
        ("cylinder.supply_pressure_pa", p.supply_pressure_pa),
        ("cylinder.cap_volume_m3", p.cap_volume_m3),
        ("cylinder.rod_volume_m3", p.rod_volume_m3),
        ("cylinder.mass_kg", p.mass_kg),
        ("cylinder.bulk_modulus_pa", p.bulk_modulus_pa),
        ("cylinder.valve_gain", p.valve_gain),
        ("cylinder.half_stroke_m", p.half_stroke_m),
        ("cylinder.safe_root_pressure_pa", p.safe_root_pressure_pa),
        ("cylinder.min_chamber_volume_m3", p.min_chamber_volume_m3),
        ("cylinder.relief_pressure_pa", p.relief_pressure_pa),
    ] {
        positive(f, v)?;
    }
    non_negative("cylinder.return_pressure_pa", p.return_pressure_pa)?;
    non_negative(
        "cylinder.viscous_friction_n_s_per_m",
        p.viscous_friction_n_s_per_m,
    )?;
    non_negative("cylinder.leakage_m3_per_s_pa", p.leakage_m3_per_s_pa)?;
    if p.annulus_area_m2 >= p.piston_area_m2 {
        return Err(invalid(
            "cylinder.annulus_area_m2",
            "must be smaller than piston_area_m2 (a single-rod cylinder)",
        ));
    }
    if p.return_pressure_pa >= p.supply_pressure_pa {
        return Err(invalid(
            "cylinder.return_pressure_pa",
            "must be below supply_pressure_pa",
        ));
    }
    if p.relief_pressure_pa < p.supply_pressure_pa {
        return Err(invalid(
            "cylinder.relief_pressure_pa",
            "must be at least supply_pressure_pa",
        ));
    }

    let k = &c.coupling;
    non_negative("coupling.stiffness_n_per_m", k.stiffness_n_per_m)?;
    non_negative("coupling.clearance_m", k.clearance_m)?;
    non_negative("coupling.damping_n_s_per_m", k.damping_n_s_per_m)?;

    non_negative("sensor.noise_sigma_m", c.sensor.noise_sigma_m)?;
    non_negative("sensor.quantum_m", c.sensor.quantum_m)?;
    let dt = c.timing.dt_control_s;
    for (field, value) in [
        ("sensor.period_s", c.sensor.period_s),
        ("sensor.latency_s", c.sensor.latency_s),
    ] {
        non_negative(field, value)?;
        whole_ticks(field, value, dt)?;
    }
    if c.sensor.period_s > 0.0 && c.sensor.period_s < dt {
        return Err(invalid(
            "sensor.period_s",
            format!(
                "{} s is below the control period ({dt} s)",
                c.sensor.period_s
            ),
        ));
    }
    if c.sensor.noise_sigma_m > 0.01 {
        return Err(invalid(
            "sensor.noise_sigma_m",
            format!(
                "{} m of noise is not a position sensor (at most 0.01 m)",
                c.sensor.noise_sigma_m
            ),
        ));
    }
    Ok(())
}

/// Where the rods start and how they are to move.
fn check_schedule(c: &Config) -> Result<(), ConfigError> {
    let p = &c.cylinder;
    finite("start.position_m", c.start.position_m)?;
    if c.start.position_m.abs() > p.half_stroke_m {
        return Err(invalid(
            "start.position_m",
            format!(
                "{} m is beyond the stroke (±{} m)",
                c.start.position_m, p.half_stroke_m
            ),
        ));
    }

    match c.schedule {
        Schedule::Sine {
            amplitude_m,
            omega_rad_s,
            ramp_per_s2,
        } => {
            non_negative("schedule.amplitude_m", amplitude_m)?;
            non_negative("schedule.omega_rad_s", omega_rad_s)?;
            non_negative("schedule.ramp_per_s2", ramp_per_s2)?;
            if c.start.position_m.abs() + amplitude_m > p.half_stroke_m {
                return Err(invalid(
                    "schedule.amplitude_m",
                    format!(
                        "{amplitude_m} m about {} m leaves the stroke (±{} m)",
                        c.start.position_m, p.half_stroke_m
                    ),
                ));
            }
        }
        Schedule::Push {
            stroke_m,
            push_duration_s,
            profile,
            accel_mps2,
            first_start_s,
            interval_s,
            allow_overlap,
            settle_s,
        } => {
            finite("schedule.stroke_m", stroke_m)?;
            let end = c.start.position_m + stroke_m;
            if end.abs() > p.half_stroke_m {
                return Err(invalid(
                    "schedule.stroke_m",
                    format!(
                        "a push of {stroke_m} m from {} m ends at {end} m, beyond the cylinder's travel (±{} m)",
                        c.start.position_m, p.half_stroke_m
                    ),
                ));
            }
            positive("schedule.push_duration_s", push_duration_s)?;
            check_profile(profile, accel_mps2, stroke_m, push_duration_s)?;
            non_negative("schedule.first_start_s", first_start_s)?;
            non_negative("schedule.interval_s", interval_s)?;
            non_negative("schedule.settle_s", settle_s)?;
            if !allow_overlap && c.face.supports > 1 && interval_s < push_duration_s {
                return Err(invalid(
                    "schedule.interval_s",
                    format!(
                        "{interval_s} s between starts overlaps pushes of {push_duration_s} s, and this schedule forbids overlap (allow_overlap = false)"
                    ),
                ));
            }
        }
        Schedule::Shearer { .. } => super::shearer::check(c)?,
    }
    Ok(())
}

/// A push's profile: a trapezoid needs an acceleration that covers the stroke in the time; the
/// smooth push takes none (one given would be silently ignored).
fn check_profile(
    profile: PushProfile,
    accel_mps2: Option<f64>,
    stroke_m: f64,
    duration_s: f64,
) -> Result<(), ConfigError> {
    match (profile, accel_mps2) {
        (PushProfile::Smooth, None) => Ok(()),
        (PushProfile::Smooth, Some(_)) => Err(invalid(
            "schedule.accel_mps2",
            "only a trapezoidal push has an acceleration: set profile = \"trapezoid\" or leave it out",
        )),
        (PushProfile::Trapezoid, None) => Err(invalid(
            "schedule.accel_mps2",
            "a trapezoidal push needs its acceleration, m/s²",
        )),
        (PushProfile::Trapezoid, Some(a)) => {
            positive("schedule.accel_mps2", a)?;
            if control::trajectory::trapezoid_ramp_s(stroke_m, duration_s, a).is_none() {
                let least = 4.0 * stroke_m.abs() / (duration_s * duration_s);
                return Err(invalid(
                    "schedule.accel_mps2",
                    format!(
                        "{a} m/s² cannot push {stroke_m} m in {duration_s} s: it needs at least {least} m/s² (4·|stroke|/duration², a triangle of speed)"
                    ),
                ));
            }
            Ok(())
        }
    }
}

/// The common disturbances and the seeded per-support loads.
fn check_disturbance(c: &Config) -> Result<(), ConfigError> {
    let d = &c.disturbance;
    if !d.common.is_finite() {
        return Err(invalid(
            "disturbance.common",
            "every waveform field must be finite",
        ));
    }
    let r = &d.random_load;
    non_negative("disturbance.random_load.offset_max_n", r.offset_max_n)?;
    non_negative("disturbance.random_load.amplitude_max_n", r.amplitude_max_n)?;
    non_negative("disturbance.random_load.omega_min_rad_s", r.omega_min_rad_s)?;
    non_negative("disturbance.random_load.omega_max_rad_s", r.omega_max_rad_s)?;
    if r.omega_max_rad_s < r.omega_min_rad_s {
        return Err(invalid(
            "disturbance.random_load.omega_max_rad_s",
            "must be >= omega_min_rad_s",
        ));
    }
    Ok(())
}

/// The distributed runtime, the faults and the trace.
fn check_runtime(c: &Config) -> Result<(), ConfigError> {
    let r = &c.runtime;
    if r.liveness_ms == 0 || r.liveness_ms > 600_000 {
        return Err(invalid(
            "runtime.liveness_ms",
            format!("must be in 1..=600000, got {}", r.liveness_ms),
        ));
    }
    if r.spin_us > 10_000 {
        return Err(invalid(
            "runtime.spin_us",
            format!(
                "{} µs of spinning per wait is not a wake-up strategy (at most 10000)",
                r.spin_us
            ),
        ));
    }
    if r.restart_backoff_max_ms < r.restart_backoff_ms {
        return Err(invalid(
            "runtime.restart_backoff_max_ms",
            "must be >= restart_backoff_ms",
        ));
    }
    for (i, f) in c.faults.iter().enumerate() {
        let field = format!("faults[{i}]");
        if f.support() >= c.face.supports {
            return Err(invalid(
                &field,
                format!(
                    "support {} is outside the face (0..{})",
                    f.support(),
                    c.face.supports - 1
                ),
            ));
        }
        match *f {
            FaultSpec::StuckSensor { at_s, .. } => non_negative(&format!("{field}.at_s"), at_s)?,
            FaultSpec::StuckReed { at_s, reed_m, .. } => {
                non_negative(&format!("{field}.at_s"), at_s)?;
                finite(&format!("{field}.reed_m"), reed_m)?;
                if reed_m.abs() > c.cylinder.half_stroke_m {
                    return Err(invalid(
                        &format!("{field}.reed_m"),
                        format!(
                            "{reed_m} m is beyond the stroke (±{} m): no reed there",
                            c.cylinder.half_stroke_m
                        ),
                    ));
                }
            }
            FaultSpec::SensorDropout { at_s, for_s, .. } => {
                non_negative(&format!("{field}.at_s"), at_s)?;
                positive(&format!("{field}.for_s"), for_s)?;
            }
            FaultSpec::LossyLink { support, fraction } => {
                if !(0.0..=1.0).contains(&fraction) {
                    return Err(invalid(
                        &format!("{field}.fraction"),
                        format!("must be in [0, 1], got {fraction}"),
                    ));
                }
                if support + 1 >= c.face.supports {
                    return Err(invalid(
                        &field,
                        format!("support {support} has no neighbour after it to lose estimates to"),
                    ));
                }
            }
        }
    }
    if let Some(t) = c.record.pass_tolerance_m {
        positive("record.pass_tolerance_m", t)?;
    }
    if c.record.every_pass == 0 {
        return Err(invalid(
            "record.every_pass",
            "must be at least 1 (every pass), got 0",
        ));
    }
    if c.record.every == 0 {
        return Err(invalid(
            "record.every",
            "must be >= 1 (1 records every tick)",
        ));
    }
    Ok(())
}

/// A sensor's period or latency is a whole number of control ticks (0 allowed): the sensor is
/// read once per tick, so anything between ticks would be a rounding no one asked for.
fn whole_ticks(field: &str, value_s: f64, dt_s: f64) -> Result<(), ConfigError> {
    let ticks = value_s / dt_s;
    if (ticks - ticks.round()).abs() > 1e-6 {
        return Err(invalid(
            field,
            format!(
                "{value_s} s is not a multiple of the control period ({dt_s} s); use {} s",
                ticks.round().max(1.0) * dt_s
            ),
        ));
    }
    Ok(())
}
