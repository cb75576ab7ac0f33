//! Hyper-parameters of a training run, and the record of a run stored in `config.json`.

use serde::{Deserialize, Serialize};

use crate::checked::{Check, Checked};
use quadseek_sim::config::ObservationLayout;
use quadseek_sim::{Actions, ConfigError, LevelSource, SimConfig};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Algorithm {
    /// Advantage actor-critic, the thesis's algorithm (sections 2.4.3, 4.2).
    A2c,
    /// Proximal policy optimisation (clipped objective, GAE).
    Ppo,
    /// Deep Q-network with replay and a target network.
    Dqn,
}

impl Algorithm {
    pub fn name(self) -> &'static str {
        match self {
            Algorithm::A2c => "a2c",
            Algorithm::Ppo => "ppo",
            Algorithm::Dqn => "dqn",
        }
    }
}

impl std::str::FromStr for Algorithm {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "a2c" => Ok(Algorithm::A2c),
            "ppo" => Ok(Algorithm::Ppo),
            "dqn" => Ok(Algorithm::Dqn),
            _ => Err(format!("algorithm: expected a2c, ppo or dqn, got `{s}`")),
        }
    }
}

impl std::fmt::Display for Algorithm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The memory of a recurrent agent (`--recurrent gru:64`): a GRU of that many units between
/// the encoder and the heads of A2C and PPO ([`super::recurrent_core`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Recurrent {
    Gru { units: usize },
}

impl Recurrent {
    pub fn units(self) -> usize {
        match self {
            Recurrent::Gru { units } => units,
        }
    }
}

impl std::str::FromStr for Recurrent {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let units = s
            .strip_prefix("gru:")
            .and_then(|u| u.parse::<usize>().ok())
            .filter(|u| (1..=MAX_WIDTH).contains(u));
        match units {
            Some(units) => Ok(Recurrent::Gru { units }),
            None => Err(format!(
                "recurrent core: expected `gru:UNITS` with 1 to {MAX_WIDTH} units (e.g. `gru:64`), got `{s}`"
            )),
        }
    }
}

impl std::fmt::Display for Recurrent {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Recurrent::Gru { units } => write!(f, "gru:{units}"),
        }
    }
}

/// Every hyper-parameter of a run, checked ([`TrainConfigDraft`] is what is checked).
pub type TrainConfig = Checked<TrainConfigDraft>;

/// Every hyper-parameter of a run, as given. Each algorithm has its own defaults
/// ([`TrainConfigDraft::defaults`]); fields an algorithm does not use are ignored by it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfigDraft {
    pub algorithm: Algorithm,
    /// Parallel environments.
    pub envs: usize,
    /// Hidden layer widths of every network (the thesis: one layer of 32); a recurrent
    /// agent's encoder.
    pub hidden: Vec<usize>,
    /// A recurrent core between the encoder and the heads (A2C and PPO); none by default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recurrent: Option<Recurrent>,
    pub gamma: f32,
    /// Rewards are multiplied by this before learning (metrics keep the raw ones). The
    /// thesis's ±50 and per-step penalties give value errors in the thousands, whose
    /// gradients swamp the actor's under one global clipping norm; 0.02 maps ±50 to ±1.
    pub reward_scale: f32,
    /// Adam's step size, annealed (A2C and PPO) linearly to `learning_rate_end` over the first
    /// `lr_decay_steps` env steps (0: constant), as CleanRL's `--anneal-lr` does over a run.
    pub learning_rate: f64,
    #[serde(default)]
    pub learning_rate_end: Option<f64>,
    #[serde(default)]
    pub lr_decay_steps: u64,
    /// Steps per environment between updates (A2C's n of n-step returns).
    pub rollout_steps: usize,
    /// GAE λ (1.0 gives A2C's plain n-step returns).
    pub gae_lambda: f32,
    /// PPO: passes over each rollout and minibatches per pass.
    pub epochs: usize,
    pub minibatches: usize,
    /// PPO: ratio clip ε.
    pub clip: f32,
    /// Entropy bonus of A2C and PPO, annealed linearly to `entropy_coef_end` over the first
    /// `entropy_decay_steps` env steps (0: constant). Absolute steps, like ε, so a resumed
    /// run follows the same schedule.
    pub entropy_coef: f32,
    #[serde(default = "default_entropy_coef_end")]
    pub entropy_coef_end: f32,
    #[serde(default)]
    pub entropy_decay_steps: u64,
    pub value_coef: f32,
    pub max_grad_norm: f32,
    /// DQN: replay capacity, batch, steps before learning, gradient steps per env step
    /// batch, target sync period (env steps), ε from start to end over `epsilon_decay_steps`
    /// env steps (absolute, so a resumed run follows the same schedule).
    pub replay_size: usize,
    pub batch_size: usize,
    pub learning_starts: u64,
    pub gradient_steps: usize,
    pub target_update: u64,
    pub epsilon_start: f32,
    pub epsilon_end: f32,
    pub epsilon_decay_steps: u64,
    /// Worker threads, and the blocks each rollout's envs and each minibatch are cut into
    /// (one per thread, its gradients summed in block order). A seeded run is bit-identical
    /// for a given count; runs written before threads existed were trained on one.
    #[serde(default = "one_thread")]
    pub threads: usize,
    /// Updates between checkpoints.
    pub checkpoint_every: u64,
    /// Recent episodes the logged success factor and returns average over.
    pub stats_window: usize,
}

