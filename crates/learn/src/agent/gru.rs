//! A gated recurrent unit (Cho et al. 2014) in PyTorch's form, the trainable candle version
//! and a plain-`f32` copy for acting one observation at a time (as [`super::mlp`] has):
//!
//! ```text
//! r = σ(x·W_ir + b_ir + h·W_hr + b_hr)      z = σ(x·W_iz + b_iz + h·W_hz + b_hz)
//! n = tanh(x·W_in + b_in + r ⊙ (h·W_hn + b_hn))      h′ = (1 − z) ⊙ n + z ⊙ h
//! ```
//!
//! The three gates' weights are stored side by side (`[in, 3H]` and `[H, 3H]`, gates in
//! the order r, z, n). The input half of every step is one candle product over the whole
//! sequence; the recurrence itself is [`GruSequence`], a candle op with a hand-written
//! forward and backpropagation through time. Composed of candle's own ops it ran PPO at
//! 3.1k steps/s against the MLP's 63k (`quadseek bench train --recurrent gru:64`): every
//! step's dozen small ops, and each `narrow`'s gradient padded back to the whole sequence.

use std::collections::HashMap;
use std::sync::Mutex;

use candle_core::{CpuStorage, CustomOp3, DType, Device, Layout, Shape, Tensor, Var};
use rand::RngExt;

use super::tensors::{check_shape, named};
use quadseek_sim::SimRng;

/// The candle GRU: input and hidden weights and biases of the three gates.
#[derive(Debug, Clone)]
pub struct Gru {
    inputs: usize,
    units: usize,
    /// `[inputs, 3H]`, `[H, 3H]`, `[1, 3H]`, `[1, 3H]`.
    weight_ih: Var,
    weight_hh: Var,
    bias_ih: Var,
    bias_hh: Var,
}

impl Gru {
    /// PyTorch's initialisation, every weight and bias `U(−1/√H, 1/√H)`, drawn from the
    /// run's seeded generator.
    pub fn init(inputs: usize, units: usize, rng: &mut SimRng) -> candle_core::Result<Gru> {
        let bound = 1.0 / (units as f32).sqrt();
        let mut draw = |shape: (usize, usize)| -> candle_core::Result<Var> {
            let values = (0..shape.0 * shape.1)
                .map(|_| rng.random_range(-bound..bound))
                .collect();
            Var::from_tensor(&Tensor::from_vec(values, shape, &Device::Cpu)?)
        };
        Ok(Gru {
            inputs,
            units,
            weight_ih: draw((inputs, 3 * units))?,
            weight_hh: draw((units, 3 * units))?,
            bias_ih: draw((1, 3 * units))?,
            bias_hh: draw((1, 3 * units))?,
        })
    }

    pub fn units(&self) -> usize {
        self.units
    }

    /// The input half of every gate, `x·W_i + b_i`, for all rows of `x` (`[rows, in]`) at
    /// once: a whole sequence in one product before it is stepped through.
    pub fn project_inputs(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        let ones = Tensor::ones((x.dim(0)?, 1), DType::F32, x.device())?;
        x.matmul(self.weight_ih.as_tensor())? + ones.matmul(self.bias_ih.as_tensor())?
    }

    /// The hidden states after each of `steps` time steps of `rows` sequences:
    /// `projected` (`[steps · rows, 3H]`, time-major, from [`Gru::project_inputs`]), each
    /// sequence starting from its row of `initial` (`rows · H`) and, before step `t`,
    /// multiplied by `keep[t · rows + row]` (0 where an episode began). `[steps · rows, H]`.
    /// Only with `differentiable` does the forward pass keep what a backward pass needs.
    pub fn unroll(
        &self,
        projected: &Tensor,
        initial: &[f32],
        keep: &[f32],
        differentiable: bool,
    ) -> candle_core::Result<Tensor> {
        let rows = initial.len() / self.units;
        let op = GruSequence {
            steps: keep.len() / rows.max(1),
            rows,
            units: self.units,
            initial: initial.to_vec(),
            keep: keep.to_vec(),
            record: differentiable,
            tape: Mutex::new(None),
        };
        projected
            .contiguous()?
            .apply_op3(self.weight_hh.as_tensor(), self.bias_hh.as_tensor(), op)
    }

