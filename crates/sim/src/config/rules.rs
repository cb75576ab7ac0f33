//! The rules of an episode: the actions, the reward and the step limit.

use serde::{Deserialize, Serialize};

use super::choice::{Choice, named_choice};
use crate::action::{ActionSet, Actions};

/// The reward functions (`crate::reward` implements each).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reward {
    /// The thesis's final reward (eqs. 4.1–4.4).
    #[default]
    Thesis,
    /// The finish and progress terms only: no lidar or stuck shaping.
    Progress,
    /// ±50 at the end and nothing else.
    Sparse,
    /// The thesis reward with potential-based shaping on the geodesic distance, discounted
    /// by [`RulesConfig::shaping_discount`].
    Geodesic,
    /// `progress` with the same shaping.
    GeodesicProgress,
    /// Habitat's geodesic progress with a charge per step.
    GeodesicSlack,
    /// `geodesic_slack`, with a crash also charged the slack of every step it cut off.
    GeodesicClock,
}

impl Choice for Reward {
    const ALL: &'static [Self] = &[
        Reward::Thesis,
        Reward::Progress,
        Reward::Sparse,
        Reward::Geodesic,
        Reward::GeodesicProgress,
        Reward::GeodesicSlack,
        Reward::GeodesicClock,
    ];
    const WHAT: &'static str = "reward";

    fn name(self) -> &'static str {
        match self {
            Reward::Thesis => "thesis",
            Reward::Progress => "progress",
            Reward::Sparse => "sparse",
            Reward::Geodesic => "geodesic",
            Reward::GeodesicProgress => "geodesic_progress",
            Reward::GeodesicSlack => "geodesic_slack",
            Reward::GeodesicClock => "geodesic_clock",
        }
    }
}
named_choice!(Reward);

impl Reward {
    /// Whether the reward discounts a potential by [`RulesConfig::shaping_discount`].
    pub fn uses_shaping_discount(self) -> bool {
        matches!(self, Reward::Geodesic | Reward::GeodesicProgress)
    }
}

/// What an episode allows and pays.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RulesConfig {
    /// Discrete (the action set's) or continuous (the quadrotor's set-points).
    pub actions: Actions,
    pub action_set: ActionSet,
    pub reward: Reward,
    /// γ of the geodesic rewards' potential-based shaping, which keeps the optimal
    /// policies only under the agent's own discount: a training run sets it to its
    /// discount.
    pub shaping_discount: f32,
    /// Step limit; `None` means the default for the size of the level flown
    /// ([`super::SimConfig::max_steps_for`]).
    pub max_steps: Option<u32>,
}

impl Default for RulesConfig {
    fn default() -> Self {
        RulesConfig {
            actions: Actions::Discrete,
            action_set: ActionSet::Thesis12,
            reward: Reward::Thesis,
            shaping_discount: 0.99,
            max_steps: None,
        }
    }
}
