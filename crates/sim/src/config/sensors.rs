//! What the drone senses (thesis 3.2.3): the lidar, the target sensor, and the observation
//! the agent reads, with its layout written down once.

use serde::{Deserialize, Serialize};

use super::ObservationLayout;
use super::choice::{Choice, named_choice};

/// Positions the stuck test and the spread reading look back over. At the 2 px/step
/// minimum speed, 32 steps of straight flight in any direction spread more than
/// [`STUCK_RADIUS`], so only hovering, circling and dithering are penalised. A multiple of
/// 8 so the sums over it vectorise.
pub const STUCK_WINDOW: usize = 32;
/// Mean absolute deviation (px) under which the drone counts as stuck (eq. 4.3).
pub const STUCK_RADIUS: f32 = 7.0;
/// What the `lidar_stuck` observation divides the spread by, so that stuck reads under 0.5.
pub const SPREAD_SCALE: f32 = 2.0 * STUCK_RADIUS;

/// How far along the planner's path (px) its waypoint lies ([`StateType::LidarMapWaypoint`]):
/// the lidar's reach, a little over one drone.
pub const WAYPOINT_LOOKAHEAD: f32 = 40.0;

/// Cells a side of the map patch ([`MapView::Patch`]), centred on the drone.
pub const MAP_PATCH_SIDE: usize = 9;
/// A patch cell's side, px: half a drone, so that any gap the drone fits through holds a
/// whole patch cell, which reads free (a cell reads occupied if any part of it is).
pub const MAP_PATCH_CELL: f32 = 16.0;

/// What a lidar reading measures along its ray.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LidarMode {
    /// The thesis's lidar: the distance from the drone's centre to the first obstacle or
    /// wall.
    Ray,
    /// How far the drone can fly along the ray before its box touches an obstacle or a
    /// wall, plus half its side, so that an obstacle dead ahead of an axis-aligned drone
    /// reads the same as [`LidarMode::Ray`] (and the reward's laser term keeps its scale).
    ///
    /// Why: collisions are axis-aligned boxes (thesis 3.2.1), so the drone's box does not
    /// turn with its heading, but its rays do. Flying diagonally, a corner of the box
    /// reaches up to 6.6 px further out than a centre ray suggests, and almost every crash
    /// of trained `Ray` agents was such a corner clipping an obstacle beside or just
    /// behind the drone while the ray towards it still read 20–30 px. The swept reading is
    /// the free flight distance itself. Agents trained with it crash about half as often
    /// (BENCHMARKS.md, "The swept lidar").
    #[default]
    Swept,
}

impl Choice for LidarMode {
    const ALL: &'static [Self] = &[LidarMode::Swept, LidarMode::Ray];
    const WHAT: &'static str = "lidar mode";

    fn name(self) -> &'static str {
        match self {
            LidarMode::Ray => "ray",
            LidarMode::Swept => "swept",
        }
    }
}
named_choice!(LidarMode);

/// How the `lidar_map` states read the fused map.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MapView {
    /// `map_rays` rays cast all round the drone from its heading, each how far the first
    /// cell seen occupied lies along it ÷ `map_range`: unknown counts as free.
    #[default]
    Rays,
    /// A [`MAP_PATCH_SIDE`]² egocentric patch of [`MAP_PATCH_CELL`] px cells turned with
    /// the heading, row by row from the farthest ahead, each column from the left: 1 where
    /// the patch cell holds a cell seen occupied (or lies outside the world), else half the
    /// fraction of it not yet seen. It tells unknown from free, which the rays do not.
    Patch,
}

impl Choice for MapView {
    const ALL: &'static [Self] = &[MapView::Rays, MapView::Patch];
    const WHAT: &'static str = "map view";

    fn name(self) -> &'static str {
        match self {
            MapView::Rays => "rays",
            MapView::Patch => "patch",
        }
    }
}
named_choice!(MapView);

