//! One environment (`quadseek.Env`'s engine).

use std::path::PathBuf;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quadseek_sim::{Outcome, StepInfo};

use crate::py_err;
use crate::setup::{Setup, sim_setup};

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
    let motion = PyDict::new(py);
    let wind = env.wind();
    for (key, value) in [
        ("vx", drone.velocity.x),
        ("vy", drone.velocity.y),
        ("yaw_rate", drone.yaw_rate),
        ("ax", drone.accel.x),
        ("ay", drone.accel.y),
        ("wind_x", wind.x),
        ("wind_y", wind.y),
    ] {
        motion.set_item(key, value)?;
    }
    dict.set_item("motion", motion)?;
    Ok(dict)
}

/// A step's tuple for Python.
type StepTuple<'py> = (
    Bound<'py, PyArray1<f32>>,
    f32,
    bool,
    bool,
    Bound<'py, PyDict>,
);

#[pyclass(module = "quadseek._native")]
pub struct Env {
    env: quadseek_sim::Env,
    setup: Py<Setup>,
}

impl Env {
    fn step_tuple<'py>(&self, py: Python<'py>, info: StepInfo) -> PyResult<StepTuple<'py>> {
        Ok((
            PyArray1::from_slice(py, self.env.observation()),
            info.reward_terms.total(),
            info.outcome.terminated(),
            info.outcome.truncated(),
            info_dict(py, &info, &self.env)?,
        ))
    }
}

#[pymethods]
impl Env {
    #[new]
    #[pyo3(signature = (env="2.2", config=None, params=None, level=None, seed=0))]
    fn new(
        py: Python<'_>,
        env: &str,
        config: Option<&str>,
        params: Option<&Bound<'_, PyDict>>,
        level: Option<PathBuf>,
        seed: u64,
    ) -> PyResult<Self> {
        let (config, source) = sim_setup(env, config, params, level)?;
        let env = quadseek_sim::Env::new(config, source, seed).map_err(py_err)?;
        let setup = Setup::of(py, &env)?;
        Ok(Env { env, setup })
    }

    #[getter]
    fn setup(&self, py: Python<'_>) -> Py<Setup> {
        self.setup.clone_ref(py)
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

    /// One step of a discrete action: observation, reward, terminated, truncated, info.
    fn step<'py>(&mut self, py: Python<'py>, action: i64) -> PyResult<StepTuple<'py>> {
        let action = checked_action(action, self.env.action_count(), || "action".to_owned())?;
        let info = self.env.step(action).map_err(py_err)?.info;
        self.step_tuple(py, info)
    }

    /// One step of a continuous action (three set-points in [-1, 1]).
    fn step_continuous<'py>(
        &mut self,
        py: Python<'py>,
        action: Vec<f32>,
    ) -> PyResult<StepTuple<'py>> {
        let info = self.env.step_continuous(&action).map_err(py_err)?.info;
        self.step_tuple(py, info)
    }

    /// The current episode's step limit (it depends on the level's size).
    #[getter]
    fn max_steps(&self) -> u32 {
        self.env.max_steps()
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
        let image = crate::render::frame(&self.env, width, height).map_err(crate::to_py)?;
        let rgb: Vec<u8> = image.pixels().flat_map(|p| [p[0], p[1], p[2]]).collect();
        let array = PyArray1::from_vec(py, rgb);
        numpy::PyArrayMethods::reshape(&array, [height as usize, width as usize, 3])
    }
}
