//! Random non-overlapping placement (Algorithm 9): the drone first, then the obstacles,
//! the target last, each re-drawn until it overlaps nothing placed before it.
//!
//! Unlike the thesis's unbounded `while`, each object gets `placement_tries` draws and then
//! a [`PlacementError`]. Overlap checks use a spatial hash with cells of two object sizes,
//! so a 1,000-obstacle level costs O(n) rather than O(n²) and auto-reset stays cheap.

use glam::Vec2;
use rand::RngExt;

use super::{DroneStart, Level, Obstacle, TargetSpec};
use crate::SimRng;
use crate::config::{GeneratorConfig, SimConfig, Spawn};
use crate::error::PlacementError;
use crate::geometry::Aabb;
use crate::world::World;

fn uniform_center(rng: &mut SimRng, width: f32, height: f32, side: f32) -> Vec2 {
    let half = side / 2.0;
    Vec2::new(
        rng.random_range(half..=width - half),
        rng.random_range(half..=height - half),
    )
}

/// Draws a new level of `generator` into `level`, reusing its allocations.
///
/// With `keep_obstacles` the obstacles already in `level` stay and only the drone and the
/// target are re-placed around them (the "change obstacles positions: off" option).
pub(crate) fn generate_into(
    level: &mut Level,
    generator: &GeneratorConfig,
    rng: &mut SimRng,
    keep_obstacles: bool,
    world: &mut World,
) -> Result<(), PlacementError> {
    let (width, height, side) = (generator.width, generator.height, generator.object_size);
    let requested = generator.obstacles;
    let error = |object: String, placed: usize| PlacementError {
        object,
        tries: generator.placement_tries,
        placed,
        requested,
        width,
        height,
    };
    level.width = width;
    level.height = height;
    if !keep_obstacles {
        level.obstacles.clear();
    }
    // A kept layout is usually still in the world from the last reset; only rebuild it
    // when it is not, so keeping 1,000 obstacles costs O(1) per reset, not O(n).
    if !(keep_obstacles && world.holds(&level.obstacles, width, height)) {
        world.clear(width, height, side);
        for o in &level.obstacles {
            world.insert(o);
        }
    }

    // 1. The drone.
    let drone = match generator.spawn {
        Spawn::Fixed { x, y, angle_deg } => DroneStart { x, y, angle_deg },
        Spawn::Corner => {
            let p = Vec2::splat(side);
            let to_center = Vec2::new(width, height) / 2.0 - p;
            DroneStart {
                x: p.x,
                y: p.y,
                angle_deg: (-to_center.y).atan2(to_center.x).to_degrees(),
            }
        }
        Spawn::Random => {
            let mut found = None;
            for _ in 0..generator.placement_tries {
                let p = uniform_center(rng, width, height, side);
                let angle_deg = rng.random_range(0.0..360.0);
                if !world.overlaps(&Aabb::square(p, side)) {
                    found = Some(DroneStart {
                        x: p.x,
                        y: p.y,
                        angle_deg,
                    });
                    break;
                }
            }
            found.ok_or_else(|| error("the drone".into(), level.obstacles.len()))?
        }
    };
    level.drone = drone;
    let drone_box = Aabb::square(level.drone_position(), side);
    if keep_obstacles && world.overlaps(&drone_box) {
        return Err(error("the drone".into(), level.obstacles.len()));
    }

    // 2. The obstacles.
    while level.obstacles.len() < requested {
        let index = level.obstacles.len();
        let mut placed = false;
        for _ in 0..generator.placement_tries {
            let p = uniform_center(rng, width, height, side);
            let candidate = Aabb::square(p, side);
            if !candidate.overlaps(&drone_box) && !world.overlaps(&candidate) {
                let obstacle = Obstacle {
                    x: p.x,
                    y: p.y,
                    w: side,
                    h: side,
                    motion: None,
                };
                level.obstacles.push(obstacle);
                world.insert(&obstacle);
                placed = true;
                break;
            }
        }
        if !placed {
            return Err(error(format!("obstacle {}", index + 1), index));
        }
    }

    // 3. The target, near the drone in easy mode.
    let drone_pos = level.drone_position();
    for _ in 0..generator.placement_tries {
        let p = if generator.easy {
            let half = side / 2.0;
            let r = generator.easy_radius;
            Vec2::new(
                rng.random_range((drone_pos.x - r).max(half)..=(drone_pos.x + r).min(width - half)),
                rng.random_range(
                    (drone_pos.y - r).max(half)..=(drone_pos.y + r).min(height - half),
                ),
            )
        } else {
            uniform_center(rng, width, height, side)
        };
        let near_enough = !generator.easy || p.distance(drone_pos) <= generator.easy_radius;
        let candidate = Aabb::square(p, side);
        if near_enough && !candidate.overlaps(&drone_box) && !world.overlaps(&candidate) {
            level.target = TargetSpec { x: p.x, y: p.y };
            return Ok(());
        }
    }
    Err(error("the target".into(), level.obstacles.len()))
}

/// An empty level of `generator`'s size whose drone and target are still to be placed.
pub(super) fn unplaced(generator: &GeneratorConfig) -> Level {
    let origin = DroneStart {
        x: 0.0,
        y: 0.0,
        angle_deg: 0.0,
    };
    Level::empty(
        generator.width,
        generator.height,
        origin,
        TargetSpec { x: 0.0, y: 0.0 },
    )
}

/// A fresh level of the config's size and obstacle count from `seed` (the `level gen`
/// command, the curricula and tests use this; an environment keeps its own generator state).
pub fn generate(config: &SimConfig, seed: u64) -> Result<Level, PlacementError> {
    let mut level = unplaced(config.generator());
    let mut rng = crate::rng_from_seed(seed);
    generate_into(
        &mut level,
        config.generator(),
        &mut rng,
        false,
        &mut World::default(),
    )?;
    Ok(level)
}
