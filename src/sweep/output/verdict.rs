//! The verdict's sentences: the named variants, each grid's optimum and
//! the Monte Carlo's sensitivities, in words that follow the numbers.

use super::super::score::{self, Comparison, GridAnalysis, McAnalysis, Scores};
use super::super::variants::{Group, VariantSet, fmt_value};
use super::format::pct;
use super::{channel_label, f3, fmt_sig};
use std::fmt::Write as _;

pub(super) fn quoted(set: &VariantSet, i: usize) -> String {
    format!("\u{201c}{}\u{201d}", set.variants[i].name)
}

fn separation(c: &Comparison) -> &'static str {
    if !(c.se.is_finite()) || c.runs < 3 {
        ""
    } else if c.diff.abs() < 2.0 * c.se {
        " That difference is within twice its standard error: the recordings do not clearly separate the two."
    } else {
        ""
    }
}

/// The verdict on the named variants.
pub(super) fn named_verdict(set: &VariantSet, scores: &Scores) -> Vec<String> {
    let mut out = Vec::new();
    let named: Vec<usize> = scores
        .ranking
        .iter()
        .copied()
        .filter(|&i| set.variants[i].group == Group::Named)
        .collect();
    if named.len() < 2 {
        return out;
    }
    let nom = set.nominal;
    let equivalent = |i: usize| i == nom || scores.variants[i].same_as_nominal;
    let best = named[0];
    if equivalent(best) {
        let closest = named.iter().copied().find(|&i| !equivalent(i));
        let mut s = format!(
            "Of the {} named variants, the recordings support the nominal parameters ({}): no other named variant scores lower than 1.",
            named.len(),
            quoted(set, nom)
        );
        if let Some(r) = closest {
            let c = score::compare(scores, r, nom);
            let _ = write!(
                s,
                " The closest, {}, scores {} ({} residual), worse on {} of {} runs.",
                quoted(set, r),
                f3(scores.variants[r].score),
                pct(scores.variants[r].score),
                c.worse,
                c.runs
            );
            s += separation(&c);
        }
        out.push(s);
    } else {
        let sb = scores.variants[best].score;
        let c0 = score::compare(scores, best, nom);
        let mut s = format!(
            "Of the {} named variants, the recordings support {}: score {}, residuals {:.1} % smaller than the nominal's on average (per run {:+.3} ± {:.3}; better on {} of {} runs).",
            named.len(),
            quoted(set, best),
            f3(sb),
            100.0 * (1.0 - sb),
            c0.diff,
            c0.se,
            c0.better,
            c0.runs
        );
        s += separation(&c0);
        out.push(s);
        let runner = named
            .iter()
            .copied()
            .skip(1)
            .find(|&i| scores.variants[i].per_run != scores.variants[best].per_run);
        if let Some(r) = runner {
            let c = score::compare(scores, best, r);
            let mut s = format!(
                "The runner-up is {} (score {}); {} beats it by {:.3} ± {:.3} per run (better on {} of {} runs).",
                quoted(set, r),
                f3(scores.variants[r].score),
                quoted(set, best),
                -c.diff,
                c.se,
                c.better,
                c.runs
            );
            s += separation(&c);
            out.push(s);
        }
    }
    let same: Vec<String> = named
        .iter()
        .copied()
        .filter(|&i| i != nom && scores.variants[i].same_as_nominal)
        .map(|i| quoted(set, i))
        .collect();
    if !same.is_empty() {
        out.push(format!(
            "{} leave{} the model of every run in these folders as the nominal's (same parameters, or a change that does not reach these experiments' models): {} exactly 1.",
            same.join(", "),
            if same.len() == 1 { "s" } else { "" },
            if same.len() == 1 { "it scores" } else { "they score" }
        ));
    }
    out
}

