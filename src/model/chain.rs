//! From a parameter file to the chain of rigid bodies the model works on.
//!
//! Two things happen here, before any barycentric vector is computed:
//!
//! 1. **Composite links.** Extra bodies and the braces an experiment asks for
//!    are fixed to their link: masses add, the CM moves to the mass-weighted
//!    mean, and the inertia about the new CM follows the parallel-axis
//!    theorem, I = Σ (I_i + m_i |p_i − p_cm|²).
//! 2. **Locked joints.** A locked joint k welds link k to link k−1 at the
//!    locked angle. The welded body keeps link k−1's frame, so the base
//!    frame never changes. A free joint after a welded link meets it at a
//!    fixed extra angle, kept as a per-joint angle offset.
//!
//! A joint's `zero` (parameter file, rad) adds to its angle: link k's frame
//! is rotated by q_k + zero_k from link k−1's, for a free joint through the
//! same per-joint angle offset, for a locked one in the weld.
//!
//! The result is a chain of n+1 bodies joined by n free joints. Every point
//! given on an original link (IMU, pucks, thrusters) is re-expressed on its
//! reduced body through [`LinkPlacement`].

use crate::math::{Vec2, rotate, v2};
use crate::params::{BodySpec, Params};

/// A rigid body of the reduced chain, in its own frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainBody {
    /// Mass (kg).
    pub mass: f64,
    /// I_zz about its CM (kg m²).
    pub inertia: f64,
    /// CM in the body frame, from the frame origin (m).
    pub cm: Vec2,
    /// The next free joint (or the end point, for the last body), from the
    /// frame origin (m).
    pub next: Vec2,
}

/// Where an original link's frame sits inside its reduced body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkPlacement {
    /// Index of the reduced body.
    pub body: usize,
    /// Rotation of the link frame relative to the body frame (rad).
    pub angle: f64,
    /// Origin of the link frame in the body frame (m).
    pub origin: Vec2,
}

impl LinkPlacement {
    /// Express a point given in the original link's frame in the body frame.
    pub fn to_body(&self, p: Vec2) -> Vec2 {
        self.origin + rotate(self.angle, p)
    }
}

/// A locked joint: its 1-based index and the angle it is held at (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lock {
    /// Joint index, 1..=N.
    pub joint: usize,
    /// The held angle q_joint (rad).
    pub angle: f64,
}

/// How the vehicle is assembled for one experiment: which joints are
/// locked, and which named braces are attached.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Assembly {
    /// Locked joints.
    pub locks: Vec<Lock>,
    /// Names of `[[brace]]` bodies to attach.
    pub braces: Vec<String>,
}

/// Errors from assembling the chain.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum AssemblyError {
    /// A lock names a joint that does not exist.
    #[error("joint {joint} cannot be locked: the vehicle has joints 1..={n}")]
    NoSuchJoint {
        /// The requested joint.
        joint: usize,
        /// Number of joints.
        n: usize,
    },
    /// A lock angle is not finite.
    #[error("joint {joint} lock angle {angle} is not finite")]
    BadAngle {
        /// The joint.
        joint: usize,
        /// The angle.
        angle: f64,
    },
    /// A brace name not found in the parameter file.
    #[error("no [[brace]] named \"{name}\" in the parameter file")]
    NoSuchBrace {
        /// The requested brace.
        name: String,
    },
    /// Every joint is locked: the system is a single rigid body.
    #[error("every joint is locked; at least one joint must stay free")]
    AllLocked,
    /// The same joint locked twice.
    #[error("joint {joint} is locked twice")]
    DuplicateLock {
        /// The joint.
        joint: usize,
    },
}

/// The reduced chain.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// Bodies 0..=n; body 0 is the base.
    pub bodies: Vec<ChainBody>,
    /// For each free joint 1..=n (index 0 unused, kept 0): the fixed angle
    /// added to q between the previous body's frame and this body's frame
    /// (the joint's `zero`, plus the angle of a welded link before it).
    pub joint_offset: Vec<f64>,
    /// For each free joint (0-based position in the reduced chain), the
    /// 1-based joint index of the original vehicle.
    pub free_joints: Vec<usize>,
    /// For each original link 0..=N, where its frame sits.
    pub placement: Vec<LinkPlacement>,
}

struct Lump {
    mass: f64,
    first: Vec2, // Σ m p
    second: f64, // Σ (I + m |p|²) about the body frame origin
}

impl Lump {
    fn new() -> Self {
        Lump {
            mass: 0.0,
            first: Vec2::zeros(),
            second: 0.0,
        }
    }
    fn add(&mut self, mass: f64, inertia: f64, at: Vec2) {
        self.mass += mass;
        self.first += mass * at;
        self.second += inertia + mass * at.norm_squared();
    }
    fn finish(&self, next: Vec2) -> ChainBody {
        let cm = self.first / self.mass;
        ChainBody {
            mass: self.mass,
            inertia: self.second - self.mass * cm.norm_squared(),
            cm,
            next,
        }
    }
}

