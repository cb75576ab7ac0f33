//! ACCEL (Parker-Holder et al. 2022, "Evolving Curricula with Regret-Based Environment
//! Design"): PLR⊥ whose replayed levels are then edited, and the edits scored (without
//! learning) and offered to the buffer, so difficulty grows from levels at the frontier.
//!
//! An edit is one of: move, add or remove an obstacle, move the target, move the start,
//! resize the world; and where the ranges hold structured families, add, remove, move,
//! lengthen (or shorten) or turn by 90° a wall segment. `num_edits` = 5 follows JaxUED's
//! maze example. An edited level must still be a valid level; an edit that breaks it is
//! redrawn. Where the run designs conditions, each edit also takes a small step along one of
//! their axes ([`designed_conditions::step_point`]), and the fresh levels start calm
//! ([`AccelStart`], [`Plr::starting_calm`]): the paper's curricula "start simple but become
//! increasingly complex", and the conditions grow only where the edits' regret leads.

use std::path::Path;

use crate::error::Result;
use rand::RngExt;

use super::designed_conditions::{self, design, point_of};
use super::params::{ParamRanges, uniform};
use super::plr::{Plr, PlrParams};
use super::submission::{BufferView, Submission};
use super::{Feedback, GeneratorStats, LevelGenerator, Method, Step, load_state, save_state};
use quadseek_sim::level::{Family, Obstacle, Structure, build_walls};
use quadseek_sim::{Level, LevelDraft, SimConfig, SimRng};

/// Where ACCEL's fresh levels start, where the run designs conditions.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AccelStart {
    /// At the calm end of every axis, the edits adding the conditions: the paper's
    /// curricula that "start simple".
    #[default]
    Calm,
    /// Drawn from the whole space, as DR's levels are (minimax's fresh levels).
    Drawn,
}

impl AccelStart {
    /// What runs written before the choice existed did.
    fn before_the_choice() -> AccelStart {
        AccelStart::Drawn
    }
}

