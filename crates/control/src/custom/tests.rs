use super::*;
use crate::trajectory::Reference;

/// A proportional law with a tick counter (its state) and two ways to misbehave.
#[derive(Debug, Clone)]
struct Proportional {
    gain: f64,
    ticks: u64,
    panic_at: Option<u64>,
    nan_at: Option<u64>,
}

impl Controller for Proportional {
    fn step(&mut self, input: &ControlInput) -> ControlOutput {
        self.ticks += 1;
        if self.panic_at == Some(self.ticks) {
            panic!("tick {} is one too many", self.ticks);
        }
        let error = input.reference.position_m - input.measured_position_m;
        let command_v = if self.nan_at == Some(self.ticks) {
            f64::NAN
        } else {
            self.gain * error
        };
        ControlOutput {
            command_v,
            estimate: Estimate {
                z: [input.measured_position_m, 0.0, 0.0, 0.0],
                phi_hat: self.ticks as f64,
            },
            active: input.active,
            ..ControlOutput::default()
        }
    }

    fn resume(&mut self, _: &Takeover) {}

    fn nominal_input_gain(&self) -> Option<f64> {
        None
    }
}

impl SupportController for Proportional {
    fn save(&self) -> Vec<u8> {
        self.ticks.to_le_bytes().to_vec()
    }

    fn restore(&mut self, state: &[u8]) -> Result<(), String> {
        let bytes: [u8; 8] = state
            .try_into()
            .map_err(|_| format!("{} bytes, not 8", state.len()))?;
        self.ticks = u64::from_le_bytes(bytes);
        Ok(())
    }
}

fn build(setup: &Setup<'_>) -> Result<Box<dyn SupportController>, String> {
    let gain = match setup.table.get("gain_v_per_m") {
        Some(v) => v
            .as_float()
            .ok_or_else(|| "gain_v_per_m: not a number".to_owned())?,
        None => return Err("gain_v_per_m: missing".to_owned()),
    };
    let at = |key: &str| {
        setup
            .table
            .get(key)
            .and_then(|v| v.as_integer())
            .map(|i| i as u64)
    };
    Ok(Box::new(Proportional {
        gain,
        ticks: 0,
        panic_at: at("panic_at"),
        nan_at: at("nan_at"),
    }))
}

fn table(text: &str) -> toml::Table {
    text.parse().expect("table")
}

fn setup(table: &toml::Table) -> Setup<'_> {
    Setup {
        support: 3,
        supports: 5,
        dt_s: 1e-3,
        command_limit_v: 10.0,
        realtime: false,
        table,
    }
}

fn input(t_s: f64) -> ControlInput {
    ControlInput {
        t_s,
        measured_position_m: 0.1,
        reference: Reference {
            position_m: 0.2,
            ..Reference::default()
        },
        active: true,
        neighbour: None,
        next: None,
    }
}

fn registry() -> Registry {
    Registry::new().with("proportional", build)
}

#[test]
fn an_unknown_name_is_refused_naming_what_the_binary_knows() {
    let t = table("gain_v_per_m = 1.0");
    let e = registry().build("pid", &setup(&t)).expect_err("unknown");
    let text = e.to_string();
    assert!(
        text.contains("controller.custom.name") && text.contains("`pid`"),
        "{text}"
    );
    assert!(text.contains("proportional"), "{text}");
    let e = Registry::new().build("pid", &setup(&t)).expect_err("empty");
    assert!(e.to_string().contains("knows: none"), "{e}");
}

#[test]
fn the_controller_s_own_refusal_names_its_key_and_the_support() {
    let t = table("gain_v_per_m = \"high\"");
    let e = registry()
        .build("proportional", &setup(&t))
        .expect_err("refused");
    let text = e.to_string();
    assert!(text.contains("gain_v_per_m: not a number"), "{text}");
    assert!(text.contains("support 3"), "{text}");
}

