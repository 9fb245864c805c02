//! From the lines of a file to a run: the time base (`[time]` of the
//! column map) and the alignment line (`[align]`).
//!
//! In order:
//!
//! 1. **Leading lines without a stamp** (`no_stamp`): dropped, with a note.
//!    A file with no stamped line cannot be used.
//! 2. **Repeated stamps** (`repeated`): an error by default. With
//!    `held_pose`, a line repeating the previous line's stamp carries the
//!    pose of the line before: its base x, y and θ read as a dropout (NaN).
//!    The lines from one distinct stamp up to the next are then spread
//!    evenly in time between the two stamps (`t_a + k (t_b − t_a) / m` for
//!    the k-th of the m lines of the group), and the lines after the last
//!    distinct stamp by the run's median stamp step. Why evenly: on SPOT's
//!    logs the servo angles move half as far on a repeated-stamp line as on
//!    the others (the two lines share one stamp interval), and q̈ is 35–40 %
//!    smoother than on a uniform line clock. A stamp earlier than the one
//!    before is an error.
//! 3. **Gaps** (`[limits]`, `on_gap`): a step beyond the rule is an error
//!    naming the line, or with `truncate` the run ends before it (a note
//!    says so) if at least [`MIN_LINES_AFTER_ALIGN_WHEN_CUT`] lines from
//!    the alignment line on are left.
//! 4. **Alignment** (`[align]`): a line, a time, or the arm's power-on; with
//!    `power_on` the joint angles and rates before it are NaN (the servos
//!    were off and reported 0, not a measurement).

use std::path::Path;

use super::super::Recording;
use super::super::columns::{AlignRule, ColumnMap, MIN_LINES_AFTER_ALIGN_WHEN_CUT, OnGap, Quantity, Repeated};
use super::{RawRun, RecordingError, significant};

/// Fewest lines of a log whose arm never powers on for it to be read as a
/// thrusters-only log (one minute of SPOT's 20 Hz lines).
pub const MIN_LINES_UNPOWERED: usize = 1200;

