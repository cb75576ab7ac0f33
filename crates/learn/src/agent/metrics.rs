//! Episode statistics over a sliding window and the rows of `metrics.csv`.

use std::collections::VecDeque;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::csvlog::{CsvLog, CsvRow, read_rows};
use quadseek_sim::Outcome;

/// One finished episode.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeRecord {
    pub ret: f32,
    pub discounted_return: f32,
    pub success: bool,
    pub steps: u32,
}

/// The last `capacity` episodes.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct EpisodeWindow {
    capacity: usize,
    recent: VecDeque<EpisodeRecord>,
}

impl EpisodeWindow {
    pub fn new(capacity: usize) -> EpisodeWindow {
        EpisodeWindow {
            capacity,
            recent: VecDeque::with_capacity(capacity),
        }
    }

    pub fn push(&mut self, record: EpisodeRecord) {
        if self.recent.len() == self.capacity {
            self.recent.pop_front();
        }
        self.recent.push_back(record);
    }

    fn mean(&self, f: impl Fn(&EpisodeRecord) -> f32) -> f32 {
        if self.recent.is_empty() {
            return 0.0;
        }
        self.recent.iter().map(f).sum::<f32>() / self.recent.len() as f32
    }

    pub fn mean_return(&self) -> f32 {
        self.mean(|e| e.ret)
    }

    pub fn mean_discounted_return(&self) -> f32 {
        self.mean(|e| e.discounted_return)
    }

    /// Successes ÷ episodes over the window (the thesis's success factor).
    pub fn success_factor(&self) -> f32 {
        self.mean(|e| f32::from(u8::from(e.success)))
    }
}

/// Per-environment accumulators of the episode in progress.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct EpisodeTracker {
    discounted: Vec<f32>,
    discount: Vec<f32>,
}

impl EpisodeTracker {
    pub fn new(envs: usize) -> EpisodeTracker {
        EpisodeTracker {
            discounted: vec![0.0; envs],
            discount: vec![1.0; envs],
        }
    }

    /// Adds env `i`'s reward; returns the finished episode's record when `outcome` ends it.
    pub fn record(
        &mut self,
        i: usize,
        reward: f32,
        gamma: f32,
        outcome: Outcome,
        ret: f32,
        steps: u32,
    ) -> Option<EpisodeRecord> {
        self.discounted[i] += self.discount[i] * reward;
        self.discount[i] *= gamma;
        if !outcome.done() {
            return None;
        }
        let record = EpisodeRecord {
            ret,
            discounted_return: self.discounted[i],
            success: outcome == Outcome::ReachedTarget,
            steps,
        };
        self.discounted[i] = 0.0;
        self.discount[i] = 1.0;
        Some(record)
    }
}

/// One row of `metrics.csv`, written after every update.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MetricsRow {
    pub update: u64,
    pub env_steps: u64,
    pub episodes: u64,
    pub mean_return: f32,
    pub mean_discounted_return: f32,
    pub success_factor: f32,
    pub policy_loss: f32,
    pub value_loss: f32,
    pub entropy: f32,
    pub steps_per_s: f32,
    pub elapsed_s: f32,
}

impl CsvRow for MetricsRow {
    fn key(&self) -> u64 {
        self.update
    }
}

/// Reads a `metrics.csv`.
pub fn read_metrics(path: &Path) -> crate::error::Result<Vec<MetricsRow>> {
    read_rows(path)
}

/// `metrics.csv` of a training run, one row per update.
pub type MetricsWriter = CsvLog<MetricsRow>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn window_averages_the_last_episodes() {
        let mut w = EpisodeWindow::new(2);
        for (ret, success) in [(1.0, false), (3.0, true), (5.0, true)] {
            w.push(EpisodeRecord {
                ret,
                discounted_return: ret / 2.0,
                success,
                steps: 1,
            });
        }
        assert_eq!(w.mean_return(), 4.0);
        assert_eq!(w.success_factor(), 1.0);
        assert_eq!(w.mean_discounted_return(), 2.0);
    }

    #[test]
    fn tracker_discounts_and_resets() {
        let mut t = EpisodeTracker::new(1);
        assert!(t.record(0, 1.0, 0.5, Outcome::Running, 1.0, 1).is_none());
        let r = t
            .record(0, 2.0, 0.5, Outcome::ReachedTarget, 3.0, 2)
            .unwrap();
        assert_eq!(r.discounted_return, 2.0);
        assert!(r.success);
        let r = t.record(0, 4.0, 0.5, Outcome::Collided, 4.0, 1).unwrap();
        assert_eq!(r.discounted_return, 4.0);
        assert!(!r.success);
    }

    #[test]
    fn rows_round_trip_through_csv() {
        let row = MetricsRow {
            update: 3,
            env_steps: 100,
            success_factor: 0.5,
            ..MetricsRow::default()
        };
        let dir = std::env::temp_dir().join(format!("quadseek-metrics-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("metrics.csv");
        let mut log = MetricsWriter::open(&path, None).unwrap();
        log.write(&row).unwrap();
        assert_eq!(read_metrics(&path).unwrap(), vec![row]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
