//! What the planner's pilot knows of an episode ([`super::oracle_flight::Flight::sensed`]):
//! the map it fuses from the lidar's returns, the planner on it, and the swept readings of
//! the last scan as its reactive guard; and what ending a step somewhere costs on them.
//!
//! The map alone flew the thesis grid at 62 %: the planner took shortest paths backwards
//! and sideways into what its front lidar had never seen, and clipped corners no centre ray
//! met. Two rules a roboticist would give a drone whose lidar looks ahead brought it to
//! 93 % and the 17-level suite to 17/17 (BENCHMARKS.md, "The planner's guard"):
//! - it does not fly farther along a ray than the box's swept reading there says is free;
//! - it does not fly where no ray guards it: beyond the lidar's field of view by more than
//!   the guard's spread.

use glam::Vec2;

use quadseek_sim::geometry::heading_vector;
use quadseek_sim::map::MapSensor;
use quadseek_sim::{Drone, Env, SimRng, derive_seed, rng_from_seed};

use super::flight_cost::Cost;

/// The planner's own lidar-noise stream, apart from the env's.
const PLANNER_NOISE_STREAM: u64 = 0x706c_616e;

/// A swept reading guards travel within this fraction of the rays' spacing of its ray:
/// the ray nearest the travel, and no other.
const GUARD_SPREAD: f32 = 0.6;

/// Travel shorter than this (px) is a hover or a turn, which the guard lets be.
const STILL: f32 = 0.5;

pub struct SensedMap {
    sensor: MapSensor,
    noise: SimRng,
    /// The last scan's swept rays: unit direction and the box's free flight along it.
    flights: Vec<(Vec2, f32)>,
    /// cos of the largest angle between the heading and the travel.
    look_cos: f32,
    /// cos of the largest angle between a travel and a ray that guards it.
    guard_cos: f32,
}

impl SensedMap {
    /// The episode `env` has just begun: an empty map of the world's size and the
    /// target's place, for a drone of side `object_size`.
    pub fn new(env: &Env, object_size: f32) -> SensedMap {
        let sensors = env.config().sensors();
        let mut sensor = MapSensor::new(sensors, object_size, true);
        let level = env.level();
        sensor.reset(
            Vec2::new(level.width(), level.height()),
            level.target_position(),
        );
        // Seeded by where the episode starts, so that each episode draws its own noise
        // and a replay of it the same.
        let start = env.drone().position;
        let seed = u64::from(start.x.to_bits()) << 32 | u64::from(start.y.to_bits());
        // Odd ray counts look over the 180° ahead, even ones all round.
        let (field_deg, spacing_deg) = match sensors.rays {
            1 => (0.0, 180.0),
            n if n % 2 == 1 => (90.0, 180.0 / (n - 1) as f32),
            n => (180.0, 360.0 / n as f32),
        };
        let guard_deg = GUARD_SPREAD * spacing_deg;
        let look_deg = (field_deg + guard_deg).min(180.0);
        SensedMap {
            sensor,
            noise: rng_from_seed(derive_seed(seed, PLANNER_NOISE_STREAM)),
            flights: Vec::with_capacity(sensors.rays),
            look_cos: if look_deg >= 180.0 {
                -2.0
            } else {
                look_deg.to_radians().cos()
            },
            guard_cos: guard_deg.to_radians().cos(),
        }
    }

    /// The map fused so far and the planner on it.
    pub fn sensor(&self) -> &MapSensor {
        &self.sensor
    }

    /// Fuses `env`'s scan of this step into the map, plans again, and keeps its swept
    /// readings for the guard.
    pub fn sense(&mut self, env: &Env) {
        env.scan_returns(&mut self.sensor, &mut self.noise);
        let (position, cos, sin) = env.sensed_pose();
        self.sensor.sense(position, cos, sin, true);
        let margin = env.config().lidar_margin();
        self.flights.clear();
        for end in env.lidar().ends_at(Vec2::ZERO, env.sensed_readings()) {
            let reach = end.length();
            if reach > 0.0 {
                self.flights.push((end / reach, reach - margin));
            }
        }
    }

    /// The cost of flying from `from` to end a contact test as `drone`: a collision where
    /// the guard forbids the travel or the box meets a cell seen occupied (or leaves the
    /// world), the target where it touches it, else the planned distance.
    pub fn cost(&mut self, from: Vec2, drone: &Drone, object_size: f32) -> Cost {
        let p = drone.position;
        let travel = p - from;
        let length = travel.length();
        if length > STILL {
            let along = travel / length;
            if along.dot(heading_vector(drone.angle_deg)) < self.look_cos {
                return Cost::Collides;
            }
            let guard_cos = self.guard_cos;
            let unsafe_along =
                |&(dir, flight): &(Vec2, f32)| along.dot(dir) > guard_cos && length > flight;
            if self.flights.iter().any(unsafe_along) {
                return Cost::Collides;
            }
        }
        if self.sensor.map().box_blocked(p, object_size) {
            return Cost::Collides;
        }
        let d = (p - self.sensor.target()).abs();
        if d.x < object_size && d.y < object_size {
            return Cost::Reaches;
        }
        let distance = (self.sensor.planner_mut()).and_then(|planner| planner.distance(p));
        Cost::Flies(distance.unwrap_or(f32::MAX))
    }
}
