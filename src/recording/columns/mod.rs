//! Column maps: the text layout of a logger, so that another lab's logs can
//! be read without code.
//!
//! A column map is a TOML file:
//!
//! ```toml
//! delimiter = "comma"      # "tab" (default), "comma", "semicolon", "whitespace"
//! header_lines = 1         # lines to skip at the top (default 0)
//! missing = "NA"           # marker of a missing value; "NaN" is always accepted too
//! joints = 3               # number of joints N
//! ignore = [2]             # 1-based fields to skip (they must still exist)
//! field_counts = [15, 16]  # the layouts: the field counts a file may have (default: the largest index)
//!
//! [[column]]
//! index = 1                # 1-based field number
//! quantity = "time"
//! unit = "ms"
//! ```
//!
//! with one `[[column]]` per mapped field: `quantity` is one of `time`,
//! `base_x`, `base_y`, `theta`, `gyro_rate`, `accel_x`, `accel_y`, `thrust`,
//! `joint_angle`, `joint_rate`, `current`, `base_force_x`, `base_force_y`,
//! `base_torque`, `joint_command`, `command_mode`; `unit` one of the units
//! of that quantity's dimension ([`units`](super::units); `joint_command`
//! and `command_mode` take none, see `[command]`); optional `frame`
//! (`"link0"`, the default, or `"imu"`: the IMU's z axis points into the
//! floor, so a gyro rate or a y acceleration written in the IMU frame is
//! negated) for `gyro_rate`, `accel_x` and `accel_y` (for `accel_x` the two
//! frames agree), and `"table"` or `"link0"` for the base force; optional
//! `sign` (+1 or −1, default +1) for any quantity but `time`; optional
//! `scale` (default 1) and `offset` (default 0), finite numbers in the
//! column's own unit: the value is `scale × raw + offset` in `unit`, then
//! converted to SI, then the frame and the sign apply (`time` takes a
//! positive `scale`); and `joint` (1..N) for the per-joint quantities
//! (`joint_angle`, `joint_rate`, `current`, `joint_command`).
//!
//! **Optional channels.** Every quantity must be mapped exactly once (the
//! per-joint ones once per joint), except: `thrust` and `joint_rate` read
//! as 0.0 when they are not mapped; `current` may be left out (for every
//! joint: the run then records no current, and the commands that need one
//! say so per run); the base wrench (`base_force_x`, `base_force_y` and
//! `base_torque`, all three) is absent when not mapped; and the
//! joint commands (`joint_command` for every joint or none, and
//! `command_mode`) are absent when not mapped.
//!
//! **Layouts.** `field_counts` lists the field counts a file may have; the
//! first data line's count selects the layout, and every line of the file
//! must have it. In an N-field file the columns past field N are absent: they
//! must be optional quantities (and an ignored field past N is simply not
//! there). Every field from 1 to the largest count must be mapped or
//! ignored.
//!
//! **Runs** (`[runs]`): by default the runs of a folder are its `*.txt`
//! files and its subfolders holding a `Data.txt`. With
//!
//! ```toml
//! [runs]
//! pattern = "ExpLog*"      # `*` any characters, `?` one; the file name only
//! ```
//!
//! every file whose name matches, at any depth below the folder, is a run,
//! named by its path relative to the folder
//! (`ExperimentData_RED_2023_3_25_11_0/ExpLog3`); other files are not runs.
//!
//! **Time base** (`[time]`):
//!
//! ```toml
//! [time]
//! no_stamp = 0             # a time field holding this carries no stamp: leading such lines are dropped
//! repeated = "held_pose"   # "error" (default) or "held_pose": see below
//! on_gap = "truncate"      # "error" (default) or "truncate": see below
//! ```
//!
//! With `repeated = "held_pose"` a line whose stamp equals the previous
//! line's is a line on which the logger held the pose of the line before:
//! its pose (base x, y, θ) is a dropout (NaN), its other channels are
//! samples, and the lines from one distinct stamp to the next are spread
//! evenly in time between the two stamps (the lines after the last distinct
//! stamp by the run's median stamp step). The times are then strictly
//! increasing. With `on_gap = "truncate"` a step beyond the `[limits]` rule
//! ends the run on the line before it (a note says so), provided at least
//! 20 lines from the alignment line on are left; otherwise, and with
//! `on_gap = "error"`, the run cannot be used.
//!
//! **Alignment** (`[align]`, one key): `line = 101` (the default: the
//! 101st data line kept is t = 0, as in `Data.txt`), `time = 10.0` (the
//! first line at or after t = 10 s on the run's clock), or `event =
//! "power_on"` (the first line on which the joint angles are not all
//! exactly 0; before it the servos were off, and their angles and rates
//! read as NaN). A run without the line or the event cannot be used.
//!
//! **Commands** (`[command]`): the `joint_command` columns hold what
//! `[[command.mode]]` says for the line's `command_mode` value:
//!
//! ```toml
//! [command]
//! meaning = "unknown"      # in a layout without the command_mode column (default "unknown")
//! [[command.mode]]
//! value = 1                # the command_mode field's value
//! meaning = "angle"        # none, angle, rate, current, torque, raw, unknown
//! unit = "rad"             # for angle, rate, current, torque (optional scale, offset)
//! ```
//!
//! `none` reads as NaN (nothing commanded); `raw` and `unknown` are kept as
//! written; only `torque` is a torque. A mode value the map does not list is
//! an error naming the line.
//!
//! Plausibility limits ([`limits`](super::limits)): each quantity has a
//! default bound on |value| (16 g for an acceleration, 50 A for a current,
//! …); `limit = 5000` in a `[[column]]` sets that column's own bound, in
//! its unit, and `limit = inf` switches it off. A `[limits]` table sets the
//! time-step rule:
//!
//! ```toml
//! [limits]
//! max_step_s = 1.0         # no time step longer than this (s); default 1
//! max_step_ratio = 100     # nor longer than this many median steps; default 100
//! max_joint_rate = 6.0     # rad/s: the glitch checks' joint rate (default: the drive's no_load_speed, else 20)
//! max_cm_acceleration = 1  # m/s²: the system CM's (default: thrusters / total mass + a 2° tilt)
//! max_base_rate = 5        # rad/s: the base's (default: 1 + the joints' rates)
//! spike_sigmas = 10        # the glitch checks' noise margin (inf switches them off)
//! ```
//!
//! The last four bound the physically impossible samples a run may not
//! have ([`glitch`](super::glitch)).
//!
//! [`ColumnMap::data_txt`] is the conventions' 14-field `Data.txt` layout;
//! `params/columns/data-txt.toml` is the same layout written as a file, and
//! `params/columns/spot-red.toml` reads Carleton's SPOT logs.

