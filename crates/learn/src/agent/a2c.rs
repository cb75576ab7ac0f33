//! A2C, the thesis's algorithm (sections 2.4.3 and 4.2; Mnih et al. 2016): each update
//! collects a short rollout from every env ([`super::on_policy`]) and takes one full-batch
//! gradient step on the policy gradient with n-step returns (GAE with λ = 1 by default), a
//! value loss and an entropy bonus, its envs cut into one part per worker.

use crate::error::Result;
use candle_core::{Device, Tensor};

use super::config::TrainConfig;
use super::learner::Losses;
use super::on_policy::{ActorCritic, Batch, RolloutUpdate};
use super::rollout::Rollout;
use crate::workers::{Workers, split_blocks};
use quadseek_sim::SimRng;

pub struct A2c;

impl RolloutUpdate for A2c {
    fn learn(
        &self,
        net: &mut ActorCritic,
        rollout: &Rollout,
        train: &TrainConfig,
        _: &mut SimRng,
        workers: &Workers,
    ) -> Result<Losses> {
        let envs: Vec<usize> = (0..rollout.envs).collect();
        let parts = split_blocks(&envs, workers.threads());
        let loss_of =
            |net: &ActorCritic, part: &[usize]| A2c::loss(net, &Batch::envs(rollout, part)?, train);
        net.step_on_parts(workers, parts, loss_of, train.max_grad_norm)
    }
}

impl A2c {
    /// −mean(log π(a|s) · advantage) + c_v/2 · value loss − c_e · entropy on `batch`.
    fn loss(net: &ActorCritic, batch: &Batch, train: &TrainConfig) -> Result<(Tensor, Losses)> {
        let eval = net.evaluate(batch)?;
        let m = batch.advantages.len();
        let advantages = Tensor::from_slice(&batch.advantages, m, &Device::Cpu)?;
        let policy_loss = (&eval.log_probs * advantages)?.mean_all()?.neg()?;
        Ok(ActorCritic::total_loss(&policy_loss, &eval, train)?)
    }
}
