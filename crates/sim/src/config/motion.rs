//! How the drone moves: today the thesis's kinematics; a dynamic model lands beside it as
//! another [`Dynamics`].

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
}

impl Choice for Dynamics {
    const ALL: &'static [Self] = &[Dynamics::Kinematic];
    const WHAT: &'static str = "dynamics";

    fn name(self) -> &'static str {
        match self {
            Dynamics::Kinematic => "kinematic",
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

/// The drone's motion: the model and its parameters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotionConfig {
    pub dynamics: Dynamics,
    pub kinematics: Kinematics,
}

impl MotionConfig {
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
        Ok(())
    }
}
