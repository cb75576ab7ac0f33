//! Agents on candle: A2C (the thesis's), PPO and DQN, their checkpoints and metrics.
//!
//! Candle holds the parameters, computes the gradients, runs the optimiser and writes the
//! checkpoints. Layers above (evaluation, curricula, the app) use the [`Policy`] trait and
//! never see a candle type.

pub mod adam;
pub mod checkpoint;
pub mod config;
pub mod dqn;
pub mod metrics;
pub mod mlp;
pub mod on_policy;
pub mod policy;
pub mod trainer;

pub use checkpoint::load_policy;
pub use config::{Algorithm, EnvSpec, RunConfig, TrainConfig};
pub use metrics::MetricsRow;
pub use policy::{ActionMode, MlpPolicy, Policy};
pub use trainer::{Budget, Control, Diverged, LevelScore, Observer, Trainer};
