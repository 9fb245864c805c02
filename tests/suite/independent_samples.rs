//! The diagnosis on the two independent simulators' folders with truth
//! (`../shared/samples` and `../shared/samples2`), read blind, scored as
//! the recovery matrix scores its own: *right* when exactly the effects of
//! `truth.json` are named, each parameter within 15 % of the effect's size
//! (clean folders: nothing named and nothing unexplained); a *false
//! positive* is any named effect not in the truth.
//!
//! In the default suite: every folder must be right except those named in
//! [`ALLOWED_TO_MISS`], and none may name an effect that is not there. The
//! sets are read from `SPACEARM_SHARED` (a worktree's `../shared` is not
//! the project's) or else `../shared` beside the repository. Where they are
//! absent the test says so on stderr (past the harness's capture) and
//! passes, except with `SPACEARM_REQUIRE_SHARED=1`, where absence is a
//! failure (a clean clone elsewhere has no `../shared`, so CI cannot
//! require it).
//! `scripts/independent-samples.sh` runs it alone and prints the per-folder
//! table it writes to `target/independent-samples.md`.

use crate::support;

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

/// The folders allowed to miss, each with the reason (measured with
/// `scripts/independent-samples.sh`). A miss is never a false positive:
/// these folders must still name nothing that is not there.
const ALLOWED_TO_MISS: &[(&str, &str)] = &[
    (
        "samples2/inertia_error-2dof",
        "link 1 +30 % under samples2's back-EMF drive, not named: the link-inertia misses of the recovery matrix's back-EMF form, on another simulator",
    ),
    (
        "samples2/joint_offset-2dof",
        "ambiguous on 2026-12-21 (0.0206 ± 0.0013 rad for 0.02, held back because every check is at the noise); it was right on 2026-12-20, before issues 19-20 merged",
    ),
];

/// How many folders with a truth.json the two sets hold (5 + 18 on
/// 2026-12-21): fewer means a set was not found whole.
const EXPECTED_FOLDERS: usize = 23;

/// Whether the shared sets must be present (`SPACEARM_REQUIRE_SHARED=1`).
fn in_ci() -> bool {
    std::env::var("SPACEARM_REQUIRE_SHARED").is_ok_and(|v| v == "1")
}

/// The shared folder: `SPACEARM_SHARED`, else `../shared` beside the repository.
fn shared() -> PathBuf {
    std::env::var_os("SPACEARM_SHARED").map_or_else(|| repo("../shared"), PathBuf::from)
}

/// "samples2/joint_viscous-2dof": the set and the folder.
fn label(d: &Path) -> String {
    format!(
        "{}/{}",
        d.parent()
            .and_then(|p| p.file_name())
            .unwrap_or_default()
            .to_string_lossy(),
        d.file_name().unwrap_or_default().to_string_lossy()
    )
}

#[test]
fn every_independent_folder_is_diagnosed_right() {
    let shared = shared();
    let roots = [shared.join("samples"), shared.join("samples2")];
    if let Some(r) = roots.iter().find(|r| !r.is_dir()) {
        let msg = format!(
            "\n*** independent_samples: {} not found: the independent simulators' folders were NOT diagnosed. \
             Put the shared sets beside the repository or set SPACEARM_SHARED=/path/to/shared. ***\n",
            r.display()
        );
        assert!(
            !in_ci(),
            "{msg}(SPACEARM_REQUIRE_SHARED=1: the shared sets are required)"
        );
        // Straight to stderr, past the test harness's capture, so that a
        // passing run still shows it.
        let _ = std::io::Write::write_all(&mut std::io::stderr(), msg.as_bytes());
        return;
    }
    let dirs: Vec<PathBuf> = roots.iter().flat_map(|r| folders(r)).collect();
    assert_eq!(
        dirs.len(),
        EXPECTED_FOLDERS,
        "folders with a truth.json in {} and {}",
        roots[0].display(),
        roots[1].display()
    );
    let t0 = std::time::Instant::now();
    let scored: Vec<Scored> = dirs.par_iter().map(|d| score(d, &diagnose(d))).collect();
    let mut t = String::from("| folder | outcome |\n|---|---|\n");
    let mut wrong = Vec::new();
    for (d, s) in dirs.iter().zip(&scored) {
        let name = label(d);
        let allowed = ALLOWED_TO_MISS.iter().find(|(f, _)| *f == name);
        let outcome = match (s.right, allowed) {
            (true, None) => "right".to_string(),
            (true, Some(_)) => "right (allowed to miss: take it off the list)".to_string(),
            (false, Some((_, why))) => format!("{}(allowed to miss: {why})", s.note),
            (false, None) => s.note.clone(),
        };
        if (!s.right && allowed.is_none()) || s.false_positive {
            wrong.push(format!("{name}: {}", s.note));
        }
        let _ = writeln!(t, "| {name} | {outcome} |");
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
    for (f, _) in ALLOWED_TO_MISS {
        assert!(
            dirs.iter().any(|d| label(d) == *f),
            "{f} is allowed to miss but is not among the folders"
        );
    }
    assert!(wrong.is_empty(), "wrong folders:\n{}\n\n{t}", wrong.join("\n"));
}