impl std::str::FromStr for AccelStart {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "calm" => Ok(AccelStart::Calm),
            "drawn" => Ok(AccelStart::Drawn),
            _ => Err(format!("ACCEL's start: expected calm or drawn, got `{s}`")),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AccelParams {
    pub num_edits: u32,
    /// The conditions of the fresh levels, where the run designs them.
    #[serde(default = "AccelStart::before_the_choice")]
    pub start: AccelStart,
}

impl Default for AccelParams {
    fn default() -> Self {
        AccelParams {
            num_edits: 5,
            start: AccelStart::Calm,
        }
    }
}

/// Tries per edit before it is skipped.
const EDIT_TRIES: u32 = 20;

pub struct Accel {
    plr: Plr,
    /// Whether the edits are learned from, not only scored.
    learn_from_edits: bool,
    params: AccelParams,
    ranges: ParamRanges,
    base: SimConfig,
    /// Levels replayed last iteration, to edit in this one.
    to_edit: Vec<Level>,
}

const STATE_FILE: &str = "accel.json";

impl Accel {
    pub fn new(
        plr: PlrParams,
        params: AccelParams,
        ranges: ParamRanges,
        base: SimConfig,
        envs: usize,
    ) -> Accel {
        Accel {
            learn_from_edits: plr.learns_from_edits(),
            plr: match params.start {
                AccelStart::Calm => Plr::new(plr, ranges, base.clone(), envs).starting_calm(),
                AccelStart::Drawn => Plr::new(plr, ranges, base.clone(), envs),
            },
            base,
            params,
            ranges,
            to_edit: Vec::new(),
        }
    }
}

/// `level` with `edits` random edits, each kept only if the level stays valid, and each
/// stepping its conditions where `ranges` design them.
pub fn edit_level(
    level: &Level,
    edits: u32,
    ranges: &ParamRanges,
    base: &SimConfig,
    rng: &mut SimRng,
) -> Result<Level> {
    let object_size = base.object_size();
    let space = &ranges.conditions;
    let mut point = match ranges.designs_conditions() {
        true => Some(point_of(level, space, base)?),
        false => None,
    };
    let mut out = level.clone();
    for _ in 0..edits {
        for _ in 0..EDIT_TRIES {
            let mut candidate = out.to_draft();
            apply_edit(&mut candidate, ranges, object_size, rng);
            if let Ok(edited) = candidate.build_for(object_size) {
                out = edited;
                break;
            }
        }
        if let Some(point) = &mut point {
            designed_conditions::step_point(space, point, rng);
        }
    }
    match point {
        Some(point) => design(out, space, &point),
        None => Ok(out),
    }
}

fn random_point(level: &LevelDraft, object_size: f32, rng: &mut SimRng) -> (f32, f32) {
    let h = object_size / 2.0;
    (
        uniform(rng, h, level.width - h),
        uniform(rng, h, level.height - h),
    )
}

/// A random wall segment of `level`, if it has one.
fn pick_wall(level: &LevelDraft, rng: &mut SimRng) -> Option<usize> {
    let walls: Vec<usize> = (0..level.obstacles.len())
        .filter(|&i| level.obstacles[i].is_wall())
        .collect();
    (!walls.is_empty()).then(|| walls[rng.random_range(0..walls.len())])
}

fn apply_edit(level: &mut LevelDraft, ranges: &ParamRanges, object_size: f32, rng: &mut SimRng) {
    // The wall edits only where walls are asked for, so that squares-only runs draw as
    // they always did.
    let structured = ranges.families.list() != [Family::Squares];
    let kinds: u8 = if structured { 11 } else { 6 };
    match rng.random_range(0..kinds) {
        0 if !level.obstacles.is_empty() => {
            let i = rng.random_range(0..level.obstacles.len());
            let (x, y) = random_point(level, object_size, rng);
            (level.obstacles[i].x, level.obstacles[i].y) = (x, y);
        }
        1 if level.obstacles.len()
            < ranges.max_obstacles(level.width, level.height, object_size) =>
        {
            let (x, y) = random_point(level, object_size, rng);
            level.obstacles.push(Obstacle {
                x,
                y,
                w: object_size,
                h: object_size,
                motion: None,
            });
        }
        2 if !level.obstacles.is_empty() => {
            let i = rng.random_range(0..level.obstacles.len());
            level.obstacles.swap_remove(i);
        }
        3 => (level.target.x, level.target.y) = random_point(level, object_size, rng),
        4 => {
            (level.drone.x, level.drone.y) = random_point(level, object_size, rng);
            level.drone.angle_deg = uniform(rng, 0.0, 360.0);
        }
        5 => {
            // Resize by up to ±10 % within the ranges; what falls outside is dropped by
            // validation and the edit redrawn.
            let f = uniform(rng, 0.9, 1.1);
            level.width = (level.width * f).clamp(ranges.min_width, ranges.max_width);
            level.height = (level.height * f).clamp(
                ranges.min_width * ranges.min_aspect,
                ranges.max_width * ranges.max_aspect,
            );
        }
        6 => {
            let r = &ranges.structure;
            let segment = Structure {
                family: Family::Walls,
                walls: 1,
                wall_length: uniform(rng, r.min_wall_length, r.max_wall_length),
                ..Structure::default()
            };
            let walls = build_walls(level.width, level.height, &segment, rng);
            level.obstacles.extend(walls);
        }
        7 => {
            if let Some(i) = pick_wall(level, rng) {
                level.obstacles.swap_remove(i);
            }
        }
        8 => {
            if let Some(i) = pick_wall(level, rng) {
                let (x, y) = random_point(level, object_size, rng);
                (level.obstacles[i].x, level.obstacles[i].y) = (x, y);
            }
        }
        9 => {
            if let Some(i) = pick_wall(level, rng) {
                let o = &mut level.obstacles[i];
                let f = uniform(rng, 0.7, 1.4);
                if o.w > o.h {
                    o.w *= f;
                } else {
                    o.h *= f;
                }
            }
        }
        10 => {
            if let Some(i) = pick_wall(level, rng) {
                let o = &mut level.obstacles[i];
                (o.w, o.h) = (o.h, o.w);
            }
        }
        _ => {}
    }
}

impl LevelGenerator for Accel {
    fn method(&self) -> Method {
        Method::Accel
    }

    fn propose(&mut self, rng: &mut SimRng) -> Result<Step> {
        if self.to_edit.is_empty() {
            return self.plr.propose(rng);
        }
        let levels = std::mem::take(&mut self.to_edit)
            .iter()
            .map(|l| edit_level(l, self.params.num_edits, &self.ranges, &self.base, rng))
            .collect::<Result<_>>()?;
        Ok(Step::Rollout {
            levels,
            learn: self.learn_from_edits,
        })
    }

