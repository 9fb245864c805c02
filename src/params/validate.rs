//! Physical validation of a parsed parameter file: every value finite and
//! of the right sign, and within the bounds of a table-top air-bearing
//! vehicle, so that a typo (a mass in grams, a length in millimetres, a
//! value of 1e308) is an error naming the file, the key, the value and the
//! bound, never a model with a 300-digit mass matrix:
//!
//! | key | bound | why |
//! |---|---|---|
//! | `mass` of a link, brace or extra body | 1 g to 1000 kg | SPOT's wrist is 0.111 kg, the ABV's base 14.39 kg; an air-bearing table carries a few hundred kg at most |
//! | `inertia` | a radius of gyration √(I/m) from 0.1 mm to 10 m | SPOT's wrist 3.1 cm, the ABV's base 13 cm; a body cannot be smaller than a point nor larger than the table |
//! | `cm`, `next`, `imu.at`, `puck.at`, `thruster.at` | at most 10 m from the link's origin | a table is a few metres across |
//! | `joint.zero` | at most 2π in magnitude | an angle |
//! | `torque_constant` | 10⁻⁴ to 10³ N m/A | SPOT's placeholder 1, the ABV's 6 (51:1 gearmotor) |
//! | `current_limit`, `stall_current` | 1 mA to 50 A | the reader's bound on a current (the ABV's 0.9 A, SPOT's 0.1 A) |
//! | `no_load_speed` | 1 mrad/s to 1000 rad/s | the reader's bound on a joint rate |
//! | `thruster.force` | 0 to 100 N | the reader's bound on a thrust (the ABV's 0.383 N) |
//!
//! Sweep variants are checked the same way (`apply_override` validates the
//! overridden file).

use super::{ParamsError, ParamsFile};
use std::path::Path;

struct Checker<'a> {
    path: &'a Path,
}

impl Checker<'_> {
    fn err(&self, key: String, value: String, expected: &str) -> ParamsError {
        ParamsError::Invalid {
            path: self.path.to_path_buf(),
            key,
            value,
            expected: expected.to_string(),
        }
    }

    fn positive(&self, key: String, v: f64) -> Result<(), ParamsError> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(self.err(key, fmt(v), "expected a positive, finite number"))
        }
    }

    fn non_negative(&self, key: String, v: f64) -> Result<(), ParamsError> {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(self.err(key, fmt(v), "expected a finite number ≥ 0"))
        }
    }

    fn finite2(&self, key: String, v: [f64; 2]) -> Result<(), ParamsError> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(self.err(
                key,
                format!("[{}, {}]", fmt(v[0]), fmt(v[1])),
                "expected two finite numbers [x, y] in metres",
            ))
        }
    }

    fn link_index(&self, key: String, link: usize, n_links: usize) -> Result<(), ParamsError> {
        if link < n_links {
            Ok(())
        } else {
            Err(self.err(
                key,
                link.to_string(),
                &format!(
                    "expected a link index 0..={} (the file has {} links)",
                    n_links - 1,
                    n_links
                ),
            ))
        }
    }
}

/// A value as a message shows it: readable, never 300 digits (1e308 is
/// `1e308`).
fn fmt(v: f64) -> String {
    if v.is_nan() {
        "NaN".to_string()
    } else if v != 0.0 && v.is_finite() && (v.abs() >= 1e6 || v.abs() < 1e-4) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Where a bound comes from, for the messages.
const WHY: &str = "spacearm's plausibility bound for a table-top air-bearing vehicle (src/params/validate.rs)";

impl Checker<'_> {
    /// `v` within `lo..=hi` (after the positivity checks).
    fn within(&self, key: String, v: f64, lo: f64, hi: f64, what: &str) -> Result<(), ParamsError> {
        if (lo..=hi).contains(&v) {
            Ok(())
        } else {
            Err(self.err(
                key,
                fmt(v),
                &format!("expected {what} from {} to {}, {WHY}", fmt(lo), fmt(hi)),
            ))
        }
    }

    /// A body's mass and inertia within the bounds.
    fn body(&self, key: &str, mass: f64, inertia: f64) -> Result<(), ParamsError> {
        self.within(format!("{key}.mass"), mass, 1e-3, 1e3, "a mass in kg")?;
        let k = (inertia / mass).sqrt();
        if !(1e-4..=10.0).contains(&k) {
            return Err(self.err(
                format!("{key}.inertia"),
                fmt(inertia),
                &format!(
                    "expected an inertia in kg m² whose radius of gyration √(I/m) with the mass {} kg lies from 0.1 mm to 10 m (it is {} m), {WHY}",
                    fmt(mass),
                    fmt(k)
                ),
            ));
        }
        Ok(())
    }

    /// A point of a body within 10 m of its link's origin.
    fn near(&self, key: String, v: [f64; 2]) -> Result<(), ParamsError> {
        let r = v[0].hypot(v[1]);
        if r <= 10.0 {
            Ok(())
        } else {
            Err(self.err(
                key,
                format!("[{}, {}]", fmt(v[0]), fmt(v[1])),
                &format!(
                    "expected a point at most 10 m from the link's origin (it is {} m away), {WHY}",
                    fmt(r)
                ),
            ))
        }
    }
}

