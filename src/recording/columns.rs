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
//!
//! [[column]]
//! index = 1                # 1-based field number
//! quantity = "time"
//! unit = "ms"
//! ```
//!
//! with one `[[column]]` per mapped field: `quantity` is one of `time`,
//! `base_x`, `base_y`, `theta`, `gyro_rate`, `accel_x`, `accel_y`, `thrust`,
//! `joint_angle`, `joint_rate`, `current`; `unit` one of the units of that
//! quantity's dimension ([`units`](super::units)); optional `frame`
//! (`"link0"`, the default, or `"imu"`: the IMU's z axis points into the
//! floor, so a gyro rate or a y acceleration written in the IMU frame is
//! negated) for `gyro_rate`, `accel_x` and `accel_y` (for `accel_x` the two
//! frames agree); optional `sign` (+1 or −1, default +1) for any quantity
//! but `time`; and `joint` (1..N) for the three joint quantities.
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
//! ```
//!
//! Every field from 1 to the largest index must be either mapped or ignored,
//! and a line must have exactly that many fields. Every quantity must be
//! mapped exactly once (joint quantities once per joint), except `thrust` and
//! `joint_rate`, which read as 0.0 when they are not mapped.
//!
//! [`ColumnMap::data_txt`] is the conventions' 14-field `Data.txt` layout;
//! `params/columns/data-txt.toml` is the same layout written as a file.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::limits::StepLimits;
use super::quantity::ALL_QUANTITIES;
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
    /// The unit it is written in.
    pub unit: Unit,
    /// The frame it is written in (`Link0` unless the quantity has a frame).
    pub frame: Frame,
    /// Extra factor, +1 or −1.
    pub sign: f64,
    /// 1-based joint for the per-joint quantities, `None` otherwise.
    pub joint: Option<usize>,
    /// The map's bound on |value| for this column, in the column's own
    /// unit (`limit`); `None` for the quantity's default
    /// ([`limits::default_limit`](super::limits::default_limit)).
    pub limit: Option<f64>,
}

impl Column {
    /// The bound on |value| in SI units (infinite when there is none).
    pub fn limit_si(&self) -> f64 {
        match self.limit {
            Some(l) => self.unit.scale().to_si(l).abs(),
            None => super::limits::default_limit(self.quantity).unwrap_or(f64::INFINITY),
        }
    }

    /// The bound on |value| in the column's own unit (infinite when none).
    pub fn limit_raw(&self) -> f64 {
        match self.limit {
            Some(l) => l.abs(),
            None => self.unit.scale().from_si(self.limit_si()).abs(),
        }
    }

    /// The column's quantity in words: `current of joint 2`, `accel_x`.
    pub fn describe(&self) -> String {
        match self.joint {
            Some(j) => format!("{} of joint {j}", self.quantity.name()),
            None => self.quantity.name().to_string(),
        }
    }

    /// The conversion of this field's raw value to the SI value in the
    /// conventions' frame: unit, then frame flip, then sign.
    pub fn scale(&self) -> Scale {
        let flip = if self.frame == Frame::Imu && self.quantity.imu_negates() {
            -1.0
        } else {
            1.0
        };
        self.unit.scale().times(flip * self.sign)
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
    field_count: usize,
    /// Sorted by index.
    columns: Vec<Column>,
    /// Sorted.
    ignore: Vec<usize>,
    /// The time-step rule (`[limits]`).
    steps: StepLimits,
}

/// The file form of a column map (see the module documentation).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ColumnMapFile {
    #[serde(default)]
    delimiter: Option<String>,
    #[serde(default)]
    header_lines: usize,
    #[serde(default)]
    missing: Option<String>,
    joints: usize,
    #[serde(default)]
    ignore: Vec<usize>,
    #[serde(rename = "column", default)]
    columns: Vec<ColumnFile>,
    #[serde(default)]
    limits: Option<LimitsFile>,
}

/// The file form of `[limits]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LimitsFile {
    #[serde(default)]
    max_step_s: Option<f64>,
    #[serde(default)]
    max_step_ratio: Option<f64>,
}

