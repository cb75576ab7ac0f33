//! The memory of a recurrent agent (`--recurrent gru:H`): an encoder MLP with ReLU whose
//! features feed a [`Gru`]; the actor and critic heads read its hidden state. As dcd's and
//! JaxUED's students do, the core is shared by actor and critic.
//!
//! Training replays each env's sequence of a rollout from the hidden state it started in,
//! resetting the state where an episode began (the done mask of dcd's `masks`, JaxUED's
//! `ResetRNN`); acting one observation at a time uses the plain copy, [`CoreWeights`].

use std::collections::HashMap;

use candle_core::Tensor;

use super::config::TrainConfig;
use super::gru::{Gru, GruWeights};
use super::mlp::{Mlp, MlpWeights};
use super::rollout::Rollout;
use quadseek_sim::SimRng;

/// Encoder and GRU, held by candle.
#[derive(Debug, Clone)]
pub struct RecurrentCore {
    encoder: Mlp,
    gru: Gru,
}

/// Where each env of a minibatch starts and where its episodes restart.
pub struct Sequence {
    /// Their hidden states at the rollout's start, `envs · H`.
    pub initial: Vec<f32>,
    /// Per time step and env, 1 (go on) or 0 (an episode began here, so the state resets).
    pub keep: Vec<f32>,
}

impl RecurrentCore {
    /// An encoder of widths `[observations, hidden…]` and a GRU of `units` over its output.
    pub fn init(
        observations: usize,
        hidden: &[usize],
        units: usize,
        rng: &mut SimRng,
    ) -> candle_core::Result<RecurrentCore> {
        let widths: Vec<usize> = std::iter::once(observations)
            .chain(hidden.iter().copied())
            .collect();
        let encoder = Mlp::init(&widths, 1.0, rng)?;
        let gru = Gru::init(*widths.last().expect("an input width"), units, rng)?;
        Ok(RecurrentCore { encoder, gru })
    }

    /// The core `train.recurrent` asks for over `observations` inputs, if any.
    pub fn for_config(
        train: &TrainConfig,
        observations: usize,
        rng: &mut SimRng,
    ) -> candle_core::Result<Option<RecurrentCore>> {
        train
            .recurrent
            .map(|r| RecurrentCore::init(observations, &train.hidden, r.units(), rng))
            .transpose()
    }

    pub fn units(&self) -> usize {
        self.gru.units()
    }

    /// The encoder's features of `obs` (`[rows, observations]`), projected to the GRU's gates.
    fn projected(&self, obs: &Tensor) -> candle_core::Result<Tensor> {
        self.gru.project_inputs(&self.encoder.forward(obs)?.relu()?)
    }

    /// The hidden states after one observation per env: `obs` `[B, observations]` from
    /// `hidden` (`B · H`), `[B, H]`.
    pub fn step(&self, obs: &Tensor, hidden: &[f32]) -> candle_core::Result<Tensor> {
        let keep = vec![1.0; obs.dim(0)?];
        self.gru.unroll(&self.projected(obs)?, hidden, &keep, false)
    }

    /// The hidden state after every row of `obs` (time-major, `[T · envs, observations]`),
    /// replayed from `sequence`'s initial states: `[T · envs, H]` in the same order.
    pub fn unroll(&self, obs: &Tensor, sequence: &Sequence) -> candle_core::Result<Tensor> {
        self.gru.unroll(
            &self.projected(obs)?,
            &sequence.initial,
            &sequence.keep,
            true,
        )
    }

    pub fn vars(&self) -> Vec<candle_core::Var> {
        let mut vars = self.encoder.vars();
        vars.extend(self.gru.vars());
        vars
    }

    /// `encoder.*` and `gru.*`.
    pub fn named_tensors(&self) -> Vec<(String, Tensor)> {
        let mut tensors = self.encoder.named_tensors("encoder");
        tensors.extend(self.gru.named_tensors("gru"));
        tensors
    }

    pub fn load_named(&self, tensors: &HashMap<String, Tensor>) -> crate::error::Result<()> {
        self.encoder.load_named("encoder", tensors)?;
        self.gru.load_named("gru", tensors)
    }

    /// A plain copy of the current weights.
    pub fn weights(&self) -> candle_core::Result<CoreWeights> {
        let encoder = self.encoder.weights()?;
        let features = vec![0.0; encoder.output_size()];
        Ok(CoreWeights {
            encoder,
            gru: self.gru.weights()?,
            features,
        })
    }
}

