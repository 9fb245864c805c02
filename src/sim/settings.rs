//! The logger's sensor settings (`[sensors]` of the scenario file), below
//! the scenario, the model forms (which may change them) and the logger.

use serde::{Deserialize, Serialize};

/// Sensor settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sensors {
    /// ARToolkit position noise (m).
    pub vision_m: f64,
    /// ARToolkit attitude noise (rad).
    pub vision_rad: f64,
    /// Fraction of lines in a dropout.
    pub vision_dropout_rate: f64,
    /// Mean dropout length (lines).
    pub vision_dropout_mean_length: f64,
    /// Gyro noise (deg/s).
    pub gyro_dps: f64,
    /// Accelerometer noise (g).
    pub accel_g: f64,
    /// Encoder counts per revolution.
    pub encoder_counts: u32,
    /// Current ADC resolution (A per count).
    pub current_lsb: f64,
    /// Current noise before the ADC (A).
    pub current_noise: f64,
    /// Lag of the motor controllers' rate reports (s).
    pub rate_report_lag: f64,
    /// Scale error of the rate reports.
    pub rate_report_scale: f64,
    /// Noise of the rate reports (rad/s).
    pub rate_report_noise: f64,
    /// Probability a rate report repeats the previous one.
    pub rate_report_stale: f64,
}
