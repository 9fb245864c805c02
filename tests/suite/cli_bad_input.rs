//! Wrong successes and unclear messages (issue 13): every input that
//! cannot give a true result is an error or a warning that names the file,
//! the line, the field, the value and what was expected; conflicting or
//! ineffective flags are errors; `-q` leaves stdout silent.

use crate::support;

use assert_cmd::Command;
use std::path::{Path, PathBuf};
use support::repo;

fn spacearm() -> Command {
    let mut c = Command::cargo_bin("spacearm").unwrap();
    c.current_dir(repo("."));
    c
}

fn out_err(c: &mut Command, success: bool) -> (String, String) {
    let a = c.assert();
    let a = if success { a.success() } else { a.failure() };
    let o = a.get_output();
    (
        String::from_utf8(o.stdout.clone()).unwrap(),
        String::from_utf8(o.stderr.clone()).unwrap(),
    )
}

fn stderr_of_failure(c: &mut Command) -> String {
    out_err(c, false).1
}

/// A folder `name` under `tmp` with copies of the runs `runs` of the
/// bundled folder `from` (no experiment.toml).
fn folder(tmp: &Path, name: &str, from: &str, runs: &[&str]) -> PathBuf {
    let d = tmp.join(name);
    std::fs::create_dir_all(&d).unwrap();
    for r in runs {
        std::fs::copy(repo(from).join(r), d.join(r)).unwrap();
    }
    d
}

/// Replace field `field` (1-based) of line `line` (1-based) of a run file.
fn set_field(file: &Path, line: usize, field: usize, value: &str) {
    let text = std::fs::read_to_string(file).unwrap();
    let out: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i + 1 != line {
                return l.to_string();
            }
            let mut f: Vec<&str> = l.split('\t').collect();
            f[field - 1] = value;
            f.join("\t")
        })
        .collect();
    std::fs::write(file, out.join("\n") + "\n").unwrap();
}

/// Add `dt` seconds to the time stamps from line `from` (1-based) on.
fn shift_time(file: &Path, from: usize, dt: f64) {
    let text = std::fs::read_to_string(file).unwrap();
    let out: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i + 1 < from {
                return l.to_string();
            }
            let (t, rest) = l.split_once('\t').unwrap();
            format!("{}\t{rest}", t.parse::<f64>().unwrap() + dt)
        })
        .collect();
    std::fs::write(file, out.join("\n") + "\n").unwrap();
}

fn analyze(dir: &Path, out: &Path) -> Command {
    let mut c = spacearm();
    c.args(["analyze", "--no-figures", "--experiment", "2dof", "--out"])
        .arg(out)
        .arg(dir);
    c
}

#[test]
fn window_longer_than_the_run_is_an_error_not_a_success() {
    let tmp = tempfile::tempdir().unwrap();
    let err = stderr_of_failure(
        spacearm()
            .args([
                "analyze",
                "data/2dof",
                "--window",
                "9999",
                "--no-figures",
                "-q",
                "--out",
            ])
            .arg(tmp.path()),
    );
    assert!(
        err.contains("filter window of 9999 samples is longer than the run's 433 lines"),
        "{err}"
    );
    // Each run named once, the ten runs on one line.
    assert!(
        err.contains("data/2dof/run10.txt (10 runs): the filter window"),
        "{err}"
    );
    assert!(!err.contains("run01.txt: data/2dof/run01.txt"), "{err}");
    assert!(!tmp.path().join("2dof/summary.csv").exists());
}

#[test]
fn a_current_of_1e12_a_is_an_error_naming_line_field_and_value() {
    let tmp = tempfile::tempdir().unwrap();
    let d = folder(tmp.path(), "runs", "data/clean/2dof", &["run01.txt", "run02.txt"]);
    set_field(&d.join("run02.txt"), 150, 13, "1e12");
    let (stdout, err) = out_err(&mut analyze(&d, &tmp.path().join("o")), true);
    assert!(
        err.contains("run02.txt, line 150, field 13 (current of joint 1): 1e12 A: expected |current| ≤ 50 A"),
        "{err}"
    );
    assert!(stdout.contains("1 run(s) analysed, 1 skipped"), "{stdout}");
    // With --strict the folder is refused.
    let err = stderr_of_failure(analyze(&d, &tmp.path().join("o2")).arg("--strict"));
    assert!(err.contains("line 150, field 13"), "{err}");
}

