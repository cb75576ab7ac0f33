//! How a curriculum scores the levels its agents flew, from the protagonist's rollouts
//! ([`CycleScorer`]) or from evaluation episodes ([`LevelScore::add_episode`]).
//!
//! Every score is computed over the episodes that *finished* during the cycle, as JaxUED
//! (`utils.py`: `accumulate_rollout_stats`, `positive_value_loss`, `max_mc`), minimax and
//! the SFL reference do: an episode still in flight when the cycle ends is dropped, and a
//! level on which no episode finished has no score at all (the references' −∞, never
//! admitted to a buffer).

use serde::{Deserialize, Serialize};

use crate::agent::{EpisodeRecord, RolloutRecord};

/// What one cycle says about a level: its finished episodes and the learning-potential
/// scores of prioritised level replay over them. Values are in the reward's own units
/// (the learning scale undone).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LevelScore {
    /// Steps flown on the level, in finished episodes or not.
    pub steps: u32,
    pub episodes: u32,
    pub successes: u32,
    /// Σ over finished episodes of the episode's mean max(GAE advantage, 0).
    #[serde(default)]
    positive_value_loss_sum: f32,
    /// Σ over finished episodes of the critic's value at the episode's first step.
    #[serde(default)]
    start_value_sum: f32,
    discounted_return_sum: f32,
    /// The best discounted return of the finished episodes.
    pub max_discounted_return: Option<f32>,
}

impl LevelScore {
    /// PLR's positive value loss as JaxUED computes it: max(GAE advantage, 0) averaged
    /// within each finished episode, then across them.
    pub fn positive_value_loss(&self) -> Option<f32> {
        (self.episodes > 0).then(|| self.positive_value_loss_sum / self.episodes as f32)
    }

    /// MaxMC: the best discounted return ever seen on the level, `best_return`, minus the
    /// critic's value at the start of each finished episode, averaged. dcd's dense-reward
    /// form: our reward is dense, so the value of a later state estimates only what is
    /// left to collect and is not comparable with a whole episode's return.
    pub fn max_mc(&self, best_return: f32) -> Option<f32> {
        (self.episodes > 0).then(|| best_return - self.start_value_sum / self.episodes as f32)
    }

    pub fn mean_discounted_return(&self) -> Option<f32> {
        (self.episodes > 0).then(|| self.discounted_return_sum / self.episodes as f32)
    }

    pub fn success_factor(&self) -> Option<f32> {
        (self.episodes > 0).then(|| self.successes as f32 / self.episodes as f32)
    }

    /// Rutherford et al.'s (2024) learnability p·(1 − p), p the success rate over the
    /// finished episodes (the SFL reference counts completed episodes only): highest where
    /// the agent succeeds half the time. `None` before any episode finished.
    pub fn learnability(&self) -> Option<f32> {
        self.success_factor().map(|p| p * (1.0 - p))
    }

    /// Adds another env's score on the same level.
    pub fn merge(&mut self, other: &LevelScore) {
        self.steps += other.steps;
        self.episodes += other.episodes;
        self.successes += other.successes;
        self.positive_value_loss_sum += other.positive_value_loss_sum;
        self.start_value_sum += other.start_value_sum;
        self.discounted_return_sum += other.discounted_return_sum;
        self.max_discounted_return =
            max_option(self.max_discounted_return, other.max_discounted_return);
    }

    /// Counts a finished episode flown without a critic (evaluation).
    pub fn add_episode(&mut self, success: bool, discounted_return: f32) {
        self.episodes += 1;
        self.successes += u32::from(success);
        self.discounted_return_sum += discounted_return;
        self.max_discounted_return =
            max_option(self.max_discounted_return, Some(discounted_return));
    }
}

/// The larger of two optional numbers; either where the other is missing.
pub fn max_option(a: Option<f32>, b: Option<f32>) -> Option<f32> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (a, b) => a.or(b),
    }
}

/// One env's episode in progress.
#[derive(Clone, Copy, Debug, Default)]
struct Running {
    steps: u32,
    positive_advantage_sum: f32,
    start_value: Option<f32>,
}

/// Scores the levels of one cycle as its rollouts arrive: each env's episode in progress
/// is summed step by step and counted when it ends.
pub struct CycleScorer {
    totals: Vec<LevelScore>,
    running: Vec<Running>,
}

impl CycleScorer {
    /// A cycle of `envs` envs, each starting a fresh episode.
    pub fn new(envs: usize) -> CycleScorer {
        CycleScorer {
            totals: vec![LevelScore::default(); envs],
            running: vec![Running::default(); envs],
        }
    }

