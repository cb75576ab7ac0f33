//! The largest (and smallest) numbers a simulation accepts: every one that sizes an
//! allocation or a loop. [`crate::SimConfig::validate`] and
//! [`crate::Level::validate`] enforce them, so a config file, a level file, a CLI flag
//! and the app's panel all meet the same bound, and the error names the field and the
//! bound. Each is far beyond what the thesis's worlds (≤ 800×640, ≤ 40 obstacles, 9 rays)
//! or the curricula ask for.

/// Longest side of a world, in px. With [`MIN_OBJECT_SIZE`] it bounds the feasibility
/// check's lattice (at its 4 px pitch, 2,500 × 2,500 nodes) and a render's world scale.
pub const MAX_WORLD_SIDE: f32 = 10_000.0;
/// Smallest side of the drone and the target, in px: the feasibility lattice's pitch
/// (4 px) must be finer than the target, or its goal test could step over it.
pub const MIN_OBJECT_SIZE: f32 = 4.0;
/// Obstacles of a level or a config's generator.
pub const MAX_OBSTACLES: usize = 10_000;
/// Lidar rays: more would only slow stepping without telling the agent more.
pub const MAX_RAYS: usize = 720;
/// Lidar range, target range and the easy-spawn radius, in px: twice the longest world
/// side, past any world's diagonal.
pub const MAX_RANGE: f32 = 2.0 * MAX_WORLD_SIDE;
/// An episode's step limit, set (`max_steps`) or derived from the level's size and the
/// initial speed.
pub const MAX_STEPS: u32 = 1_000_000;
/// Tries of random placement per object.
pub const MAX_PLACEMENT_TRIES: u32 = 1_000_000;
