//! The thrust check of a run: PhaseSpace's system-CM acceleration against
//! the commanded force over the total mass, at a fitted delay, with the
//! stamps handled as [`TIME_BASE`] says.

mod folder;
mod options;
mod output;
mod ratio;
mod run;
mod windows;

pub use folder::*;
pub use options::*;
pub use output::*;
pub use ratio::*;
pub use run::*;
use windows::*;
