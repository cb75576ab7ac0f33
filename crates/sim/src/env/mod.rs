//! One environment with a Gymnasium-style API: [`Env::reset`] and [`Env::step`], with
//! `terminated` (target reached or collision) kept apart from `truncated` (step limit).
//!
//! Stepping allocates nothing: every buffer is sized when the environment is built, the
//! level generator reuses its storage, and the `*_into` variants copy the observation
//! into a caller's slice (the rollout buffer, for [`super::VecEnv`]).

mod snapshot;

use glam::Vec2;
use rand::RngExt;

pub use snapshot::EnvSnapshot;

use super::action::Command;
use super::config::{EnvPreset, Kinematics, SPREAD_SCALE, SimConfig, StateType};
use super::error::SimError;
use super::level::{
    DroneStart, Family, Level, LevelSource, TargetSpec, generate_into, generate_structured_into,
};
use super::lidar::Lidar;
use super::reward::{self, Outcome, PositionWindow, RewardContext, RewardFunction, RewardTerms};
use super::world::{Nearby, World};
use super::{SimRng, rng_from_seed};

/// The drone's kinematic state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drone {
    pub position: Vec2,
    /// Degrees, 0 = +x, 90 = up on screen, kept in [0, 360).
    pub angle_deg: f32,
    /// Pixels per step.
    pub speed: f32,
    cos: f32,
    sin: f32,
}

impl Drone {
    fn new(start: DroneStart, speed: f32) -> Drone {
        let angle_deg = start.angle_deg.rem_euclid(360.0);
        let (sin, cos) = angle_deg.to_radians().sin_cos();
        Drone {
            position: Vec2::new(start.x, start.y),
            angle_deg,
            speed,
            cos,
            sin,
        }
    }

    /// Unit vector the drone faces (y down).
    pub fn forward(&self) -> Vec2 {
        Vec2::new(self.cos, -self.sin)
    }

    /// Unit vector to the drone's left.
    pub fn left(&self) -> Vec2 {
        Vec2::new(-self.sin, -self.cos)
    }

    /// Kinematics of section 3.2.1: speed change, rotation, then motion in the drone frame.
    pub fn apply(&mut self, c: Command, k: &Kinematics) {
        if c.accelerate != 0 {
            self.speed = (self.speed + f32::from(c.accelerate) * k.speed_step)
                .clamp(k.min_speed, k.max_speed);
        }
        if c.rotate != 0 {
            self.angle_deg =
                (self.angle_deg + f32::from(c.rotate) * k.turn_rate_deg).rem_euclid(360.0);
            (self.sin, self.cos) = self.angle_deg.to_radians().sin_cos();
        }
        if c.forward != 0 || c.lateral != 0 {
            let motion = self.forward() * f32::from(c.forward) + self.left() * f32::from(c.lateral);
            self.position += motion * self.speed;
        }
    }
}

/// How a drone of side `object_size` at `p` ends the episode, if it does: a collision
/// (its box leaves the world or overlaps an obstacle of `nearby`, gathered around `p`)
/// before reaching the target (its box overlaps the target's).
pub fn contact(level: &Level, nearby: &Nearby, p: Vec2, object_size: f32) -> Outcome {
    let half = object_size / 2.0;
    let outside = p.x - half < 0.0
        || p.y - half < 0.0
        || p.x + half > level.width
        || p.y + half > level.height;
    let to_target = (level.target_position() - p).abs();
    if outside || nearby.overlaps_square(p, half) {
        Outcome::Collided
    } else if to_target.x < object_size && to_target.y < object_size {
        Outcome::ReachedTarget
    } else {
        Outcome::Running
    }
}

/// What a step reports besides observation, reward and the two flags.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepInfo {
    pub outcome: Outcome,
    pub reward_terms: RewardTerms,
    /// Steps taken in the episode so far, this one included.
    pub episode_steps: u32,
    /// Undiscounted return of the episode so far, this step included.
    pub episode_return: f32,
}

