//! The thrust check of the thruster-controlled phase
//! (`spacearm::thrusters::measure`):
//!
//! * physics: synthetic SPOT logs, written in the lab's 81-field format and
//!   read by the real reader and column map, with a known piecewise
//!   commanded force, the system CM moving as (ratio × F/M) delayed by a
//!   lag, PhaseSpace-like stamps (16-Hz frames under 20-Hz lines, so one
//!   line in five holds its pose), position noise, 10-µm rounding, a few
//!   glitches and the arm moving: the ratio (1.0 and 0.8) and the lag are
//!   recovered within their σ, and the σ is calibrated over many runs;
//! * the system CM's sign convention, against an independent computation
//!   from the lab's link geometry;
//! * the controlled phase and its zero gaps;
//! * the excerpt `data/spot` (16 controlled lines per run) says "too short
//!   to measure" for every run, and `spacearm analyze` on it exits 0 and
//!   writes `thrust.json`.

#![allow(clippy::needless_range_loop)]

use crate::support;

use std::f64::consts::FRAC_PI_2;
use std::path::{Path, PathBuf};

use assert_cmd::Command;
use spacearm::model::{Assembly, Model};
use spacearm::params::Params;
use spacearm::recording::{BaseWrench, ColumnMap, Recording, read_run_in};
use spacearm::rng::Rng;
use spacearm::thrusters::measure::{
    FolderThrust, RunThrust, ThrustOptions, ThrustStatus, analyze_run_thrust, controlled_phase, system_cm,
};
use support::repo;

fn map() -> ColumnMap {
    ColumnMap::load(&repo("params/columns/spot-red.toml")).expect("the SPOT map loads")
}

fn red() -> (Params, Model) {
    let p = Params::load(&repo("params/spot/red.toml")).expect("params/spot/red.toml loads");
    let m = Model::new(&p, &Assembly::default()).unwrap();
    (p, m)
}

// The lab's geometry (params/spot/red.toml, from Run_Initializer.m), used
// here independently of the model's barycentric vectors.
const M0: f64 = 11.211;
const MASS: [f64; 3] = [0.345, 0.335, 0.111];
const CM_AT: [f64; 3] = [0.196822, 0.198152, 0.062097];
const NEXT_AT: [f64; 3] = [0.3045, 0.3045, 0.08725];
const SHOULDER: [f64; 2] = [0.07194502322063973, 0.2394241291803765];

fn total_mass() -> f64 {
    M0 + MASS.iter().sum::<f64>()
}

/// Σ mᵢ (rᵢ − r₀) / M: the system CM relative to the base CM, Table frame,
/// from the link geometry directly (link k along π/2 + θ + q₁ + … + q_k).
fn cm_offset(theta: f64, q: [f64; 3]) -> [f64; 2] {
    let (c, s) = (theta.cos(), theta.sin());
    let mut j = [c * SHOULDER[0] - s * SHOULDER[1], s * SHOULDER[0] + c * SHOULDER[1]];
    let mut angle = theta + FRAC_PI_2;
    let mut sum = [0.0; 2];
    for k in 0..3 {
        angle += q[k];
        let u = [angle.cos(), angle.sin()];
        for ax in 0..2 {
            sum[ax] += MASS[k] * (j[ax] + CM_AT[k] * u[ax]);
            j[ax] += NEXT_AT[k] * u[ax];
        }
    }
    [sum[0] / total_mass(), sum[1] / total_mass()]
}

/// A synthetic SPOT run.
#[derive(Debug, Clone)]
struct Synth {
    seed: u64,
    /// Delivered / commanded.
    ratio: f64,
    /// The CM's acceleration follows the command this much later (s).
    lag: f64,
    /// Position noise of each frame, σ (m).
    noise: f64,
    /// Duration of the controlled phase (s).
    phase: f64,
    /// Frames given a 5-mm jump.
    glitches: usize,
    /// A steady acceleration beside the thrust (the table's tilt, m/s²).
    tilt: [f64; 2],
    /// The force is one constant value instead of piecewise.
    constant: bool,
}

