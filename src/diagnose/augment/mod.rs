//! The augmented model: the nominal vehicle with the effects found, applied
//! where their physics acts: in the parameters (inertias, torque constants,
//! the IMU's position), in the sensor readings (encoder delay undone, gyro
//! bias removed, clipped currents restored) and as extra generalized forces
//! (joint friction, puck drag, table tilt). Then the chapter-4 analysis and
//! the alternate analysis run with it, so the fit can be compared before and
//! after on runs the parameters were not fitted on.

pub mod locate;

use crate::analysis::{AnalysisOptions, analyze_run, analyze_run_with, run_model};
use crate::diagnose::Clip;
use crate::effects::Effect;
use crate::integrate::{IntegrateOptions, Prepared, TorqueLaw, Trajectory, integrate_run_with, prepare};
use crate::math::{Vec2, rotate};
use crate::model::{GenForce, Model, Workspace};
use crate::ode::{IntegrationError, Tolerances};
use crate::params::Params;
use crate::recording::{Experiment, Recording};
use serde::Serialize;

/// The effects as corrections.
#[derive(Debug, Clone)]
pub struct Augmented {
    /// Parameters with the true inertias, torque constants and IMU position.
    pub params: Params,
    /// Encoder delay to undo (lines).
    pub delay: usize,
    /// Gyro bias to remove (rad/s; the readings are θ̇ − β).
    pub gyro_bias: f64,
    /// Clipped current readings to restore.
    pub clip: Option<Clip>,
    /// Viscous friction per original joint (1-based), N m s/rad.
    pub viscous: Vec<(usize, f64)>,
    /// Coulomb friction per original joint, N m.
    pub coulomb: Vec<(usize, f64)>,
    /// Puck drag (N s/m).
    pub drag: f64,
    /// Table tilt (m/s², Table frame).
    pub tilt: Vec2,
    /// Encoder zero errors to undo (`joint_offset`: original joint, rad; the
    /// true angle is the reading plus it).
    pub joint_offset: Vec<(usize, f64)>,
    /// Delivered / recorded thrust (`thrust_scale`; 1 nominal).
    pub thrust_scale: f64,
    /// Base friction on the table (`base_friction`): (c N s/m on the CM
    /// velocity, c_rot N m s/rad on θ̇).
    pub base_friction: (f64, f64),
    /// Effects of the vocabulary this model cannot represent (the
    /// thrusters' own effects, a table slope that varies over the table, a
    /// tracked point off the CM: none is a candidate of the full diagnosis),
    /// kept so that a caller can say they were left out.
    pub not_modelled: Vec<Effect>,
}

impl Augmented {
    /// Turn effects into corrections of `params`.
    pub fn new(params: &Params, effects: &[Effect]) -> Augmented {
        let mut p = params.clone();
        let mut a = Augmented {
            params: p.clone(),
            delay: 0,
            gyro_bias: 0.0,
            clip: None,
            viscous: vec![],
            coulomb: vec![],
            drag: 0.0,
            tilt: Vec2::zeros(),
            joint_offset: vec![],
            thrust_scale: 1.0,
            base_friction: (0.0, 0.0),
            not_modelled: vec![],
        };
        for e in effects {
            match *e {
                Effect::JointViscous { joint, b } => a.viscous.push((joint, b)),
                Effect::JointCoulomb { joint, f } => a.coulomb.push((joint, f)),
                Effect::PuckDrag { c } => a.drag += c,
                Effect::TableTilt { gx, gy } => a.tilt += Vec2::new(gx, gy),
                Effect::TorqueConstant { joint, k_tau } => p.file.joints[joint - 1].torque_constant = k_tau,
                Effect::CurrentClip { i_max } => {
                    a.clip = Some(Clip {
                        i_max,
                        threshold: i_max,
                    })
                }
                Effect::ImuOffset { x, y } => p.file.imu.at = [x, y],
                Effect::GyroBias { bias } => a.gyro_bias += bias.to_radians(),
                Effect::InertiaError { link, inertia } => p.file.links[link].inertia = inertia,
                Effect::EncoderDelay { samples } => a.delay = samples as usize,
                Effect::MassError { link, mass } => p.file.links[link].mass = mass,
                Effect::JointOffset { joint, angle } => a.joint_offset.push((joint, angle)),
                Effect::ThrustScale { k } => a.thrust_scale = k,
                Effect::JointPosition { joint, x, y } => p.file.links[joint - 1].next = [x, y],
                Effect::BaseFriction { c, c_rot } => {
                    a.base_friction.0 += c;
                    a.base_friction.1 += c_rot;
                }
                // A slope with no gradient is a tilt.
                Effect::TableSlope {
                    gx,
                    gy,
                    gxx: 0.0,
                    gxy: 0.0,
                    gyx: 0.0,
                    gyy: 0.0,
                } => a.tilt += Vec2::new(gx, gy),
                Effect::TableSlope { .. }
                | Effect::ThrusterScale { .. }
                | Effect::ThrustAxisScale { .. }
                | Effect::ThrustValveDecay { .. }
                | Effect::TrackedPoint { .. } => a.not_modelled.push(*e),
            }
        }
        a.params = p;
        a
    }

