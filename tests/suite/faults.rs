//! Real-world faults (issue 20): a glitched line, a duplicated run or an
//! absurd parameter must never become physics. Each case of the issue's
//! table is built here from the bundled data, small and fast: the glitch
//! is found per line and taken out (or the run refused), copies of a run
//! count once, a vehicle beyond the stated bounds is refused with its key,
//! value and bound, and a diagnosis does not rest on any of them.

use crate::support;

use assert_cmd::Command;
use serde_json::Value;
use spacearm::recording::{ExperimentOverrides, list_runs_for, read_run_in, resolve};
use std::path::{Path, PathBuf};
use support::repo;

fn spacearm() -> Command {
    let mut c = Command::cargo_bin("spacearm").unwrap();
    c.current_dir(repo("."));
    c
}

fn run(c: &mut Command) -> (bool, String, String) {
    let o = c.output().unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// A folder `name` under `tmp` with copies of the runs `runs` of the
/// repository folder `from`.
fn folder(tmp: &Path, name: &str, from: &str, runs: &[&str]) -> PathBuf {
    let d = tmp.join(name);
    std::fs::create_dir_all(&d).unwrap();
    for r in runs {
        std::fs::copy(repo(from).join(r), d.join(r)).unwrap();
    }
    d
}

/// Edit field `field` (1-based) of lines `lines` (1-based) of a run.
fn edit(file: &Path, lines: std::ops::RangeInclusive<usize>, field: usize, f: impl Fn(f64) -> f64) {
    let text = std::fs::read_to_string(file).unwrap();
    let out: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if !lines.contains(&(i + 1)) {
                return l.to_string();
            }
            let mut v: Vec<String> = l.split('\t').map(str::to_string).collect();
            v[field - 1] = format!("{}", f(v[field - 1].parse::<f64>().unwrap()));
            v.join("\t")
        })
        .collect();
    std::fs::write(file, out.join("\n") + "\n").unwrap();
}

const RUNS: [&str; 10] = [
    "run01.txt",
    "run02.txt",
    "run03.txt",
    "run04.txt",
    "run05.txt",
    "run06.txt",
    "run07.txt",
    "run08.txt",
    "run09.txt",
    "run10.txt",
];

/// Per run and channel, a statistic of summary.csv.
fn stat(summary: &Path, run: &str, channel: &str, column: &str) -> f64 {
    let text = std::fs::read_to_string(summary).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == column).unwrap();
    lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .find(|f| f[0] == run && f[1] == channel)
        .map(|f| f[col].parse().unwrap())
        .unwrap_or_else(|| panic!("{run} {channel}"))
}

/// Case 1: one line of one run has q1 jump by +50 rad (an encoder glitch).
/// The line is flagged with its file, line, field and size, taken out, and
/// the run's chapter-4 residuals are those of the clean run (they were
/// 24,391 m/s² on cm_y and 82,699 rad/s² on θ̈).
#[test]
fn an_encoder_glitch_of_50_rad_is_taken_out_and_listed() {
    let tmp = tempfile::tempdir().unwrap();
    let clean = folder(tmp.path(), "clean", "data/2dof", &RUNS[..3]);
    let bad = folder(tmp.path(), "bad", "data/2dof", &RUNS[..3]);
    edit(&bad.join("run02.txt"), 200..=200, 9, |q| q + 50.0);
    let out = tmp.path().join("o");
    let (ok, stdout, stderr) = run(spacearm()
        .args(["analyze", "--no-figures", "--experiment", "2dof", "--out"])
        .arg(&out)
        .arg(&clean)
        .arg(&bad));
    assert!(ok, "{stderr}");
    assert!(
        stderr.contains("run02.txt, line 200 (field 9, joint 1 angle): 50 rad off"),
        "{stderr}"
    );
    assert!(stdout.contains("3 run(s) analysed, 0 skipped"), "{stdout}");
    let md = std::fs::read_to_string(out.join("bad/summary.md")).unwrap();
    assert!(
        md.contains("## Physically impossible samples") && md.contains("line 200 (field 9, joint 1 angle)"),
        "{md}"
    );
    for (channel, column) in [
        ("cm_y", "rms_observed"),
        ("theta_dd", "rms_difference"),
        ("q1_dd", "rms_difference"),
    ] {
        let a = stat(&out.join("clean/summary.csv"), "run02", channel, column);
        let b = stat(&out.join("bad/summary.csv"), "run02", channel, column);
        assert!((a - b).abs() <= 0.05 * a, "{channel}: clean {a}, glitched {b}");
    }
}

