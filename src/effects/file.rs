//! The effects file: `[[effect]]` (and `[[extra]]`) tables read, checked
//! against the vehicle and the run, with a line and key for every error,
//! and each run's values drawn from its seed.

use super::*;

/// Errors in an effects file.
#[derive(Debug, thiserror::Error)]
pub enum EffectsError {
    /// Cannot read.
    #[error("{path}: cannot read effects file: {source}")]
    Io {
        /// File.
        path: std::path::PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// Not valid TOML or an unknown effect / parameter.
    #[error("{path}: {message}")]
    Syntax {
        /// File.
        path: std::path::PathBuf,
        /// Parser message, with line and key.
        message: String,
    },
    /// An `[[extra]]` table where only effects of the vocabulary are read.
    #[error(
        "{path}: extra[{index}] ({id}) is physics outside the vocabulary, which only `spacearm simulate` reads; keep [[extra]] tables out of this file"
    )]
    ExtraNotAllowed {
        /// File.
        path: std::path::PathBuf,
        /// 0-based index among the extras.
        index: usize,
        /// Extra id.
        id: String,
    },
    /// An extra's parameter outside its physical range.
    #[error("{path}: extra[{index}] ({id}): {message}")]
    InvalidExtra {
        /// File.
        path: std::path::PathBuf,
        /// 0-based index among the extras.
        index: usize,
        /// Extra id.
        id: String,
        /// What is wrong.
        message: String,
    },
    /// A parameter outside its physical range.
    #[error("{path}, line {line}: effect[{index}] ({id}): {message}")]
    Invalid {
        /// File.
        path: std::path::PathBuf,
        /// 1-based line of the effect's `[[effect]]` (0 when unknown).
        line: usize,
        /// 0-based index in the file.
        index: usize,
        /// Effect id.
        id: String,
        /// What is wrong.
        message: String,
    },
    /// A parameter of the wrong type (a string where a number belongs).
    #[error("{path}, line {line}: effect[{index}] ({id}): {param}: expected {expected}")]
    Field {
        /// File.
        path: std::path::PathBuf,
        /// 1-based line of the parameter.
        line: usize,
        /// 0-based index of the effect in the file.
        index: usize,
        /// Effect id.
        id: String,
        /// The parameter and its value as written: `` `b` = "lots" ``.
        param: String,
        /// What was expected.
        expected: String,
    },
    /// The same effect twice (on the same joint or link).
    #[error(
        "{path}, line {line}: effect[{index}] ({what}) repeats effect[{first}] on line {first_line}; each effect appears once (once per joint or link), with its parameters in one place"
    )]
    Duplicate {
        /// File.
        path: std::path::PathBuf,
        /// 1-based line of the repeat.
        line: usize,
        /// 0-based index of the repeat.
        index: usize,
        /// The effect, e.g. `joint_viscous of joint 1`.
        what: String,
        /// 0-based index of the first.
        first: usize,
        /// 1-based line of the first.
        first_line: usize,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct EffectsFile {
    #[serde(default)]
    effect: Vec<EffectEntry>,
    #[serde(default)]
    extra: Vec<Extra>,
}

/// One `[[effect]]` table: the effect, and optionally its run-to-run
/// `spread`.
#[derive(Deserialize)]
struct EffectEntry {
    #[serde(default)]
    spread: Option<SpreadSpec>,
    #[serde(flatten)]
    effect: Effect,
}

/// `spread = 0.1` (an effect with one real parameter) or
/// `spread = { gx = 0.002, gy = 0.001 }` (per parameter).
#[derive(Deserialize)]
#[serde(untagged)]
enum SpreadSpec {
    One(f64),
    Each(BTreeMap<String, f64>),
}

/// The run-to-run spread of one effect: for each real parameter that
/// varies (by name, [`Effect::real_parameters`]), its 1σ between runs, in
/// the parameter's unit. Empty: the effect is the same in every run.
pub type Spread = BTreeMap<String, f64>;

/// An effects file: the effects of the vocabulary (`[[effect]]`) and the
/// simulator-only physics outside it (`[[extra]]`, [`crate::sim::extras`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EffectsSpec {
    /// `[[effect]]` tables: the effects with their mean parameters.
    pub effects: Vec<Effect>,
    /// The `spread` of each effect (parallel to `effects`; empty maps for
    /// the effects without one).
    pub spread: Vec<Spread>,
    /// `[[extra]]` tables.
    pub extras: Vec<Extra>,
}

