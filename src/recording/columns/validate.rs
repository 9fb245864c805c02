//! Checking a column map file and building the [`ColumnMap`]: every error
//! names the file, the key (0-based array positions, as in parameter
//! files), the value and what was expected.

use std::collections::HashSet;
use std::path::Path;

use super::column::{Err, column, err_fn, finite, meaning};
use super::file::{AlignFile, ColumnMapFile, CommandFile, TimeFile};
use super::options::{AlignRule, CommandMap, CommandMode, OnGap, Repeated, RunPattern, TimePolicy};
use super::{Column, ColumnMap, ColumnMapError, Delimiter, MAX_FIELDS, MAX_JOINTS, Quantity};
use crate::recording::limits::StepLimits;
use crate::recording::quantity::ALL_QUANTITIES;

/// Check a parsed file and build the map.
pub(super) fn validate(f: ColumnMapFile, path: &Path) -> Result<ColumnMap, ColumnMapError> {
    let err = err_fn(path);
    let delimiter = delimiter_of(&err, &f)?;
    if f.joints > MAX_JOINTS {
        return Err(err(
            "joints".into(),
            f.joints.to_string(),
            format!("expected at most {MAX_JOINTS} joints"),
        ));
    }
    let missing = missing_marker(&err, &f, delimiter)?;
    let mut used: HashSet<usize> = HashSet::new();
    let mut ignore = ignored_fields(&err, &f, &mut used)?;
    let mut columns = mapped_columns(&err, &f, &mut used)?;
    let field_counts = layouts(&err, &f, &used, &columns)?;
    let steps = step_limits(&err, &f)?;
    let glitch = glitch_limits(&err, &f)?;
    let runs = run_pattern(&err, &f)?;
    let time = time_policy(&err, f.time.as_ref())?;
    let align = align_rule(&err, f.align.as_ref(), f.joints)?;
    let command = command_of(&err, &f, &columns)?;
    columns.sort_by_key(|c| c.index);
    ignore.sort_unstable();
    Ok(ColumnMap {
        delimiter,
        header_lines: f.header_lines,
        missing,
        joints: f.joints,
        field_counts,
        columns,
        ignore,
        steps,
        glitch,
        runs,
        time,
        align,
        command,
    })
}

/// The delimiter named in the file (tab when none is).
fn delimiter_of(err: &Err, f: &ColumnMapFile) -> Result<Delimiter, ColumnMapError> {
    Ok(match &f.delimiter {
        None => Delimiter::Tab,
        Some(d) => Delimiter::from_name(d).ok_or_else(|| {
            err(
                "delimiter".into(),
                format!("\"{d}\""),
                "expected one of tab, comma, semicolon, whitespace".into(),
            )
        })?,
    })
}

/// The missing-value marker ("NaN" when none is given), which the
/// delimiter and a line break cannot be part of.
fn missing_marker(err: &Err, f: &ColumnMapFile, delimiter: Delimiter) -> Result<String, ColumnMapError> {
    let missing = f.missing.clone().unwrap_or_else(|| "NaN".into());
    if missing
        .bytes()
        .any(|b| b == b'\n' || b == b'\r' || b == delimiter.byte())
        || (delimiter == Delimiter::Whitespace && missing.bytes().any(|b| b == b' '))
    {
        return Err(err(
            "missing".into(),
            format!("{missing:?}"),
            "the missing-value marker cannot contain the delimiter or a line break".into(),
        ));
    }
    if missing.is_empty() && delimiter == Delimiter::Whitespace {
        return Err(err(
            "missing".into(),
            "\"\"".into(),
            "an empty missing-value marker cannot be told apart from a delimiter with delimiter = \"whitespace\""
                .into(),
        ));
    }

    Ok(missing)
}

/// The fields to skip, each a 1-based field number named once, marked used.
fn ignored_fields(err: &Err, f: &ColumnMapFile, used: &mut HashSet<usize>) -> Result<Vec<usize>, ColumnMapError> {
    let mut ignore = Vec::with_capacity(f.ignore.len());
    for (i, &idx) in f.ignore.iter().enumerate() {
        if idx == 0 || idx > MAX_FIELDS {
            return Err(err(
                format!("ignore[{i}]"),
                idx.to_string(),
                format!("expected a 1-based field number from 1 to {MAX_FIELDS}"),
            ));
        }
        if !used.insert(idx) {
            return Err(err(
                format!("ignore[{i}]"),
                idx.to_string(),
                "this field is already ignored".into(),
            ));
        }
        ignore.push(idx);
    }

    Ok(ignore)
}

