//! Internal-consistency checks of the thesis's printed tables.

use super::{INCH, LB, PoseDynamics, Published, REPRODUCE_TOL};
use crate::math::{Vec2, v2};
use crate::model::Barycentric;
use serde::Serialize;

/// One audit result.
#[derive(Debug, Clone, Serialize)]
pub struct Finding {
    /// Stable identifier, e.g. `mu-vs-masses`.
    pub id: String,
    /// The tables or sections involved.
    pub tables: String,
    /// True when the published numbers agree with each other.
    pub consistent: bool,
    /// One sentence.
    pub summary: String,
    /// The numbers behind it.
    pub detail: Vec<String>,
    /// What it means for the model.
    pub meaning: String,
}

fn f(id: &str, tables: &str, consistent: bool, summary: String, detail: Vec<String>, meaning: &str) -> Finding {
    Finding {
        id: id.into(),
        tables: tables.into(),
        consistent,
        summary,
        detail,
        meaning: meaning.into(),
    }
}

fn mm(x: f64) -> String {
    format!("{:.1} mm", x * 1e3)
}

fn vec_mm(v: Vec2) -> String {
    format!("({:.1}, {:.1}) mm", v.x * 1e3, v.y * 1e3)
}

fn vec_m(v: Vec2) -> String {
    format!("({:.4}, {:.4}) m", v.x, v.y)
}

/// What the audit's checks read: the printed tables and table 3.2's
/// masses with the totals the thesis states.
#[derive(Clone, Copy)]
struct Tables<'a> {
    p: &'a Published,
    m: &'a [f64],
    nb: usize,
    sum_m: f64,
    m_lb: f64,
    m_45: f64,
}

