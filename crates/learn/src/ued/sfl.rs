//! Sampling for learnability (SFL; Rutherford et al. 2024, "No Regrets: Investigating and
//! Improving Regret Approximations for Curriculum Discovery").
//!
//! The paper finds that the regret estimates of PLR and ACCEL track a level's success rate
//! rather than its regret, and replaces them with learnability p·(1 − p), the success rate
//! p measured by flying the level: highest where the agent succeeds half the time, zero
//! where it always or never does. Every so often SFL flies a batch of random levels
//! without learning, keeps the most learnable, and then trains on a mix: part of every
//! batch uniformly from that set, the rest fresh random levels (which keep it as broad as
//! domain randomisation).
//!
//! The reference (`sfl/train/config/jaxnav-sfl.yaml`, on JaxNav, a 2D lidar navigation
//! task like ours) scores 5 × 1000 levels for 1000 steps, keeps the 100 best and fills
//! 128 of 256 envs from them. Our budget is a hundredth of theirs, so the batch shrinks
//! with it: 256 levels scored by four envs each for one cycle (4 × 256 = 1024 steps of
//! attempts per level, as theirs), the best 32 kept, refreshed every 64 training
//! iterations, so that scoring costs a fifth of the steps, as robust PLR's fresh levels
//! do. The sampled half is theirs.

use std::path::Path;

use crate::error::Result;
use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::dr::random_level;
use super::limits::MAX_LEVELS;
use super::params::ParamRanges;
use super::submission::{BufferView, BufferedLevel, Submission, Submissions};
use super::{
    Feedback, GeneratorStats, LevelGenerator, Method, Step, levels_per_proposal, load_state,
    save_state,
};
use crate::agent::config::MAX_ENVS;
use quadseek_sim::{ConfigError, Level, SimConfig, SimRng};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SflParams {
    /// Random levels scored at each refresh.
    pub scored_levels: usize,
    /// Envs that fly each scored level together.
    pub envs_per_level: usize,
    /// The most learnable levels kept.
    pub keep: usize,
    /// Training iterations between refreshes.
    pub refresh_every: u32,
    /// Fraction of each training batch drawn from the kept levels.
    pub sampled_fraction: f32,
}

impl Default for SflParams {
    fn default() -> Self {
        SflParams {
            scored_levels: 256,
            envs_per_level: 4,
            keep: 32,
            refresh_every: 64,
            sampled_fraction: 0.5,
        }
    }
}

impl SflParams {
    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::count("sfl.scored_levels", self.scored_levels as u64, MAX_LEVELS)?;
        ConfigError::count("sfl.envs_per_level", self.envs_per_level as u64, MAX_ENVS)?;
        ConfigError::count("sfl.keep", self.keep as u64, MAX_LEVELS)?;
        ConfigError::at_least_one("sfl.refresh_every", u64::from(self.refresh_every))?;
        ConfigError::fraction("sfl.sampled_fraction", f64::from(self.sampled_fraction))
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Scored {
    level: Level,
    learnability: f32,
}

/// Where the schedule stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
enum Phase {
    /// Scoring fresh levels; the count scored so far in this refresh.
    Scoring(usize),
    /// Training; the iterations done since the last refresh.
    Training(u32),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct State {
    phase: Phase,
    /// The most learnable levels of the last refresh, best first.
    kept: Vec<Scored>,
    /// This refresh's scored levels.
    candidates: Vec<Scored>,
    /// Levels sent in from outside: scored, they join the kept set if they rank in it.
    #[serde(default, skip_serializing_if = "Submissions::is_empty")]
    submissions: Submissions,
}

const STATE_FILE: &str = "sfl.json";

pub struct Sfl {
    params: SflParams,
    ranges: ParamRanges,
    base: SimConfig,
    envs: usize,
    state: State,
}

impl Sfl {
    pub fn new(params: SflParams, ranges: ParamRanges, base: SimConfig, envs: usize) -> Sfl {
        Sfl {
            params,
            ranges,
            base,
            envs,
            state: State {
                phase: Phase::Scoring(0),
                kept: Vec::new(),
                candidates: Vec::new(),
                submissions: Submissions::default(),
            },
        }
    }

    /// The kept levels' learnability, best first.
    pub fn kept_scores(&self) -> Vec<f32> {
        self.state.kept.iter().map(|s| s.learnability).collect()
    }

    fn fresh(&self, count: usize, rng: &mut SimRng) -> Result<Vec<Level>> {
        (0..count)
            .map(|_| random_level(&self.ranges, &self.base, rng))
            .collect()
    }

