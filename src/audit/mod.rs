//! The chapter-3 tables (μ, barycentric vectors, inertias, dyadics and H⁺
//! at the home pose) derived from a parameter file, printed beside the
//! thesis's own numbers, and an audit of the published tables' internal
//! consistency.
//!
//! The audit never hides a difference: every published entry appears with
//! the derived value and the difference, and every inconsistency found in
//! the printed tables becomes a [`Finding`] that says what it means.

mod findings;
mod published;
mod render;

pub use findings::Finding;
pub use published::Published;
pub use render::{render_markdown, render_text};

use crate::math::{Vec2, v2};
use crate::model::{Assembly, Barycentric, Model, Workspace};
use crate::params::Params;
use serde::Serialize;

/// One pound in kilograms.
pub const LB: f64 = 0.453_592_37;
/// One inch in metres.
pub const INCH: f64 = 0.0254;
/// 1 kg m² in lb in² (the thesis's dyadic unit).
pub const KGM2_TO_LBIN2: f64 = 1.0 / (LB * INCH * INCH);
/// Tolerance for "reproduced" barycentric vector components (m).
pub const REPRODUCE_TOL: f64 = 0.5e-3;

/// A scalar compared with the thesis.
#[derive(Debug, Clone, Serialize)]
pub struct Compared {
    /// What it is, e.g. "μ_1".
    pub name: String,
    /// Derived from the parameter file.
    pub derived: f64,
    /// Printed in the thesis (if printed).
    pub thesis: Option<f64>,
    /// derived − thesis.
    pub diff: Option<f64>,
    /// Unit.
    pub unit: String,
}

/// A barycentric vector compared with table 3.4.
#[derive(Debug, Clone, Serialize)]
pub struct VectorRow {
    /// Link index.
    pub link: usize,
    /// "l*", "c*" or "r*".
    pub vector: String,
    /// Derived (m, own frame).
    pub derived: [f64; 2],
    /// Printed (m), if printed.
    pub thesis: Option<[f64; 2]>,
    /// Component differences derived − printed (m).
    pub diff: Option<[f64; 2]>,
    /// Both components within [`REPRODUCE_TOL`].
    pub reproduced: Option<bool>,
}

/// The dyadics and H⁺ at one pose.
#[derive(Debug, Clone, Serialize)]
pub struct PoseDynamics {
    /// Joint angles (rad).
    pub q: Vec<f64>,
    /// ⁰D_ij (kg m²), (n+1)×(n+1).
    pub d_ij: Vec<Vec<f64>>,
    /// ⁰D_j = Σ_i D_ij.
    pub d_j: Vec<f64>,
    /// ⁰D = Σ_j D_j, inertia about the system CM.
    pub d: f64,
    /// ⁰D_q (1×n).
    pub d_q: Vec<f64>,
    /// ⁰D_qq (n×n).
    pub d_qq: Vec<Vec<f64>>,
    /// H⁺ ((n+3)×(n+3)): kg in the x, y block, kg m² elsewhere.
    pub h_plus: Vec<Vec<f64>>,
    /// d̂_ij (kg m²).
    pub dhat: Vec<Vec<f64>>,
}

/// The whole `spacearm params` report.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The parameter file.
    pub params: String,
    /// Number of joints.
    pub n_joints: usize,
    /// Total mass (kg).
    pub total_mass: f64,
    /// Table 3.3.
    pub mu: Vec<Compared>,
    /// Table 3.4, per link and vector.
    pub barycentric: Vec<VectorRow>,
    /// Table 3.5.
    pub inertia: Vec<Compared>,
    /// Dyadics and H⁺ at the home pose q = 0 (derived vectors).
    pub home: PoseDynamics,
    /// The same from the printed table 3.4 and the thesis's printed
    /// formulas (D_ij = −M l*_j·r*_i, ...), when the vehicle is the thesis's.
    pub home_from_printed: Option<PoseDynamics>,
    /// Whether the thesis comparison applies (same number of links).
    pub compared_with_thesis: bool,
    /// Audit findings on the published tables.
    pub findings: Vec<Finding>,
}

/// Evaluate the dyadics and H⁺ of `model` at `q`.
pub fn pose_dynamics(model: &Model, q: &[f64]) -> PoseDynamics {
    let nb = model.n_bodies();
    let mut ws = Workspace::new();
    ws.update(model, q, &vec![0.0; nb]);
    let d_ij: Vec<Vec<f64>> = (0..nb).map(|i| (0..nb).map(|j| ws.dyadic(i, j)).collect()).collect();
    let d_j: Vec<f64> = (0..nb).map(|j| ws.dyadic_sum(j)).collect();
    let h = ws.h_plus(model);
    let h_plus: Vec<Vec<f64>> = (0..nb + 2).map(|i| (0..nb + 2).map(|j| h[(i, j)]).collect()).collect();
    PoseDynamics {
        q: q.to_vec(),
        d: d_j.iter().sum(),
        d_q: (1..nb).map(|j| h[(2, j + 2)]).collect(),
        d_qq: (1..nb).map(|i| (1..nb).map(|j| h[(i + 2, j + 2)]).collect()).collect(),
        d_ij,
        d_j,
        h_plus,
        dhat: (0..nb).map(|i| (0..nb).map(|j| ws.dhat(i, j)).collect()).collect(),
    }
}

