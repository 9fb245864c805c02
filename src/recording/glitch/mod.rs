//! Physically impossible samples: a line on which a channel shows what no
//! motion of the vehicle can produce (an encoder glitch of +50 rad, a pose
//! that jumps away for one line and back), found, listed and taken out of
//! the run before any analysis sees it, or the run refused when it cannot
//! be repaired.
//!
//! Each measured channel is held to a bound that comes from the vehicle
//! ([`Bounds::new`]: its drives, thrusters and masses) or from the column
//! map's `[limits]`, plus a margin for the channel's own noise:
//!
//! | channel | what a line may not do | physics | default |
//! |---|---|---|---|
//! | joint angle q_k | leave the chord of its neighbours by more than ω_k · 2(t−a)(b−t)/(b−a) (a joint turning at most ω_k) | the drive's `no_load_speed` (link side, the DC motor at full voltage) | `[limits] max_joint_rate`, else the drive's no-load speed, else 20 rad/s |
//! | system CM x, y (the pose and the joints through the model) | leave the chord by more than ½ A (t−a)(b−t) | the CM moves only under the thrusters, the table and what the base bumps into: A = Σ thruster force / M + g sin 2°, at least 1 g | `[limits] max_cm_acceleration` |
//! | attitude θ | leave the chord by more than Ω · 2(t−a)(b−t)/(b−a) | free floating, the base turns at most as fast as the joints drive it (\|H_θk\| ≤ H_θθ) plus its initial spin: Ω = 1 rad/s + Σ ω_k | `[limits] max_base_rate` |
//! | gyro rate | exceed Ω in magnitude | as θ | as θ |
//! | current | exceed 1.5 × the drive's `current_limit` in magnitude | the motor controller limits it (50 % for the sensor's gain and the controller's overshoot) | — |
//! | thrust (field 8) | exceed the sum of the vehicle's thruster forces | all thrusters on at once | — |
//!
//! (a, i, b: the times of the line's usable neighbours and of the line.)
//! The margin is `spike_sigmas` (default [`DEFAULT_SPIKE_SIGMAS`]) times the
//! channel's noise, estimated robustly from the run (1.4826 × the median
//! absolute excursion from the chord, so that glitches do not inflate it),
//! plus twice its resolution (the smallest step between readings). The
//! accelerometer is not checked: the arm's reaction allows the base any
//! acceleration the reader's 16-g limit passes. The commands (joint
//! commands, SPOT's commanded wrench) are what was asked, not measured.
//!
//! **Repair.** A glitch that returns within [`MAX_SPIKE_LINES`] lines (a
//! spike) is taken out: the pose of those lines reads as a vision dropout
//! (NaN x, y and θ), and any other channel is NaN on them (a joint's lines
//! lose their pose too: the CM the pose implies needs the joints), which every
//! analysis already skips (the chapter-4 comparison, the diagnosis's
//! momentum windows, the momentum audit and the integrator's fits leave
//! out lines with an unknown value). It is listed in
//! [`Recording::glitches`] with its file line, channel and size, and the
//! reports list it. A glitch that does not return (a joint or the pose that
//! jumps and stays, a current beyond its limit for longer than a spike) or
//! any thrust beyond the thrusters' cannot be repaired: the run fails with
//! an error naming the file, line, field, value and bound.
//!
//! On the bundled data, `../shared/samples*` and the real SPOT logs in
//! `../shared/spot/logs` nothing is flagged (`examples/glitch_scan.rs`
//! measures each channel's largest excursion over its bound;
//! BENCHMARKS.md).

use super::Recording;
use super::columns::ColumnMap;
use super::quantity::Quantity;
use super::reader::RecordingError;
use crate::math::{Vec2, rotate, unwrap_angles};
use crate::model::{MAX_JOINTS, Model, Workspace};
use crate::params::Params;
use serde::Serialize;

mod detect;
use detect::{Found, Physics, chord_check, level_check, resolution_floor, robust_sigma};

