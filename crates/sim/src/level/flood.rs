//! Dial's shortest-path flood over a grid of nodes padded with blocked ones: the geodesic
//! [`super::DistanceField`] of a level and the fused map's planner
//! ([`crate::map::Planner`]) both run it.
//!
//! The moves are the eight neighbours of a node, a diagonal only where both nodes beside it
//! are free (so the drone's box never cuts a blocked corner), a straight move costing
//! [`STRAIGHT`] and a diagonal [`DIAGONAL`] (√2 to 1 %). With integer costs the open set is
//! a ring of 8 buckets, one per cost mod 8, and the flood is linear. A binary heap of float
//! costs took 1.1 ms to flood env 2.2 (400×320, 6,600 nodes), 91 % of a geodesic
//! `bench sim --envs 64` in release. On the padded grid every move is a fixed index offset
//! with no bounds check or division: 30 % of a geodesic PPO run on fresh levels went to
//! the flood on (column, row) pairs, and this form is exact all the same (an integer
//! shortest path does not depend on the order nodes are settled in: BENCHMARKS.md, "Every
//! core").

/// The integer cost of a straight move; a diagonal costs [`DIAGONAL`].
pub(crate) const STRAIGHT: u32 = 5;
pub(crate) const DIAGONAL: u32 = 7;
/// The cost of a node no goal reaches.
pub(crate) const UNREACHED: u32 = u32::MAX;
const BUCKETS: usize = DIAGONAL as usize + 1;

/// Calls `visit` with each move out of `node` on a padded grid of rows `width` long where
/// `free` says which nodes are free: the neighbour's index and the move's cost. A closure
/// over plain loops: an iterator chain of the same moves made the flood 1.8× slower
/// (`bench sim --reward geodesic`; BENCHMARKS.md, "Memory the sensors build").
#[inline(always)]
pub(crate) fn for_each_move(
    free: &[bool],
    width: usize,
    node: usize,
    mut visit: impl FnMut(usize, u32),
) {
    let w = width as isize;
    let node = node as isize;
    for offset in [1, -1, w, -w] {
        let next = (node + offset) as usize;
        if free[next] {
            visit(next, STRAIGHT);
        }
    }
    // Each diagonal with the two straight moves beside it.
    for (di, dj) in [(1, w), (1, -w), (-1, w), (-1, -w)] {
        let next = (node + di + dj) as usize;
        if free[(node + di) as usize] && free[(node + dj) as usize] && free[next] {
            visit(next, DIAGONAL);
        }
    }
}

/// A flood's costs and its bucket ring, kept between floods so that flooding again
/// allocates nothing once the grid's size has been seen.
#[derive(Clone, Debug, Default)]
pub(crate) struct Flood {
    cost: Vec<u32>,
    buckets: [Vec<u32>; BUCKETS],
}

impl Flood {
    /// Each node's cost to the nearest of `goals` (padded indices of free nodes) over the
    /// free nodes of `free`, rows of `width` bordered by blocked nodes; [`UNREACHED`] where
    /// none is reachable.
    pub(crate) fn run(
        &mut self,
        free: &[bool],
        width: usize,
        goals: impl IntoIterator<Item = usize>,
    ) {
        // Locals, not fields, in the loop: through `self` the flood ran slower
        // (BENCHMARKS.md, "Memory the sensors build").
        let mut cost = std::mem::take(&mut self.cost);
        let mut buckets = std::mem::take(&mut self.buckets);
        cost.clear();
        cost.resize(free.len(), UNREACHED);
        for bucket in buckets.iter_mut() {
            bucket.clear();
        }
        for goal in goals {
            cost[goal] = 0;
            buckets[0].push(goal as u32);
        }
        let mut pending: usize = buckets[0].len();
        let mut at = 0u32;
        while pending > 0 {
            let bucket = std::mem::take(&mut buckets[at as usize % BUCKETS]);
            pending -= bucket.len();
            for &node in &bucket {
                // A node queued again at a lower cost left its stale entry behind.
                if cost[node as usize] != at {
                    continue;
                }
                for_each_move(free, width, node as usize, |next, step| {
                    let through = at + step;
                    if through < cost[next] {
                        cost[next] = through;
                        buckets[through as usize % BUCKETS].push(next as u32);
                        pending += 1;
                    }
                });
            }
            // Keep the bucket's allocation for the next round of costs.
            let slot = &mut buckets[at as usize % BUCKETS];
            if slot.is_empty() {
                *slot = bucket;
                slot.clear();
            }
            at += 1;
        }
        self.cost = cost;
        self.buckets = buckets;
    }

    /// The last flood's costs, by padded index.
    pub(crate) fn cost(&self) -> &[u32] {
        &self.cost
    }
}
