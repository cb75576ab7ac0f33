//! The occupancy grid the drone fuses from its own lidar returns: every cell a ray crosses
//! is seen free, the cell at a return is seen occupied, every other cell is unknown.
//!
//! Each cell keeps a small count of evidence rather than a flag, so that the map follows a
//! world that changes or is sensed with noise: a return adds [`HIT`] (up to
//! [`MAX_EVIDENCE`]) and a ray crossing the cell takes one away, so a wall seen twice needs
//! four rays through it to read free again. A moving obstacle's old cells clear as the
//! lidar sees through where it was, and a spurious return clears after two rays; nothing
//! decays unseen, since the drone has no evidence that what it did not look at changed.

use glam::Vec2;

use crate::geometry::Aabb;

/// The grid's cell side, px: the feasibility lattice's pitch, so that the planner sees the
/// gaps the feasibility check does.
pub const MAP_CELL: f32 = 4.0;
/// The most cells a map holds (a 1,024 px square world at [`MAP_CELL`]); larger worlds are
/// mapped with coarser cells, so that an env's map stays within half a megabyte.
const MAX_CELLS: f32 = 65_536.0;
/// What one return adds to a cell's evidence, and the most it holds.
const HIT: i8 = 2;
const MAX_EVIDENCE: i8 = 4;
/// A cell's evidence: unknown, seen free, or occupied while above zero.
const UNKNOWN: i8 = 0;
const FREE: i8 = -1;
/// Cells along a side of a block that the map rays leap over when it holds nothing
/// occupied. Sampled cell by cell, 16 rays of 160 px held `bench sim --state lidar_map` to
/// 174 k steps/s against 3.0 M without the map (BENCHMARKS.md, "Memory the sensors build").
const BLOCK: usize = 8;

/// What a cell of the map holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cell {
    Unknown,
    Free,
    Occupied,
}

/// A cell that turned occupied (`true`) or stopped being so (`false`) at the last fusion.
pub(crate) type Change = (usize, bool);

#[derive(Clone, Debug, Default, PartialEq)]
pub struct OccupancyMap {
    cell: f32,
    cols: usize,
    rows: usize,
    world: Vec2,
    evidence: Vec<i8>,
    /// Occupied cells in each block of [`BLOCK`]×[`BLOCK`] cells, row by row: the map rays
    /// leap over empty blocks.
    blocks: Vec<u16>,
    block_cols: usize,
    /// Cells whose occupancy flipped since [`OccupancyMap::take_changes`] last drained them.
    changes: Vec<Change>,
}

impl OccupancyMap {
    /// Forgets everything and maps a `world`-sized level (px) from now on. Reuses the grid's
    /// storage: a world no larger than one mapped before allocates nothing.
    pub fn reset(&mut self, world: Vec2) {
        let cells = (world.x / MAP_CELL).ceil() * (world.y / MAP_CELL).ceil();
        self.cell = MAP_CELL * (cells / MAX_CELLS).sqrt().ceil().max(1.0);
        self.cols = (world.x / self.cell).ceil().max(1.0) as usize;
        self.rows = (world.y / self.cell).ceil().max(1.0) as usize;
        self.world = world;
        self.evidence.clear();
        self.evidence.resize(self.cols * self.rows, UNKNOWN);
        self.block_cols = self.cols.div_ceil(BLOCK);
        self.blocks.clear();
        self.blocks
            .resize(self.block_cols * self.rows.div_ceil(BLOCK), 0);
        self.changes.clear();
    }

    /// Makes room for `flips` changes between two drains of [`OccupancyMap::take_changes`],
    /// so that fusing a scan never allocates.
    pub fn reserve_changes(&mut self, flips: usize) {
        self.changes.reserve(flips);
    }

    /// The block of cell `index`.
    fn block_of(&self, index: usize) -> usize {
        let (col, row) = (index % self.cols, index / self.cols);
        (row / BLOCK) * self.block_cols + col / BLOCK
    }

