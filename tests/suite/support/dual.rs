//! Forward-mode dual numbers, nestable (`Dual<Dual<f64>>` gives mixed second
//! derivatives), over just the operations planar kinematics needs.

use std::ops::{Add, Mul, Neg, Sub};

/// A scalar the kinematics can be evaluated in.
pub trait Scalar: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Neg<Output = Self> {
    /// Lift a constant.
    fn cst(x: f64) -> Self;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;
    /// Scale by a constant.
    fn scale(self, k: f64) -> Self {
        self * Self::cst(k)
    }
}

impl Scalar for f64 {
    fn cst(x: f64) -> Self {
        x
    }
    fn sin(self) -> Self {
        f64::sin(self)
    }
    fn cos(self) -> Self {
        f64::cos(self)
    }
}

/// a + b ε with ε² = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dual<T> {
    /// Value.
    pub re: T,
    /// Derivative.
    pub eps: T,
}

impl<T: Scalar> Dual<T> {
    /// A variable with derivative seed `d`.
    pub fn new(re: T, eps: T) -> Self {
        Dual { re, eps }
    }
}

impl<T: Scalar> Add for Dual<T> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Dual {
            re: self.re + o.re,
            eps: self.eps + o.eps,
        }
    }
}
impl<T: Scalar> Sub for Dual<T> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Dual {
            re: self.re - o.re,
            eps: self.eps - o.eps,
        }
    }
}
impl<T: Scalar> Mul for Dual<T> {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        Dual {
            re: self.re * o.re,
            eps: self.re * o.eps + self.eps * o.re,
        }
    }
}
impl<T: Scalar> Neg for Dual<T> {
    type Output = Self;
    fn neg(self) -> Self {
        Dual {
            re: -self.re,
            eps: -self.eps,
        }
    }
}
impl<T: Scalar> Scalar for Dual<T> {
    fn cst(x: f64) -> Self {
        Dual {
            re: T::cst(x),
            eps: T::cst(0.0),
        }
    }
    fn sin(self) -> Self {
        Dual {
            re: self.re.sin(),
            eps: self.eps * self.re.cos(),
        }
    }
    fn cos(self) -> Self {
        Dual {
            re: self.re.cos(),
            eps: -(self.eps * self.re.sin()),
        }
    }
}

#[test]
fn nested_dual_gives_second_derivative() {
    // f(x) = sin(x) x → f'' = 2 cos x − x sin x
    let x0 = 0.7;
    let x = Dual::new(Dual::new(x0, 1.0), Dual::new(1.0, 0.0));
    let f = x.sin() * x;
    let f2 = f.eps.eps;
    assert!((f2 - (2.0 * x0.cos() - x0 * x0.sin())).abs() < 1e-14);
}
