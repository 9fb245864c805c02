//! The dictionary of effects the diagnosis can name: the whole vocabulary of
//! conventions.md, each with its physical parameterisation and sign
//! constraint, instantiated for a vehicle's free joints and bodies.

use crate::effects::Effect;
use crate::model::Model;
use serde::Serialize;

/// The kind of a linear candidate (free-joint and body indices are positions
/// in the reduced chain).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Kind {
    /// −b q̇ on free joint k.
    JointViscous(usize),
    /// −f sgn(q̇) on free joint k.
    JointCoulomb(usize),
    /// The torque constant of free joint k differs by Δk.
    TorqueConstant(usize),
    /// −c v at every puck.
    PuckDrag,
    /// In-plane gravity (g_x, g_y).
    TableTilt,
    /// The IMU sits δ away from its nominal point.
    ImuOffset,
    /// The gyro reads θ̇ − β.
    GyroBias,
    /// The inertia of reduced body b differs by ΔI.
    Inertia(usize),
    /// Every thruster delivers (1 + Δk) times the commanded force.
    ThrustScale,
    /// The mass of original link l differs by Δm (a numerical column:
    /// the rows' change with the mass, [`super::numeric`]).
    Mass(usize),
    /// Free joint k's encoder reads the true angle minus α (numerical).
    JointOffset(usize),
}

impl Kind {
    /// Whether the candidate's columns are numerical derivatives of the
    /// rows (a parameter the rows are not linear in).
    pub fn numeric(&self) -> bool {
        matches!(self, Kind::Mass(_) | Kind::JointOffset(_))
    }
}

/// A candidate with its context.
#[derive(Debug, Clone, Serialize)]
pub struct Candidate {
    /// Kind.
    pub kind: Kind,
    /// The conventions' id.
    pub id: &'static str,
    /// Human description.
    pub label: String,
    /// Nominal value the parameter perturbs (k_τ, I_zz), if any.
    pub nominal: f64,
    /// 1-based joint or 0-based link of the vocabulary, if any.
    pub index: Option<usize>,
}

impl Candidate {
    /// Number of columns (parameters).
    pub fn columns(&self) -> usize {
        match self.kind {
            Kind::TableTilt | Kind::ImuOffset => 2,
            _ => 1,
        }
    }

    /// Whether the fitted values are physically possible.
    pub fn admissible(&self, beta: &[f64]) -> bool {
        match self.kind {
            Kind::JointViscous(_) | Kind::JointCoulomb(_) | Kind::PuckDrag => beta[0] > 0.0,
            Kind::TorqueConstant(_) | Kind::Inertia(_) | Kind::Mass(_) | Kind::ThrustScale => {
                self.nominal + beta[0] > 0.0
            }
            _ => true,
        }
    }

    /// The effect in the vocabulary for fitted column values.
    pub fn effect(&self, beta: &[f64], imu_nominal: [f64; 2]) -> Effect {
        match self.kind {
            Kind::JointViscous(_) => Effect::JointViscous {
                joint: self.index.unwrap_or(1),
                b: beta[0],
            },
            Kind::JointCoulomb(_) => Effect::JointCoulomb {
                joint: self.index.unwrap_or(1),
                f: beta[0],
            },
            Kind::TorqueConstant(_) => Effect::TorqueConstant {
                joint: self.index.unwrap_or(1),
                k_tau: self.nominal + beta[0],
            },
            Kind::PuckDrag => Effect::PuckDrag { c: beta[0] },
            Kind::TableTilt => Effect::TableTilt {
                gx: beta[0],
                gy: beta[1],
            },
            Kind::ImuOffset => Effect::ImuOffset {
                x: imu_nominal[0] + beta[0],
                y: imu_nominal[1] + beta[1],
            },
            Kind::GyroBias => Effect::GyroBias {
                bias: beta[0].to_degrees(),
            },
            Kind::Inertia(_) => Effect::InertiaError {
                link: self.index.unwrap_or(0),
                inertia: self.nominal + beta[0],
            },
            Kind::ThrustScale => Effect::ThrustScale {
                k: self.nominal + beta[0],
            },
            Kind::Mass(_) => Effect::MassError {
                link: self.index.unwrap_or(0),
                mass: self.nominal + beta[0],
            },
            Kind::JointOffset(_) => Effect::JointOffset {
                joint: self.index.unwrap_or(1),
                angle: beta[0],
            },
        }
    }
}

