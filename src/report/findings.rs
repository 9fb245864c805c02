//! The findings that open `index.html`: in a few lines per experiment, what
//! the nominal model explains, what it does not, the missing physics with
//! its parameters (beside the truth where the runs were simulated), how
//! much the fit improves on held-out runs, and what §4.6 shows; every line
//! links to the section with the evidence.

use super::reconcile::{Reconciliation, median};
use super::{Block, Card, FINDINGS_ID, Inline, Section};
use crate::analysis::folder::FolderAnalysis;
use crate::diagnose::{Check, Diagnosis};
use crate::integrate::folder::{Choice, FolderIntegration};
use serde_json::Value;
use std::path::Path;

/// What a folder's `truth.json` says: the effects switched on (in the
/// conventions' vocabulary, as written) and who made the runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Truth {
    /// The effects, as JSON objects `{"id": …, parameters…}`.
    pub effects: Vec<Value>,
    /// Who made the runs (`note`), if it says.
    pub note: Option<String>,
}

/// The folder's `truth.json`, if it has one. Read as plain JSON, so that a
/// truth file of another simulator, or with effects this version does not
/// know, still shows.
pub fn load_truth(dir: &Path) -> Result<Option<Truth>, String> {
    let path = dir.join("truth.json");
    if !crate::bundled::is_file(&path) {
        return Ok(None);
    }
    let text = crate::bundled::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let v: Value = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let effects = v
        .get("effects")
        .and_then(Value::as_array)
        .ok_or_else(|| format!("{}: no \"effects\" array", path.display()))?
        .clone();
    let note = v.get("note").and_then(Value::as_str).map(str::to_string);
    Ok(Some(Truth { effects, note }))
}

/// One experiment's results, for the findings.
pub struct Experiment<'a> {
    /// Folder name under data/ ("1dof"), which is also the chapter-4 section id.
    pub key: &'a str,
    /// The chapter-4 analysis.
    pub analysis: &'a FolderAnalysis,
    /// The §4.6 integration.
    pub integration: &'a FolderIntegration,
    /// The diagnosis.
    pub diagnosis: &'a Diagnosis,
    /// Its truth, when the runs were simulated; or why it cannot be read.
    pub truth: Result<Option<Truth>, String>,
    /// §4.6 against the diagnosis.
    pub reconciliation: &'a Reconciliation,
}

impl Experiment<'_> {
    fn label(&self) -> String {
        crate::analysis::folder::experiment_label(&self.diagnosis.experiment)
    }
    fn truth(&self) -> Option<&Truth> {
        self.truth.as_ref().ok().and_then(|t| t.as_ref())
    }
}

/// The fields of an effect's JSON object that say which joint or link it is on.
const INDEX_FIELDS: [&str; 2] = ["joint", "link"];

/// The unit of a parameter of the vocabulary (conventions.md).
fn unit(id: &str, param: &str) -> &'static str {
    match (id, param) {
        ("joint_viscous", _) => "N m s/rad",
        ("joint_coulomb", _) => "N m",
        ("puck_drag", _) => "N s/m",
        ("table_tilt", _) => "m/s²",
        ("torque_constant", _) => "N m/A",
        ("current_clip", _) => "A",
        ("imu_offset", _) => "m",
        ("gyro_bias", _) => "deg/s",
        ("inertia_error", _) => "kg m²",
        ("encoder_delay", _) => "lines",
        ("mass_error", _) => "kg",
        ("joint_offset", _) => "rad",
        _ => "",
    }
}

fn effect_name(id: &str) -> String {
    match id {
        "joint_viscous" => "viscous friction".into(),
        "joint_coulomb" => "Coulomb friction".into(),
        "puck_drag" => "puck drag".into(),
        "table_tilt" => "table tilt".into(),
        "torque_constant" => "torque constant".into(),
        "current_clip" => "current clip".into(),
        "imu_offset" => "IMU position".into(),
        "gyro_bias" => "gyro bias".into(),
        "inertia_error" => "inertia".into(),
        "encoder_delay" => "encoder delay".into(),
        other => other.replace('_', " "),
    }
}

