//! The SPOT scenario file (params/spot/scenario.toml): the logger's clock,
//! the phases of a run, the sensors, the servos, the lab's controller, the
//! thrusters' PWM, the arm's motion and the initial rest; and the model
//! forms (`--form KEY=VALUE`) that change one run setting without editing
//! the file. Every key is required (a typo is an error, never a default).

use crate::thrusters::pwm::MinPulse;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The logger and PhaseSpace clocks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Timing {
    /// Line period (s).
    pub line_period: f64,
    /// 1σ of a line's time about its slot (s).
    pub line_jitter: f64,
    /// Lines logged before t = 0, uniform in the range.
    pub lead_lines: [usize; 2],
    /// PhaseSpace frame rate (Hz).
    pub frame_rate: f64,
    /// 1σ of a frame's stamp (s).
    pub frame_jitter: f64,
    /// Experiment time of the first frame (s), uniform.
    pub first_frame: [f64; 2],
    /// Probability that a frame is lost.
    pub frame_drop: f64,
    /// Experiment time a run lasts (s).
    pub duration: f64,
}

/// When things happen (s of experiment time).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Phases {
    /// The IMU's calibration.
    pub imu_calibration: f64,
    /// Air bearings on and the arm powered.
    pub power_on: f64,
    /// The thrusters take over.
    pub control_start: f64,
    /// The arm starts moving.
    pub arm_motion_start: f64,
}

/// PhaseSpace.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Camera {
    /// Lag behind the encoders (s), uniform per run.
    pub lag: [f64; 2],
    /// Position noise (m, 1σ).
    pub position_noise: f64,
    /// Attitude noise (rad, 1σ).
    pub attitude_noise: f64,
}

/// The IMU.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Imu {
    /// Accelerometer noise x, y, z (m/s², 1σ).
    pub accel_noise: [f64; 3],
    /// 1σ of the accelerometer bias left after calibration (m/s²).
    pub accel_bias: f64,
    /// Gyro noise (rad/s, 1σ).
    pub gyro_noise: f64,
    /// 1σ of the gyro bias left after calibration (rad/s).
    pub gyro_bias: f64,
    /// Gyro resolution (rad/s).
    pub gyro_lsb: f64,
    /// Accelerometer readings before calibration (m/s²).
    pub precal_accel: [f64; 3],
    /// Gyro readings before calibration (rad/s).
    pub precal_gyro: [f64; 3],
    /// Relative 1σ of the pre-calibration readings between runs.
    pub precal_spread: f64,
    /// Lines of the start-up ramp.
    pub startup_lines: usize,
}

/// The arm's servos.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Servos {
    /// Natural frequency per joint (rad/s).
    pub natural_frequency: Vec<f64>,
    /// Damping ratio per joint.
    pub damping: Vec<f64>,
    /// Largest joint acceleration (rad/s²).
    pub max_acceleration: Vec<f64>,
    /// Encoder counts per revolution.
    pub counts: u32,
    /// Where the readings sit between counts (fraction of a count), per joint.
    pub count_offset: Vec<f64>,
    /// Rate resolution (rad/s).
    pub rate_lsb: f64,
    /// The pose commanded at power-on (rad).
    pub start_pose: Vec<f64>,
    /// Uniform half-width of the rest pose about the start pose (rad).
    pub rest_spread: Vec<f64>,
}

/// The lab's base controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Controller {
    /// Proportional gains x, y, θ.
    pub kp: [f64; 3],
    /// Derivative gains x, y, θ.
    pub kd: [f64; 3],
    /// Saturation of each Table-frame force component (N).
    pub force_limit: f64,
    /// Saturation of the torque (N m).
    pub torque_limit: f64,
    /// Lines between computing a command and logging it.
    pub command_lag_lines: usize,
    /// Table size (m).
    pub table: [f64; 2],
    /// The setpoint of the controlled phase before the experiment (x, y, θ).
    pub first_setpoint: [f64; 3],
    /// How long each setpoint of the experiment is held (s), uniform.
    pub setpoint_hold: [f64; 2],
    /// Distance of setpoints from the table's edges (m).
    pub margin: f64,
    /// Largest attitude change between setpoints (rad).
    pub attitude_step: f64,
}

/// PWM and valves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Thrusters {
    /// PWM period (s).
    pub pwm_period: f64,
    /// Shortest valve opening (s).
    pub min_pulse: f64,
    /// What a shorter pulse does.
    pub min_pulse_rule: MinPulse,
}

