//! The message types, their construction from the domain's values and their decoding back.
//! Layouts are checked at compile time; a C++ or Python peer matches them by type name, size and
//! alignment only, so the field order documented here is the contract (docs/architecture.md
//! lists it for other languages).

use control::governor::GovernorReport;
use control::{ControlOutput, Degradation, Estimate as DomainEstimate, NeighbourEstimate};
use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// Version of the protocol as a whole; every message carries it.
pub const PROTOCOL_VERSION: u32 = 4;

/// What every message starts with: who sent it, for which run, for which tick.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("longwall::Header.v1")]
#[repr(C)]
pub struct Header {
    pub protocol: u32,
    pub support: u32,
    /// The config fingerprint of the run (`ValidConfig::fingerprint`).
    pub fingerprint: u64,
    /// The run id the plant drew at start-up; 0 before a support has learnt it.
    pub run: u64,
    pub tick: u64,
    /// Simulated time of the tick, s.
    pub t_s: f64,
}

impl Header {
    pub fn new(support: usize, fingerprint: u64, run: u64, tick: u64, t_s: f64) -> Self {
        Self {
            protocol: PROTOCOL_VERSION,
            support: support as u32,
            fingerprint,
            run,
            tick,
            t_s,
        }
    }
}

/// Plant → support j, one entry per support in the tick's measurement slice.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("longwall::Measurement.v3")]
#[repr(C)]
pub struct Measurement {
    pub header: Header,
    /// The sensor's reading, m (NaN while the sensor gives none).
    pub position_m: f64,
    /// The last valid command the plant applied for this support, V: a restarted support
    /// resumes from it without a bump.
    pub last_command_v: f64,
    /// Ticks the plant has gone without a valid command from this support (0: it had one last
    /// tick); a support taking over learns how long its ram was held.
    pub missed_ticks: u32,
    pub reserved: u32,
}

/// What a support says about its command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum CommandStatus {
    Ok = 0,
    /// The controller's command was limited to the valve's range.
    Saturated = 1,
    /// Safe state after a sensor fault: valve centred.
    Degraded = 2,
    /// The support is going away (stop signal, or its plant is gone): valve centred. The plant
    /// stops waiting for it at once instead of after the liveness timeout.
    Stopping = 3,
}

/// Why a support is in the safe state, on the wire.
const DEGRADATION_NONE: u32 = 0;
const DEGRADATION_MISSING: u32 = 1;
const DEGRADATION_STUCK: u32 = 2;

fn degradation_code(d: Option<Degradation>) -> u32 {
    match d {
        None => DEGRADATION_NONE,
        Some(Degradation::SensorMissing) => DEGRADATION_MISSING,
        Some(Degradation::SensorStuck) => DEGRADATION_STUCK,
    }
}

/// Support j → plant: the valve command for one tick, with the estimate it was computed from
/// (the plant records both in the trace).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("longwall::Command.v3")]
#[repr(C)]
pub struct Command {
    pub header: Header,
    /// Valve voltage u, V.
    pub command_v: f64,
    /// ẑ1..ẑ4 the command was computed from.
    pub z: [f64; 4],
    pub phi_hat: f64,
    /// A [`CommandStatus`] as u32.
    pub status: u32,
    /// The reference position the controller tracked, m (NaN: none).
    pub reference_m: f64,
    /// With status degraded: 1 sensor missing, 2 sensor stuck; else 0.
    pub degradation: u32,
    /// 1 while the support pushes.
    pub active: u32,
    /// 1 when the previous neighbour's estimate of tick k−1 was missing (stale) this tick.
    pub neighbour_stale: u32,
    pub reserved: u32,
}

/// Support j → its neighbours and monitors: the state estimate of one tick.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("longwall::Estimate.v2")]
#[repr(C)]
pub struct Estimate {
    pub header: Header,
    /// ẑ1..ẑ4: position m, velocity m/s, acceleration m/s², jerk m/s³.
    pub z: [f64; 4],
    /// Φ̂, m/s³.
    pub phi_hat: f64,
    /// Valve command u, V.
    pub command_v: f64,
    /// The planned position y_d of this tick, m.
    pub planned_m: f64,
    /// The reference the support tracks (the plan as its governor shaped it), m (NaN: none).
    pub reference_m: f64,
    /// The bend at this support's node the support estimates, rad (NaN: none, at the face's
    /// ends or without both neighbours).
    pub bend_rad: f64,
    /// How far along its plan the support is, τ: the plan time its reference stands at, s
    /// (NaN: none).
    pub plan_time_s: f64,
    /// [`ESTIMATE_ACTIVE`] | [`ESTIMATE_DEGRADED`] | [`ESTIMATE_HOLDING`].
    pub flags: u32,
    pub reserved: u32,
}