/// A parameter of an effect: (id, joint or link, parameter name).
type Key = (String, Option<(String, u64)>, String);

/// The parameters of an effect's JSON object, with their keys.
fn parameters(e: &Value) -> Vec<(Key, f64)> {
    let Some(o) = e.as_object() else { return Vec::new() };
    let id = o.get("id").and_then(Value::as_str).unwrap_or("?").to_string();
    let index = INDEX_FIELDS
        .iter()
        .find_map(|f| o.get(*f).and_then(Value::as_u64).map(|v| (f.to_string(), v)));
    o.iter()
        .filter(|(k, _)| k.as_str() != "id" && !INDEX_FIELDS.contains(&k.as_str()))
        .filter_map(|(k, v)| v.as_f64().map(|x| ((id.clone(), index.clone(), k.clone()), x)))
        .collect()
}

fn key_label(k: &Key) -> String {
    let (id, index, param) = k;
    let on = index.as_ref().map(|(f, v)| format!(", {f} {v}")).unwrap_or_default();
    let u = unit(id, param);
    let u = if u.is_empty() { String::new() } else { format!(" ({u})") };
    format!("{}{on}: {param}{u}", effect_name(id))
}

/// A value with its uncertainty, to two significant digits of the latter.
pub fn with_sigma(v: f64, s: Option<f64>) -> String {
    match s {
        Some(s) if s.is_finite() && s > 0.0 => {
            let d = (1 - s.log10().floor() as i32).clamp(0, 8) as usize;
            format!("{v:.d$} ± {s:.d$}")
        }
        _ => format!("{v:.4}"),
    }
}

/// The diagnosed parameters: key, value, σ, whether confirmed.
fn diagnosed(d: &Diagnosis) -> Vec<(Key, f64, Option<f64>, bool)> {
    let id = &d.identification;
    let mut out = Vec::new();
    for (found, confirmed) in id
        .found
        .iter()
        .map(|f| (f, true))
        .chain(id.unconfirmed.iter().map(|f| (f, false)))
    {
        let Ok(v) = serde_json::to_value(found.effect) else {
            continue;
        };
        for (k, x) in parameters(&v) {
            let s = found.uncertainty.get(&k.2).copied();
            out.push((k, x, s, confirmed));
        }
    }
    out
}

fn locked(d: &Diagnosis, k: &Key) -> bool {
    matches!(&k.1, Some((f, j)) if f == "joint" && d.experiment.locks.iter().any(|l| l.joint as u64 == *j))
}

