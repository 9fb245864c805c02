//! Plausibility limits at the reading boundary (issue 13): absurd values
//! and gaps in time are errors naming the line, field and value; a column
//! map can change each bound; the bundled and independent recordings, with
//! their jitter and stalls, all stay within the defaults.

use spacearm::recording::{ColumnMap, ColumnMapError, RecordingError, parse_run, read_runs};
use std::path::{Path, PathBuf};

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// `n` valid Data.txt lines, 10 ms apart from t = 100 s.
fn lines(n: usize) -> Vec<String> {
    (0..n)
        .map(|i| {
            format!(
                "{}\t-126.3\t-169.2\t-0.19\t-0.55\t1.5e-06\t-1.3e-07\t0.0\t1.44\t1.64\t0.01\t0.02\t0.1\t-0.2",
                100.0 + 0.01 * i as f64
            )
        })
        .collect()
}

fn with_field(mut ls: Vec<String>, line: usize, field: usize, value: &str) -> String {
    let mut f: Vec<String> = ls[line - 1].split('\t').map(String::from).collect();
    f[field - 1] = value.to_string();
    ls[line - 1] = f.join("\t");
    ls.join("\n") + "\n"
}

fn parse(text: &str, map: &ColumnMap) -> Result<spacearm::recording::Recording, RecordingError> {
    parse_run(text.as_bytes(), Path::new("run.txt"), map)
}

/// The built-in layout with `extra` TOML appended to the `[[column]]` of
/// field `index` (or at the top for index 0).
fn map_with(index: usize, extra: &str) -> Result<ColumnMap, ColumnMapError> {
    let base = std::fs::read_to_string(repo("params/columns/data-txt.toml")).unwrap();
    let text = if index == 0 {
        format!("{base}\n{extra}\n")
    } else {
        base.replace(&format!("index = {index}\n"), &format!("index = {index}\n{extra}\n"))
    };
    ColumnMap::from_toml_str(&text, Path::new("map.toml"))
}

#[test]
fn absurd_values_are_errors_naming_line_field_value_and_bound() {
    let m = ColumnMap::data_txt();
    for (field, value, says) in [
        (
            13,
            "1e12",
            "line 7, field 13 (current of joint 1): 1e12 A: expected |current| ≤ 50 A",
        ),
        (
            6,
            "1e308",
            "line 7, field 6 (accel_x): 1e308 g: expected |accel_x| ≤ 16 g",
        ),
        (7, "-17", "line 7, field 7 (accel_y): -17 g: expected |accel_y| ≤ 16 g"),
        (
            2,
            "20000",
            "line 7, field 2 (base_x): 20000 mm: expected |base_x| ≤ 10000 mm",
        ),
        (
            5,
            "2500",
            "line 7, field 5 (gyro_rate): 2500 deg/s: expected |gyro_rate| ≤ 2000 deg/s",
        ),
        (
            8,
            "50",
            "line 7, field 8 (thrust): 50 lbf: expected |thrust| ≤ 22.4809 lbf",
        ),
        (
            10,
            "1e4",
            "line 7, field 10 (joint_angle of joint 2): 1e4 rad: expected |joint_angle| ≤ 100 rad",
        ),
    ] {
        let e = parse(&with_field(lines(120), 7, field, value), &m).unwrap_err();
        assert!(matches!(e, RecordingError::OutOfRange { .. }), "{e:?}");
        let msg = e.to_string();
        assert!(msg.contains(says), "{msg}");
        assert_eq!(e.line(), Some(7));
    }
}

#[test]
fn values_at_the_edge_of_physics_are_accepted() {
    let m = ColumnMap::data_txt();
    for (field, value) in [(13, "0.9"), (13, "-49.9"), (6, "15.9"), (5, "1999"), (8, "0.086")] {
        assert!(
            parse(&with_field(lines(120), 7, field, value), &m).is_ok(),
            "{field} = {value}"
        );
    }
}

