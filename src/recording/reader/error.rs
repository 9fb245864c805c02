//! Errors from reading a run: each names the file and, where it applies,
//! the 1-based line (counting header lines) and field, the value and what
//! was expected.

use std::path::{Path, PathBuf};

/// Errors from reading a run. Every message names the file.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// The file could not be read.
    #[error("{path}: cannot read recording: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// The file is a symbolic link to nothing (a run that moved or was
    /// deleted).
    #[error("{path}: is a symbolic link to {target}, which does not exist; this run cannot be read")]
    DanglingLink {
        /// The link.
        path: PathBuf,
        /// Where it points.
        target: PathBuf,
    },
    /// The file has no data lines.
    #[error("{path}: no data lines (expected one sample per line)")]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// A line has the wrong number of fields (a blank line in the middle of
    /// the data has 0). `hint` says what the line holds instead (another
    /// delimiter, a blank line, the field the map expects last).
    #[error("{path}, line {line}: expected {expected} fields, found {found}{hint}")]
    FieldCount {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// Fields the column map asks for.
        expected: usize,
        /// Fields on the line.
        found: usize,
        /// What the line holds instead, starting with "; " (or empty).
        hint: String,
    },
    /// A value beyond the plausible range of its quantity
    /// ([`limits`](crate::recording::limits)).
    #[error("{path}, line {line}, field {field} ({quantity}): {detail}")]
    OutOfRange {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// 1-based field number.
        field: usize,
        /// The quantity, e.g. `current of joint 1`.
        quantity: String,
        /// The value as written with its unit, the bound, and how to change it.
        detail: String,
    },
    /// A gap in the time stamps far beyond the logger's cycle.
    #[error(
        "{path}, line {line}: the time stamp jumps from {} s (line {previous_line}) to {} s, a step of {} s, {} times the run's median step of {median:.6} s; expected {rule} (a logger stall lasts a few cycles; a longer gap is a pause or a clock jump, across which no derivative can be taken; a column map's [limits] changes the rule)",
        stamp(*.previous), stamp(*.value), step_text(*.step), ratio_text(*.ratio)
    )]
    TimeGap {
        /// The file.
        path: PathBuf,
        /// 1-based line after the gap.
        line: usize,
        /// 1-based line before it.
        previous_line: usize,
        /// The stamp before (s).
        previous: f64,
        /// The stamp after (s).
        value: f64,
        /// The step (s).
        step: f64,
        /// Step over median step.
        ratio: f64,
        /// The run's median step (s).
        median: f64,
        /// The rule in words.
        rule: String,
    },
    /// A field is not a number (or is empty).
    #[error("{path}, line {line}, field {field}: expected a number, found `{value}`")]
    NotNumeric {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// 1-based field number.
        field: usize,
        /// The field's text (shortened if long).
        value: String,
    },
    /// NaN, the missing-value marker or an infinity where a finite number is
    /// required: anywhere but the three vision fields (and an infinity
    /// there too).
    #[error(
        "{path}, line {line}, field {field}: expected a finite number, found {value} (NaN, a missing value or an \
         infinity; only the vision fields base x, base y and θ may be NaN)"
    )]
    UnexpectedNan {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// 1-based field number.
        field: usize,
        /// The field's text.
        value: String,
    },
    /// Only some of the three vision fields are missing.
    #[error(
        "{path}, line {line}: only some of the vision fields (base x, base y, θ) are NaN; a dropout blanks all three"
    )]
    PartialDropout {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
    },
    /// A time stamp is earlier than the previous line's.
    #[error(
        "{path}, line {line}: time {} s is earlier than the previous line's {} s; expected strictly increasing time stamps",
        stamp(*.value), stamp(*.previous)
    )]
    TimeNotIncreasing {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// The previous line's time (s).
        previous: f64,
        /// This line's time (s).
        value: f64,
    },
    /// A time stamp far ahead of both neighbours: the line after it is
    /// earlier, but later than the line before it, so this stamp (not the
    /// next) is the one that is wrong.
    #[error(
        "{path}, line {line}: time {} s lies ahead of the next line's {} s (line {next_line}), which follows the previous line's {} s; a stamp that jumps ahead for one line is corrupt; expected strictly increasing time stamps",
        stamp(*.value), stamp(*.next), stamp(*.previous)
    )]
    TimeJumpsAhead {
        /// The file.
        path: PathBuf,
        /// 1-based line of the stamp that jumps ahead.
        line: usize,
        /// Its time (s).
        value: f64,
        /// The previous line's time (s).
        previous: f64,
        /// The next line's time (s).
        next: f64,
        /// 1-based line of the next line.
        next_line: usize,
    },
    /// A time stamp equals the previous line's.
    #[error(
        "{path}, line {line}: time {} s repeats the previous line's; expected strictly increasing time stamps",
        stamp(*.value)
    )]
    DuplicateTime {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// The repeated time (s).
        value: f64,
    },
    /// Too few data lines to realign the run on its alignment line.
    #[error("{path}: {lines} data lines, expected at least {needed} ({why})")]
    TooShort {
        /// The file.
        path: PathBuf,
        /// Data lines found (kept).
        lines: usize,
        /// Data lines needed.
        needed: usize,
        /// Why that many, in words.
        why: String,
    },
    /// A line's mode column holds a mode the column map does not list.
    #[error(
        "{path}, line {line}, field {field} (command_mode): mode {value} is not one of the column map's modes; expected one of {known} ([[command.mode]] in the column map)"
    )]
    UnknownMode {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// 1-based field number.
        field: usize,
        /// The field's text.
        value: String,
        /// The known modes, in words.
        known: String,
    },
    /// No line carries a time stamp.
    #[error(
        "{path}: no line carries a time stamp: the time field of all {lines} data lines is {marker}, the column map's `[time] no_stamp` (the position system never started); this run cannot be used"
    )]
    NoStamps {
        /// The file.
        path: PathBuf,
        /// Data lines.
        lines: usize,
        /// The no-stamp value as written.
        marker: String,
    },
    /// Too few distinct stamps to build a time base.
    #[error(
        "{path}: only {stamps} distinct time stamp(s) on {lines} data lines (from line {first}); expected at least 3 to make a time base"
    )]
    TooFewStamps {
        /// The file.
        path: PathBuf,
        /// Distinct stamps.
        stamps: usize,
        /// Data lines kept.
        lines: usize,
        /// 1-based line of the first kept line.
        first: usize,
    },
    /// A physically impossible sample that cannot be taken out as a glitch
    /// ([`glitch`](crate::recording::glitch)): a joint or the pose that
    /// jumps and stays, a reading beyond its limit for longer than a spike,
    /// a commanded thrust beyond the thrusters.
    #[error("{path}, line {line}{} ({channel}): {detail}", field_text(.field))]
    Glitch {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based field, when the channel is a column.
        field: Option<usize>,
        /// The channel.
        channel: String,
        /// What it does, and the bound.
        detail: String,
    },
    /// The alignment rule finds no line.
    #[error("{path}: {what}, so this run has nothing to align on (the column map's [align] {rule}); it cannot be used")]
    NoAlignment {
        /// The file.
        path: PathBuf,
        /// What was looked for and not found, in words.
        what: String,
        /// The rule in words.
        rule: String,
    },
}

