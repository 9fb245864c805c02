//! What a torque-free diagnosis says: findings, JSON, Markdown, the figure's
//! points, and the check on other days. Every count and ratio comes from
//! one place ([`TorqueFree::held_out`], the pooled audits, [`CheckOn::tally`]),
//! so no sentence can say what another denies.

use super::audit::{Est, FolderAudit, Pooled};
use super::check::{RunCheck, Tally};
use super::fit::{CandidateFit, Family, MIN_RUNS_TO_NAME};
use super::{CheckOn, TorqueFree};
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

/// What a family is, in words.
pub fn family_words(f: &Family) -> String {
    match *f {
        Family::Inertia { link } => format!("the inertia of link {link}"),
        Family::Mass { link } => format!("the mass of link {link}"),
        Family::JointPosition { joint } => format!("the position of joint {joint}"),
        Family::BaseFriction => "friction of the base on the table".into(),
        Family::TableTilt => "a tilt of the table".into(),
        Family::TrackedPoint => "the camera's tracked point, off the base CM".into(),
    }
}

/// How the runs and the vehicle file's priors combine, in words.
fn prior_text(f: &CandidateFit) -> String {
    let Some(pc) = &f.prior else {
        return String::new();
    };
    let names = crate::effects::parameter_names(&f.effect());
    let parts: Vec<String> = pc
        .iter()
        .zip(&names)
        .map(|(c, n)| {
            format!(
                "{n}: the runs' audit says {}, {} {}, together {} (they differ by {:.1}σ)",
                value_pm(c.data, c.data_sigma),
                c.source,
                value_pm(c.prior, c.prior_sigma),
                value_pm(c.combined, c.combined_sigma),
                c.tension
            )
        })
        .collect();
    format!(" [with a prior: {}]", parts.join("; "))
}

/// A candidate in a sentence; `jackknife` says whether its σ may be called
/// a jackknife over runs (enough runs were fitted).
pub fn candidate_sentence(f: &CandidateFit, jackknife: bool) -> String {
    format!(
        "{} ({}): {}{}; {}; held-out misfit {:.0} against {:.0} nominal, {} of {} runs improved",
        f.term,
        family_words(&f.family),
        params_text(f),
        prior_text(f),
        if jackknife {
            format!(
                "{:.1}σ from the nominal (jackknife over runs and model-form floor)",
                f.z
            )
        } else {
            "σ from too few runs to trust, no significance claimed".into()
        },
        f.chi2_held_out,
        f.chi2_nominal,
        f.improved,
        f.held_out.len()
    )
}

/// Least |ratio − 1|/σ of the pooled audit for its mismatch to be called
/// beyond the noise.
pub const BEYOND_NOISE_Z: f64 = 3.0;

/// The pooled ratio in a sentence: which runs, what σ, whether beyond the
/// noise (never with fewer runs than a jackknife needs).
pub fn pooled_sentence(p: &Pooled, what: &str) -> String {
    let n = p.runs.len();
    let z = (p.ratio - 1.0).abs() / p.sigma;
    let sigma_words = if p.sigma_jackknife.is_finite() {
        "σ the larger of the random-effects and the jackknife over runs, with the model-form floor"
    } else {
        "σ from the runs' own fits and the model-form floor: too few runs for a jackknife"
    };
    let verdict = if n < MIN_RUNS_TO_NAME {
        format!(
            "{:+.1} % ({z:.1}σ), but {n} run{} are too few to call a mismatch beyond the noise (at least {MIN_RUNS_TO_NAME})",
            100.0 * (p.ratio - 1.0),
            if n == 1 { " is" } else { "s" }
        )
    } else if z >= BEYOND_NOISE_Z {
        format!(
            "a mismatch of {:+.1} % at {z:.1}σ, beyond the noise",
            100.0 * (p.ratio - 1.0)
        )
    } else {
        format!("within the noise ({z:.1}σ)")
    };
    let scatter = if p.tau > 0.0 && p.chi2_dof.is_finite() {
        format!(
            "; the runs scatter by {:.3} (1σ) beyond their own σ (χ²/dof {:.1})",
            p.tau, p.chi2_dof
        )
    } else {
        String::new()
    };
    format!(
        "{what} {} of what conservation predicts along the recorded joint path (random-effects mean over {n} run{}, weights in the JSON; {sigma_words}): {verdict}{scatter}.",
        value_pm(p.ratio, p.sigma),
        if n == 1 { "" } else { "s" }
    )
}

