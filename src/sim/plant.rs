//! The simulated vehicle: the full equations of motion with the joint drives
//! of the Black Jaguar modules and the physical effects of the vocabulary.
//!
//! State y = (x_cm, y_cm, θ, q_1..q_n, ẋ_cm, ẏ_cm, θ̇, q̇_1..q̇_n) with the
//! system CM in the (inertial) Table frame.

use super::extras::ExtraForce;
use crate::effects::Effect;
use crate::math::{Vec2, rotate};
use crate::model::{MAX_JOINTS, Model, Workspace};

/// The motor's limit on the current the controller asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MotorLimit {
    /// The DC motor's curve: i ∈ [−i_s (1 + q̇/ω₀), i_s (1 − q̇/ω₀)].
    Curve {
        /// Stall current at full voltage (A).
        stall_current: f64,
        /// No-load speed (rad/s).
        no_load_speed: f64,
    },
    /// An H-bridge of supply V into the armature resistance R, with the
    /// back-EMF constant K_b = the true k_τ: |R i + K_b q̇| ≤ V.
    BackEmf {
        /// Supply (V).
        supply_voltage: f64,
        /// Armature resistance (Ω).
        resistance: f64,
    },
}

/// One joint drive: PD position control in the motor controller on the
/// drive's own angle sensor, its current limit, and the motor's limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveSim {
    /// Proportional gain (N m/rad), applied through the nominal k_τ.
    pub kp: f64,
    /// Derivative gain (N m s/rad).
    pub kd: f64,
    /// Nominal torque constant the controller assumes (N m/A).
    pub k_nominal: f64,
    /// True torque constant (N m/A).
    pub k_true: f64,
    /// Current limit of the controller (A).
    pub current_limit: f64,
    /// The motor's limit.
    pub motor: MotorLimit,
    /// Zero error of the drive's angle sensor, zeroed like the encoder
    /// (`joint_offset`): it reads q − zero_offset (rad).
    pub zero_offset: f64,
    /// Viscous friction (N m s/rad).
    pub viscous: f64,
    /// Coulomb friction (N m).
    pub coulomb: f64,
    /// Width ε of the Coulomb smoothing f·tanh(q̇/ε) (rad/s).
    pub coulomb_width: f64,
}

/// Default width of the Coulomb-friction smoothing: f·tanh(q̇/ε) (rad/s).
pub const COULOMB_SMOOTHING: f64 = 0.01;

impl DriveSim {
    /// Motor current for command `q_cmd` (in the drive's terms) at the true
    /// angle and rate: i = clip((k_p (q_cmd − q_drive) − k_d q̇)/k_nom,
    /// ±i_limit) with q_drive = q − zero_offset, then the motor's limit
    /// ([`MotorLimit`]).
    #[inline]
    pub fn current(&self, q_cmd: f64, q: f64, qd: f64) -> f64 {
        let demand = (self.kp * (q_cmd - (q - self.zero_offset)) - self.kd * qd) / self.k_nominal;
        let i = demand.clamp(-self.current_limit, self.current_limit);
        match self.motor {
            MotorLimit::Curve {
                stall_current,
                no_load_speed,
            } => {
                let back = stall_current * qd / no_load_speed;
                i.clamp(-stall_current - back, stall_current - back)
            }
            MotorLimit::BackEmf {
                supply_voltage,
                resistance,
            } => {
                let emf = self.k_true * qd;
                i.clamp(
                    (-supply_voltage - emf) / resistance,
                    (supply_voltage - emf) / resistance,
                )
            }
        }
    }

    /// Friction torque at rate `qd` (N m).
    #[inline]
    pub fn friction(&self, qd: f64) -> f64 {
        -self.viscous * qd - self.coulomb * (qd / self.coulomb_width).tanh()
    }
}

