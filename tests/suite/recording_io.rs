//! Recording reader and writer, column maps, folders of runs and experiment
//! descriptions, on small fixtures written here.

use std::path::{Path, PathBuf};

use spacearm::recording::{
    ColumnMap, ColumnMapError, Experiment, ExperimentError, ExperimentKind, ExperimentOverrides, FolderError,
    LockAngle, LockSpec, Recording, RecordingError, format_data_txt, format_run, list_runs, parse_run, read_run,
    read_runs, resolve, write_run,
};

const G: f64 = 9.80665;
const LBF: f64 = 4.4482216;
const DEG: f64 = std::f64::consts::PI / 180.0;

fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn data_txt_file() -> PathBuf {
    manifest().join("params/columns/data-txt.toml")
}

fn example_csv_file() -> PathBuf {
    manifest().join("params/columns/example-csv.toml")
}

// ------------------------------------------------------------------ fixtures

/// A synthetic 2-joint recording in SI with dropouts at samples 5, 6 and 50.
fn synthetic(n: usize, joints: usize) -> Recording {
    let mut r = Recording::with_capacity(PathBuf::from("synthetic.txt"), joints, n);
    for i in 0..n {
        let x = i as f64;
        r.t.push(1000.0 + 0.01 * x + 0.001 * (0.7 * x).sin());
        let dropout = [5, 6, 50].contains(&i);
        r.base_x.push(if dropout { f64::NAN } else { -0.1234567 + 1e-4 * x });
        r.base_y.push(if dropout {
            f64::NAN
        } else {
            0.3 - 2e-4 * (0.1 * x).cos()
        });
        r.theta.push(if dropout { f64::NAN } else { 0.01 * x - 0.5 });
        r.gyro_rate.push(0.2 * (0.05 * x).sin() + 1e-9);
        r.accel_x.push(0.03 * (0.3 * x).cos());
        r.accel_y.push(-0.02 * (0.2 * x).sin() - 3e-7);
        r.thrust.push(if i % 7 == 0 { 0.383 } else { 0.0 });
        for j in 0..joints {
            let jf = j as f64 + 1.0;
            r.q[j].push(1.5 * (0.01 * x * jf).cos());
            r.q_rate_reported[j].push(if joints == 2 {
                -0.015 * jf * (0.01 * x).sin()
            } else {
                0.0
            });
            r.current[j].push(0.9 * (0.02 * x + jf).sin());
        }
    }
    r
}

/// One `Data.txt` line with time `t` (s) and otherwise fixed plausible values.
fn line(t: f64) -> String {
    format!("{t}\t-126.3\t-169.2\t-0.19\t-0.55\t1.5e-06\t-1.3e-07\t0.0\t1.44\t1.64\t0.01\t0.02\t0.1\t-0.2")
}

/// `n` valid `Data.txt` lines, 10 ms apart, as separate strings (no line end).
fn lines(n: usize) -> Vec<String> {
    (0..n).map(|i| line(100.0 + 0.01 * i as f64)).collect()
}

fn join(ls: &[String]) -> String {
    let mut s = ls.join("\n");
    s.push('\n');
    s
}

/// Replace field `field` (1-based) of a tab-separated line.
fn set_field(l: &str, field: usize, value: &str) -> String {
    let mut f: Vec<&str> = l.split('\t').collect();
    f[field - 1] = value;
    f.join("\t")
}

fn parse(text: &str) -> Result<Recording, RecordingError> {
    parse_run(text.as_bytes(), Path::new("fixture.txt"), &ColumnMap::data_txt())
}

/// Parse 120 valid lines after `edit` changed them.
fn parse_edited(edit: impl FnOnce(&mut Vec<String>)) -> Result<Recording, RecordingError> {
    let mut ls = lines(120);
    edit(&mut ls);
    parse(&join(&ls))
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    if a.is_nan() || b.is_nan() {
        return a.is_nan() && b.is_nan();
    }
    (a - b).abs() <= rel * a.abs().max(b.abs())
}