    /// The trainable variables, in a fixed order.
    pub fn vars(&self) -> Vec<Var> {
        vec![
            self.weight_ih.clone(),
            self.weight_hh.clone(),
            self.bias_ih.clone(),
            self.bias_hh.clone(),
        ]
    }

    fn named_vars(&self, prefix: &str) -> [(String, &Var); 4] {
        [
            (format!("{prefix}.weight_ih"), &self.weight_ih),
            (format!("{prefix}.weight_hh"), &self.weight_hh),
            (format!("{prefix}.bias_ih"), &self.bias_ih),
            (format!("{prefix}.bias_hh"), &self.bias_hh),
        ]
    }

    /// Named tensors for a checkpoint: `{prefix}.weight_ih`, `.weight_hh`, `.bias_ih`, `.bias_hh`.
    pub fn named_tensors(&self, prefix: &str) -> Vec<(String, Tensor)> {
        self.named_vars(prefix)
            .into_iter()
            .map(|(name, var)| (name, var.as_tensor().clone()))
            .collect()
    }

    /// Overwrites the weights with the tensors [`Gru::named_tensors`] named, checking shapes.
    pub fn load_named(
        &self,
        prefix: &str,
        tensors: &HashMap<String, Tensor>,
    ) -> crate::error::Result<()> {
        for (name, var) in self.named_vars(prefix) {
            let t = named(tensors, &name)?;
            check_shape(&name, t, var.dims())?;
            var.set(t)?;
        }
        Ok(())
    }

    /// A plain copy of the current weights.
    pub fn weights(&self) -> candle_core::Result<GruWeights> {
        let read = |v: &Var| v.as_tensor().flatten_all()?.to_vec1::<f32>();
        Ok(GruWeights {
            inputs: self.inputs,
            units: self.units,
            weight_ih: read(&self.weight_ih)?,
            weight_hh: read(&self.weight_hh)?,
            bias_ih: read(&self.bias_ih)?,
            bias_hh: read(&self.bias_hh)?,
            projected: vec![0.0; 3 * self.units],
            hidden: vec![0.0; 3 * self.units],
        })
    }
}

/// The recurrence of a GRU over whole sequences as one candle op: arguments the projected
/// inputs `[T · rows, 3H]`, `W_h` `[H, 3H]` and `b_h` `[1, 3H]`; result the hidden states
/// `[T · rows, H]`. Each step's product with `W_h` covers all rows at once. The backward
/// pass runs backpropagation through time over the gates the forward pass taped,
/// truncated at the sequence's start (the initial states are data, not parameters) and cut
/// where `keep` is 0.
struct GruSequence {
    steps: usize,
    rows: usize,
    units: usize,
    initial: Vec<f32>,
    keep: Vec<f32>,
    /// Whether to keep the tape for a backward pass (not when only acting).
    record: bool,
    tape: Mutex<Option<Tape>>,
}

/// What the forward pass keeps per step and row for the backward pass: the gates r, z, n,
/// the hidden half of the candidate `h·W_hn + b_hn`, and the (masked) previous state.
struct Tape {
    reset: Vec<f32>,
    update: Vec<f32>,
    candidate: Vec<f32>,
    hidden_candidate: Vec<f32>,
    previous: Vec<f32>,
}

