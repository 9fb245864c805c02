//! The file form of a column map (see the [module documentation](super)),
//! as TOML deserializes it; [`validate`](super::validate) checks it.

use serde::Deserialize;

/// A column map file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ColumnMapFile {
    #[serde(default)]
    pub delimiter: Option<String>,
    #[serde(default)]
    pub header_lines: usize,
    #[serde(default)]
    pub missing: Option<String>,
    pub joints: usize,
    #[serde(default)]
    pub ignore: Vec<usize>,
    #[serde(default)]
    pub field_counts: Option<Vec<usize>>,
    #[serde(rename = "column", default)]
    pub columns: Vec<ColumnFile>,
    #[serde(default)]
    pub limits: Option<LimitsFile>,
    #[serde(default)]
    pub runs: Option<RunsFile>,
    #[serde(default)]
    pub time: Option<TimeFile>,
    #[serde(default)]
    pub align: Option<AlignFile>,
    #[serde(default)]
    pub command: Option<CommandFile>,
}

/// `[limits]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct LimitsFile {
    #[serde(default)]
    pub max_step_s: Option<f64>,
    #[serde(default)]
    pub max_step_ratio: Option<f64>,
    #[serde(default)]
    pub max_joint_rate: Option<f64>,
    #[serde(default)]
    pub max_cm_acceleration: Option<f64>,
    #[serde(default)]
    pub max_base_rate: Option<f64>,
    #[serde(default)]
    pub spike_sigmas: Option<f64>,
}

/// One `[[column]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ColumnFile {
    pub index: usize,
    pub quantity: String,
    #[serde(default)]
    pub unit: Option<String>,
    #[serde(default)]
    pub frame: Option<String>,
    #[serde(default)]
    pub sign: Option<toml::Value>,
    #[serde(default)]
    pub scale: Option<f64>,
    #[serde(default)]
    pub offset: Option<f64>,
    #[serde(default)]
    pub joint: Option<usize>,
    #[serde(default)]
    pub limit: Option<f64>,
}

/// `[runs]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RunsFile {
    pub pattern: String,
}

/// `[time]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TimeFile {
    #[serde(default)]
    pub no_stamp: Option<f64>,
    #[serde(default)]
    pub repeated: Option<String>,
    #[serde(default)]
    pub on_gap: Option<String>,
}

/// `[align]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct AlignFile {
    #[serde(default)]
    pub line: Option<i64>,
    #[serde(default)]
    pub time: Option<f64>,
    #[serde(default)]
    pub event: Option<String>,
}

/// `[command]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct CommandFile {
    #[serde(default)]
    pub meaning: Option<String>,
    #[serde(default)]
    pub unit: Option<String>,
    #[serde(default)]
    pub scale: Option<f64>,
    #[serde(default)]
    pub offset: Option<f64>,
    #[serde(rename = "mode", default)]
    pub modes: Vec<ModeFile>,
}

/// One `[[command.mode]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ModeFile {
    pub value: i64,
    pub meaning: String,
    #[serde(default)]
    pub unit: Option<String>,
    #[serde(default)]
    pub scale: Option<f64>,
    #[serde(default)]
    pub offset: Option<f64>,
}
