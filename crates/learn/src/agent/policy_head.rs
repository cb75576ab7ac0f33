//! What the actor's outputs are a distribution over: a softmax over the action set
//! (discrete actions) or a diagonal Gaussian of set-points ([`super::gaussian`], continuous
//! ones). A2C and PPO sample, score and save their actor through it, the same for both.

use std::collections::HashMap;

use candle_core::{D, DType, Device, Tensor, Var};
use candle_nn::ops::log_softmax;

use super::gaussian;
use super::policy::{OutputKind, sample_log_probs};
use super::rollout::Rollout;
use super::tensors::{check_shape, named};
use quadseek_sim::{Actions, SimRng};

/// The name of a Gaussian head's log-std tensor under the actor's `prefix`.
pub fn log_std_name(prefix: &str) -> String {
    format!("{prefix}.log_std")
}

#[derive(Debug)]
pub enum PolicyHead {
    /// The outputs are logits of the action set.
    Categorical,
    /// The outputs are the means of `[1, dims]` set-points around them.
    Gaussian { log_std: Var },
}

impl PolicyHead {
    /// The head of `actions` over `width` outputs; a Gaussian's log-std starts at 0.
    pub fn new(actions: Actions, width: usize) -> candle_core::Result<PolicyHead> {
        Ok(match actions {
            Actions::Discrete => PolicyHead::Categorical,
            Actions::Continuous => PolicyHead::Gaussian {
                log_std: Var::zeros((1, width), DType::F32, &Device::Cpu)?,
            },
        })
    }

    pub fn kind(&self) -> OutputKind {
        match self {
            PolicyHead::Categorical => OutputKind::Logits,
            PolicyHead::Gaussian { .. } => OutputKind::Gaussian,
        }
    }

    /// The head's own trainable variables (none for a softmax).
    pub fn vars(&self) -> Vec<Var> {
        match self {
            PolicyHead::Categorical => Vec::new(),
            PolicyHead::Gaussian { log_std } => vec![log_std.clone()],
        }
    }

    /// A Gaussian's log-std, `[1, dims]`.
    pub fn log_std(&self) -> Option<&Var> {
        match self {
            PolicyHead::Categorical => None,
            PolicyHead::Gaussian { log_std } => Some(log_std),
        }
    }

    /// Draws step `t`'s action of every env from the actor's `outputs` (`[envs, width]`)
    /// into `rollout`, with its log-probability.
    pub fn sample(
        &self,
        outputs: &Tensor,
        rollout: &mut Rollout,
        t: usize,
        rng: &mut SimRng,
    ) -> candle_core::Result<()> {
        let envs = rollout.envs;
        let log_probs = &mut rollout.log_probs[t * envs..(t + 1) * envs];
        match self {
            PolicyHead::Categorical => {
                let rows = log_softmax(outputs, D::Minus1)?.to_vec2::<f32>()?;
                let actions = &mut rollout.actions[t * envs..(t + 1) * envs];
                for ((row, action), log_prob) in rows.iter().zip(actions).zip(log_probs) {
                    *action = sample_log_probs(row, rng);
                    *log_prob = row[*action as usize];
                }
            }
            PolicyHead::Gaussian { log_std } => {
                let dims = rollout.action_dims;
                let log_std = log_std.as_tensor().flatten_all()?.to_vec1::<f32>()?;
                let means = outputs.flatten_all()?.to_vec1::<f32>()?;
                let set_points = &mut rollout.set_points[t * envs * dims..(t + 1) * envs * dims];
                for ((mean, action), log_prob) in means
                    .chunks_exact(dims)
                    .zip(set_points.chunks_exact_mut(dims))
                    .zip(log_probs)
                {
                    *log_prob = gaussian::sample(mean, &log_std, rng, action);
                }
            }
        }
        Ok(())
    }

    /// log π(a|s) of `actions` (`[rows, 1]` indices or `[rows, dims]` set-points) under
    /// the actor's `outputs`, and the mean entropy of π(·|s).
    pub fn evaluate(
        &self,
        outputs: &Tensor,
        actions: &Tensor,
    ) -> candle_core::Result<(Tensor, Tensor)> {
        match self {
            PolicyHead::Categorical => {
                let log_probs_all = log_softmax(outputs, D::Minus1)?;
                let log_probs = log_probs_all.gather(actions, 1)?.squeeze(1)?;
                let entropy = (log_probs_all.exp()? * &log_probs_all)?
                    .sum(1)?
                    .neg()?
                    .mean_all()?;
                Ok((log_probs, entropy))
            }
            PolicyHead::Gaussian { log_std } => Ok((
                gaussian::log_probs(outputs, log_std.as_tensor(), actions)?,
                gaussian::entropy(log_std.as_tensor())?,
            )),
        }
    }

    /// The head's tensors under the actor's `prefix` (`actor.log_std`).
    pub fn named_tensors(&self, prefix: &str) -> Vec<(String, Tensor)> {
        let log_std = self.log_std();
        let named = log_std.map(|v| (log_std_name(prefix), v.as_tensor().clone()));
        named.into_iter().collect()
    }

    /// Restores what [`PolicyHead::named_tensors`] wrote, checking the shape.
    pub fn load_named(
        &self,
        prefix: &str,
        tensors: &HashMap<String, Tensor>,
    ) -> crate::error::Result<()> {
        if let PolicyHead::Gaussian { log_std } = self {
            let name = log_std_name(prefix);
            let t = named(tensors, &name)?;
            check_shape(&name, t, log_std.dims())?;
            log_std.set(t)?;
        }
        Ok(())
    }
}