/// Make the time base of `raw` and align it, as `map` says.
pub(in crate::recording) fn finish(raw: RawRun, path: &Path, map: &ColumnMap) -> Result<Recording, RecordingError> {
    let RawRun {
        mut rec,
        mut line_no,
        raw_t,
    } = raw;
    let policy = map.time_policy();
    let err_path = || path.to_path_buf();

    // 1. Leading lines without a stamp.
    if let Some(marker) = policy.no_stamp {
        let first = raw_t.iter().position(|&t| t != marker);
        match first {
            None => {
                return Err(RecordingError::NoStamps {
                    path: err_path(),
                    lines: rec.len(),
                    marker: significant(marker),
                });
            }
            Some(0) => {}
            Some(k) => {
                rec.notes.push(format!(
                    "lines {}–{} carry no time stamp (time = {}) and are dropped",
                    line_no[0],
                    line_no[k - 1],
                    significant(marker)
                ));
                rec.retain_range(k..rec.len());
                line_no.drain(..k);
            }
        }
    }

    // 2. Repeated stamps, order, and the held pose.
    let n = rec.len();
    let mut starts: Vec<usize> = Vec::with_capacity(n);
    if n > 0 {
        starts.push(0);
    }
    let mut held = 0;
    for i in 1..n {
        let (prev, t) = (rec.t[i - 1], rec.t[i]);
        if t < prev {
            // The stamp before jumped ahead (the line after it follows the
            // one before it): that stamp is the wrong one.
            if i >= 2 && t > rec.t[i - 2] {
                return Err(RecordingError::TimeJumpsAhead {
                    path: err_path(),
                    line: line_no[i - 1],
                    value: prev,
                    previous: rec.t[i - 2],
                    next: t,
                    next_line: line_no[i],
                });
            }
            return Err(RecordingError::TimeNotIncreasing {
                path: err_path(),
                line: line_no[i],
                previous: prev,
                value: t,
            });
        }
        if t == prev {
            if policy.repeated == Repeated::Error {
                return Err(RecordingError::DuplicateTime {
                    path: err_path(),
                    line: line_no[i],
                    value: t,
                });
            }
            rec.base_x[i] = f64::NAN;
            rec.base_y[i] = f64::NAN;
            rec.theta[i] = f64::NAN;
            held += 1;
        } else {
            starts.push(i);
        }
    }
    if held > 0 {
        if starts.len() < 3 {
            return Err(RecordingError::TooFewStamps {
                path: err_path(),
                stamps: starts.len(),
                lines: n,
                first: line_no[0],
            });
        }
        spread(&mut rec.t, &starts);
        rec.notes.push(format!(
            "{held} of {n} lines repeat the previous line's time stamp: their pose (base x, y, θ) is read as a dropout, and the lines between two distinct stamps are spread evenly in time"
        ));
    }

    // 3 and 4: gaps and alignment; with `truncate` the cut comes first, so
    // that the alignment is looked for in what is kept.
    let gap = |rec: &Recording, line_no: &[usize]| {
        map.step_limits().check(&rec.t).map(|v| {
            let step = v.value - v.previous;
            (
                v.index,
                RecordingError::TimeGap {
                    path: err_path(),
                    line: line_no[v.index],
                    previous_line: line_no[v.index - 1],
                    previous: v.previous,
                    value: v.value,
                    step,
                    ratio: step / v.median,
                    median: v.median,
                    rule: map.step_limits().describe(),
                },
            )
        })
    };
    if policy.on_gap == OnGap::Truncate
        && let Some((k, e)) = gap(&rec, &line_no)
    {
        let (cut_line, step) = (line_no[k], rec.t[k] - rec.t[k - 1]);
        rec.retain_range(0..k);
        line_no.truncate(k);
        match align(&mut rec, &line_no, map, path) {
            Ok(()) if rec.len() - rec.align >= MIN_LINES_AFTER_ALIGN_WHEN_CUT => {
                rec.notes.push(format!(
                    "the run is cut before line {cut_line}, where the time stamps jump by {step:.3} s ([time] on_gap = \"truncate\")"
                ));
                rec.line_no = line_no;
                return Ok(rec);
            }
            // Too little is left before the gap: the gap is the reason.
            _ => return Err(e),
        }
    }
    align(&mut rec, &line_no, map, path)?;
    if let Some((_, e)) = gap(&rec, &line_no) {
        return Err(e);
    }
    rec.line_no = line_no;
    Ok(rec)
}

/// Spread the lines of each group of equal stamps (`starts`: the first line
/// of each group) evenly up to the next group's stamp; the last group by
/// the median step between distinct stamps.
fn spread(t: &mut [f64], starts: &[usize]) {
    let mut steps: Vec<f64> = starts.windows(2).map(|w| t[w[1]] - t[w[0]]).collect();
    let median = crate::stats::robust::upper_median_in_place(&mut steps);
    let n = t.len();
    for (g, &a) in starts.iter().enumerate() {
        let b = starts.get(g + 1).copied().unwrap_or(n);
        let ta = t[a];
        let tb = if b < n { t[b] } else { ta + median };
        let m = (b - a) as f64;
        for (k, x) in t[a + 1..b].iter_mut().enumerate() {
            *x = ta + (k + 1) as f64 * (tb - ta) / m;
        }
    }
}

