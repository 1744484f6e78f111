//! A custom controller on the engine: built from its table through a registry, stepped like a
//! built-in one, and taken out of service (safe state, counted) when it panics or commands a
//! non-finite voltage, while the rest of the face finishes its pushes.

use control::controller::{ControlInput, ControlOutput, Controller, Estimate, Takeover};
use control::{Registry, Setup, SupportController};
use engine::Engine;
use scenario::config::{ControllerKind, CooperationMode};
use scenario::presets;

/// Proportional on the reference with its feed-forward; misbehaves from `fail_at_s` on support
/// `fail_support`, by panicking or by commanding NaN.
#[derive(Debug, Clone)]
struct Drill {
    gain: f64,
    fail: Option<(f64, bool)>,
}

impl Controller for Drill {
    fn step(&mut self, input: &ControlInput) -> ControlOutput {
        let mut out = ControlOutput {
            estimate: Estimate {
                z: [input.measured_position_m, 0.0, 0.0, 0.0],
                phi_hat: 0.0,
            },
            active: input.active,
            reference_m: Some(input.reference.position_m),
            ..ControlOutput::default()
        };
        if let Some((at, panics)) = self.fail
            && input.t_s >= at
        {
            assert!(!panics, "drill: a controller that panics at {at} s");
            out.command_v = f64::NAN;
            return out;
        }
        if input.active {
            let e = input.reference.position_m - input.measured_position_m;
            out.command_v = (self.gain * e).clamp(-10.0, 10.0);
        }
        out
    }

    fn resume(&mut self, _: &Takeover) {}

    fn nominal_input_gain(&self) -> Option<f64> {
        None
    }
}

impl SupportController for Drill {
    fn save(&self) -> Vec<u8> {
        Vec::new()
    }

    fn restore(&mut self, _: &[u8]) -> Result<(), String> {
        Ok(())
    }
}

fn build(setup: &Setup<'_>) -> Result<Box<dyn SupportController>, String> {
    let num = |k: &str| setup.table.get(k).and_then(toml::Value::as_float);
    let gain = num("gain_v_per_m").ok_or("gain_v_per_m: missing")?;
    let fails = setup
        .table
        .get("fail_support")
        .and_then(toml::Value::as_integer);
    let fail = (fails == Some(setup.support as i64)).then(|| {
        let panics = setup.table.get("panic").and_then(toml::Value::as_bool) == Some(true);
        (num("fail_at_s").unwrap_or(0.0), panics)
    });
    Ok(Box::new(Drill { gain, fail }))
}

fn rig(table: &str) -> scenario::ValidConfig {
    let mut c = presets::paper_rig();
    c.controller.kind = ControllerKind::Custom;
    c.cooperation.mode = CooperationMode::None;
    c.controller.custom = Some(table.parse().expect("table"));
    c.validate().expect("valid")
}

fn run(config: scenario::ValidConfig) -> Engine {
    let registry = Registry::new().with("drill", build);
    let mut engine = Engine::with_registry(config, None, &registry).expect("engine");
    while !engine.is_done() {
        engine.step().expect("step");
    }
    engine
}

#[test]
fn a_custom_controller_tracks_like_any_other() {
    let engine = run(rig("name = \"drill\"\ngain_v_per_m = 800.0"));
    assert!(engine.faults().degraded.is_empty());
    for t in engine.metrics().tracking() {
        assert!(t.ae_mm < 2.0, "support {}: Ae {} mm", t.support, t.ae_mm);
    }
}

#[test]
fn a_panic_or_a_nan_takes_one_support_out_and_the_rest_finish() {
    for panics in [true, false] {
        let engine = run(rig(&format!(
            "name = \"drill\"\ngain_v_per_m = 800.0\nfail_support = 1\nfail_at_s = 3.0\npanic = {panics}"
        )));
        let f = engine.faults();
        assert_eq!(f.degraded.len(), 1, "{:?}", f.degraded);
        let d = &f.degraded[0];
        assert_eq!((d.support, d.reason.as_str()), (1, "controller-failed"));
        assert_eq!(d.tick, 3000, "failed on the tick it misbehaved");
        // Counted: every tick from then on is a safe-state tick.
        assert_eq!(f.safe_ticks, engine.tick() - 3000);
        let tracking = engine.metrics().tracking();
        for t in tracking.iter().filter(|t| t.support != 1) {
            assert!(t.ae_mm < 2.0, "support {}: Ae {} mm", t.support, t.ae_mm);
        }
    }
}

/// The `longwall` preset's NNOC, out of service from `FAIL_AT_S` on support `FAIL_SUPPORT`.
#[derive(Debug, Clone)]
struct FailingNnoc {
    inner: control::AnyController,
    fails: bool,
}

const FAIL_SUPPORT: usize = 5;
const FAIL_AT_S: f64 = 60.0;

fn longwall_12(kind: ControllerKind) -> scenario::Config {
    let mut c = presets::longwall();
    c.face.supports = 12;
    c.timing.duration_s = 5.0 + 11.0 * 10.5 + 210.0 + 10.0;
    c.controller.kind = kind;
    c
}

impl Controller for FailingNnoc {
    fn step(&mut self, input: &ControlInput) -> ControlOutput {
        let mut out = self.inner.step(input);
        if self.fails && input.t_s >= FAIL_AT_S {
            out.command_v = f64::NAN;
        }
        out
    }
    fn resume(&mut self, t: &Takeover) {
        self.inner.resume(t);
    }
    fn nominal_input_gain(&self) -> Option<f64> {
        self.inner.nominal_input_gain()
    }
}

