//! The logger and its sensors (conventions.md, "Recording file"; thesis §2.1,
//! §4.1): OS time stamps, ARToolkit, the IMU, the absolute encoders, the
//! motor controllers' rate reports and the current sensors.

use super::extras::Extra;
use super::forms::Forms;
use super::plant::Instant;
use super::scenario::{Sensors, Timing};
use crate::effects::Effect;
use crate::math::{Vec2, rotate, wrap_angle};
use crate::model::{BodyPoint, MAX_JOINTS, Model, Workspace};
use crate::recording::Recording;
use crate::rng::Rng;
use std::f64::consts::TAU;

/// Independent random streams, so that switching one sensor on or off does
/// not change the others' noise.
pub(crate) mod stream {
    pub const TIMING: u64 = 1;
    pub const VISION: u64 = 2;
    pub const GYRO: u64 = 3;
    pub const ACCEL: u64 = 4;
    pub const CURRENT: u64 = 5;
    pub const RATE: u64 = 6;
    pub const MANEUVER: u64 = 7;
    pub const INITIAL: u64 = 8;
    pub const CURRENT_AFTER: u64 = 9;
}

/// OS time stamps from line 1 (sim time 0): each cycle takes the minimum
/// period plus an exponential scheduling delay; sometimes a cycle stalls
/// for one more period.
pub fn time_stamps(timing: &Timing, rng: &mut Rng, stalls: bool) -> Vec<f64> {
    let mut t = Vec::with_capacity(timing.lines);
    let mut now = 0.0;
    for _ in 0..timing.lines {
        t.push(now);
        let mut dt = timing.min_period + timing.mean_delay * (-(1.0 - rng.uniform()).ln());
        if stalls && rng.chance(timing.stall_probability) {
            dt += timing.min_period + timing.mean_delay;
        }
        now += dt;
    }
    t
}

/// What the sensors do beyond their nominal settings: the sensor side of
/// the effects, of the extras and of the forms.
#[derive(Debug, Clone, Copy)]
pub struct SensorEffects {
    /// True IMU point, if offset.
    pub imu_offset: Option<Vec2>,
    /// Gyro bias (deg/s, added to field 5).
    pub gyro_bias_dps: f64,
    /// Current readings clip at ±this (A).
    pub current_clip: Option<f64>,
    /// Encoder fields lag by this many lines.
    pub encoder_delay: usize,
    /// Zero error of each encoder of the full vehicle (`joint_offset`,
    /// index joint − 1): it reads the true angle minus this (rad).
    pub joint_offset: [f64; MAX_JOINTS],
    /// Accelerometer scale factor (extra `accel_scale`; 1 nominal).
    pub accel_scale: f64,
    /// Current noise after the clip, before the ADC (form
    /// `current_noise_after`, A rms; 0 nominal).
    pub current_noise_after: f64,
    /// The point the vision system reports (`tracked_point`), in link 0's
    /// frame (m): [`SensorEffects::new`] holds the effect's offset from the
    /// base CM, [`SensorEffects::with_base_cm`] adds the CM. None: the link
    /// 0 frame origin.
    pub tracked_point: Option<Vec2>,
}

impl Default for SensorEffects {
    fn default() -> Self {
        SensorEffects {
            imu_offset: None,
            gyro_bias_dps: 0.0,
            current_clip: None,
            encoder_delay: 0,
            joint_offset: [0.0; MAX_JOINTS],
            accel_scale: 1.0,
            current_noise_after: 0.0,
            tracked_point: None,
        }
    }
}

impl SensorEffects {
    /// The tracked point made relative to link 0's frame, given the base
    /// link's CM in that frame (`link[0].cm` of the parameters).
    pub fn with_base_cm(mut self, cm: Vec2) -> SensorEffects {
        self.tracked_point = self.tracked_point.map(|p| cm + p);
        self
    }

    /// Collect from the effect list only.
    pub fn from_effects(effects: &[Effect]) -> SensorEffects {
        Self::new(effects, &[], &Forms::default())
    }

    /// Collect from the effects, the extras and the forms.
    pub fn new(effects: &[Effect], extras: &[Extra], forms: &Forms) -> SensorEffects {
        let mut s = SensorEffects::default();
        for e in effects {
            match *e {
                Effect::ImuOffset { x, y } => s.imu_offset = Some(Vec2::new(x, y)),
                Effect::GyroBias { bias } => s.gyro_bias_dps += bias,
                Effect::CurrentClip { i_max } => s.current_clip = Some(i_max),
                Effect::EncoderDelay { samples } => s.encoder_delay = samples as usize,
                Effect::JointOffset { joint, angle } => {
                    if let Some(o) = s.joint_offset.get_mut(joint.wrapping_sub(1)) {
                        *o = angle;
                    }
                }
                Effect::TrackedPoint { x, y } => s.tracked_point = Some(Vec2::new(x, y)),
                _ => {}
            }
        }
        for x in extras {
            if let Extra::AccelScale { k } = *x {
                s.accel_scale *= k;
            }
        }
        s.current_noise_after = forms.current_noise_after.unwrap_or(0.0);
        s
    }
}

