//! One column of a column map checked and built: its quantity, unit,
//! frame and meaning, with the error naming the key, the value and what
//! was expected.

use std::collections::HashSet;
use std::path::Path;

use super::file::ColumnFile;
use super::options::{CommandKind, CommandMode, Conversion};
use super::{Column, ColumnMapError, Frame, MAX_FIELDS, Quantity};
use crate::recording::quantity::ALL_QUANTITIES;
use crate::recording::units::{Dimension, Unit};

/// An error naming `path`, `key`, `value` and what was `expected`.
pub(super) type Err = Box<dyn Fn(String, String, String) -> ColumnMapError>;

pub(super) fn err_fn(path: &Path) -> Err {
    let path = path.to_path_buf();
    Box::new(move |key, value, expected| ColumnMapError::Invalid {
        path: path.clone(),
        key,
        value,
        expected,
    })
}

/// A finite number, or the error for `key`.
pub(super) fn finite(err: &Err, key: String, v: f64, what: &str) -> Result<f64, ColumnMapError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(err(key, v.to_string(), format!("expected a finite number ({what})")))
    }
}

/// A unit of `dim` by name, or the error for `key` listing the allowed ones.
pub(super) fn unit_of(err: &Err, key: String, name: &str, dim: Dimension, what: &str) -> Result<Unit, ColumnMapError> {
    Unit::from_name(name).filter(|u| u.dimension() == dim).ok_or_else(|| {
        err(
            key,
            format!("\"{name}\""),
            format!("expected one of {} (the units of {what})", dim.unit_list()),
        )
    })
}

/// Check and build one `[[column]]` (the `i`-th), marking its field used.
pub(super) fn column(
    err: &Err,
    i: usize,
    c: &ColumnFile,
    joints: usize,
    used: &mut HashSet<usize>,
) -> Result<Column, ColumnMapError> {
    let key = |k: &str| format!("column[{i}].{k}");
    field_index(err, &key, c, used)?;
    let quantity = quantity_of(err, &key, c)?;
    let unit = unit_for(err, &key, c, quantity)?;
    let frame = frame_of(err, &key, c, quantity)?;
    let sign = sign_of(err, &key, c, quantity)?;
    let (factor, offset) = scale_and_offset(err, &key, c, quantity, unit)?;
    let joint = joint_of(err, &key, c, quantity, joints)?;
    let limit = limit_of(err, &key, c, quantity, unit)?;
    Ok(Column {
        index: c.index,
        quantity,
        unit,
        frame,
        sign,
        factor,
        offset,
        joint,
        limit,
    })
}

/// The column's 1-based field, not yet mapped or ignored (marked used).
fn field_index(
    err: &Err,
    key: &dyn Fn(&str) -> String,
    c: &ColumnFile,
    used: &mut HashSet<usize>,
) -> Result<(), ColumnMapError> {
    if c.index == 0 || c.index > MAX_FIELDS {
        return Err(err(
            key("index"),
            c.index.to_string(),
            format!("expected a 1-based field number from 1 to {MAX_FIELDS}"),
        ));
    }
    if !used.insert(c.index) {
        return Err(err(
            key("index"),
            c.index.to_string(),
            "this field is already mapped or ignored".into(),
        ));
    }
    Ok(())
}

/// The quantity by name.
fn quantity_of(err: &Err, key: &dyn Fn(&str) -> String, c: &ColumnFile) -> Result<Quantity, ColumnMapError> {
    Quantity::from_name(&c.quantity).ok_or_else(|| {
        err(
            key("quantity"),
            format!("\"{}\"", c.quantity),
            format!(
                "expected one of {}",
                ALL_QUANTITIES.iter().map(|q| q.name()).collect::<Vec<_>>().join(", ")
            ),
        )
    })
}

/// The unit, which a quantity with a dimension needs and the others (the
/// commands and their mode) cannot have.
fn unit_for(
    err: &Err,
    key: &dyn Fn(&str) -> String,
    c: &ColumnFile,
    quantity: Quantity,
) -> Result<Option<Unit>, ColumnMapError> {
    Ok(match (quantity.dimension(), &c.unit) {
        (Some(dim), Some(name)) => Some(unit_of(err, key("unit"), name, dim, quantity.name())?),
        (Some(dim), None) => {
            return Err(err(
                key("unit"),
                "(missing)".into(),
                format!("expected one of {} (the units of {})", dim.unit_list(), quantity.name()),
            ));
        }
        (None, Some(name)) => {
            return Err(err(
                key("unit"),
                format!("\"{name}\""),
                format!(
                    "{} takes no unit: {}",
                    quantity.name(),
                    if quantity == Quantity::JointCommand {
                        "a command's unit comes from its mode ([command])"
                    } else {
                        "it holds the mode's code"
                    }
                ),
            ));
        }
        (None, None) => None,
    })
}