fn assert_channels_close(a: &Recording, b: &Recording, rel: f64) {
    assert_eq!(a.len(), b.len());
    assert_eq!(a.n_joints(), b.n_joints());
    let pairs: Vec<(&str, &Vec<f64>, &Vec<f64>)> = vec![
        ("t", &a.t, &b.t),
        ("base_x", &a.base_x, &b.base_x),
        ("base_y", &a.base_y, &b.base_y),
        ("theta", &a.theta, &b.theta),
        ("gyro_rate", &a.gyro_rate, &b.gyro_rate),
        ("accel_x", &a.accel_x, &b.accel_x),
        ("accel_y", &a.accel_y, &b.accel_y),
        ("thrust", &a.thrust, &b.thrust),
    ];
    let mut all = pairs;
    for j in 0..a.n_joints() {
        all.push(("q", &a.q[j], &b.q[j]));
        all.push(("q_rate_reported", &a.q_rate_reported[j], &b.q_rate_reported[j]));
        all.push(("current", &a.current[j], &b.current[j]));
    }
    for (name, x, y) in all {
        assert_eq!(x.len(), y.len(), "{name}");
        for (i, (u, v)) in x.iter().zip(y).enumerate() {
            assert!(close(*u, *v, rel), "{name}[{i}]: {u} vs {v}");
        }
    }
}

// ------------------------------------------------------------------ writer → reader

#[test]
fn write_then_read_gives_back_the_recording_with_its_dropouts() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run01.txt");
    let rec = synthetic(150, 2);
    write_run(&path, &rec).unwrap();
    let back = read_run(&path, &ColumnMap::data_txt()).unwrap();
    assert_eq!(back.source, path);
    assert_channels_close(&rec, &back, 1e-12);
    assert_eq!(back.vision_dropouts(), 3);
    assert!(!back.vision_ok(5) && !back.vision_ok(6) && !back.vision_ok(50) && back.vision_ok(7));
    // No temporary file left behind.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn writer_uses_the_data_txt_units_signs_and_layout() {
    let mut rec = synthetic(101, 2);
    rec.base_x[0] = 0.5;
    rec.gyro_rate[0] = DEG;
    rec.accel_y[0] = G;
    rec.thrust[0] = LBF;
    let text = format_data_txt(&rec).unwrap();
    assert!(text.ends_with('\n') && !text.contains('\r'));
    assert_eq!(text.lines().count(), 101);
    let first: Vec<&str> = text.lines().next().unwrap().split('\t').collect();
    assert_eq!(first.len(), 14);
    assert_eq!(first[1], "500");
    assert_eq!(first[4].parse::<f64>().unwrap(), -1.0);
    assert_eq!(first[6].parse::<f64>().unwrap(), -1.0);
    assert_eq!(first[7].parse::<f64>().unwrap(), 1.0);
    let dropout: Vec<&str> = text.lines().nth(5).unwrap().split('\t').collect();
    assert_eq!(&dropout[1..4], &["NaN", "NaN", "NaN"]);
}

#[test]
fn writer_refuses_a_recording_without_two_joints() {
    assert!(format_data_txt(&synthetic(101, 3)).is_err());
}

// ------------------------------------------------------------------ bad input, one variant each

#[test]
fn unreadable_file_is_io_error_naming_the_file() {
    let e = read_run(Path::new("/nonexistent/run99.txt"), &ColumnMap::data_txt()).unwrap_err();
    assert!(matches!(e, RecordingError::Io { .. }), "{e:?}");
    assert!(e.to_string().contains("/nonexistent/run99.txt"), "{e}");
}

#[test]
fn file_without_data_lines_is_empty() {
    for text in ["", "\n", "\n\r\n  \n"] {
        let e = parse(text).unwrap_err();
        assert!(matches!(e, RecordingError::Empty { .. }), "{text:?}: {e:?}");
        assert!(e.to_string().contains("fixture.txt"), "{e}");
    }
}

#[test]
fn missing_field_is_field_count_with_line_numbers() {
    let e = parse_edited(|ls| {
        ls[4] = ls[4].rsplit_once('\t').unwrap().0.to_string();
    })
    .unwrap_err();
    assert!(
        matches!(
            e,
            RecordingError::FieldCount {
                line: 5,
                expected: 14,
                found: 13,
                ..
            }
        ),
        "{e:?}"
    );
    let msg = e.to_string();
    assert!(
        msg.contains("fixture.txt") && msg.contains("line 5") && msg.contains("14") && msg.contains("13"),
        "{msg}"
    );
}

#[test]
fn extra_field_is_field_count() {
    let e = parse_edited(|ls| ls[9].push_str("\t1.0")).unwrap_err();
    assert!(
        matches!(
            e,
            RecordingError::FieldCount {
                line: 10,
                expected: 14,
                found: 15,
                ..
            }
        ),
        "{e:?}"
    );
}

#[test]
fn blank_line_inside_the_data_is_field_count_zero() {
    let e = parse_edited(|ls| ls.insert(30, String::new())).unwrap_err();
    assert!(
        matches!(e, RecordingError::FieldCount { line: 31, found: 0, .. }),
        "{e:?}"
    );
}

