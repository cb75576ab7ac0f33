//! How far the drone must fly to reach the target, going round obstacles: the geodesic
//! distance, flooded once per level from the target over the occupancy [`Lattice`]. The
//! `geodesic` reward's potential and the oracle's plan read it.
//!
//! The flood ([`super::flood`]) is Dijkstra's over the eight neighbours of each node (a
//! diagonal only where both nodes beside it are free, so it reaches exactly the nodes the
//! feasibility check does), from every goal node at once.
//! Between nodes the field is the shortest continuation through a nearby node,
//! `D(n) + |p − n|`, so it is continuous and falls along every path to the target.

use glam::Vec2;

use super::Level;
use super::feasible::{Feasibility, PITCH};
use super::flood::{Flood, STRAIGHT, UNREACHED};
use super::lattice::Lattice;

/// The largest lattice flooded: a 4,000 px square world at [`PITCH`]. Larger worlds are
/// flooded at a coarser pitch (a gap narrower than it may then read as closed).
const MAX_FIELD_NODES: f64 = 1_000_000.0;
/// Nodes either side of a point's cell that [`DistanceField::distance`] looks through: a
/// drone flying clear of every obstacle has a free node within two pitches.
const LOOKUP_RADIUS: i32 = 2;

pub struct DistanceField {
    lattice: Lattice,
    /// Px to the nearest goal node along the lattice; infinite where none is reachable.
    distance: Vec<f32>,
}

impl std::fmt::Debug for DistanceField {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DistanceField")
            .field("pitch", &self.lattice.pitch)
            .field("nodes", &self.distance.len())
            .finish()
    }
}

impl DistanceField {
    /// Floods `level` for a drone and target of `params`' sizes.
    pub fn new(level: &Level, params: &Feasibility) -> DistanceField {
        let mut pitch = params.resolution.unwrap_or(PITCH);
        let nodes = Lattice::node_count(level, params.drone_size, pitch);
        if nodes > MAX_FIELD_NODES {
            pitch *= (nodes / MAX_FIELD_NODES).sqrt().ceil() as f32;
        }
        let lattice = Lattice::new(level, params.drone_size, pitch);
        let target = level.target_position();
        let cost = flood(&lattice, |node| {
            lattice.is_goal(node, target, params.drone_size, params.target_size)
        });
        let unit = pitch / STRAIGHT as f32;
        let distance = cost
            .into_iter()
            .map(|c| {
                if c == UNREACHED {
                    f32::INFINITY
                } else {
                    c as f32 * unit
                }
            })
            .collect();
        DistanceField { lattice, distance }
    }

    /// The lattice pitch the field was flooded at, in px.
    pub fn pitch(&self) -> f32 {
        self.lattice.pitch
    }

    /// Px the drone's centre at `p` must still fly to touch the target, or `None` where no
    /// reachable node is near (inside an obstacle, or cut off from the target).
    pub fn distance(&self, p: Vec2) -> Option<f32> {
        let (ci, cj) = self.lattice.cell_of(p);
        let mut best = f32::INFINITY;
        for j in cj - LOOKUP_RADIUS + 1..=cj + LOOKUP_RADIUS {
            for i in ci - LOOKUP_RADIUS + 1..=ci + LOOKUP_RADIUS {
                if self.lattice.free(i, j) {
                    let d = self.distance[self.lattice.index(i, j)];
                    best = best.min(d + self.lattice.position((i, j)).distance(p));
                }
            }
        }
        best.is_finite().then_some(best)
    }
}

