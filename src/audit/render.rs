//! Plain-text and Markdown renderings of the [`Report`].

use super::{KGM2_TO_LBIN2, PoseDynamics, Report};
use std::fmt::Write;

fn opt(v: Option<f64>, prec: usize) -> String {
    v.map(|x| format!("{x:.prec$}")).unwrap_or_else(|| "—".into())
}

fn opt_signed(v: Option<f64>, prec: usize) -> String {
    v.map(|x| format!("{x:+.prec$}")).unwrap_or_else(|| "—".into())
}

fn pair(v: Option<[f64; 2]>) -> String {
    v.map(|p| format!("({:+.4}, {:+.4})", p[0], p[1]))
        .unwrap_or_else(|| "—".into())
}

fn pair_mm(v: Option<[f64; 2]>) -> String {
    v.map(|p| format!("({:+.1}, {:+.1})", p[0] * 1e3, p[1] * 1e3))
        .unwrap_or_else(|| "—".into())
}

fn matrix(out: &mut String, m: &[Vec<f64>], indent: &str) {
    for row in m {
        let _ = writeln!(
            out,
            "{indent}{}",
            row.iter().map(|x| format!("{x:>11.5}")).collect::<Vec<_>>().join(" ")
        );
    }
}

fn pose_text(out: &mut String, p: &PoseDynamics) {
    let _ = writeln!(out, "  D_ij:");
    matrix(out, &p.d_ij, "    ");
    let _ = writeln!(
        out,
        "  D_j = [{}]",
        p.d_j.iter().map(|x| format!("{x:.5}")).collect::<Vec<_>>().join(", ")
    );
    let _ = writeln!(out, "  D   = {:.5} kg m² ({:.1} lb in²)", p.d, p.d * KGM2_TO_LBIN2);
    let _ = writeln!(
        out,
        "  D_q = [{}]",
        p.d_q.iter().map(|x| format!("{x:.5}")).collect::<Vec<_>>().join(", ")
    );
    let _ = writeln!(out, "  D_qq:");
    matrix(out, &p.d_qq, "    ");
    let _ = writeln!(out, "  H⁺ (kg in the x, y block; kg m² elsewhere):");
    matrix(out, &p.h_plus, "    ");
}

/// Plain text, for the terminal.
pub fn render_text(r: &Report) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "spacearm params: {} ({} bodies, {} joints, M = {:.3} kg)\n",
        r.params,
        r.n_joints + 1,
        r.n_joints,
        r.total_mass
    );
    if !r.compared_with_thesis {
        let _ = writeln!(
            s,
            "(The vehicle has a different number of links from the thesis's; the thesis columns are left empty.)\n"
        );
    }
    let _ = writeln!(s, "Table 3.3  Mass distribution μ_i");
    let _ = writeln!(s, "  {:<6}{:>10}{:>10}{:>12}", "", "thesis", "derived", "difference");
    for c in &r.mu {
        let _ = writeln!(
            s,
            "  {:<6}{:>10}{:>10.4}{:>12}",
            c.name,
            opt(c.thesis, 3),
            c.derived,
            opt_signed(c.diff, 4)
        );
    }
    let _ = writeln!(s, "\nTable 3.4  Barycentric vectors (m, in each link's own frame)");
    let _ = writeln!(
        s,
        "  {:<8}{:>22}{:>22}{:>20}{:>12}",
        "", "thesis", "derived", "difference (mm)", "≤ 0.5 mm"
    );
    for v in &r.barycentric {
        let _ = writeln!(
            s,
            "  {:<8}{:>22}{:>22}{:>20}{:>12}",
            format!("{}_{}", v.vector, v.link),
            pair(v.thesis),
            pair(Some(v.derived)),
            pair_mm(v.diff),
            v.reproduced.map(|b| if b { "yes" } else { "NO" }).unwrap_or("—")
        );
    }
    let _ = writeln!(s, "\nTable 3.5  Moments of inertia about each link CM (kg m²)");
    let _ = writeln!(s, "  {:<6}{:>10}{:>10}{:>12}", "", "thesis", "derived", "difference");
    for c in &r.inertia {
        let _ = writeln!(
            s,
            "  {:<6}{:>10}{:>10.4}{:>12}",
            c.name,
            opt(c.thesis, 4),
            c.derived,
            opt_signed(c.diff, 4)
        );
    }
    let _ = writeln!(
        s,
        "  (derived inertias include any extra bodies; the thesis prints no dyadic values to compare with)"
    );
    let _ = writeln!(
        s,
        "\nDyadics and H⁺ at the home pose q = 0, from the derived vectors (kg m²)"
    );
    pose_text(&mut s, &r.home);
    if let Some(p) = &r.home_from_printed {
        let _ = writeln!(
            s,
            "\nThe same from the printed table 3.4 and the thesis's formulas (D_ij = −M l*_j·r*_i)"
        );
        pose_text(&mut s, p);
    }
    let bad = r.findings.iter().filter(|f| !f.consistent).count();
    let _ = writeln!(
        s,
        "\nAudit of the published tables: {} checks, {} inconsistent",
        r.findings.len(),
        bad
    );
    for f in &r.findings {
        let _ = writeln!(
            s,
            "\n  [{}] {} ({})\n    {}",
            if f.consistent { "consistent" } else { "INCONSISTENT" },
            f.id,
            f.tables,
            f.summary
        );
        for d in &f.detail {
            let _ = writeln!(s, "    - {d}");
        }
        let _ = writeln!(s, "    Meaning: {}", f.meaning);
    }
    s
}

