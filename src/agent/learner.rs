//! What every algorithm is to the [`Trainer`](super::Trainer): something that acts in the
//! environments for one batch, learns from it, and saves and restores itself. The budget,
//! the metrics and the checkpoint files stay with the trainer.

use std::collections::HashMap;

use anyhow::Result;
use candle_core::Tensor;
use serde::{Deserialize, Serialize};

use super::a2c::A2c;
use super::config::{Algorithm, TrainConfig};
use super::dqn::Dqn;
use super::experience::Experience;
use super::mlp::Mlp;
use super::on_policy::OnPolicy;
use super::ppo::Ppo;
use super::rollout::Rollout;
use crate::sim::SimRng;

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
    fn acting_net(&self) -> &Mlp;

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

/// A fresh learner of `train.algorithm`, its weights drawn from `rng`.
pub fn new_learner(
    train: &TrainConfig,
    observation_size: usize,
    action_count: usize,
    envs: usize,
    rng: &mut SimRng,
) -> Result<Box<dyn Learner>> {
    let (o, a) = (observation_size, action_count);
    Ok(match train.algorithm {
        Algorithm::A2c => Box::new(OnPolicy::new(A2c, train, o, a, envs, rng)?),
        Algorithm::Ppo => Box::new(OnPolicy::new(Ppo, train, o, a, envs, rng)?),
        Algorithm::Dqn => Box::new(Dqn::new(train, o, a, rng)?),
    })
}