#[test]
fn it_steps_and_its_state_survives_a_checkpoint() {
    let t = table("gain_v_per_m = 10.0");
    let reg = registry();
    let mut c = reg.build("proportional", &setup(&t)).expect("built");
    for k in 0..5 {
        let out = c.step(&input(k as f64 * 1e-3));
        assert!((out.command_v - 1.0).abs() < 1e-12);
    }
    let bytes = bincode::serde::encode_to_vec(&c, bincode::config::standard()).expect("encode");
    let (mut back, _): (Custom, usize) =
        bincode::serde::decode_from_slice(&bytes, bincode::config::standard()).expect("decode");
    // Decoded, it is only saved state: stepped like that it would be safe, not live.
    assert_eq!(back, c);
    back.attach(&reg, &setup(&t)).expect("attached");
    assert_eq!(back.step(&input(0.005)).estimate.phi_hat, 6.0);
    assert_eq!(c.step(&input(0.005)).estimate.phi_hat, 6.0);
    back.check_name("proportional").expect("same name");
    assert!(back.check_name("other").is_err());
}

#[test]
fn a_checkpoint_that_does_not_restore_is_refused_with_the_controller_s_reason() {
    let t = table("gain_v_per_m = 10.0");
    let saved = SavedCustom {
        name: "proportional".to_owned(),
        state: Some(vec![1, 2, 3]),
        failed: None,
        last_estimate: Estimate::default(),
    };
    let bytes = bincode::serde::encode_to_vec(&saved, bincode::config::standard()).expect("encode");
    let (mut back, _): (Custom, usize) =
        bincode::serde::decode_from_slice(&bytes, bincode::config::standard()).expect("decode");
    let e = back.attach(&registry(), &setup(&t)).expect_err("3 bytes");
    assert!(e.to_string().contains("3 bytes, not 8"), "{e}");
}

#[test]
fn a_panic_or_a_nan_puts_the_support_in_its_safe_state_for_good() {
    for (key, word) in [("panic_at", "panicked"), ("nan_at", "NaN V")] {
        let t = table(&format!("gain_v_per_m = 10.0\n{key} = 3"));
        let mut c = registry().build("proportional", &setup(&t)).expect("built");
        assert!(!c.step(&input(0.0)).degraded && !c.step(&input(0.001)).degraded);
        // The panic's own message goes to stderr through the hook: expected here.
        let third = c.step(&input(0.002));
        assert!(third.degraded && third.command_v == 0.0, "{key}");
        let reason = c.failure().expect("failed").to_owned();
        assert!(
            reason.contains(word) && reason.contains("t = 0.002 s"),
            "{reason}"
        );
        let later = c.step(&input(0.003));
        assert!(later.degraded && later.command_v == 0.0);
        // What it published on its last good tick (its second: Φ̂ counts its ticks).
        assert_eq!(later.estimate.phi_hat, 2.0, "the last estimate is kept");
        // Failed stays failed through a checkpoint (a restarted support is not put back).
        let bytes = bincode::serde::encode_to_vec(&c, bincode::config::standard()).expect("encode");
        let (mut back, _): (Custom, usize) =
            bincode::serde::decode_from_slice(&bytes, bincode::config::standard()).expect("decode");
        back.attach(&registry(), &setup(&t)).expect("attach");
        assert_eq!(back.failure(), Some(reason.as_str()));
        assert!(back.step(&input(0.004)).degraded);
    }
}

#[test]
fn the_built_in_controllers_save_and_restore_through_the_same_trait() {
    let mut pi = crate::pi::Pi::new(
        crate::pi::PiTuning {
            kp_v_per_m: 800.0,
            ki_v_per_m_s: 20.0,
            command_limit_v: 10.0,
        },
        1e-3,
    );
    for k in 0..3 {
        pi.step(&input(k as f64 * 1e-3));
    }
    let mut fresh = crate::pi::Pi::new(
        crate::pi::PiTuning {
            kp_v_per_m: 800.0,
            ki_v_per_m_s: 20.0,
            command_limit_v: 10.0,
        },
        1e-3,
    );
    fresh
        .restore(&SupportController::save(&pi))
        .expect("restored");
    assert_eq!(fresh, pi);
    assert!(fresh.restore(&[0xff]).is_err());
}

