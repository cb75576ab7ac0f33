//! A2C and PPO: rollouts of `T` steps from `B` environments, GAE advantages, and the two
//! updates (one full-batch gradient step for A2C; clipped epochs of minibatches for PPO).
//! In the spirit of CleanRL's single-file loops, everything an update does is here.

use candle_core::{D, Device, Tensor};
use rand::RngExt;

use super::adam::Adam;
use super::config::{Algorithm, TrainConfig};
use super::mlp::Mlp;
use crate::sim::SimRng;

/// One rollout, laid out time-major: row `t * envs + i` is env `i` at step `t`.
#[derive(Debug, Clone)]
pub struct Rollout {
    pub steps: usize,
    pub envs: usize,
    pub obs_size: usize,
    /// `steps + 1` rows of observations: the last is where the next rollout starts.
    pub obs: Vec<f32>,
    pub actions: Vec<u32>,
    /// Log-probability of each action under the policy that chose it.
    pub log_probs: Vec<f32>,
    /// Critic values of `obs`, `steps + 1` rows.
    pub values: Vec<f32>,
    /// Rewards, with γ·V(final observation) already added on truncated steps.
    pub rewards: Vec<f32>,
    /// Whether the episode ended at this step (terminated or truncated).
    pub dones: Vec<bool>,
    pub advantages: Vec<f32>,
    pub returns: Vec<f32>,
}

impl Rollout {
    pub fn new(steps: usize, envs: usize, obs_size: usize) -> Rollout {
        let n = steps * envs;
        Rollout {
            steps,
            envs,
            obs_size,
            obs: vec![0.0; (steps + 1) * envs * obs_size],
            actions: vec![0; n],
            log_probs: vec![0.0; n],
            values: vec![0.0; (steps + 1) * envs],
            rewards: vec![0.0; n],
            dones: vec![false; n],
            advantages: vec![0.0; n],
            returns: vec![0.0; n],
        }
    }

    /// Observation rows of step `t` (all envs).
    pub fn obs_at(&self, t: usize) -> &[f32] {
        let row = self.envs * self.obs_size;
        &self.obs[t * row..(t + 1) * row]
    }

    /// Moves the last step's observations to the front for the next rollout.
    pub fn carry_over(&mut self) {
        let row = self.envs * self.obs_size;
        self.obs.copy_within(self.steps * row.., 0);
    }

    /// Generalised advantage estimation (Schulman et al. 2016). With λ = 1 this is the
    /// n-step return of A2C, bootstrapped with V of the last observation; `dones` cut the
    /// bootstrap (truncated steps already carry γ·V(final) in their reward).
    pub fn compute_advantages(&mut self, gamma: f32, lambda: f32) {
        let b = self.envs;
        for i in 0..b {
            let mut next_advantage = 0.0;
            for t in (0..self.steps).rev() {
                let k = t * b + i;
                let alive = if self.dones[k] { 0.0 } else { 1.0 };
                let next_value = self.values[(t + 1) * b + i];
                let delta = self.rewards[k] + gamma * next_value * alive - self.values[k];
                next_advantage = delta + gamma * lambda * alive * next_advantage;
                self.advantages[k] = next_advantage;
                self.returns[k] = next_advantage + self.values[k];
            }
        }
    }
}

/// Mean losses of one update.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Losses {
    pub policy: f32,
    pub value: f32,
    pub entropy: f32,
    /// Any loss came out NaN or infinite; the update was not applied.
    pub non_finite: bool,
}

/// Separate actor and critic MLPs trained by one Adam.
#[derive(Debug)]
pub struct ActorCritic {
    pub actor: Mlp,
    pub critic: Mlp,
    pub adam: Adam,
}

impl ActorCritic {
    pub fn new(
        config: &TrainConfig,
        obs: usize,
        actions: usize,
        rng: &mut SimRng,
    ) -> candle_core::Result<ActorCritic> {
        let actor = Mlp::init(&config.widths(obs, actions), 0.01, rng)?;
        let critic = Mlp::init(&config.widths(obs, 1), 1.0, rng)?;
        let vars = actor.vars().into_iter().chain(critic.vars()).collect();
        let adam = Adam::new(vars, config.learning_rate)?;
        Ok(ActorCritic {
            actor,
            critic,
            adam,
        })
    }

    /// The update of `config.algorithm` on a rollout whose advantages are computed.
    pub fn update(
        &mut self,
        r: &Rollout,
        config: &TrainConfig,
        rng: &mut SimRng,
    ) -> candle_core::Result<Losses> {
        let n = r.steps * r.envs;
        let mut order: Vec<usize> = (0..n).collect();
        let (epochs, minibatches) = match config.algorithm {
            Algorithm::Ppo => (config.epochs, config.minibatches),
            _ => (1, 1),
        };
        let size = n / minibatches;
        let mut total = Losses::default();
        let mut count = 0.0;
        for _ in 0..epochs {
            if minibatches > 1 {
                shuffle(&mut order, rng);
            }
            for chunk in order.chunks_exact(size) {
                let losses = self.minibatch(r, chunk, config)?;
                if losses.non_finite {
                    return Ok(losses);
                }
                total.policy += losses.policy;
                total.value += losses.value;
                total.entropy += losses.entropy;
                count += 1.0;
            }
        }
        Ok(Losses {
            policy: total.policy / count,
            value: total.value / count,
            entropy: total.entropy / count,
            non_finite: false,
        })
    }

