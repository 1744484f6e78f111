//! The tracking indexes and the face metrics on hand-made runs.

use super::*;

#[test]
fn indexes_follow_eqs_29_to_31() {
    let mut m = Metrics::new(vec![(0.0, 10.0)], false);
    for (k, e) in [1e-3, -3e-3, 2e-3].iter().enumerate() {
        m.record(
            &[TraceRow {
                t_s: k as f64,
                y_m: *e,
                ..TraceRow::default()
            }],
            &[false],
        );
    }
    m.record(
        &[TraceRow {
            t_s: 11.0,
            y_m: 1.0,
            ..TraceRow::default()
        }],
        &[false],
    ); // outside
    let t = m.tracking()[0];
    assert!((t.ae_mm - 2.0).abs() < 1e-12);
    assert!((t.me_mm - 3.0).abs() < 1e-12);
    assert!((t.se_mm - (2.0f64 / 3.0).sqrt()).abs() < 1e-12);
}

fn push(start_s: f64) -> Trajectory {
    Trajectory::Push {
        origin_m: 0.0,
        stroke_m: 0.1,
        start_s,
        duration_s: 1.0,
    }
}

/// Three supports pushing 0.1 m at 1, 2 and 3 s; support 2 lags by `lag_m` until 5 s, with
/// bends of `bend_deg` at node 1 (limit 1°); 1 ms ticks to 6 s.
fn run(lag_m: f64, bend_deg: f64) -> FaceMetrics {
    let plan = FacePlan {
        pass_tolerance_m: PASS_TOLERANCE_M,
        trajectories: vec![push(1.0), push(2.0), push(3.0)],
        dt_s: 1e-3,
        joint_limit_deg: Some(1.0),
        rated_connector_load_n: None,
        drag_share_load_n: None,
    };
    let mut m = Metrics::new(vec![(0.0, 10.0); 3], false).with_plan(plan.clone());
    let mut last = [0.0; 3];
    for k in 0..6000 {
        let t = f64::from(k) * 1e-3;
        let rows: Vec<TraceRow> = (0..3)
            .map(|j| {
                let yd = plan.trajectories[j].sample(t).position_m;
                let y = if j == 2 && t < 5.0 { yd - lag_m } else { yd };
                last[j] = y;
                TraceRow {
                    t_s: t,
                    support: j,
                    yd_m: yd,
                    y_m: y,
                    theta_deg: if j == 1 && (2.0..3.0).contains(&t) {
                        bend_deg
                    } else {
                        0.0
                    },
                    ..TraceRow::default()
                }
            })
            .collect();
        m.record(&rows, &[false; 3]);
    }
    m.face(&last)
}

#[test]
fn face_metrics_score_the_pass_the_bends_and_the_end() {
    let f = run(0.05, 1.2);
    assert_eq!(f.max_joint_angle_deg, 1.2);
    assert!((f.joint_stop_s - 1.0).abs() < 2e-3, "{}", f.joint_stop_s);
    // Support 2 reaches its end within 1 mm at 5 s: 4 s after the first start.
    let pass = f.pass_time_s.expect("the pass completes");
    assert!((pass - 4.0).abs() < 2e-3, "{pass}");
    assert!(f.straightness_final_mm < 1e-9);
    assert!((f.straightness_max_mm - 50.0).abs() < 1e-6);
    let free = run(0.05, 0.9);
    assert_eq!(free.joint_stop_s, 0.0);
    // Cut short at 6 s of a run whose support 2 never catches up: no pass time, and the
    // final spread is against the plan.
    let mut stuck = Metrics::new(vec![(0.0, 10.0); 3], false).with_plan(FacePlan {
        pass_tolerance_m: PASS_TOLERANCE_M,
        trajectories: vec![push(1.0), push(2.0), push(3.0)],
        dt_s: 1e-3,
        joint_limit_deg: None,
        rated_connector_load_n: None,
        drag_share_load_n: None,
    });
    stuck.record(
        &[
            TraceRow {
                t_s: 5.0,
                y_m: 0.1,
                yd_m: 0.1,
                ..TraceRow::default()
            },
            TraceRow {
                t_s: 5.0,
                y_m: 0.1,
                yd_m: 0.1,
                ..TraceRow::default()
            },
            TraceRow {
                t_s: 5.0,
                y_m: 0.07,
                yd_m: 0.1,
                ..TraceRow::default()
            },
        ],
        &[false; 3],
    );
    let f = stuck.face(&[0.1, 0.1, 0.07]);
    assert_eq!(f.pass_time_s, None);
    assert_eq!(
        (f.short_of_target.clone(), f.short_of_target_count),
        (vec![2], 1)
    );
    assert!((f.straightness_final_mm - 30.0).abs() < 1e-9);
    assert!((f.straightness_final_rms_mm - 14.142135623730951).abs() < 1e-6);
}

