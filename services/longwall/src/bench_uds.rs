//! The lockstep loop over Unix domain sockets, as the peer baseline of `longwall bench lockstep`:
//! the same plant (engine with remote drivers) and the same per-support logic in N processes, but
//! each tick's measurement goes out and its command comes back over one socket per support, and
//! the socket's blocking read is the wake-up. (The neighbour's estimate is not exchanged: the
//! face runs without cooperation here, one message each way per support-tick.)

use std::io::{Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::PathBuf;
use std::process::{Command as Process, ExitCode, Stdio};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;
use scenario::summary::TickPercentiles;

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
    let config = crate::runtime::load_config(&args.config)?;
    let controller =
        engine::build_controller(&config, args.id).context("open-loop has no controllers")?;
    let mut logic = engine::support::SupportLogic::new(&config, args.id, controller);
    let mut stream = UnixStream::connect(&args.socket)
        .with_context(|| format!("cannot connect to {}", args.socket.display()))?;
    stream.write_all(&(args.id as u64).to_le_bytes())?;
    let mut inbox = [0u8; MEASUREMENT_FRAME];
    let mut reply = [0u8; COMMAND_FRAME];
    while stream.read_exact(&mut inbox).is_ok() {
        let tick = u64_at(&inbox, 0);
        let (out, _) = logic.step(tick, config.tick_time_s(tick), f64_at(&inbox, 8), None);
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

/// The plant side for a config of N supports: (ticks per second, tick-time percentiles).
pub fn lockstep(
    config: scenario::ValidConfig,
    config_path: &std::path::Path,
) -> Result<(f64, TickPercentiles, Vec<f64>)> {
    let n = config.face.supports;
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
                .args([
                    "bench",
                    "lockstep-uds-peer",
                    "--socket",
                    &socket.display().to_string(),
                    "--config",
                    &config_path.display().to_string(),
                    "--id",
                    &j.to_string(),
                ])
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
    let mut streams: Vec<UnixStream> = streams
        .into_iter()
        .map(|s| s.context("a peer is missing"))
        .collect::<Result<_>>()?;
    let mut engine = engine::Engine::remote(config.clone())?;
    let mut outputs = vec![control::ControlOutput::default(); n];
    let mut samples = Vec::with_capacity(config.ticks() as usize);
    let mut frame = [0u8; MEASUREMENT_FRAME];
    let mut reply = [0u8; COMMAND_FRAME];
    let started = Instant::now();
    while !engine.is_done() {
        let t = Instant::now();
        let k = engine.tick();
        let measured = engine.measure().to_vec();
        for (s, y) in streams.iter_mut().zip(&measured) {
            frame[..8].copy_from_slice(&k.to_le_bytes());
            frame[8..16].copy_from_slice(&y.to_le_bytes());
            s.write_all(&frame)?;
        }
        for (s, out) in streams.iter_mut().zip(outputs.iter_mut()) {
            s.read_exact(&mut reply)?;
            out.command_v = f64_at(&reply, 8);
            out.estimate.z = std::array::from_fn(|i| f64_at(&reply, 16 + 8 * i));
            out.estimate.phi_hat = f64_at(&reply, 48);
            out.active = u64_at(&reply, 56) != 0;
        }
        engine.integrate(&outputs)?;
        engine.record_pending();
        samples.push(t.elapsed().as_secs_f64() * 1e6);
    }
    let wall = started.elapsed().as_secs_f64();
    drop(streams);
    for mut c in children {
        let _ = c.wait();
    }
    let raw = samples.clone();
    let p = TickPercentiles::of(&mut samples).context("no ticks")?;
    Ok((engine.tick() as f64 / wall, p, raw))
}
