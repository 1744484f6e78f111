//! A controller in another process (`controller.kind = "external"`): each tick the support
//! hands its input to that process over iceoryx2 (`wire::external`) and applies its answer.
//! Registered in every registry the runtime and `longwall` use, under
//! `control::custom::EXTERNAL`, so it runs wherever a custom controller runs: in `sim`, in
//! each support process, on every host.
//!
//! Lockstep stays deterministic: a support waits for its answer (up to
//! `controller.external.answer_timeout_ms`), and the answer is a function of what it asked. No
//! answer in that time (the process was killed, or hangs) takes the controller out of service
//! for the rest of the run: the support's safe state, named and counted like a panic. On the
//! wall clock an answer later than 0.8 of the control period is a miss: that tick gets the safe
//! command, and only misses that last the answer timeout take the controller out. Its state
//! lives in the other process, so a checkpoint holds nothing of it.

use std::time::{Duration, Instant};

use control::controller::{ControlInput, ControlOutput, Controller, Estimate, Takeover};
use control::{Registry, Setup, SupportController};
use scenario::config::ExternalController;
use wire::external::{ExternalAnswer, ExternalClient, ExternalRequest};

/// How often a support probes for its controller process at start.
const PROBE_EVERY: Duration = Duration::from_millis(50);

/// `registry` with the link to external controllers added.
pub fn register(registry: Registry) -> Registry {
    registry.with(control::custom::EXTERNAL, build)
}

fn build(setup: &Setup<'_>) -> Result<Box<dyn SupportController>, String> {
    let params: ExternalController = setup
        .table
        .clone()
        .try_into()
        .map_err(|e: toml::de::Error| e.message().to_owned())?;
    let client = ExternalClient::open(&params.channel, setup.support).map_err(|e| e.to_string())?;
    let probe = ExternalRequest {
        support: setup.support as u32,
        probe: 1,
        dt_s: setup.dt_s,
        command_limit_v: setup.command_limit_v,
        ..ExternalRequest::default()
    };
    // A request reaches only the servers there when it is sent: the probe goes again every
    // 50 ms until one answers or the start-up timeout has passed.
    let deadline = Instant::now() + Duration::from_secs_f64(params.startup_timeout_s);
    let mut answered = None;
    while answered.is_none() && Instant::now() < deadline {
        let wait = PROBE_EVERY.min(deadline.saturating_duration_since(Instant::now()));
        answered = client.ask(probe, wait).map_err(|e| e.to_string())?;
    }
    match answered {
        Some(_) => Ok(Box::new(External {
            support: setup.support,
            dt_s: setup.dt_s,
            command_limit_v: setup.command_limit_v,
            answer_timeout: Duration::from_secs_f64(params.answer_timeout_ms / 1e3),
            realtime: setup.realtime,
            late_since: None,
            client,
            takeover: None,
            fault: None,
        })),
        None => Err(format!(
            "controller.external.startup_timeout_s: no process answered on `{}` within {} s; start it first (for example `python3 examples/python/controller.py --channel {} --supports N`)",
            client.service(),
            params.startup_timeout_s,
            params.channel
        )),
    }
}

/// A support's link to its controller in another process.
#[derive(Debug)]
struct External {
    support: usize,
    dt_s: f64,
    command_limit_v: f64,
    answer_timeout: Duration,
    /// On the wall clock a tick's answer is due within the control period.
    realtime: bool,
    /// Since when its answers have been late, in real time.
    late_since: Option<Instant>,
    client: ExternalClient,
    /// Sent with the next request: a takeover's last command and blend length.
    takeover: Option<(f64, u32)>,
    fault: Option<String>,
}

impl External {
    fn request(&self, input: &ControlInput) -> ExternalRequest {
        let r = input.reference;
        let mut neighbour_z = [[f64::NAN; 5]; 2];
        let mut present = 0u32;
        for (i, n) in [input.neighbour, input.next].iter().enumerate() {
            if let Some(n) = n {
                present |= 1 << i;
                let e = n.estimate;
                neighbour_z[i] = [e.z[0], e.z[1], e.z[2], e.z[3], e.phi_hat];
            }
        }
        let (last_command_v, blend_ticks) = self.takeover.unwrap_or((0.0, 0));
        ExternalRequest {
            support: self.support as u32,
            probe: 0,
            tick: (input.t_s / self.dt_s).round() as u64,
            t_s: input.t_s,
            dt_s: self.dt_s,
            measured_position_m: input.measured_position_m,
            reference: [
                r.position_m,
                r.velocity_mps,
                r.acceleration_mps2,
                r.jerk_mps3,
            ],
            active: u32::from(input.active),
            takeover: u32::from(self.takeover.is_some()),
            last_command_v,
            blend_ticks,
            neighbours_present: present,
            neighbour_z,
            command_limit_v: self.command_limit_v,
        }
    }

    fn output(input: &ControlInput, a: &ExternalAnswer) -> ControlOutput {
        ControlOutput {
            command_v: a.command_v,
            estimate: Estimate {
                z: a.z,
                phi_hat: a.phi_hat,
            },
            active: input.active,
            saturated: a.saturated != 0,
            reference_m: Some(input.reference.position_m),
            ..ControlOutput::default()
        }
    }
}

impl Controller for External {
    fn step(&mut self, input: &ControlInput) -> ControlOutput {
        let request = self.request(input);
        // In lockstep the support waits for its answer; on the wall clock an answer later
        // than the period is a miss: the safe command for that tick (counted by the plant as a
        // safe tick), the controller kept in service until misses last the answer timeout.
        let wait = if self.realtime {
            // Within the tick, with a fifth of it left for the step and the command.
            Duration::from_secs_f64(0.8 * self.dt_s)
        } else {
            self.answer_timeout
        };
        let asked = Instant::now();
        match self.client.ask(request, wait) {
            Ok(Some(answer)) => {
                self.takeover = None;
                self.late_since = None;
                Self::output(input, &answer)
            }
            Ok(None)
                if self.realtime
                    && self.late_since.get_or_insert(asked).elapsed() < self.answer_timeout =>
            {
                let mut safe = ControlOutput::degraded(Estimate {
                    z: [input.measured_position_m, 0.0, 0.0, 0.0],
                    phi_hat: 0.0,
                });
                safe.active = input.active;
                safe
            }
            Ok(None) => {
                self.fault = Some(format!(
                    "no answer on `{}` within {} ms",
                    self.client.service(),
                    self.answer_timeout.as_secs_f64() * 1e3
                ));
                ControlOutput::degraded(Estimate::default())
            }
            Err(e) => {
                self.fault = Some(e.to_string());
                ControlOutput::degraded(Estimate::default())
            }
        }
    }

    fn resume(&mut self, takeover: &Takeover) {
        self.takeover = Some((takeover.last_command_v, takeover.blend_ticks));
    }

    fn nominal_input_gain(&self) -> Option<f64> {
        None
    }
}

impl SupportController for External {
    /// Its state is the other process's.
    fn save(&self) -> Vec<u8> {
        Vec::new()
    }

    fn restore(&mut self, _: &[u8]) -> Result<(), String> {
        Ok(())
    }

    fn fault(&self) -> Option<String> {
        self.fault.clone()
    }
}
