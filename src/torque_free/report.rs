//! What a torque-free diagnosis says: findings, JSON, Markdown, and the
//! check on other days.

use super::fit::CandidateFit;
use super::{CheckOn, TorqueFree};
use crate::momentum::{FolderAudit, RunAudit};
use serde_json::{Value, json};
use std::fmt::Write as _;

/// A value and its σ, to two significant figures of the σ.
pub fn value_pm(v: f64, s: f64) -> String {
    if !(s.is_finite() && s > 0.0) {
        return format!("{v:.4}");
    }
    let d = (1.0 - s.log10().floor()).clamp(0.0, 12.0) as usize;
    format!("{v:.d$} ± {s:.d$}")
}

fn params_text(f: &CandidateFit) -> String {
    let names = crate::effects::parameter_names(&f.effect());
    names
        .iter()
        .enumerate()
        .map(|(i, n)| {
            let d = if f.sigma[i].is_finite() && f.sigma[i] > 0.0 {
                (1.0 - f.sigma[i].log10().floor()).clamp(0.0, 12.0) as usize
            } else {
                4
            };
            format!(
                "{n} = {} (nominal {:.d$})",
                value_pm(f.value[i], f.sigma[i]),
                f.nominal[i]
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// A candidate in a sentence.
pub fn candidate_sentence(f: &CandidateFit) -> String {
    let what = match f.family {
        super::fit::Family::Inertia { link } => format!("the inertia of link {link}"),
        super::fit::Family::Mass { link } => format!("the mass of link {link}"),
        super::fit::Family::JointPosition { joint } => format!("the position of joint {joint}"),
        super::fit::Family::BaseFriction => "friction of the base on the table".into(),
        super::fit::Family::TableTilt => "a tilt of the table".into(),
    };
    format!(
        "{} ({what}): {}; {:.1}σ from the nominal (jackknife over runs and model-form floor); held-out misfit {:.0} against {:.0} nominal, {} of {} runs improved",
        f.term,
        params_text(f),
        f.z,
        f.chi2_held_out,
        f.chi2_nominal,
        f.improved,
        f.held_out.len()
    )
}

fn pooled(a: &FolderAudit) -> String {
    format!("{:.3} ± {:.3}", a.ratio, a.ratio_sigma)
}

/// Pooled ratio over the runs not named in `skip`.
pub fn pooled_without(a: &FolderAudit, skip: &[String]) -> (f64, f64) {
    let v: Vec<(f64, f64)> = a
        .runs
        .iter()
        .filter(|r| r.audited() && !skip.contains(&r.run))
        .map(|r| (r.ratio, r.ratio_sigma))
        .collect();
    crate::momentum::pool(&v)
}

/// The headline, one line each.
pub fn findings(d: &TorqueFree) -> Vec<String> {
    let s = &d.selection;
    let skip: Vec<String> = s.outliers.iter().map(|o| o.run.clone()).collect();
    let (r, rs) = pooled_without(&d.nominal, &skip);
    let mut v = vec![format!(
        "No run records a motor current, so the diagnosis fits the momentum audit: {} of {} runs have arm motion to audit.",
        d.nominal.audited,
        d.runs.len()
    )];
    if r.is_finite() {
        let z = (r - 1.0).abs() / rs;
        v.push(format!(
            "The base turns {r:.3} ± {rs:.3} of the rotation conservation predicts along the recorded joint path ({} runs, σ from a jackknife over runs): {}.",
            s.fitted_runs.len(),
            if z > 3.0 {
                format!("a mismatch of {:.1} % at {z:.1}σ, beyond the noise", 100.0 * (r - 1.0))
            } else {
                format!("within the noise ({z:.1}σ)")
            }
        ));
    }
    for f in &s.found {
        v.push(format!("Found: {}.", candidate_sentence(f)));
    }
    if let Some(a) = s.ambiguous.as_ref().filter(|_| s.too_few_runs) {
        v.push(format!(
            "Best supported, but not named: {}. Only {} runs could be fitted, too few for a jackknife over runs (at least {} are needed to name an effect){}.",
            candidate_sentence(&a.best),
            s.fitted_runs.len(),
            super::fit::MIN_RUNS_TO_NAME,
            if a.alternatives.is_empty() {
                String::new()
            } else {
                format!("; nor can they tell it from {}", a.alternatives.join(", "))
            }
        ));
    } else if let Some(a) = &s.ambiguous {
        v.push(format!(
            "Best supported, but not named: {}. The runs cannot tell it from {} (paired comparison of held-out misfits over runs, t = {}, below {}).",
            candidate_sentence(&a.best),
            a.alternatives.join(", "),
            a.paired_t.iter().map(|t| format!("{t:.1}")).collect::<Vec<_>>().join(", "),
            super::fit::DISTINCT_T
        ));
    }
    if s.found.is_empty() && s.ambiguous.is_none() {
        v.push("No candidate of the vocabulary (base inertia, arm masses, shoulder position, base friction, table tilt) passes the evidence.".into());
    }
    let best = s.best_supported();
    if !best.is_empty() {
        let (ra, rsa) = pooled_without(&d.after, &skip);
        let improved = d
            .residuals
            .iter()
            .filter(|r| !skip.contains(&r.run) && r.theta_rms_after < r.theta_rms_before)
            .count();
        v.push(format!(
            "With {}: the pooled ratio becomes {ra:.3} ± {rsa:.3}; the quiet-line attitude residual falls on {improved} of {} runs held out.",
            best.iter().map(|f| f.term.clone()).collect::<Vec<_>>().join(" and "),
            d.residuals.iter().filter(|r| !skip.contains(&r.run)).count()
        ));
    }
    let moved: Vec<&str> = s
        .outliers
        .iter()
        .filter(|o| o.kind == "moves_without_thrust")
        .map(|o| o.run.as_str())
        .collect();
    if !moved.is_empty() {
        v.push(format!(
            "{} run(s) are outliers: the base moves with no thrust commanded ({}).",
            moved.len(),
            moved.join(", ")
        ));
    }
    v
}

fn audit_json(r: &RunAudit) -> Value {
    serde_json::to_value(r).expect("audit serialises")
}

/// The machine-readable report.
pub fn json(d: &TorqueFree, check: Option<&CheckOn>) -> Value {
    let s = &d.selection;
    let effects: Vec<Value> = s
        .found
        .iter()
        .map(|f| {
            let mut e = serde_json::to_value(f.effect()).expect("effect serialises");
            let names = crate::effects::parameter_names(&f.effect());
            let unc: serde_json::Map<String, Value> = names
                .iter()
                .enumerate()
                .map(|(i, n)| (n.clone(), json!(f.sigma[i])))
                .collect();
            let o = e.as_object_mut().expect("object");
            o.insert("uncertainty".into(), Value::Object(unc));
            o.insert("z".into(), json!(f.z));
            o.insert("sentence".into(), json!(candidate_sentence(f)));
            e
        })
        .collect();
    let mut v = json!({
        "written_by": "spacearm diagnose",
        "dir": d.dir.display().to_string(),
        "mode": "momentum_audit",
        "reason": d.reason,
        "effects": effects,
        "ambiguous": s.ambiguous.as_ref().map(|a| json!({
            "best": a.best,
            "effect": a.best.effect(),
            "alternatives": a.alternatives,
            "paired_t": a.paired_t,
        })),
        "unexplained": [],
        "candidates": s.steps,
        "outliers": s.outliers,
        "momentum_audit": {
            "ratio": d.nominal.ratio,
            "ratio_sigma": d.nominal.ratio_sigma,
            "translation_ratio": d.nominal.translation_ratio,
            "translation_sigma": d.nominal.translation_sigma,
            "audited": d.nominal.audited,
            "runs": d.nominal.runs.iter().map(audit_json).collect::<Vec<_>>(),
        },
        "momentum_audit_after": {
            "ratio": d.after.ratio,
            "ratio_sigma": d.after.ratio_sigma,
            "runs": d.after.runs.iter().map(audit_json).collect::<Vec<_>>(),
        },
        "residuals": d.residuals,
        "findings": findings(d),
        "skipped": d.failures.iter().map(|(p, e)| json!({"run": p.display().to_string(), "reason": e})).collect::<Vec<_>>(),
    });
    if let Some(c) = check {
        v.as_object_mut().expect("object").insert("check".into(), check_json(c));
    }
    v
}

/// The check on other days, as JSON.
pub fn check_json(c: &CheckOn) -> Value {
    json!({
        "dir": c.dir.display().to_string(),
        "effects": c.effects,
        "momentum_audit": c.momentum_audit,
        "ratio": c.ratio.0,
        "ratio_sigma": c.ratio.1,
        "ratio_after": c.ratio_after.0,
        "ratio_after_sigma": c.ratio_after.1,
        "improved": c.improved,
        "audited": c.audited,
        "skipped": c.skipped.iter().map(|(r, e)| json!({"run": r, "reason": e})).collect::<Vec<_>>(),
    })
}

fn f(x: f64, d: usize) -> String {
    if x.is_finite() {
        format!("{x:.d$}")
    } else {
        "—".into()
    }
}

/// The check in lines of Markdown.
pub fn check_markdown(c: &CheckOn) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "## Check on {}\n", c.dir.display());
    let _ = writeln!(
        s,
        "The effects found, unchanged: {}. Pooled recorded/predicted rotation {} ± {} nominal, {} ± {} with them; the quiet-line residual fell on {} of {} audited runs.\n",
        if c.effects.is_empty() {
            "none".to_string()
        } else {
            c.effects
                .iter()
                .map(crate::effects::term_name)
                .collect::<Vec<_>>()
                .join(", ")
        },
        f(c.ratio.0, 3),
        f(c.ratio.1, 3),
        f(c.ratio_after.0, 3),
        f(c.ratio_after.1, 3),
        c.improved,
        c.audited
    );
    let _ = writeln!(
        s,
        "| run | ratio | ratio after | θ RMS before (mrad) | θ RMS after (mrad) | position RMS before (mm) | after (mm) |\n|---|---|---|---|---|---|---|"
    );
    for r in &c.momentum_audit {
        if r.status != "audited" {
            let _ = writeln!(s, "| {} | {} | | | | | |", r.run, r.status);
            continue;
        }
        let _ = writeln!(
            s,
            "| {} | {} ± {} | {} ± {} | {} | {} | {} | {} |",
            r.run,
            f(r.ratio, 3),
            f(r.ratio_sigma, 3),
            f(r.ratio_after, 3),
            f(r.ratio_after_sigma, 3),
            f(1e3 * r.theta_rms_before, 3),
            f(1e3 * r.theta_rms_after, 3),
            f(1e3 * r.position_rms_before, 3),
            f(1e3 * r.position_rms_after, 3)
        );
    }
    for (r, e) in &c.skipped {
        let _ = writeln!(s, "\nSkipped {r}: {e}");
    }
    s
}

/// The report in Markdown.
pub fn markdown(d: &TorqueFree, check: Option<&CheckOn>) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Diagnosis of {} (momentum audit)\n", d.dir.display());
    for l in findings(d) {
        let _ = writeln!(s, "- {l}");
    }
    let _ = writeln!(s, "\n{}.\n", d.reason);
    let _ = writeln!(s, "## Momentum audit, nominal model (pooled {})\n", pooled(&d.nominal));
    let _ = writeln!(
        s,
        "| run | predicted rotation (mrad) | recorded/predicted | translation ratio | status |\n|---|---|---|---|---|"
    );
    for (r, a) in d.nominal.runs.iter().zip(&d.after.runs) {
        let status = match &r.status {
            crate::momentum::AuditStatus::Audited => {
                format!("audited; with the effects {} ± {}", f(a.ratio, 3), f(a.ratio_sigma, 3))
            }
            crate::momentum::AuditStatus::NothingToAudit { reason } => format!("nothing to audit: {reason}"),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} ± {} | {} ± {} | {status} |",
            r.run,
            f(1e3 * r.predicted_rotation, 2),
            f(r.ratio, 3),
            f(r.ratio_sigma, 3),
            f(r.translation_ratio, 2),
            f(r.translation_sigma, 2)
        );
    }
    let _ = writeln!(
        s,
        "\n## Candidates\n\nEach fitted to the quiet lines (before and after the motion) of the {} runs, with each run's initial attitude, angular momentum, CM position and velocity fitted too and the model's ratios held at 1; rows weighted by each run's nominal residual of attitude and position. σ: jackknife over runs with a model-form floor (the quiet lines moved {} lines from the motion).\n",
        d.selection.fitted_runs.len(),
        super::fit::ALT_MARGIN
    );
    for (k, step) in d.selection.steps.iter().enumerate() {
        let _ = writeln!(s, "Step {}:\n", k + 1);
        for c in step {
            let _ = writeln!(
                s,
                "- {}{}",
                candidate_sentence(c),
                c.rejected
                    .as_ref()
                    .map(|r| format!(" — not named: {r}"))
                    .unwrap_or_default()
            );
        }
        let _ = writeln!(s);
    }
    if !d.selection.outliers.is_empty() {
        let _ = writeln!(s, "## Runs left out\n");
        for o in &d.selection.outliers {
            let _ = writeln!(s, "- {}: {}", o.run, o.sentence);
        }
        let _ = writeln!(s);
    }
    if !d.residuals.is_empty() {
        let _ = writeln!(
            s,
            "## Quiet-line residuals before and after (held out)\n\n| run | θ RMS before (mrad) | after (mrad) | camera θ noise (mrad) | position RMS before (mm) | after (mm) | camera position noise (mm) |\n|---|---|---|---|---|---|---|"
        );
        for r in &d.residuals {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} |",
                r.run,
                f(1e3 * r.theta_rms_before, 3),
                f(1e3 * r.theta_rms_after, 3),
                f(1e3 * r.noise_theta, 3),
                f(1e3 * r.position_rms_before, 3),
                f(1e3 * r.position_rms_after, 3),
                f(1e3 * r.noise_position, 3)
            );
        }
        let _ = writeln!(s);
    }
    for (p, e) in &d.failures {
        let _ = writeln!(s, "Skipped {}: {e}", p.display());
    }
    if let Some(c) = check {
        let _ = writeln!(s, "\n{}", check_markdown(c));
    }
    s
}