impl Default for Synth {
    fn default() -> Self {
        Synth {
            seed: 1,
            ratio: 1.0,
            lag: 0.3,
            noise: 2e-4,
            phase: 120.0,
            glitches: 4,
            tilt: [1.5e-3, -1.0e-3],
            constant: false,
        }
    }
}

const LINE: f64 = 0.05; // logger: 20 Hz
const FRAME: f64 = 0.0625; // PhaseSpace: 16 Hz
const H: f64 = 0.0005; // integration step: divides LINE, FRAME and the lags used
const PS_START: f64 = 2.0; // PhaseSpace's first frame (lines before: Time_s = 0)
const POWER_ON: f64 = 10.0;
const THRUST_ON: f64 = 15.0;

/// The log's text (81 fields a line, as the lab writes them).
fn synth_log(s: &Synth) -> String {
    let mut rng = Rng::new(s.seed);
    let m = total_mass();
    let end = THRUST_ON + s.phase + 3.0;
    let n_lines = (end / LINE).round() as usize;
    let thrust_on = (THRUST_ON / LINE).round() as usize;
    let thrust_off = ((THRUST_ON + s.phase) / LINE).round() as usize;
    // The command, per line, as a controller makes it: a PD law on the CM
    // towards targets that change every 5–15 s, plus a dither that changes
    // every 0.4–3 s, saturated at 0.3 N (or one constant force).
    let mut dither = vec![[0.0; 2]; n_lines];
    let mut target = vec![[0.0; 2]; n_lines];
    for ax in 0..2 {
        let mut i = thrust_on;
        while i < thrust_off {
            let len = (rng.range(0.4, 3.0) / LINE).round() as usize;
            let v = rng.range(-0.12, 0.12);
            for x in dither.iter_mut().take((i + len).min(thrust_off)).skip(i) {
                x[ax] = v;
            }
            i += len;
        }
        let mut i = thrust_on;
        while i < thrust_off {
            let len = (rng.range(5.0, 15.0) / LINE).round() as usize;
            let v = [1.2, 0.9][ax] + rng.range(-0.3, 0.3);
            for x in target.iter_mut().take((i + len).min(thrust_off)).skip(i) {
                x[ax] = v;
            }
            i += len;
        }
    }
    let (kp, kd) = (3.0, 8.4); // N/m, N s/m: ω = 0.5 rad/s, ζ = 0.7 for 12 kg
    let mut f = vec![[0.0; 2]; n_lines];
    // The CM, integrated on a fine grid; recorded at the frames.
    let steps = (end / H).round() as usize;
    let per_frame = (FRAME / H).round() as usize;
    let lag_steps = (s.lag / H).round() as usize;
    let per_line = (LINE / H).round() as usize;
    let first_frame = (PS_START / H).round() as usize;
    let mut x = [1.2, 0.9];
    let mut v = [0.0; 2];
    let mut frames: Vec<(f64, [f64; 2])> = Vec::new();
    for k in 0..=steps {
        if k >= first_frame && (k - first_frame).is_multiple_of(per_frame) {
            frames.push((k as f64 * H, x));
        }
        let i = k / per_line;
        if k.is_multiple_of(per_line) && (thrust_on..thrust_off).contains(&i) {
            for ax in 0..2 {
                f[i][ax] = if s.constant {
                    [0.02, -0.015][ax]
                } else {
                    let u = -kp * (x[ax] - target[i][ax]) - kd * v[ax] + dither[i][ax];
                    u.clamp(-0.3, 0.3)
                };
            }
        }
        let line = k.checked_sub(lag_steps).map(|j| j / per_line);
        let cmd = line.and_then(|l| f.get(l)).copied().unwrap_or([0.0; 2]);
        for ax in 0..2 {
            let tilt = if k as f64 * H >= THRUST_ON { s.tilt[ax] } else { 0.0 };
            let a = s.ratio * cmd[ax] / m + tilt;
            x[ax] += v[ax] * H + 0.5 * a * H * H;
            v[ax] += a * H;
        }
    }
    // Noise, glitches and rounding per frame.
    let glitch: Vec<usize> = (0..s.glitches)
        .map(|_| (rng.range(0.3, 0.9) * frames.len() as f64) as usize)
        .collect();
    let arm = |t: f64| -> [f64; 3] {
        if t < POWER_ON {
            return [0.0; 3];
        }
        [
            FRAC_PI_2 + 0.6 * (0.31 * t).sin(),
            FRAC_PI_2 + 0.5 * (0.23 * t + 1.0).sin(),
            0.3 * (0.5 * t).sin(),
        ]
    };
    let theta = |t: f64| 0.4 * (0.05 * t).sin() + 0.1;
    let round = |x: f64| (x * 1e5).round() / 1e5;
    let mut out = String::new();
    let mut next = 0; // the next frame to come
    for i in 0..n_lines {
        let t_line = i as f64 * LINE;
        while next < frames.len() && frames[next].0 <= t_line + 1e-9 {
            next += 1;
        }
        let frame = next.checked_sub(1);
        let mut fields = vec!["0".to_string(); 81];
        if let Some(k) = frame {
            let (tf, cm) = frames[k];
            // The pose at the frame's time: base CM = system CM − offset.
            let th = theta(tf);
            let off = cm_offset(th, arm(tf));
            // The noise of a frame is its own: a held line repeats it.
            let mut r = Rng::derive(s.seed, k as u64);
            let jump = if glitch.contains(&k) { 0.005 } else { 0.0 };
            let px = round(cm[0] - off[0] + s.noise * r.normal() + jump);
            let py = round(cm[1] - off[1] + s.noise * r.normal() - jump);
            fields[0] = format!("{tf:.5}");
            fields[4] = format!("{px}");
            fields[5] = format!("{py}");
            fields[6] = format!("{:.5}", th);
        }
        fields[1] = format!("{}", f[i][0]);
        fields[2] = format!("{}", f[i][1]);
        // The encoders at the line's time.
        let q = arm(t_line);
        for j in 0..3 {
            fields[64 + j] = format!("{:.6}", q[j]);
        }
        fields[80] = if t_line < POWER_ON { "0".into() } else { "1".into() };
        out += &fields.join(",");
        out.push('\n');
    }
    out
}

