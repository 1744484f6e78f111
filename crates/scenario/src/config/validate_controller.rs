//! The controller section's checks: the PI gains, the NNOC design (against its named tuning)
//! and the cooperation weights.

use control::NnocTuning;

use super::checks::{non_negative, positive};
use super::cooperation::CooperationMode;
use super::error::{ConfigError, invalid};
use super::schema::Config;
use super::sections::{ControllerKind, Schedule, TuningName};

/// The controllers and the cooperation weights.
pub(super) fn check_controller(c: &Config) -> Result<(), ConfigError> {
    validate_nnoc(&c.controller.nnoc)?;
    let pi = &c.controller.pi;
    non_negative("controller.pi.kp_v_per_m", pi.kp_v_per_m)?;
    non_negative("controller.pi.ki_v_per_m_s", pi.ki_v_per_m_s)?;
    positive("controller.pi.command_limit_v", pi.command_limit_v)?;
    if let Some(named) = c.controller.tuning.tuning()
        && named != c.controller.nnoc
    {
        return Err(invalid(
            "controller.tuning",
            format!(
                "the `controller.nnoc` table differs from the named tuning `{}`; set tuning = \"custom\" to use edited gains",
                match c.controller.tuning {
                    TuningName::Paper => "paper",
                    TuningName::Robust => "robust",
                    TuningName::Longwall => "longwall",
                    TuningName::Custom => "custom",
                }
            ),
        ));
    }

    check_valve_for_controller(c)?;
    if c.controller.kind == ControllerKind::TargetStroke {
        check_target_stroke(c)?;
    } else if c.controller.target_stroke.is_some() {
        return Err(invalid(
            "controller.target_stroke",
            "is the target-stroke practice's table; set controller.kind = \"target-stroke\" or leave it out",
        ));
    }
    check_custom(c)?;
    check_external(c)?;
    let stall = c.controller.stall_params();
    positive("controller.stall_watch.window_s", stall.window_s)?;
    positive(
        "controller.stall_watch.min_progress_m",
        stall.min_progress_m,
    )?;
    positive(
        "controller.stall_watch.left_behind_after_s",
        stall.left_behind_after_s,
    )?;
    c.cooperation.check(c.conveyor.is_some())?;
    Ok(())
}

/// A custom controller names itself in its table; its own keys are its own to check (when the
/// binary builds it, before anything runs).
fn check_custom(c: &Config) -> Result<(), ConfigError> {
    match (c.controller.kind, &c.controller.custom) {
        (ControllerKind::Custom, None) => Err(invalid(
            "controller.custom",
            "is missing: controller.kind = \"custom\" needs a [controller.custom] table with the registered `name`",
        )),
        (ControllerKind::Custom, Some(table)) => match table.get("name") {
            Some(toml::Value::String(name)) if name == control::custom::EXTERNAL => Err(invalid(
                "controller.custom.name",
                format!(
                    "`{name}` is longwall's own link to another process: use controller.kind = \"external\""
                ),
            )),
            Some(toml::Value::String(name)) if !name.is_empty() => Ok(()),
            Some(_) => Err(invalid(
                "controller.custom.name",
                "must be a non-empty string",
            )),
            None => Err(invalid(
                "controller.custom.name",
                "is missing: the name the binary registered the controller under",
            )),
        },
        (_, Some(_)) => Err(invalid(
            "controller.custom",
            "is a custom controller's table; set controller.kind = \"custom\" or leave it out",
        )),
        (_, None) => Ok(()),
    }
}

