//! The sweep's figures: each grid's score curve or map, the Monte Carlo
//! tornado, and the best variant against the nominal (plotted by
//! [`crate::plot::sweep`]).

use super::super::data::{SweepData, build_model};
use super::super::score::Scores;
use super::super::variants::VariantSet;
use super::super::{SweepResults, VariantParams};
use super::format::slug;
use super::summary::{FigureRef, Summary};
use super::verdict::quoted;
use super::{channel_label, f3, plot_label};
use crate::plot::{self, Format};
use std::path::Path;

/// The variant shown against the nominal: the best that changes some
/// model (the runner-up when the nominal is best), and the folder and
/// acceleration channel it improves most.
fn best_figure_choice(
    set: &VariantSet,
    data: &SweepData,
    res: &SweepResults,
    scores: &Scores,
) -> Option<(usize, usize, usize)> {
    if !res.options.accel {
        return None;
    }
    let v =
        scores.ranking.iter().copied().find(|&i| {
            i != set.nominal && !scores.variants[i].same_as_nominal && scores.variants[i].score.is_finite()
        })?;
    let nom = &res.variants[set.nominal];
    let var = &res.variants[v];
    let improves = scores.variants[v].score < 1.0;
    let mut best: Option<(f64, usize, usize)> = None;
    for (fi, f) in data.folders.iter().enumerate() {
        let runs: Vec<usize> = f.groups.iter().flat_map(|g| g.runs.iter().copied()).collect();
        let Some(&r0) = runs.first() else { continue };
        for k in 0..data.runs[r0].accel.n_channels() {
            let mut s = 0.0;
            let mut n = 0;
            for &r in &runs {
                let (o, nc) = res.layout.accel[r];
                if k < nc {
                    let (e, e0) = (var.accel[o + k].rms_difference, nom.accel[o + k].rms_difference);
                    if e.is_finite() && e0.is_finite() && e0 > 0.0 {
                        s += e / e0;
                        n += 1;
                    }
                }
            }
            if n == 0 {
                continue;
            }
            let m = s / n as f64;
            // A variant better than the nominal: the channel it improves
            // most; otherwise the channel it changes most.
            let key = if improves { m } else { -(m.ln().abs()) };
            if m != 1.0 && best.is_none_or(|b| key < b.0) {
                best = Some((key, fi, k));
            }
        }
    }
    best.map(|(_, f, k)| (v, f, k))
}

fn best_figure(
    set: &VariantSet,
    data: &SweepData,
    params: &VariantParams,
    res: &SweepResults,
    scores: &Scores,
) -> anyhow::Result<Option<(plot::Figure, String)>> {
    let Some((v, fi, k)) = best_figure_choice(set, data, res, scores) else {
        return Ok(None);
    };
    let f = &data.folders[fi];
    let pv = params.params[v][f.params]
        .as_ref()
        .unwrap_or(&data.params[f.params].nominal);
    let mut runs = Vec::new();
    let mut id = String::new();
    let mut unit = String::new();
    for g in &f.groups {
        let model = build_model(pv, &g.locks)?;
        for &r in &g.runs {
            let run = &data.runs[r];
            let a = run.accel.channels(&g.nominal_model)?;
            let b = run.accel.channels(&model)?;
            id = a[k].id.clone();
            unit = a[k].unit.clone();
            runs.push(plot::sweep::Compared {
                t: run.accel.t.clone(),
                observed_nominal: a[k].observed.clone(),
                calculated_nominal: a[k].calculated.clone(),
                observed_best: b[k].observed.clone(),
                calculated_best: b[k].calculated.clone(),
            });
        }
    }
    let sv = scores.variants[v].score;
    let best_is_better = sv < 1.0;
    let name = &set.variants[v].name;
    let title = format!("{}: {}, nominal against {}", f.title, plot_label(&id), name);
    let fig = plot::sweep::best_vs_nominal(
        "best-vs-nominal",
        &title,
        [
            &format!("nominal parameters ({})", set.variants[set.nominal].name),
            &format!("{name} (score {})", f3(sv)),
        ],
        &format!("{} ({unit})", plot_label(&id)),
        if best_is_better {
            "best variant"
        } else {
            "closest variant"
        },
        &runs,
    );
    let caption = format!(
        "{} of {}, all runs overlaid: experiment (solid blue) against the calculated values with the nominal parameters (dashed red, top) and with {} (solid green, bottom), the {} variant (score {}){}. {} ({}).",
        channel_label(&id),
        f.title,
        quoted(set, v),
        if best_is_better { "best" } else { "closest" },
        f3(sv),
        if best_is_better {
            ""
        } else {
            "; the nominal fits best, so the closest variant is shown"
        },
        if best_is_better {
            "This is the channel it improves most"
        } else {
            "This is the channel it changes most"
        },
        {
            let mut m = 0.0;
            let mut n = 0;
            for g in &f.groups {
                for &r in &g.runs {
                    let (o, _) = res.layout.accel[r];
                    let e0 = res.variants[set.nominal].accel[o + k].rms_difference;
                    let e = res.variants[v].accel[o + k].rms_difference;
                    if e.is_finite() && e0 > 0.0 {
                        m += e / e0;
                        n += 1;
                    }
                }
            }
            format!(
                "mean RMS residual ratio {} over the folder's runs",
                f3(m / n.max(1) as f64)
            )
        }
    );
    Ok(Some((fig, caption)))
}