impl GruSequence {
    /// The hidden states after every step (`[T · rows, H]`), and the tape of its gates.
    fn forward(&self, projected: &[f32], w: &[f32], b: &[f32]) -> (Vec<f32>, Tape) {
        let (units, h3, rows) = (self.units, 3 * self.units, self.rows);
        let n = self.steps * rows * units;
        let taped = if self.record { n } else { 0 };
        let mut tape = Tape {
            reset: vec![0.0; taped],
            update: vec![0.0; taped],
            candidate: vec![0.0; taped],
            hidden_candidate: vec![0.0; taped],
            previous: vec![0.0; taped],
        };
        let mut states = vec![0.0; n];
        let mut previous = self.initial.clone();
        let mut hidden = vec![0.0; rows * h3];
        for t in 0..self.steps {
            for (h, &keep) in previous
                .chunks_exact_mut(units)
                .zip(&self.keep[t * rows..(t + 1) * rows])
            {
                if keep != 1.0 {
                    h.iter_mut().for_each(|v| *v *= keep);
                }
            }
            for row in hidden.chunks_exact_mut(h3) {
                row.copy_from_slice(b);
            }
            matmul_add(&mut hidden, &previous, w, (rows, units, h3), false);
            for row in 0..rows {
                let k = t * rows + row;
                let (p, q) = (
                    &projected[k * h3..(k + 1) * h3],
                    &hidden[row * h3..(row + 1) * h3],
                );
                let h = &previous[row * units..(row + 1) * units];
                let out = &mut states[k * units..(k + 1) * units];
                for j in 0..units {
                    let (reset, update, candidate) = gates(p, q, units, j);
                    out[j] = candidate + update * (h[j] - candidate);
                    if self.record {
                        let at = k * units + j;
                        tape.reset[at] = reset;
                        tape.update[at] = update;
                        tape.candidate[at] = candidate;
                        tape.hidden_candidate[at] = q[2 * units + j];
                        tape.previous[at] = h[j];
                    }
                }
            }
            previous.copy_from_slice(&states[t * rows * units..(t + 1) * rows * units]);
        }
        (states, tape)
    }
}

/// The reset, update and candidate gates of unit `j` from the projected input `p` and the
/// hidden half `q` (`x·W_i + b_i` and `h·W_h + b_h`, gates side by side).
fn gates(p: &[f32], q: &[f32], units: usize, j: usize) -> (f32, f32, f32) {
    let reset = logistic(p[j] + q[j]);
    let update = logistic(p[units + j] + q[units + j]);
    let candidate = tanh(p[2 * units + j] + reset * q[2 * units + j]);
    (reset, update, candidate)
}

/// `dst[m, n] += a[m, k] · b[k, n]`, all row-major, or with `transpose_b`,
/// `dst += a · bᵀ` for `b` stored `[n, k]`. By `gemm`, candle's own kernels, which pick the
/// CPU's vector instructions at run time: the plain loops it replaced ran at 6.6k steps/s
/// (`quadseek bench train --recurrent gru:64`), SSE2 being all the default target allows.
fn matmul_add(
    dst: &mut [f32],
    a: &[f32],
    b: &[f32],
    (m, k, n): (usize, usize, usize),
    transpose_b: bool,
) {
    assert!(dst.len() == m * n && a.len() == m * k && b.len() == k * n);
    let (b_cs, b_rs) = if transpose_b { (k, 1) } else { (1, n) };
    // SAFETY: the lengths are checked above, so every index the strides reach is in
    // bounds; `dst` does not alias `a` or `b` (a `&mut` and two `&`).
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            dst.as_mut_ptr(),
            1,
            n as isize,
            true,
            a.as_ptr(),
            1,
            k as isize,
            b.as_ptr(),
            b_cs as isize,
            b_rs as isize,
            1.0,
            1.0,
            false,
            false,
            false,
            gemm::Parallelism::None,
        );
    }
}

/// A contiguous tensor's values.
fn values(t: &Tensor) -> candle_core::Result<Vec<f32>> {
    t.flatten_all()?.to_vec1::<f32>()
}

