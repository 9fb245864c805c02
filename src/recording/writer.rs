//! Writing a run: [`Recording`] (SI) → logger text, the inverse of the
//! reader's conversions.
//!
//! Numbers are written with Rust's shortest round-trip formatting of `f64`
//! (`{}`; `{:e}`, equally exact, for magnitudes below 1e-5 or from 1e16 on so
//! that a field never grows to hundreds of digits), so writing then reading
//! gives the recording back exactly up to the unit conversions. NaN is
//! written as the map's missing-value marker (`NaN` for `Data.txt`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::Recording;
use super::columns::{Column, ColumnMap, CommandKind, Frame, Quantity};

/// Errors from writing a run.
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// The recording has a different number of joints than the layout.
    #[error("{path}: the recording has {found} joint(s), the layout expects {expected}")]
    JointCount {
        /// The recording's source or destination.
        path: PathBuf,
        /// Joints of the layout.
        expected: usize,
        /// Joints of the recording.
        found: usize,
    },
    /// A channel's length differs from the time channel's.
    #[error(
        "{path}: channel {channel} has length {found}, expected {expected} (the length of the time channel, or the number of joints)"
    )]
    ChannelLength {
        /// The recording's source or destination.
        path: PathBuf,
        /// The channel, e.g. `q[1]` (0-based joint index).
        channel: String,
        /// Samples in the time channel (or joints in `q`).
        expected: usize,
        /// Samples (or joints) in this channel.
        found: usize,
    },
    /// The layout has a column the recording has no channel for.
    #[error("{path}: the layout has a {channel} column, and the recording has no {channel}: {why}")]
    MissingChannel {
        /// The recording's source or destination.
        path: PathBuf,
        /// The channel.
        channel: String,
        /// Why, and what to do.
        why: String,
    },
    /// The file could not be written.
    #[error("{path}: cannot write recording: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
}

/// Check that every channel has as many samples as the time channel.
pub fn check_lengths(rec: &Recording) -> Result<(), WriteError> {
    let n = rec.t.len();
    let err = |channel: String, found: usize| WriteError::ChannelLength {
        path: rec.source.clone(),
        channel,
        expected: n,
        found,
    };
    for (name, v) in [
        ("base_x", &rec.base_x),
        ("base_y", &rec.base_y),
        ("theta", &rec.theta),
        ("gyro_rate", &rec.gyro_rate),
        ("accel_x", &rec.accel_x),
        ("accel_y", &rec.accel_y),
        ("thrust", &rec.thrust),
    ] {
        if v.len() != n {
            return Err(err(name.into(), v.len()));
        }
    }
    let nj = rec.q.len();
    for (name, vs) in [("q_rate_reported", &rec.q_rate_reported), ("current", &rec.current)] {
        if vs.len() != nj {
            return Err(WriteError::ChannelLength {
                path: rec.source.clone(),
                channel: format!("{name} (number of joints, vs {nj} in q)"),
                expected: nj,
                found: vs.len(),
            });
        }
    }
    for (name, vs) in [
        ("q", &rec.q),
        ("q_rate_reported", &rec.q_rate_reported),
        ("current", &rec.current),
    ] {
        for (j, v) in vs.iter().enumerate() {
            if v.len() != n {
                return Err(err(format!("{name}[{j}]"), v.len()));
            }
        }
    }
    Ok(())
}

/// Append one number in shortest round-trip form.
fn push_number(out: &mut String, v: f64, missing: &str) {
    if v.is_nan() {
        out.push_str(missing);
    } else if v == 0.0 || !v.is_finite() || (1e-5..1e16).contains(&v.abs()) {
        let _ = write!(out, "{v}");
    } else {
        let _ = write!(out, "{v:e}");
    }
}

