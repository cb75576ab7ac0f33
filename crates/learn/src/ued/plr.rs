//! Robust prioritised level replay (PLR⊥, Jiang et al. 2021, "Replay-Guided Adversarial
//! Environment Design").
//!
//! A buffer of levels scored by their learning potential. Each iteration either replays
//! levels drawn from the buffer (and learns from them) or scores fresh random levels
//! *without* a gradient update (the "robust" part) and offers them to the buffer. Replay
//! draws mix rank prioritisation with temperature and staleness:
//! P = (1 − ρ)·P_score + ρ·P_stale, P_score ∝ (1 / rank)^(1/β). The buffer's clock,
//! eviction, duplicate check and scores over finished episodes are JaxUED's
//! (`level_sampler.py`, `examples/maze_plr.py`), checked line by line; ties share their
//! mean rank (the references break them by buffer index).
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

use anyhow::Result;
use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::LevelScore;
use super::config::MAX_LEVELS;
use super::dr::random_level;
use super::params::ParamRanges;
use super::score::max_option;
use super::submission::{BufferView, BufferedLevel, Submission, Submissions};
use super::{Feedback, GeneratorStats, LevelGenerator, Method, Step, levels_per_proposal};
use crate::agent::config::MAX_ENVS;
use crate::fsutil::{read_json, write_json};
use quadseek_sim::{ConfigError, Level, SimConfig, SimRng};

/// How a level's learning potential is scored.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ScoreFunction {
    /// Positive GAE advantage, averaged within each finished episode, then across them.
    PositiveValueLoss,
    /// The best return ever seen on the level minus V(s₀), over the finished episodes.
    MaxMc,
    /// p·(1 − p) of the success rate p (Rutherford et al. 2024, "No Regrets"). The others
    /// are in reward units, which grow with the distance a level makes the drone fly; a
    /// success rate does not depend on the level's size.
    Learnability,
}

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

impl ScoreFunction {
    /// How the curriculum view names it.
    pub fn name(self) -> &'static str {
        match self {
            ScoreFunction::PositiveValueLoss => "positive value loss",
            ScoreFunction::MaxMc => "MaxMC",
            ScoreFunction::Learnability => "learnability",
        }
    }
}

