//! Units of the logger columns and their conversion to SI.
//!
//! This is the only place where a recording's units are converted
//! (conventions.md: g = 9.80665 m/s², 1 lbf = 4.4482216 N, deg = π/180).
//! A column's value is converted as `si = raw · mul / div`: factors that are
//! the reciprocal of a whole number (mm, ms, ...) divide by that number, so
//! that e.g. −126.34566182438145 mm becomes exactly the decimal
//! −0.12634566182438145 m that a reader of the text expects.

use std::f64::consts::PI;

/// Standard gravity g (m/s²).
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// Newtons in one pound-force (N/lbf).
pub const NEWTONS_PER_LBF: f64 = 4.4482216;

/// Radians in one degree.
pub const RAD_PER_DEG: f64 = PI / 180.0;

/// Metres in one inch.
pub const METRES_PER_INCH: f64 = 0.0254;

/// The physical dimension of a column; it decides which units are allowed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dimension {
    /// Time (s).
    Time,
    /// Length (m).
    Length,
    /// Plane angle (rad).
    Angle,
    /// Angular rate (rad/s).
    Rate,
    /// Linear acceleration or specific force (m/s²).
    Acceleration,
    /// Force (N).
    Force,
    /// Electric current (A).
    Current,
    /// Torque (N m).
    Torque,
}

impl Dimension {
    /// The units a column of this dimension may be written in, SI first.
    pub fn units(self) -> &'static [Unit] {
        use Unit::*;
        match self {
            Dimension::Time => &[S, Ms, Us],
            Dimension::Length => &[M, Mm, Cm, In],
            Dimension::Angle => &[Rad, Deg],
            Dimension::Rate => &[RadPerS, DegPerS],
            Dimension::Acceleration => &[MPerS2, G, MilliG],
            Dimension::Force => &[N, Lbf],
            Dimension::Current => &[A, MilliA],
            Dimension::Torque => &[Nm, NMm],
        }
    }

    /// The allowed unit names, comma-separated (for messages).
    pub fn unit_list(self) -> String {
        self.units().iter().map(|u| u.name()).collect::<Vec<_>>().join(", ")
    }
}

/// A unit a logger column may be written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Unit {
    /// Second.
    S,
    /// Millisecond.
    Ms,
    /// Microsecond.
    Us,
    /// Metre.
    M,
    /// Millimetre.
    Mm,
    /// Centimetre.
    Cm,
    /// Inch.
    In,
    /// Radian.
    Rad,
    /// Degree.
    Deg,
    /// Radian per second.
    RadPerS,
    /// Degree per second.
    DegPerS,
    /// Metre per second squared.
    MPerS2,
    /// Standard gravity.
    G,
    /// Thousandth of standard gravity.
    MilliG,
    /// Newton.
    N,
    /// Pound-force.
    Lbf,
    /// Ampere.
    A,
    /// Milliampere.
    MilliA,
    /// Newton metre.
    Nm,
    /// Newton millimetre.
    NMm,
}

/// Every unit, for name lookup.
const ALL_UNITS: [Unit; 20] = [
    Unit::S,
    Unit::Ms,
    Unit::Us,
    Unit::M,
    Unit::Mm,
    Unit::Cm,
    Unit::In,
    Unit::Rad,
    Unit::Deg,
    Unit::RadPerS,
    Unit::DegPerS,
    Unit::MPerS2,
    Unit::G,
    Unit::MilliG,
    Unit::N,
    Unit::Lbf,
    Unit::A,
    Unit::MilliA,
    Unit::Nm,
    Unit::NMm,
];