/// The file form of one `[[column]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ColumnFile {
    index: usize,
    quantity: String,
    unit: String,
    #[serde(default)]
    frame: Option<String>,
    #[serde(default)]
    sign: Option<toml::Value>,
    #[serde(default)]
    joint: Option<usize>,
    #[serde(default)]
    limit: Option<f64>,
}

/// Largest number of joints a map may declare (a sanity bound).
pub const MAX_JOINTS: usize = 64;

/// Largest number of fields a line may have (a sanity bound).
pub const MAX_FIELDS: usize = 1024;

impl ColumnMap {
    /// The conventions' `Data.txt` layout (thesis table 4.1), 2 joints: tab
    /// separated, no header, 14 fields.
    pub fn data_txt() -> ColumnMap {
        use Quantity::*;
        let c = |index, quantity, unit, frame, joint| Column {
            index,
            quantity,
            unit,
            frame,
            sign: 1.0,
            joint,
            limit: None,
        };
        let l0 = Frame::Link0;
        ColumnMap {
            delimiter: Delimiter::Tab,
            header_lines: 0,
            missing: "NaN".into(),
            joints: 2,
            field_count: 14,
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
        let file: ColumnMapFile = toml::from_str(text).map_err(|e| ColumnMapError::Syntax {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        validate(file, path)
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

    /// Number of fields on every data line.
    pub fn field_count(&self) -> usize {
        self.field_count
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

    /// The column that holds `quantity` (of `joint`, 1-based, for the
    /// per-joint quantities), if it is mapped.
    pub fn column(&self, quantity: Quantity, joint: Option<usize>) -> Option<&Column> {
        self.columns.iter().find(|c| c.quantity == quantity && c.joint == joint)
    }
}

/// Check a parsed file and build the map.
fn validate(f: ColumnMapFile, path: &Path) -> Result<ColumnMap, ColumnMapError> {
    let err = |key: String, value: String, expected: String| ColumnMapError::Invalid {
        path: path.to_path_buf(),
        key,
        value,
        expected,
    };
    let delimiter = match &f.delimiter {
        None => Delimiter::Tab,
        Some(d) => Delimiter::from_name(d).ok_or_else(|| {
            err(
                "delimiter".into(),
                format!("\"{d}\""),
                "expected one of tab, comma, semicolon, whitespace".into(),
            )
        })?,
    };
    if f.joints > MAX_JOINTS {
        return Err(err(
            "joints".into(),
            f.joints.to_string(),
            format!("expected at most {MAX_JOINTS} joints"),
        ));
    }
    let missing = f.missing.unwrap_or_else(|| "NaN".into());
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

    let mut used: HashSet<usize> = HashSet::new();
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

    let mut seen: HashSet<(Quantity, Option<usize>)> = HashSet::new();
    let mut columns = Vec::with_capacity(f.columns.len());
    for (i, c) in f.columns.iter().enumerate() {
        let key = |k: &str| format!("column[{i}].{k}");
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
        let quantity = Quantity::from_name(&c.quantity).ok_or_else(|| {
            err(
                key("quantity"),
                format!("\"{}\"", c.quantity),
                format!(
                    "expected one of {}",
                    ALL_QUANTITIES.iter().map(|q| q.name()).collect::<Vec<_>>().join(", ")
                ),
            )
        })?;
        let dim = quantity.dimension();
        let unit = Unit::from_name(&c.unit)
            .filter(|u| u.dimension() == dim)
            .ok_or_else(|| {
                err(
                    key("unit"),
                    format!("\"{}\"", c.unit),
                    format!("expected one of {} (the units of {})", dim.unit_list(), quantity.name()),
                )
            })?;
        let frame = match c.frame.as_deref() {
            None => Frame::Link0,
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
                        "a frame applies only to gyro_rate, accel_x and accel_y, not to {}",
                        quantity.name()
                    ),
                ));
            }
        };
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
        let joint = match (quantity.per_joint(), c.joint) {
            (true, Some(j)) if (1..=f.joints).contains(&j) => Some(j),
            (true, Some(j)) => {
                return Err(err(
                    key("joint"),
                    j.to_string(),
                    format!("expected a joint from 1 to joints = {}", f.joints),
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
        };
        if !seen.insert((quantity, joint)) {
            let what = match joint {
                Some(j) => format!("{} of joint {j}", quantity.name()),
                None => quantity.name().to_string(),
            };
            return Err(err(
                key("quantity"),
                format!("\"{}\"", quantity.name()),
                format!("{what} is already mapped to another field"),
            ));
        }
        let limit = match c.limit {
            None => None,
            Some(_) if quantity == Quantity::Time => {
                return Err(err(
                    key("limit"),
                    format!("{}", c.limit.unwrap_or_default()),
                    "time has no value limit; its steps are limited by [limits] max_step_s and max_step_ratio".into(),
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
                        unit.name()
                    ),
                ));
            }
        };
        columns.push(Column {
            index: c.index,
            quantity,
            unit,
            frame,
            sign,
            joint,
            limit,
        });
    }

    // Every quantity mapped (joint quantities once per joint).
    for q in ALL_QUANTITIES {
        if q.optional() {
            continue;
        }
        let joints: Vec<Option<usize>> = if q.per_joint() {
            (1..=f.joints).map(Some).collect()
        } else {
            vec![None]
        };
        for j in joints {
            if !seen.contains(&(q, j)) {
                let what = match j {
                    Some(j) => format!("quantity = \"{}\", joint = {j}", q.name()),
                    None => format!("quantity = \"{}\"", q.name()),
                };
                return Err(err(
                    "column".into(),
                    "(missing)".into(),
                    format!("expected a [[column]] with {what}"),
                ));
            }
        }
    }

    let field_count = used.iter().copied().max().unwrap_or(0);
    if let Some(gap) = (1..=field_count).find(|i| !used.contains(i)) {
        return Err(err(
            "ignore".into(),
            format!("{:?}", f.ignore),
            format!("field {gap} is neither a [[column]] nor ignored; add it to `ignore` if it is to be skipped"),
        ));
    }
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
    columns.sort_by_key(|c| c.index);
    ignore.sort_unstable();
    Ok(ColumnMap {
        delimiter,
        header_lines: f.header_lines,
        missing,
        joints: f.joints,
        field_count,
        columns,
        ignore,
        steps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(text: &str) -> Result<ColumnMap, ColumnMapError> {
        ColumnMap::from_toml_str(text, Path::new("map.toml"))
    }

    /// A minimal valid map with one joint; `extra` is appended.
    fn minimal(extra: &str) -> String {
        let mut s = String::from("joints = 1\n");
        s.push_str(extra);
        for (i, (q, u, j)) in [
            ("time", "s", None),
            ("base_x", "m", None),
            ("base_y", "m", None),
            ("theta", "rad", None),
            ("gyro_rate", "rad/s", None),
            ("accel_x", "m/s^2", None),
            ("accel_y", "m/s^2", None),
            ("joint_angle", "rad", Some(1)),
            ("current", "A", Some(1)),
        ]
        .into_iter()
        .enumerate()
        {
            s.push_str(&format!(
                "[[column]]\nindex = {}\nquantity = \"{q}\"\nunit = \"{u}\"\n",
                i + 1
            ));
            if let Some(j) = j {
                s.push_str(&format!("joint = {j}\n"));
            }
        }
        s
    }

    #[test]
    fn minimal_map_loads_with_defaults() {
        let m = load(&minimal("")).unwrap();
        assert_eq!(m.delimiter(), Delimiter::Tab);
        assert_eq!(m.header_lines(), 0);
        assert_eq!(m.missing(), "NaN");
        assert_eq!(m.field_count(), 9);
        assert!(m.column(Quantity::Thrust, None).is_none());
    }

    #[test]
    fn bad_unit_names_the_key_and_the_allowed_units() {
        let text = minimal("").replace("unit = \"rad\"\n", "unit = \"furlong\"\n");
        let e = load(&text).unwrap_err().to_string();
        assert!(e.contains("map.toml"), "{e}");
        assert!(e.contains("column[3].unit"), "{e}");
        assert!(e.contains("\"furlong\""), "{e}");
        assert!(e.contains("expected one of rad, deg"), "{e}");
    }

    #[test]
    fn unit_of_the_wrong_dimension_is_rejected() {
        let text = minimal("").replace(
            "quantity = \"base_x\"\nunit = \"m\"",
            "quantity = \"base_x\"\nunit = \"deg\"",
        );
        let e = load(&text).unwrap_err().to_string();
        assert!(e.contains("column[1].unit") && e.contains("m, mm, cm, in"), "{e}");
    }

    #[test]
    fn unknown_key_is_a_syntax_error_naming_the_key() {
        let e = load(&minimal("delimeter = \"tab\"\n")).unwrap_err();
        assert!(matches!(e, ColumnMapError::Syntax { .. }), "{e:?}");
        assert!(e.to_string().contains("delimeter"), "{e}");
    }

    #[test]
    fn missing_quantity_is_named() {
        let text = minimal("")
            .replace("quantity = \"accel_y\"", "quantity = \"thrust\"")
            .replace(
                "quantity = \"thrust\"\nunit = \"m/s^2\"",
                "quantity = \"thrust\"\nunit = \"N\"",
            );
        let e = load(&text).unwrap_err().to_string();
        assert!(e.contains("accel_y"), "{e}");
    }

    #[test]
    fn duplicate_quantity_and_duplicate_index_are_rejected() {
        let dup_q = minimal("").replace("quantity = \"base_y\"", "quantity = \"base_x\"");
        let e = load(&dup_q).unwrap_err().to_string();
        assert!(e.contains("column[2].quantity") && e.contains("already mapped"), "{e}");
        let dup_i = minimal("ignore = [3]\n");
        let e = load(&dup_i).unwrap_err().to_string();
        assert!(e.contains("column[2].index"), "{e}");
    }

    #[test]
    fn gap_in_fields_is_rejected_and_ignore_fills_it() {
        let gap = minimal("").replace("index = 9\n", "index = 11\n");
        let e = load(&gap).unwrap_err().to_string();
        assert!(e.contains("field 9 is neither"), "{e}");
        let filled = minimal("ignore = [10, 9]\n").replace("index = 9\n", "index = 11\n");
        let m = load(&filled).unwrap();
        assert_eq!(m.field_count(), 11);
        assert_eq!(m.ignored(), &[9, 10]);
    }

    #[test]
    fn joint_keys_are_checked() {
        let e = load(&minimal("").replace("joint = 1\n", "joint = 2\n"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("column[7].joint") && e.contains("from 1 to joints = 1"),
            "{e}"
        );
        let e = load(&minimal("").replace("unit = \"s\"\n", "unit = \"s\"\njoint = 1\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("column[0].joint"), "{e}");
    }

    #[test]
    fn frame_and_sign_are_checked_and_applied() {
        let e = load(&minimal("").replace("unit = \"s\"\n", "unit = \"s\"\nframe = \"imu\"\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("column[0].frame"), "{e}");
        let e = load(&minimal("").replace("unit = \"m\"\n", "unit = \"m\"\nsign = 2\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("column[1].sign") && e.contains("1 or -1"), "{e}");
        let m = load(
            &minimal("")
                .replace("unit = \"rad/s\"\n", "unit = \"rad/s\"\nframe = \"imu\"\nsign = -1\n")
                .replace(
                    "quantity = \"accel_y\"\nunit = \"m/s^2\"\n",
                    "quantity = \"accel_y\"\nunit = \"m/s^2\"\nframe = \"imu\"\n",
                ),
        )
        .unwrap();
        assert_eq!(m.column(Quantity::GyroRate, None).unwrap().scale().to_si(2.0), 2.0);
        assert_eq!(m.column(Quantity::AccelY, None).unwrap().scale().to_si(2.0), -2.0);
    }

    #[test]
    fn data_txt_scales_follow_the_conventions_table() {
        let m = ColumnMap::data_txt();
        assert_eq!(m.field_count(), 14);
        let s = |q, j| m.column(q, j).unwrap().scale();
        assert_eq!(s(Quantity::BaseX, None).to_si(1000.0), 1.0);
        assert_eq!(s(Quantity::GyroRate, None).to_si(180.0), -std::f64::consts::PI);
        assert_eq!(s(Quantity::AccelX, None).to_si(1.0), 9.80665);
        assert_eq!(s(Quantity::AccelY, None).to_si(1.0), -9.80665);
        assert_eq!(s(Quantity::Thrust, None).to_si(1.0), 4.4482216);
        assert_eq!(m.column(Quantity::Current, Some(2)).unwrap().index, 14);
    }
}
