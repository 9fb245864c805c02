//! Runs the audit sets aside: a base that moves with no thrust beyond what
//! the joint path can cause.

use super::*;
use crate::momentum::{self, BasePath};
use serde::Serialize;

/// A run's nominal misfit per line, over the folder's median, above which
/// the run is an outlier of the audit (the base moves in a way no
/// candidate of the vocabulary can produce from the joint path alone).
pub const OUTLIER_FACTOR: f64 = 25.0;

/// A run the audit-only fit leaves out, with the reason in a sentence.
#[derive(Debug, Clone, Serialize)]
pub struct Outlier {
    /// Run.
    pub run: String,
    /// `moves_without_thrust` or `nothing_to_audit`.
    pub kind: String,
    /// Why.
    pub sentence: String,
}

/// Least rotation (rad) or travel (m) of a base with no arm motion and no
/// thrust that is called moving (a drift of a few mrad/s over the stretch
/// is not).
pub const MOVES_ROTATION: f64 = 0.1;

/// See [`MOVES_ROTATION`].
pub const MOVES_TRAVEL: f64 = 0.1;

/// Why a run has nothing to audit, as a sentence, with a note when its
/// base moves anyway.
pub(super) fn unaudited_sentence(prob: &AuditProblem, r: usize) -> Option<(&'static str, String)> {
    let reason = match prob.design(r, &[]) {
        Ok(_) => return None,
        Err(e) => e.reason(),
    };
    let (rot, trans) = base_excursion(&prob.paths[r]);
    if rot > MOVES_ROTATION || trans > MOVES_TRAVEL {
        Some((
            "moves_without_thrust",
            format!(
                "the base moves with no thrust commanded: it turns through {rot:.2} rad and travels {trans:.2} m while free-floating, though {reason}; an external push, a tether or a bearing that is not floating"
            ),
        ))
    } else {
        Some(("nothing_to_audit", format!("nothing to audit: {reason}")))
    }
}

/// The base's rotation range (rad) and greatest travel (m) over the
/// free-floating span.
pub(super) fn base_excursion(path: &BasePath) -> (f64, f64) {
    let (mut rot, mut trans) = (0.0f64, 0.0f64);
    if let Some(s) = momentum::find_span(path) {
        let th: Vec<f64> = path.pose[2][s.start..s.end]
            .iter()
            .copied()
            .filter(|x| x.is_finite())
            .collect();
        if let (Some(a), Some(b)) = (th.iter().copied().reduce(f64::min), th.iter().copied().reduce(f64::max)) {
            rot = b - a;
        }
        let pts: Vec<(f64, f64)> = (s.start..s.end)
            .filter(|&i| path.pose[0][i].is_finite() && path.pose[1][i].is_finite())
            .map(|i| (path.pose[0][i], path.pose[1][i]))
            .collect();
        if let Some(p0) = pts.first() {
            trans = pts.iter().map(|p| (p.0 - p0.0).hypot(p.1 - p0.1)).fold(0.0, f64::max);
        }
    }
    (rot, trans)
}

pub(super) fn outlier_sentence(prob: &AuditProblem, r: usize, factor: f64) -> String {
    let (rot, trans) = base_excursion(&prob.paths[r]);
    format!(
        "the base moves with no thrust commanded: it turns through {:.2} rad and travels {:.2} m while free-floating, which the joint path cannot cause (its misfit per line is {factor:.0}× the folder's median); an external push, a tether or a bearing that is not floating; left out of the fit",
        rot, trans
    )
}
