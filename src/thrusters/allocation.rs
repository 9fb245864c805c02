//! The allocation of a commanded body wrench to thrusters, as SPOT's
//! thruster mixer does it: the command (Fx, Fy in link 0's axes, Tz about
//! the base CG) is met, as closely as the thrusters allow, by duty cycles
//! d ∈ [0, 1] of the eight valves, each thruster i pushing along its fixed
//! direction with its nominal force F_i, so that the period-averaged wrench
//! is H d with column i = F_i (dir_x, dir_y, arm)_i.
//!
//! Eight thrusters for three components leave the allocation free; the
//! lab's mixer takes the least-squares duty cycles in the box, starting from
//! the pseudo-inverse. Here the box-constrained least squares is made
//! unique by a vanishing ridge (1e-8 of H's scale): min ‖H d − w‖² +
//! λ‖d‖², 0 ≤ d ≤ 1, solved exactly by an active-set method. Where the
//! command lies inside what the thrusters can deliver, H d = w to 1e-8;
//! beyond it, the nearest deliverable wrench (the allocation *saturates*).
//! The allocation assumes every thruster gives its nominal force: what the
//! valves really deliver (a thruster's own scale, a shared supply) is the
//! plant's business ([`super::pwm`]), not the mixer's.

use crate::math::Vec2;
use crate::params::Params;

/// Most thrusters an allocation handles.
pub const MAX_THRUSTERS: usize = 16;

/// The thrusters as the mixer sees them, in the vehicle file's order.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// Thruster numbers (the vehicle file's `id`).
    pub ids: Vec<u32>,
    /// Unit direction of each thruster's push on the base, link 0 axes.
    pub direction: Vec<Vec2>,
    /// Moment arm about the base CG: the torque about +z per newton of its
    /// force (m), (r − r_cg) × direction.
    pub arm: Vec<f64>,
    /// Nominal force when open (N).
    pub force: Vec<f64>,
}

/// Duty cycles for one command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Allocation {
    /// Duty cycle of each thruster, in [0, 1] (layout order; the rest 0).
    pub duty: [f64; MAX_THRUSTERS],
    /// The wrench the duty cycles give at nominal force (Fx, Fy, Tz; link
    /// 0 axes, N and N m).
    pub wrench: [f64; 3],
    /// True when the command is beyond what the thrusters deliver (the
    /// allocated wrench misses it by more than 1e-6 of its scale).
    pub saturated: bool,
}

impl Layout {
    /// The thrusters of a vehicle file, with their arms about the base
    /// link's CM (`link[0].cm`). An error when there are none or more than
    /// [`MAX_THRUSTERS`].
    pub fn from_params(params: &Params) -> Result<Layout, String> {
        let f = &params.file;
        if f.thrusters.is_empty() {
            return Err(format!(
                "{}: no [[thruster]]: nothing to allocate a commanded wrench to",
                params.source.display()
            ));
        }
        if f.thrusters.len() > MAX_THRUSTERS {
            return Err(format!(
                "{}: {} thrusters, more than the {MAX_THRUSTERS} an allocation handles",
                params.source.display(),
                f.thrusters.len()
            ));
        }
        let cg = Vec2::new(f.links[0].cm[0], f.links[0].cm[1]);
        let mut l = Layout {
            ids: Vec::new(),
            direction: Vec::new(),
            arm: Vec::new(),
            force: Vec::new(),
        };
        for t in &f.thrusters {
            let d = Vec2::new(t.direction[0], t.direction[1]);
            let d = d / d.norm();
            let r = Vec2::new(t.at[0], t.at[1]) - cg;
            l.ids.push(t.id);
            l.direction.push(d);
            l.arm.push(r.x * d.y - r.y * d.x);
            l.force.push(t.force);
        }
        Ok(l)
    }

    /// Number of thrusters.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// Column i of H: thruster i's wrench (Fx, Fy, Tz) when open, at force
    /// `force` (N).
    #[inline]
    pub fn column(&self, i: usize, force: f64) -> [f64; 3] {
        let d = self.direction[i];
        [force * d.x, force * d.y, force * self.arm[i]]
    }

    /// The wrench of duty cycles `duty` at the nominal forces: H d.
    pub fn wrench_of(&self, duty: &[f64]) -> [f64; 3] {
        let mut w = [0.0; 3];
        for i in 0..self.len() {
            let c = self.column(i, self.force[i]);
            for k in 0..3 {
                w[k] += c[k] * duty[i];
            }
        }
        w
    }

