//! The sample recordings of the independent simulator (`../shared/samples`,
//! copied to tests/fixtures/independent-samples)
//! read with the built-in `Data.txt` map, checked against the raw text.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use spacearm::recording::{
    COMMAND_LINE, ColumnMap, Recording, format_data_txt, list_runs, parse_run, read_run, read_runs,
};

const G: f64 = 9.80665;
const LBF: f64 = 4.4482216;

/// The samples folder (always there: a copy is kept in tests/fixtures).
fn samples() -> Option<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/independent-samples");
    assert!(dir.is_dir(), "{} is missing", dir.display());
    Some(dir)
}

/// Every `*/run*.txt` of the samples folder, sorted.
fn sample_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for sub in std::fs::read_dir(dir).unwrap() {
        let sub = sub.unwrap().path();
        if !sub.is_dir() {
            continue;
        }
        for f in std::fs::read_dir(&sub).unwrap() {
            let f = f.unwrap().path();
            let name = f.file_name().unwrap().to_string_lossy().to_string();
            if name.starts_with("run") && name.ends_with(".txt") {
                out.push(f);
            }
        }
    }
    out.sort();
    out
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    if a.is_nan() || b.is_nan() {
        return a.is_nan() && b.is_nan();
    }
    (a - b).abs() <= rel * a.abs().max(b.abs())
}

/// An independent, naive reading of one `Data.txt` line straight from the
/// conventions' table: the 14 values converted to SI and link 0.
fn reference(line: &str) -> [f64; 14] {
    let f: Vec<f64> = line.split('\t').map(|s| s.trim().parse::<f64>().unwrap()).collect();
    assert_eq!(f.len(), 14, "{line}");
    [
        f[0],
        f[1] / 1000.0,
        f[2] / 1000.0,
        f[3],
        -f[4] * PI / 180.0,
        f[5] * G,
        -f[6] * G,
        f[7] * LBF,
        f[8],
        f[9],
        f[10],
        f[11],
        f[12],
        f[13],
    ]
}

fn row(r: &Recording, i: usize) -> [f64; 14] {
    [
        r.t[i],
        r.base_x[i],
        r.base_y[i],
        r.theta[i],
        r.gyro_rate[i],
        r.accel_x[i],
        r.accel_y[i],
        r.thrust[i],
        r.q[0][i],
        r.q[1][i],
        r.q_rate_reported[0][i],
        r.q_rate_reported[1][i],
        r.current[0][i],
        r.current[1][i],
    ]
}

#[test]
fn every_sample_run_reads_and_matches_an_independent_reading_of_its_text() {
    let Some(dir) = samples() else { return };
    let files = sample_files(&dir);
    assert!(files.len() >= 16, "expected the 16 sample runs, found {}", files.len());
    for path in &files {
        let rec = read_run(path, &ColumnMap::data_txt()).unwrap_or_else(|e| panic!("{e}"));
        assert!(rec.channels_consistent(), "{}", path.display());
        assert_eq!(rec.n_joints(), 2);
        let text = std::fs::read_to_string(path).unwrap();
        let text_lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
        assert_eq!(rec.len(), text_lines.len(), "{}", path.display());
        for (i, l) in text_lines.iter().enumerate() {
            let want = reference(l);
            let got = row(&rec, i);
            for k in 0..14 {
                assert!(
                    close(got[k], want[k], 1e-15),
                    "{} line {} field {}: {} vs {}",
                    path.display(),
                    i + 1,
                    k + 1,
                    got[k],
                    want[k]
                );
            }
        }
        let t = rec.realigned_time();
        assert_eq!(t[COMMAND_LINE], 0.0, "{}", path.display());
        assert!(t[COMMAND_LINE - 1] < 0.0 && t[COMMAND_LINE + 1] > 0.0);
    }
}

