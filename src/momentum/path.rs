//! A run's signals for the audit ([`BasePath`]): the free joints, the camera's
//! pose, the free-floating lines, and the span with the arm's motion.

use crate::math::Vec2;
use crate::model::{MAX_JOINTS, Model, Workspace};
use serde::Serialize;

/// A run's signals for the audit: free joints, camera pose and the lines
/// that are free-floating.
#[derive(Debug, Clone)]
pub struct BasePath {
    /// Run name.
    pub name: String,
    /// Time stamps (s); only the drift depends on them.
    pub t: Vec<f64>,
    /// Free-joint angles (rad); NaN where unknown.
    pub q: Vec<Vec<f64>>,
    /// Camera pose: base origin x, y (Table frame, m) and unwrapped θ (rad); NaN in a dropout.
    pub pose: [Vec<f64>; 3],
    /// Thrust (N) of the configured thrusters, per line.
    pub thrust: Vec<f64>,
    /// Lines with no commanded input other than the configured thrusters.
    pub free: Vec<bool>,
}

/// The audited span of a run, and where its joints move.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Span {
    /// First line.
    pub start: usize,
    /// One past the last line.
    pub end: usize,
    /// First line of the arm's motion.
    pub motion_start: usize,
    /// One past the last line of the arm's motion.
    pub motion_end: usize,
}

/// The smallest non-zero step of a series (an encoder's resolution).
/// A step counts above 1e-9 rad; 1e-3 rad when there is none.
fn resolution(v: &[f64]) -> f64 {
    crate::stats::robust::smallest_step(v, false, |d, _| d.is_finite() && d > 1e-9)
        .0
        .unwrap_or(1e-3)
}

/// The free-floating span with the most arm motion, and the lines of the
/// motion within it. Lines whose joints are unknown (NaN) just before the
/// first known reading are joined to the span with the joints held at that
/// reading: an arm that is not powered yet does not move.
pub fn find_span(p: &BasePath) -> Option<Span> {
    let n = p.t.len();
    let joints_known = |i: usize| p.q.iter().all(|q| q[i].is_finite());
    // Candidate spans: maximal runs of free lines.
    let mut best: Option<(f64, Span)> = None;
    let mut i = 0;
    while i < n {
        if !p.free[i] {
            i += 1;
            continue;
        }
        let a = i;
        while i < n && p.free[i] {
            i += 1;
        }
        let b = i;
        let Some(first) = (a..b).find(|&k| joints_known(k)) else {
            continue;
        };
        let last = (a..b).rev().find(|&k| joints_known(k)).unwrap_or(first);
        // Motion: where any joint departs from its first or last value by
        // more than three encoder steps.
        let mut m0 = None;
        let mut m1 = None;
        for (j, q) in p.q.iter().enumerate() {
            let lsb = resolution(&q[first..=last]);
            let tol = 3.0 * lsb;
            let _ = j;
            if let Some(k) = (first..=last).find(|&k| q[k].is_finite() && (q[k] - q[first]).abs() > tol) {
                m0 = Some(m0.map_or(k, |m: usize| m.min(k)));
            }
            if let Some(k) = (first..=last)
                .rev()
                .find(|&k| q[k].is_finite() && (q[k] - q[last]).abs() > tol)
            {
                m1 = Some(m1.map_or(k + 1, |m: usize| m.max(k + 1)));
            }
        }
        let (Some(m0), Some(m1)) = (m0, m1) else {
            if best.is_none() {
                best = Some((
                    0.0,
                    Span {
                        start: a,
                        end: b,
                        motion_start: first,
                        motion_end: first,
                    },
                ));
            }
            continue;
        };
        let travel: f64 =
            p.q.iter()
                .map(|q| {
                    (first + 1..=last)
                        .filter(|&k| q[k].is_finite() && q[k - 1].is_finite())
                        .map(|k| (q[k] - q[k - 1]).abs())
                        .sum::<f64>()
                })
                .sum();
        let s = Span {
            start: a,
            end: b,
            motion_start: m0.saturating_sub(1).max(a),
            motion_end: m1.min(b),
        };
        if best.as_ref().is_none_or(|(t, _)| travel > *t) {
            best = Some((travel, s));
        }
    }
    best.map(|(_, s)| s)
}

