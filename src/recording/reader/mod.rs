//! Reading a run: logger text → [`Recording`] in SI units and the
//! conventions' frames, converted here and nowhere else.
//!
//! The reader accepts CRLF line ends, trailing white space on a line, a UTF-8
//! byte-order mark and blank lines at the end of the file; anything else that
//! does not fit the [`ColumnMap`] is an error naming the file, the 1-based
//! line (counting header lines) and, where it applies, the 1-based field.

mod error;
pub(super) mod timebase;

use std::path::Path;

pub use error::RecordingError;

use super::columns::{ColumnMap, CommandKind, CommandMap, Conversion, Delimiter, Frame, Quantity};
use super::{BaseWrench, JointCommands, Recording};

/// Longest field text quoted in an error message.
const MAX_QUOTED: usize = 48;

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
/// out as t, x, y, θ, θ̇, a_x, a_y, thrust, F_x, F_y, τ_z, mode, then per
/// joint q_1..q_N, q̇_1..q̇_N, i_1..i_N, command_1..command_N.
#[derive(Debug, Clone, Copy)]
enum Slot {
    Ignore,
    Value {
        target: usize,
        conversion: Conversion,
        vision: bool,
        /// Bound on |SI value|.
        bound: f64,
    },
}

const T: usize = 0;
const THETA: usize = 3;
const FX: usize = 8;
const FY: usize = 9;
const TZ: usize = 10;
const MODE: usize = 11;
const SCALARS: usize = 12;

/// The target of a mapped quantity in the per-line buffer.
fn target(quantity: Quantity, joint: Option<usize>, n: usize) -> usize {
    let j = joint.unwrap_or(1).saturating_sub(1);
    match quantity {
        Quantity::Time => T,
        Quantity::BaseX => 1,
        Quantity::BaseY => 2,
        Quantity::Theta => THETA,
        Quantity::GyroRate => 4,
        Quantity::AccelX => 5,
        Quantity::AccelY => 6,
        Quantity::Thrust => 7,
        Quantity::BaseForceX => FX,
        Quantity::BaseForceY => FY,
        Quantity::BaseTorque => TZ,
        Quantity::CommandMode => MODE,
        Quantity::JointAngle => SCALARS + j,
        Quantity::JointRate => SCALARS + n + j,
        Quantity::Current => SCALARS + 2 * n + j,
        Quantity::JointCommand => SCALARS + 3 * n + j,
    }
}

/// What one file's layout holds: the map's columns up to its field count.
struct Layout {
    /// Fields per line.
    fields: usize,
    slots: Vec<Slot>,
    vision_fields: usize,
    current: bool,
    wrench: Option<Frame>,
    /// 1-based field of the mode column, if the layout has it.
    mode_field: Option<usize>,
    commands: bool,
}

impl Layout {
    fn new(map: &ColumnMap, fields: usize) -> Layout {
        let n = map.joints();
        let mut slots = vec![Slot::Ignore; fields];
        let present = || map.columns().iter().filter(move |c| c.index <= fields);
        for c in present() {
            let raw = matches!(c.quantity, Quantity::JointCommand | Quantity::CommandMode);
            slots[c.index - 1] = Slot::Value {
                target: target(c.quantity, c.joint, n),
                conversion: if raw { Conversion::IDENTITY } else { c.conversion() },
                vision: c.quantity.is_vision(),
                bound: c.limit_si(),
            };
        }
        let has = |q: Quantity| present().any(|c| c.quantity == q);
        Layout {
            fields,
            slots,
            vision_fields: present().filter(|c| c.quantity.is_vision()).count(),
            current: has(Quantity::Current),
            wrench: present().find(|c| c.quantity == Quantity::BaseForceX).map(|c| c.frame),
            mode_field: present().find(|c| c.quantity == Quantity::CommandMode).map(|c| c.index),
            commands: has(Quantity::JointCommand),
        }
    }
}

/// The lines of a file as the reader keeps them before the time base:
/// the recording with the logger's own stamps, each line's 1-based line
/// number in the file, and the raw time field (for `[time] no_stamp`).
pub(super) struct RawRun {
    pub rec: Recording,
    pub line_no: Vec<usize>,
    pub raw_t: Vec<f64>,
}

/// Parse one run from the bytes of a file; `path` names the file in the
/// recording and in messages. Never panics, whatever the bytes. Bytes that
/// are not UTF-8 are replaced by U+FFFD (and so are never numbers). The
/// lines are then made a time base and aligned as the map's `[time]` and
/// `[align]` say (the reader's `timebase` module).
pub fn parse_run(bytes: &[u8], path: &Path, map: &ColumnMap) -> Result<Recording, RecordingError> {
    let raw = parse_lines(bytes, path, map)?;
    timebase::finish(raw, path, map)
}

