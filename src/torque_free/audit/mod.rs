//! The momentum audit of runs with no torque, in two states: before the
//! arm's power-on motion and after it, with the state allowed to change
//! across it ([`design`]), each run audited with σ ([`run`]), and the
//! folder's form and pooled ratios ([`folder`]).

pub mod design;
pub mod folder;
pub mod run;

pub use design::{Design, Drift, Form, NoDesign};
pub use folder::{FolderAudit, Pooled, audit_folder, pool};
pub use run::{Est, RunAudit, audit_design, audit_run};