/// Write a synthetic run as `<dir>/Session/ExpLog<k>` and read it back.
fn synth_run(dir: &Path, k: usize, s: &Synth) -> Recording {
    let session = dir.join("ExperimentData_RED_synthetic");
    std::fs::create_dir_all(&session).unwrap();
    let p = session.join(format!("ExpLog{k}"));
    std::fs::write(&p, synth_log(s)).unwrap();
    read_run_in(dir, &p, &map()).expect("the synthetic log reads")
}

fn measured(r: &RunThrust) -> &spacearm::thrusters::measure::RatioFit {
    assert_eq!(r.status, ThrustStatus::Measured, "{}: {}", r.name, r.note);
    r.ratio().unwrap()
}

#[test]
fn the_synthetic_logs_look_like_spots() {
    let dir = tempfile::tempdir().unwrap();
    let rec = synth_run(dir.path(), 0, &Synth::default());
    // Held poses on about one line in five, as on SPOT.
    let held = rec.vision_dropouts() as f64 / rec.len() as f64;
    assert!((0.15..0.25).contains(&held), "{held}");
    assert!(rec.wrench.is_some() && !rec.current_recorded);
    // Aligned on the power-on, 10 s after the logger's start.
    let t = rec.realigned_time();
    assert!((t[0] + (POWER_ON - PS_START)).abs() < 0.1, "{}", t[0]);
}

