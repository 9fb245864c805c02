//! The diagnosis stays what it was while its code is moved and sped up
//! (issues 22 and 23): on the bundled folders, the effects named, the
//! effects held back as ambiguous, and every named value within 0.1σ of
//! its own uncertainty of the reference in
//! `tests/fixtures/diagnosis-reference.json`.
//!
//! The reference was written by this test from the tree of 2026-12-21
//! before the diagnosis was split by stage (`SPACEARM_WRITE_REFERENCE=1
//! cargo test --test suite diagnosis_stable::` rewrites it: do that only for a
//! change meant to alter a finding, and say so in the commit).

use crate::support;

use serde_json::{Map, Value, json};
use support::repo;

/// Fraction of a value's own σ it may move.
const TOLERANCE_SIGMAS: f64 = 0.1;

const FOLDERS: [&str; 3] = ["data/1dof", "data/2dof", "data/thruster"];

/// What of an effect the comparison keeps: its id, its indices (joint,
/// link, axis, thruster) and its numbers with their σ.
fn essentials(e: &Value) -> Value {
    let mut out = Map::new();
    if let Some(o) = e.as_object() {
        for (k, v) in o {
            if k == "evidence" || k == "sentence" || k == "spread" || k == "per_run" {
                continue;
            }
            out.insert(k.clone(), v.clone());
        }
    }
    Value::Object(out)
}

fn summary(dir: &str) -> Value {
    let d = support::diagnose_dir(&repo(dir));
    let j = spacearm::diagnose::report::json(&d);
    let list = |key: &str| -> Vec<Value> {
        j[key]
            .as_array()
            .map(|a| a.iter().map(essentials).collect())
            .unwrap_or_default()
    };
    json!({ "effects": list("effects"), "ambiguous": list("ambiguous") })
}

/// The key that tells one effect from another of the same id.
fn key(e: &Value) -> String {
    let o = e.as_object().expect("an effect is an object");
    let mut k = o.get("id").and_then(Value::as_str).unwrap_or("?").to_string();
    for idx in ["joint", "link", "axis", "thruster", "group"] {
        if let Some(v) = o.get(idx) {
            k.push_str(&format!(" {idx}={v}"));
        }
    }
    k
}

/// Differences between a list of effects and its reference.
fn compare(what: &str, now: &[Value], then: &[Value], out: &mut Vec<String>) {
    let mut a: Vec<String> = now.iter().map(key).collect();
    let mut b: Vec<String> = then.iter().map(key).collect();
    a.sort();
    b.sort();
    if a != b {
        out.push(format!("{what}: now {a:?}, the reference {b:?}"));
        return;
    }
    for e in now {
        let k = key(e);
        let r = then.iter().find(|x| key(x) == k).expect("same keys");
        let unc = r["uncertainty"].as_object().cloned().unwrap_or_default();
        for (name, v) in e.as_object().expect("object") {
            // The values that carry a σ (not the indices, not a significance).
            let (Some(x), Some(y), Some(s)) = (v.as_f64(), r[name].as_f64(), unc.get(name).and_then(Value::as_f64))
            else {
                continue;
            };
            let allowed = (TOLERANCE_SIGMAS * s).max(1e-12 * y.abs().max(1e-300));
            if (x - y).abs() > allowed {
                out.push(format!(
                    "{what} {k}: {name} = {x} against the reference's {y} ± {s} (more than {TOLERANCE_SIGMAS}σ)"
                ));
            }
        }
    }
}

/// Each bundled folder's findings are today's: the same effects named and
/// held back, every value within 0.1σ.
#[test]
fn the_bundled_folders_diagnose_as_in_the_reference() {
    let path = repo("tests/fixtures/diagnosis-reference.json");
    let now: Map<String, Value> = FOLDERS.iter().map(|f| (f.to_string(), summary(f))).collect();
    if std::env::var("SPACEARM_WRITE_REFERENCE").is_ok() {
        let text = serde_json::to_string_pretty(&Value::Object(now)).unwrap() + "\n";
        spacearm::io::atomic_write(&path, text.as_bytes()).unwrap();
        return;
    }
    let then: Value = serde_json::from_str(&std::fs::read_to_string(&path).expect("the reference file"))
        .expect("the reference is JSON");
    let mut diffs = Vec::new();
    for f in FOLDERS {
        let (n, t) = (&now[f], &then[f]);
        for list in ["effects", "ambiguous"] {
            let empty = Vec::new();
            compare(
                &format!("{f} {list}"),
                n[list].as_array().unwrap_or(&empty),
                t[list].as_array().unwrap_or(&empty),
                &mut diffs,
            );
        }
    }
    assert!(diffs.is_empty(), "the diagnosis changed:\n{}", diffs.join("\n"));
}
