//! The simulation of chapter 3: a drone, square obstacles and a target in a 2D world.
//!
//! Pure and deterministic: it depends on no GPU, window or neural-network crate, and the same
//! seed gives the same trajectory bit for bit. Everything above it (agents, curricula,
//! evaluation, the app) talks to it through [`Env`] and [`VecEnv`]. It is the crate a user
//! embeds: levels, their feasibility check, the env and its vectorised form.

pub mod action;
pub mod alloc_count;
pub mod atomic_write;
pub mod bounds;
pub mod config;
pub mod env;
pub mod error;
pub mod geometry;
pub mod level;
pub mod lidar;
pub mod map;
pub mod reward;
pub mod vec_env;
pub mod world;

use rand::SeedableRng;

pub use action::{Action, ActionSet, Actions, CONTINUOUS_ACTION_DIMS, Command};
pub use config::{
    CONDITION_AXES, Choice, ConditionAxis, ConditionPoint, ConditionsConfig, Dynamics, EnvPreset,
    GeneratorConfig, Kinematics, LevelSize, LidarMode, MotionConfig, Quadrotor,
    RandomisedConditions, Reward, RulesConfig, SensorConfig, SimConfig, SimConfigDraft, Spawn,
    StateType,
};
pub use env::{Drone, Env, EnvSnapshot, StepInfo, StepResult, normal as standard_normal};
pub use error::{ConfigError, FileError, LevelError, PlacementError, SimError};
pub use level::{Level, LevelDraft, LevelSource};
pub use reward::{Outcome, RewardTerms};
pub use vec_env::{EnvBlock, StepBuffers, VecBuffers, VecEnv};

/// The simulation's random generator: PCG is portable (the same stream on every platform
/// and release, unlike `StdRng`) and small enough to keep one per environment.
pub type SimRng = rand_pcg::Pcg32;

pub fn rng_from_seed(seed: u64) -> SimRng {
    SimRng::seed_from_u64(seed)
}

/// A seed for stream `stream` of run `seed` (SplitMix64 finaliser), so that neighbouring
/// run seeds and neighbouring streams never share a sequence.
pub fn derive_seed(seed: u64, stream: u64) -> u64 {
    fn mix(mut z: u64) -> u64 {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    mix(seed ^ mix(stream))
}