/// Bounds on what sizes a run's allocations and loops (README, "Limits"): environments,
/// network layers and widths, samples per rollout (envs × steps), epochs and DQN gradient
/// steps per update, replay capacity, the statistics window.
pub const MAX_ENVS: u64 = 4096;
pub const MAX_LAYERS: usize = 16;
pub const MAX_WIDTH: usize = 4096;
pub const MAX_ROLLOUT_SAMPLES: u64 = 1 << 22;
pub const MAX_PASSES: u64 = 1000;
pub use crate::workers::MAX_THREADS;
pub const MAX_REPLAY: u64 = 10_000_000;
pub const MAX_STATS_WINDOW: u64 = 1_000_000;

fn one_thread() -> usize {
    1
}

fn default_entropy_coef_end() -> f32 {
    0.01
}

impl TrainConfigDraft {
    /// The checked config, or the error naming the field at fault.
    pub fn build(self) -> Result<TrainConfig, ConfigError> {
        Checked::new(self)
    }

    /// The entropy coefficient after `env_steps` steps of training.
    pub fn entropy_coef_at(&self, env_steps: u64) -> f32 {
        if self.entropy_decay_steps == 0 {
            return self.entropy_coef;
        }
        let progress = (env_steps as f64 / self.entropy_decay_steps as f64).min(1.0) as f32;
        self.entropy_coef + (self.entropy_coef_end - self.entropy_coef) * progress
    }

    /// The learning rate after `env_steps` steps of training.
    pub fn learning_rate_at(&self, env_steps: u64) -> f64 {
        match self.learning_rate_end {
            Some(end) if self.lr_decay_steps > 0 => {
                let progress = (env_steps as f64 / self.lr_decay_steps as f64).min(1.0);
                self.learning_rate + (end - self.learning_rate) * progress
            }
            _ => self.learning_rate,
        }
    }

    /// Defaults of each algorithm. PPO's follow CleanRL's `ppo.py` with a larger batch
    /// (64 envs × 64 steps) that suits candle's per-op cost; A2C's follow the thesis (small
    /// batches, one update per batch) and SB3; DQN's follow CleanRL's `dqn.py`.
    pub fn defaults(algorithm: Algorithm) -> TrainConfigDraft {
        TrainConfigDraft::defaults_for(algorithm, Actions::Discrete)
    }