    /// Records that cell `index` turned occupied (`true`) or stopped being so.
    fn flipped(&mut self, index: usize, occupied: bool) {
        let block = self.block_of(index);
        if occupied {
            self.blocks[block] += 1;
        } else {
            self.blocks[block] -= 1;
        }
        self.changes.push((index, occupied));
    }

    /// The cell side, px.
    pub fn cell_size(&self) -> f32 {
        self.cell
    }

    /// Columns and rows.
    pub fn shape(&self) -> (usize, usize) {
        (self.cols, self.rows)
    }

    /// What cell `index` (row by row) holds.
    pub fn cell(&self, index: usize) -> Cell {
        match self.evidence[index] {
            UNKNOWN => Cell::Unknown,
            e if e > 0 => Cell::Occupied,
            _ => Cell::Free,
        }
    }

    /// The centre of cell `index`.
    pub fn centre(&self, index: usize) -> Vec2 {
        let (col, row) = (index % self.cols, index / self.cols);
        (Vec2::new(col as f32, row as f32) + 0.5) * self.cell
    }

    /// The cell holding `p`, if it lies in the world.
    pub fn index_of(&self, p: Vec2) -> Option<usize> {
        let at = (p / self.cell).floor();
        let inside = at.x >= 0.0 && at.y >= 0.0;
        let (col, row) = (at.x as usize, at.y as usize);
        (inside && col < self.cols && row < self.rows).then_some(row * self.cols + col)
    }

    fn occupied(&self, index: usize) -> bool {
        self.evidence[index] > 0
    }

    /// Fuses one lidar return: the ray from `origin` along the unit `dir` is free for
    /// `distance` px, and ends at an obstacle when `hit`.
    pub fn fuse_ray(&mut self, origin: Vec2, dir: Vec2, distance: f32, hit: bool) {
        // The return lies on the obstacle's face: half a cell further is inside it.
        let end = hit.then(|| origin + dir * (distance + self.cell / 2.0));
        let end = end.and_then(|p| self.index_of(p));
        let mut last = end;
        let grid = self.grid();
        let first_change = self.changes.len();
        let (evidence, changes) = (&mut self.evidence, &mut self.changes);
        sample(grid, origin, dir, distance, |index| {
            if Some(index) != last {
                last = Some(index);
                let e = &mut evidence[index];
                let was = *e > 0;
                *e = if *e > 1 { *e - 1 } else { FREE };
                if was && *e <= 0 {
                    changes.push((index, false));
                }
            }
            true
        });
        for k in first_change..self.changes.len() {
            let block = self.block_of(self.changes[k].0);
            self.blocks[block] -= 1;
        }
        if let Some(index) = end {
            let e = &mut self.evidence[index];
            let was = *e > 0;
            *e = ((*e).max(UNKNOWN) + HIT).min(MAX_EVIDENCE);
            if !was {
                self.flipped(index, true);
            }
        }
    }

