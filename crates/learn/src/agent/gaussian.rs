//! The diagonal Gaussian of continuous actions (`--actions continuous`), as CleanRL's
//! `ppo_continuous_action` has it: the actor's outputs are the means, one log standard
//! deviation per dimension is a parameter of its own (state-independent, starting at 0),
//! and an action is drawn unclipped (the env clips it to [−1, 1]).
//!
//! The same density twice: on candle tensors for the losses, and on plain numbers for
//! acting, whose draws come from the run's seeded stream.

use candle_core::{D, Tensor};
use quadseek_sim::{SimRng, standard_normal};

/// ½·ln(2π), the normaliser of a unit normal's log-density.
const HALF_LN_TWO_PI: f32 = 0.918_938_5;

/// Draws `out` ~ N(`means`, exp(`log_std`)²) per dimension; returns its log-density.
pub fn sample(means: &[f32], log_std: &[f32], rng: &mut SimRng, out: &mut [f32]) -> f32 {
    let mut log_prob = 0.0;
    for ((o, &mean), &log_std) in out.iter_mut().zip(means).zip(log_std) {
        let z = standard_normal(rng);
        *o = mean + log_std.exp() * z;
        log_prob -= 0.5 * z * z + log_std + HALF_LN_TWO_PI;
    }
    log_prob
}

/// log N(`actions` | `means`, exp(`log_std`)²), summed over the dimensions: `[rows]` of
/// `[rows, dims]` means and actions and a `[1, dims]` log-std.
pub fn log_probs(
    means: &Tensor,
    log_std: &Tensor,
    actions: &Tensor,
) -> candle_core::Result<Tensor> {
    let log_std = log_std.broadcast_as(means.shape())?;
    let z = ((actions - means)? / log_std.exp()?)?;
    let per_dim = ((z.sqr()? * -0.5)? - log_std)?;
    per_dim.sum(D::Minus1)? - f64::from(HALF_LN_TWO_PI) * means.dim(1)? as f64
}

/// The entropy of the Gaussian, Σ (½ + ½·ln 2π + log σ): the same for every state.
pub fn entropy(log_std: &Tensor) -> candle_core::Result<Tensor> {
    let per_dim = f64::from(0.5 + HALF_LN_TWO_PI);
    log_std.sum_all()? + per_dim * log_std.elem_count() as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use candle_core::Device;

    #[test]
    fn the_tensor_density_is_the_sampled_one() {
        let (means, log_std) = ([0.3, -1.0, 0.0], [-0.5, 0.0, 0.7]);
        let mut rng = quadseek_sim::rng_from_seed(4);
        let mut action = [0.0; 3];
        let log_prob = sample(&means, &log_std, &mut rng, &mut action);
        let dev = &Device::Cpu;
        let t = |v: &[f32]| Tensor::from_slice(v, (1, 3), dev).unwrap();
        let from_tensors = log_probs(&t(&means), &t(&log_std), &t(&action))
            .unwrap()
            .to_vec1::<f32>()
            .unwrap()[0];
        assert!(
            (log_prob - from_tensors).abs() < 1e-5,
            "{log_prob} vs {from_tensors}"
        );
    }

    #[test]
    fn draws_have_the_asked_mean_and_spread() {
        let mut rng = quadseek_sim::rng_from_seed(9);
        let (n, mut sum, mut sum_sq) = (20_000, 0.0f64, 0.0f64);
        let mut x = [0.0];
        for _ in 0..n {
            sample(&[0.5], &[(0.2f32).ln()], &mut rng, &mut x);
            sum += f64::from(x[0]);
            sum_sq += f64::from(x[0]) * f64::from(x[0]);
        }
        let mean = sum / f64::from(n);
        let std = (sum_sq / f64::from(n) - mean * mean).sqrt();
        assert!((mean - 0.5).abs() < 0.01, "mean {mean}");
        assert!((std - 0.2).abs() < 0.01, "std {std}");
    }

    #[test]
    fn the_entropy_of_a_unit_normal() {
        let log_std = Tensor::zeros((1, 2), candle_core::DType::F32, &Device::Cpu).unwrap();
        let h = entropy(&log_std).unwrap().to_scalar::<f32>().unwrap();
        assert!((h - 2.0 * 1.418_938_5).abs() < 1e-5, "{h}");
    }
}
