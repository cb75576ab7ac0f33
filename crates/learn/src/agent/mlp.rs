//! Multi-layer perceptrons: the trainable candle version and a plain-`f32` copy for acting.
//!
//! Training needs candle's autograd and acts on all environments at once, where candle's
//! batched products win. Acting on one observation (evaluation, the app) pays candle's fixed
//! cost per op (microseconds, candle issues #2913 and #2877) for 768 multiply-adds, so
//! [`MlpWeights`] runs the same weights as a hand-written loop there (`quadseek bench policy`
//! measures both; see BENCHMARKS.md).

use candle_core::{DType, Device, Tensor, Var};
use rand::RngExt;

use super::tensors::{check_shape, named};
use quadseek_sim::SimRng;

/// Layer widths from input to output, e.g. `[12, 32, 12]`.
pub type Widths = Vec<usize>;

/// A ReLU MLP held by candle: one `(weight [in, out], bias [1, out])` pair per layer.
#[derive(Debug, Clone)]
pub struct Mlp {
    widths: Widths,
    layers: Vec<(Var, Var)>,
}

impl Mlp {
    /// PyTorch's default initialisation, `U(-1/√in, 1/√in)` for weights and biases, drawn
    /// from the run's seeded generator (candle's own initialisers cannot be seeded). The
    /// output layer is scaled by `output_scale` (0.01 gives a near-uniform initial policy).
    pub fn init(widths: &[usize], output_scale: f32, rng: &mut SimRng) -> candle_core::Result<Mlp> {
        let mut layers = Vec::with_capacity(widths.len() - 1);
        for (i, pair) in widths.windows(2).enumerate() {
            let (fan_in, fan_out) = (pair[0], pair[1]);
            let bound = 1.0 / (fan_in as f32).sqrt();
            let scale = if i + 2 == widths.len() {
                output_scale
            } else {
                1.0
            };
            let mut draw = |n: usize| -> Vec<f32> {
                (0..n)
                    .map(|_| rng.random_range(-bound..bound) * scale)
                    .collect()
            };
            let w = Tensor::from_vec(draw(fan_in * fan_out), (fan_in, fan_out), &Device::Cpu)?;
            let b = Tensor::from_vec(draw(fan_out), (1, fan_out), &Device::Cpu)?;
            layers.push((Var::from_tensor(&w)?, Var::from_tensor(&b)?));
        }
        Ok(Mlp {
            widths: widths.to_vec(),
            layers,
        })
    }

    pub fn widths(&self) -> &[usize] {
        &self.widths
    }

    /// `x` is `[batch, in]`; returns `[batch, out]`.
    ///
    /// The bias is added as `ones[batch, 1] · b[1, out]` rather than broadcast: the
    /// gradient of a broadcast is a sum over the batch axis, which candle's CPU backend
    /// computes element by element through strides (measured: 37 % of a PPO update),
    /// while this form's gradient is one more small matrix product.
    pub fn forward(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        let ones = Tensor::ones((x.dim(0)?, 1), DType::F32, x.device())?;
        let mut h = x.clone();
        for (i, (w, b)) in self.layers.iter().enumerate() {
            h = (h.matmul(w.as_tensor())? + ones.matmul(b.as_tensor())?)?;
            if i + 1 < self.layers.len() {
                h = h.relu()?;
            }
        }
        Ok(h)
    }

    /// The trainable variables, in a fixed order.
    pub fn vars(&self) -> Vec<Var> {
        self.layers
            .iter()
            .flat_map(|(w, b)| [w.clone(), b.clone()])
            .collect()
    }

    /// Named tensors for a checkpoint: `{prefix}.{layer}.weight` / `.bias`.
    pub fn named_tensors(&self, prefix: &str) -> Vec<(String, Tensor)> {
        self.layers
            .iter()
            .enumerate()
            .flat_map(|(i, (w, b))| {
                [
                    (format!("{prefix}.{i}.weight"), w.as_tensor().clone()),
                    // Stored as `[out]`, the usual layout of a bias.
                    (
                        format!("{prefix}.{i}.bias"),
                        b.as_tensor().flatten_all().expect("a contiguous bias"),
                    ),
                ]
            })
            .collect()
    }

