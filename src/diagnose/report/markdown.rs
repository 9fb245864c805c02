//! The Markdown report: what was found, the evidence, the checks and how
//! the effects were chosen.

use super::*;

fn cell(v: f64) -> String {
    if !v.is_finite() {
        "—".into()
    } else if v != 0.0 && (v.abs() < 1e-3 || v.abs() >= 1e4) {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

/// The channels an effect acts on and their held-out residual RMS before
/// and after (with all the effects found: the improvement is shared).
fn explains(f: &Found, d: &Diagnosis) -> String {
    let free = d
        .comparisons
        .first()
        .map(|c| c.nominal.free_joints.clone())
        .unwrap_or_default();
    let channels = channels_of(&f.effect, &free);
    let parts: Vec<String> = d
        .accelerations
        .iter()
        .chain(d.positions.iter())
        .filter(|b| channels.contains(&b.channel))
        .map(|b| format!("{} {} → {} {}", b.channel, cell(b.before), cell(b.after), b.unit))
        .collect();
    if parts.is_empty() {
        String::new()
    } else {
        format!(
            " Channels it acts on, held-out RMS before → after (all effects): {}.",
            parts.join(", ")
        )
    }
}

/// The output-error refinement: both estimates and the held-out verdict.
fn refinement_section(s: &mut String, r: &crate::diagnose::refine::Refinement) {
    let _ = writeln!(
        s,
        "## Output-error refinement
"
    );
    let _ = writeln!(
        s,
        "The motion effects refitted so that the augmented model, integrated from line 101 with the recorded torques, matches the recorded angles and pose (lag-1 autocorrelation of the residuals {:.2}; uncertainties inflated for it).\n",
        r.autocorrelation
    );
    let _ = writeln!(s, "| effect | parameter | equation error | output error |");
    let _ = writeln!(s, "|---|---|---|---|");
    for p in &r.parameters {
        let which = p.index.map(|i| format!(" {i}")).unwrap_or_default();
        let _ = writeln!(
            s,
            "| {}{} | {} | {} ± {} | {} ± {} |",
            p.effect,
            which,
            p.name,
            cell(p.equation),
            cell(p.equation_sigma),
            cell(p.output),
            cell(p.output_sigma)
        );
    }
    let verdict = if r.adopted {
        "adopted: the output-error estimates are the ones reported above"
    } else {
        "not adopted: the equation-error estimates stand"
    };
    let _ = writeln!(
        s,
        "\nHeld-out output error (two folds, each channel in units of its RMS at the equation-error estimate): {:.3} with the equation-error estimates, {:.3} with the output-error fits; {verdict} (adoption needs below {:.0} % of the former).\n",
        r.held_out_equation,
        r.held_out_output,
        100.0 * crate::diagnose::refine::ADOPT
    );
}

/// One markdown bullet for a span of mismatch.
fn span_line(u: &crate::diagnose::augment::locate::Span) -> String {
    format!(
        "- {}: t = {:.1}–{:.1} s, residual {} {} = {:.1}× the noise level {}; correlates with {}.",
        u.label,
        u.t0,
        u.t1,
        cell(u.rms),
        u.unit,
        u.ratio,
        cell(u.noise),
        correlates(u)
    )
}

fn correlates(u: &crate::diagnose::augment::locate::Span) -> String {
    u.correlates
        .iter()
        .map(|(n, c)| format!("{n} ({c:+.2})"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn checks_table(s: &mut String, checks: &[crate::diagnose::Check]) {
    let _ = writeln!(
        s,
        "| check | residual moving | its noise | at rest | its noise | ratio | limit | verdict |\n|---|---:|---:|---:|---:|---:|---:|---|"
    );
    for c in checks {
        let _ = writeln!(
            s,
            "| {} | {} {} | {} | {} | {} | {:.2} | {:.2} | {} |",
            c.what,
            cell(c.moving),
            c.unit,
            cell(c.noise_moving),
            cell(c.rest),
            cell(c.noise_rest),
            c.ratio,
            c.limit,
            c.verdict
        );
    }
}

/// The human-readable report.
pub fn markdown(d: &Diagnosis) -> String {
    let mut s = String::new();
    verdict(&mut s, d);
    audit_table(&mut s, d);
    unnamed(&mut s, d);
    evidence_table(&mut s, d);
    residuals(&mut s, d);
    held_out(&mut s, d);
    selection(&mut s, d);
    s += &crate::analysis::output::skipped_section(&d.failures);
    s += &crate::analysis::output::glitches_section(&d.experiment.glitches);
    s
}

/// The title, the folder's experiment and the verdict: the effects found, or the checks the vocabulary leaves failing.
fn verdict(s: &mut String, d: &Diagnosis) {
    let label = crate::analysis::folder::experiment_label(&d.experiment);
    let _ = writeln!(
        s,
        "# Missing physics in {} ({label}, {} runs)\n",
        d.dir.display(),
        d.runs.len()
    );
    let id = &d.identification;
    if let Some(why) = &d.experiment.inferred {
        let _ = writeln!(
            s,
            "The folder does not say which experiment it is; it is taken as {} because {why}.\n",
            d.experiment.kind.name()
        );
    }
    let failing = id.failing();
    if id.found.is_empty() && failing.is_empty() {
        let _ = writeln!(
            s,
            "**No effect found.** None of the dictionary's effects (the vocabulary of conventions.md) improves the fit beyond the noise and on held-out runs, and the physics checks hold{}.\n",
            if d.unexplained.is_empty() {
                ""
            } else {
                "; the chapter-4 residuals listed under Unexplained do not"
            }
        );
    } else if id.found.is_empty() {
        let _ = writeln!(
            s,
            "**No effect of the vocabulary explains the mismatch.** The model with the best choice of the dictionary's effects still fails these physics checks, so the mismatch is (at least partly) physics the vocabulary does not have: a sensor's scale, a disturbance, a model parameter outside the list.\n"
        );
        for c in &failing {
            let _ = writeln!(
                s,
                "- {}: residual {} {} against its sensors' noise {} ({:.1}×, limit {:.2}×): {}.",
                c.what,
                cell(c.moving),
                c.unit,
                cell(c.noise_moving),
                c.ratio,
                c.limit,
                c.verdict
            );
        }
        if !id.unconfirmed.is_empty() {
            let _ = writeln!(
                s,
                "\nThe selection's partial explanation, not confirmed and not named as found:\n"
            );
            for f in &id.unconfirmed {
                let _ = writeln!(s, "- (unconfirmed) {}", sentence(f, d));
            }
        }
        let _ = writeln!(s);
    } else {
        let _ = writeln!(s, "## Effects found\n");
        for f in &id.found {
            let _ = writeln!(s, "- {}{}", sentence(f, d), explains(f, d));
        }
        let _ = writeln!(s);
    }
}

/// The momentum audit, run by run.
fn audit_table(s: &mut String, d: &Diagnosis) {
    let id = &d.identification;
    if let Some(a) = audit_sentence(&id.audit) {
        let _ = writeln!(s, "## Momentum audit\n\n{a}\n");
        if id.audit.audited > 0 {
            let _ = writeln!(
                s,
                "| run | predicted rotation (rad) | recorded / predicted | predicted translation (mm) | recorded / predicted | drift as conservation says |\n|---|---:|---:|---:|---:|---|"
            );
            for r in &id.audit.runs {
                if r.audited() {
                    let _ = writeln!(
                        s,
                        "| {} | {:.4} | {:.4} ± {:.4} | {:.1} | {:.3} ± {:.3} | {} |",
                        r.run,
                        r.predicted_rotation,
                        r.ratio,
                        r.ratio_sigma,
                        1e3 * r.predicted_translation,
                        r.translation_ratio,
                        r.translation_sigma,
                        if r.drift_mismatch { "no" } else { "yes" }
                    );
                } else if let crate::momentum::AuditStatus::NothingToAudit { reason } = &r.status {
                    let _ = writeln!(s, "| {} | — | nothing to audit: {reason} | | | |", r.run);
                }
            }
            if id.found.iter().any(|f| crate::momentum::moves_audit(&f.effect)) {
                let _ = writeln!(
                    s,
                    "\nWith the effects found: {:.4} ± {:.4}.",
                    id.audit_after.ratio, id.audit_after.ratio_sigma
                );
            }
            let _ = writeln!(s);
        }
    }
}

/// What is not named: the ambiguous effects, the forces outside the vocabulary and what the maneuvers cannot tell.
fn unnamed(s: &mut String, d: &Diagnosis) {
    let id = &d.identification;
    if !id.ambiguous.is_empty() {
        let _ = writeln!(s, "## Ambiguous: chosen by the fit, not named\n");
        for a in &id.ambiguous {
            let _ = writeln!(
                s,
                "- {} ({}): {}.{}",
                a.found.label,
                effect_values_text(&a.found),
                a.reasons.join("; "),
                if a.alternatives.is_empty() {
                    String::new()
                } else {
                    format!(" Alternatives: {}.", a.alternatives.join(", "))
                }
            );
        }
        let _ = writeln!(s);
    }
    if !id.outside.is_empty() {
        let _ = writeln!(s, "## Outside the vocabulary\n");
        let free = free_joints(d);
        for u in &id.outside {
            let _ = writeln!(
                s,
                "- {} Acts on: {}. Depends on: {}.",
                u.sentence,
                if u.acts_on.is_empty() {
                    "no coordinate (a sensor)".to_string()
                } else {
                    u.acts_on.join(", ")
                },
                u.depends_on.join(", ")
            );
            if let Some(m) = id.beside() {
                for t in crate::diagnose::characterise::mixed::told_apart_from(m, u, &free) {
                    let _ = writeln!(s, "  - Told apart: {}", t.sentence);
                }
            }
        }
        if let Some(m) = id.beside() {
            let _ = writeln!(
                s,
                "\nThe effects above were fitted together with this force (its terms refitted beside them) and judged again by the same rules: significance with the honest σ, the runs held out of the joint fit, and for drag, tilt and thrust the exact refit with the force in the propagation."
            );
            let _ = m;
        } else if let Some(m) = id.mixed.as_ref().filter(|m| !m.verdict.is_empty()) {
            let _ = writeln!(s, "\nFitted beside this force: {}.", m.verdict);
        }
        let _ = writeln!(s);
    }
    if !id.floors.is_empty() {
        let _ = writeln!(s, "## What these maneuvers cannot tell\n");
        for f in &id.floors {
            let _ = writeln!(s, "- {f}.");
        }
        let _ = writeln!(s);
    }
}

/// The evidence behind each named effect.
fn evidence_table(s: &mut String, d: &Diagnosis) {
    let id = &d.identification;
    if !id.found.is_empty() {
        let _ = writeln!(
            s,
            "## The evidence behind each named effect\n\n| effect | σ (fit) | σ (jackknife over runs) | model-form floor | exact refit | held-out positions |\n|---|---:|---:|---:|---|---|"
        );
        for f in &id.found {
            let e = &f.evidence;
            let list = |v: &[f64]| v.iter().map(|x| cell(*x)).collect::<Vec<_>>().join(", ");
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} ({}) | {} | {} |",
                f.label,
                list(&e.sigma_formal),
                list(&e.sigma_jackknife),
                list(&e.floor),
                if e.floor_cause.is_empty() {
                    "—"
                } else {
                    e.floor_cause.as_str()
                },
                match (&e.exact, e.survives_exact) {
                    (Some(x), Some(ok)) => format!("{} ({})", list(x), if ok { "survives" } else { "vetoed" }),
                    _ => "—".into(),
                },
                match &e.position {
                    Some(p) => format!(
                        "{}: {} → {} ({} of {} runs better)",
                        p.what,
                        cell(p.without),
                        cell(p.with),
                        p.runs_improved,
                        p.runs
                    ),
                    None => "n/a (a sensor effect, or a whole alternative)".into(),
                }
            );
        }
        let _ = writeln!(s);
    }
}

/// What remains: unknown torques, the refinement, the unexplained and located mismatches and the physics checks.
fn residuals(s: &mut String, d: &Diagnosis) {
    let id = &d.identification;
    let unknown: usize = d.comparisons.iter().map(|c| c.unknown_torque).sum();
    if unknown > 0 {
        let lines: usize = d.comparisons.iter().map(|c| c.augmented.t.len()).sum();
        let _ = writeln!(
            s,
            "Clipped current readings leave the joint torque unknown on {unknown} of {lines} lines ({:.1} %, with the differencing and filter stencils around them); the comparison with the effects leaves those lines out.\n",
            100.0 * unknown as f64 / lines.max(1) as f64
        );
    }
    if let Some(r) = &d.refinement {
        refinement_section(s, r);
    }
    if d.unexplained.is_empty() {
        if !id.found.is_empty() {
            let _ = writeln!(s, "With these effects no mismatch remains beyond the noise.\n");
        }
    } else {
        let _ = writeln!(s, "## Unexplained\n");
        let _ = writeln!(
            s,
            "Mismatches that no effect of the dictionary explains (residual RMS over the quiet noise level, 0.2-s windows, all runs pooled):\n"
        );
        for u in &d.unexplained {
            let _ = writeln!(s, "{}", span_line(u));
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "## Where the nominal model fails\n");
    if d.located.is_empty() {
        let _ = writeln!(s, "No channel disagrees beyond the noise.\n");
    } else {
        for u in &d.located {
            let _ = writeln!(s, "{}", span_line(u));
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(s, "## Physics checks of the nominal model\n");
    checks_table(s, &d.checks);
    if id.fitted().count() > 0 && !id.adequacy.is_empty() {
        let _ = writeln!(s, "\n## The same checks with the effects fitted\n");
        checks_table(s, &id.adequacy);
    }
}

/// The held-out fit before and after, and the parameters' correlations.
fn held_out(s: &mut String, d: &Diagnosis) {
    let id = &d.identification;
    let _ = writeln!(s, "\n## The fit, before and after, on held-out runs\n");
    let _ = writeln!(
        s,
        "Each run's residual with the effects' parameters fitted on the other runs only.\n"
    );
    let _ = writeln!(s, "| channel | RMS before | RMS after | change |\n|---|---:|---:|---:|");
    for b in d.accelerations.iter().chain(d.positions.iter()) {
        let _ = writeln!(
            s,
            "| {} [{}] | {} | {} | {:+.0} % |",
            b.channel,
            b.unit,
            cell(b.before),
            cell(b.after),
            100.0 * (b.after - b.before) / b.before.max(1e-300)
        );
    }
    if !id.parameter_names.is_empty() && id.parameter_names.len() > 1 {
        let _ = writeln!(s, "\n## How the effects' parameters are correlated\n");
        let _ = writeln!(
            s,
            "| | {} |\n|---|{}",
            id.parameter_names.join(" | "),
            "---:|".repeat(id.parameter_names.len())
        );
        for (i, row) in id.correlation.iter().enumerate() {
            let _ = writeln!(
                s,
                "| {} | {} |",
                id.parameter_names[i],
                row.iter().map(|v| format!("{v:+.2}")).collect::<Vec<_>>().join(" | ")
            );
        }
    }
}

/// How the effects were chosen: the thresholds and the selection's log.
fn selection(s: &mut String, d: &Diagnosis) {
    let id = &d.identification;
    let _ = writeln!(s, "\n## How the effects were chosen\n");
    let th = &d.options.thresholds;
    let _ = writeln!(
        s,
        "Forward selection on Lagrange's equations in momentum form, the integrated accelerometer, ARToolkit's CM and attitude. An effect enters only if its χ² drop exceeds the Bayesian information criterion's penalty (k ln n) plus {:.0}, its significance is at least {:.0}σ, its parameters are physical (friction and drag positive, inertias and torque constants positive), and the χ² of runs held out of the fit (leave one run out) falls by at least {:.1} %. The encoder delay (0–{} lines) and clipped current readings are tried as whole alternative fits, each with its own noise levels: one is kept only if its likelihood gain exceeds twice that margin and it predicts runs held out of its fit better (leave one run out, −2 ln L per row).\n",
        th.min_delta_chi2,
        th.min_z,
        100.0 * th.min_cv_gain,
        crate::diagnose::MAX_DELAY
    );
    for st in &id.hypothesis.log {
        let c = &id.candidates[st.candidate];
        let _ = writeln!(
            s,
            "- {}: χ² drop {:.1}, {:.1}σ, held-out χ² {:.1} → {:.1}: {}",
            c.label,
            st.delta_chi2,
            st.z,
            st.cv.0,
            st.cv.1,
            if st.accepted {
                "accepted".to_string()
            } else {
                format!("rejected ({})", st.reason)
            }
        );
    }
    if id.hypothesis.delay > 0 {
        let _ = writeln!(
            s,
            "- encoder delay: advancing the encoder fields by {} line(s) lowers χ² decisively.",
            id.hypothesis.delay
        );
    }
    if let Some(c) = id.hypothesis.clip {
        let _ = writeln!(
            s,
            "- clipped current readings: a plateau at ±{:.3} A below the drives' limit, and restoring the saturated current lowers χ² decisively.",
            c.i_max
        );
    }
}
