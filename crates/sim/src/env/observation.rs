//! What the policy reads: the observation's blocks written in their order, from the
//! sensed lidar readings and the drone's pose as its own sensors give it.

use super::{Env, sensor_noise};
use crate::config::{SPREAD_SCALE, StateType};

impl Env {
    pub(super) fn write_observation(&mut self) {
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
        let obs = &mut self.obs;
        let speed = (d.speed / self.config.speed_scale()).min(1.0);
        match self.config.sensors().state {
            StateType::Lidar | StateType::LidarStuck | StateType::LidarBearing => {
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