    /// Puts a scored level into the kept set, best first, if it ranks among the `keep`
    /// best; says whether it did.
    fn keep(&mut self, scored: Scored) -> bool {
        let at = self
            .state
            .kept
            .partition_point(|k| k.learnability >= scored.learnability);
        if at >= self.params.keep {
            return false;
        }
        self.state.kept.insert(at, scored);
        self.state.kept.truncate(self.params.keep);
        true
    }

    /// Ends a refresh: the best `keep` candidates replace the kept set.
    fn select(&mut self) {
        let mut candidates = std::mem::take(&mut self.state.candidates);
        candidates.sort_by(|a, b| b.learnability.total_cmp(&a.learnability));
        candidates.truncate(self.params.keep);
        self.state.kept = candidates;
    }
}

impl LevelGenerator for Sfl {
    fn method(&self) -> Method {
        Method::Sfl
    }

    fn propose(&mut self, rng: &mut SimRng) -> Result<Step> {
        if let Some(levels) = self.state.submissions.take() {
            return Ok(Step::Rollout {
                levels,
                learn: false,
            });
        }
        match self.state.phase {
            Phase::Scoring(done) => {
                let per_step = levels_per_proposal(self.envs, self.params.envs_per_level);
                let count = per_step.min(self.params.scored_levels - done);
                Ok(Step::Rollout {
                    levels: self.fresh(count, rng)?,
                    learn: false,
                })
            }
            Phase::Training(_) => {
                let kept = &self.state.kept;
                let sampled = if kept.is_empty() {
                    0
                } else {
                    (self.envs as f32 * self.params.sampled_fraction).round() as usize
                };
                let mut levels: Vec<Level> = (0..sampled)
                    .map(|_| kept[rng.random_range(0..kept.len())].level.clone())
                    .collect();
                levels.extend(self.fresh(self.envs - sampled, rng)?);
                Ok(Step::Rollout {
                    levels,
                    learn: true,
                })
            }
        }
    }

    fn observe(&mut self, step: &Step, feedback: &Feedback, _rng: &mut SimRng) -> Result<()> {
        if self.state.submissions.scoring() {
            // Scored outside the schedule, which goes on where it was.
            let mut submissions = std::mem::take(&mut self.state.submissions);
            submissions.judge(step.levels(), &feedback.protagonist, |_, level, flight| {
                let learnability = flight.learnability().unwrap_or(0.0);
                let admitted = self.keep(Scored {
                    level: level.clone(),
                    learnability,
                });
                (Some(learnability), admitted)
            });
            self.state.submissions = submissions;
            return Ok(());
        }
        self.state.phase = match self.state.phase {
            Phase::Scoring(done) => {
                for (level, score) in step.levels().iter().zip(&feedback.protagonist) {
                    self.state.candidates.push(Scored {
                        level: level.clone(),
                        learnability: score.learnability().unwrap_or(0.0),
                    });
                }
                let done = done + step.levels().len();
                if done >= self.params.scored_levels {
                    self.select();
                    Phase::Training(0)
                } else {
                    Phase::Scoring(done)
                }
            }
            Phase::Training(done) if done + 1 >= self.params.refresh_every => Phase::Scoring(0),
            Phase::Training(done) => Phase::Training(done + 1),
        };
        Ok(())
    }

    fn stats(&self) -> GeneratorStats {
        let kept = &self.state.kept;
        GeneratorStats {
            buffer_size: kept.len(),
            buffer_mean_score: if kept.is_empty() {
                0.0
            } else {
                kept.iter().map(|s| s.learnability).sum::<f32>() / kept.len() as f32
            },
        }
    }

    fn submit(&mut self, submission: Submission) -> Result<()> {
        self.state.submissions.push(submission);
        Ok(())
    }

    fn buffer_view(&self, top: usize) -> Option<BufferView> {
        let kept = &self.state.kept;
        let submissions = &self.state.submissions;
        let stats = self.stats();
        let name_of = |level: &Level| {
            submissions
                .verdicts()
                .iter()
                .find(|v| &v.level == level)
                .map(|v| v.name.clone())
        };
        Some(BufferView {
            method: Method::Sfl,
            size: stats.buffer_size,
            capacity: self.params.keep,
            mean_score: stats.buffer_mean_score,
            score_name: "learnability",
            top: kept
                .iter()
                .take(top)
                .map(|s| BufferedLevel {
                    level: s.level.clone(),
                    score: Some(s.learnability),
                    submitted_as: name_of(&s.level),
                })
                .collect(),
            queued: submissions.queued_names(),
            verdicts: submissions
                .verdicts()
                .iter()
                .map(|v| (v.clone(), kept.iter().any(|s| s.level == v.level)))
                .collect(),
        })
    }