impl Sequence {
    /// The sequences of rollout envs `envs`: their initial hidden states and, from the
    /// rollout's `dones`, where each one's episodes restart.
    pub fn of(rollout: &Rollout, envs: &[usize]) -> Sequence {
        let units = rollout.hidden_size;
        let initial = envs
            .iter()
            .flat_map(|&i| {
                rollout.initial_hidden[i * units..(i + 1) * units]
                    .iter()
                    .copied()
            })
            .collect();
        let keep = (0..rollout.steps)
            .flat_map(|t| {
                envs.iter().map(move |&i| {
                    let restarted = t > 0 && rollout.dones[(t - 1) * rollout.envs + i];
                    if restarted { 0.0 } else { 1.0 }
                })
            })
            .collect();
        Sequence { initial, keep }
    }
}

/// The weights of a [`RecurrentCore`] as plain vectors, with a hand-written step.
#[derive(Debug, Clone, PartialEq)]
pub struct CoreWeights {
    encoder: MlpWeights,
    gru: GruWeights,
    features: Vec<f32>,
}

impl CoreWeights {
    pub fn input_size(&self) -> usize {
        self.encoder.input_size()
    }

    pub fn units(&self) -> usize {
        self.gru.units()
    }

    /// Advances the hidden state `h` by one observation.
    pub fn step(&mut self, obs: &[f32], h: &mut [f32]) {
        self.encoder.forward(obs, &mut self.features);
        for v in &mut self.features {
            *v = v.max(0.0);
        }
        self.gru.step(&self.features, h);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::Device;

    #[test]
    fn the_hand_written_core_equals_candle_over_a_sequence() {
        let mut rng = quadseek_sim::rng_from_seed(8);
        let core = RecurrentCore::init(6, &[10], 8, &mut rng).unwrap();
        let obs: Vec<f32> = (0..4 * 6)
            .map(|i| ((i * 5 % 9) as f32 - 4.0) / 3.0)
            .collect();
        let mut h = vec![0.0; 8];
        let mut plain = core.weights().unwrap();
        let mut state = vec![0.0; 8];
        for row in obs.chunks_exact(6) {
            let x = Tensor::from_slice(row, (1, 6), &Device::Cpu).unwrap();
            h = core
                .step(&x, &h)
                .unwrap()
                .flatten_all()
                .unwrap()
                .to_vec1()
                .unwrap();
            plain.step(row, &mut state);
        }
        for (want, got) in h.iter().zip(&state) {
            assert!((want - got).abs() < 1e-5, "{got} vs {want}");
        }
    }

    #[test]
    fn the_unroll_resets_where_an_episode_began() {
        let mut rng = quadseek_sim::rng_from_seed(9);
        let core = RecurrentCore::init(3, &[4], 5, &mut rng).unwrap();
        // Two envs over three steps; env 1's episode ends at step 0, so at step 1 it starts
        // again from zero while env 0 goes on.
        let mut rollout = Rollout::new(3, 2, 3).with_memory(5);
        rollout.initial_hidden = vec![0.3; 10];
        rollout.dones[1] = true;
        for (i, v) in rollout.obs.iter_mut().enumerate() {
            *v = (i as f32 * 0.37).sin();
        }
        let rows: Vec<f32> = rollout.obs[..3 * 2 * 3].to_vec();
        let obs = Tensor::from_vec(rows.clone(), (6, 3), &Device::Cpu).unwrap();
        let sequence = Sequence::of(&rollout, &[0, 1]);
        assert_eq!(sequence.keep, [1.0, 1.0, 1.0, 0.0, 1.0, 1.0]);
        let states = core
            .unroll(&obs, &sequence)
            .unwrap()
            .to_vec2::<f32>()
            .unwrap();

        let mut plain = core.weights().unwrap();
        let mut env = [vec![0.3f32; 5], vec![0.3f32; 5]];
        for t in 0..3 {
            for (i, h) in env.iter_mut().enumerate() {
                if t == 1 && i == 1 {
                    h.fill(0.0);
                }
                plain.step(&rows[(t * 2 + i) * 3..(t * 2 + i + 1) * 3], h);
                for (got, want) in states[t * 2 + i].iter().zip(h.iter()) {
                    assert!((got - want).abs() < 1e-5, "step {t}, env {i}");
                }
            }
        }
    }
}