/// The audit figure's points: every audited run, nominal and with the effects.
pub fn audit_points(nominal: &FolderAudit, after: &FolderAudit) -> Vec<crate::plot::audit::AuditPoint> {
    nominal
        .runs
        .iter()
        .zip(&after.runs)
        .filter(|(b, _)| b.audited())
        .map(|(b, a)| crate::plot::audit::AuditPoint {
            run: b.run.clone(),
            recorded: b.recorded_rotation,
            predicted: b.predicted_rotation,
            predicted_after: a.predicted_rotation,
        })
        .collect()
}

/// The check figure's points.
pub fn check_points(c: &CheckOn) -> Vec<crate::plot::audit::AuditPoint> {
    c.momentum_audit
        .iter()
        .filter(|r| r.status == "audited")
        .map(|r| crate::plot::audit::AuditPoint {
            run: r.run.clone(),
            recorded: r.recorded_rotation,
            predicted: r.predicted_rotation,
            predicted_after: r.predicted_rotation_after,
        })
        .collect()
}

/// The effects in a few words, for captions and legends.
pub fn effects_label(effects: &[crate::effects::Effect], named: bool) -> String {
    if effects.is_empty() {
        return "no effect".into();
    }
    let t = effects
        .iter()
        .map(crate::effects::term_name)
        .collect::<Vec<_>>()
        .join(" and ");
    if named { t } else { format!("{t} (best supported)") }
}