/// Whether the pooled audit's mismatch is beyond the noise.
pub fn beyond_noise(p: Option<&Pooled>) -> bool {
    p.is_some_and(|p| p.runs.len() >= MIN_RUNS_TO_NAME && (p.ratio - 1.0).abs() / p.sigma >= BEYOND_NOISE_Z)
}

fn drift_sentence(a: &FolderAudit) -> Option<String> {
    let kept: Vec<String> = a
        .drift_tests
        .iter()
        .filter(|t| t.kept)
        .map(|t| {
            let what = match t.term.as_str() {
                "impulse" => "the angular momentum steps across the arm's motion",
                "torque" => "the attitude accelerates after it (a torque)",
                "push" => "the CM's velocity steps across it",
                _ => "the CM accelerates after it (a slope of the table)",
            };
            format!("{what} ({} of the runs beyond 99.9 %)", t.runs_significant)
        })
        .collect();
    if kept.is_empty() {
        return Some("Across the arm's motion the runs keep the state conservation predicts: no angular or linear momentum step and no acceleration after it is needed (χ² tests over the runs).".into());
    }
    Some(format!(
        "What conservation leaves out, run by run (each a nuisance of every run, tested over the runs): {}.",
        kept.join("; ")
    ))
}

fn tally_sentence(t: &Tally, with: &str) -> String {
    format!(
        "with {with}, {} of {} runs improve in both the ratio toward 1 and the quiet-line misfit (the ratio alone on {}, the misfit alone on {})",
        t.improved, t.audited, t.ratio_improved, t.residual_improved
    )
}