/// Each node's cost to the nearest free `goal` node over the eight moves of [`flood`]'s
/// grid (so it reaches exactly the nodes the feasibility check does), [`UNREACHED`] where
/// none is reachable; in lattice index order.
fn flood(lattice: &Lattice, goal: impl Fn((i32, i32)) -> bool) -> Vec<u32> {
    let (free, width) = lattice.padded_free();
    let (cols, rows) = lattice.shape();
    let mut goals = Vec::new();
    for r in 0..rows {
        for c in 0..cols {
            let at = (r + 1) * width + c + 1;
            if free[at] && goal(lattice.node_at(c, r)) {
                goals.push(at);
            }
        }
    }
    let mut flood = Flood::default();
    flood.run(&free, width, goals);
    (0..rows)
        .flat_map(|r| {
            let start = (r + 1) * width + 1;
            flood.cost()[start..start + cols].to_vec()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::level::flood::DIAGONAL;
    use crate::level::walled_test_level;

    fn level(obstacles: bool) -> Level {
        let mut level = walled_test_level(60.0);
        if !obstacles {
            level.obstacles.clear();
        }
        level
    }

    #[test]
    fn in_the_open_it_is_the_straight_distance_less_the_reach() {
        let open = level(false);
        let field = DistanceField::new(&open, &Feasibility::default());
        let d = field.distance(open.drone_position()).unwrap();
        // 300 px apart, success 32 px short of the centre; the lattice may add a pitch.
        assert!((268.0..=272.0 + PITCH).contains(&d), "{d}");
        assert_eq!(field.distance(open.target_position()), Some(0.0));
    }

    #[test]
    fn a_wall_is_flown_round_and_a_closed_one_is_not_flown_at_all() {
        let walled = level(true);
        let field = DistanceField::new(&walled, &Feasibility::default());
        let start = walled.drone_position();
        let d = field.distance(start).unwrap();
        // Over the wall's top (centres above y = 44) and down again: far longer than
        // the 268 px of open flight.
        assert!(d > 340.0, "{d}");
        // Falls along the path the feasibility check finds.
        let path = super::super::shortest_path(&walled, &Feasibility::default()).unwrap();
        let along: Vec<f32> = path.iter().map(|&p| field.distance(p).unwrap()).collect();
        assert!(along.windows(2).all(|w| w[1] <= w[0] + 1e-3), "{along:?}");
        let closed = walled_test_level(0.0);
        let field = DistanceField::new(&closed, &Feasibility::default());
        assert_eq!(field.distance(closed.drone_position()), None);
        assert!(field.distance(closed.target_position()).is_some());
    }

    /// The flood the padded one replaced: Dijkstra on a binary heap over (column, row)
    /// pairs, checked at every move.
    fn reference_flood(lattice: &Lattice, goal: impl Fn((i32, i32)) -> bool) -> Vec<u32> {
        use std::cmp::Reverse;
        let mut cost = vec![u32::MAX; lattice.len()];
        let mut heap = std::collections::BinaryHeap::new();
        for (index, c) in cost.iter_mut().enumerate() {
            let (i, j) = lattice.node(index);
            if lattice.free(i, j) && goal((i, j)) {
                *c = 0;
                heap.push(Reverse((0, index)));
            }
        }
        while let Some(Reverse((at, index))) = heap.pop() {
            if at != cost[index] {
                continue;
            }
            let (i, j) = lattice.node(index);
            for (di, dj) in [
                (1, 0),
                (-1, 0),
                (0, 1),
                (0, -1),
                (1, 1),
                (1, -1),
                (-1, 1),
                (-1, -1),
            ] {
                let straight = di == 0 || dj == 0;
                if !lattice.free(i + di, j + dj)
                    || !(straight || (lattice.free(i + di, j) && lattice.free(i, j + dj)))
                {
                    continue;
                }
                let next = lattice.index(i + di, j + dj);
                let through = at + if straight { STRAIGHT } else { DIAGONAL };
                if through < cost[next] {
                    cost[next] = through;
                    heap.push(Reverse((through, next)));
                }
            }
        }
        cost
    }

    #[test]
    fn the_flood_is_dijkstras_on_every_family() {
        use crate::config::{Family, GeneratorConfig, Structure};
        let mut compared = 0;
        for family in [
            Family::Squares,
            Family::Walls,
            Family::Rooms,
            Family::Traps,
            Family::Maze,
        ] {
            let generator = GeneratorConfig {
                structure: Structure {
                    family,
                    ..Structure::default()
                },
                obstacles: 12,
                ..GeneratorConfig::default()
            };
            for seed in 0..6 {
                let Ok(level) = crate::level::generate_structured(&generator, seed) else {
                    continue;
                };
                let params = Feasibility::default();
                let lattice = Lattice::new(&level, params.drone_size, PITCH);
                let target = level.target_position();
                let goal = |n| lattice.is_goal(n, target, params.drone_size, params.target_size);
                let padded = flood(&lattice, goal);
                assert_eq!(
                    padded,
                    reference_flood(&lattice, goal),
                    "{family} seed {seed}"
                );
                assert!(
                    padded.iter().any(|&c| c > 0 && c < u32::MAX),
                    "something flooded"
                );
                compared += 1;
            }
        }
        assert!(compared >= 20, "{compared} levels compared");
    }

    #[test]
    fn inside_an_obstacle_there_is_no_distance() {
        let walled = level(true);
        let field = DistanceField::new(&walled, &Feasibility::default());
        assert_eq!(field.distance(Vec2::new(200.0, 250.0)), None);
    }
}
