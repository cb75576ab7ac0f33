//! Levels with moving obstacles, and the configs that fly them.

use glam::Vec2;
use quadseek_sim::level::{Motion, Obstacle, PathEnd};
use quadseek_sim::{Actions, Dynamics, Level, SimConfig, SimConfigDraft};

/// The kinematic action that leaves the drone where it is: accelerate, at top speed.
pub const HOVER: u32 = 4;

/// `obstacle` moving to `to` at `speed` m/s and back.
pub fn moving(obstacle: Obstacle, to: Vec2, speed: f32) -> Obstacle {
    Obstacle {
        motion: Some(Motion {
            to: PathEnd { x: to.x, y: to.y },
            speed,
        }),
        ..obstacle
    }
}

/// The 400×320 room of `Level::open`, the drone at (48, 160) facing the target at
/// (352, 160), holding `obstacles`.
pub fn room(obstacles: &[Obstacle]) -> Level {
    Level::open(400.0, 320.0, 32.0)
        .unwrap()
        .edited(|d| d.obstacles.extend_from_slice(obstacles))
        .unwrap()
}

/// The room with a `size` obstacle at `at` sliding to `to` at `speed` m/s and back.
pub fn sliding(at: Vec2, size: Vec2, to: Vec2, speed: f32) -> Level {
    room(&[moving(Obstacle::still(at, size), to, speed)])
}

/// The quadrotor with continuous set-points, so that "no command" holds it still, with
/// `edit` applied.
pub fn quadrotor(edit: impl FnOnce(&mut SimConfigDraft)) -> SimConfig {
    SimConfig::default()
        .edited(|d| {
            d.motion.dynamics = Dynamics::Quadrotor;
            d.rules.actions = Actions::Continuous;
            edit(d);
        })
        .unwrap()
}