#[test]
fn the_system_cm_matches_an_independent_computation_from_the_link_geometry() {
    let dir = tempfile::tempdir().unwrap();
    let s = Synth {
        noise: 0.0,
        glitches: 0,
        ..Synth::default()
    };
    let rec = synth_run(dir.path(), 0, &s);
    let (_, model) = red();
    let cm = system_cm(&model, &rec);
    let mut n = 0;
    for i in rec.align..rec.len() {
        if !cm[0][i].is_finite() {
            assert!(!rec.vision_ok(i));
            continue;
        }
        let q = [rec.q[0][i], rec.q[1][i], rec.q[2][i]];
        let off = cm_offset(rec.theta[i], q);
        let want = [rec.base_x[i] + off[0], rec.base_y[i] + off[1]];
        for ax in 0..2 {
            assert!(
                (cm[ax][i] - want[ax]).abs() < 1e-9,
                "line {i}: {} vs {}",
                cm[ax][i],
                want[ax]
            );
        }
        n += 1;
    }
    assert!(n > 1000, "{n}");
    // With the arm moving 0.5–0.6 rad, the base moves and the CM does not
    // (no force before the thrusters): the offset is not negligible.
    let i0 = rec.align + 10;
    let i1 = (rec.align..rec.len()).find(|&i| rec.realigned_time()[i] > 4.5).unwrap();
    let base_span = (rec.base_x[i0..i1]
        .iter()
        .filter(|x| x.is_finite())
        .cloned()
        .fold(f64::MIN, f64::max)
        - rec.base_x[i0..i1]
            .iter()
            .filter(|x| x.is_finite())
            .cloned()
            .fold(f64::MAX, f64::min))
    .abs();
    let cm_span = (cm[0][i0..i1]
        .iter()
        .filter(|x| x.is_finite())
        .cloned()
        .fold(f64::MIN, f64::max)
        - cm[0][i0..i1]
            .iter()
            .filter(|x| x.is_finite())
            .cloned()
            .fold(f64::MAX, f64::min))
    .abs();
    // (The CM moves a little: the encoders are read at the line's time,
    // the pose at its frame's, up to 62.5 ms earlier.)
    assert!(
        base_span > 5e-3 && cm_span < 0.05 * base_span,
        "base {base_span}, cm {cm_span}"
    );
}

#[test]
fn a_delivered_thrust_equal_to_the_command_is_recovered_with_its_lag() {
    let dir = tempfile::tempdir().unwrap();
    let s = Synth::default();
    let rec = synth_run(dir.path(), 0, &s);
    let (_, model) = red();
    let r = analyze_run_thrust(&model, &rec, &ThrustOptions::default());
    let a = measured(&r);
    assert!(
        (a.ratio - 1.0).abs() < 3.0 * a.ratio_sigma && a.ratio_sigma < 0.03,
        "{a:?}"
    );
    // The stamps are frame times, up to one frame before the line the
    // command is on: the fitted delay is the lag plus up to about half a frame.
    assert!((a.delay_s - s.lag).abs() <= 0.05, "{a:?}");
    assert!(a.ratio_at_zero_delay < a.ratio, "{a:?}");
    let v = r.velocity_change.as_ref().unwrap();
    assert!((v.ratio - 1.0).abs() < 3.0 * v.ratio_sigma.max(0.01), "{v:?}");
    // The glitches were found (each spoils its own pose).
    assert!(r.rejected_poses >= s.glitches, "{}", r.rejected_poses);
    let p = r.phase.as_ref().unwrap();
    assert!((p.duration - s.phase).abs() < 0.2, "{p:?}");
    assert!((p.t_start - (THRUST_ON - POWER_ON)).abs() < 0.1, "{p:?}");
    // The series for the figure.
    let ser = r.series.as_ref().unwrap();
    assert_eq!(ser.t.len(), r.windows);
    assert!(ser.t.windows(2).all(|w| w[1] > w[0]));
}

