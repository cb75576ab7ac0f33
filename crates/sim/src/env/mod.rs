//! One environment with a Gymnasium-style API: [`Env::reset`] and [`Env::step`], with
//! `terminated` (target reached or collision) kept apart from `truncated` (step limit).
//!
//! Stepping allocates nothing: every buffer is sized when the environment is built, the
//! level generator reuses its storage, and the `*_into` variants copy the observation
//! into a caller's slice (the rollout buffer, for [`super::VecEnv`]).

mod continuous;
mod drone;
mod episode_conditions;
mod latency;
mod moving_obstacles;
mod observation;
mod quadrotor;
mod sensing;
mod sensor_noise;
mod snapshot;

use glam::Vec2;
use rand::RngExt;

pub use drone::{Drone, contact};
pub use quadrotor::{AirframeModel, Setpoint, Wind};
pub use sensor_noise::normal;
pub use snapshot::EnvSnapshot;

use super::action::{Actions, Command};
use super::config::{ConditionsConfig, EnvPreset, Quadrotor, SimConfig};
use super::error::SimError;
use super::level::{
    DroneStart, Family, Level, LevelSource, TargetSpec, generate_into, generate_structured_into,
};
use super::lidar::Lidar;
use super::map::MapSensor;
use super::reward::{self, Outcome, PositionWindow, RewardContext, RewardFunction, RewardTerms};
use super::world::{Nearby, World};
use super::{SimRng, derive_seed, rng_from_seed};
use episode_conditions::LevelOwn;
use latency::{Delay, RowDelay};
use moving_obstacles::MovingObstacles;
use quadrotor::Rates;

/// The stream of [`derive_seed`] that an env's noise (wind, kicks, sensors) is drawn from,
/// apart from its levels' stream: a condition switched on leaves the levels as they were.
const NOISE_STREAM: u64 = 0x006e_6f69_7365;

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

/// What a control step asks of the drone, kept as given until the airframe receives it
/// (after the action latency): a discrete action's command, or a continuous action.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
enum Order {
    Command(Command),
    Unit([f32; 3]),
}

