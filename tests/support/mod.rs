//! Shared test support: an independent direct-kinematics Lagrangian
//! (no barycentric vectors anywhere), dual numbers to differentiate it
//! exactly, and random planar chains.
#![allow(dead_code, clippy::needless_range_loop, clippy::type_complexity)]

pub mod dual;
pub mod lagrange;

use spacearm::params::Params;
use spacearm::rng::Rng;
use std::path::{Path, PathBuf};

/// Path of a file in the repository.
pub fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// The nominal vehicle.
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