/// The thesis's printed dyadic formulas (§3.1.4.1), generalised to N links:
/// D_ii = I_i + M_{<i} |l*_i|² + m_i |c*_i|² + M_{>i} |r*_i|² and
/// D_ij = −M (l*_j · r*_i) for i < j. They rely on the barycenter identity
/// Σ_k m_k v_ik = 0, so for vectors that break it they differ from the
/// direct sum Σ_k m_k v_ik · v_jk that [`Model`] uses.
pub fn thesis_formula_home(bary: &Barycentric, inertia: &[f64]) -> PoseDynamics {
    let nb = bary.n_bodies();
    let m = &bary.mass;
    let total = bary.total_mass;
    let mut d = vec![vec![0.0; nb]; nb];
    for i in 0..nb {
        let before: f64 = m[..i].iter().sum();
        let after: f64 = m[i + 1..].iter().sum();
        d[i][i] = inertia[i]
            + before * bary.l_star[i].norm_squared()
            + m[i] * bary.c_star[i].norm_squared()
            + after * bary.r_star[i].norm_squared();
        for j in i + 1..nb {
            // home pose: all frames parallel to link 0
            d[i][j] = -total * bary.l_star[j].dot(&bary.r_star[i]);
            d[j][i] = d[i][j];
        }
    }
    let d_j: Vec<f64> = (0..nb).map(|j| (0..nb).map(|i| d[i][j]).sum()).collect();
    // H_rot = Sᵀ D S.
    let hrot = |a: usize, b: usize| -> f64 {
        (a..nb)
            .flat_map(|i| (b..nb).map(move |j| (i, j)))
            .map(|(i, j)| d[i][j])
            .sum()
    };
    let mut h_plus = vec![vec![0.0; nb + 2]; nb + 2];
    h_plus[0][0] = total;
    h_plus[1][1] = total;
    for a in 0..nb {
        for b in 0..nb {
            h_plus[a + 2][b + 2] = hrot(a, b);
        }
    }
    PoseDynamics {
        q: vec![0.0; nb - 1],
        d: d_j.iter().sum(),
        d_q: (1..nb).map(|j| h_plus[2][j + 2]).collect(),
        d_qq: (1..nb)
            .map(|i| (1..nb).map(|j| h_plus[i + 2][j + 2]).collect())
            .collect(),
        d_ij: d,
        d_j,
        h_plus,
        dhat: Vec::new(),
    }
}

/// Build the report for `params`, comparing with `published`.
pub fn report(params: &Params, published: &Published) -> anyhow::Result<Report> {
    let model = Model::new(params, &Assembly::default())?;
    let bary = model.barycentric().clone();
    let nb = bary.n_bodies();
    let compare = nb == published.table_3_2.mass.len();

    let mu = (0..=nb)
        .map(|i| {
            let t = if compare {
                published.table_3_3.mu.get(i).copied()
            } else {
                None
            };
            Compared {
                name: format!("μ_{i}"),
                derived: bary.mu[i],
                thesis: t,
                diff: t.map(|t| bary.mu[i] - t),
                unit: "-".into(),
            }
        })
        .collect();

    let mut barycentric = Vec::new();
    for k in 0..nb {
        let row = if compare {
            published.table_3_4.iter().find(|r| r.link == k)
        } else {
            None
        };
        for (name, derived, printed) in [
            ("l*", bary.l_star[k], row.and_then(|r| r.l_star)),
            ("c*", bary.c_star[k], row.map(|r| r.c_star)),
            ("r*", bary.r_star[k], row.map(|r| r.r_star)),
        ] {
            if k == 0 && name == "l*" {
                continue; // the base has no left joint (table 3.4: N/A)
            }
            let diff = printed.map(|p| [derived.x - p[0], derived.y - p[1]]);
            barycentric.push(VectorRow {
                link: k,
                vector: name.into(),
                derived: [derived.x, derived.y],
                thesis: printed,
                diff,
                reproduced: diff.map(|d| d[0].abs() <= REPRODUCE_TOL && d[1].abs() <= REPRODUCE_TOL),
            });
        }
    }

    let inertia = (0..nb)
        .map(|k| {
            let t = if compare {
                published.table_3_5.inertia.get(k).copied()
            } else {
                None
            };
            Compared {
                name: format!("I_{k}"),
                derived: model.inertia(k),
                thesis: t,
                diff: t.map(|t| model.inertia(k) - t),
                unit: "kg m²".into(),
            }
        })
        .collect();

    let home = pose_dynamics(&model, &vec![0.0; nb - 1]);
    let printed = printed_barycentric(published);
    let home_from_printed = if compare {
        Some(thesis_formula_home(&printed, &published.table_3_5.inertia))
    } else {
        None
    };
    let findings = findings::audit(published, &home, home_from_printed.as_ref(), &bary, &printed);

    Ok(Report {
        params: params.source.display().to_string(),
        n_joints: nb - 1,
        total_mass: model.total_mass(),
        mu,
        barycentric,
        inertia,
        home,
        home_from_printed,
        compared_with_thesis: compare,
        findings,
    })
}

/// Table 3.4 as a [`Barycentric`] with the masses of table 3.2 and the μ of
/// table 3.3. The base's missing l* is taken as zero (its coefficient μ_0 is 0).
pub fn printed_barycentric(p: &Published) -> Barycentric {
    let nb = p.table_3_2.mass.len();
    let get = |k: usize| p.table_3_4.iter().find(|r| r.link == k);
    let l_star = (0..nb)
        .map(|k| get(k).and_then(|r| r.l_star).map(v2).unwrap_or_else(Vec2::zeros))
        .collect();
    let c_star = (0..nb)
        .map(|k| get(k).map(|r| v2(r.c_star)).unwrap_or_else(Vec2::zeros))
        .collect();
    let r_star = (0..nb)
        .map(|k| get(k).map(|r| v2(r.r_star)).unwrap_or_else(Vec2::zeros))
        .collect();
    Barycentric::from_stars(p.table_3_2.mass.clone(), p.table_3_3.mu.clone(), l_star, c_star, r_star)
}