/// Longest glitch, in lines, that is taken out as a spike; a longer one (or
/// one that never returns) fails the run.
pub const MAX_SPIKE_LINES: usize = 3;

/// Default margin, in multiples of a channel's own noise, on top of its
/// physical bound.
pub const DEFAULT_SPIKE_SIGMAS: f64 = 10.0;

/// Default largest joint rate (rad/s) when neither the column map nor the
/// vehicle's drive says: beyond a table-top arm's gearmotors and servos
/// (the ABV's drives reach 10 rad/s unloaded).
pub const DEFAULT_JOINT_RATE: f64 = 20.0;

/// The base's initial spin allowed on top of what the joints drive (rad/s).
pub const DEFAULT_SPIN: f64 = 1.0;

/// The table's tilt allowed in the CM's acceleration bound (rad): 2°, far
/// beyond a levelled air-bearing table.
pub const MAX_TILT: f64 = 2.0 * std::f64::consts::PI / 180.0;

/// A current reading may exceed its drive's limit by this factor (the
/// current sensor's gain, the controller's overshoot) before it is a glitch.
pub const CURRENT_SENSOR_MARGIN: f64 = 1.5;

/// What the vehicle may bump into, in g, in the CM's acceleration bound:
/// beyond the thrusters and the table, a base that touches the table's
/// edge or another vehicle is pushed (SPOT's `2023_3_26_10_16/ExpLog8`
/// reverses at about 0.9 m/s²); no air-bearing vehicle is pushed at 1 g.
pub const MAX_BUMP: f64 = 1.0;

pub use super::columns::GlitchLimits;

/// One physically impossible stretch of a channel.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Glitch {
    /// The run.
    pub run: String,
    /// The file.
    pub file: String,
    /// 1-based file line of its first line.
    pub line: usize,
    /// Lines it spans.
    pub lines: usize,
    /// 1-based field of the channel, when it is a column of the file.
    pub field: Option<usize>,
    /// The channel, e.g. `joint 1 angle`.
    pub channel: String,
    /// How far it leaves what the vehicle could do (SI unit of `unit`).
    pub size: f64,
    /// The bound it exceeds, noise margin included.
    pub bound: f64,
    /// SI unit of `size` and `bound`.
    pub unit: String,
    /// What was done.
    pub repair: String,
}

impl Glitch {
    /// The glitch in one line: "run07.txt, line 200 (field 9, joint 1
    /// angle): 50 rad beyond the chord of its neighbours, bound 0.21 rad;
    /// read as NaN".
    pub fn describe(&self) -> String {
        let lines = if self.lines > 1 {
            format!("lines {}–{}", self.line, self.line + self.lines - 1)
        } else {
            format!("line {}", self.line)
        };
        let field = self.field.map(|f| format!("field {f}, ")).unwrap_or_default();
        format!(
            "{}, {lines} ({field}{}): {} {} off, where the vehicle allows {} {}; {}",
            self.file,
            self.channel,
            readable(self.size),
            self.unit,
            readable(self.bound),
            self.unit,
            self.repair
        )
    }
}

