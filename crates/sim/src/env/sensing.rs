//! What the drone senses each step: the lidar's scan, the conditions' noise on it, and the
//! fused map it feeds.

use glam::Vec2;

use super::{Env, sensor_noise};
use crate::Drone;
use crate::SimRng;
use crate::config::ConditionsConfig;
use crate::map::MapSensor;
use crate::world::Nearby;

impl Env {
    /// Empties the fused map for an episode on the installed level.
    pub(super) fn reset_map(&mut self) {
        if let Some(map) = &mut self.map {
            let world = Vec2::new(self.level.width, self.level.height);
            map.reset(world, self.level.target_position());
        }
    }

    /// Gathers nearby obstacles at the current position and scans the lidar.
    pub(super) fn sense(&mut self) {
        self.world
            .gather(self.drone.position, self.reach, &mut self.nearby);
        self.scan();
        self.distance = self.level.target_position().distance(self.drone.position);
    }

    /// Scans the lidar, and makes of its exact readings the sensed ones.
    pub(super) fn scan(&mut self) {
        let world = Vec2::new(self.level.width, self.level.height);
        self.lidar.scan(
            self.drone.position,
            self.drone.cos,
            self.drone.sin,
            world,
            &self.nearby,
        );
        let conditions = &self.conditions;
        let range_m = self.lidar.range() * self.config.motion().quadrotor.metres_per_px;
        let rng = &mut self.noise_rng;
        sense_readings(
            self.lidar.readings(),
            &mut self.sensed,
            conditions,
            range_m,
            rng,
        );
        if let Some(map) = &mut self.map {
            let around = (world, &self.nearby);
            scan_map(map, &self.drone, around, (conditions, range_m), rng);
        }
    }

    /// Scans `sensor`'s lidar returns from the drone's true pose, as the env's own map
    /// sensor does, with this episode's lidar noise drawn from `rng`: for a pilot that fuses
    /// a map of its own (the planner).
    pub fn scan_returns(&self, sensor: &mut MapSensor, rng: &mut SimRng) {
        let world = Vec2::new(self.level.width, self.level.height);
        let range_m = self.lidar.range() * self.config.motion().quadrotor.metres_per_px;
        let noise = (&self.conditions, range_m);
        scan_map(sensor, &self.drone, (world, &self.nearby), noise, rng);
    }
}

/// Scans `map`'s lidar returns from `drone`'s true pose, against the `nearby` obstacles
/// and the walls of a `world`-sized box, with the lidar noise of `conditions` (for a
/// `range_m`-metre lidar) drawn from `rng`.
fn scan_map(
    map: &mut MapSensor,
    drone: &Drone,
    (world, nearby): (Vec2, &Nearby),
    (conditions, range_m): (&ConditionsConfig, f32),
    rng: &mut SimRng,
) {
    map.scan(
        drone.position,
        (drone.cos, drone.sin),
        world,
        nearby,
        |exact, sensed| sense_readings(exact, sensed, conditions, range_m, rng),
    );
}

/// The `exact` readings (of a `range_m`-metre lidar) as sensed under `conditions`.
fn sense_readings(
    exact: &[f32],
    sensed: &mut [f32],
    conditions: &ConditionsConfig,
    range_m: f32,
    rng: &mut SimRng,
) {
    if conditions.has_lidar_noise() {
        sensor_noise::perturb_readings(exact, sensed, conditions, range_m, rng);
    } else {
        sensed.copy_from_slice(exact);
    }
}
