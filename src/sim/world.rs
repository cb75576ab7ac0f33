//! The static geometry of the installed level, laid out for the step loop.
//!
//! Obstacles are stored as struct-of-arrays and bucketed into a uniform grid whose cells are
//! half a lidar range wide. A step asks for the obstacles in the cells that the square the
//! lidar can reach touches (4-5 cells a side) and gets them as [`Nearby`], a struct-of-arrays
//! copy the lidar and collision loops run over. That set only changes when the drone crosses
//! a cell border, so it is cached and rebuilt every ~20 steps, not every step: a
//! 1,000-obstacle world then costs a small factor of a 10-obstacle one.
//!
//! The grid is a bucket per cell, linked through one array, built in a single pass at each
//! install; a new level reuses the buffers and never allocates once warm.

use glam::Vec2;

use super::geometry::{Aabb, cell_index};
use super::level::{Obstacle, obstacle_sound};

const NONE: u32 = u32::MAX;

#[derive(Debug, Default)]
pub(crate) struct World {
    pub width: f32,
    pub height: f32,
    min_x: Vec<f32>,
    min_y: Vec<f32>,
    max_x: Vec<f32>,
    max_y: Vec<f32>,
    inv_cell: f32,
    cols: usize,
    rows: usize,
    /// First link of each cell's bucket, or [`NONE`].
    head: Vec<u32>,
    /// `(obstacle, next link)`: one link per cell an obstacle covers.
    links: Vec<(u32, u32)>,
    /// Per-obstacle stamp so an obstacle spanning several cells is gathered once.
    seen: Vec<u32>,
    epoch: u32,
    /// Bumped at every install so a [`Nearby`] of an older level is never reused.
    generation: u64,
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
    /// Installs `obstacles` of a `width`×`height` world; `reach` is the largest distance
    /// from the drone's centre a query will ask about (lidar range or half the drone).
    ///
    /// Returns whether every obstacle is sound: positive finite size, inside the world and
    /// clear of `keep_clear` (the drone's and the target's boxes). Checking here, in the
    /// one pass over the obstacles that installing needs anyway, keeps validation of every
    /// reset's level nearly free; the caller produces the detailed error when it fails.
    pub fn install(
        &mut self,
        width: f32,
        height: f32,
        obstacles: &[Obstacle],
        reach: f32,
        keep_clear: [Aabb; 2],
    ) -> bool {
        self.width = width;
        self.height = height;
        self.generation += 1;
        self.inv_cell = 1.0 / (reach / 2.0).max(1.0);
        self.cols = ((width * self.inv_cell).ceil() as usize).max(1);
        self.rows = ((height * self.inv_cell).ceil() as usize).max(1);
        self.head.clear();
        self.head.resize(self.cols * self.rows, NONE);
        self.links.clear();
        for v in [
            &mut self.min_x,
            &mut self.min_y,
            &mut self.max_x,
            &mut self.max_y,
        ] {
            v.clear();
        }
        let world = Aabb {
            min: Vec2::ZERO,
            max: Vec2::new(width, height),
        };
        let mut sound = true;
        for (j, o) in obstacles.iter().enumerate() {
            let b = o.aabb();
            sound &= obstacle_sound(o, &world, &keep_clear);
            self.min_x.push(b.min.x);
            self.min_y.push(b.min.y);
            self.max_x.push(b.max.x);
            self.max_y.push(b.max.y);
            for r in self.row(b.min.y)..=self.row(b.max.y) {
                for c in self.col(b.min.x)..=self.col(b.max.x) {
                    let cell = r * self.cols + c;
                    self.links.push((j as u32, self.head[cell]));
                    self.head[cell] = (self.links.len() - 1) as u32;
                }
            }
        }
        self.seen.clear();
        self.seen.resize(obstacles.len(), 0);
        self.epoch = 0;
        sound
    }

    fn col(&self, x: f32) -> usize {
        cell_index(x * self.inv_cell, self.cols)
    }

    fn row(&self, y: f32) -> usize {
        cell_index(y * self.inv_cell, self.rows)
    }

    /// Whether `b` strictly overlaps any installed obstacle.
    pub fn overlaps_box(&self, b: &Aabb) -> bool {
        for r in self.row(b.min.y)..=self.row(b.max.y) {
            for c in self.col(b.min.x)..=self.col(b.max.x) {
                let mut link = self.head[r * self.cols + c];
                while link != NONE {
                    let (j, next) = self.links[link as usize];
                    link = next;
                    let j = j as usize;
                    let o = Aabb {
                        min: Vec2::new(self.min_x[j], self.min_y[j]),
                        max: Vec2::new(self.max_x[j], self.max_y[j]),
                    };
                    if o.overlaps(b) {
                        return true;
                    }
                }
            }
        }
        false
    }

    /// Makes `out` hold (at least) every obstacle touching the square of half-side `reach`
    /// around `center`: all obstacles of the cells that square touches. Reuses `out` as it
    /// is when it was gathered for the same cells of the same level.
    pub fn gather(&mut self, center: Vec2, reach: f32, out: &mut Nearby) {
        let (lo, hi) = (center - Vec2::splat(reach), center + Vec2::splat(reach));
        let range = (
            self.col(lo.x),
            self.col(hi.x),
            self.row(lo.y),
            self.row(hi.y),
        );
        let key = Some((self.generation, range));
        if out.key == key {
            return;
        }
        out.key = key;
        out.clear();
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.seen.fill(0);
            self.epoch = 1;
        }
        let (c0, c1, r0, r1) = range;
        for r in r0..=r1 {
            for c in c0..=c1 {
                let mut link = self.head[r * self.cols + c];
                while link != NONE {
                    let (j, next) = self.links[link as usize];
                    link = next;
                    let j = j as usize;
                    if self.seen[j] != self.epoch {
                        self.seen[j] = self.epoch;
                        out.push(
                            Vec2::new(self.min_x[j], self.min_y[j]),
                            Vec2::new(self.max_x[j], self.max_y[j]),
                        );
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obstacle(x: f32, y: f32, w: f32, h: f32) -> Obstacle {
        Obstacle { x, y, w, h }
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
        let clear = Aabb::square(Vec2::splat(-100.0), 1.0);
        world.install(1000.0, 800.0, &obstacles, 60.0, [clear, clear]);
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
        }
    }
}
