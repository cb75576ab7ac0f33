//! A trained run's policy, evaluated and reported in one call: load it, fly it on the grid
//! or on level files, write `results.json`, `summary.md`, the figures and the kept
//! trajectories. `quadseek eval` and the experiments all go through [`evaluate_run`].

use std::path::Path;

use crate::error::Result;

use super::levels::{GridCell, NamedLevel, THESIS_GRID_SEED};
use super::report::{self, GridHeader, GridResults, Results, SuiteResults};
use super::runner::EvalOptions;
use super::training::Training;
use super::trajectory::Trajectory;
use super::{evaluate_grid, evaluate_suite};
use crate::agent::{Algorithm, Oracle, Policy, RunConfig, TrainConfig, load_policy};
use quadseek_sim::config::{Base, Conditions, Overrides};
use quadseek_sim::level::Family;
use quadseek_sim::{ConfigError, LevelSource, SimConfig};

/// What a run's policy is flown on.
#[derive(Clone, Copy, Debug)]
pub enum EvalLevels<'a> {
    /// A drawn test grid, and what drew it (for the results' header).
    Grid {
        cells: &'a [GridCell],
        grid_seed: u64,
        levels_per_cell: u32,
        /// What the cells' levels are made of ([`super::levels::family_grid`]).
        family: Family,
    },
    /// Level files.
    Suite(&'a [NamedLevel]),
}

/// Which policy is flown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PolicySource<'a> {
    /// A run directory (or a copy of its `config.json` and `policy.safetensors`).
    Run(&'a Path),
    /// The privileged planner ([`Oracle`]) under the default simulation parameters: the
    /// ceiling every learned policy is compared with.
    Oracle,
    /// The classical planner on the map the drone fuses from its own lidar
    /// ([`Oracle::planner`]), under the default simulation parameters: the baseline a
    /// roboticist would pick instead of learning.
    Planner,
}

impl PolicySource<'_> {
    /// The names `quadseek eval --policy` takes for the oracle and the planner.
    pub const ORACLE: &'static str = "oracle";
    pub const PLANNER: &'static str = "planner";

    /// The source `--policy NAME` names: the oracle, the planner or a run folder.
    pub fn named(name: &Path) -> PolicySource<'_> {
        match name.to_str() {
            Some(PolicySource::ORACLE) => PolicySource::Oracle,
            Some(PolicySource::PLANNER) => PolicySource::Planner,
            _ => PolicySource::Run(name),
        }
    }
}

impl<'a> EvalLevels<'a> {
    /// The thesis grid of `cells` (drawn from [`THESIS_GRID_SEED`], squares), as the
    /// experiments fly it.
    pub fn thesis(cells: &'a [GridCell], levels_per_cell: u32) -> EvalLevels<'a> {
        EvalLevels::Grid {
            cells,
            grid_seed: THESIS_GRID_SEED,
            levels_per_cell,
            family: Family::Squares,
        }
    }
}

/// One evaluation of a policy.
#[derive(Clone, Debug)]
pub struct RunEval<'a> {
    pub policy: PolicySource<'a>,
    /// The policy's name in the results and figures.
    pub name: String,
    pub levels: EvalLevels<'a>,
    /// How to fly; the discount of the reported returns is the run's own (`gamma` is
    /// replaced by it), and `seed` also seeds the loaded policy.
    pub options: EvalOptions,
    /// The folder the results go to (created).
    pub out: &'a Path,
    /// Simulation parameters laid over the policy's own config (`eval`'s flags such as
    /// `--dynamics quadrotor`); a trained policy must still fit the result.
    pub params: Option<&'a Overrides>,
    /// Conditions laid over the policy's own simulation config (`eval --conditions`).
    pub conditions: Option<&'a Conditions>,
}

/// What [`evaluate_run`] flew and wrote.
#[derive(Clone, Debug)]
pub struct RunEvaluation {
    /// The evaluated run's config.
    pub run: RunConfig,
    pub results: Results,
    /// The kept trajectories (`options.save_trajectories`), also written under `out`.
    pub trajectories: Vec<Trajectory>,
}

