//! The comparison users come for: the UED methods trained with the same total env-step
//! budget (the thesis method's antagonist pre-training included, as in section 5.2), each
//! protagonist evaluated on the 3×3 grid and on the level suite, over several seeds, in one
//! `report.md`.
//!
//! The thesis method's antagonist is a normal agent trained at env 2.2 for 70 % of the
//! budget — the thesis's 35k of 50k episodes — and UED uses the rest. While training, every
//! protagonist is tested every tenth of the budget on a small grid (10 levels per cell) for
//! the test-success curves, and flown every twentieth on held-out validation levels to
//! select its best checkpoint. A run that finished is not repeated when the command runs
//! again, an interrupted one resumes from its last checkpoint, and one that another
//! invocation is training is left to it, then waited for at the end.
//!
//! [`run_ued_comparison`] below is the protocol from start to end; its steps live in
//! - `schedule`: which run trains next, and the per-run locks that let invocations sharing
//!   `--out` divide the runs;
//! - `train`: training (or resuming) one method and seed, its test curve and validation
//!   points along the way;
//! - `selection`: the held-out levels ([`HeldOut`]) and the checkpoint selection on them;
//! - `evaluate`: the final and the selected protagonist on the grid and the suite;
//! - `report`: `report.md` and its figures;
//! - `flown`: how every policy is flown, and evaluations on disk read back;
//! - `hard_tests`: the worst-case evaluation on a sampled set of levels and conditions,
//!   and the held-out conditions grid, where the experiment asks for them;
//! - `versus_dr`: every method against DR on the hard tests, the difference with Welch's
//!   interval;
//! - `stats`: the intervals across seeds ([`mean_interval`], [`welch_difference`]).

mod evaluate;
mod flown;
mod hard_tests;
mod report;
mod schedule;
mod selection;
mod stats;
mod train;
mod versus_dr;

use std::path::PathBuf;

use crate::error::{Context, LearnError, Result};

use crate::agent::{Algorithm, Recurrent};
use crate::eval::levels::load_suite;
use crate::eval::{PolicySource, THESIS_GRID_SEED, thesis_grid};
use crate::ued::params::Families;
use crate::ued::{Method, UedRow};
use quadseek_sim::config::StateType;
use quadseek_sim::{Dynamics, Reward, SimConfig};

pub use selection::HeldOut;
pub use stats::{mean_interval, welch_difference};

/// Env steps per method and seed at scale 1.
pub const BUDGET: u64 = 20_000_000;
/// The thesis method's share of the budget spent pre-training its antagonist.
pub const ANTAGONIST_SHARE: f64 = 0.7;
/// Test points along each run.
const TEST_POINTS: u64 = 10;
/// A run's test-success curve, point by point; complete, it marks the run finished.
const CURVE_FILE: &str = "test_curve.json";
/// Locked by the process training a run.
/// Levels per cell of the test-success curves.
const CURVE_LEVELS_PER_CELL: u32 = 10;
/// Checkpoints per run flown on the validation levels: one every 5 % of the budget.
const VALIDATION_POINTS: u64 = 2 * TEST_POINTS;
/// A run's validation points and what it selected.
const SELECTION_FILE: &str = "selection.json";
/// The protagonist checkpoint with the best validation success (`policy.safetensors` and
/// `config.json`, loadable like any run).
pub const SELECTED_DIR: &str = "selected";

#[derive(Clone, Debug, PartialEq)]
pub struct UedExperiment {
    pub out: PathBuf,
    pub scale: f64,
    pub seeds: u32,
    /// The methods compared, in the report's order.
    pub methods: Vec<Method>,
    pub algorithm: Algorithm,
    /// The protagonists' networks, each trained by every method: `None` a feedforward
    /// MLP, or a recurrent core. The report shows them side by side.
    pub agents: Vec<Option<Recurrent>>,
    /// Levels per cell of the final grid evaluation.
    pub levels_per_cell: u32,
    /// The level suite (the repository's `assets/levels`).
    pub suite: PathBuf,
    /// Hand-designed levels kept out of every tuning decision (the repository's
    /// `assets/levels_held_out`), flown greedily and reported apart.
    pub held_out_levels: PathBuf,
    /// Sampled-action episodes per suite level, besides the greedy one (0: none). One
    /// greedy episode per level tells only whether a policy flies it; a rate over sampled
    /// episodes also tells how close one that fails comes.
    pub suite_sampled: u32,
    /// Levels of checkpoint selection ([`HeldOut`]).
    pub validation_levels: usize,
    /// The level families every method trains on.
    pub families: Families,
    /// The reward every protagonist trains with.
    pub reward: Reward,
    /// The airframe every protagonist flies, and the oracle and the planner beside them.
    pub dynamics: Dynamics,
    /// What every protagonist observes (the map agent: `lidar_map_waypoint`).
    pub state: StateType,
    /// Every method designs the conditions with its levels
    /// ([`crate::ued::UedConfigDraft::design_conditions`]).
    pub design_conditions: bool,
    /// Levels of the worst-case evaluation ([`crate::worst_case`]; 0: none).
    pub cvar_levels: usize,
    /// Whether every policy also flies the held-out conditions grid (the grid under each
    /// named condition).
    pub conditions_grid: bool,
    /// Worker threads of each training run and of the evaluations (0: one per core).
    pub threads: usize,
    /// Only these runs (named as in `runs/`, `METHOD-sSEED` or `METHOD-gruH-sSEED`) are
    /// trained, evaluated and reported; empty, every run. Lets a scheduler (the Python
    /// package's Ray fan-out) give each machine one run.
    pub only: Vec<String>,
}

