//! The equations the diagnosis fits, in forms that do not amplify noise.
//!
//! * **Momentum rows** (one per window and rotational coordinate): Lagrange's
//!   equations integrated over a window [a, b],
//!   p(b) − p(a) = ∫ (Q + ∂T/∂q) dt with p = H⁺u̇ and ∂T/∂q from q, θ̇, q̇
//!   only: once-differenced angles and the gyro rate, never q̈. The θ row is
//!   the angular momentum about the system CM.
//! * **Accelerometer rows** (per window, Table frame): the specific force
//!   integrated, minus the IMU point's velocity relative to the CM,
//!   ∫ T₀f dt − [T₀ ⁰ρ̇_IMU] = Δv_cm − g Δt: again once-differenced angles.
//! * **Vision rows** (per line): the system CM from ARToolkit's base pose,
//!   r_cm(t) = r₀ + v₀t + ½gt² + (1/M)∫∫F dt, with r₀, v₀ eliminated per run.
//! * **Attitude rows** (per line): ARToolkit's θ minus the integrated gyro,
//!   θ_vis − ∫θ̇_gyro = const + β t for a gyro bias β.
//!
//! Under the nominal model every row is zero plus noise. Each candidate
//! effect contributes columns, linear in its parameters and exact for the
//! physics of the vocabulary (conventions.md), so the fit is a weighted
//! linear least-squares problem.

pub mod library;
mod lines;
pub mod numeric;
mod samples;
mod windows;

use crate::diagnose::candidates::Candidate;
use crate::math::Vec2;
use crate::model::Model;

/// How the rows are built: the window of the weak form, and how the
/// Coulomb friction's sign is read at low speed. The diagnosis builds the
/// rows in the default form and refits its effects in others, so that an
/// estimate that depends on these choices is seen to.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RowForm {
    /// Lines per window of the momentum and accelerometer rows (~0.2 s; even).
    pub window: usize,
    /// Lines of each ramp of the windows' test function (even: see the quadrature).
    pub ramp: usize,
    /// Half-width (lines) of the local straight-line fit of each encoder
    /// that reads the joint's speed for the friction's sign: a five-point
    /// difference of a quantised encoder is 0 or ±1 count per step at low
    /// speed, a longer fit is not.
    pub sign_half_window: usize,
    /// Speed (rad/s) below which the Coulomb friction's sign is not known:
    /// there the friction is anywhere within ±f (stiction, settling, and a
    /// smoothing width that the conventions leave open), and the row says so
    /// by its `unknown` part instead of by a guessed value (weighed as a
    /// uniform unknown in the fit, profiled out in the adequacy checks).
    pub band: f64,
    /// Use the model's CM velocity for the drag (true), or one straight line
    /// through the camera's CM per run (the approximate form).
    pub model_cm_velocity: bool,
}

impl Default for RowForm {
    fn default() -> Self {
        RowForm {
            window: 20,
            ramp: 4,
            sign_half_window: 6,
            band: 0.06,
            model_cm_velocity: true,
        }
    }
}

/// One window [a, b] of the weak form, with its test function φ: rising
/// linearly over `ramp` lines, flat, then falling; zero at both ends.
/// φ is linear in time on each ramp, so φ' is constant there, and every
/// integral is taken with Simpson's rule on the (irregular) time stamps
/// over even numbers of intervals: the ramps and the flat part each span
/// an even count, so the kinks of φ fall on nodes.
#[derive(Debug, Clone, Copy)]
pub struct Window<'a> {
    t: &'a [f64],
    a: usize,
    b: usize,
    up: usize,
    down: usize,
    t_up: f64,
    t_down: f64,
}