/// The headline, one line each.
pub fn findings(d: &TorqueFree) -> Vec<String> {
    let s = &d.selection;
    let audited = d.nominal.runs.iter().filter(|r| r.audited()).count();
    let mut v = vec![format!(
        "No run records a motor current, so the diagnosis fits the momentum audit: {audited} of {} runs have arm motion to audit.",
        d.runs.len()
    )];
    if let Some(p) = &d.nominal.pooled {
        v.push(pooled_sentence(p, "The base turns"));
    }
    v.extend(drift_sentence(&d.nominal));
    for e in d.drift_effects() {
        v.push(format!(
            "Found from the runs' drift: {}: {}; {:.1}σ from none; the fit without each run predicts {} of {} runs better than none.",
            crate::effects::term_name(&e.effect),
            e.sentence,
            e.z,
            e.fit.improved,
            e.fit.runs
        ));
    }
    if !d.characterised.unexplained.is_empty() {
        v.push(format!(
            "Unexplained by the vocabulary, each with its per-run values (JSON `unexplained`, and below): {}.",
            d.characterised
                .unexplained
                .iter()
                .map(|u| format!("{} (acts on {})", u.label, u.acts_on.join(", ")))
                .collect::<Vec<_>>()
                .join("; ")
        ));
    }
    let jk = s.fitted_runs.len() >= MIN_RUNS_TO_NAME;
    for (i, f) in s.found.iter().enumerate() {
        // Rivals the data alone would have kept but the bench contradicts:
        // said, so that a reader knows the prior decided between them.
        let aside: Vec<String> = s
            .steps
            .get(i)
            .into_iter()
            .flatten()
            .filter(|c| c.term != f.term && c.chi2_held_out < c.chi2_nominal)
            .filter_map(|c| {
                let t = c.prior.as_ref()?.iter().map(|p| p.tension).fold(0.0, f64::max);
                (t > crate::stats::rules::MAX_PRIOR_TENSION).then(|| format!("{} ({t:.1}σ from it)", c.term))
            })
            .collect();
        let bench = if aside.is_empty() {
            String::new()
        } else {
            format!(
                "; the vehicle file's stated uncertainty sets aside {}, which the runs alone might not tell from it",
                aside.join(", ")
            )
        };
        v.push(format!("Found: {}{bench}.", candidate_sentence(f, jk)));
    }
    if let Some(a) = &s.ambiguous {
        let why = if let Some(w) = &s.not_named {
            w.clone()
        } else if s.too_few_runs {
            format!(
                "only {} runs could be fitted, too few for a jackknife over runs (at least {MIN_RUNS_TO_NAME} are needed to name an effect)",
                s.fitted_runs.len()
            )
        } else {
            format!(
                "the runs cannot tell it from {} (paired comparison of held-out misfits over runs, t = {}, below {})",
                a.alternatives.join(", "),
                a.paired_t
                    .iter()
                    .map(|t| format!("{t:.1}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                super::fit::DISTINCT_T
            )
        };
        v.push(format!(
            "Best supported, but not named: {}. Not named because {why}.",
            candidate_sentence(&a.best, jk)
        ));
    }
    if s.found.is_empty() && s.ambiguous.is_none() {
        v.push("No candidate of the vehicle (base inertia, arm masses, shoulder position, tracked point) passes the evidence.".into());
    }
    let best = s.best_supported();
    if !best.is_empty() {
        let t = d.held_out_tally();
        let with = best.iter().map(|f| f.term.clone()).collect::<Vec<_>>().join(" and ");
        let mut line = format!(
            "Held out (each fitted run with the effect refitted without it): {}",
            tally_sentence(&t, &with)
        );
        if let Some(p) = &d.after.pooled {
            let _ = write!(
                line,
                "; pooled over the same {} runs the ratio becomes {}",
                p.runs.len(),
                value_pm(p.ratio, p.sigma)
            );
        }
        line.push('.');
        v.push(line);
    }
    let moved: Vec<&str> = s
        .outliers
        .iter()
        .filter(|o| o.kind == "moves_without_thrust")
        .map(|o| o.run.as_str())
        .collect();
    if !moved.is_empty() {
        v.push(format!(
            "{} run(s) are outliers, left out of every pooled number: the base moves with no thrust commanded ({}).",
            moved.len(),
            moved.join(", ")
        ));
    }
    if let Some(t) = &d.thrust {
        v.extend(crate::thrusters::fit::output::findings(t));
    }
    v
}

/// A run's audit as flat JSON: every estimate as `name` and `name_sigma`.
pub fn run_audit_json(r: &super::audit::RunAudit) -> Value {
    let mut o = serde_json::Map::new();
    let mut put = |k: &str, v: Value| {
        o.insert(k.into(), v);
    };
    put("run", json!(r.run));
    put(
        "status",
        json!(
            r.nothing
                .as_ref()
                .map_or("audited".to_string(), |w| format!("nothing to audit: {w}"))
        ),
    );
    put("span", serde_json::to_value(r.span).unwrap_or(Value::Null));
    put("predicted_rotation", json!(r.predicted_rotation));
    put("recorded_rotation", json!(r.ratio.value * r.predicted_rotation));
    put("predicted_translation", json!(r.predicted_translation));
    put("ratio_timing_sigma", json!(r.ratio_timing_sigma));
    put("position", json!(r.position));
    put("noise_theta", json!(r.noise.0));
    put("noise_position", json!(r.noise.1));
    put("rms_theta", json!(r.rms.0));
    put("rms_position", json!(r.rms.1));
    put("lines_before", json!(r.lines.0));
    put("lines_after", json!(r.lines.1));
    let ests: [(&str, &Est); 8] = [
        ("ratio", &r.ratio),
        ("translation_ratio", &r.translation_ratio),
        ("impulse", &r.impulse),
        ("rate_step", &r.rate_step),
        ("rate_after", &r.rate_after),
        ("angular_acceleration", &r.angular_acceleration),
        ("velocity_after_x", &r.velocity_after[0]),
        ("velocity_after_y", &r.velocity_after[1]),
    ];
    let pairs: [(&str, &Est); 6] = [
        ("velocity_step_x", &r.velocity_step[0]),
        ("velocity_step_y", &r.velocity_step[1]),
        ("acceleration_x", &r.acceleration[0]),
        ("acceleration_y", &r.acceleration[1]),
        ("velocity_before_x", &r.velocity_before[0]),
        ("velocity_before_y", &r.velocity_before[1]),
    ];
    for (k, e) in ests.iter().chain(pairs.iter()) {
        put(k, json!(e.value));
        put(&format!("{k}_sigma"), json!(e.sigma));
    }
    Value::Object(o)
}

/// A run's check as flat JSON.
pub fn run_check_json(r: &RunCheck) -> Value {
    json!({
        "run": r.run,
        "status": r.status,
        "ratio": r.ratio.value,
        "ratio_sigma": r.ratio.sigma,
        "ratio_after": r.ratio_after.value,
        "ratio_after_sigma": r.ratio_after.sigma,
        "translation_ratio": r.translation_ratio.value,
        "translation_ratio_after": r.translation_ratio_after.value,
        "predicted_rotation": r.predicted_rotation,
        "predicted_rotation_after": r.predicted_rotation_after,
        "recorded_rotation": r.recorded_rotation,
        "theta_rms_before": r.theta_rms_before,
        "theta_rms_after": r.theta_rms_after,
        "position_rms_before": r.position_rms_before,
        "position_rms_after": r.position_rms_after,
        "ratio_improved": r.ratio_improved,
        "residual_improved": r.residual_improved,
        "improved": r.improved,
    })
}

fn pooled_json(p: Option<&Pooled>) -> Value {
    p.map_or(Value::Null, |p| serde_json::to_value(p).unwrap_or(Value::Null))
}

/// The machine-readable report.
pub fn json(d: &TorqueFree, check: Option<&CheckOn>) -> Value {
    let s = &d.selection;
    let effects: Vec<Value> = s
        .found
        .iter()
        .map(|f| {
            let mut e = serde_json::to_value(f.effect()).unwrap_or(Value::Null);
            let names = crate::effects::parameter_names(&f.effect());
            let unc: serde_json::Map<String, Value> = names
                .iter()
                .enumerate()
                .map(|(i, n)| (n.clone(), json!(f.sigma[i])))
                .collect();
            if let Some(o) = e.as_object_mut() {
                o.insert("uncertainty".into(), Value::Object(unc));
                o.insert("z".into(), json!(f.z));
                o.insert("sentence".into(), json!(candidate_sentence(f, true)));
            }
            e
        })
        .collect();
    let mut effects = effects;
    for e in d.drift_effects() {
        let mut j = serde_json::to_value(e.effect).unwrap_or(Value::Null);
        let names = crate::effects::parameter_names(&e.effect);
        let unc: serde_json::Map<String, Value> =
            names.iter().zip(&e.sigma).map(|(n, s)| (n.clone(), json!(s))).collect();
        if let Some(o) = j.as_object_mut() {
            o.insert("uncertainty".into(), Value::Object(unc));
            o.insert("z".into(), json!(e.z));
            o.insert("sentence".into(), json!(e.sentence));
            o.insert(
                "evidence".into(),
                json!("the runs' drift after the arm's motion, regressed over runs"),
            );
        }
        effects.push(j);
    }
    let unexplained: Vec<Value> = d
        .characterised
        .unexplained
        .iter()
        .map(|u| {
            json!({
                "label": u.label,
                "acts_on": u.acts_on,
                "depends_on": u.depends_on,
                "sentence": u.sentence,
                "per_run": u.per_run.iter().map(|(r, v, s)| json!({"run": r, "value": v, "sigma": s})).collect::<Vec<_>>(),
            })
        })
        .collect();
    let pooled = d.nominal.pooled.as_ref();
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
            "not_named": s.not_named,
        })),
        "unexplained": unexplained,
        "candidates": s.steps,
        "drift_candidates": d.characterised.effects,
        "outliers": s.outliers,
        "momentum_audit": {
            "ratio": pooled.map(|p| p.ratio),
            "ratio_sigma": pooled.map(|p| p.sigma),
            "pooled": pooled_json(pooled),
            "translation": pooled_json(d.nominal.pooled_translation.as_ref()),
            "drift": d.nominal.drift,
            "drift_tests": d.nominal.drift_tests,
            "audited": d.nominal.runs.iter().filter(|r| r.audited()).count(),
            "runs": d.nominal.runs.iter().map(run_audit_json).collect::<Vec<_>>(),
        },
        "momentum_audit_after": {
            "ratio": d.after.pooled.as_ref().map(|p| p.ratio),
            "ratio_sigma": d.after.pooled.as_ref().map(|p| p.sigma),
            "pooled": pooled_json(d.after.pooled.as_ref()),
            "runs": d.after.runs.iter().map(run_audit_json).collect::<Vec<_>>(),
        },
        "held_out": {
            "tally": d.held_out_tally(),
            "runs": d.held_out.iter().map(run_check_json).collect::<Vec<_>>(),
        },
        "residuals": d.residuals,
        "findings": findings(d),
        "thrust": d.thrust,
        "skipped": d.failures.iter().map(|(p, e)| json!({"run": p.display().to_string(), "reason": e})).collect::<Vec<_>>(),
    });
    if let (Some(c), Some(o)) = (check, v.as_object_mut()) {
        o.insert("check".into(), check_json(c));
    }
    v
}