    /// How far (px) from `origin` along the unit `dir` the first occupied cell or the
    /// world's edge is, at most `range`, to a cell: sampled half a cell apart, leaping over the
    /// blocks that hold nothing occupied (an exact walk over the blocks, whose loop holds
    /// no division: divisions on the loop's dependency chain held it back).
    pub fn cast(&self, origin: Vec2, dir: Vec2, range: f32) -> f32 {
        let reach = self.distance_to_edge(origin, dir).min(range).max(0.0);
        // An origin outside the world looking out: nothing to walk. (Walked from there, the
        // border distances are negative, and at tens of thousands of px a step of 1e-3 is
        // lost to rounding: the walk never ended.)
        if reach <= 0.0 {
            return 0.0;
        }
        let side = self.cell * BLOCK as f32;
        let inv_cell = 1.0 / self.cell;
        let (last_col, last_row) = (self.cols - 1, self.rows - 1);
        // The block walk: the distance to the next block border along each axis, and
        // between borders.
        let first = |p: f32, d: f32| {
            let block = (p * inv_cell) as usize / BLOCK;
            if d > 0.0 {
                ((block + 1) as f32 * side - p) / d
            } else if d < 0.0 {
                (block as f32 * side - p) / d
            } else {
                f32::INFINITY
            }
        };
        let (mut next_x, mut next_y) = (first(origin.x, dir.x), first(origin.y, dir.y));
        let across = |d: f32| {
            if d == 0.0 {
                f32::INFINITY
            } else {
                side / d.abs()
            }
        };
        let (across_x, across_y) = (across(dir.x), across(dir.y));
        let mut t = 0.0f32;
        while t <= reach {
            let p = origin + dir * t;
            // `as usize` takes a negative coordinate to 0.
            let col = ((p.x * inv_cell) as usize).min(last_col);
            let row = ((p.y * inv_cell) as usize).min(last_row);
            let leave = next_x.min(next_y);
            if self.blocks[(row / BLOCK) * self.block_cols + col / BLOCK] == 0 {
                t = leave + 1e-3;
            } else if self.evidence[row * self.cols + col] > 0 {
                // Between the last free sample and this one.
                return (t - self.cell / 2.0).clamp(0.0, reach);
            } else {
                t += self.cell / 2.0;
            }
            // Past the border: the walk moves into the next block.
            while t > next_x.min(next_y) {
                if next_x < next_y {
                    next_x += across_x;
                } else {
                    next_y += across_y;
                }
            }
        }
        reach
    }

    fn grid(&self) -> Grid {
        Grid {
            cell: self.cell,
            cols: self.cols,
            rows: self.rows,
        }
    }

    /// Px from `origin` (inside the world) to its edge along the unit `dir`.
    fn distance_to_edge(&self, origin: Vec2, dir: Vec2) -> f32 {
        let axis = |p: f32, d: f32, extent: f32| {
            if d > 0.0 {
                (extent - p) / d
            } else if d < 0.0 {
                -p / d
            } else {
                f32::INFINITY
            }
        };
        axis(origin.x, dir.x, self.world.x).min(axis(origin.y, dir.y, self.world.y))
    }

    /// `p` taken to the nearest point of the world: where a position the drone's noisy
    /// sensors give near an edge lies outside it, the map is read from the edge.
    pub fn inside(&self, p: Vec2) -> Vec2 {
        p.clamp(Vec2::ZERO, self.world)
    }

    /// Whether a box of side `size` at `p` overlaps an occupied cell or leaves the world.
    pub fn box_blocked(&self, p: Vec2, size: f32) -> bool {
        let b = Aabb::square(p, size);
        if b.min.x < 0.0 || b.min.y < 0.0 || b.max.x > self.world.x || b.max.y > self.world.y {
            return true;
        }
        // Strict overlap: a box touching a cell's edge does not collide with it.
        let first = |lo: f32| (lo / self.cell).floor() as usize;
        let last =
            |hi: f32, count: usize| (((hi / self.cell).ceil() as usize).max(1) - 1).min(count - 1);
        (first(b.min.y)..=last(b.max.y, self.rows)).any(|row| {
            (first(b.min.x)..=last(b.max.x, self.cols))
                .any(|col| self.occupied(row * self.cols + col))
        })
    }

    /// Each cell's evidence, row by row, for a snapshot.
    pub(crate) fn evidence(&self) -> &[i8] {
        &self.evidence
    }

    /// Takes up a snapshot's `evidence` (false where it is not this map's size or holds
    /// more than a cell can); every occupied cell counts as just turned so.
    pub(crate) fn restore(&mut self, evidence: &[i8]) -> bool {
        let fits = evidence.len() == self.evidence.len()
            && evidence.iter().all(|e| (FREE..=MAX_EVIDENCE).contains(e));
        if fits {
            self.evidence.copy_from_slice(evidence);
            self.changes.clear();
            self.blocks.fill(0);
            for index in (0..evidence.len()).filter(|&i| evidence[i] > 0) {
                self.flipped(index, true);
            }
        }
        fits
    }