impl std::str::FromStr for ScoreFunction {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "pvl" | "positive_value_loss" => Ok(ScoreFunction::PositiveValueLoss),
            "maxmc" | "max_mc" => Ok(ScoreFunction::MaxMc),
            "learnability" => Ok(ScoreFunction::Learnability),
            _ => Err(format!(
                "score function: expected pvl, maxmc or learnability, got `{s}`"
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
        PlrParams {
            capacity: 4000,
            replay_prob: 0.8,
            temperature: 0.3,
            staleness: 0.3,
            min_fill: 0.5,
            score: ScoreFunction::Learnability,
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

    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::count("plr.capacity", self.capacity as u64, MAX_LEVELS)?;
        ConfigError::count("plr.envs_per_level", self.envs_per_level as u64, MAX_ENVS)?;
        ConfigError::fraction("plr.replay_prob", f64::from(self.replay_prob))?;
        ConfigError::fraction("plr.staleness", f64::from(self.staleness))?;
        ConfigError::fraction("plr.min_fill", f64::from(self.min_fill))?;
        ConfigError::positive("plr.temperature", f64::from(self.temperature))
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Entry {
    level: Level,
    /// `None` when no episode finished on the level the last time it was flown (the
    /// references' −∞): ranked last, replaced first.
    score: Option<f32>,
    /// Best discounted return seen on the level (MaxMC).
    max_return: Option<f32>,
    /// The buffer clock when the level was last drawn or offered.
    last_seen: u64,
    /// The name of a level sent in from outside ([`super::submission`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    submitted_as: Option<String>,
}

/// The scored levels.
///
/// Its clock is JaxUED's (`level_sampler.py`): one tick per level drawn and per level
/// offered, the level's timestamp set to the new time; re-scoring a replayed level does
/// not tick it. Staleness is the clock minus a level's timestamp.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LevelBuffer {
    entries: Vec<Entry>,
    clock: u64,
}

impl LevelBuffer {
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    pub fn level(&self, i: usize) -> &Level {
        &self.entries[i].level
    }

    /// The mean score of the levels that have one (0 for none).
    pub fn mean_score(&self) -> f32 {
        let scores: Vec<f32> = self.entries.iter().filter_map(|e| e.score).collect();
        if scores.is_empty() {
            return 0.0;
        }
        scores.iter().sum::<f32>() / scores.len() as f32
    }

    /// Replay probabilities: P = (1 − ρ)·P_score + ρ·P_stale, P_score ∝ (1 / rank)^(1/β)
    /// with tied scores sharing their mean rank, P_stale ∝ staleness (uniform while
    /// nothing is stale).
    pub fn probabilities(&self, params: &PlrParams) -> Vec<f32> {
        let n = self.entries.len();
        let scores: Vec<Option<f32>> = self.entries.iter().map(|e| e.score).collect();
        let by_score: Vec<f32> = mean_ranks(&scores)
            .iter()
            .map(|rank| (1.0 / rank).powf(1.0 / params.temperature))
            .collect();
        let score_sum: f32 = by_score.iter().sum();
        let stale: Vec<f32> = self
            .entries
            .iter()
            .map(|e| (self.clock - e.last_seen) as f32)
            .collect();
        let stale_sum: f32 = stale.iter().sum();
        (0..n)
            .map(|i| {
                let s = by_score[i] / score_sum;
                let c = if stale_sum > 0.0 {
                    stale[i] / stale_sum
                } else {
                    1.0 / n as f32
                };
                (1.0 - params.staleness) * s + params.staleness * c
            })
            .collect()
    }

    /// `count` indices drawn one after another (with replacement) from
    /// [`LevelBuffer::probabilities`], each draw ticking the clock, as JaxUED's scan of
    /// `sample_replay_level` does.
    pub fn sample(&mut self, count: usize, params: &PlrParams, rng: &mut SimRng) -> Vec<usize> {
        (0..count)
            .map(|_| {
                let p = self.probabilities(params);
                let u: f32 = rng.random();
                let mut acc = 0.0;
                let i = p
                    .iter()
                    .position(|&pi| {
                        acc += pi;
                        u < acc
                    })
                    .unwrap_or(p.len() - 1);
                self.clock += 1;
                self.entries[i].last_seen = self.clock;
                i
            })
            .collect()
    }

    /// Re-scores a level with what its latest flight says.
    fn update(&mut self, i: usize, score: &LevelScore, params: &PlrParams) {
        let e = &mut self.entries[i];
        e.max_return = max_option(e.max_return, score.max_discounted_return);
        e.score = level_score(score, e.max_return, params.score);
    }

    /// Offers a scored level; returns whether it is in the buffer now. As JaxUED's
    /// `insert` with its duplicate check: a level already held is re-scored in place;
    /// one on which no episode finished is not admitted; a full buffer gives up its level
    /// of the lowest replay probability (score and staleness mixed, `_get_next_idx`) when
    /// the newcomer's score is strictly higher.
    pub fn insert(&mut self, level: Level, score: &LevelScore, params: &PlrParams) -> bool {
        self.clock += 1;
        if let Some(i) = self.entries.iter().position(|e| e.level == level) {
            self.update(i, score, params);
            self.entries[i].last_seen = self.clock;
            return true;
        }
        let max_return = score.max_discounted_return;
        let Some(new_score) = level_score(score, max_return, params.score) else {
            return false;
        };
        let entry = Entry {
            level,
            score: Some(new_score),
            max_return,
            last_seen: self.clock,
            submitted_as: None,
        };
        if self.entries.len() < params.capacity {
            self.entries.push(entry);
            return true;
        }
        let p = self.probabilities(params);
        let slot = (0..p.len())
            .min_by(|&a, &b| p[a].total_cmp(&p[b]))
            .expect("a full buffer is not empty");
        if self.entries[slot].score.is_none_or(|s| new_score > s) {
            self.entries[slot] = entry;
            true
        } else {
            false
        }
    }

    /// The held entry of `level`.
    fn find(&self, level: &Level) -> Option<&Entry> {
        self.entries.iter().find(|e| &e.level == level)
    }

    /// Names a held level as sent in from outside.
    fn mark_submitted(&mut self, level: &Level, name: &str) {
        if let Some(e) = self.entries.iter_mut().find(|e| &e.level == level) {
            e.submitted_as = Some(name.to_owned());
        }
    }

    /// The `count` best-scored levels, best first.
    fn best(&self, count: usize) -> Vec<BufferedLevel> {
        let mut order: Vec<&Entry> = self.entries.iter().collect();
        order.sort_by(|a, b| best_first(a.score, b.score));
        order
            .into_iter()
            .take(count)
            .map(|e| BufferedLevel {
                level: e.level.clone(),
                score: e.score,
                submitted_as: e.submitted_as.clone(),
            })
            .collect()
    }
}

/// Best first, a missing score below every number.
fn best_first(a: Option<f32>, b: Option<f32>) -> std::cmp::Ordering {
    match (a, b) {
        (Some(a), Some(b)) => b.total_cmp(&a),
        (a, b) => b.is_some().cmp(&a.is_some()),
    }
}

/// The 1-based rank of each score, best first and missing scores last. Tied scores share
/// the mean of the ranks they span: learnability from a few envs takes only a few values,
/// and ranks broken by buffer index (JaxUED's stable argsort) would hand the top rank's
/// weight to whichever tied level came first.
fn mean_ranks(scores: &[Option<f32>]) -> Vec<f32> {
    let mut order: Vec<usize> = (0..scores.len()).collect();
    order.sort_by(|&a, &b| best_first(scores[a], scores[b]));
    let mut ranks = vec![0.0; scores.len()];
    let mut start = 0;
    while start < order.len() {
        let tied = order[start..]
            .iter()
            .take_while(|&&i| best_first(scores[i], scores[order[start]]).is_eq())
            .count();
        // The mean of ranks start + 1 ..= start + tied.
        let rank = start as f32 + (tied as f32 + 1.0) / 2.0;
        for &i in &order[start..start + tied] {
            ranks[i] = rank;
        }
        start += tied;
    }
    ranks
}

/// A level's score from its latest flight, `None` where no episode finished.
fn level_score(
    score: &LevelScore,
    max_return: Option<f32>,
    function: ScoreFunction,
) -> Option<f32> {
    match function {
        ScoreFunction::PositiveValueLoss => score.positive_value_loss(),
        ScoreFunction::MaxMc => max_return.and_then(|best| score.max_mc(best)),
        ScoreFunction::Learnability => score.learnability(),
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
    state: State,
}

impl Plr {
    pub fn new(params: PlrParams, ranges: ParamRanges, base: SimConfig, envs: usize) -> Plr {
        Plr {
            params,
            ranges,
            base,
            envs,
            state: State {
                buffer: LevelBuffer::default(),
                pending: None,
                submissions: Submissions::default(),
            },
        }
    }

    pub fn buffer(&self) -> &LevelBuffer {
        &self.state.buffer
    }

    pub fn params(&self) -> &PlrParams {
        &self.params
    }

    /// Whether the next proposal replays: the buffer is full enough and the coin says so.
    fn replays(&self, rng: &mut SimRng) -> bool {
        let filled =
            self.state.buffer.len() as f32 >= self.params.min_fill * self.params.capacity as f32;
        filled && !self.state.buffer.is_empty() && rng.random::<f32>() < self.params.replay_prob
    }

    /// Levels from the buffer to learn from, or fresh ones to score; levels sent in from
    /// outside are scored first.
    pub fn propose_plr(&mut self, rng: &mut SimRng) -> Result<Step> {
        if let Some(levels) = self.state.submissions.take() {
            self.state.pending = Some(Pending::Submitted);
            return Ok(Step::Rollout {
                levels,
                learn: false,
            });
        }
        let count = levels_per_proposal(self.envs, self.params.envs_per_level);
        if self.replays(rng) {
            let picks = self.state.buffer.sample(count, &self.params, rng);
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
                .map(|_| random_level(&self.ranges, &self.base, rng))
                .collect::<Result<_>>()?;
            self.state.pending = Some(Pending::Fresh);
            Ok(Step::Rollout {
                levels,
                learn: self.params.exploratory_updates != ExploratoryUpdates::None,
            })
        }
    }

    /// Scores the levels of the last proposal. Returns the replayed levels' indices for
    /// ACCEL to edit (empty after a fresh proposal).
    pub fn observe_plr(&mut self, step: &Step, feedback: &Feedback) -> Vec<usize> {
        match self.state.pending.take() {
            Some(Pending::Replay(picks)) => {
                for (&i, score) in picks.iter().zip(&feedback.protagonist) {
                    self.state.buffer.update(i, score, &self.params);
                }
                picks
            }
            Some(Pending::Fresh) | None => {
                self.admit(step.levels(), &feedback.protagonist);
                Vec::new()
            }
            Some(Pending::Submitted) => {
                let (buffer, params) = (&mut self.state.buffer, &self.params);
                self.state.submissions.judge(
                    step.levels(),
                    &feedback.protagonist,
                    |name, level, flight| {
                        let admitted = buffer.insert(level.clone(), flight, params);
                        if admitted {
                            buffer.mark_submitted(level, name);
                        }
                        let score = match buffer.find(level) {
                            Some(held) => held.score,
                            None => level_score(flight, flight.max_discounted_return, params.score),
                        };
                        (score, admitted)
                    },
                );
                Vec::new()
            }
        }
    }

    /// The buffer for the curriculum view, as `method` (PLR⊥ or ACCEL).
    pub fn view(&self, method: Method, top: usize) -> BufferView {
        let buffer = &self.state.buffer;
        let submissions = &self.state.submissions;
        BufferView {
            method,
            size: buffer.len(),
            capacity: self.params.capacity,
            mean_score: buffer.mean_score(),
            score_name: self.params.score.name(),
            top: buffer.best(top),
            queued: submissions.queued_names(),
            verdicts: submissions
                .verdicts()
                .iter()
                .map(|v| {
                    let held = buffer
                        .find(&v.level)
                        .is_some_and(|e| e.submitted_as.as_deref() == Some(v.name.as_str()));
                    (v.clone(), held)
                })
                .collect(),
        }
    }

    /// Whether a proposal is waiting for its feedback.
    pub fn has_pending(&self) -> bool {
        self.state.pending.is_some()
    }

    /// Offers scored levels to the buffer.
    pub fn admit(&mut self, levels: &[Level], scores: &[LevelScore]) {
        for (level, score) in levels.iter().zip(scores) {
            self.state.buffer.insert(level.clone(), score, &self.params);
        }
    }

    pub fn save_state(&self, dir: &Path) -> Result<()> {
        write_json(&dir.join(STATE_FILE), &self.state)
    }

    pub fn load_state(&mut self, dir: &Path) -> Result<()> {
        self.state = read_json(&dir.join(STATE_FILE))?;
        Ok(())
    }
}

impl LevelGenerator for Plr {
    fn method(&self) -> Method {
        Method::Plr
    }

    fn propose(&mut self, rng: &mut SimRng) -> Result<Step> {
        self.propose_plr(rng)
    }

    fn observe(&mut self, step: &Step, feedback: &Feedback, _rng: &mut SimRng) -> Result<()> {
        self.observe_plr(step, feedback);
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
        Some(self.view(Method::Plr, top))
    }

    fn save(&self, dir: &Path) -> Result<()> {
        self.save_state(dir)
    }

    fn load(&mut self, dir: &Path) -> Result<()> {
        self.load_state(dir)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ued::score::outcomes;

    /// A score whose MaxMC is `ret` (no steps, so the critic's start value is 0).
    fn scored(ret: f32) -> LevelScore {
        let mut s = LevelScore::default();
        s.add_episode(false, ret);
        s
    }

    /// `n` different levels.
    fn levels(n: u64) -> Vec<Level> {
        (0..n)
            .map(|seed| quadseek_sim::level::generate(&SimConfig::default(), seed).unwrap())
            .collect()
    }

    fn close(p: &[f32], expected: &[f32]) {
        for (a, b) in p.iter().zip(expected) {
            assert!((a - b).abs() < 1e-6, "{p:?} against {expected:?}");
        }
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
        assert!(buffer.insert(a.clone(), &outcomes(1, 1), &params));
        assert_eq!(buffer.mean_score(), 0.25);
        // No episode finished: no score, not admitted (the references' −∞).
        assert!(!buffer.insert(b.clone(), &LevelScore::default(), &params));
        assert_eq!(buffer.len(), 1);
        // Eight envs, four to a level: a proposal holds two levels.
        let mut plr = Plr::new(params, ParamRanges::default(), SimConfig::default(), 8);
        let step = plr
            .propose_plr(&mut quadseek_sim::rng_from_seed(2))
            .unwrap();
        assert!(matches!(step, Step::Rollout { learn: false, .. }));
        assert_eq!(step.levels().len(), 2);
    }

    #[test]
    fn rank_prioritisation_and_staleness_mix() {
        let params = PlrParams {
            capacity: 3,
            temperature: 1.0,
            staleness: 0.0,
            score: ScoreFunction::MaxMc,
            ..PlrParams::default()
        };
        let all = levels(5);
        let mut buffer = LevelBuffer::default();
        for (level, ret) in all.iter().zip([1.0, 3.0, 2.0]) {
            assert!(buffer.insert(level.clone(), &scored(ret), &params));
        }
        // Scores 1, 3, 2 → ranks 3, 1, 2 → weights 1/3, 1, 1/2 over 11/6.
        close(
            &buffer.probabilities(&params),
            &[2.0 / 11.0, 6.0 / 11.0, 3.0 / 11.0],
        );
        // Full, it offers up its least likely level, which a newcomer must outscore.
        assert!(!buffer.insert(all[3].clone(), &scored(0.5), &params));
        assert!(buffer.insert(all[4].clone(), &scored(5.0), &params));
        assert_eq!(buffer.len(), 3);
        assert!((buffer.mean_score() - 10.0 / 3.0).abs() < 1e-6);
        // Every offer ticked the clock: five offers, the levels stamped 5, 2 and 3.
        assert_eq!(buffer.clock, 5);
        let stale = PlrParams {
            staleness: 1.0,
            ..params
        };
        close(&buffer.probabilities(&stale), &[0.0, 0.6, 0.4]);
    }

    #[test]
    fn tied_levels_share_their_mean_rank_and_are_drawn_equally() {
        let params = PlrParams {
            temperature: 1.0,
            staleness: 0.0,
            ..PlrParams::default()
        };
        let mut buffer = LevelBuffer::default();
        // Learnability 3/16, 1/4, 1/4, 0: ranks 3, 1.5, 1.5, 4.
        for (level, (s, f)) in levels(4).into_iter().zip([(1, 3), (2, 2), (1, 1), (0, 2)]) {
            assert!(buffer.insert(level, &outcomes(s, f), &params));
        }
        let weights = [1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0, 1.0 / 4.0];
        let sum: f32 = weights.iter().sum();
        close(&buffer.probabilities(&params), &weights.map(|w| w / sum));
        let mut rng = quadseek_sim::rng_from_seed(7);
        let mut counts = [0u32; 4];
        for i in buffer.sample(20_000, &params, &mut rng) {
            counts[i] += 1;
        }
        let (a, b) = (f64::from(counts[1]), f64::from(counts[2]));
        assert!(
            (a - b).abs() / (a + b) < 0.03,
            "tied levels drawn {counts:?}"
        );
        // One tick per draw; the last drawn level is stamped with the time.
        assert_eq!(buffer.clock, 4 + 20_000);
        assert!(buffer.entries.iter().any(|e| e.last_seen == buffer.clock));
    }

    #[test]
    fn a_full_buffer_replaces_its_least_likely_level_not_its_lowest_score() {
        let params = PlrParams {
            capacity: 2,
            temperature: 1.0,
            staleness: 0.9,
            score: ScoreFunction::MaxMc,
            ..PlrParams::default()
        };
        let all = levels(4);
        let mut buffer = LevelBuffer::default();
        buffer.insert(all[0].clone(), &scored(0.1), &params);
        buffer.insert(all[1].clone(), &scored(0.9), &params);
        // Level 0 has waited ten ticks, level 1 was just drawn: level 1 is least likely.
        buffer.clock = 10;
        buffer.entries[0].last_seen = 0;
        buffer.entries[1].last_seen = 10;
        let p = buffer.probabilities(&params);
        assert!(p[1] < p[0], "{p:?}");
        // 0.5 beats level 0's score but not level 1's, whose place it would take.
        assert!(!buffer.insert(all[2].clone(), &scored(0.5), &params));
        assert!(buffer.insert(all[3].clone(), &scored(0.95), &params));
        assert_eq!(buffer.level(0), &all[0]);
        assert_eq!(buffer.level(1), &all[3]);
    }

    #[test]
    fn a_level_offered_again_is_rescored_in_place() {
        let params = PlrParams::default();
        let all = levels(2);
        let mut buffer = LevelBuffer::default();
        buffer.insert(all[0].clone(), &outcomes(2, 2), &params);
        buffer.insert(all[1].clone(), &outcomes(1, 3), &params);
        assert!(buffer.insert(all[0].clone(), &outcomes(4, 0), &params));
        assert_eq!(buffer.len(), 2);
        assert_eq!(buffer.entries[0].score, Some(0.0));
        assert_eq!(buffer.entries[0].last_seen, 3);
        // Flown again without finishing an episode, it has no score and ranks last.
        buffer.update(1, &LevelScore::default(), &params);
        assert_eq!(buffer.entries[1].score, None);
        assert_eq!(mean_ranks(&[None, Some(0.0)]), [2.0, 1.0]);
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
        assert_eq!(plr.view(Method::Plr, 4).queued, ["mine"]);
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
        let view = plr.view(Method::Plr, 4);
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
        plr.save_state(&dir).unwrap();
        let text = std::fs::read_to_string(dir.join(STATE_FILE)).unwrap();
        assert!(text.contains("\"submitted_as\": \"mine\""), "{text}");
        let mut back = Plr::new(params, ParamRanges::default(), SimConfig::default(), 8);
        back.load_state(&dir).unwrap();
        assert_eq!(back.state, plr.state);
        std::fs::remove_dir_all(&dir).unwrap();
        // Better-scored offers evict it, as any other level; the view says so.
        for (level, s) in levels(2).into_iter().zip([outcomes(2, 2), outcomes(2, 2)]) {
            plr.state.buffer.insert(level, &s, &params);
        }
        let view = plr.view(Method::Plr, 4);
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
        let (verdict, held) = &plr.view(Method::Plr, 4).verdicts[0];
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