    /// The defaults of `algorithm` for `actions`. Continuous ones get no entropy bonus, as
    /// in CleanRL's `ppo_continuous_action`: a Gaussian's entropy grows without bound while
    /// the env clips its draws to [−1, 1], so a bonus only widens it (at 0.01 its σ reached
    /// 12 in 20 M steps of PPO on the quadrotor, BENCHMARKS.md).
    pub fn defaults_for(algorithm: Algorithm, actions: Actions) -> TrainConfigDraft {
        let entropy_coef = match actions {
            Actions::Discrete => 0.01,
            Actions::Continuous => 0.0,
        };
        let base = TrainConfigDraft {
            algorithm,
            envs: 64,
            hidden: vec![32],
            recurrent: None,
            gamma: 0.99,
            reward_scale: 0.02,
            learning_rate: 2.5e-4,
            learning_rate_end: None,
            lr_decay_steps: 0,
            rollout_steps: 64,
            gae_lambda: 0.95,
            epochs: 4,
            minibatches: 4,
            clip: 0.2,
            entropy_coef,
            entropy_coef_end: entropy_coef,
            entropy_decay_steps: 0,
            value_coef: 0.5,
            max_grad_norm: 0.5,
            replay_size: 100_000,
            batch_size: 256,
            learning_starts: 10_000,
            gradient_steps: 1,
            target_update: 10_000,
            epsilon_start: 1.0,
            epsilon_end: 0.05,
            epsilon_decay_steps: 1_000_000,
            threads: crate::workers::available_cores().min(MAX_THREADS),
            checkpoint_every: 50,
            stats_window: 200,
        };
        match algorithm {
            Algorithm::Ppo => TrainConfigDraft {
                learning_rate: 1e-3,
                // Careful flight pays off only over long horizons: the thesis reward charges
                // a detour at once (0.8 per px flown away) and pays the +50 at the end. At
                // 0.99 agents crash about twice as often as at 0.999 (BENCHMARKS.md).
                gamma: 0.999,
                ..base
            },
            Algorithm::A2c => TrainConfigDraft {
                envs: 32,
                rollout_steps: 8,
                learning_rate: 7e-4,
                gae_lambda: 1.0,
                epochs: 1,
                minibatches: 1,
                checkpoint_every: 500,
                ..base
            },
            Algorithm::Dqn => TrainConfigDraft {
                envs: 16,
                rollout_steps: 64,
                learning_rate: 2.5e-4,
                ..base
            },
        }
    }
}

impl TrainConfig {
    /// The defaults of `algorithm`, checked.
    pub fn defaults(algorithm: Algorithm) -> TrainConfig {
        Checked(TrainConfigDraft::defaults(algorithm))
    }

    /// This config with the learning rate and the entropy coefficient their schedules
    /// give after `env_steps` steps (values between the schedule's checked ends).
    pub fn scheduled(&self, env_steps: u64) -> TrainConfig {
        Checked(TrainConfigDraft {
            learning_rate: self.learning_rate_at(env_steps),
            entropy_coef: self.entropy_coef_at(env_steps),
            ..self.to_draft()
        })
    }
}