#[test]
fn a_thrust_of_0_8_of_the_command_is_recovered_as_0_8() {
    let dir = tempfile::tempdir().unwrap();
    let s = Synth {
        ratio: 0.8,
        seed: 7,
        lag: 0.45,
        ..Synth::default()
    };
    let rec = synth_run(dir.path(), 0, &s);
    let (_, model) = red();
    let r = analyze_run_thrust(&model, &rec, &ThrustOptions::default());
    let a = measured(&r);
    assert!(
        (a.ratio - 0.8).abs() < 3.0 * a.ratio_sigma && a.ratio_sigma < 0.03,
        "{a:?}"
    );
    assert!((a.delay_s - s.lag).abs() <= 0.05, "{a:?}");
    // The tilt is taken up by the intercepts, not by the ratio.
    assert!(a.intercept_rms > 5e-4 && a.intercept_rms < 3e-3, "{a:?}");
}

#[test]
fn the_bootstrap_sigma_is_calibrated_and_the_pooled_ratio_recovered() {
    // Many short runs: the errors over their σ have an RMS near 1.
    let dir = tempfile::tempdir().unwrap();
    let (_, model) = red();
    let opt = ThrustOptions {
        bootstrap: 300,
        sensitivity_windows: vec![],
        ..ThrustOptions::default()
    };
    let runs: Vec<RunThrust> = (0..16)
        .map(|k| {
            let s = Synth {
                seed: 100 + k as u64,
                ratio: 0.8,
                phase: 40.0,
                noise: 6e-4,
                ..Synth::default()
            };
            analyze_run_thrust(&model, &synth_run(dir.path(), k, &s), &opt)
        })
        .collect();
    let z: Vec<f64> = runs
        .iter()
        .map(|r| {
            let a = measured(r);
            (a.ratio - 0.8) / a.ratio_sigma
        })
        .collect();
    let rms = (z.iter().map(|z| z * z).sum::<f64>() / z.len() as f64).sqrt();
    eprintln!("RMS of z {rms}: {z:?}");
    assert!((0.5..1.8).contains(&rms), "RMS of z {rms}: {z:?}");
    let ft = FolderThrust::new(runs, &opt);
    let p = ft.pooled.as_ref().unwrap();
    assert_eq!(p.runs, 16);
    assert!(
        (p.acceleration.ratio - 0.8).abs() < 3.0 * p.acceleration.ratio_sigma,
        "{p:?}"
    );
    assert!(p.acceleration.ratio_sigma < 0.03, "{p:?}");
    assert!((p.acceleration.delay_s - 0.3).abs() <= 0.05, "{p:?}");
    // The runs agree within their own σ.
    assert!(p.scatter_chi2_per_dof < 3.0, "{p:?}");
    let json = ft.json();
    assert!(json["time_base"].as_str().unwrap().contains("fresh"));
    assert_eq!(json["runs"].as_array().unwrap().len(), 16);
}

#[test]
fn short_and_constant_commands_are_not_given_a_number() {
    let dir = tempfile::tempdir().unwrap();
    let (_, model) = red();
    let opt = ThrustOptions::default();
    // 15 s of thrust: too short for four 5-s blocks.
    let r = analyze_run_thrust(
        &model,
        &synth_run(
            dir.path(),
            0,
            &Synth {
                phase: 15.0,
                ..Synth::default()
            },
        ),
        &opt,
    );
    assert_eq!(r.status, ThrustStatus::TooShort, "{}", r.note);
    assert!(r.ratio().is_none() && r.note.contains("at least 22 s"), "{}", r.note);
    // A constant force is a tilt as far as the positions can tell.
    let r = analyze_run_thrust(
        &model,
        &synth_run(
            dir.path(),
            1,
            &Synth {
                constant: true,
                phase: 40.0,
                ..Synth::default()
            },
        ),
        &opt,
    );
    assert_eq!(r.status, ThrustStatus::NotMeasurable, "{}", r.note);
    assert!(r.ratio().is_none());
}