/// An external controller's channel names files and services; its timeouts are positive.
fn check_external(c: &Config) -> Result<(), ConfigError> {
    match (c.controller.kind, &c.controller.external) {
        (ControllerKind::External, None) => Err(invalid(
            "controller.external",
            "is missing: controller.kind = \"external\" needs a [controller.external] table with its `channel`",
        )),
        (ControllerKind::External, Some(e)) => {
            let good = |ch: char| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-';
            if e.channel.is_empty() || e.channel.len() > 44 || !e.channel.chars().all(good) {
                return Err(invalid(
                    "controller.external.channel",
                    format!("`{}`: use 1 to 44 characters from [A-Za-z0-9_-]", e.channel),
                ));
            }
            positive("controller.external.startup_timeout_s", e.startup_timeout_s)?;
            positive("controller.external.answer_timeout_ms", e.answer_timeout_ms)?;
            if e.startup_timeout_s > 3600.0 {
                return Err(invalid(
                    "controller.external.startup_timeout_s",
                    format!("{} s: at most an hour", e.startup_timeout_s),
                ));
            }
            // In lockstep the plant waits `liveness_ms` for a support; the support must give
            // up on its controller before that, or the plant counts it lost instead.
            let liveness_ms = c.runtime.liveness_ms as f64;
            if e.answer_timeout_ms >= liveness_ms {
                return Err(invalid(
                    "controller.external.answer_timeout_ms",
                    format!(
                        "{} ms: must be below runtime.liveness_ms ({liveness_ms} ms), the plant's wait for a support (half of it leaves room)",
                        e.answer_timeout_ms
                    ),
                ));
            }
            Ok(())
        }
        (_, Some(_)) => Err(invalid(
            "controller.external",
            "is an external controller's table; set controller.kind = \"external\" or leave it out",
        )),
        (_, None) => Ok(()),
    }
}

/// A controller that meters (NNOC, PI) needs a valve that meters: an on/off valve only opens
/// fully or closes, so it is refused rather than driven with a modulation nobody defined.
fn check_valve_for_controller(c: &Config) -> Result<(), ConfigError> {
    let on_off = c.valve.is_some_and(|v| v.is_on_off());
    match c.controller.kind {
        ControllerKind::Nnoc | ControllerKind::Pi if on_off => Err(invalid(
            "valve.kind",
            format!(
                "an on/off valve cannot meter, and controller.kind = \"{}\" needs a proportional valve; use valve.kind = \"proportional\", or controller.kind = \"target-stroke\" (today's practice) with the on/off valve",
                if c.controller.kind == ControllerKind::Nnoc {
                    "nnoc"
                } else {
                    "pi"
                }
            ),
        )),
        _ => Ok(()),
    }
}

/// The practice's settings, and the face it needs: a push schedule, and no governor (it
/// cooperates through its interlocks).
fn check_target_stroke(c: &Config) -> Result<(), ConfigError> {
    let p = c.controller.target_stroke_params();
    let field = |f: &str| format!("controller.target_stroke.{f}");
    if p.bank_size == 0 {
        return Err(invalid(
            &field("bank_size"),
            "must be >= 1 (1 pushes singly)",
        ));
    }
    non_negative(&field("start_distance_m"), p.start_distance_m)?;
    positive(&field("target_web_fraction"), p.target_web_fraction)?;
    non_negative(&field("stop_before_m"), p.stop_before_m)?;
    positive(&field("interlock_m"), p.interlock_m)?;
    non_negative(&field("interlock_hysteresis_m"), p.interlock_hysteresis_m)?;
    if p.interlock_hysteresis_m >= p.interlock_m {
        return Err(invalid(
            &field("interlock_hysteresis_m"),
            "must be smaller than interlock_m",
        ));
    }
    positive(&field("timeout_s"), p.timeout_s)?;
    positive(&field("stall_s"), p.stall_s)?;
    non_negative(&field("stall_progress_m"), p.stall_progress_m)?;
    positive(&field("command_v"), p.command_v)?;
    let limit = c.controller.nnoc.command_limit_v;
    if p.command_v > limit {
        return Err(invalid(
            &field("command_v"),
            format!("{} V is beyond the command limit ({limit} V)", p.command_v),
        ));
    }
    let web_m = match c.schedule {
        Schedule::Shearer { web_m, .. } => web_m,
        Schedule::Push { stroke_m, .. } => stroke_m,
        Schedule::Sine { .. } => {
            return Err(invalid(
                "controller.kind",
                "target-stroke pushes to a target: it needs schedule.kind = \"push\" or \"shearer\"",
            ));
        }
    };
    let target = c.start.position_m + p.target_web_fraction * web_m;
    let half = c.cylinder.half_stroke_m;
    if target.abs() > half {
        return Err(invalid(
            &field("target_web_fraction"),
            format!("puts the target stroke at {target:.3} m, beyond the ram's stroke (±{half} m)"),
        ));
    }
    if c.cooperation.mode != CooperationMode::None {
        return Err(invalid(
            "cooperation.mode",
            "target-stroke cooperates through its neighbour interlocks; set cooperation.mode = \"none\"",
        ));
    }
    Ok(())
}

