//! What a vehicle file may say about how well it knows a parameter: a
//! link's optional `uncertainty` table, one σ per parameter, absolute (in
//! the parameter's own unit) or relative (`"10%"`):
//!
//! ```toml
//! [[link]]
//! mass = 11.211
//! inertia = 0.20215
//! cm = [0.0, 0.0]
//! next = [0.0719, 0.2394]
//! uncertainty = { mass = "2%", inertia = "10%", next = 0.005 }
//! ```
//!
//! A parameter without one keeps its old meaning: a nominal value that the
//! data alone may contradict. With one, the torque-free diagnosis combines
//! what the runs say with what the bench says ([`crate::torque_free`]).
//! `next` is the σ of each component of the next joint's position (m).

use super::{ParamsError, ParamsFile};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A link's `uncertainty` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Uncertainty {
    /// σ of the mass.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<Sigma>,
    /// σ of the inertia.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<Sigma>,
    /// σ of each component of the next joint's position.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub next: Option<Sigma>,
}

/// One σ: a number in the parameter's unit, or a percentage of its value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Sigma {
    /// In the parameter's own unit.
    Absolute(f64),
    /// `"10%"`: relative to the parameter's value.
    Relative(String),
}

/// Largest relative σ a prior may state (a prior wider than this says
/// nothing a nominal value does not).
pub const MAX_RELATIVE: f64 = 1.0 / 3.0;

/// Largest σ of a joint position (m): no drawing is that far off.
pub const MAX_POSITION_SIGMA: f64 = 0.1;

impl Sigma {
    /// The absolute σ for a parameter of value `v`, or why it cannot be one.
    pub fn resolve(&self, v: f64) -> Result<f64, String> {
        let s = match self {
            Sigma::Absolute(s) => *s,
            Sigma::Relative(t) => {
                let t = t.trim();
                let Some(p) = t.strip_suffix('%') else {
                    return Err(format!("\"{t}\": expected a number, or a percentage such as \"10%\""));
                };
                let p: f64 = p
                    .trim()
                    .parse()
                    .map_err(|_| format!("\"{t}\": expected a percentage such as \"10%\""))?;
                p / 100.0 * v.abs()
            }
        };
        if s.is_finite() && s > 0.0 {
            Ok(s)
        } else {
            Err(format!("σ = {s}: expected a positive, finite uncertainty"))
        }
    }
}

/// Check every stated uncertainty against its parameter's bounds: a mass
/// or an inertia must stay positive within 3σ, a position's σ below
/// [`MAX_POSITION_SIGMA`].
pub(super) fn validate(f: &ParamsFile, path: &Path) -> Result<(), ParamsError> {
    let err = |key: String, value: String, expected: String| ParamsError::Invalid {
        path: path.to_path_buf(),
        key,
        value,
        expected,
    };
    let show = |s: &Sigma| match s {
        Sigma::Absolute(v) => format!("{v}"),
        Sigma::Relative(t) => format!("\"{t}\""),
    };
    for (i, l) in f.links.iter().enumerate() {
        let Some(u) = &l.uncertainty else { continue };
        for (name, sig, v) in [("mass", &u.mass, l.mass), ("inertia", &u.inertia, l.inertia)] {
            let Some(s) = sig else { continue };
            let key = format!("link[{i}].uncertainty.{name}");
            let sigma = s.resolve(v).map_err(|m| err(key.clone(), show(s), m))?;
            if sigma > MAX_RELATIVE * v {
                return Err(err(
                    key,
                    show(s),
                    format!(
                        "a σ of {sigma} on {name} = {v} reaches {} within 3σ, below the bound {name} > 0; expected at most {:.0} % of the value",
                        v - 3.0 * sigma,
                        100.0 * MAX_RELATIVE
                    ),
                ));
            }
        }
        if let Some(s) = &u.next {
            let key = format!("link[{i}].uncertainty.next");
            let r = l.next[0].hypot(l.next[1]);
            let sigma = s.resolve(r).map_err(|m| err(key.clone(), show(s), m))?;
            if sigma > MAX_POSITION_SIGMA {
                return Err(err(
                    key,
                    show(s),
                    format!("a σ of {sigma} m on a joint's position: expected at most {MAX_POSITION_SIGMA} m"),
                ));
            }
        }
    }
    Ok(())
}

/// A prior: the stated value and its σ.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Prior {
    /// The file's value.
    pub value: f64,
    /// Its stated σ.
    pub sigma: f64,
}

impl super::Params {
    /// The prior on link `link`'s mass, if the file states one.
    pub fn mass_prior(&self, link: usize) -> Option<Prior> {
        let l = self.file.links.get(link)?;
        let s = l.uncertainty.as_ref()?.mass.as_ref()?.resolve(l.mass).ok()?;
        Some(Prior {
            value: l.mass,
            sigma: s,
        })
    }
    /// The prior on link `link`'s inertia.
    pub fn inertia_prior(&self, link: usize) -> Option<Prior> {
        let l = self.file.links.get(link)?;
        let s = l.uncertainty.as_ref()?.inertia.as_ref()?.resolve(l.inertia).ok()?;
        Some(Prior {
            value: l.inertia,
            sigma: s,
        })
    }
    /// The priors on joint `joint`'s position (x, y) on the link before it.
    pub fn joint_position_prior(&self, joint: usize) -> Option<[Prior; 2]> {
        let l = self.file.links.get(joint.checked_sub(1)?)?;
        let s = l
            .uncertainty
            .as_ref()?
            .next
            .as_ref()?
            .resolve(l.next[0].hypot(l.next[1]))
            .ok()?;
        Some([0, 1].map(|c| Prior {
            value: l.next[c],
            sigma: s,
        }))
    }
}
