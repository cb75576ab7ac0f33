//! Everything a UED run is made of, stored as the run's `ued.json`.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use super::Method;
use super::accel::AccelParams;
use super::dr::DrParams;
use super::paired::PairedParams;
use super::params::ParamRanges;
use super::plr::PlrParams;
use super::sfl::SflParams;
use super::thesis::ThesisParams;
use crate::agent::config::MAX_ROLLOUT_SAMPLES;
use crate::agent::{Algorithm, TrainConfig};
use crate::checked::{Check, Checked};
use quadseek_sim::level::Family;
use quadseek_sim::{ConfigError, RandomisedConditions, SimConfig};

/// Which agents' env steps a run's budget counts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BudgetCounts {
    /// The protagonist's, its scoring-only and edit steps included, as dcd counts PAIRED's
    /// (`num_env_steps`): every method's student then flies the same number of steps.
    Protagonist,
    /// Every agent's, evaluation episodes and the thesis antagonist's pre-training
    /// included: the thesis's comparison at equal cost (section 5.2). Runs written before
    /// the field existed counted this way.
    #[default]
    All,
}

impl std::str::FromStr for BudgetCounts {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "protagonist" => Ok(BudgetCounts::Protagonist),
            "all" => Ok(BudgetCounts::All),
            _ => Err(format!(
                "budget counts: expected protagonist or all, got `{s}`"
            )),
        }
    }
}

/// Everything a UED run is made of, checked ([`UedConfigDraft`] is what is checked).
pub type UedConfig = Checked<UedConfigDraft>;

/// Everything a UED run is made of, as given.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UedConfigDraft {
    pub quadseek_version: String,
    pub method: Method,
    pub seed: u64,
    /// Whose env steps the budget counts.
    #[serde(default)]
    pub budget_counts: BudgetCounts,
    /// The agents' sensors, actions and reward (sizes and counts come from the levels).
    pub sim: SimConfig,
    /// Both agents' training (A2C or PPO).
    pub train: TrainConfig,
    pub ranges: ParamRanges,
    /// Steps each env flies the same level before the next proposal (several rollouts, so
    /// that episodes of the largest levels finish).
    pub cycle_steps: usize,
    pub thesis: ThesisParams,
    pub plr: PlrParams,
    pub accel: AccelParams,
    pub paired: PairedParams,
    #[serde(default)]
    pub sfl: SflParams,
    /// Left out of `ued.json` when off, so that runs without it read as they always did.
    #[serde(default, skip_serializing_if = "DrParams::is_off")]
    pub dr: DrParams,
    /// Outer iterations between checkpoints.
    pub checkpoint_every: u64,
    /// Outer iterations between saved level samples.
    pub sample_every: u64,
    /// The thesis method's pre-trained antagonist (a training run directory).
    pub antagonist: Option<PathBuf>,
}

impl UedConfigDraft {
    /// The checked config, or the error naming the field at fault.
    pub fn build(self) -> Result<UedConfig, ConfigError> {
        Checked::new(self)
    }

    /// The defaults of `method` (see each module for where they come from). The budget
    /// counts the protagonist's steps, as the references do, but for the thesis method,
    /// whose protocol counts every agent's.
    pub fn new(method: Method, seed: u64) -> UedConfigDraft {
        UedConfigDraft {
            quadseek_version: env!("CARGO_PKG_VERSION").to_owned(),
            method,
            seed,
            budget_counts: if method == Method::Thesis {
                BudgetCounts::All
            } else {
                BudgetCounts::Protagonist
            },
            sim: SimConfig::default(),
            train: TrainConfig::defaults(Algorithm::Ppo),
            ranges: ParamRanges::default(),
            cycle_steps: 256,
            thesis: ThesisParams::default(),
            plr: PlrParams::default(),
            accel: AccelParams::default(),
            paired: PairedParams::default(),
            sfl: SflParams::default(),
            dr: DrParams::default(),
            checkpoint_every: 20,
            sample_every: 10,
            antagonist: None,
        }
    }