/// The `[[column]]`s, each quantity (per joint) mapped once, the base
/// force's two components in one frame; their fields marked used.
fn mapped_columns(err: &Err, f: &ColumnMapFile, used: &mut HashSet<usize>) -> Result<Vec<Column>, ColumnMapError> {
    let mut seen: HashSet<(Quantity, Option<usize>)> = HashSet::new();
    let mut columns = Vec::with_capacity(f.columns.len());
    for (i, c) in f.columns.iter().enumerate() {
        let col = column(err, i, c, f.joints, used)?;
        if !seen.insert((col.quantity, col.joint)) {
            return Err(err(
                format!("column[{i}].quantity"),
                format!("\"{}\"", col.quantity.name()),
                format!("{} is already mapped to another field", col.describe()),
            ));
        }
        columns.push(col);
    }
    // The two base force components are written in one frame.
    if let (Some(x), Some(y)) = (
        columns.iter().position(|c| c.quantity == Quantity::BaseForceX),
        columns.iter().position(|c| c.quantity == Quantity::BaseForceY),
    ) && columns[x].frame != columns[y].frame
    {
        return Err(err(
            format!("column[{y}].frame"),
            format!("\"{}\"", columns[y].frame.name()),
            format!(
                "base_force_y must be in the frame of base_force_x (\"{}\")",
                columns[x].frame.name()
            ),
        ));
    }

    Ok(columns)
}

/// The layouts' field counts, sorted (the largest field used when none are
/// listed): every field up to the largest mapped or ignored, and each
/// layout a complete map.
fn layouts(
    err: &Err,
    f: &ColumnMapFile,
    used: &HashSet<usize>,
    columns: &[Column],
) -> Result<Vec<usize>, ColumnMapError> {
    let largest = used.iter().copied().max().unwrap_or(0);
    let field_counts = match &f.field_counts {
        None => vec![largest],
        Some(list) => {
            let mut counts = Vec::with_capacity(list.len());
            for (i, &n) in list.iter().enumerate() {
                if n == 0 || n > MAX_FIELDS {
                    return Err(err(
                        format!("field_counts[{i}]"),
                        n.to_string(),
                        format!("expected a number of fields from 1 to {MAX_FIELDS}"),
                    ));
                }
                if counts.contains(&n) {
                    return Err(err(
                        format!("field_counts[{i}]"),
                        n.to_string(),
                        "this field count is already listed".into(),
                    ));
                }
                counts.push(n);
            }
            if counts.is_empty() {
                return Err(err(
                    "field_counts".into(),
                    "[]".into(),
                    "expected at least one field count".into(),
                ));
            }
            counts.sort_unstable();
            let max = *counts.last().expect("not empty");
            if largest > max {
                return Err(err(
                    "field_counts".into(),
                    format!("{list:?}"),
                    format!("field {largest} is mapped or ignored, past the largest layout of {max} fields"),
                ));
            }
            counts
        }
    };
    let max = *field_counts.last().expect("at least one layout");
    if let Some(gap) = (1..=max).find(|i| !used.contains(i)) {
        return Err(err(
            "ignore".into(),
            format!("{:?}", f.ignore),
            format!("field {gap} is neither a [[column]] nor ignored; add it to `ignore` if it is to be skipped"),
        ));
    }
    for &n in &field_counts {
        let present: Vec<&Column> = columns.iter().filter(|c| c.index <= n).collect();
        complete(err, &present, f.joints, n, field_counts.len() > 1)?;
    }

    Ok(field_counts)
}

/// `[limits]` on the time steps.
fn step_limits(err: &Err, f: &ColumnMapFile) -> Result<StepLimits, ColumnMapError> {
    let mut steps = StepLimits::default();
    if let Some(l) = &f.limits {
        let positive = |k: &str, v: f64, min: f64, what: &str| {
            if v > min {
                Ok(v)
            } else {
                Err(err(format!("limits.{k}"), v.to_string(), what.into()))
            }
        };
        if let Some(v) = l.max_step_s {
            steps.max_step = positive(
                "max_step_s",
                v,
                0.0,
                "expected a positive time step in s (or inf for none)",
            )?;
        }
        if let Some(v) = l.max_step_ratio {
            steps.max_ratio = positive(
                "max_step_ratio",
                v,
                1.0,
                "expected a number of median steps above 1 (or inf for none)",
            )?;
        }
    }
    Ok(steps)
}

