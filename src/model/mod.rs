//! The planar free-floating dynamics model of thesis chapter 3
//! (Papadopoulos's barycentric-vector formulation), for a chain of any
//! number of links.
//!
//! A [`Model`] is built once per parameter set and assembly (locked joints,
//! braces) and is immutable. Per-sample evaluation goes through a
//! [`Workspace`], a fixed-size scratch area that never allocates:
//!
//! ```
//! use spacearm::model::{Model, Workspace, Assembly};
//! use spacearm::params::Params;
//! let params = Params::load("params/abv.toml".as_ref()).unwrap();
//! let model = Model::new(&params, &Assembly::default()).unwrap();
//! let mut ws = Workspace::new();
//! // q = (q1, q2), rates (θ̇, q̇1, q̇2), joint torques, no external force.
//! ws.update(&model, &[0.3, -0.2], &[0.1, 1.0, -0.5]);
//! let acc = ws.forward(&model, &[1.0, 0.5], &model.zero_force());
//! assert!(acc.cm.norm() < 1e-15); // no external force: the CM does not accelerate
//! ```
//!
//! Generalized coordinates are u = (⁰x_cm, ⁰y_cm, θ, q_1..q_n): the system
//! CM acceleration is expressed along the link 0 axes (conventions.md), θ
//! is the base attitude and q the free joint angles.

/// Run `$body` with `$N` bound to the body count as a constant, so that
/// per-sample loops have compile-time bounds (and unroll) for every chain
/// length up to [`MAX_BODIES`].
macro_rules! with_nb {
    ($nb:expr, $N:ident => $body:expr) => {
        match $nb {
            2 => {
                const $N: usize = 2;
                $body
            }
            3 => {
                const $N: usize = 3;
                $body
            }
            4 => {
                const $N: usize = 4;
                $body
            }
            5 => {
                const $N: usize = 5;
                $body
            }
            6 => {
                const $N: usize = 6;
                $body
            }
            7 => {
                const $N: usize = 7;
                $body
            }
            8 => {
                const $N: usize = 8;
                $body
            }
            n => unreachable!("a model has 2..=8 bodies, not {n}"),
        }
    };
}

mod barycentric;
pub mod batch;
mod chain;
mod forces;
mod kinematics;
mod workspace;

pub use barycentric::Barycentric;
pub use batch::{BatchError, BatchInputs, BatchModel, BatchOutputs, Isa, MAX_BATCH_JOINTS};
pub use chain::{Assembly, AssemblyError, Chain, ChainBody, LinkPlacement, Lock};
pub use forces::GenForce;
pub use kinematics::PointState;
pub use workspace::{Accel, Workspace};

use crate::math::{Vec2, cross, v2};
use crate::params::Params;

/// Most bodies (base + links) a model may have (defined with the vehicle
/// file, which refuses more: `params` sits below `model`).
pub use crate::params::MAX_BODIES;
/// Most free joints.
pub const MAX_JOINTS: usize = MAX_BODIES - 1;
/// Most generalized coordinates: x, y, θ and the joints.
pub const MAX_DOF: usize = MAX_BODIES + 2;

/// A point fixed to a body of the reduced chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyPoint {
    /// Reduced body index (0 = base).
    pub body: usize,
    /// Vector from the body's CM to the point, in the body frame (ᵏr_{k,p}, m).
    pub from_cm: Vec2,
}

/// A thruster, resolved onto the base.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thruster {
    /// Thruster id (thesis table 3.6).
    pub id: u32,
    /// Where the force acts.
    pub point: BodyPoint,
    /// Unit direction of the force on the vehicle, link 0 frame.
    pub direction: Vec2,
    /// Force when on (N).
    pub force: f64,
}

/// A free joint's drive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    /// 1-based joint index in the original vehicle.
    pub joint: usize,
    /// Torque constant k_τ (N m/A).
    pub torque_constant: f64,
    /// Current limit (A).
    pub current_limit: f64,
    /// Stall current (A), if known.
    pub stall_current: Option<f64>,
    /// No-load speed (rad/s), if known.
    pub no_load_speed: Option<f64>,
}

/// Errors from building a model.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// Assembly problem.
    #[error(transparent)]
    Assembly(#[from] AssemblyError),
}

