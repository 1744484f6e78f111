//! The `longwall` preset: a coal face at full scale. 150 supports of 1.75 m pitch push a web of
//! 0.8 m along a 35 m snake behind a shearer cutting at 10 m/min; each support's push ram is a
//! face ram (bore 160 mm), metered by a 20 Hz proportional valve with an overlapped centre and
//! a rated flow, against the push resistance of its pan; the pans form a chain that articulates
//! 1° at each connector; the pumps' flow is shared through a supply line. The same Eqs. (1)–(4)
//! as the paper's cylinder, other numbers. `deploy/longwall.toml` documents every number with
//! its source or reasoning; the module doc of each part says how it is modelled.

use control::NnocTuning;
use hydraulics::{
    ChainParams, CouplingParams, CylinderParams, PushSide, ResistanceParams, SensorModel,
    SpoolOrder, SupplyParams, ValveParams,
};

use super::common::{base, paper_cooperation};
use crate::config::{
    Config, CooperationConfig, CooperationMode, RandomLoad, Schedule, StartKind, TuningName,
};

/// Bore 160 mm, rod 105 mm.
const BORE_M: f64 = 0.160;
const ROD_M: f64 = 0.105;
/// Half the 960 mm stroke.
const HALF_STROKE_M: f64 = 0.48;
/// Hoses between the valve bank and the ram plus the ram's own end volume, per chamber.
const DEAD_VOLUME_M3: f64 = 0.8e-3;

/// The face's push ram (see `deploy/longwall.toml` for each number).
pub fn longwall_ram() -> CylinderParams {
    let quarter_pi = std::f64::consts::FRAC_PI_4;
    let piston = quarter_pi * BORE_M * BORE_M;
    let annulus = quarter_pi * (BORE_M * BORE_M - ROD_M * ROD_M);
    CylinderParams {
        // Mounted reversed through the relay bar, as on two-leg shields: the annulus pushes
        // the conveyor, the full bore pulls the shield (deploy/longwall.toml).
        push_side: PushSide::Annulus,
        piston_area_m2: piston,
        annulus_area_m2: annulus,
        supply_pressure_pa: 31.5e6,
        return_pressure_pa: 1.0e6,
        cap_volume_m3: piston * HALF_STROKE_M + DEAD_VOLUME_M3,
        rod_volume_m3: annulus * HALF_STROKE_M + DEAD_VOLUME_M3,
        mass_kg: 2500.0,
        viscous_friction_n_s_per_m: 2e4,
        bulk_modulus_pa: 1.5e9,
        leakage_m3_per_s_pa: 5e-16,
        valve_gain: 7.4e-9,
        half_stroke_m: HALF_STROKE_M,
        safe_root_pressure_pa: 1e4,
        min_chamber_volume_m3: 0.5 * DEAD_VOLUME_M3,
        relief_pressure_pa: 38e6,
    }
}

/// A face of 150 supports at full scale (`--supports N` makes a shorter one of the same kind).
pub fn longwall() -> Config {
    let schedule = Schedule::Shearer {
        web_m: 0.8,
        shearer_speed_m_per_min: 10.0,
        snake_length_m: 35.0,
        support_pitch_m: 1.75,
        first_start_s: 5.0,
        settle_s: 10.0,
        passes: 1,
    };
    let mut c = base("longwall", 150, schedule);
    c.start.kind = StartKind::Balanced;
    c.start.position_m = -0.4;
    c.cylinder = longwall_ram();
    c.coupling = CouplingParams::default();
    c.valve = Some(ValveParams {
        spool: SpoolOrder::SecondOrder,
        bandwidth_hz: 20.0,
        damping_ratio: 0.7,
        dead_band_v: 0.3,
        max_flow_m3_s: 3.5e-4,
        ..ValveParams::default()
    });
    c.resistance = Some(ResistanceParams {
        coulomb_n: 100e3,
        breakaway_n: 125e3,
        stribeck_velocity_mps: 1e-3,
        viscous_n_s_per_m: 2e5,
        presliding_m: 2e-4,
        bristle_damping_n_s_per_m: 1.5e6,
        hard_spots: Vec::new(),
    });
    c.conveyor = Some(ChainParams {
        pan_length_m: 1.75,
        joint_limit_deg: 1.0,
        stop_stiffness_n_m_per_rad: 5e8,
        stop_damping_n_m_s_per_rad: 4.8e5,
        rated_connector_load_n: Some(2.0e6),
        // An assumption (deploy/longwall.toml): 400 kN of the assumed 2 MN rating.
        drag_share_of_rating: Some(0.2),
    });
    c.supply = Some(SupplyParams {
        pump_flow_m3_s: 400.0 / 60_000.0,
        line_drop_pa: 3e6,
        main_volume_m3: 0.5,
        bulk_modulus_pa: 1.5e9,
    });
    c.sensor = SensorModel {
        noise_sigma_m: 20e-6,
        quantum_m: 10e-6,
        ..SensorModel::default()
    };
    c.disturbance.random_load = RandomLoad {
        offset_max_n: 5e3,
        amplitude_max_n: 2e3,
        omega_min_rad_s: 0.1,
        omega_max_rad_s: 1.0,
    };
    c.controller.tuning = TuningName::Longwall;
    c.controller.nnoc = NnocTuning::longwall();
    // The governor keeps the pan chain off its stops when a support lags (docs/control.md).
    c.cooperation = CooperationConfig {
        mode: CooperationMode::Governor,
        ..paper_cooperation()
    };
    // 1.8 M ticks at 150 supports: one row per support per second keeps trace.csv ≈ 80 MB.
    c.record.every = 1000;
    c
}