/// Find the alignment line of `rec` by the map's rule, set
/// [`Recording::align`] and, for the power-on event, blank the joints before
/// it.
fn align(rec: &mut Recording, line_no: &[usize], map: &ColumnMap, path: &Path) -> Result<(), RecordingError> {
    let rule = map.align_rule();
    let n = rec.len();
    let too_short = |needed: usize, why: String| RecordingError::TooShort {
        path: path.to_path_buf(),
        lines: n,
        needed,
        why,
    };
    let index = match rule {
        AlignRule::Line(k) => {
            if n <= k {
                let dropped = if line_no.first().is_some_and(|&l| l > map.header_lines() + 1) {
                    ", counted from the first line kept"
                } else {
                    ""
                };
                return Err(too_short(
                    k + 1,
                    format!("the run is aligned on line {}{dropped}, t = 0 after realignment", k + 1),
                ));
            }
            k
        }
        AlignRule::Time(t0) => rec
            .t
            .iter()
            .position(|&t| t >= t0)
            .ok_or_else(|| RecordingError::NoAlignment {
                path: path.to_path_buf(),
                what: format!(
                    "no line at or after t = {t0} s (the run ends at t = {} s)",
                    rec.t.last().map_or("?".into(), |t| significant(*t))
                ),
                rule: rule.describe(),
            })?,
        AlignRule::PowerOn => {
            let zero: Vec<f64> = (1..=map.joints())
                .map(|j| {
                    map.column(Quantity::JointAngle, Some(j))
                        .map_or(0.0, |c| c.conversion().to_si(0.0))
                })
                .collect();
            let on = (0..n).position(|i| rec.q.iter().zip(&zero).any(|(q, z)| q[i] != *z));
            if on.is_none() && n >= MIN_LINES_UNPOWERED {
                // A thrusters-only log (issue 18): the arm stays unpowered,
                // so it is rigid; its angles read 0, not its pose.
                rec.notes.push(format!(
                    "the arm never powers on (the joint angles read exactly 0 on all {n} lines kept): aligned on the first stamp (line {}, t = {} s); the arm is taken as rigid, at the pose its zero readings give, so the system CM sits at a constant but unknown offset from that pose's in link 0",
                    line_no[0],
                    significant(rec.t[0])
                ));
                rec.align = 0;
                return Ok(());
            }
            let what = match on {
                None => Some(format!(
                    "the arm never powers on: the joint angles are exactly 0 on all {n} lines kept, too few for a thrusters-only log ({MIN_LINES_UNPOWERED} lines)"
                )),
                Some(0) => Some(format!(
                    "the arm is on from the first line kept (line {}): the joint angles never read exactly 0, so the power-on is not in the run",
                    line_no.first().copied().unwrap_or(0)
                )),
                Some(_) => None,
            };
            if let Some(what) = what {
                return Err(RecordingError::NoAlignment {
                    path: path.to_path_buf(),
                    what,
                    rule: rule.describe(),
                });
            }
            let k = on.expect("found");
            for v in rec.q.iter_mut().chain(rec.q_rate_reported.iter_mut()) {
                v[..k].fill(f64::NAN);
            }
            rec.notes.push(format!(
                "aligned on line {} (t = {} s), where the arm powers on; the joint angles and rates of the {k} lines before it are not measurements and read as NaN",
                line_no[k],
                significant(rec.t[k])
            ));
            k
        }
    };
    if rule != AlignRule::PowerOn && !matches!(rule, AlignRule::Line(_)) {
        rec.notes.push(format!(
            "aligned on line {} (t = {} s)",
            line_no[index],
            significant(rec.t[index])
        ));
    }
    rec.align = index;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_are_spread_evenly_to_the_next_stamp_and_the_last_by_the_median() {
        // stamps 0, 0, 1, 2, 2, 2, 3, 3 → groups at 0, 2, 3, 6
        let mut t = vec![0.0, 0.0, 1.0, 2.0, 2.0, 2.0, 3.0, 3.0];
        spread(&mut t, &[0, 2, 3, 6]);
        let want = [0.0, 0.5, 1.0, 2.0, 2.0 + 1.0 / 3.0, 2.0 + 2.0 / 3.0, 3.0, 3.5];
        for (a, b) in t.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{t:?}");
        }
    }
}
