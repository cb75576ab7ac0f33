//! Collecting an on-policy rollout on every worker: the envs are cut into one block per
//! thread ([`block_sizes`]), and each worker runs the whole rollout of its block (the
//! actor's and the critic's forward passes, sampling, stepping, the bootstrap of truncated
//! episodes) without waiting on the others, since the policy is fixed while it collects.
//! The blocks are then copied into the learner's rollout, and the finished episodes booked
//! in the order one thread would book them (step by step, env by env).
//!
//! One block draws its actions from the run's sampling stream, so `--threads 1` collects
//! what a single loop did. More blocks each draw from a stream seeded from it per rollout,
//! so a run is reproducible for a given thread count (not across counts).

use candle_core::{Device, Tensor};
use rand::RngExt;

use super::config::TrainConfig;
use super::experience::Experience;
use super::on_policy::ActorCritic;
use super::policy_head::PolicyHead;
use super::rollout::{Rollout, copy_rows};
use crate::error::Result;
use crate::workers::block_sizes;
use quadseek_sim::{EnvBlock, SimRng, StepBuffers, StepInfo, VecBuffers, rng_from_seed};

/// What each block of envs collects into, kept between rollouts.
pub struct Collector {
    blocks: Vec<BlockBuffers>,
    /// Every env's step infos, `steps × envs` time-major like the rollout: what is booked.
    infos: Vec<StepInfo>,
}

/// One block's rows: its own rollout (`steps × block envs`), step infos and step outputs.
struct BlockBuffers {
    rollout: Rollout,
    infos: Vec<StepInfo>,
    step: VecBuffers,
}

/// What one worker collects with.
struct BlockJob<'a> {
    envs: EnvBlock<'a>,
    buffers: &'a mut BlockBuffers,
    /// The block's rows of the recurrent hidden state, advanced in place.
    hidden: &'a mut [f32],
    rng: &'a mut SimRng,
    /// The block's current observations, where its rollout begins.
    start: &'a [f32],
}

impl Collector {
    /// Buffers for `threads` blocks of `rollout`'s envs (each shaped like it).
    pub fn new(rollout: &Rollout, threads: usize) -> Collector {
        let blocks = block_sizes(rollout.envs, threads)
            .into_iter()
            .map(|envs| {
                let mut block = Rollout::new(rollout.steps, envs, rollout.obs_size)
                    .with_memory(rollout.hidden_size);
                if rollout.action_dims > 0 {
                    block = block.with_set_points(rollout.action_dims);
                }
                BlockBuffers {
                    infos: vec![StepInfo::default(); rollout.steps * envs],
                    step: VecBuffers::new(envs, rollout.obs_size),
                    rollout: block,
                }
            })
            .collect();
        Collector {
            blocks,
            infos: vec![StepInfo::default(); rollout.steps * rollout.envs],
        }
    }

    /// Fills `rollout` with `rollout.steps` steps of every env of `exp`, sampling actions
    /// from `net`'s actor, books the episodes that ended, then computes the GAE advantages.
    /// A recurrent agent carries `hidden` (one row per env, the state before the current
    /// observation) along, zeroing an env's row when its episode ends.
    pub fn collect(
        &mut self,
        net: &ActorCritic,
        rollout: &mut Rollout,
        exp: &mut Experience,
        train: &TrainConfig,
        hidden: &mut [f32],
    ) -> Result<()> {
        let o = rollout.obs_size;
        rollout.initial_hidden.copy_from_slice(hidden);
        let sizes: Vec<usize> = self.blocks.iter().map(|b| b.rollout.envs).collect();
        let mut own_rngs: Vec<SimRng> = if sizes.len() > 1 {
            (0..sizes.len())
                .map(|_| rng_from_seed(exp.sample_rng.random()))
                .collect()
        } else {
            Vec::new()
        };
        let rngs: Vec<&mut SimRng> = if own_rngs.is_empty() {
            vec![&mut exp.sample_rng]
        } else {
            own_rngs.iter_mut().collect()
        };
        let mut jobs = Vec::with_capacity(sizes.len());
        let (mut hidden_rest, mut start_rest) = (hidden, &exp.current[..]);
        let env_blocks = exp.venv.blocks(&sizes)?;
        for ((envs, buffers), rng) in env_blocks.into_iter().zip(&mut self.blocks).zip(rngs) {
            let n = envs.num_envs();
            let (block_hidden, rest) = hidden_rest.split_at_mut(n * rollout.hidden_size);
            let (start, rest_start) = start_rest.split_at(n * o);
            (hidden_rest, start_rest) = (rest, rest_start);
            jobs.push(BlockJob {
                envs,
                buffers,
                hidden: block_hidden,
                rng,
                start,
            });
        }
        for result in exp.workers.map(jobs, |job| net.collect_block(job, train)) {
            result?;
        }
        let mut first = 0;
        for block in &self.blocks {
            let block_envs = block.rollout.envs;
            rollout.copy_block(&block.rollout, first);
            copy_rows(
                &mut self.infos,
                rollout.envs,
                &block.infos,
                block_envs,
                first,
                1,
            );
            first += block_envs;
        }
        for (k, info) in self.infos.iter().enumerate() {
            exp.book(k % rollout.envs, info, train.gamma);
        }
        rollout.compute_advantages(train.gamma, train.gae_lambda);
        Ok(())
    }
}

