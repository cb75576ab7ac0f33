//! What A2C and PPO share: separate actor and critic MLPs (or, for a recurrent agent, a
//! shared [`RecurrentCore`] and two linear heads) trained by one Adam, the collection of a
//! rollout with them, the pieces of their losses, and the [`Learner`] that runs an update:
//! collect, learn, go on where the rollout ended. How each learns from the rollout
//! ([`RolloutUpdate`]) is in its own file ([`super::a2c`], [`super::ppo`]).

use std::collections::HashMap;

use crate::error::Result;
use candle_core::{Device, Tensor};

use super::adam::Adam;
use super::config::TrainConfig;
use super::experience::Experience;
use super::learner::{ActingNet, Learner, LearnerState, Losses};
use super::mlp::Mlp;
use super::policy_head::PolicyHead;
use super::recurrent_core::{RecurrentCore, Sequence};
use super::rollout::Rollout;
use super::tensors::{check_shape, named};
use quadseek_sim::{Actions, SimRng, StepBuffers};

/// Name of the checkpoint tensor holding a recurrent agent's in-flight hidden states.
const HIDDEN_TENSOR: &str = "memory.hidden";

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

    /// Fills `rollout` with `rollout.steps` steps of every env of `exp`, sampling actions
    /// from the actor, then computes its GAE advantages. Time limits are not part of the
    /// task: truncated steps bootstrap through them with γ·V(final observation). A
    /// recurrent agent carries `hidden` (one row per env, the state before the current
    /// observation) along, zeroing an env's row when its episode ends.
    pub fn collect(
        &self,
        rollout: &mut Rollout,
        exp: &mut Experience,
        train: &TrainConfig,
        hidden: &mut [f32],
    ) -> Result<()> {
        let (envs, o, units) = (rollout.envs, rollout.obs_size, rollout.hidden_size);
        let gamma = train.gamma;
        rollout.obs[..envs * o].copy_from_slice(&exp.current);
        rollout.initial_hidden.copy_from_slice(hidden);
        for t in 0..rollout.steps {
            // All environments in one candle forward each for actor and critic: at 64
            // rows that is 2.5× faster per observation than the hand-written pass
            // (`quadseek bench policy`), which only wins one observation at a time.
            let x = Tensor::from_slice(rollout.obs_at(t), (envs, o), &Device::Cpu)?;
            let features = self.features(x, hidden)?;
            if self.core.is_some() {
                hidden.copy_from_slice(&features.flatten_all()?.to_vec1::<f32>()?);
            }
            let outputs = self.actor.forward(&features)?;
            let values = self
                .critic
                .forward(&features)?
                .flatten_all()?
                .to_vec1::<f32>()?;
            self.head
                .sample(&outputs, rollout, t, &mut exp.sample_rng)?;
            rollout.values[t * envs..(t + 1) * envs].copy_from_slice(&values);
            let next_obs = &mut rollout.obs[(t + 1) * envs * o..(t + 2) * envs * o];
            let step = &mut exp.step;
            let buffers = StepBuffers {
                obs: next_obs,
                rewards: &mut step.rewards,
                terminated: &mut step.terminated,
                truncated: &mut step.truncated,
                final_obs: &mut step.final_obs,
                infos: &mut step.infos,
            };
            match self.head {
                PolicyHead::Categorical => exp
                    .venv
                    .step(&rollout.actions[t * envs..(t + 1) * envs], buffers)?,
                PolicyHead::Gaussian { .. } => {
                    let row = envs * rollout.action_dims;
                    exp.venv
                        .step_continuous(&rollout.set_points[t * row..(t + 1) * row], buffers)?
                }
            }
            for i in 0..envs {
                let k = t * envs + i;
                rollout.rewards[k] = exp.step.rewards[i] * train.reward_scale;
                rollout.dones[k] = exp.step.terminated[i] || exp.step.truncated[i];
                exp.book(i, gamma);
            }
            let truncated: Vec<usize> = (0..envs).filter(|&i| exp.step.truncated[i]).collect();
            if !truncated.is_empty() {
                let finals: Vec<f32> = truncated
                    .iter()
                    .flat_map(|&i| exp.step.final_obs[i * o..(i + 1) * o].iter().copied())
                    .collect();
                let states: Vec<f32> = truncated
                    .iter()
                    .flat_map(|&i| hidden[i * units..(i + 1) * units].iter().copied())
                    .collect();
                let x = Tensor::from_vec(finals, (truncated.len(), o), &Device::Cpu)?;
                let features = self.features(x, &states)?;
                let values = self
                    .critic
                    .forward(&features)?
                    .flatten_all()?
                    .to_vec1::<f32>()?;
                for (&i, v) in truncated.iter().zip(&values) {
                    rollout.rewards[t * envs + i] += gamma * v;
                }
            }
            for (state, &done) in hidden
                .chunks_exact_mut(units.max(1))
                .zip(&rollout.dones[t * envs..(t + 1) * envs])
            {
                if done {
                    state.fill(0.0);
                }
            }
        }
        let last = rollout.steps;
        let x = Tensor::from_slice(rollout.obs_at(last), (envs, o), &Device::Cpu)?;
        let features = self.features(x, hidden)?;
        let values = self
            .critic
            .forward(&features)?
            .flatten_all()?
            .to_vec1::<f32>()?;
        rollout.values[last * envs..].copy_from_slice(&values);
        rollout.compute_advantages(gamma, train.gae_lambda);
        Ok(())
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
        let norm = self.adam.grad_norm(&grads)?;
        if !norm.is_finite() {
            return Ok(Losses {
                non_finite: true,
                ..losses
            });
        }
        let scale = (f64::from(max_grad_norm) / (f64::from(norm) + 1e-6)).min(1.0);
        self.adam.step(&grads, scale)?;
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
        let rows: Vec<usize> = (0..r.steps)
            .flat_map(|t| envs.iter().map(move |&i| t * r.envs + i))
            .collect();
        let mut batch = Batch::gather(r, &rows)?;
        if r.hidden_size > 0 {
            batch.sequence = Some(Sequence::of(r, envs));
        }
        Ok(batch)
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
    ) -> Result<Losses>;
}

/// An on-policy learner: the actor-critic, its rollout, and the algorithm's update.
pub struct OnPolicy<U> {
    pub net: ActorCritic,
    pub rollout: Rollout,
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
        Ok(OnPolicy {
            net: ActorCritic::new(train, obs, kind, width, rng)?,
            rollout: match kind {
                Actions::Discrete => rollout,
                Actions::Continuous => rollout.with_set_points(width),
            },
            hidden: vec![0.0; envs * units],
            update,
        })
    }
}

impl<U: RolloutUpdate> Learner for OnPolicy<U> {
    fn update(&mut self, exp: &mut Experience, train: &TrainConfig, learn: bool) -> Result<Losses> {
        self.net
            .collect(&mut self.rollout, exp, train, &mut self.hidden)?;
        let losses = if learn {
            self.net.adam.set_learning_rate(train.learning_rate);
            self.update
                .learn(&mut self.net, &self.rollout, train, &mut exp.update_rng)?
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