fn validate_nnoc(t: &NnocTuning) -> Result<(), ConfigError> {
    let all_finite = |xs: &[f64]| xs.iter().all(|x| x.is_finite());
    let o = &t.observer;
    if !all_finite(&o.lambda) || o.lambda.iter().any(|&l| l <= 0.0) {
        return Err(invalid(
            "controller.nnoc.observer.lambda",
            "every gain must be positive and finite",
        ));
    }
    if !(o.lipschitz.is_finite() && o.lipschitz > 0.0) {
        return Err(invalid(
            "controller.nnoc.observer.lipschitz",
            "must be positive and finite",
        ));
    }
    if o.input_injection && o.form != control::HosmoForm::LivneLevant {
        return Err(invalid(
            "controller.nnoc.observer.input_injection",
            "needs form = \"livne-levant\"",
        ));
    }
    let n = &t.nndo;
    if !all_finite(&n.centres) {
        return Err(invalid("controller.nnoc.nndo.centres", "must be finite"));
    }
    for (f, v) in [("width", n.width)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(invalid(
                &format!("controller.nnoc.nndo.{f}"),
                "must be positive and finite",
            ));
        }
    }
    for (f, v) in [
        ("learning_rate", n.learning_rate),
        ("leakage_per_s", n.leakage_per_s),
        ("weight_limit", n.weight_limit),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(invalid(
                &format!("controller.nnoc.nndo.{f}"),
                "must be finite and >= 0",
            ));
        }
    }
    let l = &t.law;
    if !all_finite(&l.k) || l.k.iter().any(|&k| k <= 0.0) {
        return Err(invalid(
            "controller.nnoc.law.k",
            "k1, k2, k3 must be positive and finite",
        ));
    }
    if !(l.switching_gain.is_finite() && l.switching_gain >= 0.0) {
        return Err(invalid(
            "controller.nnoc.law.switching_gain",
            "must be finite and >= 0",
        ));
    }
    if !(l.boundary_layer.is_finite() && l.boundary_layer >= 0.0) {
        return Err(invalid(
            "controller.nnoc.law.boundary_layer",
            "must be finite and >= 0",
        ));
    }
    if !(t.nominal_input_gain.is_finite() && t.nominal_input_gain > 0.0) {
        return Err(invalid(
            "controller.nnoc.nominal_input_gain",
            "must be positive and finite",
        ));
    }
    if !(t.command_limit_v.is_finite() && t.command_limit_v > 0.0) {
        return Err(invalid(
            "controller.nnoc.command_limit_v",
            "must be positive and finite",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets;

    fn refused(c: Config) -> String {
        match c.validate() {
            Err(ConfigError::Invalid { field, .. }) => field,
            other => panic!("expected a refusal, got {other:?}"),
        }
    }

    #[test]
    fn the_stall_watch_is_checked_and_its_mode_parsed() {
        let mut c = presets::longwall();
        c.controller.stall_watch = Some(control::StallParams {
            window_s: 0.0,
            ..control::StallParams::default()
        });
        assert_eq!(refused(c), "controller.stall_watch.window_s");
        let mut c = presets::longwall();
        c.controller.stall_watch = Some(control::StallParams {
            min_progress_m: f64::NAN,
            ..control::StallParams::default()
        });
        assert_eq!(refused(c), "controller.stall_watch.min_progress_m");
        let mut c = presets::longwall();
        c.controller.stall_watch = Some(control::StallParams {
            left_behind_after_s: -1.0,
            ..control::StallParams::default()
        });
        assert_eq!(refused(c), "controller.stall_watch.left_behind_after_s");
        let mut c = presets::longwall();
        c.cooperation.governor.drag_hold_at = 0.5;
        assert_eq!(refused(c), "cooperation.governor.drag_hold_at");
        let stop = "[controller.stall_watch]\non_stall = \"stop\"\n";
        let text = format!("{}\n{stop}", presets::longwall().to_toml());
        let parsed = Config::from_toml(&text).expect("on_stall parses");
        assert_eq!(
            parsed.controller.stall_params().on_stall,
            control::OnStall::Stop
        );
        let bad = format!(
            "{}\n[controller.stall_watch]\non_stall = \"wait\"\n",
            presets::longwall().to_toml()
        );
        assert!(
            Config::from_toml(&bad).is_err(),
            "an unknown on_stall is refused"
        );
    }
}

/// The custom and external controllers' tables.
#[cfg(test)]
mod custom_and_external {
    use super::super::error::ConfigError;
    use super::super::schema::Config;
    use crate::presets;

    fn refused(config: Config) -> (String, String) {
        match config.validate() {
            Err(ConfigError::Invalid { field, message }) => (field, message),
            other => panic!("expected a refusal naming a field, got {other:?}"),
        }
    }

    fn custom(table: Option<&str>) -> Config {
        let mut c = presets::paper_rig();
        c.controller.kind = super::super::sections::ControllerKind::Custom;
        c.controller.custom = table.map(|t| t.parse().expect("table"));
        c
    }

    #[test]
    fn a_custom_controller_needs_its_named_table_and_nothing_else_may_carry_one() {
        assert_eq!(refused(custom(None)).0, "controller.custom");
        assert_eq!(
            refused(custom(Some("gain = 1.0"))).0,
            "controller.custom.name"
        );
        assert_eq!(
            refused(custom(Some("name = 3"))).0,
            "controller.custom.name"
        );
        assert_eq!(
            refused(custom(Some("name = \"\""))).0,
            "controller.custom.name"
        );
        let mut pi_with_table = custom(Some("name = \"pid\""));
        pi_with_table.controller.kind = super::super::sections::ControllerKind::Pi;
        let (field, message) = refused(pi_with_table);
        assert_eq!(field, "controller.custom");
        assert!(message.contains("kind = \"custom\""), "{message}");
    }

    #[test]
    fn a_custom_controller_s_own_keys_survive_printing_and_enter_the_fingerprint() {
        let c = custom(Some("name = \"pid\"\nkp = 800.0\n[inner]\nk = [1, 2]"));
        let v = c.clone().validate().expect("valid");
        let (name, own) = v.controller.custom_controller().expect("named");
        assert_eq!(name, "pid");
        assert!(own.get("name").is_none() && own.get("kp").is_some() && own.get("inner").is_some());
        let printed = v.to_toml();
        let back: Config = toml::from_str(&printed).expect("parses");
        assert_eq!(
            back.validate().expect("valid").fingerprint(),
            v.fingerprint()
        );
        let other = custom(Some("name = \"pid\"\nkp = 801.0\n[inner]\nk = [1, 2]"))
            .validate()
            .expect("valid");
        assert_ne!(other.fingerprint(), v.fingerprint());
    }

    fn external(channel: &str, answer_ms: f64) -> Config {
        let mut c = presets::paper_rig();
        c.controller.kind = super::super::sections::ControllerKind::External;
        c.controller.external = Some(super::super::sections::ExternalController {
            channel: channel.to_owned(),
            startup_timeout_s: 10.0,
            answer_timeout_ms: answer_ms,
        });
        c
    }

    #[test]
    fn an_external_controller_needs_a_channel_that_can_name_files_and_positive_timeouts() {
        external("pi", 500.0).validate().expect("valid");
        let mut none = external("pi", 500.0);
        none.controller.external = None;
        assert_eq!(refused(none).0, "controller.external");
        for bad in ["", "a/b", "über", &"x".repeat(45)] {
            assert_eq!(
                refused(external(bad, 500.0)).0,
                "controller.external.channel",
                "{bad}"
            );
        }
        assert_eq!(
            refused(external("pi", 0.0)).0,
            "controller.external.answer_timeout_ms"
        );
        let (field, message) = refused(external("pi", 1000.0));
        assert_eq!(field, "controller.external.answer_timeout_ms");
        assert!(message.contains("runtime.liveness_ms"), "{message}");
        let mut long = external("pi", 500.0);
        if let Some(e) = long.controller.external.as_mut() {
            e.startup_timeout_s = 1e9;
        }
        assert_eq!(refused(long).0, "controller.external.startup_timeout_s");
        let mut nnoc = external("pi", 500.0);
        nnoc.controller.kind = super::super::sections::ControllerKind::Nnoc;
        assert_eq!(refused(nnoc).0, "controller.external");
    }
}