/// Case 2: that run among 9 good ones. The diagnosis names the same
/// effects (with the same joints) as the 9 good runs alone, and lists the
/// glitch in its report and JSON.
#[test]
fn a_glitched_run_among_nine_good_ones_changes_no_named_effect() {
    let tmp = tempfile::tempdir().unwrap();
    let good: Vec<&str> = RUNS.iter().copied().filter(|r| *r != "run05.txt").collect();
    let nine = folder(tmp.path(), "nine", "data/2dof", &good);
    let ten = folder(tmp.path(), "ten", "data/2dof", &RUNS);
    edit(&ten.join("run05.txt"), 200..=200, 9, |q| q + 50.0);
    let named = |dir: &Path, out: &str| -> (Vec<String>, Value) {
        let (ok, stdout, stderr) = run(spacearm()
            .args([
                "diagnose",
                "--no-figures",
                "--experiment",
                "2dof",
                "-q",
                "--json",
                "-",
                "--out",
            ])
            .arg(tmp.path().join(out))
            .arg(dir));
        assert!(ok, "{stderr}");
        let v: Value = serde_json::from_str(&stdout).unwrap();
        let mut ids: Vec<String> = v["effects"]
            .as_array()
            .unwrap()
            .iter()
            .map(|e| {
                format!(
                    "{}{}",
                    e["id"].as_str().unwrap(),
                    e.get("joint").map(|j| j.to_string()).unwrap_or_default()
                )
            })
            .collect();
        ids.sort();
        (ids, v)
    };
    let (a, _) = named(&nine, "o9");
    let (b, v) = named(&ten, "o10");
    assert!(!a.is_empty());
    assert_eq!(a, b, "the glitched run changes what is named");
    let g = v["glitches"].as_array().unwrap();
    assert_eq!(g.len(), 1, "{g:?}");
    assert_eq!((g[0]["line"].as_u64(), g[0]["field"].as_u64()), (Some(200), Some(9)));
    assert!((g[0]["size"].as_f64().unwrap() - 50.0).abs() < 0.01);
    let md = std::fs::read_to_string(tmp.path().join("o10/ten/report.md")).unwrap();
    assert!(md.contains("## Physically impossible samples"), "{md}");
}

/// A joint that jumps by 50 rad and stays cannot be repaired: the run is
/// refused, naming the line, the field, the size and the bound.
#[test]
fn a_joint_that_jumps_and_stays_refuses_the_run() {
    let tmp = tempfile::tempdir().unwrap();
    let d = folder(tmp.path(), "runs", "data/2dof", &RUNS[..2]);
    edit(&d.join("run02.txt"), 200..=433, 9, |q| q + 50.0);
    let (ok, stdout, stderr) = run(spacearm()
        .args(["analyze", "--no-figures", "--experiment", "2dof", "--out"])
        .arg(tmp.path().join("o"))
        .arg(&d));
    assert!(ok, "{stderr}");
    assert!(stdout.contains("1 run(s) analysed, 1 skipped"), "{stdout}");
    assert!(
        stderr.contains("run02.txt, line 200, field 9 (joint 1 angle): changes by 50")
            && stderr.contains("cannot be used"),
        "{stderr}"
    );
    let (ok, _, stderr) = run(spacearm()
        .args(["analyze", "--no-figures", "--experiment", "2dof", "--strict", "--out"])
        .arg(tmp.path().join("o2"))
        .arg(&d));
    assert!(!ok && stderr.contains("line 200, field 9"), "{stderr}");
}