/// The frame: link 0 unless given; table or link0 for the base force, imu
/// or link0 for the inertial sensors, none for the rest.
fn frame_of(
    err: &Err,
    key: &dyn Fn(&str) -> String,
    c: &ColumnFile,
    quantity: Quantity,
) -> Result<Frame, ColumnMapError> {
    Ok(match c.frame.as_deref() {
        None => Frame::Link0,
        Some(name) if quantity.is_base_force() => match name {
            "link0" => Frame::Link0,
            "table" => Frame::Table,
            _ => {
                return Err(err(
                    key("frame"),
                    format!("\"{name}\""),
                    "expected one of table, link0".into(),
                ));
            }
        },
        Some(name) if quantity.has_frame() => match name {
            "link0" => Frame::Link0,
            "imu" => Frame::Imu,
            _ => {
                return Err(err(
                    key("frame"),
                    format!("\"{name}\""),
                    "expected one of imu, link0".into(),
                ));
            }
        },
        Some(name) => {
            return Err(err(
                key("frame"),
                format!("\"{name}\""),
                format!(
                    "a frame applies only to gyro_rate, accel_x, accel_y, base_force_x and base_force_y, not to {}",
                    quantity.name()
                ),
            ));
        }
    })
}

/// The sign, 1 or -1 (never -1 on the time).
fn sign_of(err: &Err, key: &dyn Fn(&str) -> String, c: &ColumnFile, quantity: Quantity) -> Result<f64, ColumnMapError> {
    let sign = match &c.sign {
        None => 1.0,
        Some(v) => {
            let s = match v {
                toml::Value::Integer(1) => Some(1.0),
                toml::Value::Integer(-1) => Some(-1.0),
                toml::Value::Float(x) if *x == 1.0 || *x == -1.0 => Some(*x),
                _ => None,
            };
            match s {
                Some(s) => s,
                None => return Err(err(key("sign"), v.to_string(), "expected 1 or -1".into())),
            }
        }
    };
    if quantity == Quantity::Time && sign != 1.0 {
        return Err(err(
            key("sign"),
            "-1".into(),
            "time cannot be negated (time stamps must increase)".into(),
        ));
    }
    Ok(sign)
}

/// The factor (non-zero; positive on the time) and the offset, finite, in
/// the column's unit; neither on a column without a unit.
fn scale_and_offset(
    err: &Err,
    key: &dyn Fn(&str) -> String,
    c: &ColumnFile,
    quantity: Quantity,
    unit: Option<Unit>,
) -> Result<(f64, f64), ColumnMapError> {
    let factor = match c.scale {
        None => 1.0,
        Some(s) => finite(
            err,
            key("scale"),
            s,
            "the factor on the raw value, in the column's unit",
        )?,
    };
    if factor == 0.0 || (quantity == Quantity::Time && factor < 0.0) {
        return Err(err(
            key("scale"),
            factor.to_string(),
            if quantity == Quantity::Time {
                "expected a positive factor (time stamps must increase)".into()
            } else {
                "expected a non-zero factor (0 would erase the column)".into()
            },
        ));
    }
    let offset = match c.offset {
        None => 0.0,
        Some(o) => finite(err, key("offset"), o, "added to the value, in the column's unit")?,
    };
    if unit.is_none() && (c.scale.is_some() || c.offset.is_some()) {
        return Err(err(
            key(if c.scale.is_some() { "scale" } else { "offset" }),
            format!("{}", c.scale.or(c.offset).unwrap_or_default()),
            format!(
                "{} takes no scale or offset (a command's conversion is its mode's, in [command])",
                quantity.name()
            ),
        ));
    }
    Ok((factor, offset))
}

