//! The view of one row's episode that the oracle's pilot plans on ([`super::Oracle`],
//! [`super::tracking`]): either the level itself (the oracle: its still obstacles indexed
//! and flooded from the target, the moving ones foreseen along their paths) or the map the
//! drone fused from its own lidar (the planner: [`quadseek_sim::map`]); the drone's pose as
//! the pilot keeps it; and what ending a step somewhere costs.

use glam::Vec2;

use quadseek_sim::env::{Setpoint, contact};
use quadseek_sim::geometry::Aabb;
use quadseek_sim::level::{DistanceField, Feasibility};
use quadseek_sim::map::MapSensor;
use quadseek_sim::world::{Nearby, World};
use quadseek_sim::{Drone, Env, Level, Outcome};

use super::flight_cost::Cost;
use super::sensed_map::SensedMap;

/// One row's episode: what the pilot knows of the world, and the drone's pose.
pub struct Flight {
    known: Known,
    pub drone: Drone,
    /// The quadrotor's pilot's estimate of the wind (m/s), and the state it predicted
    /// for now.
    pub wind: Vec2,
    pub predicted: Option<Drone>,
    /// The set-points on their way to the airframe (the action latency), oldest first.
    pub queued: Vec<Setpoint>,
}

/// What the pilot plans on.
enum Known {
    Level(Box<LevelView>),
    /// The fused map, the planner on it and the guard of the swept readings.
    Map(Box<SensedMap>),
}

/// The whole level, as the oracle sees it.
struct LevelView {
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
}

impl Flight {
    /// The episode `env` has just begun, seen whole. The field is flooded around the still
    /// obstacles only: a moving one is met where it will be, not where it started.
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
        let view = LevelView {
            field: DistanceField::new(&still, &Feasibility::for_object_size(object_size)),
            flown,
            still,
            world,
            nearby: Nearby::default(),
            movers,
            ahead: Vec::new(),
        };
        Flight::knowing(Known::Level(Box::new(view)), env)
    }

    /// The episode `env` has just begun, known only as the drone senses it: an empty map
    /// of the world's size and the target's place, filled as it flies
    /// ([`Flight::foresee`]).
    pub fn sensed(env: &Env, object_size: f32) -> Flight {
        Flight::knowing(Known::Map(Box::new(SensedMap::new(env, object_size))), env)
    }

    fn knowing(known: Known, env: &Env) -> Flight {
        Flight {
            known,
            drone: *env.drone(),
            wind: Vec2::ZERO,
            predicted: None,
            queued: Vec::new(),
        }
    }

    /// The map the planner fuses, where this flight knows only what it sensed.
    pub fn map(&self) -> Option<&MapSensor> {
        match &self.known {
            Known::Level(_) => None,
            Known::Map(sensed) => Some(sensed.sensor()),
        }
    }

    /// Whether any obstacle is known to move, so that a stopped drone may still be hit.
    pub fn has_movers(&self) -> bool {
        match &self.known {
            Known::Level(view) => !view.movers.is_empty(),
            Known::Map(..) => false,
        }
    }

    /// Whether `env`'s episode can be flown on this view again: on the level seen whole,
    /// with the same obstacles moving (a fixed level is indexed and flooded once); never
    /// for a map, which each episode fuses anew.
    pub fn is_on(&self, env: &Env) -> bool {
        match &self.known {
            Known::Level(view) => {
                view.flown == *env.level()
                    && (view.movers.iter().copied())
                        .eq(env.moving_obstacles_ahead(0).map(|(i, _)| i))
            }
            Known::Map(..) => false,
        }
    }

    /// Brings the view up to `env`'s step: foresees where its moving obstacles will be
    /// over the next `horizon` contact tests (the oracle sees the whole level), or fuses
    /// the lidar's scan into the map and plans again (the planner).
    pub fn foresee(&mut self, env: &Env, horizon: u32) {
        let view = match &mut self.known {
            Known::Level(view) => view,
            Known::Map(sensed) => {
                sensed.sense(env);
                return;
            }
        };
        view.ahead.clear();
        if view.movers.is_empty() {
            return;
        }
        for k in 1..=u64::from(horizon) {
            view.ahead
                .extend(env.moving_obstacles_ahead(k).map(|(_, b)| b));
        }
    }

    /// How good ending a contact test at `drone` is, `tests` contact tests from now (the
    /// moving obstacles are met where they will be then): lower is better, a collision
    /// worst.
    pub fn cost(&mut self, drone: &Drone, object_size: f32, tests: u32) -> Cost {
        let p = drone.position;
        let view = match &mut self.known {
            Known::Level(view) => view,
            Known::Map(sensed) => return sensed.cost(self.drone.position, drone, object_size),
        };
        view.world.gather(p, object_size, &mut view.nearby);
        let outcome = contact(&view.still, &view.nearby, p, object_size);
        if outcome == Outcome::Collided || view.meets_a_mover(p, object_size, tests) {
            return Cost::Collides;
        }
        match outcome {
            Outcome::ReachedTarget => Cost::Reaches,
            // Cut off from the target (or too close to a wall for the lattice): better
            // than a crash, worse than anywhere on the plan.
            _ => Cost::Flies(view.field.distance(p).unwrap_or(f32::MAX)),
        }
    }
}

impl LevelView {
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
