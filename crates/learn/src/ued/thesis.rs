//! The thesis's method (sections 2.7 and 4.3, Algorithms 7 and 13).
//!
//! A pre-trained antagonist and a fresh protagonist. The difficulty (size and obstacle
//! count) starts small with one obstacle. Each iteration draws levels of the current
//! difficulty that A* can solve (three layouts, then one obstacle fewer): `eval_episodes`
//! of them which both agents fly once, greedily (eq. 4.5) and without learning, and one
//! per env — "this set of environments" — which both then train on for `train_episodes`
//! episodes. Regret = antagonist's discounted return − the protagonist's, per evaluation
//! level. A median regret at or above the threshold makes the next iteration easier (one
//! obstacle fewer); otherwise, once the protagonist's success factor reaches the target,
//! harder: one obstacle more up to the maximum density, then width and height each grow
//! by a random factor in [increase_min, increase_max] and the count restarts at one.
//! After `tries` iterations without a change the configuration changes at the same
//! difficulty: a new aspect ratio with the same area and obstacle count.

use std::path::Path;

use crate::error::Result;
use serde::{Deserialize, Serialize};

use super::LevelScore;
use super::designed_conditions::{design, sample_point};
use super::limits::MAX_EPISODES;
use super::params::{LevelParams, ParamRanges, feasible_level_lowering, uniform};
use super::{Feedback, LevelGenerator, Method, Step, load_state, median, save_state};
use quadseek_sim::bounds::{MAX_PLACEMENT_TRIES, MAX_WORLD_SIDE};
use quadseek_sim::level::Structure;
use quadseek_sim::{ConfigError, Level, SimConfig, SimRng};

/// The thesis method's flags.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ThesisParams {
    /// SF: the protagonist's success factor that lets difficulty grow.
    pub target_sf: f32,
    /// E_train: episodes each agent trains on a level per iteration.
    pub train_episodes: u32,
    /// E_val: evaluation episodes (one level each) of each agent per iteration.
    pub eval_episodes: u32,
    /// REGRET: median regret (discounted return) at or above which difficulty drops.
    pub regret_threshold: f32,
    /// Iterations at one difficulty before the configuration changes.
    pub tries: u32,
    /// Layouts tried before an obstacle is removed (the thesis: three).
    pub placement_tries: u32,
    pub increase_min: f32,
    pub increase_max: f32,
    /// The first level's size.
    pub start_width: f32,
    pub start_height: f32,
}

impl Default for ThesisParams {
    /// The thesis gives the procedure but not its numbers; these keep an iteration short
    /// (a few hundred episodes) and let the size reach the grid's largest within a few
    /// million steps.
    fn default() -> Self {
        ThesisParams {
            target_sf: 0.8,
            train_episodes: 200,
            eval_episodes: 10,
            regret_threshold: 20.0,
            tries: 10,
            placement_tries: 3,
            increase_min: 1.1,
            increase_max: 1.4,
            start_width: 250.0,
            start_height: 200.0,
        }
    }
}

impl ThesisParams {
    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::fraction("thesis.target_sf", f64::from(self.target_sf))?;
        let (episodes, tries) = (MAX_EPISODES, u64::from(MAX_PLACEMENT_TRIES));
        let train = u64::from(self.train_episodes);
        ConfigError::count("thesis.train_episodes", train, episodes)?;
        ConfigError::count(
            "thesis.eval_episodes",
            u64::from(self.eval_episodes),
            episodes,
        )?;
        ConfigError::count("thesis.tries", u64::from(self.tries), tries)?;
        ConfigError::count(
            "thesis.placement_tries",
            u64::from(self.placement_tries),
            tries,
        )?;
        let r = self.regret_threshold;
        ConfigError::check(r.is_finite(), "thesis.regret_threshold", || {
            format!("must be a finite number, got {r}")
        })?;
        let (lo, hi) = (self.increase_min, self.increase_max);
        ConfigError::check(lo >= 1.0, "thesis.increase_min", || {
            format!("must be at least 1, got {lo}")
        })?;
        ConfigError::check(hi.is_finite() && lo <= hi, "thesis.increase_max", || {
            format!("must be a finite number of at least increase_min ({lo}), got {hi}")
        })?;
        for (field, side) in [
            ("thesis.start_width", self.start_width),
            ("thesis.start_height", self.start_height),
        ] {
            ConfigError::positive(field, f64::from(side))?;
            ConfigError::check(side <= MAX_WORLD_SIDE, field, || {
                format!("must be at most {MAX_WORLD_SIDE} px, got {side}")
            })?;
        }
        Ok(())
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct State {
    difficulty: LevelParams,
    iterations_here: u32,
}

pub struct ThesisCurriculum {
    params: ThesisParams,
    ranges: ParamRanges,
    base: SimConfig,
    envs: usize,
    state: State,
}

const STATE_FILE: &str = "curriculum.json";

impl ThesisCurriculum {
    pub fn new(
        params: ThesisParams,
        ranges: ParamRanges,
        base: SimConfig,
        envs: usize,
    ) -> ThesisCurriculum {
        ThesisCurriculum {
            state: State {
                difficulty: LevelParams {
                    width: params.start_width,
                    height: params.start_height,
                    obstacles: 1,
                    structure: Structure::default(),
                    conditions: None,
                },
                iterations_here: 0,
            },
            params,
            ranges,
            base,
            envs,
        }
    }

