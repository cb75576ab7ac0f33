//! How every policy of the experiment is flown: greedily, once a level, on the experiment's
//! airframe; and results already on disk that flew the same read back instead of flown
//! again.

use crate::error::Result;

use super::UedExperiment;
use crate::agent::RunConfig;
use crate::eval::report::{Results, read_results};
use crate::eval::training::Training;
use crate::eval::{EvalLevels, EvalOptionsDraft, RunEval, evaluate_run};
use quadseek_sim::Choice;
use quadseek_sim::config::{Overrides, Value};

/// The simulation parameters every policy of the experiment flies: its airframe, laid
/// over the oracle's and the planner's defaults (a protagonist's own config has them).
pub(super) fn flight(experiment: &UedExperiment) -> Result<Overrides> {
    let mut o = Overrides::default();
    o.set(
        "dynamics",
        Value::Text(experiment.dynamics.name().to_owned()),
    )?;
    Ok(o)
}

/// How every policy of the experiment is flown: greedily, once a level.
pub(super) fn options(experiment: &UedExperiment) -> EvalOptionsDraft {
    EvalOptionsDraft {
        threads: experiment.threads,
        ..EvalOptionsDraft::default()
    }
}

/// The results of `eval`: with `reuse`, those in its folder when they flew the same levels
/// the same way (so an experiment gathered from runs trained elsewhere, or resumed after
/// its evaluations, only writes its report); otherwise flown now.
pub(super) fn evaluated(
    eval: &RunEval<'_>,
    training: impl FnOnce(&RunConfig) -> Option<Training>,
    reuse: bool,
) -> Result<Results> {
    if reuse
        && let Ok(results) = read_results(eval.out)
        && flew_the_same(&results, eval)
    {
        return Ok(results);
    }
    Ok(evaluate_run(eval, training)?.results)
}

/// Whether `results` are those of `eval`: its policy's name, mode and episodes, and its
/// levels (the grid's draw, or the suite's files in order).
fn flew_the_same(results: &Results, eval: &RunEval<'_>) -> bool {
    let options = &eval.options;
    match (results, eval.levels) {
        (
            Results::Grid(r),
            EvalLevels::Grid {
                cells,
                grid_seed,
                levels_per_cell,
                ..
            },
        ) => {
            r.policy == eval.name
                && r.mode == options.mode
                && r.episodes_per_level == options.episodes_per_level
                && r.grid_seed == grid_seed
                && r.levels_per_cell == levels_per_cell
                && r.cells.len() == cells.len()
        }
        (Results::Suite(r), EvalLevels::Suite(levels)) => {
            r.policy == eval.name
                && r.mode == options.mode
                && r.episodes_per_level == options.episodes_per_level
                && r.levels.len() == levels.len()
                && r.levels.iter().zip(levels).all(|(r, l)| r.file == l.name)
        }
        _ => false,
    }
}
