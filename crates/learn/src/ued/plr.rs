//! Robust prioritised level replay (PLR⊥, Jiang et al. 2021, "Replay-Guided Adversarial
//! Environment Design").
//!
//! A buffer of levels scored by their learning potential ([`super::level_buffer`]). Each
//! iteration either replays levels drawn from the buffer (and learns from them) or scores
//! fresh random levels *without* a gradient update (the "robust" part) and offers them to
//! the buffer.
//!
//! Defaults are JaxUED's and minimax's PLR settings (capacity 4000, replay probability
//! 0.8, temperature 0.3, staleness 0.3, replay once the buffer is half full), but levels
//! are scored by learnability with four envs to a level, so that one cycle sees several
//! attempts. At our budgets 4000 levels cost the first 10 % of the steps before replay
//! starts; a buffer scaled to the budget ([`PlrParams::capacity_for_budget`]) fills in
//! 0.2 % as JaxUED's does, but flew worse (BENCHMARKS.md), so it is a choice, not the
//! default.
//! MaxMC is in reward units, our reward is dense and grows with the distance flown, so
//! MaxMC ranks large, sparse levels first: PLR⊥ drifted to 2.4–3.3 % density and reached
//! 84.9 % on the grid (3 seeds), ACCEL 54.5 %; with learnability 92.8 % and 95.9 %.

use std::path::Path;

use crate::error::Result;
use serde::{Deserialize, Serialize};

use super::designed_conditions::{self, CALM};
use super::dr::random_level;
use super::level_buffer::{LevelBuffer, SamplerParams, ScoreFunction};
use super::limits::MAX_LEVELS;
use super::params::ParamRanges;
use super::submission::{BufferView, Submission, Submissions};
use super::{
    Feedback, GeneratorStats, LevelGenerator, Method, Step, levels_per_proposal, load_state,
    save_state,
};
use crate::agent::config::MAX_ENVS;
use quadseek_sim::{ConfigError, Level, SimConfig, SimRng};

/// Which of the levels flown only to be scored the protagonist also learns from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExploratoryUpdates {
    /// None: robust PLR (PLR⊥), which learns from replayed levels only.
    #[default]
    None,
    /// Fresh random levels, as domain randomisation would; ACCEL's edits are still only
    /// scored.
    Fresh,
    /// Fresh levels and ACCEL's edits: plain PLR, the references'
    /// `exploratory_grad_updates`.
    All,
}

impl std::str::FromStr for ExploratoryUpdates {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "none" => Ok(ExploratoryUpdates::None),
            "fresh" => Ok(ExploratoryUpdates::Fresh),
            "all" => Ok(ExploratoryUpdates::All),
            _ => Err(format!(
                "exploratory updates: expected none, fresh or all, got `{s}`"
            )),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlrParams {
    /// Levels the buffer holds.
    pub capacity: usize,
    pub replay_prob: f32,
    pub temperature: f32,
    pub staleness: f32,
    /// Fraction of the capacity filled before replay starts.
    pub min_fill: f32,
    pub score: ScoreFunction,
    /// Envs that fly each proposed level together, so that one cycle sees several
    /// attempts at it (a success rate needs more than one).
    #[serde(default = "one")]
    pub envs_per_level: usize,
    /// Which levels flown to be scored are also learned from (none: PLR⊥).
    #[serde(default)]
    pub exploratory_updates: ExploratoryUpdates,
}

fn one() -> usize {
    1
}

impl Default for PlrParams {
    fn default() -> Self {
        let sampler = SamplerParams::default();
        PlrParams {
            capacity: sampler.capacity,
            replay_prob: sampler.replay_prob,
            temperature: sampler.temperature,
            staleness: sampler.staleness,
            min_fill: sampler.min_fill,
            score: sampler.score,
            envs_per_level: 4,
            exploratory_updates: ExploratoryUpdates::None,
        }
    }
}

/// JaxUED's `maze_plr.py`: a buffer of 4,000 levels for a run of 30,000 updates, each
/// proposing a level to every one of its 32 envs.
const REFERENCE_CAPACITY: f64 = 4000.0;
const REFERENCE_LEVELS_PROPOSED: f64 = 30_000.0 * 32.0;

impl PlrParams {
    /// What of these the level buffer's draws and admissions take.
    pub fn sampler(&self) -> SamplerParams {
        SamplerParams {
            capacity: self.capacity,
            replay_prob: self.replay_prob,
            temperature: self.temperature,
            staleness: self.staleness,
            min_fill: self.min_fill,
            score: self.score,
        }
    }

