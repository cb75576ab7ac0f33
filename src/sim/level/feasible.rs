//! Can the drone reach the target at all? A* (the `pathfinding` crate) over an occupancy
//! grid of drone centres.
//!
//! The grid is a lattice of pitch `r` anchored at the drone's start, so the start is a node.
//! A node is free when the drone's box, inflated by `r/2`, overlaps no obstacle: the union of
//! two such inflated boxes one step apart covers the whole box swept between them, so every
//! edge of the path is collision-free, not just its nodes. A node is a goal when the drone's
//! box there overlaps the target's (the simulator's success test). The check is conservative
//! by at most `r/2` of clearance.

use glam::Vec2;
use pathfinding::prelude::astar;

use super::Level;
use crate::sim::config::DEFAULT_OBJECT_SIZE;

/// Parameters of the feasibility check.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Feasibility {
    pub drone_size: f32,
    pub target_size: f32,
    /// Lattice pitch in pixels; `None` picks [`Feasibility::resolution_for`].
    pub resolution: Option<f32>,
}

impl Default for Feasibility {
    fn default() -> Self {
        Feasibility::for_object_size(DEFAULT_OBJECT_SIZE)
    }
}

impl Feasibility {
    /// The check for a drone and a target of side `object_size`, at the default pitch.
    pub fn for_object_size(object_size: f32) -> Feasibility {
        Feasibility {
            drone_size: object_size,
            target_size: object_size,
            resolution: None,
        }
    }

    /// 4 px, coarsened for huge worlds so the lattice stays near 250k nodes at most.
    pub fn resolution_for(&self, level: &Level) -> f32 {
        self.resolution
            .unwrap_or_else(|| (level.width * level.height / 250_000.0).sqrt().max(4.0))
    }
}

/// Whether a drone of the default object size can fly from its start to the target.
pub fn feasible(level: &Level) -> bool {
    feasible_with(level, &Feasibility::default())
}

pub fn feasible_with(level: &Level, params: &Feasibility) -> bool {
    shortest_path(level, params).is_some()
}

/// The lattice and its occupancy.
struct Lattice {
    origin: Vec2,
    pitch: f32,
    i_min: i32,
    j_min: i32,
    cols: i32,
    rows: i32,
    blocked: Vec<bool>,
}

impl Lattice {
    fn new(level: &Level, params: &Feasibility) -> Lattice {
        let pitch = params.resolution_for(level);
        let origin = level.drone_position();
        let half = params.drone_size / 2.0;
        let axis = |o: f32, extent: f32| {
            let lo = ((half - o) / pitch).ceil() as i32;
            let hi = ((extent - half - o) / pitch).floor() as i32;
            (lo.min(0), hi.max(0))
        };
        let (i_min, i_max) = axis(origin.x, level.width);
        let (j_min, j_max) = axis(origin.y, level.height);
        let cols = i_max - i_min + 1;
        let rows = j_max - j_min + 1;
        let mut lattice = Lattice {
            origin,
            pitch,
            i_min,
            j_min,
            cols,
            rows,
            blocked: vec![false; (cols * rows) as usize],
        };
        // Rasterise each obstacle: node x is blocked when the inflated drone box overlaps
        // it strictly, i.e. x lies in the open interval (min - reach, max + reach).
        let reach = half + pitch / 2.0;
        for o in &level.obstacles {
            let b = o.aabb();
            let span = |lo: f32, hi: f32, o: f32, first: i32, count: i32| {
                let a = ((lo - reach - o) / pitch).floor() as i32 + 1;
                let z = ((hi + reach - o) / pitch).ceil() as i32 - 1;
                (a.max(first), z.min(first + count - 1))
            };
            let (ia, iz) = span(b.min.x, b.max.x, origin.x, i_min, cols);
            let (ja, jz) = span(b.min.y, b.max.y, origin.y, j_min, rows);
            for j in ja..=jz {
                for i in ia..=iz {
                    let node = lattice.index(i, j);
                    lattice.blocked[node] = true;
                }
            }
        }
        // The start is valid by level validation even if its inflated box grazes an obstacle.
        let start = lattice.index(0, 0);
        lattice.blocked[start] = false;
        lattice
    }

    fn index(&self, i: i32, j: i32) -> usize {
        ((j - self.j_min) * self.cols + (i - self.i_min)) as usize
    }

    fn position(&self, node: (i32, i32)) -> Vec2 {
        self.origin + Vec2::new(node.0 as f32, node.1 as f32) * self.pitch
    }

    fn free(&self, i: i32, j: i32) -> bool {
        i >= self.i_min
            && j >= self.j_min
            && i < self.i_min + self.cols
            && j < self.j_min + self.rows
            && !self.blocked[self.index(i, j)]
    }
}

/// The lattice path from the drone's start to the first node that touches the target, as
/// drone centres in pixels (the app draws it as an overlay), or `None` if there is none.
pub fn shortest_path(level: &Level, params: &Feasibility) -> Option<Vec<Vec2>> {
    let lattice = Lattice::new(level, params);
    let target = level.target_position();
    let reach = (params.drone_size + params.target_size) / 2.0;
    let pitch = lattice.pitch;
    let (path, _cost) = astar(
        &(0i32, 0i32),
        |&(i, j)| {
            [(1, 0), (-1, 0), (0, 1), (0, -1)]
                .into_iter()
                .map(move |(di, dj)| (i + di, j + dj))
                .filter(|&(a, b)| lattice.free(a, b))
                .map(|n| (n, 1u32))
        },
        |&n| {
            // Each step moves the drone by one pitch along one axis: admissible.
            let d = (lattice.position(n) - target).abs() - Vec2::splat(reach);
            (d.x.max(0.0) / pitch).floor() as u32 + (d.y.max(0.0) / pitch).floor() as u32
        },
        |&n| {
            let d = (lattice.position(n) - target).abs();
            d.x < reach && d.y < reach
        },
    )?;
    Some(path.into_iter().map(|n| lattice.position(n)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::level::{DroneStart, Obstacle, TargetSpec};

    fn walled(gap: bool) -> Level {
        // A wall across the whole height at x = 200, with a 48 px gap at the top if `gap`.
        let mut obstacles = vec![Obstacle {
            x: 200.0,
            y: 184.0,
            w: 16.0,
            h: 272.0,
        }];
        if !gap {
            obstacles.push(Obstacle {
                x: 200.0,
                y: 24.0,
                w: 16.0,
                h: 48.0,
            });
        }
        Level {
            width: 400.0,
            height: 320.0,
            drone: DroneStart {
                x: 50.0,
                y: 160.0,
                angle_deg: 0.0,
            },
            target: TargetSpec { x: 350.0, y: 160.0 },
            obstacles,
        }
    }

    #[test]
    fn a_wall_with_a_gap_is_feasible_and_a_closed_one_is_not() {
        let open = walled(true);
        open.validate(32.0).unwrap();
        let path = shortest_path(&open, &Feasibility::default()).unwrap();
        assert!(
            path.iter().any(|p| p.y < 48.0),
            "the path goes through the gap"
        );
        assert!(!feasible(&walled(false)));
    }

    #[test]
    fn a_gap_narrower_than_the_drone_is_infeasible() {
        let mut level = walled(true);
        level.obstacles[0].y = 176.0;
        level.obstacles[0].h = 288.0; // leaves a 32 px gap: exactly the drone, no clearance
        assert!(!feasible(&level));
        level.obstacles[0].y = 190.0;
        level.obstacles[0].h = 260.0; // 60 px gap
        assert!(feasible(&level));
    }
}
