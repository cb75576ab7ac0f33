//! The occupancy lattice of drone centres that the feasibility check searches and the
//! geodesic distance field floods.
//!
//! The lattice of pitch `r` is anchored at the drone's start, so the start is a node. A
//! node is free when the drone's box, inflated by `r/2`, overlaps no obstacle: the union of
//! two such inflated boxes one step apart covers the whole box swept between them (along an
//! axis or a diagonal), so every edge between free nodes is collision-free, not just its
//! nodes. A node is a goal when the drone's box there overlaps the target's (the
//! simulator's success test).

use glam::Vec2;

use super::Level;

/// The lattice and its occupancy.
pub(super) struct Lattice {
    origin: Vec2,
    pub(super) pitch: f32,
    i_min: i32,
    j_min: i32,
    cols: i32,
    rows: i32,
    blocked: Vec<bool>,
}

/// The four moves between neighbouring nodes.
pub(super) const MOVES: [(i32, i32); 4] = [(1, 0), (-1, 0), (0, 1), (0, -1)];

/// The node index range of one axis: drone centres at least `half` inside `[0, extent]`,
/// on the lattice of `pitch` through `origin` (which is always in it).
fn axis(origin: f32, extent: f32, half: f32, pitch: f32) -> (f64, f64) {
    let lo = f64::from(((half - origin) / pitch).ceil());
    let hi = f64::from(((extent - half - origin) / pitch).floor());
    (lo.min(0.0), hi.max(0.0))
}

impl Lattice {
    /// How many nodes the lattice of `pitch` has (as a float: huge for a tiny pitch).
    pub(super) fn node_count(level: &Level, drone_size: f32, pitch: f32) -> f64 {
        let half = drone_size / 2.0;
        let origin = level.drone_position();
        let (i_min, i_max) = axis(origin.x, level.width, half, pitch);
        let (j_min, j_max) = axis(origin.y, level.height, half, pitch);
        (i_max - i_min + 1.0) * (j_max - j_min + 1.0)
    }

    /// The lattice of `pitch` for a drone of side `drone_size`; callers keep its node count
    /// within what they can afford ([`Lattice::node_count`]).
    pub(super) fn new(level: &Level, drone_size: f32, pitch: f32) -> Lattice {
        let origin = level.drone_position();
        let half = drone_size / 2.0;
        let (i_min, i_max) = axis(origin.x, level.width, half, pitch);
        let (j_min, j_max) = axis(origin.y, level.height, half, pitch);
        let (i_min, j_min) = (i_min as i32, j_min as i32);
        let cols = i_max as i32 - i_min + 1;
        let rows = j_max as i32 - j_min + 1;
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

    pub(super) fn len(&self) -> usize {
        self.blocked.len()
    }

    /// Whether each node is free, row by row inside a border of blocked nodes, and the
    /// padded rows' width: a node's eight neighbours are then fixed index offsets that
    /// never leave the grid. Padded index `(r + 1) · width + c + 1` is lattice index
    /// `r · cols + c`.
    pub(super) fn padded_free(&self) -> (Vec<bool>, usize) {
        let (cols, rows) = (self.cols as usize, self.rows as usize);
        let width = cols + 2;
        let mut free = vec![false; width * (rows + 2)];
        for (r, row) in self.blocked.chunks_exact(cols).enumerate() {
            let start = (r + 1) * width + 1;
            for (cell, &blocked) in free[start..start + cols].iter_mut().zip(row) {
                *cell = !blocked;
            }
        }
        (free, width)
    }

    /// The node in column `col`, row `row` (from the lattice's corner).
    pub(super) fn node_at(&self, col: usize, row: usize) -> (i32, i32) {
        (col as i32 + self.i_min, row as i32 + self.j_min)
    }

    /// The lattice's columns and rows.
    pub(super) fn shape(&self) -> (usize, usize) {
        (self.cols as usize, self.rows as usize)
    }

    pub(super) fn index(&self, i: i32, j: i32) -> usize {
        ((j - self.j_min) * self.cols + (i - self.i_min)) as usize
    }

    /// The node of a flat index.
    pub(super) fn node(&self, index: usize) -> (i32, i32) {
        let (row, col) = (index / self.cols as usize, index % self.cols as usize);
        (col as i32 + self.i_min, row as i32 + self.j_min)
    }

    pub(super) fn position(&self, node: (i32, i32)) -> Vec2 {
        self.origin + Vec2::new(node.0 as f32, node.1 as f32) * self.pitch
    }

    /// The node whose cell holds `p` (rounded down), which may lie off the lattice.
    pub(super) fn cell_of(&self, p: Vec2) -> (i32, i32) {
        let at = ((p - self.origin) / self.pitch).floor();
        (at.x as i32, at.y as i32)
    }

    pub(super) fn free(&self, i: i32, j: i32) -> bool {
        i >= self.i_min
            && j >= self.j_min
            && i < self.i_min + self.cols
            && j < self.j_min + self.rows
            && !self.blocked[self.index(i, j)]
    }

    /// Whether a drone of `drone_size` at `node` overlaps a target of `target_size`.
    pub(super) fn is_goal(
        &self,
        node: (i32, i32),
        target: Vec2,
        drone_size: f32,
        target_size: f32,
    ) -> bool {
        let reach = (drone_size + target_size) / 2.0;
        let d = (self.position(node) - target).abs();
        d.x < reach && d.y < reach
    }

    /// Breadth-first search in flat arrays: every move costs the same, so the first goal
    /// reached is a nearest one. Used for the large lattices, where A* over `pathfinding`'s
    /// hash maps is the hot path: a 10,000 px world whose only gap is far from the straight
    /// line took it 23 s and 284 MB (`level check`, dev build); this search, 1.1 s and 50 MB.
    pub(super) fn breadth_first(
        &self,
        goal: impl Fn((i32, i32)) -> bool,
    ) -> Option<Vec<(i32, i32)>> {
        const UNSEEN: u32 = u32::MAX;
        let mut parent = vec![UNSEEN; self.blocked.len()];
        let start = self.index(0, 0);
        parent[start] = start as u32;
        let mut queue = std::collections::VecDeque::from([start as u32]);
        while let Some(current) = queue.pop_front() {
            let (i, j) = self.node(current as usize);
            if goal((i, j)) {
                let mut path = vec![(i, j)];
                let mut at = current as usize;
                while parent[at] as usize != at {
                    at = parent[at] as usize;
                    path.push(self.node(at));
                }
                path.reverse();
                return Some(path);
            }
            for (di, dj) in MOVES {
                let (a, b) = (i + di, j + dj);
                if self.free(a, b) {
                    let next = self.index(a, b);
                    if parent[next] == UNSEEN {
                        parent[next] = current;
                        queue.push_back(next as u32);
                    }
                }
            }
        }
        None
    }
}
