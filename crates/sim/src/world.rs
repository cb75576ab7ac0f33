//! The obstacles of the current level, in the one spatial structure every query uses:
//! random placement (is this spot free?), collision, the start checks, and the lidar's
//! broad phase.
//!
//! Obstacles are stored as struct-of-arrays and bucketed by the grid cell of their centre
//! (cells two object sizes wide, one link per obstacle), so building the grid is a single
//! cheap pass that placement performs as it goes: a freshly generated 1,000-obstacle level
//! is indexed by the time it is placed. Obstacles wider than a cell (walls in hand-made
//! levels) go to a short list that every query includes. A query for a box widens it by the
//! largest half-size of the bucketed obstacles, so it finds every obstacle whose box it
//! touches.
//!
//! The lidar asks for the obstacles around the drone as [`Nearby`]; that set only changes
//! when the drone crosses a cell border, so it is cached and rebuilt every ~16 steps, not
//! every step. A 1,000-obstacle world then steps at a small factor of a 10-obstacle one.
//!
//! A moving obstacle is moved in place ([`World::move_obstacle`]): its box is rewritten and,
//! when its centre crosses into another cell, it is relinked there, which allocates nothing.

use glam::Vec2;

use super::geometry::{Aabb, cell_index};
use super::level::{Level, Obstacle, obstacle_fits};

const NONE: u32 = u32::MAX;

/// Upper bound on grid cells, so a huge world with tiny objects stays cheap to clear.
const MAX_CELLS: f32 = 8192.0;

#[derive(Debug, Default)]
pub struct World {
    width: f32,
    height: f32,
    cell: f32,
    inv_cell: f32,
    cols: usize,
    rows: usize,
    min_x: Vec<f32>,
    min_y: Vec<f32>,
    max_x: Vec<f32>,
    max_y: Vec<f32>,
    /// First obstacle of each cell's bucket, or [`NONE`]; `next` links the rest.
    head: Vec<u32>,
    next: Vec<u32>,
    /// The cell each obstacle is bucketed in, or [`NONE`] for the big ones.
    bucket: Vec<u32>,
    /// Obstacles with a half-size over one cell, included in every query.
    big: Vec<u32>,
    /// Largest half-size of the bucketed obstacles.
    reach: Vec2,
    /// Bumped whenever the obstacles change, so a stale [`Nearby`] is never reused.
    generation: u64,
    all_fit: bool,
}

/// Cells `(first col, last col, first row, last row)` a [`Nearby`] was gathered from.
type CellRange = (usize, usize, usize, usize);

/// Obstacles near the drone in absolute coordinates, as struct-of-arrays for the hot loops.
#[derive(Debug, Default)]
pub struct Nearby {
    pub(crate) min_x: Vec<f32>,
    pub(crate) min_y: Vec<f32>,
    pub(crate) max_x: Vec<f32>,
    pub(crate) max_y: Vec<f32>,
    /// What this set was gathered for; `None` when built by hand.
    key: Option<(u64, CellRange)>,
}

impl Nearby {
    fn clear(&mut self) {
        self.min_x.clear();
        self.min_y.clear();
        self.max_x.clear();
        self.max_y.clear();
    }

    fn reserve(&mut self, n: usize) {
        for v in [
            &mut self.min_x,
            &mut self.min_y,
            &mut self.max_x,
            &mut self.max_y,
        ] {
            v.reserve(n);
        }
    }

    fn push(&mut self, min: Vec2, max: Vec2) {
        self.min_x.push(min.x);
        self.min_y.push(min.y);
        self.max_x.push(max.x);
        self.max_y.push(max.y);
    }

    /// All of `obstacles`, with no broad phase (for tools and benchmarks that scan a level
    /// without an [`Env`](super::Env)).
    pub fn from_obstacles(obstacles: &[Obstacle]) -> Nearby {
        let mut nearby = Nearby::default();
        for b in obstacles.iter().map(Obstacle::aabb) {
            nearby.push(b.min, b.max);
        }
        nearby
    }

