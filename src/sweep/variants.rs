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

use super::SweepError;
use crate::rng::Rng;
use serde::{Deserialize, Serialize};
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

/// A Monte Carlo distribution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "dist", rename_all = "snake_case")]
pub enum Dist {
    /// mean + sd·z.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation.
        sd: f64,
    },
    /// nominal·(1 + sd·z).
    RelativeNormal {
        /// Standard deviation as a fraction of the nominal value.
        sd: f64,
    },
    /// Uniform in [lo, hi).
    Uniform {
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
    /// nominal·u, u uniform in [lo, hi).
    RelativeUniform {
        /// Lower factor.
        lo: f64,
        /// Upper factor.
        hi: f64,
    },
}

impl Dist {
    fn draw(&self, nominal: f64, rng: &mut Rng) -> f64 {
        match *self {
            Dist::Normal { mean, sd } => mean + sd * rng.normal(),
            Dist::RelativeNormal { sd } => nominal * (1.0 + sd * rng.normal()),
            Dist::Uniform { lo, hi } => rng.range(lo, hi),
            Dist::RelativeUniform { lo, hi } => nominal * rng.range(lo, hi),
        }
    }

    /// A short description, e.g. `normal(0.251, 0.025)`.
    pub fn describe(&self, nominal: f64) -> String {
        let f = fmt_value;
        match *self {
            Dist::Normal { mean, sd } => format!("normal(mean {}, sd {})", f(mean), f(sd)),
            Dist::RelativeNormal { sd } => {
                format!(
                    "normal(mean {}, sd {} = {}·nominal)",
                    f(nominal),
                    f(sd * nominal),
                    f(sd)
                )
            }
            Dist::Uniform { lo, hi } => format!("uniform[{}, {})", f(lo), f(hi)),
            Dist::RelativeUniform { lo, hi } => format!(
                "uniform[{}, {}) = nominal·[{}, {})",
                f(nominal * lo),
                f(nominal * hi),
                f(lo),
                f(hi)
            ),
        }
    }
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

// ------------------------------------------------------------------ file schema

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileSchema {
    #[serde(default)]
    description: Option<String>,
    #[serde(default, rename = "variant")]
    variants: Vec<NamedSchema>,
    #[serde(default, rename = "grid")]
    grids: Vec<GridSchema>,
    #[serde(default)]
    monte_carlo: Option<McSchema>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct NamedSchema {
    name: String,
    #[serde(default)]
    note: Option<String>,
    #[serde(default)]
    set: toml::Table,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct GridSchema {
    name: String,
    #[serde(default)]
    note: Option<String>,
    param: String,
    values: toml::Value,
    #[serde(default)]
    param2: Option<String>,
    #[serde(default)]
    values2: Option<toml::Value>,
    #[serde(default)]
    set: toml::Table,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct McSchema {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    note: Option<String>,
    seed: u64,
    draws: usize,
    #[serde(default)]
    set: toml::Table,
    #[serde(rename = "param")]
    params: Vec<McParamSchema>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct McParamSchema {
    key: String,
    dist: String,
    #[serde(default)]
    mean: Option<f64>,
    #[serde(default)]
    sd: Option<f64>,
    #[serde(default)]
    lo: Option<f64>,
    #[serde(default)]
    hi: Option<f64>,
}

/// A variants file as read, before the nominal values of its keys are known.
#[derive(Debug)]
pub struct VariantsFile {
    path: PathBuf,
    schema: FileSchema,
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
        let schema: FileSchema = toml::from_str(text).map_err(|e| SweepError::Syntax {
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
        let path = &self.path;
        let s = &self.schema;
        let entry_err = |entry: String, key: &str, message: String| SweepError::Entry {
            path: path.clone(),
            entry,
            key: key.to_string(),
            message,
        };
        let nominal_of = |entry: &str, key: &str| -> Result<f64, SweepError> {
            let v = lookup(reference, key).map_err(|m| {
                entry_err(
                    entry.to_string(),
                    key,
                    format!("{m} (in the reference parameter file {})", reference_path.display()),
                )
            })?;
            match v {
                toml::Value::Float(x) => Ok(*x),
                toml::Value::Integer(i) => Ok(*i as f64),
                other => Err(entry_err(
                    entry.to_string(),
                    key,
                    format!(
                        "a grid or Monte Carlo parameter must be a number; {} has {} there (give one component, e.g. `{key}[0]`)",
                        reference_path.display(),
                        other.type_str()
                    ),
                )),
            }
        };
        let mut variants: Vec<Variant> = Vec::new();
        let mut names = std::collections::HashSet::new();
        let mut push = |variants: &mut Vec<Variant>, mut v: Variant| -> Result<(), SweepError> {
            if !names.insert(v.name.clone()) {
                return Err(entry_err(
                    format!("variant \"{}\"", v.name),
                    "name",
                    "two variants have this name; names must be unique".into(),
                ));
            }
            v.index = variants.len();
            variants.push(v);
            Ok(())
        };

        // Named variants; the first without overrides is the nominal reference.
        let mut named = Vec::new();
        for (i, nv) in s.variants.iter().enumerate() {
            let entry = format!("variant \"{}\"", nv.name);
            if nv.name.trim().is_empty() {
                return Err(entry_err(
                    format!("variant[{i}]"),
                    "name",
                    "a variant needs a non-empty name".into(),
                ));
            }
            let overrides = flatten(&nv.set, &entry, path)?;
            named.push(Variant {
                index: 0,
                name: nv.name.clone(),
                note: nv.note.clone().unwrap_or_default(),
                group: Group::Named,
                overrides,
                coords: Vec::new(),
            });
        }
        match named.iter().position(|v| v.overrides.is_empty()) {
            Some(k) => {
                let v = named.remove(k);
                push(&mut variants, v)?;
            }
            None => push(
                &mut variants,
                Variant {
                    index: 0,
                    name: "nominal".into(),
                    note: format!("{} as it is (added as the reference)", reference_path.display()),
                    group: Group::Named,
                    overrides: Vec::new(),
                    coords: Vec::new(),
                },
            )?,
        }
        for v in named {
            push(&mut variants, v)?;
        }

        // Grids.
        let mut grids = Vec::new();
        for (gi, g) in s.grids.iter().enumerate() {
            let entry = format!("grid \"{}\"", g.name);
            if g.name.trim().is_empty() {
                return Err(entry_err(
                    format!("grid[{gi}]"),
                    "name",
                    "a grid needs a non-empty name".into(),
                ));
            }
            let base = flatten(&g.set, &entry, path)?;
            let mut keys = vec![g.param.clone()];
            let mut values = vec![grid_values(&g.values, &entry, "values", path)?];
            match (&g.param2, &g.values2) {
                (Some(k2), Some(v2)) => {
                    if *k2 == g.param {
                        return Err(entry_err(
                            entry,
                            "param2",
                            "the second axis sweeps the same key as the first".into(),
                        ));
                    }
                    keys.push(k2.clone());
                    values.push(grid_values(v2, &entry, "values2", path)?);
                }
                (None, None) => {}
                (Some(_), None) => {
                    return Err(entry_err(
                        entry,
                        "values2",
                        "`param2` is given but `values2` is missing".into(),
                    ));
                }
                (None, Some(_)) => {
                    return Err(entry_err(
                        entry,
                        "param2",
                        "`values2` is given but `param2` is missing".into(),
                    ));
                }
            }
            let nominal = keys
                .iter()
                .map(|k| nominal_of(&entry, k))
                .collect::<Result<Vec<_>, _>>()?;
            let total: usize = values.iter().map(|v| v.len()).product();
            if variants.len() + total > MAX_VARIANTS {
                return Err(entry_err(
                    entry,
                    "values",
                    format!("{total} grid points: more than {MAX_VARIANTS} variants in all"),
                ));
            }
            let mut idx = Vec::with_capacity(total);
            let n2 = values.get(1).map(|v| v.len()).unwrap_or(1);
            for a in 0..values[0].len() {
                for b in 0..n2 {
                    let mut coords = vec![values[0][a]];
                    if keys.len() == 2 {
                        coords.push(values[1][b]);
                    }
                    let mut overrides = base.clone();
                    for (k, x) in keys.iter().zip(&coords) {
                        overrides.retain(|(ok, _)| ok != k);
                        overrides.push((k.clone(), toml::Value::Float(*x)));
                    }
                    let name = format!(
                        "{}: {}",
                        g.name,
                        keys.iter()
                            .zip(&coords)
                            .map(|(k, x)| format!("{k} = {}", fmt_value(*x)))
                            .collect::<Vec<_>>()
                            .join(", ")
                    );
                    idx.push(variants.len());
                    push(
                        &mut variants,
                        Variant {
                            index: 0,
                            name,
                            note: g.note.clone().unwrap_or_default(),
                            group: Group::Grid(gi),
                            overrides,
                            coords,
                        },
                    )?;
                }
            }
            grids.push(GridSpec {
                name: g.name.clone(),
                note: g.note.clone().unwrap_or_default(),
                keys,
                values,
                nominal,
                variants: idx,
            });
        }

        // Monte Carlo.
        let monte_carlo = match &s.monte_carlo {
            None => None,
            Some(mc) => {
                let entry = "monte_carlo".to_string();
                if mc.draws == 0 {
                    return Err(entry_err(entry, "draws", "expected at least one draw".into()));
                }
                if variants.len() + mc.draws > MAX_VARIANTS {
                    return Err(entry_err(
                        entry,
                        "draws",
                        format!("more than {MAX_VARIANTS} variants in all"),
                    ));
                }
                if mc.params.is_empty() {
                    return Err(entry_err(
                        entry,
                        "param",
                        "expected at least one [[monte_carlo.param]]".into(),
                    ));
                }
                let base = flatten(&mc.set, &entry, path)?;
                let mut params: Vec<McParam> = Vec::new();
                for (pi, p) in mc.params.iter().enumerate() {
                    let pe = format!("monte_carlo.param[{pi}]");
                    if params.iter().any(|q| q.key == p.key) {
                        return Err(entry_err(pe, &p.key, "this key is drawn twice".into()));
                    }
                    let nominal = nominal_of(&pe, &p.key)?;
                    let dist = parse_dist(p, nominal).map_err(|(field, m)| entry_err(pe.clone(), field, m))?;
                    params.push(McParam {
                        key: p.key.clone(),
                        dist,
                        nominal,
                    });
                }
                let name = mc.name.clone().unwrap_or_else(|| "monte carlo".into());
                let width = mc.draws.to_string().len().max(4);
                let mut idx = Vec::with_capacity(mc.draws);
                for d in 0..mc.draws {
                    let mut rng = Rng::derive(mc.seed, d as u64 + 1);
                    let coords: Vec<f64> = params.iter().map(|p| p.dist.draw(p.nominal, &mut rng)).collect();
                    let mut overrides = base.clone();
                    for (p, x) in params.iter().zip(&coords) {
                        overrides.retain(|(ok, _)| ok != &p.key);
                        overrides.push((p.key.clone(), toml::Value::Float(*x)));
                    }
                    idx.push(variants.len());
                    push(
                        &mut variants,
                        Variant {
                            index: 0,
                            name: format!("{name} #{d:0width$}"),
                            note: String::new(),
                            group: Group::MonteCarlo,
                            overrides,
                            coords,
                        },
                    )?;
                }
                Some(McSpec {
                    name,
                    note: mc.note.clone().unwrap_or_default(),
                    seed: mc.seed,
                    draws: mc.draws,
                    params,
                    variants: idx,
                })
            }
        };
        Ok(VariantSet {
            path: path.clone(),
            description: s.description.clone().unwrap_or_default(),
            variants,
            nominal: 0,
            grids,
            monte_carlo,
        })
    }
}

fn parse_dist(p: &McParamSchema, nominal: f64) -> Result<Dist, (&'static str, String)> {
    let need = |field: &'static str, v: Option<f64>| -> Result<f64, (&'static str, String)> {
        match v {
            Some(x) if x.is_finite() => Ok(x),
            Some(x) => Err((field, format!("`{field}` = {x}: expected a finite number"))),
            None => Err((field, format!("dist = \"{}\" needs `{field}`", p.dist))),
        }
    };
    let unused = |fields: &[(&'static str, Option<f64>)]| -> Result<(), (&'static str, String)> {
        for (f, v) in fields {
            if v.is_some() {
                return Err((f, format!("dist = \"{}\" does not use `{f}`", p.dist)));
            }
        }
        Ok(())
    };
    let sd_ok = |sd: f64| {
        if sd > 0.0 {
            Ok(sd)
        } else {
            Err(("sd", format!("`sd` = {sd}: expected a positive standard deviation")))
        }
    };
    let range_ok = |lo: f64, hi: f64| {
        if hi > lo {
            Ok((lo, hi))
        } else {
            Err(("hi", format!("`hi` = {hi} must exceed `lo` = {lo}")))
        }
    };
    match p.dist.as_str() {
        "normal" => {
            unused(&[("lo", p.lo), ("hi", p.hi)])?;
            let sd = sd_ok(need("sd", p.sd)?)?;
            let mean = match p.mean {
                Some(m) => need("mean", Some(m))?,
                None => nominal,
            };
            Ok(Dist::Normal { mean, sd })
        }
        "relative_normal" => {
            unused(&[("lo", p.lo), ("hi", p.hi), ("mean", p.mean)])?;
            Ok(Dist::RelativeNormal {
                sd: sd_ok(need("sd", p.sd)?)?,
            })
        }
        "uniform" => {
            unused(&[("sd", p.sd), ("mean", p.mean)])?;
            let (lo, hi) = range_ok(need("lo", p.lo)?, need("hi", p.hi)?)?;
            Ok(Dist::Uniform { lo, hi })
        }
        "relative_uniform" => {
            unused(&[("sd", p.sd), ("mean", p.mean)])?;
            let (lo, hi) = range_ok(need("lo", p.lo)?, need("hi", p.hi)?)?;
            Ok(Dist::RelativeUniform { lo, hi })
        }
        other => Err((
            "dist",
            format!("unknown distribution \"{other}\": expected normal, relative_normal, uniform or relative_uniform"),
        )),
    }
}

fn grid_values(v: &toml::Value, entry: &str, field: &str, path: &Path) -> Result<Vec<f64>, SweepError> {
    let err = |message: String| SweepError::Entry {
        path: path.to_path_buf(),
        entry: entry.to_string(),
        key: field.to_string(),
        message,
    };
    let num = |x: &toml::Value, what: &str| -> Result<f64, SweepError> {
        let f = match x {
            toml::Value::Float(f) => *f,
            toml::Value::Integer(i) => *i as f64,
            other => return Err(err(format!("{what}: expected a number, found {}", other.type_str()))),
        };
        if f.is_finite() {
            Ok(f)
        } else {
            Err(err(format!("{what} = {f}: expected a finite number")))
        }
    };
    let out = match v {
        toml::Value::Array(a) => {
            if a.is_empty() {
                return Err(err("an empty list of values".into()));
            }
            a.iter()
                .enumerate()
                .map(|(i, x)| num(x, &format!("value {i}")))
                .collect::<Result<Vec<_>, _>>()?
        }
        toml::Value::Table(t) => {
            for k in t.keys() {
                if !["from", "to", "steps"].contains(&k.as_str()) {
                    return Err(err(format!(
                        "unknown field `{k}`: expected {{ from, to, steps }} or a list"
                    )));
                }
            }
            let get = |k: &str| {
                t.get(k)
                    .ok_or_else(|| err(format!("`{k}` is missing: expected {{ from, to, steps }}")))
            };
            let from = num(get("from")?, "from")?;
            let to = num(get("to")?, "to")?;
            let steps = match get("steps")? {
                toml::Value::Integer(s) if *s >= 2 => *s as usize,
                other => return Err(err(format!("steps = {other}: expected an integer ≥ 2"))),
            };
            if steps > MAX_VARIANTS {
                return Err(err(format!("steps = {steps}: at most {MAX_VARIANTS}")));
            }
            if to == from {
                return Err(err(format!("from = to = {from}: the range is empty")));
            }
            (0..steps)
                .map(|i| {
                    let x = from + (to - from) * i as f64 / (steps - 1) as f64;
                    // Round to 12 significant digits so that names read well.
                    round_sig(x, 12)
                })
                .collect()
        }
        other => {
            return Err(err(format!(
                "expected {{ from, to, steps }} or a list of numbers, found {}",
                other.type_str()
            )));
        }
    };
    let mut sorted = out.clone();
    sorted.sort_by(f64::total_cmp);
    if sorted.windows(2).any(|w| w[0] == w[1]) {
        return Err(err("a value appears twice".into()));
    }
    Ok(out)
}

fn round_sig(x: f64, digits: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let e = digits - 1 - x.abs().log10().floor() as i32;
    let f = 10f64.powi(e);
    (x * f).round() / f
}

/// A number for names and tables: the shortest form that round-trips,
/// after rounding to 10 significant digits.
pub fn fmt_value(x: f64) -> String {
    format!("{}", round_sig(x, 10))
}

/// Flatten a `set` table into (dotted key, value) pairs: quoted keys
/// (`"link[0].mass" = 1`) are kept as written, nested tables from bare dotted
/// keys (`link.0.mass = 1`) are joined with dots.
fn flatten(set: &toml::Table, entry: &str, path: &Path) -> Result<Vec<(String, toml::Value)>, SweepError> {
    fn walk(prefix: &str, t: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
        for (k, v) in t {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                toml::Value::Table(inner) => walk(&key, inner, out),
                other => out.push((key, other.clone())),
            }
        }
    }
    let mut out = Vec::new();
    walk("", set, &mut out);
    for (k, _) in &out {
        if k.trim().is_empty() {
            return Err(SweepError::Entry {
                path: path.to_path_buf(),
                entry: entry.to_string(),
                key: k.clone(),
                message: "an empty key".into(),
            });
        }
    }
    Ok(out)
}

/// The value at a dotted key of a parameter table (the syntax of
/// [`crate::params::apply_override`]: `link[0].inertia`, `link.0.inertia`,
/// `link[0].cm[1]`).
pub fn lookup<'a>(table: &'a toml::Table, key: &str) -> Result<&'a toml::Value, String> {
    enum Part<'k> {
        Name(&'k str),
        Index(usize),
    }
    let mut parts = Vec::new();
    for seg in key.split('.') {
        if seg.is_empty() {
            return Err(format!("malformed key `{key}`"));
        }
        let (name, mut rest) = match seg.find('[') {
            Some(p) => (&seg[..p], &seg[p..]),
            None => (seg, ""),
        };
        if !name.is_empty() {
            match name.parse::<usize>() {
                Ok(i) => parts.push(Part::Index(i)),
                Err(_) => parts.push(Part::Name(name)),
            }
        }
        while !rest.is_empty() {
            let close = rest.find(']').ok_or_else(|| format!("malformed key `{key}`"))?;
            let i: usize = rest[1..close]
                .parse()
                .map_err(|_| format!("malformed index in `{key}`"))?;
            parts.push(Part::Index(i));
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return Err(format!("malformed key `{key}`"));
            }
        }
    }
    let mut it = parts.into_iter();
    let first = match it.next() {
        Some(Part::Name(n)) => n,
        _ => return Err("a key must start with a name".into()),
    };
    let mut cur = table
        .get(first)
        .ok_or_else(|| format!("no key `{first}` in the parameter file"))?;
    for p in it {
        cur = match (p, cur) {
            (Part::Name(n), toml::Value::Table(t)) => t.get(n).ok_or_else(|| format!("no key `{n}` here"))?,
            (Part::Name(n), _) => return Err(format!("`{n}`: the parent is not a table")),
            (Part::Index(i), toml::Value::Array(a)) => a
                .get(i)
                .ok_or_else(|| format!("index {i} is out of range (the array has {} entries)", a.len()))?,
            (Part::Index(i), _) => return Err(format!("[{i}]: the parent is not an array")),
        };
    }
    Ok(cur)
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
    fn lookup_follows_the_override_syntax() {
        let t = reference();
        assert_eq!(lookup(&t, "link[1].mass").unwrap().as_float(), Some(2.0));
        assert_eq!(lookup(&t, "link.0.cm[1]").unwrap().as_float(), Some(0.1));
        assert!(lookup(&t, "link[2].mass").unwrap_err().contains("out of range"));
        assert!(lookup(&t, "lnk[0].mass").unwrap_err().contains("lnk"));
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
