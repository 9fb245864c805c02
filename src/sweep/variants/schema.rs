//! The variants file's TOML schema, as serde reads it.

use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileSchema {
    #[serde(default)]
    pub(super) description: Option<String>,
    #[serde(default, rename = "variant")]
    pub(super) variants: Vec<NamedSchema>,
    #[serde(default, rename = "grid")]
    pub(super) grids: Vec<GridSchema>,
    #[serde(default)]
    pub(super) monte_carlo: Option<McSchema>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct NamedSchema {
    pub(super) name: String,
    #[serde(default)]
    pub(super) note: Option<String>,
    #[serde(default)]
    pub(super) set: toml::Table,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct GridSchema {
    pub(super) name: String,
    #[serde(default)]
    pub(super) note: Option<String>,
    pub(super) param: String,
    pub(super) values: toml::Value,
    #[serde(default)]
    pub(super) param2: Option<String>,
    #[serde(default)]
    pub(super) values2: Option<toml::Value>,
    #[serde(default)]
    pub(super) set: toml::Table,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct McSchema {
    #[serde(default)]
    pub(super) name: Option<String>,
    #[serde(default)]
    pub(super) note: Option<String>,
    pub(super) seed: u64,
    pub(super) draws: usize,
    #[serde(default)]
    pub(super) set: toml::Table,
    #[serde(rename = "param")]
    pub(super) params: Vec<McParamSchema>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct McParamSchema {
    pub(super) key: String,
    pub(super) dist: String,
    #[serde(default)]
    pub(super) mean: Option<f64>,
    #[serde(default)]
    pub(super) sd: Option<f64>,
    #[serde(default)]
    pub(super) lo: Option<f64>,
    #[serde(default)]
    pub(super) hi: Option<f64>,
}
