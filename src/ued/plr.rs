//! Robust prioritised level replay (PLR⊥, Jiang et al. 2021, "Replay-Guided Adversarial
//! Environment Design").
//!
//! A buffer of levels scored by their learning potential. Each iteration either replays
//! levels drawn from the buffer (and learns from them) or scores fresh random levels
//! *without* a gradient update (the "robust" part) and admits them when they beat the
//! buffer's worst. Replay draws mix rank prioritisation with temperature and staleness:
//! P = (1 − ρ)·P_score + ρ·P_stale, P_score ∝ (1 / rank)^(1/β).
//!
//! Defaults are JaxUED's (`examples/maze_plr.py`) and minimax's PLR settings: capacity
//! 4000, replay probability 0.8, temperature 0.3, staleness 0.3, replay only once the
//! buffer is half full. Their MaxMC score does not carry over, and is replaced by
//! learnability, with four envs to a level so that one cycle sees several attempts: MaxMC
//! is in reward units, our reward is dense and grows with the distance flown, so MaxMC
//! ranks large, sparse levels first. PLR⊥ drifted to 2.4–3.3 % density and reached 84.9 %
//! on the grid (3 seeds), ACCEL 54.5 %; with learnability 92.8 % and 95.9 %.

use std::path::Path;

use anyhow::Result;
use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::LevelScore;
use super::dr::random_level;
use super::params::ParamRanges;
use super::{Feedback, GeneratorStats, LevelGenerator, Method, Step, levels_per_proposal};
use crate::fsutil::{read_json, write_json};
use crate::sim::{ConfigError, Level, SimConfig, SimRng};

/// How a level's learning potential is scored.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ScoreFunction {
    /// Mean positive GAE advantage over the rollout.
    PositiveValueLoss,
    /// Mean of (best return ever seen on the level − V(s)) over the rollout.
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

impl PlrParams {
    pub fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::at_least_one("plr.capacity", self.capacity as u64)?;
        ConfigError::at_least_one("plr.envs_per_level", self.envs_per_level as u64)?;
        ConfigError::fraction("plr.replay_prob", f64::from(self.replay_prob))?;
        ConfigError::fraction("plr.staleness", f64::from(self.staleness))?;
        ConfigError::fraction("plr.min_fill", f64::from(self.min_fill))?;
        ConfigError::positive("plr.temperature", f64::from(self.temperature))
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Entry {
    level: Level,
    score: f32,
    /// Best discounted return seen on the level (MaxMC).
    max_return: Option<f32>,
    /// The buffer clock when the level was last scored.
    last_seen: u64,
}

/// The scored levels.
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

    pub fn mean_score(&self) -> f32 {
        if self.entries.is_empty() {
            return 0.0;
        }
        self.entries.iter().map(|e| e.score).sum::<f32>() / self.entries.len() as f32
    }

    /// Replay probabilities: rank-prioritised scores mixed with staleness.
    pub fn probabilities(&self, params: &PlrParams) -> Vec<f32> {
        let n = self.entries.len();
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| self.entries[b].score.total_cmp(&self.entries[a].score));
        let mut by_score = vec![0.0f32; n];
        for (rank, &i) in order.iter().enumerate() {
            by_score[i] = (1.0 / (rank + 1) as f32).powf(1.0 / params.temperature);
        }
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

    /// `count` indices drawn (with replacement) from [`LevelBuffer::probabilities`].
    pub fn sample(&self, count: usize, params: &PlrParams, rng: &mut SimRng) -> Vec<usize> {
        let p = self.probabilities(params);
        (0..count)
            .map(|_| {
                let u: f32 = rng.random();
                let mut acc = 0.0;
                p.iter()
                    .position(|&pi| {
                        acc += pi;
                        u < acc
                    })
                    .unwrap_or(p.len() - 1)
            })
            .collect()
    }

    /// Re-scores a replayed level.
    fn update(&mut self, i: usize, score: &LevelScore, params: &PlrParams) {
        let e = &mut self.entries[i];
        e.max_return = max_option(e.max_return, score.max_discounted_return);
        e.score = level_score(score, e.max_return, params.score);
        e.last_seen = self.clock;
    }