#[test]
fn an_acceleration_of_1e308_g_is_an_error_not_blanked() {
    let tmp = tempfile::tempdir().unwrap();
    let d = folder(tmp.path(), "runs", "data/clean/2dof", &["run01.txt"]);
    set_field(&d.join("run01.txt"), 200, 6, "1e308");
    let err = stderr_of_failure(&mut analyze(&d, &tmp.path().join("o")));
    assert!(
        err.contains("run01.txt, line 200, field 6 (accel_x): 1e308 g: expected |accel_x| ≤ 16 g"),
        "{err}"
    );
}

#[test]
fn a_1000_s_jump_in_time_is_an_error_naming_both_stamps() {
    let tmp = tempfile::tempdir().unwrap();
    let d = folder(tmp.path(), "runs", "data/clean/2dof", &["run01.txt"]);
    let f = d.join("run01.txt");
    let text = std::fs::read_to_string(&f).unwrap();
    let stamp = |l: usize| text.lines().nth(l - 1).unwrap().split('\t').next().unwrap().to_string();
    let before = stamp(299);
    shift_time(&f, 300, 1000.0);
    let after = std::fs::read_to_string(&f)
        .unwrap()
        .lines()
        .nth(299)
        .unwrap()
        .split('\t')
        .next()
        .unwrap()
        .to_string();
    let err = stderr_of_failure(&mut analyze(&d, &tmp.path().join("o")));
    assert!(
        err.contains(&format!(
            "run01.txt, line 300: the time stamp jumps from {before} s (line 299) to {after} s"
        )),
        "{err}"
    );
}

/// The thesis's logger stalls for up to about 60 ms (six cycles): such runs
/// stay accepted.
#[test]
fn logger_stalls_of_60_ms_are_accepted() {
    let tmp = tempfile::tempdir().unwrap();
    let d = folder(tmp.path(), "runs", "data/clean/2dof", &["run01.txt"]);
    shift_time(&d.join("run01.txt"), 250, 0.05);
    shift_time(&d.join("run01.txt"), 380, 0.05);
    let (stdout, _) = out_err(analyze(&d, &tmp.path().join("o")).arg("-q"), true);
    assert!(stdout.is_empty());
    assert!(tmp.path().join("o/runs/summary.csv").exists());
}

#[test]
fn a_1dof_folder_analysed_as_thruster_is_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    let err = stderr_of_failure(
        spacearm()
            .args([
                "analyze",
                "data/1dof",
                "--experiment",
                "thruster",
                "--no-figures",
                "--out",
            ])
            .arg(tmp.path()),
    );
    assert!(err.contains("no run could be analysed"), "{err}");
    assert!(
        err.contains("the thruster experiment fires thruster(s) 3")
            && err.contains("field 8 (thrust) is 0 on every line"),
        "{err}"
    );
    // Said once for the ten runs.
    assert!(
        err.contains("data/1dof/run10.txt (10 runs): the thruster experiment"),
        "{err}"
    );
    assert_eq!(err.matches("fires thruster").count(), 1, "{err}");
}

#[test]
fn a_2dof_folder_analysed_as_1dof_is_an_error_the_locked_joint_moves() {
    let tmp = tempfile::tempdir().unwrap();
    let err = stderr_of_failure(
        spacearm()
            .args(["analyze", "data/2dof", "--experiment", "1dof", "--no-figures", "--out"])
            .arg(tmp.path()),
    );
    assert!(err.contains("joint 2 is locked in the 1dof experiment"), "{err}");
    assert!(err.contains("moves by"), "{err}");
}