impl Chain {
    /// Assemble the reduced chain for `params` and `assembly`.
    pub fn build(params: &Params, assembly: &Assembly) -> Result<Chain, AssemblyError> {
        let f = &params.file;
        let n = f.links.len() - 1;
        let mut locked: Vec<Option<f64>> = vec![None; n + 1];
        for l in &assembly.locks {
            if l.joint == 0 || l.joint > n {
                return Err(AssemblyError::NoSuchJoint { joint: l.joint, n });
            }
            if !l.angle.is_finite() {
                return Err(AssemblyError::BadAngle {
                    joint: l.joint,
                    angle: l.angle,
                });
            }
            if locked[l.joint].is_some() {
                return Err(AssemblyError::DuplicateLock { joint: l.joint });
            }
            locked[l.joint] = Some(l.angle);
        }
        if (1..=n).all(|j| locked[j].is_some()) {
            return Err(AssemblyError::AllLocked);
        }
        // Bodies attached to each original link (extra bodies always, braces on request).
        let mut attached: Vec<Vec<&BodySpec>> = vec![Vec::new(); n + 1];
        for b in &f.extra_bodies {
            attached[b.link].push(b);
        }
        for name in &assembly.braces {
            let b = params
                .brace(name)
                .ok_or_else(|| AssemblyError::NoSuchBrace { name: name.clone() })?;
            attached[b.link].push(b);
        }

        let mut placement = Vec::with_capacity(n + 1);
        let mut lumps: Vec<Lump> = Vec::new();
        let mut joint_offset = vec![0.0];
        let mut free_joints = Vec::new();
        let mut nexts: Vec<Vec2> = Vec::new(); // attachment point of the next free joint, per body

        for k in 0..=n {
            let link = &f.links[k];
            let p = if k == 0 {
                lumps.push(Lump::new());
                LinkPlacement {
                    body: 0,
                    angle: 0.0,
                    origin: Vec2::zeros(),
                }
            } else {
                let prev: LinkPlacement = placement[k - 1];
                let joint_at = prev.to_body(v2(f.links[k - 1].next));
                let zero = f.joints.get(k - 1).map_or(0.0, |j| j.zero);
                match locked[k] {
                    Some(a) => LinkPlacement {
                        body: prev.body,
                        angle: prev.angle + a + zero,
                        origin: joint_at,
                    },
                    None => {
                        // A new body starts; the previous one ends at this joint.
                        nexts.push(joint_at);
                        lumps.push(Lump::new());
                        joint_offset.push(prev.angle + zero);
                        free_joints.push(k);
                        LinkPlacement {
                            body: lumps.len() - 1,
                            angle: 0.0,
                            origin: Vec2::zeros(),
                        }
                    }
                }
            };
            let lump = lumps.last_mut().expect("a body exists");
            lump.add(link.mass, link.inertia, p.to_body(v2(link.cm)));
            for b in &attached[k] {
                lump.add(b.mass, b.inertia, p.to_body(v2(b.cm)));
            }
            placement.push(p);
        }
        // The last body ends at the last link's end point.
        let last = placement[n];
        nexts.push(last.to_body(v2(f.links[n].next)));

        let bodies = lumps.iter().zip(nexts.iter()).map(|(l, &nx)| l.finish(nx)).collect();
        Ok(Chain {
            bodies,
            joint_offset,
            free_joints,
            placement,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn abv() -> Params {
        Params::load(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/params/abv.toml"))).unwrap()
    }

    #[test]
    fn free_chain_is_the_links() {
        let p = abv();
        let c = Chain::build(&p, &Assembly::default()).unwrap();
        assert_eq!(c.bodies.len(), 3);
        assert_eq!(c.free_joints, vec![1, 2]);
        assert!((c.bodies[1].cm - Vec2::new(0.128, 0.0047)).norm() < 1e-15);
        assert!((c.bodies[0].next - Vec2::new(0.193, 0.0)).norm() < 1e-15);
        assert!((c.bodies[1].inertia - 0.0135).abs() < 1e-15);
    }

    /// Welding conserves mass and first moment: the composite CM is the
    /// mass-weighted mean of the parts.
    #[test]
    fn locked_brace_chain_conserves_mass_and_moment() {
        let p = abv();
        let q2 = 0.3;
        let asm = Assembly {
            locks: vec![Lock { joint: 2, angle: q2 }],
            braces: vec!["brace".into()],
        };
        let c = Chain::build(&p, &asm).unwrap();
        assert_eq!(c.bodies.len(), 2);
        let m = 4.189 + 3.518 + 0.5;
        assert!((c.bodies[1].mass - m).abs() < 1e-12);
        let j2 = Vec2::new(0.210, 0.0);
        let cm2 = j2 + rotate(q2, Vec2::new(0.153, 0.0));
        let first = 4.189 * Vec2::new(0.128, 0.0047) + 3.518 * cm2 + 0.5 * Vec2::new(0.210, 0.0);
        assert!((c.bodies[1].cm - first / m).norm() < 1e-12);
        // End point moved with link 2.
        assert!((c.bodies[1].next - (j2 + rotate(q2, Vec2::new(0.210, 0.0)))).norm() < 1e-12);
    }

    #[test]
    fn bad_assembly_is_refused() {
        let p = abv();
        let e = Chain::build(
            &p,
            &Assembly {
                locks: vec![Lock { joint: 3, angle: 0.0 }],
                braces: vec![],
            },
        )
        .unwrap_err();
        assert_eq!(e, AssemblyError::NoSuchJoint { joint: 3, n: 2 });
        let e = Chain::build(
            &p,
            &Assembly {
                locks: vec![],
                braces: vec!["nope".into()],
            },
        )
        .unwrap_err();
        assert!(matches!(e, AssemblyError::NoSuchBrace { .. }));
        let e = Chain::build(
            &p,
            &Assembly {
                locks: vec![Lock { joint: 1, angle: 0.0 }, Lock { joint: 2, angle: 0.0 }],
                braces: vec![],
            },
        )
        .unwrap_err();
        assert_eq!(e, AssemblyError::AllLocked);
    }
}
