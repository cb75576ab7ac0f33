//! The training driver: builds a run's environments and learner, loops over updates until
//! the budget is spent, logs a metrics row per update, checkpoints every
//! `checkpoint_every` updates and at the end, and resumes bit-identically from a
//! checkpoint. What an update does is the learner's ([`super::learner::Learner`]).

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::error::{Context, LearnError, Result};
use crate::workers::{Workers, block_sizes};
use serde::{Deserialize, Serialize};

use super::checkpoint::{CHECKPOINT_FILE, METRICS_FILE, POLICY_FILE, policy_prefix, write_config};
use super::config::RunConfig;
use super::experience::{EpisodeStats, Experience};
use super::factory::new_learner;
use super::learner::{Learner, LearnerState, Losses};
use super::metrics::{EpisodeRecord, EpisodeTracker, EpisodeWindow, MetricsRow, MetricsWriter};
use super::policy::NetworkPolicy;
use super::rollout::Rollout;
use super::tensors::{json_tensor, load_tensors, save_tensors, tensor_json};
use quadseek_sim::FileError;
use quadseek_sim::{
    Env, EnvSnapshot, Level, SimRng, VecBuffers, VecEnv, derive_seed, rng_from_seed,
};

/// When a run stops. Whatever is reached first ends it; all `None` means 10 M env steps.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Budget {
    pub env_steps: Option<u64>,
    pub episodes: Option<u64>,
    pub max_minutes: Option<f64>,
}

/// Env steps of a budget that names none.
pub const DEFAULT_ENV_STEPS: u64 = 10_000_000;

impl Budget {
    /// Whether a run that has taken `env_steps` steps and finished `episodes` episodes in
    /// all, and trained since `session_start`, has spent this budget.
    pub fn spent(&self, env_steps: u64, episodes: u64, session_start: Instant) -> bool {
        self.steps_cap().is_some_and(|s| env_steps >= s)
            || self.episodes.is_some_and(|e| episodes >= e)
            || self
                .max_minutes
                .is_some_and(|m| session_start.elapsed().as_secs_f64() >= m * 60.0)
    }

    /// The env-step limit: the one given, or [`DEFAULT_ENV_STEPS`] when no limit is.
    pub fn steps_cap(&self) -> Option<u64> {
        match (self.env_steps, self.episodes, self.max_minutes) {
            (None, None, None) => Some(DEFAULT_ENV_STEPS),
            (steps, ..) => steps,
        }
    }
}

/// What an observer tells the trainer after each update.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    Continue,
    Stop,
}

/// Sees every metrics row (the CLI's progress bar, the app's live curves, telemetry).
pub trait Observer {
    fn on_update(&mut self, row: &MetricsRow) -> Control;

    /// Whether [`Observer::on_policy`] should get a copy of the policy after this row
    /// (telemetry records an episode of it now and then). Copying costs one read of the
    /// weights, so only say yes when it is used.
    fn wants_policy(&mut self, _row: &MetricsRow) -> bool {
        false
    }

    fn on_policy(&mut self, _row: &MetricsRow, _policy: NetworkPolicy) -> Result<()> {
        Ok(())
    }
}

impl<F: FnMut(&MetricsRow) -> Control> Observer for F {
    fn on_update(&mut self, row: &MetricsRow) -> Control {
        self(row)
    }
}

/// A run stopped because a loss or gradient became NaN or infinite.
#[derive(Debug, thiserror::Error)]
#[error(
    "training diverged: non-finite loss at update {update}; the update was not applied and the \
     last good checkpoint in {dir} is kept"
)]
pub struct Diverged {
    pub update: u64,
    pub dir: PathBuf,
}

/// One on-policy rollout as a curriculum sees it: the rollout itself and the episodes its
/// envs finished during it.
pub struct RolloutRecord<'a> {
    pub rollout: &'a Rollout,
    /// `(env, episode)` in the order the episodes ended.
    pub episodes: &'a [(usize, EpisodeRecord)],
    /// The factor rewards were multiplied by before learning.
    pub reward_scale: f32,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
struct Counters {
    update: u64,
    env_steps: u64,
    episodes: u64,
    /// Training seconds of earlier sessions of this run.
    elapsed_s: f64,
}

/// Everything of a run that is not a tensor, stored as JSON inside the checkpoint.
#[derive(Serialize, Deserialize)]
struct TrainState {
    counters: Counters,
    #[serde(alias = "policy_rng")]
    sample_rng: SimRng,
    /// The update's generator (minibatch shuffling, replay sampling).
    rng: SimRng,
    envs: Vec<EnvSnapshot>,
    stats: EpisodeStats,
    #[serde(flatten)]
    learner: LearnerState,
}

pub struct Trainer {
    run: RunConfig,
    dir: PathBuf,
    exp: Experience,
    learner: Box<dyn Learner>,
    /// Updates so far.
    updates: u64,
    /// Training seconds of this run, earlier sessions included.
    elapsed_s: f64,
    metrics: MetricsWriter,
}

