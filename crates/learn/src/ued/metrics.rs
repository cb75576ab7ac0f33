//! The rows of a UED run's `metrics.csv`, one per outer iteration.

use std::path::Path;

use crate::error::Result;
use serde::{Deserialize, Serialize};

use super::{BudgetCounts, StepKind};
use crate::csvlog::{CsvRow, read_rows};

/// One row of a UED run's `metrics.csv`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct UedRow {
    pub iteration: u64,
    /// All agents' env steps, evaluation and antagonist pre-training included.
    pub env_steps: u64,
    pub protagonist_env_steps: u64,
    pub protagonist_episodes: u64,
    pub step: StepKind,
    pub levels: usize,
    /// Means over the iteration's levels.
    pub width: f32,
    pub height: f32,
    pub obstacles: f32,
    pub density: f32,
    /// Means over the iteration's levels of the conditions they are flown in (a design's,
    /// or the run's own): the mean wind's size (m/s), the gust σ (m/s), the lidar's noise
    /// scale, the observation latency (steps) and the share of obstacles set moving.
    #[serde(default)]
    pub wind: f32,
    #[serde(default)]
    pub turbulence: f32,
    #[serde(default)]
    pub lidar_noise: f32,
    #[serde(default)]
    pub latency: f32,
    #[serde(default)]
    pub obstacle_motion: f32,
    /// Mean regret estimate (0 without an antagonist).
    pub regret: f32,
    /// Success factors over the iteration's finished episodes (NaN: none finished).
    pub protagonist_sf: f32,
    pub antagonist_sf: f32,
    pub buffer_size: usize,
    pub buffer_mean_score: f32,
    pub elapsed_s: f32,
}

impl UedRow {
    /// The env steps spent at this row of a budget that counts `counts`.
    pub fn budget_steps(&self, counts: BudgetCounts) -> u64 {
        match counts {
            BudgetCounts::Protagonist => self.protagonist_env_steps,
            BudgetCounts::All => self.env_steps,
        }
    }
}

impl CsvRow for UedRow {
    fn key(&self) -> u64 {
        self.iteration
    }
}

/// The rows of a UED `metrics.csv`.
pub fn read_ued_metrics(path: &Path) -> Result<Vec<UedRow>> {
    read_rows(path)
}