/// Each candidate's first column in the list's columns, and the columns
/// in all.
pub fn column_offsets(cands: &[Candidate]) -> (Vec<usize>, usize) {
    let mut offs = Vec::with_capacity(cands.len());
    let mut o = 0;
    for c in cands {
        offs.push(o);
        o += c.columns();
    }
    (offs, o)
}

/// Every candidate for a model: per free joint viscous and Coulomb
/// friction, a torque-constant error and a zero offset, puck drag, table
/// tilt, the IMU offset, a gyro bias, an inertia error per link that is a
/// body of its own (links welded together by a locked joint share one body,
/// and their inertias cannot be told apart; the body's first link is
/// named), a mass error per link, and a thrust scale when thrusters fire.
pub fn linear_candidates(model: &Model, link_inertia: &[f64], link_mass: &[f64], thrust: bool) -> Vec<Candidate> {
    let mut c = Vec::new();
    for (k, &j) in model.free_joints().iter().enumerate() {
        c.push(Candidate {
            kind: Kind::JointViscous(k),
            id: "joint_viscous",
            label: format!("viscous friction in joint {j}"),
            nominal: 0.0,
            index: Some(j),
        });
        c.push(Candidate {
            kind: Kind::JointCoulomb(k),
            id: "joint_coulomb",
            label: format!("Coulomb friction in joint {j}"),
            nominal: 0.0,
            index: Some(j),
        });
        c.push(Candidate {
            kind: Kind::TorqueConstant(k),
            id: "torque_constant",
            label: format!("torque constant of joint {j}"),
            nominal: model.drives()[k].torque_constant,
            index: Some(j),
        });
    }
    for (k, &j) in model.free_joints().iter().enumerate() {
        c.push(Candidate {
            kind: Kind::JointOffset(k),
            id: "joint_offset",
            label: format!("zero offset of joint {j}'s encoder"),
            nominal: 0.0,
            index: Some(j),
        });
    }
    c.push(Candidate {
        kind: Kind::PuckDrag,
        id: "puck_drag",
        label: "air-bearing puck drag".into(),
        nominal: 0.0,
        index: None,
    });
    c.push(Candidate {
        kind: Kind::TableTilt,
        id: "table_tilt",
        label: "table tilt".into(),
        nominal: 0.0,
        index: None,
    });
    c.push(Candidate {
        kind: Kind::ImuOffset,
        id: "imu_offset",
        label: "IMU mounting offset".into(),
        nominal: 0.0,
        index: None,
    });
    c.push(Candidate {
        kind: Kind::GyroBias,
        id: "gyro_bias",
        label: "gyro bias".into(),
        nominal: 0.0,
        index: None,
    });
    let placement = &model.chain().placement;
    for b in 0..model.n_bodies() {
        let links: Vec<usize> = (0..placement.len()).filter(|&l| placement[l].body == b).collect();
        if let Some(&first) = links.first() {
            let label = if links.len() == 1 {
                format!("inertia of link {first}")
            } else {
                format!("inertia of link {first} (welded with links {:?} here)", &links[1..])
            };
            c.push(Candidate {
                kind: Kind::Inertia(b),
                id: "inertia_error",
                label,
                nominal: link_inertia[first],
                index: Some(first),
            });
        }
    }
    for (l, &m) in link_mass.iter().enumerate() {
        c.push(Candidate {
            kind: Kind::Mass(l),
            id: "mass_error",
            label: format!("mass of link {l}"),
            nominal: m,
            index: Some(l),
        });
    }
    if thrust {
        c.push(Candidate {
            kind: Kind::ThrustScale,
            id: "thrust_scale",
            label: "thrust delivered over commanded".into(),
            nominal: 1.0,
            index: None,
        });
    }
    c
}
