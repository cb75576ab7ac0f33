//! PAIRED (Dennis et al. 2020, "Emergent Complexity and Zero-shot Transfer via
//! Unsupervised Environment Design").
//!
//! An adversary proposes levels; protagonist and antagonist both train on them; the
//! adversary is rewarded with the regret ([`regret`], dcd's estimate). Our adversary emits the
//! level's *parameters* rather than placing tiles one by one: an MLP
//! ([`CategoricalHeads`]) maps a random noise vector (the paper's z) to three categorical heads — width, aspect ratio and
//! obstacle density bins over the shared ranges — and the layout is placed at random.
//! Where the ranges hold structured families, five more heads choose the family, the wall
//! count and bins of the wall length, the door width and the cup depth; where the run
//! designs conditions, one more head per axis of their space chooses its bin (the wind's
//! size and direction, the gusts, the kicks, each sensor noise, the latency, the obstacles'
//! motion and speed).
//! One proposal is a one-step episode, so the adversary learns by REINFORCE with a running
//! regret baseline, an entropy bonus and gradient clipping, on our Adam. Where a layout
//! cannot hold every obstacle asked for, the adversary is credited with the density bin
//! it got, so that it learns what its levels are, not what it wished them to be.
//!
//! The budget counts the protagonist's steps only, as dcd's (`train.py`: `num_updates`
//! from `num_env_steps` over the student's steps), so that its protagonist trains as long
//! as domain randomisation's ([`super::BudgetCounts`]).

use std::path::Path;

use crate::error::{Context, LearnError, Result};
use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::designed_conditions::conditions_at;
use super::limits::MAX_BINS;
use super::params::{LevelParams, ParamRanges, place};
use super::{Feedback, LevelGenerator, LevelScore, Method, Step, load_state, save_state};
use crate::agent::categorical::CategoricalHeads;
use crate::agent::config::MAX_WIDTH;
use crate::agent::policy::sample_log_probs;
use quadseek_sim::level::{Family, Structure};
use quadseek_sim::{CONDITION_AXES, ConfigError, Level, SimConfig, SimRng};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairedParams {
    pub noise_dim: usize,
    pub hidden: usize,
    pub learning_rate: f64,
    pub entropy_coef: f32,
    pub max_grad_norm: f32,
    pub width_bins: usize,
    pub aspect_bins: usize,
    pub density_bins: usize,
    /// Bins of the wall length, door width and cup depth of structured levels.
    #[serde(default = "default_structure_bins")]
    pub structure_bins: usize,
    /// Bins of each axis of the designed conditions.
    #[serde(default = "default_condition_bins")]
    pub condition_bins: usize,
}

fn default_structure_bins() -> usize {
    4
}

fn default_condition_bins() -> usize {
    5
}

impl Default for PairedParams {
    /// The paper's adversary uses a noise vector of 50 for a 15×15 grid of tiles; ours
    /// chooses three numbers, so 8 dimensions and one hidden layer of 32 suffice.
    /// Learning rate and gradient clipping follow the paper's PPO (1e-4 is too slow for
    /// REINFORCE at one sample per level; 1e-3 here), entropy 0.01 keeps it exploring.
    fn default() -> Self {
        PairedParams {
            noise_dim: 8,
            hidden: 32,
            learning_rate: 1e-3,
            entropy_coef: 0.01,
            max_grad_norm: 0.5,
            width_bins: 12,
            aspect_bins: 5,
            density_bins: 8,
            structure_bins: default_structure_bins(),
            condition_bins: default_condition_bins(),
        }
    }
}

impl PairedParams {
    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        let width = MAX_WIDTH as u64;
        ConfigError::count("paired.noise_dim", self.noise_dim as u64, width)?;
        ConfigError::count("paired.hidden", self.hidden as u64, width)?;
        ConfigError::count("paired.width_bins", self.width_bins as u64, MAX_BINS)?;
        ConfigError::count("paired.aspect_bins", self.aspect_bins as u64, MAX_BINS)?;
        ConfigError::count("paired.density_bins", self.density_bins as u64, MAX_BINS)?;
        ConfigError::count(
            "paired.structure_bins",
            self.structure_bins as u64,
            MAX_BINS,
        )?;
        ConfigError::count(
            "paired.condition_bins",
            self.condition_bins as u64,
            MAX_BINS,
        )?;
        ConfigError::positive("paired.learning_rate", self.learning_rate)?;
        let e = self.entropy_coef;
        ConfigError::check(e >= 0.0, "paired.entropy_coef", || {
            format!("must not be negative, got {e}")
        })?;
        ConfigError::positive("paired.max_grad_norm", f64::from(self.max_grad_norm))
    }

    /// Width, aspect and density; family, walls, wall length, door and cup depth where
    /// `ranges` hold structured families; and a bin of each designed condition.
    fn heads(&self, ranges: &ParamRanges) -> Vec<usize> {
        let mut heads = vec![self.width_bins, self.aspect_bins, self.density_bins];
        if structured(ranges) {
            let b = self.structure_bins;
            let walls = ranges.structure.max_walls as usize;
            heads.extend([ranges.families.list().len(), walls, b, b, b]);
        }
        heads.extend(ranges.conditions.axes().map(|_| self.condition_bins));
        heads
    }
}

