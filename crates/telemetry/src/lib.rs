//! Run logs for the rerun viewer: training, curricula and evaluation recorded to `.rrd` or
//! streamed to a running viewer.
//!
//! What goes where:
//! - every column of a run's `metrics.csv` as a scalar under `metrics/<column>`, on the
//!   `env_step` and `update` (training) or `iteration` (UED) timelines;
//! - a curriculum's level parameters under `curriculum/<width|height|obstacles|density>`,
//!   and the conditions its levels fly under `curriculum/<wind|turbulence|lidar_noise|latency|obstacle_motion>`;
//! - levels as `Boxes2D` (`world/bounds`, `world/obstacles`, `world/target`) and flown
//!   episodes on the `episode_step` timeline: the drone as `Points2D` and `Arrows2D`
//!   (`world/drone`, `world/drone/heading`), its path as `LineStrips2D`
//!   (`world/drone/trail`) and the lidar rays (`world/drone/lidar`), in the app's colours
//!   ([`crate::palette`]);
//! - evaluation figures as images under `eval/`, an experiment's report under `report`,
//!   and the run's config as a text document under `config`.
//!
//! Rerun's file sink encodes on its own thread, so logging costs the run only the calls
//! themselves; a flush every few seconds bounds what a killed run can lose.
//!
//! The files, one concern each (every one adds its own `impl Telemetry`):
//! - `error`: what can fail ([`error::TelemetryError`]).
//! - `sink`: where a recording goes, opening it and flushing it ([`Telemetry`]).
//! - `blueprint`: the layout the viewer opens on.
//! - `metrics`: metrics rows and scalars.
//! - `world`: levels and flown episodes.
//! - `documents`: the config, figures and an experiment's report.
//! - `recorder`: which training episodes are flown again and recorded ([`EpisodeRecorder`]).
//! - `train_log`, `ued_log`: the recordings of a training run ([`TrainLog`], fed by the
//!   observer [`Logged`]) and of a curriculum run ([`UedLog`]).
//! - `palette`: the colours of every picture, the app's and the run logs' (plain numbers, no
//!   GUI types), here because the run logs are the lowest layer that draws.

mod blueprint;
mod documents;
pub mod error;
mod metrics;
pub mod palette;
mod recorder;
mod sink;
mod train_log;
mod ued_log;
mod world;

pub use recorder::EpisodeRecorder;
pub use sink::{Destination, Telemetry};
pub use train_log::{Logged, TrainLog};
pub use ued_log::UedLog;
