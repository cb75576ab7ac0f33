//! The [`Policy`] trait: observations in, actions out. Evaluation, curricula and the app
//! only see this, never candle types.

use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::config::Algorithm;
use super::gaussian;
use super::mlp::MlpWeights;
use super::recurrent_core::CoreWeights;
use quadseek_sim::{Action, Actions, CONTINUOUS_ACTION_DIMS, Env, SimRng};

/// How a policy turns its output into an action (eq. 4.5 of the thesis).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionMode {
    /// The most probable (or highest-valued) action: evaluation.
    #[default]
    Greedy,
    /// Drawn from the policy's distribution: training.
    Sample,
}

impl std::str::FromStr for ActionMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "greedy" => Ok(ActionMode::Greedy),
            "sample" => Ok(ActionMode::Sample),
            _ => Err(format!(
                "action mode: expected `greedy` or `sample`, got `{s}`"
            )),
        }
    }
}

pub trait Policy: Send {
    fn observation_size(&self) -> usize;
    fn action_count(&self) -> usize;
    /// Told before the first action of each episode of observation row `row`, with that
    /// row's environment at the episode's start. A memoryless policy ignores it; a
    /// recurrent one forgets that row's hidden state; a privileged one
    /// ([`super::Oracle`]) reads the level there.
    fn begin_episode(&mut self, _row: usize, _env: &Env) {}
    /// Told before each action of row `row`, with that row's environment as it stands. Only
    /// a privileged policy reads it (the quadrotor's oracle takes the true state there).
    fn before_step(&mut self, _row: usize, _env: &Env) {}
    /// The action distribution for one observation, of row 0: `action_count`
    /// probabilities of discrete actions, or the mean set-points of continuous ones (before
    /// the env's clip to [−1, 1]). A recurrent policy reads its memory without advancing it.
    fn probabilities(&mut self, obs: &[f32], out: &mut [f32]);
    /// One action per observation row of `obs`; a recurrent policy advances each row's
    /// memory by its observation.
    fn act(&mut self, obs: &[f32], mode: ActionMode, actions: &mut [Action]);
    /// The Euclidean norm of row 0's hidden state, for a policy that has one.
    fn memory_norm(&self) -> Option<f32> {
        None
    }
}

/// What the network's outputs mean.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OutputKind {
    /// Logits of a softmax policy (A2C, PPO).
    Logits,
    /// Action values (DQN): greedy takes the best; sampling is ε-greedy.
    QValues,
    /// Means of continuous set-points (A2C, PPO): greedy takes the mean; sampling draws
    /// around it with the trained log-std.
    Gaussian,
}

impl OutputKind {
    /// What the acting network of `algorithm` outputs for `actions`.
    pub fn of(algorithm: Algorithm, actions: Actions) -> OutputKind {
        match (algorithm, actions) {
            (Algorithm::Dqn, _) => OutputKind::QValues,
            (Algorithm::A2c | Algorithm::Ppo, Actions::Discrete) => OutputKind::Logits,
            (Algorithm::A2c | Algorithm::Ppo, Actions::Continuous) => OutputKind::Gaussian,
        }
    }
}

/// A trained network as a policy, over hand-written forward passes: one observation at a
/// time (evaluation, the app), where it is 6.8× faster than a candle forward of batch 1
/// (`quadseek bench policy --batch 1`). Training acts on all environments at once through
/// candle instead. A recurrent network keeps a hidden state per observation row.
#[derive(Debug, Clone)]
pub struct NetworkPolicy {
    /// The whole MLP, or a recurrent network's head over its hidden state.
    net: MlpWeights,
    memory: Option<Memory>,
    kind: OutputKind,
    /// Exploration rate of sampled Q-value actions (DQN's final ε).
    epsilon: f32,
    /// A Gaussian policy's log-std per set-point (empty otherwise).
    log_std: Vec<f32>,
    rng: SimRng,
    outputs: Vec<f32>,
    probs: Vec<f32>,
}

/// A recurrent policy's core and each observation row's hidden state.
#[derive(Debug, Clone)]
struct Memory {
    core: CoreWeights,
    /// Row-major, `units` per row; grown to the rows seen.
    states: Vec<f32>,
    /// Row 0's state advanced by [`Policy::probabilities`], which does not keep it.
    preview: Vec<f32>,
}

impl Memory {
    /// The span of row `row`'s hidden state in `states`, grown (with zeros) to hold it.
    fn row(&mut self, row: usize) -> std::ops::Range<usize> {
        let units = self.core.units();
        let span = row * units..(row + 1) * units;
        if self.states.len() < span.end {
            self.states.resize(span.end, 0.0);
        }
        span
    }
}

impl NetworkPolicy {
    pub fn new(
        net: MlpWeights,
        core: Option<CoreWeights>,
        kind: OutputKind,
        seed: u64,
    ) -> NetworkPolicy {
        let n = net.output_size();
        let memory = core.map(|core| Memory {
            preview: vec![0.0; core.units()],
            states: Vec::new(),
            core,
        });
        NetworkPolicy {
            net,
            memory,
            kind,
            epsilon: 0.05,
            log_std: Vec::new(),
            rng: quadseek_sim::rng_from_seed(seed),
            outputs: vec![0.0; n],
            probs: vec![0.0; n],
        }
    }

    /// This policy with a Gaussian's log-std per set-point.
    pub fn with_log_std(self, log_std: Vec<f32>) -> NetworkPolicy {
        NetworkPolicy { log_std, ..self }
    }

