//! The training driver: builds the environments and the learner of a run, loops over
//! updates until the budget is spent, logs a metrics row per update, checkpoints every
//! `checkpoint_every` updates and at the end, and resumes bit-identically from a checkpoint.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use candle_core::{D, DType, Device, Tensor};
use candle_nn::ops::log_softmax;
use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::checkpoint::{
    CHECKPOINT_FILE, METRICS_FILE, POLICY_FILE, json_tensor, load_tensors, policy_prefix,
    save_tensors, tensor_json, write_config,
};
use super::config::{Algorithm, EnvSpec, RunConfig, TrainConfig};
use super::dqn::{Dqn, Replay, epsilon};
use super::metrics::{EpisodeRecord, EpisodeTracker, EpisodeWindow, MetricsRow, MetricsWriter};
use super::on_policy::{ActorCritic, Rollout};
use super::policy::{MlpPolicy, OutputKind, argmax, sample_log_probs};
use crate::sim::{
    Env, EnvPreset, EnvSnapshot, Level, SimRng, StepBuffers, VecBuffers, VecEnv, derive_seed,
    rng_from_seed,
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
    fn spent(&self, c: &Counters, session_start: Instant) -> bool {
        let steps_cap = match (self.env_steps, self.episodes, self.max_minutes) {
            (None, None, None) => Some(DEFAULT_ENV_STEPS),
            (s, ..) => s,
        };
        steps_cap.is_some_and(|s| c.env_steps >= s)
            || self.episodes.is_some_and(|e| c.episodes >= e)
            || self
                .max_minutes
                .is_some_and(|m| session_start.elapsed().as_secs_f64() >= m * 60.0)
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

    fn on_policy(&mut self, _row: &MetricsRow, _policy: MlpPolicy) -> Result<()> {
        Ok(())
    }
}

impl<F: FnMut(&MetricsRow) -> Control> Observer for F {
    fn on_update(&mut self, row: &MetricsRow) -> Control {
        self(row)
    }
}

/// What one rollout says about the level an env flew: the learning-potential scores of
/// prioritised level replay and the episodes it finished. Values are in the reward's own
/// units (the learning scale undone).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LevelScore {
    pub steps: u32,
    positive_advantage_sum: f32,
    value_sum: f32,
    pub episodes: u32,
    pub successes: u32,
    discounted_return_sum: f32,
    /// The best discounted return of the rollout's finished episodes.
    pub max_discounted_return: Option<f32>,
    /// Envs that flew the level a whole cycle without finishing an episode: trapped,
    /// failures to a curriculum that counts successes ([`LevelScore::learnability`]).
    #[serde(default)]
    pub stalled: u32,
}

impl LevelScore {
    /// PLR's positive value loss: the mean of max(GAE advantage, 0) over the steps.
    pub fn positive_value_loss(&self) -> f32 {
        self.positive_advantage_sum / self.steps.max(1) as f32
    }

    /// The critic's mean value over the steps.
    pub fn mean_value(&self) -> f32 {
        self.value_sum / self.steps.max(1) as f32
    }

    pub fn mean_discounted_return(&self) -> Option<f32> {
        (self.episodes > 0).then(|| self.discounted_return_sum / self.episodes as f32)
    }

    pub fn success_factor(&self) -> Option<f32> {
        (self.episodes > 0).then(|| self.successes as f32 / self.episodes as f32)
    }

    /// Rutherford et al.'s (2024) learnability p·(1 − p), p the success rate with the
    /// stalled envs counted as failures: highest where the agent succeeds half the time.
    /// `None` before any attempt ended or stalled.
    pub fn learnability(&self) -> Option<f32> {
        let attempts = self.episodes + self.stalled;
        (attempts > 0).then(|| {
            let p = self.successes as f32 / attempts as f32;
            p * (1.0 - p)
        })
    }