    /// The cells whose occupancy flipped since the last call, in the order they did.
    pub(crate) fn take_changes(&mut self) -> std::vec::Drain<'_, Change> {
        self.changes.drain(..)
    }
}

/// The map's shape, for [`sample`].
#[derive(Clone, Copy)]
struct Grid {
    cell: f32,
    cols: usize,
    rows: usize,
}

/// Calls `visit` with the cell under each sample of the segment from `origin` along the
/// unit `dir` within `length` px, one a cell apart from `origin` on, until it returns
/// false; the sample it stopped at. A cell may come twice in a row, and a corner the
/// segment clips by under a cell may be missed; points off the grid count as its nearest
/// cell. Sampling rather than an exact cell walk (Amanatides and Woo's): the walk's
/// branches made the map rays and fusion 82 % of a `lidar_map` step and held `bench sim`
/// to 167 k steps/s, against 3.0 M without the map.
#[inline(always)]
fn sample(
    grid: Grid,
    origin: Vec2,
    dir: Vec2,
    length: f32,
    mut visit: impl FnMut(usize) -> bool,
) -> Option<usize> {
    let count = (length / grid.cell).floor().max(0.0) as usize + 1;
    let inv = 1.0 / grid.cell;
    let (mut at, step) = (origin * inv, dir);
    let (last_col, last_row) = (grid.cols - 1, grid.rows - 1);
    for k in 0..count {
        // `as usize` takes a negative coordinate to 0.
        let (col, row) = ((at.x as usize).min(last_col), (at.y as usize).min(last_row));
        if !visit(row * grid.cols + col) {
            return Some(k);
        }
        at += step;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map() -> OccupancyMap {
        let mut map = OccupancyMap::default();
        map.reset(Vec2::new(400.0, 320.0));
        map
    }

    /// The walk that never ended: a noisy position 5 px outside the world's left edge,
    /// looking out and almost straight up (found by an ACCEL run designing pose noise).
    #[test]
    fn a_ray_from_outside_the_world_ends_and_reads_from_the_edge() {
        let mut map = map();
        map.fuse_ray(Vec2::new(50.0, 200.0), -Vec2::Y, 40.0, true);
        let outside = Vec2::new(-5.452_345, 305.565_28);
        let dir = Vec2::new(-0.000_116_139_65, -0.999_999_94);
        assert_eq!(map.cast(outside, dir, 160.0), 0.0);
        assert_eq!(map.inside(outside), Vec2::new(0.0, 305.565_28));
        assert_eq!(map.inside(Vec2::new(450.0, -3.0)), Vec2::new(400.0, 0.0));
        let from_edge = map.cast(map.inside(outside), -Vec2::Y, 160.0);
        assert_eq!(from_edge, 160.0, "nothing occupied along the edge");
    }

    #[test]
    fn a_return_is_occupied_the_way_to_it_free_and_the_rest_unknown() {
        let mut map = map();
        let origin = Vec2::new(50.0, 50.0);
        map.fuse_ray(origin, Vec2::X, 30.0, true);
        let at = |x: f32| map.cell(map.index_of(Vec2::new(x, 50.0)).unwrap());
        assert_eq!(at(50.0), Cell::Free);
        assert_eq!(at(78.0), Cell::Free);
        assert_eq!(at(81.0), Cell::Occupied);
        assert_eq!(at(90.0), Cell::Unknown);
        let changes: Vec<_> = map.take_changes().collect();
        assert_eq!(
            changes,
            [(map.index_of(Vec2::new(81.0, 50.0)).unwrap(), true)]
        );
        // The map rays stop at it, and at the world's edge.
        assert!((map.cast(origin, Vec2::X, 160.0) - 30.0).abs() < MAP_CELL + 1e-3);
        assert_eq!(map.cast(origin, -Vec2::X, 160.0), 50.0);
        assert_eq!(map.cast(origin, Vec2::Y, 160.0), 160.0);
        assert!(map.box_blocked(Vec2::new(70.0, 50.0), 32.0));
        assert!(!map.box_blocked(Vec2::new(50.0, 50.0), 32.0));
        assert!(
            map.box_blocked(Vec2::new(10.0, 50.0), 32.0),
            "past the world's edge"
        );
    }

    #[test]
    fn a_wall_seen_twice_clears_after_four_rays_through_it() {
        let mut map = map();
        let origin = Vec2::new(50.0, 50.0);
        for _ in 0..2 {
            map.fuse_ray(origin, Vec2::X, 30.0, true);
        }
        let wall = map.index_of(Vec2::new(81.0, 50.0)).unwrap();
        for through in 1..=4 {
            assert_eq!(map.cell(wall), Cell::Occupied, "after {through} rays");
            map.fuse_ray(origin, Vec2::X, 100.0, false);
        }
        assert_eq!(map.cell(wall), Cell::Free);
        let changes: Vec<_> = map.take_changes().collect();
        assert_eq!(changes, [(wall, true), (wall, false)]);
    }

    #[test]
    fn a_diagonal_ray_is_sampled_cell_after_neighbouring_cell() {
        let map = map();
        let origin = Vec2::new(2.0, 2.0);
        let dir = Vec2::new(1.0, 1.0).normalize();
        let mut seen = Vec::new();
        let stopped = sample(map.grid(), origin, dir, 20.0, |i| {
            seen.push(map.centre(i));
            true
        });
        assert_eq!(stopped, None);
        assert!(
            seen.windows(2)
                .all(|w| (w[1] - w[0]).abs().max_element() <= MAP_CELL)
        );
        assert_eq!(seen.first(), Some(&Vec2::splat(2.0)));
        assert!(seen.last().unwrap().x >= 14.0, "{seen:?}");
    }

    /// The leaps over empty blocks find the walls that sampling every tenth of a cell
    /// does: never one much nearer, and the same one but for corners clipped.
    #[test]
    fn map_rays_leap_only_over_empty_blocks() {
        let mut map = map();
        let mut seed = 7u32;
        let mut next = move || {
            seed = seed.wrapping_mul(1_103_515_245).wrapping_add(12_345);
            (seed >> 8) as f32 / (1 << 24) as f32
        };
        for _ in 0..40 {
            let origin = Vec2::new(next() * 400.0, next() * 320.0);
            let dir = Vec2::from_angle(next() * std::f32::consts::TAU);
            map.fuse_ray(origin, dir, next() * 60.0, true);
        }
        let (mut walls, mut agree) = (0, 0);
        for _ in 0..2000 {
            let origin = Vec2::new(next() * 400.0, next() * 320.0);
            let dir = Vec2::from_angle(next() * std::f32::consts::TAU);
            let reach = map.distance_to_edge(origin, dir).min(160.0);
            let fine = (0..=(reach * 40.0 / MAP_CELL) as usize)
                .map(|k| k as f32 * MAP_CELL / 40.0)
                .find(|&t| {
                    map.index_of(origin + dir * t)
                        .is_some_and(|i| map.occupied(i))
                });
            let cast = map.cast(origin, dir, 160.0);
            let truth = fine.unwrap_or(reach);
            assert!(
                cast >= truth - MAP_CELL,
                "{cast} before the wall at {truth}"
            );
            if fine.is_some() {
                walls += 1;
                agree += usize::from((cast - truth).abs() <= MAP_CELL);
            }
        }
        // Lone cells, the hardest case: a ray may clip a corner between two samples.
        assert!(
            walls > 100 && agree * 100 >= walls * 90,
            "{agree} of {walls}"
        );
    }

    #[test]
    fn a_large_world_is_mapped_in_coarser_cells() {
        let mut map = OccupancyMap::default();
        map.reset(Vec2::new(4000.0, 4000.0));
        let (cols, rows) = map.shape();
        assert!(cols * rows <= MAX_CELLS as usize, "{cols}×{rows}");
        assert!(map.cell_size() > MAP_CELL);
    }
}