    /// The recording with the sensor effects undone.
    pub fn recording(&self, model: &Model, rec: &Recording) -> Recording {
        let len = rec.len().saturating_sub(self.delay);
        let mut r = rec.clone();
        let cut = |v: &mut Vec<f64>| v.truncate(len);
        for v in [
            &mut r.t,
            &mut r.base_x,
            &mut r.base_y,
            &mut r.theta,
            &mut r.gyro_rate,
            &mut r.accel_x,
            &mut r.accel_y,
            &mut r.thrust,
        ] {
            cut(v);
        }
        for j in 0..r.q.len() {
            r.q[j] = rec.q[j][self.delay..self.delay + len].to_vec();
            cut(&mut r.q_rate_reported[j]);
            cut(&mut r.current[j]);
        }
        for g in r.gyro_rate.iter_mut() {
            *g += self.gyro_bias;
        }
        for &(joint, angle) in &self.joint_offset {
            if let Some(q) = r.q.get_mut(joint - 1) {
                q.iter_mut().for_each(|v| *v += angle);
            }
        }
        if self.thrust_scale != 1.0 {
            r.thrust.iter_mut().for_each(|f| *f *= self.thrust_scale);
        }
        if let Some(c) = self.clip_for(model, &r) {
            let sig = crate::diagnose::signals(model, &r, 0, Some(c));
            for (k, &j) in model.free_joints().iter().enumerate() {
                r.current[j - 1] = sig.current[k].clone();
            }
        }
        r
    }

    /// The clip with its band for a recording: two ADC counts below the level.
    pub fn clip_for(&self, model: &Model, rec: &Recording) -> Option<Clip> {
        self.clip.map(|c| {
            let lsb = model
                .free_joints()
                .iter()
                .map(|&j| crate::diagnose::adc_step(&rec.current[j - 1]))
                .fold(0.0f64, f64::max);
            Clip {
                i_max: c.i_max,
                threshold: c.i_max - 2.0 * lsb,
            }
        })
    }

    fn friction(&self, model: &Model, qd: &[f64], g: &mut GenForce) {
        self.friction_at(model, qd, qd, g)
    }

    /// Joint friction with the viscous part at the rates `qd` and the
    /// Coulomb part at the rates `qd_sign` (a slower estimate where the
    /// joint is slow, see [`low_speed_rates`]).
    fn friction_at(&self, model: &Model, qd: &[f64], qd_sign: &[f64], g: &mut GenForce) {
        for (k, &j) in model.free_joints().iter().enumerate() {
            let mut tau = 0.0;
            for &(jj, b) in &self.viscous {
                if jj == j {
                    tau -= b * qd[k];
                }
            }
            for &(jj, f) in &self.coulomb {
                if jj == j {
                    tau -= f * (qd_sign[k] / crate::sim::plant::COULOMB_SMOOTHING).tanh();
                }
            }
            g.v[k + 3] += tau;
        }
    }

