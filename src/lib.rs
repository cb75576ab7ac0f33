//! quadseek: a 2D quadrotor that learns to seek a target among obstacles, and the
//! machinery to design its training levels automatically.
//!
//! Layers, each depending only on those before it and on the shared modules:
//! - [`sim`]: the deterministic simulation, levels and their feasibility check.
//! - [`agent`]: A2C, PPO and DQN on candle, checkpoints and metrics.
//! - [`eval`] and [`ued`], side by side on `agent`: success factors of a policy on the
//!   seeded test grid and on level files, with their reports; curricula (the thesis's UED
//!   method, DR, PAIRED, PLR⊥, ACCEL, SFL), which fly their levels with `eval`'s runner.
//!   [`plot`] draws the figures (learning curves of `agent`'s metrics, heatmaps, box
//!   plots, curves) for `eval` and `experiment`.
//! - [`experiment`]: whole protocols (train, evaluate, report), such as the thesis's.
//! - [`telemetry`]: run logs for the rerun viewer (training, curricula, evaluations).
//! - [`app`]: the interactive sandbox (winit, egui, wgpu) and its offscreen renders;
//!   beside it on top, [`cli`], the command line that the binary and the Python package
//!   (`python/`) run. [`app`] and [`telemetry`] are the default features `app` and
//!   `telemetry`; without them the library builds without the GPU and rerun stacks, and
//!   [`cli`] (which needs `telemetry`) without its drawing subcommands.
//!
//! Shared by all: [`alloc_count`] (counting heap allocations, for the allocation-free
//! checks), [`fsutil`] (atomic writes, JSON files, copying a run's files),
//! [`run_dir`] (claiming the folder a run writes: one writer, nothing overwritten unless
//! asked), [`interrupt`] (Ctrl-C as a request to checkpoint and stop), [`csvlog`]
//! (per-step CSV logs, written and read back by column name) and [`palette`] (the app's
//! colours, which the run logs draw the world in too).

pub mod agent;
pub mod alloc_count;
#[cfg(feature = "app")]
pub mod app;
#[cfg(feature = "telemetry")]
pub mod cli;
pub mod csvlog;
pub mod eval;
pub mod experiment;
pub mod fsutil;
pub mod interrupt;
pub mod palette;
pub mod plot;
pub mod run_dir;
pub mod sim;
#[cfg(feature = "telemetry")]
pub mod telemetry;
pub mod ued;
