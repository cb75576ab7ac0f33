//! Random non-overlapping placement (Algorithm 9): the drone first, then the obstacles,
//! the target last, each re-drawn until it overlaps nothing placed before it.
//!
//! Unlike the thesis's unbounded `while`, each object gets `placement_tries` draws and then
//! a [`PlacementError`]. Overlap checks use a spatial hash with cells of two object sizes,
//! so a 1,000-obstacle level costs O(n) rather than O(n²) and auto-reset stays cheap.

use glam::Vec2;
use rand::RngExt;

use super::{DroneStart, Level, Obstacle, TargetSpec};
use crate::sim::SimRng;
use crate::sim::config::{SimConfig, Spawn};
use crate::sim::error::PlacementError;
use crate::sim::geometry::{Aabb, cell_index};

const NONE: u32 = u32::MAX;

/// Reusable scratch space of the placement hash; keeping it between resets makes
/// regenerating a level allocation-free. Centres are copied here so the overlap test reads
/// two dense arrays instead of recomputing boxes from the level. (Measured: this linked
/// hash beats both one-centre-per-cell slots and inline 4-centre buckets, whose larger
/// arrays fall out of L1 on a 4000×3200 world.)
#[derive(Debug, Default)]
pub struct Placer {
    width: f32,
    height: f32,
    inv_cell: f32,
    side: f32,
    cols: usize,
    rows: usize,
    head: Vec<u32>,
    next: Vec<u32>,
    xs: Vec<f32>,
    ys: Vec<f32>,
}

impl Placer {
    /// Whether the placer holds exactly `obstacles` (same count and ends) for this world.
    fn holds(&self, obstacles: &[Obstacle], width: f32, height: f32, side: f32) -> bool {
        let centre = |o: &Obstacle| Vec2::new(o.x, o.y);
        let stored = |i: usize| Vec2::new(self.xs[i], self.ys[i]);
        self.xs.len() == obstacles.len()
            && (self.width, self.height, self.side) == (width, height, side)
            && obstacles.first().map(centre) == self.xs.first().map(|_| stored(0))
            && obstacles.last().map(centre) == self.xs.last().map(|_| stored(self.xs.len() - 1))
    }

    /// Empties the hash for squares of side `side` in a `width`×`height` world. Cells are
    /// two sides wide: small enough that a query touches at most 2×2 of them, few enough
    /// that the head array of a 4000×3200 world stays in L1.
    fn clear(&mut self, width: f32, height: f32, side: f32) {
        (self.width, self.height, self.side) = (width, height, side);
        self.inv_cell = 1.0 / (2.0 * side);
        self.cols = ((width * self.inv_cell).ceil() as usize).max(1);
        self.rows = ((height * self.inv_cell).ceil() as usize).max(1);
        self.head.clear();
        self.head.resize(self.cols * self.rows, NONE);
        self.next.clear();
        self.xs.clear();
        self.ys.clear();
    }

    fn col(&self, x: f32) -> usize {
        cell_index(x * self.inv_cell, self.cols)
    }

    fn row(&self, y: f32) -> usize {
        cell_index(y * self.inv_cell, self.rows)
    }

    fn insert(&mut self, p: Vec2) {
        let slot = self.row(p.y) * self.cols + self.col(p.x);
        self.next.push(self.head[slot]);
        self.head[slot] = self.xs.len() as u32;
        self.xs.push(p.x);
        self.ys.push(p.y);
    }

    /// Whether a square of side `side` centred at `p` overlaps any inserted one: only
    /// centres within `side` on both axes can, and those lie in the cells `p ± side` spans.
    fn overlaps_any(&self, p: Vec2) -> bool {
        for y in self.row(p.y - self.side)..=self.row(p.y + self.side) {
            for x in self.col(p.x - self.side)..=self.col(p.x + self.side) {
                let mut i = self.head[y * self.cols + x];
                while i != NONE {
                    let j = i as usize;
                    if (self.xs[j] - p.x).abs() < self.side && (self.ys[j] - p.y).abs() < self.side
                    {
                        return true;
                    }
                    i = self.next[j];
                }
            }
        }
        false
    }
}