#[test]
fn joints_that_never_move_are_not_said_to_move() {
    let tmp = tempfile::tempdir().unwrap();
    let d = folder(tmp.path(), "still", "data/clean/2dof", &["run01.txt", "run02.txt"]);
    for r in ["run01.txt", "run02.txt"] {
        let f = d.join(r);
        for line in 1..=433 {
            set_field(&f, line, 9, "1.5");
            set_field(&f, line, 10, "1.7");
        }
    }
    let mut c = spacearm();
    c.args(["analyze", "--no-figures", "--out"])
        .arg(tmp.path().join("o"))
        .arg(&d);
    let (_, err) = out_err(&mut c, true);
    assert!(!err.contains("the joints move"), "{err}");
    assert!(
        err.contains("taken as 2dof because no thrust is recorded and no joint moves"),
        "{err}"
    );
    assert!(err.contains("in 2 run(s) read (run01.txt and run02.txt)"), "{err}");
    assert!(
        err.contains("warning") && err.contains("no joint moves by more than 5°") && err.contains("no maneuver"),
        "{err}"
    );
}

#[cfg(unix)]
#[test]
fn a_dangling_symlink_is_counted_as_a_bad_run() {
    let tmp = tempfile::tempdir().unwrap();
    let d = folder(tmp.path(), "runs", "data/clean/2dof", &["run01.txt", "run02.txt"]);
    std::os::unix::fs::symlink(tmp.path().join("moved/run03.txt"), d.join("run03.txt")).unwrap();
    let (stdout, err) = out_err(&mut analyze(&d, &tmp.path().join("o")), true);
    assert!(stdout.contains("2 run(s) analysed, 1 skipped"), "{stdout}");
    assert!(
        err.contains("run03.txt: is a symbolic link to") && err.contains("which does not exist"),
        "{err}"
    );
    let md = std::fs::read_to_string(tmp.path().join("o/runs/summary.md")).unwrap();
    assert!(md.contains("run03"), "{md}");
}

#[test]
fn filter_none_with_a_window_is_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    let err = stderr_of_failure(
        spacearm()
            .args(["analyze", "data/2dof", "--filter", "none", "--window", "9", "--out"])
            .arg(tmp.path()),
    );
    assert!(err.contains("--window 9 has no effect with --filter none"), "{err}");
}

#[test]
fn a_span_longer_than_the_recording_before_the_command_is_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    let err = stderr_of_failure(
        spacearm()
            .args([
                "integrate",
                "data/1dof",
                "--span",
                "1000",
                "--torque",
                "measured",
                "--no-figures",
                "--out",
            ])
            .arg(tmp.path()),
    );
    assert!(
        err.contains("the span of 1000 s for the initial state (--span) is longer than"),
        "{err}"
    );
    assert!(err.contains("before line 101"), "{err}");
}

#[test]
fn ineffective_and_conflicting_flags_are_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let o = tmp.path().join("o");
    let o = o.to_str().unwrap();
    for (args, says) in [
        (
            vec!["analyze", "data/2dof", "--thesis", "--no-lever-arm", "--out", o],
            "cannot be used with",
        ),
        (
            vec!["analyze", "data/2dof", "--no-figures", "--format", "svg", "--out", o],
            "cannot be used with",
        ),
        (
            vec![
                "integrate",
                "data/2dof",
                "--torque",
                "measured",
                "--pd-gains",
                "1,2,3,4",
                "--out",
                o,
            ],
            "--pd-gains has no effect without the pd torques",
        ),
        (
            vec![
                "sweep",
                "data/2dof",
                "--variants",
                "params/variants-thesis.toml",
                "--level",
                "accel",
                "--torque",
                "pd",
                "--out",
                o,
            ],
            "--torque has no effect with --level accel",
        ),
    ] {
        let err = stderr_of_failure(spacearm().args(&args));
        assert!(err.contains(says), "{args:?}: {err}");
    }
}

