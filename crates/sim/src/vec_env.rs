//! B environments stepped together, writing straight into caller-owned slices.
//!
//! The layout is the one a rollout buffer wants (PufferLib / EnvPool style): row `i` of
//! `obs` is environment `i`'s observation. An episode that ends is reset on the spot (auto-
//! reset): its row of `obs` then holds the next episode's first observation, and its last
//! observation goes to `final_obs` so a learner can bootstrap truncated episodes.

use super::action::CONTINUOUS_ACTION_DIMS;
use super::config::SimConfig;
use super::derive_seed;
use super::env::{Env, StepInfo};
use super::error::SimError;
use super::level::{Level, LevelSource};

/// Caller-owned outputs of one [`VecEnv::step`], each with one entry (or one observation
/// row) per environment.
#[derive(Debug)]
pub struct StepBuffers<'a> {
    pub obs: &'a mut [f32],
    pub rewards: &'a mut [f32],
    pub terminated: &'a mut [bool],
    pub truncated: &'a mut [bool],
    /// Written only for environments whose episode ended this step.
    pub final_obs: &'a mut [f32],
    pub infos: &'a mut [StepInfo],
}

#[derive(Debug)]
pub struct VecEnv {
    envs: Vec<Env>,
    obs_size: usize,
}

impl VecEnv {
    /// `num_envs` environments of one config flying the levels of `source`; environment `i`
    /// is seeded with a seed derived from `(seed, i)`, so runs with neighbouring seeds share
    /// no levels. The config and the source are validated once for all of them.
    pub fn for_source(
        config: &SimConfig,
        source: &LevelSource,
        num_envs: usize,
        seed: u64,
    ) -> Result<VecEnv, SimError> {
        source.validate(config)?;
        let envs = (0..num_envs)
            .map(|i| {
                Env::new_validated(config.clone(), source.clone(), derive_seed(seed, i as u64))
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(VecEnv {
            obs_size: config.observation_size(),
            envs,
        })
    }

    pub fn num_envs(&self) -> usize {
        self.envs.len()
    }

    pub fn observation_size(&self) -> usize {
        self.obs_size
    }

    pub fn envs(&self) -> &[Env] {
        &self.envs
    }

    pub fn envs_mut(&mut self) -> &mut [Env] {
        &mut self.envs
    }

    /// Resets every environment into `obs`. `Some(seed)` reseeds environment `i` with the
    /// seed derived from `(seed, i)`.
    pub fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), SimError> {
        check("obs", self.envs.len() * self.obs_size, obs.len())?;
        for (i, (env, row)) in self
            .envs
            .iter_mut()
            .zip(obs.chunks_exact_mut(self.obs_size))
            .enumerate()
        {
            env.reset_into(seed.map(|s| derive_seed(s, i as u64)), row)?;
        }
        Ok(())
    }

    /// Steps environment `i` with `actions[i]`, auto-resetting finished episodes.
    pub fn step(&mut self, actions: &[u32], out: StepBuffers<'_>) -> Result<(), SimError> {
        self.whole().step(actions, out)
    }

    /// Steps environment `i` with the continuous set-points of row `i` of `actions`
    /// ([`CONTINUOUS_ACTION_DIMS`] per env, clipped to [−1, 1] by the env), auto-resetting
    /// finished episodes.
    pub fn step_continuous(
        &mut self,
        actions: &[f32],
        out: StepBuffers<'_>,
    ) -> Result<(), SimError> {
        self.whole().step_continuous(actions, out)
    }

    fn whole(&mut self) -> EnvBlock<'_> {
        EnvBlock {
            envs: &mut self.envs,
            obs_size: self.obs_size,
        }
    }

    /// The environments cut into consecutive blocks of `sizes` (which must add up to
    /// [`VecEnv::num_envs`]), each stepped on its own, so that threads can step them at once.
    pub fn blocks(&mut self, sizes: &[usize]) -> Result<Vec<EnvBlock<'_>>, SimError> {
        check("blocks", self.envs.len(), sizes.iter().sum())?;
        let mut rest: &mut [Env] = &mut self.envs;
        let mut blocks = Vec::with_capacity(sizes.len());
        for &size in sizes {
            let (block, tail) = rest.split_at_mut(size);
            blocks.push(EnvBlock {
                envs: block,
                obs_size: self.obs_size,
            });
            rest = tail;
        }
        Ok(blocks)
    }
}

