//! Counting outcomes and the Wilson score interval.
//!
//! The Wilson interval rather than the normal approximation: success factors near 0 or 1
//! on 50 episodes are common, and there the normal interval leaves [0, 1] or collapses to a
//! point.

use serde::{Deserialize, Serialize};

use quadseek_sim::Outcome;

/// The standard normal quantile of a two-sided 95 % interval.
pub const Z95: f64 = 1.959_963_984_540_054;

/// The 95 % Wilson score interval of `successes` out of `trials` (`[0, 1]` for no trials).
pub fn wilson_interval(successes: u32, trials: u32) -> [f64; 2] {
    if trials == 0 {
        return [0.0, 1.0];
    }
    let n = f64::from(trials);
    let p = f64::from(successes) / n;
    let z2 = Z95 * Z95;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = Z95 / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    [(centre - half).max(0.0), (centre + half).min(1.0)]
}

/// How one evaluation episode ended.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSummary {
    pub outcome: Outcome,
    pub steps: u32,
    pub episode_return: f32,
    /// Discounted by the evaluation's γ (curricula compare agents by it).
    pub discounted_return: f32,
}

/// Outcomes of a batch of evaluation episodes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Tally {
    pub episodes: u32,
    pub successes: u32,
    pub collisions: u32,
    pub timeouts: u32,
    /// Steps of all episodes, and of the successful ones only.
    pub steps: u64,
    pub success_steps: u64,
}

impl Tally {
    pub fn add(&mut self, episode: &EpisodeSummary) {
        self.episodes += 1;
        self.steps += u64::from(episode.steps);
        match episode.outcome {
            Outcome::ReachedTarget => {
                self.successes += 1;
                self.success_steps += u64::from(episode.steps);
            }
            Outcome::Collided => self.collisions += 1,
            Outcome::TimedOut | Outcome::Running => self.timeouts += 1,
        }
    }

    /// Successes ÷ episodes (0 for no episodes).
    pub fn success_factor(&self) -> f64 {
        ratio(self.successes, self.episodes)
    }

    pub fn ci95(&self) -> [f64; 2] {
        wilson_interval(self.successes, self.episodes)
    }

    pub fn collision_rate(&self) -> f64 {
        ratio(self.collisions, self.episodes)
    }

    pub fn timeout_rate(&self) -> f64 {
        ratio(self.timeouts, self.episodes)
    }

    pub fn mean_steps(&self) -> Option<f64> {
        (self.episodes > 0).then(|| self.steps as f64 / f64::from(self.episodes))
    }

    pub fn mean_steps_to_success(&self) -> Option<f64> {
        (self.successes > 0).then(|| self.success_steps as f64 / f64::from(self.successes))
    }
}

impl<'a> FromIterator<&'a EpisodeSummary> for Tally {
    fn from_iter<I: IntoIterator<Item = &'a EpisodeSummary>>(episodes: I) -> Tally {
        let mut tally = Tally::default();
        for e in episodes {
            tally.add(e);
        }
        tally
    }
}

fn ratio(k: u32, n: u32) -> f64 {
    if n == 0 {
        0.0
    } else {
        f64::from(k) / f64::from(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_matches_hand_computed_cases() {
        // 41 of 50: p = 0.82, z² = 3.8415; centre = (0.82 + 0.038415) / 1.076829 = 0.797173,
        // half = 1.959964 / 1.076829 × sqrt(0.002952 + 0.000384) = 0.105127.
        let [lo, hi] = wilson_interval(41, 50);
        assert!((lo - 0.692_05).abs() < 1e-4, "{lo}");
        assert!((hi - 0.902_30).abs() < 1e-4, "{hi}");
        // 0 of 10: [0, z²/(n + z²)] = [0, 0.277533].
        let [lo, hi] = wilson_interval(0, 10);
        assert_eq!(lo, 0.0);
        assert!((hi - 0.277_53).abs() < 1e-4, "{hi}");
        // 10 of 10 mirrors it.
        let [lo, hi] = wilson_interval(10, 10);
        assert!((lo - 0.722_47).abs() < 1e-4, "{lo}");
        assert!((hi - 1.0).abs() < 1e-12, "{hi}");
        assert_eq!(wilson_interval(0, 0), [0.0, 1.0]);
    }

    #[test]
    fn tally_counts_rates_and_steps() {
        let e = |outcome, steps| EpisodeSummary {
            outcome,
            steps,
            episode_return: 0.0,
            discounted_return: 0.0,
        };
        let episodes = [
            e(Outcome::ReachedTarget, 100),
            e(Outcome::ReachedTarget, 50),
            e(Outcome::Collided, 10),
            e(Outcome::TimedOut, 400),
        ];
        let t: Tally = episodes.iter().collect();
        assert_eq!(
            (t.episodes, t.successes, t.collisions, t.timeouts),
            (4, 2, 1, 1)
        );
        assert_eq!(t.success_factor(), 0.5);
        assert_eq!(t.collision_rate(), 0.25);
        assert_eq!(t.timeout_rate(), 0.25);
        assert_eq!(t.mean_steps_to_success(), Some(75.0));
        assert_eq!(t.mean_steps(), Some(140.0));
        assert_eq!(Tally::default().mean_steps_to_success(), None);
    }
}
