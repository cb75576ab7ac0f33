//! Checkpoints of an environment: everything that evolves while it runs, and restoring it.

use glam::Vec2;
use serde::{Deserialize, Serialize};

use super::latency::{Delay, RowDelay};
use super::moving_obstacles::{MotionState, MovingObstacles};
use super::{Draw, Drone, Env, Order, Rates, Wind};
use crate::SimRng;
use crate::config::{ConditionsConfig, Quadrotor, SimConfig};
use crate::error::{ConfigError, SimError};
use crate::level::{DroneStart, Level};

/// The format [`Env::snapshot`] writes.
const SNAPSHOT_FORMAT: u32 = 2;

fn first_snapshot_format() -> u32 {
    1
}

/// Everything that evolves while an environment runs, for checkpoints: restoring it into an
/// environment built from the same config continues the same trajectory bit for bit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnvSnapshot {
    /// [`SNAPSHOT_FORMAT`] for snapshots since the config was split; 1 (when absent) for
    /// earlier ones, whose config may hold the episode's level size rather than the env's,
    /// so restore does not compare it (a run's own `config.json` is checked when it is
    /// resumed).
    #[serde(default = "first_snapshot_format")]
    format: u32,
    /// The config the env was built with, checked on restore.
    config: SimConfig,
    level: Level,
    rng: SimRng,
    position: Vec2,
    angle_deg: f32,
    speed: f32,
    steps: u32,
    episode_return: f32,
    reward_state: Vec<f32>,
    /// The position window; older snapshots kept it in `reward_state`.
    #[serde(default)]
    recent: Vec<f32>,
    /// Whether every reset returns to `level` ([`Env::load_level`]), as a curriculum's
    /// envs do, rather than drawing from the config.
    #[serde(default)]
    fixed: bool,
    /// The quadrotor's motion and the conditions' state: only where the config flies a
    /// quadrotor or any condition, so that the kinematic model's snapshots stay as they
    /// were.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    dynamic: Option<DynamicState>,
    /// The moving obstacles' drawn paths and clock: only where an obstacle moves, so that
    /// still levels' snapshots stay as they were.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    motion: Option<MotionState>,
    /// The fused map's evidence: only where the state reads the map.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    map: Option<Vec<i8>>,
}

/// What evolves in a quadrotor or under conditions besides the kinematic state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct DynamicState {
    velocity: Vec2,
    yaw_rate: f32,
    accel: Vec2,
    noise_rng: SimRng,
    wind: Wind,
    orders: Delay<Order>,
    delayed: RowDelay,
    /// The observation and the sensed readings, as drawn (restoring draws nothing again).
    observation: Vec<f32>,
    sensed: Vec<f32>,
    /// The episode's conditions where the config randomises them or the level has its own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    conditions: Option<ConditionsConfig>,
    /// The episode's airframe where the config randomises it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    airframe: Option<Quadrotor>,
}

/// Whether an env of `config` flying `level` keeps state beyond the kinematic model's.
fn is_dynamic(config: &SimConfig, level: &Level) -> bool {
    config.quadrotor().is_some()
        || *config.conditions() != ConditionsConfig::default()
        || config.randomised().is_on()
        || level.conditions().is_some()
}

/// Whether an env of `config` flying `level` keeps its episode's conditions: drawn, or the
/// level's own.
fn keeps_conditions(config: &SimConfig, level: &Level) -> bool {
    config.randomised().is_on() || level.conditions().is_some()
}

impl Env {
    /// The state to restore with [`Env::restore`].
    pub fn snapshot(&self) -> EnvSnapshot {
        let randomised = self.config.randomised();
        EnvSnapshot {
            format: SNAPSHOT_FORMAT,
            config: self.config.clone(),
            level: self.level.clone(),
            rng: self.rng.clone(),
            position: self.drone.position,
            angle_deg: self.drone.angle_deg,
            speed: self.drone.speed,
            steps: self.steps,
            episode_return: self.episode_return,
            reward_state: self.reward_fn.state(),
            recent: self.recent.state(),
            fixed: matches!(self.draw, Draw::Fixed),
            dynamic: is_dynamic(&self.config, &self.level).then(|| DynamicState {
                velocity: self.drone.velocity,
                yaw_rate: self.drone.yaw_rate,
                accel: self.drone.accel,
                noise_rng: self.noise_rng.clone(),
                wind: self.wind,
                orders: self.orders.clone(),
                delayed: self.delayed.clone(),
                observation: self.obs.clone(),
                sensed: self.sensed.clone(),
                conditions: keeps_conditions(&self.config, &self.level).then_some(self.conditions),
                airframe: randomised.randomises_airframe().then_some(self.airframe),
            }),
            motion: self.moving.state(),
            map: self.map.as_ref().map(|map| map.evidence().to_vec()),
        }
    }

