//! The conditions a drone flies in: wind, force kicks, sensor noise, observation latency and
//! obstacle motion. Every one defaults to off (calm air, no kicks, exact sensors, no latency,
//! still obstacles), and each is drawn from the env's own seeded noise stream, so a run
//! under them stays bit-exact.

use serde::{Deserialize, Serialize};

use super::motion::{Dynamics, MotionConfig};
use crate::error::ConfigError;
use crate::level::check_speed;

/// Aerial Gym's lidar range noise, σ(r) = a·r² + b·r + c in metres for r in metres: the
/// reference that `lidar_noise = 1` flies.
pub const AERIAL_GYM_LIDAR_NOISE: [f32; 3] = [3.8e-4, -3.4e-3, 1.55e-2];

/// Observation latency, and the quadrotor's action latency, at most (control steps).
pub const MAX_LATENCY: u32 = 50;

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ConditionsConfig {
    /// The mean wind, m/s, in the level's axes (x right, y down).
    pub wind_mean_x: f32,
    pub wind_mean_y: f32,
    /// σ of each axis of the Ornstein–Uhlenbeck gust, m/s.
    pub wind_turbulence: f32,
    /// The gust's correlation time T, s.
    pub wind_correlation: f32,
    /// Chance per physics step of an external force kick.
    pub kick_probability: f32,
    /// A kick's largest force, N (its size is uniform up to it, its direction uniform).
    pub kick_force: f32,
    /// Scale of the lidar's range noise σ(r) (0: exact readings).
    pub lidar_noise: f32,
    /// σ(r) = a·r² + b·r + c, metres; Aerial Gym's by default.
    pub lidar_noise_a: f32,
    pub lidar_noise_b: f32,
    pub lidar_noise_c: f32,
    /// Chance per reading of a dropout: the ray reads its full range.
    pub lidar_dropout: f32,
    /// Chance per reading of a spurious return: a uniform reading short of the true one.
    pub lidar_spurious: f32,
    /// σ of the noise on the drone's own position as the target sensor sees it, m.
    pub position_noise: f32,
    /// σ of the noise on the drone's own heading as the target sensor sees it, degrees.
    pub heading_noise_deg: f32,
    /// Control steps between the world being sensed and the policy reading it.
    pub observation_latency: u32,
    /// Chance of each still obstacle to be given a back-and-forth path at every reset.
    pub obstacle_motion: f32,
    /// The speed of those paths, m/s.
    pub obstacle_speed: f32,
}

impl Default for ConditionsConfig {
    fn default() -> Self {
        let [a, b, c] = AERIAL_GYM_LIDAR_NOISE;
        ConditionsConfig {
            wind_mean_x: 0.0,
            wind_mean_y: 0.0,
            wind_turbulence: 0.0,
            wind_correlation: 2.0,
            kick_probability: 0.0,
            kick_force: 0.0,
            lidar_noise: 0.0,
            lidar_noise_a: a,
            lidar_noise_b: b,
            lidar_noise_c: c,
            lidar_dropout: 0.0,
            lidar_spurious: 0.0,
            position_noise: 0.0,
            heading_noise_deg: 0.0,
            observation_latency: 0,
            obstacle_motion: 0.0,
            obstacle_speed: 0.3,
        }
    }
}

impl ConditionsConfig {
    /// Whether any wind blows or any kick can come: forces that only a dynamic airframe
    /// feels.
    pub fn has_forces(&self) -> bool {
        self.wind_mean_x != 0.0
            || self.wind_mean_y != 0.0
            || self.wind_turbulence > 0.0
            || (self.kick_probability > 0.0 && self.kick_force > 0.0)
    }

    /// Whether the lidar's readings are perturbed.
    pub fn has_lidar_noise(&self) -> bool {
        self.lidar_noise > 0.0 || self.lidar_dropout > 0.0 || self.lidar_spurious > 0.0
    }

    /// Whether the drone's own pose is perturbed as the target sensor sees it.
    pub fn has_pose_noise(&self) -> bool {
        self.position_noise > 0.0 || self.heading_noise_deg > 0.0
    }

    /// The lidar's range noise σ at `range_m` metres, in metres.
    pub fn lidar_sigma(&self, range_m: f32) -> f32 {
        let sigma =
            (self.lidar_noise_a * range_m + self.lidar_noise_b) * range_m + self.lidar_noise_c;
        self.lidar_noise * sigma.max(0.0)
    }

    /// The checks that tie the conditions to the motion model.
    pub fn validate(&self, motion: &MotionConfig, object_size: f32) -> Result<(), ConfigError> {
        if self.obstacle_motion > 0.0 {
            if self.obstacle_speed <= 0.0 {
                return Err(ConfigError::new(
                    "obstacle_speed",
                    "must be above 0 when obstacle_motion sets obstacles moving",
                ));
            }
            check_speed(motion, self.obstacle_speed, object_size)
                .map_err(|why| ConfigError::new("obstacle_speed", why))?;
        }
        if self.has_forces() && motion.dynamics == Dynamics::Kinematic {
            let field = if self.wind_mean_x != 0.0 || self.wind_mean_y != 0.0 {
                "wind_mean_x"
            } else if self.wind_turbulence > 0.0 {
                "wind_turbulence"
            } else {
                "kick_probability"
            };
            return Err(ConfigError::new(
                field,
                "wind and kicks push an airframe with mass: they need --dynamics quadrotor (the kinematic point has none)",
            ));
        }
        let q = &motion.quadrotor;
        let mean = self.wind_mean_x.hypot(self.wind_mean_y);
        // Contact is tested once per physics step: blown along by the mean wind and three
        // gust σ at its own top airspeed, the drone must still move less than half its side
        // in one, as in calm air (`Quadrotor`'s check).
        let ground_speed = q.terminal_airspeed() + mean + 3.0 * self.wind_turbulence;
        let per_physics_step = ground_speed / q.metres_per_px / q.physics_hz as f32;
        if motion.dynamics == Dynamics::Quadrotor && per_physics_step >= object_size / 2.0 {
            return Err(ConfigError::new(
                "wind_mean_x",
                format!(
                    "a wind of {mean:.1} m/s with {:.1} m/s gusts carries the drone {per_physics_step:.1} px per physics step, more than half its side ({object_size} px): raise physics_hz",
                    self.wind_turbulence
                ),
            ));
        }
        Ok(())
    }
}
