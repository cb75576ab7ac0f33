//! The [`Learner`] of A2C and PPO: each update collects a rollout with the actor-critic
//! ([`super::collect`]), learns from it with the algorithm's [`RolloutUpdate`], and goes on
//! where the rollout ended.

use std::collections::HashMap;

use candle_core::{Device, Tensor};

use super::collect::Collector;
use super::config::TrainConfig;
use super::experience::Experience;
use super::learner::{ActingNet, Learner, LearnerState, Losses};
use super::on_policy::{ActorCritic, RolloutUpdate};
use super::rollout::Rollout;
use super::tensors::{check_shape, named};
use crate::error::Result;
use quadseek_sim::{Actions, SimRng};

/// Name of the checkpoint tensor holding a recurrent agent's in-flight hidden states.
const HIDDEN_TENSOR: &str = "memory.hidden";

/// An on-policy learner: the actor-critic, its rollout, and the algorithm's update.
pub struct OnPolicy<U> {
    pub net: ActorCritic,
    pub rollout: Rollout,
    collector: Collector,
    /// A recurrent agent's hidden state per env, before the env's current observation
    /// (empty for a feedforward agent).
    hidden: Vec<f32>,
    update: U,
}

impl<U: RolloutUpdate> OnPolicy<U> {
    /// The learner of `kind` actions, `width` actor outputs, on `envs` envs.
    pub fn new(
        update: U,
        train: &TrainConfig,
        obs: usize,
        (kind, width): (Actions, usize),
        envs: usize,
        rng: &mut SimRng,
    ) -> Result<OnPolicy<U>> {
        let units = train.recurrent.map_or(0, |r| r.units());
        let rollout = Rollout::new(train.rollout_steps, envs, obs).with_memory(units);
        let rollout = match kind {
            Actions::Discrete => rollout,
            Actions::Continuous => rollout.with_set_points(width),
        };
        Ok(OnPolicy {
            net: ActorCritic::new(train, obs, kind, width, rng)?,
            collector: Collector::new(&rollout, train.threads),
            rollout,
            hidden: vec![0.0; envs * units],
            update,
        })
    }
}

impl<U: RolloutUpdate> Learner for OnPolicy<U> {
    fn update(&mut self, exp: &mut Experience, train: &TrainConfig, learn: bool) -> Result<Losses> {
        self.collector
            .collect(&self.net, &mut self.rollout, exp, train, &mut self.hidden)?;
        let losses = if learn {
            self.net.adam.set_learning_rate(train.learning_rate);
            let (rollout, rng) = (&self.rollout, &mut exp.update_rng);
            self.update
                .learn(&mut self.net, rollout, train, rng, &exp.workers)?
        } else {
            Losses::default()
        };
        if losses.non_finite {
            self.hidden.copy_from_slice(&self.rollout.initial_hidden);
        } else {
            // The next rollout starts where this one ended.
            exp.current
                .copy_from_slice(self.rollout.obs_at(self.rollout.steps));
            exp.env_steps += (self.rollout.steps * self.rollout.envs) as u64;
        }
        Ok(losses)
    }

    fn acting_net(&self) -> ActingNet<'_> {
        self.net.acting_net()
    }

    fn reset_memory(&mut self) {
        self.hidden.fill(0.0);
    }

    fn last_rollout(&self) -> Option<&Rollout> {
        Some(&self.rollout)
    }

    fn save(&self) -> Result<(Vec<(String, Tensor)>, LearnerState)> {
        let mut tensors = self.net.tensors()?;
        if !self.hidden.is_empty() {
            let hidden = Tensor::from_slice(&self.hidden, self.hidden.len(), &Device::Cpu)?;
            tensors.push((HIDDEN_TENSOR.to_owned(), hidden));
        }
        Ok((tensors, LearnerState::default()))
    }

    fn load(&mut self, tensors: &HashMap<String, Tensor>, _: &LearnerState) -> Result<()> {
        self.net.load(tensors)?;
        if !self.hidden.is_empty() {
            let hidden = named(tensors, HIDDEN_TENSOR)?;
            check_shape(HIDDEN_TENSOR, hidden, &[self.hidden.len()])?;
            self.hidden = hidden.to_vec1::<f32>()?;
        }
        Ok(())
    }
}