/// The check on other days, as JSON.
pub fn check_json(c: &CheckOn) -> Value {
    json!({
        "dir": c.dir.display().to_string(),
        "effects": c.effects,
        "basis": c.basis,
        "drift": c.drift,
        "momentum_audit": c.momentum_audit.iter().map(run_check_json).collect::<Vec<_>>(),
        "pooled_runs": c.pooled_runs,
        "ratio": c.pooled.as_ref().map(|p| p.ratio),
        "ratio_sigma": c.pooled.as_ref().map(|p| p.sigma),
        "ratio_after": c.pooled_after.as_ref().map(|p| p.ratio),
        "ratio_after_sigma": c.pooled_after.as_ref().map(|p| p.sigma),
        "tally": c.tally,
        "confirmed": c.confirmed(),
        "outliers": c.outliers,
        "skipped": c.skipped.iter().map(|(r, e)| json!({"run": r, "reason": e})).collect::<Vec<_>>(),
        "thrust": c.thrust,
    })
}

fn f(x: f64, d: usize) -> String {
    if x.is_finite() {
        format!("{x:.d$}")
    } else {
        "—".into()
    }
}

fn pm(e: &Est, d: usize) -> String {
    if e.value.is_finite() {
        format!("{} ± {}", f(e.value, d), f(e.sigma, d))
    } else {
        "—".into()
    }
}

