//! What the policy reads: the observation's blocks written in their order, from the
//! sensed lidar readings, the drone's pose as its own sensors give it, and the map fused
//! from both.

use super::{Env, sensor_noise};
use crate::config::{SPREAD_SCALE, StateType, WAYPOINT_LOOKAHEAD};

impl Env {
    /// Writes the observation from the sensors' last readings; `fuse` takes the lidar's
    /// readings into the fused map first (not when a restored map already holds them).
    pub(super) fn write_observation(&mut self, fuse: bool) {
        let d = self.drone;
        let conditions = &self.conditions;
        // The pose the drone's own sensors give: exact, or with the conditions' noise.
        let (position, cos, sin) = if conditions.has_pose_noise() {
            sensor_noise::perturb_pose(
                d.position,
                d.angle_deg,
                conditions,
                self.config.motion().quadrotor.metres_per_px,
                &mut self.noise_rng,
            )
        } else {
            (d.position, d.cos, d.sin)
        };
        self.sensed_pose = (position, cos, sin);
        if let Some(map) = &mut self.map {
            map.sense(position, cos, sin, fuse);
        }
        let obs = &mut self.obs;
        let speed = (d.speed / self.config.speed_scale()).min(1.0);
        match self.config.sensors().state {
            StateType::Lidar
            | StateType::LidarStuck
            | StateType::LidarBearing
            | StateType::LidarMap
            | StateType::LidarMapWaypoint => {
                let rays = self.config.sensors().rays;
                obs[..rays].copy_from_slice(&self.sensed);
                let delta = self.level.target_position() - position;
                let range = self.config.sensors().target_range;
                let mut forward = (delta.x * cos - delta.y * sin) / range;
                let mut lateral = (-delta.x * sin - delta.y * cos) / range;
                let norm = (forward * forward + lateral * lateral).sqrt();
                let (bearing_forward, bearing_lateral) = if norm > 0.0 {
                    (forward / norm, lateral / norm)
                } else {
                    (0.0, 0.0)
                };
                // Beyond the sensor's range only the direction is known.
                if norm > 1.0 {
                    (forward, lateral) = (bearing_forward, bearing_lateral);
                }
                obs[rays] = speed;
                obs[rays + 1] = forward;
                obs[rays + 2] = lateral;
                let mut next = rays + 3;
                if self.config.sensors().state == StateType::LidarBearing {
                    obs[next] = bearing_forward;
                    obs[next + 1] = bearing_lateral;
                    next += 2;
                }
                if self.config.sensors().state != StateType::Lidar {
                    obs[next] = self.spread.map_or(1.0, |s| (s / SPREAD_SCALE).min(1.0));
                    next += 1;
                }
                if let Some(map) = &self.map {
                    let readings = map.readings();
                    obs[next..next + readings.len()].copy_from_slice(readings);
                    next += readings.len();
                    if let Some(waypoint) = map.waypoint(position) {
                        let delta = waypoint.position - position;
                        let forward = delta.x * cos - delta.y * sin;
                        let lateral = -delta.x * sin - delta.y * cos;
                        let distance = (forward * forward + lateral * lateral).sqrt();
                        let unit = if distance > 0.0 { 1.0 / distance } else { 0.0 };
                        obs[next] = forward * unit;
                        obs[next + 1] = lateral * unit;
                        obs[next + 2] = (distance / WAYPOINT_LOOKAHEAD).min(1.0);
                    }
                }
            }
            StateType::Position => {
                let (w, h) = (self.level.width, self.level.height);
                obs[..7].copy_from_slice(&[
                    (position.x / w).clamp(0.0, 1.0),
                    (position.y / h).clamp(0.0, 1.0),
                    cos,
                    sin,
                    speed,
                    self.level.target.x / w,
                    self.level.target.y / h,
                ]);
            }
        }
        if let Some(q) = self.config.quadrotor() {
            // Velocity and yaw rate from the airframe's own (exact) inertial sensing.
            let top = q.terminal_airspeed();
            let signed = |x: f32| x.clamp(-1.0, 1.0);
            let at = obs.len() - 3;
            let motion = &mut obs[at..];
            motion[0] = signed(d.velocity.dot(d.forward()) / top);
            motion[1] = signed(d.velocity.dot(d.left()) / top);
            motion[2] = signed(d.yaw_rate / q.max_yaw_rate);
        }
    }
}
