//! Learning on the simulation: agents, curricula, evaluation and whole experiments.
//!
//! - [`agent`]: A2C, PPO and DQN on candle, the GRU core, checkpoints, metrics, the oracle.
//! - [`eval`] and [`ued`], side by side on `agent`: success factors of a policy on the
//!   seeded test grid and on level files, with their reports; curricula (the thesis's UED
//!   method, DR, PAIRED, PLR⊥, ACCEL, SFL), which fly their levels with `eval`'s runner.
//!   [`plot`] draws the figures (learning curves, heatmaps, box plots) for both.
//! - [`worst_case`]: the SFL protocol's CVaR on a large sampled set of levels and
//!   conditions, on `eval`'s reports and `ued`'s level space.
//! - [`experiment`]: whole protocols (train, evaluate, report), such as the thesis's.
//!
//! Shared by these: [`checked`] (configs that passed their checks, read-only), [`error`]
//! (what can fail), [`fsutil`] (JSON files, copying a run's files), [`run_dir`] (claiming
//! the folder a run writes: one writer, nothing overwritten unless asked), [`interrupt`]
//! (Ctrl-C as a request to checkpoint and stop), [`workers`] (the threads a run computes
//! on, deterministically) and [`csvlog`] (per-step CSV logs, written
//! and read back by column name).

pub mod agent;
pub mod checked;
pub mod csvlog;
pub mod error;
pub mod eval;
pub mod experiment;
pub mod fsutil;
pub mod interrupt;
pub mod plot;
pub mod run_dir;
pub mod ued;
pub mod workers;
pub mod worst_case;
