//! Can the drone reach the target at all? A* (the `pathfinding` crate) over the occupancy
//! [`Lattice`] of drone centres, whose edges are collision-free, so the check is
//! conservative by at most half a pitch of clearance.
//!
//! The answer is the lattice of pitch [`PITCH`]'s. Large worlds are searched first on a
//! coarse lattice, a multiple of it: its nodes are nodes of the fine one and its free nodes
//! are free there too, so a coarse path is a fine path and settles "feasible" fast; only
//! when none is found does the fine lattice decide. A lattice too large to search (a pitch
//! set finer than the bounds allow for) gives [`Verdict::Undecided`], never a guess.
//!
//! Moving obstacles are decided around: a path round the whole box each one sweeps is
//! feasible at any instant; with none, the still obstacles alone decide "infeasible", and
//! where only they leave a way, the motion might block it at every instant or never, which
//! the check does not tell apart ([`Undecided::Motion`]).

use glam::Vec2;
use pathfinding::prelude::astar;

use super::Level;
use super::lattice::{Lattice, MOVES};
use crate::bounds::{MAX_WORLD_SIDE, MIN_OBJECT_SIZE};
use crate::config::DEFAULT_OBJECT_SIZE;

/// The lattice pitch that defines feasibility, in px; finer than [`MIN_OBJECT_SIZE`], so
/// the goal test cannot step over a target.
pub const PITCH: f32 = 4.0;
const _: () = assert!(PITCH <= MIN_OBJECT_SIZE);
/// Nodes of the largest lattice searched: a world of [`MAX_WORLD_SIDE`] squared at
/// [`PITCH`] (250 MB of search state at worst, a maze filling the whole world).
const MAX_NODES: f64 = ((MAX_WORLD_SIDE / PITCH + 1.0) * (MAX_WORLD_SIDE / PITCH + 1.0)) as f64;
/// Lattices larger than this are first searched at a coarser pitch.
const COARSE_NODES: f64 = 250_000.0;

/// Parameters of the feasibility check.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Feasibility {
    pub drone_size: f32,
    pub target_size: f32,
    /// Lattice pitch in px; `None` is [`PITCH`].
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
}

/// The check's answer.
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    /// A collision-free path, as drone centres in px (the app draws it as an overlay).
    Feasible(Vec<Vec2>),
    Infeasible,
    Undecided(Undecided),
}

/// Why the check does not decide.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Undecided {
    /// The lattice would be too large to search.
    TooLarge,
    /// The still obstacles leave a way, which moving ones may block.
    Motion,
}

impl Undecided {
    /// Why, in words.
    pub fn reason(self) -> &'static str {
        match self {
            Undecided::TooLarge => "the lattice is too large to search",
            Undecided::Motion => {
                "the still obstacles leave a way, but moving ones sweep across every one"
            }
        }
    }
}

impl Verdict {
    pub fn is_feasible(&self) -> bool {
        matches!(self, Verdict::Feasible(_))
    }
}

/// Decides whether the drone can fly from its start to the target.
pub fn check(level: &Level, params: &Feasibility) -> Verdict {
    let Some([still, swept]) = level.still_and_swept() else {
        return check_still(level, params);
    };
    // The swept boxes hold the still ones, so a way round them is a way round the rest.
    match check_still(&swept, params) {
        Verdict::Feasible(path) => Verdict::Feasible(path),
        _ => match check_still(&still, params) {
            Verdict::Feasible(_) => Verdict::Undecided(Undecided::Motion),
            verdict => verdict,
        },
    }
}

/// [`check`] of a level whose obstacles stand still (any motion is ignored).
fn check_still(level: &Level, params: &Feasibility) -> Verdict {
    let pitch = params.resolution.unwrap_or(PITCH);
    let nodes = Lattice::node_count(level, params.drone_size, pitch);
    if nodes > COARSE_NODES {
        let factor = (nodes / COARSE_NODES).sqrt().ceil() as f32;
        if let Some(path) = search(level, params, pitch * factor) {
            return Verdict::Feasible(path);
        }
    }
    if nodes > MAX_NODES {
        return Verdict::Undecided(Undecided::TooLarge);
    }
    search(level, params, pitch).map_or(Verdict::Infeasible, Verdict::Feasible)
}

/// Whether a drone of the default object size can fly from its start to the target.
pub fn feasible(level: &Level) -> bool {
    feasible_with(level, &Feasibility::default())
}

/// Whether the check finds a path (an undecided level is not known to be feasible).
pub fn feasible_with(level: &Level, params: &Feasibility) -> bool {
    check(level, params).is_feasible()
}

/// The path [`check`] found, if it found one.
pub fn shortest_path(level: &Level, params: &Feasibility) -> Option<Vec<Vec2>> {
    match check(level, params) {
        Verdict::Feasible(path) => Some(path),
        Verdict::Infeasible | Verdict::Undecided(_) => None,
    }
}