mod column;
mod file;
mod options;
mod validate;

/// The `[limits]` keys of a column map that change the bounds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GlitchLimits {
    /// `max_joint_rate` (rad/s), every joint.
    pub max_joint_rate: Option<f64>,
    /// `max_cm_acceleration` (m/s²).
    pub max_cm_acceleration: Option<f64>,
    /// `max_base_rate` (rad/s).
    pub max_base_rate: Option<f64>,
    /// `spike_sigmas`: the noise margin (`inf` switches the checks off).
    pub spike_sigmas: Option<f64>,
}

#[cfg(test)]
mod tests;

use std::path::{Path, PathBuf};

pub use options::{
    AlignRule, CommandKind, CommandMap, CommandMode, Conversion, MIN_LINES_AFTER_ALIGN_WHEN_CUT, OnGap, Repeated,
    RunPattern, TimePolicy,
};

use super::limits::StepLimits;
pub use super::quantity::{Delimiter, Frame, Quantity};
use super::units::{Scale, Unit};

/// Errors from reading or checking a column map. Each names the file and,
/// where it applies, the key.
#[derive(Debug, thiserror::Error)]
pub enum ColumnMapError {
    /// The file could not be read at all.
    #[error("{path}: cannot read column map: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// TOML syntax error, unknown key, missing key or wrong type. The
    /// parser's message carries the line, column and key.
    #[error("{path}: {message}")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// Parser message (with line and key).
        message: String,
    },
    /// A value that parses but makes no sense as a layout.
    #[error("{path}: `{key}` = {value}: {expected}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Dotted key, e.g. `column[3].unit` (array positions are 0-based, as
        /// in parameter files).
        key: String,
        /// The offending value as written.
        value: String,
        /// What was expected instead.
        expected: String,
    },
}

