//! quadseek: a 2D quadrotor that learns to seek a target among obstacles, and the
//! machinery to design its training levels automatically.
//!
//! Layers, each depending only on those before it:
//! - [`sim`]: the deterministic simulation, levels and their feasibility check.
//! - [`agent`]: A2C, PPO and DQN on candle, checkpoints and metrics.
//! - [`eval`]: success factors of a policy on the seeded test grid and on level files.
//! - [`ued`]: curricula (the thesis's UED method, DR, PAIRED, PLR⊥, ACCEL).
//! - [`experiment`]: whole protocols (train, evaluate, report), such as the thesis's.
//! - [`app`]: the interactive sandbox (winit, egui, wgpu) and its offscreen renders.
//!
//! Shared by all: [`plot`] (PNG figures), [`csvlog`] (per-step CSV logs) and [`fsutil`]
//! (atomic writes).

pub mod agent;
pub mod app;
pub mod csvlog;
pub mod eval;
pub mod experiment;
pub mod fsutil;
pub mod plot;
pub mod sim;
pub mod telemetry;
pub mod ued;