    /// Whether ACCEL's edits are learned from (plain PLR), not only scored.
    pub fn learns_from_edits(&self) -> bool {
        self.exploratory_updates == ExploratoryUpdates::All
    }

    /// The capacity that holds the same share of a run's proposed levels as JaxUED's
    /// buffer does of its run's, for a run of `env_steps` protagonist steps with `envs`
    /// envs and cycles of `cycle_steps`: at the minimum fill it then takes the same share
    /// of the budget to reach replay (JaxUED: 63 of 30,000 updates), and the buffer turns
    /// over as often (81 levels at our 20 M steps, 16 levels a proposal; JaxUED's 4,000
    /// cost us 2.1 M steps before the first update). At least one proposal's levels.
    pub fn capacity_for_budget(&self, env_steps: u64, envs: usize, cycle_steps: usize) -> usize {
        let per_proposal = levels_per_proposal(envs, self.envs_per_level);
        let proposals = env_steps as f64 / (envs * cycle_steps) as f64;
        let scaled =
            REFERENCE_CAPACITY * proposals * per_proposal as f64 / REFERENCE_LEVELS_PROPOSED;
        (scaled.round() as usize).max(per_proposal)
    }

    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::count("plr.capacity", self.capacity as u64, MAX_LEVELS)?;
        ConfigError::count("plr.envs_per_level", self.envs_per_level as u64, MAX_ENVS)?;
        ConfigError::fraction("plr.replay_prob", f64::from(self.replay_prob))?;
        ConfigError::fraction("plr.staleness", f64::from(self.staleness))?;
        ConfigError::fraction("plr.min_fill", f64::from(self.min_fill))?;
        ConfigError::positive("plr.temperature", f64::from(self.temperature))
    }
}

/// What the last proposal was, so that its feedback lands in the right place.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
enum Pending {
    Fresh,
    Replay(Vec<usize>),
    /// Levels sent in from outside, scored to be offered to the buffer.
    Submitted,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct State {
    buffer: LevelBuffer,
    pending: Option<Pending>,
    #[serde(default, skip_serializing_if = "Submissions::is_empty")]
    submissions: Submissions,
}

const STATE_FILE: &str = "level_buffer.json";

/// PLR⊥.
pub struct Plr {
    params: PlrParams,
    ranges: ParamRanges,
    base: SimConfig,
    envs: usize,
    /// Whether fresh levels are flown calm where the run designs conditions (ACCEL's
    /// simple start: its edits add the conditions).
    fresh_calm: bool,
    state: State,
}

impl Plr {
    pub fn new(params: PlrParams, ranges: ParamRanges, base: SimConfig, envs: usize) -> Plr {
        Plr {
            params,
            ranges,
            base,
            envs,
            fresh_calm: false,
            state: State {
                buffer: LevelBuffer::default(),
                pending: None,
                submissions: Submissions::default(),
            },
        }
    }

    /// This PLR⊥ with its fresh levels at the calm end of every designed axis.
    pub fn starting_calm(self) -> Plr {
        Plr {
            fresh_calm: true,
            ..self
        }
    }

    /// A fresh level from the ranges, calm where [`Plr::starting_calm`] asks for it.
    fn fresh_level(&self, rng: &mut SimRng) -> Result<Level> {
        let level = random_level(&self.ranges, &self.base, rng)?;
        match self.fresh_calm && self.ranges.designs_conditions() {
            true => designed_conditions::design(level, &self.ranges.conditions, &CALM),
            false => Ok(level),
        }
    }

    pub fn buffer(&self) -> &LevelBuffer {
        &self.state.buffer
    }

