//! The engine's one error type.

use scenario::config::ControllerKind;

#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    #[error("open-loop runs need an input table (--input U.csv)")]
    MissingInput,
    #[error("an input table was given but the controller is `{0:?}`; use --controller open-loop")]
    UnexpectedInput(ControllerKind),
    #[error("this engine's supports run elsewhere: step it with step_with()")]
    NoLocalSupports,
    #[error("order must be a permutation of 0..{0}")]
    BadOrder(usize),
    #[error(transparent)]
    Face(#[from] hydraulics::FaceError),
    #[error(transparent)]
    Custom(#[from] control::CustomError),
}
