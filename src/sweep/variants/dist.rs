//! The Monte Carlo's distributions: how each is read from the file and drawn.

use super::fmt_value;
use super::schema::McParamSchema;
use crate::rng::Rng;
use serde::Serialize;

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
    pub(super) fn draw(&self, nominal: f64, rng: &mut Rng) -> f64 {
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

pub(super) fn parse_dist(p: &McParamSchema, nominal: f64) -> Result<Dist, (&'static str, String)> {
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
