//! The chapter-3 section of a report, from the `spacearm params` report.

use super::{Block, Section};
use crate::audit::Report;

fn f4(v: f64) -> String {
    format!("{v:.4}")
}

fn opt(v: Option<f64>, p: usize) -> String {
    v.map(|x| format!("{x:.p$}")).unwrap_or_else(|| "—".into())
}

fn pair(v: Option<[f64; 2]>) -> String {
    v.map(|p| format!("({:+.4}, {:+.4})", p[0], p[1]))
        .unwrap_or_else(|| "—".into())
}

/// Tables 3.3, 3.4, 3.5, H⁺ at the home pose and the audit, as a section.
pub fn section(r: &Report, params: &crate::params::Params, links: Vec<(String, String)>) -> Section {
    let mut blocks = vec![Block::Paragraph(format!(
        "Derived from {} ({} joints, M = {:.3} kg), beside the values the thesis printed. The same numbers come from `spacearm params`.",
        r.params, r.n_joints, r.total_mass
    ))];
    blocks.push(Block::Links(links));
    let f = &params.file;
    blocks.extend(links_table(f));
    if !f.thrusters.is_empty() {
        blocks.extend(thrusters_table(f));
    }
    blocks.extend(mu_table(r));
    blocks.extend(barycentric_table(r));
    blocks.extend(inertia_table(r));
    blocks.extend(h_plus_table(r));
    blocks.extend(audit_list(r));
    Section {
        id: "chapter3".into(),
        heading: "Chapter 3: the model's parameters (tables 3.2–3.6)".into(),
        blocks,
    }
}

/// Table 3.2: the links (the input).
fn links_table(f: &crate::params::ParamsFile) -> Vec<Block> {
    let mut blocks = Vec::new();
    blocks.push(Block::Paragraph(
        "Table 3.2: the links' masses and centres of mass, in each link's own frame (the input; table 3.1's puck-load measurements are the thesis's route to the base CM and are not repeated here).".into(),
    ));
    blocks.push(Block::Table {
        header: vec![
            "link".into(),
            "mass (kg)".into(),
            "CM (m)".into(),
            "next joint (m)".into(),
            "I_zz (kg m²)".into(),
        ],
        rows: f
            .links
            .iter()
            .enumerate()
            .map(|(k, l)| {
                vec![
                    l.name.clone().unwrap_or_else(|| format!("link {k}")),
                    format!("{:.3}", l.mass),
                    pair(Some(l.cm)),
                    pair(Some(l.next)),
                    format!("{:.4}", l.inertia),
                ]
            })
            .collect(),
    });
    blocks
}

/// Table 3.6: the thrusters.
fn thrusters_table(f: &crate::params::ParamsFile) -> Vec<Block> {
    let mut blocks = Vec::new();
    blocks.push(Block::Paragraph(
        "Table 3.6: thruster locations and directions of thrust, in the link 0 frame.".into(),
    ));
    blocks.push(Block::Table {
        header: vec![
            "thruster".into(),
            "location (m)".into(),
            "direction".into(),
            "force (N)".into(),
        ],
        rows: f
            .thrusters
            .iter()
            .map(|t| {
                vec![
                    t.id.to_string(),
                    pair(Some(t.at)),
                    pair(Some(t.direction)),
                    format!("{:.3}", t.force),
                ]
            })
            .collect(),
    });
    blocks
}

/// Table 3.3: μ, printed and derived.
fn mu_table(r: &Report) -> Vec<Block> {
    let mut blocks = Vec::new();
    blocks.push(Block::Paragraph("Table 3.3: mass distribution μᵢ.".into()));
    blocks.push(Block::Table {
        header: vec!["".into(), "thesis".into(), "derived".into(), "difference".into()],
        rows: r
            .mu
            .iter()
            .map(|c| {
                vec![
                    c.name.clone(),
                    opt(c.thesis, 3),
                    f4(c.derived),
                    c.diff.map(|d| format!("{d:+.4}")).unwrap_or_else(|| "—".into()),
                ]
            })
            .collect(),
    });
    blocks
}