    /// The effects' generalized forces at an integration state `y`
    /// (x_cm, y_cm, θ, q, then their rates): joint friction, puck drag
    /// from every puck's velocity, the tilt, the base's friction.
    fn state_forces(&self, m: &Model, ws: &Workspace, y: &[f64], g: &mut GenForce) {
        let d = m.n_dof();
        self.friction(m, &y[d + 3..2 * d], g);
        let th = y[2];
        let v_cm = rotate(-th, Vec2::new(y[d], y[d + 1]));
        if self.drag > 0.0 {
            for p in m.pucks() {
                let v = v_cm + ws.velocity(m, p);
                ws.add_point_force(m, p, -self.drag * v, g);
            }
        }
        if self.tilt != Vec2::zeros() {
            let f = rotate(-th, self.tilt) * m.total_mass();
            g.v[0] += f.x;
            g.v[1] += f.y;
        }
        self.add_base_friction(v_cm, y[d + 2], g);
    }

    /// [`Augmented::integrate`] over lines `first..stop` from the state `y0`.
    pub fn integrate_span(
        &self,
        model: &Model,
        p: &Prepared,
        tol: &Tolerances,
        first: usize,
        stop: usize,
        y0: &[f64],
    ) -> Result<Trajectory, IntegrationError> {
        let extra = |m: &Model, ws: &Workspace, y: &[f64], g: &mut GenForce| self.state_forces(m, ws, y, g);
        let law = TorqueLaw::Measured { scale: 1.0 };
        crate::integrate::integrate_span_with(
            model,
            p,
            &law,
            tol,
            if self.has_forces() { Some(&extra) } else { None },
            first,
            stop,
            y0,
        )
    }

    /// The alternate analysis with the augmented model: `model` built from
    /// [`Augmented::params`], `p` prepared from [`Augmented::recording`]; the
    /// friction, drag and tilt act as extra generalized forces.
    pub fn integrate(&self, model: &Model, p: &Prepared, tol: &Tolerances) -> Result<Trajectory, IntegrationError> {
        let extra = |m: &Model, ws: &Workspace, y: &[f64], g: &mut GenForce| self.state_forces(m, ws, y, g);
        let law = TorqueLaw::Measured { scale: 1.0 };
        integrate_run_with(model, p, &law, tol, if self.has_forces() { Some(&extra) } else { None })
    }

    /// Whether any force-like effect is present.
    pub fn has_forces(&self) -> bool {
        !self.viscous.is_empty()
            || !self.coulomb.is_empty()
            || self.drag > 0.0
            || self.tilt != Vec2::zeros()
            || self.base_friction != (0.0, 0.0)
    }

    /// The base's friction on the table, as generalized forces: −c v_cm on
    /// the CM (`v_cm` in the base frame, as the generalized forces are) and
    /// −c_rot θ̇ about it.
    pub fn add_base_friction(&self, v_cm: Vec2, theta_dot: f64, g: &mut GenForce) {
        if self.base_friction != (0.0, 0.0) {
            g.v[0] -= self.base_friction.0 * v_cm.x;
            g.v[1] -= self.base_friction.0 * v_cm.y;
            g.v[2] -= self.base_friction.1 * theta_dot;
        }
    }
}

/// Residual RMS of one channel before and after.
#[derive(Debug, Clone, Serialize)]
pub struct BeforeAfter {
    /// Channel id.
    pub channel: String,
    /// Unit.
    pub unit: String,
    /// RMS of observed − calculated with the nominal model, over the held-out runs.
    pub before: f64,
    /// The same with the augmented model.
    pub after: f64,
}

/// Per-run analyses before and after, for figures.
#[derive(Debug, Clone)]
pub struct RunComparison {
    /// Nominal chapter-4 analysis.
    pub nominal: crate::analysis::RunAnalysis,
    /// Augmented chapter-4 analysis.
    pub augmented: crate::analysis::RunAnalysis,
    /// Lines of the augmented analysis left out because a current reading
    /// was clipped (the torque there is unknown).
    pub unknown_torque: usize,
    /// Recorded, nominal-integrated and augmented-integrated joint angles and base pose (from line 101).
    pub positions: Option<PositionComparison>,
}

/// Integrated positions before and after.
#[derive(Debug, Clone)]
pub struct PositionComparison {
    /// Time from line 101 (s), per line from 101.
    pub t: Vec<f64>,
    /// Channel names.
    pub names: Vec<String>,
    /// Recorded (dropouts filled).
    pub recorded: Vec<Vec<f64>>,
    /// Integrated, nominal model.
    pub nominal: Vec<Vec<f64>>,
    /// Integrated, augmented model.
    pub augmented: Vec<Vec<f64>>,
}

