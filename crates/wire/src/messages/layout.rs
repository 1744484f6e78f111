//! The message types as they lie in shared memory, their size checks, and the checks every
//! receiver makes of a header.

use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// Version of the protocol as a whole; every message carries it.
pub const PROTOCOL_VERSION: u32 = 9;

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

/// Plant → support j, one entry per support in the tick's measurement slice. Entry j also
/// carries support j's estimate of the tick before, from the command the plant took from it:
/// support j reads its neighbours' estimates from entries j − 1 and j + 1 of the slice it reads
/// anyway, so no support subscribes to another.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("longwall::Measurement.v5")]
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
    /// 1 when `previous` holds an estimate; 0 when the plant has none from this support yet.
    pub has_previous: u32,
    /// The newest estimate the plant took from this support (of tick k − 1 when it answered
    /// the last tick; older when it did not, which its neighbours read as stale).
    pub previous: Estimate,
    /// The face computer's correction of this support's next push, m (0: none; `alignment.mode
    /// = "offsets"`, set after each pass).
    pub alignment_m: f64,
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

/// Support j → plant (and monitors): the valve command for one tick, with the whole estimate
/// it was computed from. One sample per support per tick: the plant records the estimate in
/// the trace and hands it to the neighbours in the next tick's measurement slice.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("longwall::Command.v4")]
#[repr(C)]
pub struct Command {
    pub header: Header,
    /// Valve voltage u, V.
    pub command_v: f64,
    /// ẑ1..ẑ4 the command was computed from.
    pub z: [f64; 4],
    pub phi_hat: f64,
    /// The reference position the controller tracked, m (NaN: none).
    pub reference_m: f64,
    /// The planned position y_d of this tick, m.
    pub planned_m: f64,
    /// The bend at this support's node the support estimates, rad (NaN: none).
    pub bend_rad: f64,
    /// How far along its plan the support is, τ, s (NaN: none).
    pub plan_time_s: f64,
    /// A [`CommandStatus`] as u32.
    pub status: u32,
    /// With status degraded: 1 sensor missing, 2 sensor stuck; else 0.
    pub degradation: u32,
    /// [`ESTIMATE_ACTIVE`] | [`ESTIMATE_DEGRADED`] | [`ESTIMATE_HOLDING`] |
    /// [`ESTIMATE_STALLED`].
    pub flags: u32,
    /// 1 when the previous neighbour's estimate of tick k−1 was missing (stale) this tick.
    pub neighbour_stale: u32,
}

/// What a support's neighbours and monitors read of it: the state estimate of one tick, as
/// its command carried it (see [`Command::estimate`]).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("longwall::Estimate.v3")]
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
    /// [`ESTIMATE_ACTIVE`] | [`ESTIMATE_DEGRADED`] | [`ESTIMATE_HOLDING`] |
    /// [`ESTIMATE_STALLED`] | [`ESTIMATE_LOAD_HEAVY`] | [`ESTIMATE_LOAD_AT_LIMIT`] |
    /// [`ESTIMATE_DRAGGING`] | [`ESTIMATE_LEFT_BEHIND`] | [`ESTIMATE_YIELDING`] |
    /// [`ESTIMATE_LOWERED`] | [`ESTIMATE_OUT_OF_SERVICE`].
    pub flags: u32,
    pub reserved: u32,
}

/// Estimate flags: the support pushes (the paper's cooperative switch of its neighbour).
pub const ESTIMATE_ACTIVE: u32 = 1;
/// The support is in the safe state after a sensor fault: its ram holds where it is.
pub const ESTIMATE_DEGRADED: u32 = 2;
/// The support's governor is slowing or holding its plan.
pub const ESTIMATE_HOLDING: u32 = 4;
/// The support has declared its push stalled (no progress with its valve open) or given it
/// up: its neighbours leave it out of their interlocks.
pub const ESTIMATE_STALLED: u32 = 8;
/// The pan chain loads the support's node from `drag_slow_at` of the drag limit on: neighbours
/// slow (`control::PanLoad::Heavy`).
pub const ESTIMATE_LOAD_HEAVY: u32 = 16;
/// ... from `drag_hold_at` of it on: neighbours hold (`control::PanLoad::AtLimit`). Both load
/// bits clear: `Light`. A peer that sets neither is read as light.
pub const ESTIMATE_LOAD_AT_LIMIT: u32 = 32;
/// The support's governor drags a stalled neighbour (`control::GovernorReport::dragging`).
pub const ESTIMATE_DRAGGING: u32 = 64;
/// The support is stalled and was not freed within `left_behind_after_s`: its neighbours go
/// around it (`control::ControlOutput::left_behind`).
pub const ESTIMATE_LEFT_BEHIND: u32 = 128;
/// The support's governor is held by the bend around a neighbour gone around: its own
/// neighbours go around it in turn (`control::GovernorReport::yielding`).
pub const ESTIMATE_YIELDING: u32 = 256;
/// The support's shield is lowered for its advance: the plant holds its pan and the ram pulls
/// the shield (a face of many shears).
pub const ESTIMATE_LOWERED: u32 = 512;
/// The support is out of service for good (its controller failed, `controller-failed`): its
/// ram holds where it stands, and its neighbours go around it
/// (`control::GovernorReport::out_of_service`).
pub const ESTIMATE_OUT_OF_SERVICE: u32 = 1024;