impl<'a> Window<'a> {
    /// The window of lines a..=b of stamps `t` (b − a and `ramp` even).
    pub fn new(t: &'a [f64], a: usize, b: usize, ramp: usize) -> Window<'a> {
        let (up, down) = (a + ramp, b - ramp);
        Window {
            t,
            a,
            b,
            up,
            down,
            t_up: t[up] - t[a],
            t_down: t[b] - t[down],
        }
    }

    /// The window's first line, a.
    pub fn first(&self) -> usize {
        self.a
    }

    /// The window's last line, b.
    pub fn last(&self) -> usize {
        self.b
    }

    /// φ at line i.
    pub fn phi(&self, i: usize) -> f64 {
        if i <= self.up {
            (self.t[i] - self.t[self.a]) / self.t_up
        } else if i >= self.down {
            (self.t[self.b] - self.t[i]) / self.t_down
        } else {
            1.0
        }
    }

    fn simpson(&self, i0: usize, i1: usize, f: &dyn Fn(usize) -> f64) -> f64 {
        let t = self.t;
        let mut acc = 0.0;
        let mut i = i0;
        while i + 2 <= i1 {
            let (h0, h1) = (t[i + 1] - t[i], t[i + 2] - t[i + 1]);
            let (f0, f1, f2) = (f(i), f(i + 1), f(i + 2));
            acc += (h0 + h1) / 6.0 * ((2.0 - h1 / h0) * f0 + (h0 + h1).powi(2) / (h0 * h1) * f1 + (2.0 - h0 / h1) * f2);
            i += 2;
        }
        acc
    }

    /// ∫φ' g dt.
    pub fn dphi_int(&self, g: &dyn Fn(usize) -> f64) -> f64 {
        self.simpson(self.a, self.up, g) / self.t_up - self.simpson(self.down, self.b, g) / self.t_down
    }

    /// ∫|φ'| g dt.
    pub fn abs_dphi_int(&self, g: &dyn Fn(usize) -> f64) -> f64 {
        self.simpson(self.a, self.up, g) / self.t_up + self.simpson(self.down, self.b, g) / self.t_down
    }

    /// ∫φ g dt.
    pub fn phi_int(&self, g: &dyn Fn(usize) -> f64) -> f64 {
        self.simpson(self.a, self.b, &|i| self.phi(i) * g(i))
    }
}

/// A step longer than this many times the median makes a window unusable.
pub const STALL_FACTOR: f64 = 2.5;

/// The row groups, each with its own noise level.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub enum Group {
    /// Momentum of rotational coordinate m (0 = θ, k = q_k of the free joints).
    Momentum(usize),
    /// Accelerometer-integrated CM velocity, Table x (0) or y (1).
    Accel(usize),
    /// CM position from vision, Table x or y.
    Vision(usize),
    /// Vision attitude minus integrated gyro.
    Attitude,
}

impl Group {
    /// Readable name.
    pub fn name(&self, free: &[usize]) -> String {
        match *self {
            Group::Momentum(0) => "angular momentum about the CM".into(),
            Group::Momentum(m) => format!("joint {} momentum", free.get(m - 1).copied().unwrap_or(m)),
            Group::Accel(c) => format!("accelerometer CM velocity {}", ["x", "y"][c]),
            Group::Vision(c) => format!("vision CM position {}", ["x", "y"][c]),
            Group::Attitude => "vision attitude − integrated gyro".into(),
        }
    }

    /// Unit of the rows.
    pub fn unit(&self) -> &'static str {
        match self {
            Group::Momentum(_) => "kg m²/s",
            Group::Accel(_) => "m/s",
            Group::Vision(_) => "m",
            Group::Attitude => "rad",
        }
    }
}

/// One row: its group, time span, measurement and one value per candidate column.
#[derive(Debug, Clone)]
pub struct Row {
    /// Group.
    pub group: Group,
    /// Start and end time (s from line 101).
    pub t: (f64, f64),
    /// Measurement (nominal model: zero plus noise).
    pub y: f64,
    /// Signature: one entry per column of the candidate list.
    pub x: Vec<f64>,
    /// Size of the terms whose balance `y` is (same unit), for a relative
    /// noise floor on recordings without sensor noise; zero when the row has
    /// no such scale.
    pub scale: f64,
    /// The row's window holds an imputed current (a momentum row only).
    pub imputed: bool,
    /// Variance the row has beyond its group's noise, known in advance: a
    /// censored (clipped) current's torque, uniform within its interval.
    pub extra_var: f64,
    /// Parts of the row known only to within ±β_col·w: the Coulomb friction
    /// inside the low-speed band, (column, w); see
    /// [`crate::diagnose::select::row_unknown_bound`].
    pub unknown: Vec<(usize, f64)>,
}