/// A pose that leaves for one line and a current spike beyond the drive's
/// limit are taken out too: the pose as a vision dropout, the current as
/// an unknown reading.
#[test]
fn a_pose_spike_and_a_current_spike_are_taken_out() {
    let tmp = tempfile::tempdir().unwrap();
    let d = folder(tmp.path(), "runs", "data/2dof", &RUNS[..2]);
    edit(&d.join("run01.txt"), 300..=300, 2, |x| x + 200.0); // base x, mm
    edit(&d.join("run02.txt"), 250..=251, 13, |_| 30.0); // current 1, A
    let out = tmp.path().join("o");
    let (ok, _, stderr) = run(spacearm()
        .args(["analyze", "--no-figures", "--experiment", "2dof", "--out"])
        .arg(&out)
        .arg(&d));
    assert!(ok, "{stderr}");
    assert!(
        stderr.contains("run01.txt, line 300 (field 2, base x") && stderr.contains("vision dropout"),
        "{stderr}"
    );
    assert!(
        stderr.contains("run02.txt, lines 250–251 (field 13, current of joint 1): 30 A off"),
        "{stderr}"
    );
    let calc = stat(&out.join("runs/summary.csv"), "run02", "q1_dd", "rms_calculated");
    assert!(calc < 100.0, "q̈1 calculated RMS {calc} rad/s²");
}

/// The checks work for every layout: a joint glitch in a SPOT log, read
/// through its column map, is found and named by its file line.
#[test]
fn a_glitch_in_a_spot_log_is_found_through_its_column_map() {
    let tmp = tempfile::tempdir().unwrap();
    let dst = tmp.path().join("spot");
    let run = "ExperimentData_RED_2023_4_7_11_26/ExpLog1";
    std::fs::create_dir_all(dst.join("ExperimentData_RED_2023_4_7_11_26")).unwrap();
    let text = std::fs::read_to_string(repo("data/spot").join(run)).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let k = lines.len() - 40;
    let mut f: Vec<String> = lines[k].split(',').map(str::to_string).collect();
    f[64] = format!("{}", f[64].parse::<f64>().unwrap() + 50.0);
    lines[k] = f.join(",");
    std::fs::write(dst.join(run), lines.join("\n") + "\n").unwrap();
    let o = ExperimentOverrides {
        params: Some(repo("params/spot/red.toml")),
        columns: Some(repo("params/columns/spot-red.toml")),
        ..Default::default()
    };
    let e = resolve(&dst, &o, &repo("params/abv.toml")).unwrap();
    let params = e.load_params(&dst).unwrap();
    let mut rec = read_run_in(&dst, &dst.join(run), &e.columns).unwrap();
    spacearm::analysis::run_model_repaired(&params, &e, &mut rec).unwrap();
    assert_eq!(rec.glitches.len(), 1, "{:?}", rec.glitches);
    let g = &rec.glitches[0];
    assert_eq!(
        (g.line, g.field, g.channel.as_str()),
        (k + 1, Some(65), "joint 1 angle")
    );
    assert!((g.size - 50.0).abs() < 1e-6);
}

/// Every run of the folders, through the glitch checks: the glitches.
fn glitches_of(dirs: &[PathBuf], o: &ExperimentOverrides) -> (usize, Vec<String>) {
    let mut runs = 0;
    let mut found = Vec::new();
    for d in dirs {
        let e = resolve(d, o, &repo("params/abv.toml")).unwrap();
        let params = e.load_params(d).unwrap();
        for p in list_runs_for(d, &e.columns).unwrap() {
            let Ok(mut rec) = read_run_in(d, &p, &e.columns) else {
                continue;
            };
            match spacearm::analysis::run_model_repaired(&params, &e, &mut rec) {
                Ok(_) => found.extend(rec.glitches.iter().map(|g| g.describe())),
                Err(e) => found.push(e),
            }
            runs += 1;
        }
    }
    (runs, found)
}