/// Estimate flags: the support pushes (the paper's cooperative switch of its neighbour).
pub const ESTIMATE_ACTIVE: u32 = 1;
/// The support is in the safe state after a sensor fault: its ram holds where it is.
pub const ESTIMATE_DEGRADED: u32 = 2;
/// The support's governor is slowing or holding its plan.
pub const ESTIMATE_HOLDING: u32 = 4;

/// Plant → monitors, once at start and kept for late subscribers: what the face is.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("longwall::FaceDescription.v1")]
#[repr(C)]
pub struct FaceDescription {
    pub protocol: u32,
    pub supports: u32,
    pub fingerprint: u64,
    pub run: u64,
    /// Control period, s.
    pub dt_control_s: f64,
    /// Ticks in the run.
    pub ticks: u64,
    /// pid of the plant.
    pub plant_pid: u32,
    pub reserved: u32,
}

impl FaceDescription {
    pub fn new(supports: usize, fingerprint: u64, run: u64, dt_control_s: f64, ticks: u64) -> Self {
        Self {
            protocol: PROTOCOL_VERSION,
            supports: supports as u32,
            fingerprint,
            run,
            dt_control_s,
            ticks,
            plant_pid: std::process::id(),
            reserved: 0,
        }
    }
}

const _: () = {
    assert!(core::mem::size_of::<FaceDescription>() == 48);
    assert!(core::mem::size_of::<Header>() == 40);
    assert!(core::mem::size_of::<Measurement>() == 64);
    assert!(core::mem::align_of::<Measurement>() == 8);
    assert!(core::mem::size_of::<Command>() == 120);
    assert!(core::mem::align_of::<Command>() == 8);
    assert!(core::mem::size_of::<Estimate>() == 128);
    assert!(core::mem::align_of::<Estimate>() == 8);
};

/// What a receiver expects of a message: this protocol, this run, this config.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Expect {
    pub fingerprint: u64,
    pub run: u64,
}

/// Why a message was refused.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum Rejected {
    #[error("protocol {found} (this build speaks {PROTOCOL_VERSION})")]
    Protocol { found: u32 },
    #[error("config fingerprint {found:016x} is not this run's")]
    Fingerprint { found: u64 },
    #[error("run id {found:016x} is not this run's")]
    Run { found: u64 },
    #[error("message for tick {found} during tick {expected}")]
    Tick { found: u64, expected: u64 },
    #[error("unknown command status {0}")]
    Status(u32),
    #[error("unknown degradation code {0}")]
    Degradation(u32),
    #[error("non-finite command {0}")]
    NotFinite(f64),
    #[error("command {command_v} V beyond the valve limit ±{limit_v} V")]
    BeyondLimit { command_v: f64, limit_v: f64 },
}

impl Header {
    /// Protocol, config and run checks every receiver makes.
    pub fn check(&self, expect: Expect) -> Result<(), Rejected> {
        if self.protocol != PROTOCOL_VERSION {
            Err(Rejected::Protocol {
                found: self.protocol,
            })
        } else if self.fingerprint != expect.fingerprint {
            Err(Rejected::Fingerprint {
                found: self.fingerprint,
            })
        } else if self.run != expect.run {
            Err(Rejected::Run { found: self.run })
        } else {
            Ok(())
        }
    }
}

impl Measurement {
    pub fn new(header: Header, position_m: f64, last_command_v: f64, missed_ticks: u32) -> Self {
        Self {
            header,
            position_m,
            last_command_v,
            missed_ticks,
            reserved: 0,
        }
    }
}

/// A command decoded and checked: the domain output and what the support reported with it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DecodedCommand {
    pub tick: u64,
    pub output: ControlOutput,
    pub status: CommandStatus,
    pub degradation: Option<Degradation>,
    pub neighbour_stale: bool,
}

