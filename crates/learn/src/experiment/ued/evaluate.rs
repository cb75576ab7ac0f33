//! The evaluation of a finished run: its final protagonist and its selected checkpoint,
//! each on the grid and the suite, written under `eval/`, `suite/` and `suite_sampled/`,
//! and the final one on the held-out levels, under `held_out/`.

use std::path::Path;

use crate::error::Result;

use super::flown::{evaluated, flight, options};
use super::hard_tests::HardTests;
use super::selection::Selection;
use super::{Arm, SELECTED_DIR, SELECTION_FILE, UedExperiment};
use crate::agent::checkpoint::POLICY_FILE;
use crate::agent::{ActionMode, RunConfig};
use crate::eval::levels::{GridCell, NamedLevel};
use crate::eval::report::{GridResults, SuiteResults};
use crate::eval::training::{Training, TrainingEnv};
use crate::eval::{EvalLevels, EvalOptionsDraft, PolicySource, RunEval};
use crate::fsutil::read_json;
use crate::ued::runner::UED_METRICS_FILE;
use crate::ued::{UedRow, read_ued_metrics};
use quadseek_sim::config::Overrides;

/// One method, agent and seed's results.
pub(super) struct RunResult {
    pub arm: Arm,
    pub grid: GridResults,
    pub suite: SuiteResults,
    /// The suite flown with sampled actions (`suite_sampled` episodes a level).
    pub suite_sampled: Option<SuiteResults>,
    /// The held-out levels, greedily.
    pub held_out: SuiteResults,
    /// The checkpoint with the best validation success, flown the same way.
    pub selected: Option<Selected>,
    /// `(env steps, mean test success)` along the run.
    pub test_curve: Vec<(f64, f64)>,
    pub metrics: Vec<UedRow>,
    /// The worst case and the conditions grid, where the experiment flies them.
    pub hard: HardTests,
}

/// The oracle's or the planner's results.
pub(super) struct Baseline {
    pub grid: GridResults,
    pub suite: SuiteResults,
    pub held_out: SuiteResults,
    pub hard: HardTests,
}

/// A run's selected checkpoint and its results.
pub(super) struct Selected {
    /// Env steps (millions) at which it was saved.
    pub env_steps: f64,
    pub grid: GridResults,
    pub suite: SuiteResults,
}

/// Evaluates the run `name` in `dir`: its final protagonist (greedily, and with sampled
/// actions on the suite when the experiment asks), then its selected checkpoint (greedily),
/// and the final one on the held-out levels, and gathers them with the run's test curve
/// and metrics. With `reuse` (the run was
/// finished before this invocation), evaluations already on disk that flew the same levels
/// the same way are read back instead of flown again.
pub(super) fn evaluate_final_and_selected(
    experiment: &UedExperiment,
    arm: Arm,
    name: &str,
    dir: &Path,
    (grid, suite, held_out): (&[GridCell], &[NamedLevel], &[NamedLevel]),
    test_curve: Vec<(f64, f64)>,
    reuse: bool,
) -> Result<RunResult> {
    let (grid_results, suite_results, suite_sampled) = evaluate_protagonist(
        experiment,
        arm,
        name,
        (dir, dir),
        (grid, suite),
        experiment.suite_sampled,
        reuse,
    )?;
    let held_out = flown_on(
        experiment,
        name,
        (PolicySource::Run(dir), None),
        (held_out, "held_out"),
        |_| None,
        reuse,
    )?;
    // Runs of versions before checkpoint selection have none.
    let selection: Option<Selection> = read_json(&dir.join(SELECTION_FILE)).ok();
    let selected = match selection.as_ref().and_then(Selection::best) {
        Some(best) if dir.join(SELECTED_DIR).join(POLICY_FILE).exists() => {
            let (grid, suite, _) = evaluate_protagonist(
                experiment,
                arm,
                &format!("{name}-selected"),
                (dir, &dir.join(SELECTED_DIR)),
                (grid, suite),
                0,
                reuse,
            )?;
            Some(Selected {
                env_steps: best.env_steps,
                grid,
                suite,
            })
        }
        _ => None,
    };
    Ok(RunResult {
        arm,
        grid: grid_results,
        suite: suite_results,
        suite_sampled,
        held_out,
        selected,
        test_curve,
        metrics: read_ued_metrics(&dir.join(UED_METRICS_FILE))?,
        hard: HardTests::default(),
    })
}

