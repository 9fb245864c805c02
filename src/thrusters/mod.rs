//! Cold-gas thrusters on the base: what the vocabulary's thruster effects
//! mean for one thruster (its axis, the share a common air supply leaves it)
//! and, in [`allocation`], how a lab turns a commanded body wrench into
//! valve duty cycles. Shared by the simulators and by any analysis that
//! models the wrench a base receives, so that both use one definition.
//!
//! The thruster-controlled phase of a run, delivered against commanded
//! wrench, is measured in [`measure`].

pub mod fit;
pub mod measure;

pub mod allocation;
pub mod pwm;

use crate::effects::ThrustAxis;
use crate::math::Vec2;

/// The axis of link 0 a thruster pushes along: the larger component of its
/// direction (x on a tie).
pub fn axis_of(direction: Vec2) -> ThrustAxis {
    if direction.x.abs() >= direction.y.abs() {
        ThrustAxis::X
    } else {
        ThrustAxis::Y
    }
}

/// The share of its own force each open thruster delivers when `n` valves
/// are open at once on one air supply (`thrust_valve_decay`):
/// max(0, 1 − m (n − n0)) for n > n0, else 1.
pub fn valve_share(n: usize, m: f64, n0: f64) -> f64 {
    let n = n as f64;
    if n > n0 { (1.0 - m * (n - n0)).max(0.0) } else { 1.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_fall_linearly_past_n0_and_stop_at_zero() {
        assert_eq!(valve_share(2, 0.1, 2.0), 1.0);
        assert!((valve_share(3, 0.1, 2.0) - 0.9).abs() < 1e-15);
        assert!((valve_share(5, 0.1, 2.0) - 0.7).abs() < 1e-15);
        assert_eq!(valve_share(8, 0.5, 1.0), 0.0);
        assert_eq!(valve_share(0, 0.5, 0.0), 1.0);
    }

    #[test]
    fn the_axis_is_the_larger_component() {
        assert_eq!(axis_of(Vec2::new(-1.0, 0.0)), ThrustAxis::X);
        assert_eq!(axis_of(Vec2::new(0.1, -0.9)), ThrustAxis::Y);
    }
}
