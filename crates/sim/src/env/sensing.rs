//! What the drone senses each step: the lidar's scan, the conditions' noise on it, and the
//! fused map it feeds.

use glam::Vec2;

use super::{Env, sensor_noise};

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
        if conditions.has_lidar_noise() {
            let range_m = self.lidar.range() * self.config.motion().quadrotor.metres_per_px;
            sensor_noise::perturb_readings(
                self.lidar.readings(),
                &mut self.sensed,
                conditions,
                range_m,
                &mut self.noise_rng,
            );
        } else {
            self.sensed.copy_from_slice(self.lidar.readings());
        }
    }
}