impl Trainer {
    /// A fresh run writing into `dir` (created if needed; an existing run there is
    /// overwritten). Weights, sampling and environments all derive from `run.seed`.
    pub fn new(run: RunConfig, dir: &Path) -> Result<Trainer> {
        std::fs::create_dir_all(dir).map_err(FileError::of("create", dir))?;
        let trainer = Trainer::build(run, dir, None)?;
        write_config(dir, &trainer.run)?;
        trainer.checkpoint()?;
        Ok(trainer)
    }

    /// Continues the run in `dir` from its last checkpoint.
    pub fn resume(dir: &Path) -> Result<Trainer> {
        let run = super::checkpoint::read_config(dir)?;
        let tensors = load_tensors(&dir.join(CHECKPOINT_FILE))?;
        let state: TrainState = serde_json::from_str(&tensor_json(&tensors)?)
            .context("the checkpoint's training state is malformed")?;
        let mut trainer = Trainer::build(run, dir, Some(state.counters.update))?;
        if state.envs.len() != trainer.exp.venv.num_envs() {
            return Err(LearnError::Checkpoint(format!(
                "the checkpoint holds {} environments, the run's config {}",
                state.envs.len(),
                trainer.exp.venv.num_envs()
            )));
        }
        let exp = &mut trainer.exp;
        for (env, snapshot) in exp.venv.envs_mut().iter_mut().zip(&state.envs) {
            env.restore(snapshot)?;
        }
        exp.reread_observations();
        trainer.learner.load(&tensors, &state.learner)?;
        exp.sample_rng = state.sample_rng;
        exp.update_rng = state.rng;
        exp.stats = state.stats;
        exp.env_steps = state.counters.env_steps;
        exp.episodes = state.counters.episodes;
        trainer.updates = state.counters.update;
        trainer.elapsed_s = state.counters.elapsed_s;
        Ok(trainer)
    }

    fn build(run: RunConfig, dir: &Path, resume_at: Option<u64>) -> Result<Trainer> {
        let t = &run.train();
        let venv = VecEnv::for_source(run.sim(), run.env(), t.envs, run.seed())?;
        let obs_size = run.observation_size();
        let actions = (run.sim().rules().actions, run.action_count());
        if venv.observation_size() != obs_size {
            return Err(LearnError::Checkpoint(format!(
                "config.json's observation size {obs_size} does not match the simulation's"
            )));
        }
        // Weights, action sampling and minibatch shuffling each draw from their own stream
        // of the run's seed.
        let mut init_rng = rng_from_seed(derive_seed(run.seed(), u64::MAX));
        let learner = new_learner(t, obs_size, actions, t.envs, &mut init_rng)?;
        let mut exp = Experience {
            step: VecBuffers::for_env(&venv),
            current: vec![0.0; t.envs * obs_size],
            stats: EpisodeStats {
                tracker: EpisodeTracker::new(t.envs),
                window: EpisodeWindow::new(t.stats_window),
            },
            sample_rng: rng_from_seed(derive_seed(run.seed(), u64::MAX - 1)),
            update_rng: rng_from_seed(derive_seed(run.seed(), u64::MAX - 2)),
            env_steps: 0,
            episodes: 0,
            finished: Vec::new(),
            workers: Workers::new(t.threads).map_err(|e| {
                LearnError::Usage(format!("cannot start the training threads: {e}"))
            })?,
            venv,
        };
        exp.reread_observations();
        Ok(Trainer {
            metrics: MetricsWriter::open(&dir.join(METRICS_FILE), resume_at)?,
            exp,
            learner,
            updates: 0,
            elapsed_s: 0.0,
            dir: dir.to_path_buf(),
            run,
        })
    }

    pub fn run_config(&self) -> &RunConfig {
        &self.run
    }

    pub fn env_steps(&self) -> u64 {
        self.exp.env_steps
    }

