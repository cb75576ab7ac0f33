//! Whole experimental protocols: train a set of agents, evaluate each on the test grid and
//! write one report. `quadseek experiment thesis|ued` runs them.

pub mod thesis;
pub mod ued;

pub use thesis::{ThesisExperiment, run_thesis};
pub use ued::{UedExperiment, run_ued_comparison};
