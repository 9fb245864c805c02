//! Where a diagnosis's time goes: reading, the identification (selection,
//! alternatives, evidence, checks) and the rest (held-out comparisons, the
//! residual windows), for each folder given; and for a folder with no
//! currents (SPOT), reading against the torque-free diagnosis.
//!
//!   cargo run --release --example diagnose_phases -- data/2dof data/thruster
//!   cargo run --release --example diagnose_phases -- --spot /path/to/logs
use spacearm::diagnose::*;
use spacearm::torque_free;
use std::path::{Path, PathBuf};
use std::time::Instant;

fn best<T>(n: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut t = f64::INFINITY;
    let mut out = None;
    for _ in 0..n {
        let s = Instant::now();
        let r = f();
        t = t.min(s.elapsed().as_secs_f64());
        out = Some(r);
    }
    (t, out.expect("at least one pass"))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let spot = args.first().is_some_and(|a| a == "--spot");
    let dirs: Vec<PathBuf> = args.iter().filter(|a| *a != "--spot").map(PathBuf::from).collect();
    let defaults = Path::new("params/abv.toml");
    let ov = if spot {
        spacearm::recording::ExperimentOverrides {
            params: Some("params/spot/red.toml".into()),
            columns: Some("params/columns/spot-red.toml".into()),
            ..Default::default()
        }
    } else {
        Default::default()
    };
    for dir in &dirs {
        let (t_read, f) = best(3, || read_folder(dir, &ov, defaults, false).expect("readable folder"));
        if spot {
            let (t_diag, d) = best(3, || {
                torque_free::diagnose(dir, f.experiment.clone(), f.params.clone(), &f.runs, f.failures.clone())
            });
            println!(
                "{}: {} runs read in {:.3} s; torque-free diagnosis {:.3} s ({} audited, {} candidates per step)",
                dir.display(),
                f.runs.len(),
                t_read,
                t_diag,
                d.nominal.runs.iter().filter(|r| r.audited()).count(),
                d.selection.steps.first().map_or(0, |s| s.len())
            );
            continue;
        }
        let th = Default::default();
        let (t_id, _) = best(3, || {
            identify(&Inputs {
                runs: &f.runs,
                params: &f.params,
                experiment: &f.experiment,
                thresholds: &th,
            })
        });
        let (t_all, d) = best(3, || {
            diagnose_folder(dir, &ov, defaults, &Options::default(), false, &|| {}).expect("diagnosis")
        });
        println!(
            "{}: {} runs; whole diagnosis {:.3} s = reading {:.3} s + identification {:.3} s + held-out comparisons and residual windows {:.3} s; {} named",
            dir.display(),
            f.runs.len(),
            t_all,
            t_read,
            t_id,
            (t_all - t_read - t_id).max(0.0),
            d.identification.found.len()
        );
    }
}
