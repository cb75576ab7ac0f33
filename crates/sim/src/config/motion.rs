//! How the drone moves: the thesis's kinematics, or a quadrotor seen from above with
//! inertia, lags and drag ([`Quadrotor`]; the equations are `env/quadrotor.rs`'s).

use serde::{Deserialize, Serialize};

use super::choice::{Choice, named_choice};
use crate::error::ConfigError;

/// The motion model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Dynamics {
    /// The thesis's kinematic point (section 3.2.1): every action changes the speed or the
    /// heading by a step, and the drone moves along its frame at that speed.
    #[default]
    Kinematic,
    /// A quadrotor seen from above: actions are acceleration and yaw-rate set-points that the
    /// airframe reaches through first-order lags, against drag, in SI units ([`Quadrotor`]).
    Quadrotor,
}

impl Choice for Dynamics {
    const ALL: &'static [Self] = &[Dynamics::Kinematic, Dynamics::Quadrotor];
    const WHAT: &'static str = "dynamics";

    fn name(self) -> &'static str {
        match self {
            Dynamics::Kinematic => "kinematic",
            Dynamics::Quadrotor => "quadrotor",
        }
    }
}
named_choice!(Dynamics);

/// Drone kinematics. Speeds are pixels per step, the turn rate degrees per step.
///
/// The defaults make all three test sizes flyable: at the initial 4 px/step a 250×200 world
/// is crossed in ~60 steps and an 800×640 one in ~250; a 90° turn takes 6 steps. The maximum
/// speed stays below the object size so the drone can never tunnel through an obstacle
/// (validated). It is 5 px/step because the 40 px lidar sees 24 px past the drone's box:
/// at 8 px/step that is three steps of warning, and most crashes of trained agents were at
/// full speed (agents trained at a maximum of 5 crash about a third less, BENCHMARKS.md).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Kinematics {
    pub initial_speed: f32,
    pub min_speed: f32,
    pub max_speed: f32,
    /// Speed change of one accelerate / decelerate action.
    pub speed_step: f32,
    pub turn_rate_deg: f32,
}

impl Default for Kinematics {
    fn default() -> Self {
        Kinematics {
            initial_speed: 4.0,
            min_speed: 2.0,
            max_speed: 5.0,
            speed_step: 1.0,
            turn_rate_deg: 15.0,
        }
    }
}

/// The quadrotor's airframe and rates, in SI units (a level stays in pixels).
///
/// The defaults are a 0.32 m, 250 g indoor quadrotor (a DJI Mini or a 5-inch frame with
/// props, between a Crazyflie's 0.09 m and a 0.45 m camera drone), so that the drone's 32 px
/// are 0.32 m at 1 cm per pixel: env 2.2's 400×320 px world is a 4×3.2 m room and the 40 px
/// lidar sees 0.24 m past the airframe. It tilts at most 11.5° (2 m/s²); its attitude
/// settles in 0.15 s (safe-control-gym's Crazyflie and Aerial Gym's motor lags of 0.01–0.04
/// s are faster, but those are the motors, not the tilt they produce). Drag holds it to 2 m/s
/// in calm air, and lets it hold station in a wind up to 2 m/s
/// ([`Quadrotor::terminal_airspeed`]). It turns at up to 2.6 rad/s (the kinematic 15° per
/// step at 10 Hz). The policy acts at 10 Hz, as Aerial Gym's lidar navigation does, on 50 Hz
/// physics (gym-pybullet-drones runs 30–60 Hz control on 240 Hz).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Quadrotor {
    /// The level's scale: metres in one pixel.
    pub metres_per_px: f32,
    /// The largest horizontal acceleration set-point, m/s².
    pub max_accel: f32,
    /// Time constant of the acceleration's first-order lag, s.
    pub accel_lag: f32,
    /// The largest yaw-rate set-point, rad/s.
    pub max_yaw_rate: f32,
    /// Time constant of the yaw rate's first-order lag, s.
    pub yaw_lag: f32,
    /// Linear drag per unit mass, 1/s.
    pub drag_linear: f32,
    /// Quadratic drag per unit mass, 1/m.
    pub drag_quadratic: f32,
    /// Mass, kg (external force kicks are divided by it).
    pub mass: f32,
    /// Policy steps per second.
    pub control_hz: u32,
    /// Physics steps per second, a whole multiple of `control_hz`.
    pub physics_hz: u32,
    /// Control steps between choosing a command and the airframe receiving it.
    pub action_latency: u32,
}

impl Default for Quadrotor {
    fn default() -> Self {
        Quadrotor {
            metres_per_px: 0.01,
            max_accel: 2.0,
            accel_lag: 0.15,
            max_yaw_rate: 2.6,
            yaw_lag: 0.1,
            drag_linear: 0.6,
            drag_quadratic: 0.2,
            mass: 0.25,
            control_hz: 10,
            physics_hz: 50,
            action_latency: 0,
        }
    }
}

