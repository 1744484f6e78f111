//! The run directory (docs/architecture.md, "The run directory"): config.toml, trace.csv
//! (hashed as written), summary.json, each written by one owner through here.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use scenario::metrics::passes::PassesSummary;
use sha2::{Digest, Sha256};

/// What a run directory holds (besides what a user put there): a directory with any of these is
/// a run's.
const RUN_FILES: [&str; 7] = [
    "config.toml",
    "summary.json",
    "trace.csv",
    "tick_times.csv",
    "loop_latency.csv",
    "supervisor.json",
    "report.html",
];

/// Pick the run directory: the given one, or a fresh one under runs/. A directory that holds
/// another run is refused, or with `replace` cleared of that run's files (its report's plots
/// and checkpoints too), so nothing of the old run stays beside the new one.
pub fn prepare(out: Option<&Path>, label: &str, replace: bool) -> Result<PathBuf> {
    let dir = match out {
        Some(d) => d.to_path_buf(),
        None => {
            let stamp = (crate::clock::unix_now() * 1e3) as u128;
            PathBuf::from("runs").join(format!("{label}-{stamp}"))
        }
    };
    let old: Vec<PathBuf> = RUN_FILES
        .iter()
        .map(|f| dir.join(f))
        .filter(|p| p.exists())
        .collect();
    if !old.is_empty() {
        if !replace {
            bail!(
                "{} already holds a run ({}); give another --out, or --force to replace it",
                dir.display(),
                old[0].display()
            );
        }
        clear_run(&dir)?;
    }
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("cannot create run directory {}", dir.display()))?;
    Ok(dir)
}

/// Remove a run's files from `dir`: the run files, the report's SVG plots, the checkpoints.
fn clear_run(dir: &Path) -> Result<()> {
    let remove = |p: &Path| {
        std::fs::remove_file(p).with_context(|| format!("cannot remove {}", p.display()))
    };
    for f in RUN_FILES {
        let p = dir.join(f);
        if p.exists() {
            remove(&p)?;
        }
    }
    let entries =
        std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))?;
    for entry in entries.flatten() {
        let p = entry.path();
        if p.extension().is_some_and(|e| e == "svg") {
            remove(&p)?;
        }
    }
    let checkpoints = dir.join("checkpoints");
    if checkpoints.exists() {
        std::fs::remove_dir_all(&checkpoints)
            .with_context(|| format!("cannot remove {}", checkpoints.display()))?;
    }
    Ok(())
}

/// trace.csv, written through a buffer and hashed byte for byte.
#[allow(missing_debug_implementations)] // Sha256's state is not Debug
pub struct TraceWriter {
    file: BufWriter<File>,
    hash: Sha256,
    line: String,
    path: PathBuf,
}

impl TraceWriter {
    pub fn create(dir: &Path) -> Result<Self> {
        let path = dir.join("trace.csv");
        let file =
            File::create(&path).with_context(|| format!("cannot create {}", path.display()))?;
        let mut w = Self {
            file: BufWriter::with_capacity(1 << 20, file),
            hash: Sha256::new(),
            line: String::with_capacity(4096),
            path,
        };
        let header = format!("{}\n", scenario::trace::HEADER);
        w.write_bytes(header.as_bytes())?;
        Ok(w)
    }

    pub fn write_rows(&mut self, rows: &[scenario::TraceRow]) -> Result<()> {
        self.line.clear();
        for r in rows {
            r.write_csv(&mut self.line);
        }
        let bytes = std::mem::take(&mut self.line);
        let res = self.write_bytes(bytes.as_bytes());
        self.line = bytes;
        res
    }

    fn write_bytes(&mut self, bytes: &[u8]) -> Result<()> {
        self.hash.update(bytes);
        self.file
            .write_all(bytes)
            .with_context(|| format!("cannot write {}", self.path.display()))
    }

    /// Flush and return the SHA-256 of everything written, hex.
    pub fn finish(mut self) -> Result<String> {
        self.file
            .flush()
            .with_context(|| format!("cannot write {}", self.path.display()))?;
        let digest = self.hash.finalize();
        Ok(digest.iter().map(|b| format!("{b:02x}")).collect())
    }
}

pub fn write_text(dir: &Path, name: &str, text: &str) -> Result<()> {
    let path = dir.join(name);
    std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))
}

