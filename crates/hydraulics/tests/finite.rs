//! No NaN or infinity anywhere in the plant for inputs across the valid ranges: any command in
//! the valve's ±10 V, any start inside the stroke with pressures in [0, Ps], loads up to 10 kN;
//! and the full-scale parts across the ranges the config validation accepts.

use hydraulics::{
    ChainParams, CouplingParams, CylinderDisturbance, CylinderParams, CylinderState, Face,
    HardSpot, PlantParts, ResistanceParams, SpoolOrder, Supply, SupplyParams, ValveParams,
    Waveform,
};
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn plant_stays_finite_and_inside_its_limits(
        commands in prop::collection::vec(-10.0f64..=10.0, 1..40),
        position in -0.5f64..=0.5,
        p1 in 0.0f64..=5e6,
        p2 in 0.0f64..=5e6,
        velocity in -0.5f64..=0.5,
        force in -1e4f64..=1e4,
        omega in 0.0f64..=50.0,
        coupled in any::<bool>(),
    ) {
        let params = CylinderParams::default();
        let start = CylinderState { position_m: position, velocity_mps: velocity, cap_pressure_pa: p1, rod_pressure_pa: p2 };
        let disturbance = CylinderDisturbance { force_n: Waveform { offset: force, amplitude: force.abs(), omega_rad_s: omega, phase_rad: 0.3 }, ..CylinderDisturbance::paper_sine() };
        let coupling = if coupled { CouplingParams { stiffness_n_per_m: 1e7, clearance_m: 0.01, damping_n_s_per_m: 1e4 } } else { CouplingParams::default() };
        let mut second = start;
        second.position_m = -position;
        let mut face = Face::new(vec![params; 2], coupling, vec![disturbance; 2], vec![start, second], 1e-3, 10).expect("face");
        for (k, &u) in commands.iter().enumerate() {
            for _ in 0..25 {
                face.step(&[u, -u], k as f64 * 0.025).expect("step");
            }
            for s in face.states() {
                prop_assert!(s.position_m.is_finite() && s.velocity_mps.is_finite() && s.cap_pressure_pa.is_finite() && s.rod_pressure_pa.is_finite(), "{s:?}");
                prop_assert!(s.position_m.abs() <= params.half_stroke_m);
                prop_assert!(s.cap_pressure_pa >= 0.0 && s.cap_pressure_pa <= params.relief_pressure_pa);
                prop_assert!(s.rod_pressure_pa >= 0.0 && s.rod_pressure_pa <= params.relief_pressure_pa);
            }
            for o in face.observe(&[u, -u], k as f64 * 0.025) {
                prop_assert!(o.acceleration_mps2.is_finite() && o.jerk_mps3.is_finite() && o.coupling_force_n.is_finite());
            }
        }
    }
}