/// A number for a message: at most four significant digits, exponent
/// notation beyond 10⁴ or below 10⁻³ (never 300 digits).
pub fn readable(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x != 0.0 && (x.abs() >= 1e4 || x.abs() < 1e-3) {
        return format!("{x:.3e}");
    }
    let digits = (3 - (x.abs().max(1e-300).log10().floor() as i32)).clamp(0, 6) as usize;
    let s = format!("{x:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The bounds of one vehicle and column map.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    /// Largest rate of each joint (rad/s), and where it comes from.
    pub joint_rate: Vec<(f64, String)>,
    /// Largest acceleration of the system CM (m/s²).
    pub cm_acceleration: f64,
    /// Largest rate of the base (rad/s).
    pub base_rate: f64,
    /// Each joint's current limit (A), where the vehicle has the joint.
    pub current_limit: Vec<f64>,
    /// The sum of the thrusters' forces (N); infinite without thrusters.
    pub thrust: f64,
    /// The noise margin, in multiples of a channel's noise.
    pub sigmas: f64,
}

impl Bounds {
    /// The bounds of the vehicle `params` read through `map`.
    pub fn new(params: &Params, map: &ColumnMap) -> Bounds {
        let lim = map.glitch_limits();
        let f = &params.file;
        let joint_rate: Vec<(f64, String)> = (0..map.joints())
            .map(|k| {
                if let Some(w) = lim.max_joint_rate {
                    (w, "the column map's [limits] max_joint_rate".to_string())
                } else if let Some(w) = f.joints.get(k).and_then(|j| j.no_load_speed) {
                    (w, format!("joint {}'s no_load_speed in {}", k + 1, params.source.display()))
                } else {
                    (
                        DEFAULT_JOINT_RATE,
                        "the default for a joint whose drive gives no no_load_speed ([limits] max_joint_rate in a column map changes it)".to_string(),
                    )
                }
            })
            .collect();
        let mass: f64 =
            f.links.iter().map(|l| l.mass).sum::<f64>() + f.extra_bodies.iter().map(|b| b.mass).sum::<f64>();
        let thrust_total: f64 = f.thrusters.iter().map(|t| t.force).sum();
        let g = crate::recording::units::STANDARD_GRAVITY;
        let cm_acceleration = lim
            .max_cm_acceleration
            .unwrap_or((thrust_total / mass.max(1e-9) + g * MAX_TILT.sin()).max(MAX_BUMP * g));
        let base_rate = lim
            .max_base_rate
            .unwrap_or(DEFAULT_SPIN + joint_rate.iter().map(|w| w.0).sum::<f64>());
        Bounds {
            joint_rate,
            cm_acceleration,
            base_rate,
            current_limit: f.joints.iter().map(|j| j.current_limit).collect(),
            thrust: if f.thrusters.is_empty() {
                f64::INFINITY
            } else {
                thrust_total
            },
            sigmas: lim.spike_sigmas.unwrap_or(DEFAULT_SPIKE_SIGMAS),
        }
    }
}

/// What a channel is, for the messages.
struct Channel<'a> {
    name: String,
    unit: &'static str,
    field: Option<usize>,
    why: &'a str,
}

