//! `results.csv`: every variant × run × level × channel, written by the
//! `csv` crate's writer (fields quoted where they need it: a run label or
//! a variant name with a comma, a quote or a line break stays one field).
//!
//! The rows of a block of variants are formatted into memory by one `csv`
//! writer each, blocks in parallel (rayon), and written to the file in
//! variant order, a window of blocks at a time: the file is the same on any
//! number of threads, and memory stays bounded (a window is about 60 MB).
//! Every repeated field (variant, run label, channel, unit) is formatted
//! once, and the numbers go through one reused buffer.

use super::super::SweepResults;
use super::super::data::SweepData;
use super::super::variants::VariantSet;
use super::format::write_g7;
use anyhow::Context;
use rayon::prelude::*;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

/// The header of `results.csv`.
pub const RESULTS_HEADER: [&str; 12] = [
    "variant_index",
    "variant",
    "run",
    "level",
    "channel",
    "unit",
    "in_score",
    "samples",
    "rms_error",
    "ratio_to_nominal",
    "correlation",
    "slope",
];

/// Variants per block, and blocks per window.
const BLOCK: usize = 64;
const WINDOW: usize = 64;

/// What every row of a run repeats.
struct RunFields<'a> {
    label: &'a str,
    /// Acceleration channels: (id, unit).
    accel: Vec<(String, &'static str)>,
}

/// Write `results.csv` (every variant × run × level × channel) to `path`.
pub fn write_results_csv(path: &Path, set: &VariantSet, data: &SweepData, res: &SweepResults) -> anyhow::Result<()> {
    let err = || format!("cannot write {}", path.display());
    let f = std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
    let mut out = std::io::BufWriter::with_capacity(1 << 20, f);
    let mut header = csv::Writer::from_writer(Vec::new());
    header.write_record(RESULTS_HEADER)?;
    out.write_all(&header.into_inner()?).with_context(err)?;
    let runs: Vec<RunFields> = data
        .runs
        .iter()
        .map(|r| RunFields {
            label: &r.label,
            accel: r
                .accel
                .channel_ids()
                .into_iter()
                .map(|id| {
                    let unit = crate::analysis::prepared::channel_unit(&id);
                    (id, unit)
                })
                .collect(),
        })
        .collect();
    let n = res.variants.len();
    let starts: Vec<usize> = (0..n).step_by(BLOCK).collect();
    for window in starts.chunks(WINDOW) {
        let blocks: Vec<csv::Result<Vec<u8>>> = window
            .par_iter()
            .map(|&s| block(set, data, res, &runs, s..(s + BLOCK).min(n)))
            .collect();
        for b in blocks {
            out.write_all(&b?).with_context(err)?;
        }
    }
    out.flush().with_context(err)?;
    Ok(())
}

/// The rows of variants `range`, as CSV bytes.
fn block(
    set: &VariantSet,
    data: &SweepData,
    res: &SweepResults,
    runs: &[RunFields],
    range: std::ops::Range<usize>,
) -> csv::Result<Vec<u8>> {
    let mut w = csv::WriterBuilder::new()
        .buffer_capacity(1 << 16)
        .from_writer(Vec::with_capacity(range.len() * (16 << 10)));
    let nom = &res.variants[set.nominal];
    let mut num = String::new();
    let mut number = |w: &mut csv::Writer<Vec<u8>>, x: f64| -> csv::Result<()> {
        num.clear();
        write_g7(&mut num, x);
        w.write_field(&num)
    };
    let mut index = String::new();
    let mut count = String::new();
    for vi in range {
        let v = &res.variants[vi];
        index.clear();
        let _ = write!(index, "{vi}");
        let name = set.variants[vi].name.as_str();
        for (ri, (run, fields)) in data.runs.iter().zip(runs).enumerate() {
            let (o, n) = res.layout.accel[ri];
            for k in 0..n {
                let f = &v.accel[o + k];
                let (id, unit) = &fields.accel[k];
                count.clear();
                let _ = write!(count, "{}", f.samples);
                for s in [index.as_str(), name, fields.label, "accel", id, unit, "true", &count] {
                    w.write_field(s)?;
                }
                number(&mut w, f.rms_difference)?;
                number(&mut w, f.rms_difference / nom.accel[o + k].rms_difference)?;
                number(&mut w, f.correlation)?;
                number(&mut w, f.slope)?;
                w.write_record(None::<&[u8]>)?;
            }
            let (o, n) = res.layout.position[ri];
            if let Some(p) = &run.position {
                for k in 0..n {
                    let id = &p.channels[k];
                    let unit = super::super::position::channel_unit(id);
                    let scored = if p.scored[k] { "true" } else { "false" };
                    for s in [index.as_str(), name, fields.label, "position", id, unit, scored, ""] {
                        w.write_field(s)?;
                    }
                    number(&mut w, v.position[o + k])?;
                    number(&mut w, v.position[o + k] / nom.position[o + k])?;
                    w.write_record(["", ""])?;
                }
            }
        }
    }
    w.into_inner().map_err(|e| e.into_error().into())
}
