//! The classical planner on the fused map: shortest paths for the drone's box under the
//! free-space assumption (unknown is free, as Koenig and Likhachev's D* Lite plans), over
//! the map's cells as drone centres.
//!
//! A cell is blocked while an occupied cell lies within the drone's half side and one cell
//! of it (the lattice rule of the feasibility check, [`crate::level::Feasibility`]): a
//! count per cell of the occupied cells in reach is kept as the map changes, so that a
//! change costs the cells in reach and not a pass over the grid. The field of costs to the
//! target is Dial's flood ([`crate::level::flood`]) from the cells where the drone would
//! touch the target.
//!
//! Replanning is lazy, and exact. When cells are only blocked, every cost can only grow,
//! so a path that descends the old field through cells still free is still a shortest one:
//! each step descends it again from the drone and floods anew only when that path runs
//! into a newly blocked cell. A cell freed (a moving obstacle gone, a spurious return
//! cleared) may shorten any path, and the field is flooded again at once.

use glam::Vec2;

use super::occupancy::{Change, OccupancyMap};
pub use crate::config::WAYPOINT_LOOKAHEAD;
use crate::level::flood::{Flood, STRAIGHT, UNREACHED, for_each_move};

/// Cells either side of the drone's cell that are looked through for a free one to start
/// from, when the drone is closer to a known obstacle than the planner's margin.
const START_RADIUS: isize = 2;

#[derive(Clone, Debug, Default, PartialEq)]
pub struct Planner {
    /// The map's shape, its cell side and the padded rows' width (a border of blocked
    /// cells round the grid, so that every move is a fixed index offset).
    cols: usize,
    rows: usize,
    cell: f32,
    width: usize,
    /// Cells either side of an occupied cell that it blocks.
    reach: usize,
    /// Occupied cells within reach of each cell, and whether it is free (padded indices).
    near: Vec<u16>,
    free: Vec<bool>,
    /// The cells where the drone touches the target (padded indices).
    goals: Vec<usize>,
    flood: FloodState,
    /// The path from the drone's cell at the last [`Planner::plan`], to the target.
    path: Vec<usize>,
}

#[derive(Clone, Debug, Default)]
struct FloodState {
    flood: Flood,
    /// Whether the costs are those of the current free cells (`Exact`), lower bounds of
    /// them (`Blocked`: cells were only blocked since), or stale (`Freed`).
    state: Staleness,
}

impl PartialEq for FloodState {
    /// Floods are scratch: two planners of the same map plan the same.
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord)]
enum Staleness {
    Exact,
    Blocked,
    #[default]
    Freed,
}

/// Where the planner would have the drone fly next.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Waypoint {
    /// The point [`WAYPOINT_LOOKAHEAD`] px along the path (the target itself when nearer,
    /// or when the map leaves no way to it).
    pub position: Vec2,
    /// Whether the map leaves a way to the target.
    pub reachable: bool,
}

impl Planner {
    /// Plans on `map` (just reset) for a drone of side `drone_size` seeking a target of
    /// side `target_size` at `target`.
    pub fn reset(&mut self, map: &OccupancyMap, drone_size: f32, target_size: f32, target: Vec2) {
        (self.cols, self.rows) = map.shape();
        self.cell = map.cell_size();
        self.width = self.cols + 2;
        // A cell `m` cells from an occupied one is blocked when m · cell < half + cell.
        self.reach = ((drone_size / 2.0 / self.cell + 1.0).ceil() as usize).saturating_sub(1);
        let padded = self.width * (self.rows + 2);
        self.near.clear();
        self.near.resize(padded, 0);
        self.free.clear();
        self.free.resize(padded, false);
        for row in 0..self.rows {
            let start = self.padded(0, row);
            self.free[start..start + self.cols].fill(true);
        }
        let touch = (drone_size + target_size) / 2.0;
        self.goals.clear();
        for row in 0..self.rows {
            for col in 0..self.cols {
                let d = (self.position(self.padded(col, row)) - target).abs();
                if d.x < touch && d.y < touch {
                    self.goals.push(self.padded(col, row));
                }
            }
        }
        self.flood.state = Staleness::Freed;
        self.path.clear();
    }

    fn padded(&self, col: usize, row: usize) -> usize {
        (row + 1) * self.width + col + 1
    }

    /// The centre of padded cell `node`.
    fn position(&self, node: usize) -> Vec2 {
        let (col, row) = (node % self.width - 1, node / self.width - 1);
        (Vec2::new(col as f32, row as f32) + 0.5) * self.cell
    }

