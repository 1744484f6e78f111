//! The controllers a support can run, as one value: what the engine steps and what a checkpoint
//! holds.

use serde::{Deserialize, Serialize};

use crate::controller::{ControlInput, ControlOutput, Controller, Takeover};
use crate::custom::Custom;
use crate::nnoc::Nnoc;
use crate::pi::Pi;
use crate::target_stroke::TargetStroke;

/// The controllers a support can run, as one serde-able value (for checkpoints and for
/// building from a config without boxing).
// NNOC dominates the size, and a face holds mostly NNOCs: boxing it would only add an
// indirection per step.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum AnyController {
    Pi(Pi),
    Nnoc(Nnoc),
    TargetStroke(TargetStroke),
    /// A controller the user's binary registered (`controller.kind = "custom"`).
    Custom(Custom),
}

impl AnyController {
    /// Why a custom controller was taken out of service (built-in ones never are).
    pub fn failure(&self) -> Option<&str> {
        match self {
            Self::Custom(c) => c.failure(),
            _ => None,
        }
    }
}

impl Controller for AnyController {
    fn step(&mut self, input: &ControlInput) -> ControlOutput {
        match self {
            Self::Pi(c) => c.step(input),
            Self::Nnoc(c) => c.step(input),
            Self::TargetStroke(c) => c.step(input),
            Self::Custom(c) => c.step(input),
        }
    }

    fn nominal_input_gain(&self) -> Option<f64> {
        match self {
            Self::Pi(c) => c.nominal_input_gain(),
            Self::Nnoc(c) => c.nominal_input_gain(),
            Self::TargetStroke(c) => c.nominal_input_gain(),
            Self::Custom(c) => c.nominal_input_gain(),
        }
    }

    fn resume(&mut self, takeover: &Takeover) {
        match self {
            Self::Pi(c) => c.resume(takeover),
            Self::Nnoc(c) => c.resume(takeover),
            Self::TargetStroke(c) => c.resume(takeover),
            Self::Custom(c) => c.resume(takeover),
        }
    }
}
