//! A one-step policy over several categorical choices, trained by REINFORCE: an MLP maps
//! an input vector to one softmax head per choice. PAIRED's adversary is one (its input
//! the paper's noise z, its heads the level's parameter bins); it lives here so that the
//! curricula see plain numbers, never a candle type.

use std::path::Path;

use crate::error::{Context, LearnError, Result};
use candle_core::{D, Device, Tensor};
use candle_nn::ops::log_softmax;

use super::adam::Adam;
use super::mlp::Mlp;
use super::tensors::{load_tensors, save_tensors};
use quadseek_sim::SimRng;

pub struct CategoricalHeads {
    inputs: usize,
    heads: Vec<usize>,
    net: Mlp,
    adam: Adam,
}

impl CategoricalHeads {
    /// `inputs` → one hidden layer of `hidden` → a head of `n` choices per entry of
    /// `heads`, with near-uniform initial choices; weights drawn from `rng`.
    pub fn new(
        inputs: usize,
        hidden: usize,
        heads: &[usize],
        learning_rate: f64,
        rng: &mut SimRng,
    ) -> Result<CategoricalHeads> {
        let outputs: usize = heads.iter().sum();
        let net = Mlp::init(&[inputs, hidden, outputs], 0.01, rng)?;
        let adam = Adam::new(net.vars(), learning_rate)?;
        Ok(CategoricalHeads {
            inputs,
            heads: heads.to_vec(),
            net,
            adam,
        })
    }

    /// Every head's log-probabilities for `rows` input rows, `[rows, outputs]`.
    fn log_probs_tensor(&self, input: &[f32], rows: usize) -> candle_core::Result<Tensor> {
        let x = Tensor::from_slice(input, (rows, self.inputs), &Device::Cpu)?;
        let logits = self.net.forward(&x)?;
        let mut start = 0;
        let mut heads = Vec::with_capacity(self.heads.len());
        for &n in &self.heads {
            heads.push(log_softmax(&logits.narrow(1, start, n)?, D::Minus1)?);
            start += n;
        }
        Tensor::cat(&heads, 1)
    }

    /// Every head's log-probabilities, one row per input row, the heads side by side.
    pub fn log_probs(&self, input: &[f32], rows: usize) -> Result<Vec<Vec<f32>>> {
        Ok(self.log_probs_tensor(input, rows)?.to_vec2::<f32>()?)
    }

    /// One REINFORCE step: raises the log-probability of row `i`'s `choices[i]` (one index
    /// per head) in proportion to `advantages[i]`, with an entropy bonus of `entropy_coef`
    /// and the gradient clipped to `max_grad_norm`. A non-finite loss is an error.
    pub fn reinforce(
        &mut self,
        input: &[f32],
        choices: &[impl AsRef<[u32]>],
        advantages: Vec<f32>,
        entropy_coef: f32,
        max_grad_norm: f32,
    ) -> Result<()> {
        let rows = choices.len();
        let log_probs = self.log_probs_tensor(input, rows)?;
        let mut offsets = Vec::with_capacity(self.heads.len());
        let mut offset = 0u32;
        for &n in &self.heads {
            offsets.push(offset);
            offset += n as u32;
        }
        let columns: Vec<u32> = choices
            .iter()
            .flat_map(|c| {
                c.as_ref()
                    .iter()
                    .zip(&offsets)
                    .map(|(&choice, &o)| choice + o)
            })
            .collect();
        let index = Tensor::from_vec(columns, (rows, self.heads.len()), &Device::Cpu)?;
        let chosen = log_probs.gather(&index, 1)?.sum(1)?;
        let adv = Tensor::from_vec(advantages, rows, &Device::Cpu)?;
        let policy_loss = (chosen * adv)?.mean_all()?.neg()?;
        // Entropy of the heads, summed.
        let entropy = (log_probs.exp()? * &log_probs)?.sum(1)?.neg()?.mean_all()?;
        let loss = (policy_loss - (entropy * f64::from(entropy_coef))?)?;
        let value = loss.to_scalar::<f32>()?;
        if !value.is_finite() {
            return Err(LearnError::NonFinite(value));
        }
        let grads = loss.backward()?;
        let norm = self.adam.grad_norm(&grads)?;
        let scale = (f64::from(max_grad_norm) / (f64::from(norm) + 1e-6)).min(1.0);
        self.adam.step(&grads, scale)?;
        Ok(())
    }

    /// Writes the weights and the optimiser state to `path` (safetensors), atomically.
    pub fn save(&self, path: &Path, prefix: &str) -> Result<()> {
        let mut tensors = self.net.named_tensors(prefix);
        tensors.extend(self.adam.state("adam")?);
        save_tensors(path, tensors)
    }

    /// Restores what [`CategoricalHeads::save`] wrote.
    pub fn load(&mut self, path: &Path, prefix: &str) -> Result<()> {
        let tensors = load_tensors(path)?;
        self.net
            .load_named(prefix, &tensors)
            .with_context(|| format!("in {}", path.display()))?;
        self.adam.load_state("adam", &tensors)?;
        Ok(())
    }
}