fn uniform_center(rng: &mut SimRng, width: f32, height: f32, side: f32) -> Vec2 {
    let half = side / 2.0;
    Vec2::new(
        rng.random_range(half..=width - half),
        rng.random_range(half..=height - half),
    )
}

/// Draws a new level for `config` into `level`, reusing its allocations.
///
/// With `keep_obstacles` the obstacles already in `level` stay and only the drone and the
/// target are re-placed around them (the "change obstacles positions: off" option).
pub fn generate_into(
    level: &mut Level,
    config: &SimConfig,
    rng: &mut SimRng,
    keep_obstacles: bool,
    placer: &mut Placer,
) -> Result<(), PlacementError> {
    let (width, height, side) = (config.width, config.height, config.object_size);
    let requested = config.obstacles;
    let error = |object: String, placed: usize| PlacementError {
        object,
        tries: config.placement_tries,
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
    // A kept layout is usually still in the placer from the last reset; only rebuild it
    // when it is not, so keeping 1,000 obstacles costs O(1) per reset, not O(n).
    if !(keep_obstacles && placer.holds(&level.obstacles, width, height, side)) {
        placer.clear(width, height, side);
        for o in &level.obstacles {
            placer.insert(Vec2::new(o.x, o.y));
        }
    }

    // 1. The drone.
    let drone = match config.spawn {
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
            for _ in 0..config.placement_tries {
                let p = uniform_center(rng, width, height, side);
                let angle_deg = rng.random_range(0.0..360.0);
                if !placer.overlaps_any(p) {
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
    if keep_obstacles && placer.overlaps_any(level.drone_position()) {
        return Err(error("the drone".into(), level.obstacles.len()));
    }

    // 2. The obstacles.
    while level.obstacles.len() < requested {
        let index = level.obstacles.len();
        let mut placed = false;
        for _ in 0..config.placement_tries {
            let p = uniform_center(rng, width, height, side);
            if !Aabb::square(p, side).overlaps(&drone_box) && !placer.overlaps_any(p) {
                level.obstacles.push(Obstacle {
                    x: p.x,
                    y: p.y,
                    w: side,
                    h: side,
                });
                placer.insert(p);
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
    for _ in 0..config.placement_tries {
        let p = if config.easy {
            let half = side / 2.0;
            let r = config.easy_radius;
            Vec2::new(
                rng.random_range((drone_pos.x - r).max(half)..=(drone_pos.x + r).min(width - half)),
                rng.random_range(
                    (drone_pos.y - r).max(half)..=(drone_pos.y + r).min(height - half),
                ),
            )
        } else {
            uniform_center(rng, width, height, side)
        };
        let near_enough = !config.easy || p.distance(drone_pos) <= config.easy_radius;
        if near_enough && !Aabb::square(p, side).overlaps(&drone_box) && !placer.overlaps_any(p) {
            level.target = TargetSpec { x: p.x, y: p.y };
            return Ok(());
        }
    }
    Err(error("the target".into(), level.obstacles.len()))
}

/// A fresh level for `config` from `seed` (the `level gen` command and tests use this; an
/// environment keeps its own generator state).
pub fn generate(config: &SimConfig, seed: u64) -> Result<Level, PlacementError> {
    let mut level = Level::empty(
        config.width,
        config.height,
        DroneStart {
            x: 0.0,
            y: 0.0,
            angle_deg: 0.0,
        },
        TargetSpec { x: 0.0, y: 0.0 },
    );
    let mut rng = crate::sim::rng_from_seed(seed);
    generate_into(&mut level, config, &mut rng, false, &mut Placer::default())?;
    Ok(level)
}