/// One mapped field.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// 1-based field number.
    pub index: usize,
    /// What it holds.
    pub quantity: Quantity,
    /// The unit it is written in (`None` for `joint_command`, whose unit
    /// comes from its mode, and `command_mode`).
    pub unit: Option<Unit>,
    /// The frame it is written in (`Link0` unless the quantity has a frame).
    pub frame: Frame,
    /// Extra factor, +1 or −1.
    pub sign: f64,
    /// Factor on the raw value, in the column's unit (`scale`, default 1).
    pub factor: f64,
    /// Added after the factor, in the column's unit (`offset`, default 0).
    pub offset: f64,
    /// 1-based joint for the per-joint quantities, `None` otherwise.
    pub joint: Option<usize>,
    /// The map's bound on |value| for this column, in the column's own
    /// unit (`limit`); `None` for the quantity's default
    /// ([`limits::default_limit`](super::limits::default_limit)).
    pub limit: Option<f64>,
}

impl Column {
    /// The unit's conversion (identity for a column without a unit).
    fn unit_scale(&self) -> Scale {
        self.unit.map_or(Scale::IDENTITY, |u| u.scale())
    }

    /// The unit's name, for messages (empty without one).
    pub fn unit_name(&self) -> &'static str {
        self.unit.map_or("", |u| u.name())
    }

    /// The bound on |value| in SI units (infinite when there is none).
    pub fn limit_si(&self) -> f64 {
        match self.limit {
            Some(l) => self.unit_scale().to_si(l).abs(),
            None => super::limits::default_limit(self.quantity).unwrap_or(f64::INFINITY),
        }
    }

    /// The bound on |value| in the column's own unit (infinite when none).
    pub fn limit_raw(&self) -> f64 {
        match self.limit {
            Some(l) => l.abs(),
            None => self.unit_scale().from_si(self.limit_si()).abs(),
        }
    }

    /// The column's quantity in words: `current of joint 2`, `accel_x`.
    pub fn describe(&self) -> String {
        match self.joint {
            Some(j) => format!("{} of joint {j}", self.quantity.name()),
            None => self.quantity.name().to_string(),
        }
    }

    /// The multiplicative part of the conversion of this field's unit to
    /// SI in the conventions' frame: unit, then frame flip, then sign
    /// (without `scale` and `offset`; see [`Column::conversion`]).
    pub fn scale(&self) -> Scale {
        let flip = if self.frame == Frame::Imu && self.quantity.imu_negates() {
            -1.0
        } else {
            1.0
        };
        self.unit_scale().times(flip * self.sign)
    }

    /// The whole conversion of a raw field to SI: `scale`, `offset`, unit,
    /// frame flip and sign.
    pub fn conversion(&self) -> Conversion {
        Conversion {
            unit: self.scale(),
            scale: self.factor,
            offset: self.offset,
        }
    }
}

/// A validated logger layout. Construct it with [`ColumnMap::data_txt`],
/// [`ColumnMap::load`] or [`ColumnMap::from_toml_str`]; the fields are
/// private so that every map a reader sees is consistent.
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnMap {
    delimiter: Delimiter,
    header_lines: usize,
    missing: String,
    joints: usize,
    /// The layouts' field counts, increasing; the last is the largest.
    field_counts: Vec<usize>,
    /// Sorted by index.
    columns: Vec<Column>,
    /// Sorted.
    ignore: Vec<usize>,
    /// The time-step rule (`[limits]`).
    steps: StepLimits,
    /// The glitch checks' bounds (`[limits]`, see [`crate::recording::glitch`]).
    glitch: GlitchLimits,
    /// `[runs]`.
    runs: Option<RunPattern>,
    /// `[time]`.
    time: TimePolicy,
    /// `[align]`.
    align: AlignRule,
    /// `[command]` (`None` when no joint command is mapped).
    command: Option<CommandMap>,
}

/// Largest number of joints a map may declare (a sanity bound).
pub const MAX_JOINTS: usize = 64;

/// Largest number of fields a line may have (a sanity bound).
pub const MAX_FIELDS: usize = 1024;

