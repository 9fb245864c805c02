//! What the lab's logger writes, field by field (0-based, as in
//! ApplyDataDictionaryCE.m), from the true motion of a run:
//!
//! * 0 `Time_s`: the stamp of the latest PhaseSpace frame (0 before the
//!   first), so a line that gets no new frame repeats the stamp and holds
//!   the pose;
//! * 1–3 the commanded wrench after saturation (Table-frame Fx, Fy; Tz), the
//!   one computed `command_lag_lines` lines before; exactly 0 (Fy −0 once
//!   PhaseSpace runs, as the lab's logs have it) before the controlled phase;
//! * 4–6 PhaseSpace's pose of the tracked point (the base CM unless
//!   `tracked_point`), from the state `lag` s before the frame's stamp, with
//!   noise, as single-precision millimetres and radians; 7–9 the lab's
//!   differenced rates (the change since the previous line over baseRate,
//!   held when it is zero) and 18–20 the same of 7–9;
//! * 10–12 the attitude estimator's rates, 13–15 the accelerometer in the
//!   body frame with y's sign flipped and z the reaction to gravity, 16–17
//!   13–14 turned by the logged attitude, 50–52 the rate gyro (z: θ̇), 56
//!   the gyro integrated from line 2 and set to the attitude at the
//!   calibration; before the calibration the IMU's raw readings ramp in from
//!   (0, 0, 9.81) and hold their biases;
//! * 24–29 and 38–40 the BLACK platform, as 4–9 and 18–20;
//! * 64–66 the servos' angles (exactly 0 until the line after the power-on;
//!   4096 counts per revolution), 67–69 their rates (one line late, in
//!   0.229-rpm units), 70–72 the commands (angles in position control; the
//!   drop pose before), 80 the control mode;
//! * the other fields (BLUE, BLACK's IMU, the arm's computed points, the
//!   desired accelerations) are 0, and 76–79 (the stereo camera) constants,
//!   as in the RED logs.

use super::plant::SpotInstant;
use super::scenario::{ArmForm, SpotScenario};
use super::timeline::Timeline;
use super::writer::FIELDS;
use crate::math::{Vec2, rotate};
use crate::model::{BodyPoint, MAX_JOINTS, Model, Workspace};
use crate::recording::units::STANDARD_GRAVITY;
use crate::rng::Rng;

/// Streams of a run's seed for the sensors (apart from the simulators' own).
pub mod stream {
    /// Lines and frames.
    pub const TIMING: u64 = 101;
    /// The run's plan.
    pub const PLAN: u64 = 102;
    /// PhaseSpace noise.
    pub const CAMERA: u64 = 103;
    /// IMU.
    pub const IMU: u64 = 104;
    /// BLACK and the stereo camera.
    pub const OTHERS: u64 = 105;
    /// The camera's lag.
    pub const LAG: u64 = 106;
    /// The power-on impulse.
    pub const IMPULSE: u64 = 107;
}

/// A line's true state and what the lab's software did on it.
#[derive(Debug, Clone, Copy)]
pub struct LineLog {
    /// The true state and accelerations at the line.
    pub inst: SpotInstant,
    /// The command computed on this line (Table frame), if controlled.
    pub command: Option<[f64; 3]>,
    /// The arm's commanded angles on this line (rad).
    pub arm_command: [f64; MAX_JOINTS],
}

/// A frame as PhaseSpace reports it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameLog {
    /// RED: x, y (m), θ (rad).
    pub red: [f64; 3],
    /// BLACK: x, y, θ.
    pub black: [f64; 3],
}

/// The pose PhaseSpace reports for a true pose: noise (when `noisy`), then
/// single precision in millimetres and radians, as its server sends them.
pub fn measure(pose: [f64; 3], sd_pos: f64, sd_att: f64, rng: &mut Rng, noisy: bool) -> [f64; 3] {
    let (nx, ny, nt) = if noisy {
        (rng.normal() * sd_pos, rng.normal() * sd_pos, rng.normal() * sd_att)
    } else {
        (0.0, 0.0, 0.0)
    };
    let mm = |v: f64| ((v * 1000.0) as f32) as f64 / 1000.0;
    [mm(pose[0] + nx), mm(pose[1] + ny), ((pose[2] + nt) as f32) as f64]
}