/// The immutable dynamics model.
#[derive(Debug, Clone)]
pub struct Model {
    /// Number of bodies n+1.
    pub(crate) nb: usize,
    pub(crate) mass: [f64; MAX_BODIES],
    pub(crate) inertia: [f64; MAX_BODIES],
    pub(crate) total_mass: f64,
    /// ⁱv_ik: `vstar[i][k]`, body i frame.
    pub(crate) vstar: [[Vec2; MAX_BODIES]; MAX_BODIES],
    /// Constant diagonal dyadics D_ii.
    pub(crate) d_diag: [f64; MAX_BODIES],
    /// D_ij = α_ij cos Δ + β_ij sin Δ, Δ = ψ_j − ψ_i, for i < j.
    pub(crate) alpha: [[f64; MAX_BODIES]; MAX_BODIES],
    pub(crate) beta: [[f64; MAX_BODIES]; MAX_BODIES],
    /// Angle offset of each free joint (index 1..n).
    pub(crate) offset: [f64; MAX_BODIES],
    bary: Barycentric,
    chain: Chain,
    imu: BodyPoint,
    pucks: Vec<BodyPoint>,
    thrusters: Vec<Thruster>,
    drives: Vec<Drive>,
}

impl Model {
    /// Build the model of `params` assembled as `assembly`.
    pub fn new(params: &Params, assembly: &Assembly) -> Result<Model, ModelError> {
        let chain = Chain::build(params, assembly)?;
        let bary = Barycentric::from_bodies(&chain.bodies);
        let inertia: Vec<f64> = chain.bodies.iter().map(|b| b.inertia).collect();
        let mut m = Self::from_barycentric(bary, &inertia, &chain.joint_offset);
        let f = &params.file;
        m.imu = m.point_on_link_with(&chain, 0, v2(f.imu.at));
        m.pucks = f
            .pucks
            .iter()
            .map(|p| m.point_on_link_with(&chain, p.link, v2(p.at)))
            .collect();
        m.thrusters = f
            .thrusters
            .iter()
            .map(|t| {
                let d = v2(t.direction);
                Thruster {
                    id: t.id,
                    point: m.point_on_link_with(&chain, 0, v2(t.at)),
                    direction: d / d.norm(),
                    force: t.force,
                }
            })
            .collect();
        m.drives = chain
            .free_joints
            .iter()
            .map(|&j| {
                let js = &f.joints[j - 1];
                Drive {
                    joint: j,
                    torque_constant: js.torque_constant,
                    current_limit: js.current_limit,
                    stall_current: js.stall_current,
                    no_load_speed: js.no_load_speed,
                }
            })
            .collect();
        for (b, body) in chain.bodies.iter().enumerate() {
            debug_assert!((m.mass[b] - body.mass).abs() < 1e-12);
        }
        m.chain = chain;
        Ok(m)
    }

    /// Build the dynamic part of a model straight from barycentric vectors
    /// and inertias: used by [`Model::new`] and by the audit, which feeds in
    /// the thesis's published vectors. The result has no points, thrusters or
    /// drives.
    pub fn from_barycentric(bary: Barycentric, inertia: &[f64], joint_offset: &[f64]) -> Model {
        let nb = bary.n_bodies();
        assert!((2..=MAX_BODIES).contains(&nb), "a model has 2..={MAX_BODIES} bodies");
        assert_eq!(inertia.len(), nb);
        let mut mass = [0.0; MAX_BODIES];
        let mut inert = [0.0; MAX_BODIES];
        let mut vstar = [[Vec2::zeros(); MAX_BODIES]; MAX_BODIES];
        for i in 0..nb {
            mass[i] = bary.mass[i];
            inert[i] = inertia[i];
            for k in 0..nb {
                vstar[i][k] = bary.v(i, k);
            }
        }
        // ⁰D_ij = Σ_k m_k (⁰v_ik · ⁰v_jk) + δ_ij I_i (thesis §3.1.4.1). With
        // ⁰v_ik = R(ψ_i) ⁱv_ik the dot product is a·R(Δ)b =
        // cos Δ (a·b) − sin Δ (a×b), Δ = ψ_j − ψ_i.
        let mut d_diag = [0.0; MAX_BODIES];
        let mut alpha = [[0.0; MAX_BODIES]; MAX_BODIES];
        let mut beta = [[0.0; MAX_BODIES]; MAX_BODIES];
        for i in 0..nb {
            d_diag[i] = inert[i] + (0..nb).map(|k| mass[k] * vstar[i][k].norm_squared()).sum::<f64>();
            for j in i + 1..nb {
                let mut a = 0.0;
                let mut b = 0.0;
                for k in 0..nb {
                    a += mass[k] * vstar[i][k].dot(&vstar[j][k]);
                    b -= mass[k] * cross(vstar[i][k], vstar[j][k]);
                }
                alpha[i][j] = a;
                beta[i][j] = b;
            }
        }
        let mut offset = [0.0; MAX_BODIES];
        for (j, &o) in joint_offset.iter().enumerate().take(nb) {
            offset[j] = o;
        }
        let chain = Chain {
            bodies: Vec::new(),
            joint_offset: joint_offset.to_vec(),
            free_joints: (1..nb).collect(),
            placement: Vec::new(),
        };
        Model {
            nb,
            mass,
            inertia: inert,
            total_mass: bary.total_mass,
            vstar,
            d_diag,
            alpha,
            beta,
            offset,
            bary,
            chain,
            imu: BodyPoint {
                body: 0,
                from_cm: Vec2::zeros(),
            },
            pucks: Vec::new(),
            thrusters: Vec::new(),
            drives: Vec::new(),
        }
    }