impl EffectsSpec {
    /// The effects of run `run_index` (0-based) of a simulation seeded
    /// `seed`: [`resolve_for_run`].
    pub fn resolve_for_run(&self, run_index: usize, seed: u64) -> Result<Vec<Effect>, String> {
        resolve_for_run(&self.effects, &self.spread, run_index, seed)
    }
}

/// The stream of a run's seed from which the spread of effect `k` is drawn
/// (far from the simulators' sensor and maneuver streams).
const SPREAD_STREAM: u64 = 0x5EED_0000;

/// The effects of run `run_index` (0-based) of a simulation seeded `seed`,
/// the one rule every simulator follows for `spread` (conventions.md): each
/// parameter with a spread σ is drawn as mean + σ z, z standard normal from
/// the run's own seed ([`crate::rng::run_seed`]), one stream per effect, so
/// that the other effects' draws and every other stream of the run stay as
/// they are. A draw outside the parameter's physical range (a negative
/// friction, a mass at or below zero) is drawn again (a normal truncated to
/// the range). Effects without a spread come back unchanged, and `spread`
/// may be empty or shorter than `effects` (no spread).
pub fn resolve_for_run(
    effects: &[Effect],
    spread: &[Spread],
    run_index: usize,
    seed: u64,
) -> Result<Vec<Effect>, String> {
    let run_seed = crate::rng::run_seed(seed, run_index);
    effects
        .iter()
        .enumerate()
        .map(|(k, e)| {
            let Some(sp) = spread.get(k).filter(|s| s.values().any(|&v| v > 0.0)) else {
                return Ok(*e);
            };
            let mut rng = crate::rng::Rng::derive(run_seed, SPREAD_STREAM + k as u64);
            for _ in 0..1000 {
                let mut drawn = *e;
                for (name, mean) in e.real_parameters() {
                    if let Some(&sd) = sp.get(name).filter(|&&sd| sd > 0.0) {
                        drawn = drawn.with_parameter(name, mean + sd * rng.normal()).expect("a real parameter");
                    }
                }
                // Joint and link numbers were checked when the file was
                // read; only the drawn values are checked here.
                if drawn.check(usize::MAX).is_ok() {
                    return Ok(drawn);
                }
            }
            Err(format!(
                "effect[{k}] ({}): its spread {sp:?} puts 1000 draws in a row outside the parameters' physical range; give a smaller spread",
                e.id()
            ))
        })
        .collect()
}

/// Load and check an effects file of the vocabulary only:
///
/// ```toml
/// [[effect]]
/// id = "joint_viscous"
/// joint = 1
/// b = 0.1
/// ```
///
/// A file with `[[extra]]` tables is refused ([`load_with_extras`] reads them).
pub fn load(path: &Path, n_joints: usize) -> Result<Vec<Effect>, EffectsError> {
    load_for_run(path, n_joints, None)
}

/// [`load`], and check the effects against runs of `run_lines` lines
/// (an `encoder_delay` must leave the encoders the maneuver).
pub fn load_for_run(path: &Path, n_joints: usize, run_lines: Option<usize>) -> Result<Vec<Effect>, EffectsError> {
    parse_for_run(&read(path)?, path, n_joints, run_lines)
}

