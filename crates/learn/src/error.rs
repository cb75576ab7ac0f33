//! Errors of the learning layer, typed by what went wrong, each naming the file, field or
//! option at fault. A caller can tell a folder in use ([`LearnError::Claim`]) from a
//! checkpoint that does not fit ([`LearnError::Checkpoint`]) or a Ctrl-C
//! ([`LearnError::was_interrupted`]); [`Context`] says what was being done, as ripgrep's
//! `ignore::Error::WithPath` does, so a message reads from the command down to the cause.

use std::path::{Path, PathBuf};

use thiserror::Error;

use crate::agent::Diverged;
use crate::eval::EvalError;
use crate::interrupt::Interrupted;
use crate::run_dir::ClaimError;
use quadseek_sim::{ConfigError, FileError, LevelError, PlacementError, SimError};

#[derive(Debug, Error)]
pub enum LearnError {
    /// A file or folder could not be read, written or created.
    #[error(transparent)]
    File(#[from] FileError),
    /// A folder given as a training run holds no readable `config.json`.
    #[error("cannot read {}: is {} a training run directory?", path.display(), dir.display())]
    NotARun {
        path: PathBuf,
        dir: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A file's contents cannot be read as what it should hold (JSON, CSV, a trajectory).
    #[error("{}{}", path.display(), message)]
    Malformed { path: PathBuf, message: String },
    /// A checkpoint or run folder that does not match what it is loaded into.
    #[error("{0}")]
    Checkpoint(String),
    /// A request that cannot be carried out as given (options that do not go together, an
    /// empty list); the message says what to change.
    #[error("{0}")]
    Usage(String),
    /// A training run's loss or gradient became NaN or infinite.
    #[error(transparent)]
    Diverged(#[from] Diverged),
    /// Another network's loss (the PAIRED adversary's, the heads of a level designer)
    /// became NaN or infinite.
    #[error("the loss became {0}")]
    NonFinite(f32),
    /// A figure could not be drawn or encoded; the caller's context names the file.
    #[error("{0}")]
    Plot(String),
    /// A CSV log's row could not be written or read.
    #[error(transparent)]
    Csv(#[from] csv::Error),
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error(transparent)]
    Claim(#[from] ClaimError),
    #[error(transparent)]
    Eval(#[from] EvalError),
    #[error(transparent)]
    Tensor(#[from] candle_core::Error),
    /// Ctrl-C stopped the run; kept as the source, so that the chain shows it.
    #[error("{0}")]
    Interrupted(#[source] Interrupted),
    /// What was being done when `source` failed (`training runs/a2c`).
    #[error("{context}")]
    Context {
        context: String,
        #[source]
        source: Box<LearnError>,
    },
}

pub type Result<T, E = LearnError> = std::result::Result<T, E>;

impl LearnError {
    /// A malformed `path`; `message` follows the path as written (`" is malformed"`,
    /// `" line 3: …"`).
    pub fn malformed(path: &Path, message: impl Into<String>) -> LearnError {
        LearnError::Malformed {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }

    /// Whether Ctrl-C stopped the run, however deep in the context.
    pub fn was_interrupted(&self) -> bool {
        match self {
            LearnError::Interrupted(_) => true,
            LearnError::Context { source, .. } => source.was_interrupted(),
            _ => false,
        }
    }
}

impl From<Interrupted> for LearnError {
    fn from(interrupted: Interrupted) -> Self {
        LearnError::Interrupted(interrupted)
    }
}

impl From<LevelError> for LearnError {
    fn from(error: LevelError) -> Self {
        LearnError::Sim(error.into())
    }
}

impl From<PlacementError> for LearnError {
    fn from(error: PlacementError) -> Self {
        LearnError::Sim(error.into())
    }
}

impl<E: std::error::Error + Send + Sync> From<plotters::drawing::DrawingAreaErrorKind<E>>
    for LearnError
{
    fn from(error: plotters::drawing::DrawingAreaErrorKind<E>) -> Self {
        LearnError::Plot(error.to_string())
    }
}

impl From<image::ImageError> for LearnError {
    fn from(error: image::ImageError) -> Self {
        LearnError::Plot(format!("cannot encode the PNG: {error}"))
    }
}

/// Says what was being done when an error happened, as `anyhow::Context` does.
pub trait Context<T> {
    fn context(self, context: impl Into<String>) -> Result<T>;
    fn with_context(self, context: impl FnOnce() -> String) -> Result<T>;
}

impl<T, E: Into<LearnError>> Context<T> for std::result::Result<T, E> {
    fn context(self, context: impl Into<String>) -> Result<T> {
        self.map_err(|e| LearnError::Context {
            context: context.into(),
            source: Box::new(e.into()),
        })
    }

    fn with_context(self, context: impl FnOnce() -> String) -> Result<T> {
        self.map_err(|e| LearnError::Context {
            context: context(),
            source: Box::new(e.into()),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadseek_sim::error::describe;

    #[test]
    fn a_ctrl_c_is_found_under_its_context_and_said_once() {
        let stopped: Result<()> = Err(Interrupted.into());
        let err = stopped.context("training runs/a2c").unwrap_err();
        assert!(err.was_interrupted());
        assert_eq!(describe(&err), "training runs/a2c: interrupted by Ctrl-C");
        let other = LearnError::Usage("--seeds must be at least 1".into());
        let other: Result<()> = Err(other);
        assert!(!other.context("experiment").unwrap_err().was_interrupted());
    }

    #[test]
    fn a_file_error_names_the_file_and_the_cause() {
        let missing = std::fs::read("/no/such/file")
            .map_err(FileError::of("read", Path::new("/no/such/file")));
        let err = LearnError::from(missing.unwrap_err());
        let text = describe(&err);
        assert!(text.starts_with("cannot read /no/such/file: "), "{text}");
        assert_eq!(text.matches("os error 2").count(), 1, "{text}");
    }
}
