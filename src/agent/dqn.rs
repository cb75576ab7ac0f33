//! DQN (Mnih et al. 2015) as in CleanRL's `dqn.py`: a replay buffer, a target network
//! synced every `target_update` env steps, Huber TD loss, ε-greedy exploration.

use candle_core::{D, Device, Tensor};
use rand::RngExt;

use super::adam::Adam;
use super::config::TrainConfig;
use super::mlp::Mlp;
use super::on_policy::Losses;
use crate::sim::SimRng;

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

/// The Q-network, its target copy and their optimiser.
#[derive(Debug)]
pub struct Dqn {
    pub q: Mlp,
    pub target: Mlp,
    pub adam: Adam,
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
        Ok(Dqn { q, target, adam })
    }

    /// One gradient step on a batch drawn uniformly from `replay`.
    pub fn train_step(
        &mut self,
        replay: &Replay,
        config: &TrainConfig,
        rng: &mut SimRng,
    ) -> candle_core::Result<Losses> {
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

/// Mean Huber (smooth L1) loss with δ = 1.
fn huber(diff: &Tensor) -> candle_core::Result<Tensor> {
    let abs = diff.abs()?;
    let quadratic = abs.clamp(0.0, 1.0)?;
    let linear = (&abs - &quadratic)?;
    ((quadratic.sqr()? * 0.5)? + linear)?.mean_all()
}

/// ε after `env_steps` steps: linear from start to end over `epsilon_decay_steps`.
pub fn epsilon(config: &TrainConfig, env_steps: u64) -> f32 {
    let t = (env_steps as f32 / config.epsilon_decay_steps.max(1) as f32).clamp(0.0, 1.0);
    config.epsilon_start + t * (config.epsilon_end - config.epsilon_start)
}
