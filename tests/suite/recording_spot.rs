//! SPOT's real logs through params/columns/spot-red.toml and
//! params/spot/red.toml, on the excerpt shipped in data/spot (whole lines of
//! the lab's files, byte for byte): both layouts, run discovery, the time
//! base, the power-on alignment, the commands and the wrench, sensible
//! physical values, the logs that cannot be used and why, and the commands
//! on a SPOT folder.

#![allow(clippy::needless_range_loop)]

use crate::support;

use std::f64::consts::FRAC_PI_2;
use std::path::{Path, PathBuf};

use assert_cmd::Command;
use spacearm::model::{Assembly, Model};
use spacearm::params::Params;
use spacearm::recording::{
    ColumnMap, CommandKind, FolderError, Recording, RecordingError, WriteError, check_run_failures, format_data_txt,
    list_runs_for, read_run_in, read_runs,
};
use support::repo;

const LOG_80: &str = "ExperimentData_RED_2023_3_25_11_0/ExpLog3";
const LOG_81: &str = "ExperimentData_RED_2023_4_7_11_26/ExpLog1";
const LOG_81B: &str = "ExperimentData_RED_2023_3_26_10_16/ExpLog4";

fn map() -> ColumnMap {
    ColumnMap::load(&repo("params/columns/spot-red.toml")).expect("the SPOT map loads")
}

fn excerpt() -> PathBuf {
    repo("data/spot")
}

