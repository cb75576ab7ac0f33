//! PPO (Schulman et al. 2017) as in CleanRL's `ppo.py`: each update collects a rollout from
//! every env and computes its GAE advantages ([`super::on_policy`]), then takes `epochs`
//! passes over it in shuffled minibatches, each a gradient step on the clipped surrogate
//! with per-minibatch advantage normalisation, a value loss and an entropy bonus.

use crate::error::Result;
use candle_core::{Device, Tensor};
use rand::RngExt;

use super::config::TrainConfig;
use super::learner::Losses;
use super::on_policy::{ActorCritic, Batch, RolloutUpdate};
use super::rollout::Rollout;
use crate::workers::{Workers, split_blocks};
use quadseek_sim::SimRng;

pub struct Ppo;

impl RolloutUpdate for Ppo {
    /// `epochs` passes of shuffled minibatches over the rollout; the mean losses. Each
    /// minibatch is cut into one part per worker, its advantages normalised over the whole
    /// minibatch first.
    fn learn(
        &self,
        net: &mut ActorCritic,
        rollout: &Rollout,
        train: &TrainConfig,
        rng: &mut SimRng,
        workers: &Workers,
    ) -> Result<Losses> {
        // A feedforward agent's minibatches are rollout rows; a recurrent agent's are whole
        // env sequences, so that its hidden state can be replayed through them.
        let recurrent = rollout.hidden_size > 0;
        let n = if recurrent {
            rollout.envs
        } else {
            rollout.steps * rollout.envs
        };
        let mut order: Vec<usize> = (0..n).collect();
        let size = n / train.minibatches;
        let mut total = Losses::default();
        let mut count = 0.0;
        for _ in 0..train.epochs {
            if train.minibatches > 1 {
                shuffle(&mut order, rng);
            }
            for chunk in order.chunks_exact(size) {
                let rows = if recurrent {
                    Batch::rows_of_envs(rollout, chunk)
                } else {
                    chunk.to_vec()
                };
                let advantages: Vec<f32> = rows.iter().map(|&k| rollout.advantages[k]).collect();
                let moments = (advantages.len() > 1).then(|| Moments::of(&advantages));
                let parts = split_blocks(chunk, workers.threads());
                let loss_of = |net: &ActorCritic, part: &[usize]| {
                    let mut batch = if recurrent {
                        Batch::envs(rollout, part)?
                    } else {
                        Batch::gather(rollout, part)?
                    };
                    if let Some(moments) = moments {
                        moments.normalise(&mut batch.advantages);
                    }
                    Ppo::loss(net, &batch, train)
                };
                let losses = net.step_on_parts(workers, parts, loss_of, train.max_grad_norm)?;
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

/// The mean and spread of a minibatch's advantages, which PPO's per-minibatch
/// normalisation maps to zero mean and unit variance.
#[derive(Clone, Copy)]
struct Moments {
    mean: f32,
    std: f32,
}

impl Moments {
    fn of(v: &[f32]) -> Moments {
        let n = v.len() as f32;
        let mean = v.iter().sum::<f32>() / n;
        let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f32>() / n;
        Moments {
            mean,
            std: var.sqrt() + 1e-8,
        }
    }

    fn normalise(self, v: &mut [f32]) {
        for x in v {
            *x = (*x - self.mean) / self.std;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::config::{Algorithm, TrainConfigDraft};
    use quadseek_sim::Actions;

    #[test]
    fn shuffle_is_a_seeded_permutation() {
        let mut a: Vec<u32> = (0..50).collect();
        let mut b = a.clone();
        shuffle(&mut a, &mut quadseek_sim::rng_from_seed(1));
        shuffle(&mut b, &mut quadseek_sim::rng_from_seed(1));
        assert_eq!(a, b);
        let mut sorted = a.clone();
        sorted.sort();
        assert_eq!(sorted, (0..50).collect::<Vec<_>>());
        assert_ne!(a, sorted);
    }

    #[test]
    fn the_candle_gradient_matches_finite_differences() {
        let config = TrainConfigDraft {
            minibatches: 1,
            epochs: 1,
            ..TrainConfigDraft::defaults(Algorithm::Ppo)
        }
        .build()
        .unwrap();
        let mut rng = quadseek_sim::rng_from_seed(5);
        let net = ActorCritic::new(&config, 4, Actions::Discrete, 3, &mut rng).unwrap();
        let rollout = varied_rollout(2, 0);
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

    /// A rollout of `envs` envs with varied observations, actions and rewards.
    fn varied_rollout(envs: usize, units: usize) -> Rollout {
        let mut rollout = Rollout::new(6, envs, 4).with_memory(units);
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
        rollout
    }

    #[test]
    fn minibatches_cut_across_workers_take_the_step_of_one_thread() {
        let flat = |net: &ActorCritic| -> Vec<f32> {
            (net.adam.vars().iter())
                .flat_map(|v| {
                    v.as_tensor()
                        .flatten_all()
                        .unwrap()
                        .to_vec1::<f32>()
                        .unwrap()
                })
                .collect()
        };
        for recurrent in [None, Some(crate::agent::Recurrent::Gru { units: 5 })] {
            let config = TrainConfigDraft {
                minibatches: 2,
                epochs: 2,
                recurrent,
                ..TrainConfigDraft::defaults(Algorithm::Ppo)
            }
            .build()
            .unwrap();
            let units = recurrent.map_or(0, |r| r.units());
            let rollout = varied_rollout(6, units);
            let mut after = Vec::new();
            for threads in [1, 2, 3] {
                let mut rng = quadseek_sim::rng_from_seed(5);
                let mut net = ActorCritic::new(&config, 4, Actions::Discrete, 3, &mut rng).unwrap();
                let workers = Workers::new(threads).unwrap();
                let losses = Ppo
                    .learn(&mut net, &rollout, &config, &mut rng, &workers)
                    .unwrap();
                assert!(!losses.non_finite);
                after.push((flat(&net), losses));
            }
            let (one, one_losses) = &after[0];
            for (params, losses) in &after[1..] {
                // Shares of the loss summed in another order: equal up to rounding.
                for (a, b) in one.iter().zip(params) {
                    assert!((a - b).abs() <= 1e-5 + 1e-4 * a.abs(), "{a} vs {b}");
                }
                assert!((one_losses.value - losses.value).abs() < 1e-4);
                assert!((one_losses.entropy - losses.entropy).abs() < 1e-4);
            }
            let before = flat(
                &ActorCritic::new(
                    &config,
                    4,
                    Actions::Discrete,
                    3,
                    &mut quadseek_sim::rng_from_seed(5),
                )
                .unwrap(),
            );
            assert_ne!(&before, one, "the update moved the weights");
        }
    }

    /// The memory test: a cue shown only on an episode's first step says which of two
    /// actions pays on its last, and the steps between show nothing. A feedforward policy
    /// sees the same observation at the decision whatever the cue was, so no more than
    /// half its greedy episodes can succeed; a GRU agent learns to carry the cue.
    fn cue_task_success(recurrent: Option<crate::agent::Recurrent>) -> f64 {
        use crate::agent::Policy;
        use crate::agent::policy::sample_log_probs;
        use candle_core::D;
        use candle_nn::ops::log_softmax;
        const LENGTH: usize = 4;
        let observe = |cue: usize, t: usize| -> [f32; 3] {
            match t {
                0 => [(cue == 0) as u8 as f32, (cue == 1) as u8 as f32, 0.0],
                t if t == LENGTH - 1 => [0.0, 0.0, 1.0],
                _ => [0.0; 3],
            }
        };
        let config = TrainConfigDraft {
            envs: 16,
            rollout_steps: 16,
            hidden: vec![16],
            recurrent,
            learning_rate: 3e-3,
            gamma: 0.99,
            reward_scale: 1.0,
            ..TrainConfigDraft::defaults(Algorithm::Ppo)
        }
        .build()
        .unwrap();
        let mut rng = quadseek_sim::rng_from_seed(21);
        let mut net = ActorCritic::new(&config, 3, Actions::Discrete, 2, &mut rng).unwrap();
        let (envs, steps) = (config.envs, config.rollout_steps);
        let units = recurrent.map_or(0, |r| r.units());
        let mut rollout = Rollout::new(steps, envs, 3).with_memory(units);
        let mut hidden = vec![0.0; envs * units];
        let mut cues: Vec<usize> = (0..envs).map(|_| rng.random_range(0..2)).collect();
        for _ in 0..300 {
            rollout.initial_hidden.copy_from_slice(&hidden);
            for t in 0..=steps {
                let phase = t % LENGTH;
                for (i, &cue) in cues.iter().enumerate() {
                    let row = (t * envs + i) * 3;
                    rollout.obs[row..row + 3].copy_from_slice(&observe(cue, phase));
                }
                let x = Tensor::from_slice(rollout.obs_at(t), (envs, 3), &Device::Cpu).unwrap();
                let features = net.features(x, &hidden).unwrap();
                let values = net
                    .critic
                    .forward(&features)
                    .unwrap()
                    .flatten_all()
                    .unwrap();
                let values = values.to_vec1::<f32>().unwrap();
                rollout.values[t * envs..(t + 1) * envs].copy_from_slice(&values);
                if t == steps {
                    break;
                }
                if units > 0 {
                    hidden = features.flatten_all().unwrap().to_vec1().unwrap();
                }
                let logits = net.actor.forward(&features).unwrap();
                let log_probs = log_softmax(&logits, D::Minus1)
                    .unwrap()
                    .to_vec2::<f32>()
                    .unwrap();
                for (i, row) in log_probs.iter().enumerate() {
                    let k = t * envs + i;
                    let action = sample_log_probs(row, &mut rng);
                    let done = phase == LENGTH - 1;
                    rollout.actions[k] = action;
                    rollout.log_probs[k] = row[action as usize];
                    rollout.dones[k] = done;
                    rollout.rewards[k] = if done && action as usize == cues[i] {
                        1.0
                    } else {
                        0.0
                    };
                    if done {
                        cues[i] = rng.random_range(0..2);
                        hidden[i * units..(i + 1) * units].fill(0.0);
                    }
                }
            }
            rollout.compute_advantages(config.gamma, config.gae_lambda);
            let losses = Ppo
                .learn(
                    &mut net,
                    &rollout,
                    &config,
                    &mut rng,
                    &Workers::new(1).unwrap(),
                )
                .unwrap();
            assert!(!losses.non_finite);
        }
        // Greedy episodes of the plain policy, as evaluation flies them.
        let mut policy = net.acting_net().policy(0).unwrap();
        let env = quadseek_sim::Env::new(
            quadseek_sim::SimConfig::default(),
            quadseek_sim::LevelSource::Generated,
            0,
        )
        .unwrap();
        let mut successes = 0;
        for episode in 0..200 {
            let cue = episode % 2;
            policy.begin_episode(0, &env);
            let mut action = [quadseek_sim::Action::Index(0)];
            for t in 0..LENGTH {
                policy.act(
                    &observe(cue, t),
                    crate::agent::ActionMode::Greedy,
                    &mut action,
                );
            }
            successes += usize::from(action[0] == quadseek_sim::Action::Index(cue as u32));
        }
        successes as f64 / 200.0
    }

    #[test]
    fn only_a_recurrent_agent_remembers_a_cue() {
        let feedforward = cue_task_success(None);
        assert!(feedforward <= 0.5, "feedforward: {feedforward}");
        let gru = cue_task_success(Some(crate::agent::Recurrent::Gru { units: 16 }));
        assert!(gru >= 0.95, "GRU: {gru}");
    }

    /// A one-step task whose reward is −(a₀ − 0.5)² − a₁² for set-points a: PPO's Gaussian
    /// head moves its means to (0.5, 0) and narrows its spread.
    #[test]
    fn a_gaussian_head_learns_the_best_set_point() {
        let config = TrainConfigDraft {
            envs: 16,
            rollout_steps: 8,
            learning_rate: 1e-2,
            entropy_coef: 0.0,
            ..TrainConfigDraft::defaults(Algorithm::Ppo)
        }
        .build()
        .unwrap();
        let mut rng = quadseek_sim::rng_from_seed(8);
        let mut net = ActorCritic::new(&config, 2, Actions::Continuous, 2, &mut rng).unwrap();
        let (envs, steps) = (config.envs, config.rollout_steps);
        let mut rollout = Rollout::new(steps, envs, 2).with_set_points(2);
        rollout.obs.fill(1.0);
        rollout.dones.fill(true);
        let x = Tensor::ones((envs, 2), candle_core::DType::F32, &Device::Cpu).unwrap();
        for _ in 0..150 {
            for t in 0..steps {
                let outputs = net.actor.forward(&x).unwrap();
                net.head
                    .sample(&outputs, &mut rollout, t, &mut rng)
                    .unwrap();
            }
            for (k, a) in rollout.set_points.chunks_exact(2).enumerate() {
                rollout.rewards[k] = -(a[0] - 0.5).powi(2) - a[1].powi(2);
            }
            rollout.compute_advantages(config.gamma, config.gae_lambda);
            assert!(
                !Ppo.learn(
                    &mut net,
                    &rollout,
                    &config,
                    &mut rng,
                    &Workers::new(1).unwrap()
                )
                .unwrap()
                .non_finite
            );
        }
        let means = net.actor.forward(&x).unwrap().to_vec2::<f32>().unwrap();
        assert!((means[0][0] - 0.5).abs() < 0.1, "means {:?}", means[0]);
        assert!(means[0][1].abs() < 0.1, "means {:?}", means[0]);
        let log_std = net
            .head
            .log_std()
            .unwrap()
            .as_tensor()
            .to_vec2::<f32>()
            .unwrap();
        assert!(log_std[0].iter().all(|&l| l < -0.3), "log-std {log_std:?}");
    }
}
