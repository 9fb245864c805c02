//! The thrust model in words: findings, the model sentence, what remains.

use super::*;

fn pm(x: f64, s: f64, d: usize) -> String {
    if s.is_finite() {
        format!("{x:.d$} ± {s:.d$}")
    } else {
        format!("{x:.d$}")
    }
}

/// The model, in one sentence.
pub fn model_sentence(fit: &ThrustFit) -> String {
    let scales = fit
        .groups
        .iter()
        .map(|g| format!("{} {}", g.group, pm(g.k, g.sigma, 3)))
        .collect::<Vec<_>>()
        .join(", ");
    let g = fit.table_slope;
    format!(
        "thrust scales ({:?} form) {scales}; valve decay m = {} beyond n0 = {}; table slope (gx, gy) = ({:.2}, {:.2}) mm/s² with gradient [[{:.2}, {:.2}], [{:.2}, {:.2}]] mm/s² per m (mean of {} day(s))",
        fit.form,
        pm(fit.m, fit.m_sigma, 3),
        fit.n0,
        g[0] * 1e3,
        g[1] * 1e3,
        g[2] * 1e3,
        g[3] * 1e3,
        g[4] * 1e3,
        g[5] * 1e3,
        fit.days.len()
    )
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v
        .filter(|x| x.is_finite())
        .fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    (s / n.max(1) as f64).sqrt()
}

/// What remains after the model: where and how large.
pub fn leftover(fit: &ThrustFit) -> Leftover {
    let ax: [f64; 2] = [0, 1].map(|a| rms(fit.runs.iter().map(|r| r.residual_axis_after[a])));
    let before = rms(fit.runs.iter().map(|r| r.residual_before));
    let after = rms(fit.runs.iter().map(|r| r.residual_after));
    let mut acts_on = Vec::new();
    if ax[0] >= 0.5 * ax[1] {
        acts_on.push("x_cm".to_string());
    }
    if ax[1] >= 0.5 * ax[0] {
        acts_on.push("y_cm".to_string());
    }
    let mut depends_on = Vec::new();
    if fit.chi2_after.is_finite() && fit.chi2_after > 3.0 {
        depends_on.push("run".to_string());
    }
    let sentence = format!(
        "after the model the system CM's acceleration misses by {:.2} mm/s² RMS over the runs ({:.2} nominal; Table x {:.2}, y {:.2}); the runs' thrust ratios scatter {:.1}× their own σ² (χ²/dof, {:.1} nominal){}",
        after * 1e3,
        before * 1e3,
        ax[0] * 1e3,
        ax[1] * 1e3,
        fit.chi2_after,
        fit.chi2_before,
        if depends_on.is_empty() {
            String::new()
        } else {
            ": what remains changes from run to run, beyond what one model for every run describes".to_string()
        }
    );
    Leftover {
        acts_on,
        depends_on,
        sentence,
    }
}

/// The findings lines.
pub fn findings(fit: &ThrustFit) -> Vec<String> {
    let mut out: Vec<String> = fit
        .warnings
        .iter()
        .map(|w| format!("Thrusters: warning: {w}."))
        .collect();
    if fit.status != "fitted" {
        out.push(format!("Thrusters: {}.", fit.status));
        return out;
    }
    out.push(format!(
        "Thrusters: {}. Fitted jointly on {} run(s) ({} day(s)); held out of its own fit, {} of {} run(s) are predicted better than by the nominal model.",
        model_sentence(fit),
        fit.runs.len(),
        fit.days.len(),
        fit.held_out.0,
        fit.held_out.1
    ));
    let named: Vec<String> = fit.effects.iter().map(|e| e.id().to_string()).collect();
    out.push(if named.is_empty() && !fit.warnings.is_empty() {
        "Thrusters: no thruster effect is named: the wrench fields of the column map look wrong (above).".to_string()
    } else if named.is_empty() {
        "Thrusters: no thruster effect is named (none is ≥ 5σ with the honest σ, within its physical bounds, on a model that improves most held-out runs).".to_string()
    } else {
        format!("Thrusters: named {}.", named.join(", "))
    });
    out.push(if fit.m > 0.0 {
        format!(
            "Thrusters: the thrust falls with the number of valves open at once: each open thruster loses m = {} of its force per valve beyond {}.",
            pm(fit.m, fit.m_sigma, 3),
            fit.n0
        )
    } else {
        format!(
            "Thrusters: no loss with the number of valves open is found (m = 0 on the grid, σ {:.3}).",
            fit.m_sigma
        )
    });
    for d in &fit.days {
        out.push(format!(
            "Table on {}: in-plane gravity ({}, {}) mm/s² at ({:.2}, {:.2}) m ({} run(s)).",
            d.day,
            pm(d.at_reference[0] * 1e3, d.sigma[0] * 1e3, 2),
            pm(d.at_reference[1] * 1e3, d.sigma[1] * 1e3, 2),
            d.reference[0],
            d.reference[1],
            d.runs
        ));
    }
    if !fit.rivals.is_empty() {
        out.push(format!(
            "Thrusters: ambiguous with {} rival form(s) that predict held-out runs within 1 %: {}.",
            fit.rivals.len(),
            fit.rivals.join("; ")
        ));
    }
    if let Some(l) = &fit.leftover {
        out.push(format!("Thrusters: {}.", l.sentence));
    }
    if let Some(a) = &fit.attitude {
        out.push(attitude::finding(a));
    }
    for (run, why) in &fit.skipped {
        out.push(format!("Thrusters: run {run} not fitted: {why}."));
    }
    out
}