fn md_matrix(out: &mut String, m: &[Vec<f64>]) {
    if m.is_empty() {
        return;
    }
    let n = m[0].len();
    let _ = writeln!(
        out,
        "| {} |",
        (0..n).map(|j| format!("{j}")).collect::<Vec<_>>().join(" | ")
    );
    let _ = writeln!(out, "|{}", "---:|".repeat(n));
    for row in m {
        let _ = writeln!(
            out,
            "| {} |",
            row.iter().map(|x| format!("{x:.5}")).collect::<Vec<_>>().join(" | ")
        );
    }
}

/// Markdown, for reports.
pub fn render_markdown(r: &Report) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "## Table 3.3: mass distribution μᵢ\n");
    let _ = writeln!(s, "| | thesis | derived | difference |\n|---|---:|---:|---:|");
    for c in &r.mu {
        let _ = writeln!(
            s,
            "| {} | {} | {:.4} | {} |",
            c.name,
            opt(c.thesis, 3),
            c.derived,
            opt_signed(c.diff, 4)
        );
    }
    let _ = writeln!(s, "\n## Table 3.4: barycentric vectors (m, own link frame)\n");
    let _ = writeln!(
        s,
        "| | thesis | derived | difference (mm) | within 0.5 mm |\n|---|---|---|---|---|"
    );
    for v in &r.barycentric {
        let _ = writeln!(
            s,
            "| {}_{} | {} | {} | {} | {} |",
            v.vector,
            v.link,
            pair(v.thesis),
            pair(Some(v.derived)),
            pair_mm(v.diff),
            v.reproduced.map(|b| if b { "yes" } else { "**no**" }).unwrap_or("—")
        );
    }
    let _ = writeln!(s, "\n## Table 3.5: moments of inertia (kg m²)\n");
    let _ = writeln!(s, "| | thesis | derived | difference |\n|---|---:|---:|---:|");
    for c in &r.inertia {
        let _ = writeln!(
            s,
            "| {} | {} | {:.4} | {} |",
            c.name,
            opt(c.thesis, 4),
            c.derived,
            opt_signed(c.diff, 4)
        );
    }
    let _ = writeln!(s, "\n## H⁺ at the home pose (derived)\n");
    md_matrix(&mut s, &r.home.h_plus);
    if let Some(p) = &r.home_from_printed {
        let _ = writeln!(s, "\n## H⁺ at the home pose from the printed table 3.4\n");
        md_matrix(&mut s, &p.h_plus);
    }
    let _ = writeln!(s, "\n## Audit of the published tables\n");
    for f in &r.findings {
        let _ = writeln!(
            s,
            "- **{}** `{}` ({}): {}",
            if f.consistent { "consistent" } else { "inconsistent" },
            f.id,
            f.tables,
            f.summary
        );
        for d in &f.detail {
            let _ = writeln!(s, "  - {d}");
        }
        let _ = writeln!(s, "  - *Meaning:* {}", f.meaning);
    }
    s
}