impl<'a> Tables<'a> {
    fn new(p: &'a Published) -> Tables<'a> {
        let m = &p.table_3_2.mass;
        Tables {
            p,
            m,
            nb: m.len(),
            sum_m: m.iter().sum(),
            m_lb: p.total_mass.section_3_1_2_lb * LB,
            m_45: p.total_mass.section_4_5_kg,
        }
    }

    /// μ from table 3.2's masses with the total `total` (the last is 1).
    fn mu_from(&self, total: f64) -> Vec<f64> {
        let mut acc = 0.0;
        let mut v = vec![0.0];
        for k in 0..self.nb {
            acc += self.m[k];
            v.push(if k + 1 == self.nb { 1.0 } else { acc / total });
        }
        v
    }
}

pub(super) fn audit(
    p: &Published,
    home: &PoseDynamics,
    home_printed: Option<&PoseDynamics>,
    derived: &Barycentric,
    printed: &Barycentric,
) -> Vec<Finding> {
    let t = Tables::new(p);
    let mut out = vec![
        total_mass(&t),
        mu_vs_masses(&t),
        barycenter_condition(&t, printed),
        implied_mu(&t, printed),
        implied_geometry(&t, printed),
        table_3_4_reproduction(t.nb, derived, printed),
        base_cm_table_3_1(&t),
        thruster_force(&t),
        base_inertia(&t),
        dh_out_of_plane(p),
    ];
    if let Some(hp) = home_printed {
        out.push(printed_vectors_h_plus(home, hp));
    }
    out
}

/// The stated totals against the sum of table 3.2's masses.
fn total_mass(t: &Tables) -> Finding {
    let (p, m, sum_m, m_lb, m_45) = (t.p, t.m, t.sum_m, t.m_lb, t.m_45);
    let ok = (m_lb - sum_m).abs() / sum_m < 0.005 && (m_45 - sum_m).abs() / sum_m < 0.005;
    f(
        "total-mass",
        "table 3.2, §3.1.2, §4.5",
        ok,
        format!(
            "The masses of table 3.2 add to {sum_m:.3} kg; §3.1.2 states M = {} lb = {m_lb:.3} kg ({:+.1} %), §4.5 states {m_45} kg ({:+.2} %).",
            p.total_mass.section_3_1_2_lb,
            100.0 * (m_lb - sum_m) / sum_m,
            100.0 * (m_45 - sum_m) / sum_m
        ),
        vec![
            format!(
                "Σ m_k = {} = {sum_m:.3} kg = {:.3} lb",
                m.iter().map(|x| format!("{x}")).collect::<Vec<_>>().join(" + "),
                sum_m / LB
            ),
            format!("§3.1.2: {m_lb:.3} kg, {:+.3} kg from the table", m_lb - sum_m),
            format!("§4.5: {m_45:.3} kg, {:+.3} kg from the table", m_45 - sum_m),
        ],
        "The stated totals disagree with each other; at most one of them is the sum of the listed parts. spacearm uses the sum of the link masses, so that M = Σ m_k holds exactly, as the barycentric derivation requires.",
    )
}

/// Table 3.3's μ against the μ table 3.2's masses give with either total.
fn mu_vs_masses(t: &Tables) -> Finding {
    let (p, m, nb, sum_m, m_lb) = (t.p, t.m, t.nb, t.sum_m, t.m_lb);
    let mu_sum = t.mu_from(sum_m);
    let mu_lb = t.mu_from(m_lb);
    let mu_t = &p.table_3_3.mu;
    let mut detail = vec![
        format!(
            "table 3.3: μ = [{}]",
            mu_t.iter().map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(", ")
        ),
        format!(
            "from table 3.2 with M = Σ m_k = {sum_m:.3} kg: [{}]",
            mu_sum.iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>().join(", ")
        ),
        format!(
            "from table 3.2 with M = 50.36 lb = {m_lb:.3} kg: [{}]",
            mu_lb.iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>().join(", ")
        ),
    ];
    // The masses table 3.3 implies (with M = 50.36 lb).
    let implied: Vec<f64> = (0..nb).map(|k| (mu_t[k + 1] - mu_t[k]) * m_lb).collect();
    detail.push(format!(
        "masses implied by table 3.3 with M = {m_lb:.3} kg: [{}] kg (table 3.2: [{}])",
        implied.iter().map(|x| format!("{x:.3}")).collect::<Vec<_>>().join(", "),
        m.iter().map(|x| format!("{x}")).collect::<Vec<_>>().join(", ")
    ));
    let mu_ok = (1..nb).all(|i| (mu_t[i] - mu_sum[i]).abs() < 0.0051);
    f(
        "mu-vs-masses",
        "table 3.3, table 3.2",
        mu_ok,
        format!(
            "Table 3.3 does not follow from the masses of table 3.2: μ_1 = {:.3} matches m_0 / (50.36 lb) = {:.3}, but μ_2 = {:.3} matches neither total ({:.3} with 50.36 lb, {:.3} with Σ m_k).",
            mu_t[1], mu_lb[1], mu_t[2], mu_lb[2], mu_sum[2]
        ),
        detail,
        "The printed μ would misplace every barycenter. spacearm derives μ from the masses; the barycentric vectors printed in table 3.4 were themselves computed with these derived μ (see implied-mu), not with table 3.3.",
    )
}

/// Each augmented body's CM at its barycenter with the printed vectors.
fn barycenter_condition(t: &Tables, printed: &Barycentric) -> Finding {
    let (nb, sum_m) = (t.nb, t.sum_m);
    let mut detail = Vec::new();
    let mut all_ok = true;
    let mut failing = Vec::new();
    for i in 0..nb {
        let res = printed.barycenter_residual(i);
        let offset = res / sum_m;
        let ok = offset.norm() <= REPRODUCE_TOL;
        all_ok &= ok;
        if !ok {
            failing.push(format!("link {i} (offset {})", vec_mm(offset)));
        }
        detail.push(format!(
            "link {i}: Σ_k m_k v_{i}k = ({:+.4}, {:+.4}) kg m, a barycenter offset of {} {}",
            res.x,
            res.y,
            vec_mm(offset),
            if ok { "(consistent)" } else { "(inconsistent)" }
        ));
    }
    f(
        "barycenter-condition",
        "table 3.4, table 3.2",
        all_ok,
        if failing.is_empty() {
            "Each augmented body has its CM at the barycenter (Σ_k m_k v_ik = 0) with the printed vectors and the table 3.2 masses.".to_string()
        } else {
            format!(
                "Each augmented body must have its CM at the barycenter, Σ_k m_k v_ik = 0; with the printed vectors and the table 3.2 masses this fails for {}.",
                failing.join(", ")
            )
        },
        detail,
        "Where the condition fails, the printed vectors of that link cannot all be right: its barycenter is not the CM of its augmented body. The thesis's dyadic formulas D_ij = −M l*_j·r*_i assume the condition, so H⁺ from the printed table differs from the direct sum (see printed-vectors-h-plus).",
    )
}

/// The μ the printed barycentric vectors imply.
fn implied_mu(t: &Tables, printed: &Barycentric) -> Finding {
    let nb = t.nb;
    let mu_sum = t.mu_from(t.sum_m);
    let mu_t = &t.p.table_3_3.mu;
    let mut detail = Vec::new();
    // Link 0: r*_0 = r_0 μ_1 and c*_0 = −r_0 (1 − μ_1) ⇒ μ_1 = r* / (r* − c*).
    let r0 = printed.r_star[0];
    let c0 = printed.c_star[0];
    let mu1_x = r0.x / (r0.x - c0.x);
    let mu1_y = r0.y / (r0.y - c0.y);
    detail.push(format!("link 0: μ_1 = r*/(r* − c*) = {mu1_x:.4} (x), {mu1_y:.4} (y)"));
    // Last link: l*_N = l_N (1 − μ_N), c*_N = −l_N μ_N ⇒ μ_N = c* / (c* − l*).
    let lk = printed.l_star[nb - 1];
    let ck = printed.c_star[nb - 1];
    let mun = ck.x / (ck.x - lk.x);
    detail.push(format!("link {}: μ_{} = c*/(c* − l*) = {mun:.4} (x)", nb - 1, nb - 1));
    // Middle links: c_i = l_i μ_i + r_i (1 − μ_{i+1}) with l_i = l*_i − c*_i, r_i = r*_i − c*_i.
    for i in 1..nb - 1 {
        let c = -printed.c_star[i];
        let l = printed.l_star[i] - printed.c_star[i];
        let r = printed.r_star[i] - printed.c_star[i];
        // Least squares for (μ_i, μ_{i+1}) in c − r = l μ_i − r μ_{i+1}.
        let a = nalgebra::Matrix2::new(l.x, -r.x, l.y, -r.y);
        let b = c - r;
        if let Some(x) = a.lu().solve(&b) {
            detail.push(format!(
                "link {i}: (μ_{i}, μ_{}) = ({:.4}, {:.4}) from its three vectors",
                i + 1,
                x[0],
                x[1]
            ));
        }
    }
    detail.push(format!(
        "table 3.2 with M = Σ m_k gives μ_1 = {:.4}, μ_2 = {:.4}; table 3.3 prints {:.3}, {:.3}",
        mu_sum[1], mu_sum[2], mu_t[1], mu_t[2]
    ));
    let implied_ok = (0.5 * (mu1_x + mu1_y) - mu_t[1]).abs() < 0.005 && (mun - mu_t[nb - 1]).abs() < 0.005;
    f(
        "implied-mu",
        "table 3.4, table 3.3",
        implied_ok,
        format!(
            "The printed barycentric vectors of links 0 and {} imply μ_1 ≈ {:.3} and μ_{} ≈ {:.3}: the values of the table 3.2 masses, not those of table 3.3.",
            nb - 1,
            0.5 * (mu1_x + mu1_y),
            nb - 1,
            mun
        ),
        detail,
        "Table 3.4 and table 3.3 were not computed from the same μ; table 3.4 agrees with the masses. Link 1's vectors give a μ pair far from both, another sign that they are inconsistent (see barycenter-condition).",
    )
}

/// The joint offsets and link geometry the printed vectors imply.
fn implied_geometry(t: &Tables, printed: &Barycentric) -> Finding {
    let (p, nb) = (t.p, t.nb);
    let a = &p.table_2_1.a;
    let cm = &p.table_3_2.cm;
    let mut detail = Vec::new();
    // Link 0: r*_0 − c*_0 = r_0 = O_1 − cm_0.
    let r0v = printed.r_star[0] - printed.c_star[0];
    let joint1 = v2(cm[0]) + r0v;
    detail.push(format!(
        "link 0: r*_0 − c*_0 = {} puts joint 1 at {} with table 3.2's CM; table 2.1 has a_0 = {} m ({} further out in the printed vectors)",
        vec_m(r0v),
        vec_m(joint1),
        a[0],
        mm(joint1.x - a[0])
    ));
    detail.push(format!(
        "link 0: with table 2.1's joint the printed vectors put the base CM at {} instead of table 3.2's {}",
        vec_m(Vec2::new(a[0], 0.0) - r0v),
        vec_m(v2(cm[0]))
    ));
    for k in 1..nb {
        let span = printed.r_star[k] - printed.l_star[k];
        let cm_impl = printed.c_star[k] - printed.l_star[k];
        let nominal = if k < a.len() {
            format!("a_{k} = {} m along x (table 2.1)", a[k])
        } else {
            "0.210 m along x (end point of conventions.md)".to_string()
        };
        detail.push(format!(
            "link {k}: r* − l* = {} (length {:.4} m, {:.1}° off the link axis) against {nominal}",
            vec_m(span),
            span.norm(),
            span.y.atan2(span.x).to_degrees()
        ));
        detail.push(format!(
            "link {k}: c* − l* = {} is the CM from joint {k}; table 3.2 has {}",
            vec_m(cm_impl),
            vec_m(v2(cm[k]))
        ));
    }
    let span1 = printed.r_star[1] - printed.l_star[1];
    let geometry_ok =
        (joint1.x - a[0]).abs() <= REPRODUCE_TOL && (span1 - Vec2::new(a[1], 0.0)).norm() <= REPRODUCE_TOL;
    f(
        "implied-geometry",
        "table 3.4, table 2.1, table 3.2",
        geometry_ok,
        format!(
            "The printed vectors imply a different arm: joint 1 at x = {:.4} m (DH: {} m), and a link 1 from joint to joint of {:.4} m at {:.1}° (DH: {} m along the link).",
            joint1.x,
            a[0],
            (printed.r_star[1] - printed.l_star[1]).norm(),
            (printed.r_star[1] - printed.l_star[1])
                .y
                .atan2((printed.r_star[1] - printed.l_star[1]).x)
                .to_degrees(),
            a[1]
        ),
        detail,
        "Table 3.4 was computed from joint offsets other than table 2.1's (the base offset by about 13 mm) and from a link 1 CM and joint location that table 3.2 does not hold. spacearm follows conventions.md: table 2.1's offsets and table 3.2's CMs. The variant `offsets implied by table 3.4` in params/variants-thesis.toml lets the recordings decide.",
    )
}

/// Table 3.4 reproduced component by component from tables 3.2 and 2.1.
fn table_3_4_reproduction(nb: usize, derived: &Barycentric, printed: &Barycentric) -> Finding {
    let mut detail = Vec::new();
    let mut reproduced = Vec::new();
    let mut not_reproduced = Vec::new();
    for k in 0..nb {
        for (name, d, pr) in [
            ("l*", derived.l_star[k], printed.l_star[k]),
            ("c*", derived.c_star[k], printed.c_star[k]),
            ("r*", derived.r_star[k], printed.r_star[k]),
        ] {
            if k == 0 && name == "l*" {
                continue;
            }
            for (axis, dv, pv) in [("x", d.x, pr.x), ("y", d.y, pr.y)] {
                let label = format!("{name}_{k}.{axis}");
                if (dv - pv).abs() <= REPRODUCE_TOL {
                    reproduced.push(label);
                } else {
                    not_reproduced.push(format!(
                        "{label} (derived {dv:.4}, printed {pv:.4}, {:+.1} mm)",
                        (dv - pv) * 1e3
                    ));
                }
            }
        }
    }
    detail.push(format!("reproduced within 0.5 mm: {}", reproduced.join(", ")));
    detail.push(format!("not reproduced: {}", not_reproduced.join("; ")));
    f(
        "table-3-4-reproduction",
        "table 3.4 from tables 3.1, 3.2, 2.1",
        not_reproduced.is_empty(),
        format!(
            "{} of {} printed components of table 3.4 are reproduced from tables 3.2 and 2.1 within 0.5 mm.",
            reproduced.len(),
            reproduced.len() + not_reproduced.len()
        ),
        detail,
        "The base's y components and link 2's vectors follow from the tables (link 2's c*, r* to within 0.7 mm: the printed 0.128 and 0.185 are low by about 0.6 mm, whereas l* = −0.0243 fits exactly, so the printed c* cannot be a rounding of the same μ_2). The base's x components differ by the joint-offset discrepancy and link 1's by its different geometry (implied-geometry).",
    )
}

/// The base CM of table 3.1's puck loads against table 3.2's.
fn base_cm_table_3_1(t: &Tables) -> Finding {
    let (p, m) = (t.p, t.m);
    let cm = &p.table_3_2.cm;
    let pucks = &p.table_3_1.puck;
    let wsum: f64 = pucks.iter().map(|p| p.weight_kg).sum();
    let cm31 = pucks
        .iter()
        .fold(Vec2::zeros(), |a, p| a + Vec2::new(p.x, p.y) * p.weight_kg)
        / wsum;
    let base_kg = p.table_3_1.base_weight_lb * LB;
    let removed = base_kg - m[0];
    let shift = v2(cm[0]) - cm31;
    let lever = shift.norm() * m[0] / removed;
    let half = 0.5 * p.base_size.side_in * INCH;
    f(
        "base-cm-table-3-1",
        "table 3.1, table 3.2, §3.1.1",
        lever <= half,
        format!(
            "The puck loads of table 3.1 put the base CM at {}, not at table 3.2's {}.",
            vec_m(cm31),
            vec_m(v2(cm[0]))
        ),
        vec![
            format!(
                "puck loads add to {wsum:.2} kg; the base weighed {} lb = {base_kg:.3} kg ({:+.2} %; the thesis states agreement within {:.1} %, which holds)",
                p.table_3_1.base_weight_lb,
                100.0 * (wsum - base_kg) / base_kg,
                100.0 * p.table_3_1.stated_agreement
            ),
            format!(
                "removing the Link-1 parts ({removed:.3} kg) moves the CM by {} to table 3.2's value",
                vec_mm(shift)
            ),
            format!(
                "that shift needs the removed parts {lever:.2} m from the CM on the side opposite the shift; the base is {:.3} m across, and the parts sit at joint 1 (+x), which would move the CM to −x",
                2.0 * half
            ),
        ],
        "Table 3.2's base CM cannot be the corrected result of table 3.1 as described. The base CM drives c*_0, r*_0 and every dyadic; treat it as uncertain to about 3 cm and let a sweep over it (params/variants-thesis.toml) show what the recordings support.",
    )
}

/// The thruster's force and CM acceleration in their units.
fn thruster_force(t: &Tables) -> Finding {
    let (p, m_lb, m_45) = (t.p, t.m_lb, t.m_45);
    let g = 9.806_65;
    let force = p.thruster.scale_reading_g * 1e-3 * g;
    let lbf = force / (LB * g);
    let acc = force / m_45;
    let ok = (force - p.thruster.force_n).abs() < 0.0006
        && (lbf - p.thruster.force_lbf).abs() < 0.0006
        && (acc - p.thruster.cm_acceleration).abs() < 0.0006;
    f(
        "thruster-force",
        "§3.1.5, §4.5",
        ok,
        format!(
            "The thruster numbers agree: {} g on the scale is {force:.4} N = {lbf:.4} lbf, and {force:.3} N on {m_45} kg is {acc:.4} m/s².",
            p.thruster.scale_reading_g
        ),
        vec![
            format!(
                "printed: {} N, {} lbf, {} m/s²",
                p.thruster.force_n, p.thruster.force_lbf, p.thruster.cm_acceleration
            ),
            format!("with M = 50.36 lb the acceleration would be {:.4} m/s²", force / m_lb),
        ],
        "The thruster's expected CM acceleration (0.017 m/s², about 1.8 mg) is below the accelerometer noise of one sample; only averaging over many samples can show it.",
    )
}

/// The base inertia against a uniform square plate.
fn base_inertia(t: &Tables) -> Finding {
    let (p, m) = (t.p, t.m);
    let side = p.base_size.side_in * INCH;
    let plate = m[0] * 2.0 * side * side / 12.0;
    let i0 = p.table_3_5.inertia[0];
    f(
        "base-inertia",
        "table 3.5, §2.1",
        (i0 - plate).abs() / plate < 0.15,
        format!(
            "I_0 = {i0} kg m² is close to a uniform {} in square of {} kg ({plate:.3} kg m², {:+.1} %).",
            p.base_size.side_in,
            m[0],
            100.0 * (i0 - plate) / plate
        ),
        vec![format!("uniform square plate: m (a² + b²)/12 = {plate:.4} kg m²")],
        "The base inertia is an estimate from an assumed mass distribution (§3.1.4); its order of magnitude is right, but a ±20 % error would be unremarkable. A grid sweep over link[0].inertia tests it against the recordings.",
    )
}

/// Table 2.1's out-of-plane offset.
fn dh_out_of_plane(p: &Published) -> Finding {
    f(
        "dh-out-of-plane",
        "table 2.1",
        true,
        format!(
            "Table 2.1's d_1 = {} m is an out-of-plane offset and has no effect on the planar model.",
            p.table_2_1.d[0]
        ),
        vec![],
        "Nothing to do.",
    )
}

/// H⁺ at the home pose from the printed vectors against the derived one.
fn printed_vectors_h_plus(home: &PoseDynamics, hp: &PoseDynamics) -> Finding {
    let n = home.h_plus.len();
    let mut worst = (0.0, 0, 0);
    let mut detail = Vec::new();
    for i in 2..n {
        for j in i..n {
            let a = home.h_plus[i][j];
            let b = hp.h_plus[i][j];
            let rel = (b - a) / a.abs().max(1e-12);
            detail.push(format!(
                "H⁺[{i},{j}]: derived {a:.5}, from printed table 3.4 {b:.5} kg m² ({:+.1} %)",
                100.0 * rel
            ));
            if rel.abs() > f64::abs(worst.0) {
                worst = (rel, i, j);
            }
        }
    }
    f(
        "printed-vectors-h-plus",
        "table 3.4, §3.1.4",
        worst.0.abs() < 0.02,
        format!(
            "H⁺ at the home pose from the printed table 3.4 (through the thesis's dyadic formulas) differs from the derived H⁺ by up to {:+.1} % (entry [{},{}]).",
            100.0 * worst.0,
            worst.1,
            worst.2
        ),
        detail,
        "This is how much the table inconsistencies matter to the calculated accelerations: the joint-space inertia, and with it every predicted q̈ and θ̈, scales with these entries.",
    )
}