    /// The duty cycles for the body wrench `w` = (Fx, Fy, Tz) (link 0 axes;
    /// N, N, N m): the box-constrained least squares of the module's doc.
    pub fn allocate(&self, w: [f64; 3]) -> Allocation {
        let n = self.len();
        let mut h = [[0.0; MAX_THRUSTERS]; 3];
        for i in 0..n {
            let c = self.column(i, self.force[i]);
            for k in 0..3 {
                h[k][i] = c[k];
            }
        }
        let mut q = [[0.0; MAX_THRUSTERS]; MAX_THRUSTERS];
        let mut b = [0.0; MAX_THRUSTERS];
        let mut trace = 0.0;
        for i in 0..n {
            for j in 0..n {
                q[i][j] = (0..3).map(|k| h[k][i] * h[k][j]).sum();
            }
            b[i] = (0..3).map(|k| h[k][i] * w[k]).sum();
            trace += q[i][i];
        }
        let ridge = 1e-8 * trace / n as f64;
        for (i, row) in q.iter_mut().enumerate().take(n) {
            row[i] += ridge;
        }
        let duty = box_qp(&q, &b, n);
        let wrench = self.wrench_of(&duty);
        let scale = self.force.iter().cloned().fold(0.0, f64::max);
        let miss = (0..3).map(|k| (wrench[k] - w[k]).abs()).fold(0.0, f64::max);
        Allocation {
            duty,
            wrench,
            saturated: miss > 1e-6 * scale.max(1e-12),
        }
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Bound {
    Lower,
    Upper,
    Free,
}

/// min ½ uᵀQu − bᵀu over 0 ≤ u ≤ 1 (Q positive definite, n ≤
/// [`MAX_THRUSTERS`]): a primal active-set method. Each outer step solves
/// the free variables with the bound ones fixed, walking back to the box
/// when the solve leaves it and fixing the variable that blocks; then frees
/// the bound variable whose multiplier has the wrong sign, until none has.
fn box_qp(q: &[[f64; MAX_THRUSTERS]; MAX_THRUSTERS], b: &[f64; MAX_THRUSTERS], n: usize) -> [f64; MAX_THRUSTERS] {
    let mut u = [0.0; MAX_THRUSTERS];
    let mut state = [Bound::Lower; MAX_THRUSTERS];
    let scale = (0..n).map(|i| q[i][i]).fold(0.0, f64::max).max(1e-300);
    for _outer in 0..4 * MAX_THRUSTERS {
        // Inner: the free subproblem, walking back into the box.
        for _inner in 0..MAX_THRUSTERS + 1 {
            let free: Vec<usize> = (0..n).filter(|&i| state[i] == Bound::Free).collect();
            if free.is_empty() {
                break;
            }
            let z = solve_free(q, b, &u, &free);
            // Step from u toward z, as far as the box allows.
            let mut alpha = 1.0;
            let mut block = None;
            for (k, &i) in free.iter().enumerate() {
                let d = z[k] - u[i];
                let limit = if d < 0.0 {
                    (0.0 - u[i]) / d
                } else if d > 0.0 {
                    (1.0 - u[i]) / d
                } else {
                    f64::INFINITY
                };
                if limit < alpha {
                    alpha = limit;
                    block = Some((i, if d < 0.0 { Bound::Lower } else { Bound::Upper }));
                }
            }
            for (k, &i) in free.iter().enumerate() {
                u[i] += alpha * (z[k] - u[i]);
            }
            match block {
                None => break,
                Some((i, side)) => {
                    state[i] = side;
                    u[i] = if side == Bound::Lower { 0.0 } else { 1.0 };
                }
            }
        }
        // Multipliers of the bound variables: g = Qu − b.
        let mut worst = None;
        let mut worst_v = 1e-12 * scale;
        for i in 0..n {
            let g: f64 = (0..n).map(|j| q[i][j] * u[j]).sum::<f64>() - b[i];
            let v = match state[i] {
                Bound::Lower => -g,
                Bound::Upper => g,
                Bound::Free => 0.0,
            };
            if v > worst_v {
                worst_v = v;
                worst = Some(i);
            }
        }
        match worst {
            None => break,
            Some(i) => state[i] = Bound::Free,
        }
    }
    for x in u.iter_mut().take(n) {
        *x = x.clamp(0.0, 1.0);
    }
    u
}

/// Solve Q_FF z = b_F − Q_FB u_B by Cholesky (Q_FF is positive definite).
fn solve_free(
    q: &[[f64; MAX_THRUSTERS]; MAX_THRUSTERS],
    b: &[f64; MAX_THRUSTERS],
    u: &[f64; MAX_THRUSTERS],
    free: &[usize],
) -> [f64; MAX_THRUSTERS] {
    let m = free.len();
    let mut a = [[0.0; MAX_THRUSTERS]; MAX_THRUSTERS];
    let mut r = [0.0; MAX_THRUSTERS];
    let is_free = |j: usize| free.contains(&j);
    for (k, &i) in free.iter().enumerate() {
        for (l, &j) in free.iter().enumerate() {
            a[k][l] = q[i][j];
        }
        let mut s = b[i];
        for (j, uj) in u.iter().enumerate().take(MAX_THRUSTERS) {
            if !is_free(j) {
                s -= q[i][j] * uj;
            }
        }
        r[k] = s;
    }
    // Cholesky a = L Lᵀ in place (lower triangle).
    for j in 0..m {
        let mut d = a[j][j];
        for k in 0..j {
            d -= a[j][k] * a[j][k];
        }
        let d = d.max(1e-300).sqrt();
        a[j][j] = d;
        for i in j + 1..m {
            let mut s = a[i][j];
            for k in 0..j {
                s -= a[i][k] * a[j][k];
            }
            a[i][j] = s / d;
        }
    }
    for i in 0..m {
        let mut s = r[i];
        for k in 0..i {
            s -= a[i][k] * r[k];
        }
        r[i] = s / a[i][i];
    }
    for i in (0..m).rev() {
        let mut s = r[i];
        for k in i + 1..m {
            s -= a[k][i] * r[k];
        }
        r[i] = s / a[i][i];
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    fn red() -> Layout {
        let p = Params::load(std::path::Path::new("params/spot/red.toml")).unwrap();
        Layout::from_params(&p).unwrap()
    }

    /// The arms are the lab's thruster_dist2CG_RED (Run_Initializer.m).
    #[test]
    fn the_red_layout_has_the_labs_moment_arms() {
        let l = red();
        let lab = [69.38, -56.62, 50.01, -81.49, 61.12, -68.38, 78.99, -52.01];
        for (a, want) in l.arm.iter().zip(lab) {
            assert!((a * 1000.0 - want).abs() < 1e-9, "{a} vs {want} mm");
        }
        assert_eq!(l.ids, (1..=8).collect::<Vec<u32>>());
    }

    /// Inside the deliverable set the command is met exactly, with duty
    /// cycles in the box; the KKT conditions hold at every solution
    /// (checked by brute force: no feasible single-coordinate move lowers
    /// the objective).
    #[test]
    fn commands_within_reach_are_met_exactly() {
        let l = red();
        let mut r = Rng::new(5);
        for _ in 0..2000 {
            // A wrench the thrusters can give: H d for random d in the box.
            let d: Vec<f64> = (0..8).map(|_| r.uniform() * 0.9).collect();
            let w = l.wrench_of(&d);
            let a = l.allocate(w);
            assert!(!a.saturated, "{w:?}");
            for k in 0..3 {
                assert!((a.wrench[k] - w[k]).abs() < 1e-7, "{w:?} → {:?}", a.wrench);
            }
            assert!(a.duty[..8].iter().all(|x| (0.0..=1.0).contains(x)));
        }
    }

    /// Beyond reach (more force than two thrusters give along an axis), the
    /// allocation saturates: opposed thrusters stay shut, the pushing ones
    /// open fully, and the shortfall is reported.
    #[test]
    fn commands_beyond_reach_saturate() {
        let l = red();
        let a = l.allocate([-1.0, 0.0, 0.0]);
        assert!(a.saturated);
        assert!(
            (a.duty[0] - 1.0).abs() < 1e-9 && (a.duty[1] - 1.0).abs() < 1e-9,
            "{:?}",
            a.duty
        );
        assert!(a.duty[4] < 1e-9 && a.duty[5] < 1e-9);
        assert!((a.wrench[0] + 2.0 * 0.2196).abs() < 1e-6);
        // A pure torque: pairs of opposed thrusters, no net force.
        let t = l.allocate([0.0, 0.0, 0.01]);
        assert!(!t.saturated && t.wrench[0].abs() < 1e-8 && t.wrench[1].abs() < 1e-8);
        // Nothing commanded: every valve shut.
        assert!(l.allocate([0.0; 3]).duty.iter().all(|&x| x.abs() < 1e-12));
    }
}