fn effects_error(text: &str) -> String {
    let tmp = tempfile::tempdir().unwrap();
    let f = tmp.path().join("effects.toml");
    std::fs::write(&f, text).unwrap();
    stderr_of_failure(
        spacearm()
            .args(["simulate", "--experiment", "2dof", "--runs", "1", "-q", "--effects"])
            .arg(&f)
            .arg("--out")
            .arg(tmp.path().join("runs")),
    )
}

#[test]
fn effects_file_a_string_for_a_number_names_the_field_value_and_line() {
    let err = effects_error(
        "# friction\n\n[[effect]]\nid = \"puck_drag\"\nc = 0.1\n\n[[effect]]\nid = \"joint_viscous\"\njoint = 1\nb = \"lots\"\n",
    );
    assert!(
        err.contains("effects.toml, line 10: effect[1] (joint_viscous): `b` = \"lots\": expected a number"),
        "{err}"
    );
}

#[test]
fn effects_file_a_duplicated_effect_is_an_error() {
    let err = effects_error(
        "[[effect]]\nid = \"joint_viscous\"\njoint = 1\nb = 0.1\n\n[[effect]]\nid = \"joint_viscous\"\njoint = 1\nb = 0.2\n",
    );
    assert!(
        err.contains("line 6: effect[1] (joint_viscous of joint 1) repeats effect[0] on line 1"),
        "{err}"
    );
}

#[test]
fn effects_file_an_encoder_delay_longer_than_the_run_is_an_error() {
    let err = effects_error("[[effect]]\nid = \"encoder_delay\"\nsamples = 5000\n");
    assert!(
        err.contains("line 1: effect[0] (encoder_delay): `samples` = 5000: a run has 433 lines"),
        "{err}"
    );
}

#[test]
fn spaces_where_tabs_are_expected_say_which_delimiter_was_found() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().join("spaces");
    std::fs::create_dir_all(&d).unwrap();
    let text = std::fs::read_to_string(repo("data/clean/2dof/run01.txt")).unwrap();
    std::fs::write(d.join("run01.txt"), text.replace('\t', " ")).unwrap();
    let err = stderr_of_failure(&mut analyze(&d, &tmp.path().join("o")));
    assert!(
        err.contains("line 1: expected 14 fields, found 1; the fields are separated by spaces, not by tabs"),
        "{err}"
    );
    assert!(err.contains("delimiter = \"whitespace\""), "{err}");
}

#[test]
fn a_column_index_past_the_end_names_the_field() {
    let tmp = tempfile::tempdir().unwrap();
    let map = std::fs::read_to_string(repo("params/columns/data-txt.toml"))
        .unwrap()
        .replace("index = 14\n", "index = 15\n")
        .replace("joints = 2\n", "joints = 2\nignore = [14]\n");
    let m = tmp.path().join("map.toml");
    std::fs::write(&m, map).unwrap();
    let d = folder(tmp.path(), "runs", "data/clean/2dof", &["run01.txt"]);
    let err = stderr_of_failure(analyze(&d, &tmp.path().join("o")).arg("--columns").arg(&m));
    assert!(
        err.contains(
            "expected 15 fields, found 14; the column map reads fields up to 15 (field 15: current of joint 2)"
        ),
        "{err}"
    );
}

#[test]
fn a_file_given_where_a_folder_is_expected_says_so() {
    let tmp = tempfile::tempdir().unwrap();
    let err = stderr_of_failure(
        spacearm()
            .args(["analyze", "data/2dof/run01.txt", "--out"])
            .arg(tmp.path()),
    );
    assert!(
        err.contains(
            "data/2dof/run01.txt: is a file, not a folder of runs; give the folder that holds the runs (data/2dof)"
        ),
        "{err}"
    );
}

