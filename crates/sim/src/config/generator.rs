//! What Algorithm 9 draws: the world's size, its obstacles and where the drone and target
//! start.

use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::Structure;
use crate::error::ConfigError;

/// Side of the drone, the target and a default obstacle, in pixels (thesis 3.2.3).
pub const DEFAULT_OBJECT_SIZE: f32 = 32.0;

/// Where the drone starts an episode.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Spawn {
    /// Uniform over the free space, uniform heading.
    Random,
    /// The top-left corner, facing the world's centre.
    Corner,
    /// A fixed pose; `angle_deg` 0 = +x, 90 = up on screen.
    Fixed { x: f32, y: f32, angle_deg: f32 },
}

impl FromStr for Spawn {
    type Err = String;

    /// `random`, `corner` or `X,Y,ANGLE_DEG`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "random" => Ok(Spawn::Random),
            "corner" => Ok(Spawn::Corner),
            _ => {
                let parts: Vec<&str> = s.split(',').map(str::trim).collect();
                let parse = |p: &str| {
                    p.parse::<f32>()
                        .map_err(|_| format!("spawn: `{p}` is not a number"))
                };
                match parts.as_slice() {
                    [x, y, a] => Ok(Spawn::Fixed {
                        x: parse(x)?,
                        y: parse(y)?,
                        angle_deg: parse(a)?,
                    }),
                    _ => Err(format!(
                        "spawn: expected `random`, `corner` or `X,Y,ANGLE_DEG`, got `{s}`"
                    )),
                }
            }
        }
    }
}

impl std::fmt::Display for Spawn {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Spawn::Random => f.write_str("random"),
            Spawn::Corner => f.write_str("corner"),
            Spawn::Fixed { x, y, angle_deg } => write!(f, "{x},{y},{angle_deg}"),
        }
    }
}

/// The world's size and how many obstacles it holds: what a level of the generator is
/// drawn at (a test-grid cell's, or the config's own).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LevelSize {
    pub width: f32,
    pub height: f32,
    pub obstacles: usize,
}

impl LevelSize {
    /// A `width`×`height` world whose obstacles of side `object_size` cover `density` of its
    /// area, as near as a whole count comes ([`obstacle_count`]).
    pub fn at_density(width: f32, height: f32, density: f32, object_size: f32) -> LevelSize {
        LevelSize {
            width,
            height,
            obstacles: obstacle_count(width, height, density, object_size),
        }
    }

    /// The fraction of the area that the obstacles of side `object_size` cover.
    pub fn density(&self, object_size: f32) -> f32 {
        self.obstacles as f32 * object_size * object_size / (self.width * self.height)
    }
}

/// The obstacles of side `object_size` that cover `density` of a `width`×`height` world,
/// rounded to the nearest count: the one conversion from a density to a count (env 2.2's
/// 6 % gives the thesis's 8 obstacles).
pub fn obstacle_count(width: f32, height: f32, density: f32, object_size: f32) -> usize {
    ((density * width * height) / (object_size * object_size)).round() as usize
}

/// The most obstacles of side `object_size` whose cover stays within `density` (a bound,
/// so rounded down where [`obstacle_count`] rounds to nearest).
pub fn obstacle_count_within(width: f32, height: f32, density: f32, object_size: f32) -> usize {
    ((density * width * height) / (object_size * object_size)).floor() as usize
}

/// The level generator's parameters (thesis 3.2.3 and Algorithm 9).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GeneratorConfig {
    pub width: f32,
    pub height: f32,
    /// Obstacles placed by the generator (ignored for levels loaded from files).
    pub obstacles: usize,
    /// Side of the drone, the target and generated obstacles.
    pub object_size: f32,
    /// Easy mode: the target spawns within `easy_radius` of the drone.
    pub easy: bool,
    pub easy_radius: f32,
    /// Re-place obstacles at every reset (true) or keep the first layout (false).
    pub replace_obstacles: bool,
    pub spawn: Spawn,
    /// Attempts per object before placement gives up with an error (Algorithm 9, bounded).
    pub placement_tries: u32,
    /// What the levels are made of besides the squares: the family and its knobs.
    pub structure: Structure,
}

impl Default for GeneratorConfig {
    /// Env 2.2's generator.
    fn default() -> Self {
        GeneratorConfig {
            width: 0.0,
            height: 0.0,
            obstacles: 0,
            object_size: DEFAULT_OBJECT_SIZE,
            easy: false,
            easy_radius: 128.0,
            replace_obstacles: true,
            spawn: Spawn::Random,
            placement_tries: 1000,
            structure: Structure::default(),
        }
        .with_size(super::EnvPreset::ENV_2_2.level_size(DEFAULT_OBJECT_SIZE))
    }
}

impl GeneratorConfig {
    /// What the generator draws when a level is generated from this config alone.
    pub fn size(&self) -> LevelSize {
        LevelSize {
            width: self.width,
            height: self.height,
            obstacles: self.obstacles,
        }
    }

    /// This generator drawing levels of `size`; every other parameter is kept.
    pub fn with_size(self, size: LevelSize) -> Self {
        GeneratorConfig {
            width: size.width,
            height: size.height,
            obstacles: size.obstacles,
            ..self
        }
    }

    /// The checks that need more than one field (each field's own bounds are checked from
    /// [`super::PARAMS`]).
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.width < self.object_size || self.height < self.object_size {
            return Err(ConfigError::new(
                "width",
                format!(
                    "a {}×{} world cannot hold an object of size {}",
                    self.width, self.height, self.object_size
                ),
            ));
        }
        if let Spawn::Fixed { x, y, angle_deg } = self.spawn {
            let half = self.object_size / 2.0;
            let inside = x.is_finite()
                && y.is_finite()
                && (half..=self.width - half).contains(&x)
                && (half..=self.height - half).contains(&y);
            if !inside || !angle_deg.is_finite() {
                return Err(ConfigError::new(
                    "spawn",
                    format!(
                        "fixed spawn ({x}, {y}, {angle_deg}°) puts the drone outside the world"
                    ),
                ));
            }
        }
        Ok(())
    }
}