/// The plant: a model with drives, thrusters and effects.
#[derive(Debug, Clone)]
pub struct Plant {
    /// The true dynamics model (true inertias, experiment's assembly).
    pub model: Model,
    /// One drive per free joint.
    pub drives: Vec<DriveSim>,
    /// Thrusters firing (ids) and their force each (N).
    pub thrusters: Vec<u32>,
    /// Puck drag coefficient (N s/m).
    pub puck_drag: f64,
    /// In-plane gravity, Table frame (m/s²).
    pub tilt: Vec2,
    /// Delivered / commanded thruster force (`thrust_scale`; 1 nominal).
    pub thrust_scale: f64,
    /// Each firing thruster's own factor (parallel to `thrusters`; 1
    /// nominal): `thruster_scale`, `thrust_axis_scale` and the share left by
    /// `thrust_valve_decay` with all of them open at once.
    pub thruster_factor: Vec<f64>,
    /// The gradient of the in-plane gravity over the table (`table_slope`,
    /// 1/s², Table frame): g = tilt + slope · r_cm.
    pub slope: [[f64; 2]; 2],
    /// Base friction (`base_friction`): −c v_cm (N s/m) and −c_rot θ̇ (N m s/rad).
    pub base_friction: (f64, f64),
    /// Forces outside the vocabulary (`[[extra]]`), resolved onto the chain.
    pub extras: Vec<ExtraForce>,
}

/// Everything the sensors need at one instant.
#[derive(Debug, Clone, Copy)]
pub struct Instant {
    /// State.
    pub y: [f64; 2 * crate::model::MAX_DOF],
    /// (θ̈, q̈).
    pub rot_acc: [f64; crate::model::MAX_BODIES],
    /// System CM acceleration, link 0 components, gravity included (m/s²).
    pub cm_acc0: Vec2,
    /// True motor currents (A).
    pub current: [f64; MAX_JOINTS],
    /// Joint torques actually applied, motor plus friction (N m).
    pub torque: [f64; MAX_JOINTS],
    /// Motor torques only (N m).
    pub motor_torque: [f64; MAX_JOINTS],
    /// The in-plane gravity at the CM, link 0 components (m/s²): the part
    /// of `cm_acc0` the accelerometer does not sense.
    pub gravity0: Vec2,
}

impl Plant {
    /// Number of free joints.
    pub fn n(&self) -> usize {
        self.model.n_joints()
    }

    /// State dimension 2(n+3).
    pub fn dim(&self) -> usize {
        2 * (self.n() + 3)
    }

    /// Evaluate the dynamics at (t, y) with joint commands `q_cmd`.
    #[inline]
    pub fn evaluate(&self, ws: &mut Workspace, y: &[f64], q_cmd: &[f64]) -> Instant {
        let n = self.n();
        let d = n + 3;
        let theta = y[2];
        let q = &y[3..d];
        let rates = &y[d + 2..2 * d];
        ws.update(&self.model, q, rates);
        let mut current = [0.0; MAX_JOINTS];
        let mut torque = [0.0; MAX_JOINTS];
        let mut motor = [0.0; MAX_JOINTS];
        for j in 0..n {
            let dr = &self.drives[j];
            let qd = rates[1 + j];
            current[j] = dr.current(q_cmd[j], q[j], qd);
            motor[j] = dr.k_true * current[j];
            torque[j] = motor[j] + dr.friction(qd);
        }
        let mut g = self.model.zero_force();
        for (i, id) in self.thrusters.iter().enumerate() {
            if let Some(t) = self.model.thruster(*id) {
                let factor = self.thruster_factor.get(i).copied().unwrap_or(1.0);
                ws.add_point_force(
                    &self.model,
                    &t.point,
                    t.direction * (t.force * self.thrust_scale * factor),
                    &mut g,
                );
            }
        }
        let v_cm0 = rotate(-theta, Vec2::new(y[d], y[d + 1]));
        if self.puck_drag > 0.0 {
            for p in self.model.pucks() {
                let v = v_cm0 + ws.velocity(&self.model, p);
                ws.add_point_force(&self.model, p, -self.puck_drag * v, &mut g);
            }
        }
        if self.base_friction != (0.0, 0.0) {
            // Friction of the base on the table: on the CM and about it.
            let f0 = -self.base_friction.0 * v_cm0;
            g.v[0] += f0.x;
            g.v[1] += f0.y;
            g.v[2] -= self.base_friction.1 * y[d + 2];
        }
        let gravity = if self.slope == [[0.0; 2]; 2] {
            self.tilt
        } else {
            let s = &self.slope;
            self.tilt + Vec2::new(s[0][0] * y[0] + s[0][1] * y[1], s[1][0] * y[0] + s[1][1] * y[1])
        };
        let gravity0 = rotate(-theta, gravity);
        if gravity != Vec2::zeros() {
            // In-plane gravity acts at the system CM: translation only (a
            // slope that varies over the table is evaluated at the CM).
            let f0 = gravity0 * self.model.total_mass();
            g.v[0] += f0.x;
            g.v[1] += f0.y;
        }
        for x in &self.extras {
            x.add(&self.model, ws, y, &mut g);
        }
        let acc = ws.forward(&self.model, &torque[..n], &g);
        let mut yy = [0.0; 2 * crate::model::MAX_DOF];
        yy[..2 * d].copy_from_slice(&y[..2 * d]);
        Instant {
            y: yy,
            rot_acc: acc.rot,
            cm_acc0: acc.cm,
            current,
            torque,
            motor_torque: motor,
            gravity0,
        }
    }