    /// One gradient step on the rollout rows `rows`.
    fn minibatch(
        &mut self,
        r: &Rollout,
        rows: &[usize],
        config: &TrainConfig,
    ) -> candle_core::Result<Losses> {
        let (loss, losses) = self.loss(r, rows, config)?;
        if losses.non_finite {
            return Ok(losses);
        }
        let grads = loss.backward()?;
        let norm = self.adam.grad_norm(&grads)?;
        if !norm.is_finite() {
            return Ok(Losses {
                non_finite: true,
                ..losses
            });
        }
        let scale = (f64::from(config.max_grad_norm) / (f64::from(norm) + 1e-6)).min(1.0);
        self.adam.step(&grads, scale)?;
        Ok(losses)
    }

    /// The loss of `config.algorithm` on the rollout rows `rows`, as a candle scalar to
    /// differentiate, with its parts as numbers.
    pub fn loss(
        &self,
        r: &Rollout,
        rows: &[usize],
        config: &TrainConfig,
    ) -> candle_core::Result<(Tensor, Losses)> {
        let m = rows.len();
        let o = r.obs_size;
        let mut obs = Vec::with_capacity(m * o);
        let (mut actions, mut old_log_probs, mut advantages, mut returns) = (
            Vec::with_capacity(m),
            Vec::with_capacity(m),
            Vec::with_capacity(m),
            Vec::with_capacity(m),
        );
        for &k in rows {
            obs.extend_from_slice(&r.obs[k * o..(k + 1) * o]);
            actions.push(r.actions[k]);
            old_log_probs.push(r.log_probs[k]);
            advantages.push(r.advantages[k]);
            returns.push(r.returns[k]);
        }
        if config.algorithm == Algorithm::Ppo && m > 1 {
            normalise(&mut advantages);
        }
        let dev = &Device::Cpu;
        let obs = Tensor::from_vec(obs, (m, o), dev)?;
        let actions = Tensor::from_vec(actions, (m, 1), dev)?;
        let advantages = Tensor::from_vec(advantages, m, dev)?;
        let returns = Tensor::from_vec(returns, m, dev)?;

        let log_probs_all = candle_nn::ops::log_softmax(&self.actor.forward(&obs)?, D::Minus1)?;
        let log_probs = log_probs_all.gather(&actions, 1)?.squeeze(1)?;
        let entropy = (log_probs_all.exp()? * &log_probs_all)?
            .sum(1)?
            .neg()?
            .mean_all()?;
        let values = self.critic.forward(&obs)?.squeeze(1)?;
        let value_loss = (values - returns)?.sqr()?.mean_all()?;
        let policy_loss = match config.algorithm {
            Algorithm::Ppo => {
                let old = Tensor::from_vec(old_log_probs, m, dev)?;
                let ratio = (log_probs - old)?.exp()?;
                let clipped = ratio.clamp(1.0 - config.clip, 1.0 + config.clip)?;
                let surrogate = (&ratio * &advantages)?.minimum(&(clipped * &advantages)?)?;
                surrogate.mean_all()?.neg()?
            }
            _ => (log_probs * advantages)?.mean_all()?.neg()?,
        };
        let loss = ((&policy_loss + (&value_loss * f64::from(config.value_coef / 2.0))?)?
            - (&entropy * f64::from(config.entropy_coef))?)?;
        let mut losses = Losses {
            policy: policy_loss.to_scalar::<f32>()?,
            value: value_loss.to_scalar::<f32>()?,
            entropy: entropy.to_scalar::<f32>()?,
            non_finite: false,
        };
        losses.non_finite =
            !(losses.policy.is_finite() && losses.value.is_finite() && losses.entropy.is_finite());
        Ok((loss, losses))
    }
}

/// Fisher-Yates with the run's generator, so minibatches are reproducible.
pub fn shuffle<T>(v: &mut [T], rng: &mut SimRng) {
    for i in (1..v.len()).rev() {
        let j = rng.random_range(0..=i);
        v.swap(i, j);
    }
}

/// Zero mean, unit variance (PPO's per-minibatch advantage normalisation).
fn normalise(v: &mut [f32]) {
    let n = v.len() as f32;
    let mean = v.iter().sum::<f32>() / n;
    let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f32>() / n;
    let std = var.sqrt() + 1e-8;
    for x in v {
        *x = (*x - mean) / std;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gae_with_lambda_one_is_the_n_step_return() {
        let mut r = Rollout::new(3, 1, 1);
        r.rewards = vec![1.0, 1.0, 1.0];
        r.values = vec![0.0, 0.0, 0.0, 10.0];
        r.compute_advantages(0.5, 1.0);
        // 1 + 0.5 + 0.25 + 0.125 × 10
        assert!((r.returns[0] - 3.0).abs() < 1e-6);
        r.dones = vec![false, true, false];
        r.compute_advantages(0.5, 1.0);
        assert!((r.returns[0] - 1.5).abs() < 1e-6, "cut at the episode end");
        assert!(
            (r.returns[2] - 6.0).abs() < 1e-6,
            "bootstrapped from V = 10"
        );
    }

    #[test]
    fn shuffle_is_a_seeded_permutation() {
        let mut a: Vec<u32> = (0..50).collect();
        let mut b = a.clone();
        shuffle(&mut a, &mut crate::sim::rng_from_seed(1));
        shuffle(&mut b, &mut crate::sim::rng_from_seed(1));
        assert_eq!(a, b);
        let mut sorted = a.clone();
        sorted.sort();
        assert_eq!(sorted, (0..50).collect::<Vec<_>>());
        assert_ne!(a, sorted);
    }
}