    /// Adds another env's score on the same level.
    pub fn merge(&mut self, other: &LevelScore) {
        self.steps += other.steps;
        self.positive_advantage_sum += other.positive_advantage_sum;
        self.value_sum += other.value_sum;
        self.episodes += other.episodes;
        self.successes += other.successes;
        self.discounted_return_sum += other.discounted_return_sum;
        self.stalled += other.stalled;
        self.max_discounted_return = match (self.max_discounted_return, other.max_discounted_return)
        {
            (Some(a), Some(b)) => Some(a.max(b)),
            (a, b) => a.or(b),
        };
    }

    fn add_rollout(&mut self, rollout: &Rollout, env: usize, reward_scale: f32) {
        for t in 0..rollout.steps {
            let k = t * rollout.envs + env;
            self.positive_advantage_sum += rollout.advantages[k].max(0.0) / reward_scale;
            self.value_sum += rollout.values[k] / reward_scale;
        }
        self.steps += rollout.steps as u32;
    }

    /// Counts a finished episode on the level.
    pub fn add_episode(&mut self, success: bool, discounted_return: f32) {
        self.episodes += 1;
        self.successes += u32::from(success);
        self.discounted_return_sum += discounted_return;
        self.max_discounted_return = Some(
            self.max_discounted_return
                .map_or(discounted_return, |m| m.max(discounted_return)),
        );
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

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
struct Counters {
    update: u64,
    env_steps: u64,
    episodes: u64,
    /// Training seconds of earlier sessions of this run.
    elapsed_s: f64,
}

enum Learner {
    OnPolicy { net: ActorCritic, rollout: Rollout },
    Dqn { net: Dqn, replay: Replay },
}

/// Everything of a run that is not a tensor, stored as JSON inside the checkpoint.
#[derive(Serialize, Deserialize)]
struct TrainState {
    counters: Counters,
    policy_rng: SimRng,
    rng: SimRng,
    envs: Vec<EnvSnapshot>,
    stats: Stats,
    replay_len: usize,
    replay_cursor: usize,
}

pub struct Trainer {
    run: RunConfig,
    dir: PathBuf,
    venv: VecEnv,
    learner: Learner,
    /// Draws the actions of sampled acting.
    sample_rng: SimRng,
    /// Minibatch shuffling and replay sampling.
    rng: SimRng,
    step: VecBuffers,
    /// The observation each env is in (the rollout's first row, DQN's current states).
    current: Vec<f32>,
    stats: Stats,
    counters: Counters,
    metrics: MetricsWriter,
}

/// Episode bookkeeping: the running discounted returns and the recent-episode window.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Stats {
    tracker: EpisodeTracker,
    window: EpisodeWindow,
}

impl Stats {
    /// Books env `i`'s last step; returns the episode it finished, if any.
    fn book(&mut self, step: &VecBuffers, i: usize, gamma: f32) -> Option<EpisodeRecord> {
        let info = step.infos[i];
        let finished = self.tracker.record(
            i,
            step.rewards[i],
            gamma,
            info.outcome,
            info.episode_return,
            info.episode_steps,
        );
        if let Some(record) = finished {
            self.window.push(record);
        }
        finished
    }
}

impl Trainer {
    /// A fresh run writing into `dir` (created if needed; an existing run there is
    /// overwritten). Weights, sampling and environments all derive from `run.seed`.
    pub fn new(run: RunConfig, dir: &Path) -> Result<Trainer> {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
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
        trainer.load(&tensors, state)?;
        Ok(trainer)
    }

