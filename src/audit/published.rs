//! The thesis's printed tables (params/thesis-published.toml).

use serde::{Deserialize, Serialize};
use std::path::Path;

/// Table 2.1.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dh {
    /// a_{i−1} (m).
    pub a: Vec<f64>,
    /// d_i (m).
    pub d: Vec<f64>,
}

/// One puck row of table 3.1.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PuckLoad {
    /// x in link 0 (m).
    pub x: f64,
    /// y in link 0 (m).
    pub y: f64,
    /// Scale reading (kg).
    pub weight_kg: f64,
}

/// Table 3.1.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table31 {
    /// Weight of the base alone (lb).
    pub base_weight_lb: f64,
    /// The agreement the thesis states between the puck sum and the weight.
    pub stated_agreement: f64,
    /// The three puck loads.
    pub puck: Vec<PuckLoad>,
}

/// Table 3.2.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table32 {
    /// CM of each link in its own frame (m).
    pub cm: Vec<[f64; 2]>,
    /// Masses (kg).
    pub mass: Vec<f64>,
}

/// The two stated total masses.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TotalMass {
    /// §3.1.2 (lb).
    pub section_3_1_2_lb: f64,
    /// §4.5 (kg).
    pub section_4_5_kg: f64,
}

/// Table 3.3.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table33 {
    /// μ_0..μ_{N+1}.
    pub mu: Vec<f64>,
}

/// One link of table 3.4.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table34Row {
    /// Link index.
    pub link: usize,
    /// l* (absent for the base).
    #[serde(default)]
    pub l_star: Option<[f64; 2]>,
    /// c*.
    pub c_star: [f64; 2],
    /// r*.
    pub r_star: [f64; 2],
}

/// Table 3.5.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table35 {
    /// I_0..I_N (kg m²).
    pub inertia: Vec<f64>,
}

/// §3.1.5 / §4.5 thruster numbers.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThrusterNumbers {
    /// Scale reading (g).
    pub scale_reading_g: f64,
    /// Stated force (N).
    pub force_n: f64,
    /// Stated force (lbf).
    pub force_lbf: f64,
    /// Stated CM acceleration (m/s²).
    pub cm_acceleration: f64,
}

/// §2.1 frame size.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseSize {
    /// Side of the square frame (in).
    pub side_in: f64,
}

/// Everything printed.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Published {
    /// Table 2.1.
    pub table_2_1: Dh,
    /// Table 3.1.
    pub table_3_1: Table31,
    /// Table 3.2.
    pub table_3_2: Table32,
    /// Stated total masses.
    pub total_mass: TotalMass,
    /// Table 3.3.
    pub table_3_3: Table33,
    /// Table 3.4.
    pub table_3_4: Vec<Table34Row>,
    /// Table 3.5.
    pub table_3_5: Table35,
    /// Thruster numbers.
    pub thruster: ThrusterNumbers,
    /// Frame size.
    pub base_size: BaseSize,
}

impl Published {
    /// Load the file.
    pub fn load(path: &Path) -> anyhow::Result<Published> {
        crate::io::register_input(path);
        use anyhow::Context;
        let text = crate::bundled::read_to_string(path).with_context(|| format!("{}: cannot read", path.display()))?;
        toml::from_str(&text).with_context(|| format!("{}: not a valid published-tables file", path.display()))
    }
}
