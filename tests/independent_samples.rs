//! The diagnosis on the two independent simulators' folders with truth
//! (`../shared/samples` and `../shared/samples2`), read blind, scored as
//! the recovery matrix scores its own: *right* when exactly the effects of
//! `truth.json` are named, each parameter within 15 % of the effect's size
//! (clean folders: nothing named and nothing unexplained); a *false
//! positive* is any named effect not in the truth.
//!
//! `#[ignore]`d (about a minute in release, far longer in debug):
//! `scripts/independent-samples.sh` runs it and writes its table to
//! `target/independent-samples.md`, which BENCHMARKS.md quotes. The clean
//! folders and the viscous sample stay in `tests/diagnose.rs`, which runs
//! with the rest of the suite.

mod support;

use rayon::prelude::*;
use spacearm::diagnose::Diagnosis;
use spacearm::effects::Effect;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use support::{abv, effect_sizes, effect_values, repo, same_effect_kind};

/// A parameter is right within this fraction of the effect's size.
const TOLERANCE: f64 = 0.15;

fn diagnose(dir: &Path) -> Diagnosis {
    support::diagnose_dir(dir)
}

/// Every folder with a truth.json under `root`, sorted.
fn folders(root: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root)
        .unwrap_or_else(|e| panic!("{}: {e}", root.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("truth.json").is_file())
        .collect();
    v.sort();
    v
}

struct Scored {
    right: bool,
    false_positive: bool,
    note: String,
}

fn score(dir: &Path, d: &Diagnosis) -> Scored {
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("truth.json")).expect("truth")).expect("truth json");
    let effects: Vec<Effect> = serde_json::from_value(truth["effects"].clone()).expect("truth effects");
    let params = abv();
    let found: Vec<Effect> = d.identification.found.iter().map(|f| f.effect).collect();
    let mut note = String::new();
    let mut right = true;
    for t in &effects {
        match found.iter().find(|f| same_effect_kind(f, t)) {
            None => {
                right = false;
                let amb = d
                    .identification
                    .ambiguous
                    .iter()
                    .any(|a| same_effect_kind(&a.found.effect, t));
                let _ = write!(note, "{} {}; ", t.id(), if amb { "ambiguous" } else { "missed" });
            }
            Some(f) => {
                for ((a, b), size) in effect_values(f)
                    .into_iter()
                    .zip(effect_values(t))
                    .zip(effect_sizes(t, &params))
                {
                    let err = (a - b).abs() / size.max(1e-300);
                    if err > TOLERANCE {
                        right = false;
                        let _ = write!(note, "{} off by {:.0} %; ", t.id(), 100.0 * err);
                    }
                }
            }
        }
    }
    let mut false_positive = false;
    for f in &found {
        if !effects.iter().any(|t| same_effect_kind(f, t)) {
            false_positive = true;
            right = false;
            let _ = write!(note, "{} named, not there; ", f.id());
        }
    }
    let unexplained = !d.identification.outside.is_empty() || !d.identification.failing().is_empty();
    if effects.is_empty() && unexplained {
        right = false;
        let _ = write!(note, "clean runs reported as unexplained; ");
    }
    Scored {
        right,
        false_positive,
        note,
    }
}

#[test]
#[ignore = "about a minute in release: scripts/independent-samples.sh runs it"]
fn independent_samples() {
    // The shared folders beside the repository (the repository keeps a copy
    // of the first set only, in tests/fixtures).
    let roots = [repo("../shared/samples"), repo("../shared/samples2")];
    for r in &roots {
        assert!(
            r.is_dir(),
            "{}: not found (this test reads the shared sample sets)",
            r.display()
        );
    }
    let dirs: Vec<PathBuf> = roots.iter().flat_map(|r| folders(r)).collect();
    assert!(
        dirs.len() >= 20,
        "expected the two sample sets, found {} folders",
        dirs.len()
    );
    let t0 = std::time::Instant::now();
    let scored: Vec<Scored> = dirs.par_iter().map(|d| score(d, &diagnose(d))).collect();
    let mut t = String::from("| folder | outcome |\n|---|---|\n");
    for (d, s) in dirs.iter().zip(&scored) {
        let name = format!(
            "{}/{}",
            d.parent()
                .and_then(|p| p.file_name())
                .unwrap_or_default()
                .to_string_lossy(),
            d.file_name().unwrap_or_default().to_string_lossy()
        );
        let _ = writeln!(
            t,
            "| {name} | {} |",
            if s.right { "right".to_string() } else { s.note.clone() }
        );
    }
    let right = scored.iter().filter(|s| s.right).count();
    let fp = scored.iter().filter(|s| s.false_positive).count();
    let _ = writeln!(
        t,
        "\n{right} of {} folders right, {fp} with a false positive; {:.0} s on this machine.",
        dirs.len(),
        t0.elapsed().as_secs_f64()
    );
    println!("{t}");
    let out = std::env::var("INDEPENDENT_SAMPLES_OUT")
        .map(PathBuf::from)
        .unwrap_or_else(|_| repo("target/independent-samples.md"));
    spacearm::io::atomic_write(&out, t.as_bytes()).expect("write the table");
    assert_eq!(fp, 0, "false positives:\n{t}");
}
