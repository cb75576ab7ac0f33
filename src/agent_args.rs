//! The agent's hyperparameters, shared by `train` and `ued` so that a curriculum's
//! protagonist can be tuned exactly like a plain training run.

use clap::Args;

use quadseek_learn::agent::{Recurrent, TrainConfigDraft};
use quadseek_learn::workers::or_every_core;

/// Flags left out keep the algorithm's defaults (`TrainConfig::defaults`).
#[derive(Args, Debug)]
pub struct AgentArgs {
    /// Parallel environments (default: the algorithm's).
    #[arg(long)]
    pub envs: Option<usize>,
    /// Hidden layer widths, comma-separated (default 32, the thesis's).
    #[arg(long, value_delimiter = ',')]
    pub hidden: Option<Vec<usize>>,
    /// A recurrent core between the encoder (the hidden layers) and the heads, e.g.
    /// `gru:64`, for A2C and PPO (default: none, a feedforward MLP).
    #[arg(long, value_name = "gru:UNITS")]
    pub recurrent: Option<Recurrent>,
    /// Learning rate (default: the algorithm's).
    #[arg(long)]
    pub lr: Option<f64>,
    /// Anneal the learning rate linearly to this value…
    #[arg(long, requires = "lr_decay_steps")]
    pub lr_end: Option<f64>,
    /// …over this many env steps.
    #[arg(long)]
    pub lr_decay_steps: Option<u64>,
    /// Discount factor (default: the algorithm's, 0.999 for PPO and 0.99 for A2C and DQN).
    #[arg(long)]
    pub gamma: Option<f32>,
    /// Entropy bonus coefficient of A2C and PPO (default: the algorithm's).
    #[arg(long)]
    pub entropy_coef: Option<f32>,
    /// Anneal the entropy bonus linearly to this value…
    #[arg(long, requires = "entropy_decay_steps")]
    pub entropy_coef_end: Option<f32>,
    /// …over this many env steps.
    #[arg(long)]
    pub entropy_decay_steps: Option<u64>,
    /// Steps per environment between updates (default: the algorithm's).
    #[arg(long)]
    pub rollout_steps: Option<usize>,
    /// PPO: passes over each rollout (default 4).
    #[arg(long)]
    pub epochs: Option<usize>,
    /// PPO: minibatches per pass (default 4).
    #[arg(long)]
    pub minibatches: Option<usize>,
    /// Worker threads that step the envs and compute the gradients (default, or 0: one per
    /// core). A seeded run is bit-identical for a given count; `--threads 1` gives what a
    /// single thread always gave.
    #[arg(long)]
    pub threads: Option<usize>,
}

impl AgentArgs {
    /// Writes the flags given over `train`.
    pub fn apply(&self, train: &mut TrainConfigDraft) {
        set(&mut train.envs, self.envs);
        set(&mut train.hidden, self.hidden.clone());
        if self.recurrent.is_some() {
            train.recurrent = self.recurrent;
        }
        set(&mut train.learning_rate, self.lr);
        if self.lr_end.is_some() {
            train.learning_rate_end = self.lr_end;
        }
        set(&mut train.lr_decay_steps, self.lr_decay_steps);
        set(&mut train.gamma, self.gamma);
        set(&mut train.entropy_coef, self.entropy_coef);
        set(&mut train.entropy_coef_end, self.entropy_coef_end);
        set(&mut train.entropy_decay_steps, self.entropy_decay_steps);
        set(&mut train.rollout_steps, self.rollout_steps);
        set(&mut train.epochs, self.epochs);
        set(&mut train.minibatches, self.minibatches);
        set(&mut train.threads, self.threads.map(or_every_core));
    }
}

/// Overwrites `field` with `value` when the flag was given.
pub fn set<T>(field: &mut T, value: Option<T>) {
    if let Some(v) = value {
        *field = v;
    }
}
