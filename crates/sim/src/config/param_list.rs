//! The list itself: every simulation parameter, declared once.

use super::choice::Choice;
use super::params::{CountField, Kind, Lower, Param, Section};
use super::{Dynamics, Family, LidarMode, MAX_WALLS, Reward, Spawn, StateType};
use crate::action::ActionSet;
use crate::bounds::{
    MAX_OBSTACLES, MAX_PLACEMENT_TRIES, MAX_RANGE, MAX_RAYS, MAX_STEPS, MAX_WORLD_SIDE,
    MIN_OBJECT_SIZE,
};

macro_rules! float {
    ($key:literal, $section:ident, $label:literal, $unit:literal, $min:expr, $max:expr, $help:literal, |$d:ident| $place:expr) => {
        Param {
            key: $key,
            section: Section::$section,
            label: $label,
            help: $help,
            kind: Kind::Float {
                min: $min,
                max: $max,
                unit: $unit,
                field: |$d| &mut $place,
            },
        }
    };
}

macro_rules! choice {
    ($key:literal, $section:ident, $label:literal, $ty:ty, $help:literal, |$d:ident| $place:expr) => {
        Param {
            key: $key,
            section: Section::$section,
            label: $label,
            help: $help,
            kind: Kind::Text {
                names: || <$ty as Choice>::ALL.iter().map(|c| c.name()).collect(),
                get: |$d| $place.name().to_owned(),
                set: |$d, s| {
                    $place = <$ty as Choice>::parse_name(s)?;
                    Ok(())
                },
            },
        }
    };
}

/// Every parameter, in the order help and the app list them.
pub const PARAMS: &[Param] = &[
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
        "Observation: lidar_stuck (the thesis's lidar state plus the recent spread of positions), lidar_bearing (lidar_stuck plus the unit direction to the target), lidar (the thesis's 12 floats) or position",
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
        "The motion model (kinematic: the thesis's)",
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
];

/// The parameter of key `key`.
pub fn param(key: &str) -> Option<&'static Param> {
    PARAMS.iter().find(|p| p.key == key)
}