/// All rows of one run.
#[derive(Debug, Clone)]
pub struct RunRows {
    /// Run name.
    pub run: String,
    /// Rows.
    pub rows: Vec<Row>,
}

/// The signals of one run that the rows need, in SI, free joints only.
#[derive(Debug, Clone)]
pub struct RunSignals {
    /// Run name.
    pub name: String,
    /// 0-based index of the alignment line (the recording's `align`).
    pub align: usize,
    /// Time from line 101 (s).
    pub t: Vec<f64>,
    /// Free-joint angles.
    pub q: Vec<Vec<f64>>,
    /// Free-joint rates (exact five-point differences).
    pub qd: Vec<Vec<f64>>,
    /// Gyro rate θ̇.
    pub gyro: Vec<f64>,
    /// Free-joint currents (A).
    pub current: Vec<Vec<f64>>,
    /// Thrust (N).
    pub thrust: Vec<f64>,
    /// Accelerometer, link 0 frame (m/s²).
    pub accel: [Vec<f64>; 2],
    /// ARToolkit base origin (Table frame) and unwrapped attitude; NaN in dropouts.
    pub base: [Vec<f64>; 3],
    /// Per free joint, the lines whose current reading was imputed (a
    /// clipped reading replaced by the drive's saturated current): the
    /// torque there is a model's guess, not a measurement.
    pub imputed: Vec<Vec<bool>>,
    /// Per free joint and line, the half-width (A) of the interval a
    /// censored current reading is known to lie in (0: a measurement);
    /// `current` holds the interval's middle there.
    pub censor: Vec<Vec<f64>>,
    /// The system CM's velocity (Table frame) per line as the model with
    /// the current estimates of the external forces implies it
    /// ([`crate::momentum::cm_velocity`]); `None`: a straight line through
    /// the camera's CM.
    pub v_cm: Option<Vec<Vec2>>,
}

/// Build the rows of one run for the candidate list.
pub fn build(model: &Model, thrusters: &[u32], s: &RunSignals, cands: &[Candidate], form: &RowForm) -> RunRows {
    assemble(model, thrusters, s, cands, form, true)
}

/// The rows of one run without any candidate's column: the same rows, in
/// the same order, with the same measurements `y` as [`build`] (a row's
/// measurement does not depend on the candidates), but `x` empty and
/// `scale` zero for the momentum rows. The numerical columns difference
/// these (rows::numeric), so nothing is computed only to be thrown away.
pub fn measurements(model: &Model, thrusters: &[u32], s: &RunSignals, form: &RowForm) -> RunRows {
    assemble(model, thrusters, s, &[], form, false)
}

fn assemble(
    model: &Model,
    thrusters: &[u32],
    s: &RunSignals,
    cands: &[Candidate],
    form: &RowForm,
    columns: bool,
) -> RunRows {
    let smp = samples::Samples::new(model, thrusters, s, form, columns);
    let frame = windows::Frame::new(model, s, cands, form, &smp, columns);
    let mut rows = Vec::new();
    windows::window_rows(&frame, &mut rows);
    lines::line_rows(&frame, &mut rows);
    lines::project_nuisance(&mut rows);
    RunRows {
        run: s.name.clone(),
        rows,
    }
}