    /// Zeroes row `row`'s hidden state (nothing for a feedforward policy): the start of
    /// that row's episode, for callers without an [`Env`] (the Python package).
    pub fn forget(&mut self, row: usize) {
        if let Some(memory) = &mut self.memory {
            let span = memory.row(row);
            memory.states[span].fill(0.0);
        }
    }

    /// The same network with its own sampling stream (one per evaluation episode).
    pub fn with_seed(&self, seed: u64) -> NetworkPolicy {
        NetworkPolicy {
            rng: quadseek_sim::rng_from_seed(seed),
            ..self.clone()
        }
    }

    /// The network's outputs for observation row `row`, into `self.outputs`; with `keep`,
    /// a recurrent network's hidden state of that row advances.
    fn forward(&mut self, row: usize, obs: &[f32], keep: bool) {
        match &mut self.memory {
            None => self.net.forward(obs, &mut self.outputs),
            Some(memory) => {
                let span = memory.row(row);
                let state = if keep {
                    &mut memory.states[span]
                } else {
                    memory.preview.copy_from_slice(&memory.states[span]);
                    &mut memory.preview[..]
                };
                memory.core.step(obs, state);
                self.net.forward(state, &mut self.outputs);
            }
        }
    }

    /// Acts on observation row `row`.
    fn act_row(&mut self, row: usize, obs: &[f32], mode: ActionMode) -> Action {
        self.forward(row, obs, true);
        let index = match (self.kind, mode) {
            (OutputKind::Gaussian, mode) => {
                let mut set_points = [0.0; CONTINUOUS_ACTION_DIMS];
                match mode {
                    ActionMode::Greedy => set_points.copy_from_slice(&self.outputs),
                    ActionMode::Sample => {
                        gaussian::sample(
                            &self.outputs,
                            &self.log_std,
                            &mut self.rng,
                            &mut set_points,
                        );
                    }
                }
                return Action::SetPoints(set_points);
            }
            (_, ActionMode::Greedy) => argmax(&self.outputs),
            (OutputKind::Logits, ActionMode::Sample) => {
                softmax(&self.outputs, &mut self.probs);
                sample_index(self.probs.iter().copied(), self.rng.random())
            }
            (OutputKind::QValues, ActionMode::Sample) => {
                if self.rng.random::<f32>() < self.epsilon {
                    self.rng.random_range(0..self.outputs.len() as u32)
                } else {
                    argmax(&self.outputs)
                }
            }
        };
        Action::Index(index)
    }
}

impl Policy for NetworkPolicy {
    fn observation_size(&self) -> usize {
        match &self.memory {
            Some(memory) => memory.core.input_size(),
            None => self.net.input_size(),
        }
    }

    fn action_count(&self) -> usize {
        self.net.output_size()
    }

    fn begin_episode(&mut self, row: usize, _env: &Env) {
        self.forget(row);
    }

    fn probabilities(&mut self, obs: &[f32], out: &mut [f32]) {
        self.forward(0, obs, false);
        match self.kind {
            OutputKind::Logits => {
                softmax(&self.outputs, out);
            }
            OutputKind::QValues => {
                // ε-greedy: ε spread evenly, the rest on the best action.
                let n = out.len() as f32;
                out.fill(self.epsilon / n);
                out[argmax(&self.outputs) as usize] += 1.0 - self.epsilon;
            }
            OutputKind::Gaussian => out.copy_from_slice(&self.outputs),
        }
    }

    fn act(&mut self, obs: &[f32], mode: ActionMode, actions: &mut [Action]) {
        let size = self.observation_size();
        for (row, (obs, action)) in obs.chunks_exact(size).zip(actions).enumerate() {
            *action = self.act_row(row, obs, mode);
        }
    }

    fn memory_norm(&self) -> Option<f32> {
        let memory = self.memory.as_ref()?;
        let state = memory.states.get(..memory.core.units()).unwrap_or(&[]);
        Some(state.iter().map(|v| v * v).sum::<f32>().sqrt())
    }
}

/// The index where the running sum of `probs` first exceeds `u` (in [0, 1)); the last
/// index if rounding leaves the sum short of `u`.
fn sample_index(probs: impl ExactSizeIterator<Item = f32>, u: f32) -> u32 {
    let last = probs.len().saturating_sub(1);
    let mut acc = 0.0;
    for (i, p) in probs.enumerate() {
        acc += p;
        if u < acc {
            return i as u32;
        }
    }
    last as u32
}

/// Draws an action from a row of log-probabilities.
pub fn sample_log_probs(log_probs: &[f32], rng: &mut SimRng) -> u32 {
    sample_index(log_probs.iter().map(|l| l.exp()), rng.random())
}

/// Index of the largest value (the first on ties).
pub fn argmax(values: &[f32]) -> u32 {
    let mut best = 0;
    for (i, v) in values.iter().enumerate() {
        if *v > values[best] {
            best = i;
        }
    }
    best as u32
}

/// Writes the softmax of `logits` into `out`; returns the log of the normaliser.
pub fn softmax(logits: &[f32], out: &mut [f32]) -> f32 {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let mut sum = 0.0;
    for (o, l) in out.iter_mut().zip(logits) {
        *o = (l - max).exp();
        sum += *o;
    }
    for o in out.iter_mut() {
        *o /= sum;
    }
    max + sum.ln()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn softmax_and_argmax() {
        let mut p = [0.0; 3];
        let log_z = softmax(&[1.0, 2.0, 3.0], &mut p);
        assert!((p.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        assert!((p[2] - 0.665_240_9).abs() < 1e-5);
        assert!((log_z - 3.407_606).abs() < 1e-5);
        assert_eq!(argmax(&[0.0, 5.0, 5.0, -1.0]), 1);
    }
}
