//! Whole experimental protocols: train a set of agents, evaluate each on the test grid and
//! write one report. `quadseek experiment NAME` runs them.

pub mod thesis;

pub use thesis::{ThesisExperiment, run_thesis};
