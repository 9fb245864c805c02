//! The expansion of a variants file into the ordered list of variants:
//! the nominal reference, the named variants, each grid's points, the Monte
//! Carlo draws (the order and the rules are in the module above).

use super::super::SweepError;
use super::dist::parse_dist;
use super::keys::{flatten, grid_values, lookup};
use super::schema::{FileSchema, GridSchema, McSchema};
use super::{GridSpec, Group, MAX_VARIANTS, McParam, McSpec, Variant, VariantSet, fmt_value};
use crate::rng::Rng;
use std::collections::HashSet;
use std::path::{Path, PathBuf};

/// The variants so far, with what every part of the expansion needs.
struct Expansion<'a> {
    path: &'a PathBuf,
    reference: &'a toml::Table,
    reference_path: &'a Path,
    variants: Vec<Variant>,
    names: HashSet<String>,
}

/// Expand `schema` (read from `path`) against the reference parameter table.
pub(super) fn expand(
    path: &PathBuf,
    schema: &FileSchema,
    reference: &toml::Table,
    reference_path: &Path,
) -> Result<VariantSet, SweepError> {
    let mut e = Expansion {
        path,
        reference,
        reference_path,
        variants: Vec::new(),
        names: HashSet::new(),
    };
    e.named(schema)?;
    let mut grids = Vec::new();
    for (gi, g) in schema.grids.iter().enumerate() {
        grids.push(e.grid(gi, g)?);
    }
    let monte_carlo = match &schema.monte_carlo {
        None => None,
        Some(mc) => Some(e.monte_carlo(mc)?),
    };
    Ok(VariantSet {
        path: path.clone(),
        description: schema.description.clone().unwrap_or_default(),
        variants: e.variants,
        nominal: 0,
        grids,
        monte_carlo,
    })
}