/// The arm's motion in the experiment phase.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Arm {
    /// Start of the first move after `arm_motion_start` (s), uniform.
    pub first_move: [f64; 2],
    /// Peak rate of the fastest joint in a move (rad/s).
    pub max_rate: f64,
    /// Pause between moves (s), uniform.
    pub hold: [f64; 2],
    /// Joint limits (rad).
    pub limits: Vec<[f64; 2]>,
    /// Largest move of one joint (rad).
    pub max_step: f64,
}

/// Where the base rests before the air is on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// Base x range (m).
    pub x: [f64; 2],
    /// Base y range (m).
    pub y: [f64; 2],
    /// Attitude range (rad).
    pub attitude: [f64; 2],
    /// 1σ of the CM velocity the air gives (m/s).
    pub velocity_sd: f64,
    /// 1σ of the rate the air gives (rad/s).
    pub rate_sd: f64,
}

/// The BLACK platform beside RED.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Black {
    /// x range (m).
    pub x: [f64; 2],
    /// y range (m).
    pub y: [f64; 2],
    /// Attitude range (rad).
    pub attitude: [f64; 2],
    /// Largest |rate| once floating (rad/s).
    pub rate: f64,
}

/// The whole file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpotScenario {
    /// Clocks.
    pub timing: Timing,
    /// Phases.
    pub phases: Phases,
    /// PhaseSpace.
    pub camera: Camera,
    /// IMU.
    pub imu: Imu,
    /// Servos.
    pub servos: Servos,
    /// Base controller.
    pub controller: Controller,
    /// PWM and valves.
    pub thrusters: Thrusters,
    /// Arm motion.
    pub arm: Arm,
    /// Initial rest.
    pub initial: Initial,
    /// BLACK.
    pub black: Black,
}

/// The shortest controlled phase a run may have (s): the thrusters must
/// hold the base for this long after `control_start` (the lab's Phase 2).
pub const MIN_CONTROLLED: f64 = 30.0;

impl SpotScenario {
    /// Read and check a scenario file.
    pub fn load(path: &Path) -> anyhow::Result<SpotScenario> {
        crate::io::register_input(path);
        let text = crate::bundled::read_to_string(path)
            .map_err(|e| anyhow::anyhow!("{}: cannot read the SPOT scenario: {e}", path.display()))?;
        let s: SpotScenario =
            toml::from_str(&text).map_err(|e| anyhow::anyhow!("{}: {}", path.display(), e.to_string().trim_end()))?;
        s.check(3).map_err(|m| anyhow::anyhow!("{}: {m}", path.display()))?;
        Ok(s)
    }

