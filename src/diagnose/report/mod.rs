//! What a diagnosis says: sentences that name the physics, the
//! machine-readable JSON in the conventions' vocabulary, and Markdown.

use crate::diagnose::{Diagnosis, Found, parameter_names};
use crate::effects::Effect;
use serde_json::{Value, json};
use std::fmt::Write as _;

pub mod figures;
mod json;
mod markdown;
pub use json::{acts_on_of_channel, acts_on_of_check, json};
pub use markdown::markdown;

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

/// The free joints of a diagnosis's runs.
fn free_joints(d: &Diagnosis) -> Vec<usize> {
    d.comparisons
        .first()
        .map(|c| c.nominal.free_joints.clone())
        .unwrap_or_default()
}