    /// Continues from `snapshot`, taken from an environment built the same way. The level is
    /// validated and re-indexed, the sensors re-read; a bad snapshot is an error and leaves
    /// the environment as it was.
    pub fn restore(&mut self, snapshot: &EnvSnapshot) -> Result<(), SimError> {
        if snapshot.format >= SNAPSHOT_FORMAT && snapshot.config != self.config {
            return Err(ConfigError::new(
                "snapshot",
                "was taken from an environment with other simulation parameters",
            )
            .into());
        }
        let dynamic = match &snapshot.dynamic {
            Some(state)
                if is_dynamic(&self.config, &snapshot.level)
                    && Delay::fits(&state.orders)
                    && self.delayed.fits(&state.delayed)
                    && state.observation.len() == self.obs.len()
                    && state.sensed.len() == self.sensed.len()
                    && state.conditions.is_some()
                        == keeps_conditions(&self.config, &snapshot.level)
                    && state.airframe.is_some()
                        == self.config.randomised().randomises_airframe() =>
            {
                Some(state)
            }
            None if !is_dynamic(&self.config, &snapshot.level) => None,
            _ => {
                return Err(ConfigError::new(
                    "snapshot",
                    "its quadrotor and conditions state does not fit this environment's config",
                )
                .into());
            }
        };
        snapshot.level.validate_for(&self.config)?;
        let airframe = match dynamic.and_then(|state| state.airframe) {
            Some(drawn) => {
                let motion = self.config.motion().with_quadrotor(drawn);
                motion.validate(self.config.object_size())?;
                drawn
            }
            None => self.config.motion().quadrotor,
        };
        let conditions = match dynamic.and_then(|state| state.conditions) {
            Some(drawn) => {
                let motion = self.config.motion().with_quadrotor(airframe);
                drawn.validate(&motion, self.config.object_size())?;
                drawn
            }
            None => *self.config.conditions(),
        };
        if let Some(motion) = &snapshot.motion {
            MovingObstacles::check(motion, &snapshot.level, &self.config)?;
        }
        let map = match (&self.map, &snapshot.map) {
            (Some(map), Some(evidence)) => {
                let mut restored = map.clone();
                let level = &snapshot.level;
                restored.reset(
                    Vec2::new(level.width, level.height),
                    level.target_position(),
                );
                if !restored.restore(evidence) {
                    return Err(ConfigError::new(
                        "snapshot",
                        "its fused map does not fit its level: take the snapshot again",
                    )
                    .into());
                }
                Some(restored)
            }
            (None, None) => None,
            _ => {
                return Err(ConfigError::new(
                    "snapshot",
                    "holds a fused map where this environment's state reads none, or none where it reads one",
                )
                .into());
            }
        };
        self.level = snapshot.level.clone();
        self.install();
        if let Some(motion) = &snapshot.motion {
            self.moving
                .resume(motion, &self.level, &self.config, &mut self.world);
        }
        if snapshot.fixed {
            self.draw = Draw::Fixed;
        }
        self.rng = snapshot.rng.clone();
        let drone = Drone::new(
            DroneStart {
                x: snapshot.position.x,
                y: snapshot.position.y,
                angle_deg: snapshot.angle_deg,
            },
            snapshot.speed,
        );
        self.begin_episode(drone, snapshot.steps, snapshot.episode_return);
        self.reward_fn.restore(&snapshot.reward_state);
        // Snapshots from before the window moved here kept it as the thesis reward's state.
        if !self.recent.restore(&snapshot.recent) && !self.recent.restore(&snapshot.reward_state) {
            self.recent.reset(self.drone.position);
        }
        self.conditions = conditions;
        self.airframe = airframe;
        self.rates = Rates::new(&airframe, &conditions);
        self.delayed
            .set_latency(conditions.observation_latency as usize);
        // The restored map already holds every scan up to the snapshot.
        let fuse = map.is_none();
        self.map = map;
        self.read_sensors(fuse);
        if let Some(state) = dynamic {
            // After the sensors' first read, which drew from the noise stream: what was
            // drawn before the snapshot stands, and the stream goes on from there.
            self.drone.velocity = state.velocity;
            self.drone.yaw_rate = state.yaw_rate;
            self.drone.accel = state.accel;
            self.noise_rng = state.noise_rng.clone();
            self.wind = state.wind;
            self.orders.restore_from(&state.orders);
            self.delayed.restore_from(&state.delayed);
            self.obs.copy_from_slice(&state.observation);
            self.sensed.copy_from_slice(&state.sensed);
        }
        Ok(())
    }
}
