//! Validation: every bad input named by its field, nothing started.

use super::*;
use crate::presets;
use control::Trajectory;

fn refused(config: Config) -> (String, String) {
    match config.validate() {
        Err(ConfigError::Invalid { field, message }) => (field, message),
        other => panic!("expected a refusal naming a field, got {other:?}"),
    }
}

#[test]
fn the_longwall_preset_validates() {
    let v = presets::longwall().validate().expect("valid");
    assert_eq!(v.face.supports, 150);
}

#[test]
fn an_override_beyond_the_face_is_refused_by_its_range() {
    let mut c = presets::longwall();
    c.overrides.push(Override {
        supports: [500, 500],
        push_resistance_scale: None,
        extra_resistance_n: None,
        supply_pressure_scale: Some(0.5),
        leakage_scale: None,
        valve_gain_scale: None,
        mass_scale: None,
    });
    let (field, message) = refused(c);
    assert_eq!(field, "overrides[0].supports");
    assert!(
        message.contains("500") && message.contains("0..=149"),
        "{message}"
    );
}

#[test]
fn an_unknown_override_field_is_named() {
    let mut text = presets::longwall().to_toml();
    text.push_str("\n[[overrides]]\nsupports = [3, 4]\nsupply_presure_scale = 0.5\n");
    match Config::from_toml(&text) {
        Err(ConfigError::Parse(message)) => {
            assert!(message.contains("supply_presure_scale"), "{message}");
            assert!(
                message.contains("supply_pressure_scale"),
                "lists the known fields: {message}"
            );
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
    // The same table spelled right parses, and is printed back.
    let text = text.replace("supply_presure_scale", "supply_pressure_scale");
    let c = Config::from_toml(&text).expect("parses");
    assert_eq!(c.overrides.len(), 1);
    assert!(c.to_toml().contains("[[overrides]]"));
}

#[test]
fn a_negative_coulomb_level_is_refused() {
    let mut c = presets::longwall();
    if let Some(r) = &mut c.resistance {
        r.coulomb_n = -1.0;
    }
    let (field, message) = refused(c);
    assert_eq!(field, "resistance.coulomb_n");
    assert!(message.contains("-1"), "{message}");
}

#[test]
fn a_connector_without_articulation_is_refused() {
    let mut c = presets::longwall();
    if let Some(k) = &mut c.conveyor {
        k.joint_limit_deg = 0.0;
    }
    assert_eq!(refused(c).0, "conveyor.joint_limit_deg");
}

#[test]
fn a_negative_or_non_finite_connector_rating_is_refused() {
    for rated in [-1.0, f64::NAN, f64::INFINITY] {
        let mut c = presets::longwall();
        if let Some(k) = &mut c.conveyor {
            k.rated_connector_load_n = Some(rated);
        }
        let (field, message) = refused(c);
        assert_eq!(field, "conveyor.rated_connector_load_n", "{rated}");
        assert!(message.contains(&rated.to_string()), "{message}");
    }
    // Older configs have no rating: they still parse, and run without the count.
    let mut c = presets::longwall();
    if let Some(k) = &mut c.conveyor {
        k.rated_connector_load_n = None;
        k.drag_share_of_rating = None;
    }
    let text = c.clone().validate().expect("valid").to_toml();
    assert!(!text.contains("rated_connector_load_n"), "{text}");
    assert_eq!(Config::from_toml(&text).expect("parses"), c);
}

#[test]
fn a_shearer_that_does_not_move_is_refused() {
    for speed in [0.0, -10.0, f64::NAN] {
        let mut c = presets::longwall();
        if let Schedule::Shearer {
            shearer_speed_m_per_min,
            ..
        } = &mut c.schedule
        {
            *shearer_speed_m_per_min = speed;
        }
        assert_eq!(refused(c).0, "schedule.shearer_speed_m_per_min", "{speed}");
    }
}

/// The plan itself may use 70 % of a connector's free angle: a 0.8 m web over 10 pans bends
/// the chain by ≈ 1.7°, and the refusal says how long a snake would do.
#[test]
fn a_snake_too_short_for_the_pans_is_refused() {
    let mut c = presets::longwall();
    if let Schedule::Shearer { snake_length_m, .. } = &mut c.schedule {
        *snake_length_m = 17.5;
    }
    let (field, message) = refused(c);
    assert_eq!(field, "schedule.snake_length_m");
    assert!(
        message.contains("at least 2") || message.contains("at least 3"),
        "{message}"
    );
    let plan = ShearerPlan::from_schedule(&presets::longwall().schedule).expect("shearer");
    let worst = plan.worst_bend_rad().to_degrees();
    // W·L·7.5/S² for the preset's 35 m snake: 0.49°.
    assert!(
        (worst - 0.8 * 1.75 * 7.5 / 35.0f64.powi(2) * 57.2958).abs() < 0.03,
        "{worst}"
    );
}

#[test]
fn later_overrides_win_and_scale_the_face_wide_values() {
    let mut c = presets::longwall();
    let base = Override {
        supports: [2, 6],
        push_resistance_scale: Some(2.0),
        extra_resistance_n: None,
        supply_pressure_scale: Some(0.5),
        leakage_scale: None,
        valve_gain_scale: None,
        mass_scale: Some(1.5),
    };
    c.overrides = vec![
        base,
        Override {
            supports: [4, 4],
            supply_pressure_scale: Some(0.3),
            push_resistance_scale: None,
            mass_scale: None,
            ..base
        },
    ];
    let v = c.validate().expect("valid");
    let d = v.differences(4);
    assert_eq!(
        (
            d.push_resistance_scale,
            d.supply_pressure_scale,
            d.mass_scale
        ),
        (2.0, 0.3, 1.5)
    );
    assert_eq!(v.differences(7), SupportDifferences::default());
    let p = v.cylinder_params(4);
    assert!((p.supply_pressure_pa - 0.3 * 31.5e6).abs() < 1e-6);
    assert_eq!(v.cylinder_params(0), v.cylinder.as_mounted());
    let parts = v.plant_parts();
    assert_eq!(parts.resistance[3].coulomb_n, 2.0 * 100e3);
    assert_eq!(parts.resistance[8].coulomb_n, 100e3);
}

#[test]
fn hard_spots_and_override_fields_are_checked() {
    let mut c = presets::longwall();
    if let Some(r) = &mut c.resistance {
        r.hard_spots.push(hydraulics::HardSpot {
            supports: [10, 200],
            travel_m: [0.0, 0.2],
            ramp_m: 0.05,
            extra_n: 1e5,
        });
    }
    assert_eq!(refused(c).0, "resistance.hard_spots[0].supports");
    let mut c = presets::longwall();
    c.resistance = None;
    c.overrides.push(Override {
        supports: [1, 2],
        push_resistance_scale: None,
        extra_resistance_n: Some(5e4),
        supply_pressure_scale: None,
        leakage_scale: None,
        valve_gain_scale: None,
        mass_scale: None,
    });
    assert_eq!(refused(c).0, "overrides[0].extra_resistance_n");
}

#[test]
fn a_stop_too_stiff_for_the_substep_is_refused() {
    let mut c = presets::longwall();
    if let Some(k) = &mut c.conveyor {
        k.stop_stiffness_n_m_per_rad = 1e12;
    }
    assert_eq!(refused(c).0, "conveyor.stop_stiffness_n_m_per_rad");
}

/// The paper presets print exactly their deploy files: the new sections stay out.
#[test]
fn the_paper_presets_print_as_before() {
    for (name, file) in [
        (
            "paper-sine",
            include_str!("../../../../deploy/presets/paper-sine.toml"),
        ),
        (
            "paper-rig",
            include_str!("../../../../deploy/presets/paper-rig.toml"),
        ),
        (
            "paper-rig-hw",
            include_str!("../../../../deploy/presets/paper-rig-hw.toml"),
        ),
        ("face", include_str!("../../../../deploy/presets/face.toml")),
    ] {
        let c = presets::by_name(name).expect("preset");
        assert_eq!(c.validate().expect("valid").to_toml(), file, "{name}");
    }
}

/// Switching the controller moves the governor's lead band with it, both ways: PI's band lies
/// above PI's healthy lag (2.8 mm on the preset), NNOC's is the default.
#[test]
fn the_governor_lead_band_follows_the_controller() {
    let mut config = presets::longwall();
    let nnoc = config.cooperation.governor;
    config.set_controller(ControllerKind::Pi);
    let pi = config.cooperation.governor;
    assert_eq!(config.controller.kind, ControllerKind::Pi);
    assert!(
        pi.lead_slow_m > 0.0028 && pi.lead_hold_m > pi.lead_slow_m,
        "{pi:?}"
    );
    assert!(config.clone().validate().is_ok());
    config.set_controller(ControllerKind::Nnoc);
    assert_eq!(config.cooperation.governor, nnoc);
}

/// `paper-rig` with its push made trapezoidal at `accel` (None: the profile alone).
fn rig_trapezoid(accel: Option<f64>) -> Config {
    let mut c = presets::paper_rig();
    if let Schedule::Push {
        profile,
        accel_mps2,
        ..
    } = &mut c.schedule
    {
        *profile = PushProfile::Trapezoid;
        *accel_mps2 = accel;
    }
    c
}

#[test]
fn a_trapezoidal_push_parses_and_plans_a_constant_speed() {
    let text = presets::paper_rig().to_toml().replace(
        "push_duration_s = 4.0\n",
        "push_duration_s = 4.0\nprofile = \"trapezoid\"\naccel_mps2 = 0.1\n",
    );
    let c = Config::from_toml(&text).expect("parses");
    assert_eq!(c, rig_trapezoid(Some(0.1)));
    let printed = c.to_toml();
    assert!(
        printed.contains("profile = \"trapezoid\"") && printed.contains("accel_mps2 = 0.1"),
        "{printed}"
    );
    let v = c.validate().expect("valid");
    assert_ne!(
        v.fingerprint(),
        presets::paper_rig()
            .validate()
            .expect("valid")
            .fingerprint()
    );
    // Support 1 starts 1 s after support 0; mid-push both cruise at 100 mm / (4 s − ramp).
    let traj = v.trajectory(1);
    let Trajectory::Trapezoid {
        start_s, ramp_s, ..
    } = traj
    else {
        panic!("a trapezoid: {traj:?}");
    };
    assert_eq!(start_s, 2.0);
    assert!((traj.sample(4.0).velocity_mps - 0.1 / (4.0 - ramp_s)).abs() < 1e-15);
    assert_eq!(traj.sample(6.0).position_m, 0.1);
}

#[test]
fn a_bad_trapezoid_is_refused_by_its_acceleration() {
    for bad in [-0.1, 0.0, f64::NAN] {
        let (field, message) = refused(rig_trapezoid(Some(bad)));
        assert_eq!(field, "schedule.accel_mps2", "{bad}");
        assert!(message.contains("positive"), "{message}");
    }
    // 100 mm in 4 s needs 4·0.1/16 = 0.025 m/s² at least.
    let (field, message) = refused(rig_trapezoid(Some(0.02)));
    assert_eq!(field, "schedule.accel_mps2");
    assert!(message.contains("0.025"), "{message}");
    assert!(
        rig_trapezoid(Some(0.025)).validate().is_ok(),
        "the triangle"
    );
    assert_eq!(refused(rig_trapezoid(None)).0, "schedule.accel_mps2");
    // An acceleration on a smooth push would be ignored: refused instead.
    let mut c = rig_trapezoid(Some(0.1));
    if let Schedule::Push { profile, .. } = &mut c.schedule {
        *profile = PushProfile::Smooth;
    }
    assert_eq!(refused(c).0, "schedule.accel_mps2");
    // An unknown profile is a parse error naming the known ones.
    let text = presets::paper_rig().to_toml().replace(
        "push_duration_s = 4.0\n",
        "push_duration_s = 4.0\nprofile = \"ramp\"\n",
    );
    match Config::from_toml(&text) {
        Err(ConfigError::Parse(message)) => {
            assert!(message.contains("trapezoid"), "{message}");
        }
        other => panic!("expected a parse error, got {other:?}"),
    }
}

/// The face as installed: its valves, sensors and practice refuse what cannot be built, each
/// naming its field.
#[test]
fn the_face_as_installed_refuses_bad_input_naming_the_field() {
    let installed = presets::longwall_installed;
    installed()
        .validate()
        .expect("the installed preset is valid");

    let mut c = installed();
    if let Some(v) = &mut c.valve {
        v.opening_delay_s = -0.01;
    }
    assert_eq!(refused(c).0, "valve.opening_delay_s");
    let mut c = installed();
    if let Some(v) = &mut c.valve {
        v.closing_delay_s = f64::NAN;
    }
    assert_eq!(refused(c).0, "valve.closing_delay_s");

    let mut c = installed();
    c.sensor.period_s = 0.0005;
    let (field, message) = refused(c);
    assert_eq!(field, "sensor.period_s");
    assert!(message.contains("multiple"), "{message}");
    let mut c = installed();
    c.sensor.period_s = 0.0255;
    assert_eq!(refused(c).0, "sensor.period_s");
    let mut c = installed();
    c.sensor.latency_s = -0.001;
    assert_eq!(refused(c).0, "sensor.latency_s");

    // NNOC and PI meter: an on/off valve cannot serve them.
    for kind in [ControllerKind::Nnoc, ControllerKind::Pi] {
        let mut c = installed();
        c.controller.kind = kind;
        c.controller.target_stroke = None;
        c.cooperation.mode = CooperationMode::Governor;
        let (field, message) = refused(c);
        assert_eq!(field, "valve.kind", "{kind:?}");
        assert!(message.contains("cannot meter"), "{message}");
    }

    let mut c = installed();
    if let Some(t) = &mut c.controller.target_stroke {
        t.target_web_fraction = 1.2; // −0.4 + 0.96 m: beyond the ±0.48 m stroke
    }
    let (field, message) = refused(c);
    assert_eq!(field, "controller.target_stroke.target_web_fraction");
    assert!(message.contains("beyond the ram's stroke"), "{message}");

    let mut c = installed();
    c.cooperation.mode = CooperationMode::Governor;
    assert_eq!(refused(c).0, "cooperation.mode");
    let mut c = installed();
    if let Some(t) = &mut c.controller.target_stroke {
        t.interlock_hysteresis_m = t.interlock_m;
    }
    assert_eq!(
        refused(c).0,
        "controller.target_stroke.interlock_hysteresis_m"
    );
    let mut c = presets::longwall();
    c.controller.target_stroke = Some(control::TargetStrokeParams::default());
    assert_eq!(refused(c).0, "controller.target_stroke");
    let mut c = presets::longwall();
    if let Some(v) = &mut c.valve {
        v.opening_delay_s = 0.05;
    }
    assert_eq!(refused(c).0, "valve.opening_delay_s", "an on/off field");
    let mut c = presets::longwall();
    c.record.pass_tolerance_m = Some(0.0);
    assert_eq!(refused(c).0, "record.pass_tolerance_m");
    let mut c = installed();
    c.faults.push(FaultSpec::StuckReed {
        support: 3,
        at_s: 10.0,
        reed_m: 0.6,
    });
    assert_eq!(refused(c).0, "faults[0].reed_m");
}

/// Twice the sensor's resolution, when larger than the record's tolerance, is what a pass
/// can be judged to.
#[test]
fn the_pass_tolerance_grows_with_a_coarse_sensor() {
    let fine = presets::longwall().validate().expect("valid");
    assert_eq!(fine.pass_tolerance_m(), crate::metrics::PASS_TOLERANCE_M);
    let mut c = presets::longwall();
    c.sensor = presets::installed_sensor();
    assert_eq!(c.validate().expect("valid").pass_tolerance_m(), 2e-3);
    let installed = presets::longwall_installed().validate().expect("valid");
    assert_eq!(installed.pass_tolerance_m(), 0.0192);
}