    fn observe(&mut self, step: &Step, feedback: &Feedback, _rng: &mut SimRng) -> Result<()> {
        // Replayed levels are edited next; the edits, proposed here and not by PLR, are
        // offered to the buffer as its fresh levels are.
        if self.plr.observe_replay(step, feedback) {
            self.to_edit = step.levels().to_vec();
        }
        Ok(())
    }

    fn stats(&self) -> GeneratorStats {
        self.plr.stats()
    }

    fn submit(&mut self, submission: Submission) -> Result<()> {
        self.plr.submit(submission)
    }

    fn buffer_view(&self, top: usize) -> Option<BufferView> {
        let view = self.plr.buffer_view(top)?;
        Some(BufferView {
            method: Method::Accel,
            ..view
        })
    }

    fn save(&self, dir: &Path) -> Result<()> {
        self.plr.save(dir)?;
        save_state(dir, STATE_FILE, &self.to_edit)
    }

    fn load(&mut self, dir: &Path) -> Result<()> {
        self.plr.load(dir)?;
        load_state(dir, STATE_FILE, &mut self.to_edit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ued::LevelScore;
    use crate::ued::plr::ExploratoryUpdates;

    #[test]
    fn a_submitted_level_goes_into_the_replay_buffer_and_is_not_edited() {
        let base = SimConfig::default();
        let mut accel = Accel::new(
            PlrParams::default(),
            AccelParams::default(),
            ParamRanges::default(),
            base.clone(),
            8,
        );
        let mut rng = quadseek_sim::rng_from_seed(3);
        let level = quadseek_sim::level::generate(&base, 5).unwrap();
        accel
            .submit(Submission {
                name: "mine".into(),
                level: level.clone(),
            })
            .unwrap();
        let step = accel.propose(&mut rng).unwrap();
        assert_eq!(step.levels(), std::slice::from_ref(&level));
        let feedback = Feedback {
            protagonist: vec![crate::ued::score::outcomes(1, 1)],
            ..Feedback::default()
        };
        accel.observe(&step, &feedback, &mut rng).unwrap();
        let view = accel.buffer_view(8).unwrap();
        assert_eq!(view.method, Method::Accel);
        assert_eq!(view.top[0].level, level);
        assert!(view.verdicts[0].1, "held");
        assert!(
            accel.to_edit.is_empty(),
            "scored, not replayed: nothing to edit"
        );
    }

    #[test]
    fn edits_keep_levels_valid_and_change_them() {
        let base = SimConfig::default();
        let ranges = ParamRanges::default();
        let mut rng = quadseek_sim::rng_from_seed(3);
        let level = quadseek_sim::level::generate(&base, 5).unwrap();
        let mut changed = 0;
        for _ in 0..50 {
            let edited = edit_level(&level, 5, &ranges, &base, &mut rng).unwrap();
            assert!(edited.validate(base.object_size()).is_ok());
            assert!(edited.width() >= ranges.min_width && edited.width() <= ranges.max_width);
            changed += usize::from(edited != level);
        }
        assert!(
            changed >= 45,
            "only {changed} of 50 edits changed the level"
        );
    }

    #[test]
    fn fresh_levels_start_calm_and_the_edits_add_conditions() {
        let base = SimConfig::default()
            .edited(|d| d.motion.dynamics = quadseek_sim::Dynamics::Quadrotor)
            .unwrap();
        let ranges = ParamRanges {
            conditions: quadseek_sim::RandomisedConditions::wide(base.motion().dynamics)
                .without_airframe(),
            ..ParamRanges::default()
        };
        let mut accel = Accel::new(
            PlrParams::default(),
            AccelParams::default(),
            ranges,
            base.clone(),
            8,
        );
        let mut rng = quadseek_sim::rng_from_seed(5);
        // The buffer is empty: PLR⊥ draws fresh levels, every one calm.
        let step = accel.propose(&mut rng).unwrap();
        // Calm: every disturbance off (the obstacles' speed is moot while none moves).
        let calm = |level: &Level| {
            let c = *level.config_for(&base).unwrap().conditions();
            [
                c.wind_mean_x,
                c.wind_mean_y,
                c.wind_turbulence,
                c.kick_probability,
                c.kick_force,
                c.lidar_noise,
                c.lidar_dropout,
                c.lidar_spurious,
                c.position_noise,
                c.heading_noise_deg,
                c.observation_latency as f32,
                c.obstacle_motion,
            ]
            .iter()
            .all(|&v| v == 0.0)
        };
        for level in step.levels() {
            assert!(level.conditions().is_some(), "designed, if calm");
            assert!(calm(level));
        }
        // Five edits of a calm level step its conditions off calm.
        let edited = edit_level(&step.levels()[0], 5, &ranges, &base, &mut rng).unwrap();
        assert!(!calm(&edited));
        // Started from drawn levels, it draws them from the whole space, as PLR⊥ does.
        let drawn = AccelParams {
            start: AccelStart::Drawn,
            ..AccelParams::default()
        };
        let mut accel = Accel::new(PlrParams::default(), drawn, ranges, base.clone(), 8);
        let step = accel.propose(&mut rng).unwrap();
        assert!(step.levels().iter().all(|level| !calm(level)));
        // A run written before the choice keeps its drawn start.
        let old: AccelParams = serde_json::from_str(r#"{"num_edits": 5}"#).unwrap();
        assert_eq!(old, drawn);
        assert_eq!("calm".parse(), Ok(AccelStart::Calm));
        assert!(
            "empty"
                .parse::<AccelStart>()
                .unwrap_err()
                .contains("calm or drawn")
        );
    }

    #[test]
    fn structured_ranges_edit_walls_too() {
        let base = SimConfig::default();
        let ranges = ParamRanges {
            families: "walls".parse().unwrap(),
            ..ParamRanges::default()
        };
        let mut rng = quadseek_sim::rng_from_seed(3);
        let walls = |l: &Level| -> Vec<Obstacle> {
            l.obstacles()
                .iter()
                .copied()
                .filter(Obstacle::is_wall)
                .collect()
        };
        let structure = Structure {
            family: Family::Walls,
            ..Structure::default()
        };
        let generator = quadseek_sim::GeneratorConfig {
            structure,
            ..*base.generator()
        };
        let level = quadseek_sim::level::generate_structured(&generator, 5).unwrap();
        let (mut grown, mut shrunk, mut reshaped) = (0, 0, 0);
        for _ in 0..100 {
            let edited = edit_level(&level, 1, &ranges, &base, &mut rng).unwrap();
            assert!(edited.validate(base.object_size()).is_ok());
            let (before, after) = (walls(&level), walls(&edited));
            grown += usize::from(after.len() > before.len());
            shrunk += usize::from(after.len() < before.len());
            reshaped += usize::from(
                after.len() == before.len()
                    && after
                        .iter()
                        .zip(&before)
                        .any(|(a, b)| (a.w, a.h) != (b.w, b.h)),
            );
        }
        assert!(
            grown > 0 && shrunk > 0 && reshaped > 0,
            "{grown} {shrunk} {reshaped}"
        );
    }

    /// ACCEL's cycle is fresh → replay → edit → replay → edit; PLR⊥ learns from the
    /// replays only, `fresh` also from the first step, `all` from every step.
    #[test]
    fn which_steps_learn() {
        for exploratory in [
            ExploratoryUpdates::None,
            ExploratoryUpdates::Fresh,
            ExploratoryUpdates::All,
        ] {
            let plr = PlrParams {
                replay_prob: 1.0,
                min_fill: 0.0,
                envs_per_level: 2,
                exploratory_updates: exploratory,
                ..PlrParams::default()
            };
            let base = SimConfig::default();
            let ranges = ParamRanges::default();
            let mut accel = Accel::new(plr, AccelParams::default(), ranges, base, 4);
            let mut rng = quadseek_sim::rng_from_seed(4);
            let mut half = LevelScore::default();
            half.add_episode(true, 10.0);
            half.add_episode(false, -5.0);
            let mut learned = Vec::new();
            for _ in 0..5 {
                let step = accel.propose(&mut rng).unwrap();
                let Step::Rollout { levels, learn } = &step else {
                    panic!("ACCEL proposes rollouts")
                };
                learned.push(*learn);
                let feedback = Feedback {
                    protagonist: vec![half; levels.len()],
                    antagonist: Vec::new(),
                    regret: Vec::new(),
                };
                accel.observe(&step, &feedback, &mut rng).unwrap();
            }
            let fresh = exploratory != ExploratoryUpdates::None;
            let edits = exploratory == ExploratoryUpdates::All;
            assert_eq!(
                learned,
                [fresh, true, edits, true, edits],
                "{exploratory:?}"
            );
        }
    }
}
