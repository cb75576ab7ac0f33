//! DQN (Mnih et al. 2015) as in CleanRL's `dqn.py`: every env step acts ε-greedily and
//! stores the transitions in a replay buffer; once `learning_starts` steps are in, each env
//! step is followed by `gradient_steps` Huber TD steps on uniform batches, and the target
//! network is synced every `target_update` env steps.

use std::collections::HashMap;

use crate::error::{LearnError, Result};
use candle_core::{D, DType, Device, Tensor};
use rand::RngExt;

use super::adam::Adam;
use super::config::TrainConfig;
use super::experience::Experience;
use super::learner::{ActingNet, Learner, LearnerState, Losses};
use super::mlp::Mlp;
use super::policy::{OutputKind, argmax};
use quadseek_sim::SimRng;

/// A ring buffer of transitions, struct-of-arrays.
#[derive(Debug, Clone)]
pub struct Replay {
    pub capacity: usize,
    pub obs_size: usize,
    pub obs: Vec<f32>,
    pub next_obs: Vec<f32>,
    pub actions: Vec<u32>,
    pub rewards: Vec<f32>,
    /// Terminated (not truncated): no bootstrap from the next state.
    pub terminal: Vec<bool>,
    pub len: usize,
    pub cursor: usize,
}

impl Replay {
    pub fn new(capacity: usize, obs_size: usize) -> Replay {
        Replay {
            capacity,
            obs_size,
            obs: vec![0.0; capacity * obs_size],
            next_obs: vec![0.0; capacity * obs_size],
            actions: vec![0; capacity],
            rewards: vec![0.0; capacity],
            terminal: vec![false; capacity],
            len: 0,
            cursor: 0,
        }
    }

    pub fn push(
        &mut self,
        obs: &[f32],
        action: u32,
        reward: f32,
        next_obs: &[f32],
        terminal: bool,
    ) {
        let (o, k) = (self.obs_size, self.cursor);
        self.obs[k * o..(k + 1) * o].copy_from_slice(obs);
        self.next_obs[k * o..(k + 1) * o].copy_from_slice(next_obs);
        self.actions[k] = action;
        self.rewards[k] = reward;
        self.terminal[k] = terminal;
        self.cursor = (k + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
    }
}

/// The Q-network, its target copy, their optimiser and the replay buffer.
pub struct Dqn {
    q: Mlp,
    target: Mlp,
    adam: Adam,
    replay: Replay,
    /// Actions of the current step, one per env.
    actions: Vec<u32>,
}

impl Dqn {
    pub fn new(
        config: &TrainConfig,
        obs: usize,
        actions: usize,
        rng: &mut SimRng,
    ) -> candle_core::Result<Dqn> {
        let widths = config.widths(obs, actions);
        let q = Mlp::init(&widths, 1.0, rng)?;
        let target = Mlp::init(&widths, 1.0, rng)?;
        target.copy_from(&q)?;
        let adam = Adam::new(q.vars(), config.learning_rate)?;
        Ok(Dqn {
            q,
            target,
            adam,
            replay: Replay::new(config.replay_size, obs),
            actions: vec![0; config.envs],
        })
    }