/// Find the physically impossible samples of the channels of `rec` (read
/// through `map`, for the vehicle `params`) that need no model: the joints,
/// the currents, the gyro, the thrust and the attitude. The spikes are
/// taken out and listed in [`Recording::glitches`]; the first glitch that
/// cannot be repaired is the error. Call it before the run's model is
/// built (a locked joint's angle comes from the recording), and
/// [`repair_pose`] after.
pub fn repair_channels(rec: &mut Recording, params: &Params, map: &ColumnMap) -> Result<(), RecordingError> {
    let b = Bounds::new(params, map);
    if !b.sigmas.is_finite() || rec.len() < 3 {
        return Ok(());
    }
    let field = |q: Quantity, j: Option<usize>| map.column(q, j).map(|c| c.index);
    let t = rec.t.clone();
    // Joints.
    for k in 0..rec.q.len() {
        let (w, src) = b
            .joint_rate
            .get(k)
            .cloned()
            .unwrap_or((DEFAULT_JOINT_RATE, String::new()));
        let why = format!("a joint turning at most {} rad/s ({src})", readable(w));
        let ch = Channel {
            name: format!("joint {} angle", k + 1),
            unit: "rad",
            field: field(Quantity::JointAngle, Some(k + 1)),
            why: &why,
        };
        let found = chord_check(&t, &rec.q[k], &Physics::Rate(w), b.sigmas);
        // The system CM the pose implies needs the joints: the line's pose
        // is a dropout too.
        apply(rec, found, &ch, |r, i| {
            r.q[k][i] = f64::NAN;
            blank_pose(r, i);
        })?;
    }
    // The current of each joint, when recorded.
    if rec.current_recorded {
        for k in 0..rec.current.len() {
            let Some(&limit) = b.current_limit.get(k) else { continue };
            let why = format!(
                "a drive whose controller limits the current to {} A (read with {} % for the sensor's gain and the controller's overshoot)",
                readable(limit),
                readable(100.0 * (CURRENT_SENSOR_MARGIN - 1.0))
            );
            let ch = Channel {
                name: format!("current of joint {}", k + 1),
                unit: "A",
                field: field(Quantity::Current, Some(k + 1)),
                why: &why,
            };
            let found = level_check(&rec.current[k], CURRENT_SENSOR_MARGIN * limit, b.sigmas);
            apply(rec, found, &ch, |r, i| r.current[k][i] = f64::NAN)?;
        }
    }
    // The gyro.
    let why = format!(
        "a base turning at most {} rad/s (1 rad/s of spin plus the joints' rates)",
        readable(b.base_rate)
    );
    let ch = Channel {
        name: "gyro rate".into(),
        unit: "rad/s",
        field: field(Quantity::GyroRate, None),
        why: &why,
    };
    let found = level_check(&rec.gyro_rate, b.base_rate, b.sigmas);
    apply(rec, found, &ch, |r, i| r.gyro_rate[i] = f64::NAN)?;
    // Thrust: a command, so beyond the thrusters it cannot be repaired.
    if b.thrust.is_finite()
        && let Some(i) = rec.thrust.iter().position(|f| f.abs() > b.thrust * (1.0 + 1e-6) + 1e-9)
    {
        return Err(RecordingError::Glitch {
            path: rec.source.clone(),
            line: rec.line_of(i),
            field: field(Quantity::Thrust, None),
            channel: "thrust".into(),
            detail: format!(
                "{} N, more than all the vehicle's thrusters give together ({} N); a commanded force cannot be repaired",
                readable(rec.thrust[i]),
                readable(b.thrust)
            ),
        });
    }
    // The attitude.
    let theta = unwrap_angles(&rec.theta);
    let ch = Channel {
        name: "attitude θ".into(),
        unit: "rad",
        field: field(Quantity::Theta, None),
        why: &why,
    };
    let found = chord_check(&t, &theta, &Physics::Rate(b.base_rate), b.sigmas);
    apply(rec, found, &ch, blank_pose)
}

/// The glitch checks of the pose through the run's model `model`: the
/// system CM that the pose and the joints imply moves only under the
/// thrusters and the table. Call it after [`repair_channels`].
pub fn repair_pose(rec: &mut Recording, model: &Model, params: &Params, map: &ColumnMap) -> Result<(), RecordingError> {
    let b = Bounds::new(params, map);
    if !b.sigmas.is_finite() || rec.len() < 3 {
        return Ok(());
    }
    let field = |q: Quantity| map.column(q, None).map(|c| c.index);
    let t = rec.t.clone();
    let ([cx, cy], joints) = vision_cm(model, rec);
    let physics = Physics::Acceleration(b.cm_acceleration, joints);
    let why = format!(
        "a system CM accelerating at most {} m/s² (the thrusters over the total mass, a table tilted 2°, a bump; at least 1 g)",
        readable(b.cm_acceleration)
    );
    for (c, name, q) in [(cx, "x", Quantity::BaseX), (cy, "y", Quantity::BaseY)] {
        // Lines the x check took out are out of the y check too.
        let c: Vec<f64> = c
            .iter()
            .enumerate()
            .map(|(i, v)| if rec.vision_ok(i) { *v } else { f64::NAN })
            .collect();
        let ch = Channel {
            name: format!("base {name} (the system CM from the pose and the joints)"),
            unit: "m",
            field: field(q),
            why: &why,
        };
        let found = chord_check(&t, &c, &physics, b.sigmas);
        apply(rec, found, &ch, blank_pose)?;
    }
    Ok(())
}