/// The check in a sentence.
pub fn check_sentence(c: &CheckOn) -> String {
    let with = if c.effects.is_empty() {
        "no effect".to_string()
    } else {
        c.effects
            .iter()
            .map(crate::effects::term_name)
            .collect::<Vec<_>>()
            .join(", ")
            + &c.basis.as_ref().map_or(String::new(), |b| format!(" ({b})"))
    };
    let pooled = match (&c.pooled, &c.pooled_after) {
        (Some(b), Some(a)) => format!(
            "; pooled over the same {} runs the ratio goes from {} to {}",
            b.runs.len(),
            value_pm(b.ratio, b.sigma),
            value_pm(a.ratio, a.sigma)
        ),
        _ => String::new(),
    };
    format!(
        "Checked unchanged on {}: {}{pooled}. {}",
        c.dir.display(),
        tally_sentence(&c.tally, &with),
        match (c.tally.confirmed(), c.tally.audited) {
            (true, n) if n < super::MIN_RUNS_TO_CONFIRM =>
                format!("Most runs improve, but only {n} could be audited: too few to confirm it."),
            (true, _) => "Confirmed: most runs improve.".to_string(),
            (false, _) => "Not confirmed: most runs do not improve in both.".to_string(),
        }
    )
}

fn check_table(s: &mut String, checks: &[RunCheck]) {
    let _ = writeln!(
        s,
        "| run | ratio | ratio after | θ RMS before (mrad) | after (mrad) | position RMS before (mm) | after (mm) | improved |\n|---|---|---|---|---|---|---|---|"
    );
    for r in checks {
        if !r.audited() {
            let _ = writeln!(s, "| {} | {} | | | | | | |", r.run, r.status);
            continue;
        }
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            r.run,
            pm(&r.ratio, 3),
            pm(&r.ratio_after, 3),
            f(1e3 * r.theta_rms_before, 3),
            f(1e3 * r.theta_rms_after, 3),
            f(1e3 * r.position_rms_before, 3),
            f(1e3 * r.position_rms_after, 3),
            match (r.ratio_improved, r.residual_improved) {
                (true, true) => "both",
                (true, false) => "ratio only",
                (false, true) => "misfit only",
                _ => "no",
            }
        );
    }
}

