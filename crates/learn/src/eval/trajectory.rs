//! Recorded episodes: every pose, action, reward and lidar hit, as JSON that the app and
//! the rerun exporter replay.

use std::path::Path;

use serde::{Deserialize, Serialize};

use quadseek_sim::{Action, Env, Level, Outcome};

/// The drone after one step (or at the start, with no action).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryStep {
    pub x: f32,
    pub y: f32,
    pub angle_deg: f32,
    pub speed: f32,
    /// The action that led here; `None` for the starting pose.
    pub action: Option<Action>,
    pub reward: f32,
    /// Where each lidar ray stopped, in world pixels.
    pub lidar_hits: Vec<[f32; 2]>,
    /// Where each ray ended as the noisy lidar read it (with lidar noise only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sensed_hits: Vec<[f32; 2]>,
    /// The quadrotor's velocity and the wind at it, m/s (none for the kinematic point).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<[f32; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wind: Option<[f32; 2]>,
    /// Where each moving obstacle is (none on still levels).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub moving: Vec<MovedObstacle>,
}

/// A moving obstacle's centre at one step, px, by its index in the level.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MovedObstacle {
    pub index: usize,
    pub x: f32,
    pub y: f32,
}

impl TrajectoryStep {
    pub fn of(env: &Env, action: Option<Action>, reward: f32) -> TrajectoryStep {
        let drone = env.drone();
        let config = env.config();
        let sensed_hits = match env.conditions().has_lidar_noise() {
            true => (env.lidar().ends_at(drone.position, env.sensed_readings()))
                .map(|p| p.to_array())
                .collect(),
            false => Vec::new(),
        };
        let quadrotor = config.quadrotor().is_some();
        TrajectoryStep {
            x: drone.position.x,
            y: drone.position.y,
            angle_deg: drone.angle_deg,
            speed: drone.speed,
            action,
            reward,
            lidar_hits: env.lidar().hits().iter().map(|p| [p.x, p.y]).collect(),
            sensed_hits,
            velocity: quadrotor.then(|| drone.velocity.to_array()),
            wind: quadrotor.then(|| env.wind().to_array()),
            moving: (env.moving_obstacles_ahead(0))
                .map(|(index, b)| {
                    let c = b.center();
                    MovedObstacle {
                        index,
                        x: c.x,
                        y: c.y,
                    }
                })
                .collect(),
        }
    }
}

/// One evaluation episode from start to end.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// The level's name and the episode's index on it, e.g. `env 2.2 #3 episode 0`.
    pub name: String,
    pub level: Level,
    pub outcome: Outcome,
    pub steps: Vec<TrajectoryStep>,
}

impl Trajectory {
    /// Writes the trajectory as compact JSON (long episodes make big files), atomically.
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        let json = serde_json::to_vec(self).map_err(std::io::Error::other)?;
        crate::fsutil::write_atomic(path, &json)
    }

    /// Reads a trajectory written by [`Trajectory::save`].
    pub fn load(path: &Path) -> crate::error::Result<Trajectory> {
        crate::fsutil::read_json(path)
    }
}
