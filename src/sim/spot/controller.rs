//! The lab's base controller (Run_Initializer.m's PD gains, as its
//! Simulink diagram computes it each line): on the pose PhaseSpace gives,
//! e = setpoint − pose for x and y, and for the attitude the signed chord
//! 2 sin(Δ/2) of the wrapped difference Δ (the diagram's "Hough control":
//! ±|Ox_des − Ox|, the way that is shorter); the derivative is the change
//! of e since the previous line over baseRate, held at its last value when
//! e did not change (a repeated stamp); u = Kp e + Kd ė, each component
//! saturated (fields 2–4 are RED_*_Sat).

use super::scenario::Controller;

/// The PD's memory.
#[derive(Debug, Clone)]
pub struct LabPd {
    kp: [f64; 3],
    kd: [f64; 3],
    limit: [f64; 3],
    dt: f64,
    previous: Option<[f64; 3]>,
    rate: [f64; 3],
}

/// Wrap an angle to (−π, π].
pub fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(std::f64::consts::TAU);
    if w > std::f64::consts::PI {
        w - std::f64::consts::TAU
    } else {
        w
    }
}

impl LabPd {
    /// A controller with the scenario's gains, run every `dt` s (baseRate).
    pub fn new(c: &Controller, dt: f64) -> LabPd {
        LabPd {
            kp: c.kp,
            kd: c.kd,
            limit: [c.force_limit, c.force_limit, c.torque_limit],
            dt,
            previous: None,
            rate: [0.0; 3],
        }
    }

    /// The command (Fx, Fy in the Table frame, N; Tz, N m) for the measured
    /// pose `pose` (x, y, θ) and the setpoint `sp`.
    pub fn step(&mut self, pose: [f64; 3], sp: [f64; 3]) -> [f64; 3] {
        let e = [
            sp[0] - pose[0],
            sp[1] - pose[1],
            2.0 * (0.5 * wrap(sp[2] - pose[2])).sin(),
        ];
        let prev = self.previous.unwrap_or(e);
        let mut u = [0.0; 3];
        for i in 0..3 {
            let de = e[i] - prev[i];
            if de != 0.0 {
                self.rate[i] = de / self.dt;
            }
            u[i] = (self.kp[i] * e[i] + self.kd[i] * self.rate[i]).clamp(-self.limit[i], self.limit[i]);
        }
        self.previous = Some(e);
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pd() -> LabPd {
        let c = Controller {
            kp: [2.0, 2.0, 0.1],
            kd: [8.0, 8.0, 1.0],
            force_limit: 0.25,
            torque_limit: 0.025,
            command_lag_lines: 1,
            table: [3.5, 2.4],
            first_setpoint: [0.0; 3],
            setpoint_hold: [1.0, 2.0],
            margin: 0.5,
            attitude_step: 1.0,
        };
        LabPd::new(&c, 0.05)
    }

    #[test]
    fn the_derivative_holds_on_repeated_poses_and_the_command_saturates() {
        let mut c = pd();
        let sp = [1.0, 1.0, 0.0];
        // First line: no derivative yet.
        let u0 = c.step([0.99, 1.0, 0.0], sp);
        assert!((u0[0] - 2.0 * 0.01).abs() < 1e-15);
        // The base moves 1 mm toward the setpoint: ė = −0.001/0.05.
        let u1 = c.step([0.991, 1.0, 0.0], sp);
        assert!((u1[0] - (2.0 * 0.009 - 8.0 * 0.02)).abs() < 1e-12, "{u1:?}");
        // A repeated pose keeps the last derivative.
        let u2 = c.step([0.991, 1.0, 0.0], sp);
        assert_eq!(u1, u2);
        // Far away: saturated.
        assert_eq!(c.step([0.0, 0.0, 0.0], sp)[0], 0.25);
        // The attitude error takes the short way round: at −3.1 rad toward
        // +3.1 the error is −0.083 rad (through ±π), not +6.2.
        let mut c = pd();
        let u = c.step([0.0, 0.0, -3.1], [0.0, 0.0, 3.1]);
        let want = 0.1 * 2.0 * (0.5 * wrap(6.2)).sin();
        assert!((u[2] - want).abs() < 1e-15 && want < 0.0, "{} {want}", u[2]);
    }
}
