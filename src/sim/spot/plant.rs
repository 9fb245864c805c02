//! The simulated RED platform: spacearm's model of the chain (true masses,
//! inertias and shoulder position) with the base floating on the table, the
//! joints driven by the stiff position servos, and the external forces on
//! the base: the thrusters' valve forces, the table's slope, the base's
//! friction, puck drag, and the extras.
//!
//! State y = (x_cm, y_cm, θ, q_1..q_n, ẋ_cm, ẏ_cm, θ̇, q̇_1..q̇_n), the
//! system CM in the Table frame. The servos prescribe the joints: each
//! follows its command as a second-order system, q̈_j = clip(ω_j² (c_j −
//! q̃_j) − 2ζ_j ω_j q̇_j, ±α_j) with q̃_j the servo's own reading (a zero
//! error `joint_offset` shifts it), or q̈_j = 0 while unpowered (the
//! gearboxes hold the arm). The base then obeys the chain's equations: the
//! CM row M r̈_cm = F_ext, and the attitude row of H⁺ü + C⁺ = Q solved for θ̈
//! with q̈ given (the servos supply whatever joint torques that takes).

use super::scenario::Servos;
use crate::effects::Effect;
use crate::math::{Vec2, rotate};
use crate::model::{Accel, BodyPoint, MAX_BODIES, MAX_DOF, MAX_JOINTS, Model, Workspace};
use crate::sim::extras::ExtraForce;
use crate::thrusters::allocation::MAX_THRUSTERS;

/// What drives the plant over one stretch of time (constant within it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    /// The base floats (before the air is on the table holds it).
    pub floating: bool,
    /// The servos hold their commands (else the arm is held rigid).
    pub powered: bool,
    /// Servo commands, per joint (rad).
    pub command: [f64; MAX_JOINTS],
    /// Each thruster's delivered force (N, the layout's order).
    pub thrust: [f64; MAX_THRUSTERS],
    /// A pure torque on the base about +z (N m): the power-on impulse.
    pub base_torque: f64,
}

impl Drive {
    /// Resting on the table, arm unpowered, nothing firing.
    pub fn resting() -> Drive {
        Drive {
            floating: false,
            powered: false,
            command: [0.0; MAX_JOINTS],
            thrust: [0.0; MAX_THRUSTERS],
            base_torque: 0.0,
        }
    }
}

/// One instant, for the sensors.
#[derive(Debug, Clone, Copy)]
pub struct SpotInstant {
    /// State.
    pub y: [f64; 2 * MAX_DOF],
    /// (θ̈, q̈).
    pub rot_acc: [f64; MAX_BODIES],
    /// System CM acceleration, link 0 components (m/s²).
    pub cm_acc0: Vec2,
    /// In-plane gravity at the CM, link 0 components (m/s²): what the
    /// accelerometer does not sense.
    pub gravity0: Vec2,
}

/// The true plant of one run.
#[derive(Debug, Clone)]
pub struct SpotPlant {
    /// The true dynamics model.
    pub model: Model,
    /// Each thruster's point and unit direction (link 0), the layout's order.
    pub thrusters: Vec<(BodyPoint, Vec2)>,
    /// Servo settings.
    pub servos: Servos,
    /// Zero error of each servo's reading (`joint_offset`): it reads q − this.
    pub joint_offset: [f64; MAX_JOINTS],
    /// Uniform in-plane gravity (m/s², Table frame).
    pub tilt: Vec2,
    /// Its gradient over the table (1/s²).
    pub slope: [[f64; 2]; 2],
    /// Base friction: −c v_cm (N s/m), −c_rot θ̇ (N m s/rad).
    pub base_friction: (f64, f64),
    /// Puck drag (N s/m) at the model's pucks.
    pub puck_drag: f64,
    /// Forces outside the vocabulary.
    pub extras: Vec<ExtraForce>,
}

impl SpotPlant {
    /// Number of joints.
    pub fn n(&self) -> usize {
        self.model.n_joints()
    }

    /// Apply the plant's effects: the table, the base's friction, puck
    /// drag, the servos' zero errors (mass, inertia and joint position
    /// effects are in the model already; the thrusters' in the valves).
    pub fn apply_effects(&mut self, effects: &[Effect]) {
        for e in effects {
            match *e {
                Effect::TableTilt { gx, gy } => self.tilt += Vec2::new(gx, gy),
                Effect::TableSlope {
                    gx,
                    gy,
                    gxx,
                    gxy,
                    gyx,
                    gyy,
                } => {
                    self.tilt += Vec2::new(gx, gy);
                    self.slope[0][0] += gxx;
                    self.slope[0][1] += gxy;
                    self.slope[1][0] += gyx;
                    self.slope[1][1] += gyy;
                }
                Effect::BaseFriction { c, c_rot } => {
                    self.base_friction.0 += c;
                    self.base_friction.1 += c_rot;
                }
                Effect::PuckDrag { c } => self.puck_drag += c,
                Effect::JointOffset { joint, angle } => {
                    if let Some(o) = self.joint_offset.get_mut(joint - 1) {
                        *o = angle;
                    }
                }
                _ => {}
            }
        }
    }