fn subfolders(root: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir() && p.file_name().is_some_and(|n| n != "clean" && n != "spot"))
        .collect();
    v.sort();
    v
}

/// The defaults never flag the bundled data, its clean twins, the
/// independent simulator's samples or the SPOT excerpt.
#[test]
fn the_bundled_data_and_the_samples_have_no_glitch() {
    let mut dirs = subfolders(&repo("data"));
    dirs.extend(subfolders(&repo("data/clean")));
    dirs.extend(subfolders(&support::samples()));
    let (runs, found) = glitches_of(&dirs, &ExperimentOverrides::default());
    assert!(runs >= 75, "{runs} runs");
    assert!(found.is_empty(), "{found:#?}");
    let spot = ExperimentOverrides {
        params: Some(repo("params/spot/red.toml")),
        columns: Some(repo("params/columns/spot-red.toml")),
        ..Default::default()
    };
    let (runs, found) = glitches_of(&[repo("data/spot")], &spot);
    assert_eq!(runs, 3);
    assert!(found.is_empty(), "{found:#?}");
}

/// The same on the shared recordings outside the repository
/// (`../shared/samples`, `samples2` and SPOT's 29 real logs);
/// `cargo test --test suite faults:: -- --ignored` runs it where they are
/// (`SPACEARM_SHARED=/path/to/shared` when they are elsewhere).
#[test]
#[ignore = "needs ../shared"]
fn the_shared_recordings_have_no_glitch() {
    // Beside the repository, or where SPACEARM_SHARED says (a worktree).
    let shared = std::env::var_os("SPACEARM_SHARED").map_or_else(|| repo("../shared"), PathBuf::from);
    let mut dirs = subfolders(&shared.join("samples"));
    dirs.extend(subfolders(&shared.join("samples2")));
    let (runs, found) = glitches_of(&dirs, &ExperimentOverrides::default());
    assert!(runs >= 100, "{runs}");
    assert!(found.is_empty(), "{found:#?}");
    let spot = ExperimentOverrides {
        params: Some(repo("params/spot/red.toml")),
        columns: Some(repo("params/columns/spot-red.toml")),
        ..Default::default()
    };
    let (runs, found) = glitches_of(&[shared.join("spot/logs")], &spot);
    // 25: the unpowered 2023-03-26 11:07 ExpLog is read since issue 18.
    assert_eq!(runs, 25);
    assert!(found.is_empty(), "{found:#?}");
}

/// Case 3: 500 copies of one run (hard links) are one run: the diagnosis
/// refuses a single run at once (it found "tether 0.92 ± 0.04 N/m" after
/// 278 s), the analysis uses one copy and says the others are copies on
/// one line, and --strict refuses the folder.
#[test]
fn five_hundred_copies_of_a_run_are_one_run() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path().join("copies");
    std::fs::create_dir_all(&d).unwrap();
    let src = d.join("run000.txt");
    std::fs::copy(repo("data/2dof/run01.txt"), &src).unwrap();
    for i in 1..500 {
        std::fs::hard_link(&src, d.join(format!("run{i:03}.txt"))).unwrap();
    }
    let t0 = std::time::Instant::now();
    let (ok, stdout, stderr) = run(spacearm()
        .args(["diagnose", "--no-figures", "--experiment", "2dof", "--out"])
        .arg(tmp.path().join("o"))
        .arg(&d));
    assert!(!ok, "{stdout}");
    assert!(
        stderr.contains("at least two good runs") && stderr.contains("found 1"),
        "{stderr}"
    );
    assert!(stderr.contains("(499 runs): the same content as"), "{stderr}");
    assert!(!stdout.contains("tether") && !stderr.contains("tether"));
    assert!(stderr.lines().count() < 10, "one line for the copies: {stderr}");
    // The analysis: one run used, the copies listed on one line.
    let (ok, stdout, stderr) = run(spacearm()
        .args(["analyze", "--no-figures", "--experiment", "2dof", "--out"])
        .arg(tmp.path().join("a"))
        .arg(&d));
    assert!(ok, "{stderr}");
    assert!(stdout.contains("1 run(s) analysed, 499 skipped"), "{stdout}");
    let md = std::fs::read_to_string(tmp.path().join("a/copies/summary.md")).unwrap();
    assert_eq!(md.matches("the same content as").count(), 1, "{md}");
    assert!(t0.elapsed().as_secs() < 60, "{:?}", t0.elapsed());
    let (ok, _, stderr) = run(spacearm()
        .args(["analyze", "--no-figures", "--experiment", "2dof", "--strict", "--out"])
        .arg(tmp.path().join("s"))
        .arg(&d));
    assert!(
        !ok && stderr.contains("--strict") && stderr.contains("the same content as"),
        "{stderr}"
    );
}