/// What the agent observes (thesis 3.2.3, "agent state type").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StateType {
    /// The thesis's state: `rays` normalised lidar readings, normalised speed, forward and
    /// lateral target distance (12 floats with 9 rays).
    Lidar,
    /// The thesis's state plus one float: how far the drone has wandered over the stuck
    /// test's window (the larger mean absolute deviation of its last [`STUCK_WINDOW`]
    /// positions ÷ [`SPREAD_SCALE`], at most 1; 1 until the window fills; under 0.5 the
    /// stuck penalty fires).
    ///
    /// Why: the thesis's reward depends on the position history (eq. 4.3), which its 12
    /// floats do not carry. A memoryless policy cannot tell it is dithering, and greedy
    /// action selection (eq. 4.5) then loops forever: rotate left, rotate right, or
    /// "accelerate" at full speed, which changes nothing. Those loops were 48 of the 54
    /// greedy failures of a careful agent (γ 0.998); with this float they vanish
    /// (BENCHMARKS.md).
    LidarStuck,
    /// [`StateType::LidarStuck`] with the unit direction to the target in the drone's
    /// frame (forward and lateral ÷ distance) before the spread: 15 floats with 9 rays.
    ///
    /// Why: the target sensor's readings shrink with the distance (÷ `target_range`), so
    /// 50 px beside the target a policy reads about 0.1 and may orbit it greedily without
    /// closing in; the outlier seeds of UED runs time out that way (BENCHMARKS.md). The
    /// direction does not shrink.
    LidarBearing,
    /// Absolute pose: x/width, y/height, cos and sin of the heading, normalised speed,
    /// target x/width, target y/height.
    Position,
    /// [`StateType::LidarStuck`] with the fused map's rays after it: `map_rays` readings
    /// all round the drone, each how far the first cell the lidar has seen occupied this
    /// episode lies along it ÷ `map_range` ([`crate::map`]).
    ///
    /// Why: a memoryless policy reads only the 40 px its lidar sees now, so a cup's mouth
    /// looks like open ground once the drone has turned away from its back wall. The map
    /// remembers the walls it saw, behind the drone too.
    LidarMap,
    /// [`StateType::LidarMap`] with the planner's next waypoint on the map (its unit
    /// direction in the drone's frame and its distance ÷ the lookahead): the planner
    /// handles the topology, the policy the local control.
    LidarMapWaypoint,
}

impl Choice for StateType {
    const ALL: &'static [Self] = &[
        StateType::LidarStuck,
        StateType::LidarBearing,
        StateType::Lidar,
        StateType::Position,
        StateType::LidarMap,
        StateType::LidarMapWaypoint,
    ];
    const WHAT: &'static str = "state";

    fn name(self) -> &'static str {
        match self {
            StateType::Lidar => "lidar",
            StateType::LidarStuck => "lidar_stuck",
            StateType::LidarBearing => "lidar_bearing",
            StateType::Position => "position",
            StateType::LidarMap => "lidar_map",
            StateType::LidarMapWaypoint => "lidar_map_waypoint",
        }
    }
}
named_choice!(StateType);

/// A run of consecutive observation entries; an observation is the blocks of its state
/// type in order ([`StateType::blocks`]), and the env writes them in that order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObservationBlock {
    /// One reading per lidar ray, a fraction of the range.
    Rays,
    /// The speed, a fraction of the maximum.
    Speed,
    /// Forward and lateral distance to the target ÷ the target sensor's range.
    Target,
    /// The unit direction to the target, forward and lateral.
    Bearing,
    /// The spread of the recent positions ÷ [`SPREAD_SCALE`].
    Spread,
    /// x/width, y/height, cos and sin of the heading, speed, target x/width and y/height.
    Pose,
    /// A dynamic drone's velocity in its own frame (forward, left) ÷ its top airspeed, and
    /// its yaw rate ÷ `max_yaw_rate`.
    Motion,
    /// One reading per map ray, a fraction of the map range.
    MapRays,
    /// The map patch's cells ([`MapView::Patch`]).
    MapPatch,
    /// The planner's waypoint: its unit direction (forward, lateral) and its distance ÷
    /// [`WAYPOINT_LOOKAHEAD`].
    Waypoint,
}

impl ObservationBlock {
    /// Floats in the block, for `rays` lidar rays and `map_rays` map rays.
    pub fn len(self, rays: usize, map_rays: usize) -> usize {
        match self {
            ObservationBlock::Rays => rays,
            ObservationBlock::MapRays => map_rays,
            ObservationBlock::MapPatch => MAP_PATCH_SIDE * MAP_PATCH_SIDE,
            ObservationBlock::Waypoint => 3,
            ObservationBlock::Speed | ObservationBlock::Spread => 1,
            ObservationBlock::Target | ObservationBlock::Bearing => 2,
            ObservationBlock::Motion => 3,
            ObservationBlock::Pose => 7,
        }
    }

