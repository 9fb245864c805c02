//! Reading a run: logger text → [`Recording`] in SI units and the
//! conventions' frames, converted here and nowhere else.
//!
//! The reader accepts CRLF line ends, trailing white space on a line, a UTF-8
//! byte-order mark and blank lines at the end of the file; anything else that
//! does not fit the [`ColumnMap`] is an error naming the file, the 1-based
//! line (counting header lines) and, where it applies, the 1-based field.

use std::path::{Path, PathBuf};

use super::columns::{ColumnMap, Delimiter, Quantity};
use super::units::Scale;
use super::{COMMAND_LINE, Recording};

/// Longest field text quoted in an error message.
const MAX_QUOTED: usize = 48;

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
    /// ([`limits`](super::limits)).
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
        "{path}, line {line}: the time stamp jumps from {previous} s (line {previous_line}) to {value} s, a step of {step:.6} s, {ratio:.0} times the run's median step of {median:.6} s; expected {rule} (a logger stall lasts a few cycles; a longer gap is a pause or a clock jump, across which no derivative can be taken; a column map's [limits] changes the rule)"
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
        "{path}, line {line}: time {value} s is earlier than the previous line's {previous} s; expected strictly increasing time stamps"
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
    /// A time stamp equals the previous line's.
    #[error(
        "{path}, line {line}: time {value} s repeats the previous line's; expected strictly increasing time stamps"
    )]
    DuplicateTime {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// The repeated time (s).
        value: f64,
    },
    /// Too few data lines to realign the run on line 101.
    #[error(
        "{path}: {lines} data lines, expected at least {needed} (joint motion is commanded on line 101, t = 0 after realignment)"
    )]
    TooShort {
        /// The file.
        path: PathBuf,
        /// Data lines found.
        lines: usize,
        /// Data lines needed.
        needed: usize,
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
            | RecordingError::DuplicateTime { path, .. }
            | RecordingError::TooShort { path, .. } => path,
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
            | RecordingError::DuplicateTime { line, .. } => Some(*line),
            _ => None,
        }
    }
}

/// Read one run from a file (on disk, or built in: see [`crate::bundled`]).
pub fn read_run(path: &Path, map: &ColumnMap) -> Result<Recording, RecordingError> {
    crate::io::register_input(path);
    let bytes = crate::bundled::read(path).map_err(|source| {
        if let Ok(target) = std::fs::read_link(path)
            && !path.exists()
        {
            return RecordingError::DanglingLink {
                path: path.to_path_buf(),
                target,
            };
        }
        RecordingError::Io {
            path: path.to_path_buf(),
            source,
        }
    })?;
    parse_run(&bytes, path, map)
}

/// Where a field's value goes: an index into the per-line value buffer, laid
/// out as t, x, y, θ, θ̇, a_x, a_y, thrust, q_1..q_N, q̇_1..q̇_N, i_1..i_N.
#[derive(Debug, Clone, Copy)]
enum Slot {
    Ignore,
    Value {
        target: usize,
        scale: Scale,
        vision: bool,
        /// Bound on |SI value|.
        bound: f64,
    },
}

const T: usize = 0;
const SCALARS: usize = 8;

/// The target of a mapped quantity in the per-line buffer.
fn target(quantity: Quantity, joint: Option<usize>, n: usize) -> usize {
    let j = joint.unwrap_or(1).saturating_sub(1);
    match quantity {
        Quantity::Time => T,
        Quantity::BaseX => 1,
        Quantity::BaseY => 2,
        Quantity::Theta => 3,
        Quantity::GyroRate => 4,
        Quantity::AccelX => 5,
        Quantity::AccelY => 6,
        Quantity::Thrust => 7,
        Quantity::JointAngle => SCALARS + j,
        Quantity::JointRate => SCALARS + n + j,
        Quantity::Current => SCALARS + 2 * n + j,
    }
}

/// A parsed field.
enum Field {
    Finite(f64),
    /// NaN or the missing-value marker.
    Missing,
    Infinite,
    Bad,
    /// Finite, but beyond the column's plausible range (or not finite in SI).
    OutOfRange,
}

#[inline]
fn parse_field(s: &str, missing: &str) -> Field {
    if s == missing {
        return Field::Missing;
    }
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Field::Finite(v),
        Ok(v) if v.is_nan() => Field::Missing,
        Ok(_) => Field::Infinite,
        Err(_) => Field::Bad,
    }
}

