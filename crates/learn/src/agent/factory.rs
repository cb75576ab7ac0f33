//! Builds the learner of a run's algorithm. It stands apart from [`super::learner`] so that
//! the algorithms, which implement that trait, are not imported back by it.

use crate::error::Result;

use super::a2c::A2c;
use super::config::{Algorithm, TrainConfig, dqn_is_discrete};
use super::dqn::Dqn;
use super::learner::Learner;
use super::on_policy_learner::OnPolicy;
use super::ppo::Ppo;
use quadseek_sim::{Actions, SimRng};

/// A fresh learner of `train.algorithm` for `kind` actions of `width` outputs (the
/// action count or the set-points' dims), its weights drawn from `rng`.
pub fn new_learner(
    train: &TrainConfig,
    observation_size: usize,
    (kind, width): (Actions, usize),
    envs: usize,
    rng: &mut SimRng,
) -> Result<Box<dyn Learner>> {
    let o = observation_size;
    Ok(match (train.algorithm, kind) {
        (Algorithm::A2c, _) => Box::new(OnPolicy::new(A2c, train, o, (kind, width), envs, rng)?),
        (Algorithm::Ppo, _) => Box::new(OnPolicy::new(Ppo, train, o, (kind, width), envs, rng)?),
        (Algorithm::Dqn, Actions::Discrete) => Box::new(Dqn::new(train, o, width, rng)?),
        (Algorithm::Dqn, Actions::Continuous) => return Err(dqn_is_discrete().into()),
    })
}