/// The SI value of a mapped quantity at sample `i` (NaN for the quantities
/// written by [`raw_value`] instead).
fn value(rec: &Recording, quantity: Quantity, joint: Option<usize>, i: usize) -> f64 {
    let j = joint.unwrap_or(1).saturating_sub(1);
    match quantity {
        Quantity::BaseForceX | Quantity::BaseForceY | Quantity::JointCommand | Quantity::CommandMode => f64::NAN,
        Quantity::BaseTorque => rec.wrench.as_ref().map_or(f64::NAN, |w| w.tz[i]),
        Quantity::Time => rec.t[i],
        Quantity::BaseX => rec.base_x[i],
        Quantity::BaseY => rec.base_y[i],
        Quantity::Theta => rec.theta[i],
        Quantity::GyroRate => rec.gyro_rate[i],
        Quantity::AccelX => rec.accel_x[i],
        Quantity::AccelY => rec.accel_y[i],
        Quantity::Thrust => rec.thrust[i],
        Quantity::JointAngle => rec.q[j][i],
        Quantity::JointRate => rec.q_rate_reported[j][i],
        Quantity::Current => rec.current[j][i],
    }
}

/// The raw field of column `c` at sample `i`, in the column's unit, sign
/// and frame.
fn raw_value(rec: &Recording, map: &ColumnMap, c: &Column, i: usize) -> f64 {
    match c.quantity {
        Quantity::BaseForceX | Quantity::BaseForceY => {
            let Some(w) = &rec.wrench else { return f64::NAN };
            let (fx, fy) = if c.frame == Frame::Table {
                (w.fx[i], w.fy[i])
            } else {
                let (s, co) = rec.theta[i].sin_cos();
                (co * w.fx[i] + s * w.fy[i], -s * w.fx[i] + co * w.fy[i])
            };
            let v = if c.quantity == Quantity::BaseForceX { fx } else { fy };
            c.conversion().from_si(v)
        }
        Quantity::JointCommand | Quantity::CommandMode => {
            let (Some(cmd), Some(cm)) = (&rec.command, map.command_map()) else {
                return f64::NAN;
            };
            let kind = cmd.kind[i];
            let mode = cm.modes.iter().find(|m| m.kind == kind).unwrap_or(&cm.fallback);
            if c.quantity == Quantity::CommandMode {
                return mode.value as f64;
            }
            let v = cmd.value[c.joint.unwrap_or(1) - 1][i];
            if kind == CommandKind::None {
                0.0
            } else {
                mode.conversion.from_si(v)
            }
        }
        q => c.conversion().from_si(value(rec, q, c.joint, i)),
    }
}

/// Check that the recording has every channel the layout writes.
fn check_channels(rec: &Recording, map: &ColumnMap) -> Result<(), WriteError> {
    let missing = |channel: &str, why: &str| {
        Err(WriteError::MissingChannel {
            path: rec.source.clone(),
            channel: channel.into(),
            why: why.into(),
        })
    };
    if map.maps_current() && !rec.current_recorded {
        return missing(
            "current",
            "its log records no current; write it with a column map that maps none",
        );
    }
    if map.column(Quantity::BaseForceX, None).is_some() && rec.wrench.is_none() {
        return missing("base wrench", "write it with a column map that maps none");
    }
    if let Some(cm) = map.command_map() {
        let Some(cmd) = &rec.command else {
            return missing("joint command", "write it with a column map that maps none");
        };
        if map.column(Quantity::CommandMode, None).is_some()
            && let Some(k) = cmd.kind.iter().find(|k| !cm.modes.iter().any(|m| m.kind == **k))
        {
            return missing(
                &format!("command mode for `{}` commands", k.name()),
                "the layout's [[command.mode]] lists no mode of that meaning",
            );
        }
    }
    Ok(())
}