    /// Scores the levels of the last proposal into the buffer: replayed ones in place,
    /// the others offered to it. Returns whether they were replayed from the buffer (ACCEL
    /// edits those); without a pending proposal (ACCEL's edits) the levels are offered.
    pub fn observe_replay(&mut self, step: &Step, feedback: &Feedback) -> bool {
        let sampler = self.params.sampler();
        let buffer = &mut self.state.buffer;
        match self.state.pending.take() {
            Some(Pending::Replay(picks)) => {
                for (&i, score) in picks.iter().zip(&feedback.protagonist) {
                    buffer.update(i, score, &sampler);
                }
                true
            }
            Some(Pending::Fresh) | None => {
                for (level, score) in step.levels().iter().zip(&feedback.protagonist) {
                    buffer.insert(level.clone(), score, &sampler);
                }
                false
            }
            Some(Pending::Submitted) => {
                self.state.submissions.judge(
                    step.levels(),
                    &feedback.protagonist,
                    |name, level, flight| buffer.insert_submitted(name, level, flight, &sampler),
                );
                false
            }
        }
    }
}

impl LevelGenerator for Plr {
    fn method(&self) -> Method {
        Method::Plr
    }

    /// Levels from the buffer to learn from, or fresh ones to score; levels sent in from
    /// outside are scored first.
    fn propose(&mut self, rng: &mut SimRng) -> Result<Step> {
        if let Some(levels) = self.state.submissions.take() {
            self.state.pending = Some(Pending::Submitted);
            return Ok(Step::Rollout {
                levels,
                learn: false,
            });
        }
        let count = levels_per_proposal(self.envs, self.params.envs_per_level);
        let sampler = self.params.sampler();
        if self.state.buffer.replays(&sampler, rng) {
            let picks = self.state.buffer.sample(count, &sampler, rng);
            let levels = picks
                .iter()
                .map(|&i| self.state.buffer.level(i).clone())
                .collect();
            self.state.pending = Some(Pending::Replay(picks));
            Ok(Step::Rollout {
                levels,
                learn: true,
            })
        } else {
            let levels = (0..count)
                .map(|_| self.fresh_level(rng))
                .collect::<Result<_>>()?;
            self.state.pending = Some(Pending::Fresh);
            Ok(Step::Rollout {
                levels,
                learn: self.params.exploratory_updates != ExploratoryUpdates::None,
            })
        }
    }

    fn observe(&mut self, step: &Step, feedback: &Feedback, _rng: &mut SimRng) -> Result<()> {
        self.observe_replay(step, feedback);
        Ok(())
    }

    fn stats(&self) -> GeneratorStats {
        GeneratorStats {
            buffer_size: self.state.buffer.len(),
            buffer_mean_score: self.state.buffer.mean_score(),
        }
    }

    fn submit(&mut self, submission: Submission) -> Result<()> {
        self.state.submissions.push(submission);
        Ok(())
    }