impl Check for TrainConfigDraft {
    /// Checks the values an algorithm relies on; the error names the field (`train.envs`,
    /// as in a run's `config.json`).
    fn check(&self) -> Result<(), ConfigError> {
        let non_negative = |field, v: f64| {
            ConfigError::check(v >= 0.0 && v.is_finite(), field, || {
                format!("must be a non-negative number, got {v}")
            })
        };
        ConfigError::count("train.envs", self.envs as u64, MAX_ENVS)?;
        ConfigError::check(
            (1..=MAX_LAYERS).contains(&self.hidden.len())
                && self.hidden.iter().all(|w| (1..=MAX_WIDTH).contains(w)),
            "train.hidden",
            || {
                format!(
                    "needs 1 to {MAX_LAYERS} layers, each 1 to {MAX_WIDTH} wide, got {:?}",
                    self.hidden
                )
            },
        )?;
        if let Some(core) = self.recurrent {
            ConfigError::check(self.algorithm != Algorithm::Dqn, "train.recurrent", || {
                "DQN learns from single transitions drawn from its replay buffer, which carry no \
                 hidden state: use --algorithm ppo or a2c with --recurrent"
                    .to_owned()
            })?;
            ConfigError::count("train.recurrent", core.units() as u64, MAX_WIDTH as u64)?;
            // Minibatches split envs, never time steps.
            ConfigError::check(self.minibatches <= self.envs, "train.minibatches", || {
                format!(
                    "a recurrent agent's minibatches split the {} envs, so there can be at most {} of them",
                    self.envs, self.envs
                )
            })?;
        }
        ConfigError::check(self.gamma > 0.0 && self.gamma <= 1.0, "train.gamma", || {
            format!("must be in (0, 1], got {}", self.gamma)
        })?;
        ConfigError::positive("train.reward_scale", f64::from(self.reward_scale))?;
        ConfigError::positive("train.learning_rate", self.learning_rate)?;
        if let Some(end) = self.learning_rate_end {
            non_negative("train.learning_rate_end", end)?;
        }
        ConfigError::count(
            "train.rollout_steps",
            self.rollout_steps as u64,
            MAX_ROLLOUT_SAMPLES / self.envs as u64,
        )?;
        ConfigError::fraction("train.gae_lambda", f64::from(self.gae_lambda))?;
        ConfigError::count("train.epochs", self.epochs as u64, MAX_PASSES)?;
        ConfigError::count("train.threads", self.threads as u64, MAX_THREADS as u64)?;
        ConfigError::at_least_one("train.minibatches", self.minibatches as u64)?;
        ConfigError::check(
            self.minibatches <= self.envs * self.rollout_steps,
            "train.minibatches",
            || "more minibatches than samples in a rollout".to_owned(),
        )?;
        ConfigError::check(
            self.algorithm != Algorithm::Dqn
                || (self.batch_size > 0 && self.replay_size >= self.batch_size),
            "train.replay_size",
            || "must hold at least one batch".to_owned(),
        )?;
        ConfigError::count("train.replay_size", self.replay_size as u64, MAX_REPLAY)?;
        ConfigError::count(
            "train.gradient_steps",
            self.gradient_steps as u64,
            MAX_PASSES,
        )?;
        non_negative("train.entropy_coef", f64::from(self.entropy_coef))?;
        non_negative("train.entropy_coef_end", f64::from(self.entropy_coef_end))?;
        ConfigError::at_least_one("train.checkpoint_every", self.checkpoint_every)?;
        ConfigError::count(
            "train.stats_window",
            self.stats_window as u64,
            MAX_STATS_WINDOW,
        )
    }
}

impl TrainConfigDraft {
    /// Widths of a network's head: the whole MLP from `inputs`, or for a recurrent agent
    /// one linear layer from the core's hidden state.
    pub fn head_widths(&self, inputs: usize, outputs: usize) -> Vec<usize> {
        match self.recurrent {
            None => self.widths(inputs, outputs),
            Some(recurrent) => vec![recurrent.units(), outputs],
        }
    }

    /// Input, hidden and output widths of a network for this run.
    pub fn widths(&self, inputs: usize, outputs: usize) -> Vec<usize> {
        std::iter::once(inputs)
            .chain(self.hidden.iter().copied())
            .chain(std::iter::once(outputs))
            .collect()
    }
}

/// What `config.json` records about a run: enough to rebuild it and to refuse a policy in
/// an environment whose observations differ from the ones it was trained on.
/// Made by [`RunConfig::new`] or read from a run's file
/// ([`super::checkpoint::read_config`], which checks that the recorded sizes are the
/// simulation's), so the sizes always agree with `sim`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunConfig {
    quadseek_version: String,
    seed: u64,
    /// Where the run's levels come from.
    env: LevelSource,
    sim: SimConfig,
    train: TrainConfig,
    observation_layout: ObservationLayout,
    observation_size: usize,
    action_count: usize,
    /// The greedy evaluation `quadseek train` flies after training (`--eval-episodes`),
    /// kept so that `--resume` flies the same one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    eval_episodes: Option<u32>,
}

impl RunConfig {
    /// A run of `train` on `sim`, whose shaping discount becomes the agent's `gamma`.
    pub fn new(
        seed: u64,
        env: LevelSource,
        sim: SimConfig,
        train: TrainConfig,
    ) -> Result<RunConfig, ConfigError> {
        let sim = sim.edited(|d| d.rules.shaping_discount = train.gamma)?;
        if train.algorithm == Algorithm::Dqn && sim.rules().actions == Actions::Continuous {
            return Err(dqn_is_discrete());
        }
        Ok(RunConfig {
            quadseek_version: env!("CARGO_PKG_VERSION").to_owned(),
            seed,
            env,
            observation_layout: sim.observation_layout(),
            observation_size: sim.observation_size(),
            action_count: sim.action_width(),
            sim,
            train,
            eval_episodes: None,
        })
    }