/// Three supports at the end of a 0.1 m push: one 2 mm short, one 0.5 mm beyond (inside the
/// tolerance), one 3 mm beyond; their connectors loaded 1, 3 and 2 MN on the last two ticks.
#[test]
fn stalls_final_errors_and_connector_force() {
    let plan = FacePlan {
        pass_tolerance_m: PASS_TOLERANCE_M,
        trajectories: vec![push(1.0), push(2.0), push(3.0)],
        dt_s: 1e-3,
        joint_limit_deg: Some(1.0),
        rated_connector_load_n: Some(2.5e6),
        drag_share_load_n: Some(1.0e6),
    };
    let mut m = Metrics::new(vec![(0.0, 10.0); 3], false).with_plan(plan);
    let end = [0.098, 0.1005, 0.103];
    for (k, forces) in [[0.0; 3], [0.0; 3], [1e6, -3e6, 2e6], [-1e6, 3e6, -2e6]]
        .iter()
        .enumerate()
    {
        let rows: Vec<TraceRow> = (0..3)
            .map(|j| TraceRow {
                t_s: 5.0 + k as f64 * 1e-3,
                support: j,
                y_m: end[j],
                yd_m: 0.1,
                fc_n: forces[j],
                ..TraceRow::default()
            })
            .collect();
        m.record(&rows, &[false; 3]);
    }
    let f = m.face(&end);
    let errors: Vec<f64> = f
        .final_error_mm
        .iter()
        .map(|e| e.expect("an end"))
        .collect();
    assert!(
        (errors[0] + 2.0).abs() < 1e-9,
        "short of the end is negative: {errors:?}"
    );
    assert!((errors[1] - 0.5).abs() < 1e-9, "{errors:?}");
    assert!(
        (errors[2] - 3.0).abs() < 1e-9,
        "beyond the end is positive: {errors:?}"
    );
    // Beyond either way counts; 0.5 mm is within the 1 mm tolerance.
    assert_eq!(
        (f.short_of_target.clone(), f.short_of_target_count),
        (vec![0, 2], 2)
    );
    assert_eq!(f.max_connector_force_n, 3e6);
    assert_eq!(f.max_coupling_force_n, f.max_connector_force_n);
    // Tick peaks 0, 0, 3, 3 MN: the nearest-rank p99 of four is the largest.
    assert_eq!(f.connector_force_p99_n, 3e6);
    let above = f.time_above_rated_s.expect("a rating");
    assert!((above - 2e-3).abs() < 1e-12, "{above}");
    let above_share = f.time_above_drag_share_s.expect("a share");
    assert!((above_share - 2e-3).abs() < 1e-12, "{above_share}");
    // Without a rating there is no time above it; a sine has no end to stall short of.
    let mut sine = Metrics::new(vec![(0.0, 10.0)], false).with_plan(FacePlan {
        pass_tolerance_m: PASS_TOLERANCE_M,
        trajectories: vec![Trajectory::Sine {
            amplitude_m: 0.1,
            omega_rad_s: 1.0,
            ramp_per_s2: 0.0,
        }],
        dt_s: 1e-3,
        joint_limit_deg: None,
        rated_connector_load_n: None,
        drag_share_load_n: None,
    });
    sine.record(&[TraceRow::default()], &[false]);
    let f = sine.face(&[0.3]);
    assert_eq!(f.time_above_rated_s, None);
    assert_eq!(f.time_above_drag_share_s, None);
    assert_eq!((f.final_error_mm, f.short_of_target), (vec![None], vec![]));
}