    /// Each entry's name and least and greatest value.
    fn entries(self, rays: usize, map_rays: usize) -> Vec<(String, (f32, f32))> {
        const UNIT: (f32, f32) = (0.0, 1.0);
        const SIGNED: (f32, f32) = (-1.0, 1.0);
        let named = |entries: &[(&str, (f32, f32))]| {
            entries
                .iter()
                .map(|&(name, bounds)| (name.to_owned(), bounds))
                .collect()
        };
        match self {
            ObservationBlock::Rays => (0..rays).map(|i| (format!("ray {i}"), UNIT)).collect(),
            ObservationBlock::MapRays => (0..map_rays)
                .map(|i| (format!("map ray {i}"), UNIT))
                .collect(),
            ObservationBlock::MapPatch => (0..MAP_PATCH_SIDE * MAP_PATCH_SIDE)
                .map(|i| {
                    let (row, col) = (i / MAP_PATCH_SIDE, i % MAP_PATCH_SIDE);
                    (format!("patch {row},{col}"), UNIT)
                })
                .collect(),
            ObservationBlock::Waypoint => named(&[
                ("waypoint fwd", SIGNED),
                ("waypoint lat", SIGNED),
                ("waypoint distance", UNIT),
            ]),
            ObservationBlock::Speed => named(&[("speed", UNIT)]),
            ObservationBlock::Target => named(&[("target fwd", SIGNED), ("target lat", SIGNED)]),
            ObservationBlock::Bearing => named(&[("bearing fwd", SIGNED), ("bearing lat", SIGNED)]),
            ObservationBlock::Spread => named(&[("spread", UNIT)]),
            ObservationBlock::Motion => named(&[
                ("velocity fwd", SIGNED),
                ("velocity lat", SIGNED),
                ("yaw rate", SIGNED),
            ]),
            ObservationBlock::Pose => named(&[
                ("x", UNIT),
                ("y", UNIT),
                ("cos", SIGNED),
                ("sin", SIGNED),
                ("speed", UNIT),
                ("target x", UNIT),
                ("target y", UNIT),
            ]),
        }
    }
}

impl StateType {
    /// The observation's blocks, in the order the env writes them.
    pub fn blocks(self) -> &'static [ObservationBlock] {
        use ObservationBlock::*;
        match self {
            StateType::Lidar => &[Rays, Speed, Target],
            StateType::LidarStuck => &[Rays, Speed, Target, Spread],
            StateType::LidarBearing => &[Rays, Speed, Target, Bearing, Spread],
            StateType::Position => &[Pose],
            StateType::LidarMap => &[Rays, Speed, Target, Spread, MapRays],
            StateType::LidarMapWaypoint => &[Rays, Speed, Target, Spread, MapRays, Waypoint],
        }
    }

    /// Whether the observation reads the fused map (its rays in [`StateType::blocks`],
    /// which [`MapView::Patch`] swaps for the patch), and whether the planner on it.
    pub fn reads_map(self) -> bool {
        self.blocks().contains(&ObservationBlock::MapRays)
    }

    pub fn reads_waypoint(self) -> bool {
        self.blocks().contains(&ObservationBlock::Waypoint)
    }

    /// Whether the observation starts with the lidar's readings.
    pub fn reads_lidar(self) -> bool {
        self.blocks().contains(&ObservationBlock::Rays)
    }
}

