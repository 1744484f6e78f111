//! Many shears on a short, fast face: the shields advance after their pushes, the passes run in
//! both directions, the face state carries over, every pass is recorded; a soft floor bends the
//! face from pass to pass unless it is aligned (docs/shears.md).

use engine::Engine;
use scenario::config::{
    AdvanceConfig, AlignmentConfig, AlignmentMode, FloorKind, FloorZone, Schedule,
};
use scenario::metrics::passes::PassRecord;
use scenario::{Config, presets};

const WEB_M: f64 = 0.2;

/// The `longwall` preset's rams and chain on `n` supports, with a 0.2 m web cut at 30 m/min
/// (a pass of n = 10 lasts about 100 s), over `passes`.
fn face(n: usize, passes: u32) -> Config {
    let mut c = presets::longwall();
    c.face.supports = n;
    c.schedule = Schedule::Shearer {
        web_m: WEB_M,
        shearer_speed_m_per_min: 30.0,
        snake_length_m: 17.5,
        support_pitch_m: 1.75,
        first_start_s: 5.0,
        settle_s: 5.0,
        passes,
    };
    c.advance = Some(AdvanceConfig {
        allowance_s: 30.0,
        ..AdvanceConfig::default()
    });
    let period = c
        .clone()
        .validate()
        .expect("valid")
        .pass_period_s()
        .expect("a shearer");
    c.timing.duration_s = f64::from(passes) * period;
    c
}

struct Run {
    records: Vec<PassRecord>,
    pans_m: Vec<f64>,
    bases_m: Vec<f64>,
    /// When each support's pan first passed the middle of pass 1's web, s.
    pass_1_midway_s: Vec<f64>,
}

fn run(config: Config) -> Run {
    let n = config.face.supports;
    let start = config.start.position_m;
    let mut engine = Engine::new(config.validate().expect("valid"), None).expect("engine");
    let mut midway = vec![f64::NAN; n];
    while !engine.is_done() {
        let rows = engine.step().expect("step");
        for r in rows {
            if midway[r.support].is_nan() && r.y_m > start + 1.5 * WEB_M {
                midway[r.support] = r.t_s;
            }
        }
    }
    engine.finish();
    Run {
        records: engine.pass_records().to_vec(),
        pans_m: engine.final_positions_m(),
        bases_m: (0..n).map(|j| engine.face().base_m(j)).collect(),
        pass_1_midway_s: midway,
    }
}

/// Three passes: each pushes the pan line a web on and the shields follow it, short by no
/// more than the floor's shortfalls; the odd pass runs from the far end; every pass is recorded.
#[test]
fn shields_advance_behind_every_push_and_every_pass_is_recorded() {
    let n = 6;
    let r = run(face(n, 3));
    assert_eq!(r.records.len(), 3);
    for (p, rec) in r.records.iter().enumerate() {
        assert_eq!(rec.pass as usize, p);
        assert!(
            (rec.web_mean_mm - 1e3 * WEB_M).abs() < 3.0,
            "pass {p}: web {} mm",
            rec.web_mean_mm
        );
    }
    for j in 0..n {
        // Three webs on from −0.4 m; each shield pulled up to its pan, its ram closed to the
        // stroke it started from, short by the floor's shortfall (σ 3 mm) at most.
        assert!(
            (r.pans_m[j] - (-0.4 + 3.0 * WEB_M)).abs() < 0.01,
            "pan {j}: {}",
            r.pans_m[j]
        );
        let stroke = r.pans_m[j] - r.bases_m[j];
        assert!(
            stroke > -0.4 - 0.002 && stroke < -0.4 + 0.015,
            "shield {j} set with its ram at {stroke} m"
        );
    }
    let t = &r.pass_1_midway_s;
    assert!(t.iter().all(|x| x.is_finite()), "{t:?}");
    assert!(
        t.windows(2).all(|w| w[1] < w[0]),
        "pass 1 runs from the last support to the first: {t:?}"
    );
}

/// A soft zone in the middle of the face: without alignment the pan line's range grows pass
/// by pass; with the face computer's offsets it stays within the zone's own shortfall and the
/// measurement's error.
#[test]
fn a_soft_floor_bends_the_face_unless_it_is_aligned() {
    let n = 12;
    let passes = 5;
    let soft = |mode: AlignmentMode| {
        let mut c = face(n, passes);
        if let Some(a) = &mut c.advance {
            a.floor.shortfall_sigma_m = 0.0;
            a.floor.zones.push(FloorZone {
                supports: [5, 6],
                kind: FloorKind::Soft,
                shortfall_m: 0.004,
            });
        }
        c.alignment = Some(AlignmentConfig {
            mode,
            ins_noise_sigma_m: 0.0005,
            ins_drift_m_per_100m: 0.0,
            ..AlignmentConfig::default()
        });
        run(c).records
    };
    let range =
        |records: &[PassRecord]| -> Vec<f64> { records.iter().map(|r| r.pan.range_mm).collect() };
    let none = range(&soft(AlignmentMode::None));
    assert!(
        none.windows(2).all(|w| w[1] > w[0] + 2.0),
        "the bend grows by most of 4 mm each pass: {none:?}"
    );
    let offsets = range(&soft(AlignmentMode::Offsets));
    assert!(
        offsets.iter().all(|&r| r < 6.0),
        "within the zone's 4 mm and the measurement's error: {offsets:?}"
    );

    // On the default floor (σ 3 mm) and the default unit (drift 20 mm per 100 m), a deeper
    // zone: every pass keeps within the bound the config states.
    let mut c = face(n, passes);
    if let Some(a) = &mut c.advance {
        a.floor.zones.push(FloorZone {
            supports: [3, 7],
            kind: FloorKind::Soft,
            shortfall_m: 0.008,
        });
    }
    c.alignment = Some(AlignmentConfig {
        mode: AlignmentMode::Offsets,
        ..AlignmentConfig::default()
    });
    let bound_mm = 1e3
        * c.clone()
            .validate()
            .expect("valid")
            .offsets_bound_m()
            .expect("stated");
    let ranges = range(&run(c).records);
    assert!(
        ranges.iter().all(|&r| r <= bound_mm),
        "within the stated {bound_mm:.1} mm: {ranges:?}"
    );
}

/// With the economy on (rams at rest held, idle supports asleep) the shears come out as
/// without it: the pan and shield lines within a fraction of a millimetre.
#[test]
fn holding_rams_at_rest_leaves_the_lines_of_many_shears_as_they_were() {
    let exact = run(face(6, 3));
    let mut c = face(6, 3);
    c.economy.rest = scenario::config::RestMode::Hold;
    let held = run(c);
    assert_eq!(held.records.len(), 3);
    for (a, b) in exact
        .pans_m
        .iter()
        .zip(&held.pans_m)
        .chain(exact.bases_m.iter().zip(&held.bases_m))
    {
        assert!((a - b).abs() < 5e-4, "{a} against {b}");
    }
}