/// How close each channel of `rec` comes to its bound: per channel, the
/// largest excursion over its bound (a glitch above 1) and the file line
/// where it is, without changing the run. For measuring the bounds on
/// recordings (`examples/glitch_scan.rs`).
pub fn headroom(rec: &Recording, model: &Model, params: &Params, map: &ColumnMap) -> Vec<(String, f64, usize)> {
    let b = Bounds::new(params, map);
    let t = &rec.t;
    let mut out = Vec::new();
    let worst_chord = |v: &[f64], physics: &Physics| -> (f64, usize) {
        let n = v.len();
        let e: Vec<f64> = (1..n.saturating_sub(1))
            .filter(|&i| v[i - 1].is_finite() && v[i].is_finite() && v[i + 1].is_finite())
            .map(|i| {
                let c = v[i - 1] + (v[i + 1] - v[i - 1]) * (t[i] - t[i - 1]) / (t[i + 1] - t[i - 1]);
                (v[i] - c).abs()
            })
            .collect();
        let margin = b.sigmas * robust_sigma(e) + resolution_floor(v);
        let idx: Vec<usize> = (0..n).filter(|&i| v[i].is_finite()).collect();
        let mut worst = (0.0, 0);
        for w in idx.windows(3) {
            let (a, i, c) = (w[0], w[1], w[2]);
            let chord = v[a] + (v[c] - v[a]) * (t[i] - t[a]) / (t[c] - t[a]);
            let r = (v[i] - chord).abs() / (physics.bound(t, a, i, c) + margin).max(1e-300);
            if r > worst.0 {
                worst = (r, i);
            }
        }
        worst
    };
    let worst_level = |v: &[f64], level: f64| -> (f64, usize) {
        let n = v.len();
        let e: Vec<f64> = (1..n.saturating_sub(1))
            .filter(|&i| v[i - 1].is_finite() && v[i].is_finite() && v[i + 1].is_finite())
            .map(|i| (v[i] - 0.5 * (v[i - 1] + v[i + 1])).abs())
            .collect();
        let bound = level + b.sigmas * robust_sigma(e) / 1.5f64.sqrt() + resolution_floor(v);
        let mut worst = (0.0, 0);
        for (i, x) in v.iter().enumerate() {
            if x.is_finite() && x.abs() / bound > worst.0 {
                worst = (x.abs() / bound, i);
            }
        }
        worst
    };
    for (k, q) in rec.q.iter().enumerate() {
        let w = b.joint_rate.get(k).map_or(DEFAULT_JOINT_RATE, |w| w.0);
        let (r, i) = worst_chord(q, &Physics::Rate(w));
        out.push((format!("q{}", k + 1), r, rec.line_of(i)));
    }
    if rec.current_recorded {
        for (k, c) in rec.current.iter().enumerate() {
            if let Some(&l) = b.current_limit.get(k) {
                let (r, i) = worst_level(c, CURRENT_SENSOR_MARGIN * l);
                out.push((format!("current{}", k + 1), r, rec.line_of(i)));
            }
        }
    }
    let (r, i) = worst_level(&rec.gyro_rate, b.base_rate);
    out.push(("gyro".into(), r, rec.line_of(i)));
    let (r, i) = worst_chord(&unwrap_angles(&rec.theta), &Physics::Rate(b.base_rate));
    out.push(("theta".into(), r, rec.line_of(i)));
    let ([cx, cy], joints) = vision_cm(model, rec);
    let physics = Physics::Acceleration(b.cm_acceleration, joints);
    for (c, name) in [(cx, "cm_x"), (cy, "cm_y")] {
        let (r, i) = worst_chord(&c, &physics);
        out.push((name.into(), r, rec.line_of(i)));
    }
    if b.thrust.is_finite() {
        let m = rec.thrust.iter().fold(0.0f64, |a, f| a.max(f.abs()));
        out.push(("thrust".into(), m / b.thrust, 0));
    }
    out
}