/// `[limits]` of the glitch checks.
fn glitch_limits(err: &Err, f: &ColumnMapFile) -> Result<super::GlitchLimits, ColumnMapError> {
    let mut glitch = super::GlitchLimits::default();
    if let Some(l) = &f.limits {
        for (k, v, slot, what) in [
            (
                "max_joint_rate",
                l.max_joint_rate,
                &mut glitch.max_joint_rate,
                "expected the largest rate of any joint in rad/s, positive (or inf for no check)",
            ),
            (
                "max_cm_acceleration",
                l.max_cm_acceleration,
                &mut glitch.max_cm_acceleration,
                "expected the largest acceleration of the system CM in m/s², positive (or inf for no check)",
            ),
            (
                "max_base_rate",
                l.max_base_rate,
                &mut glitch.max_base_rate,
                "expected the largest rate of the base in rad/s, positive (or inf for no check)",
            ),
            (
                "spike_sigmas",
                l.spike_sigmas,
                &mut glitch.spike_sigmas,
                "expected the noise margin of the glitch checks in standard deviations, positive (or inf to switch the checks off)",
            ),
        ] {
            if let Some(v) = v {
                if v.is_nan() || v <= 0.0 {
                    return Err(err(format!("limits.{k}"), v.to_string(), what.into()));
                }
                *slot = Some(v);
            }
        }
    }
    Ok(glitch)
}

/// `[runs] pattern`, the files of a folder that are runs.
fn run_pattern(err: &Err, f: &ColumnMapFile) -> Result<Option<RunPattern>, ColumnMapError> {
    Ok(match &f.runs {
        None => None,
        Some(r) => Some(RunPattern::new(&r.pattern).ok_or_else(|| {
            err(
                "runs.pattern".into(),
                format!("\"{}\"", r.pattern),
                "expected a file-name pattern (`*` any characters, `?` one), without a path separator".into(),
            )
        })?),
    })
}

/// `[command]`: present exactly when joint_command columns are.
fn command_of(err: &Err, f: &ColumnMapFile, columns: &[Column]) -> Result<Option<CommandMap>, ColumnMapError> {
    let has_commands = columns.iter().any(|c| c.quantity == Quantity::JointCommand);
    let has_mode = columns.iter().any(|c| c.quantity == Quantity::CommandMode);
    let command = match (&f.command, has_commands) {
        (None, false) => None,
        (None, true) => {
            return Err(err(
                "command".into(),
                "(missing)".into(),
                "joint_command columns need a [command] table saying what they hold".into(),
            ));
        }
        (Some(_), false) => {
            return Err(err(
                "command".into(),
                "[command]".into(),
                "there is no joint_command column for [command] to describe; remove it or map the commands".into(),
            ));
        }
        (Some(c), true) => Some(command_map(err, c, has_mode)?),
    };
    Ok(command)
}

/// Check that the columns `present` in a layout of `n` fields make a
/// complete map: every required quantity (per joint), the current and the
/// joint commands for every joint or none, the base wrench whole or not at
/// all, the mode only with the commands.
fn complete(err: &Err, present: &[&Column], joints: usize, n: usize, layouts: bool) -> Result<(), ColumnMapError> {
    let has = |q: Quantity, j: Option<usize>| present.iter().any(|c| c.quantity == q && c.joint == j);
    let in_layout = if layouts {
        format!(" in the {n}-field layout (field_counts)")
    } else {
        String::new()
    };
    let missing = |what: String, why: &str| {
        err(
            "column".into(),
            "(missing)".into(),
            format!("expected a [[column]] with {what}{in_layout}{why}"),
        )
    };
    for q in ALL_QUANTITIES {
        if q.optional() {
            continue;
        }
        let js: Vec<Option<usize>> = if q.per_joint() {
            (1..=joints).map(Some).collect()
        } else {
            vec![None]
        };
        for j in js {
            if !has(q, j) {
                let what = match j {
                    Some(j) => format!("quantity = \"{}\", joint = {j}", q.name()),
                    None => format!("quantity = \"{}\"", q.name()),
                };
                return Err(missing(what, ""));
            }
        }
    }
    for q in [Quantity::Current, Quantity::JointCommand] {
        let mapped: Vec<usize> = (1..=joints).filter(|&j| has(q, Some(j))).collect();
        if !mapped.is_empty()
            && let Some(j) = (1..=joints).find(|j| !mapped.contains(j))
        {
            return Err(missing(
                format!("quantity = \"{}\", joint = {j}", q.name()),
                &format!(
                    ": {} is mapped for some joints, so it must be for every joint",
                    q.name()
                ),
            ));
        }
    }
    let wrench = [Quantity::BaseForceX, Quantity::BaseForceY, Quantity::BaseTorque];
    if wrench.iter().any(|&q| has(q, None))
        && let Some(q) = wrench.iter().find(|&&q| !has(q, None))
    {
        return Err(missing(
            format!("quantity = \"{}\"", q.name()),
            ": the base wrench needs base_force_x, base_force_y and base_torque",
        ));
    }
    if has(Quantity::CommandMode, None) && !has(Quantity::JointCommand, Some(1)) {
        return Err(missing(
            "quantity = \"joint_command\"".into(),
            ": a command_mode column says what the joint commands mean",
        ));
    }
    Ok(())
}

