//! The oracle's view of one row's episode ([`super::Oracle`], [`super::tracking`]): the
//! level indexed and flooded from the target, the drone's pose as the oracle keeps it, and
//! what ending a step somewhere costs.

use glam::Vec2;

use quadseek_sim::env::{Setpoint, contact};
use quadseek_sim::level::{DistanceField, Feasibility};
use quadseek_sim::world::{Nearby, World};
use quadseek_sim::{Drone, Level, Outcome};

/// One row's episode: the level, indexed and flooded, and the drone's pose.
pub struct Flight {
    level: Level,
    world: World,
    nearby: Nearby,
    field: DistanceField,
    pub drone: Drone,
    /// The quadrotor's pilot's estimate of what pushes the drone besides its own thrust and
    /// the drag in calm air (the wind, m/s²), and the state it predicted for now.
    pub disturbance: Vec2,
    pub predicted: Option<Drone>,
    /// The set-points on their way to the airframe (the action latency), oldest first.
    pub queued: Vec<Setpoint>,
}

impl Flight {
    pub fn new(level: &Level, drone: Drone, object_size: f32) -> Flight {
        let mut world = World::default();
        world.index_level(level, object_size);
        Flight {
            level: level.clone(),
            world,
            nearby: Nearby::default(),
            field: DistanceField::new(level, &Feasibility::for_object_size(object_size)),
            drone,
            disturbance: Vec2::ZERO,
            predicted: None,
            queued: Vec::new(),
        }
    }

    /// Whether this episode is on `level` (a fixed level is indexed and flooded once).
    pub fn is_on(&self, level: &Level) -> bool {
        self.level == *level
    }

    /// How good ending a step at `drone` is: lower is better, a collision worst.
    pub fn cost(&mut self, drone: &Drone, object_size: f32) -> Cost {
        let p = drone.position;
        self.world.gather(p, object_size, &mut self.nearby);
        match contact(&self.level, &self.nearby, p, object_size) {
            Outcome::Collided => Cost::Collides,
            Outcome::ReachedTarget => Cost::Reaches,
            // Cut off from the target (or too close to a wall for the lattice): better
            // than a crash, worse than anywhere on the plan.
            _ => Cost::Flies(self.field.distance(p).unwrap_or(f32::MAX)),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cost {
    Reaches,
    Flies(f32),
    Collides,
}

impl Cost {
    /// Lower is better; reaching the target a step later ranks below reaching it now.
    pub fn rank(self, later: bool) -> f32 {
        match self {
            Cost::Reaches if later => f32::MIN,
            Cost::Reaches => f32::NEG_INFINITY,
            Cost::Flies(d) => d,
            Cost::Collides => f32::INFINITY,
        }
    }
}
