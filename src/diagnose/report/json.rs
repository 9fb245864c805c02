//! The machine-readable report in the conventions' vocabulary.

use super::*;

fn finite(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

/// The generalized coordinates a physics check's group is about.
pub fn acts_on_of_check(what: &str, free: &[usize]) -> Vec<String> {
    if what.starts_with("angular momentum") || what.starts_with("momentum audit") {
        vec!["theta".into()]
    } else if let Some(rest) = what.strip_prefix("joint ") {
        let j = rest.split_whitespace().next().unwrap_or("");
        vec![format!("q{j}")]
    } else if what.starts_with("accelerometer") || what.starts_with("vision CM") {
        vec!["x_cm".into(), "y_cm".into()]
    } else {
        // The camera's attitude against the integrated gyro: a sensor's disagreement.
        let _ = free;
        vec![]
    }
}

/// The generalized coordinate a chapter-4 channel is about.
pub fn acts_on_of_channel(ch: &str) -> Vec<String> {
    match ch {
        "cm_x" | "cm_y" => vec!["x_cm".into(), "y_cm".into()],
        "theta_dd" => vec!["theta".into()],
        c => c.strip_suffix("_dd").map(|q| vec![q.to_string()]).unwrap_or_default(),
    }
}

/// One named effect as the JSON lists it: its parameters, uncertainty and
/// evidence, and the channels it improves.
fn effect_json(f: &Found, d: &Diagnosis, free: &[usize]) -> Value {
    let mut e = serde_json::to_value(f.effect).expect("an Effect has plain fields and serialises");
    let channels = channels_of(&f.effect, free);
    let improved: Vec<Value> = d
        .accelerations
        .iter()
        .chain(d.positions.iter())
        .filter(|b| channels.contains(&b.channel))
        .map(|b| json!({"channel": b.channel, "unit": b.unit, "rms_before": b.before, "rms_after": b.after}))
        .collect();
    let obj = e.as_object_mut().expect("an Effect serialises as a tagged object");
    obj.insert("uncertainty".into(), json!(f.uncertainty));
    // The delay and the clip are whole alternative fits, compared by
    // −2 ln L (with each one's own noise levels), not by χ².
    let whole = matches!(f.effect, Effect::EncoderDelay { .. } | Effect::CurrentClip { .. });
    let (before, after) = if whole {
        (
            "held_out_neg2_log_likelihood_before",
            "held_out_neg2_log_likelihood_after",
        )
    } else {
        ("held_out_chi2_before", "held_out_chi2_after")
    };
    let mut evidence = json!({
        "significance_sigma": finite(f.z),
        "delta_chi2": finite(f.delta_chi2),
        "description": f.label,
        "sentence": sentence(f, d),
        "channels": improved,
    });
    evidence[before] = finite(f.cv.0);
    evidence[after] = finite(f.cv.1);
    evidence["sigma_fit"] = json!(f.evidence.sigma_formal);
    evidence["sigma_jackknife"] = json!(f.evidence.sigma_jackknife);
    evidence["model_form_floor"] = json!(f.evidence.floor);
    evidence["model_form_floor_cause"] = json!(f.evidence.floor_cause);
    evidence["exact_refit"] = json!(f.evidence.exact);
    evidence["survives_exact_refit"] = json!(f.evidence.survives_exact);
    evidence["held_out_positions"] = json!(f.evidence.position);
    evidence["between_runs"] = json!(f.between_runs);
    obj.insert("evidence".into(), evidence);
    // conventions.md: an effect whose parameter differs from run to
    // run is named with its mean, its spread and each run's value.
    if let Some(v) = f.between_runs.as_ref().filter(|v| v.varies) {
        let (spread, per_run) = crate::diagnose::select::between_runs::by_name(v, &d.runs, &parameter_names(&f.effect));
        obj.insert("spread".into(), json!(spread));
        obj.insert("per_run".into(), json!(per_run));
    }
    e
}

/// What no named effect explains, each with where the missing generalized
/// force acts.
fn unexplained_json(d: &Diagnosis, free: &[usize]) -> Vec<Value> {
    // What no named effect explains: the physics outside the vocabulary,
    // characterised by the library of state functions; then the physics
    // checks that still fail; then the chapter-4 spans whose residual stays
    // above the noise. Each says where the missing generalized force acts.
    let mut unexplained: Vec<Value> = d
        .identification
        .outside
        .iter()
        .map(|u| {
            let told: Vec<&crate::diagnose::characterise::mixed::ToldApart> = d
                .identification
                .beside()
                .map(|m| crate::diagnose::characterise::mixed::told_apart_from(m, u, free))
                .unwrap_or_default();
            json!({
                "kind": "outside_vocabulary",
                "acts_on": u.acts_on,
                "depends_on": u.depends_on,
                "sentence": u.sentence,
                "terms": u.terms,
                "checks_after": u.checks_after,
                "told_apart": told,
            })
        })
        .collect();
    unexplained.extend(d.identification.failing().into_iter().map(|c| {
        json!({
            "kind": "check",
            "check": c.what,
            "acts_on": acts_on_of_check(&c.what, free),
            "depends_on": [],
            "sentence": format!("{}: residual {:.3e} {} against a noise of {:.3e} ({:.1}×): {}.", c.what, c.moving, c.unit, c.noise_moving, c.ratio, c.verdict),
            "moving": c.moving, "rest": c.rest, "noise_moving": c.noise_moving, "noise_rest": c.noise_rest,
            "ratio": c.ratio, "limit": c.limit, "unit": c.unit, "verdict": c.verdict,
        })
    }));
    unexplained.extend(d.unexplained.iter().map(|s| {
        json!({
            "kind": "span",
            "channel": s.channel,
            "acts_on": acts_on_of_channel(&s.channel),
            "depends_on": [],
            "sentence": format!("{} from t = {:.1} to {:.1} s stays {:.1}× above the noise.", s.label, s.t0, s.t1, s.ratio),
            "label": s.label, "t0_s": s.t0, "t1_s": s.t1, "rms": s.rms, "noise": s.noise, "ratio": s.ratio, "unit": s.unit, "correlates": s.correlates,
        })
    }));
    unexplained
}

/// The JSON report: `{"effects": [...], "unexplained": [...], "fit": {...}}`.
pub fn json(d: &Diagnosis) -> Value {
    let free = d
        .identification
        .hypothesis
        .rows
        .first()
        .map(|_| {
            d.comparisons
                .first()
                .map(|c| c.nominal.free_joints.clone())
                .unwrap_or_default()
        })
        .unwrap_or_default();
    let effects: Vec<Value> = d
        .identification
        .found
        .iter()
        .map(|f| effect_json(f, d, &free))
        .collect();
    let unexplained = unexplained_json(d, &free);
    let ambiguous: Vec<Value> = d
        .identification
        .ambiguous
        .iter()
        .map(|a| {
            let mut e = serde_json::to_value(a.found.effect).expect("an Effect has plain fields and serialises");
            let o = e.as_object_mut().expect("an Effect serialises as a tagged object");
            o.insert("uncertainty".into(), json!(a.found.uncertainty));
            o.insert("significance_sigma".into(), finite(a.found.z));
            o.insert("reasons".into(), json!(a.reasons));
            o.insert("alternatives".into(), json!(a.alternatives));
            o.insert("evidence".into(), json!(a.found.evidence));
            e
        })
        .collect();
    let unconfirmed: Vec<Value> = d
        .identification
        .unconfirmed
        .iter()
        .map(|f| {
            let mut e = serde_json::to_value(f.effect).expect("an Effect has plain fields and serialises");
            e.as_object_mut()
                .expect("an Effect serialises as a tagged object")
                .insert("uncertainty".into(), json!(f.uncertainty));
            e
        })
        .collect();
    let id = &d.identification;
    json!({
        crate::io::WRITTEN_BY: crate::io::written_by("diagnose"),
        "effects": effects,
        "ambiguous": ambiguous,
        "unexplained": unexplained,
        "floors": d.identification.floors,
        "glitches": d.experiment.glitches,
        "momentum_audit": {"nominal": d.identification.audit, "with_effects": d.identification.audit_after},
        "fit": {
            "folder": d.dir.display().to_string(),
            "experiment": d.experiment.kind.name(),
            "experiment_inferred": d.experiment.inferred,
            "warnings": d.warnings,
            "unconfirmed_effects": unconfirmed,
            "checks_with_effects": id.adequacy,
            "runs": d.runs,
            "skipped": d.failures.iter().map(|(p, e)| json!({"file": p.display().to_string(), "error": e})).collect::<Vec<_>>(),
            "accelerations_held_out": d.accelerations,
            "positions_held_out": d.positions,
            "checks": d.checks,
            "located": d.located,
            "correlation": {"parameters": id.parameter_names, "matrix": id.correlation},
            "output_error": d.refinement,
            "unknown_torque_lines": d.comparisons.iter().map(|c| c.unknown_torque).sum::<usize>(),
            "encoder_delay_lines": id.hypothesis.delay,
            "selection": id.hypothesis.log.iter().map(|s| json!({
                "candidate": id.candidates[s.candidate].label,
                "id": id.candidates[s.candidate].id,
                "delta_chi2": s.delta_chi2, "significance_sigma": s.z,
                "held_out_chi2": [s.cv.0, s.cv.1], "accepted": s.accepted, "reason": s.reason,
            })).collect::<Vec<_>>(),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What a failing check or a residual channel acts on, in the thesis's
    /// coordinates u = (x_cm, y_cm, θ, q): known for each group.
    #[test]
    fn a_residual_acts_on_its_coordinates() {
        let free = [1, 2];
        assert_eq!(acts_on_of_check("joint 2 momentum", &free), vec!["q2"]);
        assert_eq!(acts_on_of_check("angular momentum", &free), vec!["theta"]);
        assert_eq!(acts_on_of_check("momentum audit (rotation)", &free), vec!["theta"]);
        assert_eq!(acts_on_of_check("accelerometer x", &free), vec!["x_cm", "y_cm"]);
        assert_eq!(acts_on_of_check("vision CM y", &free), vec!["x_cm", "y_cm"]);
        // The camera's attitude against the gyro is a sensor: no coordinate.
        assert!(acts_on_of_check("attitude: vision against the integrated gyro", &free).is_empty());
        assert_eq!(acts_on_of_channel("q1_dd"), vec!["q1"]);
        assert_eq!(acts_on_of_channel("theta_dd"), vec!["theta"]);
        assert_eq!(acts_on_of_channel("cm_y"), vec!["x_cm", "y_cm"]);
        assert!(acts_on_of_channel("gyro").is_empty());
    }
}
