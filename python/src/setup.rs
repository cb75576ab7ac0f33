//! What both kinds of env are built from: a test-grid cell, a config dict and keyword
//! parameters, turned into the simulation's config by its own types (`Overrides` over a
//! `Base`), as the command line's flags are; and what an env of that setup observes and does
//! ([`Setup`]), which `Env` and `VecEnv` share.

use std::path::PathBuf;

use anyhow::{Context, anyhow};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList, PyTuple};
use quadseek::sim_args::EnvChoice;
use quadseek_sim::config::{Base, CountField, Kind, Lower, Overrides, PARAMS, Value};
use quadseek_sim::{EnvPreset, Level, LevelSource, SimConfig, SimConfigDraft};

use crate::{py_err, to_py};

/// The config and level source of `env` (a cell such as `"2.2"`, or `"grid"`), over a
/// `config` given as JSON (the Python `config` dict) if any, with the keyword `params`
/// winning over both, flying the `level` file if given.
pub fn sim_setup(
    env: &str,
    config: Option<&str>,
    params: Option<&Bound<'_, PyDict>>,
    level: Option<PathBuf>,
) -> PyResult<(SimConfig, LevelSource)> {
    let (cell, generated) = parse_env(env)?;
    let base = match config {
        Some(json) => Base::Config(
            SimConfig::from_json(json)
                .map_err(|e| to_py(anyhow::Error::new(e).context("invalid config dict")))?
                .draft(),
        ),
        None => Base::preset(cell),
    };
    let mut overrides = Overrides::default();
    if let Some(params) = params {
        for (key, value) in params.iter() {
            let key: String = key.extract()?;
            if !PARAMS.iter().any(|p| p.key == key) {
                return Err(py_err(anyhow!(
                    "`{key}` is not a keyword of quadseek's envs: the simulation parameters \
                     are {} (quadseek.sim_params() describes them)",
                    PARAMS.iter().map(|p| p.key).collect::<Vec<_>>().join(", ")
                )));
            }
            overrides
                .set(&key, to_value(&key, &value)?)
                .map_err(py_err)?;
        }
    }
    let mut config = overrides
        .over(base)
        .context("invalid simulation parameters")
        .map_err(to_py)?;
    let source = match level {
        Some(path) => {
            let level = Level::load(&path, config.object_size()).map_err(py_err)?;
            // The file's own conditions, where the keywords leave their defaults.
            config = level.config_for(&config).map_err(py_err)?;
            LevelSource::Level(level)
        }
        None => generated,
    };
    source.validate(&config).map_err(py_err)?;
    Ok((config, source))
}

/// The cell whose size and density fill the config, and where levels come from: `grid`
/// draws a cell per episode over env 2.2's config, as the command line's `--env grid` does.
fn parse_env(env: &str) -> PyResult<(EnvPreset, LevelSource)> {
    let choice: EnvChoice = env
        .parse()
        .map_err(|e: String| py_err(anyhow!("{e}, or `grid` for every cell")))?;
    Ok((choice.preset(), choice.source()))
}

/// A keyword's Python value as the simulation's. `bool` comes before `int`, which it
/// subclasses; numpy's scalars convert as Python's numbers do.
fn to_value(key: &str, value: &Bound<'_, PyAny>) -> PyResult<Value> {
    if value.is_none() {
        return Ok(Value::None);
    }
    if let Ok(on) = value.cast::<PyBool>() {
        return Ok(Value::Bool(on.is_true()));
    }
    if let Ok(v) = value.extract::<i64>() {
        return Ok(Value::Int(v));
    }
    if let Ok(v) = value.extract::<f64>() {
        return Ok(Value::Float(v));
    }
    if let Ok(text) = value.extract::<String>() {
        return Ok(Value::Text(text));
    }
    // A position such as `spawn=(100, 80, 90)`: the parameter reads it as `X,Y,ANGLE_DEG`.
    if value.is_instance_of::<PyTuple>() || value.is_instance_of::<PyList>() {
        let parts: Vec<String> = value
            .try_iter()?
            .map(|item| item.and_then(|item| item.str()?.extract()))
            .collect::<PyResult<_>>()?;
        return Ok(Value::Text(parts.join(",")));
    }
    Err(py_err(anyhow!(
        "{key}={}: expected a bool, int, float, str or None (quadseek.sim_params()[{key:?}] \
         describes it)",
        value.repr()?
    )))
}