/// The face-scale ram of the `longwall` preset, rounded.
fn face_ram() -> CylinderParams {
    CylinderParams {
        piston_area_m2: 0.0201,
        annulus_area_m2: 0.01145,
        supply_pressure_pa: 31.5e6,
        return_pressure_pa: 1e6,
        cap_volume_m3: 0.0105,
        rod_volume_m3: 0.0063,
        mass_kg: 2500.0,
        viscous_friction_n_s_per_m: 2e4,
        bulk_modulus_pa: 1.5e9,
        leakage_m3_per_s_pa: 1e-14,
        valve_gain: 7.4e-9,
        half_stroke_m: 0.48,
        min_chamber_volume_m3: 4e-4,
        relief_pressure_pa: 38e6,
        ..CylinderParams::default()
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    /// Every full-scale part across the ranges validation accepts (at 0.1 ms substeps): spool
    /// of either order, dead band, flow limit, LuGre resistance with a hard spot, the pan chain
    /// with its stop, the shared supply; any commands, starts across the stroke. (A start bent
    /// by 10° with a 1 kN floor drives the pans at m/s into the bristles' RK4 limit: validation
    /// refuses such a resistance, and a face starts straight.)
    #[test]
    fn full_scale_plant_stays_finite_and_inside_its_limits(
        commands in prop::collection::vec(prop::collection::vec(-10.0f64..=10.0, 4), 1..12),
        start in -0.45f64..=0.4,
        offsets in prop::collection::vec(0.0f64..=0.02, 4),
        second_order in any::<bool>(),
        bandwidth_hz in 5.0f64..=100.0,
        damping in 0.3f64..=1.5,
        dead_band in 0.0f64..=2.0,
        max_flow in prop_oneof![Just(0.0), 1e-4f64..=1e-3],
        coulomb in 1e4f64..=3e5,
        breakaway_ratio in 1.0f64..=1.5,
        stribeck in 1e-4f64..=1e-2,
        presliding in 1e-4f64..=1e-2,
        bristle_damping in 0.0f64..=2e6,
        hard_extra in 0.0f64..=6e5,
        limit_deg in 0.5f64..=3.0,
        stiffness in 1e7f64..=1e9,
        supply in any::<bool>(),
    ) {
        let p = face_ram();
        let n = 4;
        // A face starts straight (validation puts every support at start.position_m); up to
        // 20 mm apart here, beyond a connector's stop for the smaller free angles.
        let initial: Vec<CylinderState> = offsets.iter().map(|&d| p.balanced_state(start + d)).collect();
        let parts = PlantParts {
            valve: ValveParams {
                spool: if second_order { SpoolOrder::SecondOrder } else { SpoolOrder::FirstOrder },
                bandwidth_hz,
                damping_ratio: damping,
                dead_band_v: dead_band,
                max_flow_m3_s: max_flow,
                ..ValveParams::default()
            },
            resistance: (0..n).map(|j| ResistanceParams {
                coulomb_n: coulomb,
                breakaway_n: coulomb * breakaway_ratio,
                stribeck_velocity_mps: stribeck,
                viscous_n_s_per_m: 2e5,
                presliding_m: presliding,
                bristle_damping_n_s_per_m: bristle_damping,
                hard_spots: vec![HardSpot { supports: [1, 2], travel_m: [-0.2, 0.1], ramp_m: 0.05, extra_n: hard_extra }],
            }.for_support(j, 1.0, 0.0)).collect(),
            chain: Some(ChainParams {
                pan_length_m: 1.75,
                joint_limit_deg: limit_deg,
                stop_stiffness_n_m_per_rad: stiffness,
                stop_damping_n_m_s_per_rad: 4e5,
                rated_connector_load_n: None,
                drag_share_of_rating: None,
            }),
            supply: supply.then_some(Supply {
                params: SupplyParams { pump_flow_m3_s: 1e-3, line_drop_pa: 3e6, main_volume_m3: 0.05, bulk_modulus_pa: 1.5e9 },
                set_pressure_pa: p.supply_pressure_pa,
            }),
        };
        let mut face = Face::new(vec![p; n], CouplingParams::default(), vec![CylinderDisturbance::default(); n], initial, 1e-3, 10)
            .expect("face")
            .with_parts(parts)
            .expect("parts");
        for (k, u) in commands.iter().enumerate() {
            for i in 0..50 {
                face.step(u, (k * 50 + i) as f64 * 1e-3).expect("step");
            }
            let state = face.state();
            for s in &state.cylinders {
                prop_assert!(s.position_m.is_finite() && s.velocity_mps.is_finite() && s.cap_pressure_pa.is_finite() && s.rod_pressure_pa.is_finite(), "{s:?}");
                prop_assert!(s.position_m.abs() <= p.half_stroke_m);
                prop_assert!(s.cap_pressure_pa >= 0.0 && s.cap_pressure_pa <= p.relief_pressure_pa);
                prop_assert!(s.rod_pressure_pa >= 0.0 && s.rod_pressure_pa <= p.relief_pressure_pa);
            }
            for x in &state.aux {
                prop_assert!(x.spool_v.is_finite() && x.spool_rate_v_s.is_finite() && x.bristle_m.is_finite(), "{x:?}");
            }
            prop_assert!(state.supply_pa.is_finite() && state.supply_pa >= 0.0);
            for o in face.observe(u, (k * 50 + 50) as f64 * 1e-3) {
                prop_assert!(o.acceleration_mps2.is_finite() && o.jerk_mps3.is_finite() && o.coupling_force_n.is_finite() && o.joint_angle_rad.is_finite(), "{o:?}");
            }
        }
    }
}
