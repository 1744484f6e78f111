//! The plant of a longwall face: valve-controlled single-rod push cylinders (paper Eqs. 1–4,
//! Table 1), what couples neighbours (the rig's dead-zone spring or the conveyor's pan chain),
//! the valve as built (spool dynamics, dead band, flow limit), the push resistance of the pans
//! (LuGre friction with hard spots), the shared supply, the paper's disturbances and a seeded
//! sensor model, integrated by fixed-step RK4 with the valve command held over a control tick.
//!
//! Pure and deterministic: no clock, no I/O, no global state. Time is an argument, randomness
//! comes from a [`noise::Rng`] seeded by the caller.

pub mod chain;
pub mod coupling;
pub mod cylinder;
pub mod disturbance;
pub mod face;
pub mod noise;
mod observe;
pub mod resistance;
pub mod rest;
pub mod sensor;
pub mod shield;
mod stage;
pub mod state;
pub mod supply;
#[cfg(test)]
mod test_faces;
pub mod valve;

pub use chain::ChainParams;
pub use coupling::CouplingParams;
pub use cylinder::{CylinderParams, CylinderState, PushSide};
pub use disturbance::{CylinderDisturbance, Waveform};
pub use face::{AuxState, Face, FaceError, FaceState, PlantParts, Supply};
pub use noise::{Rng, SensorModel};
pub use observe::ObserveScratch;
pub use resistance::{HardSpot, PanResistance, ResistanceParams};
pub use rest::RestParams;
pub use sensor::SampledSensor;
pub use shield::{ShieldParams, Shields};
pub use supply::SupplyParams;
pub use valve::{OnOffPilot, SpoolOrder, ValveKind, ValveParams};
