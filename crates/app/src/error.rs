//! Errors of the app and its offscreen renders, each saying what to do: a name to give, a
//! file that cannot be written, a GPU or window that cannot be had. The layers below
//! forward theirs ([`AppError::Learn`], [`AppError::Telemetry`], [`AppError::Sim`]).

use thiserror::Error;

use quadseek_learn::error::LearnError;
use quadseek_learn::eval::EvalError;
use quadseek_sim::{ConfigError, FileError, LevelError, SimError};
use quadseek_telemetry::error::TelemetryError;

#[derive(Debug, Error)]
pub enum AppError {
    /// No GPU (or software rasteriser) to draw with, or a frame that could not be read back.
    #[error("{0}")]
    Gpu(String),
    /// The window could not be opened or drawn into.
    #[error("{0}")]
    Window(String),
    /// A file or folder could not be read, written or created.
    #[error(transparent)]
    File(#[from] FileError),
    /// An input the user must change (a missing name, a file that exists); the message
    /// says how.
    #[error("{0}")]
    Usage(String),
    /// What was being done when `source` failed (`the PPO pilot cannot fly this level`).
    #[error("{context}")]
    Context {
        context: String,
        #[source]
        source: Box<AppError>,
    },
    #[error(transparent)]
    Learn(#[from] LearnError),
    #[error(transparent)]
    Telemetry(#[from] TelemetryError),
    #[error(transparent)]
    Sim(#[from] SimError),
}

pub type Result<T, E = AppError> = std::result::Result<T, E>;

impl AppError {
    /// `self` as the cause of what `context` says was being done.
    pub fn context(self, context: impl Into<String>) -> AppError {
        AppError::Context {
            context: context.into(),
            source: Box::new(self),
        }
    }
}

impl From<quadseek_learn::run_dir::ClaimError> for AppError {
    fn from(error: quadseek_learn::run_dir::ClaimError) -> Self {
        AppError::Learn(error.into())
    }
}

impl From<ConfigError> for AppError {
    fn from(error: ConfigError) -> Self {
        AppError::Sim(error.into())
    }
}

impl From<LevelError> for AppError {
    fn from(error: LevelError) -> Self {
        AppError::Sim(error.into())
    }
}

impl From<EvalError> for AppError {
    fn from(error: EvalError) -> Self {
        AppError::Learn(error.into())
    }
}