fn rms_pair(a: &[f64], b: &[f64]) -> (f64, usize) {
    let mut s = 0.0;
    let mut n = 0;
    for (x, y) in a.iter().zip(b) {
        if x.is_finite() && y.is_finite() {
            s += (x - y).powi(2);
            n += 1;
        }
    }
    (s, n)
}

/// The CM drift velocity (Table frame) of a run from ARToolkit: a line through
/// the vision CM positions, used for the drag's puck velocities.
fn cm_drift(model: &Model, rec: &Recording) -> Vec2 {
    let mut ws = Workspace::new();
    let origin = model.base_origin();
    let theta = crate::math::unwrap_angles(&rec.theta);
    let t = rec.realigned_time();
    let free = model.free_joints();
    let mut pts = Vec::new();
    let mut q = [0.0; crate::model::MAX_JOINTS];
    for i in 0..rec.len() {
        if !rec.vision_ok(i) {
            continue;
        }
        for (k, &j) in free.iter().enumerate() {
            q[k] = rec.q[j - 1][i];
        }
        // A line with an unknown joint angle has no vision CM.
        if q[..free.len()].iter().any(|x| !x.is_finite()) {
            continue;
        }
        ws.set_configuration(model, &q[..free.len()]);
        let r = rotate(theta[i], ws.position(model, &origin));
        pts.push((t[i], Vec2::new(rec.base_x[i] - r.x, rec.base_y[i] - r.y)));
    }
    if pts.len() < 3 {
        return Vec2::zeros();
    }
    let n = pts.len() as f64;
    let mt = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let mv: Vec2 = pts.iter().map(|p| p.1).sum::<Vec2>() / n;
    let stt: f64 = pts.iter().map(|p| (p.0 - mt).powi(2)).sum();
    pts.iter().map(|p| (p.1 - mv) * (p.0 - mt)).sum::<Vec2>() / stt.max(1e-12)
}

/// Lines either side of a clipped current reading whose calculated
/// accelerations depend on it: the five-point stencil (±2) and the centred
/// moving average (±2 at w = 5), with one line to spare.
const UNKNOWN_TORQUE_MARGIN: usize = 5;

/// Set the calculated channels to NaN at the lines where any free joint's
/// `imputed[k][i]`, widened by `margin`; returns the lines masked.
fn mask_lines(a: &mut crate::analysis::RunAnalysis, imputed: &[Vec<bool>], margin: usize) -> usize {
    let n = a.t.len();
    let mut mask = vec![false; n];
    for imp in imputed {
        for (i, _) in imp.iter().enumerate().filter(|(_, b)| **b) {
            for m in mask
                .iter_mut()
                .take((i + margin + 1).min(n))
                .skip(i.saturating_sub(margin))
            {
                *m = true;
            }
        }
    }
    for ch in &mut a.channels {
        for (c, _) in ch.calculated.iter_mut().zip(&mask).filter(|(_, m)| **m) {
            *c = f64::NAN;
        }
    }
    mask.iter().filter(|m| **m).count()
}

/// Below this joint speed (rad/s) the chapter-4 rates of a quantised
/// encoder (a five-point difference, 0 or ±1 count per step) cannot give
/// the Coulomb friction's sign; the rows' band.
const LOW_SPEED: f64 = 0.06;

/// Half-width (lines) of the local straight-line fit that gives the joint
/// rates at low speed: ±0.25 s at 100 Hz resolves a creep of a few mrad/s
/// on a 4096-count encoder.
const LOW_SPEED_HALF_WINDOW: usize = 25;

/// Each free joint's rate from a local straight line through its encoder
/// over ±[`LOW_SPEED_HALF_WINDOW`] lines, per line: the estimator built
/// for quantised encoders at low speed, where a settling joint creeps with
/// its friction at full f while its differenced rate reads zero.
fn low_speed_rates(model: &Model, rec: &Recording) -> Vec<Vec<f64>> {
    let t = rec.realigned_time();
    model
        .free_joints()
        .iter()
        .map(|&j| crate::diagnose::rows::local_slope(&t, &rec.q[j - 1], LOW_SPEED_HALF_WINDOW))
        .collect()
}