fn blank_pose(r: &mut Recording, i: usize) {
    r.base_x[i] = f64::NAN;
    r.base_y[i] = f64::NAN;
    r.theta[i] = f64::NAN;
}

/// The system CM in the Table frame from the pose and the free joints
/// (NaN where either is unknown), and per line how far the joints' part of
/// it (the base origin from the CM, link 0 frame) moved since the line
/// before (0 where unknown).
fn vision_cm(model: &Model, rec: &Recording) -> ([Vec<f64>; 2], Vec<f64>) {
    let n = rec.len();
    let free = model.free_joints();
    let origin = model.base_origin();
    let mut ws = Workspace::new();
    let mut qq = [0.0; MAX_JOINTS];
    let mut out = [vec![f64::NAN; n], vec![f64::NAN; n]];
    let mut moved = vec![0.0; n];
    let mut last: Option<Vec2> = None;
    for i in 0..n {
        let mut known = true;
        for (k, &j) in free.iter().enumerate() {
            qq[k] = rec.q.get(j - 1).and_then(|q| q.get(i)).copied().unwrap_or(f64::NAN);
            known &= qq[k].is_finite();
        }
        if !known {
            continue;
        }
        ws.set_configuration(model, &qq[..free.len()]);
        let p = ws.position(model, &origin);
        if let Some(l) = last {
            moved[i] = (p - l).norm();
        }
        last = Some(p);
        if !rec.vision_ok(i) {
            continue;
        }
        let r: Vec2 = rotate(rec.theta[i], p);
        out[0][i] = rec.base_x[i] - r.x;
        out[1][i] = rec.base_y[i] - r.y;
    }
    (out, moved)
}

/// Take out the spikes of one channel (listing them), or fail at a jump.
fn apply(
    rec: &mut Recording,
    found: Found,
    ch: &Channel,
    blank: impl Fn(&mut Recording, usize),
) -> Result<(), RecordingError> {
    match found {
        Found::Spikes(spikes) => {
            for s in spikes {
                let lines = (s.start..s.end).count();
                let repair = if ch.name.starts_with("base") || ch.name.starts_with("attitude") {
                    "the pose of the line(s) reads as a vision dropout".to_string()
                } else if ch.name.starts_with("joint") {
                    format!(
                        "the {} of the line(s) is left out (NaN), and the pose reads as a vision dropout (the CM it implies needs the joints)",
                        ch.name
                    )
                } else {
                    format!("the {} of the line(s) is left out (NaN)", ch.name)
                };
                rec.glitches.push(Glitch {
                    run: rec.name.clone(),
                    file: rec.source.display().to_string(),
                    line: rec.line_of(s.start),
                    lines,
                    field: ch.field,
                    channel: ch.name.clone(),
                    size: s.size,
                    bound: s.bound,
                    unit: ch.unit.into(),
                    repair,
                });
                for i in s.start..s.end {
                    blank(rec, i);
                }
            }
            Ok(())
        }
        Found::Jump(j) => Err(RecordingError::Glitch {
            path: rec.source.clone(),
            line: rec.line_of(j.at),
            field: ch.field,
            channel: ch.name.clone(),
            detail: format!(
                "changes by {} {} from line {}, where {} allows {} {} (noise margin included); it does not return within {MAX_SPIKE_LINES} lines, so it cannot be taken out as a glitch and the run cannot be used",
                readable(j.step),
                ch.unit,
                rec.line_of(j.from),
                ch.why,
                readable(j.bound),
                ch.unit
            ),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_readable() {
        assert_eq!(readable(1e308), "1.000e308");
        assert_eq!(readable(0.2096), "0.2096");
        assert_eq!(readable(50.0), "50");
        assert_eq!(readable(24391.2), "2.439e4");
    }
}
