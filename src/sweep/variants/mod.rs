//! The variants file (TOML): named variants, grids and a Monte Carlo, each a
//! list of parameter overrides, expanded into one flat, ordered list of
//! [`Variant`]s.
//!
//! ```toml
//! description = "what this file compares"
//!
//! [[variant]]                       # a named variant: any overrides
//! name = "table 3.3 masses"
//! note = "masses implied by table 3.3's mu with M = 50.36 lb"
//! set = { "link[0].mass" = 14.391, "link[1].mass" = 3.655, "link[2].mass" = 4.797 }
//!
//! [[grid]]                          # one or two parameters over ranges
//! name = "base inertia"
//! param = "link[0].inertia"
//! values = { from = 0.15, to = 0.40, steps = 26 }   # or an explicit list [0.2, 0.25, 0.3]
//! # param2 = "link[0].mass"         # optional second axis
//! # values2 = [14.0, 14.39, 15.0]
//! # set = { ... }                   # optional overrides applied at every grid point
//!
//! [monte_carlo]                     # parameters drawn from distributions
//! seed = 1
//! draws = 1000
//! # set = { ... }                   # optional overrides applied to every draw
//! [[monte_carlo.param]]
//! key = "link[0].inertia"
//! dist = "relative_normal"          # see below
//! sd = 0.1
//! ```
//!
//! Keys follow [`crate::params::apply_override`]: `link[0].inertia`,
//! `brace[0].mass`, `joint[1].torque_constant`, `imu.at` (an array value),
//! and a component of an array, `link[0].cm[1]`. Grid and Monte Carlo keys
//! must name a number.
//!
//! Distributions of `[[monte_carlo.param]]`:
//!
//! | `dist` | fields | value drawn |
//! |---|---|---|
//! | `normal` | `sd`, `mean` (default: the nominal value) | mean + sd·z |
//! | `relative_normal` | `sd` (a fraction) | nominal·(1 + sd·z) |
//! | `uniform` | `lo`, `hi` | uniform in [lo, hi) |
//! | `relative_uniform` | `lo`, `hi` (factors) | nominal·u, u uniform in [lo, hi) |
//!
//! The nominal value of a key is read from the reference parameter file (the
//! first folder's). Draw d uses its own generator, `Rng::derive(seed, d + 1)`,
//! drawing the parameters in file order: draw d is the same whatever the
//! number of draws or threads.
//!
//! Order of the expanded list: a nominal reference first (the first named
//! variant without overrides, else one is added under the name "nominal"),
//! then the named variants in file order, the grid points (row-major: the
//! second axis varies fastest), and the Monte Carlo draws.

//!
//! The file's schema is in `schema`, its expansion in `expand`, the
//! distributions in `dist`, and the keys, grid axes and number formats in
//! `keys`.

mod dist;
mod expand;
mod keys;
mod schema;

pub use dist::Dist;
pub use keys::{fmt_value, lookup};

use super::SweepError;
use keys::round_sig;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Where a variant comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Group {
    /// A named variant (or the nominal reference).
    Named,
    /// A point of grid `index` of [`VariantSet::grids`].
    Grid(usize),
    /// A draw of the Monte Carlo.
    MonteCarlo,
}

/// One parameter variant: a list of overrides of the vehicle parameter file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Variant {
    /// Position in [`VariantSet::variants`].
    pub index: usize,
    /// Display name (unique).
    pub name: String,
    /// The file's note, if any.
    pub note: String,
    /// Where it comes from.
    pub group: Group,
    /// Overrides, in the order they are applied (dotted key, TOML value).
    #[serde(serialize_with = "ser_overrides")]
    pub overrides: Vec<(String, toml::Value)>,
    /// Values of the swept parameters: the grid axes, or the Monte Carlo
    /// parameters in file order (empty for a named variant).
    pub coords: Vec<f64>,
}

fn ser_overrides<S: serde::Serializer>(o: &[(String, toml::Value)], s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeMap;
    let mut m = s.serialize_map(Some(o.len()))?;
    for (k, v) in o {
        m.serialize_entry(k, &v.to_string())?;
    }
    m.end()
}

impl Variant {
    /// The overrides as `key = value; …` (for tables; numbers to 6
    /// significant digits, the exact values are in `variants.csv`).
    pub fn overrides_text(&self) -> String {
        if self.overrides.is_empty() {
            return "(none)".into();
        }
        fn show(v: &toml::Value) -> String {
            match v {
                toml::Value::Float(x) => format!("{}", round_sig(*x, 6)),
                toml::Value::Array(a) => format!("[{}]", a.iter().map(show).collect::<Vec<_>>().join(", ")),
                other => other.to_string(),
            }
        }
        self.overrides
            .iter()
            .map(|(k, v)| format!("{k} = {}", show(v)))
            .collect::<Vec<_>>()
            .join("; ")
    }
}

/// A grid of one or two parameters.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GridSpec {
    /// Name.
    pub name: String,
    /// Note.
    pub note: String,
    /// The swept keys (one or two).
    pub keys: Vec<String>,
    /// The values of each axis.
    pub values: Vec<Vec<f64>>,
    /// The nominal value of each key (reference parameter file).
    pub nominal: Vec<f64>,
    /// Indices of its variants, row-major (the second axis fastest).
    pub variants: Vec<usize>,
}

