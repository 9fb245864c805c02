//! The integration suite, one test binary: each file of `tests/suite/` is a
//! module here, so the suite links the library once instead of once per
//! file (the clean build of 45 binaries was most of CI's time).
//!
//! Run one file's tests with a filter on its module path, e.g.
//! `cargo test --test suite diagnose::` or
//! `cargo test --test suite recovery_matrix::recovery_matrix -- --ignored --exact`.
//! Tests here share one process: none may set environment variables or the
//! working directory (the CLI tests pass both to the child they spawn).

mod support;

mod analysis;
mod analysis_thrust;
mod architecture;
mod audit;
mod bundled_data;
mod cli_analyze;
mod cli_anywhere;
mod cli_bad_input;
mod cli_params;
mod cli_safety;
mod cli_simulate;
mod conservation;
mod diagnose;
mod diagnose_torque_free;
mod diagnosis_stable;
mod faults;
mod fuzz_regressions;
mod house;
mod independent_samples;
mod integrate;
mod integrator;
mod model_batch;
mod model_physics;
mod momentum_audit;
mod params_files;
mod recording_fuzz;
mod recording_io;
mod recording_limits;
mod recording_options;
mod recording_samples;
mod recording_spot;
mod recovery_matrix;
mod report_index;
mod sim_effects;
mod sim_extras;
mod sim_forms;
mod sim_physics;
mod sim_vs_independent;
mod spot_audit;
mod spot_matrix;
mod spot_sim;
mod spot_thrust;
mod sweep;