pub fn version() -> String {
    format!(
        "{} ({})",
        env!("CARGO_PKG_VERSION"),
        env!("LONGWALL_GIT_REVISION")
    )
}

/// The summary of a run of `engine` (docs/architecture.md, "The run directory").
pub fn summary(
    config: &scenario::ValidConfig,
    engine: &engine::Engine,
    mode: &str,
    complete: bool,
    trace_sha256: String,
    runtime: scenario::summary::Runtime,
    process_faults: scenario::summary::Faults,
) -> scenario::Summary {
    let metrics = engine.metrics();
    // The face's own faults (sensors, stale neighbours, degraded ticks) come from the engine;
    // the processes' (missed, rejected, resumed commands) from the plant loop.
    let mut faults = engine.faults().clone();
    faults.missed_commands += process_faults.missed_commands;
    faults.safe_ticks += process_faults.safe_ticks;
    faults.rejected_commands += process_faults.rejected_commands;
    faults.restarts += process_faults.restarts;
    faults
        .restart_latency_ms
        .extend(process_faults.restart_latency_ms);
    faults.resumed.extend(process_faults.resumed);
    scenario::Summary {
        preset: config.preset.clone(),
        controller: config.controller_label().to_owned(),
        mode: mode.to_owned(),
        cooperation: config.cooperation.mode.name().to_owned(),
        economy: config.economy.label(),
        seed: config.seed,
        command: std::env::args().collect::<Vec<_>>().join(" "),
        version: version(),
        complete,
        supports: config.face.supports,
        ticks: engine.tick(),
        dt_control_s: config.timing.dt_control_s,
        config_fingerprint: config.fingerprint_hex(),
        run_id: None,
        trace_sha256,
        tracking: metrics.tracking(),
        estimation: metrics.estimation(),
        face: metrics.face(&engine.final_positions_m()),
        faults,
        runtime,
        saturation_pct: metrics.saturation_pct(),
        push_margins: scenario::presets::push_margins(config, 0, 0.0).map(Into::into),
        passes: config
            .advance
            .as_ref()
            .map(|_| PassesSummary::of(engine.pass_records().to_vec(), config.offsets_bound_m())),
    }
}

/// passes.csv of a face of many shears: each support's pan, shield base and web cut at the end
/// of each pass, mm (nothing without `[advance]`).
pub fn write_passes(dir: &Path, engine: &engine::Engine) -> Result<()> {
    let lines = engine.pass_lines();
    if lines.is_empty() {
        return Ok(());
    }
    let mut text = String::from("pass,support,pan_mm,shield_mm,web_mm\n");
    for line in lines {
        for (j, ((pan, base), web)) in line
            .pans_m
            .iter()
            .zip(&line.bases_m)
            .zip(&line.webs_m)
            .enumerate()
        {
            text.push_str(&format!(
                "{},{j},{:.4},{:.4},{:.4}\n",
                line.pass,
                pan * 1e3,
                base * 1e3,
                web * 1e3
            ));
        }
    }
    write_text(dir, "passes.csv", &text)
}

/// Write summary.json (its one writer is the process that ran the face: `sim` or the plant).
pub fn write_summary(dir: &Path, summary: &scenario::Summary) -> Result<()> {
    write_json(dir, "summary.json", summary)
}

/// Write `name` as pretty JSON with a final newline.
pub fn write_json(dir: &Path, name: &str, value: &impl serde::Serialize) -> Result<()> {
    write_text(dir, name, &(serde_json::to_string_pretty(value)? + "\n"))
}

/// Read a run directory's summary.json.
pub fn read_summary(dir: &Path) -> Result<scenario::Summary> {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).with_context(|| {
        format!(
            "{} has no summary.json: is it a run directory?",
            dir.display()
        )
    })?;
    serde_json::from_str(&text)
        .with_context(|| format!("{} is not a longwall summary", path.display()))
}

/// Why a face across hosts stopped early, as its gateway wrote it in `hosts.json` (naming the
/// host), if it did.
pub fn read_lost_host(dir: &Path) -> Option<String> {
    let text = std::fs::read_to_string(dir.join("hosts.json")).ok()?;
    let value: serde_json::Value = serde_json::from_str(&text).ok()?;
    value.get("lost")?.as_str().map(str::to_owned)
}
