//! How the sweep's outputs write numbers and channel names.

use std::fmt::Write as _;

/// A readable label of a channel id.
pub fn channel_label(id: &str) -> String {
    match id {
        "cm_x" => "⁰ẍ_cm".into(),
        "cm_y" => "⁰ÿ_cm".into(),
        "theta_dd" => "θ̈".into(),
        "base_x" => "base x".into(),
        "base_y" => "base y".into(),
        "theta" => "θ".into(),
        _ => {
            if let Some(j) = id.strip_prefix('q').and_then(|r| r.strip_suffix("_dd")) {
                format!("q̈{j}")
            } else {
                id.to_string()
            }
        }
    }
}

/// A channel in words, for figures (the bundled font has no combining
/// diacritics, so the figures avoid θ̈ and q̈ as the thesis figures do).
pub fn plot_label(id: &str) -> String {
    match id {
        "cm_x" => "CM acceleration x".into(),
        "cm_y" => "CM acceleration y".into(),
        "theta_dd" => "base angular acceleration".into(),
        "base_x" => "base x".into(),
        "base_y" => "base y".into(),
        "theta" => "base attitude".into(),
        _ => {
            if let Some(j) = id.strip_prefix('q').and_then(|r| r.strip_suffix("_dd")) {
                format!("joint {j} angular acceleration")
            } else if let Some(j) = id.strip_prefix('q') {
                format!("joint {j} angle")
            } else {
                id.to_string()
            }
        }
    }
}

/// A score or ratio with three decimals, `∞` or `—`.
pub fn f3(x: f64) -> String {
    if x.is_nan() {
        "—".into()
    } else if x.is_infinite() {
        "∞".into()
    } else {
        format!("{x:.3}")
    }
}

pub(super) fn pct(score: f64) -> String {
    if !score.is_finite() {
        return "—".into();
    }
    format!("{:+.1} %", 100.0 * (score - 1.0))
}

/// A number with `sig` significant digits.
pub fn fmt_sig(x: f64, sig: usize) -> String {
    if !x.is_finite() {
        return f3(x);
    }
    if x == 0.0 {
        return "0".into();
    }
    let e = x.abs().log10().floor() as i32;
    let d = (sig as i32 - 1 - e).max(0) as usize;
    format!("{x:.d$}")
}

pub(super) fn slug(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
        } else if !out.ends_with('-') {
            out.push('-');
        }
    }
    out.trim_matches('-').chars().take(40).collect()
}

/// A number as the CSVs write it: up to 7 significant digits without
/// trailing zeros, exponent form outside 10⁻⁵..10¹⁵, empty for NaN.
pub(super) fn g7(x: f64) -> String {
    let mut s = String::new();
    write_g7(&mut s, x);
    s
}

/// [`g7`] appended to `out`.
pub(super) fn write_g7(out: &mut String, x: f64) {
    if x.is_nan() {
        return;
    }
    if x.is_infinite() {
        out.push_str(if x > 0.0 { "inf" } else { "-inf" });
        return;
    }
    if x == 0.0 {
        out.push('0');
        return;
    }
    let e = x.abs().log10().floor() as i32;
    if (-5..15).contains(&e) {
        let d = (6 - e).max(0) as usize;
        let start = out.len();
        let _ = write!(out, "{x:.d$}");
        if out[start..].contains('.') {
            // The '.' stops the trimming inside this number.
            let keep = out.trim_end_matches('0').trim_end_matches('.').len();
            out.truncate(keep);
        }
    } else {
        let _ = write!(out, "{x:.6e}");
    }
}