impl Command {
    /// The command of one tick from the controller's output.
    pub fn new(
        header: Header,
        out: &ControlOutput,
        degradation: Option<Degradation>,
        neighbour_stale: bool,
    ) -> Self {
        let status = if out.degraded {
            CommandStatus::Degraded
        } else if out.saturated {
            CommandStatus::Saturated
        } else {
            CommandStatus::Ok
        };
        Self {
            header,
            command_v: out.command_v,
            z: out.estimate.z,
            phi_hat: out.estimate.phi_hat,
            reference_m: out.reference_m.unwrap_or(f64::NAN),
            status: status as u32,
            degradation: degradation_code(degradation),
            active: u32::from(out.active),
            neighbour_stale: u32::from(neighbour_stale),
            reserved: 0,
        }
    }

    /// The safe state of a support that is going away: valve centred, status `Stopping`.
    pub fn stopping(header: Header) -> Self {
        Self {
            status: CommandStatus::Stopping as u32,
            ..Self::new(header, &ControlOutput::default(), None, false)
        }
    }

    /// Decode and check a command for `tick`. In real time a late command (for an earlier
    /// tick) is still the newest the plant holds (`late_ok`); in lockstep only this tick's
    /// counts; a `Stopping` one counts for any tick. A command beyond `limit_v` or not finite is
    /// refused.
    pub fn decode(
        &self,
        expect: Expect,
        tick: u64,
        limit_v: f64,
        late_ok: bool,
    ) -> Result<DecodedCommand, Rejected> {
        self.header.check(expect)?;
        let found = self.header.tick;
        let status = match self.status {
            0 => CommandStatus::Ok,
            1 => CommandStatus::Saturated,
            2 => CommandStatus::Degraded,
            3 => CommandStatus::Stopping,
            other => return Err(Rejected::Status(other)),
        };
        // A support going away says so for whatever tick the plant is at.
        if status != CommandStatus::Stopping && (found > tick || (found < tick && !late_ok)) {
            return Err(Rejected::Tick {
                found,
                expected: tick,
            });
        }
        let degradation = match self.degradation {
            DEGRADATION_NONE => None,
            DEGRADATION_MISSING => Some(Degradation::SensorMissing),
            DEGRADATION_STUCK => Some(Degradation::SensorStuck),
            other => return Err(Rejected::Degradation(other)),
        };
        if !self.command_v.is_finite() {
            return Err(Rejected::NotFinite(self.command_v));
        }
        if self.command_v.abs() > limit_v {
            return Err(Rejected::BeyondLimit {
                command_v: self.command_v,
                limit_v,
            });
        }
        Ok(DecodedCommand {
            tick: found,
            output: ControlOutput {
                command_v: self.command_v,
                estimate: DomainEstimate {
                    z: self.z,
                    phi_hat: self.phi_hat,
                },
                active: self.active != 0,
                saturated: status == CommandStatus::Saturated,
                degraded: status == CommandStatus::Degraded,
                reference_m: Some(self.reference_m).filter(|r| r.is_finite()),
            },
            status,
            degradation,
            neighbour_stale: self.neighbour_stale != 0,
        })
    }
}

impl Estimate {
    /// A support's estimate of one tick: its output, its plan's position, and what its
    /// governor reported (the bend at its node, whether it holds).
    pub fn new(
        header: Header,
        out: &ControlOutput,
        planned_m: f64,
        report: &GovernorReport,
    ) -> Self {
        let flag = |on: bool, f: u32| if on { f } else { 0 };
        Self {
            header,
            z: out.estimate.z,
            phi_hat: out.estimate.phi_hat,
            command_v: out.command_v,
            planned_m,
            reference_m: out.reference_m.unwrap_or(f64::NAN),
            bend_rad: report.bend_rad.unwrap_or(f64::NAN),
            plan_time_s: report.plan_time_s.unwrap_or(f64::NAN),
            flags: flag(out.active, ESTIMATE_ACTIVE)
                | flag(out.degraded, ESTIMATE_DEGRADED)
                | flag(report.holding, ESTIMATE_HOLDING),
            reserved: 0,
        }
    }

