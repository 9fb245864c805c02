//! What the valves deliver over one PWM period: every valve opens at the
//! period's start and closes after its duty cycle (the lab's Teensy fires
//! them so), so the number open at once falls step by step as they close.
//! With one air supply each open thruster then gives its force times the
//! share [`super::valve_share`] leaves it for that many valves
//! (`thrust_valve_decay`), times its own scale (`thruster_scale`,
//! `thrust_axis_scale`, `thrust_scale`). A valve told to open for less than
//! its shortest opening either stays shut or opens for that shortest time
//! ([`MinPulse`]).
//!
//! [`Period::pieces`] gives the piecewise-constant force of each thruster
//! (what a simulator integrates), [`Period::mean_wrench`] their average over
//! the period (what a model of the delivered wrench compares with the
//! command).

use super::allocation::{Layout, MAX_THRUSTERS};

/// What a valve does with a pulse shorter than its shortest opening.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MinPulse {
    /// It stays shut (the lab's mixer drops such pulses).
    Drop,
    /// It opens for the shortest opening.
    Stretch,
}

/// The valves' physics beyond the nominal forces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Valves {
    /// PWM period (s).
    pub period: f64,
    /// Each thruster's delivered / nominal force (layout order).
    pub scale: [f64; MAX_THRUSTERS],
    /// One supply: (m, n0) of `thrust_valve_decay`, if any.
    pub decay: Option<(f64, f64)>,
    /// Shortest opening (s; 0: none).
    pub min_pulse: f64,
    /// What a shorter pulse does.
    pub min_pulse_rule: MinPulse,
}

impl Valves {
    /// Nominal valves: every thruster at its nominal force, no shared
    /// supply, no shortest opening.
    pub fn nominal(period: f64) -> Valves {
        Valves {
            period,
            scale: [1.0; MAX_THRUSTERS],
            decay: None,
            min_pulse: 0.0,
            min_pulse_rule: MinPulse::Drop,
        }
    }
}

/// One PWM period's valve openings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Period {
    /// How long each valve is open from the period's start (s).
    pub open: [f64; MAX_THRUSTERS],
    n: usize,
}

impl Period {
    /// The openings for duty cycles `duty` (layout order, `n` thrusters).
    pub fn new(duty: &[f64], n: usize, v: &Valves) -> Period {
        let mut open = [0.0; MAX_THRUSTERS];
        for i in 0..n {
            let t = duty[i].clamp(0.0, 1.0) * v.period;
            open[i] = if t > 0.0 && t < v.min_pulse {
                match v.min_pulse_rule {
                    MinPulse::Drop => 0.0,
                    MinPulse::Stretch => v.min_pulse.min(v.period),
                }
            } else {
                t
            };
        }
        Period { open, n }
    }

    /// The period in pieces of constant force: `out(t0, t1, force)` for
    /// each piece [t0, t1) from the period's start, with each thruster's
    /// delivered force (N, layout order; 0 when shut). Pieces with no valve
    /// open are reported too (all forces 0), so that they tile the period.
    pub fn pieces(&self, layout: &Layout, v: &Valves, mut out: impl FnMut(f64, f64, &[f64; MAX_THRUSTERS])) {
        let n = self.n;
        let mut edges = [0.0; MAX_THRUSTERS + 2];
        let mut m = 0;
        edges[m] = 0.0;
        m += 1;
        let mut closes: [f64; MAX_THRUSTERS] = [0.0; MAX_THRUSTERS];
        closes[..n].copy_from_slice(&self.open[..n]);
        closes[..n].sort_by(|a, b| a.total_cmp(b));
        for &c in &closes[..n] {
            if c > edges[m - 1] && c < v.period {
                edges[m] = c;
                m += 1;
            }
        }
        edges[m] = v.period;
        m += 1;
        for s in 0..m - 1 {
            let (t0, t1) = (edges[s], edges[s + 1]);
            let mut f = [0.0; MAX_THRUSTERS];
            let open: usize = (0..n).filter(|&i| self.open[i] > t0).count();
            let share = match v.decay {
                Some((mm, n0)) => super::valve_share(open, mm, n0),
                None => 1.0,
            };
            for i in 0..n {
                if self.open[i] > t0 {
                    f[i] = layout.force[i] * v.scale[i] * share;
                }
            }
            out(t0, t1, &f);
        }
    }

    /// The wrench (Fx, Fy, Tz; link 0 axes) the valves deliver averaged
    /// over the period.
    pub fn mean_wrench(&self, layout: &Layout, v: &Valves) -> [f64; 3] {
        let mut w = [0.0; 3];
        self.pieces(layout, v, |t0, t1, f| {
            for i in 0..layout.len() {
                let c = layout.column(i, f[i]);
                for k in 0..3 {
                    w[k] += c[k] * (t1 - t0);
                }
            }
        });
        w.map(|x| x / v.period)
    }

    /// Valves open at the period's start.
    pub fn open_count(&self) -> usize {
        self.open[..self.n].iter().filter(|&&t| t > 0.0).count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;

    fn red() -> Layout {
        Layout::from_params(&Params::load(std::path::Path::new("params/spot/red.toml")).unwrap()).unwrap()
    }

    /// Nominal valves deliver H d over the period: the mixer's wrench.
    #[test]
    fn nominal_valves_deliver_the_allocated_wrench() {
        let l = red();
        let v = Valves::nominal(0.2);
        let a = l.allocate([0.05, -0.1, 0.004]);
        let w = Period::new(&a.duty, l.len(), &v).mean_wrench(&l, &v);
        for k in 0..3 {
            assert!((w[k] - a.wrench[k]).abs() < 1e-12, "{w:?} vs {:?}", a.wrench);
        }
    }

    /// A shared supply: with three valves open for the whole period and
    /// n0 = 2, each gives 1 − m of its force; as valves close the others
    /// recover (exact piecewise integral).
    #[test]
    fn a_shared_supply_costs_thrust_while_many_valves_are_open() {
        let l = red();
        let mut v = Valves::nominal(0.2);
        v.decay = Some((0.1, 2.0));
        let mut duty = [0.0; MAX_THRUSTERS];
        duty[0] = 1.0;
        duty[1] = 1.0;
        duty[2] = 0.5;
        let p = Period::new(&duty, 8, &v);
        let w = p.mean_wrench(&l, &v);
        // Thrusters 1, 2 (−x): 0.9 of the force for the first half, full after.
        let fx = -2.0 * 0.2196 * (0.5 * 0.9 + 0.5);
        assert!((w[0] - fx).abs() < 1e-12, "{} vs {fx}", w[0]);
        // Thruster 3 (+y) is open only in the first half, at 0.9.
        assert!((w[1] - 0.2825 * 0.5 * 0.9).abs() < 1e-12);
    }

    /// The shortest opening drops or stretches a short pulse.
    #[test]
    fn short_pulses_are_dropped_or_stretched() {
        let mut v = Valves::nominal(0.2);
        v.min_pulse = 0.007;
        let mut duty = [0.0; MAX_THRUSTERS];
        duty[0] = 0.02; // 4 ms
        duty[1] = 0.5;
        let p = Period::new(&duty, 8, &v);
        assert_eq!(p.open[0], 0.0);
        assert!((p.open[1] - 0.1).abs() < 1e-15);
        v.min_pulse_rule = MinPulse::Stretch;
        assert!((Period::new(&duty, 8, &v).open[0] - 0.007).abs() < 1e-15);
    }
}