/// Every simulation parameter that `Env` and `VectorEnv` take as a keyword, by key: its
/// section, help, kind, bounds and its default in test-grid cell `env`.
#[pyfunction]
#[pyo3(signature = (env="2.2"))]
pub fn sim_params<'py>(py: Python<'py>, env: &str) -> PyResult<Bound<'py, PyDict>> {
    let (cell, _) = parse_env(env)?;
    // The cell's config, as a keyword-less env of that cell has it.
    let mut draft: SimConfigDraft = Overrides::default()
        .over(Base::preset(cell))
        .map_err(py_err)?
        .draft();
    let all = PyDict::new(py);
    for p in PARAMS {
        let d = PyDict::new(py);
        d.set_item("section", p.section.title())?;
        d.set_item("label", p.label)?;
        d.set_item("help", p.help)?;
        match p.kind {
            Kind::Float {
                min,
                max,
                unit,
                field,
            } => {
                let (min, exclusive) = match min {
                    Lower::AtLeast(m) => (m, false),
                    Lower::Above(m) => (m, true),
                };
                d.set_item("kind", "float")?;
                d.set_item("default", *field(&mut draft))?;
                d.set_item("min", min)?;
                d.set_item("min_exclusive", exclusive)?;
                d.set_item("max", max)?;
                d.set_item("unit", unit.trim())?;
            }
            Kind::Count { min, max, field } => {
                let default = match field(&mut draft) {
                    CountField::Usize(v) => *v as u64,
                    CountField::U32(v) => u64::from(*v),
                };
                d.set_item("kind", "int")?;
                d.set_item("default", default)?;
                d.set_item("min", min)?;
                d.set_item("max", max)?;
            }
            Kind::OptionalCount {
                min,
                max,
                auto,
                field,
            } => {
                d.set_item("kind", "int")?;
                d.set_item("default", *field(&mut draft))?;
                d.set_item("min", min)?;
                d.set_item("max", max)?;
                d.set_item("none_means", auto)?;
            }
            Kind::Switch { given, field } => {
                d.set_item("kind", "bool")?;
                d.set_item("default", *field(&mut draft) == given)?;
            }
            Kind::Text { names, get, .. } => {
                d.set_item("kind", "str")?;
                d.set_item("default", get(&draft))?;
                let names = names();
                if !names.is_empty() {
                    d.set_item("choices", names)?;
                }
            }
        }
        all.set_item(p.key, d)?;
    }
    Ok(all)
}

/// What one environment of a setup observes and does: the same for every environment of a
/// vector env, so `Env` and `VecEnv` each hold one, made when they are.
#[pyclass(module = "quadseek._native", frozen)]
pub struct Setup {
    /// Floats in one observation.
    #[pyo3(get)]
    observation_size: usize,
    #[pyo3(get)]
    action_count: usize,
    /// Whether actions are the quadrotor's continuous set-points (a point of [-1, 1]^3)
    /// rather than an index below `action_count`.
    #[pyo3(get)]
    continuous: bool,
    /// Each observation entry's least and greatest value.
    #[pyo3(get)]
    observation_bounds: Vec<(f32, f32)>,
    /// What each observation entry is.
    #[pyo3(get)]
    observation_names: Vec<String>,
    /// The simulation config, as JSON.
    #[pyo3(get)]
    config_json: String,
}

impl Setup {
    pub fn of(py: Python<'_>, env: &quadseek_sim::Env) -> PyResult<Py<Setup>> {
        let config = env.config();
        let setup = Setup {
            observation_size: env.observation_size(),
            action_count: env.action_count(),
            continuous: config.rules().actions == quadseek_sim::Actions::Continuous,
            observation_bounds: config.observation_bounds(),
            observation_names: config.observation_names(),
            config_json: serde_json::to_string(config)
                .map_err(|e| py_err(anyhow!("cannot write the config as JSON: {e}")))?,
        };
        Py::new(py, setup)
    }
}