#[test]
fn text_in_a_field_is_not_numeric_with_line_field_and_value() {
    let e = parse_edited(|ls| ls[6] = set_field(&ls[6], 6, "1.5e-6x")).unwrap_err();
    match &e {
        RecordingError::NotNumeric { line, field, value, .. } => {
            assert_eq!((*line, *field, value.as_str()), (7, 6, "1.5e-6x"));
        }
        other => panic!("{other:?}"),
    }
    let msg = e.to_string();
    assert!(
        msg.contains("line 7") && msg.contains("field 6") && msg.contains("1.5e-6x"),
        "{msg}"
    );
}

#[test]
fn double_tab_is_an_empty_field_and_not_numeric() {
    // Exactly one tab between fields: two tabs in a row make an empty field
    // (here field 3, with the count kept at 14 by dropping its value).
    let e = parse_edited(|ls| {
        let mut f: Vec<String> = ls[2].split('\t').map(String::from).collect();
        f[2] = String::new();
        ls[2] = f.join("\t");
    })
    .unwrap_err();
    assert!(
        matches!(e, RecordingError::NotNumeric { line: 3, field: 3, ref value, .. } if value.is_empty()),
        "{e:?}"
    );
}

#[test]
fn nan_outside_the_vision_fields_is_unexpected_nan() {
    for field in [1, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14] {
        let e = parse_edited(|ls| ls[7] = set_field(&ls[7], field, "NaN")).unwrap_err();
        assert!(
            matches!(e, RecordingError::UnexpectedNan { line: 8, field: f, .. } if f == field),
            "field {field}: {e:?}"
        );
        assert!(e.to_string().contains(&format!("field {field}")), "{e}");
    }
}

#[test]
fn infinity_anywhere_is_unexpected_nan() {
    for (field, value) in [(9, "inf"), (2, "-infinity"), (1, "+inf")] {
        let e = parse_edited(|ls| ls[11] = set_field(&ls[11], field, value)).unwrap_err();
        assert!(
            matches!(e, RecordingError::UnexpectedNan { line: 12, field: f, .. } if f == field),
            "{value}: {e:?}"
        );
    }
}

#[test]
fn partial_dropout_is_refused() {
    let e = parse_edited(|ls| {
        ls[8] = set_field(&set_field(&ls[8], 2, "NaN"), 3, "NaN");
    })
    .unwrap_err();
    assert!(matches!(e, RecordingError::PartialDropout { line: 9, .. }), "{e:?}");
    assert!(e.to_string().contains("line 9"), "{e}");
}

#[test]
fn full_dropout_is_accepted() {
    let rec = parse_edited(|ls| {
        ls[8] = set_field(&set_field(&set_field(&ls[8], 2, "NaN"), 3, "NaN"), 4, "NaN");
    })
    .unwrap();
    assert!(!rec.vision_ok(8) && rec.vision_ok(7));
    assert_eq!(rec.vision_dropouts(), 1);
}

