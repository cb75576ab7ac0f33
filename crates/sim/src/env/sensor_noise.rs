//! What imperfect sensors make of the world: the lidar's range noise, dropouts and
//! spurious returns, and the noise on the drone's own pose as the target sensor sees it.
//! Every draw comes from the env's noise stream; nothing is drawn for a condition that is
//! off, so exact sensors leave the stream (and the observation) as they were.

use glam::Vec2;
use rand::RngExt;
use rand_distr::StandardNormal;

use crate::SimRng;
use crate::config::ConditionsConfig;

/// A standard normal draw. rand_distr's ziggurat: about a tenth of Box–Muller's cost
/// (`bench sim --dynamics quadrotor --wind-turbulence 0.5 --lidar-noise 1` ran at 30 % of
/// the kinematic rate with Box–Muller pairs, BENCHMARKS.md).
#[inline]
pub fn normal(rng: &mut SimRng) -> f32 {
    rng.sample(StandardNormal)
}

/// Two independent standard normal draws, as a vector.
#[inline]
pub(crate) fn normal_pair(rng: &mut SimRng) -> Vec2 {
    Vec2::new(normal(rng), normal(rng))
}

/// Writes into `sensed` the readings a noisy lidar gives for the `exact` ones (fractions of
/// a `range_m`-metre range). Per reading: a dropout (chance `lidar_dropout`) reads the full
/// range; else a spurious return (chance `lidar_spurious`) reads uniformly short of the
/// true one; else a return reads r + σ(r)·ξ. A ray that saw nothing returns nothing to
/// perturb, unless spuriously.
pub(crate) fn perturb_readings(
    exact: &[f32],
    sensed: &mut [f32],
    c: &ConditionsConfig,
    range_m: f32,
    rng: &mut SimRng,
) {
    let odd = c.lidar_dropout + c.lidar_spurious;
    for (out, &reading) in sensed.iter_mut().zip(exact) {
        let event = if odd > 0.0 { rng.random::<f32>() } else { 1.0 };
        *out = if event < c.lidar_dropout {
            1.0
        } else if event < odd {
            reading * rng.random::<f32>()
        } else if reading < 1.0 && c.lidar_noise > 0.0 {
            let sigma = c.lidar_sigma(reading * range_m) / range_m;
            (reading + sigma * normal(rng)).clamp(0.0, 1.0)
        } else {
            reading
        };
    }
}

/// The drone's position (px) and heading (cos, sin) as its own pose sensors give them to
/// the target sensor.
pub(crate) fn perturb_pose(
    position: Vec2,
    angle_deg: f32,
    c: &ConditionsConfig,
    metres_per_px: f32,
    rng: &mut SimRng,
) -> (Vec2, f32, f32) {
    let mut position = position;
    if c.position_noise > 0.0 {
        position += c.position_noise / metres_per_px * normal_pair(rng);
    }
    let mut angle_deg = angle_deg;
    if c.heading_noise_deg > 0.0 {
        angle_deg += c.heading_noise_deg * normal(rng);
    }
    let (sin, cos) = angle_deg.to_radians().sin_cos();
    (position, cos, sin)
}