/// Parse the lines into a [`RawRun`], checking fields, values and layout.
fn parse_lines(bytes: &[u8], path: &Path, map: &ColumnMap) -> Result<RawRun, RecordingError> {
    let n = map.joints();
    let delimiter = map.delimiter();
    let missing = map.missing();
    let pad: &[char] = if delimiter == Delimiter::Tab {
        &[' ']
    } else {
        &[' ', '\t']
    };
    // Unmapped optional quantities (thrust, joint rates) stay 0.0.
    let mut values = vec![0.0_f64; SCALARS + 4 * n];

    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let text = match std::str::from_utf8(bytes) {
        Ok(t) => std::borrow::Cow::Borrowed(t),
        Err(_) => String::from_utf8_lossy(bytes),
    };
    let cap = (count_newlines(bytes) + 1).saturating_sub(map.header_lines());
    let mut rec = Recording::with_capacity(path.to_path_buf(), n, cap);
    let mut line_no: Vec<usize> = Vec::with_capacity(cap);
    let mut raw_t: Vec<f64> = Vec::with_capacity(cap);
    let mut first_blank: Option<usize> = None;
    let mut layout: Option<(Layout, usize)> = None;
    let mut last_theta = f64::NAN;
    let commands = map.command_map();
    let mut wrench = BaseWrench {
        fx: Vec::new(),
        fy: Vec::new(),
        tz: Vec::new(),
    };
    let mut cmd = JointCommands {
        value: vec![Vec::new(); n],
        kind: Vec::new(),
    };

    for (i, raw) in text.split('\n').enumerate() {
        if i < map.header_lines() {
            continue;
        }
        let line_number = i + 1;
        let line = raw.trim_end_matches([' ', '\t', '\r']);
        if line.is_empty() {
            first_blank.get_or_insert(line_number);
            continue;
        }
        if let Some(blank) = first_blank {
            // A blank line followed by data: only trailing blank lines are allowed.
            return Err(RecordingError::FieldCount {
                path: path.to_path_buf(),
                line: blank,
                expected: layout.as_ref().map_or(map.field_count(), |l| l.0.fields),
                found: 0,
                hint: format!(
                    ": the line is blank, and data follow on line {line_number}; only blank lines at the end of the file are allowed"
                ),
            });
        }
        // The first data line's field count selects the layout.
        if layout.is_none() {
            layout = Some((first_layout(line, line_number, path, map)?, line_number));
        }
        let (lay, first_line) = layout.as_ref().expect("set above");
        let scan = scan_line(line, lay, delimiter, pad, missing, &mut values);
        if scan.found != lay.fields {
            let hint = field_count_hint(line, map, scan.found, Some((lay.fields, *first_line)));
            return Err(RecordingError::FieldCount {
                path: path.to_path_buf(),
                line: line_number,
                expected: lay.fields,
                found: scan.found,
                hint,
            });
        }
        if let Some(bad) = scan.first_error {
            return Err(field_error(path, line_number, bad, map));
        }
        if scan.vision_missing != 0 && scan.vision_missing != lay.vision_fields {
            return Err(RecordingError::PartialDropout {
                path: path.to_path_buf(),
                line: line_number,
            });
        }
        if let (true, Some(cm)) = (lay.commands, commands) {
            push_commands(&mut cmd, cm, lay, &values, n, path, line_number)?;
        }
        if let Some(frame) = lay.wrench {
            push_wrench(&mut wrench, frame, &values, &mut last_theta);
        }
        push(&mut rec, &values, n);
        line_no.push(line_number);
        raw_t.push(scan.time_raw);
    }

    if rec.is_empty() {
        return Err(RecordingError::Empty {
            path: path.to_path_buf(),
        });
    }
    let lay = &layout.as_ref().expect("a line was read").0;
    if !lay.current {
        rec.current_recorded = false;
        for v in &mut rec.current {
            v.fill(f64::NAN);
        }
    }
    if lay.commands {
        rec.command = Some(cmd);
    }
    if lay.wrench.is_some() {
        rec.wrench = Some(wrench);
    }
    Ok(RawRun { rec, line_no, raw_t })
}

/// The layout the first data line's field count selects.
fn first_layout(line: &str, line_number: usize, path: &Path, map: &ColumnMap) -> Result<Layout, RecordingError> {
    let found = Fields::new(line, map.delimiter()).count();
    if !map.field_counts().contains(&found) {
        return Err(RecordingError::FieldCount {
            path: path.to_path_buf(),
            line: line_number,
            expected: map.field_count(),
            found,
            hint: field_count_hint(line, map, found, None),
        });
    }
    Ok(Layout::new(map, found))
}

/// One line read into the value buffer: its field count, its missing
/// vision fields, its first bad field (0-based, kind, text) and the raw
/// time field.
struct Scan<'l> {
    found: usize,
    vision_missing: usize,
    first_error: Option<(usize, Field, &'l str)>,
    time_raw: f64,
}