/// Whether levels of `ranges` may have walls.
fn structured(ranges: &ParamRanges) -> bool {
    ranges.families.list() != [Family::Squares]
}

/// The density head's index in a choice.
const DENSITY: usize = 2;
/// The family head's index in a structured choice.
const FAMILY: usize = 3;
/// The structure's heads in a structured choice.
const STRUCTURE_HEADS: usize = 5;

/// What the adversary chose, kept until the regret comes back.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
struct Pending {
    noise: Vec<f32>,
    /// One index per head and row.
    choices: Vec<Vec<u32>>,
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
struct State {
    baseline: f32,
    updates: u64,
    pending: Option<Pending>,
}

const WEIGHTS_FILE: &str = "adversary.safetensors";
/// Name prefix of the adversary's weights in [`WEIGHTS_FILE`].
const WEIGHTS_PREFIX: &str = "adversary";
const STATE_FILE: &str = "adversary.json";

pub struct Paired {
    params: PairedParams,
    ranges: ParamRanges,
    base: SimConfig,
    envs: usize,
    adversary: CategoricalHeads,
    state: State,
}

/// The centre of bin `i` of `n` over [lo, hi].
fn bin_centre(i: u32, n: usize, lo: f32, hi: f32) -> f32 {
    lo + (hi - lo) * (i as f32 + 0.5) / n as f32
}

impl Paired {
    pub fn new(
        params: PairedParams,
        ranges: ParamRanges,
        base: SimConfig,
        envs: usize,
        rng: &mut SimRng,
    ) -> Result<Paired> {
        let adversary = CategoricalHeads::new(
            params.noise_dim,
            params.hidden,
            &params.heads(&ranges),
            params.learning_rate,
            rng,
        )?;
        Ok(Paired {
            params,
            ranges,
            base,
            envs,
            adversary,
            state: State::default(),
        })
    }

    fn params_of(&self, choice: &[u32]) -> LevelParams {
        let r = &self.ranges;
        let p = &self.params;
        let (w, a, d) = (choice[0], choice[1], choice[DENSITY]);
        let width = bin_centre(w, p.width_bins, r.min_width, r.max_width);
        let height = width * bin_centre(a, p.aspect_bins, r.min_aspect, r.max_aspect);
        let density = bin_centre(d, p.density_bins, 0.0, r.max_density);
        let mut params = r.params_at(width, height, density, self.base.object_size());
        let conditions_from = match structured(r) {
            true => FAMILY + STRUCTURE_HEADS,
            false => FAMILY,
        };
        if let [family, walls, length, door, depth] = choice[FAMILY..conditions_from] {
            let s = &r.structure;
            let bin = |i, lo, hi| bin_centre(i, p.structure_bins, lo, hi);
            params.structure = Structure {
                family: r.families.list()[family as usize],
                walls: walls + 1,
                wall_length: bin(length, s.min_wall_length, s.max_wall_length),
                door: bin(door, s.min_door, s.max_door),
                cup_depth: bin(depth, s.min_cup_depth, s.max_cup_depth),
            };
        }
        if r.designs_conditions() {
            let mut point = [0.0; CONDITION_AXES];
            for (axis, &bin) in r.conditions.axes().zip(&choice[conditions_from..]) {
                point[axis.index()] = bin_centre(bin, p.condition_bins, 0.0, 1.0);
            }
            params.conditions = Some(conditions_at(&r.conditions, &point));
        }
        params
    }

    /// The density bin of `squares` squares in `level`.
    fn density_bin(&self, squares: usize, level: &Level) -> u32 {
        let density = LevelParams {
            obstacles: squares,
            ..LevelParams::of_level(level)
        }
        .density(self.base.object_size());
        let bins = self.params.density_bins;
        let bin = (density / self.ranges.max_density * bins as f32).floor();
        (bin.max(0.0) as usize).min(bins - 1) as u32
    }