/// What the sensor side needs beyond the lines and frames.
#[derive(Debug, Clone)]
pub struct SensorSetup<'a> {
    /// The scenario (forms applied).
    pub sc: &'a SpotScenario,
    /// The true model.
    pub model: &'a Model,
    /// The IMU's point.
    pub imu: BodyPoint,
    /// The arm's form.
    pub arm: ArmForm,
    /// Real sensors (noise, biases, quantisation).
    pub noisy: bool,
    /// Gyro bias of the `gyro_bias` effect (rad/s).
    pub gyro_bias: f64,
    /// Accelerometer scale (the `accel_scale` extra).
    pub accel_scale: f64,
    /// Lines the servo angles lag (`encoder_delay`).
    pub encoder_delay: usize,
    /// Zero errors of the servo readings (`joint_offset`).
    pub joint_offset: [f64; MAX_JOINTS],
}

struct Differ {
    prev: [f64; 3],
    rate: [f64; 3],
    prev_rate: [f64; 3],
    acc: [f64; 3],
}

impl Differ {
    fn new() -> Differ {
        Differ {
            prev: [0.0; 3],
            rate: [0.0; 3],
            prev_rate: [0.0; 3],
            acc: [0.0; 3],
        }
    }

    /// The lab's differenced rates and accelerations of a logged pose.
    fn step(&mut self, pose: [f64; 3], dt: f64) -> ([f64; 3], [f64; 3]) {
        for i in 0..3 {
            let d = pose[i] - self.prev[i];
            if d != 0.0 {
                self.rate[i] = d / dt;
            }
            let dv = self.rate[i] - self.prev_rate[i];
            if dv != 0.0 {
                self.acc[i] = dv / dt;
            }
        }
        self.prev = pose;
        self.prev_rate = self.rate;
        (self.rate, self.acc)
    }
}