/// `[time]`.
fn time_policy(err: &Err, t: Option<&TimeFile>) -> Result<TimePolicy, ColumnMapError> {
    let Some(t) = t else {
        return Ok(TimePolicy::default());
    };
    let no_stamp = match t.no_stamp {
        None => None,
        Some(v) => Some(finite(
            err,
            "time.no_stamp".into(),
            v,
            "the time field of a line without a stamp",
        )?),
    };
    let repeated = match t.repeated.as_deref() {
        None | Some("error") => Repeated::Error,
        Some("held_pose") => Repeated::HeldPose,
        Some(o) => {
            return Err(err(
                "time.repeated".into(),
                format!("\"{o}\""),
                "expected one of error, held_pose".into(),
            ));
        }
    };
    let on_gap = match t.on_gap.as_deref() {
        None | Some("error") => OnGap::Error,
        Some("truncate") => OnGap::Truncate,
        Some(o) => {
            return Err(err(
                "time.on_gap".into(),
                format!("\"{o}\""),
                "expected one of error, truncate".into(),
            ));
        }
    };
    Ok(TimePolicy {
        no_stamp,
        repeated,
        on_gap,
    })
}

/// `[align]`: exactly one rule.
fn align_rule(err: &Err, a: Option<&AlignFile>, joints: usize) -> Result<AlignRule, ColumnMapError> {
    let Some(a) = a else {
        return Ok(AlignRule::default());
    };
    let given = [a.line.is_some(), a.time.is_some(), a.event.is_some()];
    if given.iter().filter(|g| **g).count() != 1 {
        return Err(err(
            "align".into(),
            format!(
                "{{{}}}",
                ["line", "time", "event"]
                    .iter()
                    .zip(given)
                    .filter(|(_, g)| *g)
                    .map(|(k, _)| *k)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            "expected exactly one of line (a 1-based data line), time (s) or event = \"power_on\"".into(),
        ));
    }
    if let Some(l) = a.line {
        if l < 1 {
            return Err(err(
                "align.line".into(),
                l.to_string(),
                "expected a 1-based data line".into(),
            ));
        }
        return Ok(AlignRule::Line(l as usize - 1));
    }
    if let Some(t) = a.time {
        return Ok(AlignRule::Time(finite(err, "align.time".into(), t, "a time in s")?));
    }
    match a.event.as_deref() {
        Some("power_on") if joints > 0 => Ok(AlignRule::PowerOn),
        Some("power_on") => Err(err(
            "align.event".into(),
            "\"power_on\"".into(),
            "the arm powering on is seen in the joint angles, and the map has no joint".into(),
        )),
        Some(o) => Err(err(
            "align.event".into(),
            format!("\"{o}\""),
            "expected \"power_on\" (the first line on which the joint angles are not all exactly 0)".into(),
        )),
        None => unreachable!("one key is given"),
    }
}

/// `[command]`.
fn command_map(err: &Err, c: &CommandFile, has_mode: bool) -> Result<CommandMap, ColumnMapError> {
    let fallback = meaning(
        err,
        "command",
        0,
        c.meaning.as_deref().unwrap_or("unknown"),
        c.unit.as_deref(),
        c.scale,
        c.offset,
    )?;
    let mut modes: Vec<CommandMode> = Vec::with_capacity(c.modes.len());
    for (i, m) in c.modes.iter().enumerate() {
        let key = format!("command.mode[{i}]");
        if modes.iter().any(|o| o.value == m.value) {
            return Err(err(
                format!("{key}.value"),
                m.value.to_string(),
                "this mode is already listed".into(),
            ));
        }
        modes.push(meaning(
            err,
            &key,
            m.value,
            &m.meaning,
            m.unit.as_deref(),
            m.scale,
            m.offset,
        )?);
    }
    if has_mode && modes.is_empty() {
        return Err(err(
            "command.mode".into(),
            "(missing)".into(),
            "a command_mode column needs the [[command.mode]] values it may hold".into(),
        ));
    }
    if !has_mode && !modes.is_empty() {
        return Err(err(
            "command.mode".into(),
            format!("[{} mode(s)]", modes.len()),
            "[[command.mode]] needs a command_mode column to select the mode line by line".into(),
        ));
    }
    Ok(CommandMap { fallback, modes })
}
