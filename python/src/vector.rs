//! `num_envs` environments stepped together into numpy arrays the caller owns
//! (`quadseek.VectorEnv`'s engine). A step converts the actions into a buffer made once,
//! steps the library's `VecEnv` with the GIL released and writes every output in place:
//! no allocation on the Rust side (`python/tests/test_vector.py` counts them).

use std::path::PathBuf;

use numpy::{Element, PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods, npyffi};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use quadseek_sim::{CONTINUOUS_ACTION_DIMS, StepBuffers, StepInfo};

use crate::env::{checked_action, outcome_code};
use crate::py_err;
use crate::setup::{Setup, sim_setup};

#[pyclass(module = "quadseek._native")]
pub struct VecEnv {
    envs: quadseek_sim::VecEnv,
    setup: Py<Setup>,
    actions: Vec<u32>,
    infos: Vec<StepInfo>,
    /// The caller's output arrays, checked once by [`VecEnv::bind`].
    outputs: Option<Outputs>,
}

/// Where a step writes: numpy arrays the caller made, held here so they outlive every
/// step (numpy refuses to resize an array something else references, so their memory
/// stays put).
struct Outputs {
    obs: Py<PyArray2<f32>>,
    rewards: Py<PyArray1<f32>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    final_obs: Py<PyArray2<f32>>,
    outcomes: Py<PyArray1<u8>>,
    episode_steps: Py<PyArray1<u32>>,
    episode_returns: Py<PyArray1<f32>>,
    ended: Py<PyArray1<bool>>,
    /// Their memory, which each step's actions must not share.
    spans: Lent,
}

/// The arrays of a step, lent to Rust without rust-numpy's borrow tracking: that keeps a
/// table of borrows that allocates on every borrow (measured: 9 allocations a step, one per
/// array; BENCHMARKS.md, "From Python"), and would check 10 arrays' types every step.
/// Instead the outputs are checked once, when bound, to
/// be C-contiguous, writeable and of their size, and to share no byte with each other,
/// which is what makes the slices exclusive. Python code that writes into them from
/// another thread during a step races, as with any numpy buffer handed to native code.
#[derive(Clone, Copy)]
struct Lent {
    spans: [(usize, usize); 10],
    count: usize,
}

impl Lent {
    fn new() -> Lent {
        Lent {
            spans: [(0, 0); 10],
            count: 0,
        }
    }

    fn check<T: Element, D>(
        &mut self,
        array: &Bound<'_, numpy::PyArray<T, D>>,
        name: &str,
        len: usize,
        write: bool,
    ) -> PyResult<()> {
        if !array.is_c_contiguous() {
            return Err(py_err(anyhow::anyhow!(
                "{name} must be a C-contiguous array"
            )));
        }
        if write && !is_writeable(array) {
            return Err(py_err(anyhow::anyhow!("{name} must be writeable")));
        }
        if array.len() != len {
            return Err(py_err(anyhow::anyhow!(
                "{name} has {} entries; this vector env needs {len}",
                array.len()
            )));
        }
        let start = array.data() as usize;
        let span = (start, start + len * std::mem::size_of::<T>());
        for &(lo, hi) in &self.spans[..self.count] {
            if span.0 < hi && lo < span.1 {
                return Err(py_err(anyhow::anyhow!(
                    "{name} shares memory with another array of the step"
                )));
            }
        }
        self.spans[self.count] = span;
        self.count += 1;
        Ok(())
    }
}

fn is_writeable<T: Element, D>(array: &Bound<'_, numpy::PyArray<T, D>>) -> bool {
    // SAFETY: the pointer is the live array object that `array` holds.
    unsafe { (*array.as_array_ptr()).fields.flags & npyffi::NPY_ARRAY_WRITEABLE != 0 }
}

/// `array`'s elements, mutable; [`Lent::check`] has made them exclusive.
///
/// # Safety
/// `array` passed [`Lent::check`] with `write` for this step, and nothing else borrows it.
// The memory is numpy's, not the `Bound`'s: its exclusivity comes from those checks.
#[allow(clippy::mut_from_ref)]
unsafe fn elements<'a, T: Element, D>(array: &'a Bound<'_, numpy::PyArray<T, D>>) -> &'a mut [T] {
    // SAFETY: C-contiguous (checked), so its `len` elements start at `data`; exclusive
    // (checked: no overlap with the step's other arrays) for the step's duration.
    unsafe { std::slice::from_raw_parts_mut(array.data(), array.len()) }
}