/// The fields of every line.
pub fn rows(
    s: &SensorSetup,
    tl: &Timeline,
    lines: &[LineLog],
    frames: &[FrameLog],
    lag_lines: usize,
    rng: impl Fn(u64) -> Rng,
) -> Vec<[f64; FIELDS]> {
    let sc = s.sc;
    let n = s.model.n_joints();
    let d = n + 3;
    let dt = sc.timing.line_period;
    let mut imu_rng = rng(stream::IMU);
    let mut other_rng = rng(stream::OTHERS);
    let noisy = s.noisy;
    let gauss = |r: &mut Rng, sd: f64| if noisy { r.normal() * sd } else { 0.0 };
    let im = &sc.imu;
    let spread = |r: &mut Rng, v: f64| {
        if noisy {
            v * (1.0 + im.precal_spread * r.normal())
        } else {
            v
        }
    };
    let precal_a: Vec<f64> = im.precal_accel.iter().map(|&v| spread(&mut imu_rng, v)).collect();
    let precal_g: Vec<f64> = im.precal_gyro.iter().map(|&v| spread(&mut imu_rng, v)).collect();
    let abias: Vec<f64> = (0..3).map(|_| gauss(&mut imu_rng, im.accel_bias)).collect();
    let gbias: Vec<f64> = (0..3).map(|_| gauss(&mut imu_rng, im.gyro_bias)).collect();
    let ahrs: Vec<f64> = (0..3).map(|_| other_rng.range(-0.03, 0.03)).collect();
    let zed = [
        other_rng.range(0.9, 1.3),
        other_rng.range(0.0, 0.3),
        other_rng.range(1.1, 1.8),
        0.999999,
    ];
    let quant = |v: f64, lsb: f64| if noisy { (v / lsb).round() * lsb } else { v };
    let count = std::f64::consts::TAU / sc.servos.counts as f64;
    let sv = &sc.servos;
    let mut ws = Workspace::new();
    let mut red = Differ::new();
    let mut black = Differ::new();
    let mut psi = 0.0;
    let mut out = Vec::with_capacity(lines.len());
    for (k, line) in lines.iter().enumerate() {
        let mut f = [0.0; FIELDS];
        let frame = tl.frame_of_line[k];
        if let Some(j) = frame {
            f[0] = tl.frames[j];
            f[4..7].copy_from_slice(&frames[j].red);
            f[24..27].copy_from_slice(&frames[j].black);
        }
        match k.checked_sub(lag_lines).and_then(|i| lines[i].command) {
            Some(c) => f[1..4].copy_from_slice(&c),
            None if frame.is_some() => f[2] = -0.0,
            None => {}
        }
        let (v, a) = red.step([f[4], f[5], f[6]], dt);
        f[7..10].copy_from_slice(&v);
        f[18..21].copy_from_slice(&a);
        let (v, a) = black.step([f[24], f[25], f[26]], dt);
        f[27..30].copy_from_slice(&v);
        f[38..41].copy_from_slice(&a);
        // The IMU, from the second line on.
        if k >= 1 {
            let y = &line.inst.y[..2 * d];
            let (acc, gyro) = if k < tl.k_cal {
                let x = ((k - 1) as f64 / im.startup_lines.max(1) as f64).min(1.0);
                let r = x * x * (3.0 - 2.0 * x);
                let a = [
                    r * precal_a[0],
                    r * precal_a[1],
                    (1.0 - r) * STANDARD_GRAVITY + r * precal_a[2],
                ];
                (a, [r * precal_g[0], r * precal_g[1], r * precal_g[2]])
            } else {
                ws.update(s.model, &y[3..d], &y[d + 2..2 * d]);
                let a_imu = line.inst.cm_acc0 + ws.acceleration(s.model, &s.imu, &line.inst.rot_acc[..d - 2]);
                let sf = (a_imu - line.inst.gravity0) * s.accel_scale;
                (
                    [sf.x + abias[0], sf.y + abias[1], STANDARD_GRAVITY + abias[2]],
                    [gbias[0], gbias[1], y[d + 2] + gbias[2] + s.gyro_bias],
                )
            };
            let lsb = im.gyro_lsb;
            f[13] = acc[0] + gauss(&mut imu_rng, im.accel_noise[0]);
            f[14] = -(acc[1] + gauss(&mut imu_rng, im.accel_noise[1]));
            f[15] = acc[2] + gauss(&mut imu_rng, im.accel_noise[2]);
            for i in 0..3 {
                f[50 + i] = quant(gyro[i] + gauss(&mut imu_rng, im.gyro_noise), lsb);
                f[10 + i] = f[50 + i] + ahrs[i] + gauss(&mut other_rng, 0.001);
            }
            let th = f[6];
            let inertial = rotate(th, Vec2::new(f[13], f[14]));
            f[16] = inertial.x;
            f[17] = inertial.y;
            psi += f[52] * dt;
            if k == tl.k_cal && frame.is_some() {
                psi = f[6];
            }
            f[56] = psi;
        }
        // The servos.
        let powered = s.arm == ArmForm::Powered;
        if powered && k > tl.k_on {
            let src = &lines[k.saturating_sub(s.encoder_delay).max(tl.k_on)].inst.y;
            for j in 0..n {
                let v = src[3 + j] - s.joint_offset[j];
                f[64 + j] = if noisy {
                    ((v / count - sv.count_offset[j]).round() + sv.count_offset[j]) * count
                } else {
                    v
                };
            }
        }
        if powered && k > tl.k_on + 1 {
            let src = &lines[k - 1].inst.y;
            for j in 0..n {
                f[67 + j] = quant(src[d + 3 + j], sv.rate_lsb);
            }
        }
        for j in 0..n {
            f[70 + j] = if powered && k >= tl.k_on {
                line.arm_command[j]
            } else {
                sv.start_pose[j]
            };
        }
        f[76..80].copy_from_slice(&zed);
        f[80] = match s.arm {
            ArmForm::Powered | ArmForm::Unpowered if k >= tl.k_on => 1.0,
            _ => 0.0,
        };
        out.push(f);
    }
    out
}