    /// Adds one rollout: its advantages and values (the learning scale undone), and at
    /// every done the episode that ended there.
    pub fn add(&mut self, record: &RolloutRecord<'_>) {
        let rollout = record.rollout;
        let scale = record.reward_scale;
        for (env, (total, running)) in self.totals.iter_mut().zip(&mut self.running).enumerate() {
            let mut ended = record
                .episodes
                .iter()
                .filter(|(e, _)| *e == env)
                .map(|(_, episode)| episode);
            for step in 0..rollout.steps {
                let k = step * rollout.envs + env;
                running.start_value.get_or_insert(rollout.values[k] / scale);
                running.positive_advantage_sum += rollout.advantages[k].max(0.0) / scale;
                running.steps += 1;
                total.steps += 1;
                if rollout.dones[k] {
                    let episode = ended
                        .next()
                        .expect("every done of a rollout has its finished episode");
                    close(total, running, episode);
                }
            }
        }
    }

    /// The cycle's score per level, env `i` having flown level `i % levels`.
    pub fn per_level(&self, levels: usize) -> Vec<LevelScore> {
        let mut per_level = vec![LevelScore::default(); levels];
        for (i, score) in self.totals.iter().enumerate() {
            per_level[i % levels].merge(score);
        }
        per_level
    }
}

/// Counts `running`'s episode, which ended as `episode`, into `total`.
fn close(total: &mut LevelScore, running: &mut Running, episode: &EpisodeRecord) {
    total.add_episode(episode.success, episode.discounted_return);
    total.positive_value_loss_sum += running.positive_advantage_sum / running.steps.max(1) as f32;
    total.start_value_sum += running.start_value.unwrap_or(0.0);
    *running = Running::default();
}

/// A score of `successes` and `failures` finished episodes, each of return 0.
#[cfg(test)]
pub fn outcomes(successes: u32, failures: u32) -> LevelScore {
    let mut score = LevelScore::default();
    for i in 0..successes + failures {
        score.add_episode(i < successes, 0.0);
    }
    score
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::Rollout;

    fn episode(success: bool, discounted_return: f32) -> EpisodeRecord {
        EpisodeRecord {
            ret: discounted_return,
            discounted_return,
            success,
            steps: 0,
        }
    }

    /// Two rollouts of three steps, one env: an episode of steps 0–3 (across the two
    /// rollouts) that succeeds, then one of steps 4–5 still in flight at the end.
    #[test]
    fn scores_finished_episodes_only_and_spans_rollouts() {
        let mut first = Rollout::new(3, 1, 1);
        first.values = vec![4.0, 3.0, 2.0, 1.0];
        first.advantages = vec![2.0, -1.0, 6.0];
        let mut second = Rollout::new(3, 1, 1);
        second.values = vec![1.0, 9.0, 9.0, 9.0];
        second.advantages = vec![4.0, 8.0, 8.0];
        second.dones = vec![true, false, false];
        let mut scorer = CycleScorer::new(1);
        let none = [];
        scorer.add(&RolloutRecord {
            rollout: &first,
            episodes: &none,
            reward_scale: 0.5,
        });
        assert_eq!(scorer.per_level(1)[0].positive_value_loss(), None);
        let ended = [(0, episode(true, 30.0))];
        scorer.add(&RolloutRecord {
            rollout: &second,
            episodes: &ended,
            reward_scale: 0.5,
        });
        let score = scorer.per_level(1)[0];
        assert_eq!(score.steps, 6);
        assert_eq!((score.episodes, score.successes), (1, 1));
        // max(advantage, 0) over the episode's four steps: (2 + 0 + 6 + 4) / 4, scale 0.5.
        assert_eq!(score.positive_value_loss(), Some(6.0));
        // V(s₀) = 4 / 0.5.
        assert_eq!(score.max_mc(30.0), Some(22.0));
        assert_eq!(score.learnability(), Some(0.0));
    }

    #[test]
    fn envs_sharing_a_level_merge_and_learnability_counts_finished_episodes() {
        let mut rollout = Rollout::new(2, 4, 1);
        // Envs 0 and 2 fly level 0, envs 1 and 3 level 1; env 3 finishes nothing.
        rollout.dones = vec![true, true, true, false, false, false, false, false];
        let ended = [
            (0, episode(true, 10.0)),
            (1, episode(true, 20.0)),
            (2, episode(false, -5.0)),
        ];
        let mut scorer = CycleScorer::new(4);
        scorer.add(&RolloutRecord {
            rollout: &rollout,
            episodes: &ended,
            reward_scale: 1.0,
        });
        let [a, b] = scorer.per_level(2)[..] else {
            panic!("two levels")
        };
        assert_eq!(a.learnability(), Some(0.25));
        assert_eq!(a.mean_discounted_return(), Some(2.5));
        assert_eq!(a.max_discounted_return, Some(10.0));
        // Env 3's unfinished episode is not a failure (p = 1, not 1/2).
        assert_eq!(b.learnability(), Some(0.0));
        assert_eq!(b.steps, 4);
        assert_eq!(LevelScore::default().learnability(), None);
    }
}