/// One protagonist of the comparison: a method and the network it trains.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Arm {
    pub method: Method,
    pub recurrent: Option<Recurrent>,
}

impl Arm {
    /// `METHOD-sSEED`, or `METHOD-gruH-sSEED` for a recurrent protagonist.
    fn run_name(self, seed: u32) -> String {
        match self.recurrent {
            None => format!("{}-s{seed}", self.method),
            Some(Recurrent::Gru { units }) => format!("{}-gru{units}-s{seed}", self.method),
        }
    }
}

impl std::fmt::Display for Arm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.recurrent {
            None => write!(f, "{}", self.method),
            Some(recurrent) => write!(f, "{} ({recurrent})", self.method),
        }
    }
}

impl UedExperiment {
    /// The runs, in the report's order: every method with every agent (each with every
    /// seed), or those of [`UedExperiment::only`].
    fn runs(&self) -> Vec<(Arm, u32)> {
        self.arms()
            .into_iter()
            .flat_map(|a| (0..self.seeds).map(move |s| (a, s)))
            .filter(|&(a, s)| self.only.is_empty() || self.only.contains(&a.run_name(s)))
            .collect()
    }

    /// The names of [`UedExperiment::runs`], as their folders in `runs/` are named.
    pub fn run_names(&self) -> Vec<String> {
        self.runs()
            .into_iter()
            .map(|(arm, seed)| arm.run_name(seed))
            .collect()
    }

    /// The arms the report shows: those with a run in [`UedExperiment::runs`].
    fn reported_arms(&self) -> Vec<Arm> {
        let runs = self.runs();
        self.arms()
            .into_iter()
            .filter(|&arm| runs.iter().any(|&(a, _)| a == arm))
            .collect()
    }

    /// `--only` names runs of this experiment.
    fn check_only(&self) -> Result<()> {
        let names: Vec<String> = self
            .arms()
            .into_iter()
            .flat_map(|a| (0..self.seeds).map(move |s| a.run_name(s)))
            .collect();
        for name in &self.only {
            if !names.contains(name) {
                return Err(LearnError::Usage(format!(
                    "--only names `{name}`, which is not a run of this experiment; its runs are {}",
                    names.join(", ")
                )));
            }
        }
        Ok(())
    }

    /// Every method with every agent, in the report's order.
    fn arms(&self) -> Vec<Arm> {
        self.methods
            .iter()
            .flat_map(|&method| {
                self.agents
                    .iter()
                    .map(move |&recurrent| Arm { method, recurrent })
            })
            .collect()
    }
}

/// What the caller hears while the comparison runs.
pub enum UedProgress<'a> {
    Started {
        arm: Arm,
        seed: u32,
        budget: u64,
    },
    /// Another process is training this run; this one waits for it.
    Waiting {
        arm: Arm,
        seed: u32,
    },
    Iteration(&'a UedRow),
    Finished {
        arm: Arm,
        seed: u32,
        mean_success_factor: f64,
    },
}

