//! `longwall export DIR --mcap`: a run directory as an MCAP file that Foxglove, Lichtblick and
//! PlotJuggler open as it is. JSON messages, each channel with its JSON Schema:
//! - `/support/<j>`: one message per recorded tick, the trace's columns for support j (a NaN
//!   is null);
//! - `/face`: one message per recorded tick, every support's stroke, bend and coupling force
//!   as arrays, and the largest bend and force;
//! - `/faults`: one message per event of `summary.json`'s `faults` (stalled, freed, left
//!   behind, degraded, recovered, resumed, the stop), at its time;
//! - metadata `config` (the run's config.toml, its fingerprint, seed, command and version)
//!   and `summary` (complete, the trace's hash).
//!
//! Log and publish times are the simulated time in ns. No compression: the viewers read plain
//! chunks, and the crate's compressors would add C libraries to the build.

use std::collections::BTreeMap;
use std::io::BufWriter;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use mcap::records::{MessageHeader, Metadata};
use scenario::TraceRow;
use scenario::trace::TraceValue;
use serde_json::{Map, Value, json};

use super::report::load::{Run, load};

#[derive(Debug, Clone, Args)]
pub struct ExportArgs {
    /// The run directory (its summary.json, trace.csv and config.toml).
    pub dir: PathBuf,
    /// Write an MCAP file (the one format there is; clap refuses the command without it).
    #[arg(long, required = true)]
    pub mcap: bool,
    /// The file to write [default: DIR/run.mcap].
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(args: &ExportArgs) -> Result<ExitCode> {
    let started = Instant::now();
    let run = load(&args.dir)?;
    let config = std::fs::read_to_string(args.dir.join("config.toml"))
        .with_context(|| format!("{} has no config.toml", args.dir.display()))?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.dir.join("run.mcap"));
    let file =
        std::fs::File::create(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let messages = write(&run, &config, BufWriter::new(file))
        .with_context(|| format!("cannot write {}", out.display()))?;
    let bytes = std::fs::metadata(&out).map(|m| m.len()).unwrap_or(0);
    println!(
        "{}: {messages} messages, {:.1} MB, written in {:.2} s",
        out.display(),
        bytes as f64 / 1e6,
        started.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}

/// Add a channel's JSON Schema, named `title`, to the file: its id.
fn add_schema<W: std::io::Write + std::io::Seek>(
    mcap: &mut mcap::Writer<W>,
    title: &str,
    properties: &[(&str, Value)],
) -> Result<u16> {
    Ok(mcap.add_schema(title, "jsonschema", &schema(title, properties))?)
}

/// A channel's JSON Schema: an object of these properties, each of one JSON type (a number may
/// also be null).
fn schema(title: &str, properties: &[(&str, Value)]) -> Vec<u8> {
    let props: Map<String, Value> = properties
        .iter()
        .map(|(name, t)| ((*name).to_owned(), t.clone()))
        .collect();
    let doc = json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": title,
        "type": "object",
        "properties": props,
    });
    doc.to_string().into_bytes()
}

fn of_type(kind: &str) -> Value {
    if kind == "number" {
        json!({"type": ["number", "null"]})
    } else {
        json!({"type": kind})
    }
}

fn numbers() -> Value {
    json!({"type": "array", "items": {"type": ["number", "null"]}})
}

/// Simulated seconds as MCAP's nanoseconds.
fn ns(t_s: f64) -> u64 {
    (t_s.max(0.0) * 1e9).round() as u64
}

fn support_message(row: &TraceRow) -> Vec<u8> {
    let object: Map<String, Value> = row
        .values()
        .map(|(name, v)| {
            let value = match v {
                TraceValue::Real(x) => Value::from(x),
                TraceValue::Index(i) => Value::from(i),
                TraceValue::Flag(b) => Value::from(b),
            };
            (name.to_owned(), value)
        })
        .collect();
    Value::Object(object).to_string().into_bytes()
}

/// The face at one recorded tick: every support's row of it, in support order.
fn face_message(t_s: f64, rows: &[&TraceRow]) -> Vec<u8> {
    let y_mm: Vec<f64> = rows.iter().map(|r| r.y_m * 1e3).collect();
    let theta: Vec<f64> = rows.iter().map(|r| r.theta_deg).collect();
    let fc_kn: Vec<f64> = rows.iter().map(|r| r.fc_n / 1e3).collect();
    let largest = |xs: &[f64]| xs.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    json!({
        "t_s": t_s,
        "y_mm": y_mm,
        "theta_deg": theta,
        "fc_kn": fc_kn,
        "largest_theta_deg": largest(&theta),
        "largest_fc_kn": largest(&fc_kn),
        "pushing": rows.iter().filter(|r| r.active).count(),
    })
    .to_string()
    .into_bytes()
}