    fn save(&self, dir: &Path) -> Result<()> {
        save_state(dir, STATE_FILE, &self.state)
    }

    fn load(&mut self, dir: &Path) -> Result<()> {
        load_state(dir, STATE_FILE, &mut self.state)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ued::score::outcomes;

    /// Scores every level of a scoring step: learnability 0.25 for the levels at even
    /// positions, 0 for the others.
    fn feedback_for(step: &Step) -> Feedback {
        Feedback {
            protagonist: (0..step.levels().len())
                .map(|i| {
                    if i % 2 == 0 {
                        outcomes(2, 2)
                    } else {
                        outcomes(4, 0)
                    }
                })
                .collect(),
            ..Feedback::default()
        }
    }

    #[test]
    fn scores_keeps_the_most_learnable_and_mixes_them_with_fresh_levels() {
        let params = SflParams {
            scored_levels: 12,
            envs_per_level: 2,
            keep: 3,
            refresh_every: 2,
            sampled_fraction: 0.5,
        };
        let mut sfl = Sfl::new(params, ParamRanges::default(), SimConfig::default(), 8);
        let mut rng = quadseek_sim::rng_from_seed(1);
        // 8 envs, 2 per level: 4 levels per scoring step, 3 steps for 12 levels.
        let mut learnable = Vec::new();
        for _ in 0..3 {
            let step = sfl.propose(&mut rng).unwrap();
            assert!(matches!(step, Step::Rollout { learn: false, .. }));
            assert_eq!(step.levels().len(), 4);
            learnable.extend(step.levels().iter().step_by(2).cloned());
            sfl.observe(&step, &feedback_for(&step), &mut rng).unwrap();
        }
        assert_eq!(sfl.kept_scores(), vec![0.25; 3]);
        assert_eq!(sfl.stats().buffer_size, 3);
        // Training: half of the 8 envs from the kept levels, the rest fresh; all learn.
        for _ in 0..2 {
            let step = sfl.propose(&mut rng).unwrap();
            let Step::Rollout { levels, learn } = &step else {
                panic!("{step:?}")
            };
            assert!(learn);
            assert_eq!(levels.len(), 8);
            assert!(levels[..4].iter().all(|l| learnable.contains(l)));
            assert!(levels[4..].iter().all(|l| !learnable.contains(l)));
            sfl.observe(&step, &Feedback::default(), &mut rng).unwrap();
        }
        // After `refresh_every` training iterations it scores again.
        let step = sfl.propose(&mut rng).unwrap();
        assert!(matches!(step, Step::Rollout { learn: false, .. }));
    }

    #[test]
    fn a_submitted_level_joins_the_kept_set_if_it_ranks_among_the_best() {
        let params = SflParams {
            scored_levels: 4,
            envs_per_level: 2,
            keep: 2,
            refresh_every: 8,
            sampled_fraction: 0.5,
        };
        let mut sfl = Sfl::new(params, ParamRanges::default(), SimConfig::default(), 8);
        let mut rng = quadseek_sim::rng_from_seed(1);
        // One scoring step of four levels, each at 3/16, keeps two; training starts.
        let step = sfl.propose(&mut rng).unwrap();
        let scored = Feedback {
            protagonist: vec![outcomes(1, 3); 4],
            ..Feedback::default()
        };
        sfl.observe(&step, &scored, &mut rng).unwrap();
        assert_eq!(sfl.kept_scores(), [0.1875, 0.1875]);
        let level = quadseek_sim::level::generate(&SimConfig::default(), 99).unwrap();
        for (name, (successes, failures), kept) in [("easy", (4, 0), false), ("half", (2, 2), true)]
        {
            sfl.submit(Submission {
                name: name.into(),
                level: level.clone(),
            })
            .unwrap();
            let step = sfl.propose(&mut rng).unwrap();
            assert_eq!(step.levels(), std::slice::from_ref(&level));
            let feedback = Feedback {
                protagonist: vec![outcomes(successes, failures)],
                ..Feedback::default()
            };
            sfl.observe(&step, &feedback, &mut rng).unwrap();
            let view = sfl.buffer_view(4).unwrap();
            let verdict = &view.verdicts.last().unwrap().0;
            assert_eq!(verdict.admitted, kept, "{name}");
        }
        // The learnable one leads the kept set; the schedule went on where it was.
        assert_eq!(sfl.kept_scores(), [0.25, 0.1875]);
        assert_eq!(sfl.state.phase, Phase::Training(0));
        let view = sfl.buffer_view(4).unwrap();
        assert_eq!(view.size, 2);
    }
}