impl Unit {
    /// The unit's name as written in a column map (`"deg/s"`, `"m/s^2"`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Unit::S => "s",
            Unit::Ms => "ms",
            Unit::Us => "us",
            Unit::M => "m",
            Unit::Mm => "mm",
            Unit::Cm => "cm",
            Unit::In => "in",
            Unit::Rad => "rad",
            Unit::Deg => "deg",
            Unit::RadPerS => "rad/s",
            Unit::DegPerS => "deg/s",
            Unit::MPerS2 => "m/s^2",
            Unit::G => "g",
            Unit::MilliG => "mg",
            Unit::N => "N",
            Unit::Lbf => "lbf",
            Unit::A => "A",
            Unit::MilliA => "mA",
            Unit::Nm => "N m",
            Unit::NMm => "N mm",
        }
    }

    /// Look a unit up by its exact (case-sensitive) name.
    pub fn from_name(name: &str) -> Option<Unit> {
        ALL_UNITS.iter().copied().find(|u| u.name() == name)
    }

    /// The unit's dimension.
    pub fn dimension(self) -> Dimension {
        match self {
            Unit::S | Unit::Ms | Unit::Us => Dimension::Time,
            Unit::M | Unit::Mm | Unit::Cm | Unit::In => Dimension::Length,
            Unit::Rad | Unit::Deg => Dimension::Angle,
            Unit::RadPerS | Unit::DegPerS => Dimension::Rate,
            Unit::MPerS2 | Unit::G | Unit::MilliG => Dimension::Acceleration,
            Unit::N | Unit::Lbf => Dimension::Force,
            Unit::A | Unit::MilliA => Dimension::Current,
            Unit::Nm | Unit::NMm => Dimension::Torque,
        }
    }

    /// The conversion of a value in this unit to SI.
    pub fn scale(self) -> Scale {
        let (mul, div) = match self {
            Unit::S | Unit::M | Unit::Rad | Unit::RadPerS | Unit::MPerS2 | Unit::N | Unit::A | Unit::Nm => (1.0, 1.0),
            Unit::Ms | Unit::Mm | Unit::MilliA | Unit::NMm => (1.0, 1000.0),
            Unit::Us => (1.0, 1.0e6),
            Unit::Cm => (1.0, 100.0),
            Unit::In => (METRES_PER_INCH, 1.0),
            Unit::Deg | Unit::DegPerS => (RAD_PER_DEG, 1.0),
            Unit::G => (STANDARD_GRAVITY, 1.0),
            Unit::MilliG => (STANDARD_GRAVITY, 1000.0),
            Unit::Lbf => (NEWTONS_PER_LBF, 1.0),
        };
        Scale { mul, div }
    }
}

impl std::fmt::Display for Unit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A linear conversion to SI: `si = raw · mul / div`, and back
/// `raw = si · div / mul`. `mul` carries the sign (frame flips, `sign = -1`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scale {
    /// Multiplier (may be negative).
    pub mul: f64,
    /// Divisor (positive; a whole number for the decimal prefixes).
    pub div: f64,
}

impl Scale {
    /// The identity conversion.
    pub const IDENTITY: Scale = Scale { mul: 1.0, div: 1.0 };

    /// Convert a raw column value to SI.
    #[inline]
    pub fn to_si(self, raw: f64) -> f64 {
        raw * self.mul / self.div
    }

    /// Convert an SI value back to the column's unit and sign.
    #[inline]
    pub fn from_si(self, si: f64) -> f64 {
        si * self.div / self.mul
    }

    /// The same conversion multiplied by `factor` (e.g. −1 for a frame flip).
    pub fn times(self, factor: f64) -> Scale {
        Scale {
            mul: self.mul * factor,
            div: self.div,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_unit_name_round_trips_and_belongs_to_its_dimension() {
        for u in ALL_UNITS {
            assert_eq!(Unit::from_name(u.name()), Some(u));
            assert!(u.dimension().units().contains(&u), "{u}");
        }
        assert_eq!(Unit::from_name("furlong"), None);
        assert_eq!(Unit::from_name("MM"), None);
    }

    #[test]
    fn conversion_factors_match_the_conventions() {
        assert_eq!(Unit::G.scale().to_si(1.0), 9.80665);
        assert_eq!(Unit::Lbf.scale().to_si(1.0), 4.4482216);
        assert_eq!(Unit::Deg.scale().to_si(180.0), PI);
        assert_eq!(Unit::Mm.scale().to_si(-126.34566182438145), -0.12634566182438145);
        assert_eq!(Unit::Ms.scale().to_si(1500.0), 1.5);
        assert_eq!(Unit::Us.scale().to_si(2.0e6), 2.0);
        assert_eq!(Unit::In.scale().to_si(1.0), 0.0254);
        assert!((Unit::MilliG.scale().to_si(1000.0) - 9.80665).abs() < 1e-15);
        assert_eq!(Unit::MilliA.scale().to_si(900.0), 0.9);
    }

    #[test]
    fn from_si_inverts_to_si() {
        for u in ALL_UNITS {
            for s in [u.scale(), u.scale().times(-1.0)] {
                for x in [0.1234567, -98.7654321, 1.0e-7, 3.0e5] {
                    let back = s.from_si(s.to_si(x));
                    assert!(((back - x) / x).abs() < 1e-15, "{u}: {x} -> {back}");
                }
            }
        }
    }
}