/// Format a recording in any column map's layout: the map's delimiter (a
/// tab for `whitespace`), `\n` line ends, its header lines (the first one
/// names the fields, the others are `#`), `0` in ignored fields and the
/// missing-value marker for NaN. Requires `map.joints()` joints.
pub fn format_run(rec: &Recording, map: &ColumnMap) -> Result<String, WriteError> {
    if rec.n_joints() != map.joints() {
        return Err(WriteError::JointCount {
            path: rec.source.clone(),
            expected: map.joints(),
            found: rec.n_joints(),
        });
    }
    check_lengths(rec)?;
    check_channels(rec, map)?;
    let d = map.delimiter().byte() as char;
    let n_fields = map.field_count();
    // Field k (0-based) → the column mapped to it, if any.
    let mut by_field: Vec<Option<&Column>> = vec![None; n_fields];
    for c in map.columns() {
        by_field[c.index - 1] = Some(c);
    }
    let mut out = String::with_capacity((rec.len() + map.header_lines()) * n_fields * 22);
    for h in 0..map.header_lines() {
        if h == 0 {
            for (k, f) in by_field.iter().enumerate() {
                if k > 0 {
                    out.push(d);
                }
                match f {
                    Some(c) => match c.joint {
                        Some(j) => {
                            let _ = write!(out, "{}{j}", c.quantity.name());
                        }
                        None => out.push_str(c.quantity.name()),
                    },
                    None => out.push_str("ignored"),
                }
            }
        } else {
            out.push('#');
        }
        out.push('\n');
    }
    for i in 0..rec.len() {
        for (k, f) in by_field.iter().enumerate() {
            if k > 0 {
                out.push(d);
            }
            match f {
                Some(c) => push_number(&mut out, raw_value(rec, map, c, i), map.missing()),
                None => out.push('0'),
            }
        }
        out.push('\n');
    }
    Ok(out)
}

/// Format a recording in the conventions' 14-field `Data.txt` layout
/// (requires exactly 2 joints): m → mm, θ̇ → field 5 = −θ̇·180/π,
/// a_y → field 7 = −a_y/g, N → lbf.
pub fn format_data_txt(rec: &Recording) -> Result<String, WriteError> {
    format_run(rec, &ColumnMap::data_txt())
}

/// Write a recording to `path` in the `Data.txt` layout, atomically.
pub fn write_run(path: &Path, rec: &Recording) -> Result<(), WriteError> {
    let text = format_data_txt(rec).map_err(|e| retarget(e, path))?;
    write_text(path, &text)
}

/// Write a recording to `path` in a column map's layout, atomically.
pub fn write_run_with(path: &Path, rec: &Recording, map: &ColumnMap) -> Result<(), WriteError> {
    let text = format_run(rec, map).map_err(|e| retarget(e, path))?;
    write_text(path, &text)
}

fn write_text(path: &Path, text: &str) -> Result<(), WriteError> {
    crate::io::atomic_write(path, text.as_bytes()).map_err(|source| WriteError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Name the destination file in an error about the recording.
fn retarget(e: WriteError, dest: &Path) -> WriteError {
    match e {
        WriteError::JointCount { expected, found, .. } => WriteError::JointCount {
            path: dest.to_path_buf(),
            expected,
            found,
        },
        WriteError::ChannelLength {
            channel,
            expected,
            found,
            ..
        } => WriteError::ChannelLength {
            path: dest.to_path_buf(),
            channel,
            expected,
            found,
        },
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip_exactly() {
        for v in [
            0.0,
            -0.0,
            1.0,
            -126.34566182438145,
            1.5570406605436247e-06,
            1e-300,
            6.02e23,
            f64::MIN_POSITIVE,
            f64::MAX,
        ] {
            let mut s = String::new();
            push_number(&mut s, v, "NaN");
            assert!(s.len() < 30, "{s}");
            let back: f64 = s.parse().unwrap();
            assert_eq!(back.to_bits(), v.to_bits(), "{v} -> {s}");
        }
        let mut s = String::new();
        push_number(&mut s, f64::NAN, "NaN");
        assert_eq!(s, "NaN");
    }

    #[test]
    fn wrong_joint_count_is_refused() {
        let rec = Recording::with_capacity(PathBuf::from("r.txt"), 3, 0);
        let e = format_data_txt(&rec).unwrap_err();
        assert!(
            matches!(
                e,
                WriteError::JointCount {
                    expected: 2,
                    found: 3,
                    ..
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn ragged_channels_are_refused() {
        let mut rec = Recording::with_capacity(PathBuf::from("r.txt"), 2, 0);
        rec.t.push(0.0);
        let e = format_data_txt(&rec).unwrap_err();
        assert!(matches!(e, WriteError::ChannelLength { .. }), "{e}");
        assert!(e.to_string().contains("base_x"), "{e}");
    }
}