    /// One gradient step on a batch drawn uniformly from the replay buffer.
    fn train_step(
        &mut self,
        config: &TrainConfig,
        rng: &mut SimRng,
    ) -> candle_core::Result<Losses> {
        let replay = &self.replay;
        let (m, o) = (config.batch_size, replay.obs_size);
        let mut obs = Vec::with_capacity(m * o);
        let mut next = Vec::with_capacity(m * o);
        let (mut actions, mut rewards, mut alive) = (
            Vec::with_capacity(m),
            Vec::with_capacity(m),
            Vec::with_capacity(m),
        );
        for _ in 0..m {
            let k = rng.random_range(0..replay.len);
            obs.extend_from_slice(&replay.obs[k * o..(k + 1) * o]);
            next.extend_from_slice(&replay.next_obs[k * o..(k + 1) * o]);
            actions.push(replay.actions[k]);
            rewards.push(replay.rewards[k]);
            alive.push(if replay.terminal[k] { 0.0f32 } else { 1.0 });
        }
        let dev = &Device::Cpu;
        let obs = Tensor::from_vec(obs, (m, o), dev)?;
        let next = Tensor::from_vec(next, (m, o), dev)?;
        let actions = Tensor::from_vec(actions, (m, 1), dev)?;
        let rewards = Tensor::from_vec(rewards, m, dev)?;
        let alive = Tensor::from_vec(alive, m, dev)?;
        let next_q = self.target.forward(&next)?.max(D::Minus1)?.detach();
        let target = (rewards + (next_q * alive)?.affine(f64::from(config.gamma), 0.0)?)?;
        let q = self.q.forward(&obs)?.gather(&actions, 1)?.squeeze(1)?;
        let loss = huber(&(q.clone() - target)?)?;
        let value = loss.to_scalar::<f32>()?;
        let mean_q = q.mean_all()?.to_scalar::<f32>()?;
        if !value.is_finite() {
            return Ok(Losses {
                value,
                non_finite: true,
                ..Losses::default()
            });
        }
        let grads = loss.backward()?;
        let norm = self.adam.grad_norm(&grads)?;
        if !norm.is_finite() {
            return Ok(Losses {
                value,
                non_finite: true,
                ..Losses::default()
            });
        }
        let scale = (f64::from(config.max_grad_norm) * 20.0 / (f64::from(norm) + 1e-6)).min(1.0);
        self.adam.step(&grads, scale)?;
        // DQN has no policy loss: the column carries the mean Q of the batch instead.
        Ok(Losses {
            policy: mean_q,
            value,
            entropy: 0.0,
            non_finite: false,
        })
    }
}

impl Learner for Dqn {
    /// `rollout_steps` env steps of every env, each followed by the gradient steps due;
    /// the mean losses of those gradient steps (the policy column carries the mean Q).
    fn update(&mut self, exp: &mut Experience, train: &TrainConfig, learn: bool) -> Result<Losses> {
        let envs = train.envs;
        let o = exp.venv.observation_size();
        let mut total = Losses::default();
        let mut trained = 0.0f32;
        for _ in 0..train.rollout_steps {
            let eps = epsilon(train, exp.env_steps);
            let x = Tensor::from_slice(&exp.current, (envs, o), &Device::Cpu)?;
            let q = self.q.forward(&x)?.to_vec2::<f32>()?;
            for (a, q) in self.actions.iter_mut().zip(&q) {
                *a = if exp.sample_rng.random::<f32>() < eps {
                    exp.sample_rng.random_range(0..q.len() as u32)
                } else {
                    argmax(q)
                };
            }
            exp.venv.step(&self.actions, exp.step.step_buffers())?;
            let step = &exp.step;
            for i in 0..envs {
                let done = step.terminated[i] || step.truncated[i];
                let next = if done { &step.final_obs } else { &step.obs };
                self.replay.push(
                    &exp.current[i * o..(i + 1) * o],
                    self.actions[i],
                    step.rewards[i] * train.reward_scale,
                    &next[i * o..(i + 1) * o],
                    step.terminated[i],
                );
            }
            exp.current.copy_from_slice(&exp.step.obs);
            let before = exp.env_steps;
            exp.env_steps += envs as u64;
            if learn
                && exp.env_steps >= train.learning_starts
                && self.replay.len >= train.batch_size
            {
                for _ in 0..train.gradient_steps {
                    let losses = self.train_step(train, &mut exp.update_rng)?;
                    if losses.non_finite {
                        return Ok(losses);
                    }
                    total.policy += losses.policy;
                    total.value += losses.value;
                    trained += 1.0;
                }
            }
            if before / train.target_update != exp.env_steps / train.target_update {
                self.target.copy_from(&self.q)?;
            }
            for i in 0..envs {
                let info = exp.step.infos[i];
                exp.book(i, &info, train.gamma);
            }
        }
        if trained > 0.0 {
            total.policy /= trained;
            total.value /= trained;
        }
        Ok(total)
    }