    pub fn difficulty(&self) -> LevelParams {
        self.state.difficulty
    }

    fn set(&mut self, difficulty: LevelParams) {
        self.state.difficulty = difficulty;
        self.state.iterations_here = 0;
    }

    /// Same area and obstacle count, a new aspect ratio within the ranges.
    fn reshape(&mut self, rng: &mut SimRng) {
        let mut d = self.state.difficulty;
        let area = d.width * d.height;
        let aspect = uniform(rng, self.ranges.min_aspect, self.ranges.max_aspect);
        d.width = (area / aspect)
            .sqrt()
            .clamp(self.ranges.min_width, self.ranges.max_width);
        d.height = area / d.width;
        self.set(d);
    }

    /// A feasible level of the current difficulty; three blocked layouts in a row lower
    /// the difficulty itself by an obstacle.
    fn draw(&mut self, rng: &mut SimRng) -> Result<Level> {
        let level = feasible_level_lowering(
            &self.state.difficulty,
            &self.base,
            self.params.placement_tries,
            rng,
        )?;
        self.state.difficulty.obstacles = level
            .obstacles()
            .len()
            .max(1)
            .min(self.state.difficulty.obstacles);
        if !self.ranges.designs_conditions() {
            return Ok(level);
        }
        // The schedule sets the layout's difficulty; the conditions are drawn over their
        // whole space, so both agents train under them.
        let space = &self.ranges.conditions;
        design(level, space, &sample_point(space, rng))
    }

    fn easier(&mut self) {
        let mut d = self.state.difficulty;
        d.obstacles = d.obstacles.saturating_sub(1).max(1);
        self.set(d);
    }

    fn harder(&mut self, rng: &mut SimRng) {
        let mut d = self.state.difficulty;
        let size = self.base.object_size();
        if d.obstacles < self.ranges.max_obstacles(d.width, d.height, size) {
            d.obstacles += 1;
        } else {
            let max_height = self.ranges.max_width * self.ranges.max_aspect;
            let (lo, hi) = (self.params.increase_min, self.params.increase_max);
            d.width = (d.width * uniform(rng, lo, hi)).min(self.ranges.max_width);
            d.height = (d.height * uniform(rng, lo, hi)).min(max_height);
            d.obstacles = 1;
        }
        self.set(d);
    }
}

impl LevelGenerator for ThesisCurriculum {
    fn method(&self) -> Method {
        Method::Thesis
    }

    fn propose(&mut self, rng: &mut SimRng) -> Result<Step> {
        let eval_levels = (0..self.params.eval_episodes)
            .map(|_| self.draw(rng))
            .collect::<Result<_>>()?;
        let train_levels = (0..self.envs)
            .map(|_| self.draw(rng))
            .collect::<Result<_>>()?;
        Ok(Step::EvaluateThenTrain {
            eval_levels,
            train_levels,
            train_episodes: self.params.train_episodes,
        })
    }