    /// Takes in the cells whose occupancy `changes` flipped.
    pub(crate) fn update(&mut self, changes: impl Iterator<Item = Change>) {
        let reach = self.reach;
        for (index, occupied) in changes {
            let (col, row) = (index % self.cols, index / self.cols);
            let (c0, c1) = (col.saturating_sub(reach), (col + reach).min(self.cols - 1));
            let (r0, r1) = (row.saturating_sub(reach), (row + reach).min(self.rows - 1));
            for r in r0..=r1 {
                for c in c0..=c1 {
                    let node = self.padded(c, r);
                    let near = &mut self.near[node];
                    if occupied {
                        *near += 1;
                        if *near == 1 {
                            self.free[node] = false;
                            self.flood.state = self.flood.state.max(Staleness::Blocked);
                        }
                    } else {
                        *near -= 1;
                        if *near == 0 {
                            self.free[node] = true;
                            self.flood.state = Staleness::Freed;
                        }
                    }
                }
            }
        }
    }

    fn reflood(&mut self) {
        let goals = self.goals.iter().copied().filter(|&g| self.free[g]);
        self.flood.flood.run(&self.free, self.width, goals);
        self.flood.state = Staleness::Exact;
    }

    /// Plans from `position`: floods again where the field no longer holds, and keeps the
    /// path from the drone's cell to the target.
    pub fn plan(&mut self, position: Vec2) {
        if self.flood.state == Staleness::Freed {
            self.reflood();
        }
        if !self.descend(position) && self.flood.state == Staleness::Blocked {
            self.reflood();
            self.descend(position);
        }
    }

    /// Makes the path the descent of the field from the cell nearest `position`; false
    /// where the descent runs into a cell blocked since the flood (or none starts).
    fn descend(&mut self, position: Vec2) -> bool {
        self.path.clear();
        let Some(mut node) = self.start(position) else {
            return self.flood.state == Staleness::Exact;
        };
        let cost = self.flood.flood.cost();
        self.path.push(node);
        while cost[node] > 0 {
            let mut best = None;
            for_each_move(&self.free, self.width, node, |next, step| {
                let through = cost[next].saturating_add(step);
                if best.is_none_or(|(_, b)| through < b) {
                    best = Some((next, through));
                }
            });
            match best {
                Some((next, through)) if through == cost[node] => {
                    node = next;
                    self.path.push(node);
                }
                _ => {
                    self.path.clear();
                    return false;
                }
            }
        }
        true
    }

    /// The free cell near `position` with the shortest way to the target from it.
    fn start(&self, position: Vec2) -> Option<usize> {
        let at = (position / self.cell).floor();
        let (col, row) = (at.x as isize, at.y as isize);
        let cost = self.flood.flood.cost();
        let mut best = None;
        for r in row - START_RADIUS..=row + START_RADIUS {
            for c in col - START_RADIUS..=col + START_RADIUS {
                if c < 0 || r < 0 || c as usize >= self.cols || r as usize >= self.rows {
                    continue;
                }
                let node = self.padded(c as usize, r as usize);
                if !self.free[node] || cost[node] == UNREACHED {
                    continue;
                }
                let through = self.cost_px(node) + self.position(node).distance(position);
                if best.is_none_or(|(_, d)| through < d) {
                    best = Some((node, through));
                }
            }
        }
        best.map(|(node, _)| node)
    }

    /// Px along the field from padded cell `node` to the target.
    fn cost_px(&self, node: usize) -> f32 {
        self.flood.flood.cost()[node] as f32 * self.cell / STRAIGHT as f32
    }

    /// The waypoint of the last [`Planner::plan`] for a drone at `position` seeking
    /// `target`.
    pub fn waypoint(&self, position: Vec2, target: Vec2) -> Waypoint {
        let Some(&first) = self.path.first() else {
            return Waypoint {
                position: target,
                reachable: false,
            };
        };
        let mut along = self.position(first).distance(position);
        let mut at = first;
        for &node in &self.path[1..] {
            if along >= WAYPOINT_LOOKAHEAD {
                break;
            }
            along += self.position(node).distance(self.position(at));
            at = node;
        }
        let end = self.path.last() == Some(&at);
        Waypoint {
            position: if end { target } else { self.position(at) },
            reachable: true,
        }
    }