    fn acting_net(&self) -> ActingNet<'_> {
        ActingNet {
            core: None,
            head: &self.q,
            kind: OutputKind::QValues,
            log_std: None,
        }
    }

    fn save(&self) -> Result<(Vec<(String, Tensor)>, LearnerState)> {
        let mut tensors = self.q.named_tensors("q");
        tensors.extend(self.target.named_tensors("target"));
        tensors.extend(self.adam.state("adam")?);
        tensors.extend(replay_tensors(&self.replay)?);
        let state = LearnerState {
            replay_len: self.replay.len,
            replay_cursor: self.replay.cursor,
        };
        Ok((tensors, state))
    }

    fn load(&mut self, tensors: &HashMap<String, Tensor>, state: &LearnerState) -> Result<()> {
        self.q.load_named("q", tensors)?;
        self.target.load_named("target", tensors)?;
        self.adam.load_state("adam", tensors)?;
        let replay = &mut self.replay;
        load_replay(replay, tensors)?;
        replay.len = state.replay_len.min(replay.capacity);
        replay.cursor = state.replay_cursor % replay.capacity;
        Ok(())
    }
}

/// Mean Huber (smooth L1) loss with δ = 1.
fn huber(diff: &Tensor) -> candle_core::Result<Tensor> {
    let abs = diff.abs()?;
    let quadratic = abs.clamp(0.0, 1.0)?;
    let linear = (&abs - &quadratic)?;
    ((quadratic.sqr()? * 0.5)? + linear)?.mean_all()
}

/// ε after `env_steps` steps: linear from start to end over `epsilon_decay_steps`.
pub fn epsilon(config: &TrainConfig, env_steps: u64) -> f32 {
    let progress = (env_steps as f32 / config.epsilon_decay_steps.max(1) as f32).clamp(0.0, 1.0);
    config.epsilon_start + progress * (config.epsilon_end - config.epsilon_start)
}

fn replay_tensors(replay: &Replay) -> Result<Vec<(String, Tensor)>> {
    let dev = &Device::Cpu;
    let (c, o) = (replay.capacity, replay.obs_size);
    Ok(vec![
        (
            "replay.obs".into(),
            Tensor::from_slice(&replay.obs, (c, o), dev)?,
        ),
        (
            "replay.next_obs".into(),
            Tensor::from_slice(&replay.next_obs, (c, o), dev)?,
        ),
        (
            "replay.actions".into(),
            Tensor::from_slice(&replay.actions, c, dev)?,
        ),
        (
            "replay.rewards".into(),
            Tensor::from_slice(&replay.rewards, c, dev)?,
        ),
        (
            "replay.terminal".into(),
            Tensor::from_vec(
                replay
                    .terminal
                    .iter()
                    .map(|&t| u8::from(t))
                    .collect::<Vec<u8>>(),
                c,
                dev,
            )?,
        ),
    ])
}

fn load_replay(replay: &mut Replay, tensors: &HashMap<String, Tensor>) -> Result<()> {
    let o = replay.obs_size;
    let get = |name: &str, dtype: DType, len: usize| -> Result<&Tensor> {
        let t = tensors.get(name).ok_or_else(|| {
            LearnError::Checkpoint(format!("checkpoint tensor `{name}` is missing"))
        })?;
        if t.dtype() != dtype || t.elem_count() != len {
            return Err(LearnError::Checkpoint(format!(
                "checkpoint tensor `{name}` has the wrong type or size"
            )));
        }
        Ok(t)
    };
    let c = replay.capacity;
    replay.obs = get("replay.obs", DType::F32, c * o)?
        .flatten_all()?
        .to_vec1()?;
    replay.next_obs = get("replay.next_obs", DType::F32, c * o)?
        .flatten_all()?
        .to_vec1()?;
    replay.actions = get("replay.actions", DType::U32, c)?.to_vec1()?;
    replay.rewards = get("replay.rewards", DType::F32, c)?.to_vec1()?;
    replay.terminal = get("replay.terminal", DType::U8, c)?
        .to_vec1::<u8>()?
        .into_iter()
        .map(|b| b != 0)
        .collect();
    Ok(())
}