    pub fn len(&self) -> usize {
        self.min_x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.min_x.is_empty()
    }

    /// Whether a square of half-side `half` centred at `center` strictly overlaps any
    /// gathered obstacle (Algorithm 10).
    pub(crate) fn overlaps_square(&self, center: Vec2, half: f32) -> bool {
        let (lo, hi) = (center - Vec2::splat(half), center + Vec2::splat(half));
        let n = self.len();
        let (min_x, max_x) = (&self.min_x[..n], &self.max_x[..n]);
        let (min_y, max_y) = (&self.min_y[..n], &self.max_y[..n]);
        // Branch-free so it vectorises: the answer is almost always "no".
        (0..n).fold(false, |hit, j| {
            hit | ((min_x[j] < hi.x) & (max_x[j] > lo.x) & (min_y[j] < hi.y) & (max_y[j] > lo.y))
        })
    }
}

impl World {
    /// Empties the world and sizes its grid for a `width`×`height` world whose generated
    /// obstacles have side `object_size`.
    pub fn clear(&mut self, width: f32, height: f32, object_size: f32) {
        self.width = width;
        self.height = height;
        self.cell = (2.0 * object_size).max((width * height / MAX_CELLS).sqrt());
        self.inv_cell = 1.0 / self.cell;
        self.cols = ((width * self.inv_cell).ceil() as usize).max(1);
        self.rows = ((height * self.inv_cell).ceil() as usize).max(1);
        self.head.clear();
        self.head.resize(self.cols * self.rows, NONE);
        for v in [
            &mut self.min_x,
            &mut self.min_y,
            &mut self.max_x,
            &mut self.max_y,
        ] {
            v.clear();
        }
        self.next.clear();
        self.bucket.clear();
        self.big.clear();
        self.reach = Vec2::ZERO;
        self.all_fit = true;
        self.generation += 1;
    }

    /// Obstacles indexed.
    fn len(&self) -> usize {
        self.min_x.len()
    }

    /// Empties the world and indexes `level`'s obstacles, reusing the storage.
    pub fn index_level(&mut self, level: &Level, object_size: f32) {
        self.clear(level.width, level.height, object_size);
        for o in &level.obstacles {
            self.insert(o);
        }
    }

    /// Adds an obstacle. One that does not fit (see [`obstacle_fits`]) is stored all the
    /// same and flagged in [`World::all_fit`]; the caller turns that into a named error.
    pub fn insert(&mut self, o: &Obstacle) {
        let b = o.aabb();
        let world = Aabb {
            min: Vec2::ZERO,
            max: Vec2::new(self.width, self.height),
        };
        let sound = obstacle_fits(o, &world);
        self.all_fit &= sound;
        let j = self.len() as u32;
        self.min_x.push(b.min.x);
        self.min_y.push(b.min.y);
        self.max_x.push(b.max.x);
        self.max_y.push(b.max.y);
        let half = Vec2::new(o.w, o.h) * 0.5;
        if sound && half.x <= self.cell && half.y <= self.cell {
            let cell = self.cell_of(o.center());
            self.next.push(self.head[cell]);
            self.head[cell] = j;
            self.bucket.push(cell as u32);
            self.reach = self.reach.max(half);
        } else {
            self.next.push(NONE);
            self.bucket.push(NONE);
            self.big.push(j);
        }
        self.generation += 1;
    }

    /// Moves obstacle `j` to centre `center`, its size `size` as inserted; the caller keeps
    /// it inside the world. Allocates nothing.
    pub(crate) fn move_obstacle(&mut self, j: usize, center: Vec2, size: Vec2) {
        let b = Aabb::from_center(center, size);
        (self.min_x[j], self.min_y[j]) = (b.min.x, b.min.y);
        (self.max_x[j], self.max_y[j]) = (b.max.x, b.max.y);
        let (old, new) = (self.bucket[j], self.cell_of(center) as u32);
        if old != NONE && old != new {
            // Unlink from the old bucket's list, then link at the head of the new one's.
            let j = j as u32;
            if self.head[old as usize] == j {
                self.head[old as usize] = self.next[j as usize];
            } else {
                let mut before = self.head[old as usize];
                while self.next[before as usize] != j {
                    before = self.next[before as usize];
                }
                self.next[before as usize] = self.next[j as usize];
            }
            self.next[j as usize] = self.head[new as usize];
            self.head[new as usize] = j;
            self.bucket[j as usize] = new;
        }
        self.generation += 1;
    }

