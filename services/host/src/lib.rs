//! The hosts of a face (docs/architecture.md, "A face across hosts"): the one package that
//! links Zenoh. [`gateway`] runs beside the plant and stands in for the supports of the other
//! hosts; [`agent`] runs on each other host and stands in for the plant; [`link`] is the Zenoh
//! session and the per-host frame link both use. The frames themselves are `wire::hosts`.

pub mod agent;
pub mod gateway;
pub mod link;
