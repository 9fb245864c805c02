//! How close the recordings of folders come to the glitch checks' bounds
//! (`spacearm::recording::glitch`):
//!
//! ```sh
//! cargo run --release --example glitch_scan -- data/1dof data/2dof data/thruster data/clean/*
//! cargo run --release --example glitch_scan -- ../shared/samples/* ../shared/samples2/*
//! cargo run --release --example glitch_scan -- --params params/spot/red.toml \
//!     --columns params/columns/spot-red.toml ../shared/spot/logs
//! ```
//!
//! Per folder and channel: the largest excursion over its bound among the
//! runs (1 is the bound: above it a line is a glitch), the run and line
//! where it is; then the glitches the checks take out and the runs they
//! refuse. Each folder is read as the commands read it (its
//! `experiment.toml`, else the experiment inferred from its runs).

use std::path::{Path, PathBuf};

use spacearm::recording::{ExperimentOverrides, list_runs_for, read_run_in, resolve};

fn main() {
    let mut args = std::env::args().skip(1);
    let mut overrides = ExperimentOverrides::default();
    let mut dirs: Vec<PathBuf> = Vec::new();
    while let Some(a) = args.next() {
        match a.as_str() {
            "--params" => overrides.params = args.next().map(PathBuf::from),
            "--columns" => overrides.columns = args.next().map(PathBuf::from),
            _ => dirs.push(PathBuf::from(a)),
        }
    }
    if dirs.is_empty() {
        eprintln!("usage: glitch_scan [--params FILE] [--columns FILE] DIR...");
        std::process::exit(2);
    }
    let default_params = spacearm::bundled::path("params/abv.toml");
    let mut total_flagged = 0;
    for dir in &dirs {
        scan(dir, &overrides, &default_params, &mut total_flagged);
    }
    println!("glitches in all: {total_flagged}");
}

fn scan(dir: &Path, overrides: &ExperimentOverrides, default_params: &Path, total: &mut usize) {
    let experiment = match resolve(dir, overrides, default_params) {
        Ok(e) => e,
        Err(e) => {
            println!("{}: {e}", dir.display());
            return;
        }
    };
    let params = match experiment.load_params(dir) {
        Ok(p) => p,
        Err(e) => {
            println!("{}: {e}", dir.display());
            return;
        }
    };
    let Ok(paths) = list_runs_for(dir, &experiment.columns) else {
        println!("{}: no runs", dir.display());
        return;
    };
    let mut worst: Vec<(String, f64, String, usize)> = Vec::new();
    let mut runs = 0;
    let mut found = Vec::new();
    let mut refused = Vec::new();
    for p in &paths {
        let Ok(rec) = read_run_in(dir, p, &experiment.columns) else {
            continue;
        };
        let Ok((model, _)) = spacearm::analysis::run_model(&params, &experiment, &rec) else {
            continue;
        };
        runs += 1;
        for (ch, r, line) in spacearm::recording::glitch::headroom(&rec, &model, &params, &experiment.columns) {
            match worst.iter_mut().find(|w| w.0 == ch) {
                Some(w) if w.1 >= r => {}
                Some(w) => *w = (ch, r, rec.name.clone(), line),
                None => worst.push((ch, r, rec.name.clone(), line)),
            }
        }
        let mut fixed = rec.clone();
        match spacearm::analysis::run_model_repaired(&params, &experiment, &mut fixed) {
            Ok(_) => found.extend(fixed.glitches.iter().map(|g| g.describe())),
            Err(e) => refused.push(e),
        }
    }
    println!("{} ({runs} runs):", dir.display());
    for (ch, r, run, line) in &worst {
        println!("  {ch:<9} {r:>7.3} of its bound  ({run}, line {line})");
    }
    for g in &found {
        println!("  glitch: {g}");
    }
    for e in &refused {
        println!("  refused: {e}");
    }
    *total += found.len() + refused.len();
}