#[pymethods]
impl VecEnv {
    #[new]
    #[pyo3(signature = (num_envs, env="2.2", config=None, params=None, level=None, seed=0))]
    fn new(
        py: Python<'_>,
        num_envs: usize,
        env: &str,
        config: Option<&str>,
        params: Option<&Bound<'_, PyDict>>,
        level: Option<PathBuf>,
        seed: u64,
    ) -> PyResult<Self> {
        if num_envs == 0 {
            return Err(py_err(anyhow::anyhow!("num_envs must be at least 1")));
        }
        let (config, source) = sim_setup(env, config, params, level)?;
        let envs =
            quadseek_sim::VecEnv::for_source(&config, &source, num_envs, seed).map_err(py_err)?;
        let setup = Setup::of(py, &envs.envs()[0])?;
        Ok(VecEnv {
            envs,
            setup,
            actions: vec![0; num_envs],
            infos: vec![StepInfo::default(); num_envs],
            outputs: None,
        })
    }

    #[getter]
    fn num_envs(&self) -> usize {
        self.envs.num_envs()
    }

    #[getter]
    fn setup(&self, py: Python<'_>) -> Py<Setup> {
        self.setup.clone_ref(py)
    }

    /// Resets every environment into `obs` (`num_envs × observation_size`); with `seed`,
    /// environment `i` is reseeded with `derive_seed(seed, i)`.
    #[pyo3(signature = (obs, seed=None))]
    fn reset_into(&mut self, obs: Bound<'_, PyArray2<f32>>, seed: Option<u64>) -> PyResult<()> {
        let size = self.envs.num_envs() * self.envs.observation_size();
        Lent::new().check(&obs, "obs", size, true)?;
        // SAFETY: checked above, and the only array of this call.
        let obs = unsafe { elements(&obs) };
        self.envs.reset(seed, obs).map_err(py_err)
    }

    /// Makes these arrays the outputs of every [`VecEnv::step`]: observations and final
    /// observations (`num_envs × observation_size`), and per environment the reward, the
    /// two flags, the outcome code, the episode's steps and return, and whether it ended.
    #[allow(clippy::too_many_arguments)]
    fn bind(
        &mut self,
        obs: Bound<'_, PyArray2<f32>>,
        rewards: Bound<'_, PyArray1<f32>>,
        terminated: Bound<'_, PyArray1<bool>>,
        truncated: Bound<'_, PyArray1<bool>>,
        final_obs: Bound<'_, PyArray2<f32>>,
        outcomes: Bound<'_, PyArray1<u8>>,
        episode_steps: Bound<'_, PyArray1<u32>>,
        episode_returns: Bound<'_, PyArray1<f32>>,
        ended: Bound<'_, PyArray1<bool>>,
    ) -> PyResult<()> {
        let n = self.actions.len();
        let rows = n * self.envs.observation_size();
        let mut lent = Lent::new();
        lent.check(&obs, "obs", rows, true)?;
        lent.check(&rewards, "rewards", n, true)?;
        lent.check(&terminated, "terminated", n, true)?;
        lent.check(&truncated, "truncated", n, true)?;
        lent.check(&final_obs, "final_obs", rows, true)?;
        lent.check(&outcomes, "outcomes", n, true)?;
        lent.check(&episode_steps, "episode_steps", n, true)?;
        lent.check(&episode_returns, "episode_returns", n, true)?;
        lent.check(&ended, "ended", n, true)?;
        self.outputs = Some(Outputs {
            obs: obs.unbind(),
            rewards: rewards.unbind(),
            terminated: terminated.unbind(),
            truncated: truncated.unbind(),
            final_obs: final_obs.unbind(),
            outcomes: outcomes.unbind(),
            episode_steps: episode_steps.unbind(),
            episode_returns: episode_returns.unbind(),
            ended: ended.unbind(),
            spans: lent,
        });
        Ok(())
    }

    /// Steps environment `i` with `actions[i]`, resetting those whose episode ends (their
    /// last observation goes to `final_obs`, and `ended` marks them), writes every output
    /// into the bound arrays and returns how many episodes ended.
    fn step(&mut self, py: Python<'_>, actions: Bound<'_, PyArray1<i64>>) -> PyResult<usize> {
        let n = self.actions.len();
        let mut lent = self.writeable_outputs(py)?;
        lent.check(&actions, "actions", n, false)?;
        // SAFETY: `actions` passed `lent.check` against the outputs (contiguous, of its
        // length, sharing none of their memory), so this slice is the only one over it.
        let given = unsafe { elements(&actions) };
        let count = self.envs.envs()[0].action_count();
        for (i, (&a, slot)) in given.iter().zip(&mut self.actions).enumerate() {
            *slot = checked_action(a, count, || format!("actions[{i}]"))?;
        }
        let actions = std::mem::take(&mut self.actions);
        let ended = self.step_into_outputs(py, |envs, buffers| envs.step(&actions, buffers));
        self.actions = actions;
        ended
    }