#[test]
fn a_column_map_sets_its_own_bounds() {
    let text = with_field(lines(120), 7, 13, "120");
    assert!(parse(&text, &ColumnMap::data_txt()).is_err());
    let m = map_with(13, "limit = 200").unwrap();
    assert!(parse(&text, &m).is_ok());
    let m = map_with(13, "limit = 100").unwrap();
    let msg = parse(&text, &m).unwrap_err().to_string();
    assert!(
        msg.contains("expected |current| ≤ 100 A") && msg.contains("the column map's `limit`"),
        "{msg}"
    );
    let off = map_with(6, "limit = inf").unwrap();
    assert!(parse(&with_field(lines(120), 7, 6, "1e6"), &off).is_ok());
    // Still not a value that overflows once in SI units.
    let e = parse(&with_field(lines(120), 7, 6, "1e308"), &off)
        .unwrap_err()
        .to_string();
    assert!(e.contains("stays a finite number"), "{e}");
}

#[test]
fn bad_limits_in_a_column_map_name_the_key() {
    for (index, extra, key) in [
        (13, "limit = -1", "column[12].limit"),
        (13, "limit = 0", "column[12].limit"),
        (1, "limit = 5", "column[0].limit"),
        (0, "[limits]\nmax_step_s = 0", "limits.max_step_s"),
        (0, "[limits]\nmax_step_ratio = 0.5", "limits.max_step_ratio"),
    ] {
        let e = map_with(index, extra).unwrap_err().to_string();
        assert!(e.contains("map.toml") && e.contains(key), "{extra}: {e}");
    }
    let e = map_with(0, "[limits]\nmax_gap = 3").unwrap_err().to_string();
    assert!(e.contains("max_gap"), "{e}");
}

#[test]
fn a_1000_s_jump_is_an_error_and_a_60_ms_stall_is_not() {
    let m = ColumnMap::data_txt();
    let stall = |ls: &mut Vec<String>, from: usize, dt: f64| {
        for l in ls.iter_mut().skip(from - 1) {
            let (t, rest) = l.split_once('\t').unwrap();
            *l = format!("{}\t{rest}", t.parse::<f64>().unwrap() + dt);
        }
    };
    let mut ls = lines(300);
    stall(&mut ls, 150, 0.05); // one step of 60 ms
    stall(&mut ls, 250, 0.05);
    assert!(parse(&(ls.join("\n") + "\n"), &m).is_ok());
    stall(&mut ls, 200, 1000.0);
    let e = parse(&(ls.join("\n") + "\n"), &m).unwrap_err();
    assert!(matches!(e, RecordingError::TimeGap { line: 200, .. }), "{e:?}");
    let msg = e.to_string();
    let stamp = |l: usize| ls[l - 1].split('\t').next().unwrap().to_string();
    assert!(
        msg.contains(&format!(
            "line 200: the time stamp jumps from {} s (line 199) to {} s",
            stamp(199),
            stamp(200)
        )),
        "{msg}"
    );
    // A map that allows it.
    let lax = map_with(0, "[limits]\nmax_step_s = inf\nmax_step_ratio = inf").unwrap();
    assert!(parse(&(ls.join("\n") + "\n"), &lax).is_ok());
    // Header lines count in the line number.
    let base = std::fs::read_to_string(repo("params/columns/data-txt.toml")).unwrap();
    let header = ColumnMap::from_toml_str(
        &base.replace("header_lines = 0", "header_lines = 2"),
        Path::new("m.toml"),
    )
    .unwrap();
    let text = format!("t\tx\nunits\n{}\n", ls.join("\n"));
    let e = parse(&text, &header).unwrap_err();
    assert!(
        matches!(
            e,
            RecordingError::TimeGap {
                line: 202,
                previous_line: 201,
                ..
            }
        ),
        "{e:?}"
    );
}

/// Every recording the repository holds (the bundled data, its clean
/// twins, the independent simulator's samples) is within the defaults.
#[test]
fn every_bundled_and_independent_recording_is_plausible() {
    let mut folders = Vec::new();
    for root in ["data", "data/clean", "tests/fixtures/independent-samples"] {
        for e in std::fs::read_dir(repo(root)).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir()
                && std::fs::read_dir(&p)
                    .unwrap()
                    .any(|f| f.unwrap().path().extension().is_some_and(|x| x == "txt"))
            {
                folders.push(p);
            }
        }
    }
    assert!(folders.len() >= 10, "{folders:?}");
    for f in folders {
        let runs = read_runs(&f, &ColumnMap::data_txt()).unwrap();
        assert!(runs.all_ok(), "{}: {:?}", f.display(), runs.failures);
    }
}
