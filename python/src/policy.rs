//! Trained policies (`quadseek.load_policy`): a run folder's network, acting on batches of
//! observations, one memory per row for a recurrent policy.

use std::path::PathBuf;
use std::sync::Mutex;

use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use quadseek_learn::agent::{ActionMode, NetworkPolicy, Policy as _, RunConfig, load_policy};
use quadseek_sim::{Action, Actions, CONTINUOUS_ACTION_DIMS};

use crate::{py_err, to_py};

/// The network and its action buffer behind a lock: a policy may be called from any
/// Python thread (one at a time).
#[pyclass(module = "quadseek._native", frozen)]
pub struct Policy {
    acting: Mutex<Acting>,
    run: RunConfig,
}

struct Acting {
    policy: NetworkPolicy,
    actions: Vec<Action>,
}

#[pymethods]
impl Policy {
    /// The policy of the run (or copy of `config.json` and `policy.safetensors`) in `dir`;
    /// `seed` seeds its sampled actions.
    #[staticmethod]
    #[pyo3(signature = (dir, seed=0))]
    fn load(dir: PathBuf, seed: u64) -> PyResult<Policy> {
        let (run, policy) = load_policy(&dir, None, seed).map_err(to_py)?;
        Ok(Policy {
            acting: Mutex::new(Acting {
                policy,
                actions: Vec::new(),
            }),
            run,
        })
    }

    /// One action per row of `obs` (`rows × observation_size`): the most probable (the
    /// mean set-points) with `greedy`, else sampled. Discrete actions come as an `int64`
    /// array of `rows`, continuous ones as `rows × 3` `float32` set-points. A recurrent
    /// policy advances each row's memory.
    fn act<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArray2<'py, f32>,
        greedy: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let mut acting = self.lock()?;
        let Acting { policy, actions } = &mut *acting;
        let [rows, width] = [obs.shape()[0], obs.shape()[1]];
        let expected = policy.observation_size();
        if width != expected {
            return Err(py_err(anyhow::anyhow!(
                "observations have {width} entries, but this policy reads {expected} ({})",
                self.run.observation_layout()
            )));
        }
        let obs = obs
            .as_slice()
            .map_err(|_| py_err(anyhow::anyhow!("obs must be a contiguous array")))?;
        let kind = self.run.sim().rules().actions;
        actions.resize(rows, Action::zero(kind));
        let mode = if greedy {
            ActionMode::Greedy
        } else {
            ActionMode::Sample
        };
        policy.act(obs, mode, actions);
        let flat = match kind {
            Actions::Discrete => PyArray1::from_iter(
                py,
                actions.iter().filter_map(|a| match a {
                    Action::Index(index) => Some(i64::from(*index)),
                    Action::SetPoints(_) => None,
                }),
            )
            .into_any(),
            Actions::Continuous => PyArray1::from_iter(
                py,
                actions.iter().flat_map(|a| match a {
                    Action::SetPoints(set_points) => set_points.to_vec(),
                    Action::Index(_) => Vec::new(),
                }),
            )
            .reshape([rows, CONTINUOUS_ACTION_DIMS])?
            .into_any(),
        };
        Ok(flat)
    }

    /// The start of an episode in each of `rows`: a recurrent policy forgets their memory.
    fn begin_episode(&self, rows: Vec<usize>) -> PyResult<()> {
        let mut acting = self.lock()?;
        for row in rows {
            acting.policy.forget(row);
        }
        Ok(())
    }

    #[getter]
    fn observation_size(&self) -> usize {
        self.run.observation_size()
    }

    #[getter]
    fn action_count(&self) -> usize {
        self.run.action_count()
    }

    #[getter]
    fn recurrent(&self) -> bool {
        self.run.train().recurrent.is_some()
    }

    /// The run's `config.json`: its simulation, training config and seed.
    fn config_json(&self) -> String {
        serde_json::to_string(&self.run).expect("a run config serialises")
    }
}

impl Policy {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, Acting>> {
        self.acting.lock().map_err(|_| {
            py_err(anyhow::anyhow!(
                "this policy failed in another thread; load it again"
            ))
        })
    }
}