    /// [`VecEnv::step`] for continuous actions: row `i` of `actions` (`num_envs × 3`
    /// `float32`) is environment `i`'s set-points, clipped to [−1, 1] by the env.
    fn step_continuous(
        &mut self,
        py: Python<'_>,
        actions: Bound<'_, PyArray2<f32>>,
    ) -> PyResult<usize> {
        let n = self.actions.len() * CONTINUOUS_ACTION_DIMS;
        let mut lent = self.writeable_outputs(py)?;
        lent.check(&actions, "actions", n, false)?;
        // SAFETY: as in `step`; nothing writes the actions during the step.
        let given: &[f32] = unsafe { elements(&actions) };
        self.step_into_outputs(py, |envs, buffers| envs.step_continuous(given, buffers))
    }
}

impl VecEnv {
    /// The bound outputs' memory, once each is known to be writeable still: layout and
    /// overlap were checked by `bind` and cannot change while the arrays are held; only
    /// the writeable flag can.
    fn writeable_outputs(&self, py: Python<'_>) -> PyResult<Lent> {
        let Some(out) = &self.outputs else {
            return Err(py_err(anyhow::anyhow!(
                "bind the output arrays before stepping"
            )));
        };
        for (writeable, name) in [
            (is_writeable(out.obs.bind(py)), "obs"),
            (is_writeable(out.rewards.bind(py)), "rewards"),
            (is_writeable(out.terminated.bind(py)), "terminated"),
            (is_writeable(out.truncated.bind(py)), "truncated"),
            (is_writeable(out.final_obs.bind(py)), "final_obs"),
            (is_writeable(out.outcomes.bind(py)), "outcomes"),
            (is_writeable(out.episode_steps.bind(py)), "episode_steps"),
            (
                is_writeable(out.episode_returns.bind(py)),
                "episode_returns",
            ),
            (is_writeable(out.ended.bind(py)), "ended"),
        ] {
            if !writeable {
                return Err(py_err(anyhow::anyhow!("{name} must be writeable")));
            }
        }
        Ok(out.spans)
    }

    /// Runs `step` on the envs with the GIL released, writing into the bound outputs
    /// (checked by [`VecEnv::writeable_outputs`]), then the per-env episode outputs;
    /// returns how many episodes ended.
    fn step_into_outputs(
        &mut self,
        py: Python<'_>,
        step: impl Send
        + FnOnce(
            &mut quadseek_sim::VecEnv,
            StepBuffers<'_>,
        ) -> Result<(), quadseek_sim::SimError>,
    ) -> PyResult<usize> {
        let VecEnv {
            envs,
            infos,
            outputs,
            ..
        } = self;
        let Some(out) = outputs else {
            return Err(py_err(anyhow::anyhow!(
                "bind the output arrays before stepping"
            )));
        };
        // SAFETY: the outputs passed `bind`'s checks, which hold while they are held, so
        // each slice is the only one over its memory.
        let buffers = unsafe {
            StepBuffers {
                obs: elements(out.obs.bind(py)),
                rewards: elements(out.rewards.bind(py)),
                terminated: elements(out.terminated.bind(py)),
                truncated: elements(out.truncated.bind(py)),
                final_obs: elements(out.final_obs.bind(py)),
                infos,
            }
        };
        py.detach(|| step(envs, buffers)).map_err(py_err)?;
        // SAFETY: as above.
        let (outcomes, steps, returns, ended) = unsafe {
            (
                elements(out.outcomes.bind(py)),
                elements(out.episode_steps.bind(py)),
                elements(out.episode_returns.bind(py)),
                elements(out.ended.bind(py)),
            )
        };
        let mut finished = 0;
        for (i, info) in infos.iter().enumerate() {
            outcomes[i] = outcome_code(info.outcome);
            steps[i] = info.episode_steps;
            returns[i] = info.episode_return;
            ended[i] = info.outcome.done();
            finished += usize::from(ended[i]);
        }
        Ok(finished)
    }
}
