//! A run's clocks and its plan, drawn from its seed before anything is
//! integrated: the logger's lines (20 Hz, on the experiment clock, some
//! logged before it starts), PhaseSpace's frames (16 Hz from a first frame,
//! now and then one lost), the line on which each phase begins, where the
//! base rests and the arm with it, the base's setpoints and the arm's moves.

use super::scenario::{ArmForm, SpotScenario};
use crate::model::MAX_JOINTS;
use crate::rng::Rng;
use serde::{Deserialize, Serialize};

/// The lines and frames of a run.
#[derive(Debug, Clone)]
pub struct Timeline {
    /// True time of each line, experiment clock (s).
    pub t: Vec<f64>,
    /// Lines logged before t = 0.
    pub lead: usize,
    /// Stamp of each frame (s): when it reaches the logger.
    pub frames: Vec<f64>,
    /// The latest frame each line holds (None before the first).
    pub frame_of_line: Vec<Option<usize>>,
    /// First line at or after the IMU's calibration.
    pub k_cal: usize,
    /// First line at or after the power-on (mode 1 is logged on it).
    pub k_on: usize,
    /// First line of the controlled phase.
    pub k_ctrl: usize,
}

impl Timeline {
    /// Draw the clocks of a run. An error when the run is too short for
    /// its phases.
    pub fn draw(sc: &SpotScenario, rng: &mut Rng, noisy: bool) -> Result<Timeline, String> {
        let tm = &sc.timing;
        let ph = &sc.phases;
        let need = ph.control_start + super::scenario::MIN_CONTROLLED;
        if tm.duration < need {
            return Err(format!(
                "a run of {} s is too short for its phases: the IMU calibrates at {} s, the arm powers on at {} s, the thrusters take over at {} s and must hold the base for at least {} s, so a run needs at least {need} s (--form duration=S)",
                tm.duration,
                ph.imu_calibration,
                ph.power_on,
                ph.control_start,
                super::scenario::MIN_CONTROLLED
            ));
        }
        let lead = tm.lead_lines[0] + (rng.uniform() * (tm.lead_lines[1] - tm.lead_lines[0] + 1) as f64) as usize;
        let lead = lead.min(tm.lead_lines[1]);
        let body = (tm.duration / tm.line_period).floor() as usize + 1;
        let n = lead + body;
        let jitter = |r: &mut Rng, sd: f64| (r.normal() * sd).clamp(-3.0 * sd, 3.0 * sd);
        let t: Vec<f64> = (0..n)
            .map(|k| (k as f64 - lead as f64) * tm.line_period + jitter(rng, tm.line_jitter))
            .collect();
        let end = *t.last().expect("lines");
        let first = rng.range(tm.first_frame[0], tm.first_frame[1]);
        let mut frames = Vec::with_capacity(((end - first) * tm.frame_rate) as usize + 2);
        let mut j = 0usize;
        loop {
            let s = first + j as f64 / tm.frame_rate + jitter(rng, tm.frame_jitter);
            if s > end {
                break;
            }
            let lost = j > 0 && noisy && rng.chance(tm.frame_drop);
            if !lost {
                frames.push(s);
            }
            j += 1;
        }
        let mut frame_of_line = vec![None; n];
        let mut f = 0usize;
        for k in 0..n {
            while f < frames.len() && frames[f] <= t[k] {
                f += 1;
            }
            frame_of_line[k] = f.checked_sub(1);
        }
        let first_at = |time: f64| t.iter().position(|&x| x >= time).unwrap_or(n - 1);
        Ok(Timeline {
            k_cal: first_at(ph.imu_calibration),
            k_on: first_at(ph.power_on),
            k_ctrl: first_at(ph.control_start),
            frame_of_line,
            frames,
            lead,
            t,
        })
    }

    /// Number of lines.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when there are no lines.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// A setpoint of the base controller, held from `from` on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Setpoint {
    /// Experiment time it starts (s).
    pub from: f64,
    /// x, y (m, Table frame) and θ (rad).
    pub pose: [f64; 3],
}

/// A move of the arm: every joint from `from` to `to`, along a cosine
/// profile between `start` and `end`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmMove {
    /// Start (s).
    pub start: f64,
    /// End (s).
    pub end: f64,
    /// Commanded pose at the start (rad).
    pub from: Vec<f64>,
    /// Commanded pose at the end (rad).
    pub to: Vec<f64>,
}

