use super::*;
use crate::presets;

const ISSUE_EXAMPLE: &str = r#"
preset = "paper-rig"
[vary]
"controller.pi.kp_v_per_m" = [600.0, 1000.0]
seed = [1, 2, 3, 4]
"#;

fn rig() -> Config {
    presets::by_name("paper-rig").expect("a preset")
}

#[test]
fn the_cartesian_product_sets_every_key_on_its_point() {
    let file = SweepFile::from_toml(ISSUE_EXAMPLE).expect("parses");
    assert_eq!(file.preset.as_deref(), Some("paper-rig"));
    let points = file.points(None).expect("points");
    assert_eq!(points.len(), 8);
    let configs: Vec<ValidConfig> = points
        .iter()
        .enumerate()
        .map(|(i, p)| apply(&rig(), i, p).expect("valid"))
        .collect();
    let pairs: Vec<(f64, u64)> = configs
        .iter()
        .map(|c| (c.controller.pi.kp_v_per_m, c.seed))
        .collect();
    // Keys in sorted order, the last fastest: kp outer, seed inner.
    assert_eq!(
        pairs,
        [600.0, 1000.0]
            .iter()
            .flat_map(|&kp| (1..=4).map(move |s| (kp, s)))
            .collect::<Vec<_>>()
    );
    // Every point is its own run: eight fingerprints.
    let mut fps: Vec<u64> = configs.iter().map(ValidConfig::fingerprint).collect();
    fps.sort_unstable();
    fps.dedup();
    assert_eq!(fps.len(), 8);
    // What is not varied is the base's.
    assert_eq!(
        configs[0].controller.pi.ki_v_per_m_s,
        rig().controller.pi.ki_v_per_m_s
    );
}

#[test]
fn linspace_and_seeds_expand_and_an_integer_sets_a_float_field() {
    let file = SweepFile::from_toml(
        r#"
preset = "paper-rig"
[vary]
"controller.pi.kp_v_per_m" = { linspace = [500, 1000, 3] }
seed = { seeds = 2, from = 7 }
"#,
    )
    .expect("parses");
    let points = file.points(None).expect("points");
    let got: Vec<(f64, u64)> = points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let c = apply(&rig(), i, p).expect("valid");
            (c.controller.pi.kp_v_per_m, c.seed)
        })
        .collect();
    assert_eq!(
        got,
        vec![
            (500.0, 7),
            (500.0, 8),
            (750.0, 7),
            (750.0, 8),
            (1000.0, 7),
            (1000.0, 8)
        ]
    );
    let one = SweepFile::from_toml("preset = \"face\"\n[vary]\nseed = { seeds = 3 }\n")
        .expect("parses")
        .points(None)
        .expect("points");
    assert_eq!(
        one.iter().map(|p| p[0].1.as_integer()).collect::<Vec<_>>(),
        vec![Some(1), Some(2), Some(3)]
    );
}

#[test]
fn csv_rows_combine_with_vary_and_a_key_cannot_come_twice() {
    let file =
        SweepFile::from_toml("preset = \"paper-rig\"\npoints = \"d.csv\"\n[vary]\nseed = [1, 2]\n")
            .expect("parses");
    let csv = "controller.pi.kp_v_per_m,controller.pi.ki_v_per_m_s\n600,10.5\n\"900\",20\n";
    let points = file.points(Some(csv)).expect("points");
    assert_eq!(points.len(), 4);
    let c = apply(&rig(), 3, &points[3]).expect("valid");
    assert_eq!(
        (
            c.controller.pi.kp_v_per_m,
            c.controller.pi.ki_v_per_m_s,
            c.seed
        ),
        (900.0, 20.0, 2)
    );
    assert!(matches!(
        file.points(Some("seed\n3\n")),
        Err(SweepError::TwiceGiven { key }) if key == "seed"
    ));
    for (bad, says) in [
        ("a,b\n1\n", "1 cells under a header of 2"),
        ("a,b\n1,\n", "an empty cell"),
        ("a,a\n1,2\n", "given twice"),
        ("a\n", "a header and no points"),
    ] {
        let e = parse_points_csv(bad).expect_err(bad).to_string();
        assert!(e.contains(says), "{bad:?}: {e}");
    }
}