/// The table of diagnosed parameters beside the truth: one row per
/// parameter that any truth or diagnosis has, one column per experiment.
pub fn truth_table(ex: &[Experiment]) -> Option<Block> {
    let mut keys: Vec<Key> = Vec::new();
    let mut add = |k: &Key| {
        if !keys.contains(k) {
            keys.push(k.clone());
        }
    };
    for e in ex {
        if let Some(t) = e.truth() {
            t.effects.iter().flat_map(parameters).for_each(|(k, _)| add(&k));
        }
        diagnosed(e.diagnosis).iter().for_each(|(k, ..)| add(k));
    }
    if keys.is_empty() || ex.iter().all(|e| e.truth().is_none()) {
        return None;
    }
    let truth_of = |e: &Experiment, k: &Key| -> Option<f64> {
        e.truth()?
            .effects
            .iter()
            .flat_map(parameters)
            .find(|(kk, _)| kk == k)
            .map(|(_, v)| v)
    };
    let mut header = vec!["effect: parameter".to_string(), "truth".to_string()];
    header.extend(ex.iter().map(|e| format!("{} diagnosed", e.label())));
    let rows = keys
        .iter()
        .map(|k| {
            let truths: Vec<Option<f64>> = ex.iter().map(|e| truth_of(e, k)).collect();
            let with_truth: Vec<f64> = truths.iter().flatten().copied().collect();
            let same = with_truth.windows(2).all(|w| w[0] == w[1]);
            let mut row = vec![
                key_label(k),
                match (with_truth.first(), same) {
                    (None, _) => "absent".to_string(),
                    (Some(v), true) => format!("{v}"),
                    (Some(_), false) => "varies".to_string(),
                },
            ];
            for (e, t) in ex.iter().zip(&truths) {
                let found = diagnosed(e.diagnosis).into_iter().find(|(kk, ..)| kk == k);
                let mut cell = match &found {
                    Some((_, v, s, confirmed)) => {
                        let mut c = with_sigma(*v, *s);
                        if let (Some(t), Some(s)) = (t, s.filter(|s| *s > 0.0)) {
                            c += &format!(" ({:+.1}σ)", (v - t) / s);
                        }
                        if !confirmed {
                            c += " unconfirmed";
                        }
                        c
                    }
                    None if locked(e.diagnosis, k) => "— (joint locked)".to_string(),
                    None if t.is_some() => "not found".to_string(),
                    None => "—".to_string(),
                };
                match (e.truth(), t, &found) {
                    (None, ..) => cell += " (no truth.json)",
                    (Some(_), None, Some(_)) => cell += " (not in the truth)",
                    (Some(_), Some(t), _) if !same => cell += &format!(" (truth {t})"),
                    _ => {}
                }
                row.push(cell);
            }
            row
        })
        .collect();
    Some(Block::Table { header, rows })
}

fn symbol(channel: &str) -> String {
    match channel {
        "theta_dd" => "θ̈".into(),
        "cm_x" => "CM ẍ".into(),
        "cm_y" => "CM ÿ".into(),
        "theta" => "θ".into(),
        "base_x" => "base x".into(),
        "base_y" => "base y".into(),
        c if c.ends_with("_dd") => format!("q̈{}", &c[1..c.len() - 3]),
        c => c.to_string(),
    }
}

fn num(v: f64) -> String {
    if !v.is_finite() {
        "—".into()
    } else if v != 0.0 && (v.abs() < 0.01 || v.abs() >= 1e4) {
        format!("{v:.2e}")
    } else if v.abs() < 1.0 {
        format!("{v:.3}")
    } else {
        format!("{v:.2}")
    }
}

/// Check names, with the x and y of a pair said once.
fn check_names(checks: &[&Check]) -> String {
    let mut out: Vec<String> = Vec::new();
    for c in checks {
        match c.what.strip_suffix(" x").or_else(|| c.what.strip_suffix(" y")) {
            Some(stem) if out.iter().any(|o| o.starts_with(stem)) => {
                if let Some(o) = out.iter_mut().find(|o| o.starts_with(stem)) {
                    *o = format!("{stem} x and y");
                }
            }
            _ => out.push(c.what.clone()),
        }
    }
    out.join("; ")
}

/// Median over runs of one statistic of a chapter-4 channel.
fn stat(fa: &FolderAnalysis, channel: &str, f: impl Fn(&crate::analysis::stats::ChannelStats) -> f64) -> f64 {
    median(fa.stats.iter().filter(|s| s.channel == channel).map(f).collect())
}

fn moving_channels(fa: &FolderAnalysis) -> Vec<String> {
    let mut v = vec!["theta_dd".to_string()];
    if let Some(r) = fa.runs.first() {
        v.extend(r.free_joints.iter().map(|j| format!("q{j}_dd")));
    }
    v
}

fn explained(e: &Experiment) -> Vec<Inline> {
    let d = e.diagnosis;
    let pass: Vec<&Check> = d.checks.iter().filter(|c| c.pass).collect();
    let shape: Vec<String> = moving_channels(e.analysis)
        .iter()
        .map(|c| format!("{} {:.3}", symbol(c), stat(e.analysis, c, |s| s.correlation)))
        .collect();
    let mut t = String::new();
    if !pass.is_empty() {
        t += &format!("{} at their noise; ", check_names(&pass));
    }
    t += &format!("the shape of the accelerations, correlation {}.", shape.join(", "));
    vec![
        Inline::Link("Explained".into(), format!("#{}", e.key)),
        Inline::Text(format!(": {t}")),
    ]
}

