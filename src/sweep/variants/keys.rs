//! Keys and values of the overrides: flattening a `set` table, reading the
//! nominal value at a dotted key, grid axes, and numbers for names.

use super::super::SweepError;
use super::MAX_VARIANTS;
use std::path::Path;

pub(super) fn grid_values(v: &toml::Value, entry: &str, field: &str, path: &Path) -> Result<Vec<f64>, SweepError> {
    let err = |message: String| SweepError::Entry {
        path: path.to_path_buf(),
        entry: entry.to_string(),
        key: field.to_string(),
        message,
    };
    let num = |x: &toml::Value, what: &str| -> Result<f64, SweepError> {
        let f = match x {
            toml::Value::Float(f) => *f,
            toml::Value::Integer(i) => *i as f64,
            other => return Err(err(format!("{what}: expected a number, found {}", other.type_str()))),
        };
        if f.is_finite() {
            Ok(f)
        } else {
            Err(err(format!("{what} = {f}: expected a finite number")))
        }
    };
    let out = match v {
        toml::Value::Array(a) => {
            if a.is_empty() {
                return Err(err("an empty list of values".into()));
            }
            a.iter()
                .enumerate()
                .map(|(i, x)| num(x, &format!("value {i}")))
                .collect::<Result<Vec<_>, _>>()?
        }
        toml::Value::Table(t) => {
            for k in t.keys() {
                if !["from", "to", "steps"].contains(&k.as_str()) {
                    return Err(err(format!(
                        "unknown field `{k}`: expected {{ from, to, steps }} or a list"
                    )));
                }
            }
            let get = |k: &str| {
                t.get(k)
                    .ok_or_else(|| err(format!("`{k}` is missing: expected {{ from, to, steps }}")))
            };
            let from = num(get("from")?, "from")?;
            let to = num(get("to")?, "to")?;
            let steps = match get("steps")? {
                toml::Value::Integer(s) if *s >= 2 => *s as usize,
                other => return Err(err(format!("steps = {other}: expected an integer ≥ 2"))),
            };
            if steps > MAX_VARIANTS {
                return Err(err(format!("steps = {steps}: at most {MAX_VARIANTS}")));
            }
            if to == from {
                return Err(err(format!("from = to = {from}: the range is empty")));
            }
            (0..steps)
                .map(|i| {
                    let x = from + (to - from) * i as f64 / (steps - 1) as f64;
                    // Round to 12 significant digits so that names read well.
                    round_sig(x, 12)
                })
                .collect()
        }
        other => {
            return Err(err(format!(
                "expected {{ from, to, steps }} or a list of numbers, found {}",
                other.type_str()
            )));
        }
    };
    let mut sorted = out.clone();
    sorted.sort_by(f64::total_cmp);
    if sorted.windows(2).any(|w| w[0] == w[1]) {
        return Err(err("a value appears twice".into()));
    }
    Ok(out)
}

pub(super) fn round_sig(x: f64, digits: i32) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let e = digits - 1 - x.abs().log10().floor() as i32;
    let f = 10f64.powi(e);
    (x * f).round() / f
}

/// A number for names and tables: the shortest form that round-trips,
/// after rounding to 10 significant digits.
pub fn fmt_value(x: f64) -> String {
    format!("{}", round_sig(x, 10))
}

/// Flatten a `set` table into (dotted key, value) pairs: quoted keys
/// (`"link[0].mass" = 1`) are kept as written, nested tables from bare dotted
/// keys (`link.0.mass = 1`) are joined with dots.
pub(super) fn flatten(set: &toml::Table, entry: &str, path: &Path) -> Result<Vec<(String, toml::Value)>, SweepError> {
    fn walk(prefix: &str, t: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
        for (k, v) in t {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                toml::Value::Table(inner) => walk(&key, inner, out),
                other => out.push((key, other.clone())),
            }
        }
    }
    let mut out = Vec::new();
    walk("", set, &mut out);
    for (k, _) in &out {
        if k.trim().is_empty() {
            return Err(SweepError::Entry {
                path: path.to_path_buf(),
                entry: entry.to_string(),
                key: k.clone(),
                message: "an empty key".into(),
            });
        }
    }
    Ok(out)
}

/// The value at a dotted key of a parameter table (the syntax of
/// [`crate::params::apply_override`]: `link[0].inertia`, `link.0.inertia`,
/// `link[0].cm[1]`).
pub fn lookup<'a>(table: &'a toml::Table, key: &str) -> Result<&'a toml::Value, String> {
    enum Part<'k> {
        Name(&'k str),
        Index(usize),
    }
    let mut parts = Vec::new();
    for seg in key.split('.') {
        if seg.is_empty() {
            return Err(format!("malformed key `{key}`"));
        }
        let (name, mut rest) = match seg.find('[') {
            Some(p) => (&seg[..p], &seg[p..]),
            None => (seg, ""),
        };
        if !name.is_empty() {
            match name.parse::<usize>() {
                Ok(i) => parts.push(Part::Index(i)),
                Err(_) => parts.push(Part::Name(name)),
            }
        }
        while !rest.is_empty() {
            let close = rest.find(']').ok_or_else(|| format!("malformed key `{key}`"))?;
            let i: usize = rest[1..close]
                .parse()
                .map_err(|_| format!("malformed index in `{key}`"))?;
            parts.push(Part::Index(i));
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return Err(format!("malformed key `{key}`"));
            }
        }
    }
    let mut it = parts.into_iter();
    let first = match it.next() {
        Some(Part::Name(n)) => n,
        _ => return Err("a key must start with a name".into()),
    };
    let mut cur = table
        .get(first)
        .ok_or_else(|| format!("no key `{first}` in the parameter file"))?;
    for p in it {
        cur = match (p, cur) {
            (Part::Name(n), toml::Value::Table(t)) => t.get(n).ok_or_else(|| format!("no key `{n}` here"))?,
            (Part::Name(n), _) => return Err(format!("`{n}`: the parent is not a table")),
            (Part::Index(i), toml::Value::Array(a)) => a
                .get(i)
                .ok_or_else(|| format!("index {i} is out of range (the array has {} entries)", a.len()))?,
            (Part::Index(i), _) => return Err(format!("[{i}]: the parent is not an array")),
        };
    }
    Ok(cur)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reference() -> toml::Table {
        "[[link]]\nmass = 10.0\ninertia = 0.2\ncm = [0.0, 0.1]\n[[link]]\nmass = 2.0\ninertia = 0.01\ncm = [0.1, 0.0]\n"
            .parse()
            .unwrap()
    }

    #[test]
    fn lookup_follows_the_override_syntax() {
        let t = reference();
        assert_eq!(lookup(&t, "link[1].mass").unwrap().as_float(), Some(2.0));
        assert_eq!(lookup(&t, "link.0.cm[1]").unwrap().as_float(), Some(0.1));
        assert!(lookup(&t, "link[2].mass").unwrap_err().contains("out of range"));
        assert!(lookup(&t, "lnk[0].mass").unwrap_err().contains("lnk"));
    }
}
