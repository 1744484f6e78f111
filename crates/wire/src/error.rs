//! The wire's one error type: every failure of opening, sending, receiving or checking.

use crate::messages::Rejected;

#[derive(Debug, thiserror::Error)]
pub enum WireError {
    #[error("face name `{0}` is not valid: use 1 to 48 characters from [A-Za-z0-9_-]")]
    BadFaceName(String),
    #[error("iceoryx2 {what} failed for `{service}`: {detail}")]
    Iceoryx {
        what: &'static str,
        service: String,
        detail: String,
    },
    #[error(
        "support {id} is already running on face `{face}` (its {service} service has its one publisher); stop it first"
    )]
    DuplicateSupport {
        id: usize,
        face: String,
        service: String,
    },
    #[error(
        "service `{service}` exists with limits that are not this face's: another process created it first (a monitor must open a face's services, never open_or_create them); stop it and start the face again ({detail})"
    )]
    Incompatible { service: String, detail: String },
    #[error(
        "no face `{0}` is running here (no plant has created its services; `longwall run --face NAME` names a face)"
    )]
    NoSuchFace(String),
    #[error("lockstep block {path}: {detail}")]
    Sync { path: String, detail: String },
    #[error("message refused: {0}")]
    Rejected(Rejected),
}

impl From<Rejected> for WireError {
    fn from(r: Rejected) -> Self {
        WireError::Rejected(r)
    }
}