fn read(path: &Path) -> Result<String, EffectsError> {
    crate::io::register_input(path);
    crate::bundled::read_to_string(path).map_err(|source| EffectsError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Load and check an effects file with its `[[effect]]` and `[[extra]]` tables.
pub fn load_with_extras(path: &Path, n_joints: usize) -> Result<EffectsSpec, EffectsError> {
    load_with_extras_for_run(path, n_joints, None)
}

/// [`load_with_extras`], checked against runs of `run_lines` lines.
pub fn load_with_extras_for_run(
    path: &Path,
    n_joints: usize,
    run_lines: Option<usize>,
) -> Result<EffectsSpec, EffectsError> {
    parse_spec(&read(path)?, path, n_joints, run_lines)
}

/// Parse and check effects text of the vocabulary only (`path` for messages).
pub fn parse(text: &str, path: &Path, n_joints: usize) -> Result<Vec<Effect>, EffectsError> {
    parse_for_run(text, path, n_joints, None)
}

/// Parse and check effects text with `[[extra]]` tables (`path` for messages).
pub fn parse_with_extras(text: &str, path: &Path, n_joints: usize) -> Result<EffectsSpec, EffectsError> {
    parse_spec(text, path, n_joints, None)
}

/// 1-based line of byte `offset` of `text`.
fn line_of(text: &str, offset: usize) -> usize {
    text.as_bytes()[..offset.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// The spans of the `[[effect]]` tables of `text`: per effect, its line
/// and, per parameter, `(key, value as written, line)`.
type EffectSpans = Vec<(usize, Vec<(String, String, usize)>)>;

fn effect_spans(text: &str) -> EffectSpans {
    use toml::de::{DeTable, DeValue};
    let Ok(doc) = DeTable::parse(text) else {
        return Vec::new();
    };
    let Some((_, effects)) = doc.get_ref().iter().find(|(k, _)| k.get_ref() == "effect") else {
        return Vec::new();
    };
    let DeValue::Array(items) = effects.get_ref() else {
        return Vec::new();
    };
    items
        .iter()
        .map(|item| {
            let mut params = Vec::new();
            if let DeValue::Table(t) = item.get_ref() {
                for (k, v) in t.iter() {
                    let raw = text.get(v.span()).unwrap_or_default().to_string();
                    params.push((k.get_ref().to_string(), raw, line_of(text, v.span().start)));
                }
            }
            // The table's span starts at its first key; its header is the
            // last `[[effect]]` line before it.
            let first = line_of(text, item.span().start);
            let header = text
                .lines()
                .take(first)
                .enumerate()
                .filter(|(_, l)| l.trim_start().starts_with("[[effect]]"))
                .map(|(i, _)| i + 1)
                .last()
                .unwrap_or(first);
            (header, params)
        })
        .collect()
}

/// Parameters that are whole numbers (a joint, a link, a number of lines);
/// every other parameter of the vocabulary is a real number.
fn whole_number_key(key: &str) -> Option<&'static str> {
    match key {
        "joint" => Some("a joint number, a whole number from 1"),
        "link" => Some("a link number, a whole number from 0 (the base)"),
        "samples" => Some("a whole number of lines, 0 or more"),
        "thruster" => Some("a thruster number, a whole number from 1"),
        _ => None,
    }
}

/// The error for effects text that does not deserialize: a parameter of
/// the wrong type named with its line, value and the type expected, or
/// the parser's own message (which names the line) when it is something
/// else (an unknown effect or key, a missing parameter, bad syntax).
fn explain(text: &str, path: &Path, e: toml::de::Error) -> EffectsError {
    for (index, (_, params)) in effect_spans(text).iter().enumerate() {
        let id = params
            .iter()
            .find(|(k, _, _)| k == "id")
            .map(|(_, v, _)| v.trim_matches('"').to_string())
            .unwrap_or_else(|| "no id".into());
        for (key, raw, line) in params.iter().filter(|(k, _, _)| k != "id" && k != "spread") {
            if key == "axis" {
                if !matches!(raw.trim(), "\"x\"" | "\"y\"" | "'x'" | "'y'") {
                    return EffectsError::Field {
                        path: path.to_path_buf(),
                        line: *line,
                        index,
                        id,
                        param: format!("`{key}` = {raw}"),
                        expected: "\"x\" or \"y\" (an axis of link 0)".into(),
                    };
                }
                continue;
            }
            let digits = raw.replace('_', "");
            let is_int = !digits.is_empty()
                && digits
                    .trim_start_matches(['+', '-'])
                    .chars()
                    .all(|c| c.is_ascii_digit());
            let is_number = is_int || digits.parse::<f64>().is_ok();
            let expected = match whole_number_key(key) {
                Some(what) if !is_int || raw.starts_with('-') => Some(what.to_string()),
                None if !is_number => Some(format!("a number (the {key} of {id}, in the units of conventions.md)")),
                _ => None,
            };
            if let Some(expected) = expected {
                return EffectsError::Field {
                    path: path.to_path_buf(),
                    line: *line,
                    index,
                    id,
                    param: format!("`{key}` = {raw}"),
                    expected,
                };
            }
        }
    }
    // An unknown parameter: name the line of its key (the parser, reading
    // an `[[effect]]` with its `spread` apart, points at the table).
    if let Some(rest) = e.message().strip_prefix("unknown field `")
        && let Some((key, expected)) = rest.split_once('`')
    {
        for (index, (_, params)) in effect_spans(text).iter().enumerate() {
            if let Some((_, raw, line)) = params.iter().find(|(k, _, _)| k == key) {
                let id = params
                    .iter()
                    .find(|(k, _, _)| k == "id")
                    .map(|(_, v, _)| v.trim_matches('"').to_string())
                    .unwrap_or_else(|| "no id".into());
                return EffectsError::Field {
                    path: path.to_path_buf(),
                    line: *line,
                    index,
                    id: id.clone(),
                    param: format!("`{key}` = {raw}"),
                    expected: {
                        let known = expected.trim_start_matches(',').trim();
                        let known = known.strip_prefix("expected").unwrap_or(known).trim();
                        let known = known.strip_prefix("one of").unwrap_or(known).trim();
                        format!("a parameter of {id} ({known})")
                    },
                };
            }
        }
    }
    EffectsError::Syntax {
        path: path.to_path_buf(),
        message: e.to_string().trim_end().to_string(),
    }
}

/// What identifies an effect for the duplicate check: its id and the
/// joint or link it acts on.
fn identity(e: &Effect) -> String {
    let v = serde_json::to_value(e).unwrap_or_default();
    let mut s = e.id().to_string();
    for k in ["joint", "link", "thruster", "axis"] {
        if let Some(n) = v.get(k) {
            s.push_str(&format!(" of {k} {n}"));
        }
    }
    s
}

/// An effect's `spread` as written, checked against its parameters: a
/// scalar only for an effect with one real parameter, a table naming real
/// parameters only, each σ finite and ≥ 0.
fn check_spread(e: &Effect, spread: Option<SpreadSpec>) -> Result<Spread, String> {
    let names: Vec<&str> = e.real_parameters().iter().map(|(n, _)| *n).collect();
    let list = || names.join(", ");
    let sp: Spread = match spread {
        None => return Ok(Spread::new()),
        Some(SpreadSpec::One(v)) => match names[..] {
            [one] => [(one.to_string(), v)].into_iter().collect(),
            [] => {
                return Err(format!(
                    "`spread` = {v}: {} has no real-valued parameter that could differ between runs",
                    e.id()
                ));
            }
            _ => {
                return Err(format!(
                    "`spread` = {v}: {} has {} parameters ({}); give each varying one its own, e.g. spread = {{ {} = {v} }}",
                    e.id(),
                    names.len(),
                    list(),
                    names[0]
                ));
            }
        },
        Some(SpreadSpec::Each(m)) => m,
    };
    for (k, v) in &sp {
        if !names.contains(&k.as_str()) {
            return Err(format!(
                "`spread` names `{k}`, which is not a real-valued parameter of {} (it has {})",
                e.id(),
                if names.is_empty() { "none".to_string() } else { list() }
            ));
        }
        if !(v.is_finite() && *v >= 0.0) {
            return Err(format!(
                "`spread.{k}` = {v}: expected the 1σ between runs, a finite number ≥ 0"
            ));
        }
    }
    Ok(sp)
}

/// Check an effect against runs of `lines` lines: an `encoder_delay`
/// must be shorter than the part of the run after the command on line 101.
fn check_run_length(e: &Effect, lines: usize) -> Result<(), String> {
    if let Effect::EncoderDelay { samples } = *e {
        let after = lines.saturating_sub(crate::recording::COMMAND_LINE + 1);
        if samples as usize >= after {
            return Err(format!(
                "`samples` = {samples}: a run has {lines} lines, {after} after the command on line 101, so a delay of {samples} lines would leave the encoders without the maneuver; expected fewer than {after}"
            ));
        }
    }
    Ok(())
}

/// [`parse`], and check the effects against runs of `run_lines` lines.
pub fn parse_for_run(
    text: &str,
    path: &Path,
    n_joints: usize,
    run_lines: Option<usize>,
) -> Result<Vec<Effect>, EffectsError> {
    let spec = parse_spec(text, path, n_joints, run_lines)?;
    if let Some(x) = spec.extras.first() {
        return Err(EffectsError::ExtraNotAllowed {
            path: path.to_path_buf(),
            index: 0,
            id: x.id().into(),
        });
    }
    if let Some(i) = spec.spread.iter().position(|s| !s.is_empty()) {
        let spans = effect_spans(text);
        return Err(EffectsError::Invalid {
            path: path.to_path_buf(),
            line: spans.get(i).map(|s| s.0).unwrap_or(0),
            index: i,
            id: spec.effects[i].id().into(),
            message: "`spread` (parameters that differ between runs) is read by `spacearm simulate` only; this reader takes one value per parameter".into(),
        });
    }
    Ok(spec.effects)
}

/// Parse and check effects and extras, against runs of `run_lines` lines.
fn parse_spec(text: &str, path: &Path, n_joints: usize, run_lines: Option<usize>) -> Result<EffectsSpec, EffectsError> {
    let f: EffectsFile = toml::from_str(text).map_err(|e| explain(text, path, e))?;
    let spans = effect_spans(text);
    let line = |i: usize| spans.get(i).map(|s| s.0).unwrap_or(0);
    let mut seen: Vec<String> = Vec::new();
    let mut spreads: Vec<Spread> = Vec::with_capacity(f.effect.len());
    let mut effects: Vec<Effect> = Vec::with_capacity(f.effect.len());
    for (i, entry) in f.effect.into_iter().enumerate() {
        let e = &entry.effect;
        let invalid = |message| EffectsError::Invalid {
            path: path.to_path_buf(),
            line: line(i),
            index: i,
            id: e.id().into(),
            message,
        };
        e.check(n_joints).map_err(invalid)?;
        if let Some(lines) = run_lines {
            check_run_length(e, lines).map_err(invalid)?;
        }
        let who = identity(e);
        if let Some(first) = seen.iter().position(|s| *s == who) {
            return Err(EffectsError::Duplicate {
                path: path.to_path_buf(),
                line: line(i),
                index: i,
                what: who,
                first,
                first_line: line(first),
            });
        }
        seen.push(who);
        spreads.push(check_spread(e, entry.spread).map_err(invalid)?);
        effects.push(entry.effect);
    }
    for (i, x) in f.extra.iter().enumerate() {
        x.check(n_joints).map_err(|message| EffectsError::InvalidExtra {
            path: path.to_path_buf(),
            index: i,
            id: x.id().into(),
            message,
        })?;
    }
    Ok(EffectsSpec {
        effects,
        spread: spreads,
        extras: f.extra,
    })
}