    /// Check ranges and per-joint lists against a vehicle of `n` joints.
    pub fn check(&self, n: usize) -> Result<(), String> {
        let pos = |k: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("`{k}` = {v}: expected a positive, finite number"))
            }
        };
        let nonneg = |k: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(format!("`{k}` = {v}: expected a finite number ≥ 0"))
            }
        };
        let range = |k: &str, r: [f64; 2]| {
            if r[0].is_finite() && r[1].is_finite() && r[0] <= r[1] {
                Ok(())
            } else {
                Err(format!("`{k}` = {r:?}: expected [low, high] with low ≤ high"))
            }
        };
        let t = &self.timing;
        pos("timing.line_period", t.line_period)?;
        nonneg("timing.line_jitter", t.line_jitter)?;
        if t.line_jitter >= 0.2 * t.line_period {
            return Err(format!(
                "`timing.line_jitter` = {}: expected less than a fifth of the line period, so that lines keep their order",
                t.line_jitter
            ));
        }
        if t.lead_lines[0] > t.lead_lines[1] {
            return Err(format!(
                "`timing.lead_lines` = {:?}: expected [low, high]",
                t.lead_lines
            ));
        }
        pos("timing.frame_rate", t.frame_rate)?;
        nonneg("timing.frame_jitter", t.frame_jitter)?;
        range("timing.first_frame", t.first_frame)?;
        if !(0.0..0.5).contains(&t.frame_drop) {
            return Err(format!(
                "`timing.frame_drop` = {}: expected a probability below 0.5",
                t.frame_drop
            ));
        }
        pos("timing.duration", t.duration)?;
        let p = &self.phases;
        let order = [
            ("phases.imu_calibration", p.imu_calibration),
            ("phases.power_on", p.power_on),
            ("phases.control_start", p.control_start),
            ("phases.arm_motion_start", p.arm_motion_start),
        ];
        for w in order.windows(2) {
            if !(w[0].1.is_finite() && w[1].1.is_finite() && w[0].1 >= 0.0 && w[0].1 < w[1].1) {
                return Err(format!(
                    "`{}` = {} and `{}` = {}: the phases come in this order, each after the one before",
                    w[0].0, w[0].1, w[1].0, w[1].1
                ));
            }
        }
        range("camera.lag", self.camera.lag)?;
        nonneg("camera.lag", self.camera.lag[0])?;
        nonneg("camera.position_noise", self.camera.position_noise)?;
        nonneg("camera.attitude_noise", self.camera.attitude_noise)?;
        let i = &self.imu;
        for v in i.accel_noise {
            nonneg("imu.accel_noise", v)?;
        }
        nonneg("imu.accel_bias", i.accel_bias)?;
        nonneg("imu.gyro_noise", i.gyro_noise)?;
        nonneg("imu.gyro_bias", i.gyro_bias)?;
        pos("imu.gyro_lsb", i.gyro_lsb)?;
        nonneg("imu.precal_spread", i.precal_spread)?;
        let s = &self.servos;
        for (k, v) in [
            ("servos.natural_frequency", &s.natural_frequency),
            ("servos.damping", &s.damping),
            ("servos.max_acceleration", &s.max_acceleration),
            ("servos.count_offset", &s.count_offset),
            ("servos.start_pose", &s.start_pose),
            ("servos.rest_spread", &s.rest_spread),
        ] {
            if v.len() != n {
                return Err(format!("`{k}` has {} entries; the vehicle has {n} joints", v.len()));
            }
        }
        for j in 0..n {
            pos("servos.natural_frequency", s.natural_frequency[j])?;
            pos("servos.damping", s.damping[j])?;
            pos("servos.max_acceleration", s.max_acceleration[j])?;
            nonneg("servos.rest_spread", s.rest_spread[j])?;
        }
        if s.counts == 0 {
            return Err("`servos.counts` = 0: expected the counts per revolution".into());
        }
        pos("servos.rate_lsb", s.rate_lsb)?;
        let c = &self.controller;
        for v in c.kp.iter().chain(&c.kd) {
            nonneg("controller.kp/kd", *v)?;
        }
        pos("controller.force_limit", c.force_limit)?;
        pos("controller.torque_limit", c.torque_limit)?;
        pos("controller.table", c.table[0].min(c.table[1]))?;
        range("controller.setpoint_hold", c.setpoint_hold)?;
        pos("controller.setpoint_hold", c.setpoint_hold[0])?;
        nonneg("controller.margin", c.margin)?;
        if 2.0 * c.margin >= c.table[0].min(c.table[1]) {
            return Err(format!(
                "`controller.margin` = {}: leaves no room on a {} × {} m table",
                c.margin, c.table[0], c.table[1]
            ));
        }
        nonneg("controller.attitude_step", c.attitude_step)?;
        pos("thrusters.pwm_period", self.thrusters.pwm_period)?;
        nonneg("thrusters.min_pulse", self.thrusters.min_pulse)?;
        let a = &self.arm;
        range("arm.first_move", a.first_move)?;
        range("arm.hold", a.hold)?;
        pos("arm.max_rate", a.max_rate)?;
        pos("arm.max_step", a.max_step)?;
        if a.limits.len() != n {
            return Err(format!(
                "`arm.limits` has {} entries; the vehicle has {n} joints",
                a.limits.len()
            ));
        }
        for l in &a.limits {
            range("arm.limits", *l)?;
        }
        let ini = &self.initial;
        range("initial.x", ini.x)?;
        range("initial.y", ini.y)?;
        range("initial.attitude", ini.attitude)?;
        nonneg("initial.velocity_sd", ini.velocity_sd)?;
        nonneg("initial.rate_sd", ini.rate_sd)?;
        range("black.x", self.black.x)?;
        range("black.y", self.black.y)?;
        range("black.attitude", self.black.attitude)?;
        nonneg("black.rate", self.black.rate)?;
        Ok(())
    }
}

/// What the arm does in a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ArmForm {
    /// Powered at `power_on`, position control (mode 1), moved in the experiment.
    #[default]
    Powered,
    /// Never powered while the lab's software runs on (mode 1 from
    /// `power_on`, as in the 2023-03-26 11:07 log `ExpLog`): the servos
    /// report exactly 0, the arm stays rigid at its rest pose.
    Unpowered,
    /// Never powered and the software never turns it on: mode 0 throughout.
    Off,
}

/// The SPOT model forms (`--form KEY=VALUE`); unset: the scenario's values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SpotForms {
    /// The camera's lag (s): one value for every run, or `[low, high]`
    /// drawn uniformly per run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub camera_lag: Option<LagForm>,
    /// Shortest valve opening (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_pulse: Option<f64>,
    /// What a shorter pulse does.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_pulse_rule: Option<MinPulse>,
    /// The arm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub arm: Option<ArmForm>,
    /// Run length (s of experiment time).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    /// Lines between computing a command and logging it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub command_lag_lines: Option<usize>,
}

