//! `quadseek._native`: the simulation, levels, policies and the command line of the
//! quadseek library, for the Python package in `python/quadseek` (which wraps them in
//! Gymnasium's `Env` and `VectorEnv`).
//!
//! Every error arrives in Python as `quadseek.QuadseekError` with the message the command
//! line prints; nothing panics across the boundary. Long calls (stepping, training,
//! evaluation) release the GIL.

mod allocations;
mod command;
mod env;
mod level;
mod policy;
#[cfg(feature = "render")]
mod render;
mod setup;
mod vector;

use pyo3::prelude::*;

pyo3::create_exception!(
    quadseek,
    QuadseekError,
    pyo3::exceptions::PyException,
    "An error of quadseek: a bad flag, level, config or run folder, with what to do."
);

/// The Python exception carrying `error` and its causes, as the command line says them.
pub(crate) fn to_py(error: impl Into<anyhow::Error>) -> PyErr {
    QuadseekError::new_err(quadseek::error_message(&error.into()))
}

/// A command-line parse error, as clap words it (without its leading `error: `).
pub(crate) fn clap_err(error: clap::Error) -> PyErr {
    let text = error.render().to_string();
    let text = text.trim_end();
    QuadseekError::new_err(text.strip_prefix("error: ").unwrap_or(text).to_owned())
}

/// Errors of the library's own types, such as a `LevelError` naming its field.
pub(crate) fn py_err(error: impl Into<anyhow::Error>) -> PyErr {
    to_py(error.into())
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("QuadseekError", m.py().get_type::<QuadseekError>())?;
    m.add("HAS_RENDERER", cfg!(feature = "render"))?;
    m.add("OUTCOMES", env::OUTCOMES.to_vec())?;
    m.add_class::<env::Env>()?;
    m.add_class::<vector::VecEnv>()?;
    m.add_class::<setup::Setup>()?;
    m.add_class::<level::Level>()?;
    m.add_class::<policy::Policy>()?;
    m.add_function(wrap_pyfunction!(command::run, m)?)?;
    m.add_function(wrap_pyfunction!(command::ued_run_names, m)?)?;
    m.add_function(wrap_pyfunction!(command::check_args, m)?)?;
    m.add_function(wrap_pyfunction!(allocations::allocations, m)?)?;
    m.add_function(wrap_pyfunction!(derive_seed, m)?)?;
    m.add_function(wrap_pyfunction!(setup::sim_params, m)?)?;
    Ok(())
}

/// The seed of environment `index` of a vector env seeded with `seed` (as `VecEnv` and the
/// trainer derive them).
#[pyfunction]
fn derive_seed(seed: u64, index: u64) -> u64 {
    quadseek_sim::derive_seed(seed, index)
}