    fn build(run: RunConfig, dir: &Path, resume_at: Option<u64>) -> Result<Trainer> {
        run.train.validate().map_err(anyhow::Error::msg)?;
        run.sim.validate()?;
        let t = &run.train;
        let envs = (0..t.envs)
            .map(|i| {
                let seed = derive_seed(run.seed, i as u64);
                match run.env {
                    EnvSpec::Single => Env::new(run.sim.clone(), seed),
                    EnvSpec::Grid => {
                        Env::with_presets(run.sim.clone(), EnvPreset::grid().collect(), seed)
                    }
                    EnvSpec::Level(ref level) => Env::from_level(run.sim.clone(), level.clone()),
                }
            })
            .collect::<Result<Vec<_>, _>>()?;
        let venv = VecEnv::from_envs(envs)?;
        let (obs_size, actions) = (run.observation_size, run.action_count);
        if venv.observation_size() != obs_size {
            bail!("config.json's observation size {obs_size} does not match the simulation's");
        }
        let current: Vec<f32> = venv
            .envs()
            .iter()
            .flat_map(|e| e.observation().to_vec())
            .collect();
        // Weights, action sampling and minibatch shuffling each draw from their own stream
        // of the run's seed.
        let mut init_rng = rng_from_seed(derive_seed(run.seed, u64::MAX));
        let learner = match t.algorithm {
            Algorithm::A2c | Algorithm::Ppo => {
                let net = ActorCritic::new(t, obs_size, actions, &mut init_rng)?;
                let mut rollout = Rollout::new(t.rollout_steps, t.envs, obs_size);
                rollout.obs[..current.len()].copy_from_slice(&current);
                Learner::OnPolicy { net, rollout }
            }
            Algorithm::Dqn => Learner::Dqn {
                net: Dqn::new(t, obs_size, actions, &mut init_rng)?,
                replay: Replay::new(t.replay_size, obs_size),
            },
        };
        Ok(Trainer {
            step: VecBuffers::for_env(&venv),
            current,
            stats: Stats {
                tracker: EpisodeTracker::new(t.envs),
                window: EpisodeWindow::new(t.stats_window),
            },
            counters: Counters::default(),
            metrics: MetricsWriter::open(&dir.join(METRICS_FILE), resume_at)?,
            rng: rng_from_seed(derive_seed(run.seed, u64::MAX - 2)),
            sample_rng: rng_from_seed(derive_seed(run.seed, u64::MAX - 1)),
            learner,
            venv,
            dir: dir.to_path_buf(),
            run,
        })
    }

    pub fn run_config(&self) -> &RunConfig {
        &self.run
    }

    pub fn env_steps(&self) -> u64 {
        self.counters.env_steps
    }