    /// This run trained by `train` instead (the shaping discount follows its `gamma`).
    pub fn with_train(self, train: TrainConfig) -> Result<RunConfig, ConfigError> {
        let eval_episodes = self.eval_episodes;
        Ok(RunConfig::new(self.seed, self.env, self.sim, train)?.with_eval_episodes(eval_episodes))
    }

    /// This run on the levels of `env` instead.
    pub fn with_env(self, env: LevelSource) -> RunConfig {
        RunConfig { env, ..self }
    }

    /// This run with `quadseek train`'s closing evaluation of `episodes` per level.
    pub fn with_eval_episodes(self, episodes: Option<u32>) -> RunConfig {
        RunConfig {
            eval_episodes: episodes,
            ..self
        }
    }

    /// The version of quadseek that wrote the run.
    pub fn quadseek_version(&self) -> &str {
        &self.quadseek_version
    }

    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Where the run's levels come from.
    pub fn env(&self) -> &LevelSource {
        &self.env
    }

    pub fn sim(&self) -> &SimConfig {
        &self.sim
    }

    pub fn train(&self) -> &TrainConfig {
        &self.train
    }

    pub fn observation_layout(&self) -> ObservationLayout {
        self.observation_layout
    }

    pub fn observation_size(&self) -> usize {
        self.observation_size
    }

    /// How many outputs the acting network has: one per discrete action, or the
    /// continuous set-points' dims ([`SimConfig::action_width`]).
    pub fn action_count(&self) -> usize {
        self.action_count
    }

    /// The greedy evaluation `quadseek train` flies after training, if it was given.
    pub fn eval_episodes(&self) -> Option<u32> {
        self.eval_episodes
    }
}

/// Why DQN cannot train continuous actions, and what to do instead.
pub fn dqn_is_discrete() -> ConfigError {
    ConfigError::new(
        "train.algorithm",
        "DQN picks among discrete actions and cannot learn continuous set-points; train \
         `--algo ppo` or `--algo a2c` with `--actions continuous`, or DQN with `--actions discrete`",
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_entropy_bonus_anneals_linearly_then_holds() {
        let mut t = TrainConfigDraft::defaults(Algorithm::Ppo);
        assert_eq!(
            t.entropy_coef_at(123_456_789),
            t.entropy_coef,
            "constant by default"
        );
        t.entropy_coef = 0.01;
        t.entropy_coef_end = 0.002;
        t.entropy_decay_steps = 1000;
        assert_eq!(t.entropy_coef_at(0), 0.01);
        assert!((t.entropy_coef_at(500) - 0.006).abs() < 1e-7);
        assert!((t.entropy_coef_at(1000) - 0.002).abs() < 1e-7);
        assert_eq!(t.entropy_coef_at(5000), t.entropy_coef_at(1000));
        t.entropy_coef_end = -1.0;
        assert_eq!(t.build().unwrap_err().field, "train.entropy_coef_end");
    }

    #[test]
    fn the_learning_rate_anneals_when_asked() {
        let mut t = TrainConfigDraft::defaults(Algorithm::Ppo);
        assert_eq!(t.learning_rate_at(10_000_000), 1e-3);
        t.learning_rate_end = Some(0.0);
        t.lr_decay_steps = 100;
        assert!((t.learning_rate_at(25) - 7.5e-4).abs() < 1e-12);
        assert_eq!(t.learning_rate_at(1000), 0.0);
    }

    #[test]
    fn configs_written_before_the_schedule_still_load() {
        let mut json = serde_json::to_value(TrainConfig::defaults(Algorithm::A2c)).unwrap();
        let map = json.as_object_mut().unwrap();
        for key in [
            "entropy_coef_end",
            "entropy_decay_steps",
            "learning_rate_end",
            "lr_decay_steps",
        ] {
            map.remove(key);
        }
        let t: TrainConfig = serde_json::from_value(json).unwrap();
        assert_eq!(t.entropy_coef_at(10_000_000), t.entropy_coef);
    }
}