impl Expansion<'_> {
    fn entry_err(&self, entry: String, key: &str, message: String) -> SweepError {
        SweepError::Entry {
            path: self.path.clone(),
            entry,
            key: key.to_string(),
            message,
        }
    }

    /// The nominal value of a grid or Monte Carlo key: a number in the
    /// reference parameter file.
    fn nominal_of(&self, entry: &str, key: &str) -> Result<f64, SweepError> {
        let rp = self.reference_path.display();
        let v = lookup(self.reference, key).map_err(|m| {
            self.entry_err(
                entry.to_string(),
                key,
                format!("{m} (in the reference parameter file {rp})"),
            )
        })?;
        match v {
            toml::Value::Float(x) => Ok(*x),
            toml::Value::Integer(i) => Ok(*i as f64),
            other => Err(self.entry_err(
                entry.to_string(),
                key,
                format!(
                    "a grid or Monte Carlo parameter must be a number; {rp} has {} there (give one component, e.g. `{key}[0]`)",
                    other.type_str()
                ),
            )),
        }
    }

    /// Append a variant under a unique name.
    fn push(&mut self, mut v: Variant) -> Result<(), SweepError> {
        if !self.names.insert(v.name.clone()) {
            return Err(self.entry_err(
                format!("variant \"{}\"", v.name),
                "name",
                "two variants have this name; names must be unique".into(),
            ));
        }
        v.index = self.variants.len();
        self.variants.push(v);
        Ok(())
    }

    /// Named variants; the first without overrides is the nominal reference
    /// (else one is added).
    fn named(&mut self, s: &FileSchema) -> Result<(), SweepError> {
        let mut named = Vec::new();
        for (i, nv) in s.variants.iter().enumerate() {
            let entry = format!("variant \"{}\"", nv.name);
            if nv.name.trim().is_empty() {
                return Err(self.entry_err(
                    format!("variant[{i}]"),
                    "name",
                    "a variant needs a non-empty name".into(),
                ));
            }
            let overrides = flatten(&nv.set, &entry, self.path)?;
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
                self.push(v)?;
            }
            None => self.push(Variant {
                index: 0,
                name: "nominal".into(),
                note: format!("{} as it is (added as the reference)", self.reference_path.display()),
                group: Group::Named,
                overrides: Vec::new(),
                coords: Vec::new(),
            })?,
        }
        for v in named {
            self.push(v)?;
        }
        Ok(())
    }

    /// The keys and values of a grid's one or two axes.
    fn grid_axes(&self, g: &GridSchema, entry: &str) -> Result<(Vec<String>, Vec<Vec<f64>>), SweepError> {
        let mut keys = vec![g.param.clone()];
        let mut values = vec![grid_values(&g.values, entry, "values", self.path)?];
        let err = |key: &str, m: &str| Err(self.entry_err(entry.to_string(), key, m.into()));
        match (&g.param2, &g.values2) {
            (Some(k2), Some(v2)) => {
                if *k2 == g.param {
                    return err("param2", "the second axis sweeps the same key as the first");
                }
                keys.push(k2.clone());
                values.push(grid_values(v2, entry, "values2", self.path)?);
            }
            (None, None) => {}
            (Some(_), None) => return err("values2", "`param2` is given but `values2` is missing"),
            (None, Some(_)) => return err("param2", "`values2` is given but `param2` is missing"),
        }
        Ok((keys, values))
    }

    /// Grid `gi`'s points, row-major (the second axis fastest).
    fn grid(&mut self, gi: usize, g: &GridSchema) -> Result<GridSpec, SweepError> {
        let entry = format!("grid \"{}\"", g.name);
        if g.name.trim().is_empty() {
            return Err(self.entry_err(format!("grid[{gi}]"), "name", "a grid needs a non-empty name".into()));
        }
        let base = flatten(&g.set, &entry, self.path)?;
        let (keys, values) = self.grid_axes(g, &entry)?;
        let nominal = keys
            .iter()
            .map(|k| self.nominal_of(&entry, k))
            .collect::<Result<Vec<_>, _>>()?;
        let total: usize = values.iter().map(|v| v.len()).product();
        if self.variants.len() + total > MAX_VARIANTS {
            return Err(self.entry_err(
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
                idx.push(self.variants.len());
                self.push(Variant {
                    index: 0,
                    name,
                    note: g.note.clone().unwrap_or_default(),
                    group: Group::Grid(gi),
                    overrides,
                    coords,
                })?;
            }
        }
        Ok(GridSpec {
            name: g.name.clone(),
            note: g.note.clone().unwrap_or_default(),
            keys,
            values,
            nominal,
            variants: idx,
        })
    }

    /// The Monte Carlo's parameters, each with its nominal value and distribution.
    fn mc_params(&self, mc: &McSchema) -> Result<Vec<McParam>, SweepError> {
        let mut params: Vec<McParam> = Vec::new();
        for (pi, p) in mc.params.iter().enumerate() {
            let pe = format!("monte_carlo.param[{pi}]");
            if params.iter().any(|q| q.key == p.key) {
                return Err(self.entry_err(pe, &p.key, "this key is drawn twice".into()));
            }
            let nominal = self.nominal_of(&pe, &p.key)?;
            let dist = parse_dist(p, nominal).map_err(|(field, m)| self.entry_err(pe.clone(), field, m))?;
            params.push(McParam {
                key: p.key.clone(),
                dist,
                nominal,
            });
        }
        Ok(params)
    }

    /// The Monte Carlo draws: draw d from its own generator, `Rng::derive(seed, d + 1)`.
    fn monte_carlo(&mut self, mc: &McSchema) -> Result<McSpec, SweepError> {
        let entry = "monte_carlo".to_string();
        if mc.draws == 0 {
            return Err(self.entry_err(entry, "draws", "expected at least one draw".into()));
        }
        if self.variants.len() + mc.draws > MAX_VARIANTS {
            return Err(self.entry_err(entry, "draws", format!("more than {MAX_VARIANTS} variants in all")));
        }
        if mc.params.is_empty() {
            return Err(self.entry_err(entry, "param", "expected at least one [[monte_carlo.param]]".into()));
        }
        let base = flatten(&mc.set, &entry, self.path)?;
        let params = self.mc_params(mc)?;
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
            idx.push(self.variants.len());
            self.push(Variant {
                index: 0,
                name: format!("{name} #{d:0width$}"),
                note: String::new(),
                group: Group::MonteCarlo,
                overrides,
                coords,
            })?;
        }
        Ok(McSpec {
            name,
            note: mc.note.clone().unwrap_or_default(),
            seed: mc.seed,
            draws: mc.draws,
            params,
            variants: idx,
        })
    }
}