impl ColumnMap {
    /// The conventions' `Data.txt` layout (thesis table 4.1), 2 joints: tab
    /// separated, no header, 14 fields, aligned on line 101.
    pub fn data_txt() -> ColumnMap {
        use Quantity::*;
        let c = |index, quantity, unit, frame, joint| Column {
            index,
            quantity,
            unit: Some(unit),
            frame,
            sign: 1.0,
            factor: 1.0,
            offset: 0.0,
            joint,
            limit: None,
        };
        let l0 = Frame::Link0;
        ColumnMap {
            delimiter: Delimiter::Tab,
            header_lines: 0,
            missing: "NaN".into(),
            joints: 2,
            field_counts: vec![14],
            columns: vec![
                c(1, Time, Unit::S, l0, None),
                c(2, BaseX, Unit::Mm, l0, None),
                c(3, BaseY, Unit::Mm, l0, None),
                c(4, Theta, Unit::Rad, l0, None),
                c(5, GyroRate, Unit::DegPerS, Frame::Imu, None),
                c(6, AccelX, Unit::G, l0, None),
                c(7, AccelY, Unit::G, Frame::Imu, None),
                c(8, Thrust, Unit::Lbf, l0, None),
                c(9, JointAngle, Unit::Rad, l0, Some(1)),
                c(10, JointAngle, Unit::Rad, l0, Some(2)),
                c(11, JointRate, Unit::RadPerS, l0, Some(1)),
                c(12, JointRate, Unit::RadPerS, l0, Some(2)),
                c(13, Current, Unit::A, l0, Some(1)),
                c(14, Current, Unit::A, l0, Some(2)),
            ],
            ignore: vec![],
            steps: StepLimits::default(),
            glitch: Default::default(),
            runs: None,
            time: TimePolicy::default(),
            align: AlignRule::default(),
            command: None,
        }
    }

    /// Read and validate a column map file.
    pub fn load(path: &Path) -> Result<ColumnMap, ColumnMapError> {
        crate::io::register_input(path);
        let text = crate::bundled::read_to_string(path).map_err(|source| ColumnMapError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text, path)
    }

    /// Parse and validate column map text; `path` is used in messages only.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<ColumnMap, ColumnMapError> {
        let file: file::ColumnMapFile = toml::from_str(text).map_err(|e| ColumnMapError::Syntax {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        validate::validate(file, path)
    }

    /// How fields are separated.
    pub fn delimiter(&self) -> Delimiter {
        self.delimiter
    }

    /// Lines skipped at the top of a file.
    pub fn header_lines(&self) -> usize {
        self.header_lines
    }

    /// The missing-value marker (besides `NaN`, always accepted).
    pub fn missing(&self) -> &str {
        &self.missing
    }

    /// Number of joints N.
    pub fn joints(&self) -> usize {
        self.joints
    }

    /// The largest number of fields a data line may have (the largest
    /// layout).
    pub fn field_count(&self) -> usize {
        *self.field_counts.last().expect("a map has a layout")
    }

    /// The field counts a file may have, increasing (one per layout).
    pub fn field_counts(&self) -> &[usize] {
        &self.field_counts
    }

    /// The field counts in words: "14", "80 or 81".
    pub fn describe_field_counts(&self) -> String {
        match self.field_counts.as_slice() {
            [n] => n.to_string(),
            [init @ .., last] => format!(
                "{} or {last}",
                init.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(", ")
            ),
            [] => String::new(),
        }
    }

    /// The mapped fields, by increasing index.
    pub fn columns(&self) -> &[Column] {
        &self.columns
    }

    /// The ignored fields (1-based), increasing.
    pub fn ignored(&self) -> &[usize] {
        &self.ignore
    }

    /// The time-step rule.
    pub fn step_limits(&self) -> StepLimits {
        self.steps
    }

    /// The bounds the glitch checks take from the map (`[limits]`).
    pub fn glitch_limits(&self) -> GlitchLimits {
        self.glitch
    }

    /// The column that holds `quantity` (of `joint`, 1-based, for the
    /// per-joint quantities), if it is mapped.
    pub fn column(&self, quantity: Quantity, joint: Option<usize>) -> Option<&Column> {
        self.columns.iter().find(|c| c.quantity == quantity && c.joint == joint)
    }

    /// `[runs]`: the file-name pattern of the runs, if the map gives one.
    pub fn run_pattern(&self) -> Option<&RunPattern> {
        self.runs.as_ref()
    }

    /// `[time]`: how the stamps become a time base.
    pub fn time_policy(&self) -> TimePolicy {
        self.time
    }

    /// `[align]`: the line that is t = 0.
    pub fn align_rule(&self) -> AlignRule {
        self.align
    }

    /// `[command]`: what the joint commands mean (`None` when none is
    /// mapped).
    pub fn command_map(&self) -> Option<&CommandMap> {
        self.command.as_ref()
    }

    /// True when the map reads every joint's current.
    pub fn maps_current(&self) -> bool {
        self.joints > 0 && self.column(Quantity::Current, Some(1)).is_some()
    }
}
