//! Controllers a user brings (`controller.kind = "custom"`): the [`SupportController`] trait a
//! law implements, the [`Setup`] it is built from, the [`Registry`] of names a binary fills
//! before it calls the longwall entry point, and [`Custom`], the live (or saved) controller
//! the engine steps beside the built-in ones. docs/custom.md walks from the trait to a run.
//!
//! A custom controller is stepped exactly where a built-in one is (the support's own logic,
//! shared by `sim` and every support process), so it runs in-process, as one process per
//! support and across hosts alike. A failing one does not stop the face: a panic or a
//! non-finite command puts its support into the safe state (valve centred) for the rest of
//! the run, and [`Custom::failure`] says why.

use std::collections::BTreeMap;
use std::fmt;
use std::panic::{AssertUnwindSafe, catch_unwind};

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::controller::{
    ControlInput, ControlOutput, Controller, Estimate, Takeover, limit_command,
};

/// One support's controller, as a user writes it: a [`Controller`] (stepped every control
/// tick, told to take over) whose state can be saved. Its whole life:
/// - built by its registered [`Build`] from its [`Setup`] (its own config table);
/// - stepped every control tick ([`Controller::step`]) with the support's input: the measured
///   position, the reference (the plan as the governor shaped it) and what both neighbours
///   published the tick before (`ControlInput::neighbour`, `ControlInput::next`);
/// - it publishes what it returns in [`ControlOutput::estimate`] (its neighbours read it);
/// - saved with [`Self::save`] into every checkpoint and, after its process was killed,
///   rebuilt from its setup and given the bytes back ([`Self::restore`]);
/// - told to take over ([`Controller::resume`]) after a restart or a sensor's return, from
///   where the ram stands, without a bump of the valve.
///
/// The built-in controllers (PI, NNOC, today's target-stroke practice) implement it too.
pub trait SupportController: Controller {
    /// Its whole state, as bytes of its own format.
    fn save(&self) -> Vec<u8>;
    /// Its state from what [`Self::save`] wrote; an error refuses the checkpoint (the support
    /// then starts afresh and takes over).
    fn restore(&mut self, state: &[u8]) -> Result<(), String>;
    /// Asked after every step: a reason here takes it out of service, as a panic would (an
    /// external controller that stopped answering, say).
    fn fault(&self) -> Option<String> {
        None
    }
}

/// What a custom controller is built from.
#[derive(Debug, Clone, Copy)]
pub struct Setup<'a> {
    /// Which support it controls (0-based) ...
    pub support: usize,
    /// ... of how many on the face.
    pub supports: usize,
    /// The control period, s.
    pub dt_s: f64,
    /// The valve's limit, V: every command is clamped to it.
    pub command_limit_v: f64,
    /// The face runs on the wall clock (`longwall run --mode realtime`), not in lockstep: a
    /// tick's command is due within the control period.
    pub realtime: bool,
    /// Its own keys of `[controller.custom]` (all but `name`).
    pub table: &'a toml::Table,
}

/// The registry's name of the runtime's link to a controller in another process
/// (`controller.kind = "external"`): every longwall binary holds it.
pub const EXTERNAL: &str = "longwall-external";

/// What builds a custom controller: its own errors name the key they refuse.
pub type Build = fn(&Setup<'_>) -> Result<Box<dyn SupportController>, String>;

/// The custom controllers a binary knows, by name.
#[derive(Debug, Clone, Default)]
pub struct Registry {
    builders: BTreeMap<String, Build>,
}

/// Why a custom controller could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CustomError {
    #[error(
        "controller.custom.name: no controller `{name}` is registered in this binary (it knows: {known})"
    )]
    Unknown { name: String, known: String },
    #[error("{} (support {support}): {reason}", table_of(name))]
    Refused {
        name: String,
        support: usize,
        reason: String,
    },
    #[error("controller.custom.name: the config names no custom controller")]
    Unnamed,
    #[error("controller.custom: the checkpoint holds `{found}`, the config names `{expected}`")]
    OtherController { found: String, expected: String },
}

/// The config table a controller's refusal is about.
fn table_of(name: &str) -> String {
    if name == EXTERNAL {
        "controller.external".to_owned()
    } else {
        format!("controller.custom (`{name}`)")
    }
}

impl Registry {
    /// A registry with no custom controllers.
    pub fn new() -> Self {
        Self::default()
    }

    /// This registry with `build` under `name` (a later one under the same name replaces it).
    pub fn with(mut self, name: &str, build: Build) -> Self {
        self.builders.insert(name.to_owned(), build);
        self
    }