/// Table 3.4: the barycentric vectors, printed and derived.
fn barycentric_table(r: &Report) -> Vec<Block> {
    let mut blocks = Vec::new();
    blocks.push(Block::Paragraph(
        "Table 3.4: barycentric vectors (m, in each link's own frame).".into(),
    ));
    blocks.push(Block::Table {
        header: vec![
            "".into(),
            "thesis".into(),
            "derived".into(),
            "difference (mm)".into(),
            "within 0.5 mm".into(),
        ],
        rows: r
            .barycentric
            .iter()
            .map(|v| {
                vec![
                    format!("{}_{}", v.vector, v.link),
                    pair(v.thesis),
                    pair(Some(v.derived)),
                    v.diff
                        .map(|d| format!("({:+.1}, {:+.1})", d[0] * 1e3, d[1] * 1e3))
                        .unwrap_or_else(|| "—".into()),
                    v.reproduced
                        .map(|b| if b { "yes" } else { "no" }.to_string())
                        .unwrap_or_else(|| "—".into()),
                ]
            })
            .collect(),
    });
    blocks
}

/// Table 3.5: the inertias about each link CM, printed and derived.
fn inertia_table(r: &Report) -> Vec<Block> {
    let mut blocks = Vec::new();
    blocks.push(Block::Paragraph(
        "Table 3.5: moments of inertia about each link CM (kg m²).".into(),
    ));
    blocks.push(Block::Table {
        header: vec!["".into(), "thesis".into(), "derived".into(), "difference".into()],
        rows: r
            .inertia
            .iter()
            .map(|c| {
                vec![
                    c.name.clone(),
                    opt(c.thesis, 4),
                    f4(c.derived),
                    c.diff.map(|d| format!("{d:+.4}")).unwrap_or_else(|| "—".into()),
                ]
            })
            .collect(),
    });
    blocks
}

/// H⁺ at the home pose.
fn h_plus_table(r: &Report) -> Vec<Block> {
    let mut blocks = Vec::new();
    let n = r.home.h_plus.len();
    blocks.push(Block::Paragraph(
        "H⁺ at the home pose q = 0 (§3.1.4.2; kg in the x, y block, kg m² elsewhere).".into(),
    ));
    blocks.push(Block::Table {
        header: std::iter::once(String::new())
            .chain((0..n).map(|j| j.to_string()))
            .collect(),
        rows: r
            .home
            .h_plus
            .iter()
            .enumerate()
            .map(|(i, row)| {
                std::iter::once(i.to_string())
                    .chain(row.iter().map(|x| format!("{x:.5}")))
                    .collect()
            })
            .collect(),
    });
    blocks
}

/// The audit of the printed tables, one line per check.
fn audit_list(r: &Report) -> Vec<Block> {
    let mut blocks = Vec::new();
    blocks.push(Block::Paragraph(format!(
        "Audit of the published tables: {} checks, {} inconsistent.",
        r.findings.len(),
        r.findings.iter().filter(|f| !f.consistent).count()
    )));
    blocks.push(Block::List(
        r.findings
            .iter()
            .map(|f| {
                format!(
                    "[{}] {} ({}): {} Meaning: {}",
                    if f.consistent { "consistent" } else { "inconsistent" },
                    f.id,
                    f.tables,
                    f.summary,
                    f.meaning
                )
            })
            .collect(),
    ));
    blocks
}

/// Tables 4.1 and 4.2: the fields of a recording and how each is converted
/// for the analysis (the column map in use).
pub fn recording_section(map: &crate::recording::ColumnMap) -> Section {
    let rows = map
        .columns()
        .iter()
        .map(|c| {
            let scale = c.scale();
            vec![
                c.index.to_string(),
                match c.joint {
                    Some(j) => format!("{} (joint {j})", c.quantity.name()),
                    None => c.quantity.name().to_string(),
                },
                c.unit_name().to_string(),
                c.frame.name().to_string(),
                format!("{:.6}", scale.to_si(1.0)),
            ]
        })
        .collect();
    Section {
        id: "recording".into(),
        heading: "The recording (tables 4.1–4.2)".into(),
        blocks: vec![
            Block::Paragraph(
                "Table 4.1: the fields of Data.txt, and table 4.2: the conversion of each to the SI units and the link 0 frame the analysis uses (the built-in column map; another logger's layout is a column-map file).".into(),
            ),
            Block::Table {
                header: vec![
                    "field".into(),
                    "quantity".into(),
                    "recorded in".into(),
                    "frame".into(),
                    "SI value of 1 recorded unit".into(),
                ],
                rows,
            },
        ],
    }
}
