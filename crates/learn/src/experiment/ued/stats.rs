//! Intervals across seeds. The Wilson interval of `eval::stats` is for success counts of
//! one evaluation; across a handful of seeds' success factors the Student-t interval of
//! their mean is the one to report.

/// Two-sided 95 % Student-t quantiles for 1–10 degrees of freedom.
const T95: [f64; 10] = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
];

/// Mean and the half-width of its 95 % interval across seeds (none for one seed; beyond 11
/// seeds the normal quantile 1.96 stands in for Student's).
pub fn mean_interval(values: &[f64]) -> (f64, Option<f64>) {
    let n = values.len();
    let mean = values.iter().sum::<f64>() / n.max(1) as f64;
    if n < 2 {
        return (mean, None);
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    let t = T95.get(n - 2).copied().unwrap_or(1.96);
    (mean, Some(t * (var / n as f64).sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intervals_across_seeds_use_student_t() {
        assert_eq!(mean_interval(&[0.5]), (0.5, None));
        let (mean, half) = mean_interval(&[0.6, 0.7, 0.8]);
        assert!((mean - 0.7).abs() < 1e-12);
        // sd 0.1, n 3: 4.303 × 0.1 / √3.
        assert!((half.unwrap() - 0.248_434).abs() < 1e-5);
    }
}