    /// The names it holds, in order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.builders.keys().map(String::as_str)
    }

    /// Build `name` for one support.
    pub fn build(&self, name: &str, setup: &Setup<'_>) -> Result<Custom, CustomError> {
        let build = self
            .builders
            .get(name)
            .ok_or_else(|| CustomError::Unknown {
                name: name.to_owned(),
                known: {
                    // The runtime's own link is not a name a config gives.
                    let names: Vec<_> = self.names().filter(|n| *n != EXTERNAL).collect();
                    if names.is_empty() {
                        "none".to_owned()
                    } else {
                        names.join(", ")
                    }
                },
            })?;
        let controller = guarded(|| build(setup))
            .map_err(|p| format!("its build panicked: {p}"))
            .and_then(|r| r)
            .map_err(|reason| CustomError::Refused {
                name: name.to_owned(),
                support: setup.support,
                reason,
            })?;
        Ok(Custom {
            name: name.to_owned(),
            command_limit_v: setup.command_limit_v,
            last_estimate: Estimate::default(),
            state: State::Live(controller),
        })
    }
}

/// A custom controller as the engine holds it: live, or as a checkpoint saved it until
/// [`Custom::attach`] rebuilds it, or out of service.
pub struct Custom {
    name: String,
    /// The valve's limit its commands are clamped to, V.
    command_limit_v: f64,
    /// What it published last (kept in its safe state, as a support with a failed sensor keeps
    /// its last estimate).
    last_estimate: Estimate,
    state: State,
}

enum State {
    Live(Box<dyn SupportController>),
    /// Decoded from a checkpoint, not yet rebuilt.
    Saved(Vec<u8>),
    /// It panicked, commanded or published a non-finite number, or reported a fault: the
    /// support stays in its safe state for the rest of the run, across restarts too.
    Failed(String),
}

/// What a panic carried, as text.
fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic".to_owned())
}

/// Run `f`, a panic in it as its text.
fn guarded<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| panic_text(&*p))
}

impl Custom {
    /// Why it was taken out of service, if it was.
    pub fn failure(&self) -> Option<&str> {
        match &self.state {
            State::Failed(reason) => Some(reason),
            _ => None,
        }
    }

    /// A controller decoded from a checkpoint, rebuilt from the registry and given its saved
    /// state back; a live or failed one is left as it is.
    pub fn attach(&mut self, registry: &Registry, setup: &Setup<'_>) -> Result<(), CustomError> {
        let State::Saved(bytes) = &self.state else {
            return Ok(());
        };
        let bytes = bytes.clone();
        let mut fresh = registry.build(&self.name, setup)?;
        let refused = |reason: String| CustomError::Refused {
            name: self.name.clone(),
            support: setup.support,
            reason: format!("its checkpoint does not restore: {reason}"),
        };
        if let State::Live(controller) = &mut fresh.state {
            guarded(|| controller.restore(&bytes))
                .map_err(|p| format!("restore panicked: {p}"))
                .and_then(|r| r)
                .map_err(refused)?;
        }
        self.command_limit_v = fresh.command_limit_v;
        self.state = fresh.state;
        Ok(())
    }

    /// The name a checkpoint holds must be the config's.
    pub fn check_name(&self, expected: &str) -> Result<(), CustomError> {
        if self.name == expected {
            Ok(())
        } else {
            Err(CustomError::OtherController {
                found: self.name.clone(),
                expected: expected.to_owned(),
            })
        }
    }

    fn fail(&mut self, reason: String) -> ControlOutput {
        self.state = State::Failed(reason);
        ControlOutput::degraded(self.last_estimate)
    }

    /// Why `out` cannot be applied, if it cannot.
    fn unusable(out: &ControlOutput) -> Option<String> {
        let e = &out.estimate;
        if !out.command_v.is_finite() {
            Some(format!("commanded {} V", out.command_v))
        } else if !(e.z.iter().all(|z| z.is_finite()) && e.phi_hat.is_finite()) {
            Some(format!(
                "published a non-finite estimate {:?}, {}",
                e.z, e.phi_hat
            ))
        } else {
            None
        }
    }

