//! The lockstep loop over Unix domain sockets, as the peer baseline of `longwall bench lockstep`:
//! the same plant (engine with remote drivers) and the same per-support logic in N processes, but
//! each tick's measurement goes out and its command comes back over one socket per support, and
//! the socket's blocking read is the wake-up. (The neighbour's estimate is not exchanged: the
//! face runs without cooperation here, one message each way per support-tick.)

use std::io::{Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command as Process, ExitCode, Stdio};

use anyhow::{Context, Result, bail};
use clap::Args;
use engine::{Supports, TickInput, TickOutputs};
use runtime::ticks::{self, LoopOutcome, Pace};

/// Frames: a measurement is (tick u64, position f64), a command (tick u64, u f64, z 4×f64,
/// phi_hat f64, active u64), little-endian, padded to the wire types' sizes (56 and 96 bytes)
/// so both transports move as many bytes.
const MEASUREMENT_FRAME: usize = 56;
const COMMAND_FRAME: usize = 96;

#[derive(Debug, Clone, Args)]
pub struct UdsPeerArgs {
    #[arg(long)]
    pub socket: PathBuf,
    #[arg(long)]
    pub config: PathBuf,
    #[arg(long)]
    pub id: usize,
}

fn f64_at(b: &[u8], at: usize) -> f64 {
    let mut x = [0u8; 8];
    x.copy_from_slice(&b[at..at + 8]);
    f64::from_le_bytes(x)
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    let mut x = [0u8; 8];
    x.copy_from_slice(&b[at..at + 8]);
    u64::from_le_bytes(x)
}

/// The support side: one controller behind a socket.
pub fn peer(args: &UdsPeerArgs) -> Result<ExitCode> {
    let config = runtime::config::load(&args.config)?;
    let controller = engine::build_controller(&config, args.id, &control::Registry::new())?
        .context("open-loop has no controllers")?;
    let mut logic = engine::support::SupportLogic::new(&config, args.id, controller);
    let mut stream = UnixStream::connect(&args.socket)
        .with_context(|| format!("cannot connect to {}", args.socket.display()))?;
    stream.write_all(&(args.id as u64).to_le_bytes())?;
    let mut inbox = [0u8; MEASUREMENT_FRAME];
    let mut reply = [0u8; COMMAND_FRAME];
    while stream.read_exact(&mut inbox).is_ok() {
        let tick = u64_at(&inbox, 0);
        let (out, _) = logic.step(tick, config.tick_time_s(tick), f64_at(&inbox, 8), [None; 2]);
        reply[..8].copy_from_slice(&tick.to_le_bytes());
        reply[8..16].copy_from_slice(&out.command_v.to_le_bytes());
        for (i, z) in out.estimate.z.iter().enumerate() {
            reply[16 + 8 * i..24 + 8 * i].copy_from_slice(&z.to_le_bytes());
        }
        reply[48..56].copy_from_slice(&out.estimate.phi_hat.to_le_bytes());
        reply[56..64].copy_from_slice(&u64::from(out.active).to_le_bytes());
        stream.write_all(&reply)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// The plant's side: one socket per support, the measurement out and the command back.
#[derive(Debug)]
struct SocketSupports {
    streams: Vec<UnixStream>,
}

impl Supports for SocketSupports {
    type Error = anyhow::Error;

    fn exchange(
        &mut self,
        input: TickInput<'_>,
        out: &mut TickOutputs,
        meanwhile: &mut dyn FnMut() -> Result<()>,
    ) -> Result<()> {
        let mut frame = [0u8; MEASUREMENT_FRAME];
        let mut reply = [0u8; COMMAND_FRAME];
        for (s, y) in self.streams.iter_mut().zip(input.measurements) {
            frame[..8].copy_from_slice(&input.tick.to_le_bytes());
            frame[8..16].copy_from_slice(&y.to_le_bytes());
            s.write_all(&frame)?;
        }
        meanwhile()?;
        for (s, o) in self.streams.iter_mut().zip(out.outputs.iter_mut()) {
            s.read_exact(&mut reply)?;
            o.command_v = f64_at(&reply, 8);
            o.estimate.z = std::array::from_fn(|i| f64_at(&reply, 16 + 8 * i));
            o.estimate.phi_hat = f64_at(&reply, 48);
            o.active = u64_at(&reply, 56) != 0;
        }
        Ok(())
    }
}

/// N peers connected to a listening socket, each having sent its id.
fn connect_peers(config_path: &Path, n: usize) -> Result<(Vec<Child>, Vec<UnixStream>)> {
    let socket =
        std::env::temp_dir().join(format!("longwall-uds-lockstep-{}.sock", std::process::id()));
    let _ = std::fs::remove_file(&socket);
    let listener =
        UnixListener::bind(&socket).with_context(|| format!("cannot bind {}", socket.display()))?;
    let exe = std::env::current_exe().context("cannot locate longwall")?;
    let mut children = Vec::with_capacity(n);
    for j in 0..n {
        children.push(
            Process::new(&exe)
                .args(["bench", "lockstep-uds-peer", "--socket"])
                .arg(&socket)
                .arg("--config")
                .arg(config_path)
                .args(["--id", &j.to_string()])
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .spawn()
                .context("cannot start a socket peer")?,
        );
    }
    let mut streams: Vec<Option<UnixStream>> = (0..n).map(|_| None).collect();
    for _ in 0..n {
        let (mut s, _) = listener.accept().context("a socket peer did not connect")?;
        let mut id = [0u8; 8];
        s.read_exact(&mut id)?;
        let id = u64::from_le_bytes(id) as usize;
        if id >= n || streams[id].is_some() {
            bail!("socket peer sent a bad id {id}");
        }
        streams[id] = Some(s);
    }
    let _ = std::fs::remove_file(&socket);
    let streams = streams
        .into_iter()
        .map(|s| s.context("a peer is missing"))
        .collect::<Result<_>>()?;
    Ok((children, streams))
}

/// The lockstep loop of `config` (written to `config_path` for the peers) over sockets, its
/// trace into `dir`.
pub fn lockstep(
    config: scenario::ValidConfig,
    config_path: &Path,
    dir: &Path,
) -> Result<LoopOutcome> {
    let (children, streams) = connect_peers(config_path, config.face.supports)?;
    let mut supports = SocketSupports { streams };
    let mut engine = engine::Engine::external(config)?;
    let mut trace = runtime::rundir::TraceWriter::create(dir)?;
    let never = std::sync::atomic::AtomicBool::new(false);
    let outcome = ticks::run(
        &mut engine,
        &mut supports,
        &mut trace,
        Pace::AsFast,
        &never,
        &mut runtime::progress::Silent,
    );
    drop(supports);
    for mut c in children {
        let _ = c.wait();
    }
    trace.finish()?;
    outcome
}