/// Runs the comparison into `experiment.out`: `runs/METHOD-sSEED/` (the UED runs;
/// `METHOD-gruH-sSEED/` for recurrent protagonists),
/// `eval/`, `suite/`, `suite_sampled/` and `held_out/` (their evaluations), the figures and
/// `report.md`, whose path it returns.
pub fn run_ued_comparison(
    experiment: &UedExperiment,
    progress: &mut dyn FnMut(UedProgress<'_>),
) -> Result<PathBuf> {
    super::check_scale(experiment.scale)?;
    if experiment.seeds == 0 {
        return Err(LearnError::Usage("--seeds must be at least 1".into()));
    }
    if experiment.methods.is_empty() {
        return Err(LearnError::Usage("--methods names no method".into()));
    }
    if experiment.agents.is_empty() {
        return Err(LearnError::Usage("--agents names no agent".into()));
    }
    experiment.check_only()?;
    for recurrent in experiment.agents.iter().flatten() {
        crate::agent::TrainConfig::defaults(experiment.algorithm)
            .edited(|t| t.recurrent = Some(*recurrent))?;
    }
    let budget = ((BUDGET as f64 * experiment.scale).round() as u64).max(1);

    // The levels: the final grid and the suite, and the held-out ones flown while training.
    let size = SimConfig::default().object_size();
    let grid = thesis_grid(experiment.levels_per_cell, size, THESIS_GRID_SEED)?;
    if experiment.validation_levels == 0 {
        return Err(LearnError::Usage(
            "--validation-levels must be at least 1".into(),
        ));
    }
    let held_out = HeldOut::new(CURVE_LEVELS_PER_CELL, experiment.validation_levels, size)?;
    let suite = load_suite(&experiment.suite, size)
        .with_context(|| format!("cannot load the level suite {}", experiment.suite.display()))?;
    let untuned = &experiment.held_out_levels;
    let untuned = load_suite(untuned, size)
        .with_context(|| format!("cannot load the held-out levels {}", untuned.display()))?;
    let sampled = hard_tests::sampled_levels(experiment)?;

    // Every method and seed: trained (or resumed, or found finished), then evaluated.
    let mut results = Vec::new();
    schedule::each_run(experiment, progress, |progress, run| {
        progress(UedProgress::Started {
            arm: run.arm,
            seed: run.seed,
            budget,
        });
        let finished_before = train::is_finished(&run.dir);
        let test_curve = train::train_method(
            experiment, run.arm, run.seed, budget, &run.dir, &held_out, progress,
        )?;
        let mut result = evaluate::evaluate_final_and_selected(
            experiment,
            run.arm,
            &run.name,
            &run.dir,
            (&grid, &suite, &untuned),
            test_curve,
            finished_before,
        )?;
        result.hard = hard_tests::fly(
            experiment,
            &run.name,
            PolicySource::Run(&run.dir),
            (&sampled, &grid),
            finished_before,
        )?;
        progress(UedProgress::Finished {
            arm: run.arm,
            seed: run.seed,
            mean_success_factor: result.grid.mean_success_factor,
        });
        results.push((run.seed, result));
        Ok(())
    })?;

    // The report's order: methods as given, seeds in turn.
    let arms = experiment.arms();
    results.sort_by_key(|(seed, r)| (arms.iter().position(|&a| a == r.arm), *seed));
    let results: Vec<evaluate::RunResult> = results.into_iter().map(|(_, r)| r).collect();
    let levels = (&grid[..], &suite[..], &untuned[..]);
    let reuse = flown::baselines_reusable(experiment)?;
    let mut oracle = evaluate::evaluate_baseline(experiment, PolicySource::Oracle, levels, reuse)?;
    let mut planner =
        evaluate::evaluate_baseline(experiment, PolicySource::Planner, levels, reuse)?;
    for (baseline, source, name) in [
        (&mut oracle, PolicySource::Oracle, PolicySource::ORACLE),
        (&mut planner, PolicySource::Planner, PolicySource::PLANNER),
    ] {
        baseline.hard = hard_tests::fly(experiment, name, source, (&sampled, &grid), reuse)?;
    }
    flown::record_baselines(experiment)?;
    report::write_report(experiment, budget, &results, &oracle, &planner)
}

/// The smallest experiment: DR alone, one seed, one level per cell, on the kinematic
/// point, writing into `out`.
#[cfg(test)]
fn tiny(out: &std::path::Path) -> UedExperiment {
    UedExperiment {
        out: out.to_path_buf(),
        scale: 1.0,
        seeds: 1,
        methods: vec![Method::Dr],
        algorithm: Algorithm::Ppo,
        agents: vec![None],
        levels_per_cell: 1,
        suite: PathBuf::new(),
        held_out_levels: PathBuf::new(),
        suite_sampled: 0,
        validation_levels: 4,
        families: Families::SQUARES,
        reward: Reward::Thesis,
        dynamics: Dynamics::Kinematic,
        state: SimConfig::default().sensors().state,
        design_conditions: false,
        cvar_levels: 0,
        conditions_grid: false,
        threads: 1,
        only: Vec::new(),
    }
}

#[cfg(test)]
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("quadseek-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}