/// A span's signals for an audit: the held joint angles, the times, the
/// camera's pose (x, y, θ) and the thrust, each from the span's start to
/// its end.
pub(crate) struct SpanData {
    pub(crate) q: Vec<Vec<f64>>,
    pub(crate) t: Vec<f64>,
    pub(crate) pose: [Vec<f64>; 3],
    pub(crate) thrust: Vec<f64>,
}

impl SpanData {
    /// The signals of `p` over `span`.
    pub(crate) fn of(p: &BasePath, span: &Span) -> SpanData {
        SpanData {
            q: held_joints(p, span),
            t: p.t[span.start..span.end].to_vec(),
            pose: [0, 1, 2].map(|c| p.pose[c][span.start..span.end].to_vec()),
            thrust: p.thrust[span.start..span.end].to_vec(),
        }
    }

    /// Whether every joint angle of `q` is known.
    pub(crate) fn joints_known_in(q: &[Vec<f64>]) -> bool {
        !q.iter().any(|v| v.iter().any(|x| !x.is_finite()))
    }
}

/// Joint angles with unknown lines before the first known one held at it.
pub(crate) fn held_joints(p: &BasePath, span: &Span) -> Vec<Vec<f64>> {
    p.q.iter()
        .map(|q| {
            let mut v = q[span.start..span.end].to_vec();
            if let Some(f) = v.iter().position(|x| x.is_finite()) {
                let first = v[f];
                for x in v.iter_mut().take(f) {
                    *x = first;
                }
                // Interior gaps: hold the previous value.
                for k in 1..v.len() {
                    if !v[k].is_finite() {
                        v[k] = v[k - 1];
                    }
                }
            }
            v
        })
        .collect()
}

/// The base origin relative to the system CM, link 0 components, at each
/// line of the span.
pub(crate) fn origin_offsets(model: &Model, q: &[Vec<f64>]) -> Vec<Vec2> {
    let n = q.len();
    let len = q.first().map(|v| v.len()).unwrap_or(0);
    let mut ws = Workspace::new();
    let mut qq = [0.0; MAX_JOINTS];
    let origin = model.base_origin();
    (0..len)
        .map(|i| {
            for k in 0..n {
                qq[k] = q[k][i];
            }
            ws.set_configuration(model, &qq[..n]);
            ws.position(model, &origin)
        })
        .collect()
}

impl BasePath {
    /// The audit's signals of a recording: its free joints, the camera
    /// pose, and its thrust. With `thrusters` configured the thrust is a
    /// known input the propagation includes; without, a line that records
    /// thrust is not free-floating.
    pub fn from_recording(model: &Model, rec: &crate::recording::Recording, thrusters: bool) -> BasePath {
        let free_joints = model.free_joints();
        let thrust: Vec<f64> = rec
            .thrust
            .iter()
            .map(|f| if f.is_finite() { *f } else { 0.0 })
            .collect();
        BasePath {
            name: rec.name.clone(),
            t: rec.t.clone(),
            q: free_joints.iter().map(|&j| rec.q[j - 1].clone()).collect(),
            pose: [
                rec.base_x.clone(),
                rec.base_y.clone(),
                crate::math::unwrap_angles(&rec.theta),
            ],
            // A commanded base wrench (SPOT's thrusters) is an input the
            // propagation does not know: those lines are not free-floating.
            free: thrust
                .iter()
                .enumerate()
                .map(|(i, f)| {
                    (thrusters || *f == 0.0)
                        && rec.wrench.as_ref().is_none_or(|w| {
                            [&w.fx, &w.fy, &w.tz]
                                .iter()
                                .all(|c| c.get(i).is_none_or(|x| *x == 0.0 || !x.is_finite()))
                        })
                })
                .collect(),
            thrust: if thrusters { thrust } else { vec![0.0; rec.len()] },
        }
    }
}