    /// The last plan's path, from the drone's cell to the target's.
    pub fn path(&self) -> impl Iterator<Item = Vec2> + '_ {
        self.path.iter().map(|&node| self.position(node))
    }

    /// Px the drone's centre at `p` must still fly to touch the target along the field
    /// flooded now (flooding again first if it no longer holds), or `None` where the map
    /// leaves no way from there. The pilot that follows the plan ranks its moves by it.
    pub fn distance(&mut self, p: Vec2) -> Option<f32> {
        if self.flood.state != Staleness::Exact {
            self.reflood();
        }
        let node = self.start(p)?;
        Some(self.cost_px(node) + self.position(node).distance(p))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SIZE: f32 = 32.0;

    /// A 400×320 map with a wall seen across x = 200 from y = 0 to 240, the drone at
    /// (100, 160) and the target at (300, 160).
    fn walled() -> (OccupancyMap, Planner) {
        let mut map = OccupancyMap::default();
        map.reset(Vec2::new(400.0, 320.0));
        let mut planner = Planner::default();
        planner.reset(&map, SIZE, SIZE, Vec2::new(300.0, 160.0));
        for y in (0..240).step_by(2) {
            map.fuse_ray(Vec2::new(150.0, y as f32 + 1.0), Vec2::X, 50.0, true);
        }
        planner.update(map.take_changes());
        (map, planner)
    }

    #[test]
    fn in_the_open_the_way_is_straight() {
        let mut map = OccupancyMap::default();
        map.reset(Vec2::new(400.0, 320.0));
        let mut planner = Planner::default();
        let target = Vec2::new(300.0, 160.0);
        planner.reset(&map, SIZE, SIZE, target);
        let drone = Vec2::new(100.0, 160.0);
        planner.plan(drone);
        let waypoint = planner.waypoint(drone, target);
        assert!(waypoint.reachable);
        assert!((waypoint.position.y - 160.0).abs() <= MAP_CELL_TOLERANCE);
        assert!(
            (waypoint.position.x - 100.0 - WAYPOINT_LOOKAHEAD).abs() <= 2.0 * MAP_CELL_TOLERANCE
        );
        let d = planner.distance(drone).unwrap();
        // 200 px apart, touching 32 px short of the centre.
        assert!((166.0..=172.0).contains(&d), "{d}");
    }

    const MAP_CELL_TOLERANCE: f32 = 4.0;

    #[test]
    fn a_wall_seen_is_flown_round_below_it() {
        let (_, mut planner) = walled();
        let drone = Vec2::new(100.0, 160.0);
        planner.plan(drone);
        let lowest = planner.path().map(|p| p.y).fold(f32::MIN, f32::max);
        // Round the wall's end at y = 240, the box clear of it.
        assert!(lowest >= 240.0 + SIZE / 2.0, "{lowest}");
        let waypoint = planner.waypoint(drone, Vec2::new(300.0, 160.0));
        assert!(
            waypoint.position.y > 160.0,
            "{waypoint:?}: heading down, round the wall"
        );
    }

    #[test]
    fn replanning_after_cells_are_blocked_gives_the_field_a_fresh_flood_would() {
        let (mut map, mut planner) = walled();
        let drone = Vec2::new(100.0, 160.0);
        planner.plan(drone);
        // The gap below the wall closes: the old path runs into it.
        for y in (240..320).step_by(2) {
            map.fuse_ray(Vec2::new(150.0, y as f32 + 1.0), Vec2::X, 50.0, true);
        }
        planner.update(map.take_changes());
        planner.plan(drone);
        let mut fresh = planner.clone();
        fresh.reflood();
        fresh.descend(drone);
        assert_eq!(planner.path, fresh.path);
        // Closed off: no way, and the waypoint is the target.
        assert!(planner.path.is_empty());
        let waypoint = planner.waypoint(drone, Vec2::new(300.0, 160.0));
        assert!(!waypoint.reachable);
        assert_eq!(planner.distance(drone), None);
    }

    #[test]
    fn a_path_clear_of_new_cells_is_kept_without_a_flood() {
        let (mut map, mut planner) = walled();
        let drone = Vec2::new(100.0, 160.0);
        planner.plan(drone);
        let before = planner.path.clone();
        // A wall far above the path.
        map.fuse_ray(Vec2::new(300.0, 20.0), Vec2::X, 50.0, true);
        planner.update(map.take_changes());
        planner.plan(drone);
        assert_eq!(planner.flood.state, Staleness::Blocked, "no flood");
        assert_eq!(planner.path, before);
    }
}
