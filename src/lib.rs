//! quadseek: a 2D quadrotor that learns to seek a target among obstacles, and the
//! machinery to design its training levels automatically.
//!
//! Layers, each depending only on those before it:
//! - [`sim`]: the deterministic simulation, levels and their feasibility check.

pub mod fsutil;
pub mod sim;