fn not_explained(e: &Experiment) -> Vec<Inline> {
    let d = e.diagnosis;
    let mut parts: Vec<String> = d
        .checks
        .iter()
        .filter(|c| !c.pass)
        .map(|c| {
            if c.what.starts_with("momentum audit") {
                // The audit fails by its ratio or by the drift; the card
                // says which, from the check itself, never a ratio within
                // its limit as the reason.
                if c.ratio > c.limit {
                    format!("{} off by {:.1}σ (limit {:.0}σ)", c.what, c.ratio, c.limit)
                } else {
                    format!(
                        "{}: the ratio is within its noise ({:.1}σ, limit {:.0}σ), but {}",
                        c.what, c.ratio, c.limit, c.verdict
                    )
                }
            } else {
                format!("{} {:.1}× its sensors' noise (limit {:.2}×)", c.what, c.ratio, c.limit)
            }
        })
        .collect();
    let spans: Vec<String> = d
        .located
        .iter()
        .map(|s| {
            format!(
                "{} {:.1}–{:.1} s at {:.0}× the noise",
                symbol(&s.channel),
                s.t0,
                s.t1,
                s.ratio
            )
        })
        .collect();
    if !spans.is_empty() {
        parts.push(format!("residual {}", spans.join(", ")));
    }
    let slopes: Vec<String> = moving_channels(e.analysis)
        .iter()
        .map(|c| format!("{} {:.2}", symbol(c), stat(e.analysis, c, |s| s.slope)))
        .collect();
    parts.push(format!("size, observed over calculated: {}", slopes.join(", ")));
    vec![
        Inline::Link("Not explained".into(), format!("#diagnose-{}", e.key)),
        Inline::Text(format!(": {}.", parts.join("; "))),
    ]
}

/// A parameter's short name: "drag c", "k_τ1", "viscous b1".
fn param_name(k: &Key) -> String {
    let p = if k.2 == "k_tau" {
        "k_τ".to_string()
    } else {
        k.2.clone()
    };
    let p = match &k.1 {
        Some((_, v)) => format!("{p}{v}"),
        None => p,
    };
    match k.0.as_str() {
        "torque_constant" => p,
        "puck_drag" => format!("drag {p}"),
        "joint_viscous" => format!("viscous {p}"),
        "joint_coulomb" => format!("Coulomb {p}"),
        id => format!("{} {p}", effect_name(id)),
    }
}

fn missing(e: &Experiment) -> Vec<Inline> {
    let d = e.diagnosis;
    let truth: Vec<(Key, f64)> = e
        .truth()
        .map(|t| t.effects.iter().flat_map(parameters).collect())
        .unwrap_or_default();
    let found: Vec<String> = diagnosed(d)
        .iter()
        .filter(|x| x.3)
        .map(|(k, v, s, _)| {
            let t = truth
                .iter()
                .find(|(kk, _)| kk == k)
                .map(|(_, t)| format!(" (truth {t})"))
                .unwrap_or_else(|| {
                    if e.truth().is_some() {
                        " (not in the truth)".into()
                    } else {
                        String::new()
                    }
                });
            format!("{} {} {}{t}", param_name(k), with_sigma(*v, *s), unit(&k.0, &k.2))
        })
        .collect();
    let id = &d.identification;
    let mut t = if found.is_empty() {
        crate::diagnose::report::findings(d)
            .first()
            .cloned()
            .unwrap_or_default()
    } else {
        format!("{}.", found.join("; "))
    };
    let still: Vec<String> = crate::diagnose::report::findings(d)
        .into_iter()
        .filter(|l| l.starts_with("Unexplained"))
        .collect();
    if !id.found.is_empty() && still.is_empty() && id.failing().is_empty() {
        t += " With them every physics check is at its noise; nothing is left unexplained.";
    } else if !still.is_empty() {
        t += &format!(" {}", still.join(" "));
    }
    vec![
        Inline::Link("Missing physics".into(), format!("#diagnose-{}", e.key)),
        Inline::Text(format!(": {t}")),
    ]
}