    /// The in-plane gravity at the CM position (x, y) (Table frame).
    #[inline]
    pub fn gravity(&self, x: f64, y: f64) -> Vec2 {
        if self.slope == [[0.0; 2]; 2] {
            self.tilt
        } else {
            let s = &self.slope;
            self.tilt + Vec2::new(s[0][0] * x + s[0][1] * y, s[1][0] * x + s[1][1] * y)
        }
    }

    /// The servos' joint accelerations.
    #[inline]
    fn servo_acc(&self, drive: &Drive, q: &[f64], qd: &[f64], out: &mut [f64]) {
        for j in 0..q.len() {
            out[j] = if drive.powered {
                let w = self.servos.natural_frequency[j];
                let z = self.servos.damping[j];
                let a = self.servos.max_acceleration[j];
                let read = q[j] - self.joint_offset[j];
                (w * w * (drive.command[j] - read) - 2.0 * z * w * qd[j]).clamp(-a, a)
            } else {
                0.0
            };
        }
    }

    /// Accelerations at state `y` under `drive`.
    #[inline]
    pub fn evaluate(&self, ws: &mut Workspace, y: &[f64], drive: &Drive) -> SpotInstant {
        let n = self.n();
        let d = n + 3;
        let theta = y[2];
        let q = &y[3..d];
        let rates = &y[d + 2..2 * d];
        let mut out = SpotInstant {
            y: [0.0; 2 * MAX_DOF],
            rot_acc: [0.0; MAX_BODIES],
            cm_acc0: Vec2::zeros(),
            gravity0: Vec2::zeros(),
        };
        out.y[..2 * d].copy_from_slice(&y[..2 * d]);
        let g_table = self.gravity(y[0], y[1]);
        out.gravity0 = rotate(-theta, g_table);
        if !drive.floating {
            return out;
        }
        ws.update(&self.model, q, rates);
        let mut g = self.model.zero_force();
        for (i, (point, dir)) in self.thrusters.iter().enumerate() {
            let f = drive.thrust[i];
            if f != 0.0 {
                ws.add_point_force(&self.model, point, *dir * f, &mut g);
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
            let f0 = -self.base_friction.0 * v_cm0;
            g.v[0] += f0.x;
            g.v[1] += f0.y;
            g.v[2] -= self.base_friction.1 * y[d + 2];
        }
        if g_table != Vec2::zeros() {
            let f0 = out.gravity0 * self.model.total_mass();
            g.v[0] += f0.x;
            g.v[1] += f0.y;
        }
        if drive.base_torque != 0.0 {
            ws.add_body_torque(0, drive.base_torque, &mut g);
        }
        for x in &self.extras {
            x.add(&self.model, ws, y, &mut g);
        }
        // The servos prescribe q̈; the attitude row gives θ̈.
        let mut qdd = [0.0; MAX_JOINTS];
        self.servo_acc(drive, q, &rates[1..], &mut qdd[..n]);
        let mut acc = Accel::zero(n);
        acc.rot[1..=n].copy_from_slice(&qdd[..n]);
        let q0 = ws.inverse(&self.model, &acc);
        let theta_dd = (g.v[2] - q0.v[2]) / ws.h_rot(0, 0);
        out.rot_acc[0] = theta_dd;
        out.rot_acc[1..=n].copy_from_slice(&qdd[..n]);
        out.cm_acc0 = Vec2::new(g.v[0], g.v[1]) / self.model.total_mass();
        out
    }

    /// dy/dt at y.
    #[inline]
    pub fn rhs(&self, ws: &mut Workspace, y: &[f64], drive: &Drive, dy: &mut [f64]) {
        let d = self.n() + 3;
        let s = self.evaluate(ws, y, drive);
        if !drive.floating {
            dy[..2 * d].fill(0.0);
            return;
        }
        dy[..d].copy_from_slice(&y[d..2 * d]);
        let a = rotate(y[2], s.cm_acc0);
        dy[d] = a.x;
        dy[d + 1] = a.y;
        dy[d + 2..2 * d].copy_from_slice(&s.rot_acc[..d - 2]);
    }
}