#[test]
fn bad_input_is_refused_naming_the_key() {
    let attempt = |text: &str| -> Result<(), SweepError> {
        let file = SweepFile::from_toml(text)?;
        let points = file.points(None)?;
        for (i, p) in points.iter().enumerate() {
            apply(&rig(), i, p)?;
        }
        Ok(())
    };
    let refuse = |text: &str| attempt(text).expect_err(text).to_string();
    let e = refuse("preset = \"paper-rig\"\n[vary]\n\"controller.pi.kpp\" = [1.0]\n");
    assert!(
        e.contains("controller.pi.kpp") && e.contains("unknown field"),
        "{e}"
    );
    let e = refuse("preset = \"paper-rig\"\n[vary]\n\"controler.pi.kp_v_per_m\" = [1.0]\n");
    assert!(
        e.contains("controler") && e.contains("unknown field"),
        "{e}"
    );
    let e =
        refuse("preset = \"paper-rig\"\n[vary]\n\"controller.pi.kp_v_per_m\" = [100.0, -1.0]\n");
    assert!(
        e.contains("point 1") && e.contains("controller.pi.kp_v_per_m"),
        "{e}"
    );
    let e = refuse("preset = \"paper-rig\"\n[vary]\nseed = []\n");
    assert!(e.contains("`seed`") && e.contains("empty"), "{e}");
    let e = refuse("preset = \"paper-rig\"\n[vary]\n\"controller.pi.kp_v_per_m\" = [\"fast\"]\n");
    assert!(e.contains("controller.pi.kp_v_per_m"), "{e}");
    let e = refuse("preset = \"paper-rig\"\n");
    assert!(e.contains("no points"), "{e}");
    let e = refuse("preset = \"paper-rig\"\nconfig = \"x.toml\"\n[vary]\nseed = [1]\n");
    assert!(e.contains("not both"), "{e}");
    let e = refuse("preset = \"paper-rig\"\nvary_typo = 1\n");
    assert!(e.contains("vary_typo"), "{e}");
    let e = refuse("preset = \"paper-rig\"\n[vary]\nseed = { linspace = [1, 2] }\n");
    assert!(e.contains("linspace"), "{e}");
}

#[test]
fn an_array_entry_is_set_by_its_index() {
    let mut base = presets::by_name("longwall").expect("a preset");
    base.face.supports = 20;
    base.overrides.push(
        toml::from_str("supports = [3, 3]\nextra_resistance_n = 1000.0\n").expect("an override"),
    );
    let point: Point = vec![(
        "overrides.0.extra_resistance_n".into(),
        Value::Float(5000.0),
    )];
    let c = apply(&base, 0, &point).expect("valid");
    assert_eq!(c.overrides[0].extra_resistance_n, Some(5000.0));
    let point: Point = vec![(
        "overrides.1.extra_resistance_n".into(),
        Value::Float(5000.0),
    )];
    let e = apply(&base, 0, &point)
        .expect_err("no second override")
        .to_string();
    assert!(e.contains("index 1 of 1"), "{e}");
}

#[test]
fn a_section_the_base_leaves_out_can_be_varied() {
    // `[economy]` is not printed while it is off; varying it adds it.
    let base = presets::by_name("longwall").expect("a preset");
    let file = SweepFile::from_toml(
        "preset = \"longwall\"\n[vary]\n\"economy.rest\" = [\"off\", \"hold\"]\n",
    )
    .expect("parses");
    let points = file.points(None).expect("points");
    let modes: Vec<_> = points
        .iter()
        .enumerate()
        .map(|(i, p)| apply(&base, i, p).expect("valid").economy.rest)
        .collect();
    assert_eq!(
        modes,
        [crate::config::RestMode::Off, crate::config::RestMode::Hold]
    );
}