    /// What a neighbour reads of it.
    pub fn neighbour(&self) -> NeighbourEstimate {
        NeighbourEstimate {
            t_s: self.header.t_s,
            estimate: DomainEstimate {
                z: self.z,
                phi_hat: self.phi_hat,
            },
            active: self.flags & ESTIMATE_ACTIVE != 0,
            bend_rad: Some(self.bend_rad).filter(|b| b.is_finite()),
            plan_time_s: Some(self.plan_time_s).filter(|t| t.is_finite()),
            degraded: self.flags & ESTIMATE_DEGRADED != 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn output() -> ControlOutput {
        ControlOutput {
            command_v: -3.25,
            estimate: DomainEstimate {
                z: [0.1, -0.2, 0.3, -0.4],
                phi_hat: 12.5,
            },
            active: true,
            saturated: true,
            degraded: false,
            reference_m: Some(0.25),
        }
    }

    const EXPECT: Expect = Expect {
        fingerprint: 7,
        run: 99,
    };

    #[test]
    fn a_command_round_trips_through_the_wire() {
        let out = output();
        let c = Command::new(Header::new(3, 7, 99, 12, 0.012), &out, None, true);
        let d = c.decode(EXPECT, 12, 10.0, false).expect("valid");
        assert_eq!(d.output, out);
        assert_eq!(d.status, CommandStatus::Saturated);
        assert!(d.neighbour_stale);
        assert_eq!(d.degradation, None);
        let degraded = ControlOutput::degraded(out.estimate);
        let c = Command::new(
            Header::new(3, 7, 99, 12, 0.012),
            &degraded,
            Some(Degradation::SensorStuck),
            false,
        );
        let d = c.decode(EXPECT, 12, 10.0, false).expect("valid");
        assert_eq!(d.output, degraded);
        assert_eq!(
            (d.status, d.degradation),
            (CommandStatus::Degraded, Some(Degradation::SensorStuck))
        );
        let s = Command::stopping(Header::new(3, 7, 99, 13, 0.0));
        assert_eq!(
            s.decode(EXPECT, 12, 10.0, false).expect("valid").status,
            CommandStatus::Stopping,
            "a support going away says so for whatever tick"
        );
    }

    #[test]
    fn an_estimate_round_trips_to_the_neighbour() {
        let out = output();
        let report = GovernorReport {
            bend_rad: Some(0.01),
            holding: true,
            plan_time_s: Some(0.004),
        };
        let e = Estimate::new(Header::new(2, 7, 99, 5, 0.005), &out, 0.3, &report);
        let n = e.neighbour();
        assert_eq!((n.t_s, n.estimate, n.active), (0.005, out.estimate, true));
        assert_eq!(
            (n.bend_rad, n.plan_time_s, n.degraded),
            (Some(0.01), Some(0.004), false)
        );
        assert_eq!(e.flags, ESTIMATE_ACTIVE | ESTIMATE_HOLDING);
        assert_eq!((e.planned_m, e.reference_m), (0.3, 0.25));
        let idle = Estimate::new(
            Header::new(0, 7, 99, 5, 0.005),
            &ControlOutput::degraded(out.estimate),
            0.3,
            &GovernorReport::default(),
        );
        let n = idle.neighbour();
        assert!(n.degraded && !n.active && n.bend_rad.is_none() && idle.reference_m.is_nan());
        assert!(n.plan_time_s.is_none());
    }

    #[test]
    fn bad_commands_are_named() {
        let good = Command::new(Header::new(0, 7, 99, 5, 0.0), &output(), None, false);
        assert!(good.decode(EXPECT, 5, 10.0, false).is_ok());
        assert!(
            good.decode(EXPECT, 6, 10.0, true).is_ok(),
            "late but the newest"
        );
        let with = |f: &dyn Fn(&mut Command)| {
            let mut c = good;
            f(&mut c);
            c.decode(EXPECT, 5, 10.0, false)
                .expect_err("refused")
                .to_string()
        };
        for (why, needle) in [
            (with(&|c| c.command_v = f64::NAN), "non-finite"),
            (with(&|c| c.command_v = -10.5), "valve limit"),
            (with(&|c| c.header.tick = 4), "tick 4"),
            (with(&|c| c.header.tick = 6), "tick 6"),
            (with(&|c| c.header.fingerprint = 8), "fingerprint"),
            (with(&|c| c.header.run = 1), "run id"),
            (with(&|c| c.header.protocol = 1), "protocol"),
            (with(&|c| c.status = 9), "status 9"),
            (with(&|c| c.degradation = 7), "degradation code 7"),
        ] {
            assert!(why.contains(needle), "{why}");
        }
    }
}
