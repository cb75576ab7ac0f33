//! The environments a learner acts in and what acting in them books: every algorithm
//! steps the same [`Experience`], which the [`Trainer`](super::Trainer) owns and
//! checkpoints.

use serde::{Deserialize, Serialize};

use super::metrics::{EpisodeRecord, EpisodeTracker, EpisodeWindow};
use crate::workers::Workers;
use quadseek_sim::{SimRng, StepInfo, VecBuffers, VecEnv};

/// Episode bookkeeping: the running discounted returns and the recent-episode window.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EpisodeStats {
    pub tracker: EpisodeTracker,
    pub window: EpisodeWindow,
}

pub struct Experience {
    pub venv: VecEnv,
    /// The outputs of the last [`VecEnv::step`].
    pub step: VecBuffers,
    /// The observation each env is in, one row per env.
    pub current: Vec<f32>,
    pub stats: EpisodeStats,
    /// Draws the actions of sampled acting (and ε-greedy's exploration).
    pub sample_rng: SimRng,
    /// Minibatch shuffling and replay sampling.
    pub update_rng: SimRng,
    pub env_steps: u64,
    pub episodes: u64,
    /// The episodes finished during the current update, with the env that flew each, in
    /// the order they ended (curricula score levels with them).
    pub finished: Vec<(usize, EpisodeRecord)>,
    /// The threads that step the envs and compute the gradients (`train.threads`).
    pub workers: Workers,
}

impl Experience {
    /// Books env `i`'s step `info`; returns the episode it finished, if any.
    pub fn book(&mut self, i: usize, info: &StepInfo, gamma: f32) -> Option<EpisodeRecord> {
        let finished = self.stats.tracker.record(
            i,
            info.reward_terms.total(),
            gamma,
            info.outcome,
            info.episode_return,
            info.episode_steps,
        );
        if let Some(record) = finished {
            self.stats.window.push(record);
            self.episodes += 1;
            self.finished.push((i, record));
        }
        finished
    }

    /// Re-reads every env's observation into `current` (after its levels changed or a
    /// checkpoint was restored).
    pub fn reread_observations(&mut self) {
        let o = self.venv.observation_size();
        for (env, row) in self
            .venv
            .envs()
            .iter()
            .zip(self.current.chunks_exact_mut(o))
        {
            row.copy_from_slice(env.observation());
        }
    }
}