#[test]
fn noisefree_2dof_run01_line1_converted_by_hand() {
    let Some(dir) = samples() else { return };
    let rec = read_run(&dir.join("noisefree-2dof/run01.txt"), &ColumnMap::data_txt()).unwrap();
    // 1227.484844583225	-126.34566182438145	-169.19507275902384	-0.19577355256804918
    // -0.5507628692859246	1.5570406605436247e-06	-1.389762974009218e-07	0.0
    // 1.4402527623338763	1.643504495340649	0.0	0.0	0.0	0.0
    assert_eq!(rec.t[0], 1227.484844583225);
    assert!(close(rec.base_x[0], -0.12634566182438145, 1e-15), "{}", rec.base_x[0]);
    assert!(close(rec.base_y[0], -0.16919507275902384, 1e-15), "{}", rec.base_y[0]);
    assert_eq!(rec.theta[0], -0.19577355256804918);
    // The gyro measures about IMU z (into the floor): θ̇ = −(−0.55…°/s).
    assert!(rec.gyro_rate[0] > 0.0);
    assert!(
        close(rec.gyro_rate[0], 0.5507628692859246 * PI / 180.0, 1e-15),
        "{}",
        rec.gyro_rate[0]
    );
    assert!(close(rec.accel_x[0], 1.5570406605436247e-06 * G, 1e-15));
    // IMU y = −link 0 y: the sign flips.
    assert!(rec.accel_y[0] > 0.0);
    assert!(
        close(rec.accel_y[0], 1.389762974009218e-07 * G, 1e-15),
        "{}",
        rec.accel_y[0]
    );
    assert_eq!(rec.thrust[0], 0.0);
    assert_eq!(rec.q[0][0], 1.4402527623338763);
    assert_eq!(rec.q[1][0], 1.643504495340649);
    assert_eq!(rec.vision_dropouts(), 0, "the noise-free runs have no dropouts");
}

#[test]
fn clean_2dof_run01_has_14_vision_dropouts() {
    let Some(dir) = samples() else { return };
    let rec = read_run(&dir.join("clean-2dof/run01.txt"), &ColumnMap::data_txt()).unwrap();
    assert_eq!(rec.vision_dropouts(), 14);
    // Lines 21–25 are dropouts (0-based 20–24), line 20 is not.
    assert!(rec.vision_ok(19));
    assert!((20..25).all(|i| !rec.vision_ok(i)));
    assert!(rec.base_x[20].is_nan() && rec.base_y[20].is_nan() && rec.theta[20].is_nan());
    // The other channels are still there during a dropout.
    assert!(rec.gyro_rate[20].is_finite() && rec.q[0][20].is_finite());
}

#[test]
fn thruster_runs_fire_0383_newtons() {
    let Some(dir) = samples() else { return };
    let rec = read_run(&dir.join("clean-thruster/run01.txt"), &ColumnMap::data_txt()).unwrap();
    assert!(
        rec.thrust.iter().all(|&f| (f - 0.383).abs() < 1e-6),
        "{:?}",
        &rec.thrust[..3]
    );
}

#[test]
fn sample_folders_list_and_read_in_parallel_without_failures() {
    let Some(dir) = samples() else { return };
    let runs = list_runs(&dir.join("viscous-2dof")).unwrap();
    let names: Vec<_> = runs
        .iter()
        .map(|p| p.file_name().unwrap().to_str().unwrap().to_string())
        .collect();
    assert_eq!(names, ["run01.txt", "run02.txt", "run03.txt", "run04.txt", "run05.txt"]);
    let got = read_runs(&dir.join("viscous-2dof"), &ColumnMap::data_txt()).unwrap();
    assert!(got.failures.is_empty(), "{:?}", got.failures);
    assert_eq!(got.runs.len(), 5);
    assert_eq!(got.runs[2].source, dir.join("viscous-2dof/run03.txt"));
}

#[test]
fn sample_runs_round_trip_through_the_writer() {
    let Some(dir) = samples() else { return };
    for path in sample_files(&dir) {
        let rec = read_run(&path, &ColumnMap::data_txt()).unwrap();
        let text = format_data_txt(&rec).unwrap();
        let back = parse_run(text.as_bytes(), &path, &ColumnMap::data_txt()).unwrap();
        for i in 0..rec.len() {
            let (a, b) = (row(&rec, i), row(&back, i));
            for k in 0..14 {
                assert!(
                    close(a[k], b[k], 1e-12),
                    "{} line {}: {} vs {}",
                    path.display(),
                    i + 1,
                    a[k],
                    b[k]
                );
            }
        }
    }
}

#[test]
fn reading_all_samples_is_fast() {
    let Some(dir) = samples() else { return };
    let files = sample_files(&dir);
    let bytes: Vec<Vec<u8>> = files.iter().map(|p| std::fs::read(p).unwrap()).collect();
    let map = ColumnMap::data_txt();
    let start = std::time::Instant::now();
    let reps = 5;
    for _ in 0..reps {
        for (b, p) in bytes.iter().zip(&files) {
            parse_run(b, p, &map).unwrap();
        }
    }
    let per_run = start.elapsed().as_secs_f64() / (reps * files.len()) as f64;
    eprintln!("parse_run: {:.1} µs per 433-line run", per_run * 1e6);
    // Generous bound (a debug build on a loaded machine): 30 runs well under a second.
    assert!(per_run < 0.02, "{per_run} s per run");
}
