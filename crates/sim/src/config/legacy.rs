//! Config files as quadseek wrote them before the config was split into its parts: one
//! flat table of every field (run folders' `config.json` and `--config` files). They still
//! load, into the same config.

use serde::Deserialize;

use super::{
    GeneratorConfig, Kinematics, LidarMode, MotionConfig, Reward, RulesConfig, SensorConfig,
    SimConfigDraft, Spawn, StateType,
};
use crate::action::ActionSet;

/// The flat config; a field left out keeps its default, as it did.
#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
pub(super) struct FlatConfig {
    width: f32,
    height: f32,
    obstacles: usize,
    object_size: f32,
    rays: usize,
    lidar_range: f32,
    lidar_mode: LidarMode,
    target_range: f32,
    action_set: ActionSet,
    reward: Reward,
    shaping_discount: f32,
    easy: bool,
    easy_radius: f32,
    replace_obstacles: bool,
    spawn: Spawn,
    state: StateType,
    max_steps: Option<u32>,
    kinematics: Kinematics,
    placement_tries: u32,
}

impl Default for FlatConfig {
    fn default() -> Self {
        SimConfigDraft::default().into()
    }
}

impl From<SimConfigDraft> for FlatConfig {
    fn from(d: SimConfigDraft) -> Self {
        let (g, s, r, m) = (d.generator, d.sensors, d.rules, d.motion);
        FlatConfig {
            width: g.width,
            height: g.height,
            obstacles: g.obstacles,
            object_size: g.object_size,
            rays: s.rays,
            lidar_range: s.lidar_range,
            lidar_mode: s.lidar_mode,
            target_range: s.target_range,
            action_set: r.action_set,
            reward: r.reward,
            shaping_discount: r.shaping_discount,
            easy: g.easy,
            easy_radius: g.easy_radius,
            replace_obstacles: g.replace_obstacles,
            spawn: g.spawn,
            state: s.state,
            max_steps: r.max_steps,
            kinematics: m.kinematics,
            placement_tries: g.placement_tries,
        }
    }
}

impl From<FlatConfig> for SimConfigDraft {
    fn from(f: FlatConfig) -> Self {
        SimConfigDraft {
            generator: GeneratorConfig {
                width: f.width,
                height: f.height,
                obstacles: f.obstacles,
                object_size: f.object_size,
                easy: f.easy,
                easy_radius: f.easy_radius,
                replace_obstacles: f.replace_obstacles,
                spawn: f.spawn,
                placement_tries: f.placement_tries,
                // Flat files come from before the family was the generator's.
                structure: Default::default(),
            },
            sensors: SensorConfig {
                rays: f.rays,
                lidar_range: f.lidar_range,
                lidar_mode: f.lidar_mode,
                target_range: f.target_range,
                state: f.state,
                // Flat files come from before the map.
                ..SensorConfig::default()
            },
            rules: RulesConfig {
                actions: Default::default(),
                action_set: f.action_set,
                reward: f.reward,
                shaping_discount: f.shaping_discount,
                max_steps: f.max_steps,
            },
            motion: MotionConfig {
                kinematics: f.kinematics,
                ..MotionConfig::default()
            },
            conditions: Default::default(),
            randomised: Default::default(),
        }
    }
}
