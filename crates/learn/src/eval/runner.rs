//! Flying levels in parallel, deterministically.
//!
//! Every episode is a job with its own environment and its own policy instance, both seeded
//! from the evaluation seed and the job's index (the env's seed draws its wind, kicks,
//! sensor noise and obstacle paths); rayon collects the results in job order. So the
//! numbers depend on the seed alone, never on the thread count or on scheduling, and
//! another seed flies the same levels through other draws of their conditions.

use rayon::prelude::*;

use super::EvalError;
use super::stats::EpisodeSummary;
use super::trajectory::{Trajectory, TrajectoryStep};
use crate::agent::{ActionMode, Policy};
use crate::checked::{Check, Checked};
use quadseek_sim::{
    Action, ConfigError, Env, Level, LevelSource, SimConfig, SimError, derive_seed,
};

/// How to fly a set of levels, checked ([`EvalOptionsDraft`] is what is checked).
pub type EvalOptions = Checked<EvalOptionsDraft>;

/// How to fly a set of levels, as given.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EvalOptionsDraft {
    pub mode: ActionMode,
    /// Episodes per level, each from the level's own start.
    pub episodes_per_level: u32,
    /// Seeds sampled actions (greedy episodes do not use it).
    pub seed: u64,
    /// Worker threads; 0 means one per core.
    pub threads: usize,
    /// Record the first this many episodes (in job order) as trajectories.
    pub save_trajectories: usize,
    /// Discount of the reported discounted returns.
    pub gamma: f32,
}

/// Bounds on an evaluation's loops (README, "Limits"): episodes per level, recorded
/// trajectories, worker threads.
pub const MAX_EPISODES_PER_LEVEL: u64 = 100_000;
pub const MAX_TRAJECTORIES: usize = 100_000;
pub use crate::workers::MAX_THREADS;

impl EvalOptionsDraft {
    /// The checked options, or the error naming the option at fault.
    pub fn build(self) -> Result<EvalOptions, ConfigError> {
        Checked::new(self)
    }
}

impl Check for EvalOptionsDraft {
    /// Checks the counts; the error names the option.
    fn check(&self) -> Result<(), ConfigError> {
        ConfigError::count(
            "episodes_per_level",
            u64::from(self.episodes_per_level),
            MAX_EPISODES_PER_LEVEL,
        )?;
        ConfigError::check(
            self.save_trajectories <= MAX_TRAJECTORIES,
            "save_trajectories",
            || {
                format!(
                    "must be at most {MAX_TRAJECTORIES}, got {}",
                    self.save_trajectories
                )
            },
        )?;
        ConfigError::check(self.threads <= MAX_THREADS, "threads", || {
            format!("must be at most {MAX_THREADS}, got {}", self.threads)
        })
    }
}

impl Default for EvalOptionsDraft {
    fn default() -> Self {
        EvalOptionsDraft {
            mode: ActionMode::Greedy,
            episodes_per_level: 1,
            seed: 0,
            threads: 0,
            save_trajectories: 0,
            gamma: 0.99,
        }
    }
}

impl Default for EvalOptions {
    fn default() -> Self {
        Checked(EvalOptionsDraft::default())
    }
}

/// The results of one level: one summary per episode, and the recorded trajectories.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LevelRun {
    pub episodes: Vec<EpisodeSummary>,
    pub trajectories: Vec<Trajectory>,
}

/// Flies every level of `levels` `options.episodes_per_level` times under `config` (its
/// sensors, actions and reward; the world size comes from each level, and a level file's
/// own conditions stand in for `config`'s defaults, [`Level::config_for`]).
/// `make_policy(seed)` builds the policy of one episode.
pub fn fly_levels<P, F>(
    config: &SimConfig,
    levels: &[(String, &Level)],
    options: &EvalOptions,
    make_policy: F,
) -> Result<Vec<LevelRun>, EvalError>
where
    P: Policy,
    F: Fn(u64) -> P + Sync,
{
    let per_level = options.episodes_per_level.max(1) as usize;
    let jobs = levels.len() * per_level;
    // Each level flies under its own conditions where its file carries any.
    let configs = levels
        .iter()
        .map(|(name, level)| {
            level.config_for(config).map_err(|e| EvalError::Level {
                path: name.into(),
                message: e.to_string(),
            })
        })
        .collect::<Result<Vec<SimConfig>, EvalError>>()?;
    let pool = thread_pool(options.threads)?;
    let results: Vec<Result<(EpisodeSummary, Option<Trajectory>), EvalError>> =
        pool.install(|| {
            (0..jobs)
                .into_par_iter()
                .map(|job| {
                    let (name, level) = &levels[job / per_level];
                    let episode = job % per_level;
                    let seed = derive_seed(options.seed, job as u64);
                    let mut policy = make_policy(seed);
                    let record = (job < options.save_trajectories)
                        .then(|| format!("{name} episode {episode}"));
                    let episode = Episode {
                        seed,
                        mode: options.mode,
                        gamma: options.gamma,
                    };
                    fly(
                        &configs[job / per_level],
                        level,
                        &mut policy,
                        episode,
                        record,
                    )
                })
                .collect()
        });
    let mut runs = vec![LevelRun::default(); levels.len()];
    for (job, result) in results.into_iter().enumerate() {
        let (summary, trajectory) = result?;
        let run = &mut runs[job / per_level];
        run.episodes.push(summary);
        run.trajectories.extend(trajectory);
    }
    Ok(runs)
}

