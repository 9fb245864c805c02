//! The joint least squares over runs: the thrusters' scales grouped by a
//! model form (one scale, per axis, per axis and direction, per thruster)
//! common to every run, a table slope per day, each run's segments'
//! initial states already projected out of its normal equations.

use super::series::{N_SLOPE, NP, Normal};
use crate::stats::normal::solve_ridged;
use crate::thrusters::allocation::{Layout, MAX_THRUSTERS};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// How the thrusters' scales are grouped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Form {
    /// One scale for every thruster (`thrust_scale`).
    Scale,
    /// One per axis of link 0 (`thrust_axis_scale`).
    Axis,
    /// One per axis and direction (two thrusters each: `thruster_scale`).
    AxisDirection,
    /// One per thruster (`thruster_scale`).
    Thruster,
}

impl Form {
    /// Every form, simplest first.
    pub const ALL: [Form; 4] = [Form::Scale, Form::Axis, Form::AxisDirection, Form::Thruster];

    /// Its groups: a label and the thrusters (layout indices) of each.
    pub fn groups(self, layout: &Layout) -> Vec<(String, Vec<usize>)> {
        let n = layout.len();
        let key = |i: usize| -> String {
            let d = layout.direction[i];
            let axis = crate::thrusters::axis_of(d);
            let c = if axis == crate::effects::ThrustAxis::X {
                d.x
            } else {
                d.y
            };
            match self {
                Form::Scale => "all".into(),
                Form::Axis => axis.name().into(),
                Form::AxisDirection => format!("{}{}", if c >= 0.0 { "+" } else { "-" }, axis.name()),
                Form::Thruster => format!("thruster {}", layout.ids[i]),
            }
        };
        let mut out: Vec<(String, Vec<usize>)> = Vec::new();
        for i in 0..n {
            let k = key(i);
            match out.iter_mut().find(|g| g.0 == k) {
                Some(g) => g.1.push(i),
                None => out.push((k, vec![i])),
            }
        }
        out
    }
}

/// The map from local parameters (a run's thrusters and its day's slope) to
/// the global ones of a form.
#[derive(Debug, Clone)]
pub struct Map {
    /// Thrusters in the layout.
    pub nt: usize,
    /// Group of each thruster.
    pub group: [usize; MAX_THRUSTERS],
    /// Number of groups.
    pub ng: usize,
    /// Number of days.
    pub nd: usize,
}

impl Map {
    /// The map of `form` over `nd` days.
    pub fn new(form: Form, layout: &Layout, nd: usize) -> Map {
        let mut group = [0; MAX_THRUSTERS];
        let gs = form.groups(layout);
        for (g, (_, members)) in gs.iter().enumerate() {
            for &i in members {
                group[i] = g;
            }
        }
        Map {
            nt: layout.len(),
            group,
            ng: gs.len(),
            nd,
        }
    }

    /// Global parameters.
    pub fn len(&self) -> usize {
        self.ng + N_SLOPE * self.nd
    }

    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Global index of local parameter `i` of a run of day `day`.
    fn global(&self, i: usize, day: usize) -> Option<usize> {
        if i < self.nt {
            Some(self.group[i])
        } else if i < self.nt + N_SLOPE {
            Some(self.ng + N_SLOPE * day + (i - self.nt))
        } else {
            None
        }
    }

    /// The nominal model: every scale 1, level tables.
    pub fn prior(&self) -> DVector<f64> {
        DVector::from_fn(self.len(), |i, _| if i < self.ng { 1.0 } else { 0.0 })
    }

    /// A run's local parameters from the global ones.
    pub fn local(&self, th: &DVector<f64>, day: usize) -> [f64; NP] {
        let mut out = [0.0; NP];
        for (i, o) in out.iter_mut().enumerate().take(self.nt + N_SLOPE) {
            if let Some(g) = self.global(i, day) {
                *o = th[g];
            }
        }
        out
    }

    /// The global normal equations of the runs `use_run` (per run: its
    /// normal equations and its day).
    pub fn assemble(&self, runs: &[(&Normal, usize)], use_run: &dyn Fn(usize) -> bool) -> (DMatrix<f64>, DVector<f64>) {
        let p = self.len();
        let mut n = DMatrix::zeros(p, p);
        let mut b = DVector::zeros(p);
        let l = self.nt + N_SLOPE;
        for (r, (nr, day)) in runs.iter().enumerate() {
            if !use_run(r) {
                continue;
            }
            for i in 0..l {
                let gi = self.global(i, *day).unwrap();
                b[gi] += nr.b[i];
                for j in 0..l {
                    n[(gi, self.global(j, *day).unwrap())] += nr.n[i][j];
                }
            }
        }
        (n, b)
    }

    /// The least-squares fit over the runs `use_run`.
    pub fn fit(&self, runs: &[(&Normal, usize)], use_run: &dyn Fn(usize) -> bool) -> Option<DVector<f64>> {
        let (n, b) = self.assemble(runs, use_run);
        solve_ridged(&n, &b, &self.prior(), 1e-10)
    }
}

