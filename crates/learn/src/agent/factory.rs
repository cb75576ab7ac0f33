//! Builds the learner of a run's algorithm. It stands apart from [`super::learner`] so that
//! the algorithms, which implement that trait, are not imported back by it.

use crate::error::Result;

use super::a2c::A2c;
use super::config::{Algorithm, TrainConfig};
use super::dqn::Dqn;
use super::learner::Learner;
use super::on_policy::OnPolicy;
use super::ppo::Ppo;
use quadseek_sim::SimRng;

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
