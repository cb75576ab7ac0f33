//! Errors of the simulation layer. Each names the field or object at fault, so a user
//! editing a config or level file knows exactly what to fix.

use thiserror::Error;

/// An impossible or malformed parameter of a simulation, training or curriculum config.
/// `field` names it as the user gave it: a simulation parameter's key (`width`,
/// `max_speed`: the flag and the Python keyword), or a path in the config file
/// (`train.envs`, `plr.capacity`).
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

    /// `Ok` for a count of at least 1, else the error naming `field`.
    pub fn at_least_one(field: &'static str, count: u64) -> Result<(), Self> {
        ConfigError::check(count >= 1, field, || "must be at least 1".to_owned())
    }

    /// `Ok` for a count in `1..=max`, else the error naming `field` and the bound.
    pub fn count(field: &'static str, count: u64, max: u64) -> Result<(), Self> {
        ConfigError::check((1..=max).contains(&count), field, || {
            format!("must be between 1 and {max}, got {count}")
        })
    }

    /// `Ok` for a value in [0, 1], else the error naming `field`.
    pub fn fraction(field: &'static str, value: f64) -> Result<(), Self> {
        ConfigError::check((0.0..=1.0).contains(&value), field, || {
            format!("must be in [0, 1], got {value}")
        })
    }

    /// `Ok` for a positive finite number, else the error naming `field`.
    pub fn positive(field: &'static str, value: f64) -> Result<(), Self> {
        ConfigError::check(value > 0.0 && value.is_finite(), field, || {
            format!("must be a positive number, got {value}")
        })
    }

    /// `Ok` where `ok` holds, else the error naming `field`.
    pub fn check(
        ok: bool,
        field: &'static str,
        message: impl FnOnce() -> String,
    ) -> Result<(), Self> {
        if ok {
            Ok(())
        } else {
            Err(ConfigError::new(field, message()))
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

/// A file or folder that could not be read, written or created, named with what was
/// being done to it. Every layer's errors hold this for their I/O.
#[derive(Debug, Error)]
#[error("cannot {action} {}", path.display())]
pub struct FileError {
    /// `read`, `write`, `create`, `open`, `move`, ...
    pub action: &'static str,
    pub path: std::path::PathBuf,
    #[source]
    pub source: std::io::Error,
}

impl FileError {
    /// The wrapper of an I/O error of `action` on `path`, for `map_err`.
    pub fn of(
        action: &'static str,
        path: &std::path::Path,
    ) -> impl FnOnce(std::io::Error) -> FileError {
        let path = path.to_path_buf();
        move |source| FileError {
            action,
            path,
            source,
        }
    }
}

/// An error and its causes as one line, each said once: a cause already quoted by the
/// message before it (an OS error that its wrapper prints too) is not repeated. Every layer
/// reports its errors through this, the command line and the app alike.
pub fn describe(error: &(dyn std::error::Error + 'static)) -> String {
    let mut text = String::new();
    let mut cause = Some(error);
    while let Some(e) = cause {
        let part = e.to_string();
        if !text.contains(&part) {
            if !text.is_empty() {
                text.push_str(": ");
            }
            text.push_str(&part);
        }
        cause = e.source();
    }
    text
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
    #[error(
        "this environment takes {expected} actions (--actions {expected}); step it with {hint}"
    )]
    ActionKind {
        expected: &'static str,
        hint: &'static str,
    },
    #[error("buffer `{name}` holds {actual} values, expected {expected}")]
    BufferSize {
        name: &'static str,
        expected: usize,
        actual: usize,
    },
}