/// Plant → monitors, once at start and kept for late subscribers: what the face is, with its
/// conveyor, so that a monitor can weigh bends against the free angle and forces against the
/// rating without the run's config (protocol 9; v1 had no conveyor).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("longwall::FaceDescription.v2")]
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
    /// The conveyor's pan length L, m (NaN: a face without a pan chain).
    pub pan_length_m: f64,
    /// A connector's free angle, rad (NaN: no pan chain).
    pub free_angle_rad: f64,
    /// A connector's rotational stiffness on its stop, N·m/rad (NaN: no pan chain).
    pub stop_stiffness_n_m_per_rad: f64,
    /// The connectors' rated load, N (NaN: none configured).
    pub rated_connector_load_n: f64,
    /// The load the governor's neighbours may put on a node to drag a stalled pan, N (the
    /// rating times `conveyor.drag_share_of_rating`; NaN: no drag).
    pub drag_limit_n: f64,
}

/// The conveyor as a monitor needs it ([`FaceDescription::with_chain`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainDescription {
    pub pan_length_m: f64,
    pub free_angle_rad: f64,
    pub stop_stiffness_n_m_per_rad: f64,
    pub rated_connector_load_n: Option<f64>,
    pub drag_limit_n: Option<f64>,
}

impl FaceDescription {
    /// A face without a pan chain (its conveyor fields NaN).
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
            pan_length_m: f64::NAN,
            free_angle_rad: f64::NAN,
            stop_stiffness_n_m_per_rad: f64::NAN,
            rated_connector_load_n: f64::NAN,
            drag_limit_n: f64::NAN,
        }
    }

    /// The same face with its conveyor.
    pub fn with_chain(self, chain: ChainDescription) -> Self {
        Self {
            pan_length_m: chain.pan_length_m,
            free_angle_rad: chain.free_angle_rad,
            stop_stiffness_n_m_per_rad: chain.stop_stiffness_n_m_per_rad,
            rated_connector_load_n: chain.rated_connector_load_n.unwrap_or(f64::NAN),
            drag_limit_n: chain.drag_limit_n.unwrap_or(f64::NAN),
            ..self
        }
    }

    /// The conveyor, if the face has a pan chain.
    pub fn chain(&self) -> Option<ChainDescription> {
        let finite = |x: f64| x.is_finite().then_some(x);
        Some(ChainDescription {
            pan_length_m: finite(self.pan_length_m)?,
            free_angle_rad: finite(self.free_angle_rad)?,
            stop_stiffness_n_m_per_rad: finite(self.stop_stiffness_n_m_per_rad)?,
            rated_connector_load_n: finite(self.rated_connector_load_n),
            drag_limit_n: finite(self.drag_limit_n),
        })
    }
}

const _: () = {
    assert!(core::mem::size_of::<FaceDescription>() == 88);
    assert!(core::mem::size_of::<Header>() == 40);
    assert!(core::mem::size_of::<Measurement>() == 200);
    assert!(core::mem::align_of::<Measurement>() == 8);
    assert!(core::mem::size_of::<Command>() == 136);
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
    pub fn new(
        header: Header,
        position_m: f64,
        last_command_v: f64,
        missed_ticks: u32,
        previous: Option<Estimate>,
    ) -> Self {
        Self {
            header,
            position_m,
            last_command_v,
            missed_ticks,
            has_previous: u32::from(previous.is_some()),
            previous: previous.unwrap_or(Estimate::NONE),
            alignment_m: 0.0,
        }
    }

    /// The same entry with the face computer's correction of the support's next push, m.
    pub fn with_alignment(self, alignment_m: f64) -> Self {
        Self {
            alignment_m,
            ..self
        }
    }

    /// The newest estimate the plant holds of this entry's support, if any.
    pub fn previous(&self) -> Option<Estimate> {
        (self.has_previous != 0).then_some(self.previous)
    }
}
