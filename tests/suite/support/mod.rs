//! Shared test support: an independent direct-kinematics Lagrangian
//! (no barycentric vectors anywhere), dual numbers to differentiate it
//! exactly, and random planar chains.
#![allow(dead_code, clippy::needless_range_loop, clippy::type_complexity)]

pub mod dual;
pub mod lagrange;
pub mod spot_audit;

use spacearm::effects::Effect;
use spacearm::params::Params;
use spacearm::rng::Rng;
use std::path::{Path, PathBuf};

/// Path of a file in the repository.
pub fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// The nominal vehicle.
/// The independent simulator's sample recordings (a copy of
/// `../shared/samples`, kept in the repository so that the tests that
/// compare against them always run).
pub fn samples() -> PathBuf {
    repo("tests/fixtures/independent-samples")
}

/// The full diagnosis of a folder with the nominal vehicle and the
/// default options, the experiment from its experiment.toml or inferred.
pub fn diagnose_dir(dir: &Path) -> spacearm::diagnose::Diagnosis {
    spacearm::diagnose::diagnose_folder(
        dir,
        &spacearm::recording::ExperimentOverrides::default(),
        &repo("params/abv.toml"),
        &spacearm::diagnose::Options::default(),
        true,
        &|| {},
    )
    .unwrap_or_else(|e| panic!("{}: {e:#}", dir.display()))
}

pub fn abv() -> Params {
    Params::load(&repo("params/abv.toml")).expect("params/abv.toml loads")
}

/// A random planar chain with `n` moving links, as parameter-file text.
/// Masses 0.5–15 kg, inertias 0.002–0.3 kg m², CMs and joints off-axis so
/// that every cross-product term is exercised.
pub fn random_chain_text(n: usize, seed: u64) -> String {
    let mut r = Rng::new(seed);
    let mut s = String::new();
    for _k in 0..=n {
        s += &format!(
            "[[link]]\nmass = {}\ninertia = {}\ncm = [{}, {}]\nnext = [{}, {}]\n",
            r.range(0.5, 15.0),
            r.range(0.002, 0.3),
            r.range(-0.05, 0.2),
            r.range(-0.05, 0.05),
            r.range(0.1, 0.3),
            r.range(-0.05, 0.05)
        );
    }
    for _ in 0..n {
        s += "[[joint]]\ntorque_constant = 6.0\ncurrent_limit = 0.9\n";
    }
    s += "[imu]\nat = [-0.1, 0.02]\n";
    s += "[[puck]]\nlink = 0\nat = [0.05, 0.1]\n";
    s += &format!("[[puck]]\nlink = {n}\nat = [0.2, 0.0]\n");
    s += "[[thruster]]\nid = 1\nat = [-0.15, -0.12]\ndirection = [1.0, 0.0]\nforce = 0.4\n";
    s
}

/// A random chain, parsed.
pub fn random_chain(n: usize, seed: u64) -> Params {
    Params::from_str(&random_chain_text(n, seed), Path::new("random.toml")).expect("random chain is valid")
}

/// Maximum absolute entry.
pub fn max_abs(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |a: f64, b| a.max(b.abs()))
}

/// Same effect (kind and joint or link), parameters aside.
pub fn same_effect_kind(a: &Effect, b: &Effect) -> bool {
    use Effect::*;
    match (a, b) {
        (JointViscous { joint: x, .. }, JointViscous { joint: y, .. })
        | (JointCoulomb { joint: x, .. }, JointCoulomb { joint: y, .. })
        | (TorqueConstant { joint: x, .. }, TorqueConstant { joint: y, .. }) => x == y,
        (InertiaError { link: x, .. }, InertiaError { link: y, .. })
        | (MassError { link: x, .. }, MassError { link: y, .. }) => x == y,
        (JointOffset { joint: x, .. }, JointOffset { joint: y, .. })
        | (JointPosition { joint: x, .. }, JointPosition { joint: y, .. }) => x == y,
        (ThrusterScale { thruster: x, .. }, ThrusterScale { thruster: y, .. }) => x == y,
        (ThrustAxisScale { axis: x, .. }, ThrustAxisScale { axis: y, .. }) => x == y,
        _ => a.id() == b.id(),
    }
}

/// The parameters of an effect, in the order of `diagnose::parameter_names`.
pub fn effect_values(e: &Effect) -> Vec<f64> {
    use Effect::*;
    match *e {
        JointViscous { b, .. } => vec![b],
        JointCoulomb { f, .. } => vec![f],
        PuckDrag { c } => vec![c],
        TableTilt { gx, gy } => vec![gx, gy],
        TorqueConstant { k_tau, .. } => vec![k_tau],
        CurrentClip { i_max } => vec![i_max],
        ImuOffset { x, y } => vec![x, y],
        GyroBias { bias } => vec![bias],
        InertiaError { inertia, .. } => vec![inertia],
        EncoderDelay { samples } => vec![samples as f64],
        MassError { mass, .. } => vec![mass],
        JointOffset { angle, .. } => vec![angle],
        ThrustScale { k } => vec![k],
        JointPosition { x, y, .. } => vec![x, y],
        BaseFriction { c, c_rot } => vec![c, c_rot],
        ThrusterScale { .. }
        | ThrustAxisScale { .. }
        | ThrustValveDecay { .. }
        | TableSlope { .. }
        | TrackedPoint { .. } => e.real_parameters().iter().map(|(_, v)| *v).collect(),
    }
}

/// The size of each parameter of an effect against which its estimate is
/// judged: for effects that perturb a nominal value (torque constant,
/// inertia, IMU position) the perturbation, |true − nominal| (the offset's
/// length for the IMU); for the others the value itself (the tilt's length
/// for the tilt, the offset's length for the tracked point).
pub fn effect_sizes(e: &Effect, p: &Params) -> Vec<f64> {
    use Effect::*;
    match *e {
        TorqueConstant { joint, k_tau } => vec![(k_tau - p.file.joints[joint - 1].torque_constant).abs()],
        InertiaError { link, inertia } => vec![(inertia - p.file.links[link].inertia).abs()],
        MassError { link, mass } => vec![(mass - p.file.links[link].mass).abs()],
        ThrustScale { k } | ThrusterScale { k, .. } | ThrustAxisScale { k, .. } => vec![(k - 1.0).abs()],
        ImuOffset { x, y } => {
            let d = (x - p.file.imu.at[0]).hypot(y - p.file.imu.at[1]);
            vec![d, d]
        }
        TableTilt { gx, gy } => vec![gx.hypot(gy); 2],
        JointPosition { joint, x, y } => {
            let n = p.file.links[joint - 1].next;
            vec![(x - n[0]).hypot(y - n[1]); 2]
        }
        // The tracked point's offset from the base's origin (nominal 0, 0),
        // and the slope's: its length, and its gradient's size.
        TrackedPoint { x, y } => vec![x.hypot(y); 2],
        TableSlope {
            gx,
            gy,
            gxx,
            gxy,
            gyx,
            gyy,
        } => {
            let g = gx.hypot(gy);
            let h = (gxx * gxx + gxy * gxy + gyx * gyx + gyy * gyy).sqrt();
            vec![g, g, h, h, h, h]
        }
        _ => effect_values(e).iter().map(|v| v.abs()).collect(),
    }
}