/// A support's push margins at the plan's fastest (the figures `docs/longwall.md`
/// quotes), from the steady state of Eqs. (1)–(3): at constant speed Q1 = A1 v, Q2 = A2 v,
/// so v = k_t x √((A1 Ps − A2 Pr − F)/(A1³ + A2³)) at opening x against a resistance F, with
/// A1 the pushing chamber of the ram as mounted (the annulus on the `longwall` preset).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PushMargins {
    /// A1 Ps − A2 Pr (as mounted): what the ram pushes with at rest, N.
    pub push_force_n: f64,
    /// The sliding resistance at the plan's peak speed (plus b·v), N.
    pub resistance_n: f64,
    /// The break-away level, N.
    pub breakaway_n: f64,
    /// The plan's peak speed: web × 140/64 / push duration, m/s.
    pub plan_peak_speed_mps: f64,
    /// Steady speed at full opening (command limit less the dead band), capped by the rated
    /// flow, against the sliding resistance at that speed, m/s.
    pub full_opening_speed_mps: f64,
}

impl PushMargins {
    /// The share of the push force the resistance takes.
    pub fn force_share(&self) -> f64 {
        self.resistance_n / self.push_force_n
    }

    /// The share of the valve's flow (at full opening) the plan needs at its fastest.
    pub fn flow_share(&self) -> f64 {
        self.plan_peak_speed_mps / self.full_opening_speed_mps
    }
}

impl From<PushMargins> for crate::summary::MarginsSummary {
    fn from(m: PushMargins) -> Self {
        Self {
            push_force_n: m.push_force_n,
            resistance_n: m.resistance_n,
            breakaway_n: m.breakaway_n,
            resistance_share: m.force_share(),
            breakaway_share: m.breakaway_n / m.push_force_n,
            plan_peak_speed_mps: m.plan_peak_speed_mps,
            full_opening_speed_mps: m.full_opening_speed_mps,
            flow_share: m.flow_share(),
        }
    }
}