    fn observe(&mut self, _step: &Step, feedback: &Feedback, rng: &mut SimRng) -> Result<()> {
        let mut total = LevelScore::default();
        feedback.protagonist.iter().for_each(|s| total.merge(s));
        let sf = total.success_factor().unwrap_or(0.0);
        if median(&feedback.regret) >= self.params.regret_threshold {
            self.easier();
        } else if sf >= self.params.target_sf {
            self.harder(rng);
        } else {
            self.state.iterations_here += 1;
            if self.state.iterations_here >= self.params.tries {
                self.reshape(rng);
            }
        }
        Ok(())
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

    fn feedback(success: bool, regret: f32) -> Feedback {
        let mut score = LevelScore::default();
        score.add_episode(success, 0.0);
        Feedback {
            protagonist: vec![score],
            antagonist: vec![score],
            regret: vec![regret],
        }
    }

    fn all_levels(step: &Step) -> Vec<Level> {
        let Step::EvaluateThenTrain {
            eval_levels,
            train_levels,
            ..
        } = step
        else {
            panic!("the thesis evaluates then trains")
        };
        eval_levels.iter().chain(train_levels).cloned().collect()
    }

    #[test]
    fn only_feasible_levels_reach_the_agents() {
        // A tiny, crowded world: many layouts block the way, so the A* check must reject
        // them (and drop an obstacle when three layouts in a row fail).
        let base = SimConfig::default();
        let params = ThesisParams {
            start_width: 200.0,
            start_height: 120.0,
            eval_episodes: 5,
            ..ThesisParams::default()
        };
        let ranges = ParamRanges {
            max_density: 0.3,
            ..ParamRanges::default()
        };
        let mut rng = quadseek_sim::rng_from_seed(8);
        let mut lowered = false;
        for obstacles in [4, 6, 7] {
            let mut c = ThesisCurriculum::new(params, ranges, base.clone(), 16);
            c.state.difficulty.obstacles = obstacles;
            let levels = all_levels(&c.propose(&mut rng).unwrap());
            assert_eq!(levels.len(), 21);
            for level in &levels {
                assert!(
                    quadseek_sim::level::feasible(level),
                    "an infeasible level was proposed"
                );
            }
            lowered |= c.difficulty().obstacles < obstacles;
        }
        assert!(lowered, "the crowded layouts were never lowered");
    }

    #[test]
    fn difficulty_follows_density_then_size() {
        let base = SimConfig::default();
        let ranges = ParamRanges {
            max_density: 0.075,
            ..ParamRanges::default()
        };
        let mut c = ThesisCurriculum::new(ThesisParams::default(), ranges, base, 4);
        let mut rng = quadseek_sim::rng_from_seed(1);
        let step = c.propose(&mut rng).unwrap();
        for level in all_levels(&step) {
            assert_eq!(
                (level.width(), level.height(), level.obstacles().len()),
                (250.0, 200.0, 1)
            );
        }
        // Succeeding with low regret adds obstacles up to 7.5 % of 250×200 (3 of 32²)…
        for expected in [2, 3] {
            c.observe(&step, &feedback(true, 0.0), &mut rng).unwrap();
            assert_eq!(c.difficulty().obstacles, expected);
        }
        // …then grows the world and restarts at one obstacle.
        c.observe(&step, &feedback(true, 0.0), &mut rng).unwrap();
        let d = c.difficulty();
        assert_eq!(d.obstacles, 1);
        assert!(d.width >= 275.0 && d.width <= 350.0, "{d:?}");
        assert!(d.height >= 220.0 && d.height <= 280.0, "{d:?}");
        // High regret removes an obstacle (never below one).
        c.observe(&step, &feedback(true, 100.0), &mut rng).unwrap();
        assert_eq!(c.difficulty().obstacles, 1);
        c.state.difficulty.obstacles = 2;
        c.observe(&step, &feedback(true, 100.0), &mut rng).unwrap();
        assert_eq!(c.difficulty().obstacles, 1);
        // Failing without regret keeps the difficulty; after `tries` iterations the shape
        // changes, keeping the area and the count.
        let before = c.difficulty();
        for _ in 0..ThesisParams::default().tries - 1 {
            c.observe(&step, &feedback(false, 0.0), &mut rng).unwrap();
            assert_eq!(c.difficulty(), before);
        }
        c.observe(&step, &feedback(false, 0.0), &mut rng).unwrap();
        let after = c.difficulty();
        assert_ne!(after, before);
        assert_eq!(after.obstacles, before.obstacles);
        assert!((after.width * after.height - before.width * before.height).abs() < 1.0);
    }
}
