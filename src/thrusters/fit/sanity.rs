//! Is the wrench the column map names the one the thrusters delivered? A
//! map that swaps the force fields, flips a sign, takes a torque column for
//! a force or has the unit off by 1000 still gives a ratio: this says so
//! instead. On each run, with the nominal model (scale 1, level table) at
//! the run's delay: the delivered/commanded ratio of the multiple-shooting
//! fit, and how well the 1 s windows' observed CM acceleration follows the
//! modelled one against the modelled one with Table x and y swapped.

use super::joint::nominal_local;
use super::runs::{centre, run_ratio};
use super::series::{NP, RunSeries, design};
use super::*;
use crate::thrusters::allocation::Layout;
use rayon::prelude::*;

/// The column-map fields a warning names.
pub const WRENCH_FIELDS: &str = "the column map's `[[column]]` entries with quantity base_force_x, base_force_y and base_torque (their index, sign, unit, scale and frame)";

/// One run's evidence about its wrench columns.
#[derive(Debug, Clone, Copy)]
pub struct RunWrench {
    /// Delivered/commanded, nominal model.
    pub ratio: f64,
    /// Correlation of observed with modelled acceleration (both Table axes).
    pub straight: f64,
    /// The same with the modelled x and y swapped.
    pub swapped: f64,
}

fn correlation(pairs: &[([f64; 2], [f64; 2])], swap: bool) -> f64 {
    let (mut om, mut oo, mut mm) = (0.0, 0.0, 0.0);
    for (o, m) in pairs {
        let m = if swap { [m[1], m[0]] } else { *m };
        for ax in 0..2 {
            om += o[ax] * m[ax];
            oo += o[ax] * o[ax];
            mm += m[ax] * m[ax];
        }
    }
    om / (oo * mm).sqrt()
}

/// Each run's ratio and correlations with the nominal model.
pub fn runs(series: &[(RunSeries, f64)], layout: &Layout) -> Vec<RunWrench> {
    let nt = layout.len();
    series
        .par_iter()
        .map(|(s, d)| {
            let des = design(s, layout, None, *d, SEGMENT_S, centre(s));
            let th: [f64; NP] = nominal_local(nt);
            let pairs: Vec<([f64; 2], [f64; 2])> = des
                .windows
                .iter()
                .map(|w| (w.obs, [0, 1].map(|ax| (0..nt).map(|p| w.col[ax][p] * th[p]).sum())))
                .collect();
            RunWrench {
                ratio: run_ratio(&des, &th, nt).0,
                straight: correlation(&pairs, false),
                swapped: correlation(&pairs, true),
            }
        })
        .collect()
}

use crate::stats::robust::upper_median as median;

/// The warnings the runs' evidence gives, each naming the column-map
/// fields: on most runs the ratio is negative, or outside the physical
/// bounds [`SCALE_BOUNDS`] (a unit or a column taken for another), or the
/// observed acceleration follows the command better with x and y swapped.
pub fn warnings(ev: &[RunWrench]) -> Vec<String> {
    let n = ev.iter().filter(|e| e.ratio.is_finite()).count();
    let mut out = Vec::new();
    if n == 0 {
        return out;
    }
    let most = |k: usize| 2 * k > n;
    let ratios = || ev.iter().map(|e| e.ratio).filter(|r| r.is_finite());
    let med = median(ratios().collect());
    let negative = ratios().filter(|r| *r < 0.0).count();
    let outside = ratios()
        .filter(|r| *r >= 0.0 && !(SCALE_BOUNDS.0..=SCALE_BOUNDS.1).contains(r))
        .count();
    let swapped = ev
        .iter()
        .filter(|e| e.ratio.is_finite() && e.swapped.abs() > e.straight.abs().max(0.1))
        .count();
    let tail = format!("check {WRENCH_FIELDS}; no thruster effect is named from these runs");
    if most(negative) {
        out.push(format!(
            "the commanded force and the observed CM acceleration point opposite ways: the delivered/commanded thrust ratio is negative on {negative} of {n} run(s) (median {med:.3}), a sign or axis of the wrench fields is wrong; {tail}"
        ));
    } else if most(negative + outside) {
        out.push(format!(
            "the delivered/commanded thrust ratio lies outside its physical bounds [{}, {}] on {} of {n} run(s) (median {med:.4}): the wrench fields hold another quantity or another unit (a factor of 1000 reads as a ratio near {:.0e} or {:.0e}); {tail}",
            SCALE_BOUNDS.0,
            SCALE_BOUNDS.1,
            negative + outside,
            1e-3,
            1e3
        ));
    }
    if most(swapped) {
        out.push(format!(
            "the observed CM acceleration follows the commanded force better with Table x and y swapped on {swapped} of {n} run(s) (median correlation {:.2} swapped, {:.2} as mapped): base_force_x and base_force_y look exchanged; {tail}",
            median(ev.iter().map(|e| e.swapped).collect()),
            median(ev.iter().map(|e| e.straight).collect())
        ));
    }
    out
}

/// Put the warnings into the fit: its `warnings` (the findings' first
/// lines; the command line prints them), and no effect named.
pub fn apply(fit: &mut ThrustFit, warnings: Vec<String>) {
    if warnings.is_empty() {
        return;
    }
    fit.effects.clear();
    fit.warnings = warnings;
    fit.findings = super::output::findings(fit);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(ratio: f64, straight: f64, swapped: f64) -> RunWrench {
        RunWrench {
            ratio,
            straight,
            swapped,
        }
    }

    /// Plausible runs give no warning; a sign, a unit and a swap each do,
    /// on most runs only.
    #[test]
    fn each_wrong_map_is_told_apart() {
        assert!(warnings(&[ev(0.7, 0.6, 0.1), ev(0.8, 0.5, 0.0), ev(0.5, 0.4, 0.2)]).is_empty());
        let w = warnings(&[ev(-0.7, -0.6, 0.1), ev(-0.8, -0.5, 0.0), ev(0.5, 0.4, 0.2)]);
        assert!(w.len() == 1 && w[0].contains("negative on 2 of 3"), "{w:?}");
        assert!(w[0].contains("base_force_x"));
        let w = warnings(&[ev(7e-4, 0.6, 0.1), ev(8e-4, 0.5, 0.0), ev(0.7, 0.4, 0.2)]);
        assert!(w.len() == 1 && w[0].contains("outside its physical bounds"), "{w:?}");
        let w = warnings(&[ev(0.1, 0.05, 0.6), ev(0.3, 0.1, 0.5), ev(0.7, 0.6, 0.2)]);
        assert!(w.iter().any(|x| x.contains("swapped on 2 of 3")), "{w:?}");
        // One odd run of three is not most runs.
        assert!(warnings(&[ev(-0.7, -0.6, 0.1), ev(0.8, 0.5, 0.0), ev(0.5, 0.4, 0.2)]).is_empty());
    }

    #[test]
    fn correlation_of_a_swap() {
        let p = vec![([1.0, 0.0], [0.0, 2.0]), ([0.0, -1.0], [-2.0, 0.0])];
        assert!((correlation(&p, true) - 1.0).abs() < 1e-12);
        assert!(correlation(&p, false).abs() < 1e-12);
    }
}