pub(super) fn grid_sentences(set: &VariantSet, scores: &Scores, ga: &GridAnalysis) -> Vec<String> {
    let g = &set.grids[ga.grid];
    let mut out = Vec::new();
    let Some(o) = &ga.optimum else {
        out.push(format!(
            "Grid \u{201c}{}\u{201d}: no grid point could be scored.",
            g.name
        ));
        return out;
    };
    let at = |vals: &[f64]| {
        g.keys
            .iter()
            .zip(vals)
            .map(|(k, x)| format!("{k} = {}", fmt_sig(*x, 4)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let nominal = g
        .keys
        .iter()
        .zip(&g.nominal)
        .map(|(k, x)| format!("{k} = {}", fmt_value(*x)))
        .collect::<Vec<_>>()
        .join(", ");
    let rel = g
        .keys
        .iter()
        .enumerate()
        .map(|(k, key)| {
            let n = g.nominal[k];
            let d = if n != 0.0 {
                format!("{:+.1} %", 100.0 * (o.at[k] / n - 1.0))
            } else {
                format!("{:+.4}", o.at[k] - n)
            };
            if g.keys.len() == 1 { d } else { format!("{key} {d}") }
        })
        .collect::<Vec<_>>()
        .join(", ");
    if o.at_edge {
        out.push(format!(
            "Grid \u{201c}{}\u{201d}: the best grid point, {} (score {}), is on the edge of the grid, so the optimum lies at or beyond it: widen the grid. The nominal is {}.",
            g.name,
            at(&o.grid_point),
            f3(o.grid_score),
            nominal
        ));
    } else {
        out.push(format!(
            "Grid \u{201c}{}\u{201d}: the recordings are fitted best at {} (score {}{}); the nominal is {}, so the optimum is {} from it.",
            g.name,
            at(&o.at),
            f3(o.score),
            if o.interpolated {
                format!(", interpolated around the best grid point {}", at(&o.grid_point))
            } else {
                String::new()
            },
            nominal,
            rel
        ));
    }
    // The channels that move the most.
    let mut ch: Vec<&score::ChannelOptimum> = ga.channels.iter().filter(|c| c.max.is_finite()).collect();
    ch.sort_by(|a, b| (b.max - b.min).total_cmp(&(a.max - a.min)));
    let parts: Vec<String> = ch
        .iter()
        .take(4)
        .map(|c| {
            let opt = match &c.optimum {
                Some(o) if !o.at_edge => format!("best at {}", at(&o.at)),
                Some(o) => format!("best at the edge, {}", at(&o.grid_point)),
                None => "no optimum".into(),
            };
            format!(
                "{} ({}) ratio {}–{}, {}",
                channel_label(&c.channel),
                c.level,
                f3(c.min),
                f3(c.max),
                opt
            )
        })
        .collect();
    if !parts.is_empty() {
        out.push(format!("Most sensitive channels over the grid: {}.", parts.join("; ")));
    }
    let _ = scores;
    out
}

pub(super) fn mc_sentences(set: &VariantSet, scores: &Scores, mc: &McAnalysis) -> Vec<String> {
    let spec = set.monte_carlo.as_ref().expect("a Monte Carlo");
    let mut out = Vec::new();
    if let Some(n) = &mc.note {
        out.push(format!(
            "Monte Carlo \u{201c}{}\u{201d}: no sensitivities ({n}).",
            spec.name
        ));
    } else {
        let mut order: Vec<&score::McSensitivity> = mc.params.iter().collect();
        order.sort_by(|a, b| b.total.size().total_cmp(&a.total.size()));
        let parts: Vec<String> = order
            .iter()
            .map(|p| {
                format!(
                    "{} ({:+.4} at −1 sd, {:+.4} at +1 sd; sd {})",
                    p.key,
                    p.total.minus,
                    p.total.plus,
                    fmt_sig(p.sd, 3)
                )
            })
            .collect();
        out.push(format!(
            "Monte Carlo \u{201c}{}\u{201d} ({} usable draws of {} parameter{}): the score is most sensitive to {} (quadratic fit, R² = {:.2}).",
            spec.name,
            mc.used,
            spec.params.len(),
            if spec.params.len() == 1 { "" } else { "s" },
            parts.join(", then "),
            mc.r2
        ));
        let prefs: Vec<String> = order
            .iter()
            .filter_map(|p| {
                p.total.optimum.map(|x| {
                    format!(
                        "{} ≈ {} (nominal {}, {:+.1} %)",
                        p.key,
                        fmt_sig(x, 4),
                        fmt_value(p.nominal),
                        if p.nominal != 0.0 {
                            100.0 * (x / p.nominal - 1.0)
                        } else {
                            f64::NAN
                        }
                    )
                })
            })
            .collect();
        if !prefs.is_empty() {
            out.push(format!(
                "Within the sampled ranges the fit prefers {}.",
                prefs.join(", ")
            ));
        }
    }
    let b = mc.best;
    out.push(format!(
        "The best draw, {}, scores {} ({}); as the best of {} noisy draws its score is optimistic, so read it with the sensitivities.",
        quoted(set, b),
        f3(scores.variants[b].score),
        set.variants[b].overrides_text(),
        spec.draws
    ));
    out
}
