//! Errors of the run logs, each naming the recording, file or viewer at fault.

use std::path::PathBuf;

use thiserror::Error;

use quadseek_learn::error::LearnError;
use quadseek_learn::eval::EvalError;
use quadseek_sim::SimError;

#[derive(Debug, Error)]
pub enum TelemetryError {
    /// A file to log could not be read.
    #[error("cannot read {}", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The recording's file or its folder could not be created (`what` names it).
    #[error("cannot create {what}")]
    Recording {
        what: String,
        #[source]
        source: std::io::Error,
    },
    /// Rerun could not open the recording or its sink (`what` names the file or viewer).
    #[error("cannot {what}")]
    Open {
        what: String,
        #[source]
        source: rerun::RecordingStreamError,
    },
    /// Rerun refused what was logged.
    #[error(transparent)]
    Log(#[from] rerun::RecordingStreamError),
    /// The recording could not be flushed to its sink.
    #[error("cannot finish the rerun recording: {0}")]
    Finish(String),
    /// The run being recorded failed (replaying an episode of its policy).
    #[error(transparent)]
    Learn(#[from] LearnError),
    #[error(transparent)]
    Sim(#[from] SimError),
}

impl From<EvalError> for TelemetryError {
    fn from(error: EvalError) -> Self {
        TelemetryError::Learn(error.into())
    }
}

pub type Result<T, E = TelemetryError> = std::result::Result<T, E>;

impl TelemetryError {
    /// The wrapper of an error reading `path`.
    pub fn read(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> TelemetryError {
        let path = path.to_path_buf();
        move |source| TelemetryError::Read { path, source }
    }

    /// The wrapper of an error creating what `what` names.
    pub fn recording(what: String) -> impl FnOnce(std::io::Error) -> TelemetryError {
        move |source| TelemetryError::Recording { what, source }
    }
}
