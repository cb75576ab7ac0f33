//! Recorded episodes: every pose, action, reward and lidar hit, as JSON that the app and
//! the rerun exporter replay.

use std::path::Path;

use serde::{Deserialize, Serialize};

use quadseek_sim::{Env, Level, Outcome};

/// The drone after one step (or at the start, with no action).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryStep {
    pub x: f32,
    pub y: f32,
    pub angle_deg: f32,
    pub speed: f32,
    /// The action that led here; `None` for the starting pose.
    pub action: Option<u32>,
    pub reward: f32,
    /// Where each lidar ray stopped, in world pixels.
    pub lidar_hits: Vec<[f32; 2]>,
}

impl TrajectoryStep {
    pub fn of(env: &Env, action: Option<u32>, reward: f32) -> TrajectoryStep {
        let drone = env.drone();
        TrajectoryStep {
            x: drone.position.x,
            y: drone.position.y,
            angle_deg: drone.angle_deg,
            speed: drone.speed,
            action,
            reward,
            lidar_hits: env.lidar().hits().iter().map(|p| [p.x, p.y]).collect(),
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