/// The slope of a local straight line through `v` at each line (±`half`
/// lines, unweighted, on the actual time stamps): a joint's speed read well
/// below one encoder count per line. NaN where fewer than three finite
/// values are near.
pub fn local_slope(t: &[f64], v: &[f64], half: usize) -> Vec<f64> {
    let n = v.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(half), (i + half + 1).min(n));
            let pts: Vec<(f64, f64)> = (a..b).filter(|&k| v[k].is_finite()).map(|k| (t[k], v[k])).collect();
            if pts.len() < 3 {
                return f64::NAN;
            }
            let m = pts.len() as f64;
            let mt = pts.iter().map(|p| p.0).sum::<f64>() / m;
            let mv = pts.iter().map(|p| p.1).sum::<f64>() / m;
            let stt: f64 = pts.iter().map(|p| (p.0 - mt).powi(2)).sum();
            if stt <= 0.0 {
                return f64::NAN;
            }
            pts.iter().map(|p| (p.0 - mt) * (p.1 - mv)).sum::<f64>() / stt
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagnose::candidates::{Kind, linear_candidates};

    /// The rows of the first bundled thruster run (drives, thruster 3,
    /// camera, IMU: every group), with the whole vocabulary's columns.
    fn thruster_rows() -> (Model, Vec<u32>, RunSignals, Vec<Candidate>) {
        let dir = crate::bundled::path("data/thruster");
        let params = crate::bundled::path("params/abv.toml");
        let folder = crate::diagnose::read_folder(&dir, &Default::default(), &params, true).expect("data/thruster");
        let (rec, model) = folder.runs.into_iter().next().expect("a run");
        let thrusters = folder.experiment.thrusters.clone();
        let s = crate::diagnose::signals(&model, &rec, 0, None);
        let p = &folder.params.file.links;
        let inertia: Vec<f64> = p.iter().map(|l| l.inertia).collect();
        let mass: Vec<f64> = p.iter().map(|l| l.mass).collect();
        let cands = linear_candidates(&model, &inertia, &mass, true);
        (model, thrusters, s, cands)
    }

    /// A row's measurement is the nominal model's balance, whatever effects
    /// are fitted to it: the rows without columns (what the numerical
    /// columns difference) are the full rows' groups, spans and y, bit for
    /// bit, in the same order.
    #[test]
    fn the_measurements_are_the_full_rows_without_columns() {
        let (model, thrusters, s, cands) = thruster_rows();
        let form = RowForm::default();
        let full = build(&model, &thrusters, &s, &cands, &form);
        let bare = measurements(&model, &thrusters, &s, &form);
        assert!(full.rows.len() > 100, "{} rows", full.rows.len());
        assert_eq!(full.rows.len(), bare.rows.len());
        for (a, b) in full.rows.iter().zip(&bare.rows) {
            assert_eq!(
                (a.group, a.t.0.to_bits(), a.t.1.to_bits()),
                (b.group, b.t.0.to_bits(), b.t.1.to_bits())
            );
            assert_eq!(a.y.to_bits(), b.y.to_bits(), "{:?} at {:?}", a.group, a.t);
            assert!(b.x.is_empty());
        }
        let groups: std::collections::BTreeSet<Group> = full.rows.iter().map(|r| r.group).collect();
        for g in [
            Group::Momentum(0),
            Group::Momentum(2),
            Group::Accel(1),
            Group::Vision(0),
            Group::Attitude,
        ] {
            assert!(groups.contains(&g), "no {g:?} rows");
        }
    }

    /// The momentum rows are Lagrange's equations in weak form, linear in
    /// the drive's torque k_τ i: a current read high by (1 + ε) adds
    /// ε k_τ ∫φ i to the joint's known generalized force, so that joint's
    /// rows move by exactly −ε k_τ times the torque-constant column, and no
    /// other row moves.
    #[test]
    fn a_scaled_current_moves_the_joint_rows_along_the_torque_constant_column() {
        let (model, thrusters, s, cands) = thruster_rows();
        let form = RowForm::default();
        let full = build(&model, &thrusters, &s, &cands, &form);
        let eps = 0.05;
        let mut s2 = s.clone();
        for v in s2.current[0].iter_mut() {
            *v *= 1.0 + eps;
        }
        let scaled = measurements(&model, &thrusters, &s2, &form);
        let ci = cands
            .iter()
            .position(|c| c.kind == Kind::TorqueConstant(0))
            .expect("k_τ1 candidate");
        let col: usize = cands[..ci].iter().map(|c| c.columns()).sum();
        let kt = model.drives()[0].torque_constant;
        let mut moved = 0;
        for (a, b) in full.rows.iter().zip(&scaled.rows) {
            let expect = if a.group == Group::Momentum(1) {
                -eps * kt * a.x[col]
            } else {
                0.0
            };
            let tol = 1e-9 * (a.y.abs() + expect.abs() + a.scale) + 1e-15;
            assert!(
                (b.y - a.y - expect).abs() <= tol,
                "{:?} at {:?}: Δy {} expected {}",
                a.group,
                a.t,
                b.y - a.y,
                expect
            );
            moved += usize::from(expect != 0.0);
        }
        assert!(moved >= 10, "only {moved} joint-1 rows read the current");
    }
}