    fn point_on_link_with(&self, chain: &Chain, link: usize, at: Vec2) -> BodyPoint {
        let pl = chain.placement[link];
        let p_body = pl.to_body(at);
        BodyPoint {
            body: pl.body,
            from_cm: p_body - chain.bodies[pl.body].cm,
        }
    }

    /// A point given in an *original* link's frame (as in a parameter file),
    /// resolved onto the reduced chain. Panics if `link` is out of range.
    pub fn point_on_link(&self, link: usize, at: Vec2) -> BodyPoint {
        self.point_on_link_with(&self.chain, link, at)
    }

    /// The origin of link 0's frame (the base's geometric centre), as a point.
    pub fn base_origin(&self) -> BodyPoint {
        self.point_on_link(0, Vec2::zeros())
    }

    /// The CM of a reduced body, as a point.
    pub fn body_cm(&self, body: usize) -> BodyPoint {
        BodyPoint {
            body,
            from_cm: Vec2::zeros(),
        }
    }

    /// Number of free joints n.
    pub fn n_joints(&self) -> usize {
        self.nb - 1
    }

    /// Number of bodies n+1.
    pub fn n_bodies(&self) -> usize {
        self.nb
    }

    /// Number of generalized coordinates n+3.
    pub fn n_dof(&self) -> usize {
        self.nb + 2
    }

    /// Total mass M (kg).
    pub fn total_mass(&self) -> f64 {
        self.total_mass
    }

    /// Mass of a reduced body (kg).
    pub fn mass(&self, body: usize) -> f64 {
        self.mass[body]
    }

    /// I_zz of a reduced body about its CM (kg m²).
    pub fn inertia(&self, body: usize) -> f64 {
        self.inertia[body]
    }

    /// The mass distribution and barycentric vectors.
    pub fn barycentric(&self) -> &Barycentric {
        &self.bary
    }

    /// The reduced chain (bodies and placements).
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The IMU's sensing point.
    pub fn imu(&self) -> BodyPoint {
        self.imu
    }

    /// The air-bearing puck points.
    pub fn pucks(&self) -> &[BodyPoint] {
        &self.pucks
    }

    /// All thrusters.
    pub fn thrusters(&self) -> &[Thruster] {
        &self.thrusters
    }

    /// A thruster by id.
    pub fn thruster(&self, id: u32) -> Option<&Thruster> {
        self.thrusters.iter().find(|t| t.id == id)
    }

    /// The drives of the free joints, in chain order.
    pub fn drives(&self) -> &[Drive] {
        &self.drives
    }

    /// 1-based original joint index of each free joint.
    pub fn free_joints(&self) -> &[usize] {
        &self.chain.free_joints
    }

    /// A zero generalized force of the right size.
    pub fn zero_force(&self) -> GenForce {
        GenForce::zero(self.n_dof())
    }
}