/// The raw lines of an excerpt file, split into fields.
fn raw(name: &str) -> Vec<Vec<String>> {
    std::fs::read_to_string(excerpt().join(name))
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

fn num(s: &str) -> f64 {
    s.parse().unwrap()
}

fn read(name: &str) -> Recording {
    read_run_in(&excerpt(), &excerpt().join(name), &map()).unwrap()
}

/// The 0-based raw line of sample `i` of a run from `name` (leading
/// no-stamp lines dropped).
fn first_stamped(rows: &[Vec<String>]) -> usize {
    rows.iter().position(|r| num(&r[0]) != 0.0).unwrap()
}

#[test]
fn the_excerpt_is_small_and_in_the_labs_format() {
    let mut total = 0;
    for name in [LOG_80, LOG_81, LOG_81B] {
        let bytes = std::fs::read(excerpt().join(name)).unwrap();
        total += bytes.len();
        assert!(bytes.ends_with(b"\n") && !bytes.contains(&b'\r'), "{name}");
        let rows = raw(name);
        let fields = if name == LOG_80 { 80 } else { 81 };
        assert!(
            rows.iter().all(|r| r.len() == fields),
            "{name}: every line has {fields} fields"
        );
    }
    assert!(total <= 300_000, "{total} bytes");
    // Some leading zero-stamp lines are kept, so the time base is exercised.
    assert_eq!(first_stamped(&raw(LOG_80)), 5);
    assert_eq!(first_stamped(&raw(LOG_81)), 3);
    let readme = std::fs::read_to_string(excerpt().join("README.md")).unwrap();
    for s in [
        "TheElectricDream/AlexCrain-SPOT",
        "ec7c41e",
        "Saved Data",
        "182–408",
        "172–410",
        "269–424",
    ] {
        assert!(readme.contains(s), "README names {s}");
    }
}

#[test]
fn one_map_reads_both_layouts_and_the_folder_as_one_data_set() {
    let got = read_runs(&excerpt(), &map()).unwrap();
    assert!(got.all_ok(), "{:?}", got.failures);
    let names: Vec<&str> = got.runs.iter().map(|r| r.name.as_str()).collect();
    assert_eq!(
        names,
        [LOG_80, LOG_81B, LOG_81],
        "runs by relative path, sorted; README.md is not a run"
    );
    for r in &got.runs {
        assert_eq!(r.n_joints(), 3);
        assert!(r.channels_consistent());
        let cmd = r.command.as_ref().expect("commands are mapped");
        if r.name == LOG_80 {
            // No mode column: the commands' meaning is unknown on every line.
            assert!(cmd.kind.iter().all(|k| *k == CommandKind::Unknown));
        } else {
            // Mode 0 (arm off) before the power-on, 1 (angle commands) after.
            assert_eq!(cmd.kind[0], CommandKind::None);
            assert!(cmd.value.iter().all(|v| v[0].is_nan()), "nothing commanded: NaN");
            assert!(cmd.kind[r.align..].iter().all(|k| *k == CommandKind::Angle));
            for j in 0..3 {
                let want = [FRAC_PI_2, FRAC_PI_2, 0.0][j];
                assert!(
                    (cmd.value[j][r.align] - want).abs() < 1e-4,
                    "angle command of joint {}",
                    j + 1
                );
            }
        }
        // Never a torque: no commanded torque on any line.
        assert!((0..r.len()).all(|i| (0..3).all(|j| r.commanded_torque(j, i).is_none())));
    }
}

#[test]
fn run_discovery_finds_the_pattern_at_any_depth_and_nothing_else() {
    let tmp = tempfile::tempdir().unwrap();
    let deep = tmp.path().join("Saved Data/2023/ExperimentData_RED_2023_4_7_11_26");
    std::fs::create_dir_all(&deep).unwrap();
    std::fs::copy(excerpt().join(LOG_81), deep.join("ExpLog1")).unwrap();
    std::fs::write(deep.join("Untitled.m"), "plot(x)\n").unwrap();
    std::fs::write(tmp.path().join("Saved Data/notes.txt"), "not a run\n").unwrap();
    std::fs::create_dir_all(tmp.path().join("Saved Data/.hidden")).unwrap();
    std::fs::copy(excerpt().join(LOG_81), tmp.path().join("Saved Data/.hidden/ExpLog")).unwrap();
    let dir = tmp.path().join("Saved Data");
    let paths = list_runs_for(&dir, &map()).unwrap();
    assert_eq!(paths, vec![deep.join("ExpLog1")]);
    let got = read_runs(&dir, &map()).unwrap();
    assert_eq!(got.runs[0].name, "2023/ExperimentData_RED_2023_4_7_11_26/ExpLog1");
    // A folder without a matching file says what a run is.
    std::fs::remove_file(deep.join("ExpLog1")).unwrap();
    let e = list_runs_for(&dir, &map()).unwrap_err();
    assert!(matches!(e, FolderError::NoRuns { .. }), "{e}");
    assert!(e.to_string().contains("`ExpLog*`"), "{e}");
}

#[test]
fn time_base_drops_unstamped_lines_reads_held_poses_as_dropouts_and_increases() {
    for name in [LOG_80, LOG_81, LOG_81B] {
        let rows = raw(name);
        let r = read(name);
        let k0 = first_stamped(&rows);
        assert_eq!(
            r.len(),
            rows.len() - k0,
            "{name}: only the leading no-stamp lines are dropped"
        );
        assert!(r.t.windows(2).all(|w| w[1] > w[0]), "{name}: strictly increasing");
        let mut held = 0;
        for i in 0..r.len() {
            let row = &rows[k0 + i];
            let stamp = num(&row[0]);
            let repeated = i > 0 && stamp == num(&rows[k0 + i - 1][0]);
            if repeated {
                held += 1;
                assert!(
                    !r.vision_ok(i),
                    "{name}: a held pose is a dropout (line {})",
                    k0 + i + 1
                );
                // Its other channels are samples.
                assert_eq!(r.gyro_rate[i], num(&row[52]));
                // Spread between the stamps around it.
                assert!(r.t[i] > stamp && r.t[i] < stamp + 0.07, "{name}: {} vs {stamp}", r.t[i]);
            } else {
                assert!(r.vision_ok(i), "{name}: line {} has a fresh pose", k0 + i + 1);
                assert_eq!(r.t[i], stamp, "{name}: a fresh stamp is the line's time");
                assert_eq!(r.base_x[i], num(&row[4]));
                assert_eq!(r.theta[i], num(&row[6]));
            }
        }
        assert_eq!(r.vision_dropouts(), held);
        // About one line in five repeats its stamp (20-Hz lines, 16-Hz stamps).
        let frac = held as f64 / r.len() as f64;
        assert!((0.15..0.25).contains(&frac), "{name}: {frac}");
        assert!(
            r.notes
                .iter()
                .any(|n| n.contains("repeat the previous line's time stamp"))
        );
    }
    // A pair of lines sharing a stamp interval is spread evenly: the repeat
    // sits half-way.
    let r = read(LOG_81);
    let i = (1..r.len() - 1)
        .find(|&i| !r.vision_ok(i) && r.vision_ok(i + 1))
        .unwrap();
    assert!((r.t[i] - 0.5 * (r.t[i - 1] + r.t[i + 1])).abs() < 1e-12);
}

#[test]
fn alignment_is_the_arms_power_on_and_the_angles_before_it_are_not_measurements() {
    for (name, power_on_line) in [(LOG_80, 112), (LOG_81, 124), (LOG_81B, 41)] {
        let rows = raw(name);
        let k0 = first_stamped(&rows);
        let r = read(name);
        // The first line (1-based in the excerpt) with a non-zero servo angle.
        let first_on = rows
            .iter()
            .position(|row| (64..67).any(|k| num(&row[k]) != 0.0))
            .unwrap();
        assert_eq!(first_on + 1, power_on_line, "{name}");
        assert_eq!(r.align, first_on - k0, "{name}");
        assert!((r.realigned_time()[r.align]).abs() == 0.0);
        assert!(
            (9.9..10.3).contains(&r.t[r.align]),
            "{name}: power-on at {} s",
            r.t[r.align]
        );
        for j in 0..3 {
            assert!(
                r.q[j][..r.align].iter().all(|v| v.is_nan()),
                "{name}: joint {} before",
                j + 1
            );
            assert!(r.q_rate_reported[j][..r.align].iter().all(|v| v.is_nan()));
            assert!(
                r.q[j][r.align..].iter().all(|v| v.is_finite()),
                "{name}: joint {} after",
                j + 1
            );
        }
        // Just before the thrusters come on the arm is at its start pose.
        let w = r.wrench.as_ref().unwrap();
        let on = (r.align..r.len()).find(|&i| w.fx[i] != 0.0).unwrap();
        for (j, want) in [FRAC_PI_2, FRAC_PI_2, 0.0].into_iter().enumerate() {
            assert!(
                (r.q[j][on - 1] - want).abs() < 0.02,
                "{name}: q{} = {}",
                j + 1,
                r.q[j][on - 1]
            );
        }
        assert!(r.notes.iter().any(|n| n.contains("powers on")));
    }
}

#[test]
fn the_wrench_is_the_commanded_thrust_in_the_table_frame_zero_while_free_floating() {
    for name in [LOG_80, LOG_81, LOG_81B] {
        let rows = raw(name);
        let k0 = first_stamped(&rows);
        let r = read(name);
        let w = r.wrench.as_ref().expect("the wrench is mapped");
        for i in 0..r.len() {
            let row = &rows[k0 + i];
            assert_eq!((w.fx[i], w.fy[i], w.tz[i]), (num(&row[1]), num(&row[2]), num(&row[3])));
        }
        let on = (0..r.len())
            .find(|&i| w.fx[i] != 0.0 || w.fy[i] != 0.0 || w.tz[i] != 0.0)
            .unwrap();
        // Free floating: commanded exactly zero from before the power-on up
        // to about t = 15 s, and the arm moves in that stretch.
        assert!(
            on > r.align && (14.9..15.2).contains(&r.t[on]),
            "{name}: thrust on at {}",
            r.t[on]
        );
        let moved = (0..3)
            .map(|j| {
                let q = &r.q[j][r.align..on];
                q.iter().cloned().fold(f64::MIN, f64::max) - q.iter().cloned().fold(f64::MAX, f64::min)
            })
            .fold(0.0, f64::max);
        assert!(moved > 0.09, "{name}: the arm moves by {moved} rad while free floating");
        assert!(
            w.fx[on..].iter().any(|f| f.abs() > 0.01),
            "{name}: thrust in the controlled phase"
        );
    }
}

#[test]
fn physical_values_are_sensible() {
    let params = Params::load(&repo("params/spot/red.toml")).unwrap();
    let model = Model::new(&params, &Assembly::default()).unwrap();
    assert!((model.mass(0) - 11.211).abs() < 1e-12, "base mass");
    assert!((model.total_mass() - 12.002).abs() < 1e-9, "base + arm");
    for name in [LOG_80, LOG_81, LOG_81B] {
        let r = read(name);
        for i in (0..r.len()).filter(|&i| r.vision_ok(i)) {
            // On SPOT's 3.5 m × 2.4 m table.
            assert!((0.0..3.51).contains(&r.base_x[i]) && (0.0..2.42).contains(&r.base_y[i]));
        }
        // No current is logged: flagged, and not a number anywhere.
        assert!(!r.current_recorded);
        assert!(r.current.iter().flatten().all(|c| c.is_nan()));
        // Floating, the base accelerates by centimetres per second squared,
        // and turns by a fraction of a radian per second.
        let free = r.align..r.len();
        assert!(r.accel_x[free.clone()].iter().all(|a| a.abs() < 1.0));
        assert!(r.gyro_rate[free].iter().all(|g| g.abs() < 1.0));
        // The logger's lines come about 20 times a second.
        let rate = (r.len() - 1) as f64 / (r.t[r.len() - 1] - r.t[0]);
        assert!((18.0..22.0).contains(&rate), "{name}: {rate} lines/s");
    }
}

/// Copies of excerpt lines, for the logs that cannot be used.
fn write_lines(dir: &Path, name: &str, lines: &[&str]) -> PathBuf {
    let p = dir.join(name);
    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    let mut text = lines.join("\n");
    if !text.is_empty() {
        text.push('\n');
    }
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn logs_that_cannot_be_used_are_skipped_with_their_reason() {
    let text = std::fs::read_to_string(excerpt().join(LOG_81)).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::create_dir_all(d.join("S")).unwrap();
    std::fs::copy(excerpt().join(LOG_81), d.join("S/ExpLog1")).unwrap();
    // All stamps zero (PhaseSpace never started).
    write_lines(d, "S/ExpLog2", &lines[..3]);
    // 30 lines: the arm never powers on in them.
    write_lines(d, "S/ExpLog3", &lines[..30]);
    // Empty.
    write_lines(d, "S/ExpLog4", &[]);
    // The arm is already on when the log starts.
    write_lines(d, "S/ExpLog5", &lines[150..]);
    let got = read_runs(d, &map()).unwrap();
    assert_eq!(got.runs.len(), 1, "the good run is still read");
    let why: Vec<(String, String)> = got
        .failures
        .iter()
        .map(|(p, e)| (p.file_name().unwrap().to_string_lossy().into_owned(), e.to_string()))
        .collect();
    assert_eq!(why.len(), 4);
    assert!(
        matches!(got.failures[0].1, RecordingError::NoStamps { lines: 3, .. }),
        "{}",
        why[0].1
    );
    assert!(why[0].1.contains("ExpLog2") && why[0].1.contains("no line carries a time stamp"));
    assert!(matches!(got.failures[1].1, RecordingError::NoAlignment { .. }));
    assert!(
        why[1].1.contains("never powers on") && why[1].1.contains("27 lines"),
        "{}",
        why[1].1
    );
    assert!(
        matches!(got.failures[2].1, RecordingError::Empty { .. }),
        "{}",
        why[2].1
    );
    assert!(why[3].1.contains("on from the first line kept"), "{}", why[3].1);
    // The folder rule: skipped and listed, not fatal while a run is left.
    let fails: Vec<(PathBuf, String)> = got.failures.iter().map(|(p, e)| (p.clone(), e.to_string())).collect();
    check_run_failures(d, &fails, got.runs.len(), false, "read").unwrap();
    let e = check_run_failures(d, &fails, 0, false, "read").unwrap_err().to_string();
    for (name, _) in &why {
        assert!(e.contains(name.as_str()), "{e}");
    }
}

#[test]
fn a_gap_in_the_stamps_ends_the_run_when_enough_is_left_and_is_an_error_otherwise() {
    let text = std::fs::read_to_string(excerpt().join(LOG_81)).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    // Shift every stamp from line 200 on by 2 s: a logger stall.
    for l in &mut lines[199..] {
        let (t, rest) = l.split_once(',').unwrap();
        *l = format!("{},{rest}", num(t) + 2.0);
    }
    let tmp = tempfile::tempdir().unwrap();
    let refs: Vec<&str> = lines.iter().map(String::as_str).collect();
    let p = write_lines(tmp.path(), "ExpLog", &refs);
    let r = read_run_in(tmp.path(), &p, &map()).unwrap();
    assert_eq!(r.len(), 199 - 3, "kept up to the line before the gap");
    assert!(
        r.notes.iter().any(|n| n.contains("cut before line 200")),
        "{:?}",
        r.notes
    );
    // A gap 5 lines after the power-on leaves too little: the gap is the reason.
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for l in &mut lines[128..] {
        let (t, rest) = l.split_once(',').unwrap();
        *l = format!("{},{rest}", num(t) + 2.0);
    }
    let refs: Vec<&str> = lines.iter().map(String::as_str).collect();
    let p = write_lines(tmp.path(), "ExpLog2", &refs);
    let e = read_run_in(tmp.path(), &p, &map()).unwrap_err();
    assert!(matches!(e, RecordingError::TimeGap { line: 129, .. }), "{e}");
}

#[test]
fn a_log_with_another_field_count_or_mode_names_file_line_and_value() {
    let text = std::fs::read_to_string(excerpt().join(LOG_81)).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    // One line of the 81-field log loses its last field.
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let cut = lines[40].rfind(',').unwrap();
    lines[40].truncate(cut);
    let refs: Vec<&str> = lines.iter().map(String::as_str).collect();
    let p = write_lines(tmp.path(), "ExpLog", &refs);
    let e = read_run_in(tmp.path(), &p, &map()).unwrap_err();
    assert!(
        matches!(
            e,
            RecordingError::FieldCount {
                line: 41,
                expected: 81,
                found: 80,
                ..
            }
        ),
        "{e}"
    );
    let msg = e.to_string();
    assert!(
        msg.contains("ExpLog") && msg.contains("line 41") && msg.contains("selected by its first data line"),
        "{msg}"
    );
    // A first line of 79 fields fits no layout.
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for l in &mut lines {
        for _ in 0..2 {
            let cut = l.rfind(',').unwrap();
            l.truncate(cut);
        }
    }
    let refs: Vec<&str> = lines.iter().map(String::as_str).collect();
    let p = write_lines(tmp.path(), "ExpLog2", &refs);
    let msg = read_run_in(tmp.path(), &p, &map()).unwrap_err().to_string();
    assert!(
        msg.contains("line 1") && msg.contains("found 79") && msg.contains("80 or 81"),
        "{msg}"
    );
    // An unknown control mode.
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let cut = lines[150].rfind(',').unwrap();
    lines[150] = format!("{},7", &lines[150][..cut]);
    let refs: Vec<&str> = lines.iter().map(String::as_str).collect();
    let p = write_lines(tmp.path(), "ExpLog3", &refs);
    let e = read_run_in(tmp.path(), &p, &map()).unwrap_err();
    assert!(
        matches!(
            e,
            RecordingError::UnknownMode {
                line: 151,
                field: 81,
                ..
            }
        ),
        "{e}"
    );
    let msg = e.to_string();
    assert!(
        msg.contains("mode 7") && msg.contains("1 (angle, rad)") && msg.contains("2 (raw)"),
        "{msg}"
    );
}

#[test]
fn a_spot_recording_is_not_written_as_data_txt_without_currents() {
    let r = read(LOG_81);
    let e = format_data_txt(&r).unwrap_err();
    assert!(
        matches!(e, WriteError::JointCount { .. } | WriteError::MissingChannel { .. }),
        "{e}"
    );
}

fn spacearm(args: &[&str]) -> assert_cmd::assert::Assert {
    Command::cargo_bin("spacearm")
        .unwrap()
        .current_dir(repo("."))
        .args(args)
        .assert()
}

const SPOT_FLAGS: [&str; 4] = [
    "--params",
    "params/spot/red.toml",
    "--columns",
    "params/columns/spot-red.toml",
];

#[test]
fn analyze_and_integrate_on_a_spot_folder_say_per_run_why_they_cannot() {
    let out = tempfile::tempdir().unwrap();
    let o = out.path().join("an");
    let mut args = vec!["analyze", "data/spot", "--out", o.to_str().unwrap()];
    args.extend(SPOT_FLAGS);
    // No current, but the commanded thrust: the thrust check instead
    // (tests/suite/analysis_thrust.rs), and the excerpt's 16 controlled lines per
    // run are too few to measure.
    let a = spacearm(&args).success();
    let stdout = String::from_utf8_lossy(&a.get_output().stdout).into_owned();
    let err = String::from_utf8_lossy(&a.get_output().stderr).into_owned();
    assert_eq!(stdout.matches("too short to measure").count(), 3, "{stdout}");
    assert!(!err.contains("panicked"), "{err}");
    let o = out.path().join("int");
    let mut args = vec!["integrate", "data/spot", "--out", o.to_str().unwrap()];
    args.extend(SPOT_FLAGS);
    let a = spacearm(&args).failure();
    let err = String::from_utf8_lossy(&a.get_output().stderr).into_owned();
    // No torque law can be integrated without the state before the
    // maneuver, so none is advised (issue 20: `--torque fitted` failed too).
    assert!(
        err.contains("no motor current") && err.contains("cannot be integrated") && !err.contains("--torque fitted"),
        "{err}"
    );
    let mut args = vec![
        "integrate",
        "data/spot",
        "--torque",
        "fitted",
        "--out",
        o.to_str().unwrap(),
    ];
    args.extend(SPOT_FLAGS);
    let a = spacearm(&args).failure();
    let err = String::from_utf8_lossy(&a.get_output().stderr).into_owned();
    assert!(err.contains("power-on") && err.contains("initial state"), "{err}");
}

#[test]
fn diagnose_on_a_spot_folder_fails_with_a_message_not_a_panic() {
    let out = tempfile::tempdir().unwrap();
    let o = out.path().join("dg");
    let mut args = vec!["diagnose", "data/spot", "--out", o.to_str().unwrap()];
    args.extend(SPOT_FLAGS);
    let a = spacearm(&args);
    let output = a.get_output();
    let err = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(!err.contains("panicked"), "{err}");
    if !output.status.success() {
        assert!(err.contains("data/spot"), "{err}");
        assert!(err.contains("current") || err.contains("torque"), "{err}");
    }
}

/// A thrusters-only log (issue 18): the shared 2023-03-26 11:07 `ExpLog`,
/// whose arm stays unpowered (angles exactly 0 on its 2365 lines), is read,
/// aligned on its first stamp with a note, not refused.
/// `cargo test --test suite recording_spot:: -- --ignored` runs it where
/// ../shared is (`SPACEARM_SHARED=/path/to/shared` when elsewhere).
#[test]
#[ignore = "needs ../shared"]
fn a_log_whose_arm_never_powers_on_is_read_aligned_on_its_first_stamp() {
    let shared = std::env::var_os("SPACEARM_SHARED").map_or_else(|| repo("../shared"), PathBuf::from);
    let src = shared.join("spot/logs/ExperimentData_RED_2023_3_26_11_7/ExpLog");
    let tmp = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(tmp.path().join("S")).unwrap();
    std::fs::copy(&src, tmp.path().join("S/ExpLog")).unwrap();
    let got = read_runs(tmp.path(), &map()).unwrap();
    assert!(
        got.failures.is_empty(),
        "{:?}",
        got.failures.iter().map(|f| f.1.to_string()).collect::<Vec<_>>()
    );
    let r = &got.runs[0];
    assert_eq!(r.align, 0);
    assert!(
        r.notes
            .iter()
            .any(|n| n.contains("never powers on") && n.contains("rigid")),
        "{:?}",
        r.notes
    );
    assert!(r.q[0].iter().all(|&q| q == 0.0));
}

/// A session whose dictionary appends fields (84 instead of 81) is read
/// with a column map alone: the copied map lists 84 as a layout and
/// ignores fields 82-84 (params/columns/README.md); every channel reads as
/// from the 81-field file, and the unchanged map names the field count.
#[test]
fn a_log_with_three_fields_appended_reads_through_a_copied_map() {
    let tmp = tempfile::tempdir().unwrap();
    let lines: Vec<String> = std::fs::read_to_string(excerpt().join(LOG_81))
        .unwrap()
        .lines()
        .map(|l| format!("{l},1.5,-2,7"))
        .collect();
    let refs: Vec<&str> = lines.iter().map(String::as_str).collect();
    let file = write_lines(tmp.path(), LOG_81, &refs);
    let text = std::fs::read_to_string(repo("params/columns/spot-red.toml")).unwrap();
    assert!(text.contains("field_counts = [80, 81]") && text.contains(", 80]\n"));
    let text = text
        .replace("field_counts = [80, 81]", "field_counts = [80, 81, 84]")
        .replacen(", 80]\n", ", 80, 82, 83, 84]\n", 1);
    let map_path = tmp.path().join("spot-red-84.toml");
    std::fs::write(&map_path, text).unwrap();
    let map84 = ColumnMap::load(&map_path).expect("the copied map loads");
    let got = read_run_in(tmp.path(), &file, &map84).expect("the 84-field log reads");
    let want = read(LOG_81);
    let same =
        |a: &[f64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x == y || (x.is_nan() && y.is_nan()));
    assert!(same(&got.t, &want.t) && same(&got.base_x, &want.base_x) && same(&got.theta, &want.theta));
    for j in 0..3 {
        assert!(same(&got.q[j], &want.q[j]), "joint {}", j + 1);
    }
    let (gw, ww) = (got.wrench.as_ref().unwrap(), want.wrench.as_ref().unwrap());
    assert!(same(&gw.fx, &ww.fx) && same(&gw.fy, &ww.fy) && same(&gw.tz, &ww.tz));
    // The unchanged map does not silently read it.
    let err = read_run_in(tmp.path(), &file, &map()).unwrap_err().to_string();
    assert!(err.contains("84"), "{err}");
}
