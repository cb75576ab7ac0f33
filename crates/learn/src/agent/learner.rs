//! What every algorithm is to the [`Trainer`](super::Trainer): something that acts in the
//! environments for one batch, learns from it, and saves and restores itself. The budget,
//! the metrics and the checkpoint files stay with the trainer.

use std::collections::HashMap;

use crate::error::Result;
use candle_core::{Tensor, Var};
use serde::{Deserialize, Serialize};

use super::config::TrainConfig;
use super::experience::Experience;
use super::mlp::Mlp;
use super::policy::{NetworkPolicy, OutputKind};
use super::policy_head::log_std_name;
use super::recurrent_core::RecurrentCore;
use super::rollout::Rollout;

/// Mean losses of one update.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Losses {
    pub policy: f32,
    pub value: f32,
    pub entropy: f32,
    /// Any loss came out NaN or infinite; the update was not applied.
    pub non_finite: bool,
}

/// What of a learner is not a tensor, stored in the checkpoint's JSON state (the names
/// are those of the checkpoints written before learners had their own files).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LearnerState {
    pub replay_len: usize,
    pub replay_cursor: usize,
}

pub trait Learner {
    /// Acts in `exp` for one batch and, with `learn`, learns from it. `train` carries this
    /// update's scheduled learning rate and entropy coefficient. The env steps are counted
    /// in `exp` unless the update diverged (`non_finite`).
    fn update(&mut self, exp: &mut Experience, train: &TrainConfig, learn: bool) -> Result<Losses>;

    /// The network that picks the actions, saved as `policy.safetensors`.
    fn acting_net(&self) -> ActingNet<'_>;

    /// Forgets what a recurrent agent remembers (its envs start fresh episodes).
    fn reset_memory(&mut self) {}

    /// The rollout of the last update (A2C and PPO), which curricula score levels from.
    fn last_rollout(&self) -> Option<&Rollout> {
        None
    }

    /// Every tensor the learner needs to continue (networks, optimiser, buffers), and the
    /// rest of its state.
    fn save(&self) -> Result<(Vec<(String, Tensor)>, LearnerState)>;

    /// Restores what [`Learner::save`] wrote.
    fn load(&mut self, tensors: &HashMap<String, Tensor>, state: &LearnerState) -> Result<()>;
}

/// The network that acts: a recurrent agent's core, if any, and the head (or whole MLP)
/// that turns its features into action logits, values or set-point means.
pub struct ActingNet<'a> {
    pub core: Option<&'a RecurrentCore>,
    pub head: &'a Mlp,
    pub kind: OutputKind,
    /// A Gaussian policy's log-std (`actor.log_std`).
    pub log_std: Option<&'a Var>,
}

impl ActingNet<'_> {
    /// The tensors of `policy.safetensors`: the core's (`encoder.*`, `gru.*`) and the
    /// head's under `prefix` (`actor` or `q`), with a Gaussian's `actor.log_std`.
    pub fn named_tensors(&self, prefix: &str) -> Vec<(String, Tensor)> {
        let mut tensors = self.head.named_tensors(prefix);
        tensors.extend(self.core.iter().flat_map(|core| core.named_tensors()));
        tensors.extend(
            self.log_std
                .map(|v| (log_std_name(prefix), v.as_tensor().clone())),
        );
        tensors
    }

    /// A plain copy to act with, one observation at a time.
    pub fn policy(&self, seed: u64) -> candle_core::Result<NetworkPolicy> {
        let core = self.core.map(RecurrentCore::weights).transpose()?;
        let log_std = match self.log_std {
            Some(v) => v.as_tensor().flatten_all()?.to_vec1::<f32>()?,
            None => Vec::new(),
        };
        Ok(NetworkPolicy::new(self.head.weights()?, core, self.kind, seed).with_log_std(log_std))
    }
}