impl RecordingError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            RecordingError::Io { path, .. }
            | RecordingError::DanglingLink { path, .. }
            | RecordingError::Empty { path }
            | RecordingError::FieldCount { path, .. }
            | RecordingError::OutOfRange { path, .. }
            | RecordingError::TimeGap { path, .. }
            | RecordingError::NotNumeric { path, .. }
            | RecordingError::UnexpectedNan { path, .. }
            | RecordingError::PartialDropout { path, .. }
            | RecordingError::TimeNotIncreasing { path, .. }
            | RecordingError::TimeJumpsAhead { path, .. }
            | RecordingError::DuplicateTime { path, .. }
            | RecordingError::TooShort { path, .. }
            | RecordingError::UnknownMode { path, .. }
            | RecordingError::NoStamps { path, .. }
            | RecordingError::TooFewStamps { path, .. }
            | RecordingError::Glitch { path, .. }
            | RecordingError::NoAlignment { path, .. } => path,
        }
    }

    /// The 1-based line the error is about, if any.
    pub fn line(&self) -> Option<usize> {
        match self {
            RecordingError::FieldCount { line, .. }
            | RecordingError::OutOfRange { line, .. }
            | RecordingError::TimeGap { line, .. }
            | RecordingError::NotNumeric { line, .. }
            | RecordingError::UnexpectedNan { line, .. }
            | RecordingError::PartialDropout { line, .. }
            | RecordingError::TimeNotIncreasing { line, .. }
            | RecordingError::TimeJumpsAhead { line, .. }
            | RecordingError::DuplicateTime { line, .. }
            | RecordingError::UnknownMode { line, .. }
            | RecordingError::Glitch { line, .. } => Some(*line),
            _ => None,
        }
    }
}

/// ", field F" for a field, or nothing.
fn field_text(field: &Option<usize>) -> String {
    field.map(|f| format!(", field {f}")).unwrap_or_default()
}

/// A time stamp for a message: as written for any real clock, in exponent
/// notation beyond 10¹⁵ s (1e308 is `1e308`, not 309 digits).
pub(crate) fn stamp(t: f64) -> String {
    if t.is_finite() && t.abs() >= 1e15 {
        format!("{t:e}")
    } else {
        format!("{t}")
    }
}

fn step_text(step: f64) -> String {
    if step.abs() >= 1e6 {
        format!("{step:.3e}")
    } else {
        format!("{step:.6}")
    }
}

fn ratio_text(ratio: f64) -> String {
    if ratio.abs() >= 1e6 {
        format!("{ratio:.2e}")
    } else {
        format!("{ratio:.0}")
    }
}