#[test]
fn negative_runs_say_what_is_expected() {
    let tmp = tempfile::tempdir().unwrap();
    let err = stderr_of_failure(
        spacearm()
            .args(["simulate", "--experiment", "2dof", "--runs", "-1", "--out"])
            .arg(tmp.path().join("r")),
    );
    assert!(
        err.contains("'-1' for '--runs <RUNS>': expected a whole number of runs, from 1 to 10000"),
        "{err}"
    );
}

/// With `-q`, stdout stays silent: nothing but errors and warnings, on stderr.
#[test]
fn quiet_prints_nothing_on_stdout() {
    let tmp = tempfile::tempdir().unwrap();
    for cmd in ["analyze", "integrate", "diagnose"] {
        let (stdout, err) = out_err(
            spacearm()
                .args([cmd, "data/1dof", "--no-figures", "-q", "--out"])
                .arg(tmp.path().join(cmd)),
            true,
        );
        assert!(stdout.is_empty(), "{cmd}: {stdout}");
        assert!(err.is_empty(), "{cmd}: {err}");
    }
    // A note is not a warning: the inference is said without -q only.
    let d = folder(tmp.path(), "bare", "data/clean/2dof", &["run01.txt", "run02.txt"]);
    let mut c = spacearm();
    c.args(["analyze", "--no-figures", "-q", "--out"])
        .arg(tmp.path().join("o"))
        .arg(&d);
    let (stdout, err) = out_err(&mut c, true);
    assert!(stdout.is_empty() && err.is_empty(), "{stdout}{err}");
}

#[test]
fn analyze_help_shows_the_defaults() {
    let (stdout, _) = out_err(spacearm().args(["analyze", "--help"]), true);
    let flat = stdout.split_whitespace().collect::<Vec<_>>().join(" ");
    for d in ["[default: exact;", "[default: centered;", "[default: 5,"] {
        assert!(flat.contains(d), "{d}: {stdout}");
    }
}

#[test]
fn the_terminal_summary_prints_a_dash_not_nan() {
    let tmp = tempfile::tempdir().unwrap();
    // Without a filter the calculated CM acceleration of the 2-DOF runs is 0,
    // so its correlation does not exist.
    let (stdout, _) = out_err(
        spacearm()
            .args(["analyze", "data/2dof", "--filter", "none", "--no-figures", "--out"])
            .arg(tmp.path()),
        true,
    );
    assert!(!stdout.contains("NaN"), "{stdout}");
    let cm = stdout.lines().find(|l| l.trim_start().starts_with("cm_x")).unwrap();
    assert!(cm.contains('—'), "{cm}");
}

/// `reproduce` with a bad run skips it and says so (it has no --strict to
/// cite), and -q leaves stdout silent.
#[test]
fn reproduce_with_one_bad_run_skips_it_and_says_so() {
    let tmp = tempfile::tempdir().unwrap();
    let data = tmp.path().join("data");
    for e in ["1dof", "2dof", "thruster"] {
        // Four runs of each: a shorter reproduce, the same code.
        let runs: Vec<String> = (1..=4).map(|k| format!("run{k:02}.txt")).collect();
        let runs: Vec<&str> = runs.iter().map(|s| s.as_str()).collect();
        folder(&data, e, &format!("data/{e}"), &runs);
        // Its `params = "../../params/abv.toml"` is overridden by reproduce's own.
        std::fs::copy(
            repo(&format!("data/{e}/experiment.toml")),
            data.join(e).join("experiment.toml"),
        )
        .unwrap();
    }
    set_field(&data.join("2dof/run03.txt"), 120, 6, "not-a-number");
    let (stdout, err) = out_err(
        spacearm()
            .args(["reproduce", "-q", "--data"])
            .arg(&data)
            .arg("--out")
            .arg(tmp.path().join("out")),
        true,
    );
    assert!(stdout.is_empty(), "{stdout}");
    assert!(!err.contains("--strict"), "{err}");
    assert!(
        err.contains("warning: skipped")
            && err.contains("2dof/run03.txt, line 120, field 6: expected a number, found `not-a-number`"),
        "{err}"
    );
    let index = std::fs::read_to_string(tmp.path().join("out/index.html")).unwrap();
    assert!(index.contains(&format!("the recordings in {}", data.display())), "lead");
}