/// The 1-based joint of a per-joint quantity (and none for the others).
fn joint_of(
    err: &Err,
    key: &dyn Fn(&str) -> String,
    c: &ColumnFile,
    quantity: Quantity,
    joints: usize,
) -> Result<Option<usize>, ColumnMapError> {
    Ok(match (quantity.per_joint(), c.joint) {
        (true, Some(j)) if (1..=joints).contains(&j) => Some(j),
        (true, Some(j)) => {
            return Err(err(
                key("joint"),
                j.to_string(),
                format!("expected a joint from 1 to joints = {joints}"),
            ));
        }
        (true, None) => {
            return Err(err(
                key("joint"),
                "(missing)".into(),
                format!("{} needs the 1-based joint it belongs to", quantity.name()),
            ));
        }
        (false, Some(j)) => {
            return Err(err(
                key("joint"),
                j.to_string(),
                format!("{} does not belong to a joint; remove `joint`", quantity.name()),
            ));
        }
        (false, None) => None,
    })
}

/// The bound on the value's magnitude, positive, in the column's unit (none
/// on the time or a column without a unit).
fn limit_of(
    err: &Err,
    key: &dyn Fn(&str) -> String,
    c: &ColumnFile,
    quantity: Quantity,
    unit: Option<Unit>,
) -> Result<Option<f64>, ColumnMapError> {
    Ok(match c.limit {
        None => None,
        Some(_) if quantity == Quantity::Time => {
            return Err(err(
                key("limit"),
                format!("{}", c.limit.unwrap_or_default()),
                "time has no value limit; its steps are limited by [limits] max_step_s and max_step_ratio".into(),
            ));
        }
        Some(l) if unit.is_none() => {
            return Err(err(
                key("limit"),
                l.to_string(),
                format!("{} has no value limit", quantity.name()),
            ));
        }
        Some(l) if l > 0.0 => Some(l),
        Some(l) => {
            return Err(err(
                key("limit"),
                l.to_string(),
                format!(
                    "expected a positive bound on |{}| in {} (or inf for none)",
                    quantity.name(),
                    unit.map_or("", |u| u.name())
                ),
            ));
        }
    })
}

/// One meaning with its unit, scale and offset, at `key`.
pub(super) fn meaning(
    err: &Err,
    key: &str,
    value: i64,
    name: &str,
    unit: Option<&str>,
    scale: Option<f64>,
    offset: Option<f64>,
) -> Result<CommandMode, ColumnMapError> {
    let kind = CommandKind::from_name(name).ok_or_else(|| {
        err(
            format!("{key}.meaning"),
            format!("\"{name}\""),
            format!(
                "expected one of {}",
                CommandKind::ALL.iter().map(|k| k.name()).collect::<Vec<_>>().join(", ")
            ),
        )
    })?;
    match kind.dimension() {
        Some(dim) => {
            let Some(u) = unit else {
                return Err(err(
                    format!("{key}.unit"),
                    "(missing)".into(),
                    format!(
                        "expected one of {} (the units of a {} command)",
                        dim.unit_list(),
                        kind.name()
                    ),
                ));
            };
            let u = unit_of(
                err,
                format!("{key}.unit"),
                u,
                dim,
                &format!("a {} command", kind.name()),
            )?;
            let s = match scale {
                None => 1.0,
                Some(s) => finite(err, format!("{key}.scale"), s, "the factor on the raw command")?,
            };
            if s == 0.0 {
                return Err(err(
                    format!("{key}.scale"),
                    "0".into(),
                    "expected a non-zero factor".into(),
                ));
            }
            let o = match offset {
                None => 0.0,
                Some(o) => finite(err, format!("{key}.offset"), o, "added to the command, in its unit")?,
            };
            Ok(CommandMode {
                value,
                kind,
                conversion: Conversion {
                    unit: u.scale(),
                    scale: s,
                    offset: o,
                },
                unit: Some(u),
            })
        }
        None => {
            if let Some((k, v)) = [
                ("unit", unit.map(|u| format!("\"{u}\""))),
                ("scale", scale.map(|s| s.to_string())),
                ("offset", offset.map(|o| o.to_string())),
            ]
            .into_iter()
            .find_map(|(k, v)| v.map(|v| (k, v)))
            {
                return Err(err(
                    format!("{key}.{k}"),
                    v,
                    format!(
                        "a `{}` command takes no unit, scale or offset (it is {})",
                        kind.name(),
                        match kind {
                            CommandKind::None => "not a value: nothing is commanded",
                            _ => "kept as written",
                        }
                    ),
                ));
            }
            Ok(CommandMode {
                value,
                kind,
                conversion: Conversion::IDENTITY,
                unit: None,
            })
        }
    }
}
