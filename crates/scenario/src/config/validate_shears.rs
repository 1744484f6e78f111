//! The ranges of `[advance]` and `[alignment]` (module `shears`), and what they need of the rest
//! of the config: a shearer, passes > 0, an advance between passes, a ram long enough for the
//! corrections.

use super::checks::{non_negative, positive};
use super::error::{ConfigError, invalid};
use super::schema::Config;
use super::shearer::ShearerPlan;

/// The most passes a run may cut: the floor field holds passes × supports shortfalls (at
/// 1 024 supports, 80 MB), and ten thousand shears are years of a face.
pub const MAX_PASSES: u32 = 10_000;

/// The ranges of `[advance]` and `[alignment]`, and what they need of the rest.
pub(super) fn check(c: &Config) -> Result<(), ConfigError> {
    let plan = ShearerPlan::from_schedule(&c.schedule);
    if let Some(a) = &c.alignment
        && plan.is_none()
    {
        return Err(invalid(
            "alignment.mode",
            format!(
                "\"{}\" aligns a face from shear to shear: it needs schedule.kind = \"shearer\"",
                a.mode.as_str()
            ),
        ));
    }
    let Some(plan) = plan else {
        return match &c.advance {
            Some(_) => Err(invalid(
                "advance",
                "a shield advances behind the shearer: it needs schedule.kind = \"shearer\"",
            )),
            None => Ok(()),
        };
    };
    if plan.passes == 0 {
        return Err(invalid(
            "schedule.passes",
            "a run cuts at least one pass, got 0",
        ));
    }
    if plan.passes > MAX_PASSES {
        return Err(invalid(
            "schedule.passes",
            format!(
                "at most {MAX_PASSES} passes (the floor is drawn for every pass before the run), got {}",
                plan.passes
            ),
        ));
    }
    let Some(a) = &c.advance else {
        if plan.passes > 1 {
            return Err(invalid(
                "schedule.passes",
                format!(
                    "{} passes need the shields to advance between them: add an [advance] section",
                    plan.passes
                ),
            ));
        }
        if c.alignment.is_some() {
            return Err(invalid(
                "alignment.mode",
                "alignment corrects the next pass: it needs an [advance] section",
            ));
        }
        return Ok(());
    };
    if c.runtime.checkpoint_every_ticks == 0 {
        return Err(invalid(
            "runtime.checkpoint_every_ticks",
            "a support restarted in the shears needs its checkpoint to know its pass and its shield's base: 0 (never) is refused with [advance]",
        ));
    }
    positive("advance.shield_mass_kg", a.shield_mass_kg)?;
    positive("advance.floor_friction", a.floor_friction)?;
    non_negative("advance.start_after_s", a.start_after_s)?;
    non_negative("advance.lower_s", a.lower_s)?;
    non_negative("advance.set_s", a.set_s)?;
    positive("advance.closed_band_m", a.closed_band_m)?;
    positive("advance.no_progress_s", a.no_progress_s)?;
    positive("advance.allowance_s", a.allowance_s)?;
    let f = &a.floor;
    if !f.shortfall_mean_m.is_finite() {
        return Err(invalid(
            "advance.floor.shortfall_mean_m",
            format!("must be finite, got {}", f.shortfall_mean_m),
        ));
    }
    non_negative("advance.floor.shortfall_sigma_m", f.shortfall_sigma_m)?;
    positive("advance.floor.correlation_length_m", f.correlation_length_m)?;
    if !(f.pass_correlation >= 0.0 && f.pass_correlation < 1.0) {
        return Err(invalid(
            "advance.floor.pass_correlation",
            format!("must be in [0, 1), got {}", f.pass_correlation),
        ));
    }
    let n = c.face.supports;
    for (i, z) in f.zones.iter().enumerate() {
        let [from, to] = z.supports;
        if from > to || to >= n {
            return Err(invalid(
                &format!("advance.floor.zones[{i}].supports"),
                format!("[{from}, {to}] is not a range of supports 0..={}", n - 1),
            ));
        }
        non_negative(
            &format!("advance.floor.zones[{i}].shortfall_m"),
            z.shortfall_m,
        )?;
    }
    if let Some(al) = &c.alignment {
        if !(al.gain > 0.0 && al.gain <= 1.0) {
            return Err(invalid(
                "alignment.gain",
                format!("must be in (0, 1], got {}", al.gain),
            ));
        }
        non_negative("alignment.max_correction_m", al.max_correction_m)?;
        non_negative("alignment.ins_noise_sigma_m", al.ins_noise_sigma_m)?;
        non_negative("alignment.ins_drift_m_per_100m", al.ins_drift_m_per_100m)?;
        let top = c.start.position_m + plan.web_m + al.max_correction_m + f.max_soft_m();
        if top > c.cylinder.half_stroke_m {
            return Err(invalid(
                "alignment.max_correction_m",
                format!(
                    "a web of {} m from {} m with a correction of {} m (and {} m of soft floor) reaches {top:.3} m, beyond the ram's travel (±{} m)",
                    plan.web_m,
                    c.start.position_m,
                    al.max_correction_m,
                    f.max_soft_m(),
                    c.cylinder.half_stroke_m
                ),
            ));
        }
    }
    if plan.passes > 1 && c.cooperation.mode == super::cooperation::CooperationMode::Paper {
        return Err(invalid(
            "cooperation.mode",
            "the paper's law couples to the previous support's single push: use \"governor\" or \"none\" over many passes",
        ));
    }
    if c.controller.kind == super::sections::ControllerKind::OpenLoop {
        return Err(invalid(
            "controller.kind",
            "an open-loop table cannot advance a shield: choose a controller with [advance]",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::sections::Schedule;
    use crate::config::shears::{
        AdvanceConfig, AlignmentConfig, AlignmentMode, FloorKind, FloorZone,
    };
    use crate::presets;

    fn refused(config: Config) -> (String, String) {
        match config.validate() {
            Err(ConfigError::Invalid { field, message }) => (field, message),
            other => panic!("expected a refusal naming a field, got {other:?}"),
        }
    }

    fn shears(passes: u32) -> Config {
        let mut c = presets::longwall();
        if let Schedule::Shearer { passes: p, .. } = &mut c.schedule {
            *p = passes;
        }
        c.advance = Some(AdvanceConfig::default());
        c
    }

    #[test]
    fn many_passes_validate_with_an_advance() {
        let v = shears(3).validate().expect("valid");
        assert_eq!(v.passes(), 3);
        let period = v.pass_period_s().expect("a shearer");
        assert_eq!(v.pass_at(0.0), 0);
        assert_eq!(v.pass_at(period + 1.0), 1);
        assert_eq!(v.pass_at(10.0 * period), 2, "the last pass runs on");
    }

    /// Every bad input of the shears is refused by the field that is wrong.
    #[test]
    fn bad_shears_are_refused_naming_the_field() {
        assert_eq!(refused(shears(0)).0, "schedule.passes");
        let mut c = shears(2);
        c.advance = None;
        let (field, message) = refused(c);
        assert_eq!(field, "schedule.passes");
        assert!(message.contains("[advance]"), "{message}");

        let mut c = shears(2);
        if let Some(a) = &mut c.advance {
            a.floor.correlation_length_m = -5.0;
        }
        assert_eq!(refused(c).0, "advance.floor.correlation_length_m");

        let mut c = shears(2);
        if let Some(a) = &mut c.advance {
            a.floor.zones.push(FloorZone {
                supports: [140, 200],
                kind: FloorKind::Soft,
                shortfall_m: 0.01,
            });
        }
        assert_eq!(refused(c).0, "advance.floor.zones[0].supports");

        for (field, set) in [
            (
                "advance.shield_mass_kg",
                (|a: &mut AdvanceConfig| a.shield_mass_kg = 0.0) as fn(&mut AdvanceConfig),
            ),
            ("advance.floor_friction", |a| a.floor_friction = f64::NAN),
            ("advance.floor.pass_correlation", |a| {
                a.floor.pass_correlation = 1.0
            }),
        ] {
            let mut c = shears(2);
            if let Some(a) = &mut c.advance {
                set(a);
            }
            assert_eq!(refused(c).0, field);
        }

        // An alignment mode on a preset without a shearer.
        let mut c = presets::paper_rig();
        c.alignment = Some(AlignmentConfig {
            mode: AlignmentMode::Offsets,
            ..AlignmentConfig::default()
        });
        let (field, message) = refused(c);
        assert_eq!(field, "alignment.mode");
        assert!(message.contains("shearer"), "{message}");

        let mut c = shears(2);
        c.alignment = Some(AlignmentConfig {
            gain: 0.0,
            ..AlignmentConfig::default()
        });
        assert_eq!(refused(c).0, "alignment.gain");

        assert_eq!(refused(shears(MAX_PASSES + 1)).0, "schedule.passes");
        let mut c = shears(2);
        c.runtime.checkpoint_every_ticks = 0;
        assert_eq!(refused(c).0, "runtime.checkpoint_every_ticks");
        // The paper's plant cannot take shields: its shearer is refused before the advance.
        let mut c = shears(2);
        (c.valve, c.resistance, c.conveyor, c.supply) = (None, None, None, None);
        assert_eq!(refused(c).0, "schedule.kind");
    }

    /// `record.every_pass` thins the trace to every K-th pass and the last; 0 is refused.
    #[test]
    fn the_trace_can_be_thinned_per_pass() {
        let mut c = shears(6);
        c.record.every = 1;
        c.record.every_pass = 2;
        let v = c.clone().validate().expect("valid");
        let period = v.pass_period_s().expect("a shearer");
        let tick_in = |pass: f64| ((pass + 0.5) * period / v.timing.dt_control_s) as u64;
        let rule = v.trace_rule();
        let kept: Vec<bool> = (0..6)
            .map(|p| rule.records(tick_in(f64::from(p))))
            .collect();
        assert_eq!(kept, [true, false, true, false, true, true], "and the last");
        c.record.every_pass = 0;
        assert_eq!(refused(c).0, "record.every_pass");
    }

    /// The bound under `offsets` is stated only there; it takes a soft zone's shortfall in
    /// whole at full gain and twice at half gain, and an on/off valve's run-on in its closing
    /// delay as the spread of its pushes.
    #[test]
    fn offsets_state_a_bound_from_the_floor_the_unit_and_the_valve() {
        let with = |mode: AlignmentMode, gain: f64, soft_m: f64, c: &mut Config| {
            c.alignment = Some(AlignmentConfig {
                mode,
                gain,
                ..AlignmentConfig::default()
            });
            let floor = &mut c.advance.as_mut().expect("an advance").floor;
            floor.zones = vec![FloorZone {
                supports: [2, 4],
                kind: FloorKind::Soft,
                shortfall_m: soft_m,
            }];
            c.clone().validate().expect("valid").offsets_bound_m()
        };
        let mut c = shears(3);
        assert_eq!(with(AlignmentMode::None, 1.0, 0.005, &mut c), None);
        assert_eq!(with(AlignmentMode::Neighbours, 1.0, 0.005, &mut c), None);
        let bound = |gain: f64, soft_m: f64, c: &mut Config| {
            with(AlignmentMode::Offsets, gain, soft_m, c).expect("stated")
        };
        let step = bound(1.0, 0.015, &mut c) - bound(1.0, 0.005, &mut c);
        assert!((step - 0.010).abs() < 1e-12, "{step}");
        let step = bound(0.5, 0.015, &mut c) - bound(0.5, 0.005, &mut c);
        assert!((step - 0.020).abs() < 1e-12, "{step}");

        // The installed on/off valve: 2.5 L/s into the 114.5 cm² annulus for 0.1 s is 21.8 mm.
        let mut installed = presets::longwall_installed();
        installed.advance = Some(AdvanceConfig::default());
        let spread = installed.clone().validate().expect("valid").push_spread_m();
        assert!((spread - 0.02184).abs() < 1e-4, "{spread}");
        let proportional = c.clone().validate().expect("valid").push_spread_m();
        assert!(proportional < 0.005, "{proportional}");
        let gap = bound(1.0, 0.005, &mut installed) - bound(1.0, 0.005, &mut c);
        assert!((gap - (spread - proportional)).abs() < 1e-12, "{gap}");
    }
}
