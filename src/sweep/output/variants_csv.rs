//! `variants.csv`: one row per variant, its rank, scores, per-channel
//! ratios and correlations, swept values and overrides.

use super::super::SweepResults;
use super::super::score::Scores;
use super::super::variants::{Group, VariantSet};
use super::format::g7;

/// `variants.csv`: one row per variant.
pub fn variants_csv(set: &VariantSet, scores: &Scores, res: &SweepResults) -> anyhow::Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut swept: Vec<String> = Vec::new();
    for g in &set.grids {
        for k in &g.keys {
            if !swept.contains(k) {
                swept.push(k.clone());
            }
        }
    }
    if let Some(mc) = &set.monte_carlo {
        for p in &mc.params {
            if !swept.contains(&p.key) {
                swept.push(p.key.clone());
            }
        }
    }
    let mut h: Vec<String> = [
        "index",
        "rank",
        "name",
        "group",
        "score",
        "score_accel",
        "score_position",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    h.extend(scores.channels.accel.iter().map(|c| format!("ratio_{c}")));
    h.extend(scores.channels.accel.iter().map(|c| format!("corr_{c}")));
    h.extend(scores.channels.position.iter().map(|c| format!("ratio_{c}")));
    h.extend(swept.iter().map(|k| format!("value:{k}")));
    h.extend(
        [
            "same_as_nominal",
            "runs_evaluated",
            "runs_reused",
            "failures",
            "overrides",
            "note",
        ]
        .map(String::from),
    );
    w.write_record(&h)?;
    for v in &set.variants {
        let s = &scores.variants[v.index];
        let r = &res.variants[v.index];
        let group = match v.group {
            Group::Named => "named".to_string(),
            Group::Grid(g) => format!("grid: {}", set.grids[g].name),
            Group::MonteCarlo => "monte_carlo".into(),
        };
        let mut row = vec![
            v.index.to_string(),
            s.rank.to_string(),
            v.name.clone(),
            group,
            g7(s.score),
            g7(s.accel),
            g7(s.position),
        ];
        row.extend(s.accel_channels.iter().map(|x| g7(*x)));
        row.extend(s.correlation.iter().map(|x| g7(*x)));
        row.extend(s.position_channels.iter().map(|x| g7(*x)));
        for k in &swept {
            let val = match v.group {
                Group::Grid(g) => set.grids[g].keys.iter().position(|x| x == k).map(|j| v.coords[j]),
                Group::MonteCarlo => set
                    .monte_carlo
                    .as_ref()
                    .and_then(|mc| mc.params.iter().position(|p| &p.key == k))
                    .map(|j| v.coords[j]),
                Group::Named => None,
            };
            row.push(val.map(g7).unwrap_or_default());
        }
        row.push(s.same_as_nominal.to_string());
        row.push(r.evaluated.to_string());
        row.push(r.reused.to_string());
        row.push(r.failures.join(" | "));
        row.push(v.overrides_text());
        row.push(v.note.clone());
        w.write_record(&row)?;
    }
    Ok(w.into_inner()?)
}