/// Shorten a field's text for a message.
fn quote(s: &str) -> String {
    if s.chars().count() <= MAX_QUOTED {
        s.to_string()
    } else {
        let mut short: String = s.chars().take(MAX_QUOTED).collect();
        short.push('…');
        short
    }
}

/// Number of `\n` bytes, counted in blocks that vectorize well.
fn count_newlines(bytes: &[u8]) -> usize {
    bytes
        .chunks(255)
        .map(|c| c.iter().map(|&b| (b == b'\n') as u8).sum::<u8>() as usize)
        .sum()
}

/// The fields of a (trimmed, non-empty) line. The delimiters are ASCII, so
/// splitting at their byte positions keeps `str` boundaries.
struct Fields<'a> {
    rest: Option<&'a str>,
    delimiter: u8,
    whitespace: bool,
}

impl<'a> Fields<'a> {
    fn new(line: &'a str, delimiter: Delimiter) -> Fields<'a> {
        Fields {
            rest: Some(line),
            delimiter: delimiter.byte(),
            whitespace: delimiter == Delimiter::Whitespace,
        }
    }
}

impl<'a> Iterator for Fields<'a> {
    type Item = &'a str;

    #[inline]
    fn next(&mut self) -> Option<&'a str> {
        let rest = self.rest?;
        if self.whitespace {
            let rest = rest.trim_start_matches([' ', '\t']);
            if rest.is_empty() {
                self.rest = None;
                return None;
            }
            match rest.find([' ', '\t']) {
                Some(k) => {
                    self.rest = Some(&rest[k..]);
                    Some(&rest[..k])
                }
                None => {
                    self.rest = None;
                    Some(rest)
                }
            }
        } else {
            match rest.bytes().position(|b| b == self.delimiter) {
                Some(k) => {
                    self.rest = Some(&rest[k + 1..]);
                    Some(&rest[..k])
                }
                None => {
                    self.rest = None;
                    Some(rest)
                }
            }
        }
    }
}

