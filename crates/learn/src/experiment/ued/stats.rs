//! Intervals across seeds. The Wilson interval of `eval::stats` is for success counts of
//! one evaluation; across a handful of seeds' success factors the Student-t interval of
//! their mean is the one to report, and Welch's for the difference of two methods' means.

use statrs::distribution::{ContinuousCDF, StudentsT};

/// The two-sided 95 % quantile of Student's t with `df` (> 0) degrees of freedom.
fn t95(df: f64) -> f64 {
    StudentsT::new(0.0, 1.0, df).map_or(f64::NAN, |t| t.inverse_cdf(0.975))
}

/// The sample variance of `values` divided by their count: the squared standard error of
/// their mean (two values or more).
fn squared_error(values: &[f64], mean: f64) -> f64 {
    let n = values.len() as f64;
    values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0) / n
}

/// The mean of `values` (0 for none).
pub(super) fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len().max(1) as f64
}

/// Mean and the half-width of its 95 % interval across seeds (none for one seed).
pub fn mean_interval(values: &[f64]) -> (f64, Option<f64>) {
    let mean = mean(values);
    if values.len() < 2 {
        return (mean, None);
    }
    let df = (values.len() - 1) as f64;
    (mean, Some(t95(df) * squared_error(values, mean).sqrt()))
}

/// The difference of the means of `a` and `b` and the half-width of Welch's 95 % interval
/// of it (unequal variances, Welch–Satterthwaite degrees of freedom); none unless each has
/// two values or more.
pub fn welch_difference(a: &[f64], b: &[f64]) -> (f64, Option<f64>) {
    let (mean_a, mean_b) = (mean(a), mean(b));
    let difference = mean_a - mean_b;
    if a.len() < 2 || b.len() < 2 {
        return (difference, None);
    }
    let (va, vb) = (squared_error(a, mean_a), squared_error(b, mean_b));
    if va + vb == 0.0 {
        return (difference, Some(0.0));
    }
    let df =
        (va + vb).powi(2) / (va.powi(2) / (a.len() - 1) as f64 + vb.powi(2) / (b.len() - 1) as f64);
    (difference, Some(t95(df) * (va + vb).sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intervals_across_seeds_use_student_t() {
        assert_eq!(mean_interval(&[0.5]), (0.5, None));
        let (mean, half) = mean_interval(&[0.6, 0.7, 0.8]);
        assert!((mean - 0.7).abs() < 1e-12);
        // sd 0.1, n 3: t(2) = 4.302653 × 0.1 / √3.
        assert!((half.unwrap() - 0.248_414).abs() < 1e-6);
        // Twelve seeds: t(11) = 2.200985, not the normal 1.96.
        let twelve: Vec<f64> = (0..12).map(|i| f64::from(i % 2)).collect();
        let sd = (12.0 * 0.25 / 11.0_f64).sqrt();
        let half = mean_interval(&twelve).1.unwrap();
        assert!((half - 2.200_985 * sd / 12.0_f64.sqrt()).abs() < 1e-6);
    }

    #[test]
    fn welch_takes_the_difference_with_its_degrees_of_freedom() {
        // Equal variances 1 and sizes 3: df 4, t(4) = 2.776445, standard error √(2/3).
        let (difference, half) = welch_difference(&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0]);
        assert!((difference + 3.0).abs() < 1e-12);
        assert!((half.unwrap() - 2.776_445 * (2.0_f64 / 3.0).sqrt()).abs() < 1e-6);
        // Unequal variances (0.01/3 and 1/3): wider than the pooled interval with its
        // n - 2 = 6 degrees of freedom, t(6) = 2.446912.
        let (_, unequal) = welch_difference(&[0.0, 0.1, 0.0, 0.1], &[0.0, 1.0, 0.0, 1.0]);
        let pooled = 2.446_912 * ((0.01 + 1.0) / 6.0 * 0.5_f64).sqrt();
        assert!(
            unequal.unwrap() > pooled + 0.1,
            "{unequal:?} against {pooled}"
        );
        assert_eq!(welch_difference(&[0.5, 0.5], &[0.5]), (0.0, None));
        assert_eq!(welch_difference(&[0.5, 0.5], &[0.2, 0.2]).1, Some(0.0));
    }
}
