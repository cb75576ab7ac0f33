//! The list itself: every simulation parameter, declared once (the conditions' and their
//! randomisation bounds in `condition_params.rs`).

use super::choice::Choice;
use super::condition_params::CONDITION_PARAMS;
use super::params::{CountField, Kind, Lower, Param, Section};
use super::{
    Dynamics, Family, LidarMode, MAX_LATENCY, MAX_WALLS, MapView, Reward, Spawn, StateType,
};
use crate::action::{ActionSet, Actions};
use crate::bounds::{
    MAX_OBSTACLES, MAX_PLACEMENT_TRIES, MAX_RANGE, MAX_RAYS, MAX_STEPS, MAX_WORLD_SIDE,
    MIN_OBJECT_SIZE,
};

/// Every parameter, in the order help and the app list them.
pub const PARAMS: &[Param] =
    &joined::<{ CORE_PARAMS.len() + CONDITION_PARAMS.len() }>(CORE_PARAMS, &CONDITION_PARAMS);

/// `first` then `then`, as one array in a const.
const fn joined<const N: usize>(first: &[Param], then: &[Param]) -> [Param; N] {
    assert!(first.len() + then.len() == N);
    let mut all = [first[0]; N];
    let mut i = 0;
    while i < N {
        all[i] = if i < first.len() {
            first[i]
        } else {
            then[i - first.len()]
        };
        i += 1;
    }
    all
}