impl SupportController for FailingNnoc {
    fn save(&self) -> Vec<u8> {
        Vec::new()
    }
    fn restore(&mut self, _: &[u8]) -> Result<(), String> {
        Ok(())
    }
}

fn failing_nnoc(setup: &Setup<'_>) -> Result<Box<dyn SupportController>, String> {
    let nnoc = longwall_12(ControllerKind::Nnoc)
        .validate()
        .map_err(|e| e.to_string())?;
    let inner = engine::build_controller(&nnoc, setup.support, &Registry::new())
        .map_err(|e| e.to_string())?
        .ok_or("no controller")?;
    Ok(Box::new(FailingNnoc {
        inner,
        fails: setup.support == FAIL_SUPPORT,
    }))
}

fn run_to_end(mut engine: Engine) -> Engine {
    while !engine.is_done() {
        engine.step().expect("step");
    }
    engine
}

/// `drag_share`: the conveyor's `drag_share_of_rating` (the preset's, or none).
fn failing_on(supports: usize, cooperation: CooperationMode, drag_share: Option<f64>) -> Engine {
    let mut c = longwall_12(ControllerKind::Custom);
    c.face.supports = supports;
    if let Some(conveyor) = c.conveyor.as_mut() {
        conveyor.drag_share_of_rating = drag_share;
    }
    c.timing.duration_s = 5.0 + (supports as f64 - 1.0) * 10.5 + 210.0 + 10.0;
    c.cooperation.mode = cooperation;
    c.controller.custom = Some("name = \"failing-nnoc\"".parse().expect("table"));
    let registry = Registry::new().with("failing-nnoc", failing_nnoc);
    run_to_end(
        Engine::with_registry(c.validate().expect("valid"), None, &registry).expect("engine"),
    )
}

/// Under the reference governor a support out of service for good (its controller failed) is
/// gone around, with the preset's drag share and without one: its neighbours bend into the bowl
/// around it within the free angle, and every support beyond the bowl finishes its push, with the chain
/// less loaded, and far less often on its stops, than without cooperation, where the
/// neighbours drag the held pan. (A support whose sensor failed may come back, and is waited
/// for: the governor's own tests.)
#[test]
fn under_the_governor_a_failed_controller_is_gone_around_and_the_rest_finish() {
    const SUPPORTS: usize = 26;
    let preset_share = presets::longwall()
        .conveyor
        .and_then(|c| c.drag_share_of_rating);
    assert!(preset_share.is_some(), "the preset drags a stall");
    let governed = failing_on(SUPPORTS, CooperationMode::Governor, preset_share);
    let none = failing_on(SUPPORTS, CooperationMode::None, preset_share);
    let governed_without_share = failing_on(SUPPORTS, CooperationMode::Governor, None);
    for e in [&governed, &none, &governed_without_share] {
        let f = e.faults();
        assert_eq!(f.degraded.len(), 1, "{:?}", f.degraded);
        assert_eq!(
            (f.degraded[0].support, f.degraded[0].tick),
            (FAIL_SUPPORT, 60_000)
        );
    }
    let face = governed.metrics().face(&governed.final_positions_m());
    let without = none.metrics().face(&none.final_positions_m());
    for (mode, m) in [("none", &without), ("governor", &face)] {
        // The figures docs/custom.md gives (`-- --nocapture`).
        eprintln!(
            "{mode}: short of target {:?}, support {FAIL_SUPPORT} {:.0} mm, largest force {:.0} kN, \
             p99 {:.0} kN, {:.1} s at a stop, final straightness {:.1} mm",
            m.short_of_target,
            m.final_error_mm[FAIL_SUPPORT].unwrap_or(f64::NAN),
            m.max_connector_force_n / 1e3,
            m.connector_force_p99_n / 1e3,
            m.joint_stop_s,
            m.straightness_final_mm
        );
    }
    let without_share = governed_without_share
        .metrics()
        .face(&governed_without_share.final_positions_m());
    for (share, f) in [(preset_share, &face), (None, &without_share)] {
        let finished = |j: usize| f.final_error_mm[j].is_some_and(|e| e.abs() < 2.0);
        // The bowl: quadratic in the distance from the held pan, within the free angle (0.7 of
        // it at most at every joint), so 800 mm deep it spans about 12 supports on either side.
        let beyond_the_bowl = FAIL_SUPPORT + 13..SUPPORTS;
        assert!(
            beyond_the_bowl.clone().all(finished),
            "share {share:?}: supports {beyond_the_bowl:?} finish: {:?}",
            f.final_error_mm
        );
        assert!(
            f.final_error_mm[FAIL_SUPPORT].is_some_and(|e| e < -790.0),
            "share {share:?}: the failed support stays where it stood: {:?}",
            f.final_error_mm[FAIL_SUPPORT]
        );
    }
    // Stick-slip jumps of the rams that inch forward in the bowl still carry some of its joints
    // onto their stops now and then, but for far less time, and with less load, than the drag.
    assert!(
        face.max_connector_force_n < without.max_connector_force_n
            && face.joint_stop_s < 0.5 * without.joint_stop_s
            && face.time_above_rated_s == Some(0.0),
        "governed {:.0} kN, {:.1} s at a stop; without cooperation {:.0} kN, {:.1} s",
        face.max_connector_force_n / 1e3,
        face.joint_stop_s,
        without.max_connector_force_n / 1e3,
        without.joint_stop_s
    );
}