/// The sensors (thesis 3.2.3).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorConfig {
    /// Lidar rays: odd spreads them over 180° in front, even over 360°.
    pub rays: usize,
    /// The thesis gives no value. 40 px (a little over one object) because the thesis
    /// reward's laser term, 6 × (min reading − 1), reaches as far as the lidar does: at
    /// 160 px it penalises nearly every step of env 2.2 and crashing early becomes the
    /// cheaper way out. Trained agents: 0.73 / 0.79 / 0.90 success at 160 / 80 / 40 px
    /// (BENCHMARKS.md).
    pub lidar_range: f32,
    /// What a reading measures: the free flight distance of the drone's box (default) or
    /// the thesis's centre ray.
    pub lidar_mode: LidarMode,
    /// Beyond this distance the target sensor gives only the direction.
    pub target_range: f32,
    pub state: StateType,
    /// The map rays of the `lidar_map` states, spread over 360° from the heading. Left
    /// out of a config file when at their defaults, so that configs of the other states
    /// read as they always did.
    #[serde(skip_serializing_if = "is_default_map_rays")]
    pub map_rays: usize,
    /// How far the map rays reach, px: four times the lidar, a corridor's length.
    #[serde(skip_serializing_if = "is_default_map_range")]
    pub map_range: f32,
    /// How those states read the map: its rays or a patch of it.
    #[serde(skip_serializing_if = "is_default_map_view")]
    pub map_view: MapView,
}

const DEFAULT_MAP_RAYS: usize = 16;
const DEFAULT_MAP_RANGE: f32 = 160.0;

fn is_default_map_rays(rays: &usize) -> bool {
    *rays == DEFAULT_MAP_RAYS
}

fn is_default_map_range(range: &f32) -> bool {
    *range == DEFAULT_MAP_RANGE
}

fn is_default_map_view(view: &MapView) -> bool {
    *view == MapView::default()
}

impl Default for SensorConfig {
    fn default() -> Self {
        SensorConfig {
            rays: 9,
            lidar_range: 40.0,
            lidar_mode: LidarMode::Swept,
            target_range: 400.0,
            state: StateType::LidarStuck,
            map_rays: DEFAULT_MAP_RAYS,
            map_range: DEFAULT_MAP_RANGE,
            map_view: MapView::Rays,
        }
    }
}

impl SensorConfig {
    /// The observation's blocks: the state's, then a dynamic drone's motion readings
    /// (`motion`), last so that every other entry keeps its index.
    pub(crate) fn blocks(&self, motion: bool) -> impl Iterator<Item = ObservationBlock> {
        let extra = motion.then_some(ObservationBlock::Motion);
        let view = self.map_view;
        let read = move |block| match (block, view) {
            (ObservationBlock::MapRays, MapView::Patch) => ObservationBlock::MapPatch,
            _ => block,
        };
        self.state.blocks().iter().copied().map(read).chain(extra)
    }

    /// The names and bounds of the observation's entries, in the order the env writes them:
    /// lidar readings, speed and spread are fractions of their range; target readings,
    /// directions and motion readings lie in [-1, 1] (the target sensor's readings become
    /// a unit direction beyond its range).
    pub(crate) fn entries(&self, motion: bool) -> Vec<(String, (f32, f32))> {
        self.blocks(motion)
            .flat_map(|b| b.entries(self.rays, self.map_rays))
            .collect()
    }

    /// How far out of the drone's centre the lidar's readings start for a drone of side
    /// `object_size`: half its side for swept readings (see [`LidarMode::Swept`]), 0 for
    /// centre rays.
    pub fn lidar_margin(&self, object_size: f32) -> f32 {
        match self.lidar_mode {
            LidarMode::Ray => 0.0,
            LidarMode::Swept => object_size / 2.0,
        }
    }

    /// What each observation float means, for a drone whose speed is normalised by
    /// `max_speed` and, for a dynamic one, whose motion readings by `motion`.
    pub fn observation_layout(
        &self,
        max_speed: f32,
        motion: Option<(f32, f32)>,
    ) -> ObservationLayout {
        if self.state == StateType::Position {
            return ObservationLayout::Position { max_speed, motion };
        }
        ObservationLayout::Lidar {
            lidar_mode: self.lidar_mode,
            rays: self.rays,
            lidar_range: self.lidar_range,
            max_speed,
            target_range: self.target_range,
            bearing: self.state == StateType::LidarBearing,
            spread: (self.state != StateType::Lidar).then_some((STUCK_WINDOW, SPREAD_SCALE)),
            map: (self.state.reads_map() && self.map_view == MapView::Rays)
                .then_some((self.map_rays, self.map_range)),
            patch: (self.state.reads_map() && self.map_view == MapView::Patch)
                .then_some((MAP_PATCH_SIDE, MAP_PATCH_CELL)),
            waypoint: (self.state.reads_waypoint()).then_some(WAYPOINT_LOOKAHEAD),
            motion,
        }
    }
}
