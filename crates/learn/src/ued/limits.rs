//! Bounds on a curriculum's parameters, apart from [`super::config`] so that the methods
//! check their own parameters against them without importing the config that holds them.

/// Bounds on what sizes a curriculum's allocations and loops (README, "Limits"): levels
/// held or scored at once (PLR⊥'s buffer, SFL's scored batch), PAIRED's output bins, the
/// thesis method's episodes per phase. Networks and envs share the agent's bounds.
pub const MAX_LEVELS: u64 = 1_000_000;
pub const MAX_BINS: u64 = 1024;
pub const MAX_EPISODES: u64 = 10_000_000;