/// A pool of `threads` workers (one per core for 0).
pub(crate) fn thread_pool(threads: usize) -> Result<rayon::ThreadPool, EvalError> {
    crate::workers::thread_pool(threads).map_err(EvalError::Threads)
}

/// One episode of `policy` on `level` from its start, recorded step by step.
pub fn record_episode(
    config: &SimConfig,
    level: &Level,
    policy: &mut dyn Policy,
    mode: ActionMode,
    name: String,
) -> Result<Trajectory, EvalError> {
    let config = level.config_for(config)?;
    let episode = Episode {
        seed: 0,
        mode,
        gamma: EvalOptionsDraft::default().gamma,
    };
    let (_, trajectory) = fly(&config, level, policy, episode, Some(name))?;
    Ok(trajectory.expect("a named episode is recorded"))
}

/// How one episode is flown: the env's seed, the actions' mode and the returns' discount.
#[derive(Clone, Copy, Debug)]
struct Episode {
    seed: u64,
    mode: ActionMode,
    gamma: f32,
}

/// One episode on `level` from its start; with `record`, its trajectory under that name.
fn fly(
    config: &SimConfig,
    level: &Level,
    policy: &mut dyn Policy,
    episode: Episode,
    record: Option<String>,
) -> Result<(EpisodeSummary, Option<Trajectory>), EvalError> {
    let source = LevelSource::Level(level.clone());
    let mut env = Env::new(config.clone(), source, episode.seed)?;
    if policy.observation_size() != env.observation_size() {
        return Err(EvalError::Policy(format!(
            "the policy takes {} observations, the environment gives {}",
            policy.observation_size(),
            env.observation_size()
        )));
    }
    let mut steps = record.as_ref().map(|_| Vec::new());
    let summary = fly_episode(
        &mut env,
        policy,
        episode.mode,
        episode.gamma,
        steps.as_mut(),
    )?;
    let trajectory = record.zip(steps).map(|(name, steps)| Trajectory {
        name,
        level: level.clone(),
        outcome: summary.outcome,
        steps,
    });
    Ok((summary, trajectory))
}

/// The episode loop of every evaluation: flies `env` from where it stands until the episode
/// ends, its discounted return by `gamma`. With `steps`, the pose now and after every step
/// go there.
pub(crate) fn fly_episode(
    env: &mut Env,
    policy: &mut dyn Policy,
    mode: ActionMode,
    gamma: f32,
    mut steps: Option<&mut Vec<TrajectoryStep>>,
) -> Result<EpisodeSummary, SimError> {
    if let Some(steps) = steps.as_deref_mut() {
        steps.push(TrajectoryStep::of(env, None, 0.0));
    }
    policy.begin_episode(0, env);
    let mut action = [Action::zero(env.config().rules().actions)];
    let (mut discounted, mut discount) = (0.0f32, 1.0f32);
    loop {
        policy.before_step(0, env);
        policy.act(env.observation(), mode, &mut action);
        let step = env.step_action(action[0])?;
        let (reward, info) = (step.reward, step.info);
        discounted += discount * reward;
        discount *= gamma;
        if let Some(steps) = steps.as_deref_mut() {
            steps.push(TrajectoryStep::of(env, Some(action[0]), reward));
        }
        if info.outcome.done() {
            return Ok(EpisodeSummary {
                outcome: info.outcome,
                steps: info.episode_steps,
                episode_return: info.episode_return,
                discounted_return: discounted,
            });
        }
    }
}
