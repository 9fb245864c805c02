//! Physical validation of a parsed parameter file.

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

fn fmt(v: f64) -> String {
    if v.is_nan() { "NaN".to_string() } else { format!("{v}") }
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
    if n_links > crate::model::MAX_BODIES {
        return Err(c.err(
            "link".into(),
            format!("{n_links} links"),
            &format!("spacearm supports at most {} bodies", crate::model::MAX_BODIES),
        ));
    }
    for (i, l) in f.links.iter().enumerate() {
        c.positive(format!("link[{i}].mass"), l.mass)?;
        c.positive(format!("link[{i}].inertia"), l.inertia)?;
        c.finite2(format!("link[{i}].cm"), l.cm)?;
        c.finite2(format!("link[{i}].next"), l.next)?;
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
        c.positive(format!("joint[{i}].torque_constant"), j.torque_constant)?;
        c.positive(format!("joint[{i}].current_limit"), j.current_limit)?;
        if let Some(s) = j.stall_current {
            c.positive(format!("joint[{i}].stall_current"), s)?;
        }
        if let Some(w) = j.no_load_speed {
            c.positive(format!("joint[{i}].no_load_speed"), w)?;
        }
    }
    for (kind, list) in [("extra_body", &f.extra_bodies), ("brace", &f.braces)] {
        for (i, b) in list.iter().enumerate() {
            c.link_index(format!("{kind}[{i}].link"), b.link, n_links)?;
            c.positive(format!("{kind}[{i}].mass"), b.mass)?;
            c.positive(format!("{kind}[{i}].inertia"), b.inertia)?;
            c.finite2(format!("{kind}[{i}].cm"), b.cm)?;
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
    for (i, p) in f.pucks.iter().enumerate() {
        c.link_index(format!("puck[{i}].link"), p.link, n_links)?;
        c.finite2(format!("puck[{i}].at"), p.at)?;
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
        c.non_negative(format!("thruster[{i}].force"), t.force)?;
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