/// Compare one run before and after: chapter-4 channels and integrated positions.
pub fn compare_run(
    params: &Params,
    aug: &Augmented,
    experiment: &Experiment,
    rec: &Recording,
) -> anyhow::Result<RunComparison> {
    let opt = AnalysisOptions::default();
    let (model0, locks0) = run_model(params, experiment, rec)?;
    let nominal = analyze_run(&model0, &locks0, &experiment.thrusters, rec, &opt)?;
    let (model1, locks1) = run_model(&aug.params, experiment, rec)?;
    let rec1 = aug.recording(&model1, rec);
    let theta = crate::integrate::fill_gaps(&crate::math::unwrap_angles(&rec1.theta)).0;
    let v_cm = cm_drift(&model1, &rec1);
    let pucks: Vec<_> = model1.pucks().to_vec();
    let slow = low_speed_rates(&model1, &rec1);
    let extra = |m: &Model, ws: &Workspace, i: usize, g: &mut GenForce| {
        let om = ws.omega();
        let qd: Vec<f64> = (1..om.len()).map(|k| om[k] - om[k - 1]).collect();
        let qd_sign: Vec<f64> = (0..qd.len())
            .map(|k| {
                let v = slow.get(k).and_then(|s| s.get(i)).copied().unwrap_or(f64::NAN);
                if qd[k].abs() > LOW_SPEED || !v.is_finite() {
                    qd[k]
                } else {
                    v
                }
            })
            .collect();
        aug.friction_at(m, &qd, &qd_sign, g);
        if aug.drag > 0.0 {
            let v0 = rotate(-theta[i], v_cm);
            for p in &pucks {
                let v = v0 + ws.velocity(m, p);
                ws.add_point_force(m, p, -aug.drag * v, g);
            }
        }
        aug.add_base_friction(rotate(-theta[i], v_cm), om[0], g);
    };
    let mut augmented = analyze_run_with(
        &model1,
        &locks1,
        &experiment.thrusters,
        &rec1,
        &opt,
        if aug.has_forces() { Some(&extra) } else { None },
    )?;
    // Where the current readings were clipped the joint torque is not
    // known (the drive's saturated current is only a guess: the controller
    // may have asked for less), so the comparison with the effects leaves
    // those lines out, with the differencing stencil and filter around them.
    let unknown_torque = match aug.clip_for(&model1, rec) {
        Some(c) => {
            let imputed = crate::diagnose::signals(&model1, rec, aug.delay, Some(c)).imputed;
            mask_lines(&mut augmented, &imputed, UNKNOWN_TORQUE_MARGIN)
        }
        None => 0,
    };
    // Integrated positions with the recorded torques, before and after.
    let iopt = IntegrateOptions::default();
    let tol = iopt.tolerances();
    let positions = (|| -> Option<PositionComparison> {
        let p0 = prepare(&model0, &experiment.thrusters, rec, &iopt).ok()?;
        let p1 = prepare(&model1, &experiment.thrusters, &rec1, &iopt).ok()?;
        let tr0 = crate::integrate::integrate_run(&model0, &p0, &TorqueLaw::Measured { scale: 1.0 }, &tol).ok()?;
        let tr1 = aug.integrate(&model1, &p1, &tol).ok()?;
        let first = tr0.first;
        let n = tr1.q.len().min(tr0.q[0].len());
        let (bx, _) = crate::integrate::fill_gaps(&p0.base[0]);
        let (by, _) = crate::integrate::fill_gaps(&p0.base[1]);
        let (bt, _) = crate::integrate::fill_gaps(&p0.base[2]);
        let _ = n;
        let m = tr1.base[0].len().min(tr0.base[0].len());
        let mut names = vec!["base_x".to_string(), "base_y".to_string(), "theta".to_string()];
        let mut recorded = vec![
            bx[first..first + m].to_vec(),
            by[first..first + m].to_vec(),
            bt[first..first + m].to_vec(),
        ];
        let mut nominal = vec![
            tr0.base[0][..m].to_vec(),
            tr0.base[1][..m].to_vec(),
            tr0.base[2][..m].to_vec(),
        ];
        let mut augmented = vec![
            tr1.base[0][..m].to_vec(),
            tr1.base[1][..m].to_vec(),
            tr1.base[2][..m].to_vec(),
        ];
        for (k, &j) in model0.free_joints().iter().enumerate() {
            names.push(format!("q{j}"));
            recorded.push(p0.q[k][first..first + m].to_vec());
            nominal.push(tr0.q[k][..m].to_vec());
            augmented.push(tr1.q[k][..m].to_vec());
        }
        Some(PositionComparison {
            t: p0.t[first..first + m].to_vec(),
            names,
            recorded,
            nominal,
            augmented,
        })
    })();
    Ok(RunComparison {
        nominal,
        augmented,
        positions,
        unknown_torque,
    })
}