/// The shortest path on the lattice of `pitch` from the drone's start to the first node
/// that touches the target, as drone centres in px, or `None` if there is none.
fn search(level: &Level, params: &Feasibility, pitch: f32) -> Option<Vec<Vec2>> {
    let lattice = Lattice::new(level, params.drone_size, pitch);
    let target = level.target_position();
    let reach = (params.drone_size + params.target_size) / 2.0;
    let goal = |n| lattice.is_goal(n, target, params.drone_size, params.target_size);
    let path = if lattice.len() as f64 > COARSE_NODES {
        lattice.breadth_first(goal)?
    } else {
        let (path, _cost) = astar(
            &(0i32, 0i32),
            |&(i, j)| {
                MOVES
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
            |&n| goal(n),
        )?;
        path
    };
    Some(path.into_iter().map(|n| lattice.position(n)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Aabb;
    use crate::level::{DroneStart, Motion, Obstacle, PathEnd, TargetSpec, walled_test_level};

    /// The wall with a 48 px gap at the top, or closed.
    fn walled(gap: bool) -> Level {
        walled_test_level(if gap { 48.0 } else { 0.0 })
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

    /// A `side`×`side` world, the drone at the left and the target at the right, with walls
    /// across it at `walls` (x, gap's top y, gap height; a gap of 0 closes it).
    fn wide(side: f32, walls: &[(f32, f32, f32)]) -> Level {
        let mut obstacles = Vec::new();
        for &(x, gap_y, gap) in walls {
            let (below, above) = (gap_y, side - gap_y - gap);
            for (y0, h) in [(0.0, below), (gap_y + gap, above)] {
                if h > 0.0 {
                    obstacles.push(Obstacle::still(
                        Vec2::new(x, y0 + h / 2.0),
                        Vec2::new(16.0, h),
                    ));
                }
            }
        }
        Level {
            width: side,
            height: side,
            drone: DroneStart {
                x: 40.0,
                y: side / 2.0,
                angle_deg: 0.0,
            },
            target: TargetSpec {
                x: side - 40.0,
                y: side / 2.0,
            },
            obstacles,
            conditions: None,
        }
    }

    #[test]
    fn breadth_first_finds_paths_as_short_as_a_stars() {
        let params = Feasibility::default();
        for level in [
            walled(true),
            walled(false),
            wide(800.0, &[(400.0, 30.0, 70.0)]),
        ] {
            let lattice = Lattice::new(&level, params.drone_size, PITCH);
            let target = level.target_position();
            let goal = |n| lattice.is_goal(n, target, 32.0, 32.0);
            let bfs = lattice.breadth_first(goal).map(|p| p.len());
            let a_star = search(&level, &params, PITCH).map(|p| p.len());
            assert_eq!(bfs, a_star);
        }
    }

    #[test]
    fn the_largest_worlds_are_decided_right() {
        // The case: a huge world holding one wall used to coarsen its lattice past
        // the goal's reach and answer "infeasible".
        let one_wall = wide(MAX_WORLD_SIDE, &[(5000.0, 100.0, 64.0)]);
        one_wall.validate(32.0).unwrap();
        assert!(check(&one_wall, &Feasibility::default()).is_feasible());
        // A gap of 24 px lets no 32 px drone through: the coarse search finds nothing and
        // the fine lattice says so.
        let closed = wide(MAX_WORLD_SIDE, &[(5000.0, 100.0, 24.0)]);
        assert_eq!(check(&closed, &Feasibility::default()), Verdict::Infeasible);
    }

    #[test]
    fn a_lattice_too_large_to_search_is_undecided() {
        let closed = wide(4000.0, &[(2000.0, 100.0, 24.0)]);
        let fine = Feasibility {
            resolution: Some(0.25),
            ..Feasibility::default()
        };
        assert_eq!(
            check(&closed, &fine),
            Verdict::Undecided(Undecided::TooLarge)
        );
        // Open, the coarse pass still finds the way.
        let open = wide(4000.0, &[(2000.0, 100.0, 64.0)]);
        assert!(check(&open, &fine).is_feasible());
    }

    /// `level` with an 8×8 obstacle at `(x, y)` sliding to `to`.
    fn with_mover(mut level: Level, (x, y): (f32, f32), to: (f32, f32)) -> Level {
        level.obstacles.push(Obstacle {
            motion: Some(Motion {
                to: PathEnd { x: to.0, y: to.1 },
                speed: 0.3,
            }),
            ..Obstacle::still(Vec2::new(x, y), Vec2::splat(8.0))
        });
        level.to_draft().build_for(32.0).unwrap()
    }

    #[test]
    fn moving_obstacles_are_decided_round_or_left_undecided() {
        let params = Feasibility::default();
        // A door sliding across the wall's only gap: the still part has a way, which the
        // door may block at any instant.
        let door = with_mover(walled(true), (200.0, 4.0), (200.0, 44.0));
        assert_eq!(check(&door, &params), Verdict::Undecided(Undecided::Motion));
        // A patrol in the open far from the gap: the way round its path is feasible.
        let patrol = with_mover(walled(true), (300.0, 280.0), (380.0, 280.0));
        let path = shortest_path(&patrol, &params).unwrap();
        let swept = patrol.obstacles[1].swept();
        assert!(
            path.iter()
                .all(|&p| !Aabb::square(p, 32.0).overlaps(&swept))
        );
        // The still part alone is closed: nothing that moves can open it.
        let closed = with_mover(walled(false), (300.0, 280.0), (380.0, 280.0));
        assert_eq!(check(&closed, &params), Verdict::Infeasible);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(8))]

        /// On large sparse worlds, the coarse-then-fine check answers as the fine lattice
        /// alone does.
        #[test]
        fn the_coarse_pass_never_changes_the_answer(
            side in 2100.0f32..3000.0,
            walls in proptest::collection::vec((0.1f32..0.9, 0.0f32..0.95, 0.0f32..80.0), 0..5),
        ) {
            let walls: Vec<(f32, f32, f32)> = walls
                .into_iter()
                .map(|(x, y, gap)| (100.0 + x * (side - 200.0), y * (side - 80.0), gap.floor()))
                .collect();
            let level = wide(side, &walls);
            let params = Feasibility::default();
            let fine = search(&level, &params, PITCH).is_some();
            proptest::prop_assert_eq!(check(&level, &params).is_feasible(), fine);
            proptest::prop_assert!(!matches!(check(&level, &params), Verdict::Undecided(_)));
        }
    }
}