/// Consecutive environments of a [`VecEnv`] ([`VecEnv::blocks`]), stepped like one: row `i`
/// of every buffer is the block's env `i`.
#[derive(Debug)]
pub struct EnvBlock<'a> {
    envs: &'a mut [Env],
    obs_size: usize,
}

impl EnvBlock<'_> {
    pub fn num_envs(&self) -> usize {
        self.envs.len()
    }

    /// Loads `level_of(i)` into the block's env `i`.
    pub fn load_levels(&mut self, level_of: impl Fn(usize) -> Level) -> Result<(), SimError> {
        for (i, env) in self.envs.iter_mut().enumerate() {
            env.load_level(level_of(i))?;
        }
        Ok(())
    }

    /// [`VecEnv::step`] on the block.
    pub fn step(&mut self, actions: &[u32], out: StepBuffers<'_>) -> Result<(), SimError> {
        check("actions", self.envs.len(), actions.len())?;
        self.step_each(out, |env, i, row| env.step_into(actions[i], row))
    }

    /// [`VecEnv::step_continuous`] on the block.
    pub fn step_continuous(
        &mut self,
        actions: &[f32],
        out: StepBuffers<'_>,
    ) -> Result<(), SimError> {
        let width = CONTINUOUS_ACTION_DIMS;
        check("actions", self.envs.len() * width, actions.len())?;
        self.step_each(out, |env, i, row| {
            env.step_continuous_into(&actions[i * width..(i + 1) * width], row)
        })
    }

    /// Steps every environment with `step_one(env, i, obs row)`, then books and resets.
    fn step_each(
        &mut self,
        out: StepBuffers<'_>,
        mut step_one: impl FnMut(&mut Env, usize, &mut [f32]) -> Result<StepInfo, SimError>,
    ) -> Result<(), SimError> {
        let n = self.envs.len();
        check("obs", n * self.obs_size, out.obs.len())?;
        check("final_obs", n * self.obs_size, out.final_obs.len())?;
        check("rewards", n, out.rewards.len())?;
        check("terminated", n, out.terminated.len())?;
        check("truncated", n, out.truncated.len())?;
        check("infos", n, out.infos.len())?;
        let rows = out
            .obs
            .chunks_exact_mut(self.obs_size)
            .zip(out.final_obs.chunks_exact_mut(self.obs_size));
        for (i, (env, (row, final_row))) in self.envs.iter_mut().zip(rows).enumerate() {
            let info = step_one(env, i, row)?;
            out.rewards[i] = info.reward_terms.total();
            out.terminated[i] = info.outcome.terminated();
            out.truncated[i] = info.outcome.truncated();
            out.infos[i] = info;
            if info.outcome.done() {
                final_row.copy_from_slice(row);
                env.reset_into(None, row)?;
            }
        }
        Ok(())
    }
}

fn check(name: &'static str, expected: usize, actual: usize) -> Result<(), SimError> {
    if expected == actual {
        Ok(())
    } else {
        Err(SimError::BufferSize {
            name,
            expected,
            actual,
        })
    }
}

/// Owned buffers for a [`VecEnv`], for callers without a rollout buffer of their own.
#[derive(Clone, Debug)]
pub struct VecBuffers {
    pub obs: Vec<f32>,
    pub rewards: Vec<f32>,
    pub terminated: Vec<bool>,
    pub truncated: Vec<bool>,
    pub final_obs: Vec<f32>,
    pub infos: Vec<StepInfo>,
}

impl VecBuffers {
    pub fn new(num_envs: usize, obs_size: usize) -> VecBuffers {
        VecBuffers {
            obs: vec![0.0; num_envs * obs_size],
            rewards: vec![0.0; num_envs],
            terminated: vec![false; num_envs],
            truncated: vec![false; num_envs],
            final_obs: vec![0.0; num_envs * obs_size],
            infos: vec![StepInfo::default(); num_envs],
        }
    }

    pub fn for_env(env: &VecEnv) -> VecBuffers {
        VecBuffers::new(env.num_envs(), env.observation_size())
    }

    pub fn step_buffers(&mut self) -> StepBuffers<'_> {
        StepBuffers {
            obs: &mut self.obs,
            rewards: &mut self.rewards,
            terminated: &mut self.terminated,
            truncated: &mut self.truncated,
            final_obs: &mut self.final_obs,
            infos: &mut self.infos,
        }
    }
}