// ---------------------------------------------------------------- issue 20

/// Case 7: `--pd-gains 1,2` on two free joints gives one pair for two: an
/// error saying the four values it needs, before any work.
#[test]
fn pd_gains_must_give_a_pair_per_free_joint() {
    let tmp = tempfile::tempdir().unwrap();
    let err = stderr_of_failure(
        spacearm()
            .args([
                "integrate",
                "data/2dof",
                "--torque",
                "pd",
                "--pd-gains",
                "1,2",
                "--no-figures",
                "--out",
            ])
            .arg(tmp.path().join("o")),
    );
    assert!(
        err.contains("--pd-gains 1,2: 2 value(s) for the 2 free joint(s) of data/2dof; expected 4 values"),
        "{err}"
    );
    assert!(err.contains("kd1,kp1,kd2,kp2"), "{err}");
    assert!(!tmp.path().join("o").exists());
}

/// Case 8: `--lock none --lock 2:brace` asks for two things: an error, not
/// one flag silently ignored; so is a joint locked twice.
#[test]
fn lock_none_with_a_lock_and_a_joint_locked_twice_are_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let err = stderr_of_failure(
        spacearm()
            .args([
                "analyze",
                "data/1dof",
                "--lock",
                "none",
                "--lock",
                "2:brace",
                "--no-figures",
                "--out",
            ])
            .arg(tmp.path().join("o")),
    );
    assert!(
        err.contains("--lock none says that no joint is locked, and --lock 2:brace locks one"),
        "{err}"
    );
    let err = stderr_of_failure(
        spacearm()
            .args([
                "analyze",
                "data/1dof",
                "--lock",
                "2:brace",
                "--lock",
                "2=0.1",
                "--no-figures",
                "--out",
            ])
            .arg(tmp.path().join("o")),
    );
    assert!(err.contains("both lock joint 2"), "{err}");
}

/// `--json -` writes the report on standard output, and nothing else
/// there (no file named `-`).
#[test]
fn json_dash_is_standard_output() {
    let tmp = tempfile::tempdir().unwrap();
    let d = folder(tmp.path(), "two", "data/2dof", &["run01.txt", "run02.txt"]);
    let (stdout, _) = out_err(
        spacearm().current_dir(tmp.path()).args([
            "diagnose",
            "two",
            "--experiment",
            "2dof",
            "--no-figures",
            "--json",
            "-",
            "--out",
            "o",
        ]),
        true,
    );
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("{e}: {stdout}"));
    assert!(v["effects"].is_array() && v["written_by"].is_string(), "{v}");
    assert!(!tmp.path().join("-").exists());
    assert!(d.join("run01.txt").exists());
}

/// `simulate --runs` has an upper bound, as the sweep's variants have: a
/// billion runs is refused at once (it was killed at 24.4 GB).
#[test]
fn simulate_runs_has_an_upper_bound() {
    let tmp = tempfile::tempdir().unwrap();
    let t0 = std::time::Instant::now();
    let err = stderr_of_failure(
        spacearm()
            .args(["simulate", "--experiment", "2dof", "--runs", "1000000000", "--out"])
            .arg(tmp.path().join("o")),
    );
    assert!(err.contains("expected at most 10000"), "{err}");
    assert!(t0.elapsed().as_secs() < 10);
    assert!(!tmp.path().join("o").exists());
}

/// A folder no output can be written to: a read-only folder for a user,
/// or a kernel file system when the tests run as root (who can write a
/// read-only folder).
fn unwritable(tmp: &Path) -> Option<PathBuf> {
    use std::os::unix::fs::PermissionsExt;
    let d = tmp.join("ro");
    std::fs::create_dir_all(&d).unwrap();
    std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o555)).unwrap();
    if std::fs::write(d.join("probe"), b"x").is_err() {
        return Some(d);
    }
    let sys = PathBuf::from("/sys");
    (sys.is_dir() && std::fs::write(sys.join("spacearm-probe"), b"x").is_err()).then_some(sys)
}

