//! The scored levels of PLR⊥ and ACCEL, as JaxUED's `LevelSampler`
//! (`level_sampler.py`): levels are inserted with a score and re-scored after each flight;
//! each proposal either replays levels drawn from the buffer or flies new ones. Replay
//! draws mix rank prioritisation with temperature and staleness:
//! P = (1 − ρ)·P_score + ρ·P_stale, P_score ∝ (1 / rank)^(1/β). The buffer's clock,
//! eviction, duplicate check and scores over finished episodes are JaxUED's
//! (`level_sampler.py`, `examples/maze_plr.py`), checked line by line; ties share their
//! mean rank (the references break them by buffer index).

use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::LevelScore;
use super::score::max_option;
use super::submission::BufferedLevel;
use quadseek_sim::{Level, SimRng};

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

/// What the buffer's draws, admissions and evictions depend on: the part of
/// [`super::plr::PlrParams`] that JaxUED's `LevelSampler` takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SamplerParams {
    /// Levels the buffer holds.
    pub capacity: usize,
    pub replay_prob: f32,
    pub temperature: f32,
    pub staleness: f32,
    /// Fraction of the capacity filled before replay starts.
    pub min_fill: f32,
    pub score: ScoreFunction,
}

/// JaxUED's and minimax's PLR settings, scored by learnability ([`super::plr`] says why).
impl Default for SamplerParams {
    fn default() -> Self {
        SamplerParams {
            capacity: 4000,
            replay_prob: 0.8,
            temperature: 0.3,
            staleness: 0.3,
            min_fill: 0.5,
            score: ScoreFunction::Learnability,
        }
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

    /// Whether the next proposal replays (JaxUED's `sample_replay_decision`): the buffer
    /// is filled to `min_fill` of its capacity and a coin of `replay_prob` says so; the coin
    /// is drawn only once the buffer is filled.
    pub fn replays(&self, params: &SamplerParams, rng: &mut SimRng) -> bool {
        let filled = self.len() as f32 >= params.min_fill * params.capacity as f32;
        filled && !self.is_empty() && rng.random::<f32>() < params.replay_prob
    }

    /// Replay probabilities: P = (1 − ρ)·P_score + ρ·P_stale, P_score ∝ (1 / rank)^(1/β)
    /// with tied scores sharing their mean rank, P_stale ∝ staleness (uniform while
    /// nothing is stale).
    pub fn probabilities(&self, params: &SamplerParams) -> Vec<f32> {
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
    pub fn sample(&mut self, count: usize, params: &SamplerParams, rng: &mut SimRng) -> Vec<usize> {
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
    pub fn update(&mut self, i: usize, score: &LevelScore, params: &SamplerParams) {
        let e = &mut self.entries[i];
        e.max_return = max_option(e.max_return, score.max_discounted_return);
        e.score = level_score(score, e.max_return, params.score);
    }

    /// Offers a scored level; returns whether it is in the buffer now. As JaxUED's
    /// `insert` with its duplicate check: a level already held is re-scored in place;
    /// one on which no episode finished is not admitted; a full buffer gives up its level
    /// of the lowest replay probability (score and staleness mixed, `_get_next_idx`) when
    /// the newcomer's score is strictly higher.
    pub fn insert(&mut self, level: Level, score: &LevelScore, params: &SamplerParams) -> bool {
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

    /// Offers a level sent in from outside as [`LevelBuffer::insert`] does, naming it
    /// `name` if it is admitted. Returns its score (the held one where the buffer already
    /// had the level, else its flight's) and whether it was admitted.
    pub fn insert_submitted(
        &mut self,
        name: &str,
        level: &Level,
        flight: &LevelScore,
        params: &SamplerParams,
    ) -> (Option<f32>, bool) {
        let admitted = self.insert(level.clone(), flight, params);
        if admitted && let Some(e) = self.entries.iter_mut().find(|e| &e.level == level) {
            e.submitted_as = Some(name.to_owned());
        }
        let score = match self.find(level) {
            Some(held) => held.score,
            None => level_score(flight, flight.max_discounted_return, params.score),
        };
        (score, admitted)
    }

    /// Whether the buffer holds `level` as sent in under `name`.
    pub fn holds_submitted(&self, level: &Level, name: &str) -> bool {
        self.find(level)
            .is_some_and(|e| e.submitted_as.as_deref() == Some(name))
    }

    /// The `count` best-scored levels, best first.
    pub fn best(&self, count: usize) -> Vec<BufferedLevel> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ued::score::outcomes;
    use quadseek_sim::SimConfig;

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
    fn rank_prioritisation_and_staleness_mix() {
        let params = SamplerParams {
            capacity: 3,
            temperature: 1.0,
            staleness: 0.0,
            score: ScoreFunction::MaxMc,
            ..SamplerParams::default()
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
        let stale = SamplerParams {
            staleness: 1.0,
            ..params
        };
        close(&buffer.probabilities(&stale), &[0.0, 0.6, 0.4]);
    }

    #[test]
    fn tied_levels_share_their_mean_rank_and_are_drawn_equally() {
        let params = SamplerParams {
            temperature: 1.0,
            staleness: 0.0,
            ..SamplerParams::default()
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
        let params = SamplerParams {
            capacity: 2,
            temperature: 1.0,
            staleness: 0.9,
            score: ScoreFunction::MaxMc,
            ..SamplerParams::default()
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
        let params = SamplerParams::default();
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
}
