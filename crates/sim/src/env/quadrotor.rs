//! The quadrotor seen from above (`--dynamics quadrotor`): set-points reached through
//! first-order lags, drag on the airspeed, wind and force kicks, in SI units.
//!
//! A control step holds one [`Setpoint`] for `physics_hz / control_hz` physics steps of
//! h = 1 / `physics_hz`, each in this order ([`physics_step`]):
//!
//! 1. a_target = u_fwd · forward(ψ) + u_left · left(ψ)
//! 2. a ← a + (1 − exp(−h / `accel_lag`)) · (a_target − a)
//! 3. ω ← ω + (1 − exp(−h / `yaw_lag`)) · (u_ω − ω)
//! 4. ψ ← ψ + h · ω
//! 5. v_rel = v − w, where w is the wind at the drone ([`Wind`])
//! 6. v ← v + h · (a − `drag_linear` · v_rel − `drag_quadratic` · |v_rel| · v_rel + f / `mass`)
//! 7. p ← p + h · v
//!
//! and then the env tests contact, as the kinematic model does after every move. Every
//! vector is in the level's axes (x right, y down); p is in pixels in the level and in
//! metres here.

use glam::Vec2;
use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::Drone;
use crate::SimRng;
use crate::action::Command;
use crate::config::{ConditionsConfig, Quadrotor};
use crate::env::sensor_noise::normal_pair;

/// A command to the airframe: an acceleration in its own frame (forward, left), m/s², and
/// a yaw rate, rad/s (positive turns counter-clockwise on screen, as the heading grows).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Setpoint {
    pub forward: f32,
    pub left: f32,
    pub yaw_rate: f32,
}

impl Setpoint {
    /// The set-point of a discrete action, so that every action set and the keyboard fly the
    /// quadrotor:
    /// - forward, backward, left and right ask for `max_accel` along that body axis (both at
    ///   once, the norm clip makes it `max_accel` on the diagonal);
    /// - combined with decelerate they ask for half of it (a gentle push);
    /// - accelerate alone asks for `max_accel` forward;
    /// - decelerate alone brakes: it asks for the acceleration that would cancel the
    ///   ground velocity within one control step against the drag of the air `wind`
    ///   (m/s) blows, clipped to `max_accel`: an ideal velocity loop, as a flight
    ///   controller's integrator makes one in a steady wind, so that the brake stops the
    ///   drone in a wind it can hold against instead of leaving it to drift downwind;
    /// - rotate asks for ±`max_yaw_rate`;
    /// - no motion asks for nothing: the drone coasts and drag slows it.
    pub fn from_command(c: Command, drone: &Drone, q: &Quadrotor, wind: Vec2) -> Setpoint {
        let a = q.max_accel;
        let (forward, left) = if c.forward != 0 || c.lateral != 0 {
            let push = if c.accelerate < 0 { 0.5 * a } else { a };
            (f32::from(c.forward) * push, f32::from(c.lateral) * push)
        } else if c.accelerate > 0 {
            (a, 0.0)
        } else if c.accelerate < 0 {
            let airspeed = drone.velocity - wind;
            let drag = q.drag_linear * airspeed + q.drag_quadratic * airspeed.length() * airspeed;
            let brake = drag - drone.velocity * q.control_hz as f32;
            (brake.dot(drone.forward()), brake.dot(drone.left()))
        } else {
            (0.0, 0.0)
        };
        Setpoint {
            forward,
            left,
            yaw_rate: f32::from(c.rotate) * q.max_yaw_rate,
        }
        .clipped(q)
    }

    /// The set-point of a continuous action in [−1, 1]³ (values outside are clipped):
    /// u_fwd = `max_accel`·x₀, u_left = `max_accel`·x₁, then the norm clip, and
    /// u_ω = `max_yaw_rate`·x₂.
    pub fn from_unit(action: [f32; 3], q: &Quadrotor) -> Setpoint {
        let unit = |x: f32| if x.is_nan() { 0.0 } else { x.clamp(-1.0, 1.0) };
        Setpoint {
            forward: q.max_accel * unit(action[0]),
            left: q.max_accel * unit(action[1]),
            yaw_rate: q.max_yaw_rate * unit(action[2]),
        }
        .clipped(q)
    }

    /// The acceleration scaled down to norm `max_accel` if above it, the yaw rate clamped.
    fn clipped(self, q: &Quadrotor) -> Setpoint {
        let norm = self.forward.hypot(self.left);
        let scale = if norm > q.max_accel {
            q.max_accel / norm
        } else {
            1.0
        };
        Setpoint {
            forward: self.forward * scale,
            left: self.left * scale,
            yaw_rate: self.yaw_rate.clamp(-q.max_yaw_rate, q.max_yaw_rate),
        }
    }
}

/// The constants of one physics step of h = 1 / `physics_hz`, worked out once per env:
/// the lags' gains 1 − exp(−h/τ) and the gust's decay and spread.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Rates {
    h: f32,
    accel: f32,
    yaw: f32,
    metres_per_px: f32,
    /// exp(−h/T) and σ·√(1 − exp(−2h/T)).
    gust_decay: f32,
    gust_spread: f32,
}