/// Support j's margins with `extra_resistance_n` on top of its own (a hard spot), for a config
/// with a shearer schedule and a `[resistance]` section.
pub fn push_margins(
    config: &crate::ValidConfig,
    support: usize,
    extra_resistance_n: f64,
) -> Option<PushMargins> {
    let plan = crate::config::ShearerPlan::from_schedule(&config.schedule)?;
    let resistance = config.resistance.as_ref()?;
    let d = config.differences(support);
    let pan = resistance.for_support(support, d.push_resistance_scale, d.extra_resistance_n);
    let p = config.cylinder_params(support);
    let valve = config.valve.unwrap_or_default();
    let opening = if valve.is_on_off() {
        valve.full_opening_v(p.valve_gain)
    } else {
        valve.effective_opening_v(config.controller.nnoc.command_limit_v)
    };
    let plan_peak = plan.web_m * 140.0 / 64.0 / plan.push_duration_s();
    let resisting = |v: f64| {
        pan.sliding_force_n(v, 0.0) + extra_resistance_n + p.viscous_friction_n_s_per_m * v
    };
    // The resistance depends on the speed only through σ2 v + b v: two rounds settle it.
    let mut full = plan_peak;
    for _ in 0..3 {
        full = p.steady_push_speed_mps(opening, p.supply_pressure_pa, resisting(full));
        if valve.max_flow_m3_s > 0.0 {
            // The rating caps the larger edge: the larger chamber's flow.
            full = full.min(valve.max_flow_m3_s / p.piston_area_m2.max(p.annulus_area_m2));
        }
    }
    Some(PushMargins {
        push_force_n: p.push_force_at_rest_n(),
        resistance_n: resisting(plan_peak),
        breakaway_n: pan.coulomb_n + pan.stribeck_drop_n + extra_resistance_n,
        plan_peak_speed_mps: plan_peak,
        full_opening_speed_mps: full,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Override;

    /// The margins `docs/longwall.md` and deploy/longwall.toml quote.
    #[test]
    fn a_healthy_ram_has_the_documented_margins() {
        let v = longwall().validate().expect("valid");
        let m = push_margins(&v, 0, 0.0).expect("margins");
        // The annulus pushes: A2·Ps − A1·Pr = 360.6 − 20.1 kN.
        assert!((m.push_force_n - 340.5e3).abs() < 0.5e3, "{m:?}");
        assert!(
            (m.force_share() - 0.300).abs() < 0.005,
            "{}",
            m.force_share()
        );
        assert!((m.breakaway_n / m.push_force_n - 0.367).abs() < 0.005);
        assert!((m.plan_peak_speed_mps - 8.33e-3).abs() < 0.01e-3, "{m:?}");
        assert!((m.full_opening_speed_mps - 11.3e-3).abs() < 0.1e-3, "{m:?}");
        assert!((m.flow_share() - 0.74).abs() < 0.01, "{}", m.flow_share());
        // The scenarios' slowing faults starve the ram below the plan's peak without
        // stalling it; the stalling one is beyond what the ram can push.
        let hard = push_margins(&v, 0, 150e3).expect("margins");
        assert!(
            (hard.full_opening_speed_mps - 6.9e-3).abs() < 0.1e-3,
            "{hard:?}"
        );
        assert!(hard.breakaway_n < hard.push_force_n);
        let stalled = push_margins(&v, 0, 300e3).expect("margins");
        assert!(stalled.breakaway_n > stalled.push_force_n, "{stalled:?}");
        assert_eq!(stalled.full_opening_speed_mps, 0.0);
        let mut weak = longwall();
        weak.overrides.push(Override {
            supports: [20, 20],
            supply_pressure_scale: Some(0.5),
            push_resistance_scale: None,
            extra_resistance_n: None,
            leakage_scale: None,
            valve_gain_scale: None,
            mass_scale: None,
        });
        let weak = weak.validate().expect("valid");
        let w = push_margins(&weak, 20, 0.0).expect("margins");
        assert!((w.full_opening_speed_mps - 5.6e-3).abs() < 0.1e-3, "{w:?}");
        assert!(w.breakaway_n < w.push_force_n);
    }

    /// Eq. (4) for the face ram at mid-stroke, P1 = P2 = Ps/2: the tuning's g1.
    #[test]
    fn the_tuning_divides_by_the_rams_own_g1() {
        let ram = longwall_ram().as_mounted();
        let g1 = ram.input_gain(&ram.unbalanced_state(0.0), 1.0);
        assert!(
            (g1 - NnocTuning::longwall().nominal_input_gain).abs() < 0.5,
            "g1 = {g1}"
        );
    }

    #[test]
    fn deploy_longwall_toml_is_the_preset() {
        let file = include_str!("../../../../deploy/longwall.toml");
        assert_eq!(Config::from_toml(file).expect("parses"), longwall());
        let printed = include_str!("../../../../deploy/presets/longwall.toml");
        assert_eq!(longwall().validate().expect("valid").to_toml(), printed);
    }

    #[test]
    fn the_scenarios_are_the_preset_on_forty_supports_with_one_fault() {
        for (name, text) in [
            (
                "hard-spot",
                include_str!("../../../../deploy/scenarios/hard-spot.toml"),
            ),
            (
                "weak-ram",
                include_str!("../../../../deploy/scenarios/weak-ram.toml"),
            ),
            (
                "failed-support",
                include_str!("../../../../deploy/scenarios/failed-support.toml"),
            ),
            (
                "stalled-ram",
                include_str!("../../../../deploy/scenarios/stalled-ram.toml"),
            ),
        ] {
            let c = Config::from_toml(text).expect(name).validate().expect(name);
            assert_eq!(c.face.supports, 40, "{name}");
            // Room beyond the plan's end for a pass that waits for the lagging support.
            assert_eq!(c.timing.duration_s, 800.0, "{name}");
            assert!(c.timing.duration_s > crate::presets::natural_duration_s(&c.schedule, 40));
            let mut base = longwall();
            base.face.supports = 40;
            base.timing.duration_s = c.timing.duration_s;
            base.record.every = c.record.every;
            let mut stripped = c.clone().into_inner();
            if let Some(r) = &mut stripped.resistance {
                r.hard_spots.clear();
            }
            stripped.overrides.clear();
            stripped.faults.clear();
            assert_eq!(stripped, base, "{name} is the preset plus its fault");
            let hard = c.resistance.as_ref().map_or(0, |r| r.hard_spots.len());
            assert_eq!(hard + c.overrides.len() + c.faults.len(), 1, "{name}");
        }
    }
}
