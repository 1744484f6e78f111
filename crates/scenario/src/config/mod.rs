//! The config schema. A run is this file plus its seed (which it contains). Every section
//! rejects unknown keys; [`Config::validate`] checks ranges and names the offending field.
//!
//! The sections of a full-scale face (`[valve]`, `[resistance]`, `[conveyor]`, `[supply]`,
//! `[[overrides]]`) are optional and left out of a printed config when absent, so the paper
//! presets print (and fingerprint) as they did before those sections existed.

mod checks;
mod cooperation;
mod economy;
mod error;
mod faults;
mod full_scale;
mod hosts;
mod overrides;
mod schema;
mod sections;
mod shearer;
mod shears;
mod valid;
mod validate;
mod validate_controller;
mod validate_shears;

pub use cooperation::{CooperationConfig, CooperationMode};
pub use economy::{COARSE_STEP_S, EconomyConfig, RestMode, StepMode};
pub use error::ConfigError;
pub use faults::FaultSpec;
pub use hosts::{HostSpec, HostsLink, LinkTransport};
pub use overrides::{Override, SupportDifferences};
pub use schema::{Config, SUPPORTS_CEILING};
pub use sections::{
    ControllerConfig, ControllerKind, DisturbanceConfig, ExternalController, FaceConfig,
    PushProfile, RandomLoad, Record, RuntimeConfig, Schedule, Start, StartKind, Timing, TuningName,
};
pub use shearer::{ShearerPlan, pass_of};
pub use shears::{
    AdvanceConfig, AlignmentConfig, AlignmentMode, FloorConfig, FloorKind, FloorZone, GRAVITY_MPS2,
};
pub use valid::{TraceRule, ValidConfig};

#[cfg(test)]
mod tests;