/// The check in lines of Markdown.
pub fn check_markdown(c: &CheckOn) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "## Check on {}\n\n{}\n", c.dir.display(), check_sentence(c));
    check_table(&mut s, &c.momentum_audit);
    for o in &c.outliers {
        let _ = writeln!(s, "\nLeft out of the pooled numbers: {}: {}", o.run, o.sentence);
    }
    for (r, e) in &c.skipped {
        let _ = writeln!(s, "\nSkipped {r}: {e}");
    }
    s
}

fn audit_table(s: &mut String, d: &TorqueFree) {
    let _ = writeln!(
        s,
        "| run | predicted rotation (mrad) | recorded/predicted | of which timing σ | translation ratio | ΔL (N m s) | α after (mrad/s²) | CM acceleration after (mm/s²) | θ / position RMS (mrad, mm) | camera noise | status |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    let pooled: Vec<String> = d.nominal.pooled.as_ref().map(|p| p.runs.clone()).unwrap_or_default();
    for r in &d.nominal.runs {
        if let Some(why) = &r.nothing {
            let _ = writeln!(s, "| {} | | | | | | | | | | nothing to audit: {why} |", r.run);
            continue;
        }
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | ({}, {}) | {} / {} | {} / {} | {} |",
            r.run,
            f(1e3 * r.predicted_rotation, 2),
            pm(&r.ratio, 3),
            f(r.ratio_timing_sigma, 3),
            pm(&r.translation_ratio, 2),
            if r.impulse.is_some() {
                format!("{:.2e}", r.impulse.value)
            } else {
                "—".into()
            },
            f(1e3 * r.angular_acceleration.value, 3),
            f(1e3 * r.acceleration[0].value, 3),
            f(1e3 * r.acceleration[1].value, 3),
            f(1e3 * r.rms.0, 3),
            f(1e3 * r.rms.1, 3),
            f(1e3 * r.noise.0, 3),
            f(1e3 * r.noise.1, 3),
            if pooled.contains(&r.run) {
                "audited, pooled"
            } else {
                "audited, not pooled (outlier)"
            }
        );
    }
}

