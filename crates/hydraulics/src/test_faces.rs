//! Full-scale faces for the tests of the face and of its economies.

use crate::chain::ChainParams;
use crate::coupling::CouplingParams;
use crate::cylinder::CylinderParams;
use crate::disturbance::CylinderDisturbance;
use crate::face::{Face, FaceState, PlantParts, Supply};
use crate::resistance::{HardSpot, ResistanceParams};
use crate::supply::SupplyParams;
use crate::valve::{SpoolOrder, ValveParams};

/// A face-scale push ram (the `longwall` preset's numbers, rounded).
pub(crate) fn face_ram() -> CylinderParams {
    CylinderParams {
        piston_area_m2: 0.0201,
        annulus_area_m2: 0.01145,
        supply_pressure_pa: 31.5e6,
        cap_volume_m3: 0.0105,
        rod_volume_m3: 0.0063,
        mass_kg: 2500.0,
        viscous_friction_n_s_per_m: 2e4,
        bulk_modulus_pa: 1.5e9,
        leakage_m3_per_s_pa: 1e-14,
        valve_gain: 7e-9,
        half_stroke_m: 0.48,
        min_chamber_volume_m3: 5e-4,
        relief_pressure_pa: 38e6,
        ..CylinderParams::default()
    }
}

pub(crate) fn every_part(n: usize) -> PlantParts {
    PlantParts {
        valve: ValveParams {
            spool: SpoolOrder::SecondOrder,
            bandwidth_hz: 20.0,
            damping_ratio: 0.7,
            dead_band_v: 0.3,
            max_flow_m3_s: 3.5e-4,
            ..ValveParams::default()
        },
        resistance: (0..n)
            .map(|j| {
                ResistanceParams {
                    coulomb_n: 50e3,
                    breakaway_n: 70e3,
                    stribeck_velocity_mps: 2e-3,
                    viscous_n_s_per_m: 1e5,
                    presliding_m: 1e-3,
                    bristle_damping_n_s_per_m: 4e5,
                    hard_spots: vec![HardSpot {
                        supports: [1, 2],
                        travel_m: [-0.35, -0.2],
                        ramp_m: 0.05,
                        extra_n: 300e3,
                    }],
                }
                .for_support(j, 1.0, 0.0)
            })
            .collect(),
        chain: Some(ChainParams {
            pan_length_m: 1.75,
            joint_limit_deg: 1.0,
            stop_stiffness_n_m_per_rad: 5e8,
            stop_damping_n_m_s_per_rad: 4e5,
            rated_connector_load_n: None,
            drag_share_of_rating: None,
        }),
        supply: Some(Supply {
            params: SupplyParams {
                pump_flow_m3_s: 1e-3,
                line_drop_pa: 3e6,
                main_volume_m3: 0.05,
                bulk_modulus_pa: 1.5e9,
            },
            set_pressure_pa: 31.5e6,
        }),
    }
}

pub(crate) fn full_scale_face(n: usize, dt_s: f64, state: Option<FaceState>) -> Face {
    let p = face_ram();
    let initial = (0..n)
        .map(|j| p.balanced_state(-0.4 + 0.004 * j as f64))
        .collect();
    let mut face = Face::new(
        vec![p; n],
        CouplingParams::default(),
        vec![CylinderDisturbance::default(); n],
        initial,
        dt_s,
        10,
    )
    .expect("face")
    .with_parts(every_part(n))
    .expect("parts");
    if let Some(s) = state {
        face.set_state(s).expect("same shape");
    }
    face
}