fn held_out(e: &Experiment) -> Vec<Inline> {
    let d = e.diagnosis;
    let pct = |b: &crate::diagnose::augment::BeforeAfter| {
        format!(
            "{} {:+.0} %",
            symbol(&b.channel),
            100.0 * (b.after - b.before) / b.before.max(1e-300)
        )
    };
    let improved = |b: &&crate::diagnose::augment::BeforeAfter| b.after <= 0.8 * b.before;
    let acc: Vec<String> = d.accelerations.iter().filter(improved).map(pct).collect();
    let pos: Vec<String> = d.positions.iter().filter(improved).map(pct).collect();
    let mut parts = Vec::new();
    if !acc.is_empty() {
        parts.push(format!("acceleration residuals {}", acc.join(", ")));
    }
    if !pos.is_empty() {
        parts.push(format!("integrated positions {}", pos.join(", ")));
    }
    let t = if parts.is_empty() {
        "no channel improves by 20 % or more.".to_string()
    } else {
        format!("RMS {}.", parts.join("; "))
    };
    vec![
        Inline::Link("Held-out runs".into(), format!("#diagnose-{}", e.key)),
        Inline::Text(format!(", with the effects fitted on the others: {t}")),
    ]
}

fn alternate(e: &Experiment) -> Vec<Inline> {
    let r = e.reconciliation;
    let measured = crate::integrate::output::median_joint_error(e.integration, Choice::Measured);
    let mut t = format!(": the recorded torques miss the joints by {} rad", num(measured));
    if let Some(s) = r.data {
        t += &format!("; best scale on them {:.3}", s.scale);
        if let Some(w) = r.with_effects {
            t += &format!(" ({:.3} with the diagnosed friction and drag)", w.scale);
        }
    }
    let pd: Vec<String> = r
        .pd_timing
        .iter()
        .map(|(j, pd, rec)| format!("joint {j} in {pd:.2} s against {rec:.2} s recorded"))
        .collect();
    if !pd.is_empty() {
        t += &format!(
            ". The thesis's PD law {}: it reaches the target {}; RMS error {} rad",
            if r.pd_matches() {
                "reproduces the joints"
            } else {
                "does not reproduce the joints"
            },
            pd.join(", "),
            num(r.pd_rms)
        );
    }
    vec![
        Inline::Link("§4.6".into(), format!("#{}", r.alternate_id)),
        Inline::Text(t + "."),
    ]
}

/// What the data are, in one paragraph: simulated (with a truth file) or not.
fn data_statement(ex: &[Experiment]) -> Vec<Inline> {
    let dirs = |f: &dyn Fn(&Experiment) -> bool| -> Vec<String> {
        ex.iter()
            .filter(|e| f(e))
            .map(|e| e.diagnosis.dir.display().to_string())
            .collect()
    };
    let simulated = dirs(&|e| e.truth().is_some());
    let recorded = dirs(&|e| matches!(e.truth, Ok(None)));
    let broken: Vec<String> = ex.iter().filter_map(|e| e.truth.as_ref().err().cloned()).collect();
    let mut v = vec![Inline::Strong("The data: ".into())];
    if !simulated.is_empty() {
        let mut ids: Vec<String> = Vec::new();
        for e in ex.iter().filter_map(|e| e.truth()) {
            for x in &e.effects {
                if let Some(id) = x.get("id").and_then(Value::as_str)
                    && !ids.contains(&id.to_string())
                {
                    ids.push(id.to_string());
                }
            }
        }
        let note = ex
            .iter()
            .filter_map(|e| e.truth().and_then(|t| t.note.clone()))
            .next()
            .map(|n| format!(" (truth.json: \"{n}\")"))
            .unwrap_or_default();
        v.push(Inline::Text(format!(
            "the runs of {} are simulated{note}, not recorded in a laboratory, with known effects switched on ({}); their truth files let the diagnosis be checked. The thesis's own recordings are not on this page.",
            simulated.join(", "),
            ids.iter().map(|i| effect_name(i)).collect::<Vec<_>>().join(", ")
        )));
    }
    if !recorded.is_empty() {
        v.push(Inline::Text(format!(
            " {} {} no truth.json: recorded, or simulated without one; no truth to compare with.",
            recorded.join(", "),
            if recorded.len() == 1 { "has" } else { "have" }
        )));
    }
    for b in broken {
        v.push(Inline::Text(format!(" The truth file cannot be read: {b}.")));
    }
    v
}

