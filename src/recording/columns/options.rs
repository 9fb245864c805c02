//! The reading options of a column map beyond the columns themselves:
//! which files are runs (`[runs]`), how the time stamps become a time base
//! (`[time]`), which line is t = 0 (`[align]`) and what the joint commands
//! mean (`[command]`). The file syntax is in the [module
//! documentation](super).

use super::super::units::{Dimension, Scale, Unit};

/// `[runs]`: the files of a folder that are runs, by a file-name pattern
/// matched at any depth below the folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunPattern {
    pattern: String,
}

impl RunPattern {
    /// A pattern of `*` (any run of characters, none included) and `?`
    /// (one character); every other character stands for itself, case
    /// included. `None` for an empty pattern or one with a path separator
    /// (a pattern names files, at any depth).
    pub fn new(pattern: &str) -> Option<RunPattern> {
        if pattern.is_empty() || pattern.contains(['/', '\\']) {
            return None;
        }
        Some(RunPattern {
            pattern: pattern.to_string(),
        })
    }

    /// The pattern as written.
    pub fn as_str(&self) -> &str {
        &self.pattern
    }

    /// True when the file name `name` matches.
    pub fn matches(&self, name: &str) -> bool {
        let p: Vec<char> = self.pattern.chars().collect();
        let s: Vec<char> = name.chars().collect();
        glob(&p, &s)
    }
}

/// `*` and `?` matching with backtracking on the last `*` (linear in
/// practice for file names).
fn glob(p: &[char], s: &[char]) -> bool {
    let (mut i, mut j) = (0, 0);
    let mut star: Option<(usize, usize)> = None;
    while j < s.len() {
        if i < p.len() && (p[i] == '?' || p[i] == s[j]) {
            i += 1;
            j += 1;
        } else if i < p.len() && p[i] == '*' {
            star = Some((i, j));
            i += 1;
        } else if let Some((si, sj)) = star {
            i = si + 1;
            j = sj + 1;
            star = Some((si, sj + 1));
        } else {
            return false;
        }
    }
    while i < p.len() && p[i] == '*' {
        i += 1;
    }
    i == p.len()
}

/// What a time stamp equal to the previous line's means (`[time] repeated`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Repeated {
    /// An error: stamps must increase strictly (`Data.txt`).
    #[default]
    Error,
    /// The logger held the pose of the line before (a position system
    /// slower than the logger): the line is a sample of every other
    /// channel, its pose is a dropout (NaN), and the lines from one
    /// distinct stamp to the next are spread evenly in time between them.
    HeldPose,
}

/// What a gap in the time stamps longer than the `[limits]` rule does
/// (`[time] on_gap`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OnGap {
    /// The run cannot be used (an error naming the line).
    #[default]
    Error,
    /// The run ends on the line before the gap, if at least
    /// [`MIN_LINES_AFTER_ALIGN_WHEN_CUT`] lines from the alignment line on
    /// are left; otherwise it cannot be used.
    Truncate,
}

/// Lines that must be left from the alignment line on when a run is cut at
/// a gap (`on_gap = "truncate"`): one second of a 20-Hz logger.
pub const MIN_LINES_AFTER_ALIGN_WHEN_CUT: usize = 20;

/// `[time]`: how the time stamps become the run's time base.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TimePolicy {
    /// `no_stamp`: the value (as written in the time field) of a line that
    /// carries no time stamp yet; such lines at the start of a run are
    /// dropped. `None`: every line's stamp is a time.
    pub no_stamp: Option<f64>,
    /// `repeated`: what a stamp equal to the previous line's means.
    pub repeated: Repeated,
    /// `on_gap`: what a gap beyond the `[limits]` rule does.
    pub on_gap: OnGap,
}

/// `[align]`: the line that becomes t = 0 (the maneuver's start).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AlignRule {
    /// A fixed data line, 0-based among the lines kept (line 101 of
    /// `Data.txt` is index 100).
    Line(usize),
    /// The first line whose time is at or after this (s, on the run's
    /// own clock).
    Time(f64),
    /// The first line on which the joint angles are not all exactly 0:
    /// before it the servos were off and reported 0, which is not a
    /// measurement (the angles before it read as NaN).
    PowerOn,
}

impl Default for AlignRule {
    fn default() -> Self {
        AlignRule::Line(super::super::COMMAND_LINE)
    }
}

impl AlignRule {
    /// The rule as the map writes it, for messages: `line = 101`,
    /// `time = 10`, `event = "power_on"`.
    pub fn describe(&self) -> String {
        match self {
            AlignRule::Line(i) => format!("line = {}", i + 1),
            AlignRule::Time(t) => format!("time = {t}"),
            AlignRule::PowerOn => "event = \"power_on\"".into(),
        }
    }
}

/// What a joint command holds on a line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CommandKind {
    /// Nothing is commanded (the arm is off); the command reads NaN.
    None,
    /// A joint angle (rad).
    Angle,
    /// A joint rate (rad/s).
    Rate,
    /// A motor current (A).
    Current,
    /// A joint torque (N m): the only kind that is a torque.
    Torque,
    /// A command in the device's own units, kept as written (no SI
    /// conversion is known).
    Raw,
    /// The log does not say what the command is (a layout without the mode
    /// column); kept as written.
    Unknown,
}

impl CommandKind {
    /// Every kind.
    pub const ALL: [CommandKind; 7] = [
        CommandKind::None,
        CommandKind::Angle,
        CommandKind::Rate,
        CommandKind::Current,
        CommandKind::Torque,
        CommandKind::Raw,
        CommandKind::Unknown,
    ];