#[test]
fn time_going_back_is_time_not_increasing() {
    let e = parse_edited(|ls| ls[9] = set_field(&ls[9], 1, "99.5")).unwrap_err();
    match e {
        RecordingError::TimeNotIncreasing {
            line, previous, value, ..
        } => {
            assert_eq!(line, 10);
            assert!((previous - 100.08).abs() < 1e-9, "{previous}");
            assert_eq!(value, 99.5);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn repeated_time_is_duplicate_time() {
    let e = parse_edited(|ls| ls[10] = ls[9].clone()).unwrap_err();
    assert!(matches!(e, RecordingError::DuplicateTime { line: 11, .. }), "{e:?}");
    assert!(e.to_string().contains("line 11"), "{e}");
}

#[test]
fn fewer_than_101_lines_is_too_short() {
    let e = parse(&join(&lines(100))).unwrap_err();
    assert!(
        matches!(
            e,
            RecordingError::TooShort {
                lines: 100,
                needed: 101,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(parse(&join(&lines(101))).is_ok());
}

// ------------------------------------------------------------------ tolerated variations

#[test]
fn crlf_trailing_white_space_and_trailing_blank_lines_are_accepted() {
    let ls = lines(120);
    let plain = parse(&join(&ls)).unwrap();
    let crlf: String = ls.iter().map(|l| format!("{l}\r\n")).collect();
    assert_eq!(parse(&crlf).unwrap(), plain);
    let trailing: String = ls
        .iter()
        .enumerate()
        .map(|(i, l)| format!("{l}{}\n", ["  ", "\t", " \t "][i % 3]))
        .collect();
    assert_eq!(parse(&trailing).unwrap(), plain);
    let blank_end = format!("{}\n\n  \r\n\n", join(&ls));
    assert_eq!(parse(&blank_end).unwrap(), plain);
    let no_final_newline = ls.join("\n");
    assert_eq!(parse(&no_final_newline).unwrap(), plain);
}

#[test]
fn header_lines_and_other_delimiters_via_a_column_map() {
    let base = std::fs::read_to_string(data_txt_file()).unwrap();
    let plain = parse(&join(&lines(110))).unwrap();
    for (delimiter, sep) in [("semicolon", ";"), ("comma", ","), ("whitespace", "   ")] {
        let map_text = base
            .replace("delimiter = \"tab\"", &format!("delimiter = \"{delimiter}\""))
            .replace("header_lines = 0", "header_lines = 2");
        let map = ColumnMap::from_toml_str(&map_text, Path::new("variant.toml")).unwrap();
        assert_eq!(map.header_lines(), 2);
        let body: Vec<String> = lines(110).iter().map(|l| l.replace('\t', sep)).collect();
        let text = format!("time;x;y;...\nrecorded 2012-03-04\n{}", join(&body));
        let rec = parse_run(text.as_bytes(), Path::new("fixture.txt"), &map).unwrap();
        assert_eq!(rec.t, plain.t, "{delimiter}");
        assert_eq!(rec.current, plain.current, "{delimiter}");
        // Line numbers count the header lines.
        let bad = text.replacen("1.44", "x", 1);
        let e = parse_run(bad.as_bytes(), Path::new("fixture.txt"), &map).unwrap_err();
        assert!(
            matches!(e, RecordingError::NotNumeric { line: 3, field: 9, .. }),
            "{delimiter}: {e:?}"
        );
    }
}

// ------------------------------------------------------------------ column map files

#[test]
fn data_txt_toml_equals_the_built_in_map() {
    let loaded = ColumnMap::load(&data_txt_file()).unwrap();
    assert_eq!(loaded, ColumnMap::data_txt());
}

#[test]
fn column_map_errors_name_the_file_and_key() {
    let base = std::fs::read_to_string(data_txt_file()).unwrap();
    let bad_unit = base.replacen("unit = \"rad\"", "unit = \"furlong\"", 1);
    let e = ColumnMap::from_toml_str(&bad_unit, Path::new("lab.toml")).unwrap_err();
    assert!(matches!(e, ColumnMapError::Invalid { .. }), "{e:?}");
    let msg = e.to_string();
    assert!(
        msg.contains("lab.toml")
            && msg.contains("column[3].unit")
            && msg.contains("furlong")
            && msg.contains("rad, deg"),
        "{msg}"
    );
    let unknown = base.replacen("joints = 2", "joints = 2\njoint_count = 2", 1);
    let e = ColumnMap::from_toml_str(&unknown, Path::new("lab.toml")).unwrap_err();
    assert!(matches!(e, ColumnMapError::Syntax { .. }), "{e:?}");
    assert!(e.to_string().contains("joint_count"), "{e}");
    let e = ColumnMap::load(Path::new("/nonexistent/map.toml")).unwrap_err();
    assert!(matches!(e, ColumnMapError::Io { .. }) && e.to_string().contains("/nonexistent/map.toml"));
}

/// One line of the example CSV logger (3 joints), raw values.
#[allow(clippy::too_many_arguments)]
fn csv_line(
    t_ms: f64,
    frame: usize,
    pose: Option<[f64; 3]>,
    gyro_dps: f64,
    a_mg: [f64; 2],
    thrust_n: f64,
    q_deg: [f64; 3],
    i_ma: [f64; 3],
) -> String {
    let pose = match pose {
        Some(p) => format!("{},{},{}", p[0], p[1], p[2]),
        None => "NA,NA,NA".into(),
    };
    format!(
        "{t_ms},{frame},{pose},{gyro_dps},{},{},{thrust_n},{},{},{},{},{},{},23.5",
        a_mg[0], a_mg[1], q_deg[0], q_deg[1], q_deg[2], i_ma[0], i_ma[1], i_ma[2]
    )
}

#[test]
fn example_csv_map_reads_a_three_joint_fixture() {
    let map = ColumnMap::load(&example_csv_file()).unwrap();
    assert_eq!(map.joints(), 3);
    assert_eq!(map.field_count(), 16);
    let mut text = String::from(
        "t_ms,frame,x_m,y_m,theta_deg,gyro_dps,ax_mg,ay_mg,thrust_N,q1_deg,q2_deg,q3_deg,i1_mA,i2_mA,i3_mA,temp_C\r\n",
    );
    for i in 0..130 {
        let pose = if i == 40 || i == 41 {
            None
        } else {
            Some([0.25, -0.5, 90.0])
        };
        let l = csv_line(
            5000.0 + 10.0 * i as f64,
            7 + i,
            pose,
            18.0,
            [100.0, -50.0],
            0.383,
            [45.0, -30.0, 10.0],
            [250.0, -900.0, 12.5],
        );
        text.push_str(&l);
        text.push_str("\r\n");
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("lab-run.csv");
    std::fs::write(&path, &text).unwrap();
    let rec = read_run(&path, &map).unwrap();
    assert_eq!(rec.len(), 130);
    assert_eq!(rec.n_joints(), 3);
    assert_eq!(rec.t[0], 5.0);
    assert!(close(rec.t[1], 5.01, 1e-15));
    assert_eq!(rec.base_x[0], 0.25);
    assert_eq!(rec.base_y[0], -0.5);
    assert!(close(rec.theta[0], std::f64::consts::FRAC_PI_2, 1e-15));
    assert!(close(rec.gyro_rate[0], 18.0 * DEG, 1e-15), "link0 frame: no flip");
    assert!(close(rec.accel_x[0], 0.1 * G, 1e-15), "IMU x = link 0 x: no flip");
    assert!(close(rec.accel_y[0], 0.05 * G, 1e-15), "IMU y = -link 0 y: flipped");
    assert_eq!(rec.thrust[0], 0.383);
    assert!(close(rec.q[0][0], 45.0 * DEG, 1e-15));
    assert!(close(rec.q[1][0], -30.0 * DEG, 1e-15));
    assert!(close(rec.q[2][0], -10.0 * DEG, 1e-15), "sign = -1 on joint 3");
    assert!(
        rec.q_rate_reported
            .iter()
            .all(|v| v.len() == 130 && v.iter().all(|&x| x == 0.0))
    );
    assert_eq!(rec.current[0][0], 0.25);
    assert_eq!(rec.current[1][0], -0.9);
    assert_eq!(rec.current[2][0], 0.0125);
    assert_eq!(rec.vision_dropouts(), 2);
    assert!(!rec.vision_ok(40) && !rec.vision_ok(41));

    // "NaN" is accepted besides the marker, and a partial "NA" is refused.
    let with_nan = text.replacen("NA,NA,NA", "NaN,NA,nan", 1);
    assert!(parse_run(with_nan.as_bytes(), &path, &map).is_ok());
    let partial = text.replacen("NA,NA,NA", "NA,1.0,NA", 1);
    let e = parse_run(partial.as_bytes(), &path, &map).unwrap_err();
    assert!(matches!(e, RecordingError::PartialDropout { line: 42, .. }), "{e:?}");
    // The marker is not accepted outside the vision fields.
    let na_current = text.replacen(",250,", ",NA,", 1);
    let e = parse_run(na_current.as_bytes(), &path, &map).unwrap_err();
    assert!(
        matches!(e, RecordingError::UnexpectedNan { line: 2, field: 13, .. }),
        "{e:?}"
    );
    // The ignored fields must exist.
    let short: String = text
        .lines()
        .map(|l| format!("{}\n", l.rsplit_once(',').unwrap().0))
        .collect();
    let e = parse_run(short.as_bytes(), &path, &map).unwrap_err();
    assert!(
        matches!(
            e,
            RecordingError::FieldCount {
                line: 2,
                expected: 16,
                found: 15,
                ..
            }
        ),
        "{e:?}"
    );
}

#[test]
fn example_csv_map_round_trips_through_the_generic_writer() {
    let map = ColumnMap::load(&example_csv_file()).unwrap();
    let rec = synthetic(120, 3);
    let text = format_run(&rec, &map).unwrap();
    assert!(
        text.lines()
            .nth(6)
            .unwrap()
            .starts_with(&format!("{},", rec.t[5] * 1000.0))
    );
    assert!(text.lines().nth(6).unwrap().contains(",NA,NA,NA,"));
    let back = parse_run(text.as_bytes(), Path::new("x.csv"), &map).unwrap();
    assert_channels_close(&rec, &back, 1e-12);
}

// ------------------------------------------------------------------ folders

fn touch(path: &Path, text: &str) {
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).unwrap();
    }
    std::fs::write(path, text).unwrap();
}

#[test]
fn list_runs_finds_txt_files_and_data_txt_folders_sorted() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let good = join(&lines(101));
    touch(&d.join("c.txt"), &good);
    touch(&d.join("a.txt"), &good);
    touch(&d.join("b_run/Data.txt"), &good);
    touch(&d.join("d_run/notes.txt"), "not a run folder");
    touch(&d.join("experiment.toml"), "experiment = \"2dof\"\n");
    touch(&d.join("truth.json"), "{}");
    touch(&d.join(".hidden.txt"), &good);
    touch(&d.join(".cache/Data.txt"), &good);
    touch(&d.join("README.md"), "readme");
    std::fs::create_dir_all(d.join("empty")).unwrap();
    let runs = list_runs(d).unwrap();
    assert_eq!(runs, vec![d.join("a.txt"), d.join("b_run/Data.txt"), d.join("c.txt")]);
}

#[test]
fn list_runs_of_empty_or_missing_folder_is_an_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    touch(&dir.path().join("experiment.toml"), "");
    let e = list_runs(dir.path()).unwrap_err();
    assert!(matches!(e, FolderError::NoRuns { .. }), "{e:?}");
    assert!(e.to_string().contains(&dir.path().display().to_string()), "{e}");
    let missing = dir.path().join("nope");
    let e = list_runs(&missing).unwrap_err();
    assert!(matches!(e, FolderError::NotFound { .. }), "{e:?}");
    assert!(e.to_string().contains("nope"), "{e}");
}

#[test]
fn read_runs_reports_a_broken_run_and_keeps_the_good_ones_in_order() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut ls = lines(105);
    for (k, name) in ["run01.txt", "run02.txt", "run04.txt"].iter().enumerate() {
        // Distinct first time stamps, to check the order (a step of about
        // two cycles to the second line: a gap of seconds would be an error).
        ls[0] = line(99.99 + 0.001 * k as f64);
        touch(&d.join(name), &join(&ls));
    }
    touch(&d.join("run03.txt"), &join(&lines(50)));
    let got = read_runs(d, &ColumnMap::data_txt()).unwrap();
    assert_eq!(got.runs.len(), 3);
    let names: Vec<_> = got
        .runs
        .iter()
        .map(|r| r.source.file_name().unwrap().to_str().unwrap().to_string())
        .collect();
    assert_eq!(names, ["run01.txt", "run02.txt", "run04.txt"]);
    assert_eq!(
        got.runs.iter().map(|r| r.t[0]).collect::<Vec<_>>(),
        [0.0, 1.0, 2.0].map(|k: f64| 99.99 + 0.001 * k)
    );
    assert_eq!(got.failures.len(), 1);
    assert_eq!(got.failures[0].0, d.join("run03.txt"));
    assert!(matches!(got.failures[0].1, RecordingError::TooShort { lines: 50, .. }));
    assert!(!got.all_ok());
}

// ------------------------------------------------------------------ experiments

fn exp_dir(toml: Option<&str>) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    if let Some(t) = toml {
        touch(&dir.path().join("experiment.toml"), t);
    }
    dir
}

fn resolve_in(dir: &Path, o: &ExperimentOverrides) -> Result<Experiment, ExperimentError> {
    resolve(dir, o, Path::new("params/abv.toml"))
}

#[test]
fn bare_folder_resolves_to_the_2dof_preset_with_the_default_params() {
    let dir = exp_dir(None);
    let e = resolve_in(dir.path(), &ExperimentOverrides::default()).unwrap();
    assert_eq!(e.kind, ExperimentKind::TwoDof);
    assert_eq!(e.params_path, PathBuf::from("params/abv.toml"));
    assert!(e.thrusters.is_empty() && e.locks.is_empty());
    assert_eq!(e.columns, ColumnMap::data_txt());
}

#[test]
fn presets_follow_the_conventions_experiments_table() {
    let one = resolve_in(exp_dir(Some("experiment = \"1dof\"\n")).path(), &Default::default()).unwrap();
    assert_eq!(one.kind, ExperimentKind::OneDof);
    assert_eq!(
        one.locks,
        vec![LockSpec {
            joint: 2,
            angle: LockAngle::Recorded,
            brace: Some("brace".into())
        }]
    );
    assert!(one.thrusters.is_empty());
    let thr = resolve_in(exp_dir(Some("experiment = \"thruster\"\n")).path(), &Default::default()).unwrap();
    assert_eq!(thr.thrusters, vec![3]);
    assert!(thr.locks.is_empty());
    let two = resolve_in(exp_dir(Some("experiment = \"2dof\"\n")).path(), &Default::default()).unwrap();
    assert!(two.thrusters.is_empty() && two.locks.is_empty());
    let custom = resolve_in(exp_dir(Some("experiment = \"custom\"\n")).path(), &Default::default()).unwrap();
    assert!(custom.thrusters.is_empty() && custom.locks.is_empty());
}

#[test]
fn file_keys_override_the_preset_and_paths_are_relative_to_the_file() {
    let dir = exp_dir(Some(
        "experiment = \"1dof\"\nparams = \"../vehicle.toml\"\nthrusters = [1, 2]\ncolumns = \"lab.toml\"\n\
         [[lock]]\njoint = 1\nangle = 0.25\n",
    ));
    let csv = std::fs::read_to_string(example_csv_file()).unwrap();
    touch(&dir.path().join("lab.toml"), &csv);
    let e = resolve_in(dir.path(), &Default::default()).unwrap();
    assert_eq!(e.kind, ExperimentKind::OneDof);
    assert_eq!(e.params_path, dir.path().join("../vehicle.toml"));
    assert_eq!(e.thrusters, vec![1, 2]);
    assert_eq!(
        e.locks,
        vec![LockSpec {
            joint: 1,
            angle: LockAngle::Fixed(0.25),
            brace: None
        }]
    );
    assert_eq!(e.columns.joints(), 3);
    // `lock = []` unlocks the preset's joint.
    let unlocked = resolve_in(
        exp_dir(Some("experiment = \"1dof\"\nlock = []\n")).path(),
        &Default::default(),
    )
    .unwrap();
    assert!(unlocked.locks.is_empty());
}

#[test]
fn flags_override_the_file() {
    let dir = exp_dir(Some("experiment = \"1dof\"\nparams = \"p.toml\"\nthrusters = [5]\n"));
    let o = ExperimentOverrides {
        experiment: Some(ExperimentKind::Thruster),
        params: Some(PathBuf::from("other.toml")),
        thrusters: None,
        columns: Some(data_txt_file()),
        locks: Some(vec![LockSpec {
            joint: 1,
            angle: LockAngle::Recorded,
            brace: None,
        }]),
    };
    let e = resolve_in(dir.path(), &o).unwrap();
    assert_eq!(e.kind, ExperimentKind::Thruster);
    assert_eq!(e.params_path, PathBuf::from("other.toml"));
    // A flag naming another experiment replaces the file's description of
    // its own (issue 13: a 1-DOF folder's `thrusters = []` and brace kept
    // under --experiment thruster gave a 1-DOF analysis titled "thruster").
    assert_eq!(e.thrusters, vec![3], "the thruster preset's, not the 1dof file's");
    assert!(
        e.warnings
            .iter()
            .any(|w| w.contains("replaces") && w.contains("experiment.toml")),
        "{:?}",
        e.warnings
    );
    // The same experiment as the file's: the file's keys still refine its preset.
    let same = ExperimentOverrides {
        experiment: Some(ExperimentKind::OneDof),
        ..Default::default()
    };
    assert_eq!(resolve_in(dir.path(), &same).unwrap().thrusters, vec![5]);
    assert_eq!(e.locks.len(), 1);
    assert_eq!(e.locks[0].joint, 1);
    // The experiment flag alone selects the preset over the file's kind.
    let only_kind = ExperimentOverrides {
        experiment: Some(ExperimentKind::TwoDof),
        ..Default::default()
    };
    let e = resolve_in(exp_dir(Some("experiment = \"1dof\"\n")).path(), &only_kind).unwrap();
    assert_eq!(e.kind, ExperimentKind::TwoDof);
    assert!(e.locks.is_empty());
    let thr = ExperimentOverrides {
        thrusters: Some(vec![]),
        ..Default::default()
    };
    let e = resolve_in(exp_dir(Some("experiment = \"thruster\"\n")).path(), &thr).unwrap();
    assert!(e.thrusters.is_empty());
}

#[test]
fn bad_experiment_files_are_errors_naming_the_file_and_key() {
    let typo = exp_dir(Some("experiment = \"2dof\"\nthruster = [3]\n"));
    let e = resolve_in(typo.path(), &Default::default()).unwrap_err();
    assert!(matches!(e, ExperimentError::Syntax { .. }), "{e:?}");
    let msg = e.to_string();
    assert!(msg.contains("experiment.toml") && msg.contains("thruster"), "{msg}");

    let kind = exp_dir(Some("experiment = \"3dof\"\n"));
    let e = resolve_in(kind.path(), &Default::default()).unwrap_err();
    let msg = e.to_string();
    assert!(
        matches!(e, ExperimentError::Invalid { ref key, .. } if key == "experiment"),
        "{e:?}"
    );
    assert!(msg.contains("experiment.toml") && msg.contains("3dof"), "{msg}");

    let joint = exp_dir(Some("[[lock]]\njoint = 3\n"));
    let e = resolve_in(joint.path(), &Default::default()).unwrap_err();
    assert!(
        matches!(e, ExperimentError::Invalid { ref key, .. } if key == "lock[0].joint"),
        "{e:?}"
    );

    let columns = exp_dir(Some("columns = \"missing.toml\"\n"));
    let e = resolve_in(columns.path(), &Default::default()).unwrap_err();
    assert!(matches!(e, ExperimentError::Columns { .. }), "{e:?}");
    assert!(e.to_string().contains("missing.toml"), "{e}");

    let flag = ExperimentOverrides {
        locks: Some(vec![LockSpec {
            joint: 0,
            angle: LockAngle::Recorded,
            brace: None,
        }]),
        ..Default::default()
    };
    let e = resolve_in(exp_dir(None).path(), &flag).unwrap_err();
    assert!(matches!(e, ExperimentError::InvalidFlag { .. }), "{e:?}");
}

#[test]
fn lock_angles_are_the_median_of_the_encoder_or_the_fixed_value() {
    let dir = exp_dir(Some("experiment = \"1dof\"\n"));
    let mut e = resolve_in(dir.path(), &Default::default()).unwrap();
    let mut rec = synthetic(101, 2);
    for (i, q) in rec.q[1].iter_mut().enumerate() {
        *q = if i == 0 {
            10.0
        } else {
            0.02 + 1e-4 * ((i % 3) as f64 - 1.0)
        };
    }
    let got = e.lock_angles(&rec);
    assert_eq!(got, vec![(2, 0.02, Some("brace".to_string()))]);
    e.locks[0].angle = LockAngle::Fixed(-0.3);
    assert_eq!(e.lock_angles(&rec)[0].1, -0.3);
}

/// A folder that does not say what was done gets its experiment from the
/// runs: thrust recorded → thruster, joint 2 still → 1dof, else 2dof; a
/// folder or flag that says anything of the experiment is taken at its word.
#[test]
fn bare_folder_experiment_is_inferred_from_the_runs() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/clean");
    for (exp, kind) in [
        ("1dof", ExperimentKind::OneDof),
        ("2dof", ExperimentKind::TwoDof),
        ("thruster", ExperimentKind::Thruster),
    ] {
        let dir = exp_dir(None);
        for name in ["run01.txt", "run02.txt"] {
            std::fs::copy(data.join(exp).join(name), dir.path().join(name)).unwrap();
        }
        let e = resolve_in(dir.path(), &Default::default()).unwrap();
        assert_eq!(e.kind, kind, "{exp}: {:?}", e.inferred);
        assert!(e.inferred.is_some());
        assert_eq!(
            e,
            resolve_in(
                dir.path(),
                &ExperimentOverrides {
                    experiment: Some(kind),
                    ..Default::default()
                }
            )
            .map(|mut x| {
                x.inferred = e.inferred.clone();
                x
            })
            .unwrap()
        );
        // Said explicitly: no inference, even when it contradicts the runs.
        let said = resolve_in(
            dir.path(),
            &ExperimentOverrides {
                experiment: Some(ExperimentKind::Custom),
                ..Default::default()
            },
        )
        .unwrap();
        assert!(said.inferred.is_none() && said.kind == ExperimentKind::Custom);
        touch(&dir.path().join("experiment.toml"), "thrusters = []\n");
        let file = resolve_in(dir.path(), &Default::default()).unwrap();
        assert!(file.inferred.is_none() && file.kind == ExperimentKind::TwoDof);
    }
    // Nothing readable: the 2dof default, and the reading reports the problem later.
    let empty = exp_dir(None);
    let e = resolve_in(empty.path(), &Default::default()).unwrap();
    assert!(e.inferred.is_none() && e.kind == ExperimentKind::TwoDof);
}

/// An experiment that does not fit its vehicle is one error about the
/// folder, naming experiment.toml and the key, not one per run.
#[test]
fn an_experiment_naming_a_missing_thruster_or_brace_is_refused_once() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(manifest().join("data/2dof/run01.txt"), dir.path().join("run01.txt")).unwrap();
    let params = manifest().join("params/abv.toml");
    let cases = [
        ("experiment = \"2dof\"\nthrusters = [9]\n", "thruster 9"),
        (
            "experiment = \"1dof\"\n[[lock]]\njoint = 2\nbrace = \"nope\"\n",
            "brace \"nope\"",
        ),
    ];
    for (text, what) in cases {
        std::fs::write(
            dir.path().join("experiment.toml"),
            format!("params = \"{}\"\n{text}", params.display()),
        )
        .unwrap();
        let e = spacearm::recording::resolve(dir.path(), &Default::default(), &params).unwrap();
        let err = e.load_params(dir.path()).unwrap_err().to_string();
        assert!(err.contains(what) && err.contains("experiment.toml"), "{err}");
    }
}
