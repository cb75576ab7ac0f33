//! The drone's state, the thesis's kinematic step, and what touching the world means.

use glam::Vec2;

use crate::action::Command;
use crate::config::Kinematics;
use crate::level::{DroneStart, Level};
use crate::reward::Outcome;
use crate::world::Nearby;

/// The drone's state. The kinematic model moves `position`, `angle_deg` and `speed`; the
/// quadrotor also `velocity`, `yaw_rate` and `accel` (zero for the kinematic point).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drone {
    pub position: Vec2,
    /// Degrees, 0 = +x, 90 = up on screen, kept in [0, 360).
    pub angle_deg: f32,
    /// Pixels per (control) step; the quadrotor's is its ground speed in those units.
    pub speed: f32,
    /// m/s, in the level's axes (x right, y down).
    pub velocity: Vec2,
    /// rad/s, positive counter-clockwise on screen.
    pub yaw_rate: f32,
    /// The acceleration the airframe's tilt produces now, m/s², in the level's axes.
    pub accel: Vec2,
    pub(super) cos: f32,
    pub(super) sin: f32,
}

impl Drone {
    pub(super) fn new(start: DroneStart, speed: f32) -> Drone {
        let angle_deg = start.angle_deg.rem_euclid(360.0);
        let (sin, cos) = angle_deg.to_radians().sin_cos();
        Drone {
            position: Vec2::new(start.x, start.y),
            angle_deg,
            speed,
            velocity: Vec2::ZERO,
            yaw_rate: 0.0,
            accel: Vec2::ZERO,
            cos,
            sin,
        }
    }

    /// Turns the heading by `degrees` (counter-clockwise on screen).
    pub(super) fn turn_by_deg(&mut self, degrees: f32) {
        self.angle_deg = (self.angle_deg + degrees).rem_euclid(360.0);
        (self.sin, self.cos) = self.angle_deg.to_radians().sin_cos();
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
            self.turn_by_deg(f32::from(c.rotate) * k.turn_rate_deg);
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