/// Aggregate RMS before/after over runs, for the chapter-4 channels and the positions.
pub fn summarize(runs: &[RunComparison]) -> (Vec<BeforeAfter>, Vec<BeforeAfter>) {
    let mut acc: Vec<BeforeAfter> = Vec::new();
    if let Some(first) = runs.first() {
        for (ci, ch) in first.nominal.channels.iter().enumerate() {
            let (mut s0, mut n0, mut s1, mut n1) = (0.0, 0, 0.0, 0);
            for r in runs {
                let a = &r.nominal.channels[ci];
                let (s, n) = rms_pair(&a.observed, &a.calculated);
                s0 += s;
                n0 += n;
                if let Some(b) = r.augmented.channels.iter().find(|c| c.id == a.id) {
                    let (s, n) = rms_pair(&b.observed, &b.calculated);
                    s1 += s;
                    n1 += n;
                }
            }
            acc.push(BeforeAfter {
                channel: ch.id.clone(),
                unit: ch.unit.clone(),
                before: (s0 / n0.max(1) as f64).sqrt(),
                after: (s1 / n1.max(1) as f64).sqrt(),
            });
        }
    }
    let mut pos: Vec<BeforeAfter> = Vec::new();
    if let Some(p) = runs.iter().find_map(|r| r.positions.as_ref()) {
        for (k, name) in p.names.iter().enumerate() {
            let (mut s0, mut n0, mut s1, mut n1) = (0.0, 0, 0.0, 0);
            for r in runs.iter().filter_map(|r| r.positions.as_ref()) {
                let (s, n) = rms_pair(&r.recorded[k], &r.nominal[k]);
                s0 += s;
                n0 += n;
                let (s, n) = rms_pair(&r.recorded[k], &r.augmented[k]);
                s1 += s;
                n1 += n;
            }
            let unit = if name.starts_with("base_") { "m" } else { "rad" };
            pos.push(BeforeAfter {
                channel: name.clone(),
                unit: unit.into(),
                before: (s0 / n0.max(1) as f64).sqrt(),
                after: (s1 / n1.max(1) as f64).sqrt(),
            });
        }
    }
    (acc, pos)
}

/// The §4.6 integration of one run with the recorded torques and the
/// effects `effects` in the model: the sum of squared errors of each
/// position channel against the recording (base x, y, θ, then the free
/// joints, from line 101). `None` when the run cannot be integrated.
pub fn position_sse(params: &Params, effects: &[Effect], experiment: &Experiment, rec: &Recording) -> Option<Vec<f64>> {
    let aug = Augmented::new(params, effects);
    let (model, _) = run_model(&aug.params, experiment, rec).ok()?;
    let rec1 = aug.recording(&model, rec);
    let iopt = IntegrateOptions::default();
    let p = prepare(&model, &experiment.thrusters, &rec1, &iopt).ok()?;
    let tr = aug.integrate(&model, &p, &iopt.tolerances()).ok()?;
    let first = tr.first;
    let mut out = Vec::new();
    for c in 0..3 {
        let m = tr.base[c].len();
        out.push(rms_pair(&p.base[c][first..first + m], &tr.base[c]).0);
    }
    for (k, q) in tr.q.iter().enumerate() {
        out.push(rms_pair(&p.q[k][first..first + q.len()], q).0);
    }
    Some(out)
}

/// Lines per short-horizon integration of [`segment_sse`] (~0.3 s).
pub const SEGMENT_LINES: usize = 30;

/// The integration's tolerances over the position evidence's 0.3-s
/// segments: an error of 1e-6 of the state over a segment is a hundred
/// times below the camera's noise (1e-4 m, 1e-4 rad), where the analysis's
/// own 1e-8 (for §4.6's whole runs) costs 2.5 times the steps.
pub const SEGMENT_RTOL: f64 = 1e-6;
/// Its absolute part (m, rad, and their rates).
pub const SEGMENT_ATOL: f64 = 1e-8;

