//! What a diagnosis says: sentences that name the physics, the
//! machine-readable JSON in the conventions' vocabulary, and Markdown.

use crate::diagnose::{Diagnosis, Found, parameter_names};
use crate::effects::Effect;
use serde_json::{Value, json};
use std::fmt::Write as _;

/// The chapter-4 channels (and positions) an effect acts on, by its physics.
pub fn channels_of(e: &Effect, free: &[usize]) -> Vec<String> {
    let joints: Vec<String> = free.iter().map(|j| format!("q{j}_dd")).collect();
    let mut v: Vec<String> = match e {
        Effect::JointViscous { joint, .. }
        | Effect::JointCoulomb { joint, .. }
        | Effect::TorqueConstant { joint, .. } => {
            vec![format!("q{joint}_dd"), "theta_dd".into()]
        }
        Effect::CurrentClip { .. } => {
            let mut j = joints.clone();
            j.push("theta_dd".into());
            j
        }
        Effect::PuckDrag { .. } => {
            let mut j = vec!["cm_x".to_string(), "cm_y".into(), "theta_dd".into()];
            j.extend(joints.clone());
            j
        }
        Effect::TableTilt { .. } => vec!["base_x".into(), "base_y".into()],
        Effect::ImuOffset { .. } => vec!["cm_x".into(), "cm_y".into()],
        Effect::GyroBias { .. } => vec!["theta".into()],
        Effect::InertiaError { .. } => {
            let mut j = vec!["theta_dd".to_string()];
            j.extend(joints.clone());
            j
        }
        Effect::EncoderDelay { .. } => {
            let mut j = joints.clone();
            j.extend(["cm_x".to_string(), "cm_y".into()]);
            j
        }
        // Not candidates of the diagnosis yet: the channels their physics
        // reaches. A mass changes the barycentric vectors (all rotational
        // accelerations) and the CM's response to external forces; an
        // encoder zero error puts the model at the wrong configuration; a
        // thrust scale changes the base wrench.
        Effect::MassError { .. }
        | Effect::JointOffset { .. }
        | Effect::ThrustScale { .. }
        | Effect::JointPosition { .. } => {
            let mut j = vec!["cm_x".to_string(), "cm_y".into(), "theta_dd".into()];
            j.extend(joints.clone());
            j
        }
        Effect::BaseFriction { .. } => vec!["cm_x".into(), "cm_y".into(), "theta_dd".into()],
        // The thrusters' effects change the base wrench: the CM and the
        // attitude's acceleration (and through the coupling the joints').
        Effect::ThrusterScale { .. } | Effect::ThrustAxisScale { .. } | Effect::ThrustValveDecay { .. } => {
            let mut j = vec!["cm_x".to_string(), "cm_y".into(), "theta_dd".into()];
            j.extend(joints.clone());
            j
        }
        // A slope is a force at the CM, like a tilt.
        Effect::TableSlope { .. } => vec!["base_x".into(), "base_y".into()],
        // The tracked point moves with the attitude: the vision CM.
        Effect::TrackedPoint { .. } => vec!["base_x".into(), "base_y".into()],
    };
    v.dedup();
    v
}

fn pm(f: &Found, name: &str, value: f64, prec: usize) -> String {
    match f.uncertainty.get(name) {
        Some(s) if s.is_finite() && *s > 0.0 => format!("{value:.prec$} ± {s:.prec$}"),
        _ => format!("{value:.prec$}"),
    }
}

/// One sentence naming the physics, with the parameters ± uncertainties,
/// and how they vary between runs when they do ("c = 0.50 ± 0.05 N s/m,
/// varying by ±0.12 (1σ) between runs").
pub fn sentence(f: &Found, d: &Diagnosis) -> String {
    let s = effect_sentence(f, d);
    match between_runs_clause(f) {
        Some(c) => format!("{s} {c}"),
        None => s,
    }
}

/// "Its parameter varies between runs: c = 0.50, varying by ±0.12 (1σ)
/// between runs (χ² over 6 runs 41.0 > 20.5)", or `None`.
pub fn between_runs_clause(f: &Found) -> Option<String> {
    let v = f.between_runs.as_ref().filter(|v| v.varies)?;
    let names = parameter_names(&f.effect);
    let parts: Vec<String> = names
        .iter()
        .enumerate()
        .filter(|(j, _)| v.spread.get(*j).is_some_and(|t| *t > 0.0))
        .map(|(j, n)| format!("{n} = {:.4}, varying by ±{:.4} (1σ)", v.mean[j], v.spread[j]))
        .collect();
    Some(format!(
        "It differs between runs: {} between runs (one value for all {} runs rejected: χ² = {:.1} > {:.1}, {} degrees of freedom; each run's value is in per_run).",
        parts.join(", "),
        v.per_run.len(),
        v.q,
        v.threshold,
        v.dof
    ))
}

