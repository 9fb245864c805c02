//! The chapter-3 tables and the audit of the thesis's printed numbers.

#![allow(clippy::needless_range_loop)]

use crate::support;

use spacearm::audit::{self, Published};
use support::{abv, repo};

fn report() -> audit::Report {
    let published = Published::load(&repo("params/thesis-published.toml")).unwrap();
    audit::report(&abv(), &published).unwrap()
}

/// The entries of table 3.4 that tables 3.2 and 2.1 determine, reproduced to
/// 0.5 mm. The others cannot be: the base's x components were printed with a
/// joint-1 offset of 0.206 m instead of DH a₀ = 0.193 m; link 1's vectors
/// imply a different CM and joint 2 location; link 2's printed c*, r* imply a
/// CM at 0.1523 m and an end point at 0.2093 m (table 3.2 and conventions.md:
/// 0.153 m and 0.210 m). The audit reports each of those.
#[test]
fn reproducible_entries_of_table_3_4_match_to_half_a_millimetre() {
    let r = report();
    let reproducible = [
        ("c*", 0, 1),
        ("r*", 0, 1),
        ("l*", 2, 0),
        ("l*", 2, 1),
        ("c*", 2, 1),
        ("r*", 2, 1),
    ];
    for (name, link, axis) in reproducible {
        let row = r
            .barycentric
            .iter()
            .find(|v| v.vector == name && v.link == link)
            .unwrap();
        let d = row.diff.unwrap()[axis];
        assert!(
            d.abs() <= 0.5e-3,
            "{name}_{link}[{axis}]: derived {:?}, printed {:?}",
            row.derived,
            row.thesis
        );
    }
}

/// μ follows from the masses: μ_1 = m_0/M, μ_2 = (m_0+m_1)/M.
#[test]
fn mu_follows_from_the_masses() {
    let r = report();
    let m = [14.39, 4.189, 3.518];
    let total: f64 = m.iter().sum();
    assert!((r.mu[1].derived - m[0] / total).abs() < 1e-15);
    assert!((r.mu[2].derived - (m[0] + m[1]) / total).abs() < 1e-15);
    assert_eq!(r.mu[1].thesis, Some(0.630));
    assert!((r.mu[2].diff.unwrap() - ((m[0] + m[1]) / total - 0.790)).abs() < 1e-12);
}

/// The audit finds each inconsistency of the printed tables, with numbers.
#[test]
fn audit_names_the_inconsistencies() {
    let r = report();
    let find = |id: &str| {
        r.findings
            .iter()
            .find(|f| f.id == id)
            .unwrap_or_else(|| panic!("no finding {id}"))
    };
    for id in [
        "total-mass",
        "mu-vs-masses",
        "barycenter-condition",
        "implied-geometry",
        "base-cm-table-3-1",
        "table-3-4-reproduction",
        "printed-vectors-h-plus",
    ] {
        assert!(!find(id).consistent, "{id} should be inconsistent");
    }
    assert!(find("thruster-force").consistent);
    // The barycenter condition fails for link 1 only.
    let bc = find("barycenter-condition");
    assert!(
        bc.summary.contains("link 1") && !bc.summary.contains("link 0") && !bc.summary.contains("link 2"),
        "{}",
        bc.summary
    );
    // The base's joint offset implied by the printed vectors.
    assert!(find("implied-geometry").summary.contains("0.2063"));
}

/// H⁺ at the home pose is the matrix the model gives at q = 0.
#[test]
fn home_h_plus_is_spd_and_matches_model() {
    let r = report();
    let h = &r.home.h_plus;
    assert_eq!(h.len(), 5);
    assert!((h[0][0] - 22.097).abs() < 1e-12);
    let m = nalgebra::DMatrix::from_fn(5, 5, |i, j| h[i][j]);
    assert!(m.symmetric_eigen().eigenvalues.min() > 0.0);
    // D = Σ D_j and D_q = [D_1 + D_2, D_2] (thesis §3.1.4.2).
    assert!((r.home.d - r.home.d_j.iter().sum::<f64>()).abs() < 1e-12);
    assert!((r.home.d_q[0] - (r.home.d_j[1] + r.home.d_j[2])).abs() < 1e-12);
    assert!((r.home.d_q[1] - r.home.d_j[2]).abs() < 1e-12);
    assert!((r.home.d - h[2][2]).abs() < 1e-12);
}