/// The Gymnasium step tuple; `obs` borrows the environment's own buffer.
#[derive(Debug)]
pub struct StepResult<'a> {
    pub obs: &'a [f32],
    pub reward: f32,
    pub terminated: bool,
    pub truncated: bool,
    pub info: StepInfo,
}

/// How the env gets its next level: drawn from its [`LevelSource`] at every reset, or the
/// fixed one it holds in `level`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Draw {
    Generated,
    Grid,
    Fixed,
}

#[derive(Debug)]
pub struct Env {
    config: SimConfig,
    commands: &'static [Command],
    draw: Draw,
    /// True until the first level is installed (a kept layout needs one to keep).
    fresh: bool,
    level: Level,
    rng: SimRng,
    world: World,
    nearby: Nearby,
    reach: f32,
    lidar: Lidar,
    reward_fn: Box<dyn RewardFunction>,
    /// The recent positions and their spread, computed once a step: the stuck penalty and
    /// the `lidar_stuck` observation read it.
    recent: PositionWindow,
    spread: Option<f32>,
    drone: Drone,
    max_steps: u32,
    steps: u32,
    episode_return: f32,
    distance: f32,
    last_info: StepInfo,
    obs: Vec<f32>,
}

impl Env {
    /// An environment flying the levels of `source`, reset with `seed`. Size and step limit
    /// come from the level being flown, every other parameter from `config`.
    pub fn new(config: SimConfig, source: LevelSource, seed: u64) -> Result<Env, SimError> {
        source.validate(&config)?;
        Env::new_validated(config, source, seed)
    }

    /// An environment that always flies `level`.
    pub fn from_level(config: SimConfig, level: Level) -> Result<Env, SimError> {
        Env::new(config, LevelSource::Level(level), 0)
    }

    /// [`Env::new`] for a source already validated against `config` ([`super::VecEnv`]
    /// checks once for all its environments).
    pub(crate) fn new_validated(
        config: SimConfig,
        source: LevelSource,
        seed: u64,
    ) -> Result<Env, SimError> {
        let mut env = Env::build(config);
        env.draw = match source {
            LevelSource::Generated => Draw::Generated,
            LevelSource::Grid => Draw::Grid,
            LevelSource::Level(level) => {
                env.level = level;
                Draw::Fixed
            }
        };
        env.reset(Some(seed))?;
        Ok(env)
    }

    /// An env of a validated `config` that has flown nothing yet.
    fn build(config: SimConfig) -> Env {
        let centre = DroneStart {
            x: config.generator().width / 2.0,
            y: config.generator().height / 2.0,
            angle_deg: 0.0,
        };
        let empty = Level::empty(
            config.generator().width,
            config.generator().height,
            centre,
            TargetSpec {
                x: centre.x,
                y: centre.y,
            },
        );
        Env {
            commands: config.rules().action_set.commands(),
            draw: Draw::Generated,
            fresh: true,
            drone: Drone::new(empty.drone, config.motion().kinematics.initial_speed),
            level: empty,
            rng: rng_from_seed(0),
            world: World::default(),
            nearby: Nearby::default(),
            reach: config.sensors().lidar_range.max(config.object_size() / 2.0),
            lidar: Lidar::new(
                config.sensors().rays,
                config.sensors().lidar_range,
                config.lidar_margin(),
            ),
            reward_fn: reward::for_config(&config),
            recent: PositionWindow::default(),
            spread: None,
            max_steps: 0,
            steps: 0,
            episode_return: 0.0,
            distance: 0.0,
            last_info: StepInfo::default(),
            obs: vec![0.0; config.observation_size()],
            config,
        }
    }

    /// Switches to flying `level` from now on and resets onto it. The level is validated
    /// first; on error the environment keeps what it had.
    pub fn load_level(&mut self, level: Level) -> Result<&[f32], SimError> {
        level.validate(self.config.object_size())?;
        self.level = level;
        self.draw = Draw::Fixed;
        self.fresh = true;
        self.reset(None)
    }

