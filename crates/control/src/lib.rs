//! The control side of one support: trajectories with analytic derivatives, the high-order
//! sliding-mode observer (Levant differentiator, Eq. 7), the RBF neural-network disturbance
//! observer (Eqs. 9–10, 26), the cooperative backstepping law (Eqs. 12–23), the PI baseline, today's
//! push practice (a target stroke on an on/off valve, with neighbour interlocks), the stall watch,
//! all behind one [`Controller`] trait.
//!
//! Pure: a controller steps on (measurement, the previous neighbour's estimate of the previous
//! tick, time) and returns its command, its estimate and its activity flag. Its state is plain
//! data (serde) so a process can checkpoint it.

pub mod any;
pub mod backstepping;
pub mod controller;
pub mod custom;
pub mod governor;
pub mod hosmo;
pub mod nndo;
pub mod nnoc;
pub mod pi;
pub mod sampled;
pub mod sign;
pub mod stall;
pub mod target_stroke;
pub mod trajectory;
pub mod watch;

pub use any::AnyController;
pub use controller::{
    ControlInput, ControlOutput, Controller, Estimate, NeighbourEstimate, ResumeBlend, Takeover,
    limit_command,
};
pub use custom::{Custom, CustomError, Registry, Setup, SupportController};
pub use governor::{Governor, GovernorParams, NeighbourView, PanGeometry};
pub use hosmo::{Hosmo, HosmoForm, HosmoTuning};
pub use nndo::{Nndo, NndoTuning};
pub use nnoc::{Nnoc, NnocTuning};
pub use pi::{Pi, PiTuning};
pub use sampled::{SampledObserver, SensorTiming};
pub use stall::{OnStall, StallEvent, StallParams, StallWatch};
pub use target_stroke::{PushPhase, TargetStroke, TargetStrokeParams};
pub use trajectory::{Reference, Trajectory};
pub use watch::{Degradation, SensorWatch, SensorWatchParams};