/// What the full vehicle's joints are doing: free (index into the plant's
/// joints) or locked at an angle.
#[derive(Debug, Clone, Copy)]
pub enum JointSource {
    /// A free joint: index among the plant's free joints.
    Free(usize),
    /// A locked joint and its angle.
    Locked(f64),
}

/// The logger's random streams and the state its sensors carry from line
/// to line (a vision dropout, each joint's last rate report).
struct Logger<'a> {
    sensors: &'a Sensors,
    fx: &'a SensorEffects,
    noisy: bool,
    vision_rng: Rng,
    gyro_rng: Rng,
    accel_rng: Rng,
    cur_rng: Rng,
    cur_after_rng: Rng,
    rate_rng: Rng,
    /// The chance that a dropout starts on a line, and that one goes on.
    p_start: f64,
    p_continue: f64,
    in_dropout: bool,
    last_rate: Vec<f64>,
}

impl<'a> Logger<'a> {
    fn new(
        sensors: &'a Sensors,
        fx: &'a SensorEffects,
        noisy: bool,
        n_full: usize,
        seed_rng: impl Fn(u64) -> Rng,
    ) -> Self {
        let p_start = if sensors.vision_dropout_rate > 0.0 {
            sensors.vision_dropout_rate / (sensors.vision_dropout_mean_length * (1.0 - sensors.vision_dropout_rate))
        } else {
            0.0
        };
        Logger {
            sensors,
            fx,
            noisy,
            vision_rng: seed_rng(stream::VISION),
            gyro_rng: seed_rng(stream::GYRO),
            accel_rng: seed_rng(stream::ACCEL),
            cur_rng: seed_rng(stream::CURRENT),
            cur_after_rng: seed_rng(stream::CURRENT_AFTER),
            rate_rng: seed_rng(stream::RATE),
            p_start,
            p_continue: 1.0 - 1.0 / sensors.vision_dropout_mean_length.max(1.0),
            in_dropout: false,
            last_rate: vec![0.0; n_full],
        }
    }

    /// ARToolkit: the tracked point and the attitude, with noise, or NaN
    /// during a dropout.
    fn vision(&mut self, rec: &mut Recording, base: Vec2, theta: f64) {
        let sensors = self.sensors;
        let dropout = if self.noisy {
            self.in_dropout = if self.in_dropout {
                self.vision_rng.chance(self.p_continue)
            } else {
                self.vision_rng.chance(self.p_start)
            };
            self.in_dropout
        } else {
            false
        };
        let (nx, ny, nt) = if self.noisy {
            (
                self.vision_rng.normal() * sensors.vision_m,
                self.vision_rng.normal() * sensors.vision_m,
                self.vision_rng.normal() * sensors.vision_rad,
            )
        } else {
            (0.0, 0.0, 0.0)
        };
        if dropout {
            rec.base_x.push(f64::NAN);
            rec.base_y.push(f64::NAN);
            rec.theta.push(f64::NAN);
        } else {
            rec.base_x.push(base.x + nx);
            rec.base_y.push(base.y + ny);
            rec.theta.push(wrap_angle(theta + nt));
        }
    }

    /// Gyro: field 5 = −θ̇ (deg/s) + bias; the recording holds θ̇ about +z.
    fn gyro(&mut self, rec: &mut Recording, rate: f64) {
        let gyro_noise = if self.noisy {
            self.gyro_rng.normal() * self.sensors.gyro_dps
        } else {
            0.0
        };
        rec.gyro_rate
            .push(rate - (self.fx.gyro_bias_dps + gyro_noise).to_radians());
    }

    /// Accelerometer: the specific force `f` (link 0 axes) with noise.
    fn accel(&mut self, rec: &mut Recording, f: Vec2) {
        let g = crate::recording::units::STANDARD_GRAVITY;
        let (ax, ay) = if self.noisy {
            (
                self.accel_rng.normal() * self.sensors.accel_g * g,
                self.accel_rng.normal() * self.sensors.accel_g * g,
            )
        } else {
            (0.0, 0.0)
        };
        rec.accel_x.push(f.x + ax);
        rec.accel_y.push(f.y + ay);
    }

