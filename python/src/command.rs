//! The command line, run in-process: `quadseek.train(**flags)`, `quadseek.evaluate`,
//! `quadseek.experiment_ued` and `quadseek.cli([...])` all come here, with the GIL
//! released while the command runs.

use clap::Parser;
use clap::error::ErrorKind;
use pyo3::prelude::*;
use quadseek::Cli;
use quadseek_learn::agent::{Control, MetricsRow};

use crate::{clap_err, to_py};

/// Runs `quadseek ARGS…` and returns its exit code. `on_update`, if given, is called with
/// each training update's metrics row as JSON; an exception it raises (or Ctrl-C) stops the
/// training, checkpointed, and is raised here.
#[pyfunction]
#[pyo3(signature = (args, on_update=None))]
pub fn run(py: Python<'_>, args: Vec<String>, on_update: Option<Py<PyAny>>) -> PyResult<i32> {
    let cli = match Cli::try_parse_from(std::iter::once("quadseek".to_owned()).chain(args)) {
        Ok(cli) => cli,
        Err(e) if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) => {
            println!("{e}");
            return Ok(0);
        }
        Err(e) => return Err(clap_err(e)),
    };
    let mut raised: Option<PyErr> = None;
    let mut observe = |row: &MetricsRow| -> Control {
        Python::attach(|py| {
            let outcome = py.check_signals().and_then(|()| match &on_update {
                Some(callback) => {
                    let json = serde_json::to_string(row).expect("a metrics row serialises");
                    callback.call1(py, (json,)).map(|_| ())
                }
                None => Ok(()),
            });
            match outcome {
                Ok(()) => Control::Continue,
                Err(e) => {
                    raised = Some(e);
                    Control::Stop
                }
            }
        })
    };
    let result = py.detach(|| quadseek::run_observed(cli, &mut observe));
    if let Some(e) = raised {
        return Err(e);
    }
    match result {
        Ok(code) => Ok(exit_code(code)),
        Err(e) => Err(to_py(e)),
    }
}

/// `ExitCode` hides its number; the commands return 0, 3 or 4 (`level check`'s verdicts).
fn exit_code(code: std::process::ExitCode) -> i32 {
    [0u8, 3, 4]
        .into_iter()
        .find(|&n| std::process::ExitCode::from(n) == code)
        .map_or(1, i32::from)
}

/// The runs `quadseek experiment ued ARGS…` would train, named as in its `runs/` folder.
#[pyfunction]
pub fn ued_run_names(args: Vec<String>) -> PyResult<Vec<String>> {
    quadseek::ued_run_names(&args).map_err(clap_err)
}

/// Parses `quadseek ARGS…` without running it: an error names a bad flag or value.
#[pyfunction]
pub fn check_args(args: Vec<String>) -> PyResult<()> {
    Cli::try_parse_from(std::iter::once("quadseek".to_owned()).chain(args))
        .map(|_| ())
        .map_err(clap_err)
}
