//! Unsupervised environment design: curricula that choose the levels an agent trains on.
//!
//! Every method is a [`LevelGenerator`]. Each outer iteration it proposes a [`Step`] (the
//! levels, and how the agents meet them), the [`runner`] carries the step out with the
//! protagonist (and the antagonist where the method has one) and hands back
//! [`Feedback`], and the generator updates itself from it. The methods:
//!
//! - [`thesis`]: the thesis's own (sections 2.7 and 4.3), a pre-trained antagonist, A*
//!   feasibility and a density-then-size difficulty schedule;
//! - [`dr`]: domain randomisation over the same parameter ranges;
//! - [`paired`]: PAIRED, a learned adversary that emits level parameters and is
//!   rewarded with the regret between antagonist and protagonist;
//! - [`plr`]: robust prioritised level replay (PLR⊥);
//! - [`accel`]: ACCEL, PLR⊥ plus edits of the levels it replays;
//! - [`sfl`]: sampling for learnability, domain randomisation mixed with the random
//!   levels the agent succeeds on about half the time.
//!
//! Where the run designs conditions ([`UedConfigDraft::design_conditions`]), every method
//! designs them with its layouts, its own way ([`designed_conditions`]).

pub mod accel;
pub mod config;
pub mod designed_conditions;
pub mod dr;
pub mod level_buffer;
pub mod limits;
pub mod metrics;
pub mod paired;
pub mod params;
pub mod plr;
pub mod runner;
pub mod score;
pub mod sfl;
pub mod submission;
pub mod thesis;

use std::fmt;
use std::path::Path;
use std::str::FromStr;

use crate::error::{LearnError, Result};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::fsutil::{read_json, write_json};
use quadseek_sim::{Level, SimRng};

pub use config::{BudgetCounts, UedConfig, UedConfigDraft};
pub use metrics::{UedRow, read_ued_metrics};
pub use runner::UedRun;
pub use score::LevelScore;
pub use submission::{BufferView, Submission};

/// What the agents do with the proposed levels in one outer iteration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Step {
    /// One cycle of protagonist rollouts, env `i` on `levels[i % len]`; with `learn`, an
    /// update after each rollout (robust PLR scores new levels without learning).
    Rollout { levels: Vec<Level>, learn: bool },
    /// PAIRED: protagonist and antagonist each train one cycle on the levels.
    Adversarial { levels: Vec<Level> },
    /// The thesis: both agents fly each of `eval_levels` once, greedily and without
    /// learning; then each trains `train_episodes` episodes on `train_levels` (env `i` on
    /// level `i % len`), all of the same difficulty.
    EvaluateThenTrain {
        eval_levels: Vec<Level>,
        train_levels: Vec<Level>,
        train_episodes: u32,
    },
}

impl Step {
    pub fn levels(&self) -> &[Level] {
        match self {
            Step::Rollout { levels, .. } | Step::Adversarial { levels } => levels,
            Step::EvaluateThenTrain { eval_levels, .. } => eval_levels,
        }
    }

    /// What `metrics.csv` names it.
    pub fn kind(&self) -> StepKind {
        match self {
            Step::Rollout { learn: true, .. } => StepKind::Train,
            Step::Rollout { learn: false, .. } => StepKind::Score,
            Step::Adversarial { .. } => StepKind::Adversarial,
            Step::EvaluateThenTrain { .. } => StepKind::EvaluateTrain,
        }
    }
}

/// A [`Step`]'s kind, the `step` column of `metrics.csv`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StepKind {
    /// A rollout cycle that learns (the default only so that rows can be built field by
    /// field).
    #[default]
    Train,
    /// A rollout cycle that only scores its levels.
    Score,
    Adversarial,
    EvaluateTrain,
}

/// What happened on the levels of a [`Step`] ([`Step::levels`]), one entry per level.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Feedback {
    pub protagonist: Vec<LevelScore>,
    /// Empty for methods without an antagonist.
    pub antagonist: Vec<LevelScore>,
    /// The method's regret estimate per level; empty without an antagonist.
    pub regret: Vec<f32>,
}

/// A generator's own numbers for `metrics.csv`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GeneratorStats {
    pub buffer_size: usize,
    pub buffer_mean_score: f32,
}

pub trait LevelGenerator: Send {
    fn method(&self) -> Method;
    /// The next iteration's levels.
    fn propose(&mut self, rng: &mut SimRng) -> Result<Step>;
    /// Learns from what the agents did on the levels of `step`.
    fn observe(&mut self, step: &Step, feedback: &Feedback, rng: &mut SimRng) -> Result<()>;
    fn stats(&self) -> GeneratorStats {
        GeneratorStats::default()
    }
    /// Queues a level sent in from outside, to be scored by the protagonist at the next
    /// iteration and offered to the buffer like any other ([`submission`]). A method
    /// without a buffer refuses it and says why.
    fn submit(&mut self, submission: Submission) -> Result<()> {
        let method = self.method();
        Err(LearnError::Usage(format!(
            "cannot send `{}`: {}",
            submission.name,
            method
                .no_buffer_reason()
                .unwrap_or("this curriculum takes no levels")
        )))
    }
    /// The buffer as the app's curriculum view shows it, its `top` best levels listed;
    /// `None` for a method without one.
    fn buffer_view(&self, _top: usize) -> Option<BufferView> {
        None
    }
    /// Writes the generator's state into the run directory (atomically).
    fn save(&self, dir: &Path) -> Result<()>;
    /// Restores what [`LevelGenerator::save`] wrote.
    fn load(&mut self, dir: &Path) -> Result<()>;
}

/// The UED methods.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    Thesis,
    Dr,
    Paired,
    Plr,
    Accel,
    Sfl,
}

impl Method {
    pub const ALL: [Method; 6] = [
        Method::Thesis,
        Method::Dr,
        Method::Paired,
        Method::Plr,
        Method::Accel,
        Method::Sfl,
    ];

    /// Whether the method trains against an antagonist.
    pub fn has_antagonist(self) -> bool {
        matches!(self, Method::Thesis | Method::Paired)
    }

    pub fn name(self) -> &'static str {
        match self {
            Method::Thesis => "thesis",
            Method::Dr => "dr",
            Method::Paired => "paired",
            Method::Plr => "plr",
            Method::Accel => "accel",
            Method::Sfl => "sfl",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                format!("method: expected thesis, dr, paired, plr, accel or sfl, got `{s}`")
            })
    }
}

/// Writes a generator's state as the JSON file `file` of the run directory (atomically):
/// how every method with a state implements [`LevelGenerator::save`].
fn save_state<T: Serialize>(dir: &Path, file: &str, state: &T) -> Result<()> {
    write_json(&dir.join(file), state)
}

/// Reads a state written by [`save_state`] back into `state`.
fn load_state<T: DeserializeOwned>(dir: &Path, file: &str, state: &mut T) -> Result<()> {
    *state = read_json(&dir.join(file))?;
    Ok(())
}

/// Levels in one proposal when `envs_per_level` envs fly each: at least one.
pub fn levels_per_proposal(envs: usize, envs_per_level: usize) -> usize {
    (envs / envs_per_level.max(1)).max(1)
}

/// The median of `values` (0 for none).
pub fn median(values: &[f32]) -> f32 {
    if values.is_empty() {
        return 0.0;
    }
    let mut v = values.to_vec();
    v.sort_by(f32::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}