/// The nominal local parameters: every thruster at 1, level table.
pub fn nominal_local(nt: usize) -> [f64; NP] {
    let mut th = [0.0; NP];
    th[..nt].iter_mut().for_each(|x| *x = 1.0);
    th
}

/// Jackknife standard deviation of the rows of `samples` (one estimate
/// per left-out run), per parameter.
pub fn jackknife_sigma(samples: &[DVector<f64>]) -> Vec<f64> {
    let n = samples.len();
    if n < 2 {
        return vec![f64::NAN; samples.first().map_or(0, |s| s.len())];
    }
    (0..samples[0].len())
        .map(|i| crate::stats::robust::jackknife_sigma(&samples.iter().map(|s| s[i]).collect::<Vec<_>>()))
        .collect()
}

/// The least-squares multiplier k of the thrust part of a local model
/// `th` on one set of normal equations: how much of the modelled thrust
/// the data want, the slope part held (uᵀv / uᵀu, u the thrust part's
/// columns times `th`, v the data less the slope part).
pub fn thrust_multiplier(nrm: &Normal, th: &[f64; NP], nt: usize) -> Option<f64> {
    let (mut uu, mut uv) = (0.0, 0.0);
    for i in 0..nt {
        uv += th[i] * nrm.b[i];
        for j in 0..NP {
            let v = th[i] * nrm.n[i][j] * th[j];
            if j < nt {
                uu += v;
            } else {
                uv -= v;
            }
        }
    }
    (uu > 0.0).then(|| uv / uu)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;

    fn red() -> Layout {
        Layout::from_params(&Params::load(std::path::Path::new("params/spot/red.toml")).unwrap()).unwrap()
    }

    /// The forms group RED's eight thrusters 1, 2, 4, 8 ways, each
    /// thruster in exactly one group.
    #[test]
    fn forms_partition_the_thrusters() {
        let l = red();
        for (f, n) in Form::ALL.iter().zip([1, 2, 4, 8]) {
            let g = f.groups(&l);
            assert_eq!(g.len(), n, "{f:?}");
            let mut all: Vec<usize> = g.iter().flat_map(|x| x.1.clone()).collect();
            all.sort();
            assert_eq!(all, (0..8).collect::<Vec<_>>());
        }
        let ad = Form::AxisDirection.groups(&l);
        assert!(ad.iter().all(|g| g.1.len() == 2), "{ad:?}");
    }

    /// Known answer: two runs of two days, data made exactly from thruster
    /// scales (0.8 on the x thrusters, 1.1 on y) and a slope per day; the
    /// axis form recovers them, the one-scale form cannot.
    #[test]
    fn the_joint_fit_recovers_scales_and_slopes_per_day() {
        let l = red();
        let nt = l.len();
        let mut rng = crate::rng::Rng::new(3);
        let mut truth = [0.0; NP];
        for i in 0..nt {
            truth[i] = if crate::thrusters::axis_of(l.direction[i]) == crate::effects::ThrustAxis::X {
                0.8
            } else {
                1.1
            };
        }
        let mut runs = Vec::new();
        for day in 0..2 {
            let mut t = truth;
            t[nt] = 1e-3 * (day as f64 + 1.0);
            t[nt + 1] = -5e-4;
            let mut nrm = Normal::zero();
            for _ in 0..400 {
                let mut x = [0.0; NP];
                for v in x.iter_mut().take(nt + N_SLOPE) {
                    *v = rng.normal();
                }
                let y: f64 = (0..NP).map(|i| x[i] * t[i]).sum();
                for i in 0..NP {
                    for j in 0..NP {
                        nrm.n[i][j] += x[i] * x[j];
                    }
                    nrm.b[i] += x[i] * y;
                }
                nrm.c += y * y;
                nrm.rows += 1;
            }
            runs.push((nrm, day));
        }
        let refs: Vec<(&Normal, usize)> = runs.iter().map(|(n, d)| (n, *d)).collect();
        let m = Map::new(Form::Axis, &l, 2);
        let th = m.fit(&refs, &|_| true).unwrap();
        assert!((th[0] - 0.8).abs() < 1e-6 || (th[0] - 1.1).abs() < 1e-6);
        assert!((th[0] - th[1]).abs() > 0.29);
        assert!((th[m.ng] - 1e-3).abs() < 1e-8 && (th[m.ng + N_SLOPE] - 2e-3).abs() < 1e-8);
        let sse: f64 = refs.iter().map(|(n, d)| n.sse(&m.local(&th, *d))).sum();
        assert!(sse < 1e-9, "{sse}");
        let one = Map::new(Form::Scale, &l, 2);
        let t1 = one.fit(&refs, &|_| true).unwrap();
        let sse1: f64 = refs.iter().map(|(n, d)| n.sse(&one.local(&t1, *d))).sum();
        assert!(sse1 > 1.0, "{sse1}");
        // The multiplier of the true model is 1, of a model at half the thrust 2.
        let k = thrust_multiplier(&runs[0].0, &m.local(&th, 0), nt).unwrap();
        assert!((k - 1.0).abs() < 1e-6, "{k}");
    }
}