/// Parse one run from the bytes of a file; `path` names the file in the
/// recording and in messages. Never panics, whatever the bytes. Bytes that
/// are not UTF-8 are replaced by U+FFFD (and so are never numbers).
pub fn parse_run(bytes: &[u8], path: &Path, map: &ColumnMap) -> Result<Recording, RecordingError> {
    let n = map.joints();
    let n_fields = map.field_count();
    let delimiter = map.delimiter();
    let missing = map.missing();
    let pad: &[char] = if delimiter == Delimiter::Tab {
        &[' ']
    } else {
        &[' ', '\t']
    };

    let mut slots = vec![Slot::Ignore; n_fields];
    for c in map.columns() {
        if let Some(slot) = slots.get_mut(c.index.wrapping_sub(1)) {
            *slot = Slot::Value {
                target: target(c.quantity, c.joint, n),
                scale: c.scale(),
                vision: c.quantity.is_vision(),
                bound: c.limit_si(),
            };
        }
    }
    let vision_fields = map.columns().iter().filter(|c| c.quantity.is_vision()).count();
    // Unmapped optional quantities (thrust, joint rates) stay 0.0.
    let mut values = vec![0.0_f64; SCALARS + 3 * n];

    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let text = match std::str::from_utf8(bytes) {
        Ok(t) => std::borrow::Cow::Borrowed(t),
        Err(_) => String::from_utf8_lossy(bytes),
    };
    let cap = (count_newlines(bytes) + 1).saturating_sub(map.header_lines());
    let mut rec = Recording::with_capacity(path.to_path_buf(), n, cap);
    let mut first_blank: Option<usize> = None;
    let mut previous_t: Option<f64> = None;

    for (i, raw) in text.split('\n').enumerate() {
        if i < map.header_lines() {
            continue;
        }
        let line_no = i + 1;
        let line = raw.trim_end_matches([' ', '\t', '\r']);
        if line.is_empty() {
            first_blank.get_or_insert(line_no);
            continue;
        }
        if let Some(blank) = first_blank {
            // A blank line followed by data: only trailing blank lines are allowed.
            return Err(RecordingError::FieldCount {
                path: path.to_path_buf(),
                line: blank,
                expected: n_fields,
                found: 0,
                hint: format!(
                    ": the line is blank, and data follow on line {line_no}; only blank lines at the end of the file are allowed"
                ),
            });
        }
        // One pass: parse the mapped fields while counting all of them; a
        // wrong count is reported before any error inside the line.
        let mut found = 0;
        let mut vision_missing = 0;
        let mut first_error: Option<(usize, Field, &str)> = None;
        for raw_field in Fields::new(line, delimiter) {
            let k = found;
            found += 1;
            if first_error.is_some() {
                continue;
            }
            let Some(&Slot::Value {
                target,
                scale,
                vision,
                bound,
            }) = slots.get(k)
            else {
                continue;
            };
            let field = raw_field.trim_matches(pad);
            match parse_field(field, missing) {
                Field::Finite(v) => {
                    let si = scale.to_si(v);
                    if si.is_finite() && si.abs() <= bound {
                        values[target] = si;
                    } else {
                        first_error = Some((k, Field::OutOfRange, field));
                    }
                }
                Field::Missing if vision => {
                    values[target] = f64::NAN;
                    vision_missing += 1;
                }
                bad => first_error = Some((k, bad, field)),
            }
        }
        if found != n_fields {
            return Err(RecordingError::FieldCount {
                path: path.to_path_buf(),
                line: line_no,
                expected: n_fields,
                found,
                hint: field_count_hint(line, map, found),
            });
        }
        if let Some((k, kind, field)) = first_error {
            return Err(match kind {
                Field::OutOfRange => out_of_range(path, line_no, k + 1, field, map),
                Field::Bad => RecordingError::NotNumeric {
                    path: path.to_path_buf(),
                    line: line_no,
                    field: k + 1,
                    value: quote(field),
                },
                _ => RecordingError::UnexpectedNan {
                    path: path.to_path_buf(),
                    line: line_no,
                    field: k + 1,
                    value: quote(field),
                },
            });
        }
        if vision_missing != 0 && vision_missing != vision_fields {
            return Err(RecordingError::PartialDropout {
                path: path.to_path_buf(),
                line: line_no,
            });
        }
        let t = values[T];
        if let Some(prev) = previous_t {
            if t == prev {
                return Err(RecordingError::DuplicateTime {
                    path: path.to_path_buf(),
                    line: line_no,
                    value: t,
                });
            }
            if t < prev {
                return Err(RecordingError::TimeNotIncreasing {
                    path: path.to_path_buf(),
                    line: line_no,
                    previous: prev,
                    value: t,
                });
            }
        }
        previous_t = Some(t);
        push(&mut rec, &values, n);
    }

    let lines = rec.len();
    if lines == 0 {
        return Err(RecordingError::Empty {
            path: path.to_path_buf(),
        });
    }
    if lines <= COMMAND_LINE {
        return Err(RecordingError::TooShort {
            path: path.to_path_buf(),
            lines,
            needed: COMMAND_LINE + 1,
        });
    }
    if let Some(v) = map.step_limits().check(&rec.t) {
        // Data lines follow the header with no blank line between them.
        let line = map.header_lines() + v.index + 1;
        let step = v.value - v.previous;
        return Err(RecordingError::TimeGap {
            path: path.to_path_buf(),
            line,
            previous_line: line - 1,
            previous: v.previous,
            value: v.value,
            step,
            ratio: step / v.median,
            median: v.median,
            rule: map.step_limits().describe(),
        });
    }
    Ok(rec)
}