/// Evaluates the protagonist policy in `policy_dir` (of the UED run in `run_dir`) greedily
/// on the grid and the suite, and `sampled` times a suite level with sampled actions (none
/// for 0), writing each evaluation under `name` in `eval/`, `suite/` and `suite_sampled/`.
fn evaluate_protagonist(
    experiment: &UedExperiment,
    arm: Arm,
    name: &str,
    (run_dir, policy_dir): (&Path, &Path),
    (grid, suite): (&[GridCell], &[NamedLevel]),
    sampled: u32,
    reuse: bool,
) -> Result<(GridResults, SuiteResults, Option<SuiteResults>)> {
    // The protagonist's own metrics, under the method's (and agent's) name.
    let training = |run: &RunConfig| {
        Training::of_run(&run_dir.join("protagonist"), run).map(|t| Training {
            env: TrainingEnv::Curriculum(arm.to_string()),
            ..t
        })
    };
    let (grid_results, suite_results) = grid_and_suite(
        experiment,
        name,
        PolicySource::Run(policy_dir),
        None,
        (grid, suite),
        training,
        reuse,
    )?;
    let out = |folder: &str| experiment.out.join(folder).join(name);
    let suite_sampled = match sampled {
        0 => None,
        episodes => {
            let sampled = RunEval {
                policy: PolicySource::Run(policy_dir),
                name: name.to_owned(),
                levels: EvalLevels::Suite(suite),
                options: EvalOptionsDraft {
                    mode: ActionMode::Sample,
                    episodes_per_level: episodes,
                    ..options(experiment)
                }
                .build()?,
                out: &out("suite_sampled"),
                params: None,
                conditions: None,
            };
            evaluated(&sampled, |_| None, reuse)?.into_suite()
        }
    };
    Ok((grid_results, suite_results, suite_sampled))
}

/// The oracle or the planner (`source`) on the grid, the suite and the held-out levels,
/// under `eval/NAME/`, `suite/NAME/` and `held_out/NAME/`: the ceiling and the classical
/// baseline the report shows beside the methods. Neither samples, so its greedy suite
/// stands for the sampled one too. With `reuse`, evaluations on disk that flew the same
/// are read back.
pub(super) fn evaluate_baseline(
    experiment: &UedExperiment,
    source: PolicySource<'_>,
    (grid, suite, held_out): (&[GridCell], &[NamedLevel], &[NamedLevel]),
    reuse: bool,
) -> Result<Baseline> {
    let name = match source {
        PolicySource::Planner => PolicySource::PLANNER,
        _ => PolicySource::ORACLE,
    };
    let flight = flight(experiment)?;
    let params = Some(&flight);
    let (grid, suite) = grid_and_suite(
        experiment,
        name,
        source,
        params,
        (grid, suite),
        |_| None,
        reuse,
    )?;
    let held_out = flown_on(
        experiment,
        name,
        (source, params),
        (held_out, "held_out"),
        |_| None,
        reuse,
    )?;
    Ok(Baseline {
        grid,
        suite,
        held_out,
        hard: HardTests::default(),
    })
}

/// `policy` flown greedily on the grid and the suite, written under `name` in `eval/` and
/// `suite/`.
fn grid_and_suite(
    experiment: &UedExperiment,
    name: &str,
    policy: PolicySource<'_>,
    params: Option<&Overrides>,
    (grid, suite): (&[GridCell], &[NamedLevel]),
    training: impl Fn(&RunConfig) -> Option<Training> + Copy,
    reuse: bool,
) -> Result<(GridResults, SuiteResults)> {
    let out = |folder: &str| experiment.out.join(folder).join(name);
    let grid_results = evaluated(
        &RunEval {
            policy,
            name: name.to_owned(),
            levels: EvalLevels::thesis(grid, experiment.levels_per_cell),
            options: options(experiment).build()?,
            out: &out("eval"),
            params,
            conditions: None,
        },
        training,
        reuse,
    )?
    .into_grid()
    .expect("a grid evaluation has grid results");
    let suite_results = flown_on(
        experiment,
        name,
        (policy, params),
        (suite, "suite"),
        training,
        reuse,
    )?;
    Ok((grid_results, suite_results))
}

/// `policy` flown greedily on the `levels`, written under `name` in `folder`.
fn flown_on(
    experiment: &UedExperiment,
    name: &str,
    (policy, params): (PolicySource<'_>, Option<&Overrides>),
    (levels, folder): (&[NamedLevel], &str),
    training: impl Fn(&RunConfig) -> Option<Training> + Copy,
    reuse: bool,
) -> Result<SuiteResults> {
    let eval = RunEval {
        policy,
        name: name.to_owned(),
        levels: EvalLevels::Suite(levels),
        options: options(experiment).build()?,
        out: &experiment.out.join(folder).join(name),
        params,
        conditions: None,
    };
    Ok(evaluated(&eval, training, reuse)?
        .into_suite()
        .expect("a suite evaluation has suite results"))
}