/// The report in Markdown.
pub fn markdown(d: &TorqueFree, check: Option<&CheckOn>) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Diagnosis of {} (momentum audit)\n", d.dir.display());
    for l in findings(d) {
        let _ = writeln!(s, "- {l}");
    }
    let _ = writeln!(s, "\n{}.\n", d.reason);
    let _ = writeln!(s, "## Momentum audit, nominal model, run by run\n");
    let _ = writeln!(
        s,
        "The quiet lines before the arm's motion and from {:.1} s after it (the camera lags the encoders) are fitted with each run's attitude, angular momentum, CM position and velocity, and the state changes across the motion that the runs need; the ratio's σ holds the timing of such a change inside the motion.\n",
        super::audit::design::SETTLE
    );
    audit_table(&mut s, d);
    if !d.nominal.drift_tests.is_empty() {
        let _ = writeln!(
            s,
            "\nState changes across the motion, tested over the runs (Δχ² against the χ² quantile at 99.9 %):\n"
        );
        for t in &d.nominal.drift_tests {
            let _ = writeln!(
                s,
                "- {}: Δχ² {:.1} over {} degrees of freedom (threshold {:.1}), beyond its own threshold in {} runs: {}",
                t.term,
                t.delta_chi2,
                t.dof,
                t.threshold,
                t.runs_significant,
                if t.kept { "kept" } else { "not needed" }
            );
        }
    }
    let _ = writeln!(
        s,
        "\n## Candidates\n\nEach fitted to the quiet lines of the {} runs with every run's nuisance projected out and the model's ratios held at 1; rows weighted by each run's nominal residual of attitude and position. σ: jackknife over runs with a model-form floor (both windows moved {:.1} s farther from the motion).\n",
        d.selection.fitted_runs.len(),
        super::audit::design::ALT_SHIFT
    );
    let jk = d.selection.fitted_runs.len() >= MIN_RUNS_TO_NAME;
    for (k, step) in d.selection.steps.iter().enumerate() {
        let _ = writeln!(s, "Step {}:\n", k + 1);
        for c in step {
            let _ = writeln!(
                s,
                "- {}{}",
                candidate_sentence(c, jk),
                c.rejected
                    .as_ref()
                    .map(|r| format!(" — not named: {r}"))
                    .unwrap_or_default()
            );
        }
        let _ = writeln!(s);
    }
    if !d.characterised.effects.is_empty() {
        let _ = writeln!(s, "## The runs' drift, read across the runs\n");
        for e in &d.characterised.effects {
            let _ = writeln!(
                s,
                "- {}: {}; {:.1}σ from none{}",
                crate::effects::term_name(&e.effect),
                e.sentence,
                e.z,
                e.rejected
                    .as_ref()
                    .map(|r| format!(" — not named: {r}"))
                    .unwrap_or_default()
            );
        }
        let _ = writeln!(s);
    }
    if !d.characterised.unexplained.is_empty() {
        let _ = writeln!(s, "## Unexplained\n");
        for u in &d.characterised.unexplained {
            let _ = writeln!(
                s,
                "- {} (acts on {}; depends on {}): {}.",
                u.label,
                u.acts_on.join(", "),
                u.depends_on.join(", "),
                u.sentence
            );
        }
        let _ = writeln!(s);
    }
    if !d.held_out.is_empty() {
        let _ = writeln!(s, "## Held out, run by run\n");
        check_table(&mut s, &d.held_out);
        let _ = writeln!(s);
    }
    if !d.selection.outliers.is_empty() {
        let _ = writeln!(s, "## Runs left out\n");
        for o in &d.selection.outliers {
            let _ = writeln!(s, "- {}: {}", o.run, o.sentence);
        }
        let _ = writeln!(s);
    }
    for (p, e) in &d.failures {
        let _ = writeln!(s, "Skipped {}: {e}", p.display());
    }
    s.push_str(&crate::thrusters::fit::figures::markdown(
        d.thrust.as_ref(),
        check.and_then(|c| c.thrust.as_ref()),
    ));
    if let Some(c) = check {
        let _ = writeln!(s, "\n{}", check_markdown(c));
    }
    s
}

/// The audit figure's points: every audited run, nominal and with the
/// effects (held out for the runs the fit used).
pub fn audit_points(d: &TorqueFree) -> Vec<crate::plot::audit::AuditPoint> {
    if !d.held_out.is_empty() {
        return check_points(&d.held_out);
    }
    d.nominal
        .runs
        .iter()
        .filter(|r| r.audited())
        .map(|r| crate::plot::audit::AuditPoint {
            run: r.run.clone(),
            ratio: (r.ratio.value, r.ratio.sigma),
            ratio_after: (f64::NAN, f64::NAN),
            misfit_before: r.rms.0 / r.noise.0,
            misfit_after: f64::NAN,
        })
        .collect()
}

/// A check's points.
pub fn check_points(checks: &[RunCheck]) -> Vec<crate::plot::audit::AuditPoint> {
    checks
        .iter()
        .filter(|r| r.audited())
        .map(|r| crate::plot::audit::AuditPoint {
            run: r.run.clone(),
            ratio: (r.ratio.value, r.ratio.sigma),
            ratio_after: (r.ratio_after.value, r.ratio_after.sigma),
            misfit_before: r.theta_rms_before / r.noise.0,
            misfit_after: r.theta_rms_after / r.noise.0,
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
