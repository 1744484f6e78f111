//! The arguments of the commands that run a scenario (`sim`, `run`), and the one place that
//! turns them into a validated config: file or preset, then flags, then validation. Below every
//! command; it uses no other module of the CLI.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use runtime::plant::Mode;
use scenario::config::{
    AlignmentMode, ControllerKind, CooperationMode, RestMode, Schedule, StartKind, StepMode,
    TuningName,
};
use scenario::{Config, InputTable, ValidConfig, presets};

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum ControllerArg {
    Nnoc,
    Pi,
    OpenLoop,
    /// Today's practice: an on/off push to a target stroke with neighbour interlocks.
    TargetStroke,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum TuningArg {
    Paper,
    Robust,
    Longwall,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum CooperationArg {
    /// Every support tracks its own plan.
    None,
    /// The paper's law (β, γ on the gap to the previous support).
    Paper,
    /// The reference governor: hold while a connector nears its stop or a neighbour fails.
    Governor,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EconomyArg {
    /// Every ram and every controller stepped every tick, at the timing's RK4 step.
    Off,
    /// Rams at rest behind closed valves held, idle supports asleep (an approximation).
    Hold,
    /// The plant's RK4 at 0.5 ms instead of the timing's step (an approximation).
    Coarse,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum AlignmentArg {
    /// Every push a full web to the target stroke.
    None,
    /// The face computer's corrections from an inertial unit's face line.
    Offsets,
    /// Each support aims one web ahead of its own and its neighbours' pans.
    Neighbours,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum StartArg {
    Balanced,
    Unbalanced,
}

/// Options that pick and adjust the scenario (shared by `sim` and `run`). Every flag overrides
/// the preset or the config file; without it, theirs stands.
#[derive(Debug, Clone, Args)]
pub struct ScenarioArgs {
    /// A config file (TOML); flags override its fields. Without it, --preset is used.
    pub config: Option<PathBuf>,
    /// Preset to start from (`longwall preset NAME` prints it) [default: face]
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(presets::NAMES))]
    pub preset: Option<String>,
    #[command(flatten)]
    pub flags: ScenarioFlags,
    /// Open-loop command table, CSV `t_s,u0_v[,u1_v,...]` (with --controller open-loop).
    #[arg(long)]
    pub input: Option<PathBuf>,
    /// Print the config these options make (validated, as TOML) and exit without running.
    #[arg(long)]
    pub print_config: bool,
}

/// The flags that adjust a config, whatever it came from (`sim`, `run`, `host`, and every point
/// of a `sweep`).
#[derive(Debug, Clone, Default, Args)]
pub struct ScenarioFlags {
    /// The controller of every support; with the governor, its lead band follows (NNOC 2/6 mm,
    /// PI 5/15 mm) [default: the config's; nnoc in every preset]
    #[arg(long, value_enum)]
    pub controller: Option<ControllerArg>,
    /// Named NNOC tuning [default: the config's; robust in every preset but longwall, which
    /// has its own]
    #[arg(long, value_enum)]
    pub tuning: Option<TuningArg>,
    /// Number of supports N (a push schedule's length follows it) [default: the config's]
    #[arg(long, allow_negative_numbers = true)]
    pub supports: Option<usize>,
    /// Simulated time, s: cuts the preset short, or extends it [default: the schedule's]
    #[arg(long, allow_negative_numbers = true)]
    pub duration: Option<f64>,
    /// Seed of every random stream: sensor noise, loads, lossy links, --chaos [default: the
    /// config's; 1 in every preset]
    #[arg(long, allow_negative_numbers = true)]
    pub seed: Option<u64>,
    /// Sensor noise σ, m [default: the config's]
    #[arg(long, allow_negative_numbers = true)]
    pub noise: Option<f64>,
    /// Initial pressures [default: the config's; balanced in every preset]
    #[arg(long, value_enum)]
    pub start: Option<StartArg>,
    /// How neighbours cooperate [default: the config's; governor in the longwall preset, paper
    /// in the others]
    #[arg(long, value_enum)]
    pub cooperation: Option<CooperationArg>,
    /// Shorthand for --cooperation none.
    #[arg(long, conflicts_with = "cooperation")]
    pub no_cooperation: bool,
    /// What a step may leave out, comma-separated (`economy.rest`, `economy.step`):
    /// `hold,coarse` for both [default: the config's; off in every preset]
    #[arg(long, value_enum, value_delimiter = ',')]
    pub economy: Vec<EconomyArg>,
    /// Passes of the shearer, cut in both directions, the shields advancing after each push
    /// (adds a default [advance] if the config has none); the run lasts the passes unless
    /// --duration says otherwise [default: the config's; 1 in every preset]
    #[arg(long, allow_negative_numbers = true)]
    pub passes: Option<u32>,
    /// How the face is kept straight from pass to pass (`alignment.mode`; adds [alignment])
    /// [default: the config's; none]
    #[arg(long, value_enum)]
    pub alignment: Option<AlignmentArg>,
    /// Record every K-th tick in trace.csv [default: the config's]
    #[arg(long, allow_negative_numbers = true)]
    pub record_every: Option<u64>,
    /// Inject a fault of the face (repeatable): stuck:ID@T (sensor frozen from T s),
    /// reed:ID@T=STROKE_M (a reed welded shut from T s: beyond STROKE_M the reading stays
    /// there), dropout:ID@T+D (no reading for D s from T s), lossy:ID@FRACTION (that share of
    /// support ID's estimates never reaches ID+1).
    #[arg(long, value_name = "SPEC")]
    pub fault: Vec<String>,
}

/// Where a run goes and what it prints.
#[derive(Debug, Clone, Args)]
pub struct OutputArgs {
    /// Run directory [default: a new directory under runs/]
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Replace the run in --out if there is one (its files are removed first); without it an
    /// existing run directory is refused.
    #[arg(long)]
    pub force: bool,
    /// No table on stdout, no progress.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Debug, Clone, Args)]
pub struct SimArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// What `run` and `host` both take: the face's name and the faults to inject into this host's
/// support processes.
#[derive(Debug, Clone, Args)]
pub struct FaceArgs {
    /// Face name, the namespace of the run's iceoryx2 services [default: run<pid>; on a face
    /// across hosts, from the config's fingerprint, the same on every host].
    #[arg(long)]
    pub face: Option<String>,
    /// Fault injection: SIGKILL support ID (on a face across hosts, one of this host's) at
    /// simulated time SECONDS (repeatable).
    #[arg(long, value_name = "ID@SECONDS")]
    pub kill: Vec<String>,
    /// Fault injection: random SIGKILLs at this rate per simulated second (seeded by --seed),
    /// of this host's supports.
    #[arg(
        long,
        value_name = "KILLS_PER_SIM_SECOND",
        allow_negative_numbers = true
    )]
    pub chaos: Option<f64>,
}

/// `run` takes every `sim` option but `--controller open-loop` and `--input` (an open-loop
/// run has no support processes), and these.
#[derive(Debug, Clone, Args)]
pub struct RunArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub output: OutputArgs,
    #[command(flatten)]
    pub face: FaceArgs,
    /// `lockstep`: each tick waits for every live support (bit-identical to `sim`); `realtime`:
    /// the plant steps on the wall clock and applies the newest command it holds.
    #[arg(long, value_enum, default_value_t = Mode::Lockstep)]
    pub mode: Mode,
}

/// `host` joins a face across hosts as one of the hosts its config's `[[hosts]]` lists (not
/// the first, which runs the plant under `longwall run`).
#[derive(Debug, Clone, Args)]
pub struct HostArgs {
    #[command(flatten)]
    pub scenario: ScenarioArgs,
    #[command(flatten)]
    pub output: OutputArgs,
    #[command(flatten)]
    pub face: FaceArgs,
    /// This host's name in `[[hosts]]`.
    #[arg(long)]
    pub name: String,
    /// Hold each frame this host sends for this long, µs (a link delay, for benchmarks).
    #[arg(long, default_value_t = 0)]
    pub link_delay_us: u64,
}

/// The config a command runs: file or preset, then flags, then validation.
pub fn resolve_config(args: &ScenarioArgs) -> Result<ValidConfig> {
    let config = apply_flags(base_config(args)?, &args.flags)?;
    if args.input.is_some() && config.controller.kind != ControllerKind::OpenLoop {
        bail!("--input is an open-loop command table; add --controller open-loop");
    }
    Ok(config.validate()?)
}

/// The config file or the preset the options name, as written.
fn base_config(args: &ScenarioArgs) -> Result<Config> {
    Ok(match (&args.config, &args.preset) {
        (Some(path), preset) => {
            let c = runtime::config::read(path)?;
            if let Some(p) = preset
                && *p != c.preset
            {
                bail!(
                    "--preset {p} conflicts with the config file's preset `{}`; give one or the other",
                    c.preset
                );
            }
            c
        }
        (None, preset) => {
            let name = preset.as_deref().unwrap_or(presets::DEFAULT);
            preset_config(name)?
        }
    })
}

/// A preset by name, or an error that lists the presets.
pub fn preset_config(name: &str) -> Result<Config> {
    presets::by_name(name).with_context(|| {
        format!(
            "unknown preset `{name}`; known presets: {}",
            presets::NAMES.join(", ")
        )
    })
}

/// The flags on top of a config (not yet validated).
pub fn apply_flags(mut config: Config, args: &ScenarioFlags) -> Result<Config> {
    if let Some(c) = args.controller {
        config.set_controller(match c {
            ControllerArg::Nnoc => ControllerKind::Nnoc,
            ControllerArg::Pi => ControllerKind::Pi,
            ControllerArg::OpenLoop => ControllerKind::OpenLoop,
            ControllerArg::TargetStroke => ControllerKind::TargetStroke,
        });
    }
    if let Some(t) = args.tuning {
        config.set_tuning(match t {
            TuningArg::Paper => TuningName::Paper,
            TuningArg::Robust => TuningName::Robust,
            TuningArg::Longwall => TuningName::Longwall,
        });
    }
    if let Some(n) = args.supports {
        config.face.supports = n;
        // Every timed schedule's length follows the face's (the sine runs its own 40 s).
        if args.duration.is_none() && !matches!(config.schedule, Schedule::Sine { .. }) {
            config.timing.duration_s = presets::natural_duration_s(&config.schedule, n);
        }
    }
    if let Some(d) = args.duration {
        config.timing.duration_s = d;
    }
    if let Some(s) = args.seed {
        config.seed = s;
    }
    if let Some(sigma) = args.noise {
        config.sensor.noise_sigma_m = sigma;
    }
    if let Some(s) = args.start {
        config.start.kind = match s {
            StartArg::Balanced => StartKind::Balanced,
            StartArg::Unbalanced => StartKind::Unbalanced,
        };
    }
    if args.no_cooperation {
        config.switch_cooperation_off();
    }
    if let Some(mode) = args.cooperation {
        config.cooperation.mode = match mode {
            CooperationArg::None => CooperationMode::None,
            CooperationArg::Paper => CooperationMode::Paper,
            CooperationArg::Governor => CooperationMode::Governor,
        };
    }
    if !args.economy.is_empty() {
        if args.economy.contains(&EconomyArg::Off) && args.economy.len() > 1 {
            bail!("--economy off cannot be combined with another economy");
        }
        let has = |e: EconomyArg| args.economy.contains(&e);
        config.economy.rest = if has(EconomyArg::Hold) {
            RestMode::Hold
        } else {
            RestMode::Off
        };
        config.economy.step = if has(EconomyArg::Coarse) {
            StepMode::Coarse
        } else {
            StepMode::Exact
        };
    }
    if let Some(k) = args.record_every {
        config.record.every = k;
    }
    for spec in &args.fault {
        config
            .faults
            .push(scenario::config::FaultSpec::parse(spec)?);
    }
    apply_shears(&mut config, args);
    Ok(config)
}

/// `--passes` and `--alignment`; and a run of passes lasts them all unless `--duration` says
/// otherwise (also when `--supports` changed the pass's length).
fn apply_shears(config: &mut Config, args: &ScenarioFlags) {
    if let Some(k) = args.passes {
        if let Schedule::Shearer { passes, .. } = &mut config.schedule {
            *passes = k;
        }
        config.advance.get_or_insert_with(Default::default);
    }
    if let Some(mode) = args.alignment {
        let a = config.alignment.get_or_insert_with(Default::default);
        a.mode = match mode {
            AlignmentArg::None => AlignmentMode::None,
            AlignmentArg::Offsets => AlignmentMode::Offsets,
            AlignmentArg::Neighbours => AlignmentMode::Neighbours,
        };
    }
    let resized = args.passes.is_some() || args.supports.is_some();
    if let (true, None, Some(advance), Some(plan)) = (
        resized,
        args.duration,
        &config.advance,
        scenario::config::ShearerPlan::from_schedule(&config.schedule),
    ) {
        let period = plan.pass_period_s(config.face.supports, advance.allowance_s);
        config.timing.duration_s = f64::from(plan.passes.max(1)) * period;
    }
}

/// The open-loop command table of `--input`, checked against the config.
pub fn read_input(args: &ScenarioArgs, config: &ValidConfig) -> Result<Option<InputTable>> {
    let Some(path) = &args.input else {
        return Ok(None);
    };
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read input table {}", path.display()))?;
    let table = InputTable::parse(&text, config.face.supports, config.command_limit_v())
        .with_context(|| format!("input table {} rejected", path.display()))?;
    Ok(Some(table))
}