#[test]
fn the_controlled_phase_spans_short_zero_gaps_and_is_the_longest_stretch() {
    let t: Vec<f64> = (0..400).map(|i| i as f64 * 0.05).collect();
    let mut fx = vec![0.0; 400];
    // On 1–3 s, a 1.5-s gap, on 4.5–6 s; a 3-s gap; on 9–19 s.
    for (a, b) in [(20, 60), (90, 120), (180, 380)] {
        for x in fx.iter_mut().take(b).skip(a) {
            *x = 0.1;
        }
    }
    let w = BaseWrench {
        fx: fx.clone(),
        fy: vec![0.0; 400],
        tz: vec![0.0; 400],
    };
    assert_eq!(controlled_phase(&w, &t, 2.0), Some((180, 379)));
    assert_eq!(controlled_phase(&w, &t, 4.0), Some((20, 379)));
    let w = BaseWrench {
        fx: fx[..130].to_vec(),
        fy: vec![0.0; 130],
        tz: vec![0.0; 130],
    };
    assert_eq!(controlled_phase(&w, &t[..130], 2.0), Some((20, 119)));
    let w = BaseWrench {
        fx: vec![0.0; 10],
        fy: vec![0.0; 10],
        tz: vec![0.3; 10],
    };
    assert_eq!(controlled_phase(&w, &t[..10], 2.0), None);
}

#[test]
fn the_excerpt_is_too_short_to_measure_in_every_run() {
    let (_, model) = red();
    let dir = repo("data/spot");
    let mut n = 0;
    for name in [
        "ExperimentData_RED_2023_3_25_11_0/ExpLog3",
        "ExperimentData_RED_2023_4_7_11_26/ExpLog1",
        "ExperimentData_RED_2023_3_26_10_16/ExpLog4",
    ] {
        let rec = read_run_in(&dir, &dir.join(name), &map()).unwrap();
        let r = analyze_run_thrust(&model, &rec, &ThrustOptions::default());
        assert_eq!(r.status, ThrustStatus::TooShort, "{name}: {}", r.note);
        let p = r.phase.as_ref().unwrap();
        // 16 lines of the controlled phase, thrusters on about 5 s after t = 0.
        assert_eq!(p.lines, 16, "{name}: {p:?}");
        assert!((p.t_start - 5.0).abs() < 0.1, "{name}: {p:?}");
        assert!(r.acceleration.is_none() && r.series.is_none());
        n += 1;
    }
    assert_eq!(n, 3);
}

fn spacearm(args: &[&str]) -> assert_cmd::assert::Assert {
    Command::cargo_bin("spacearm")
        .unwrap()
        .current_dir(repo(""))
        .args(args)
        .assert()
}

#[test]
fn analyze_on_the_excerpt_exits_0_and_writes_thrust_json() {
    let out = tempfile::tempdir().unwrap();
    let o: PathBuf = out.path().join("an");
    let a = spacearm(&[
        "analyze",
        "data/spot",
        "--params",
        "params/spot/red.toml",
        "--columns",
        "params/columns/spot-red.toml",
        "--out",
        o.to_str().unwrap(),
    ])
    .success();
    let stdout = String::from_utf8_lossy(&a.get_output().stdout).into_owned();
    assert_eq!(stdout.matches("too short to measure").count(), 3, "{stdout}");
    assert!(stdout.contains("no pooled ratio"), "{stdout}");
    let dest = o.join("spot");
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(dest.join("thrust.json")).unwrap()).unwrap();
    assert!(json["written_by"].as_str().unwrap().starts_with("spacearm"));
    assert!(json["time_base"].as_str().unwrap().contains("16 Hz"));
    let runs = json["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 3);
    for r in runs {
        assert_eq!(r["status"], "too_short", "{r}");
        assert!(r["acceleration"].is_null());
    }
    assert!(json["pooled"].is_null());
    let md = std::fs::read_to_string(dest.join("summary.md")).unwrap();
    assert!(
        md.contains("thruster-controlled phase") && md.contains("too short to measure"),
        "{md}"
    );
    assert!(!md.contains("| run | channel |"), "no empty chapter-4 table: {md}");
}