/// The camera lag of `--form camera_lag=S` or `camera_lag=[LOW,HIGH]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum LagForm {
    /// The same lag in every run (s).
    Fixed(f64),
    /// Uniform per run in [low, high] (s).
    Range([f64; 2]),
}

impl LagForm {
    fn range(self) -> [f64; 2] {
        match self {
            LagForm::Fixed(l) => [l, l],
            LagForm::Range(r) => r,
        }
    }
}

/// The forms' keys, for messages.
pub const FORM_KEYS: [&str; 6] = [
    "camera_lag",
    "min_pulse",
    "min_pulse_rule",
    "arm",
    "duration",
    "command_lag_lines",
];

impl SpotForms {
    /// Parse `KEY=VALUE` pairs.
    pub fn parse(pairs: &[String]) -> Result<SpotForms, String> {
        let mut table = toml::Table::new();
        for pair in pairs {
            let (key, value) = pair
                .split_once('=')
                .ok_or_else(|| format!("--form {pair}: expected KEY=VALUE, e.g. --form camera_lag=0.3"))?;
            let key = key.trim();
            if !FORM_KEYS.contains(&key) {
                return Err(format!(
                    "--form {pair}: unknown form `{key}` for --experiment spot; the forms are {}",
                    FORM_KEYS.join(", ")
                ));
            }
            let value = value.trim();
            let parsed = toml::from_str::<toml::Table>(&format!("v = {value}"))
                .ok()
                .and_then(|mut t| t.remove("v"))
                .unwrap_or_else(|| toml::Value::String(value.to_string()));
            table.insert(key.to_string(), parsed);
        }
        let f: SpotForms = table
            .try_into()
            .map_err(|e: toml::de::Error| format!("--form: {}", e.message().trim_end()))?;
        let nonneg = |k: &str, v: Option<f64>| match v {
            Some(x) if !(x.is_finite() && x >= 0.0) => Err(format!("--form {k}={x}: expected a finite number ≥ 0")),
            _ => Ok(()),
        };
        if let Some(l) = f.camera_lag {
            let [lo, hi] = l.range();
            if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo <= hi) {
                return Err(format!(
                    "--form camera_lag={l:?}: expected a lag in s ≥ 0, or [low, high] with 0 ≤ low ≤ high"
                ));
            }
        }
        nonneg("min_pulse", f.min_pulse)?;
        if let Some(d) = f.duration
            && !(d.is_finite() && d > 0.0)
        {
            return Err(format!("--form duration={d}: expected a positive number of seconds"));
        }
        Ok(f)
    }

    /// The scenario with the forms applied.
    pub fn apply(&self, s: &SpotScenario) -> SpotScenario {
        let mut s = s.clone();
        if let Some(l) = self.camera_lag {
            s.camera.lag = l.range();
        }
        if let Some(m) = self.min_pulse {
            s.thrusters.min_pulse = m;
        }
        if let Some(r) = self.min_pulse_rule {
            s.thrusters.min_pulse_rule = r;
        }
        if let Some(d) = self.duration {
            s.timing.duration = d;
        }
        if let Some(n) = self.command_lag_lines {
            s.controller.command_lag_lines = n;
        }
        s
    }

    /// True when no form is set.
    pub fn is_default(&self) -> bool {
        *self == SpotForms::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_scenario_loads_and_forms_override_it() {
        let s = SpotScenario::load(Path::new("params/spot/scenario.toml")).unwrap();
        let f = SpotForms::parse(&[
            "camera_lag=0.3".into(),
            "arm=unpowered".into(),
            "min_pulse_rule=stretch".into(),
        ])
        .unwrap();
        assert_eq!(f.arm, Some(ArmForm::Unpowered));
        let t = f.apply(&s);
        assert_eq!(t.camera.lag, [0.3, 0.3]);
        let r = SpotForms::parse(&["camera_lag=[0.25, 0.4]".into()]).unwrap().apply(&s);
        assert_eq!(r.camera.lag, [0.25, 0.4]);
        assert!(SpotForms::parse(&["camera_lag=[0.4, 0.25]".into()]).is_err());
        assert_eq!(t.thrusters.min_pulse_rule, MinPulse::Stretch);
        let e = SpotForms::parse(&["coulomb_smoothing=0.1".into()]).unwrap_err();
        assert!(
            e.contains("unknown form `coulomb_smoothing`") && e.contains("camera_lag"),
            "{e}"
        );
        let e = SpotForms::parse(&["arm=floppy".into()]).unwrap_err();
        assert!(e.contains("floppy"), "{e}");
        let e = SpotForms::parse(&["duration=-3".into()]).unwrap_err();
        assert!(e.contains("duration=-3"), "{e}");
    }
}
