//! How every policy of the experiment is flown: greedily, once a level, on the experiment's
//! airframe; and results already on disk that flew the same read back instead of flown
//! again (the oracle's and the planner's where `baselines.json` names the same airframe).

use crate::error::Result;

use super::UedExperiment;
use crate::agent::RunConfig;
use crate::eval::report::{Results, read_results};
use crate::eval::training::Training;
use crate::eval::{EvalLevels, EvalOptionsDraft, RunEval, evaluate_run};
use crate::fsutil::{read_json, write_json};
use quadseek_sim::config::{Overrides, Value};
use quadseek_sim::{Choice, FileError};

/// In the experiment's folder: the airframe the oracle and the planner last flew there. A
/// run's policy carries its airframe in its own config; theirs is the experiment's flag,
/// which their results do not record.
const BASELINES_FILE: &str = "baselines.json";

#[derive(PartialEq, serde::Serialize, serde::Deserialize)]
struct BaselinesFlown {
    dynamics: String,
}

fn baselines_flown(experiment: &UedExperiment) -> BaselinesFlown {
    BaselinesFlown {
        dynamics: experiment.dynamics.name().to_owned(),
    }
}

/// Whether the oracle's and the planner's evaluations in the experiment's folder flew its
/// airframe, and may be read back where they flew the same levels. Where they did not,
/// the record goes first, so that evaluations cut short under this airframe are never
/// taken for the other's.
pub(super) fn baselines_reusable(experiment: &UedExperiment) -> Result<bool> {
    let path = experiment.out.join(BASELINES_FILE);
    let recorded = read_json::<BaselinesFlown>(&path).ok();
    let same = recorded.as_ref() == Some(&baselines_flown(experiment));
    if !same && path.exists() {
        std::fs::remove_file(&path).map_err(FileError::of("remove", &path))?;
    }
    Ok(same)
}

/// Records that the oracle and the planner have flown the experiment's airframe.
pub(super) fn record_baselines(experiment: &UedExperiment) -> Result<()> {
    write_json(
        &experiment.out.join(BASELINES_FILE),
        &baselines_flown(experiment),
    )
}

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

#[cfg(test)]
mod tests {
    use super::super::{scratch, tiny};
    use super::*;
    use quadseek_sim::Dynamics;

    #[test]
    fn the_baselines_are_read_back_only_on_the_airframe_they_flew() {
        let dir = scratch("baselines-flown");
        std::fs::create_dir_all(&dir).unwrap();
        let kinematic = tiny(&dir);
        assert!(
            !baselines_reusable(&kinematic).unwrap(),
            "nothing flown yet"
        );
        record_baselines(&kinematic).unwrap();
        assert!(baselines_reusable(&kinematic).unwrap());
        let quadrotor = UedExperiment {
            dynamics: Dynamics::Quadrotor,
            ..kinematic.clone()
        };
        assert!(!baselines_reusable(&quadrotor).unwrap());
        // Gone, so that a quadrotor evaluation cut short is not read back as kinematic.
        assert!(!dir.join(BASELINES_FILE).exists());
        assert!(!baselines_reusable(&kinematic).unwrap());
        std::fs::write(dir.join(BASELINES_FILE), "{").unwrap();
        assert!(!baselines_reusable(&kinematic).unwrap(), "a torn record");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