    /// Makes every method design conditions with its levels (`ued --design-conditions`):
    /// over the axes that the sim's randomised bounds span where it sets any, else over
    /// [`RandomisedConditions::wide`], whose airframe spreads the sim then draws per
    /// episode. The sim's bounds stay as they are, for levels that come without conditions
    /// of their own (one sent from the workshop).
    pub fn design_conditions(&mut self) -> Result<(), ConfigError> {
        let given = *self.sim.randomised();
        let space = if given.is_on() {
            given
        } else {
            let wide = RandomisedConditions::wide(self.sim.motion().dynamics);
            self.sim = self.sim.edited(|d| {
                d.randomised = RandomisedConditions {
                    dr_action_latency: wide.dr_action_latency,
                    dr_mass: wide.dr_mass,
                    dr_drag: wide.dr_drag,
                    dr_lag: wide.dr_lag,
                    ..RandomisedConditions::default()
                }
            })?;
            wide
        };
        self.ranges.conditions = space.without_airframe();
        Ok(())
    }

    /// Rollouts in one cycle.
    pub(super) fn rollouts_per_cycle(&self) -> usize {
        self.cycle_steps.div_ceil(self.train.rollout_steps)
    }
}

impl UedConfigDraft {
    /// The designed conditions' bounds hold for the sim's airframe at their worst, and
    /// leave the airframe to the sim's per-episode draw.
    fn check_designed_conditions(&self) -> Result<(), ConfigError> {
        let space = &self.ranges.conditions;
        ConfigError::check(!space.randomises_airframe(), "ranges.conditions", || {
            "the airframe is drawn every episode by the sim's --dr-mass, --dr-drag, --dr-lag and --dr-action-latency; a curriculum designs the other conditions".to_owned()
        })?;
        space
            .validate(
                &Default::default(),
                self.sim.motion(),
                self.sim.object_size(),
            )
            .map_err(|e| {
                ConfigError::new("ranges.conditions", format!("{}: {}", e.field, e.message))
            })
    }
}

impl Check for UedConfigDraft {
    /// Checks every part; the error names the field (`plr.capacity`, `antagonist`).
    fn check(&self) -> Result<(), ConfigError> {
        ConfigError::check(
            self.train.algorithm != Algorithm::Dqn,
            "train.algorithm",
            || "curricula train A2C or PPO agents; DQN is not supported".to_owned(),
        )?;
        self.ranges.validate()?;
        self.check_designed_conditions()?;
        ConfigError::check(
            self.sim.generator().structure.family == Family::Squares,
            "family",
            || {
                "a curriculum designs its levels' families itself: name them with --families"
                    .to_owned()
            },
        )?;
        let smallest = self.ranges.min_width * self.ranges.min_aspect;
        ConfigError::check(
            smallest >= 3.0 * self.sim.object_size(),
            "ranges.min_width",
            || {
                format!(
                    "levels as small as {}×{smallest} cannot hold a drone and a target of {} px apart",
                    self.ranges.min_width,
                    self.sim.object_size()
                )
            },
        )?;
        self.thesis.validate()?;
        self.plr.validate()?;
        self.paired.validate()?;
        self.sfl.validate()?;
        self.dr.validate()?;
        ConfigError::check(
            self.dr.is_off() || self.method == Method::Dr,
            "dr.widen_levels",
            || {
                format!(
                    "the widening range is DR's; {} draws its own levels",
                    self.method
                )
            },
        )?;
        ConfigError::count("cycle_steps", self.cycle_steps as u64, MAX_ROLLOUT_SAMPLES)?;
        for (field, v) in [
            ("checkpoint_every", self.checkpoint_every),
            ("sample_every", self.sample_every),
        ] {
            ConfigError::check(v > 0, field, || "must be at least 1".to_owned())?;
        }
        match (self.method, &self.antagonist) {
            (Method::Thesis, None) => Err(ConfigError::new(
                "antagonist",
                "the thesis method needs a pre-trained antagonist: --antagonist DIR",
            )),
            (m, Some(_)) if m != Method::Thesis => Err(ConfigError::new(
                "antagonist",
                format!("--antagonist is for the thesis method; {m} trains its own or none"),
            )),
            _ => Ok(()),
        }
    }
}
