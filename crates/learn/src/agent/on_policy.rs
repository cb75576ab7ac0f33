//! What A2C and PPO share: separate actor and critic MLPs (or, for a recurrent agent, a
//! shared [`RecurrentCore`] and two linear heads) trained by one Adam, the pieces of their
//! losses, and their gradient step (on one thread or split across the workers). How each
//! learns from a rollout ([`RolloutUpdate`]) is in its own file ([`super::a2c`],
//! [`super::ppo`]); the learner that runs their updates is [`super::on_policy_learner`].

use crate::error::Result;
use candle_core::backprop::GradStore;
use candle_core::{Device, Tensor};

use super::adam::Adam;
use super::config::TrainConfig;
use super::learner::{ActingNet, Losses};
use super::mlp::Mlp;
use super::policy_head::PolicyHead;
use super::recurrent_core::{RecurrentCore, Sequence};
use super::rollout::Rollout;
use crate::workers::Workers;
use quadseek_sim::{Actions, SimRng};

#[derive(Debug)]
pub struct ActorCritic {
    /// A recurrent agent's memory; the heads below read its hidden state.
    pub core: Option<RecurrentCore>,
    pub actor: Mlp,
    /// What the actor's outputs are a distribution over.
    pub head: PolicyHead,
    pub critic: Mlp,
    pub adam: Adam,
}

/// The actor's and the critic's outputs on a batch of rollout rows.
pub struct Evaluation {
    /// log π(a|s) of the actions taken.
    pub log_probs: Tensor,
    /// The mean entropy of π(·|s).
    pub entropy: Tensor,
    /// The value loss: mean (V(s) − return)².
    pub value_loss: Tensor,
}

/// A minibatch of rollout rows, copied out for candle.
pub struct Batch {
    pub obs: Tensor,
    /// `[rows, 1]` action indices, or `[rows, dims]` set-points.
    pub actions: Tensor,
    pub old_log_probs: Vec<f32>,
    pub advantages: Vec<f32>,
    pub returns: Tensor,
    /// A recurrent agent's sequences (the rows are then whole env sequences, time-major).
    pub sequence: Option<Sequence>,
}

impl ActorCritic {
    /// The actor-critic of `kind` actions, `width` actor outputs.
    pub fn new(
        config: &TrainConfig,
        obs: usize,
        kind: Actions,
        width: usize,
        rng: &mut SimRng,
    ) -> candle_core::Result<ActorCritic> {
        let core = RecurrentCore::for_config(config, obs, rng)?;
        let actor = Mlp::init(&config.head_widths(obs, width), 0.01, rng)?;
        let critic = Mlp::init(&config.head_widths(obs, 1), 1.0, rng)?;
        let head = PolicyHead::new(kind, width)?;
        let mut vars: Vec<_> = actor.vars().into_iter().chain(critic.vars()).collect();
        vars.extend(core.iter().flat_map(RecurrentCore::vars));
        vars.extend(head.vars());
        let adam = Adam::new(vars, config.learning_rate)?;
        Ok(ActorCritic {
            core,
            actor,
            head,
            critic,
            adam,
        })
    }

    /// What the heads read of observations `x` (`[B, observations]`): `x` itself, or a
    /// recurrent agent's hidden state after it, from `hidden` (`[B, H]`, not advanced).
    pub(super) fn features(&self, x: Tensor, hidden: &[f32]) -> candle_core::Result<Tensor> {
        match &self.core {
            None => Ok(x),
            Some(core) => core.step(&x, hidden),
        }
    }