/// Short-horizon integrations (multiple shooting) of one run with the
/// recorded torques and the effects in the model: from the recorded state
/// at every [`SEGMENT_LINES`]-th line after line 101 (angles from the
/// encoders and the camera, rates from local straight lines and the gyro),
/// integrated over the next segment; the sum over segments of the squared
/// error of each channel at the segment's end (base x, y, θ, then the free
/// joints). Over 0.3 s the current noise barely drifts the integration, so
/// an effect on the joints shows at the position level.
pub fn segment_sse(params: &Params, effects: &[Effect], experiment: &Experiment, rec: &Recording) -> Option<Vec<f64>> {
    let aug = Augmented::new(params, effects);
    let (model, _) = run_model(&aug.params, experiment, rec).ok()?;
    let rec1 = aug.recording(&model, rec);
    let iopt = IntegrateOptions::default();
    let p = prepare(&model, &experiment.thrusters, &rec1, &iopt).ok()?;
    let tol = crate::ode::Tolerances {
        rtol: SEGMENT_RTOL,
        atol: SEGMENT_ATOL,
        ..iopt.tolerances()
    };
    let n = p.q.len();
    let d = n + 3;
    let len = p.t.len();
    let first = p.align.min(len.saturating_sub(1)) + 5;
    let slopes: Vec<Vec<f64>> =
        p.q.iter()
            .map(|q| crate::diagnose::rows::local_slope(&p.t, q, 3))
            .collect();
    let (bx, _) = crate::integrate::fill_gaps(&p.base[0]);
    let (by, _) = crate::integrate::fill_gaps(&p.base[1]);
    let (bt, _) = crate::integrate::fill_gaps(&p.base[2]);
    let vx = crate::diagnose::rows::local_slope(&p.t, &bx, 10);
    let vy = crate::diagnose::rows::local_slope(&p.t, &by, 10);
    let gyro: Vec<f64> = rec1
        .gyro_rate
        .iter()
        .copied()
        .chain(std::iter::repeat(f64::NAN))
        .take(len)
        .collect();
    let origin = model.base_origin();
    let mut ws = Workspace::new();
    let mut out = vec![0.0; 3 + n];
    let mut i = first;
    while i + SEGMENT_LINES < len {
        let e = i + SEGMENT_LINES;
        let qs: Vec<f64> = (0..n).map(|k| p.q[k][i]).collect();
        let qd: Vec<f64> = (0..n).map(|k| slopes[k][i]).collect();
        let ok = qs.iter().chain(&qd).all(|v| v.is_finite())
            && [bx[i], by[i], bt[i], vx[i], vy[i], gyro[i]]
                .iter()
                .all(|v| v.is_finite());
        if ok {
            // The base origin's position and velocity to the CM's.
            let mut rates = vec![gyro[i]];
            rates.extend(&qd);
            ws.update(&model, &qs, &rates);
            let rho = ws.position(&model, &origin);
            let rho_dot = ws.velocity(&model, &origin);
            let r_cm = Vec2::new(bx[i], by[i]) - rotate(bt[i], rho);
            let v_cm =
                Vec2::new(vx[i], vy[i]) - rotate(bt[i], rho_dot) - crate::math::perp(rotate(bt[i], rho)) * gyro[i];
            let mut y0 = vec![0.0; 2 * d];
            y0[0] = r_cm.x;
            y0[1] = r_cm.y;
            y0[2] = bt[i];
            y0[3..d].copy_from_slice(&qs);
            y0[d] = v_cm.x;
            y0[d + 1] = v_cm.y;
            y0[d + 2] = gyro[i];
            y0[d + 3..].copy_from_slice(&qd);
            if let Ok(tr) = aug.integrate_span(&model, &p, &tol, i, e + 1, &y0)
                && tr.q.first().is_some_and(|q| q.len() == SEGMENT_LINES + 1)
            {
                let last = SEGMENT_LINES;
                for c in 0..3 {
                    let rec = p.base[c][e];
                    if rec.is_finite() {
                        out[c] += (tr.base[c][last] - rec).powi(2);
                    }
                }
                for k in 0..n {
                    out[3 + k] += (tr.q[k][last] - p.q[k][e]).powi(2);
                }
            }
        }
        i = e;
    }
    Some(out)
}
