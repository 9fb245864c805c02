use spacearm::diagnose::*;
fn main() {
    let dir = std::path::PathBuf::from(std::env::args().nth(1).unwrap());
    let ov = spacearm::recording::ExperimentOverrides {
        params: Some("params/spot/red.toml".into()),
        columns: Some("params/columns/spot-red.toml".into()),
        ..Default::default()
    };
    let t0 = std::time::Instant::now();
    let o = diagnose_any(&dir, &ov, std::path::Path::new("params/abv.toml"), &Options::default(), false, &|| {}).unwrap();
    eprintln!("time {:?}", t0.elapsed());
    if let Outcome::TorqueFree(d) = o {
        for r in &d.nominal.runs { println!("{} ratio {:.3}±{:.3} kappa {:.3}±{:.3} pred {:.4} {:?}", r.run, r.ratio, r.ratio_sigma, r.translation_ratio, r.translation_sigma, r.predicted_rotation, r.status); }
        println!("pooled {:.3}±{:.3}  after {:.3}±{:.3}", d.nominal.ratio, d.nominal.ratio_sigma, d.after.ratio, d.after.ratio_sigma);
        for o in &d.selection.outliers { println!("OUTLIER {} {}", o.run, o.sentence); }
        for (i, st) in d.selection.steps.iter().enumerate() {
            for c in st { println!("step{i} {} v={:?} nom={:?} sJ={:?} floor={:?} z={:.1} chi2 nom {:.0} fit {:.0} held {:.0} improved {} rej {:?}", c.term, c.value, c.nominal, c.sigma_jackknife, c.floor, c.z, c.chi2_nominal, c.chi2_fit, c.chi2_held_out, c.improved, c.rejected); }
        }
        println!("found {:?}", d.effects());
        println!("ambig {:?}", d.selection.ambiguous.as_ref().map(|a| (&a.best.term, &a.alternatives, &a.paired_t)));
        for r in &d.residuals { println!("res {} th {:.2e}->{:.2e} (noise {:.1e}) pos {:.2e}->{:.2e} (noise {:.1e})", r.run, r.theta_rms_before, r.theta_rms_after, r.noise_theta, r.position_rms_before, r.position_rms_after, r.noise_position); }
        println!("failures {}", d.failures.len());
        for f in &d.failures { println!("  {}", f.1); }
    }
}