impl Quadrotor {
    /// Physics steps in one control step.
    pub fn substeps(&self) -> u32 {
        self.physics_hz / self.control_hz
    }

    /// The airspeed at which drag balances `max_accel`: the top speed in calm air, and the
    /// strongest steady wind the airframe can hold station in. Step 6 at rest in the air
    /// gives `max_accel = drag_linear·v + drag_quadratic·v²`.
    pub fn terminal_airspeed(&self) -> f32 {
        let (a, c1, c2) = (self.max_accel, self.drag_linear, self.drag_quadratic);
        if c2 > 0.0 {
            (-c1 + (c1 * c1 + 4.0 * c2 * a).sqrt()) / (2.0 * c2)
        } else {
            a / c1
        }
    }

    /// Pixels per control step at `metres_per_second` (the kinematic model's speed unit).
    pub fn px_per_step(&self, metres_per_second: f32) -> f32 {
        metres_per_second / self.metres_per_px / self.control_hz as f32
    }

    fn validate(&self, object_size: f32) -> Result<(), ConfigError> {
        if self.drag_linear == 0.0 && self.drag_quadratic == 0.0 {
            return Err(ConfigError::new(
                "drag_linear",
                "drag_linear and drag_quadratic cannot both be 0: nothing would bound the drone's speed",
            ));
        }
        if self.physics_hz < self.control_hz || !self.physics_hz.is_multiple_of(self.control_hz) {
            return Err(ConfigError::new(
                "physics_hz",
                format!(
                    "{} must be a whole multiple of control_hz {} (each command is held for whole physics steps)",
                    self.physics_hz, self.control_hz
                ),
            ));
        }
        // Contact is tested once per physics step: at top airspeed the drone must move less
        // than its side in one, or it could pass through an obstacle.
        let per_physics_step =
            self.terminal_airspeed() / self.metres_per_px / self.physics_hz as f32;
        if per_physics_step >= object_size / 2.0 {
            return Err(ConfigError::new(
                "physics_hz",
                format!(
                    "{} is too slow: at its top speed of {:.2} m/s the drone moves {per_physics_step:.1} px per physics step, more than half its side ({object_size} px); raise physics_hz or drag",
                    self.physics_hz,
                    self.terminal_airspeed()
                ),
            ));
        }
        Ok(())
    }
}

/// The drone's motion: the model and its parameters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotionConfig {
    pub dynamics: Dynamics,
    pub kinematics: Kinematics,
    /// Read by `--dynamics quadrotor`; `metres_per_px` also scales the sensor noise.
    pub quadrotor: Quadrotor,
}

impl MotionConfig {
    /// This motion model flying `quadrotor` (an episode's drawn airframe).
    pub fn with_quadrotor(&self, quadrotor: Quadrotor) -> MotionConfig {
        MotionConfig { quadrotor, ..*self }
    }

    /// Contact tests a second, the rate at which moving obstacles move: the quadrotor's
    /// physics rate, or the kinematic point's control rate (a kinematic step lasts
    /// 1/`control_hz` s, as [`Quadrotor::px_per_step`] reads its speeds).
    pub fn contact_hz(&self) -> u32 {
        match self.dynamics {
            Dynamics::Kinematic => self.quadrotor.control_hz,
            Dynamics::Quadrotor => self.quadrotor.physics_hz,
        }
    }

    /// The parameter that sets [`MotionConfig::contact_hz`].
    pub fn contact_rate_key(&self) -> &'static str {
        match self.dynamics {
            Dynamics::Kinematic => "control_hz",
            Dynamics::Quadrotor => "physics_hz",
        }
    }

    /// Pixels covered between two contact tests at `metres_per_second`.
    pub fn px_per_contact(&self, metres_per_second: f32) -> f32 {
        metres_per_second / self.quadrotor.metres_per_px / self.contact_hz() as f32
    }

    /// The checks that need more than one field; `object_size` is the drone's side.
    pub fn validate(&self, object_size: f32) -> Result<(), ConfigError> {
        let k = &self.kinematics;
        if k.min_speed > k.max_speed {
            return Err(ConfigError::new(
                "min_speed",
                format!("{} exceeds max_speed {}", k.min_speed, k.max_speed),
            ));
        }
        if !(k.min_speed..=k.max_speed).contains(&k.initial_speed) {
            return Err(ConfigError::new(
                "initial_speed",
                format!(
                    "{} is outside [min_speed, max_speed] = [{}, {}]",
                    k.initial_speed, k.min_speed, k.max_speed
                ),
            ));
        }
        if k.max_speed >= object_size {
            return Err(ConfigError::new(
                "max_speed",
                format!(
                    "{} must stay below object_size {object_size} or the drone could tunnel through obstacles",
                    k.max_speed
                ),
            ));
        }
        self.quadrotor.validate(object_size)
    }
}
