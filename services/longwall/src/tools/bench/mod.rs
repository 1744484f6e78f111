//! `longwall bench`: benchmarks of the runtime, each writing `bench.json` (one schema:
//! `bench`, `command`, `machine`, `results`), `bench.csv` of raw samples, and a plot.
//! - [`lockstep`]: ticks per second of the lockstep loop with N support processes, against
//!   the in-process engine (the lower bound) and the same loop over Unix sockets;
//! - [`realtime`]: a face on the wall clock: deadline misses, loop latency, command age;
//! - [`latency`]: one exchange plant → support → plant, the wire against a Unix socket;
//! - [`hosts`]: a face split over two hosts (Zenoh between them) against one host;
//! - [`pass`]: one pass of the `longwall` face with the economies and without them.

mod common;
pub mod floor;
pub mod hosts;
pub mod latency;
pub mod lockstep;
pub mod pass;
pub mod realtime;
pub mod uds;

use std::process::ExitCode;

use anyhow::Result;
use clap::Subcommand;

#[derive(Debug, Clone, Subcommand)]
pub enum BenchCommand {
    /// The lockstep loop with N support processes against the in-process engine.
    Lockstep(lockstep::LockstepArgs),
    /// A face in real-time mode: deadline misses, command age and loop latency.
    Realtime(realtime::RealtimeArgs),
    /// One exchange plant → support → plant: the project's wire against a Unix socket.
    Latency(latency::LatencyArgs),
    /// A face over two hosts (loopback, network namespaces, delay, loss) against one host.
    Hosts(hosts::HostsArgs),
    /// One pass of a preset with the economies (`--economy hold,coarse` unless told) and
    /// without: wall times, their ratio, and what the approximations moved.
    Pass(pass::PassArgs),
    /// The far side of `bench latency` (started by it).
    #[command(hide = true)]
    LatencyPeer(latency::PeerArgs),
    /// A support behind a Unix socket for the lockstep baseline (started by `bench lockstep`).
    #[command(hide = true)]
    LockstepUdsPeer(uds::UdsPeerArgs),
    /// A process that only completes generations, for the lockstep's floor.
    #[command(hide = true)]
    LockstepFloorPeer(floor::FloorPeerArgs),
}

pub fn run(command: &BenchCommand) -> Result<ExitCode> {
    match command {
        BenchCommand::Lockstep(args) => lockstep::run(args),
        BenchCommand::Realtime(args) => realtime::run(args),
        BenchCommand::Latency(args) => latency::run(args),
        BenchCommand::Hosts(args) => hosts::run(args),
        BenchCommand::Pass(args) => pass::run(args),
        BenchCommand::LatencyPeer(args) => latency::peer(args),
        BenchCommand::LockstepUdsPeer(args) => uds::peer(args),
        BenchCommand::LockstepFloorPeer(args) => floor::peer(args),
    }
}