/// Outputs are checked as writable before the work starts: a read-only
/// --out fails at once, and a read-only --json fails before anything of
/// --out is written.
#[test]
fn outputs_are_checked_as_writable_before_the_work() {
    let tmp = tempfile::tempdir().unwrap();
    let Some(ro) = unwritable(tmp.path()) else {
        panic!("no unwritable folder to test with");
    };
    let err = stderr_of_failure(
        spacearm()
            .args(["analyze", "data/2dof", "--no-figures", "--out"])
            .arg(ro.join("out")),
    );
    assert!(
        err.contains("cannot be written") && err.contains("before any work"),
        "{err}"
    );
    let out = tmp.path().join("o");
    let err = stderr_of_failure(
        spacearm()
            .args(["diagnose", "data/2dof", "--no-figures", "--json"])
            .arg(ro.join("d.json"))
            .arg("--out")
            .arg(&out),
    );
    assert!(err.contains("d.json: cannot be written"), "{err}");
    assert!(!out.exists(), "--out was written");
}

/// A bad --columns or --params applies to every folder: one error that
/// says so, not "(this folder is skipped; the others go on)" per folder.
#[test]
fn a_bad_global_columns_or_params_file_says_it_is_global() {
    let tmp = tempfile::tempdir().unwrap();
    let bad = tmp.path().join("bad.toml");
    std::fs::write(&bad, "joints = 2\n[[column]]\nindex = 1\nquantity = \"time\"\n").unwrap();
    for flag in ["--columns", "--params"] {
        let err = stderr_of_failure(
            spacearm()
                .args(["analyze", "data/1dof", "data/2dof", "--no-figures", flag])
                .arg(&bad)
                .arg("--out")
                .arg(tmp.path().join("o")),
        );
        assert!(err.contains(&format!("{flag} applies to every folder given")), "{err}");
        assert!(!err.contains("this folder is skipped"), "{err}");
        assert_eq!(err.matches("bad.toml").count(), 1, "{err}");
    }
}

/// A time stamp of 1e308 is printed readably (not 300 digits) and blamed
/// on its own line, not on the line after it.
#[test]
fn a_1e308_time_stamp_is_readable_and_blamed_on_its_line() {
    let tmp = tempfile::tempdir().unwrap();
    let d = folder(tmp.path(), "runs", "data/clean/2dof", &["run01.txt"]);
    set_field(&d.join("run01.txt"), 150, 1, "1e308");
    let err = stderr_of_failure(&mut analyze(&d, &tmp.path().join("o")));
    assert!(
        err.contains("run01.txt, line 150: time 1e308 s lies ahead of the next line's"),
        "{err}"
    );
    assert!(!err.contains("000000000000"), "{err}");
    // At the end of the run it is a gap, also readable.
    let d = folder(tmp.path(), "end", "data/clean/2dof", &["run01.txt"]);
    let n = std::fs::read_to_string(d.join("run01.txt")).unwrap().lines().count();
    set_field(&d.join("run01.txt"), n, 1, "1e308");
    let err = stderr_of_failure(&mut analyze(&d, &tmp.path().join("o2")));
    assert!(
        err.contains(&format!("line {n}: the time stamp jumps")) && err.contains("to 1e308 s"),
        "{err}"
    );
    assert!(!err.contains("000000000000"), "{err}");
}

/// `integrate` on SPOT's logs, which have no current and no joint angle
/// before the power-on, says no torque law can be integrated, instead of
/// advising `--torque fitted` (which failed the same way).
#[test]
fn integrate_on_spot_does_not_advise_a_torque_that_fails_too() {
    let tmp = tempfile::tempdir().unwrap();
    let err = stderr_of_failure(
        spacearm()
            .args([
                "integrate",
                "data/spot",
                "--params",
                "params/spot/red.toml",
                "--columns",
                "params/columns/spot-red.toml",
                "--no-figures",
                "--out",
            ])
            .arg(tmp.path().join("o")),
    );
    assert!(!err.contains("--torque fitted"), "{err}");
    assert!(err.contains("cannot be integrated"), "{err}");
}