/// Every fault event of the summary as (t_s, message), in time order.
fn fault_events(run: &Run) -> Vec<(f64, Vec<u8>)> {
    let s = &run.summary;
    let dt = s.dt_control_s;
    let mut events = Vec::new();
    let mut push = |kind: &str, support: usize, t_s: f64, detail: String| {
        let message = json!({"kind": kind, "support": support, "t_s": t_s, "detail": detail});
        events.push((t_s, message.to_string().into_bytes()));
    };
    let f = &s.faults;
    for x in &f.stalled {
        let load = format!("chain force {:.1} kN", x.chain_force_n / 1e3);
        push("stalled", x.support, x.t_s, load);
    }
    for x in &f.left_behind {
        let load = format!("chain force {:.1} kN", x.chain_force_n / 1e3);
        push("left behind", x.support, x.t_s, load);
    }
    if let Some(x) = &f.stopped_at {
        let load = format!("chain force {:.1} kN", x.chain_force_n / 1e3);
        push("stopped the face", x.support, x.t_s, load);
    }
    for x in &f.freed {
        push("freed", x.support, x.tick as f64 * dt, String::new());
    }
    for x in &f.degraded {
        push("degraded", x.support, x.tick as f64 * dt, x.reason.clone());
    }
    for x in &f.recovered {
        push("recovered", x.support, x.tick as f64 * dt, String::new());
    }
    for x in &f.resumed {
        let detail = format!(
            "{} ticks missed, command jump {:.3} V",
            x.missed_ticks, x.command_jump_v
        );
        push("resumed", x.support, x.tick as f64 * dt, detail);
    }
    events.sort_by(|a, b| a.0.total_cmp(&b.0));
    events
}

/// Write the run as MCAP; the number of messages written.
fn write<W: std::io::Write + std::io::Seek>(run: &Run, config: &str, w: W) -> Result<u64> {
    let mut mcap = mcap::WriteOptions::new()
        .compression(None)
        .profile("")
        .create(w)?;
    let columns: Vec<(&str, Value)> = TraceRow::column_types()
        .map(|(name, kind)| (name, of_type(kind)))
        .collect();
    let support_schema = add_schema(&mut mcap, "longwall.SupportSample", &columns)?;
    let face_schema = add_schema(
        &mut mcap,
        "longwall.FaceSample",
        &[
            ("t_s", json!({"type": "number"})),
            ("y_mm", numbers()),
            ("theta_deg", numbers()),
            ("fc_kn", numbers()),
            ("largest_theta_deg", of_type("number")),
            ("largest_fc_kn", of_type("number")),
            ("pushing", json!({"type": "integer"})),
        ],
    )?;
    let fault_schema = add_schema(
        &mut mcap,
        "longwall.FaultEvent",
        &[
            ("kind", json!({"type": "string"})),
            ("support", json!({"type": "integer"})),
            ("t_s", json!({"type": "number"})),
            ("detail", json!({"type": "string"})),
        ],
    )?;
    let none = BTreeMap::new();
    let mut count = 0u64;
    let mut sequence = 0u32;
    let mut message = |mcap: &mut mcap::Writer<W>, channel_id: u16, t_s: f64, data: &[u8]| {
        sequence = sequence.wrapping_add(1);
        count += 1;
        let header = MessageHeader {
            channel_id,
            sequence,
            log_time: ns(t_s),
            publish_time: ns(t_s),
        };
        mcap.write_to_known_channel(&header, data)
    };
    for (j, rows) in run.rows.iter().enumerate() {
        let channel = mcap.add_channel(support_schema, &format!("/support/{j}"), "json", &none)?;
        for row in rows {
            message(&mut mcap, channel, row.t_s, &support_message(row))?;
        }
    }
    let face = mcap.add_channel(face_schema, "/face", "json", &none)?;
    let recorded = run.rows.iter().map(Vec::len).min().unwrap_or(0);
    for i in 0..recorded {
        let rows: Vec<&TraceRow> = run.rows.iter().map(|r| &r[i]).collect();
        let t_s = rows[0].t_s;
        message(&mut mcap, face, t_s, &face_message(t_s, &rows))?;
    }
    let faults = mcap.add_channel(fault_schema, "/faults", "json", &none)?;
    for (t_s, data) in fault_events(run) {
        message(&mut mcap, faults, t_s, &data)?;
    }
    let s = &run.summary;
    mcap.write_metadata(&Metadata {
        name: "config".into(),
        metadata: BTreeMap::from([
            ("config.toml".into(), config.to_owned()),
            ("fingerprint".into(), s.config_fingerprint.clone()),
            ("seed".into(), s.seed.to_string()),
            ("preset".into(), s.preset.clone()),
            ("command".into(), s.command.clone()),
            ("version".into(), s.version.clone()),
        ]),
    })?;
    mcap.write_metadata(&Metadata {
        name: "summary".into(),
        metadata: BTreeMap::from([
            ("complete".into(), s.complete.to_string()),
            ("supports".into(), s.supports.to_string()),
            ("trace_sha256".into(), s.trace_sha256.clone()),
        ]),
    })?;
    mcap.finish()?;
    Ok(count)
}