    pub fn acting_net(&self) -> ActingNet<'_> {
        ActingNet {
            core: self.core.as_ref(),
            head: &self.actor,
            kind: self.head.kind(),
            log_std: self.head.log_std(),
        }
    }

    /// The actor's log-probabilities and entropy and the critic's value loss on `batch`.
    pub fn evaluate(&self, batch: &Batch) -> candle_core::Result<Evaluation> {
        let features = match (&self.core, &batch.sequence) {
            (Some(core), Some(sequence)) => core.unroll(&batch.obs, sequence)?,
            (None, None) => batch.obs.clone(),
            _ => candle_core::bail!("a recurrent agent learns from whole env sequences"),
        };
        let (log_probs, entropy) = self
            .head
            .evaluate(&self.actor.forward(&features)?, &batch.actions)?;
        let values = self.critic.forward(&features)?.squeeze(1)?;
        let value_loss = (values - &batch.returns)?.sqr()?.mean_all()?;
        Ok(Evaluation {
            log_probs,
            entropy,
            value_loss,
        })
    }

    /// The loss to differentiate, policy + c_v/2 · value − c_e · entropy, with its parts
    /// as numbers (`non_finite` if any is NaN or infinite).
    pub fn total_loss(
        policy_loss: &Tensor,
        eval: &Evaluation,
        config: &TrainConfig,
    ) -> candle_core::Result<(Tensor, Losses)> {
        let loss = ((policy_loss + (&eval.value_loss * f64::from(config.value_coef / 2.0))?)?
            - (&eval.entropy * f64::from(config.entropy_coef))?)?;
        let mut losses = Losses {
            policy: policy_loss.to_scalar::<f32>()?,
            value: eval.value_loss.to_scalar::<f32>()?,
            entropy: eval.entropy.to_scalar::<f32>()?,
            non_finite: false,
        };
        losses.non_finite =
            !(losses.policy.is_finite() && losses.value.is_finite() && losses.entropy.is_finite());
        Ok((loss, losses))
    }

    /// One Adam step on `loss`, its gradient clipped to `max_grad_norm`; a non-finite
    /// gradient is not applied and marks `losses` non-finite.
    pub fn step(
        &mut self,
        loss: &Tensor,
        losses: Losses,
        max_grad_norm: f32,
    ) -> candle_core::Result<Losses> {
        let grads = loss.backward()?;
        self.apply(&grads, losses, max_grad_norm)
    }

    /// One Adam step on the mean loss of `parts`, each part's `loss_of` (rows of a
    /// minibatch, or envs of a recurrent one) computed and differentiated by its own
    /// worker. The loss is a mean over rows, so each part's counts by its share of them,
    /// and the gradients are summed in part order: reproducible for a given cut. One part
    /// is [`ActorCritic::step`] on its loss.
    pub fn step_on_parts(
        &mut self,
        workers: &Workers,
        parts: Vec<&[usize]>,
        loss_of: impl Fn(&ActorCritic, &[usize]) -> Result<(Tensor, Losses)> + Sync,
        max_grad_norm: f32,
    ) -> Result<Losses> {
        if let [rows] = parts[..] {
            let (loss, losses) = loss_of(self, rows)?;
            if losses.non_finite {
                return Ok(losses);
            }
            return Ok(self.step(&loss, losses, max_grad_norm)?);
        }
        let total: usize = parts.iter().map(|p| p.len()).sum();
        let net = &*self;
        let results = workers.map(parts, |rows| -> Result<_> {
            let share = rows.len() as f32 / total as f32;
            let (loss, losses) = loss_of(net, rows)?;
            if losses.non_finite {
                return Ok((None, losses, share));
            }
            let grads = (loss * f64::from(share))?.backward()?;
            Ok((Some(grads), losses, share))
        });
        let mut summed: Option<GradStore> = None;
        let mut mean = Losses::default();
        for result in results {
            let (grads, losses, share) = result?;
            let Some(grads) = grads else {
                return Ok(losses);
            };
            mean.policy += share * losses.policy;
            mean.value += share * losses.value;
            mean.entropy += share * losses.entropy;
            summed = Some(match summed {
                None => grads,
                Some(mut sum) => {
                    for var in self.adam.vars() {
                        if let Some(g) = grads.get(var.as_tensor()) {
                            let total = match sum.get(var.as_tensor()) {
                                Some(s) => (s + g)?,
                                None => g.clone(),
                            };
                            sum.insert(var.as_tensor(), total);
                        }
                    }
                    sum
                }
            });
        }
        let grads = summed.expect("at least two parts");
        Ok(self.apply(&grads, mean, max_grad_norm)?)
    }

    /// Applies `grads`, clipped to `max_grad_norm`, unless they are not finite.
    fn apply(
        &mut self,
        grads: &GradStore,
        losses: Losses,
        max_grad_norm: f32,
    ) -> candle_core::Result<Losses> {
        let norm = self.adam.grad_norm(grads)?;
        if !norm.is_finite() {
            return Ok(Losses {
                non_finite: true,
                ..losses
            });
        }
        let scale = (f64::from(max_grad_norm) / (f64::from(norm) + 1e-6)).min(1.0);
        self.adam.step(grads, scale)?;
        Ok(losses)
    }

    /// The actor, critic and optimiser tensors of a checkpoint.
    pub fn tensors(&self) -> candle_core::Result<Vec<(String, Tensor)>> {
        let mut tensors = self.actor.named_tensors("actor");
        tensors.extend(self.head.named_tensors("actor"));
        tensors.extend(self.critic.named_tensors("critic"));
        tensors.extend(self.core.iter().flat_map(RecurrentCore::named_tensors));
        tensors.extend(self.adam.state("adam")?);
        Ok(tensors)
    }

    /// Restores what [`ActorCritic::tensors`] wrote.
    pub fn load(
        &mut self,
        tensors: &std::collections::HashMap<String, Tensor>,
    ) -> crate::error::Result<()> {
        self.actor.load_named("actor", tensors)?;
        self.head.load_named("actor", tensors)?;
        self.critic.load_named("critic", tensors)?;
        if let Some(core) = &self.core {
            core.load_named(tensors)?;
        }
        self.adam.load_state("adam", tensors)?;
        Ok(())
    }
}