impl CustomOp3 for GruSequence {
    fn name(&self) -> &'static str {
        "gru-sequence"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &Layout,
        s2: &CpuStorage,
        l2: &Layout,
        s3: &CpuStorage,
        l3: &Layout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        fn slice<'a>(s: &'a CpuStorage, l: &Layout) -> candle_core::Result<&'a [f32]> {
            let (start, end) = l.contiguous_offsets().ok_or_else(|| {
                candle_core::Error::Msg("gru-sequence: a strided argument".into())
            })?;
            Ok(&s.as_slice::<f32>()?[start..end])
        }
        let (states, tape) = self.forward(slice(s1, l1)?, slice(s2, l2)?, slice(s3, l3)?);
        if self.record {
            *self.tape.lock().expect("the tape's lock") = Some(tape);
        }
        let shape = Shape::from((self.steps * self.rows, self.units));
        Ok((CpuStorage::F32(states), shape))
    }

    fn bwd(
        &self,
        projected: &Tensor,
        weight_hh: &Tensor,
        _bias_hh: &Tensor,
        _states: &Tensor,
        grad_states: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>, Option<Tensor>)> {
        let (units, h3, rows) = (self.units, 3 * self.units, self.rows);
        let tape = self
            .tape
            .lock()
            .expect("the tape's lock")
            .take()
            .ok_or_else(|| {
                candle_core::Error::Msg("gru-sequence: backward without a taped forward".into())
            })?;
        let w = values(weight_hh)?;
        let grad_out = values(grad_states)?;
        let mut grad_projected = vec![0.0; self.steps * rows * h3];
        // dL/d(h·W_h + b_h) of every step and row: W_h's and b_h's gradients are products
        // of it with the previous states, taken at the end in one matrix product.
        let mut grad_hidden = vec![0.0; self.steps * rows * h3];
        // dL/dh of each row's state, carried back from the step after.
        let mut carried = vec![0.0; rows * units];
        for t in (0..self.steps).rev() {
            let span = t * rows * h3..(t + 1) * rows * h3;
            for row in 0..rows {
                let k = t * rows + row;
                let dh = &mut carried[row * units..(row + 1) * units];
                let gp = &mut grad_projected[k * h3..(k + 1) * h3];
                let gh = &mut grad_hidden[k * h3..(k + 1) * h3];
                for j in 0..units {
                    let at = k * units + j;
                    let (r, z, c) = (tape.reset[at], tape.update[at], tape.candidate[at]);
                    let d = dh[j] + grad_out[at];
                    // h′ = c + z (h − c)
                    let d_candidate = d * (1.0 - z) * (1.0 - c * c);
                    let d_update = d * (tape.previous[at] - c) * z * (1.0 - z);
                    let d_reset = d_candidate * tape.hidden_candidate[at] * r * (1.0 - r);
                    gp[j] = d_reset;
                    gp[units + j] = d_update;
                    gp[2 * units + j] = d_candidate;
                    gh[j] = d_reset;
                    gh[units + j] = d_update;
                    gh[2 * units + j] = d_candidate * r;
                    dh[j] = d * z;
                }
            }
            // Through h·W_h into the previous state, then its reset.
            matmul_add(
                &mut carried,
                &grad_hidden[span],
                &w,
                (rows, h3, units),
                true,
            );
            for (dh, &keep) in carried
                .chunks_exact_mut(units)
                .zip(&self.keep[t * rows..(t + 1) * rows])
            {
                if keep != 1.0 {
                    dh.iter_mut().for_each(|d| *d *= keep);
                }
            }
        }
        let dev = &Device::Cpu;
        let all = self.steps * rows;
        // Summed row by row: candle's sum over the first axis strides through memory (it
        // was an eighth of the update).
        let mut grad_b = vec![0.0; h3];
        for row in grad_hidden.chunks_exact(h3) {
            for (g, v) in grad_b.iter_mut().zip(row) {
                *g += v;
            }
        }
        let grad_hidden = Tensor::from_vec(grad_hidden, (all, h3), dev)?;
        let previous = Tensor::from_vec(tape.previous, (all, units), dev)?;
        let grad_w = previous.t()?.matmul(&grad_hidden)?;
        Ok((
            Some(Tensor::from_vec(grad_projected, projected.shape(), dev)?),
            Some(grad_w),
            Some(Tensor::from_vec(grad_b, (1, h3), dev)?),
        ))
    }
}

/// The weights of a [`Gru`] as plain vectors, with a hand-written step.
#[derive(Debug, Clone, PartialEq)]
pub struct GruWeights {
    inputs: usize,
    units: usize,
    weight_ih: Vec<f32>,
    weight_hh: Vec<f32>,
    bias_ih: Vec<f32>,
    bias_hh: Vec<f32>,
    /// `x·W_i + b_i` and `h·W_h + b_h`, reused between calls.
    projected: Vec<f32>,
    hidden: Vec<f32>,
}