    /// REINFORCE on the regrets of the pending proposal.
    fn learn(&mut self, regret: &[f32]) -> Result<()> {
        let Some(pending) = self.state.pending.take() else {
            return Ok(());
        };
        let rows = pending.choices.len();
        if regret.len() != rows {
            return Err(LearnError::Usage(format!(
                "expected {rows} regrets, got {}",
                regret.len()
            )));
        }
        let mean = regret.iter().sum::<f32>() / rows as f32;
        let advantages: Vec<f32> = regret.iter().map(|r| r - self.state.baseline).collect();
        self.adversary
            .reinforce(
                &pending.noise,
                &pending.choices,
                advantages,
                self.params.entropy_coef,
                self.params.max_grad_norm,
            )
            .context("the PAIRED adversary's update")?;
        self.state.baseline = if self.state.updates == 0 {
            mean
        } else {
            0.9 * self.state.baseline + 0.1 * mean
        };
        self.state.updates += 1;
        Ok(())
    }
}

/// PAIRED's regret estimate on a level, as dcd's `adversarial_runner.py` computes it: the
/// antagonist's best discounted return minus the protagonist's mean, each 0 where the
/// agent finished no episode, clipped at 0 (dcd and minimax clip, JaxUED does not). Regret
/// is never negative by definition; an estimate below 0 only says that the antagonist
/// fell behind, and paying the adversary less the further it fell behind would steer it
/// by the antagonist's mistakes.
pub fn regret(protagonist: &LevelScore, antagonist: &LevelScore) -> f32 {
    let best = antagonist.max_discounted_return.unwrap_or(0.0);
    let mean = protagonist.mean_discounted_return().unwrap_or(0.0);
    (best - mean).max(0.0)
}

/// A standard normal draw (Box–Muller).
fn normal(rng: &mut SimRng) -> f32 {
    let u1: f32 = rng.random::<f32>().max(f32::MIN_POSITIVE);
    let u2: f32 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f32::consts::TAU * u2).cos()
}

impl LevelGenerator for Paired {
    fn method(&self) -> Method {
        Method::Paired
    }

    fn propose(&mut self, rng: &mut SimRng) -> Result<Step> {
        let rows = self.envs;
        let noise: Vec<f32> = (0..rows * self.params.noise_dim)
            .map(|_| normal(rng))
            .collect();
        let log_probs = self.adversary.log_probs(&noise, rows)?;
        let heads = self.params.heads(&self.ranges);
        let mut choices = Vec::with_capacity(rows);
        let mut levels = Vec::with_capacity(rows);
        for row in &log_probs {
            let mut start = 0;
            let mut choice: Vec<u32> = heads
                .iter()
                .map(|&n| {
                    start += n;
                    sample_log_probs(&row[start - n..start], rng)
                })
                .collect();
            let asked = self.params_of(&choice);
            let level = place(asked, &self.base, rng)?;
            let squares = level.obstacles().iter().filter(|o| !o.is_wall()).count();
            if squares < asked.obstacles {
                choice[DENSITY] = self.density_bin(squares, &level);
            }
            // Walls dropped for want of room: credited as squares where it may ask for them.
            let families = self.ranges.families.list();
            let plain = families.iter().position(|&f| f == Family::Squares);
            if let (Some(plain), Some(family)) = (plain, choice.get_mut(FAMILY))
                && asked.structure.family != Family::Squares
                && squares == level.obstacles().len()
            {
                *family = plain as u32;
            }
            levels.push(level);
            choices.push(choice);
        }
        self.state.pending = Some(Pending { noise, choices });
        Ok(Step::Adversarial { levels })
    }

    fn observe(&mut self, _step: &Step, feedback: &Feedback, _rng: &mut SimRng) -> Result<()> {
        self.learn(&feedback.regret)
    }

    fn save(&self, dir: &Path) -> Result<()> {
        self.adversary
            .save(&dir.join(WEIGHTS_FILE), WEIGHTS_PREFIX)?;
        save_state(dir, STATE_FILE, &self.state)
    }

