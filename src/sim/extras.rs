//! Physics outside the vocabulary ("extras") as the plant applies them:
//! each force extra resolved onto the reduced chain. Their declaration, the
//! effects file's `[[extra]]` tables and `truth.json`'s entries live with
//! the vocabulary ([`crate::effects::extras`]).

pub use crate::effects::extras::{Extra, ExtraTruth};
use crate::math::{Vec2, rotate, v2};
use crate::model::{BodyPoint, GenForce, Model, Workspace};

/// A force extra resolved onto the reduced chain, as the plant applies it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ExtraForce {
    /// See [`Extra::Tether`].
    Tether {
        /// Anchor, Table frame (m).
        anchor: Vec2,
        /// Attachment point.
        point: BodyPoint,
        /// N/m.
        k: f64,
        /// m.
        rest_length: f64,
    },
    /// See [`Extra::BaseForce`].
    BaseForce {
        /// Point of application.
        point: BodyPoint,
        /// Link 0 components (N).
        force0: Vec2,
    },
    /// See [`Extra::JointSpring`].
    JointSpring {
        /// Free joint, 1-based in the reduced chain.
        joint: usize,
        /// N m/rad.
        k: f64,
        /// rad.
        q0: f64,
    },
}

impl Extra {
    /// The plant's force, if the extra is one and acts on this chain (a
    /// spring on a locked joint does not).
    pub fn resolve(&self, model: &Model) -> Option<ExtraForce> {
        match *self {
            Extra::Tether {
                anchor,
                at,
                k,
                rest_length,
            } => Some(ExtraForce::Tether {
                anchor: v2(anchor),
                point: model.point_on_link(0, v2(at)),
                k,
                rest_length,
            }),
            Extra::BaseForce { at, force } => Some(ExtraForce::BaseForce {
                point: model.point_on_link(0, v2(at)),
                force0: v2(force),
            }),
            Extra::JointSpring { joint, k, q0 } => {
                let pos = model.free_joints().iter().position(|&j| j == joint)?;
                Some(ExtraForce::JointSpring { joint: pos + 1, k, q0 })
            }
            // Not a force of the state: the SPOT simulator applies it in time.
            Extra::AccelScale { .. } | Extra::PowerOnImpulse { .. } => None,
        }
    }
}

impl ExtraForce {
    /// Add the generalized force at state y = (x_cm, y_cm, θ, q, rates…) to
    /// `g`; `ws` must have been updated at y. Point forces go through
    /// [`Workspace::add_point_force`] (J_pᵀF), joint torques through
    /// [`Workspace::add_joint_torque`].
    #[inline]
    pub fn add(&self, model: &Model, ws: &Workspace, y: &[f64], g: &mut GenForce) {
        match *self {
            ExtraForce::Tether {
                anchor,
                point,
                k,
                rest_length,
            } => {
                let f = tether_force(anchor, k, rest_length, self.point_table(model, ws, y));
                ws.add_point_force(model, &point, rotate(-y[2], f), g);
            }
            ExtraForce::BaseForce { point, force0 } => ws.add_point_force(model, &point, force0, g),
            ExtraForce::JointSpring { joint, k, q0 } => ws.add_joint_torque(joint, -k * (y[2 + joint] - q0), g),
        }
    }

    /// The force in the Table frame and the inertial point it acts at (N, m);
    /// `None` for a joint torque. `ws` must have been updated at y.
    pub fn force_table(&self, model: &Model, ws: &Workspace, y: &[f64]) -> Option<(Vec2, Vec2)> {
        match *self {
            ExtraForce::Tether {
                anchor, k, rest_length, ..
            } => {
                let p = self.point_table(model, ws, y);
                Some((tether_force(anchor, k, rest_length, p), p))
            }
            ExtraForce::BaseForce { force0, .. } => Some((rotate(y[2], force0), self.point_table(model, ws, y))),
            ExtraForce::JointSpring { .. } => None,
        }
    }

    fn point_table(&self, model: &Model, ws: &Workspace, y: &[f64]) -> Vec2 {
        let point = match self {
            ExtraForce::Tether { point, .. } | ExtraForce::BaseForce { point, .. } => point,
            ExtraForce::JointSpring { .. } => return Vec2::zeros(),
        };
        Vec2::new(y[0], y[1]) + rotate(y[2], ws.position(model, point))
    }
}

/// F = −k (|d| − L) d/|d| with d = p − anchor; zero at d = 0.
#[inline]
fn tether_force(anchor: Vec2, k: f64, rest_length: f64, p: Vec2) -> Vec2 {
    let d = p - anchor;
    let len = d.norm();
    if len > 0.0 {
        d * (-k * (len - rest_length) / len)
    } else {
        Vec2::zeros()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn truth_entry_round_trips_with_its_acts_on() {
        let e = Extra::Tether {
            anchor: [0.1, 0.2],
            at: [-0.121, 0.0],
            k: 0.5,
            rest_length: 0.0,
        };
        let t = e.truth(&[1, 2]);
        let j = serde_json::to_value(&t).unwrap();
        assert_eq!(j["id"], "tether");
        assert_eq!(j["k"], 0.5);
        assert_eq!(j["acts_on"], serde_json::json!(["x_cm", "y_cm", "theta", "q1", "q2"]));
        assert!(j.get("sensor_fields").is_none());
        let back: ExtraTruth = serde_json::from_value(j).unwrap();
        assert_eq!(back, t);
        let s = Extra::AccelScale { k: 1.02 }.truth(&[1]);
        assert!(s.acts_on.is_empty() && s.sensor_fields == vec![6, 7]);
        let spring = Extra::JointSpring {
            joint: 2,
            k: 0.1,
            q0: 0.0,
        };
        assert!(
            spring.acts_on(&[1]).is_empty(),
            "a locked joint's spring acts on nothing"
        );
        assert_eq!(spring.acts_on(&[1, 2]), vec!["q2".to_string()]);
    }
}