    /// dy/dt at y.
    #[inline]
    pub fn rhs(&self, ws: &mut Workspace, y: &[f64], q_cmd: &[f64], dy: &mut [f64]) {
        let d = self.n() + 3;
        let s = self.evaluate(ws, y, q_cmd);
        dy[..d].copy_from_slice(&y[d..2 * d]);
        let a = rotate(y[2], s.cm_acc0);
        dy[d] = a.x;
        dy[d + 1] = a.y;
        dy[d + 2..2 * d].copy_from_slice(&s.rot_acc[..d - 2]);
    }

    /// Apply the plant-side effects of the vocabulary (friction, drag, tilt,
    /// torque constants, the drives' zero of a joint offset, thrust scale).
    /// Inertia and mass errors are applied to the parameters before the
    /// model is built; sensor effects belong to the sensors.
    pub fn apply_effects(&mut self, effects: &[Effect]) {
        for e in effects {
            match *e {
                Effect::JointViscous { joint, b } => {
                    if let Some(d) = self.drive_of_joint(joint) {
                        d.viscous += b;
                    }
                }
                Effect::JointCoulomb { joint, f } => {
                    if let Some(d) = self.drive_of_joint(joint) {
                        d.coulomb += f;
                    }
                }
                Effect::PuckDrag { c } => self.puck_drag += c,
                Effect::TableTilt { gx, gy } => self.tilt += Vec2::new(gx, gy),
                Effect::TorqueConstant { joint, k_tau } => {
                    if let Some(d) = self.drive_of_joint(joint) {
                        d.k_true = k_tau;
                    }
                }
                Effect::JointOffset { joint, angle } => {
                    if let Some(d) = self.drive_of_joint(joint) {
                        d.zero_offset = angle;
                    }
                }
                Effect::ThrustScale { k } => self.thrust_scale = k,
                Effect::BaseFriction { c, c_rot } => {
                    self.base_friction.0 += c;
                    self.base_friction.1 += c_rot;
                }
                Effect::ThrusterScale { thruster, k } => {
                    for (i, id) in self.thrusters.iter().enumerate() {
                        if *id == thruster {
                            self.thruster_factor[i] *= k;
                        }
                    }
                }
                Effect::ThrustAxisScale { axis, k } => {
                    for (i, id) in self.thrusters.iter().enumerate() {
                        if let Some(t) = self.model.thruster(*id)
                            && crate::thrusters::axis_of(t.direction) == axis
                        {
                            self.thruster_factor[i] *= k;
                        }
                    }
                }
                Effect::ThrustValveDecay { m, n0 } => {
                    // The experiment's thrusters are open together throughout.
                    let share = crate::thrusters::valve_share(self.thrusters.len(), m, n0);
                    for f in self.thruster_factor.iter_mut() {
                        *f *= share;
                    }
                }
                Effect::TableSlope {
                    gx,
                    gy,
                    gxx,
                    gxy,
                    gyx,
                    gyy,
                } => {
                    self.tilt += Vec2::new(gx, gy);
                    let add = [[gxx, gxy], [gyx, gyy]];
                    for (r, a) in self.slope.iter_mut().zip(add) {
                        r[0] += a[0];
                        r[1] += a[1];
                    }
                }
                // Sensor effects (the tracked point among them) belong to
                // the sensors; masses and inertias to the parameters.
                Effect::TrackedPoint { .. }
                | Effect::JointPosition { .. }
                | Effect::CurrentClip { .. }
                | Effect::ImuOffset { .. }
                | Effect::GyroBias { .. }
                | Effect::EncoderDelay { .. }
                | Effect::InertiaError { .. }
                | Effect::MassError { .. } => {}
            }
        }
    }

    /// The drive of an original joint, if that joint is free.
    fn drive_of_joint(&mut self, joint: usize) -> Option<&mut DriveSim> {
        let pos = self.model.free_joints().iter().position(|&j| j == joint)?;
        self.drives.get_mut(pos)
    }
}