    /// Overwrites the weights with the tensors [`Mlp::named_tensors`] named, checking shapes.
    pub fn load_named(
        &self,
        prefix: &str,
        tensors: &std::collections::HashMap<String, Tensor>,
    ) -> crate::error::Result<()> {
        for (name, var) in self.named_vars(prefix) {
            let t = named(tensors, &name)?;
            let t = if name.ends_with(".bias") && t.rank() == 1 {
                &t.unsqueeze(0)?
            } else {
                t
            };
            check_shape(&name, t, var.dims())?;
            var.set(t)?;
        }
        Ok(())
    }

    fn named_vars(&self, prefix: &str) -> Vec<(String, Var)> {
        self.layers
            .iter()
            .enumerate()
            .flat_map(|(i, (w, b))| {
                [
                    (format!("{prefix}.{i}.weight"), w.clone()),
                    (format!("{prefix}.{i}.bias"), b.clone()),
                ]
            })
            .collect()
    }

    /// A plain copy of the current weights.
    pub fn weights(&self) -> candle_core::Result<MlpWeights> {
        let layers = self
            .layers
            .iter()
            .map(|(w, b)| {
                Ok((
                    w.as_tensor().flatten_all()?.to_vec1::<f32>()?,
                    b.as_tensor().flatten_all()?.to_vec1::<f32>()?,
                ))
            })
            .collect::<candle_core::Result<Vec<_>>>()?;
        Ok(MlpWeights::new(self.widths.clone(), layers))
    }

    /// Overwrites this network's weights with `other`'s (a DQN target network sync).
    pub fn copy_from(&self, other: &Mlp) -> candle_core::Result<()> {
        for ((w, b), (ow, ob)) in self.layers.iter().zip(&other.layers) {
            w.set(ow.as_tensor())?;
            b.set(ob.as_tensor())?;
        }
        Ok(())
    }
}

/// The weights of an [`Mlp`] as plain vectors, with a hand-written forward pass.
#[derive(Debug, Clone, PartialEq)]
pub struct MlpWeights {
    widths: Widths,
    /// Per layer: weight `[in, out]` row-major, bias `[out]`.
    layers: Vec<(Vec<f32>, Vec<f32>)>,
    /// Two activation buffers of the widest layer, reused between calls.
    scratch: [Vec<f32>; 2],
}

impl MlpWeights {
    pub fn new(widths: Widths, layers: Vec<(Vec<f32>, Vec<f32>)>) -> MlpWeights {
        let widest = widths.iter().copied().max().unwrap_or(0);
        MlpWeights {
            widths,
            layers,
            scratch: [vec![0.0; widest], vec![0.0; widest]],
        }
    }

    pub fn input_size(&self) -> usize {
        self.widths[0]
    }

    pub fn output_size(&self) -> usize {
        *self.widths.last().expect("an MLP has layers")
    }

    /// Forward pass of one input row into `out` (`output_size` floats).
    pub fn forward(&mut self, x: &[f32], out: &mut [f32]) {
        let outputs = self.output_size();
        let [a, b] = &mut self.scratch;
        a[..x.len()].copy_from_slice(x);
        let last = self.layers.len() - 1;
        for (i, (w, bias)) in self.layers.iter().enumerate() {
            let (fan_in, fan_out) = (self.widths[i], self.widths[i + 1]);
            let h = &mut b[..fan_out];
            h.copy_from_slice(bias);
            // Row by row of the weight matrix: the inner loop is a contiguous axpy that
            // the compiler vectorises.
            for (xi, row) in a[..fan_in].iter().zip(w.chunks_exact(fan_out)) {
                for (hj, wij) in h.iter_mut().zip(row) {
                    *hj += xi * wij;
                }
            }
            if i < last {
                for v in h.iter_mut() {
                    *v = v.max(0.0);
                }
            }
            std::mem::swap(a, b);
        }
        out.copy_from_slice(&a[..outputs]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hand_written_forward_equals_candle() {
        let mut rng = quadseek_sim::rng_from_seed(3);
        let net = Mlp::init(&[12, 32, 16, 12], 1.0, &mut rng).unwrap();
        let x: Vec<f32> = (0..36).map(|i| ((i * 7 % 13) as f32 - 6.0) / 5.0).collect();
        let want = net
            .forward(&Tensor::from_vec(x.clone(), (3, 12), &Device::Cpu).unwrap())
            .unwrap()
            .to_vec2::<f32>()
            .unwrap();
        let mut weights = net.weights().unwrap();
        let mut got = [0.0; 12];
        for (row, want) in x.chunks_exact(12).zip(&want) {
            weights.forward(row, &mut got);
            for (g, w) in got.iter().zip(want) {
                assert!((g - w).abs() < 1e-5, "{g} vs {w}");
            }
        }
    }
}