/// What a run does.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// The joints' true angles while the arm rests, before power-on (rad).
    pub rest: Vec<f64>,
    /// The base CM's pose at rest (x, y, θ; Table frame).
    pub base: [f64; 3],
    /// The velocity the air gives the base (ẋ, ẏ of its CM, θ̇).
    pub kick: [f64; 3],
    /// The controller's setpoints, in order.
    pub setpoints: Vec<Setpoint>,
    /// The arm's moves, in order.
    pub arm_moves: Vec<ArmMove>,
}

impl Plan {
    /// Draw a run's plan.
    pub fn draw(sc: &SpotScenario, arm: ArmForm, n: usize, rng: &mut Rng) -> Plan {
        let sv = &sc.servos;
        let rest: Vec<f64> = (0..n)
            .map(|j| sv.start_pose[j] + rng.range(-sv.rest_spread[j], sv.rest_spread[j]))
            .collect();
        let ini = &sc.initial;
        let base = [
            rng.range(ini.x[0], ini.x[1]),
            rng.range(ini.y[0], ini.y[1]),
            rng.range(ini.attitude[0], ini.attitude[1]),
        ];
        let kick = [
            rng.normal() * ini.velocity_sd,
            rng.normal() * ini.velocity_sd,
            rng.normal() * ini.rate_sd,
        ];
        let c = &sc.controller;
        let ph = &sc.phases;
        let end = sc.timing.duration;
        let mut setpoints = vec![Setpoint {
            from: ph.control_start,
            pose: c.first_setpoint,
        }];
        let mut t = ph.arm_motion_start;
        let mut theta = c.first_setpoint[2];
        while t < end {
            theta += rng.range(-c.attitude_step, c.attitude_step);
            setpoints.push(Setpoint {
                from: t,
                pose: [
                    rng.range(c.margin, c.table[0] - c.margin),
                    rng.range(c.margin, c.table[1] - c.margin),
                    theta,
                ],
            });
            t += rng.range(c.setpoint_hold[0], c.setpoint_hold[1]);
        }
        let mut arm_moves = Vec::new();
        if arm == ArmForm::Powered {
            let a = &sc.arm;
            let mut t = ph.arm_motion_start + rng.range(a.first_move[0], a.first_move[1]);
            let mut from: Vec<f64> = sv.start_pose[..n].to_vec();
            loop {
                let to: Vec<f64> = (0..n)
                    .map(|j| (from[j] + rng.range(-a.max_step, a.max_step)).clamp(a.limits[j][0], a.limits[j][1]))
                    .collect();
                let biggest = (0..n).map(|j| (to[j] - from[j]).abs()).fold(0.0, f64::max);
                let dur = (std::f64::consts::FRAC_PI_2 * biggest / a.max_rate).max(0.5);
                if t + dur > end - 1.0 {
                    break;
                }
                arm_moves.push(ArmMove {
                    start: t,
                    end: t + dur,
                    from: from.clone(),
                    to: to.clone(),
                });
                from = to;
                t += dur + rng.range(a.hold[0], a.hold[1]);
            }
        }
        Plan {
            rest,
            base,
            kick,
            setpoints,
            arm_moves,
        }
    }

    /// The setpoint in force at time `t` (the first one before it starts).
    pub fn setpoint(&self, t: f64) -> [f64; 3] {
        let mut p = self.setpoints[0].pose;
        for s in &self.setpoints {
            if s.from <= t {
                p = s.pose;
            } else {
                break;
            }
        }
        p
    }

    /// The arm's command at time `t` (rad): the start pose until the first
    /// move, a cosine profile during a move, the last target after it.
    pub fn arm_command(&self, start_pose: &[f64], t: f64, out: &mut [f64; MAX_JOINTS]) {
        let n = start_pose.len();
        out[..n].copy_from_slice(start_pose);
        for m in &self.arm_moves {
            if t < m.start {
                break;
            }
            let s = if t >= m.end {
                1.0
            } else {
                0.5 - 0.5 * (std::f64::consts::PI * (t - m.start) / (m.end - m.start)).cos()
            };
            for j in 0..n {
                out[j] = m.from[j] + s * (m.to[j] - m.from[j]);
            }
        }
    }
}