    /// Every obstacle's box where it is now, in the order inserted (the level's).
    pub fn boxes(&self) -> impl ExactSizeIterator<Item = Aabb> + '_ {
        (0..self.len()).map(|j| self.aabb(j))
    }

    /// Whether every inserted obstacle fits (positive finite size, inside the world).
    pub fn all_fit(&self) -> bool {
        self.all_fit
    }

    /// Whether the world holds exactly `obstacles` of a `width`×`height` world (same count,
    /// same first and last boxes): true for a kept layout, which then needs no rebuild.
    pub fn holds(&self, obstacles: &[Obstacle], width: f32, height: f32) -> bool {
        if (self.width, self.height) != (width, height) || self.len() != obstacles.len() {
            return false;
        }
        let stored = |j: usize| Vec2::new(self.min_x[j], self.min_y[j]);
        match (obstacles.first(), obstacles.last()) {
            (Some(first), Some(last)) => {
                first.aabb().min == stored(0) && last.aabb().min == stored(self.len() - 1)
            }
            _ => true,
        }
    }

    #[inline]
    fn cell_of(&self, center: Vec2) -> usize {
        self.row(center.y) * self.cols + self.col(center.x)
    }

    #[inline]
    fn col(&self, x: f32) -> usize {
        cell_index(x * self.inv_cell, self.cols)
    }

    #[inline]
    fn row(&self, y: f32) -> usize {
        cell_index(y * self.inv_cell, self.rows)
    }

    /// The cells holding the centre of every bucketed obstacle that can touch `[lo, hi]`.
    #[inline]
    fn cells_around(&self, lo: Vec2, hi: Vec2) -> CellRange {
        let (lo, hi) = (lo - self.reach, hi + self.reach);
        (
            self.col(lo.x),
            self.col(hi.x),
            self.row(lo.y),
            self.row(hi.y),
        )
    }

    /// Calls `f` with every obstacle index of `range`'s buckets and of the big list, until
    /// `f` returns true; returns whether one did.
    #[inline]
    fn any_in(&self, range: CellRange, mut f: impl FnMut(usize) -> bool) -> bool {
        let (c0, c1, r0, r1) = range;
        for r in r0..=r1 {
            for c in c0..=c1 {
                let mut j = self.head[r * self.cols + c];
                while j != NONE {
                    if f(j as usize) {
                        return true;
                    }
                    j = self.next[j as usize];
                }
            }
        }
        self.big.iter().any(|&j| f(j as usize))
    }

    #[inline]
    fn aabb(&self, j: usize) -> Aabb {
        Aabb {
            min: Vec2::new(self.min_x[j], self.min_y[j]),
            max: Vec2::new(self.max_x[j], self.max_y[j]),
        }
    }

    /// Whether `b` strictly overlaps any obstacle.
    pub fn overlaps(&self, b: &Aabb) -> bool {
        self.any_in(self.cells_around(b.min, b.max), |j| {
            self.aabb(j).overlaps(b)
        })
    }

    /// Makes `out` hold (at least) every obstacle touching the square of half-side `reach`
    /// around `center`. Reuses `out` as it is when it was gathered for the same cells of the
    /// same obstacles.
    pub fn gather(&self, center: Vec2, reach: f32, out: &mut Nearby) {
        let r = Vec2::splat(reach);
        let range = self.cells_around(center - r, center + r);
        let key = Some((self.generation, range));
        if out.key == key {
            return;
        }
        out.key = key;
        out.clear();
        // Room for every obstacle of the level up front: growing on the rare crowded
        // spot would allocate mid-episode (the hot path allocates nothing).
        out.reserve(self.len());
        self.any_in(range, |j| {
            let b = self.aabb(j);
            out.push(b.min, b.max);
            false
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obstacle(x: f32, y: f32, w: f32, h: f32) -> Obstacle {
        Obstacle::still(Vec2::new(x, y), Vec2::new(w, h))
    }

    #[test]
    fn gather_finds_every_box_touching_the_square_once() {
        let obstacles: Vec<Obstacle> = (0..200)
            .map(|i| {
                obstacle(
                    (i * 37 % 990) as f32 + 5.0,
                    (i * 53 % 790) as f32 + 5.0,
                    10.0,
                    10.0,
                )
            })
            .chain([obstacle(500.0, 400.0, 900.0, 8.0)]) // a long wall across many cells
            .collect();
        let mut world = World::default();
        world.clear(1000.0, 800.0, 10.0);
        for o in &obstacles {
            world.insert(o);
        }
        assert!(world.all_fit());
        let mut nearby = Nearby::default();
        for (cx, cy) in [(0.0, 0.0), (500.0, 400.0), (999.0, 799.0), (123.0, 456.0)] {
            world.gather(Vec2::new(cx, cy), 60.0, &mut nearby);
            let got: Vec<(i32, i32)> = (0..nearby.len())
                .map(|j| (nearby.min_x[j] as i32, nearby.min_y[j] as i32))
                .collect();
            let mut unique = got.clone();
            unique.sort();
            unique.dedup();
            assert_eq!(unique.len(), got.len(), "no duplicates at ({cx}, {cy})");
            for b in obstacles.iter().map(|o| o.aabb()) {
                let touches = b.min.x <= cx + 60.0
                    && b.max.x >= cx - 60.0
                    && b.min.y <= cy + 60.0
                    && b.max.y >= cy - 60.0;
                if touches {
                    assert!(
                        got.contains(&(b.min.x as i32, b.min.y as i32)),
                        "({cx}, {cy})"
                    );
                }
            }
            assert!(got.len() < obstacles.len() / 4, "the broad phase prunes");
            let probe = Aabb::square(Vec2::new(cx, cy), 30.0);
            let brute = obstacles.iter().any(|o| o.aabb().overlaps(&probe));
            assert_eq!(world.overlaps(&probe), brute, "overlap at ({cx}, {cy})");
        }
    }

    #[test]
    fn a_moved_obstacle_is_found_where_it_is_and_nowhere_else() {
        let mut world = World::default();
        world.clear(1000.0, 800.0, 10.0);
        // Three in one bucket, so the mover is unlinked from the middle of its list.
        for x in [105.0, 106.0, 107.0] {
            world.insert(&obstacle(x, 105.0, 2.0, 2.0));
        }
        let probe =
            |world: &World, x: f32, y: f32| world.overlaps(&Aabb::square(Vec2::new(x, y), 4.0));
        for (x, y) in [
            (500.0, 400.0),
            (501.0, 401.0),
            (990.0, 10.0),
            (106.0, 105.0),
        ] {
            world.move_obstacle(1, Vec2::new(x, y), Vec2::splat(2.0));
            assert!(probe(&world, x, y), "at ({x}, {y})");
            let mut nearby = Nearby::default();
            world.gather(Vec2::new(x, y), 30.0, &mut nearby);
            assert!(
                nearby.overlaps_square(Vec2::new(x, y), 2.0),
                "gathered at ({x}, {y})"
            );
        }
        assert!(!probe(&world, 500.0, 400.0), "gone from where it was");
        let boxes: Vec<Aabb> = world.boxes().collect();
        assert_eq!(boxes[1], Aabb::square(Vec2::new(106.0, 105.0), 2.0));
        for x in [105.0, 107.0] {
            assert!(probe(&world, x, 105.0), "the others stay linked");
        }
    }
}