fn effect_sentence(f: &Found, d: &Diagnosis) -> String {
    let p = &d.params.file;
    let sig = if f.z.is_finite() {
        format!(" ({:.0}σ)", f.z)
    } else {
        String::new()
    };
    match f.effect {
        Effect::JointViscous { joint, b } => format!(
            "Viscous friction in joint {joint}: a torque −b q̇{joint} opposes the joint's motion, b = {} N m s/rad{sig}.",
            pm(f, "b", b, 4)
        ),
        Effect::JointCoulomb { joint, f: ff } => format!(
            "Dry (Coulomb) friction in joint {joint}: a torque of f = {} N m opposes the joint's motion at any speed{sig}.",
            pm(f, "f", ff, 3)
        ),
        Effect::PuckDrag { c } => format!(
            "Air-bearing drag: every puck is retarded by −c v with c = {} N s/m{sig}; an external force, so the CM accelerates and both momenta change.",
            pm(f, "c", c, 3)
        ),
        Effect::TableTilt { gx, gy } => format!(
            "The table is tilted: an in-plane gravity (gx, gy) = ({}, {}) m/s² ({:.1} mrad) pulls the CM downhill{sig}; the accelerometer cannot sense it, ARToolkit's positions show it.",
            pm(f, "gx", gx, 5),
            pm(f, "gy", gy, 5),
            1e3 * (gx.hypot(gy) / crate::recording::units::STANDARD_GRAVITY)
        ),
        Effect::TorqueConstant { joint, k_tau } => {
            let nominal = p.joints[joint - 1].torque_constant;
            format!(
                "The torque constant of joint {joint} is k_τ = {} N m/A, not the nominal {nominal} N m/A{sig}: current × nominal k_τ reads the joint torque {} by {:.1} %.",
                pm(f, "k_tau", k_tau, 3),
                if k_tau > nominal { "low" } else { "high" },
                100.0 * (k_tau - nominal).abs() / k_tau
            )
        }
        Effect::CurrentClip { i_max } => format!(
            "The current readings clip at ±{} A while the drives deliver up to their {} A limit: whenever a drive saturates the recorded torque reads low.",
            pm(f, "i_max", i_max, 3),
            p.joints[0].current_limit
        ),
        Effect::ImuOffset { x, y } => {
            let n = p.imu.at;
            format!(
                "The IMU sits at (x, y) = ({}, {}) m in link 0, {:.1} mm from the nominal ({}, {}){sig}: its lever arm adds an acceleration that the nominal model calls CM acceleration.",
                pm(f, "x", x, 4),
                pm(f, "y", y, 4),
                1e3 * (x - n[0]).hypot(y - n[1]),
                n[0],
                n[1]
            )
        }
        Effect::GyroBias { bias } => format!(
            "The gyro reads with a bias of {} deg/s (field 5 = −θ̇ + bias){sig}: the base rate is off by that much throughout.",
            pm(f, "bias", bias, 3)
        ),
        Effect::InertiaError { link, inertia } => {
            let nominal = p.links[link].inertia;
            format!(
                "The inertia of link {link} is {} kg m², not the nominal {nominal} kg m² ({:+.1} %){sig}.",
                pm(f, "inertia", inertia, 5),
                100.0 * (inertia - nominal) / nominal
            )
        }
        Effect::EncoderDelay { samples } => format!(
            "The encoder fields (9–10) lag the other fields by {samples} line(s), about {:.0} ms.",
            samples as f64 * 10.4
        ),
        Effect::MassError { link, mass } => {
            let nominal = p.links[link].mass;
            format!(
                "The mass of link {link} is {} kg, not the nominal {nominal} kg ({:+.1} %){sig}.",
                pm(f, "mass", mass, 4),
                100.0 * (mass - nominal) / nominal
            )
        }
        Effect::JointOffset { joint, angle } => format!(
            "The encoder of joint {joint} is zeroed {} rad off: it reads the true angle minus that{sig}.",
            pm(f, "angle", angle, 4)
        ),
        Effect::ThrustScale { k } => format!(
            "The thrusters deliver {} times the commanded force{sig}; the log keeps the commanded value.",
            pm(f, "k", k, 3)
        ),
        Effect::JointPosition { joint, x, y } => {
            let n = p.links[joint - 1].next;
            format!(
                "Joint {joint} sits at (x, y) = ({}, {}) m in link {}, {:.1} mm from the nominal ({}, {}){sig}: the arm swings the base about another point.",
                pm(f, "x", x, 4),
                pm(f, "y", y, 4),
                joint - 1,
                1e3 * (x - n[0]).hypot(y - n[1]),
                n[0],
                n[1]
            )
        }
        Effect::BaseFriction { c, c_rot } => format!(
            "The base rubs on the table: a force −c v_cm with c = {} N s/m and a torque −c_rot θ̇ with c_rot = {} N m s/rad{sig}; an external force, so neither momentum is conserved.",
            pm(f, "c", c, 3),
            pm(f, "c_rot", c_rot, 4)
        ),
        Effect::ThrusterScale { thruster, k } => format!(
            "Thruster {thruster} delivers {} times its nominal force{sig}.",
            pm(f, "k", k, 3)
        ),
        Effect::ThrustAxisScale { axis, k } => format!(
            "The thrusters along link 0's {} axis deliver {} times their nominal force{sig}.",
            axis.name(),
            pm(f, "k", k, 3)
        ),
        Effect::ThrustValveDecay { m, n0 } => format!(
            "The thrusters share one supply: with n valves open at once each delivers 1 − m (n − n0) of its force beyond n0 = {}, m = {}{sig}.",
            pm(f, "n0", n0, 1),
            pm(f, "m", m, 3)
        ),
        Effect::TableSlope {
            gx,
            gy,
            gxx,
            gxy,
            gyx,
            gyy,
        } => format!(
            "The table's slope varies over it: an in-plane gravity g = ({}, {}) m/s² + [[{}, {}], [{}, {}]] 1/s² · r pulls the CM{sig}.",
            pm(f, "gx", gx, 5),
            pm(f, "gy", gy, 5),
            pm(f, "gxx", gxx, 5),
            pm(f, "gxy", gxy, 5),
            pm(f, "gyx", gyx, 5),
            pm(f, "gyy", gyy, 5)
        ),
        Effect::TrackedPoint { x, y } => format!(
            "The position system tracks the point (x, y) = ({}, {}) m of link 0 from the base CM, {:.1} mm off it{sig}.",
            pm(f, "x", x, 4),
            pm(f, "y", y, 4),
            1e3 * x.hypot(y)
        ),
    }
}

