//! Agents on candle: A2C (the thesis's), PPO and DQN, their checkpoints and metrics.
//!
//! Each algorithm is one file ([`a2c`], [`ppo`], [`dqn`]) behind the [`Learner`] trait;
//! the [`Trainer`] keeps the budget, the metrics and the checkpoints. Candle holds the
//! parameters, computes the gradients, runs the optimiser and writes the checkpoints.
//! Layers above (evaluation, curricula, the app) use the [`Policy`] trait, the trainer and
//! plain numbers, and never see a candle type.

pub mod a2c;
pub mod adam;
pub mod categorical;
pub mod checkpoint;
pub mod collect;
pub mod config;
pub mod dqn;
pub mod experience;
pub mod factory;
pub mod flight_cost;
pub mod gaussian;
pub mod gru;
pub mod learner;
pub mod metrics;
pub mod mlp;
pub mod on_policy;
pub mod on_policy_learner;
pub mod oracle;
pub mod oracle_flight;
pub mod policy;
pub mod policy_head;
pub mod ppo;
pub mod recurrent_core;
pub mod rollout;
mod sensed_map;
pub mod tensors;
pub mod tracking;
pub mod trainer;

pub use checkpoint::load_policy;
pub use config::{Algorithm, Recurrent, RunConfig, TrainConfig, TrainConfigDraft};
pub use learner::{Learner, Losses};
pub use metrics::{EpisodeRecord, MetricsRow};
pub use oracle::Oracle;
pub use policy::{ActionMode, NetworkPolicy, Policy};
pub use rollout::Rollout;
pub use trainer::{Budget, Control, Diverged, Observer, RolloutRecord, Trainer};
