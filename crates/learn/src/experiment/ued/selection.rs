//! The levels every protagonist is flown on while it trains, and checkpoint selection:
//! the checkpoint with the best greedy success on held-out validation levels is kept in
//! `selected/` and evaluated like the final one.

use std::path::Path;

use crate::error::{LearnError, Result};
use serde::{Deserialize, Serialize};

use super::SELECTED_DIR;
use crate::agent::NetworkPolicy;
use crate::agent::checkpoint::POLICY_FILES;
use crate::eval::levels::{GridCell, NamedLevel};
use crate::eval::{EvalOptions, THESIS_GRID_SEED, evaluate_grid, evaluate_suite, thesis_grid};
use crate::fsutil::copy_files;
use crate::ued::dr::random_level;
use crate::ued::params::ParamRanges;
use quadseek_sim::level::{Feasibility, feasible_with};
use quadseek_sim::{SimConfig, derive_seed, rng_from_seed};

/// The levels every protagonist is flown on while it trains, drawn once per experiment.
pub struct HeldOut {
    /// The test curve's small grid (10 levels per cell, not the final grid's levels).
    curve_grid: Vec<GridCell>,
    /// Checkpoint selection's levels: feasible draws from the parameter ranges that every
    /// method is given, so selection knows nothing of the grid or the suite.
    validation: Vec<NamedLevel>,
}

impl HeldOut {
    pub fn new(per_cell: u32, validation: usize, object_size: f32) -> Result<HeldOut> {
        let curve_grid = thesis_grid(per_cell, object_size, derive_seed(THESIS_GRID_SEED, 1))?;
        let ranges = ParamRanges::default();
        let base = SimConfig::default().edited(|d| d.generator.object_size = object_size)?;
        let feasibility = Feasibility::for_object_size(object_size);
        let mut rng = rng_from_seed(derive_seed(THESIS_GRID_SEED, 2));
        let mut levels = Vec::with_capacity(validation);
        for draw in 0.. {
            if levels.len() == validation {
                break;
            }
            if draw >= 100 * validation {
                return Err(LearnError::Usage(format!(
                    "only {} feasible validation levels in {draw} draws",
                    levels.len()
                )));
            }
            let level = random_level(&ranges, &base, &mut rng)?;
            if feasible_with(&level, &feasibility) {
                levels.push(NamedLevel {
                    name: format!("validation-{}", levels.len()),
                    level,
                });
            }
        }
        Ok(HeldOut {
            curve_grid,
            validation: levels,
        })
    }

    /// A point of the test curve: `policy`'s mean success factor over the small grid's
    /// cells.
    pub(super) fn test_success(
        &self,
        sim: &SimConfig,
        options: &EvalOptions,
        policy: &NetworkPolicy,
    ) -> Result<f64> {
        let cells = evaluate_grid(sim, &self.curve_grid, options, |s| policy.with_seed(s))?;
        Ok(cells.iter().map(|c| c.tally.success_factor()).sum::<f64>() / cells.len() as f64)
    }

    /// `policy`'s mean success factor over the validation levels.
    pub(super) fn validation_success(
        &self,
        sim: &SimConfig,
        options: &EvalOptions,
        policy: &NetworkPolicy,
    ) -> Result<f64> {
        let flown = evaluate_suite(sim, &self.validation, options, |s| policy.with_seed(s))?;
        Ok(flown.iter().map(|l| l.tally.success_factor()).sum::<f64>() / flown.len() as f64)
    }
}

/// Where a run's checkpoint selection stands, in `selection.json`.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub(super) struct Selection {
    pub points: Vec<ValidationPoint>,
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub(super) struct ValidationPoint {
    /// Env steps, in millions.
    pub env_steps: f64,
    /// Greedy success factor on the validation levels.
    pub validation: f64,
}

impl Selection {
    /// The selected checkpoint: the best validation, the later one of equals.
    pub fn best(&self) -> Option<ValidationPoint> {
        self.points.iter().copied().reduce(|best, p| {
            if p.validation >= best.validation {
                p
            } else {
                best
            }
        })
    }

    /// Adds the validation of the run's checkpoint in `dir` (its policy and config files),
    /// first copying them into `dir/selected/` when it is the best so far.
    pub fn add(&mut self, dir: &Path, point: ValidationPoint) -> Result<()> {
        if self
            .best()
            .is_none_or(|best| point.validation >= best.validation)
        {
            copy_files(dir, &dir.join(SELECTED_DIR), &POLICY_FILES)?;
        }
        self.points.push(point);
        Ok(())
    }
}
