//! Whole experimental protocols: train a set of agents, evaluate each on the test grid and
//! write one report. `quadseek experiment thesis|ued` runs them.

pub mod thesis;
pub mod ued;

use crate::error::{LearnError, Result};

pub use thesis::{ThesisExperiment, run_thesis};
pub use ued::{UedExperiment, run_ued_comparison};

/// Both protocols scale every budget by `--scale`, which must leave them positive.
fn check_scale(scale: f64) -> Result<()> {
    if !(scale > 0.0 && scale.is_finite()) {
        return Err(LearnError::Usage(format!(
            "--scale must be a positive number, got {scale}"
        )));
    }
    Ok(())
}