/// The vehicle file with one value replaced.
fn vehicle_with(tmp: &Path, from: &str, to: &str) -> PathBuf {
    let text = std::fs::read_to_string(repo("params/abv.toml")).unwrap();
    assert!(text.contains(from), "{from}");
    let p = tmp.join(format!("v{}.toml", text.len() % 97 + to.len()));
    std::fs::write(&p, text.replacen(from, to, 1)).unwrap();
    p
}

/// Cases 4 and 5: a huge or tiny mass, inertia or geometry is refused by
/// `params`, `analyze` and `diagnose`, with the file, key, value (readable,
/// never 300 digits) and bound; the analysis does not run on it.
#[test]
fn absurd_parameters_are_refused_with_key_value_and_bound() {
    let tmp = tempfile::tempdir().unwrap();
    for (from, to, key, value) in [
        ("mass = 4.189", "mass = 1e308", "link[1].mass", "1e308"),
        ("mass = 4.189", "mass = 1e-300", "link[1].mass", "1e-300"),
        ("inertia = 0.0135", "inertia = 1e-300", "link[1].inertia", "1e-300"),
        ("inertia = 0.251", "inertia = 1e300", "link[0].inertia", "1e300"),
        ("next = [0.210, 0.0]", "next = [1e6, 0.0]", "link[1].next", "[1e6, 0]"),
        (
            "torque_constant = 6.0",
            "torque_constant = 1e9",
            "joint[0].torque_constant",
            "1e9",
        ),
    ] {
        let p = vehicle_with(tmp.path(), from, to);
        let (ok, stdout, stderr) = run(spacearm().args(["params", "--params"]).arg(&p));
        assert!(!ok, "{to}: {stdout}");
        assert!(
            stderr.contains(&format!("`{key}` = {value}"))
                && stderr.contains("expected")
                && (stderr.contains(" to ") || stderr.contains("at most")),
            "{to}: {stderr}"
        );
        assert!(stderr.len() < 600, "{to}: {stderr}");
    }
    let huge = vehicle_with(tmp.path(), "next = [0.210, 0.0]", "next = [210.0, 0.0]");
    for cmd in ["analyze", "diagnose"] {
        let (ok, _, stderr) = run(spacearm()
            .args([cmd, "data/2dof", "--no-figures", "--out"])
            .arg(tmp.path().join(cmd))
            .arg("--params")
            .arg(&huge));
        assert!(!ok, "{cmd}");
        assert!(
            stderr.contains("link[1].next") && stderr.contains("at most 10 m"),
            "{cmd}: {stderr}"
        );
        assert!(!tmp.path().join(cmd).exists(), "{cmd} wrote outputs");
    }
}

