//! The plant of a longwall face: valve-controlled single-rod push cylinders (paper Eqs. 1–4,
//! Table 1), the conveyor pans that couple neighbours, the paper's disturbances and a seeded
//! sensor model, integrated by fixed-step RK4 with the valve command held over a control tick.
//!
//! Pure and deterministic: no clock, no I/O, no global state. Time is an argument, randomness
//! comes from a [`noise::Rng`] seeded by the caller.

pub mod coupling;
pub mod cylinder;
pub mod disturbance;
pub mod face;
pub mod noise;

pub use coupling::CouplingParams;
pub use cylinder::{CylinderParams, CylinderState};
pub use disturbance::{CylinderDisturbance, Waveform};
pub use face::{Face, FaceError};
pub use noise::{Rng, SensorModel};