fn range(v: &[f64], unit: &str) -> String {
    // Rounded as printed (so that −0.3 is "0", never "-0").
    let round = |x: f64| if x.round() == 0.0 { 0.0 } else { x.round() };
    let lo = round(v.iter().copied().fold(f64::INFINITY, f64::min));
    let hi = round(v.iter().copied().fold(f64::NEG_INFINITY, f64::max));
    if hi == lo {
        format!("{hi:.0}{unit}")
    } else if lo < 0.0 {
        format!("{lo:.0} to {hi:.0}{unit}")
    } else {
        format!("{lo:.0}–{hi:.0}{unit}")
    }
}

/// The answer in two or three sentences: what is missing, how much better
/// the fit gets, and how close to the truth the parameters are.
fn headline(ex: &[Experiment]) -> Vec<Inline> {
    let mut names: Vec<(String, usize)> = Vec::new();
    for e in ex {
        let mut here: Vec<String> = e
            .diagnosis
            .identification
            .found
            .iter()
            .filter_map(|f| {
                serde_json::to_value(f.effect)
                    .ok()?
                    .get("id")?
                    .as_str()
                    .map(effect_name)
            })
            .collect();
        let mut unique: Vec<String> = Vec::new();
        here.retain(|n| {
            let new = !unique.contains(n);
            unique.push(n.clone());
            new
        });
        for n in here {
            match names.iter_mut().find(|(m, _)| *m == n) {
                Some(x) => x.1 += 1,
                None => names.push((n, 1)),
            }
        }
    }
    let mut t = String::new();
    if names.is_empty() {
        t += "No effect of the vocabulary is found in any experiment.";
    } else {
        let list: Vec<String> = names
            .iter()
            .map(|(n, k)| {
                if *k == ex.len() {
                    n.clone()
                } else {
                    format!("{n} ({k} of {})", ex.len())
                }
            })
            .collect();
        t += &format!(
            "Missing from the nominal model{}: {}.",
            if names.iter().all(|(_, k)| *k == ex.len()) {
                " in every experiment"
            } else {
                ""
            },
            list.join(", ")
        );
        // Every channel's held-out change, from the same numbers as the
        // cards: the channels that improve by 20 % or more, and the others
        // (the CM accelerations, on which the drag acts, fall little: their
        // residual is the accelerometer's noise), never the first alone.
        let mut up: Vec<(String, f64)> = Vec::new();
        let mut flat: Vec<(String, f64)> = Vec::new();
        for b in ex.iter().flat_map(|e| e.diagnosis.accelerations.iter()) {
            let g = 100.0 * (b.before - b.after) / b.before.max(1e-300);
            if b.after <= 0.8 * b.before {
                up.push((symbol(&b.channel), g));
            } else {
                flat.push((symbol(&b.channel), g));
            }
        }
        let names = |v: &[(String, f64)]| {
            let mut n: Vec<String> = Vec::new();
            for (c, _) in v {
                if !n.contains(c) {
                    n.push(c.clone());
                }
            }
            n.join(", ")
        };
        let gains = |v: &[(String, f64)]| v.iter().map(|x| x.1).collect::<Vec<f64>>();
        if !up.is_empty() {
            t += &format!(
                " With them, fitted on other runs, the held-out residuals fall by {} for {}",
                range(&gains(&up), " %"),
                names(&up)
            );
            if !flat.is_empty() {
                t += &format!(" and by {} for {}", range(&gains(&flat), " %"), names(&flat));
            }
        } else if !flat.is_empty() {
            t += &format!(
                " With them, fitted on other runs, the held-out residuals change by {} only ({})",
                range(&gains(&flat), " %"),
                names(&flat)
            );
        }
        let adequate = ex
            .iter()
            .filter(|e| e.diagnosis.identification.failing().is_empty() && e.diagnosis.unexplained.is_empty())
            .count();
        t += &if adequate == ex.len() {
            ", and every physics check returns to its noise.".to_string()
        } else {
            format!(
                "; in {} of {} experiments something remains unexplained.",
                ex.len() - adequate,
                ex.len()
            )
        };
    }
    // How close to the truth.
    let (mut worst_z, mut worst_rel, mut compared, mut extra, mut missed) = (0.0f64, 0.0f64, 0, 0, 0);
    for e in ex {
        let Some(tr) = e.truth() else { continue };
        let truth: Vec<(Key, f64)> = tr.effects.iter().flat_map(parameters).collect();
        let diag = diagnosed(e.diagnosis);
        for (k, v, s, confirmed) in diag.iter().filter(|x| x.3) {
            let _ = confirmed;
            match truth.iter().find(|(kk, _)| kk == k) {
                Some((_, t)) => {
                    compared += 1;
                    if let Some(s) = s.filter(|s| *s > 0.0) {
                        worst_z = worst_z.max(((v - t) / s).abs());
                    }
                    if *t != 0.0 {
                        worst_rel = worst_rel.max(100.0 * ((v - t) / t).abs());
                    }
                }
                None => extra += 1,
            }
        }
        missed += truth
            .iter()
            .filter(|(k, _)| !locked(e.diagnosis, k) && !diag.iter().any(|(kk, .., c)| kk == k && *c))
            .count();
    }
    if compared > 0 {
        t += &format!(
            " Against the truth: {compared} diagnosed parameters, each within {worst_z:.1}σ ({worst_rel:.1} %) of its true value; {} the truth does not have, {} of the truth's missed (effects on a locked joint cannot show and are not counted).",
            if extra == 0 {
                "none found that".to_string()
            } else {
                format!("{extra} found that")
            },
            if missed == 0 {
                "none".to_string()
            } else {
                missed.to_string()
            }
        );
    }
    vec![Inline::Strong("In short: ".into()), Inline::Text(t)]
}

