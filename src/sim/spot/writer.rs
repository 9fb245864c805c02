//! The lab's log format: one line per logger cycle, the fields of
//! ApplyDataDictionaryCE.m comma-separated with no header, each number as
//! C's `%g` writes it (six significant digits, trailing zeros dropped,
//! exponent notation below 1e-4 and from 1e6, `-0` for a negative zero).

/// Fields of the 81-field dictionary (0-based indices below).
pub const FIELDS: usize = 81;

/// Which layout to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, Default)]
pub enum Layout {
    /// All 81 fields of ApplyDataDictionaryCE.m.
    #[default]
    #[serde(rename = "81")]
    Fields81,
    /// The first 80 (no RED_ARM_Control_Mode), as the 2023-03-25 11:00
    /// session logged them.
    #[serde(rename = "80")]
    Fields80,
}

impl Layout {
    /// Fields per line.
    pub fn fields(self) -> usize {
        match self {
            Layout::Fields81 => 81,
            Layout::Fields80 => 80,
        }
    }
}

/// `x` as C's `printf("%g", x)`.
pub fn format_g(x: f64, out: &mut String) {
    use std::fmt::Write as _;
    const P: i32 = 6;
    if x == 0.0 {
        out.push_str(if x.is_sign_negative() { "-0" } else { "0" });
        return;
    }
    if !x.is_finite() {
        out.push_str(if x.is_nan() {
            "nan"
        } else if x > 0.0 {
            "inf"
        } else {
            "-inf"
        });
        return;
    }
    let sci = format!("{:.*e}", (P - 1) as usize, x);
    let (mant, exp) = sci.split_once('e').expect("exponent");
    let e: i32 = exp.parse().expect("integer exponent");
    if !(-4..P).contains(&e) {
        let m = strip_zeros(mant);
        let _ = write!(out, "{m}e{}{:02}", if e < 0 { '-' } else { '+' }, e.abs());
    } else {
        let fixed = format!("{:.*}", (P - 1 - e) as usize, x);
        out.push_str(strip_zeros(&fixed));
    }
}

fn strip_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// One line of the log: the first `layout.fields()` of `fields`, with `\n`.
pub fn format_line(fields: &[f64; FIELDS], layout: Layout, out: &mut String) {
    for (i, v) in fields[..layout.fields()].iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        format_g(*v, out);
    }
    out.push('\n');
}

#[cfg(test)]
mod tests {
    use super::*;

    fn g(x: f64) -> String {
        let mut s = String::new();
        format_g(x, &mut s);
        s
    }

    /// The numbers as they stand in the lab's logs.
    #[test]
    fn numbers_print_as_the_labs_logger_prints_them() {
        assert_eq!(g(0.0), "0");
        assert_eq!(g(-0.0), "-0");
        assert_eq!(g(2.130158), "2.13016");
        assert_eq!(g(-1.464843e-05), "-1.46484e-05");
        assert_eq!(g(0.000249023), "0.000249023");
        assert_eq!(g(std::f64::consts::FRAC_PI_2), "1.5708");
        assert_eq!(g(237.4912), "237.491");
        assert_eq!(g(846.185), "846.185");
        assert_eq!(g(0.999999), "0.999999");
        assert_eq!(g(1.0), "1");
        assert_eq!(g(-252.821), "-252.821");
        assert_eq!(g(1234567.0), "1.23457e+06");
        assert_eq!(g(9.9999996), "10");
        assert_eq!(g(0.0001), "0.0001");
        assert_eq!(g(0.00009999), "9.999e-05");
    }
}