impl ActorCritic {
    /// One worker's rollout of its block of envs.
    fn collect_block(&self, job: BlockJob<'_>, train: &TrainConfig) -> Result<()> {
        let BlockJob {
            mut envs,
            buffers,
            hidden,
            rng,
            start,
        } = job;
        let BlockBuffers {
            rollout,
            infos,
            step,
        } = buffers;
        let (n, o, units) = (rollout.envs, rollout.obs_size, rollout.hidden_size);
        let gamma = train.gamma;
        rollout.obs[..n * o].copy_from_slice(start);
        for t in 0..rollout.steps {
            // All the block's environments in one candle forward each for actor and
            // critic: at 64 rows that is 2.5× faster per observation than the hand-written
            // pass (`quadseek bench policy`), which only wins one observation at a time.
            let x = Tensor::from_slice(rollout.obs_at(t), (n, o), &Device::Cpu)?;
            let features = self.features(x, hidden)?;
            if self.core.is_some() {
                hidden.copy_from_slice(&features.flatten_all()?.to_vec1::<f32>()?);
            }
            let outputs = self.actor.forward(&features)?;
            let values = self.values(&features)?;
            self.head.sample(&outputs, rollout, t, rng)?;
            rollout.values[t * n..(t + 1) * n].copy_from_slice(&values);
            let buffers = StepBuffers {
                obs: &mut rollout.obs[(t + 1) * n * o..(t + 2) * n * o],
                rewards: &mut step.rewards,
                terminated: &mut step.terminated,
                truncated: &mut step.truncated,
                final_obs: &mut step.final_obs,
                infos: &mut step.infos,
            };
            match self.head {
                PolicyHead::Categorical => {
                    envs.step(&rollout.actions[t * n..(t + 1) * n], buffers)?
                }
                PolicyHead::Gaussian { .. } => {
                    let row = n * rollout.action_dims;
                    envs.step_continuous(&rollout.set_points[t * row..(t + 1) * row], buffers)?
                }
            }
            for i in 0..n {
                let k = t * n + i;
                rollout.rewards[k] = step.rewards[i] * train.reward_scale;
                rollout.dones[k] = step.terminated[i] || step.truncated[i];
                infos[k] = step.infos[i];
            }
            // Time limits are not part of the task: truncated steps bootstrap through them
            // with γ·V(final observation).
            let truncated: Vec<usize> = (0..n).filter(|&i| step.truncated[i]).collect();
            if !truncated.is_empty() {
                let finals: Vec<f32> = truncated
                    .iter()
                    .flat_map(|&i| step.final_obs[i * o..(i + 1) * o].iter().copied())
                    .collect();
                let states: Vec<f32> = truncated
                    .iter()
                    .flat_map(|&i| hidden[i * units..(i + 1) * units].iter().copied())
                    .collect();
                let x = Tensor::from_vec(finals, (truncated.len(), o), &Device::Cpu)?;
                let values = self.values(&self.features(x, &states)?)?;
                for (&i, v) in truncated.iter().zip(&values) {
                    rollout.rewards[t * n + i] += gamma * v;
                }
            }
            for (state, &done) in hidden
                .chunks_exact_mut(units.max(1))
                .zip(&rollout.dones[t * n..(t + 1) * n])
            {
                if done {
                    state.fill(0.0);
                }
            }
        }
        let last = rollout.steps;
        let x = Tensor::from_slice(rollout.obs_at(last), (n, o), &Device::Cpu)?;
        let values = self.values(&self.features(x, hidden)?)?;
        rollout.values[last * n..].copy_from_slice(&values);
        Ok(())
    }

    /// The critic's values of `features`, one per row.
    fn values(&self, features: &Tensor) -> candle_core::Result<Vec<f32>> {
        self.critic
            .forward(features)?
            .flatten_all()?
            .to_vec1::<f32>()
    }
}
