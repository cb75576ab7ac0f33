//! Evaluation: how often a policy reaches the target without a collision (the thesis's
//! success factor), on the seeded 3×3 test grid or on level files, with Wilson intervals,
//! figures and reports.
//!
//! - [`levels`]: which levels are flown (the grid's fixed seeds, the A* check, level files).
//! - [`runner`]: flying them on all cores, deterministically, and the one episode loop
//!   every evaluation flies.
//! - [`stats`]: outcome counts and intervals.
//! - [`report`]: `results.json`, `summary.md`, heatmaps, boxplots and comparisons.
//! - [`run`]: a trained run's policy loaded, evaluated and reported in one call
//!   ([`evaluate_run`]).
//! - [`training`]: what a trained run's folder says of its training, as results record it.
//! - [`trajectory`]: recorded episodes for the app and rerun.

pub mod levels;
pub mod report;
pub mod run;
pub mod runner;
pub mod stats;
pub mod training;
pub mod trajectory;

use std::path::PathBuf;

use thiserror::Error;

use crate::agent::{ActionMode, Policy};
use quadseek_sim::{ConfigError, Env, EnvPreset, SimConfig, SimError};

pub use levels::{GridCell, NamedLevel, THESIS_GRID_SEED, THESIS_LEVELS_PER_CELL, thesis_grid};
pub use run::{EvalLevels, PolicySource, RunEval, RunEvaluation, evaluate_run, oracle_run};
pub use runner::{EvalOptions, EvalOptionsDraft, fly_levels};
pub use stats::{EpisodeSummary, Tally, wilson_interval};
pub use trajectory::{MovedObstacle, Trajectory, TrajectoryStep};

#[derive(Debug, Error)]
pub enum EvalError {
    #[error("{}: {message}", path.display())]
    Io { path: PathBuf, message: String },
    #[error("level file {}: {message}", path.display())]
    Level { path: PathBuf, message: String },
    #[error("cannot draw the test grid: {0}")]
    Grid(String),
    #[error("{0}")]
    Policy(String),
    #[error("cannot start the evaluation threads: {0}")]
    Threads(String),
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error(transparent)]
    Config(#[from] ConfigError),
}

/// A grid cell's results.
#[derive(Clone, Debug, PartialEq)]
pub struct CellOutcome {
    pub preset: EnvPreset,
    pub obstacles: usize,
    pub tally: Tally,
    pub trajectories: Vec<Trajectory>,
}

/// A level file's results.
#[derive(Clone, Debug, PartialEq)]
pub struct LevelOutcome {
    pub name: String,
    pub tally: Tally,
    pub trajectories: Vec<Trajectory>,
}

/// Flies every level of `grid` under `config` (the policy's sensors, actions and reward).
/// All cells share one job list, so every core stays busy to the end.
pub fn evaluate_grid<P, F>(
    config: &SimConfig,
    grid: &[GridCell],
    options: &EvalOptions,
    make_policy: F,
) -> Result<Vec<CellOutcome>, EvalError>
where
    P: Policy,
    F: Fn(u64) -> P + Sync,
{
    let levels: Vec<(String, &quadseek_sim::Level)> = grid
        .iter()
        .flat_map(|cell| {
            cell.levels
                .iter()
                .enumerate()
                .map(move |(k, level)| (format!("env {} #{k}", cell.preset), level))
        })
        .collect();
    let mut runs = fly_levels(config, &levels, options, make_policy)?.into_iter();
    Ok(grid
        .iter()
        .map(|cell| {
            let mut tally = Tally::default();
            let mut trajectories = Vec::new();
            for run in runs.by_ref().take(cell.levels.len()) {
                run.episodes.iter().for_each(|e| tally.add(e));
                trajectories.extend(run.trajectories);
            }
            CellOutcome {
                preset: cell.preset,
                obstacles: cell.obstacles,
                tally,
                trajectories,
            }
        })
        .collect())
}

/// Flies every level of a suite under `config`.
pub fn evaluate_suite<P, F>(
    config: &SimConfig,
    suite: &[NamedLevel],
    options: &EvalOptions,
    make_policy: F,
) -> Result<Vec<LevelOutcome>, EvalError>
where
    P: Policy,
    F: Fn(u64) -> P + Sync,
{
    let levels: Vec<(String, &quadseek_sim::Level)> =
        suite.iter().map(|l| (l.name.clone(), &l.level)).collect();
    let runs = fly_levels(config, &levels, options, make_policy)?;
    Ok(suite
        .iter()
        .zip(runs)
        .map(|(named, run)| LevelOutcome {
            name: named.name.clone(),
            tally: run.episodes.iter().collect(),
            trajectories: run.trajectories,
        })
        .collect())
}

/// Greedy or sampled success on `count` fresh feasible levels of `config` drawn from `seed`
/// (training's final report).
pub fn evaluate_fresh<P, F>(
    config: &SimConfig,
    count: u32,
    seed: u64,
    options: &EvalOptions,
    make_policy: F,
) -> Result<Tally, EvalError>
where
    P: Policy,
    F: Fn(u64) -> P + Sync,
{
    let levels = levels::fresh_levels(config, count, seed)?;
    let named: Vec<(String, &quadseek_sim::Level)> = levels
        .iter()
        .enumerate()
        .map(|(k, level)| (format!("level {k}"), level))
        .collect();
    let runs = fly_levels(config, &named, options, make_policy)?;
    Ok(runs.iter().flat_map(|r| &r.episodes).collect())
}

/// `episodes` episodes in `env` as it stands, one after another on this thread (a fixed
/// level flies the same level each time).
pub fn evaluate_env(
    policy: &mut dyn Policy,
    env: &mut Env,
    episodes: u32,
    mode: ActionMode,
) -> Result<Tally, SimError> {
    let gamma = EvalOptions::default().gamma;
    let mut tally = Tally::default();
    for k in 0..episodes {
        if k > 0 {
            env.reset(None)?;
        }
        tally.add(&runner::fly_episode(env, policy, mode, gamma, None)?);
    }
    Ok(tally)
}
