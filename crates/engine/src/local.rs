//! The supports of `longwall sim`: every controller in this process, or an open-loop table.

use control::{ControlOutput, NeighbourEstimate, Registry};
use scenario::config::ControllerKind;
use scenario::{InputTable, ValidConfig};

use crate::build::build_controller;
use crate::error::EngineError;
use crate::support::SupportLogic;
use crate::support_io::StepReport;
use crate::supports::{Supports, TickInput, TickOutputs};

/// Where the commands of an in-process run come from.
#[derive(Debug)]
enum Drivers {
    Controllers {
        logic: Vec<SupportLogic>,
        /// Each support's estimate of the previous tick: what its neighbours read now.
        published: Vec<Option<NeighbourEstimate>>,
        order: Vec<usize>,
        /// This tick, per support: asleep before and after its step (its output and report
        /// stand as they were, but for the plan time).
        dozing: Vec<bool>,
        /// `dozing` of the tick before.
        dozed: Vec<bool>,
    },
    OpenLoop(InputTable),
}

/// Controllers (or the open-loop table) stepped in this process with the distributed rule:
/// a support reads its neighbours' outputs of the tick before.
#[derive(Debug)]
pub struct LocalSupports {
    drivers: Drivers,
}

impl LocalSupports {
    /// The built-in controllers of the config (or its open-loop table).
    pub fn new(config: &ValidConfig, input: Option<InputTable>) -> Result<Self, EngineError> {
        Self::with_registry(config, input, &Registry::new())
    }

    /// As [`Self::new`], with the custom controllers `registry` holds.
    pub fn with_registry(
        config: &ValidConfig,
        input: Option<InputTable>,
        registry: &Registry,
    ) -> Result<Self, EngineError> {
        let n = config.face.supports;
        let drivers = match (config.controller.kind, input) {
            (ControllerKind::OpenLoop, Some(table)) => Drivers::OpenLoop(table),
            (ControllerKind::OpenLoop, None) => return Err(EngineError::MissingInput),
            (kind, Some(_)) => return Err(EngineError::UnexpectedInput(kind)),
            (_, None) => Drivers::Controllers {
                logic: (0..n)
                    .map(|j| {
                        Ok(build_controller(config, j, registry)?
                            .map(|c| SupportLogic::new(config, j, c)))
                    })
                    .filter_map(Result::transpose)
                    .collect::<Result<_, EngineError>>()?,
                published: vec![None; n],
                dozing: vec![false; n],
                dozed: vec![false; n],
                order: (0..n).collect(),
            },
        };
        Ok(Self { drivers })
    }

    /// How many supports are asleep between pushes (economy `rest = "hold"`).
    pub fn asleep(&self) -> usize {
        match &self.drivers {
            Drivers::Controllers { logic, .. } => logic.iter().filter(|l| l.is_asleep()).count(),
            Drivers::OpenLoop(_) => 0,
        }
    }

    /// Step the controllers in this order (a permutation of 0..N); an open-loop run ignores it.
    pub fn set_order(&mut self, new_order: Vec<usize>) -> Result<(), EngineError> {
        let Drivers::Controllers { order, .. } = &mut self.drivers else {
            return Ok(());
        };
        let n = order.len();
        let mut seen = vec![false; n];
        if new_order.len() != n
            || new_order
                .iter()
                .any(|&j| j >= n || std::mem::replace(&mut seen[j], true))
        {
            return Err(EngineError::BadOrder(n));
        }
        *order = new_order;
        Ok(())
    }
}

impl Supports for LocalSupports {
    type Error = EngineError;

    fn controller_failure(&self, support: usize) -> Option<String> {
        match &self.drivers {
            Drivers::Controllers { logic, .. } => logic
                .iter()
                .find(|l| l.support() == support)
                .and_then(|l| l.controller().failure().map(str::to_owned)),
            Drivers::OpenLoop(_) => None,
        }
    }

    fn exchange(
        &mut self,
        input: TickInput<'_>,
        out: &mut TickOutputs,
        meanwhile: &mut dyn FnMut() -> Result<(), EngineError>,
    ) -> Result<(), EngineError> {
        meanwhile()?;
        match &mut self.drivers {
            Drivers::Controllers {
                logic,
                published,
                order,
                dozing,
                dozed,
            } => {
                dozed.copy_from_slice(dozing);
                let n = dozed.len();
                // Every support steps on what its neighbours published the tick before; what
                // it publishes now is read next tick.
                for &j in order.iter() {
                    let beside_dozers = (j == 0 || dozed[j - 1]) && (j + 1 >= n || dozed[j + 1]);
                    if dozed[j]
                        && beside_dozers
                        && logic[j].stays_asleep(input.t_s, input.measurements[j])
                    {
                        // Most of a long face between pushes: the dozing tick below, without
                        // the step (`SupportLogic::stays_asleep` says why it is the same).
                        out.reports[j].governor.plan_time_s = Some(input.t_s);
                        dozing[j] = true;
                        continue;
                    }
                    let neighbours = [
                        j.checked_sub(1).and_then(|i| published[i]),
                        published.get(j + 1).copied().flatten(),
                    ];
                    if let Some(&c) = input.alignment_m.get(j) {
                        logic[j].set_alignment(c);
                    }
                    let was_asleep = logic[j].is_asleep();
                    let (o, report) =
                        logic[j].step(input.tick, input.t_s, input.measurements[j], neighbours);
                    dozing[j] = was_asleep && logic[j].is_asleep();
                    if dozing[j] {
                        // Its output and report are last tick's but for the plan time, the
                        // clock's (`SupportLogic::asleep_step`): only that is written, here
                        // and below, rather than copying them whole for most of a long face.
                        out.reports[j].governor.plan_time_s = report.governor.plan_time_s;
                    } else {
                        out.outputs[j] = o;
                        out.reports[j] = report;
                    }
                }
                for (j, p) in published.iter_mut().enumerate() {
                    let (o, r) = (&out.outputs[j], &out.reports[j]);
                    match p {
                        Some(p) if dozing[j] => {
                            p.t_s = input.t_s;
                            p.plan_time_s = r.governor.plan_time_s;
                        }
                        _ => *p = Some(neighbour_estimate(input.t_s, o, r)),
                    }
                }
            }
            Drivers::OpenLoop(table) => {
                let u = table.commands_at(input.t_s);
                for (j, o) in out.outputs.iter_mut().enumerate() {
                    *o = ControlOutput {
                        command_v: u.map_or(0.0, |u| u[j]),
                        ..ControlOutput::default()
                    };
                }
            }
        }
        Ok(())
    }
}

/// What a support's neighbours read of it for the next tick.
fn neighbour_estimate(t_s: f64, o: &ControlOutput, r: &StepReport) -> NeighbourEstimate {
    NeighbourEstimate {
        t_s,
        estimate: o.estimate,
        active: o.active,
        bend_rad: r.governor.bend_rad,
        plan_time_s: r.governor.plan_time_s,
        degraded: o.degraded,
        stalled: o.stalled,
        load: r.governor.load,
        dragging: r.governor.dragging,
        left_behind: o.left_behind,
        yielding: r.governor.yielding,
        out_of_service: r.governor.out_of_service,
    }
}
