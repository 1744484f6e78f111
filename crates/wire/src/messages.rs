//! The message types. Layouts are checked at compile time; a C++ or Python peer matches them by
//! type name, size and alignment only, so the field order documented here is the contract.

use iceoryx2::prelude::ZeroCopySend;

/// Version of the protocol as a whole; every message carries it.
pub const PROTOCOL_VERSION: u32 = 3;

/// Measurement flags.
pub const MEASUREMENT_SAFE: u32 = 1;
pub const MEASUREMENT_STOP: u32 = 2;

/// Plant → support j, one entry per support in the tick's measurement slice.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("longwall::Measurement.v2")]
#[repr(C)]
pub struct Measurement {
    pub protocol: u32,
    pub support: u32,
    pub fingerprint: u64,
    pub tick: u64,
    pub t_s: f64,
    /// The sensor's reading, m.
    pub position_m: f64,
    /// The last valid command the plant applied for this support, V: a restarted support
    /// resumes from it without a bump.
    pub last_command_v: f64,
    /// [`MEASUREMENT_SAFE`]: hold the valve centred; [`MEASUREMENT_STOP`]: the run is over.
    pub flags: u32,
    pub reserved: u32,
}

/// What a support says about its command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u32)]
pub enum CommandStatus {
    Ok = 0,
    Saturated = 1,
    Degraded = 2,
    Stopping = 3,
}

impl CommandStatus {
    pub fn from_u32(value: u32) -> Option<Self> {
        match value {
            0 => Some(Self::Ok),
            1 => Some(Self::Saturated),
            2 => Some(Self::Degraded),
            3 => Some(Self::Stopping),
            _ => None,
        }
    }
}

/// Support j → plant: the valve command for one tick, with the estimate it was computed from
/// (the plant records both in the trace).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("longwall::Command.v2")]
#[repr(C)]
pub struct Command {
    pub protocol: u32,
    pub support: u32,
    pub fingerprint: u64,
    pub tick: u64,
    pub t_s: f64,
    /// Valve voltage u, V.
    pub command_v: f64,
    /// A [`CommandStatus`] as u32.
    pub status: u32,
    /// 1 while the support pushes.
    pub active: u32,
    /// ẑ1..ẑ4 the command was computed from.
    pub z: [f64; 4],
    pub phi_hat: f64,
    /// 1 when the previous neighbour's estimate of tick k−1 was missing (stale) this tick.
    pub neighbour_stale: u32,
    /// With status degraded: 1 sensor missing, 2 sensor stuck; else 0.
    pub degradation: u32,
}

/// Support j → support j+1 and monitors: the state estimate of one tick.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("longwall::Estimate.v1")]
#[repr(C)]
pub struct Estimate {
    pub protocol: u32,
    pub support: u32,
    pub fingerprint: u64,
    pub tick: u64,
    pub t_s: f64,
    /// ẑ1..ẑ4: position m, velocity m/s, acceleration m/s², jerk m/s³.
    pub z: [f64; 4],
    /// Φ̂, m/s³.
    pub phi_hat: f64,
    /// Valve command u, V.
    pub command_v: f64,
    /// 1 while the support pushes (the cooperative switch of its neighbour).
    pub active: u32,
    pub reserved: u32,
}

const _: () = {
    assert!(core::mem::size_of::<Measurement>() == 56);
    assert!(core::mem::align_of::<Measurement>() == 8);
    assert!(core::mem::size_of::<Command>() == 96);
    assert!(core::mem::align_of::<Command>() == 8);
    assert!(core::mem::size_of::<Estimate>() == 88);
    assert!(core::mem::align_of::<Estimate>() == 8);
};