    fn load(&mut self, dir: &Path) -> Result<()> {
        self.adversary
            .load(&dir.join(WEIGHTS_FILE), WEIGHTS_PREFIX)?;
        load_state(dir, STATE_FILE, &mut self.state)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_adversary_learns_to_propose_what_it_is_rewarded_for() {
        let base = SimConfig::default();
        let mut rng = quadseek_sim::rng_from_seed(4);
        let params = PairedParams {
            learning_rate: 0.02,
            ..PairedParams::default()
        };
        let mut paired = Paired::new(params, ParamRanges::default(), base, 32, &mut rng).unwrap();
        let widest =
            |step: &Step| step.levels().iter().filter(|l| l.width() > 700.0).count() as f32 / 32.0;
        let first = paired.propose(&mut rng).unwrap();
        let before = widest(&first);
        let ranges = ParamRanges::default();
        for _ in 0..10 {
            for level in paired.propose(&mut rng).unwrap().levels() {
                assert!(level.validate(32.0).is_ok(), "an invalid level");
                assert!(level.width() >= ranges.min_width && level.width() <= ranges.max_width);
                assert!(
                    level.density() <= ranges.max_density + 1e-3,
                    "{}",
                    level.density()
                );
            }
        }
        let reward =
            |step: &Step| -> Vec<f32> { step.levels().iter().map(|l| l.width() / 100.0).collect() };
        let mut step = first;
        for _ in 0..150 {
            let feedback = Feedback {
                regret: reward(&step),
                ..Feedback::default()
            };
            paired.observe(&step, &feedback, &mut rng).unwrap();
            step = paired.propose(&mut rng).unwrap();
        }
        let after = widest(&step);
        assert!(after > before + 0.3, "wide levels {before} → {after}");
        // A save and load round-trips the adversary.
        let dir = std::env::temp_dir().join(format!("quadseek-paired-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        paired.save(&dir).unwrap();
        let mut copy = Paired::new(
            params,
            ParamRanges::default(),
            SimConfig::default(),
            32,
            &mut rng,
        )
        .unwrap();
        copy.load(&dir).unwrap();
        let mut a = quadseek_sim::rng_from_seed(9);
        let mut b = quadseek_sim::rng_from_seed(9);
        assert_eq!(
            paired.propose(&mut a).unwrap(),
            copy.propose(&mut b).unwrap()
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn with_families_the_adversary_chooses_walls_and_learns_them() {
        let ranges = ParamRanges {
            families: "squares,rooms".parse().unwrap(),
            ..ParamRanges::default()
        };
        let params = PairedParams {
            learning_rate: 0.02,
            ..PairedParams::default()
        };
        let mut rng = quadseek_sim::rng_from_seed(2);
        let base = SimConfig::default();
        let mut paired = Paired::new(params, ranges, base, 32, &mut rng).unwrap();
        let walled = |step: &Step| {
            step.levels()
                .iter()
                .filter(|l| l.obstacles().iter().any(|o| o.is_wall()))
                .count() as f32
                / 32.0
        };
        let mut step = paired.propose(&mut rng).unwrap();
        let before = walled(&step);
        assert!(step.levels().iter().all(|l| l.validate(32.0).is_ok()));
        for _ in 0..100 {
            let regret = step
                .levels()
                .iter()
                .map(|l| l.obstacles().iter().filter(|o| o.is_wall()).count() as f32)
                .collect();
            let feedback = Feedback {
                regret,
                ..Feedback::default()
            };
            paired.observe(&step, &feedback, &mut rng).unwrap();
            step = paired.propose(&mut rng).unwrap();
        }
        let after = walled(&step);
        assert!(after > before + 0.2, "walled levels {before} → {after}");
    }

    #[test]
    fn regret_is_dcds_clipped_estimate() {
        let outcomes = |returns: &[(bool, f32)]| {
            let mut s = LevelScore::default();
            returns.iter().for_each(|&(ok, r)| s.add_episode(ok, r));
            s
        };
        let protagonist = outcomes(&[(true, 10.0), (false, -2.0)]);
        let antagonist = outcomes(&[(true, 12.0), (false, 0.0)]);
        // The antagonist's best (12) minus the protagonist's mean (4).
        assert_eq!(regret(&protagonist, &antagonist), 8.0);
        // A protagonist ahead of the antagonist's best: 10 − 11, clipped.
        assert_eq!(regret(&outcomes(&[(true, 11.0)]), &protagonist), 0.0);
        // An agent that finished nothing contributes 0.
        let nothing = LevelScore::default();
        assert_eq!(regret(&nothing, &antagonist), 12.0);
        assert_eq!(regret(&protagonist, &nothing), 0.0);
    }

    #[test]
    fn the_adversary_is_credited_with_the_density_it_got() {
        // Densities up to 90 % in small levels: the upper bins cannot be placed.
        let ranges = ParamRanges {
            min_width: 250.0,
            max_width: 300.0,
            max_density: 0.9,
            ..ParamRanges::default()
        };
        let mut rng = quadseek_sim::rng_from_seed(5);
        let base = SimConfig::default();
        let mut paired = Paired::new(PairedParams::default(), ranges, base, 32, &mut rng).unwrap();
        let step = paired.propose(&mut rng).unwrap();
        let pending = paired.state.pending.clone().unwrap();
        let bins = paired.params.density_bins as f32;
        for (choice, level) in pending.choices.iter().zip(step.levels()) {
            let density = LevelParams::of_level(level).density(32.0);
            let lower_edge = ranges.max_density * choice[2] as f32 / bins;
            assert!(
                density >= lower_edge - 1e-6,
                "credited bin {} for a density of {density}",
                choice[2]
            );
        }
        let mean_bin = pending
            .choices
            .iter()
            .map(|c| c[DENSITY] as f32)
            .sum::<f32>()
            / 32.0;
        assert!(
            mean_bin < 3.0,
            "the bins asked for, not those got: {mean_bin}"
        );
    }
}