    fn buffer_view(&self, top: usize) -> Option<BufferView> {
        let (buffer, submissions) = (&self.state.buffer, &self.state.submissions);
        Some(BufferView {
            method: Method::Plr,
            size: buffer.len(),
            capacity: self.params.capacity,
            mean_score: buffer.mean_score(),
            score_name: self.params.score.name(),
            top: buffer.best(top),
            queued: submissions.queued_names(),
            verdicts: submissions
                .verdicts()
                .iter()
                .map(|v| (v.clone(), buffer.holds_submitted(&v.level, &v.name)))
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
    use crate::ued::LevelScore;
    use crate::ued::score::outcomes;

    /// `n` different levels.
    fn levels(n: u64) -> Vec<Level> {
        (0..n)
            .map(|seed| quadseek_sim::level::generate(&SimConfig::default(), seed).unwrap())
            .collect()
    }

    #[test]
    fn learnability_scores_and_envs_sharing_a_level() {
        let params = PlrParams {
            score: ScoreFunction::Learnability,
            envs_per_level: 4,
            ..PlrParams::default()
        };
        let [a, b] = &levels(2)[..] else { panic!() };
        let mut buffer = LevelBuffer::default();
        assert!(buffer.insert(a.clone(), &outcomes(1, 1), &params.sampler()));
        assert_eq!(buffer.mean_score(), 0.25);
        // No episode finished: no score, not admitted (the references' −∞).
        assert!(!buffer.insert(b.clone(), &LevelScore::default(), &params.sampler()));
        assert_eq!(buffer.len(), 1);
        // Eight envs, four to a level: a proposal holds two levels.
        let mut plr = Plr::new(params, ParamRanges::default(), SimConfig::default(), 8);
        let step = plr.propose(&mut quadseek_sim::rng_from_seed(2)).unwrap();
        assert!(matches!(step, Step::Rollout { learn: false, .. }));
        assert_eq!(step.levels().len(), 2);
    }

    #[test]
    fn a_submitted_level_is_scored_next_and_offered_to_the_buffer_under_its_name() {
        let params = PlrParams {
            capacity: 2,
            min_fill: 0.0,
            replay_prob: 1.0,
            ..PlrParams::default()
        };
        let mut plr = Plr::new(params, ParamRanges::default(), SimConfig::default(), 8);
        let mut rng = quadseek_sim::rng_from_seed(4);
        let ours = levels(3).pop().unwrap();
        plr.submit(Submission {
            name: "mine".into(),
            level: ours.clone(),
        })
        .unwrap();
        assert_eq!(plr.buffer_view(4).unwrap().queued, ["mine"]);
        // Scored before anything else, without learning, whatever the replay coin says.
        let step = plr.propose(&mut rng).unwrap();
        assert_eq!(
            step,
            Step::Rollout {
                levels: vec![ours.clone()],
                learn: false
            }
        );
        let feedback = Feedback {
            protagonist: vec![outcomes(1, 3)],
            ..Feedback::default()
        };
        plr.observe(&step, &feedback, &mut rng).unwrap();
        let view = plr.buffer_view(4).unwrap();
        assert!(view.queued.is_empty());
        let (verdict, held) = &view.verdicts[0];
        assert!(verdict.admitted && *held);
        assert_eq!(
            (verdict.score, verdict.success_rate),
            (Some(0.1875), Some(0.25))
        );
        assert_eq!(view.top[0].submitted_as.as_deref(), Some("mine"));
        // The buffer's file names it, and reads back the same.
        let dir = std::env::temp_dir().join(format!("quadseek-plr-submit-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        plr.save(&dir).unwrap();
        let text = std::fs::read_to_string(dir.join(STATE_FILE)).unwrap();
        assert!(text.contains("\"submitted_as\": \"mine\""), "{text}");
        let mut back = Plr::new(params, ParamRanges::default(), SimConfig::default(), 8);
        back.load(&dir).unwrap();
        assert_eq!(back.state, plr.state);
        std::fs::remove_dir_all(&dir).unwrap();
        // Better-scored offers evict it, as any other level; the view says so.
        for (level, s) in levels(2).into_iter().zip([outcomes(2, 2), outcomes(2, 2)]) {
            plr.state.buffer.insert(level, &s, &params.sampler());
        }
        let view = plr.buffer_view(4).unwrap();
        assert!(
            view.verdicts[0].0.admitted && !view.verdicts[0].1,
            "{view:?}"
        );
    }

    #[test]
    fn a_level_on_which_no_episode_finished_is_not_admitted() {
        let mut plr = Plr::new(
            PlrParams::default(),
            ParamRanges::default(),
            SimConfig::default(),
            8,
        );
        let mut rng = quadseek_sim::rng_from_seed(4);
        let level = levels(1).pop().unwrap();
        plr.submit(Submission {
            name: "long".into(),
            level,
        })
        .unwrap();
        let step = plr.propose(&mut rng).unwrap();
        let feedback = Feedback {
            protagonist: vec![LevelScore::default()],
            ..Feedback::default()
        };
        plr.observe(&step, &feedback, &mut rng).unwrap();
        let (verdict, held) = &plr.buffer_view(4).unwrap().verdicts[0];
        assert!(!verdict.admitted && !held && verdict.score.is_none());
        assert!(plr.buffer().is_empty());
    }

    #[test]
    fn the_capacity_holds_jaxueds_share_of_the_proposed_levels() {
        let params = PlrParams::default();
        // JaxUED's own run: 30,000 updates of 32 envs × 256 steps, a level per env.
        let jaxued = PlrParams {
            envs_per_level: 1,
            ..params
        };
        assert_eq!(jaxued.capacity_for_budget(30_000 * 32 * 256, 32, 256), 4000);
        // Ours at 20 M steps: 1,220.7 proposals of 16 levels → 81.4.
        assert_eq!(params.capacity_for_budget(20_000_000, 64, 256), 81);
        // Never less than one proposal.
        assert_eq!(params.capacity_for_budget(100_000, 64, 256), 16);
    }
}