#[test]
fn analyze_on_a_synthetic_folder_writes_the_figures_and_the_pooled_ratio() {
    let data = tempfile::tempdir().unwrap();
    for k in 0..2 {
        let s = Synth {
            seed: 40 + k as u64,
            ratio: 0.8,
            phase: 30.0,
            ..Synth::default()
        };
        synth_run(data.path(), k, &s);
    }
    let out = tempfile::tempdir().unwrap();
    let o = out.path().join("an");
    let a = spacearm(&[
        "analyze",
        data.path().to_str().unwrap(),
        "--params",
        "params/spot/red.toml",
        "--columns",
        "params/columns/spot-red.toml",
        "--out",
        o.to_str().unwrap(),
    ])
    .success();
    let stdout = String::from_utf8_lossy(&a.get_output().stdout).into_owned();
    assert!(stdout.contains("pooled over 2 runs: ratio 0.8"), "{stdout}");
    let name = data.path().file_name().unwrap().to_string_lossy().to_string();
    let dest = o.join(name);
    for k in 0..2 {
        for ext in ["png", "svg", "csv"] {
            let f = dest.join(format!("thrust_ExperimentData_RED_synthetic__ExpLog{k}.{ext}"));
            assert!(f.is_file(), "{}", f.display());
        }
    }
    let json: serde_json::Value = serde_json::from_slice(&std::fs::read(dest.join("thrust.json")).unwrap()).unwrap();
    let p = &json["pooled"]["acceleration"];
    assert!((p["ratio"].as_f64().unwrap() - 0.8).abs() < 0.05, "{p}");
}

/// Issue 20: runs the torque-free diagnosis sets aside (a base that moves
/// with no thrust commanded, far beyond what the joint path can cause) do
/// not feed the thrust pool silently: on SPOT's shared real logs they are
/// flagged in thrust.json and summary.md and left out of the pooled ratio.
/// Needs `../shared/spot/logs` (or `SPACEARM_SHARED`); says so and passes
/// where they are absent.
#[test]
fn runs_the_audit_sets_aside_leave_the_thrust_pool_flagged() {
    let shared = std::env::var_os("SPACEARM_SHARED").map_or_else(|| support::repo("../shared"), PathBuf::from);
    let logs = shared.join("spot/logs");
    if !logs.is_dir() {
        eprintln!(
            "*** {} absent: the thrust pool's outlier flag is not checked ***",
            logs.display()
        );
        return;
    }
    let out = tempfile::tempdir().unwrap();
    let o = out.path().join("an");
    Command::cargo_bin("spacearm")
        .unwrap()
        .current_dir(support::repo("."))
        .args([
            "analyze",
            logs.to_str().unwrap(),
            "--no-figures",
            "-q",
            "--out",
            o.to_str().unwrap(),
        ])
        .args([
            "--params",
            "params/spot/red.toml",
            "--columns",
            "params/columns/spot-red.toml",
        ])
        .assert()
        .success();
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(o.join("logs/thrust.json")).unwrap()).unwrap();
    let runs = j["runs"].as_array().unwrap();
    let aside: Vec<&str> = runs
        .iter()
        .filter(|r| r["set_aside"].is_string())
        .map(|r| r["name"].as_str().unwrap())
        .collect();
    assert!(!aside.is_empty(), "no run set aside");
    for r in &aside {
        assert!(
            [
                "ExperimentData_RED_2023_3_25_11_25/ExpLog1",
                "ExperimentData_RED_2023_3_25_12_53/ExpLog3",
                "ExperimentData_RED_2023_3_26_11_7/ExpLog1"
            ]
            .contains(r),
            "{r} set aside"
        );
    }
    // The pool counts the measured runs that are not set aside.
    let pooled = j["pooled"]["runs"].as_u64().unwrap() as usize;
    let measured_kept = runs
        .iter()
        .filter(|r| r["status"] == "measured" && !r["set_aside"].is_string())
        .count();
    assert_eq!(pooled, measured_kept);
    let md = std::fs::read_to_string(o.join("logs/summary.md")).unwrap();
    assert!(md.contains("Set aside from the pool"), "summary.md does not flag them");
}