    /// What a checkpoint holds of it: its state, or why it failed.
    fn saved(&self) -> SavedCustom {
        let state = match &self.state {
            State::Live(c) => guarded(|| c.save()).map_err(|p| format!("save panicked: {p}")),
            State::Saved(b) => Ok(b.clone()),
            State::Failed(reason) => Err(reason.clone()),
        };
        let (state, failed) = match state {
            Ok(bytes) => (Some(bytes), None),
            Err(reason) => (None, Some(reason)),
        };
        SavedCustom {
            name: self.name.clone(),
            state,
            failed,
            last_estimate: self.last_estimate,
        }
    }
}

impl Controller for Custom {
    fn step(&mut self, input: &ControlInput) -> ControlOutput {
        let outcome = match &mut self.state {
            State::Live(c) => guarded(|| {
                let out = c.step(input);
                (out, c.fault())
            }),
            // Never attached: a support process attaches before its first step; stepping it
            // anyway gets the safe state, not a guess.
            State::Saved(_) => {
                return self.fail("stepped before its checkpoint was restored".to_owned());
            }
            State::Failed(_) => return ControlOutput::degraded(self.last_estimate),
        };
        let at = input.t_s;
        match outcome {
            Err(panic) => self.fail(format!("panicked at t = {at:.3} s: {panic}")),
            Ok((_, Some(fault))) => self.fail(format!("{fault} (t = {at:.3} s)")),
            Ok((out, None)) => match Self::unusable(&out) {
                Some(why) => self.fail(format!("{why} at t = {at:.3} s")),
                None => {
                    let mut out = out;
                    let (limited, clamped) = limit_command(out.command_v, self.command_limit_v);
                    out.command_v = limited;
                    out.saturated |= clamped;
                    self.last_estimate = out.estimate;
                    out
                }
            },
        }
    }

    fn resume(&mut self, takeover: &Takeover) {
        if let State::Live(c) = &mut self.state
            && let Err(panic) = guarded(|| c.resume(takeover))
        {
            self.fail(format!("panicked taking over: {panic}"));
        }
    }

    fn nominal_input_gain(&self) -> Option<f64> {
        match &self.state {
            State::Live(c) => guarded(|| c.nominal_input_gain()).ok().flatten(),
            _ => None,
        }
    }
}

/// A clone is what a checkpoint takes: the controller's saved state (a live controller may hold
/// what cannot be copied, a link to another process), which steps only once attached.
impl Clone for Custom {
    fn clone(&self) -> Self {
        Self::from(self.saved())
    }
}

impl fmt::Debug for Custom {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut d = f.debug_struct("Custom");
        d.field("name", &self.name);
        match &self.state {
            State::Live(c) => d.field("live", c),
            State::Saved(b) => d.field("saved_bytes", &b.len()),
            State::Failed(reason) => d.field("failed", reason),
        };
        d.finish()
    }
}

/// Two custom controllers are equal when a checkpoint would hold the same of them.
impl PartialEq for Custom {
    fn eq(&self, other: &Self) -> bool {
        self.saved() == other.saved()
    }
}

/// On the wire of a checkpoint: its name and its own bytes, or why it failed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct SavedCustom {
    name: String,
    state: Option<Vec<u8>>,
    failed: Option<String>,
    last_estimate: Estimate,
}

impl From<SavedCustom> for Custom {
    fn from(saved: SavedCustom) -> Self {
        Self {
            name: saved.name,
            // Set again by `attach`, from the config.
            command_limit_v: f64::INFINITY,
            last_estimate: saved.last_estimate,
            state: match (saved.failed, saved.state) {
                (Some(reason), _) => State::Failed(reason),
                (None, bytes) => State::Saved(bytes.unwrap_or_default()),
            },
        }
    }
}

impl Serialize for Custom {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.saved().serialize(s)
    }
}

impl<'de> Deserialize<'de> for Custom {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        SavedCustom::deserialize(d).map(Self::from)
    }
}

/// The built-in controllers save their serde state with bincode 2 (the checkpoints' own codec).
macro_rules! saved_with_bincode {
    ($($t:ty),*) => {$(
        impl SupportController for $t {
            fn save(&self) -> Vec<u8> {
                bincode::serde::encode_to_vec(self, bincode::config::standard())
                    .unwrap_or_default()
            }

            fn restore(&mut self, state: &[u8]) -> Result<(), String> {
                let (restored, _) =
                    bincode::serde::decode_from_slice(state, bincode::config::standard())
                        .map_err(|e| e.to_string())?;
                *self = restored;
                Ok(())
            }
        }
    )*};
}

saved_with_bincode!(
    crate::pi::Pi,
    crate::nnoc::Nnoc,
    crate::target_stroke::TargetStroke
);

#[cfg(test)]
mod tests;
