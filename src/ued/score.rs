//! How a curriculum scores the levels its agents flew: learning-potential scores of
//! prioritised level replay and the episodes finished, computed from the protagonist's
//! rollouts ([`LevelScore::per_env`]) or from evaluation episodes.

use serde::{Deserialize, Serialize};

use crate::agent::{Rollout, RolloutRecord};

/// What one rollout says about the level an env flew: the learning-potential scores of
/// prioritised level replay and the episodes it finished. Values are in the reward's own
/// units (the learning scale undone).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LevelScore {
    pub steps: u32,
    positive_advantage_sum: f32,
    value_sum: f32,
    pub episodes: u32,
    pub successes: u32,
    discounted_return_sum: f32,
    /// The best discounted return of the rollout's finished episodes.
    pub max_discounted_return: Option<f32>,
    /// Envs that flew the level a whole cycle without finishing an episode: trapped,
    /// failures to a curriculum that counts successes ([`LevelScore::learnability`]).
    #[serde(default)]
    pub stalled: u32,
}

impl LevelScore {
    /// PLR's positive value loss: the mean of max(GAE advantage, 0) over the steps.
    pub fn positive_value_loss(&self) -> f32 {
        self.positive_advantage_sum / self.steps.max(1) as f32
    }

    /// The critic's mean value over the steps.
    pub fn mean_value(&self) -> f32 {
        self.value_sum / self.steps.max(1) as f32
    }

    pub fn mean_discounted_return(&self) -> Option<f32> {
        (self.episodes > 0).then(|| self.discounted_return_sum / self.episodes as f32)
    }

    pub fn success_factor(&self) -> Option<f32> {
        (self.episodes > 0).then(|| self.successes as f32 / self.episodes as f32)
    }

    /// Rutherford et al.'s (2024) learnability p·(1 − p), p the success rate with the
    /// stalled envs counted as failures: highest where the agent succeeds half the time.
    /// `None` before any attempt ended or stalled.
    pub fn learnability(&self) -> Option<f32> {
        let attempts = self.episodes + self.stalled;
        (attempts > 0).then(|| {
            let p = self.successes as f32 / attempts as f32;
            p * (1.0 - p)
        })
    }

    /// Adds another env's score on the same level.
    pub fn merge(&mut self, other: &LevelScore) {
        self.steps += other.steps;
        self.positive_advantage_sum += other.positive_advantage_sum;
        self.value_sum += other.value_sum;
        self.episodes += other.episodes;
        self.successes += other.successes;
        self.discounted_return_sum += other.discounted_return_sum;
        self.stalled += other.stalled;
        self.max_discounted_return = match (self.max_discounted_return, other.max_discounted_return)
        {
            (Some(a), Some(b)) => Some(a.max(b)),
            (a, b) => a.or(b),
        };
    }

    /// Adds env `env`'s steps of `rollout` (its advantages and values, the learning scale
    /// `reward_scale` undone).
    fn add_rollout(&mut self, rollout: &Rollout, env: usize, reward_scale: f32) {
        for step in 0..rollout.steps {
            let k = step * rollout.envs + env;
            self.positive_advantage_sum += rollout.advantages[k].max(0.0) / reward_scale;
            self.value_sum += rollout.values[k] / reward_scale;
        }
        self.steps += rollout.steps as u32;
    }

    /// Counts a finished episode on the level.
    pub fn add_episode(&mut self, success: bool, discounted_return: f32) {
        self.episodes += 1;
        self.successes += u32::from(success);
        self.discounted_return_sum += discounted_return;
        self.max_discounted_return = Some(
            self.max_discounted_return
                .map_or(discounted_return, |m| m.max(discounted_return)),
        );
    }

    /// Each env's score over one rollout: its finished episodes, then its steps.
    pub fn per_env(record: &RolloutRecord<'_>) -> Vec<LevelScore> {
        let mut scores = vec![LevelScore::default(); record.rollout.envs];
        for (env, episode) in record.episodes {
            scores[*env].add_episode(episode.success, episode.discounted_return);
        }
        for (env, score) in scores.iter_mut().enumerate() {
            score.add_rollout(record.rollout, env, record.reward_scale);
        }
        scores
    }
}
