//! The config itself: one struct of sections, each rejecting unknown keys, with its TOML text.

use hydraulics::{
    ChainParams, CouplingParams, CylinderParams, ResistanceParams, SensorModel, SupplyParams,
    ValveParams,
};
use serde::{Deserialize, Serialize};

use super::cooperation::{CooperationConfig, CooperationMode};
use super::economy::EconomyConfig;
use super::error::ConfigError;
use super::faults::FaultSpec;
use super::hosts::{HostSpec, HostsLink};
use super::overrides::Override;
use super::sections::{
    ControllerConfig, ControllerKind, DisturbanceConfig, FaceConfig, Record, RuntimeConfig,
    Schedule, Start, Timing, TuningName,
};
use super::shears::{AdvanceConfig, AlignmentConfig};

/// A whole run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Name of the preset this config came from (a label; the fields below are what counts).
    pub preset: String,
    /// Seed of every random stream of the run (sensor noise, per-support loads).
    pub seed: u64,
    pub timing: Timing,
    pub face: FaceConfig,
    pub schedule: Schedule,
    pub start: Start,
    pub cylinder: CylinderParams,
    /// The rig's dead-zone spring between neighbours (all zero with a `[conveyor]`).
    pub coupling: CouplingParams,
    /// The valve as built; absent: the paper's ideal valve (Eq. 2 on the command).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub valve: Option<ValveParams>,
    /// Push resistance of the pans; absent: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub resistance: Option<ResistanceParams>,
    /// The conveyor's pan chain; absent: the `[coupling]` spring.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub conveyor: Option<ChainParams>,
    /// The shared pump supply; absent: every valve sees `cylinder.supply_pressure_pa`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub supply: Option<SupplyParams>,
    pub sensor: SensorModel,
    pub disturbance: DisturbanceConfig,
    pub controller: ControllerConfig,
    pub cooperation: CooperationConfig,
    pub record: Record,
    /// Distributed runs only: liveness, checkpoints and restarts.
    #[serde(default)]
    pub runtime: RuntimeConfig,
    /// What a step may leave out (absent: nothing).
    #[serde(default, skip_serializing_if = "EconomyConfig::is_off")]
    pub economy: EconomyConfig,
    /// The shields' advance after their pushes, and the floor they advance on (absent: one
    /// push from a perfect start, no advance).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub advance: Option<AdvanceConfig>,
    /// How the face is kept straight from pass to pass (absent: it is not).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alignment: Option<AlignmentConfig>,
    /// Supports that differ from the face-wide values; later tables win.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub overrides: Vec<Override>,
    /// Injected faults of the face itself (sensors, links); process kills are `run` options.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<FaultSpec>,
    /// The machines a face spans (absent: one); the first runs the plant.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub hosts: Vec<HostSpec>,
    /// How the hosts' link is secured: mutual TLS by the face's own CA (`tls/` endpoints), or
    /// plain TCP said outright; absent: TLS, or plain TCP on loopback only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hosts_link: Option<HostsLink>,
}

/// Hard upper bound on `face.max_supports`, whatever a config says.
pub const SUPPORTS_CEILING: usize = 4096;

impl Config {
    /// Parse TOML; unknown keys and type errors are reported with their key and line.
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        toml::from_str(text).map_err(|e| ConfigError::Parse(e.to_string()))
    }

    /// The JSON Schema of a config file (`longwall schema`), derived from the same types serde
    /// reads: every table, key, type and enum value, unknown keys refused as the parser refuses
    /// them. What it cannot say (ranges, and rules across keys) is `validate`'s.
    pub fn json_schema() -> schemars::Schema {
        let mut schema = schemars::schema_for!(Config);
        schema.insert(
            "title".into(),
            "longwall config (one run: this file plus its seed)".into(),
        );
        schema
    }

    pub fn to_toml(&self) -> String {
        // Serialising plain structs of numbers, strings and enums cannot fail.
        toml::to_string(self).unwrap_or_else(|e| format!("# config could not be serialised: {e}\n"))
    }

    /// Switch every support's controller; the governor's lead band follows it (what counts
    /// as a ram not following its reference depends on how closely the controller tracks).
    pub fn set_controller(&mut self, kind: ControllerKind) {
        self.controller.kind = kind;
        self.cooperation.lead_band_for(kind);
    }

    /// RK4 substeps per control tick the plant takes: `timing.substeps`, or fewer on the
    /// economy's coarse step.
    pub fn plant_substeps(&self) -> u32 {
        self.economy
            .substeps(self.timing.dt_control_s, self.timing.substeps)
    }

    /// No cooperation (`--cooperation none`).
    pub fn switch_cooperation_off(&mut self) {
        self.cooperation.mode = CooperationMode::None;
    }

    /// Switch the NNOC tuning to a named one.
    pub fn set_tuning(&mut self, name: TuningName) {
        if let Some(t) = name.tuning() {
            self.controller.nnoc = t;
        }
        self.controller.tuning = name;
    }
}

impl Config {
    /// The host called `name`, with its place in the list (0 runs the plant).
    pub fn host(&self, name: &str) -> Option<(usize, &HostSpec)> {
        self.hosts.iter().enumerate().find(|(_, h)| h.name == name)
    }

    /// The supports the machine of host `index` runs: all of them on a one-host face.
    pub fn local_supports(&self, index: usize) -> std::ops::RangeInclusive<usize> {
        match self.hosts.get(index) {
            Some(h) => h.range(),
            None => 0..=self.face.supports - 1,
        }
    }
}
