//! Where a tick's commands come from: the [`Supports`] an engine steps with, and what passes
//! between them each tick.

use control::ControlOutput;

use crate::support::StepReport;

/// What the supports computed for one tick, one entry per support.
#[derive(Debug, Clone, Default)]
pub struct TickOutputs {
    pub outputs: Vec<ControlOutput>,
    pub reports: Vec<StepReport>,
}

/// The measurements of one tick, as the supports see them.
#[derive(Debug, Clone, Copy)]
pub struct TickInput<'a> {
    pub tick: u64,
    pub t_s: f64,
    pub measurements: &'a [f64],
    /// The face computer's correction of each support's next push, m (empty: none).
    pub alignment_m: &'a [f64],
}

/// Where a tick's commands come from: controllers in this process, an open-loop table, or
/// support processes behind the wire.
pub trait Supports {
    type Error: From<crate::error::EngineError>;

    /// Tick `input.tick`: fill `out` with every support's output. `meanwhile` records the
    /// previous tick (its trace rows and metrics); an implementation that waits for other
    /// processes calls it while they compute, any other calls it first.
    fn exchange(
        &mut self,
        input: TickInput<'_>,
        out: &mut TickOutputs,
        meanwhile: &mut dyn FnMut() -> Result<(), Self::Error>,
    ) -> Result<(), Self::Error>;

    /// Why support j's controller was taken out of service, where this side knows it (the
    /// controllers run here); a support in another process logs it itself.
    fn controller_failure(&self, _support: usize) -> Option<String> {
        None
    }
}