/// The findings section.
pub fn section(ex: &[Experiment], reconcile_id: &str, reconcile_sentence: Option<String>) -> Section {
    let mut blocks = vec![Block::Rich(data_statement(ex)), Block::Rich(headline(ex))];
    blocks.push(Block::Cards(
        ex.iter()
            .map(|e| Card {
                title: vec![Inline::Link(
                    format!(
                        "{} ({}, {} runs)",
                        e.label(),
                        e.diagnosis.dir.display(),
                        e.diagnosis.runs.len()
                    ),
                    format!("#{}", e.key),
                )],
                items: vec![explained(e), not_explained(e), missing(e), held_out(e), alternate(e)],
            })
            .collect(),
    ));
    if let Some(s) = reconcile_sentence {
        blocks.push(Block::Rich(vec![
            Inline::Strong("§4.6 against the diagnosis. ".into()),
            Inline::Text(s + " "),
            Inline::Link("The numbers.".into(), format!("#{reconcile_id}")),
        ]));
    }
    if let Some(t) = truth_table(ex) {
        blocks.push(Block::Paragraph(
            "The diagnosed parameters beside the truth (± one standard deviation; in brackets the error in standard deviations):".into(),
        ));
        blocks.push(t);
    }
    Section {
        id: FINDINGS_ID.into(),
        heading: "Findings".into(),
        blocks,
    }
}