    /// The name used in a column map.
    pub fn name(self) -> &'static str {
        match self {
            CommandKind::None => "none",
            CommandKind::Angle => "angle",
            CommandKind::Rate => "rate",
            CommandKind::Current => "current",
            CommandKind::Torque => "torque",
            CommandKind::Raw => "raw",
            CommandKind::Unknown => "unknown",
        }
    }

    /// Look a kind up by its name.
    pub fn from_name(name: &str) -> Option<CommandKind> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// The dimension of a command of this kind, `None` for the kinds
    /// without a unit (`none`, `raw`, `unknown`).
    pub fn dimension(self) -> Option<Dimension> {
        match self {
            CommandKind::Angle => Some(Dimension::Angle),
            CommandKind::Rate => Some(Dimension::Rate),
            CommandKind::Current => Some(Dimension::Current),
            CommandKind::Torque => Some(Dimension::Torque),
            CommandKind::None | CommandKind::Raw | CommandKind::Unknown => None,
        }
    }

    /// The SI unit of a command of this kind, for messages ("rad", "-").
    pub fn si_unit(self) -> &'static str {
        match self {
            CommandKind::Angle => "rad",
            CommandKind::Rate => "rad/s",
            CommandKind::Current => "A",
            CommandKind::Torque => "N m",
            CommandKind::None => "(none)",
            CommandKind::Raw | CommandKind::Unknown => "as written",
        }
    }
}

/// A linear conversion of a raw field to SI: `si = unit(scale · raw +
/// offset) · sign`, `scale` and `offset` in the field's own unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conversion {
    /// Unit to SI, with the frame flip and the sign.
    pub unit: Scale,
    /// Factor on the raw value, in the field's unit (default 1).
    pub scale: f64,
    /// Added after `scale`, in the field's unit (default 0).
    pub offset: f64,
}

impl Conversion {
    /// The identity.
    pub const IDENTITY: Conversion = Conversion {
        unit: Scale::IDENTITY,
        scale: 1.0,
        offset: 0.0,
    };

    /// Raw → SI. With the default scale and offset this is exactly the
    /// unit conversion (no rounding is added).
    #[inline]
    pub fn to_si(&self, raw: f64) -> f64 {
        if self.scale == 1.0 && self.offset == 0.0 {
            self.unit.to_si(raw)
        } else {
            self.unit.to_si(self.scale * raw + self.offset)
        }
    }

    /// SI → raw, the inverse of [`Conversion::to_si`].
    #[inline]
    pub fn from_si(&self, si: f64) -> f64 {
        let v = self.unit.from_si(si);
        if self.scale == 1.0 && self.offset == 0.0 {
            v
        } else {
            (v - self.offset) / self.scale
        }
    }
}

/// One mode of the `command_mode` column (`[[command.mode]]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandMode {
    /// The mode column's value.
    pub value: i64,
    /// What the commands hold in this mode.
    pub kind: CommandKind,
    /// Raw command → SI of its kind (identity for the kinds without a unit).
    pub conversion: Conversion,
    /// The unit written, for messages (`None` for the kinds without one).
    pub unit: Option<Unit>,
}

/// `[command]`: what the `joint_command` columns hold.
#[derive(Debug, Clone, PartialEq)]
pub struct CommandMap {
    /// The meaning in a layout without a `command_mode` column (`meaning`,
    /// default `unknown`).
    pub fallback: CommandMode,
    /// The modes the `command_mode` column may hold.
    pub modes: Vec<CommandMode>,
}

impl Default for CommandMap {
    fn default() -> Self {
        CommandMap {
            fallback: CommandMode {
                value: 0,
                kind: CommandKind::Unknown,
                conversion: Conversion::IDENTITY,
                unit: None,
            },
            modes: Vec::new(),
        }
    }
}

impl CommandMap {
    /// The mode whose value is `v` (an integer written as a number).
    pub fn mode(&self, v: f64) -> Option<&CommandMode> {
        self.modes.iter().find(|m| m.value as f64 == v)
    }

    /// The known mode values and meanings, for messages: "0 (none), 1
    /// (angle, rad)".
    pub fn describe_modes(&self) -> String {
        self.modes
            .iter()
            .map(|m| match m.unit {
                Some(u) => format!("{} ({}, {u})", m.value, m.kind.name()),
                None => format!("{} ({})", m.value, m.kind.name()),
            })
            .collect::<Vec<_>>()
            .join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn patterns_match_whole_names_with_star_and_question_mark() {
        let p = RunPattern::new("ExpLog*").unwrap();
        for ok in ["ExpLog", "ExpLog1", "ExpLog12"] {
            assert!(p.matches(ok), "{ok}");
        }
        for no in ["expLog1", "Untitled.m", "xExpLog", ""] {
            assert!(!p.matches(no), "{no}");
        }
        let q = RunPattern::new("run?.t*t").unwrap();
        assert!(q.matches("run1.txt") && q.matches("run2.tt") && !q.matches("run12.txt"));
        assert!(RunPattern::new("a/b*").is_none() && RunPattern::new("").is_none());
        assert!(RunPattern::new("*").unwrap().matches("anything"));
        assert!(RunPattern::new("*a*b").unwrap().matches("xaxxb") && !RunPattern::new("*a*b").unwrap().matches("xbxa"));
    }

    #[test]
    fn conversion_applies_scale_and_offset_in_the_fields_unit() {
        let c = Conversion {
            unit: Unit::Deg.scale(),
            scale: 2.0,
            offset: 90.0,
        };
        assert!((c.to_si(0.0) - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert!((c.to_si(45.0) - std::f64::consts::PI).abs() < 1e-15);
        assert!((c.from_si(c.to_si(12.5)) - 12.5).abs() < 1e-12);
        assert_eq!(Conversion::IDENTITY.to_si(-0.0).to_bits(), (-0.0f64).to_bits());
    }
}
