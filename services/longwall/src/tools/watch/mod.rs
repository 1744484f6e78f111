//! `longwall watch FACE`: a live view of a running face on the terminal (ratatui). It attaches
//! as a monitor ([`wire::FaceMonitor`]: it opens the face's services, takes one of the monitor
//! slots, and reads the newest measurement slice ten times a second, so the face never waits
//! for it), and shows each support's reading against its plan, the bend at its node against
//! the free angle, the stops' load on it, its status, the tick rate and the recent faults.
//! It detaches when the face's last tick comes or its plant is gone, and keeps the last screen
//! until the reader quits.

mod draw;
mod view;

use std::io::IsTerminal;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use clap::Args;
use ratatui::crossterm::event::{self, Event, KeyCode, KeyEventKind, KeyModifiers};
use wire::{FaceMonitor, FaceName, LockstepBlock};

use draw::Ui;
use view::{FaceView, Process};

/// How often the screen is drawn (and the newest slice taken).
const FRAME: Duration = Duration::from_millis(100);
/// How long to wait for the face's description after opening its services.
const DESCRIPTION_WAIT: Duration = Duration::from_secs(5);
/// Without a new slice this long, the watch checks that the plant still lives.
const QUIET_BEFORE_CHECK: Duration = Duration::from_secs(2);

#[derive(Debug, Clone, Args)]
pub struct WatchArgs {
    /// The face's name, as given to `longwall run --face` (or `longwall host --face`).
    pub face: String,
}

pub fn run(args: &WatchArgs) -> Result<ExitCode> {
    let face = FaceName::new(&args.face)?;
    wire::services::quiet_iceoryx_logs();
    let monitor = FaceMonitor::open(&face, &format!("watch-{}", std::process::id()))?;
    let description = wait_for_description(&monitor, &args.face)?;
    if !std::io::stdout().is_terminal() {
        bail!("longwall watch draws on a terminal, and its output is not one");
    }
    let mut view = FaceView::new(&args.face, description);
    let mut terminal = ratatui::init();
    let outcome = watch(&mut terminal, face, monitor, &mut view);
    ratatui::restore();
    outcome?;
    Ok(ExitCode::SUCCESS)
}

fn wait_for_description(monitor: &FaceMonitor, face: &str) -> Result<wire::FaceDescription> {
    let deadline = Instant::now() + DESCRIPTION_WAIT;
    loop {
        if let Some(d) = monitor.description()? {
            if d.protocol != wire::PROTOCOL_VERSION {
                bail!(
                    "face `{face}` speaks protocol {}, this build {}",
                    d.protocol,
                    wire::PROTOCOL_VERSION
                );
            }
            return Ok(d);
        }
        if Instant::now() > deadline {
            bail!(
                "face `{face}` has services but published no description within {} s",
                DESCRIPTION_WAIT.as_secs()
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Each support's processes as the lockstep block counts them.
fn processes(block: &LockstepBlock) -> Vec<Process> {
    (0..block.supports())
        .map(|j| Process {
            joins: block.joins(j),
            alive: sys::process::alive(block.holder(j)),
        })
        .collect()
}

fn watch(
    terminal: &mut ratatui::DefaultTerminal,
    face: FaceName,
    monitor: FaceMonitor,
    view: &mut FaceView,
) -> Result<()> {
    let started = Instant::now();
    let mut monitor = Some(monitor);
    let mut ui = Ui::new(view.supports());
    let mut frozen: Option<FaceView> = None;
    let mut last_slice = Instant::now();
    // Without it (another user's face, a face of another host) restarts show only while the
    // plant goes without the support's answers.
    let block = LockstepBlock::open(&face).ok();
    loop {
        if let Some(m) = &monitor {
            match m.latest_slice() {
                Ok(Some(slice)) => {
                    let processes = block.as_ref().map_or_else(Vec::new, processes);
                    view.update(&slice, &processes, started.elapsed().as_secs_f64());
                    last_slice = Instant::now();
                }
                Ok(None) => {
                    if last_slice.elapsed() > QUIET_BEFORE_CHECK
                        && !sys::process::alive(view.description.plant_pid)
                    {
                        view.plant_gone();
                    }
                }
                // The face's files went while attached: its run ended and cleaned up.
                Err(_) => view.plant_gone(),
            }
            if view.ended.is_some() {
                // Detach before `longwall run` removes the face's files.
                monitor = None;
            }
        }
        let shown = frozen.as_ref().unwrap_or(view);
        terminal
            .draw(|f| draw::frame(f, shown, &ui))
            .context("cannot draw on the terminal")?;
        if !event::poll(FRAME).context("cannot read the terminal")? {
            continue;
        }
        let Event::Key(key) = event::read().context("cannot read the terminal")? else {
            continue;
        };
        if key.kind != KeyEventKind::Press {
            continue;
        }
        let n = view.supports();
        let page = terminal.size().map_or(10, |s| (s.height / 3) as isize);
        match key.code {
            KeyCode::Char('q') | KeyCode::Esc => return Ok(()),
            KeyCode::Char('c') if key.modifiers.contains(KeyModifiers::CONTROL) => return Ok(()),
            KeyCode::Up | KeyCode::Char('k') => ui.move_by(n, -1),
            KeyCode::Down | KeyCode::Char('j') => ui.move_by(n, 1),
            KeyCode::PageUp => ui.move_by(n, -page),
            KeyCode::PageDown => ui.move_by(n, page),
            KeyCode::Home => ui.cursor = 0,
            KeyCode::End => ui.cursor = n.saturating_sub(1),
            KeyCode::Char('w') => {
                if let Some(j) = shown.worst_support() {
                    ui.cursor = j;
                }
            }
            KeyCode::Char('+') | KeyCode::Char('=') => ui.zoom_in(),
            KeyCode::Char('-') => ui.zoom_out(n),
            KeyCode::Char('p') | KeyCode::Char(' ') => {
                ui.paused = !ui.paused;
                frozen = ui.paused.then(|| view.clone());
            }
            _ => {}
        }
    }
}