/// The stated bounds pass every vehicle the repository ships and every
/// variant of its variants files (the thesis's sets, the grid, the 10⁴
/// Monte Carlo draws).
#[test]
fn every_shipped_parameter_file_and_variant_is_plausible() {
    for v in ["params/abv.toml", "params/spot/red.toml"] {
        spacearm::params::Params::load(&repo(v)).unwrap_or_else(|e| panic!("{e}"));
    }
    let abv = repo("params/abv.toml");
    let text = std::fs::read_to_string(&abv).unwrap();
    let table: toml::Table = text.parse().unwrap();
    for f in [
        "params/variants-thesis.toml",
        "params/variants-grid-example.toml",
        "params/variants-mc-10k.toml",
    ] {
        let file = spacearm::sweep::variants::VariantsFile::load(&repo(f)).unwrap();
        let set = file.expand(&table, &abv).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(!set.variants.is_empty());
        for v in &set.variants {
            spacearm::params::Params::from_str_with_overrides(&text, &abv, &v.overrides)
                .unwrap_or_else(|e| panic!("{f}, {}: {e}", v.name));
        }
    }
    // A sweep's override is held to the same bounds, with the same error.
    let e = spacearm::params::Params::from_str_with_overrides(
        &text,
        &abv,
        &[("link[1].mass".into(), toml::Value::Float(1e308))],
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("`link[1].mass` = 1e308: expected a mass in kg from 0.001 to 1000"),
        "{e}"
    );
}

/// Case 6: `--check-on` the same runs is refused before any work, for the
/// full and the torque-free diagnosis: the same folder, or a copy of its
/// runs under other names.
#[test]
fn check_on_the_same_runs_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let d = folder(tmp.path(), "a", "data/2dof", &RUNS[..2]);
    let copy = tmp.path().join("b");
    std::fs::create_dir_all(&copy).unwrap();
    std::fs::copy(d.join("run01.txt"), copy.join("other.txt")).unwrap();
    std::fs::copy(repo("data/2dof/run03.txt"), copy.join("run03.txt")).unwrap();
    for check in [&d, &copy] {
        let (ok, _, stderr) = run(spacearm()
            .args(["diagnose", "--no-figures", "--experiment", "2dof", "--out"])
            .arg(tmp.path().join("o"))
            .arg(&d)
            .arg("--check-on")
            .arg(check));
        assert!(!ok, "{}", check.display());
        assert!(
            stderr.contains("--check-on") && stderr.contains("needs other runs"),
            "{stderr}"
        );
        assert!(!tmp.path().join("o").exists());
    }
    // The torque-free diagnosis: SPOT's excerpt against a copy of it.
    let spot_copy = tmp.path().join("spot");
    copy_tree(&repo("data/spot"), &spot_copy);
    let (ok, _, stderr) = run(spacearm()
        .args([
            "diagnose",
            "data/spot",
            "--no-figures",
            "--params",
            "params/spot/red.toml",
            "--columns",
            "params/columns/spot-red.toml",
            "--out",
        ])
        .arg(tmp.path().join("o"))
        .arg("--check-on")
        .arg(&spot_copy));
    assert!(!ok);
    assert!(stderr.contains("3 of its 3 run(s) are runs of data/spot"), "{stderr}");
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let dst = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_tree(&p, &dst);
        } else {
            std::fs::copy(&p, &dst).unwrap();
        }
    }
}

/// No jackknife σ from fewer runs than its rule needs: with two runs the
/// full diagnosis reports none (null), never a 0.
#[test]
fn two_runs_give_no_jackknife_sigma() {
    let tmp = tempfile::tempdir().unwrap();
    let d = folder(tmp.path(), "two", "data/2dof", &RUNS[..2]);
    let (ok, stdout, stderr) = run(spacearm()
        .args([
            "diagnose",
            "--no-figures",
            "--experiment",
            "2dof",
            "-q",
            "--json",
            "-",
            "--out",
        ])
        .arg(tmp.path().join("o"))
        .arg(&d));
    assert!(ok, "{stderr}");
    let v: Value = serde_json::from_str(&stdout).unwrap();
    for e in v["effects"].as_array().unwrap() {
        for s in e["evidence"]["sigma_jackknife"].as_array().unwrap() {
            assert!(s.is_null(), "{e}");
        }
    }
}
