//! Plausibility limits, checked as a run is read: a value that no sensor of
//! an air-bearing vehicle can produce, or a gap in the time stamps far
//! beyond the logger's cycle, is an error naming the file, the line, the
//! field and the value, not a number silently carried into (or blanked out
//! of) the analysis.
//!
//! **Values.** Each quantity has a default bound on its magnitude, in SI
//! units after conversion ([`default_limit`]):
//!
//! | quantity | bound | why |
//! |---|---|---|
//! | `base_x`, `base_y` | 10 m | an air-bearing table is a few metres across |
//! | `theta`, `joint_angle` | 100 rad | about 16 turns; a recorded angle is within a turn or two |
//! | `gyro_rate` | 2000 °/s (34.9 rad/s) | the full scale of the widest-range MEMS gyros |
//! | `joint_rate` | 1000 rad/s | beyond any gearmotor's output shaft; the reports are unreliable, not absurd |
//! | `accel_x`, `accel_y` | 16 g (156.9 m/s²) | the full scale of the widest common MEMS accelerometer range |
//! | `thrust` | 100 N | the ABV's thrusters give 0.38 N each; cold-gas thrusters on a table give a few newtons |
//! | `current` | 50 A | the ABV's drives limit the current to ±0.9 A; a table-top arm's drives are rated at a few amperes |
//! | `base_force_x`, `base_force_y` | 100 N | as `thrust` |
//! | `base_torque` | 100 N m | a few newtons at a metre's lever arm, far beyond it |
//!
//! `joint_command` and `command_mode` have no bound: what a command holds
//! depends on its mode, and a mode must be one the map names.
//!
//! A column map may set its own bound for a column with `limit`, in that
//! column's unit (`limit = 5000` on a current column in mA), or switch the
//! check off with `limit = inf`. A value whose SI conversion is not finite
//! (1e308 g) is always an error.
//!
//! **Time steps.** The thesis's logger has a nominal 10-ms cycle with
//! jitter and stalls of a few cycles (up to about 60 ms). A step longer
//! than [`StepLimits::max_ratio`] times the run's median step (default 100)
//! or longer than [`StepLimits::max_step`] (default 1 s) is a pause or a
//! clock jump, across which no derivative can be taken: an error naming the
//! line and the two stamps. A column map's `[limits]` table changes the
//! rule (`max_step_ratio`, `max_step_s`; `inf` switches either off).

use super::quantity::Quantity;
use super::units::{RAD_PER_DEG, STANDARD_GRAVITY};

/// The default bound on |value| of a quantity, in SI units, or `None` for
/// time (whose steps are checked instead, [`StepLimits`]) and for the joint
/// commands and the mode column (no bound).
pub fn default_limit(q: Quantity) -> Option<f64> {
    Some(match q {
        Quantity::Time | Quantity::JointCommand | Quantity::CommandMode => return None,
        Quantity::BaseX | Quantity::BaseY => 10.0,
        Quantity::Theta | Quantity::JointAngle => 100.0,
        Quantity::GyroRate => 2000.0 * RAD_PER_DEG,
        Quantity::JointRate => 1000.0,
        Quantity::AccelX | Quantity::AccelY => 16.0 * STANDARD_GRAVITY,
        Quantity::Thrust | Quantity::BaseForceX | Quantity::BaseForceY => 100.0,
        Quantity::BaseTorque => 100.0,
        Quantity::Current => 50.0,
    })
}

/// The time-step rule of a column map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepLimits {
    /// No step may exceed this many times the run's median step.
    pub max_ratio: f64,
    /// No step may exceed this (s).
    pub max_step: f64,
}

impl Default for StepLimits {
    fn default() -> Self {
        StepLimits {
            max_ratio: 100.0,
            max_step: 1.0,
        }
    }
}

/// A step that breaks the rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepViolation {
    /// 0-based index of the sample after the gap.
    pub index: usize,
    /// The stamp before the gap (s).
    pub previous: f64,
    /// The stamp after it (s).
    pub value: f64,
    /// The run's median step (s).
    pub median: f64,
}

impl StepLimits {
    /// The first step of the strictly increasing stamps `t` that breaks the
    /// rule, if any.
    pub fn check(&self, t: &[f64]) -> Option<StepViolation> {
        if t.len() < 3 {
            return None;
        }
        let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        let first_bad = |median: f64| {
            t.windows(2).position(|w| {
                let d = w[1] - w[0];
                d > self.max_step || d > self.max_ratio * median
            })
        };
        let median = crate::stats::robust::upper_median_in_place(&mut steps);
        first_bad(median).map(|k| StepViolation {
            index: k + 1,
            previous: t[k],
            value: t[k + 1],
            median,
        })
    }

    /// The rule in words, for messages.
    pub fn describe(&self) -> String {
        let ratio = if self.max_ratio.is_finite() {
            format!("{} times the run's median step", self.max_ratio)
        } else {
            String::new()
        };
        let step = if self.max_step.is_finite() {
            format!("{} s", self.max_step)
        } else {
            String::new()
        };
        match (ratio.is_empty(), step.is_empty()) {
            (false, false) => format!("no step longer than {ratio} or {step}"),
            (false, true) => format!("no step longer than {ratio}"),
            (true, false) => format!("no step longer than {step}"),
            (true, true) => "any step".into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stamps(steps: &[f64]) -> Vec<f64> {
        let mut t = vec![1000.0];
        for s in steps {
            t.push(t.last().unwrap() + s);
        }
        t
    }

    #[test]
    fn logger_stalls_pass_and_long_gaps_do_not() {
        let mut steps = vec![0.0104; 400];
        steps[50] = 0.060; // a stall of about six cycles, as in the thesis's data
        steps[51] = 0.0095;
        assert_eq!(StepLimits::default().check(&stamps(&steps)), None);
        steps[200] = 1000.0;
        let v = StepLimits::default().check(&stamps(&steps)).unwrap();
        assert_eq!(v.index, 201);
        assert!((v.value - v.previous - 1000.0).abs() < 1e-9);
        assert!((v.median - 0.0104).abs() < 1e-12);
        // Over a second: the absolute rule; 144 median steps: the ratio rule.
        steps[200] = 1.5;
        assert!(StepLimits::default().check(&stamps(&steps)).is_some());
        let ratio_only = StepLimits {
            max_step: f64::INFINITY,
            ..Default::default()
        };
        assert!(ratio_only.check(&stamps(&steps)).is_some());
        steps[200] = 0.5; // 48 median steps, under a second
        assert_eq!(StepLimits::default().check(&stamps(&steps)), None);
        let lax = StepLimits {
            max_ratio: f64::INFINITY,
            max_step: f64::INFINITY,
        };
        assert_eq!(lax.check(&stamps(&steps)), None);
    }

    #[test]
    fn every_quantity_but_time_has_a_bound() {
        for q in super::super::quantity::ALL_QUANTITIES {
            let unbounded = matches!(q, Quantity::Time | Quantity::JointCommand | Quantity::CommandMode);
            assert_eq!(default_limit(q).is_none(), unbounded, "{q:?}");
        }
        assert!((default_limit(Quantity::AccelX).unwrap() - 156.9064).abs() < 1e-9);
    }
}