    /// Current sensor: noise, saturation (effect), noise after the
    /// saturation (form), 10-bit ADC.
    fn current(&mut self, current: f64) -> f64 {
        let (sensors, fx, noisy) = (self.sensors, self.fx, self.noisy);
        let mut c = current
            + if noisy {
                self.cur_rng.normal() * sensors.current_noise
            } else {
                0.0
            };
        if let Some(m) = fx.current_clip {
            c = c.clamp(-m, m);
        }
        if noisy && fx.current_noise_after > 0.0 {
            c += self.cur_after_rng.normal() * fx.current_noise_after;
        }
        if noisy {
            c = (c / sensors.current_lsb).round() * sensors.current_lsb + 0.0; // count 0 reads as +0 A
        }
        c
    }

    /// Motor controller speed report of joint `j` on line `i`: lagging
    /// (`rate`), under-reading, noisy, sometimes stale; `exact` without noise.
    fn rate_report(&mut self, j: usize, i: usize, source: JointSource, rate: f64, exact: f64) -> f64 {
        let sensors = self.sensors;
        let r = match (self.noisy, source) {
            (_, JointSource::Locked(_)) => 0.0,
            (false, JointSource::Free(_)) => exact,
            (true, JointSource::Free(_)) => {
                if i > 0 && self.rate_rng.chance(sensors.rate_report_stale) {
                    self.last_rate[j]
                } else {
                    rate * sensors.rate_report_scale + self.rate_rng.normal() * sensors.rate_report_noise
                }
            }
        };
        self.last_rate[j] = r;
        r
    }
}

/// Turn the true trajectory into a recording.
#[allow(clippy::too_many_arguments)]
pub fn record(
    model: &Model,
    samples: &[Instant],
    t: &[f64],
    clock0: f64,
    joints: &[JointSource],
    thrust_n: f64,
    sensors: &Sensors,
    fx: &SensorEffects,
    noisy: bool,
    seed_rng: impl Fn(u64) -> Rng,
) -> Recording {
    let n_lines = samples.len();
    let n_full = joints.len();
    let n = model.n_joints();
    let d = n + 3;
    let mut rec = Recording::with_capacity(std::path::PathBuf::new(), n_full, n_lines);
    // The vision system's point: the link 0 frame origin, or the tracked
    // point measured from the base link's CM.
    let origin = match fx.tracked_point {
        Some(p) => model.point_on_link(0, p),
        None => model.base_origin(),
    };
    let imu: BodyPoint = match fx.imu_offset {
        Some(p) => model.point_on_link(0, p),
        None => model.imu(),
    };
    let mut ws = Workspace::new();
    let mut logger = Logger::new(sensors, fx, noisy, n_full, seed_rng);
    let enc_step = TAU / sensors.encoder_counts as f64;
    let mean_dt = (t[t.len() - 1] - t[0]) / (t.len().max(2) - 1) as f64;
    let lag_lines = (sensors.rate_report_lag / mean_dt).round() as usize;

    let joint_angle = |s: &Instant, j: usize| -> f64 {
        match joints[j] {
            JointSource::Free(k) => s.y[3 + k],
            JointSource::Locked(a) => a,
        }
    };

    for (i, s) in samples.iter().enumerate() {
        let y = &s.y[..2 * d];
        let theta = y[2];
        ws.update(model, &y[3..d], &y[d + 2..2 * d]);
        // ARToolkit: the link 0 frame origin and attitude.
        let base = Vec2::new(y[0], y[1]) + rotate(theta, ws.position(model, &origin));
        logger.vision(&mut rec, base, theta);
        logger.gyro(&mut rec, y[d + 2]);
        // Accelerometer: specific force at the IMU point, link 0 axes; the
        // in-plane gravity of a tilted table is not sensed.
        let a_imu = s.cm_acc0 + ws.acceleration(model, &imu, &s.rot_acc[..d - 2]);
        logger.accel(&mut rec, (a_imu - s.gravity0) * fx.accel_scale);
        rec.thrust.push(thrust_n);
        rec.t.push(clock0 + t[i]);
        // Joints.
        let delayed = &samples[i.saturating_sub(fx.encoder_delay)];
        for j in 0..n_full {
            let q = joint_angle(delayed, j) - fx.joint_offset[j];
            rec.q[j].push(if noisy { (q / enc_step).round() * enc_step } else { q });
            let (current, rate, exact) = match joints[j] {
                JointSource::Free(k) => {
                    let lagged = &samples[i.saturating_sub(lag_lines)];
                    (s.current[k], lagged.y[d + 3 + k], s.y[d + 3 + k])
                }
                JointSource::Locked(_) => (0.0, 0.0, 0.0),
            };
            rec.current[j].push(logger.current(current));
            let r = logger.rate_report(j, i, joints[j], rate, exact);
            rec.q_rate_reported[j].push(r);
        }
    }
    rec
}