/// The headline of a diagnosis, one line each: the effects named, or why
/// none is, and what remains unexplained.
pub fn findings(d: &Diagnosis) -> Vec<String> {
    let id = &d.identification;
    let mut v: Vec<String> = Vec::new();
    if let Some(a) = audit_sentence(&id.audit) {
        v.push(a);
    }
    v.extend(id.found.iter().map(|f| sentence(f, d)));
    let failing = id.failing();
    if id.found.is_empty() {
        let nothing_to_explain = id
            .ambiguous
            .iter()
            .any(|a| a.reasons.iter().any(|r| r == crate::diagnose::NO_MISMATCH));
        if nothing_to_explain {
            v.push("No effect named: the nominal model passes every physics check and leaves no chapter-4 residual above its sensors' noise, so there is no mismatch for an effect to explain (the fit's best effects are listed below, not named).".into());
        } else if failing.is_empty() && d.unexplained.is_empty() {
            v.push("No effect found: none of the vocabulary's effects improves the fit beyond the noise and on held-out runs, and every physics check is at its sensors' noise.".into());
        } else if failing.is_empty() {
            // The checks hold but the chapter-4 residual does not (listed
            // below as unexplained): never "everything is at the noise".
            v.push("No effect found: none of the vocabulary's effects improves the fit beyond the noise and on held-out runs; the physics checks are at their sensors' noise, but the chapter-4 residuals below are not.".into());
        } else {
            let partial = if id.unconfirmed.is_empty() {
                String::new()
            } else {
                format!(
                    " (the best fit with them, {}, is not confirmed)",
                    id.unconfirmed
                        .iter()
                        .map(|f| f.label.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            };
            v.push(format!(
                "No effect of the vocabulary explains the mismatch{partial}: physics checks still fail with it."
            ));
        }
    }
    for a in &id.ambiguous {
        v.push(format!(
            "Ambiguous, not named: {} ({}); because {}{}.",
            a.found.label,
            effect_values_text(&a.found),
            a.reasons.join("; "),
            if a.alternatives.is_empty() {
                String::new()
            } else {
                format!("; alternatives: {}", a.alternatives.join(", "))
            }
        ));
    }
    let free = free_joints(d);
    for u in &id.outside {
        v.push(format!(
            "Outside the vocabulary (acts on {}): {}",
            if u.acts_on.is_empty() {
                "no coordinate: a sensor".to_string()
            } else {
                u.acts_on.join(", ")
            },
            u.sentence
        ));
        if let Some(m) = id.beside() {
            for t in crate::diagnose::characterise::mixed::told_apart_from(m, u, &free) {
                v.push(format!("Told apart: {}", t.sentence));
            }
        }
    }
    if let Some(m) = id
        .mixed
        .as_ref()
        .filter(|m| m.found.is_empty() && !m.verdict.is_empty())
    {
        v.push(format!(
            "Fitted beside the force outside the vocabulary: {}.",
            m.verdict
        ));
    }
    for c in failing {
        v.push(format!(
            "Unexplained: {}: residual {:.3e} {} against a noise of {:.3e} ({:.1}×, limit {:.2}×): {}.",
            c.what, c.moving, c.unit, c.noise_moving, c.ratio, c.limit, c.verdict
        ));
    }
    for u in &d.unexplained {
        v.push(format!(
            "Unexplained: {} from t = {:.1} to {:.1} s, {:.1}× the noise.",
            u.label, u.t0, u.t1, u.ratio
        ));
    }
    for fl in &id.floors {
        v.push(format!("Floor: {fl}."));
    }
    v
}

/// The momentum audit in a sentence.
pub fn audit_sentence(a: &crate::momentum::FolderAudit) -> Option<String> {
    if a.audited == 0 {
        let why = a
            .runs
            .iter()
            .find_map(|r| match &r.status {
                crate::momentum::AuditStatus::NothingToAudit { reason } => Some(reason.clone()),
                _ => None,
            })
            .unwrap_or_else(|| "no run could be audited".into());
        return Some(format!("Momentum audit: nothing to audit ({why})."));
    }
    Some(format!(
        "Momentum audit ({} of {} runs): the base turns {:.4} ± {:.4} times what conservation predicts along the recorded joint path, and translates {:.3} ± {:.3} times{}.",
        a.audited,
        a.runs.len(),
        a.ratio,
        a.ratio_sigma,
        a.translation_ratio,
        a.translation_sigma,
        if ((a.ratio - 1.0) / a.ratio_sigma).abs() > crate::diagnose::checks::AUDIT_Z {
            ": the mismatch exceeds the noise"
        } else {
            ": within the noise"
        }
    ))
}

fn effect_values_text(f: &Found) -> String {
    let v = serde_json::to_value(f.effect).unwrap_or_default();
    parameter_names(&f.effect)
        .iter()
        .map(|n| {
            let x = v.get(n).and_then(|x| x.as_f64()).unwrap_or(f64::NAN);
            match f.uncertainty.get(n) {
                Some(s) => format!("{n} = {x:.4} ± {s:.4}"),
                None => format!("{n} = {x:.4}"),
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// A note on the joints the experiment locks: effects on them cannot show.
pub fn locked_note(d: &Diagnosis) -> Option<String> {
    let locked: Vec<String> = d.experiment.locks.iter().map(|l| l.joint.to_string()).collect();
    if locked.is_empty() {
        return None;
    }
    Some(format!(
        "Joint {} is locked in this experiment: friction, a torque-constant error or clipped readings of its drive cannot show in these runs, and none is looked for.",
        locked.join(" and ")
    ))
}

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

/// The free joints of a diagnosis's runs.
fn free_joints(d: &Diagnosis) -> Vec<usize> {
    d.comparisons
        .first()
        .map(|c| c.nominal.free_joints.clone())
        .unwrap_or_default()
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
        .map(|f| {
            let mut e = serde_json::to_value(f.effect).expect("effect serialises");
            let channels = channels_of(&f.effect, &free);
            let improved: Vec<Value> = d
                .accelerations
                .iter()
                .chain(d.positions.iter())
                .filter(|b| channels.contains(&b.channel))
                .map(|b| json!({"channel": b.channel, "unit": b.unit, "rms_before": b.before, "rms_after": b.after}))
                .collect();
            let obj = e.as_object_mut().expect("object");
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
                let (spread, per_run) =
                    crate::diagnose::select::between_runs::by_name(v, &d.runs, &parameter_names(&f.effect));
                obj.insert("spread".into(), json!(spread));
                obj.insert("per_run".into(), json!(per_run));
            }
            e
        })
        .collect();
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
                .map(|m| crate::diagnose::characterise::mixed::told_apart_from(m, u, &free))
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
            "acts_on": acts_on_of_check(&c.what, &free),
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
    let ambiguous: Vec<Value> = d
        .identification
        .ambiguous
        .iter()
        .map(|a| {
            let mut e = serde_json::to_value(a.found.effect).expect("effect serialises");
            let o = e.as_object_mut().expect("object");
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
            let mut e = serde_json::to_value(f.effect).expect("effect serialises");
            e.as_object_mut()
                .expect("object")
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
        refinement_section(&mut s, r);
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
    checks_table(&mut s, &d.checks);
    if id.fitted().count() > 0 && !id.adequacy.is_empty() {
        let _ = writeln!(s, "\n## The same checks with the effects fitted\n");
        checks_table(&mut s, &id.adequacy);
    }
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
    let _ = parameter_names;
    s += &crate::analysis::output::skipped_section(&d.failures);
    s += &crate::analysis::output::glitches_section(&d.experiment.glitches);
    s
}
