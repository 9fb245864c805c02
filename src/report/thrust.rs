//! The thrust check's blocks of an HTML page ([`crate::thrusters::measure`]):
//! how the time stamps were handled, the per-run table, the pooled ratio
//! and the figures.

use super::Block;
use crate::plot::thrust::run_figure;
use crate::thrusters::measure::{FolderThrust, delay_text};

fn cell(v: f64, p: usize) -> String {
    if v.is_finite() {
        format!("{v:.p$}")
    } else {
        "—".into()
    }
}

/// The blocks for `ft`, its files and figures under `rel` (relative to the page).
pub fn blocks(ft: &FolderThrust, rel: &str) -> Vec<Block> {
    let path = |f: &str| {
        if rel.is_empty() || rel == "." {
            f.to_string()
        } else {
            format!("{rel}/{f}")
        }
    };
    let step = ft.options.delay_step;
    let mut out = vec![
        Block::Paragraph(format!(
            "The thruster-controlled phase of {} run(s) without motor currents: the system CM acceleration the position system observed against the commanded force over the total mass. {}",
            ft.runs.len(),
            ft.method
        )),
        Block::Paragraph(format!("Time stamps: {}", ft.time_base)),
        Block::Paragraph(format!("A ratio is given for {}.", ft.minimum)),
    ];
    let rows = ft
        .runs
        .iter()
        .map(|r| {
            let a = r.ratio();
            vec![
                r.name.clone(),
                r.status.text().into(),
                r.phase.as_ref().map_or("—".into(), |p| cell(p.duration, 1)),
                a.map_or("—".into(), |a| {
                    format!("{} ± {}", cell(a.ratio, 3), cell(a.ratio_sigma, 3))
                }),
                a.map_or("—".into(), |a| delay_text(a, step)),
                a.map_or("—".into(), |a| cell(a.residual_rms, 4)),
                r.velocity_change
                    .as_ref()
                    .filter(|_| a.is_some())
                    .map_or("—".into(), |v| {
                        format!("{} ± {}", cell(v.ratio, 3), cell(v.ratio_sigma, 3))
                    }),
            ]
        })
        .collect();
    out.push(Block::Table {
        header: [
            "run",
            "status",
            "phase (s)",
            "ratio ± σ",
            "delay",
            "residual RMS (m/s²)",
            "Δv ratio ± σ",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    });
    out.push(Block::Paragraph(match &ft.pooled {
        Some(p) => format!(
            "Pooled over {} runs: ratio {} ± {} (jackknife over runs) at a delay of {}; mean of the runs' ratios {} ± {}; the runs scatter by {} times their own σ² (χ²/dof).",
            p.runs,
            cell(p.acceleration.ratio, 3),
            cell(p.acceleration.ratio_sigma, 3),
            delay_text(&p.acceleration, step),
            cell(p.mean_of_runs, 3),
            cell(p.mean_of_runs_sigma, 3),
            cell(p.scatter_chi2_per_dof, 1)
        ),
        None => "No pooled ratio (fewer than 2 runs measured).".into(),
    }));
    for f in ft.runs.iter().filter_map(run_figure) {
        out.push(Block::Figure {
            src: path(&format!("{}.png", f.stem)),
            caption: format!(
                "{}: observed system-CM acceleration (solid) and commanded F/M through the same fits at the fitted delay (dashed), Table x and y.",
                f.title
            ),
            links: vec![
                ("SVG".into(), path(&format!("{}.svg", f.stem))),
                ("CSV".into(), path(&format!("{}.csv", f.stem))),
            ],
        });
    }
    out.push(Block::Links(vec![("thrust check (JSON)".into(), path("thrust.json"))]));
    out
}