/// `x` with at most six significant digits, trailing zeros dropped.
fn significant(x: f64) -> String {
    let digits = (5 - x.abs().log10().floor() as i32).clamp(0, 12) as usize;
    let s = format!("{x:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The error of a value beyond its column's bound.
fn out_of_range(path: &Path, line: usize, field: usize, text: &str, map: &ColumnMap) -> RecordingError {
    let col = map
        .columns()
        .iter()
        .find(|c| c.index == field)
        .expect("only mapped fields are checked");
    let unit = col.unit.name();
    let limit = col.limit_raw();
    let expected = if limit.is_finite() {
        let how = if col.limit.is_some() {
            "the column map's `limit` for this column"
        } else {
            "a column map's `limit` for this column changes it; see params/columns/README.md"
        };
        format!(
            "expected |{}| ≤ {} {unit}, the plausible range of the quantity ({how})",
            col.quantity.name(),
            significant(limit)
        )
    } else {
        format!("expected a value that stays a finite number once converted from {unit} to SI units")
    };
    RecordingError::OutOfRange {
        path: path.to_path_buf(),
        line,
        field,
        quantity: col.describe(),
        detail: format!("{} {unit}: {expected}", quote(text)),
    }
}

/// What a line with the wrong number of fields holds instead: another
/// delimiter that would give the expected count, or the field the map
/// expects last.
fn field_count_hint(line: &str, map: &ColumnMap, found: usize) -> String {
    let expected = map.field_count();
    let delimiter = map.delimiter();
    let candidates = [
        (Delimiter::Tab, "tabs"),
        (Delimiter::Comma, "commas"),
        (Delimiter::Semicolon, "semicolons"),
        (Delimiter::Whitespace, "spaces"),
    ];
    let ours = candidates
        .iter()
        .find(|(d, _)| *d == delimiter)
        .map(|(_, w)| *w)
        .unwrap_or("tabs");
    for (d, words) in candidates {
        if d == delimiter {
            continue;
        }
        if Fields::new(line, d).count() == expected {
            return format!(
                "; the fields are separated by {words}, not by {ours}: {} separates fields by {ours}; for this file give a column map with delimiter = \"{}\" (see params/columns/)",
                if *map == ColumnMap::data_txt() {
                    "the built-in Data.txt layout"
                } else {
                    "the column map"
                },
                d.name()
            );
        }
    }
    let last = map
        .columns()
        .iter()
        .max_by_key(|c| c.index)
        .filter(|c| c.index == expected)
        .map(|c| format!(" (field {expected}: {})", c.describe()))
        .unwrap_or_default();
    if found < expected {
        format!("; the column map reads fields up to {expected}{last}, separated by {ours}, and this line has {found}")
    } else {
        format!(
            "; the column map reads fields up to {expected}{last}, separated by {ours}, and this line has {found} (list extra fields in the map's `ignore`)"
        )
    }
}

/// Append one line's values to the recording.
#[inline]
fn push(rec: &mut Recording, v: &[f64], n: usize) {
    rec.t.push(v[0]);
    rec.base_x.push(v[1]);
    rec.base_y.push(v[2]);
    rec.theta.push(v[3]);
    rec.gyro_rate.push(v[4]);
    rec.accel_x.push(v[5]);
    rec.accel_y.push(v[6]);
    rec.thrust.push(v[7]);
    for j in 0..n {
        rec.q[j].push(v[SCALARS + j]);
        rec.q_rate_reported[j].push(v[SCALARS + n + j]);
        rec.current[j].push(v[SCALARS + 2 * n + j]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(t: f64) -> String {
        format!("{t}\t1.0\t2.0\t0.1\t-1.0\t0.01\t0.02\t0.0\t0.3\t0.4\t0.0\t0.0\t0.1\t0.2\n")
    }

    fn file(n: usize) -> String {
        (0..n).map(|i| line(i as f64 * 0.01)).collect()
    }

    #[test]
    fn parses_a_minimal_run_and_converts_units() {
        let rec = parse_run(file(101).as_bytes(), Path::new("x.txt"), &ColumnMap::data_txt()).unwrap();
        assert_eq!(rec.len(), 101);
        assert_eq!(rec.base_x[0], 0.001);
        assert_eq!(rec.gyro_rate[0], 1.0 * std::f64::consts::PI / 180.0);
        assert_eq!(rec.accel_y[0], -0.02 * 9.80665);
        assert_eq!(rec.q[1][5], 0.4);
        assert_eq!(rec.realigned_time()[COMMAND_LINE], 0.0);
    }

    #[test]
    fn one_line_short_is_too_short() {
        let e = parse_run(file(100).as_bytes(), Path::new("x.txt"), &ColumnMap::data_txt()).unwrap_err();
        assert!(
            matches!(
                e,
                RecordingError::TooShort {
                    lines: 100,
                    needed: 101,
                    ..
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn blank_line_in_the_middle_is_an_error_but_trailing_blanks_are_not() {
        let mut text = file(101);
        text.push_str("\n  \n\r\n");
        assert!(parse_run(text.as_bytes(), Path::new("x.txt"), &ColumnMap::data_txt()).is_ok());
        let mut text = line(-1.0);
        text.push('\n');
        text.push_str(&file(101));
        let e = parse_run(text.as_bytes(), Path::new("x.txt"), &ColumnMap::data_txt()).unwrap_err();
        assert!(matches!(e, RecordingError::FieldCount { line: 2, found: 0, .. }), "{e}");
    }

    #[test]
    fn long_garbage_is_quoted_short() {
        let mut text = file(101);
        let bad = "x".repeat(1000);
        text = text.replacen("0.3", &bad, 1);
        let e = parse_run(text.as_bytes(), Path::new("x.txt"), &ColumnMap::data_txt()).unwrap_err();
        assert!(e.to_string().len() < 300, "{e}");
        assert!(matches!(e, RecordingError::NotNumeric { line: 1, field: 9, .. }), "{e}");
    }
}
