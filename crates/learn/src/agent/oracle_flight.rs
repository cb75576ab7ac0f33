//! The oracle's view of one row's episode ([`super::Oracle`], [`super::tracking`]): the
//! level's still obstacles indexed and flooded from the target, the moving ones foreseen
//! along their paths, the drone's pose as the oracle keeps it, and what ending a step
//! somewhere costs.

use glam::Vec2;

use quadseek_sim::env::{Setpoint, contact};
use quadseek_sim::geometry::Aabb;
use quadseek_sim::level::{DistanceField, Feasibility};
use quadseek_sim::world::{Nearby, World};
use quadseek_sim::{Drone, Env, Level, Outcome};

/// One row's episode: the level, indexed and flooded, and the drone's pose.
pub struct Flight {
    /// The level as the env flies it, and the part of it planned on: its still obstacles.
    flown: Level,
    still: Level,
    world: World,
    nearby: Nearby,
    field: DistanceField,
    /// The moving obstacles' indices in the level, and their boxes 1, 2, … contact tests
    /// ahead (a row of `movers.len()` boxes for each test).
    movers: Vec<usize>,
    ahead: Vec<Aabb>,
    pub drone: Drone,
    /// The quadrotor's pilot's estimate of the wind (m/s), and the state it predicted
    /// for now.
    pub wind: Vec2,
    pub predicted: Option<Drone>,
    /// The set-points on their way to the airframe (the action latency), oldest first.
    pub queued: Vec<Setpoint>,
}

impl Flight {
    /// The episode `env` has just begun. The field is flooded around the still obstacles
    /// only: a moving one is met where it will be, not where it started.
    pub fn new(env: &Env, object_size: f32) -> Flight {
        let movers: Vec<usize> = env.moving_obstacles_ahead(0).map(|(i, _)| i).collect();
        let flown = env.level().clone();
        let still = if movers.is_empty() {
            flown.clone()
        } else {
            let mut i = 0;
            let still = flown.edited(|d| {
                d.obstacles.retain(|_| {
                    i += 1;
                    !movers.contains(&(i - 1))
                })
            });
            // Taking obstacles away leaves a valid level.
            still.unwrap_or_else(|_| flown.clone())
        };
        let mut world = World::default();
        world.index_level(&still, object_size);
        Flight {
            field: DistanceField::new(&still, &Feasibility::for_object_size(object_size)),
            flown,
            still,
            world,
            nearby: Nearby::default(),
            movers,
            ahead: Vec::new(),
            drone: *env.drone(),
            wind: Vec2::ZERO,
            predicted: None,
            queued: Vec::new(),
        }
    }

    /// Whether any obstacle moves, so that a stopped drone may still be hit.
    pub fn has_movers(&self) -> bool {
        !self.movers.is_empty()
    }

    /// Whether `env`'s episode is on this level with the same obstacles moving (a fixed
    /// level is indexed and flooded once).
    pub fn is_on(&self, env: &Env) -> bool {
        self.flown == *env.level()
            && (self.movers.iter().copied()).eq(env.moving_obstacles_ahead(0).map(|(i, _)| i))
    }

    /// Foresees where `env`'s moving obstacles will be over the next `horizon` contact
    /// tests (their paths are known: the oracle sees the whole level).
    pub fn foresee(&mut self, env: &Env, horizon: u32) {
        self.ahead.clear();
        if self.movers.is_empty() {
            return;
        }
        for k in 1..=u64::from(horizon) {
            self.ahead
                .extend(env.moving_obstacles_ahead(k).map(|(_, b)| b));
        }
    }

    /// How good ending a contact test at `drone` is, `tests` contact tests from now (the
    /// moving obstacles are met where they will be then): lower is better, a collision
    /// worst.
    pub fn cost(&mut self, drone: &Drone, object_size: f32, tests: u32) -> Cost {
        let p = drone.position;
        self.world.gather(p, object_size, &mut self.nearby);
        let outcome = contact(&self.still, &self.nearby, p, object_size);
        if outcome == Outcome::Collided || self.meets_a_mover(p, object_size, tests) {
            return Cost::Collides;
        }
        match outcome {
            Outcome::ReachedTarget => Cost::Reaches,
            // Cut off from the target (or too close to a wall for the lattice): better
            // than a crash, worse than anywhere on the plan.
            _ => Cost::Flies(self.field.distance(p).unwrap_or(f32::MAX)),
        }
    }

    /// Whether the drone at `p` overlaps a moving obstacle `tests` contact tests from now
    /// (beyond the foreseen horizon, where it will be at its end).
    fn meets_a_mover(&self, p: Vec2, object_size: f32, tests: u32) -> bool {
        let n = self.movers.len();
        if n == 0 || self.ahead.is_empty() {
            return false;
        }
        let row = (tests.max(1) as usize).min(self.ahead.len() / n) - 1;
        let drone = Aabb::square(p, object_size);
        self.ahead[row * n..(row + 1) * n]
            .iter()
            .any(|b| b.overlaps(&drone))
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
