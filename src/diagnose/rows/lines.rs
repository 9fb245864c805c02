//! The per-line rows: the camera's CM (Table x and y) against the double
//! integrals of the known and the candidate forces, and the camera's
//! attitude against the integrated gyro; each with its per-run unknowns
//! (initial position and velocity, attitude offset) projected out.

use crate::diagnose::candidates::Kind;
use crate::math::Vec2;

use super::windows::Frame;
use super::{Group, Row};

/// The vision and attitude rows, appended to `rows`.
pub(super) fn line_rows(f: &Frame, rows: &mut Vec<Row>) {
    let (s, smp) = (f.s, f.smp);
    let len = s.t.len();
    let m_total = f.model.total_mass();
    // Double integrals of the thrust and of the drag (c = 1) force per unit mass.
    let mut dthr = vec![Vec2::zeros(); len];
    let mut ddrag = vec![Vec2::zeros(); len];
    let (mut vthr, mut vdrag) = (Vec2::zeros(), Vec2::zeros());
    let mut gyro_int = vec![0.0; len];
    let ok = &smp.ok;
    for i in 0..len.saturating_sub(1) {
        let dt = s.t[i + 1] - s.t[i];
        let (ft0, ft1) = (
            if ok[i] { smp.f_thr[i] } else { Vec2::zeros() },
            if ok[i + 1] { smp.f_thr[i + 1] } else { Vec2::zeros() },
        );
        let (fd0, fd1) = (
            if ok[i] { smp.f_drag[i] } else { Vec2::zeros() },
            if ok[i + 1] { smp.f_drag[i + 1] } else { Vec2::zeros() },
        );
        let vthr_new = vthr + 0.5 * (ft0 + ft1) * dt / m_total;
        let vdrag_new = vdrag + 0.5 * (fd0 + fd1) * dt / m_total;
        dthr[i + 1] = dthr[i] + 0.5 * (vthr + vthr_new) * dt;
        ddrag[i + 1] = ddrag[i] + 0.5 * (vdrag + vdrag_new) * dt;
        vthr = vthr_new;
        vdrag = vdrag_new;
        gyro_int[i + 1] = gyro_int[i] + 0.5 * (s.gyro[i] + s.gyro[i + 1]) * dt;
    }
    let vis: Vec<usize> = (0..len).filter(|&i| smp.cm_vis[i].x.is_finite()).collect();
    for c in 0..2 {
        let comp = |v: Vec2| if c == 0 { v.x } else { v.y };
        for &i in &vis {
            let mut x = vec![0.0; f.ncol];
            for (ci, cand) in f.cands.iter().enumerate() {
                let col = f.offs[ci];
                match cand.kind {
                    Kind::PuckDrag => x[col] = comp(ddrag[i]),
                    Kind::ThrustScale => x[col] = comp(dthr[i]),
                    Kind::TableTilt => x[col + c] = 0.5 * (s.t[i] - s.t[0]).powi(2),
                    _ => {}
                }
            }
            rows.push(Row {
                group: Group::Vision(c),
                t: (s.t[i], s.t[i]),
                y: comp(smp.cm_vis[i]) - comp(dthr[i]),
                x,
                scale: 0.0,
                imputed: false,
                extra_var: 0.0,
                unknown: Vec::new(),
            });
        }
    }
    for &i in &vis {
        let mut x = vec![0.0; f.ncol];
        for (ci, cand) in f.cands.iter().enumerate() {
            if cand.kind == Kind::GyroBias {
                x[f.offs[ci]] = s.t[i] - s.t[0];
            }
        }
        // The integrated gyro's own quadrature error grows with the rotation.
        rows.push(Row {
            group: Group::Attitude,
            t: (s.t[i], s.t[i]),
            y: s.base[2][i] - gyro_int[i],
            x,
            scale: gyro_int[i].abs(),
            imputed: false,
            extra_var: 0.0,
            unknown: Vec::new(),
        });
    }
}

/// Remove the per-run unknowns of the per-line rows by projection
/// (Frisch–Waugh): the CM's initial position and velocity from the vision
/// rows (span{1, t} per component) and the attitude offset from the attitude
/// rows (span{1}).
pub(super) fn project_nuisance(rows: &mut [Row]) {
    for g in [Group::Vision(0), Group::Vision(1), Group::Attitude] {
        let idx: Vec<usize> = (0..rows.len()).filter(|&i| rows[i].group == g).collect();
        if idx.len() < 3 {
            continue;
        }
        let ts: Vec<f64> = idx.iter().map(|&i| rows[i].t.0).collect();
        let n = ts.len() as f64;
        let mt = ts.iter().sum::<f64>() / n;
        let stt: f64 = ts.iter().map(|t| (t - mt).powi(2)).sum();
        let with_slope = g != Group::Attitude;
        let project = |v: &[f64]| -> Vec<f64> {
            let mv = v.iter().sum::<f64>() / n;
            let slope = if with_slope {
                ts.iter().zip(v).map(|(t, x)| (t - mt) * (x - mv)).sum::<f64>() / stt.max(1e-300)
            } else {
                0.0
            };
            ts.iter().zip(v).map(|(t, x)| x - mv - slope * (t - mt)).collect()
        };
        let y: Vec<f64> = idx.iter().map(|&i| rows[i].y).collect();
        let yp = project(&y);
        let ncol = rows[idx[0]].x.len();
        for (k, &i) in idx.iter().enumerate() {
            rows[i].y = yp[k];
        }
        for c in 0..ncol {
            let col: Vec<f64> = idx.iter().map(|&i| rows[i].x[c]).collect();
            if col.iter().all(|v| *v == 0.0) {
                continue;
            }
            let cp = project(&col);
            for (k, &i) in idx.iter().enumerate() {
                rows[i].x[c] = cp[k];
            }
        }
    }
}