impl GruWeights {
    pub fn units(&self) -> usize {
        self.units
    }

    /// Advances the hidden state `h` (`units` floats) by one input row `x`.
    pub fn step(&mut self, x: &[f32], h: &mut [f32]) {
        debug_assert_eq!(x.len(), self.inputs);
        affine(x, &self.weight_ih, &self.bias_ih, &mut self.projected);
        affine(h, &self.weight_hh, &self.bias_hh, &mut self.hidden);
        for (j, hj) in h.iter_mut().enumerate() {
            let (_, update, candidate) = gates(&self.projected, &self.hidden, self.units, j);
            *hj = candidate + update * (*hj - candidate);
        }
    }
}

/// `out = x · w + bias`, `w` row-major `[x.len(), out.len()]`.
fn affine(x: &[f32], w: &[f32], bias: &[f32], out: &mut [f32]) {
    out.copy_from_slice(bias);
    for (xi, row) in x.iter().zip(w.chunks_exact(out.len())) {
        for (o, wij) in out.iter_mut().zip(row) {
            *o += xi * wij;
        }
    }
}

fn logistic(x: f32) -> f32 {
    1.0 / (1.0 + (-x).exp())
}

/// tanh through one `exp` (2σ(2x) − 1): libm's `tanhf` was a fifth of a recurrent PPO
/// update (perf); this is within 1e-6 of it.
fn tanh(x: f32) -> f32 {
    2.0 * logistic(2.0 * x) - 1.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_nn::rnn::{GRUConfig, RNN};

    fn inputs(rows: usize, width: usize) -> Vec<f32> {
        (0..rows * width)
            .map(|i| ((i * 7 % 13) as f32 - 6.0) / 4.0)
            .collect()
    }

    /// Three sequences of four steps from non-zero states; the second restarts at step 2.
    fn sequences() -> (Vec<f32>, Vec<f32>) {
        let initial: Vec<f32> = (0..3 * 6).map(|i| (i as f32 * 0.9).sin() * 0.5).collect();
        let mut keep = vec![1.0; 4 * 3];
        keep[2 * 3 + 1] = 0.0;
        (initial, keep)
    }

    #[test]
    fn the_sequence_is_pytorchs_gru_as_candle_nn_has_it() {
        let mut rng = quadseek_sim::rng_from_seed(11);
        let gru = Gru::init(5, 6, &mut rng).unwrap();
        // candle-nn's GRU stores PyTorch's layout: `[3H, in]` weights and `[3H]` biases.
        let t = |v: &Var| v.as_tensor().clone();
        let tensors = HashMap::from([
            ("weight_ih_l0".to_owned(), t(&gru.weight_ih).t().unwrap()),
            ("weight_hh_l0".to_owned(), t(&gru.weight_hh).t().unwrap()),
            ("bias_ih_l0".to_owned(), t(&gru.bias_ih).squeeze(0).unwrap()),
            ("bias_hh_l0".to_owned(), t(&gru.bias_hh).squeeze(0).unwrap()),
        ]);
        let vb = candle_nn::VarBuilder::from_tensors(tensors, DType::F32, &Device::Cpu);
        let reference = candle_nn::rnn::gru(5, 6, GRUConfig::default(), vb).unwrap();

        let (initial, keep) = sequences();
        let x = Tensor::from_vec(inputs(4 * 3, 5), (12, 5), &Device::Cpu).unwrap();
        let ours = gru
            .unroll(&gru.project_inputs(&x).unwrap(), &initial, &keep, true)
            .unwrap();
        let mut h = Tensor::from_vec(initial, (3, 6), &Device::Cpu).unwrap();
        for step in 0..4 {
            let mask: Vec<f32> = keep[step * 3..step * 3 + 3]
                .iter()
                .flat_map(|&k| [k; 6])
                .collect();
            h = (h * Tensor::from_vec(mask, (3, 6), &Device::Cpu).unwrap()).unwrap();
            let state = candle_nn::rnn::GRUState { h };
            h = reference
                .step(&x.narrow(0, step * 3, 3).unwrap(), &state)
                .unwrap()
                .h;
            let diff = (ours.narrow(0, step * 3, 3).unwrap() - &h)
                .unwrap()
                .abs()
                .unwrap();
            let max = diff.flatten_all().unwrap().max(0).unwrap();
            assert!(max.to_scalar::<f32>().unwrap() < 1e-6, "step {step}");
        }
    }

    #[test]
    fn tanh_through_the_logistic_is_libms() {
        for i in -2000..=2000 {
            let x = i as f32 / 100.0;
            assert!((tanh(x) - x.tanh()).abs() < 1e-6, "tanh({x})");
        }
    }

    #[test]
    fn the_hand_written_step_equals_candle() {
        let mut rng = quadseek_sim::rng_from_seed(3);
        let gru = Gru::init(12, 16, &mut rng).unwrap();
        let x = inputs(3, 12);
        let xt = Tensor::from_vec(x.clone(), (3, 12), &Device::Cpu).unwrap();
        let mut plain = gru.weights().unwrap();
        let mut h = vec![0.0f32; 3 * 16];
        let mut rows = vec![vec![0.0f32; 16]; 3];
        // Several steps, so the recurrence itself is compared, not only the first step.
        for _ in 0..5 {
            let projected = gru.project_inputs(&xt).unwrap();
            h = values(&gru.unroll(&projected, &h, &[1.0; 3], false).unwrap()).unwrap();
            for (row, state) in x.chunks_exact(12).zip(rows.iter_mut()) {
                plain.step(row, state);
            }
        }
        for (want, got) in h.chunks_exact(16).zip(&rows) {
            for (w, g) in want.iter().zip(got) {
                assert!((w - g).abs() < 1e-5, "{g} vs {w}");
            }
        }
    }

    /// Backpropagation through time, restarts included, against central differences of a
    /// loss that weighs every state of the unrolled sequences.
    #[test]
    fn the_gradient_through_time_matches_finite_differences() {
        let mut rng = quadseek_sim::rng_from_seed(12);
        let gru = Gru::init(5, 6, &mut rng).unwrap();
        let (initial, keep) = sequences();
        let x = Tensor::from_vec(inputs(12, 5), (12, 5), &Device::Cpu).unwrap();
        let weights: Vec<f32> = (0..12 * 6).map(|i| (i as f32 * 1.3).cos()).collect();
        let weights = Tensor::from_vec(weights, (12, 6), &Device::Cpu).unwrap();
        let loss = |gru: &Gru| {
            let states = gru
                .unroll(&gru.project_inputs(&x).unwrap(), &initial, &keep, true)
                .unwrap();
            (states * &weights).unwrap().sum_all().unwrap()
        };
        let grads = loss(&gru).backward().unwrap();
        let mut checked = 0;
        for var in gru.vars() {
            let grad = values(grads.get(&var).unwrap()).unwrap();
            let base = values(var.as_tensor()).unwrap();
            for k in (0..base.len()).step_by(7) {
                let at = |delta: f32| {
                    let mut w = base.clone();
                    w[k] += delta;
                    var.set(&Tensor::from_vec(w, var.shape(), &Device::Cpu).unwrap())
                        .unwrap();
                    f64::from(loss(&gru).to_scalar::<f32>().unwrap())
                };
                let eps = 1e-2;
                let numeric = (at(eps) - at(-eps)) / (2.0 * f64::from(eps));
                var.set(&Tensor::from_vec(base.clone(), var.shape(), &Device::Cpu).unwrap())
                    .unwrap();
                let analytic = f64::from(grad[k]);
                assert!(
                    (numeric - analytic).abs() <= 2e-3 + 0.02 * analytic.abs(),
                    "d loss / d w[{k}]: finite differences {numeric}, backward {analytic}"
                );
                checked += 1;
            }
        }
        assert_eq!(checked, 35, "derivatives checked");
    }
}