impl Rates {
    pub(crate) fn new(q: &Quadrotor, c: &ConditionsConfig) -> Rates {
        let h = 1.0 / q.physics_hz as f32;
        let gust_decay = (-h / c.wind_correlation).exp();
        Rates {
            h,
            accel: 1.0 - (-h / q.accel_lag).exp(),
            yaw: 1.0 - (-h / q.yaw_lag).exp(),
            metres_per_px: q.metres_per_px,
            gust_decay,
            gust_spread: c.wind_turbulence * (1.0 - gust_decay * gust_decay).sqrt(),
        }
    }
}

/// One physics step (steps 1–7 of the module's equations): `wind` is the wind at the
/// drone (m/s) and `kick` the external force of this step (N).
pub(crate) fn physics_step(
    drone: &mut Drone,
    u: Setpoint,
    wind: Vec2,
    kick: Vec2,
    q: &Quadrotor,
    r: &Rates,
) {
    let h = r.h;
    let target = u.forward * drone.forward() + u.left * drone.left();
    drone.accel += r.accel * (target - drone.accel);
    drone.yaw_rate += r.yaw * (u.yaw_rate - drone.yaw_rate);
    if drone.yaw_rate != 0.0 {
        drone.turn_by_deg((h * drone.yaw_rate).to_degrees());
    }
    let relative = drone.velocity - wind;
    let drag = q.drag_linear * relative + q.drag_quadratic * relative.length() * relative;
    drone.velocity += h * (drone.accel - drag + kick / q.mass);
    drone.position += h * drone.velocity / r.metres_per_px;
}

/// The airframe without kicks, in a steady wind the caller estimates: what a controller
/// that knows the model but not the wind predicts (the oracle's). With no wind its steps
/// are the env's in calm air, exactly.
#[derive(Clone, Copy, Debug)]
pub struct AirframeModel {
    q: Quadrotor,
    rates: Rates,
}

impl AirframeModel {
    pub fn new(q: &Quadrotor) -> AirframeModel {
        AirframeModel {
            q: *q,
            rates: Rates::new(q, &ConditionsConfig::default()),
        }
    }

    pub fn quadrotor(&self) -> &Quadrotor {
        &self.q
    }

    /// One physics step of `drone` holding `u` in the wind `wind` (m/s).
    pub fn physics_step(&self, drone: &mut Drone, u: Setpoint, wind: Vec2) {
        physics_step(drone, u, wind, Vec2::ZERO, &self.q, &self.rates);
    }

    /// How much more drag a gust of 1 m/s along the airspeed brings at `airspeed` (m/s),
    /// 1/s: the slope of step 6's drag, with which a velocity miss is read as a wind.
    pub fn drag_slope(&self, airspeed: f32) -> f32 {
        self.q.drag_linear + 2.0 * self.q.drag_quadratic * airspeed
    }
}

/// The wind: the mean plus an Ornstein–Uhlenbeck gust on each axis,
/// g ← g·exp(−h/T) + σ·√(1 − exp(−2h/T))·ξ, with T = `wind_correlation` and σ =
/// `wind_turbulence`. The air moves as one over the level.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Wind {
    /// The gust g, m/s.
    pub gust: Vec2,
}

impl Wind {
    /// A gust drawn from the process's stationary law (each axis N(0, σ²)), so that an
    /// episode starts in turbulence as settled as it will be later.
    pub(crate) fn settled(c: &ConditionsConfig, rng: &mut SimRng) -> Wind {
        let gust = if c.wind_turbulence > 0.0 {
            c.wind_turbulence * normal_pair(rng)
        } else {
            Vec2::ZERO
        };
        Wind { gust }
    }

    /// Advances the gust by a physics step and returns the wind at the drone, m/s.
    pub(crate) fn step(&mut self, c: &ConditionsConfig, r: &Rates, rng: &mut SimRng) -> Vec2 {
        if c.wind_turbulence > 0.0 {
            let xi = normal_pair(rng);
            self.gust = self.gust * r.gust_decay + r.gust_spread * xi;
        }
        self.now(c)
    }

    /// The wind at the drone, m/s.
    pub fn now(&self, c: &ConditionsConfig) -> Vec2 {
        Vec2::new(c.wind_mean_x, c.wind_mean_y) + self.gust
    }
}

/// This physics step's force kick (N): with chance `kick_probability`, a force uniform in
/// size up to `kick_force` and uniform in direction (Aerial Gym's disturbances), else none.
pub(crate) fn kick(c: &ConditionsConfig, rng: &mut SimRng) -> Vec2 {
    if c.kick_probability <= 0.0 || c.kick_force <= 0.0 {
        return Vec2::ZERO;
    }
    if rng.random::<f32>() >= c.kick_probability {
        return Vec2::ZERO;
    }
    let size = c.kick_force * rng.random::<f32>();
    let (sin, cos) = (std::f32::consts::TAU * rng.random::<f32>()).sin_cos();
    size * Vec2::new(cos, sin)
}