/// The README's SPOT commands from another folder: a missing `params/…`
/// or `data/…` path names its `bundled:` twin, and the `bundled:` form
/// works.
#[test]
fn a_missing_repository_path_suggests_its_bundled_twin() {
    let tmp = tempfile::tempdir().unwrap();
    let mut c = Command::cargo_bin("spacearm").unwrap();
    let err = stderr_of_failure(c.current_dir(tmp.path()).args([
        "diagnose",
        "data/spot",
        "--params",
        "params/spot/red.toml",
        "--columns",
        "params/columns/spot-red.toml",
        "--no-figures",
    ]));
    assert!(err.contains("bundled:/params/spot/red.toml"), "{err}");
    let mut c = Command::cargo_bin("spacearm").unwrap();
    let err = stderr_of_failure(c.current_dir(tmp.path()).args([
        "diagnose",
        "data/spot",
        "--params",
        "bundled:/params/spot/red.toml",
        "--columns",
        "bundled:/params/columns/spot-red.toml",
        "--no-figures",
    ]));
    assert!(
        err.contains("data/spot: no such folder of runs") && err.contains("bundled:/data/spot"),
        "{err}"
    );
    let mut c = Command::cargo_bin("spacearm").unwrap();
    let (stdout, _) = out_err(
        c.current_dir(tmp.path()).args([
            "diagnose",
            "bundled:/data/spot",
            "--params",
            "bundled:/params/spot/red.toml",
            "--columns",
            "bundled:/params/columns/spot-red.toml",
            "--no-figures",
            "--out",
            "o",
        ]),
        true,
    );
    assert!(stdout.contains("3 runs"), "{stdout}");
}

/// Every command stops on SIGINT whatever disposition it inherited: each
/// is started from a shell that ignores SIGINT (`trap '' INT`, inherited
/// across `exec`), sent SIGINT while it works, and must exit with 130
/// within seconds instead of running to completion with status 0.
#[test]
fn sigint_stops_every_command_even_when_inherited_as_ignored() {
    let tmp = tempfile::tempdir().unwrap();
    let bin = assert_cmd::cargo::cargo_bin("spacearm");
    let commands: [(&str, String); 4] = [
        (
            "simulate",
            format!(
                "simulate --experiment 2dof --runs 5000 --seed 1 -q --out {}",
                tmp.path().join("s").display()
            ),
        ),
        (
            "diagnose",
            format!(
                "diagnose data/1dof data/2dof data/thruster --no-figures -q --out {}",
                tmp.path().join("d").display()
            ),
        ),
        (
            "integrate",
            format!(
                "integrate data/1dof data/2dof data/thruster --no-figures -q --out {}",
                tmp.path().join("i").display()
            ),
        ),
        (
            "sweep",
            format!(
                "sweep data/2dof --variants params/variants-mc-10k.toml --level accel --no-figures -q --out {}",
                tmp.path().join("w").display()
            ),
        ),
    ];
    for (name, args) in commands {
        let mut child = std::process::Command::new("sh")
            .current_dir(repo("."))
            .arg("-c")
            .arg(format!("trap '' INT; exec '{}' {args}", bin.display()))
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(1500));
        assert!(child.try_wait().unwrap().is_none(), "{name} ended before the signal");
        let kill = std::process::Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .status()
            .unwrap();
        assert!(kill.success());
        let t0 = std::time::Instant::now();
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            if t0.elapsed().as_secs() > 20 {
                let _ = child.kill();
                panic!("{name} did not stop on SIGINT");
            }
            std::thread::sleep(std::time::Duration::from_millis(50));
        };
        assert_eq!(status.code(), Some(130), "{name}: {status:?}");
    }
}