#[test]
fn a_command_past_the_valve_s_limit_is_clamped_and_counts_as_saturated() {
    let t = table("gain_v_per_m = 1000.0");
    let mut c = registry().build("proportional", &setup(&t)).expect("built");
    let out = c.step(&input(0.0));
    assert_eq!((out.command_v, out.saturated), (10.0, true));
}

/// A controller that reports a fault of its own after its second step.
#[derive(Debug, Clone)]
struct Faulty(u32);

impl Controller for Faulty {
    fn step(&mut self, input: &ControlInput) -> ControlOutput {
        self.0 += 1;
        ControlOutput {
            command_v: 1.0,
            active: input.active,
            ..ControlOutput::default()
        }
    }
    fn resume(&mut self, _: &Takeover) {}
    fn nominal_input_gain(&self) -> Option<f64> {
        None
    }
}

impl SupportController for Faulty {
    fn save(&self) -> Vec<u8> {
        Vec::new()
    }
    fn restore(&mut self, _: &[u8]) -> Result<(), String> {
        Ok(())
    }
    fn fault(&self) -> Option<String> {
        (self.0 >= 2).then(|| "no answer within 5 ms".to_owned())
    }
}

#[test]
fn a_fault_the_controller_reports_takes_it_out_of_service() {
    let t = toml::Table::new();
    let reg = Registry::new().with("faulty", |_| Ok(Box::new(Faulty(0))));
    let mut c = reg.build("faulty", &setup(&t)).expect("built");
    assert_eq!(c.step(&input(0.0)).command_v, 1.0);
    let second = c.step(&input(0.001));
    assert!(second.degraded && second.command_v == 0.0);
    assert_eq!(c.failure(), Some("no answer within 5 ms (t = 0.001 s)"));
}

#[test]
fn a_controller_that_publishes_a_non_finite_estimate_is_taken_out() {
    #[derive(Debug)]
    struct NanEstimate;
    impl Controller for NanEstimate {
        fn step(&mut self, _: &ControlInput) -> ControlOutput {
            ControlOutput {
                estimate: Estimate {
                    z: [f64::NAN, 0.0, 0.0, 0.0],
                    phi_hat: 0.0,
                },
                ..ControlOutput::default()
            }
        }
        fn resume(&mut self, _: &Takeover) {}
        fn nominal_input_gain(&self) -> Option<f64> {
            None
        }
    }
    impl SupportController for NanEstimate {
        fn save(&self) -> Vec<u8> {
            Vec::new()
        }
        fn restore(&mut self, _: &[u8]) -> Result<(), String> {
            Ok(())
        }
    }
    let t = toml::Table::new();
    let reg = Registry::new().with("nan", |_| Ok(Box::new(NanEstimate)));
    let mut c = reg.build("nan", &setup(&t)).expect("built");
    let out = c.step(&input(0.0));
    assert!(out.degraded && out.estimate.z[0] == 0.0, "{out:?}");
    assert!(c.failure().expect("failed").contains("non-finite estimate"));
}

#[test]
fn a_build_that_panics_is_a_refusal_not_a_crash() {
    let t = toml::Table::new();
    let reg = Registry::new().with("boom", |_| panic!("no such valve"));
    let e = reg.build("boom", &setup(&t)).expect_err("refused");
    assert!(
        e.to_string().contains("its build panicked: no such valve"),
        "{e}"
    );
    let reg = Registry::new().with("proportional", build);
    let with_link = reg.with(EXTERNAL, build);
    let e = with_link.build("pid", &setup(&t)).expect_err("unknown");
    assert!(e.to_string().contains("knows: proportional"), "{e}");
    assert!(
        !e.to_string().contains(EXTERNAL),
        "the runtime's link is not listed: {e}"
    );
}