/// The parameters of the generator, the sensors, the rules and the motion.
const CORE_PARAMS: &[Param] = &[
    float!(
        "width",
        Generator,
        "Width",
        " px",
        Lower::Above(0.0),
        MAX_WORLD_SIDE,
        "World width in pixels (keeps the density of the preset or the config file unless obstacles is given)",
        |d| d.generator.width
    ),
    float!(
        "height",
        Generator,
        "Height",
        " px",
        Lower::Above(0.0),
        MAX_WORLD_SIDE,
        "World height in pixels",
        |d| d.generator.height
    ),
    Param {
        key: "obstacles",
        section: Section::Generator,
        label: "Obstacles",
        help: "Number of obstacles",
        kind: Kind::Count {
            min: 0,
            max: MAX_OBSTACLES as u64,
            field: |d| CountField::Usize(&mut d.generator.obstacles),
        },
    },
    float!(
        "object_size",
        Generator,
        "Object size",
        " px",
        Lower::AtLeast(MIN_OBJECT_SIZE),
        MAX_WORLD_SIDE,
        "Side of the drone, the target and the obstacles, in pixels",
        |d| d.generator.object_size
    ),
    Param {
        key: "spawn",
        section: Section::Generator,
        label: "Spawn",
        help: "Drone spawn: random, corner or X,Y,ANGLE_DEG",
        kind: Kind::Text {
            names: Vec::new,
            get: |d| d.generator.spawn.to_string(),
            set: |d, s| {
                d.generator.spawn = s.parse::<Spawn>()?;
                Ok(())
            },
        },
    },
    Param {
        key: "keep_obstacles",
        section: Section::Generator,
        label: "Keep obstacles",
        help: "Keep the obstacle layout between episodes instead of re-placing it",
        kind: Kind::Switch {
            given: false,
            field: |d| &mut d.generator.replace_obstacles,
        },
    },
    Param {
        key: "easy",
        section: Section::Generator,
        label: "Easy mode",
        help: "Easy mode: the target spawns near the drone",
        kind: Kind::Switch {
            given: true,
            field: |d| &mut d.generator.easy,
        },
    },
    float!(
        "easy_radius",
        Generator,
        "Easy radius",
        " px",
        Lower::Above(0.0),
        MAX_RANGE,
        "How near the drone the target spawns in easy mode, in pixels",
        |d| d.generator.easy_radius
    ),
    Param {
        key: "placement_tries",
        section: Section::Generator,
        label: "Placement tries",
        help: "Draws per object before placing a level gives up with an error",
        kind: Kind::Count {
            min: 1,
            max: MAX_PLACEMENT_TRIES as u64,
            field: |d| CountField::U32(&mut d.generator.placement_tries),
        },
    },
    choice!(
        "family",
        Generator,
        "Family",
        Family,
        "What levels are made of besides the squares: squares (Algorithm 9 alone), walls, rooms (walls across the world with doors), traps (cups open on one side, the first across the drone's way) or maze",
        |d| d.generator.structure.family
    ),
    Param {
        key: "walls",
        section: Section::Generator,
        label: "Walls",
        help: "Wall segments (walls), walls across the world (rooms) or cups (traps)",
        kind: Kind::Count {
            min: 0,
            max: MAX_WALLS as u64,
            field: |d| CountField::U32(&mut d.generator.structure.walls),
        },
    },
    float!(
        "wall_length",
        Generator,
        "Wall length",
        "",
        Lower::Above(0.0),
        1.0,
        "A wall segment's length ÷ the world's shorter side (walls)",
        |d| d.generator.structure.wall_length
    ),
    float!(
        "door",
        Generator,
        "Door",
        " px",
        Lower::AtLeast(MIN_OBJECT_SIZE),
        MAX_WORLD_SIDE,
        "Width of doors, cup mouths and maze corridors, in pixels",
        |d| d.generator.structure.door
    ),
    float!(
        "cup_depth",
        Generator,
        "Cup depth",
        " px",
        Lower::AtLeast(MIN_OBJECT_SIZE),
        MAX_WORLD_SIDE,
        "How far a cup's arms reach from its back wall, in pixels (traps)",
        |d| d.generator.structure.cup_depth
    ),
    choice!(
        "state",
        Sensors,
        "State",
        StateType,
        "Observation: lidar_stuck (the thesis's lidar state plus the recent spread of positions), lidar_bearing (lidar_stuck plus the unit direction to the target), lidar (the thesis's 12 floats), position, lidar_map (lidar_stuck plus rays cast into the map fused from the lidar's returns) or lidar_map_waypoint (lidar_map plus the planner's next waypoint on that map)",
        |d| d.sensors.state
    ),
    Param {
        key: "rays",
        section: Section::Sensors,
        label: "Rays",
        help: "Lidar rays: odd = 180° in front, even = 360°",
        kind: Kind::Count {
            min: 1,
            max: MAX_RAYS as u64,
            field: |d| CountField::Usize(&mut d.sensors.rays),
        },
    },
    choice!(
        "lidar_mode",
        Sensors,
        "Lidar",
        LidarMode,
        "What a lidar reading measures: swept (how far the drone's box can fly along the ray) or ray (the thesis's distance from the drone's centre)",
        |d| d.sensors.lidar_mode
    ),
    float!(
        "lidar_range",
        Sensors,
        "Lidar range",
        " px",
        Lower::Above(0.0),
        MAX_RANGE,
        "Lidar range in pixels",
        |d| d.sensors.lidar_range
    ),
    Param {
        key: "map_rays",
        section: Section::Sensors,
        label: "Map rays",
        help: "Rays cast into the fused map all round the drone (the lidar_map states)",
        kind: Kind::Count {
            min: 1,
            max: MAX_RAYS as u64,
            field: |d| CountField::Usize(&mut d.sensors.map_rays),
        },
    },
    float!(
        "map_range",
        Sensors,
        "Map range",
        " px",
        Lower::Above(0.0),
        MAX_RANGE,
        "How far the map rays reach, in pixels (the lidar_map states)",
        |d| d.sensors.map_range
    ),
    choice!(
        "map_view",
        Sensors,
        "Map view",
        MapView,
        "How the lidar_map states read the fused map: rays (map_rays rays all round, unknown read as free) or patch (a 9x9 egocentric patch of 16 px cells turned with the heading: 1 occupied, half the unseen fraction elsewhere)",
        |d| d.sensors.map_view
    ),
    float!(
        "target_range",
        Sensors,
        "Target range",
        " px",
        Lower::Above(0.0),
        MAX_RANGE,
        "Target sensor range in pixels (beyond it only the direction is given)",
        |d| d.sensors.target_range
    ),
    choice!(
        "actions",
        Rules,
        "Action kind",
        Actions,
        "discrete (an index into the action set) or continuous (the quadrotor's acceleration and yaw-rate set-points in [-1, 1]^3; needs --dynamics quadrotor)",
        |d| d.rules.actions
    ),
    choice!(
        "action_set",
        Rules,
        "Actions",
        ActionSet,
        "The action set (thesis12 is the thesis's 12 actions; the others are its smaller sets of section 3.2.3)",
        |d| d.rules.action_set
    ),
    choice!(
        "reward",
        Rules,
        "Reward",
        Reward,
        "The reward function (README, \"The simulation\", says what each pays)",
        |d| d.rules.reward
    ),
    float!(
        "shaping_discount",
        Rules,
        "Shaping γ",
        "",
        Lower::Above(0.0),
        1.0,
        "The geodesic and geodesic_progress rewards' potential discount (training sets the agent's γ)",
        |d| d.rules.shaping_discount
    ),
    Param {
        key: "max_steps",
        section: Section::Rules,
        label: "Step limit",
        help: "Step limit per episode; auto: 3 × (width + height) / initial speed",
        kind: Kind::OptionalCount {
            min: 1,
            max: MAX_STEPS,
            auto: "3 × (width + height) / initial speed",
            field: |d| &mut d.rules.max_steps,
        },
    },
    choice!(
        "dynamics",
        Motion,
        "Dynamics",
        Dynamics,
        "The motion model: kinematic (the thesis's point, whose actions step its speed and heading) or quadrotor (acceleration and yaw-rate set-points through lags and drag, in SI units)",
        |d| d.motion.dynamics
    ),
    float!(
        "initial_speed",
        Motion,
        "Initial speed",
        " px/step",
        Lower::Above(0.0),
        MAX_WORLD_SIDE,
        "The drone's speed at the start of an episode, in pixels per step",
        |d| d.motion.kinematics.initial_speed
    ),
    float!(
        "min_speed",
        Motion,
        "Min speed",
        " px/step",
        Lower::Above(0.0),
        MAX_WORLD_SIDE,
        "The drone's least speed, in pixels per step",
        |d| d.motion.kinematics.min_speed
    ),
    float!(
        "max_speed",
        Motion,
        "Max speed",
        " px/step",
        Lower::Above(0.0),
        MAX_WORLD_SIDE,
        "The drone's greatest speed, in pixels per step (below the object size)",
        |d| d.motion.kinematics.max_speed
    ),
    float!(
        "speed_step",
        Motion,
        "Speed step",
        " px/step",
        Lower::AtLeast(0.0),
        MAX_WORLD_SIDE,
        "The speed change of one accelerate or decelerate action, in pixels per step",
        |d| d.motion.kinematics.speed_step
    ),
    float!(
        "turn_rate_deg",
        Motion,
        "Turn rate",
        "°/step",
        Lower::AtLeast(-180.0),
        180.0,
        "The heading change of one rotate action, in degrees per step",
        |d| d.motion.kinematics.turn_rate_deg
    ),
    float!(
        "metres_per_px",
        Dynamics,
        "Scale",
        " m/px",
        Lower::Above(0.0),
        10.0,
        "The level's scale in metres per pixel (the quadrotor's equations and the sensor noise are in metres)",
        |d| d.motion.quadrotor.metres_per_px
    ),
    float!(
        "max_accel",
        Dynamics,
        "Max accel",
        " m/s²",
        Lower::Above(0.0),
        100.0,
        "The quadrotor's largest horizontal acceleration set-point, in m/s²",
        |d| d.motion.quadrotor.max_accel
    ),
    float!(
        "accel_lag",
        Dynamics,
        "Accel lag",
        " s",
        Lower::Above(0.0),
        10.0,
        "Time constant of the first-order lag from acceleration set-point to acceleration, in seconds",
        |d| d.motion.quadrotor.accel_lag
    ),
    float!(
        "max_yaw_rate",
        Dynamics,
        "Max yaw rate",
        " rad/s",
        Lower::Above(0.0),
        50.0,
        "The quadrotor's largest yaw-rate set-point, in rad/s",
        |d| d.motion.quadrotor.max_yaw_rate
    ),
    float!(
        "yaw_lag",
        Dynamics,
        "Yaw lag",
        " s",
        Lower::Above(0.0),
        10.0,
        "Time constant of the first-order lag from yaw-rate set-point to yaw rate, in seconds",
        |d| d.motion.quadrotor.yaw_lag
    ),
    float!(
        "drag_linear",
        Dynamics,
        "Linear drag",
        " 1/s",
        Lower::AtLeast(0.0),
        100.0,
        "Linear drag per unit mass on the airspeed, in 1/s",
        |d| d.motion.quadrotor.drag_linear
    ),
    float!(
        "drag_quadratic",
        Dynamics,
        "Quadratic drag",
        " 1/m",
        Lower::AtLeast(0.0),
        100.0,
        "Quadratic drag per unit mass on the airspeed, in 1/m",
        |d| d.motion.quadrotor.drag_quadratic
    ),
    float!(
        "mass",
        Dynamics,
        "Mass",
        " kg",
        Lower::Above(0.0),
        1000.0,
        "The quadrotor's mass in kg (force kicks accelerate it by force / mass)",
        |d| d.motion.quadrotor.mass
    ),
    count!(
        "control_hz",
        Dynamics,
        "Control rate",
        1,
        1000,
        "Policy steps per second: each command is held for physics_hz / control_hz physics steps",
        |d| d.motion.quadrotor.control_hz
    ),
    count!(
        "physics_hz",
        Dynamics,
        "Physics rate",
        1,
        10_000,
        "Physics steps per second, a whole multiple of control_hz; contact is tested at each",
        |d| d.motion.quadrotor.physics_hz
    ),
    count!(
        "action_latency",
        Dynamics,
        "Action latency",
        0,
        MAX_LATENCY as u64,
        "Control steps before a command reaches the airframe (zero set-points before the first)",
        |d| d.motion.quadrotor.action_latency
    ),
];

/// The parameter of key `key`.
pub fn param(key: &str) -> Option<&'static Param> {
    PARAMS.iter().find(|p| p.key == key)
}