/// One pass over a line: parse the mapped fields into `values` (SI) while
/// counting all of them, so that a wrong count is reported before any
/// error inside the line.
#[inline]
fn scan_line<'l>(
    line: &'l str,
    lay: &Layout,
    delimiter: Delimiter,
    pad: &[char],
    missing: &str,
    values: &mut [f64],
) -> Scan<'l> {
    let mut found = 0;
    let mut vision_missing = 0;
    let mut first_error: Option<(usize, Field, &str)> = None;
    let mut time_raw = f64::NAN;
    for raw_field in Fields::new(line, delimiter) {
        let k = found;
        found += 1;
        if first_error.is_some() {
            continue;
        }
        let Some(&Slot::Value {
            target,
            conversion,
            vision,
            bound,
        }) = lay.slots.get(k)
        else {
            continue;
        };
        let field = raw_field.trim_matches(pad);
        match parse_field(field, missing) {
            Field::Finite(v) => {
                let si = conversion.to_si(v);
                if si.is_finite() && si.abs() <= bound {
                    values[target] = si;
                    if target == T {
                        time_raw = v;
                    }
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
    Scan {
        found,
        vision_missing,
        first_error,
        time_raw,
    }
}

/// The error of a line's first bad field (`k` 0-based).
fn field_error(
    path: &Path,
    line_number: usize,
    (k, kind, field): (usize, Field, &str),
    map: &ColumnMap,
) -> RecordingError {
    match kind {
        Field::OutOfRange => out_of_range(path, line_number, k + 1, field, map),
        Field::Bad => RecordingError::NotNumeric {
            path: path.to_path_buf(),
            line: line_number,
            field: k + 1,
            value: quote(field),
        },
        _ => RecordingError::UnexpectedNan {
            path: path.to_path_buf(),
            line: line_number,
            field: k + 1,
            value: quote(field),
        },
    }
}

/// The line's joint commands, in the SI unit of the line's mode (the map's
/// fallback mode when the layout has no mode field).
fn push_commands(
    cmd: &mut JointCommands,
    cm: &CommandMap,
    lay: &Layout,
    values: &[f64],
    n: usize,
    path: &Path,
    line_number: usize,
) -> Result<(), RecordingError> {
    let mode = match lay.mode_field {
        None => &cm.fallback,
        Some(field) => cm.mode(values[MODE]).ok_or_else(|| RecordingError::UnknownMode {
            path: path.to_path_buf(),
            line: line_number,
            field,
            value: significant(values[MODE]),
            known: cm.describe_modes(),
        })?,
    };
    for (j, v) in cmd.value.iter_mut().enumerate() {
        let raw = values[SCALARS + 3 * n + j];
        v.push(match mode.kind {
            CommandKind::None => f64::NAN,
            _ => mode.conversion.to_si(raw),
        });
    }
    cmd.kind.push(mode.kind);
    Ok(())
}

/// The line's base wrench in the Table frame: a link-0 force turned by the
/// line's attitude, or the last one reported during a dropout.
fn push_wrench(wrench: &mut BaseWrench, frame: Frame, values: &[f64], last_theta: &mut f64) {
    let (fx, fy) = (values[FX], values[FY]);
    let (fx, fy) = if frame == Frame::Table {
        (fx, fy)
    } else {
        if values[THETA].is_finite() {
            *last_theta = values[THETA];
        }
        let (s, c) = last_theta.sin_cos();
        (c * fx - s * fy, s * fx + c * fy)
    };
    wrench.fx.push(fx);
    wrench.fy.push(fy);
    wrench.tz.push(values[TZ]);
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

/// `x` with at most six significant digits, trailing zeros dropped.
fn significant(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let digits = (5 - (x.abs().log10().floor() as i32).clamp(-100, 100)).clamp(0, 12) as usize;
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
    let unit = col.unit_name();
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
/// delimiter that would give the expected count, the layout the file's first
/// line selected (`layout`: its field count and line), or the field the map
/// expects last.
fn field_count_hint(line: &str, map: &ColumnMap, found: usize, layout: Option<(usize, usize)>) -> String {
    let expected = layout.map_or(map.field_count(), |l| l.0);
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
        let count = Fields::new(line, d).count();
        if count == expected || (layout.is_none() && map.field_counts().contains(&count)) {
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
    if map.field_counts().len() > 1 {
        return match layout {
            None => format!(
                "; the column map's layouts have {} fields (field_counts), separated by {ours}, and this line has {found}",
                map.describe_field_counts()
            ),
            Some((n, first)) => format!(
                "; this file's layout has {n} fields, selected by its first data line (line {first}) among the column map's layouts of {} fields, and this line has {found}",
                map.describe_field_counts()
            ),
        };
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
        assert_eq!(rec.realigned_time()[crate::recording::COMMAND_LINE], 0.0);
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