/// Draw the figures into `dir`; records them in the summary.
#[allow(clippy::too_many_arguments)]
pub fn figures(
    dir: &Path,
    summary: &mut Summary,
    set: &VariantSet,
    data: &SweepData,
    params: &VariantParams,
    res: &SweepResults,
    scores: &Scores,
    formats: &[Format],
) -> anyhow::Result<()> {
    for (gi, gs) in summary.grids.iter_mut().enumerate() {
        let g = &set.grids[gi];
        let stem = format!("grid-{}-{}", gi + 1, slug(&g.name));
        let ga = &gs.analysis;
        let label = |level: &str, id: &str| {
            if level == "position" {
                format!("{} (position)", plot_label(id))
            } else {
                plot_label(id)
            }
        };
        if g.keys.len() == 1 {
            let mut idx = g.variants.clone();
            idx.sort_by(|&a, &b| set.variants[a].coords[0].total_cmp(&set.variants[b].coords[0]));
            let x = |i: usize| set.variants[i].coords[0];
            let mut channels = Vec::new();
            for (level, ids) in [
                ("accel", &scores.channels.accel),
                ("position", &scores.channels.position),
            ] {
                for (c, id) in ids.iter().enumerate() {
                    let in_score = level == "accel" || scores.channels.position_scored[c];
                    channels.push((
                        if in_score {
                            label(level, id)
                        } else {
                            format!("{} (not scored)", plot_label(id))
                        },
                        idx.iter()
                            .map(|&i| {
                                let v = &scores.variants[i];
                                (
                                    x(i),
                                    if level == "accel" {
                                        v.accel_channels[c]
                                    } else {
                                        v.position_channels[c]
                                    },
                                )
                            })
                            .collect(),
                        in_score,
                    ));
                }
            }
            let curve = plot::sweep::GridCurve {
                title: format!("Grid \u{201c}{}\u{201d}: score against {}", g.name, g.keys[0]),
                x_label: g.keys[0].clone(),
                nominal: g.nominal[0],
                optimum: ga.optimum.as_ref().filter(|o| !o.at_edge).map(|o| (o.at[0], o.score)),
                total: idx.iter().map(|&i| (x(i), scores.variants[i].score)).collect(),
                channels,
            };
            plot::sweep::write_grid_curve(&curve, dir, &stem, formats)?;
        } else {
            let map = plot::sweep::GridMap {
                title: format!(
                    "Grid \u{201c}{}\u{201d}: score over {} × {}",
                    g.name, g.keys[0], g.keys[1]
                ),
                x_label: g.keys[0].clone(),
                y_label: g.keys[1].clone(),
                x: g.values[0].clone(),
                y: g.values[1].clone(),
                z: g.variants.iter().map(|&i| scores.variants[i].score).collect(),
                nominal: (g.nominal[0], g.nominal[1]),
                optimum: ga.optimum.as_ref().map(|o| (o.at[0], o.at[1])),
            };
            plot::sweep::write_grid_map(&map, dir, &stem, formats)?;
        }
        gs.figure = Some(stem.clone());
        summary.figures.push(FigureRef {
            stem,
            caption: format!(
                "Grid \u{201c}{}\u{201d}: the score (mean over runs of each run's residual relative to the nominal's) against {}{}.",
                g.name,
                g.keys.join(" and "),
                if g.keys.len() == 1 {
                    "; black: total, colours: each channel's mean ratio; dashed grey: nominal value; red: interpolated optimum"
                } else {
                    "; white cross: nominal; red dot: optimum"
                }
            ),
        });
    }
    if let Some(ms) = summary.monte_carlo.as_mut()
        && ms.analysis.note.is_none()
    {
        let a = &ms.analysis;
        let mut channels = Vec::new();
        for (c, id) in scores.channels.accel.iter().enumerate() {
            channels.push((
                plot_label(id),
                a.params.iter().map(|p| (p.accel[c].minus, p.accel[c].plus)).collect(),
            ));
        }
        for (c, id) in scores.channels.position.iter().enumerate() {
            channels.push((
                format!("{} (position)", plot_label(id)),
                a.params
                    .iter()
                    .map(|p| (p.position[c].minus, p.position[c].plus))
                    .collect(),
            ));
        }
        let t = plot::sweep::Tornado {
            title: format!(
                "Monte Carlo \u{201c}{}\u{201d}: sensitivity of the fit ({} draws)",
                ms.name, a.used
            ),
            params: a.params.iter().map(|p| p.key.clone()).collect(),
            total: a.params.iter().map(|p| (p.total.minus, p.total.plus)).collect(),
            channels,
        };
        plot::sweep::write_tornado(&t, dir, "tornado", formats)?;
        ms.figure = Some("tornado".into());
        summary.figures.push(FigureRef {
                stem: "tornado".into(),
                caption: "Monte Carlo sensitivities: the change of the score (top) and of each channel's mean ratio when a parameter is one standard deviation below (blue, upper bar) or above (orange, lower bar) its mean, from a quadratic fit in each parameter; largest effect on top.".into(),
            });
    }
    if let Some((fig, caption)) = best_figure(set, data, params, res, scores)? {
        plot::render(&fig, dir, formats)?;
        summary.figures.push(FigureRef {
            stem: fig.stem.clone(),
            caption,
        });
    }
    Ok(())
}