    pub fn episodes(&self) -> u64 {
        self.counters.episodes
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Puts env `i` on `levels[i % levels.len()]` from now on (every reset returns to it)
    /// and starts fresh episodes there; the episodes in progress are dropped from the
    /// statistics. Curricula call this between updates. A2C and PPO only.
    pub fn set_levels(&mut self, levels: &[Level]) -> Result<()> {
        if levels.is_empty() {
            bail!("no levels to train on");
        }
        let Learner::OnPolicy { rollout, .. } = &mut self.learner else {
            bail!("curricula train A2C or PPO agents; DQN is not supported");
        };
        let o = self.run.observation_size;
        for (i, env) in self.venv.envs_mut().iter_mut().enumerate() {
            env.load_level(levels[i % levels.len()].clone())?;
            self.current[i * o..(i + 1) * o].copy_from_slice(env.observation());
        }
        rollout.obs[..self.current.len()].copy_from_slice(&self.current);
        self.stats.tracker = EpisodeTracker::new(self.run.train.envs);
        Ok(())
    }

    /// One rollout on the envs' current levels and, with `learn`, one update (robust PLR
    /// scores new levels without learning from them). Returns the metrics row, also
    /// written to `metrics.csv`, and each env's score over the rollout.
    pub fn rollout(&mut self, learn: bool) -> Result<(MetricsRow, Vec<LevelScore>)> {
        if !matches!(self.learner, Learner::OnPolicy { .. }) {
            bail!("curricula train A2C or PPO agents; DQN is not supported");
        }
        let start = Instant::now();
        let elapsed_before = self.counters.elapsed_s;
        let steps_before = self.counters.env_steps;
        let mut scores = vec![LevelScore::default(); self.run.train.envs];
        let losses = self.on_policy_rollout(learn, Some(&mut scores))?;
        let elapsed = elapsed_before + start.elapsed().as_secs_f64();
        let row = self.finish_update(losses, steps_before, start, elapsed)?;
        Ok((row, scores))
    }

    /// Writes a checkpoint now (a curriculum's own checkpoints call this).
    pub fn save(&self) -> Result<()> {
        self.checkpoint()
    }

    /// The trained policy as it is now, for evaluation.
    pub fn policy(&self) -> Result<MlpPolicy> {
        let seed = self.run.seed;
        Ok(match &self.learner {
            Learner::OnPolicy { net, .. } => {
                MlpPolicy::new(net.actor.weights()?, OutputKind::Logits, seed)
            }
            Learner::Dqn { net, .. } => MlpPolicy::new(net.q.weights()?, OutputKind::QValues, seed),
        })
    }

    /// Trains until `budget` is spent or `observer` says stop, then writes a final
    /// checkpoint. Returns the last metrics row.
    pub fn train(&mut self, budget: Budget, observer: &mut dyn Observer) -> Result<MetricsRow> {
        let start = Instant::now();
        let elapsed_before = self.counters.elapsed_s;
        let mut last = MetricsRow::default();
        while !budget.spent(&self.counters, start) {
            let update_start = Instant::now();
            let steps_before = self.counters.env_steps;
            let losses = match self.learner {
                Learner::OnPolicy { .. } => self.on_policy_update()?,
                Learner::Dqn { .. } => self.dqn_update()?,
            };
            let elapsed = elapsed_before + start.elapsed().as_secs_f64();
            last = self.finish_update(losses, steps_before, update_start, elapsed)?;
            if self
                .counters
                .update
                .is_multiple_of(self.run.train.checkpoint_every)
            {
                self.checkpoint()?;
            }
            let control = observer.on_update(&last);
            if observer.wants_policy(&last) {
                observer.on_policy(&last, self.policy()?)?;
            }
            if control == Control::Stop {
                break;
            }
        }
        self.checkpoint()?;
        Ok(last)
    }

    /// Counts an update that started at `update_start` and writes its metrics row, with
    /// `elapsed` seconds of training in all; a non-finite loss is [`Diverged`].
    fn finish_update(
        &mut self,
        losses: super::on_policy::Losses,
        steps_before: u64,
        update_start: Instant,
        elapsed: f64,
    ) -> Result<MetricsRow> {
        if losses.non_finite {
            return Err(Diverged {
                update: self.counters.update + 1,
                dir: self.dir.clone(),
            }
            .into());
        }
        self.counters.update += 1;
        let seconds = update_start.elapsed().as_secs_f64();
        self.counters.elapsed_s = elapsed;
        let steps = self.counters.env_steps - steps_before;
        let row = MetricsRow {
            update: self.counters.update,
            env_steps: self.counters.env_steps,
            episodes: self.counters.episodes,
            mean_return: self.stats.window.mean_return(),
            mean_discounted_return: self.stats.window.mean_discounted_return(),
            success_factor: self.stats.window.success_factor(),
            policy_loss: losses.policy,
            value_loss: losses.value,
            entropy: losses.entropy,
            steps_per_s: (steps as f64 / seconds) as f32,
            elapsed_s: self.counters.elapsed_s as f32,
        };
        self.metrics.write(&row)?;
        Ok(row)
    }

    fn on_policy_update(&mut self) -> Result<super::on_policy::Losses> {
        self.on_policy_rollout(true, None)
    }

    /// One rollout of every env and, with `learn`, the update on it. With `scores`, also
    /// each env's [`LevelScore`] over the rollout.
    fn on_policy_rollout(
        &mut self,
        learn: bool,
        mut scores: Option<&mut Vec<LevelScore>>,
    ) -> Result<super::on_policy::Losses> {
        let Learner::OnPolicy { net, rollout } = &mut self.learner else {
            unreachable!("called for on-policy learners only")
        };
        let (envs, o) = (rollout.envs, rollout.obs_size);
        let gamma = self.run.train.gamma;
        for t in 0..rollout.steps {
            let (done_rows, next_rows) = rollout.obs.split_at_mut((t + 1) * envs * o);
            let rows = &done_rows[t * envs * o..];
            // All environments in one candle forward each for actor and critic: at 64
            // rows that is 2.5× faster per observation than the hand-written pass
            // (`quadseek bench policy`), which only wins one observation at a time.
            let x = Tensor::from_slice(rows, (envs, o), &Device::Cpu)?;
            let log_probs = log_softmax(&net.actor.forward(&x)?, D::Minus1)?.to_vec2::<f32>()?;
            let values = net.critic.forward(&x)?.flatten_all()?.to_vec1::<f32>()?;
            for (i, row) in log_probs.iter().enumerate() {
                let action = sample_log_probs(row, &mut self.sample_rng);
                let k = t * envs + i;
                rollout.actions[k] = action;
                rollout.log_probs[k] = row[action as usize];
                rollout.values[k] = values[i];
            }
            let actions = &rollout.actions[t * envs..(t + 1) * envs];
            self.venv.step(
                actions,
                StepBuffers {
                    obs: &mut next_rows[..envs * o],
                    rewards: &mut self.step.rewards,
                    terminated: &mut self.step.terminated,
                    truncated: &mut self.step.truncated,
                    final_obs: &mut self.step.final_obs,
                    infos: &mut self.step.infos,
                },
            )?;
            for i in 0..envs {
                let k = t * envs + i;
                rollout.rewards[k] = self.step.rewards[i] * self.run.train.reward_scale;
                rollout.dones[k] = self.step.terminated[i] || self.step.truncated[i];
                let finished = self.stats.book(&self.step, i, gamma);
                self.counters.episodes += u64::from(finished.is_some());
                if let (Some(record), Some(scores)) = (finished, scores.as_deref_mut()) {
                    scores[i].add_episode(record.success, record.discounted_return);
                }
            }
            // Time limits are not part of the task: bootstrap through them with V(final).
            let truncated: Vec<usize> = (0..envs).filter(|&i| self.step.truncated[i]).collect();
            if !truncated.is_empty() {
                let finals: Vec<f32> = truncated
                    .iter()
                    .flat_map(|&i| self.step.final_obs[i * o..(i + 1) * o].iter().copied())
                    .collect();
                let x = Tensor::from_vec(finals, (truncated.len(), o), &Device::Cpu)?;
                let values = net.critic.forward(&x)?.flatten_all()?.to_vec1::<f32>()?;
                for (&i, v) in truncated.iter().zip(&values) {
                    rollout.rewards[t * envs + i] += gamma * v;
                }
            }
        }
        let last = rollout.steps;
        let x = Tensor::from_slice(rollout.obs_at(last), (envs, o), &Device::Cpu)?;
        let values = net.critic.forward(&x)?.flatten_all()?.to_vec1::<f32>()?;
        rollout.values[last * envs..].copy_from_slice(&values);
        rollout.compute_advantages(gamma, self.run.train.gae_lambda);
        let scheduled = TrainConfig {
            entropy_coef: self.run.train.entropy_coef_at(self.counters.env_steps),
            ..self.run.train.clone()
        };
        if let Some(scores) = scores {
            for (i, score) in scores.iter_mut().enumerate() {
                score.add_rollout(rollout, i, self.run.train.reward_scale);
            }
        }
        let losses = if learn {
            net.adam
                .set_learning_rate(self.run.train.learning_rate_at(self.counters.env_steps));
            net.update(rollout, &scheduled, &mut self.rng)?
        } else {
            super::on_policy::Losses::default()
        };
        if !losses.non_finite {
            rollout.carry_over();
            self.counters.env_steps += (rollout.steps * envs) as u64;
        }
        Ok(losses)
    }

    fn dqn_update(&mut self) -> Result<super::on_policy::Losses> {
        let t = self.run.train.clone();
        let envs = t.envs;
        let o = self.run.observation_size;
        let mut actions = vec![0u32; envs];
        let mut total = super::on_policy::Losses::default();
        let mut trained = 0.0f32;
        for _ in 0..t.rollout_steps {
            let Learner::Dqn { net, .. } = &self.learner else {
                unreachable!("called for DQN only")
            };
            let eps = epsilon(&t, self.counters.env_steps);
            let x = Tensor::from_slice(&self.current, (envs, o), &Device::Cpu)?;
            let q = net.q.forward(&x)?.to_vec2::<f32>()?;
            for (a, q) in actions.iter_mut().zip(&q) {
                *a = if self.sample_rng.random::<f32>() < eps {
                    self.sample_rng.random_range(0..q.len() as u32)
                } else {
                    argmax(q)
                };
            }
            self.venv.step(&actions, self.step.step_buffers())?;
            let Learner::Dqn { net, replay } = &mut self.learner else {
                unreachable!("called for DQN only")
            };
            for i in 0..envs {
                let done = self.step.terminated[i] || self.step.truncated[i];
                let next = if done {
                    &self.step.final_obs
                } else {
                    &self.step.obs
                };
                replay.push(
                    &self.current[i * o..(i + 1) * o],
                    actions[i],
                    self.step.rewards[i] * t.reward_scale,
                    &next[i * o..(i + 1) * o],
                    self.step.terminated[i],
                );
            }
            self.current.copy_from_slice(&self.step.obs);
            let before = self.counters.env_steps;
            self.counters.env_steps += envs as u64;
            if self.counters.env_steps >= t.learning_starts && replay.len >= t.batch_size {
                for _ in 0..t.gradient_steps {
                    let losses = net.train_step(replay, &t, &mut self.rng)?;
                    if losses.non_finite {
                        return Ok(losses);
                    }
                    total.policy += losses.policy;
                    total.value += losses.value;
                    trained += 1.0;
                }
            }
            if before / t.target_update != self.counters.env_steps / t.target_update {
                net.target.copy_from(&net.q)?;
            }
            for i in 0..envs {
                self.counters.episodes +=
                    u64::from(self.stats.book(&self.step, i, t.gamma).is_some());
            }
        }
        if trained > 0.0 {
            total.policy /= trained;
            total.value /= trained;
        }
        Ok(total)
    }

    /// Writes `policy.safetensors` and `checkpoint.safetensors`.
    fn checkpoint(&self) -> Result<()> {
        let prefix = policy_prefix(self.run.train.algorithm);
        let mut tensors = Vec::new();
        let (policy_net, replay_meta) = match &self.learner {
            Learner::OnPolicy { net, .. } => {
                tensors.extend(net.actor.named_tensors("actor"));
                tensors.extend(net.critic.named_tensors("critic"));
                tensors.extend(net.adam.state("adam")?);
                (net.actor.named_tensors(prefix), (0, 0))
            }
            Learner::Dqn { net, replay } => {
                tensors.extend(net.q.named_tensors("q"));
                tensors.extend(net.target.named_tensors("target"));
                tensors.extend(net.adam.state("adam")?);
                tensors.extend(replay_tensors(replay)?);
                (net.q.named_tensors(prefix), (replay.len, replay.cursor))
            }
        };
        let state = TrainState {
            counters: self.counters,
            policy_rng: self.sample_rng.clone(),
            rng: self.rng.clone(),
            envs: self.venv.envs().iter().map(Env::snapshot).collect(),
            stats: self.stats.clone(),
            replay_len: replay_meta.0,
            replay_cursor: replay_meta.1,
        };
        tensors.push(json_tensor(&serde_json::to_string(&state)?)?);
        save_tensors(&self.dir.join(CHECKPOINT_FILE), tensors)?;
        save_tensors(&self.dir.join(POLICY_FILE), policy_net)
    }

    fn load(
        &mut self,
        tensors: &std::collections::HashMap<String, Tensor>,
        state: TrainState,
    ) -> Result<()> {
        if state.envs.len() != self.venv.num_envs() {
            bail!(
                "the checkpoint holds {} environments, the run's config {}",
                state.envs.len(),
                self.venv.num_envs()
            );
        }
        for (env, snapshot) in self.venv.envs_mut().iter_mut().zip(&state.envs) {
            env.restore(snapshot)?;
        }
        let o = self.run.observation_size;
        self.current = self
            .venv
            .envs()
            .iter()
            .flat_map(|e| e.observation().to_vec())
            .collect();
        match &mut self.learner {
            Learner::OnPolicy { net, rollout } => {
                net.actor.load_named("actor", tensors)?;
                net.critic.load_named("critic", tensors)?;
                net.adam.load_state("adam", tensors)?;
                rollout.obs[..self.current.len()].copy_from_slice(&self.current);
            }
            Learner::Dqn { net, replay } => {
                net.q.load_named("q", tensors)?;
                net.target.load_named("target", tensors)?;
                net.adam.load_state("adam", tensors)?;
                load_replay(replay, tensors, o)?;
                replay.len = state.replay_len.min(replay.capacity);
                replay.cursor = state.replay_cursor % replay.capacity;
            }
        }
        self.sample_rng = state.policy_rng;
        self.rng = state.rng;
        self.stats = state.stats;
        self.counters = state.counters;
        Ok(())
    }
}

fn replay_tensors(replay: &Replay) -> Result<Vec<(String, Tensor)>> {
    let dev = &Device::Cpu;
    let (c, o) = (replay.capacity, replay.obs_size);
    Ok(vec![
        (
            "replay.obs".into(),
            Tensor::from_slice(&replay.obs, (c, o), dev)?,
        ),
        (
            "replay.next_obs".into(),
            Tensor::from_slice(&replay.next_obs, (c, o), dev)?,
        ),
        (
            "replay.actions".into(),
            Tensor::from_slice(&replay.actions, c, dev)?,
        ),
        (
            "replay.rewards".into(),
            Tensor::from_slice(&replay.rewards, c, dev)?,
        ),
        (
            "replay.terminal".into(),
            Tensor::from_vec(
                replay
                    .terminal
                    .iter()
                    .map(|&t| u8::from(t))
                    .collect::<Vec<u8>>(),
                c,
                dev,
            )?,
        ),
    ])
}

fn load_replay(
    replay: &mut Replay,
    tensors: &std::collections::HashMap<String, Tensor>,
    o: usize,
) -> Result<()> {
    let get = |name: &str, dtype: DType, len: usize| -> Result<&Tensor> {
        let t = tensors
            .get(name)
            .ok_or_else(|| anyhow::anyhow!("checkpoint tensor `{name}` is missing"))?;
        if t.dtype() != dtype || t.elem_count() != len {
            bail!("checkpoint tensor `{name}` has the wrong type or size");
        }
        Ok(t)
    };
    let c = replay.capacity;
    replay.obs = get("replay.obs", DType::F32, c * o)?
        .flatten_all()?
        .to_vec1()?;
    replay.next_obs = get("replay.next_obs", DType::F32, c * o)?
        .flatten_all()?
        .to_vec1()?;
    replay.actions = get("replay.actions", DType::U32, c)?.to_vec1()?;
    replay.rewards = get("replay.rewards", DType::F32, c)?.to_vec1()?;
    replay.terminal = get("replay.terminal", DType::U8, c)?
        .to_vec1::<u8>()?
        .into_iter()
        .map(|b| b != 0)
        .collect();
    Ok(())
}