impl Batch {
    /// The whole sequences of rollout envs `envs`, time-major (a recurrent agent's
    /// minibatch), or for a feedforward agent the same rows without the sequence.
    pub fn envs(r: &Rollout, envs: &[usize]) -> candle_core::Result<Batch> {
        let mut batch = Batch::gather(r, &Batch::rows_of_envs(r, envs))?;
        if r.hidden_size > 0 {
            batch.sequence = Some(Sequence::of(r, envs));
        }
        Ok(batch)
    }

    /// The rollout rows of envs `envs`, time-major: a recurrent minibatch's rows.
    pub fn rows_of_envs(r: &Rollout, envs: &[usize]) -> Vec<usize> {
        (0..r.steps)
            .flat_map(|t| envs.iter().map(move |&i| t * r.envs + i))
            .collect()
    }

    /// Rollout rows `rows`, in that order.
    pub fn gather(r: &Rollout, rows: &[usize]) -> candle_core::Result<Batch> {
        let m = rows.len();
        let o = r.obs_size;
        let (d, mut set_points) = (r.action_dims, Vec::with_capacity(m * r.action_dims));
        let mut obs = Vec::with_capacity(m * o);
        let (mut actions, mut old_log_probs, mut advantages, mut returns) = (
            Vec::with_capacity(m),
            Vec::with_capacity(m),
            Vec::with_capacity(m),
            Vec::with_capacity(m),
        );
        for &k in rows {
            obs.extend_from_slice(&r.obs[k * o..(k + 1) * o]);
            if d == 0 {
                actions.push(r.actions[k]);
            } else {
                set_points.extend_from_slice(&r.set_points[k * d..(k + 1) * d]);
            }
            old_log_probs.push(r.log_probs[k]);
            advantages.push(r.advantages[k]);
            returns.push(r.returns[k]);
        }
        let dev = &Device::Cpu;
        Ok(Batch {
            obs: Tensor::from_vec(obs, (m, o), dev)?,
            actions: if d == 0 {
                Tensor::from_vec(actions, (m, 1), dev)?
            } else {
                Tensor::from_vec(set_points, (m, d), dev)?
            },
            old_log_probs,
            advantages,
            returns: Tensor::from_vec(returns, m, dev)?,
            sequence: None,
        })
    }
}

/// How an on-policy algorithm learns from a rollout whose advantages are computed.
pub trait RolloutUpdate {
    /// Updates `net` on `rollout` with the schedule's `train`; the mean losses
    /// (`non_finite`, and not applied, if a loss or gradient was NaN or infinite).
    fn learn(
        &self,
        net: &mut ActorCritic,
        rollout: &Rollout,
        train: &TrainConfig,
        rng: &mut SimRng,
        workers: &Workers,
    ) -> Result<Losses>;
}