    /// Starts a new episode. `Some(seed)` reseeds the generator (and draws a whole new
    /// layout); `None` continues its stream.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<&[f32], SimError> {
        self.reset_inner(seed)?;
        Ok(&self.obs)
    }

    /// [`Env::reset`] also copying the first observation into `obs`.
    pub fn reset_into(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), SimError> {
        self.check_obs(obs)?;
        self.reset_inner(seed)?;
        obs.copy_from_slice(&self.obs);
        Ok(())
    }

    fn reset_inner(&mut self, seed: Option<u64>) -> Result<(), SimError> {
        if let Some(seed) = seed {
            self.rng = rng_from_seed(seed);
        }
        let generator = self.config.generator();
        let drawn = match self.draw {
            Draw::Generated => Some(*generator),
            Draw::Grid => {
                let cell = EnvPreset::GRID[self.rng.random_range(0..EnvPreset::GRID.len())];
                Some(generator.with_size(cell.level_size(generator.object_size)))
            }
            Draw::Fixed => None,
        };
        match drawn {
            Some(generator) => {
                let keep = !generator.replace_obstacles && !self.fresh && seed.is_none();
                let (level, rng, world) = (&mut self.level, &mut self.rng, &mut self.world);
                if generator.structure.family == Family::Squares {
                    generate_into(level, &generator, rng, keep, world)?;
                } else {
                    generate_structured_into(level, &generator, rng, keep, world)?;
                }
                self.check_level()?;
            }
            None if self.fresh => self.install(),
            None => {}
        }
        let drone = Drone::new(
            self.level.drone,
            self.config.motion().kinematics.initial_speed,
        );
        self.begin_episode(drone, 0, 0.0);
        self.recent.reset(self.drone.position);
        self.read_sensors();
        Ok(())
    }

    /// Flies `drone` on the installed level from step `steps`, having earned
    /// `episode_return` so far (a fresh episode's, or a snapshot's).
    fn begin_episode(&mut self, drone: Drone, steps: u32, episode_return: f32) {
        self.max_steps = self
            .config
            .max_steps_for(self.level.width, self.level.height);
        self.fresh = false;
        self.drone = drone;
        self.steps = steps;
        self.episode_return = episode_return;
        self.reward_fn.reset(&self.level);
    }

    /// Reads the sensors and writes the observation of an episode's first step.
    fn read_sensors(&mut self) {
        self.spread = self.recent.spread();
        self.last_info = StepInfo::default();
        self.sense();
        self.write_observation();
    }

    /// Indexes a fixed level's obstacles; the level was validated when it was handed over.
    fn install(&mut self) {
        self.world
            .index_level(&self.level, self.config.object_size());
    }

    /// The check every generated level passes once its obstacles are in the world: the
    /// frame (size, drone, target), every obstacle fitting, and the drone and the target
    /// clear of obstacles, found through the grid in O(1) rather than O(n). On failure,
    /// [`Level::validate`] (the same predicates, brute force) names the culprit.
    fn check_level(&self) -> Result<(), SimError> {
        let size = self.config.object_size();
        let boxes = self.level.validate_frame(size)?;
        if !self.world.all_fit() || boxes.iter().any(|b| self.world.overlaps(b)) {
            self.level.validate(size)?;
        }
        Ok(())
    }

    /// Applies `action` and returns the Gymnasium step tuple.
    pub fn step(&mut self, action: u32) -> Result<StepResult<'_>, SimError> {
        let info = self.step_inner(action)?;
        Ok(StepResult {
            obs: &self.obs,
            reward: info.reward_terms.total(),
            terminated: info.outcome.terminated(),
            truncated: info.outcome.truncated(),
            info,
        })
    }

    /// [`Env::step`] also copying the observation into `obs` (a rollout buffer's row).
    /// Stepping a finished episode keeps flying it (the step counter keeps growing);
    /// callers reset on `done`.
    pub fn step_into(&mut self, action: u32, obs: &mut [f32]) -> Result<StepInfo, SimError> {
        self.check_obs(obs)?;
        let info = self.step_inner(action)?;
        obs.copy_from_slice(&self.obs);
        Ok(info)
    }

    fn step_inner(&mut self, action: u32) -> Result<StepInfo, SimError> {
        let command = *self
            .commands
            .get(action as usize)
            .ok_or(SimError::InvalidAction {
                action,
                count: self.commands.len(),
            })?;
        let previous_position = self.drone.position;
        self.drone.apply(command, &self.config.motion().kinematics);
        self.steps += 1;
        self.recent.push(self.drone.position);
        self.spread = self.recent.spread();

        let previous_distance = self.distance;
        self.world
            .gather(self.drone.position, self.reach, &mut self.nearby);
        let outcome = match contact(
            &self.level,
            &self.nearby,
            self.drone.position,
            self.config.object_size(),
        ) {
            Outcome::Running if self.steps >= self.max_steps => Outcome::TimedOut,
            outcome => outcome,
        };
        self.scan();
        self.distance = self.level.target_position().distance(self.drone.position);
        let terms = self.reward_fn.reward(&RewardContext {
            outcome,
            previous_distance,
            distance: self.distance,
            lidar: self.lidar.readings(),
            previous_position,
            position: self.drone.position,
            spread: self.spread,
            steps_left: self.max_steps.saturating_sub(self.steps),
        });
        self.episode_return += terms.total();
        self.write_observation();
        self.last_info = StepInfo {
            outcome,
            reward_terms: terms,
            episode_steps: self.steps,
            episode_return: self.episode_return,
        };
        Ok(self.last_info)
    }

    /// Gathers nearby obstacles at the current position and scans the lidar.
    fn sense(&mut self) {
        self.world
            .gather(self.drone.position, self.reach, &mut self.nearby);
        self.scan();
        self.distance = self.level.target_position().distance(self.drone.position);
    }

    fn scan(&mut self) {
        let world = Vec2::new(self.level.width, self.level.height);
        self.lidar.scan(
            self.drone.position,
            self.drone.cos,
            self.drone.sin,
            world,
            &self.nearby,
        );
    }

    fn check_obs(&self, obs: &[f32]) -> Result<(), SimError> {
        // The env's own buffer has the config's size: no recount on every step.
        if obs.len() == self.obs.len() {
            Ok(())
        } else {
            Err(SimError::BufferSize {
                name: "obs",
                expected: self.obs.len(),
                actual: obs.len(),
            })
        }
    }

    fn write_observation(&mut self) {
        let obs = &mut self.obs;
        let d = &self.drone;
        let speed = d.speed / self.config.motion().kinematics.max_speed;
        match self.config.sensors().state {
            StateType::Lidar | StateType::LidarStuck | StateType::LidarBearing => {
                let rays = self.config.sensors().rays;
                obs[..rays].copy_from_slice(self.lidar.readings());
                let delta = self.level.target_position() - d.position;
                let range = self.config.sensors().target_range;
                let mut forward = (delta.x * d.cos - delta.y * d.sin) / range;
                let mut lateral = (-delta.x * d.sin - delta.y * d.cos) / range;
                let norm = (forward * forward + lateral * lateral).sqrt();
                let (bearing_forward, bearing_lateral) = if norm > 0.0 {
                    (forward / norm, lateral / norm)
                } else {
                    (0.0, 0.0)
                };
                // Beyond the sensor's range only the direction is known.
                if norm > 1.0 {
                    (forward, lateral) = (bearing_forward, bearing_lateral);
                }
                obs[rays] = speed;
                obs[rays + 1] = forward;
                obs[rays + 2] = lateral;
                let mut next = rays + 3;
                if self.config.sensors().state == StateType::LidarBearing {
                    obs[next] = bearing_forward;
                    obs[next + 1] = bearing_lateral;
                    next += 2;
                }
                if self.config.sensors().state != StateType::Lidar {
                    obs[next] = self.spread.map_or(1.0, |s| (s / SPREAD_SCALE).min(1.0));
                }
            }
            StateType::Position => {
                let (w, h) = (self.level.width, self.level.height);
                obs.copy_from_slice(&[
                    d.position.x / w,
                    d.position.y / h,
                    d.cos,
                    d.sin,
                    speed,
                    self.level.target.x / w,
                    self.level.target.y / h,
                ]);
            }
        }
    }

    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// The level being flown (for a generated level, the one drawn at the last reset).
    pub fn level(&self) -> &Level {
        &self.level
    }

    pub fn drone(&self) -> &Drone {
        &self.drone
    }

    pub fn lidar(&self) -> &Lidar {
        &self.lidar
    }

    /// The observation of the last reset or step.
    pub fn observation(&self) -> &[f32] {
        &self.obs
    }

    pub fn observation_size(&self) -> usize {
        self.obs.len()
    }

    pub fn action_count(&self) -> usize {
        self.commands.len()
    }

    pub fn max_steps(&self) -> u32 {
        self.max_steps
    }

    /// The info of the last step (default after a reset).
    pub fn last_info(&self) -> StepInfo {
        self.last_info
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Choice;
    use crate::config::STUCK_WINDOW;
    use crate::level::Obstacle;

    fn open_level() -> Level {
        Level::empty(
            400.0,
            320.0,
            DroneStart {
                x: 50.0,
                y: 160.0,
                angle_deg: 0.0,
            },
            TargetSpec { x: 350.0, y: 160.0 },
        )
    }

    const FORWARD: u32 = 2;

    #[test]
    fn an_env_of_a_family_draws_its_walls_at_every_reset_or_keeps_them() {
        let maze = SimConfig::default()
            .edited(|d| d.generator.structure.family = crate::level::Family::Maze)
            .unwrap();
        let mut env = Env::new(maze.clone(), LevelSource::Generated, 3).unwrap();
        let first = env.level().clone();
        let walls = |level: &Level| level.obstacles.iter().filter(|o| o.w != o.h).count();
        assert!(walls(&first) > 0, "a maze has walls");
        assert_eq!(
            first,
            crate::level::generate_structured(maze.generator(), 3).unwrap(),
            "the level generate_structured draws from the same seed"
        );
        env.reset(None).unwrap();
        assert_ne!(env.level().obstacles, first.obstacles, "a new layout");
        let kept = maze
            .edited(|d| d.generator.replace_obstacles = false)
            .unwrap();
        let mut env = Env::new(kept, LevelSource::Generated, 3).unwrap();
        let layout = env.level().obstacles.clone();
        env.reset(None).unwrap();
        assert_eq!(env.level().obstacles, layout, "the kept layout");
    }

    #[test]
    fn every_observation_lies_within_its_bounds() {
        for &state in StateType::ALL {
            let config = SimConfig::default()
                .edited(|d| d.sensors.state = state)
                .unwrap();
            let bounds = config.sensors().observation_bounds();
            assert_eq!(bounds.len(), config.observation_size());
            let mut env = Env::new(config, LevelSource::Generated, 3).unwrap();
            let mut action = 7u32;
            for _ in 0..20_000 {
                action = action.wrapping_mul(1_103_515_245).wrapping_add(12_345);
                let step = env.step((action >> 16) % 12).unwrap();
                for (i, (&x, &(low, high))) in step.obs.iter().zip(&bounds).enumerate() {
                    assert!((low..=high).contains(&x), "{state:?} entry {i}: {x}");
                }
                if step.terminated || step.truncated {
                    env.reset(None).unwrap();
                }
            }
        }
    }

    #[test]
    fn the_spread_reading_falls_while_hovering_and_stays_full_in_flight() {
        const ROTATE_CW: u32 = 6;
        let config = SimConfig::default()
            .edited(|d| d.sensors.state = StateType::LidarStuck)
            .unwrap();
        let mut env = Env::from_level(config, open_level()).unwrap();
        assert_eq!(env.observation().len(), 13);
        let spread = |env: &Env| *env.observation().last().unwrap();
        for _ in 0..40 {
            let step = env.step(FORWARD).unwrap();
            assert!(!step.terminated);
            assert_eq!(
                *step.obs.last().unwrap(),
                1.0,
                "straight flight is no dithering"
            );
        }
        env.reset(None).unwrap();
        let mut readings = Vec::new();
        for _ in 0..STUCK_WINDOW {
            let step = env.step(ROTATE_CW).unwrap();
            readings.push(*step.obs.last().unwrap());
            if step.info.reward_terms.stuck < 0.0 {
                break;
            }
        }
        // Full (1) until the window fills, then 0: the drone never moved; the penalty fires
        // exactly when the reading is under one half.
        assert!(
            readings[..STUCK_WINDOW - 2].iter().all(|&r| r == 1.0),
            "{readings:?}"
        );
        assert_eq!(spread(&env), 0.0);
        assert_eq!(env.last_info().reward_terms.stuck, -10.0);
        // The reading survives a snapshot.
        let snapshot = env.snapshot();
        let mut other = Env::from_level(env.config().clone(), open_level()).unwrap();
        other.restore(&snapshot).unwrap();
        assert_eq!(other.observation(), env.observation());
    }

    #[test]
    fn size_and_step_limit_come_from_the_level_flown() {
        let wide = Level::empty(
            800.0,
            160.0,
            DroneStart {
                x: 50.0,
                y: 80.0,
                angle_deg: 0.0,
            },
            TargetSpec { x: 700.0, y: 80.0 },
        );
        let config = SimConfig::default();
        let mut env = Env::from_level(config.clone(), wide).unwrap();
        assert_eq!(env.config(), &config, "the config is not per-episode state");
        assert_eq!(env.max_steps(), 720, "3 × (800 + 160) / 4");
        // A drone well past the config's 400 px width is inside this level.
        for _ in 0..100 {
            env.step(FORWARD).unwrap();
        }
        assert!(env.drone().position.x > 400.0);
        assert_eq!(env.last_info().outcome, Outcome::Running);
        // A snapshot of another config's env is refused and changes nothing.
        let other =
            Env::from_level(config.edited(|d| d.sensors.rays = 5).unwrap(), open_level()).unwrap();
        let before = env.observation().to_vec();
        assert!(env.restore(&other.snapshot()).is_err());
        assert_eq!(env.observation(), before);
    }

    /// A curriculum's env flies the level it was given after every reset, and still does
    /// once restored from a snapshot into an env built to generate its levels.
    #[test]
    fn a_loaded_level_survives_a_snapshot() {
        let config = SimConfig::default();
        let mut env = Env::new(config.clone(), LevelSource::Generated, 3).unwrap();
        env.load_level(open_level()).unwrap();
        let mut restored = Env::new(config, LevelSource::Generated, 4).unwrap();
        restored.restore(&env.snapshot()).unwrap();
        for _ in 0..3 {
            restored.reset(None).unwrap();
            assert_eq!(restored.level(), &open_level());
        }
    }

    #[test]
    fn the_bearing_is_the_unit_direction_to_the_target_in_the_drone_frame() {
        let config = SimConfig::default()
            .edited(|d| d.sensors.state = StateType::LidarBearing)
            .unwrap();
        let mut env = Env::from_level(config, open_level()).unwrap();
        let rays = env.config().sensors().rays;
        let obs = env.observation().to_vec();
        assert_eq!(obs.len(), rays + 6);
        // Facing the target 300 px ahead: distance 300 / 400, bearing straight ahead, and
        // the spread still last.
        assert!((obs[rays + 1] - 0.75).abs() < 1e-6, "{obs:?}");
        assert_eq!(&obs[rays + 3..rays + 5], &[1.0, 0.0]);
        assert_eq!(obs[rays + 5], 1.0);
        // Six 15° turns later the target lies square to one side; the bearing says so at
        // full length while the distance reading stays 0.75 long.
        const ROTATE_CW: u32 = 6;
        for _ in 0..6 {
            env.step(ROTATE_CW).unwrap();
        }
        let obs = env.observation();
        let (forward, lateral) = (obs[rays + 3], obs[rays + 4]);
        assert!(
            forward.abs() < 1e-3 && (lateral.abs() - 1.0).abs() < 1e-3,
            "{obs:?}"
        );
        let distance = obs[rays + 1].hypot(obs[rays + 2]);
        assert!((distance - 0.75).abs() < 1e-3, "{obs:?}");
    }

    #[test]
    fn flying_straight_at_the_target_reaches_it() {
        let mut env = Env::from_level(SimConfig::default(), open_level()).unwrap();
        let mut last = None;
        for _ in 0..200 {
            let step = env.step(FORWARD).unwrap();
            if step.terminated || step.truncated {
                last = Some(step.info);
                break;
            }
        }
        let info = last.expect("episode ends");
        assert_eq!(info.outcome, Outcome::ReachedTarget);
        // 300 px apart, reached when within 32 px, at 4 px/step: 268/4 = 67 steps.
        assert_eq!(info.episode_steps, 68);
        assert_eq!(info.reward_terms.total(), 50.0);
    }

    #[test]
    fn a_wall_in_the_way_is_a_collision_and_the_target_sensor_points_at_the_target() {
        let mut level = open_level();
        level.obstacles.push(Obstacle {
            x: 200.0,
            y: 160.0,
            w: 32.0,
            h: 320.0,
        });
        let config = SimConfig::default()
            .edited(|d| d.sensors.lidar_range = 160.0)
            .unwrap();
        let mut env = Env::from_level(config, level).unwrap();
        let obs = env.observation().to_vec();
        // Straight ahead: forward = 300 / 400, lateral = 0; centre ray sees the wall 134 px away.
        assert!(
            (obs[10] - 0.75).abs() < 1e-5 && obs[11].abs() < 1e-5,
            "{obs:?}"
        );
        assert!((obs[4] - 134.0 / 160.0).abs() < 1e-5);
        let outcome = loop {
            let step = env.step(FORWARD).unwrap();
            if step.terminated || step.truncated {
                break step.info.outcome;
            }
        };
        assert_eq!(outcome, Outcome::Collided);
    }

    #[test]
    fn the_step_limit_truncates_without_terminating() {
        let config = SimConfig::default()
            .edited(|d| d.rules.max_steps = Some(5))
            .unwrap();
        let mut env = Env::from_level(config, open_level()).unwrap();
        const ROTATE_CW: u32 = 6;
        for i in 1..=5 {
            let step = env.step(ROTATE_CW).unwrap();
            assert!(!step.terminated);
            assert_eq!(step.truncated, i == 5);
        }
        assert!(env.step(99).is_err());
    }

    #[test]
    fn beyond_its_range_the_target_sensor_gives_the_direction() {
        let config = SimConfig::default()
            .edited(|d| d.sensors.target_range = 100.0)
            .unwrap();
        let mut level = open_level();
        level.drone.angle_deg = 90.0; // facing up; the target is 300 px to the right
        let env = Env::from_level(config, level).unwrap();
        let obs = env.observation();
        assert!(obs[10].abs() < 1e-6, "nothing ahead: {obs:?}");
        assert!(
            (obs[11] + 1.0).abs() < 1e-6,
            "unit vector to the right: {obs:?}"
        );
    }

    #[test]
    fn lateral_moves_follow_the_drone_frame() {
        let mut env = Env::from_level(SimConfig::default(), open_level()).unwrap();
        const LEFT: u32 = 1;
        env.step(LEFT).unwrap();
        // Facing +x, the drone's left is up on screen (y decreases).
        assert_eq!(env.drone().position, Vec2::new(50.0, 156.0));
    }
}
