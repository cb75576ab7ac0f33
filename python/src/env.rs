//! One environment (`quadseek.Env`'s engine), and the simulation setup that both kinds of
//! env read from the command line's flags.

use std::path::PathBuf;

use clap::Parser;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quadseek::sim_args::SimArgs;
use quadseek_sim::{Level, LevelSource, Outcome, SimConfig, StepInfo};

use crate::{clap_err, py_err, to_py};

/// The outcome names, indexed as the vector env's outcome codes ([`outcome_code`]).
pub const OUTCOMES: [&str; 4] = ["running", "reached_target", "collided", "timed_out"];

pub fn outcome_code(outcome: Outcome) -> u8 {
    match outcome {
        Outcome::Running => 0,
        Outcome::ReachedTarget => 1,
        Outcome::Collided => 2,
        Outcome::TimedOut => 3,
    }
}

/// The simulation flags of `quadseek train` (`--env`, `--width`, `--reward`, …) without
/// the rest of its command line.
#[derive(Parser, Debug)]
#[command(name = "quadseek.Env", no_binary_name = true, disable_help_flag = true)]
struct SimFlags {
    #[command(flatten)]
    sim: SimArgs,
}

/// The config and level source described by the command line's simulation `flags`, over a
/// `config` given as JSON (the Python `config` dict), flying the `level` file if given.
pub fn sim_setup(
    flags: Vec<String>,
    config: Option<&str>,
    level: Option<PathBuf>,
) -> PyResult<(SimConfig, LevelSource)> {
    let flags = SimFlags::try_parse_from(flags).map_err(clap_err)?;
    let base = match config {
        Some(json) => Some(
            SimConfig::from_json(json)
                .map_err(|e| to_py(anyhow::Error::new(e).context("invalid config dict")))?,
        ),
        None => None,
    };
    let config = flags.sim.config_over(base).map_err(to_py)?;
    let source = match level {
        Some(path) => LevelSource::Level(Level::load(&path, config.object_size()).map_err(py_err)?),
        None => flags.sim.env.source(),
    };
    source.validate(&config).map_err(py_err)?;
    Ok((config, source))
}

/// `action` as the simulation's, or an error naming it (`name`) and the valid range.
pub fn checked_action(action: i64, count: usize, name: impl Fn() -> String) -> PyResult<u32> {
    match u32::try_from(action) {
        Ok(a) if (a as usize) < count => Ok(a),
        _ => Err(py_err(anyhow::anyhow!(
            "{} = {action} is not an action: expected 0 to {}",
            name(),
            count - 1
        ))),
    }
}

/// A step's info as Gymnasium users read it.
fn info_dict<'py>(
    py: Python<'py>,
    info: &StepInfo,
    env: &quadseek_sim::Env,
) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    dict.set_item("outcome", OUTCOMES[outcome_code(info.outcome) as usize])?;
    dict.set_item("episode_steps", info.episode_steps)?;
    dict.set_item("episode_return", info.episode_return)?;
    let drone = env.drone();
    dict.set_item(
        "drone",
        (
            drone.position.x,
            drone.position.y,
            drone.angle_deg,
            drone.speed,
        ),
    )?;
    Ok(dict)
}

#[pyclass(module = "quadseek._native")]
pub struct Env {
    env: quadseek_sim::Env,
}

#[pymethods]
impl Env {
    #[new]
    #[pyo3(signature = (flags, config=None, level=None, seed=0))]
    fn new(
        flags: Vec<String>,
        config: Option<&str>,
        level: Option<PathBuf>,
        seed: u64,
    ) -> PyResult<Self> {
        let (config, source) = sim_setup(flags, config, level)?;
        let env = quadseek_sim::Env::new(config, source, seed).map_err(py_err)?;
        Ok(Env { env })
    }

    /// Starts an episode (reseeded with `seed` if given); its first observation.
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let obs = self.env.reset(seed).map_err(py_err)?;
        Ok(PyArray1::from_slice(py, obs))
    }

    /// One step: observation, reward, terminated, truncated, info.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: i64,
    ) -> PyResult<(
        Bound<'py, PyArray1<f32>>,
        f32,
        bool,
        bool,
        Bound<'py, PyDict>,
    )> {
        let action = checked_action(action, self.env.action_count(), || "action".to_owned())?;
        let step = self.env.step(action).map_err(py_err)?;
        let (reward, terminated, truncated, info) =
            (step.reward, step.terminated, step.truncated, step.info);
        let obs = PyArray1::from_slice(py, step.obs);
        Ok((
            obs,
            reward,
            terminated,
            truncated,
            info_dict(py, &info, &self.env)?,
        ))
    }

    #[getter]
    fn observation_size(&self) -> usize {
        self.env.observation_size()
    }

    #[getter]
    fn action_count(&self) -> usize {
        self.env.action_count()
    }

    /// Each observation entry's least and greatest value.
    #[getter]
    fn observation_bounds(&self) -> Vec<(f32, f32)> {
        self.env.config().sensors().observation_bounds()
    }

    #[getter]
    fn observation_names(&self) -> Vec<String> {
        self.env.config().sensors().observation_names()
    }

    #[getter]
    fn max_steps(&self) -> u32 {
        self.env.max_steps()
    }

    /// The simulation config, as JSON.
    fn config_json(&self) -> String {
        serde_json::to_string(self.env.config()).expect("a config serialises")
    }

    /// The level of the current episode, as a level file's JSON.
    fn level_json(&self) -> String {
        self.env.level().to_json()
    }

    /// The world as the app draws it, `height × width × 3` bytes (built with `render`).
    #[cfg(feature = "render")]
    fn render<'py>(
        &mut self,
        py: Python<'py>,
        width: u32,
        height: u32,
    ) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
        let image = crate::render::frame(&self.env, width, height).map_err(to_py)?;
        let rgb: Vec<u8> = image.pixels().flat_map(|p| [p[0], p[1], p[2]]).collect();
        let array = PyArray1::from_vec(py, rgb);
        numpy::PyArrayMethods::reshape(&array, [height as usize, width as usize, 3])
    }
}
