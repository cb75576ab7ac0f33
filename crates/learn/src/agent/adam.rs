//! Adam on candle tensors, with its moments exposed so checkpoints can store them
//! (candle-nn's `AdamW` keeps its state private, so a resumed run could not continue it).

use crate::error::LearnError;
use candle_core::backprop::GradStore;
use candle_core::{Tensor, Var};

#[derive(Debug)]
pub struct Adam {
    vars: Vec<Var>,
    /// First and second moment of each variable.
    moments: Vec<(Var, Var)>,
    pub lr: f64,
    beta1: f64,
    beta2: f64,
    eps: f64,
    /// Updates taken, for bias correction.
    steps: u64,
}

impl Adam {
    pub fn new(vars: Vec<Var>, lr: f64) -> candle_core::Result<Adam> {
        let moments = vars
            .iter()
            .map(|v| {
                let zeros = || Var::zeros(v.shape(), v.dtype(), v.device());
                Ok((zeros()?, zeros()?))
            })
            .collect::<candle_core::Result<_>>()?;
        Ok(Adam {
            vars,
            moments,
            lr,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            steps: 0,
        })
    }

    /// The variables it steps, in their order.
    pub fn vars(&self) -> &[Var] {
        &self.vars
    }

    /// Changes the step size (learning-rate schedules).
    pub fn set_learning_rate(&mut self, lr: f64) {
        self.lr = lr;
    }

    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Global L2 norm of the gradients of this optimiser's variables.
    pub fn grad_norm(&self, grads: &GradStore) -> candle_core::Result<f32> {
        let mut total = 0.0f32;
        for v in &self.vars {
            if let Some(g) = grads.get(v) {
                total += g.sqr()?.sum_all()?.to_scalar::<f32>()?;
            }
        }
        Ok(total.sqrt())
    }

    /// One step on `grads`, scaled by `grad_scale` (gradient clipping).
    pub fn step(&mut self, grads: &GradStore, grad_scale: f64) -> candle_core::Result<()> {
        self.steps += 1;
        let t = self.steps as i32;
        let correction1 = 1.0 - self.beta1.powi(t);
        let correction2 = 1.0 - self.beta2.powi(t);
        let step_size = self.lr * correction2.sqrt() / correction1;
        for (var, (m, v)) in self.vars.iter().zip(&self.moments) {
            let Some(g) = grads.get(var) else { continue };
            let g = if grad_scale == 1.0 {
                g.clone()
            } else {
                g.affine(grad_scale, 0.0)?
            };
            let next_m = ((m.as_tensor() * self.beta1)? + (&g * (1.0 - self.beta1))?)?;
            let next_v = ((v.as_tensor() * self.beta2)? + (g.sqr()? * (1.0 - self.beta2))?)?;
            let denom = (next_v.sqrt()? + self.eps * correction2.sqrt())?;
            let update = (next_m.div(&denom)? * step_size)?;
            var.set(&(var.as_tensor() - update)?)?;
            m.set(&next_m)?;
            v.set(&next_v)?;
        }
        Ok(())
    }

    /// Named moment tensors and the step count, for a checkpoint.
    pub fn state(&self, prefix: &str) -> candle_core::Result<Vec<(String, Tensor)>> {
        let mut out = Vec::with_capacity(2 * self.moments.len() + 1);
        for (i, (m, v)) in self.moments.iter().enumerate() {
            out.push((format!("{prefix}.m.{i}"), m.as_tensor().clone()));
            out.push((format!("{prefix}.v.{i}"), v.as_tensor().clone()));
        }
        // u64 step counts are exact in f64 far beyond any run's length.
        out.push((
            format!("{prefix}.steps"),
            Tensor::new(&[self.steps as f64], &candle_core::Device::Cpu)?,
        ));
        Ok(out)
    }

    /// Restores what [`Adam::state`] saved.
    pub fn load_state(
        &mut self,
        prefix: &str,
        tensors: &std::collections::HashMap<String, Tensor>,
    ) -> crate::error::Result<()> {
        let get = |name: String| {
            tensors.get(&name).ok_or_else(|| {
                LearnError::Checkpoint(format!("optimiser tensor `{name}` is missing"))
            })
        };
        for (i, (m, v)) in self.moments.iter().enumerate() {
            for (kind, var) in [("m", m), ("v", v)] {
                let t = get(format!("{prefix}.{kind}.{i}"))?;
                if t.dims() != var.dims() {
                    return Err(LearnError::Checkpoint(format!(
                        "optimiser tensor `{prefix}.{kind}.{i}` has the wrong shape"
                    )));
                }
                var.set(t)?;
            }
        }
        let steps = get(format!("{prefix}.steps"))?.to_vec1::<f64>()?;
        self.steps = steps.first().copied().unwrap_or(0.0) as u64;
        Ok(())
    }
}