    pub fn episodes(&self) -> u64 {
        self.exp.episodes
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Puts env `i` on `levels[i % levels.len()]` from now on (every reset returns to it)
    /// and starts fresh episodes there; the episodes in progress are dropped from the
    /// statistics. Curricula call this between updates. A2C and PPO only.
    pub fn set_levels(&mut self, levels: &[Level]) -> Result<()> {
        if levels.is_empty() {
            return Err(LearnError::Usage("no levels to train on".into()));
        }
        self.require_on_policy()?;
        // Loading floods each level's distance field (geodesic rewards): one block of
        // envs per worker.
        let exp = &mut self.exp;
        let sizes = block_sizes(exp.venv.num_envs(), exp.workers.threads());
        let mut first = 0;
        let jobs: Vec<_> = (exp.venv.blocks(&sizes)?.into_iter())
            .map(|block| {
                first += block.num_envs();
                (first - block.num_envs(), block)
            })
            .collect();
        for result in exp.workers.map(jobs, |(first, mut block)| {
            block.load_levels(|i| levels[(first + i) % levels.len()].clone())
        }) {
            result?;
        }
        self.exp.reread_observations();
        self.exp.stats.tracker = EpisodeTracker::new(self.run.train().envs);
        self.learner.reset_memory();
        Ok(())
    }

    fn require_on_policy(&self) -> Result<()> {
        if self.learner.last_rollout().is_none() {
            return Err(LearnError::Usage(
                "curricula train A2C or PPO agents; DQN is not supported".into(),
            ));
        }
        Ok(())
    }

    /// One rollout on the envs' current levels and, with `learn`, one update (robust PLR
    /// scores new levels without learning from them). Returns the metrics row, also
    /// written to `metrics.csv`, and the rollout with the episodes it finished.
    pub fn rollout(&mut self, learn: bool) -> Result<(MetricsRow, RolloutRecord<'_>)> {
        self.require_on_policy()?;
        let row = self.update(learn, Instant::now(), self.elapsed_s)?;
        let rollout = self
            .learner
            .last_rollout()
            .expect("checked to be an on-policy learner");
        let record = RolloutRecord {
            rollout,
            episodes: &self.exp.finished,
            reward_scale: self.run.train().reward_scale,
        };
        Ok((row, record))
    }

    /// Writes a checkpoint now (a curriculum's own checkpoints call this).
    pub fn save(&self) -> Result<()> {
        self.checkpoint()
    }

    /// The trained policy as it is now, for evaluation.
    pub fn policy(&self) -> Result<NetworkPolicy> {
        Ok(self.learner.acting_net().policy(self.run.seed())?)
    }

    /// Trains until `budget` is spent, `observer` says stop or Ctrl-C asks to
    /// ([`crate::interrupt`]), then writes a final checkpoint. Returns the last metrics row.
    pub fn train(&mut self, budget: Budget, observer: &mut dyn Observer) -> Result<MetricsRow> {
        let _deferral = crate::interrupt::defer();
        let start = Instant::now();
        let elapsed_before = self.elapsed_s;
        let mut last = MetricsRow::default();
        while !budget.spent(self.exp.env_steps, self.exp.episodes, start) {
            last = self.update(true, start, elapsed_before)?;
            if self
                .updates
                .is_multiple_of(self.run.train().checkpoint_every)
            {
                self.checkpoint()?;
            }
            let control = observer.on_update(&last);
            if observer.wants_policy(&last) {
                observer.on_policy(&last, self.policy()?)?;
            }
            if control == Control::Stop || crate::interrupt::requested() {
                break;
            }
        }
        self.checkpoint()?;
        Ok(last)
    }

    /// One update of the learner (learning from it with `learn`), counted and written as a
    /// metrics row; `elapsed_before` seconds of training came before `session_start`. A
    /// non-finite loss is [`Diverged`].
    fn update(
        &mut self,
        learn: bool,
        session_start: Instant,
        elapsed_before: f64,
    ) -> Result<MetricsRow> {
        let update_start = Instant::now();
        let steps_before = self.exp.env_steps;
        self.exp.finished.clear();
        let scheduled = self.run.train().scheduled(self.exp.env_steps);
        let losses: Losses = self.learner.update(&mut self.exp, &scheduled, learn)?;
        if losses.non_finite {
            return Err(Diverged {
                update: self.updates + 1,
                dir: self.dir.clone(),
            }
            .into());
        }
        self.updates += 1;
        self.elapsed_s = elapsed_before + session_start.elapsed().as_secs_f64();
        let seconds = update_start.elapsed().as_secs_f64();
        let steps = self.exp.env_steps - steps_before;
        let window = &self.exp.stats.window;
        let row = MetricsRow {
            update: self.updates,
            env_steps: self.exp.env_steps,
            episodes: self.exp.episodes,
            mean_return: window.mean_return(),
            mean_discounted_return: window.mean_discounted_return(),
            success_factor: window.success_factor(),
            policy_loss: losses.policy,
            value_loss: losses.value,
            entropy: losses.entropy,
            steps_per_s: (steps as f64 / seconds) as f32,
            elapsed_s: self.elapsed_s as f32,
        };
        self.metrics.write(&row)?;
        Ok(row)
    }

    /// Writes `checkpoint.safetensors` (every tensor and, as JSON, the rest of the state)
    /// and `policy.safetensors` (the acting network).
    fn checkpoint(&self) -> Result<()> {
        let (mut tensors, learner) = self.learner.save()?;
        let exp = &self.exp;
        let state = TrainState {
            counters: Counters {
                update: self.updates,
                env_steps: exp.env_steps,
                episodes: exp.episodes,
                elapsed_s: self.elapsed_s,
            },
            sample_rng: exp.sample_rng.clone(),
            rng: exp.update_rng.clone(),
            envs: exp.venv.envs().iter().map(Env::snapshot).collect(),
            stats: exp.stats.clone(),
            learner,
        };
        tensors.push(json_tensor(&serde_json::to_string(&state)?)?);
        save_tensors(&self.dir.join(CHECKPOINT_FILE), tensors)?;
        let prefix = policy_prefix(self.run.train().algorithm);
        save_tensors(
            &self.dir.join(POLICY_FILE),
            self.learner.acting_net().named_tensors(prefix),
        )
    }
}
