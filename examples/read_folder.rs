//! Time the reader on a folder of runs with a column map:
//!
//! ```sh
//! cargo run --release --example read_folder -- "/path/to/Saved Data" params/columns/spot-red.toml 5
//! ```
//!
//! Lists the folder by the map's `[runs]` rule, reads every run (in
//! parallel, as the commands do) `REPS` times and prints the wall time of
//! each pass, the bytes, the runs read and those that cannot be used.

use std::path::Path;

use spacearm::recording::{ColumnMap, list_runs_for, read_runs};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (Some(dir), Some(map)) = (args.get(1), args.get(2)) else {
        eprintln!("usage: read_folder DIR COLUMN_MAP [REPS]");
        std::process::exit(2);
    };
    let reps: usize = args.get(3).map_or(5, |s| s.parse().expect("REPS is a number"));
    let map = ColumnMap::load(Path::new(map)).unwrap_or_else(|e| panic!("{e}"));
    let dir = Path::new(dir);
    let paths = list_runs_for(dir, &map).unwrap_or_else(|e| panic!("{e}"));
    let bytes: u64 = paths
        .iter()
        .filter_map(|p| std::fs::metadata(p).ok())
        .map(|m| m.len())
        .sum();
    for _ in 0..reps {
        let t0 = std::time::Instant::now();
        let runs = read_runs(dir, &map).unwrap_or_else(|e| panic!("{e}"));
        let dt = t0.elapsed();
        let lines: usize = runs.runs.iter().map(|r| r.len()).sum();
        println!(
            "{} files, {:.1} MB: {} runs read ({} lines kept), {} cannot be used, in {:.1} ms",
            paths.len(),
            bytes as f64 / 1e6,
            runs.runs.len(),
            lines,
            runs.failures.len(),
            dt.as_secs_f64() * 1e3
        );
    }
}