/// One Monte Carlo parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct McParam {
    /// The key.
    pub key: String,
    /// Its distribution.
    pub dist: Dist,
    /// Its nominal value (reference parameter file).
    pub nominal: f64,
}

/// The Monte Carlo of a variants file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct McSpec {
    /// Name.
    pub name: String,
    /// Note.
    pub note: String,
    /// Seed.
    pub seed: u64,
    /// Number of draws.
    pub draws: usize,
    /// The drawn parameters.
    pub params: Vec<McParam>,
    /// Indices of its variants, in draw order.
    pub variants: Vec<usize>,
}

/// A variants file, expanded.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariantSet {
    /// The variants file.
    pub path: PathBuf,
    /// Its description.
    pub description: String,
    /// Every variant, in evaluation order; [`nominal`](Self::nominal) first.
    pub variants: Vec<Variant>,
    /// Index of the nominal reference (no overrides): always 0.
    pub nominal: usize,
    /// The grids.
    pub grids: Vec<GridSpec>,
    /// The Monte Carlo, if any.
    pub monte_carlo: Option<McSpec>,
}

/// A variants file as read, before the nominal values of its keys are known.
#[derive(Debug)]
pub struct VariantsFile {
    path: PathBuf,
    schema: schema::FileSchema,
}

/// Most variants one file may expand to: a guard against a typo such as
/// `steps = 10000` in a two-axis grid (a sweep holds about 8 kB per variant
/// for 30 runs, so this is about 1 GB).
pub const MAX_VARIANTS: usize = 100_000;

impl VariantsFile {
    /// Read and parse a variants file (syntax and structure only).
    pub fn load(path: &Path) -> Result<VariantsFile, SweepError> {
        crate::io::register_input(path);
        let text = crate::bundled::read_to_string(path).map_err(|error| SweepError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        Self::parse(&text, path)
    }

    /// Parse variants-file text; `path` is used in messages.
    pub fn parse(text: &str, path: &Path) -> Result<VariantsFile, SweepError> {
        let schema: schema::FileSchema = toml::from_str(text).map_err(|e| SweepError::Syntax {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        Ok(VariantsFile {
            path: path.to_path_buf(),
            schema,
        })
    }

    /// Expand into the ordered list of variants. `reference` is the parsed
    /// reference parameter file (`reference_path` for messages): it gives
    /// the nominal value of every grid and Monte Carlo key. Overrides are
    /// checked against the parameter files later, by [`super::validate`].
    pub fn expand(&self, reference: &toml::Table, reference_path: &Path) -> Result<VariantSet, SweepError> {
        expand::expand(&self.path, &self.schema, reference, reference_path)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference() -> toml::Table {
        "[[link]]\nmass = 10.0\ninertia = 0.2\ncm = [0.0, 0.1]\n[[link]]\nmass = 2.0\ninertia = 0.01\ncm = [0.1, 0.0]\n"
            .parse()
            .unwrap()
    }

    #[test]
    fn expansion_orders_nominal_named_grid_mc() {
        let text = r#"
[[variant]]
name = "heavy"
set = { "link[0].mass" = 11.0 }
[[variant]]
name = "ref"
[[grid]]
name = "g"
param = "link[0].inertia"
values = { from = 0.1, to = 0.3, steps = 3 }
param2 = "link[1].mass"
values2 = [1, 2]
[monte_carlo]
seed = 3
draws = 4
[[monte_carlo.param]]
key = "link[0].cm[1]"
dist = "uniform"
lo = 0.0
hi = 0.2
"#;
        let f = VariantsFile::parse(text, Path::new("v.toml")).unwrap();
        let s = f.expand(&reference(), Path::new("p.toml")).unwrap();
        let names: Vec<&str> = s.variants.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(names[0], "ref");
        assert_eq!(names[1], "heavy");
        assert_eq!(s.variants.len(), 2 + 6 + 4);
        assert_eq!(s.grids[0].values[0], vec![0.1, 0.2, 0.3]);
        assert_eq!(s.variants[3].coords, vec![0.1, 2.0]);
        let mc = s.monte_carlo.as_ref().unwrap();
        // Draw d does not depend on the number of draws.
        let more = VariantsFile::parse(&text.replace("draws = 4", "draws = 9"), Path::new("v.toml"))
            .unwrap()
            .expand(&reference(), Path::new("p.toml"))
            .unwrap();
        let mc9 = more.monte_carlo.as_ref().unwrap();
        for d in 0..4 {
            assert_eq!(s.variants[mc.variants[d]].coords, more.variants[mc9.variants[d]].coords);
        }
    }

    #[test]
    fn bad_entries_name_the_entry_and_key() {
        let text = "[[grid]]\nname = \"g\"\nparam = \"link[0].cm\"\nvalues = [1.0]\n";
        let e = VariantsFile::parse(text, Path::new("v.toml"))
            .unwrap()
            .expand(&reference(), Path::new("p.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("v.toml") && e.contains("grid \"g\"") && e.contains("link[0].cm"),
            "{e}"
        );
        let text = "[monte_carlo]\nseed = 1\ndraws = 2\n[[monte_carlo.param]]\nkey = \"link[0].mass\"\ndist = \"gauss\"\nsd = 1.0\n";
        let e = VariantsFile::parse(text, Path::new("v.toml"))
            .unwrap()
            .expand(&reference(), Path::new("p.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("monte_carlo.param[0]") && e.contains("gauss"), "{e}");
    }
}