/// What the quadrotor receives before its first command: zero set-points.
const NO_ORDER: Order = Order::Unit([0.0; 3]);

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
    /// The obstacles that move this episode, moved in `world` before each contact test.
    moving: MovingObstacles,
    nearby: Nearby,
    reach: f32,
    lidar: Lidar,
    reward_fn: Box<dyn RewardFunction>,
    /// The recent positions and their spread, computed once a step: the stuck penalty and
    /// the `lidar_stuck` observation read it.
    recent: PositionWindow,
    spread: Option<f32>,
    drone: Drone,
    /// Wind, kicks and sensor noise draw from this stream ([`NOISE_STREAM`]).
    noise_rng: SimRng,
    /// This episode's conditions: the level's own, the config's, or their draw from its
    /// randomised bounds.
    conditions: ConditionsConfig,
    /// This episode's airframe: the config's (or the level's own), or its draw.
    airframe: Quadrotor,
    /// The fixed level's own conditions and airframe, where its file carries any.
    level_own: Option<LevelOwn>,
    /// The quadrotor's physics-step constants.
    rates: Rates,
    wind: Wind,
    /// The commands on their way to the airframe (`action_latency`).
    orders: Delay<Order>,
    /// The observations on their way to the policy (`observation_latency`).
    delayed: RowDelay,
    /// The lidar's readings as sensed (with the conditions' noise), beside its exact ones.
    sensed: Vec<f32>,
    /// The fused map, its rays and planner, where the state reads them.
    map: Option<MapSensor>,
    /// The drone's position and heading (cos, sin) as its own sensors gave them at the last
    /// observation.
    sensed_pose: (Vec2, f32, f32),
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
        let action_latency = config.quadrotor().map_or(0, |q| q.action_latency) as usize;
        let observation_latency = config.conditions().observation_latency as usize;
        let randomised = config.randomised();
        Env {
            noise_rng: rng_from_seed(0),
            conditions: *config.conditions(),
            airframe: config.motion().quadrotor,
            level_own: None,
            rates: Rates::new(&config.motion().quadrotor, config.conditions()),
            wind: Wind::default(),
            orders: Delay::new(
                action_latency,
                randomised.dr_action_latency as usize,
                NO_ORDER,
            ),
            delayed: RowDelay::new(
                observation_latency,
                randomised.dr_observation_latency as usize,
                config.observation_size(),
            ),
            sensed: vec![1.0; config.sensors().rays],
            sensed_pose: (Vec2::ZERO, 1.0, 0.0),
            map: config.sensors().state.reads_map().then(|| {
                let plans = config.sensors().state.reads_waypoint();
                MapSensor::new(config.sensors(), config.object_size(), plans)
            }),
            commands: config.rules().action_set.commands(),
            draw: Draw::Generated,
            fresh: true,
            drone: Drone::new(empty.drone, config.motion().kinematics.initial_speed),
            level: empty,
            rng: rng_from_seed(0),
            world: World::default(),
            moving: MovingObstacles::default(),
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
        level.validate_for(&self.config)?;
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
            self.noise_rng = rng_from_seed(derive_seed(seed, NOISE_STREAM));
        }
        self.moving
            .rewind(&mut self.world, self.draw == Draw::Fixed);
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
        self.draw_episode_conditions();
        let (level, conditions) = (&self.level, &self.conditions);
        self.moving
            .draw(level, &self.config, conditions, &mut self.noise_rng);
        let drone = Drone::new(self.level.drone, self.initial_speed());
        self.begin_episode(drone, 0, 0.0);
        self.wind = Wind::settled(&self.conditions, &mut self.noise_rng);
        self.orders.reset(self.action_latency(), NO_ORDER);
        self.recent.reset(self.drone.position);
        self.reset_map();
        self.read_sensors(true);
        Ok(())
    }

    /// The speed an episode starts at: the kinematic initial speed; a quadrotor starts at
    /// rest.
    fn initial_speed(&self) -> f32 {
        match self.config.quadrotor() {
            Some(_) => 0.0,
            None => self.config.motion().kinematics.initial_speed,
        }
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

    /// Reads the sensors and writes the observation of an episode's first step, which the
    /// policy also reads in place of the ones before it while the observation latency
    /// holds them back; `fuse` as [`Env::write_observation`]'s.
    fn read_sensors(&mut self, fuse: bool) {
        self.spread = self.recent.spread();
        self.last_info = StepInfo::default();
        self.sense();
        self.write_observation(fuse);
        self.delayed.fill(&self.obs);
    }

    /// Indexes a fixed level's obstacles and takes up their motions; the level was
    /// validated when it was handed over.
    fn install(&mut self) {
        self.world
            .index_level(&self.level, self.config.object_size());
        self.moving.adopt(&self.level, &self.config);
        self.adopt_level_conditions();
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
        Ok(self.step_result(info))
    }

    /// The Gymnasium step tuple of a step that reported `info`.
    fn step_result(&self, info: StepInfo) -> StepResult<'_> {
        StepResult {
            obs: &self.obs,
            reward: info.reward_terms.total(),
            terminated: info.outcome.terminated(),
            truncated: info.outcome.truncated(),
            info,
        }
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
        if self.config.rules().actions == Actions::Continuous {
            return Err(SimError::ActionKind {
                expected: "continuous",
                hint: "step_continuous (three set-points in [-1, 1])",
            });
        }
        let command = *self
            .commands
            .get(action as usize)
            .ok_or(SimError::InvalidAction {
                action,
                count: self.commands.len(),
            })?;
        Ok(self.step_order(Order::Command(command)))
    }

    /// One control step of `order`: the drone moves (the kinematic step, or the
    /// quadrotor's physics steps), then the sensors read, the reward pays and the
    /// observation is written.
    fn step_order(&mut self, order: Order) -> StepInfo {
        let previous_position = self.drone.position;
        let previous_distance = self.distance;
        let contact = match order {
            Order::Command(command) if self.config.quadrotor().is_none() => {
                self.drone.apply(command, &self.config.motion().kinematics);
                self.touch()
            }
            _ => self.fly(order),
        };
        self.steps += 1;
        self.recent.push(self.drone.position);
        self.spread = self.recent.spread();
        let outcome = match contact {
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
        self.write_observation(true);
        self.delayed.push(&mut self.obs);
        self.last_info = StepInfo {
            outcome,
            reward_terms: terms,
            episode_steps: self.steps,
            episode_return: self.episode_return,
        };
        self.last_info
    }

    /// Moves the moving obstacles on to this instant, gathers the obstacles near the drone
    /// and tells whether it touches one, the world's edge or the target.
    fn touch(&mut self) -> Outcome {
        self.moving.advance(&mut self.world);
        self.world
            .gather(self.drone.position, self.reach, &mut self.nearby);
        contact(
            &self.level,
            &self.nearby,
            self.drone.position,
            self.config.object_size(),
        )
    }

    /// The quadrotor's control step: the order that the action latency releases now, held
    /// for `physics_hz / control_hz` physics steps with contact tested after each; the
    /// first contact ends it.
    fn fly(&mut self, order: Order) -> Outcome {
        let q = self.airframe;
        let conditions = self.conditions;
        let rates = self.rates;
        let wind = self.wind.now(&conditions);
        let setpoint = match self.orders.push(order) {
            Order::Command(command) => Setpoint::from_command(command, &self.drone, &q, wind),
            Order::Unit(action) => Setpoint::from_unit(action, &q),
        };
        let mut outcome = Outcome::Running;
        for _ in 0..q.substeps() {
            let wind = self.wind.step(&conditions, &rates, &mut self.noise_rng);
            let kick = quadrotor::kick(&conditions, &mut self.noise_rng);
            quadrotor::physics_step(&mut self.drone, setpoint, wind, kick, &q, &rates);
            outcome = self.touch();
            if outcome != Outcome::Running {
                break;
            }
        }
        self.drone.speed = q.px_per_step(self.drone.velocity.length());
        outcome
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

    /// The fused map, its rays and planner, where the state reads them.
    pub fn map(&self) -> Option<&MapSensor> {
        self.map.as_ref()
    }

    /// The drone's position and heading (cos, sin) as its own sensors gave them at the last
    /// observation: the true pose, or with the conditions' pose noise.
    pub fn sensed_pose(&self) -> (Vec2, f32, f32) {
        self.sensed_pose
    }

    /// The observation of the last reset or step.
    pub fn observation(&self) -> &[f32] {
        &self.obs
    }

    pub fn observation_size(&self) -> usize {
        self.obs.len()
    }

    /// Discrete actions: the action set's size. Continuous ones have
    /// [`CONTINUOUS_ACTION_DIMS`] dimensions instead.
    pub fn action_count(&self) -> usize {
        self.commands.len()
    }

    /// The wind at the drone now, m/s (zero in calm air and for the kinematic point).
    pub fn wind(&self) -> Vec2 {
        self.wind.now(&self.conditions)
    }

    /// The conditions this episode flies in: the level's own, the config's, or their draw
    /// from its randomised bounds ([`crate::config::RandomisedConditions`]).
    pub fn conditions(&self) -> &ConditionsConfig {
        &self.conditions
    }

    /// The lidar's readings as the drone senses them: [`Lidar::readings`] with the
    /// conditions' noise, dropouts and spurious returns.
    pub fn sensed_readings(&self) -> &[f32] {
        &self.sensed
    }

    /// The commands on their way to the airframe (the action latency), oldest first, as
    /// set-points at the drone's current velocity.
    pub fn queued_setpoints(&self) -> impl Iterator<Item = Setpoint> + '_ {
        let (q, wind) = (self.airframe, self.wind());
        self.orders.queued().map(move |order| match *order {
            Order::Command(command) => Setpoint::from_command(command, &self.drone, &q, wind),
            Order::Unit(action) => Setpoint::from_unit(action, &q),
        })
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
    use crate::config::STUCK_WINDOW;
    use crate::config::{Choice, MapView, ObservationBlock, StateType};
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
        let patch = (StateType::LidarMapWaypoint, MapView::Patch);
        let states = StateType::ALL.iter().map(|&state| (state, MapView::Rays));
        for (state, view) in states.chain([patch]) {
            let config = SimConfig::default()
                .edited(|d| {
                    d.sensors.state = state;
                    d.sensors.map_view = view;
                })
                .unwrap();
            let bounds = config.observation_bounds();
            assert_eq!(bounds.len(), config.observation_size());
            let patch_cells = config
                .observation_block(ObservationBlock::MapPatch)
                .unwrap_or_default();
            let mut env = Env::new(config, LevelSource::Generated, 3).unwrap();
            let mut action = 7u32;
            let (mut occupied, mut free) = (false, false);
            for _ in 0..20_000 {
                action = action.wrapping_mul(1_103_515_245).wrapping_add(12_345);
                let step = env.step((action >> 16) % 12).unwrap();
                for (i, (&x, &(low, high))) in step.obs.iter().zip(&bounds).enumerate() {
                    assert!((low..=high).contains(&x), "{state:?} entry {i}: {x}");
                }
                let patch = &step.obs[patch_cells.clone()];
                occupied |= patch.contains(&1.0);
                free |= patch.iter().any(|&x| x < 0.25);
                if step.terminated || step.truncated {
                    env.reset(None).unwrap();
                }
            }
            if view == MapView::Patch {
                assert!(
                    occupied && free,
                    "the patch reads walls and seen free space"
                );
            }
        }
    }

    /// The fused map and its planner survive a snapshot: the restored env flies on with the
    /// same observations, and a snapshot of another state is refused.
    #[test]
    fn a_restored_map_flies_on_as_the_one_it_came_from() {
        let config = SimConfig::default()
            .edited(|d| d.sensors.state = StateType::LidarMapWaypoint)
            .unwrap();
        let mut env = Env::new(config.clone(), LevelSource::Generated, 5).unwrap();
        let mut action = 3u32;
        let mut next = || {
            action = action.wrapping_mul(1_103_515_245).wrapping_add(12_345);
            (action >> 16) % 12
        };
        for _ in 0..30 {
            if env.step(next()).unwrap().terminated {
                env.reset(None).unwrap();
            }
        }
        let snapshot = env.snapshot();
        let mut restored = Env::new(config, LevelSource::Generated, 9).unwrap();
        restored.restore(&snapshot).unwrap();
        assert_eq!(restored.observation(), env.observation());
        for _ in 0..30 {
            let a = next();
            let (one, other) = (env.step(a).unwrap(), restored.step(a).unwrap());
            assert_eq!(one.obs, other.obs);
            if one.terminated || one.truncated {
                break;
            }
        }
        let mut memoryless = Env::new(SimConfig::default(), LevelSource::Generated, 9).unwrap();
        assert!(memoryless.restore(&snapshot).is_err());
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
            motion: None,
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
