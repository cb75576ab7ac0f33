//! Errors of the simulation layer. Each names the field or object at fault, so a user
//! editing a config or level file knows exactly what to fix.

use thiserror::Error;

/// An impossible or malformed simulation parameter.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("config field `{field}`: {message}")]
pub struct ConfigError {
    pub field: &'static str,
    pub message: String,
}

impl ConfigError {
    pub fn new(field: &'static str, message: impl Into<String>) -> Self {
        ConfigError {
            field,
            message: message.into(),
        }
    }
}

/// A level that cannot be flown: malformed JSON, a non-finite or negative number, an object
/// outside the world, or overlaps at spawn.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("level field `{field}`: {message}")]
pub struct LevelError {
    /// Path of the offending field, e.g. `obstacles[3].w` or `drone.x`.
    pub field: String,
    pub message: String,
}

impl LevelError {
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        LevelError {
            field: field.into(),
            message: message.into(),
        }
    }
}

/// Random placement (Algorithm 9) could not fit the requested objects.
#[derive(Debug, Clone, PartialEq, Error)]
#[error(
    "could not place {object} without overlaps after {tries} tries in a {width}×{height} world \
     ({placed} of {requested} obstacles placed): lower the obstacle count or enlarge the world"
)]
pub struct PlacementError {
    /// `"obstacle 12"`, `"the target"` or `"the drone"`.
    pub object: String,
    pub tries: u32,
    pub placed: usize,
    pub requested: usize,
    pub width: f32,
    pub height: f32,
}

/// Any failure of the simulation layer.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error(transparent)]
    Level(#[from] LevelError),
    #[error(transparent)]
    Placement(#[from] PlacementError),
    #[error("action {action} is out of range: the action set has {count} actions")]
    InvalidAction { action: u32, count: usize },
    #[error("buffer `{name}` holds {actual} values, expected {expected}")]
    BufferSize {
        name: &'static str,
        expected: usize,
        actual: usize,
    },
}
