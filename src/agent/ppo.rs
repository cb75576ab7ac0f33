//! PPO (Schulman et al. 2017) as in CleanRL's `ppo.py`: each update collects a rollout from
//! every env and computes its GAE advantages ([`super::on_policy`]), then takes `epochs`
//! passes over it in shuffled minibatches, each a gradient step on the clipped surrogate
//! with per-minibatch advantage normalisation, a value loss and an entropy bonus.

use anyhow::Result;
use candle_core::{Device, Tensor};
use rand::RngExt;

use super::config::TrainConfig;
use super::learner::Losses;
use super::on_policy::{ActorCritic, Batch, RolloutUpdate};
use super::rollout::Rollout;
use crate::sim::SimRng;

pub struct Ppo;

impl RolloutUpdate for Ppo {
    /// `epochs` passes of shuffled minibatches over the rollout; the mean losses.
    fn learn(
        &self,
        net: &mut ActorCritic,
        rollout: &Rollout,
        train: &TrainConfig,
        rng: &mut SimRng,
    ) -> Result<Losses> {
        let n = rollout.steps * rollout.envs;
        let mut order: Vec<usize> = (0..n).collect();
        let size = n / train.minibatches;
        let mut total = Losses::default();
        let mut count = 0.0;
        for _ in 0..train.epochs {
            if train.minibatches > 1 {
                shuffle(&mut order, rng);
            }
            for chunk in order.chunks_exact(size) {
                let mut batch = Batch::gather(rollout, chunk)?;
                if chunk.len() > 1 {
                    normalise(&mut batch.advantages);
                }
                let (loss, losses) = Ppo::loss(net, &batch, train)?;
                if losses.non_finite {
                    return Ok(losses);
                }
                let losses = net.step(&loss, losses, train.max_grad_norm)?;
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
}

impl Ppo {
    /// −mean(min(ρ·A, clip(ρ, 1 ± ε)·A)) + c_v/2 · value loss − c_e · entropy on `batch`,
    /// ρ the probability ratio of the new policy to the one that collected the rollout.
    fn loss(net: &ActorCritic, batch: &Batch, train: &TrainConfig) -> Result<(Tensor, Losses)> {
        let eval = net.evaluate(batch)?;
        let m = batch.advantages.len();
        let dev = &Device::Cpu;
        let advantages = Tensor::from_slice(&batch.advantages, m, dev)?;
        let old = Tensor::from_slice(&batch.old_log_probs, m, dev)?;
        let ratio = (&eval.log_probs - old)?.exp()?;
        let clipped = ratio.clamp(1.0 - train.clip, 1.0 + train.clip)?;
        let surrogate = (&ratio * &advantages)?.minimum(&(clipped * &advantages)?)?;
        let policy_loss = surrogate.mean_all()?.neg()?;
        Ok(ActorCritic::total_loss(&policy_loss, &eval, train)?)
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
    use crate::agent::config::Algorithm;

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

    #[test]
    fn the_candle_gradient_matches_finite_differences() {
        let config = TrainConfig {
            minibatches: 1,
            epochs: 1,
            ..TrainConfig::defaults(Algorithm::Ppo)
        };
        let mut rng = crate::sim::rng_from_seed(5);
        let net = ActorCritic::new(&config, 4, 3, &mut rng).unwrap();
        let mut rollout = Rollout::new(6, 2, 4);
        for (i, v) in rollout.obs.iter_mut().enumerate() {
            *v = ((i * 37 % 11) as f32 / 11.0) - 0.4;
        }
        for (i, a) in rollout.actions.iter_mut().enumerate() {
            *a = (i % 3) as u32;
        }
        for (i, r) in rollout.rewards.iter_mut().enumerate() {
            *r = (i as f32 * 0.7).sin();
        }
        rollout.log_probs.fill(-1.1);
        rollout.compute_advantages(0.9, 0.95);
        let rows: Vec<usize> = (0..12).collect();
        let batch = Batch::gather(&rollout, &rows).unwrap();

        let (loss, _) = Ppo::loss(&net, &batch, &config).unwrap();
        let grads = loss.backward().unwrap();
        let loss_at = |net: &ActorCritic| -> f64 {
            f64::from(
                Ppo::loss(net, &batch, &config)
                    .unwrap()
                    .0
                    .to_scalar::<f32>()
                    .unwrap(),
            )
        };
        let mut checked = 0;
        for var in net.actor.vars().iter().chain(net.critic.vars().iter()) {
            let grad = grads
                .get(var)
                .unwrap()
                .flatten_all()
                .unwrap()
                .to_vec1::<f32>()
                .unwrap();
            let base = var
                .as_tensor()
                .flatten_all()
                .unwrap()
                .to_vec1::<f32>()
                .unwrap();
            for k in [0, base.len() / 2, base.len() - 1] {
                let eps = 1e-2f32;
                let perturb = |delta: f32| {
                    let mut w = base.clone();
                    w[k] += delta;
                    var.set(&candle_core::Tensor::from_vec(w, var.shape(), var.device()).unwrap())
                        .unwrap();
                    let l = loss_at(&net);
                    var.set(
                        &candle_core::Tensor::from_vec(base.clone(), var.shape(), var.device())
                            .unwrap(),
                    )
                    .unwrap();
                    l
                };
                let numeric = (perturb(eps) - perturb(-eps)) / (2.0 * f64::from(eps));
                let analytic = f64::from(grad[k]);
                assert!(
                    (numeric - analytic).abs() <= 2e-3 + 0.05 * analytic.abs(),
                    "d loss / d w[{k}]: finite differences {numeric}, candle {analytic}"
                );
                checked += 1;
            }
        }
        assert_eq!(checked, 24);
    }
}
