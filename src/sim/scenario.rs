//! The simulation scenario file (params/scenario.toml): logger timing,
//! sensor settings, initial drift, one maneuver per experiment, and the
//! optional model forms (`[forms]`, [`super::forms`]).

use super::forms::Forms;
pub use super::settings::Sensors;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// Logger timing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Timing {
    /// Lines per run.
    pub lines: usize,
    /// Shortest cycle (s).
    pub min_period: f64,
    /// Mean exponential delay added to each cycle (s).
    pub mean_delay: f64,
    /// Probability that a cycle stalls for one more period.
    pub stall_probability: f64,
    /// Range of the OS clock at line 1 (s).
    pub clock_start: [f64; 2],
}

/// Initial drift.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// Start position spread (m).
    pub position_spread: f64,
    /// CM velocity standard deviation (m/s).
    pub velocity_sd: f64,
    /// Base rate standard deviation (deg/s).
    pub rate_sd: f64,
}

/// A locked joint of a maneuver.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LockedJoint {
    /// Joint (1-based).
    pub joint: usize,
    /// Nominal lock angle (rad).
    pub angle: f64,
    /// Uniform spread (rad).
    pub spread: f64,
    /// Brace to attach, by name.
    #[serde(default)]
    pub brace: Option<String>,
}

/// One experiment's maneuver.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Maneuver {
    /// The free joints (1-based), in order; the others must be locked.
    pub joints_moving: Vec<usize>,
    /// PD gains per free joint.
    pub kp: Vec<f64>,
    /// PD gains per free joint.
    pub kd: Vec<f64>,
    /// Start angles per free joint (rad).
    pub q_start: Vec<f64>,
    /// Spreads.
    pub q_start_spread: Vec<f64>,
    /// End angles per free joint (rad).
    pub q_end: Vec<f64>,
    /// Spreads.
    pub q_end_spread: Vec<f64>,
    /// Locked joints.
    #[serde(default)]
    pub lock: Vec<LockedJoint>,
    /// Thrusters firing throughout.
    #[serde(default)]
    pub thrusters: Vec<u32>,
}

/// The scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Timing.
    pub timing: Timing,
    /// Sensors.
    pub sensors: Sensors,
    /// Initial drift.
    pub initial: Initial,
    /// Maneuvers by experiment name.
    pub experiment: BTreeMap<String, Maneuver>,
    /// Model forms (optional; absent is today's simulator).
    #[serde(default, skip_serializing_if = "Forms::is_default")]
    pub forms: Forms,
}

impl Scenario {
    /// Load and check.
    pub fn load(path: &Path) -> anyhow::Result<Scenario> {
        crate::io::register_input(path);
        use anyhow::Context;
        let text = crate::bundled::read_to_string(path)
            .with_context(|| format!("{}: cannot read scenario file", path.display()))?;
        let s: Scenario =
            toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {}", path.display(), e.to_string().trim_end()))?;
        s.check().map_err(|m| anyhow::anyhow!("{}: {m}", path.display()))?;
        Ok(s)
    }

    fn check(&self) -> Result<(), String> {
        if self.timing.lines <= crate::recording::COMMAND_LINE + 5 {
            return Err(format!(
                "timing.lines = {}: a run needs more than 105 lines",
                self.timing.lines
            ));
        }
        if self.timing.min_period.is_nan() || self.timing.min_period <= 0.0 {
            return Err("timing.min_period must be positive".into());
        }
        self.forms.check()?;
        for (name, m) in &self.experiment {
            let n = m.joints_moving.len();
            for (key, len) in [
                ("kp", m.kp.len()),
                ("kd", m.kd.len()),
                ("q_start", m.q_start.len()),
                ("q_start_spread", m.q_start_spread.len()),
                ("q_end", m.q_end.len()),
                ("q_end_spread", m.q_end_spread.len()),
            ] {
                if len != n {
                    return Err(format!(
                        "experiment.{name}.{key} has {len} entries; joints_moving has {n}"
                    ));
                }
            }
        }
        Ok(())
    }

    /// The maneuver of an experiment.
    pub fn maneuver(&self, name: &str) -> anyhow::Result<&Maneuver> {
        self.experiment.get(name).ok_or_else(|| {
            anyhow::anyhow!(
                "no experiment `{name}` in the scenario file (it defines: {})",
                self.experiment.keys().cloned().collect::<Vec<_>>().join(", ")
            )
        })
    }
}
