//! Level files (`quadseek.load_level`): read, validated, checked for feasibility by the
//! same A* search as `quadseek level check`.

use std::path::PathBuf;

use pyo3::prelude::*;
use quadseek_sim::Level as SimLevel;
use quadseek_sim::config::DEFAULT_OBJECT_SIZE;
use quadseek_sim::level::{Feasibility, Verdict, check, shortest_path};

use crate::py_err;

#[pyclass(module = "quadseek._native", frozen)]
pub struct Level {
    level: SimLevel,
    object_size: f32,
}

#[pymethods]
impl Level {
    /// The level file at `path`, validated (a bad field is an error naming it).
    #[staticmethod]
    #[pyo3(signature = (path, object_size=DEFAULT_OBJECT_SIZE))]
    fn load(path: PathBuf, object_size: f32) -> PyResult<Level> {
        let level = SimLevel::load(&path, object_size).map_err(py_err)?;
        Ok(Level { level, object_size })
    }

    /// A level from a level file's JSON text.
    #[staticmethod]
    #[pyo3(signature = (text, object_size=DEFAULT_OBJECT_SIZE))]
    fn from_json(text: &str, object_size: f32) -> PyResult<Level> {
        let level = SimLevel::from_json(text, object_size).map_err(py_err)?;
        Ok(Level { level, object_size })
    }

    /// `feasible`, `infeasible`, or `undecided` where the lattice is too large to search or
    /// moving obstacles may block the way the still ones leave.
    fn check(&self) -> &'static str {
        match check(&self.level, &Feasibility::for_object_size(self.object_size)) {
            Verdict::Feasible(_) => "feasible",
            Verdict::Infeasible => "infeasible",
            Verdict::Undecided(_) => "undecided",
        }
    }

    /// Whether a drone can fly from its start to the target (the A* check); an error
    /// where the check cannot tell (a lattice too large to search, or moving obstacles).
    fn feasible(&self) -> PyResult<bool> {
        match check(&self.level, &Feasibility::for_object_size(self.object_size)) {
            Verdict::Undecided(why) => Err(py_err(anyhow::anyhow!("undecided: {}", why.reason()))),
            verdict => Ok(verdict.is_feasible()),
        }
    }

    /// The A* path's waypoints from the drone to the target, or `None` if there is none.
    fn shortest_path(&self) -> Option<Vec<(f32, f32)>> {
        shortest_path(&self.level, &Feasibility::for_object_size(self.object_size))
            .map(|path| path.iter().map(|p| (p.x, p.y)).collect())
    }

    #[getter]
    fn width(&self) -> f32 {
        self.level.width()
    }

    #[getter]
    fn height(&self) -> f32 {
        self.level.height()
    }

    /// `(x, y, angle_deg)` of the drone's start.
    #[getter]
    fn drone(&self) -> (f32, f32, f32) {
        let d = &self.level.drone();
        (d.x, d.y, d.angle_deg)
    }

    /// `(x, y)` of the target's centre.
    #[getter]
    fn target(&self) -> (f32, f32) {
        (self.level.target().x, self.level.target().y)
    }

    /// `(x, y, w, h)` of every obstacle (centre and size).
    #[getter]
    fn obstacles(&self) -> Vec<(f32, f32, f32, f32)> {
        self.level
            .obstacles()
            .iter()
            .map(|o| (o.x, o.y, o.w, o.h))
            .collect()
    }

    /// The fraction of the world the obstacles cover.
    #[getter]
    fn density(&self) -> f32 {
        self.level.density()
    }

    fn to_json(&self) -> String {
        self.level.to_json()
    }

    /// Writes the level file atomically.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.level.save(&path).map_err(|e| {
            py_err(anyhow::Error::new(e).context(format!("cannot write {}", path.display())))
        })
    }
}