    /// Admits a new level if there is room or it beats the worst; returns whether it did.
    pub fn insert(&mut self, level: Level, score: &LevelScore, params: &PlrParams) -> bool {
        let max_return = score.max_discounted_return;
        let entry = Entry {
            score: level_score(score, max_return, params.score),
            level,
            max_return,
            last_seen: self.clock,
        };
        if self.entries.len() < params.capacity {
            self.entries.push(entry);
            return true;
        }
        let worst = (0..self.entries.len())
            .min_by(|&a, &b| self.entries[a].score.total_cmp(&self.entries[b].score))
            .expect("a full buffer is not empty");
        if entry.score > self.entries[worst].score {
            self.entries[worst] = entry;
            true
        } else {
            false
        }
    }

    fn tick(&mut self) {
        self.clock += 1;
    }
}

fn max_option(a: Option<f32>, b: Option<f32>) -> Option<f32> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (a, b) => a.or(b),
    }
}

/// A level's score from one rollout on it.
fn level_score(score: &LevelScore, max_return: Option<f32>, function: ScoreFunction) -> f32 {
    match function {
        ScoreFunction::PositiveValueLoss => score.positive_value_loss(),
        // Without a finished episode the critic's own estimate stands in for the return.
        ScoreFunction::MaxMc => max_return.unwrap_or(score.mean_value()) - score.mean_value(),
        ScoreFunction::Learnability => score.learnability().unwrap_or(0.0),
    }
}

/// What the last proposal was, so that its feedback lands in the right place.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
enum Pending {
    Fresh,
    Replay(Vec<usize>),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct State {
    buffer: LevelBuffer,
    pending: Option<Pending>,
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

    /// Levels from the buffer to learn from, or fresh ones to score.
    pub fn propose_plr(&mut self, rng: &mut SimRng) -> Result<Step> {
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
        self.state.buffer.tick();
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

    /// A score whose MaxMC is `ret` (no steps, so the critic's mean value is 0).
    fn scored(ret: f32) -> LevelScore {
        let mut s = LevelScore::default();
        s.add_episode(false, ret);
        s
    }

    #[test]
    fn learnability_scores_and_envs_sharing_a_level() {
        let params = PlrParams {
            score: ScoreFunction::Learnability,
            envs_per_level: 4,
            ..PlrParams::default()
        };
        let level = crate::sim::level::generate(&SimConfig::default(), 1).unwrap();
        let mut buffer = LevelBuffer::default();
        // One success and one env that never finished: p = 1/2.
        let mut half = LevelScore::default();
        half.add_episode(true, 10.0);
        half.stalled = 1;
        buffer.insert(level.clone(), &half, &params);
        assert_eq!(buffer.mean_score(), 0.25);
        // Eight envs, four to a level: a proposal holds two levels.
        let mut plr = Plr::new(params, ParamRanges::default(), SimConfig::default(), 8);
        let step = plr.propose_plr(&mut crate::sim::rng_from_seed(2)).unwrap();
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
        let level = crate::sim::level::generate(&SimConfig::default(), 1).unwrap();
        let mut buffer = LevelBuffer::default();
        for ret in [1.0, 3.0, 2.0] {
            assert!(buffer.insert(level.clone(), &scored(ret), &params));
        }
        // Scores 1, 3, 2 → ranks 3, 1, 2 → weights 1/3, 1, 1/2 over 11/6.
        let p = buffer.probabilities(&params);
        let expected = [2.0 / 11.0, 6.0 / 11.0, 3.0 / 11.0];
        for (a, b) in p.iter().zip(expected) {
            assert!((a - b).abs() < 1e-6, "{p:?}");
        }
        // A full buffer admits only what beats its worst, replacing it.
        assert!(!buffer.insert(level.clone(), &scored(0.5), &params));
        assert!(buffer.insert(level.clone(), &scored(5.0), &params));
        assert_eq!(buffer.len(), 3);
        assert!((buffer.mean_score() - 10.0 / 3.0).abs() < 1e-6);
        // Pure staleness favours what has waited longest.
        buffer.tick();
        buffer.tick();
        buffer.entries[1].last_seen = 2;
        let stale = PlrParams {
            staleness: 1.0,
            ..params
        };
        let p = buffer.probabilities(&stale);
        assert_eq!(p[1], 0.0);
        assert!(
            (p[0] - 0.5).abs() < 1e-6 && (p[2] - 0.5).abs() < 1e-6,
            "{p:?}"
        );
    }
}