/// Loads the policy of `eval.policy`, flies it on `eval.levels` under its own simulation
/// config, and writes the results into `eval.out`. `training(run)` says how the policy was
/// trained, for the results' header (`None`: not stated).
pub fn evaluate_run(
    eval: &RunEval<'_>,
    training: impl FnOnce(&RunConfig) -> Option<Training>,
) -> Result<RunEvaluation> {
    match eval.policy {
        PolicySource::Run(dir) => {
            let (run, policy) = load_policy(dir, None, eval.options.seed)?;
            if let Some(params) = eval.params {
                let sim = params.over(Base::Config(run.sim().draft()))?;
                // Refused, with both layouts in the message, unless the policy fits.
                load_policy(dir, Some(&sim), eval.options.seed)?;
            }
            let training = training(&run);
            fly_and_report(eval, run, training, |s| policy.with_seed(s))
        }
        PolicySource::Oracle => {
            let run = oracle_run()?;
            let sim = flown_sim(eval, &run)?;
            fly_and_report(eval, run, None, |_| Oracle::new(&sim))
        }
        PolicySource::Planner => {
            let run = oracle_run()?;
            let sim = flown_sim(eval, &run)?;
            fly_and_report(eval, run, None, |_| Oracle::planner(&sim))
        }
    }
}

/// The simulation `run`'s policy flies in `eval`: its own, with `eval`'s parameters and
/// then its conditions laid over it.
fn flown_sim(eval: &RunEval<'_>, run: &RunConfig) -> Result<SimConfig> {
    let sim = match eval.params {
        Some(params) => params.over(Base::Config(run.sim().draft()))?,
        None => run.sim().clone(),
    };
    Ok(match eval.conditions {
        Some(conditions) => conditions.over(&sim)?,
        None => sim,
    })
}

/// What the oracle's and the planner's results record as their run: the default
/// simulation, which every bundled policy and experiment flies.
pub fn oracle_run() -> Result<RunConfig, ConfigError> {
    RunConfig::new(
        0,
        LevelSource::Generated,
        SimConfig::default(),
        TrainConfig::defaults(Algorithm::Ppo),
    )
}

/// Flies the policies `make_policy` builds on `eval.levels` under `run.sim`, and writes
/// the results.
fn fly_and_report<P: Policy>(
    eval: &RunEval<'_>,
    run: RunConfig,
    training: Option<Training>,
    make_policy: impl Fn(u64) -> P + Sync,
) -> Result<RunEvaluation> {
    let options = eval.options.edited(|o| o.gamma = run.train().gamma)?;
    let sim = flown_sim(eval, &run)?;
    let conditions = eval.conditions.map(|c| c.name().to_owned());
    let (results, trajectories) = match eval.levels {
        EvalLevels::Grid {
            cells,
            grid_seed,
            levels_per_cell,
            family,
        } => {
            let cells = evaluate_grid(&sim, cells, &options, &make_policy)?;
            let header = GridHeader {
                grid: match family {
                    Family::Squares => "thesis".to_owned(),
                    family => format!("thesis/{family}"),
                },
                policy: eval.name.clone(),
                grid_seed,
                levels_per_cell,
                episodes_per_level: options.episodes_per_level,
                mode: options.mode,
                training,
                conditions,
            };
            let results = GridResults::new(header, &cells);
            let trajectories: Vec<Trajectory> =
                cells.into_iter().flat_map(|c| c.trajectories).collect();
            report::write_grid(eval.out, &results, &trajectories)?;
            (Results::Grid(results), trajectories)
        }
        EvalLevels::Suite(levels) => {
            let levels = evaluate_suite(&sim, levels, &options, &make_policy)?;
            let results = SuiteResults::new(
                eval.name.clone(),
                options.episodes_per_level,
                options.mode,
                training,
                conditions,
                &levels,
            );
            let trajectories: Vec<Trajectory> =
                levels.into_iter().flat_map(|l| l.trajectories).collect();
            report::write_suite(eval.out, &results, &trajectories)?;
            (Results::Suite(results), trajectories)
        }
    };
    Ok(RunEvaluation {
        run,
        results,
        trajectories,
    })
}