pub(super) fn validate(f: &ParamsFile, path: &Path) -> Result<(), ParamsError> {
    let c = Checker { path };
    let n_links = f.links.len();
    if n_links < 2 {
        return Err(c.err(
            "link".into(),
            format!("{n_links} link(s)"),
            "expected at least two bodies: the base (link 0) and one moving link",
        ));
    }
    if n_links > super::MAX_BODIES {
        return Err(c.err(
            "link".into(),
            format!("{n_links} links"),
            &format!("spacearm supports at most {} bodies", super::MAX_BODIES),
        ));
    }
    for (i, l) in f.links.iter().enumerate() {
        c.positive(format!("link[{i}].mass"), l.mass)?;
        c.positive(format!("link[{i}].inertia"), l.inertia)?;
        c.finite2(format!("link[{i}].cm"), l.cm)?;
        c.finite2(format!("link[{i}].next"), l.next)?;
        c.body(&format!("link[{i}]"), l.mass, l.inertia)?;
        c.near(format!("link[{i}].cm"), l.cm)?;
        c.near(format!("link[{i}].next"), l.next)?;
    }
    if f.joints.len() != n_links - 1 {
        return Err(c.err(
            "joint".into(),
            format!("{} joint(s)", f.joints.len()),
            &format!("expected one [[joint]] per moving link: {}", n_links - 1),
        ));
    }
    for (i, j) in f.joints.iter().enumerate() {
        if !j.zero.is_finite() {
            return Err(c.err(
                format!("joint[{i}].zero"),
                fmt(j.zero),
                "expected a finite angle in rad (the rotation of link k from link k-1 at a recorded q_k = 0)",
            ));
        }
        c.within(
            format!("joint[{i}].zero"),
            j.zero,
            -std::f64::consts::TAU,
            std::f64::consts::TAU,
            "an angle in rad",
        )?;
        c.positive(format!("joint[{i}].torque_constant"), j.torque_constant)?;
        c.within(
            format!("joint[{i}].torque_constant"),
            j.torque_constant,
            1e-4,
            1e3,
            "a link-side torque constant in N m/A",
        )?;
        c.positive(format!("joint[{i}].current_limit"), j.current_limit)?;
        c.within(
            format!("joint[{i}].current_limit"),
            j.current_limit,
            1e-3,
            50.0,
            "a current limit in A",
        )?;
        if let Some(s) = j.stall_current {
            c.positive(format!("joint[{i}].stall_current"), s)?;
            c.within(
                format!("joint[{i}].stall_current"),
                s,
                1e-3,
                50.0,
                "a stall current in A",
            )?;
        }
        if let Some(w) = j.no_load_speed {
            c.positive(format!("joint[{i}].no_load_speed"), w)?;
            c.within(
                format!("joint[{i}].no_load_speed"),
                w,
                1e-3,
                1e3,
                "a link-side no-load speed in rad/s",
            )?;
        }
    }
    for (kind, list) in [("extra_body", &f.extra_bodies), ("brace", &f.braces)] {
        for (i, b) in list.iter().enumerate() {
            c.link_index(format!("{kind}[{i}].link"), b.link, n_links)?;
            c.positive(format!("{kind}[{i}].mass"), b.mass)?;
            c.positive(format!("{kind}[{i}].inertia"), b.inertia)?;
            c.finite2(format!("{kind}[{i}].cm"), b.cm)?;
            c.body(&format!("{kind}[{i}]"), b.mass, b.inertia)?;
            c.near(format!("{kind}[{i}].cm"), b.cm)?;
        }
    }
    for (i, b) in f.braces.iter().enumerate() {
        let name = b.name.as_deref().unwrap_or("");
        if name.is_empty() {
            return Err(c.err(
                format!("brace[{i}].name"),
                "(missing)".into(),
                "a brace needs a name that experiments can refer to",
            ));
        }
        if f.braces[..i].iter().any(|o| o.name.as_deref() == Some(name)) {
            return Err(c.err(
                format!("brace[{i}].name"),
                format!("\"{name}\""),
                "brace names must be unique",
            ));
        }
    }
    c.finite2("imu.at".into(), f.imu.at)?;
    c.near("imu.at".into(), f.imu.at)?;
    for (i, p) in f.pucks.iter().enumerate() {
        c.link_index(format!("puck[{i}].link"), p.link, n_links)?;
        c.finite2(format!("puck[{i}].at"), p.at)?;
        c.near(format!("puck[{i}].at"), p.at)?;
    }
    for (i, t) in f.thrusters.iter().enumerate() {
        c.finite2(format!("thruster[{i}].at"), t.at)?;
        c.finite2(format!("thruster[{i}].direction"), t.direction)?;
        let n = (t.direction[0].powi(2) + t.direction[1].powi(2)).sqrt();
        if n < 1e-9 {
            return Err(c.err(
                format!("thruster[{i}].direction"),
                format!("{:?}", t.direction),
                "expected a non-zero direction",
            ));
        }
        c.near(format!("thruster[{i}].at"), t.at)?;
        c.non_negative(format!("thruster[{i}].force"), t.force)?;
        c.within(
            format!("thruster[{i}].force"),
            t.force,
            0.0,
            100.0,
            "a thruster force in N",
        )?;
        if f.thrusters[..i].iter().any(|o| o.id == t.id) {
            return Err(c.err(
                format!("thruster[{i}].id"),
                t.id.to_string(),
                "thruster ids must be unique",
            ));
        }
    }
    Ok(())
}
