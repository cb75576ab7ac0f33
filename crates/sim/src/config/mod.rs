//! Simulation parameters (section 3.2.3 of the thesis) and the 3×3 test-grid presets.
//!
//! A config is six parts, each a type with its own checks: the level generator
//! ([`GeneratorConfig`]), the sensors ([`SensorConfig`]), the rules ([`RulesConfig`]), the
//! drone's motion ([`MotionConfig`]), the conditions it flies in ([`ConditionsConfig`]) and
//! the bounds each episode draws them from ([`RandomisedConditions`]). [`SimConfigDraft`] holds them as plain data to
//! edit; [`SimConfigDraft::build`] checks every parameter's bounds (from the one list,
//! [`PARAMS`]) and what ties the parts together, and only then gives a [`SimConfig`], so
//! that every `SimConfig` is a valid one. Both serialise to TOML/JSON as the six parts;
//! files of the flat form written before the split still load ([`legacy`]).

pub(crate) mod choice;
mod conditions;
mod generator;
mod legacy;
#[macro_use]
mod macros;
mod condition_params;
mod motion;
mod named_conditions;
mod observation_layout;
mod overrides;
mod param_list;
mod params;
mod preset;
mod randomised;
mod rules;
mod sensors;
mod structure;

use std::ops::Range;

use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::action::{Actions, CONTINUOUS_ACTION_DIMS};
use crate::bounds::MAX_STEPS;
use crate::error::ConfigError;
pub use choice::Choice;
pub use conditions::{AERIAL_GYM_LIDAR_NOISE, ConditionsConfig, MAX_LATENCY};
pub use generator::{
    DEFAULT_OBJECT_SIZE, GeneratorConfig, LevelSize, Spawn, obstacle_count, obstacle_count_within,
};
pub use motion::{Dynamics, Kinematics, MotionConfig, Quadrotor};
pub use named_conditions::Conditions;
pub use observation_layout::ObservationLayout;
pub use overrides::{Base, Overrides};
pub use param_list::{PARAMS, param};
pub use params::{CountField, Kind, Lower, Param, Section, Value};
pub use preset::EnvPreset;
pub use randomised::{
    CONDITION_AXES, ConditionAxis, ConditionPoint, MAX_AIRFRAME_SPREAD, RandomisedConditions,
};
pub use rules::{Reward, RulesConfig};
pub use sensors::{
    LidarMode, MAP_PATCH_CELL, MAP_PATCH_SIDE, MapView, ObservationBlock, SPREAD_SCALE,
    STUCK_RADIUS, STUCK_WINDOW, SensorConfig, StateType, WAYPOINT_LOOKAHEAD,
};
pub use structure::{Family, MAX_WALLS, STRUCTURE_KEYS, Structure};

/// Every parameter of a simulation, as plain data to edit; [`SimConfigDraft::build`] checks
/// it into a [`SimConfig`]. Defaults are the thesis's (section 4.2) where it gives one, and
/// documented choices where it does not: env 2.2's generator and the thesis's sensors.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct SimConfigDraft {
    pub generator: GeneratorConfig,
    pub sensors: SensorConfig,
    pub rules: RulesConfig,
    pub motion: MotionConfig,
    pub conditions: ConditionsConfig,
    pub randomised: RandomisedConditions,
}

/// The six parts as files hold them; a part left out keeps its defaults.
#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct Parts {
    generator: GeneratorConfig,
    sensors: SensorConfig,
    rules: RulesConfig,
    motion: MotionConfig,
    conditions: ConditionsConfig,
    randomised: RandomisedConditions,
}

impl Default for Parts {
    fn default() -> Self {
        let d = SimConfigDraft::default();
        Parts {
            generator: d.generator,
            sensors: d.sensors,
            rules: d.rules,
            motion: d.motion,
            conditions: d.conditions,
            randomised: d.randomised,
        }
    }
}

const PART_NAMES: [&str; 6] = [
    "generator",
    "sensors",
    "rules",
    "motion",
    "conditions",
    "randomised",
];

impl SimConfigDraft {
    /// Reads the parts or, where the table names no part, the flat form of config files
    /// written before the split ([`legacy`]); the error names the field at fault by its path.
    fn from_value(value: serde_json::Value) -> Result<Self, String> {
        // A file naming any part is of the split form; one naming none, of the flat form.
        let split = match &value {
            serde_json::Value::Object(map) => {
                map.is_empty() || map.keys().any(|k| PART_NAMES.contains(&k.as_str()))
            }
            _ => true,
        };
        let at = |e: serde_path_to_error::Error<serde_json::Error>| {
            format!("at `{}`: {}", e.path(), e.inner())
        };
        if split {
            let p: Parts = serde_path_to_error::deserialize(value).map_err(at)?;
            Ok(SimConfigDraft {
                generator: p.generator,
                sensors: p.sensors,
                rules: p.rules,
                motion: p.motion,
                conditions: p.conditions,
                randomised: p.randomised,
            })
        } else {
            let flat: legacy::FlatConfig = serde_path_to_error::deserialize(value).map_err(|e| {
                format!(
                    "{} (a config file holds the parts {}, or the flat fields of earlier releases)",
                    at(e),
                    PART_NAMES.join(", ")
                )
            })?;
            Ok(flat.into())
        }
    }

    /// This config in test-grid cell `preset`: its size and its density's obstacle count for
    /// this config's object size; every other field is kept.
    pub fn with_preset(mut self, preset: EnvPreset) -> Self {
        self.generator = self
            .generator
            .with_size(preset.level_size(self.generator.object_size));
        self
    }

    /// Checks every parameter's bounds, then what ties them together; the error names the
    /// first bad parameter.
    pub fn build(self) -> Result<SimConfig, ConfigError> {
        for p in PARAMS {
            p.check(&self)?;
        }
        self.generator.validate()?;
        let margin = self.sensors.lidar_margin(self.generator.object_size);
        if self.sensors.lidar_range <= margin {
            return Err(ConfigError::new(
                "lidar_range",
                format!(
                    "a swept lidar must reach past half the drone's side ({margin}), got {}",
                    self.sensors.lidar_range
                ),
            ));
        }
        self.motion.validate(self.generator.object_size)?;
        self.conditions
            .validate(&self.motion, self.generator.object_size)?;
        self.randomised
            .validate(&self.conditions, &self.motion, self.generator.object_size)?;
        if self.rules.actions == Actions::Continuous && self.motion.dynamics != Dynamics::Quadrotor
        {
            return Err(ConfigError::new(
                "actions",
                "continuous actions are the quadrotor's set-points: give --dynamics quadrotor as well",
            ));
        }
        Ok(SimConfig { draft: self })
    }
}

impl<'de> Deserialize<'de> for SimConfigDraft {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let value = serde_json::Value::deserialize(deserializer)?;
        SimConfigDraft::from_value(value).map_err(D::Error::custom)
    }
}

/// A checked simulation config: only [`SimConfigDraft::build`] (or reading one, which
/// builds) makes one, so every `SimConfig` can be flown.
#[derive(Clone, Debug, PartialEq)]
pub struct SimConfig {
    draft: SimConfigDraft,
}

impl Default for SimConfig {
    /// Env 2.2's generator and the thesis's sensors.
    fn default() -> Self {
        SimConfig {
            draft: SimConfigDraft::default(),
        }
    }
}

impl Serialize for SimConfig {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.draft.serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for SimConfig {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        SimConfigDraft::deserialize(deserializer)?
            .build()
            .map_err(D::Error::custom)
    }
}

impl SimConfig {
    pub fn generator(&self) -> &GeneratorConfig {
        &self.draft.generator
    }

    pub fn sensors(&self) -> &SensorConfig {
        &self.draft.sensors
    }

    pub fn rules(&self) -> &RulesConfig {
        &self.draft.rules
    }

    pub fn motion(&self) -> &MotionConfig {
        &self.draft.motion
    }

    /// The conditions as configured; an env under [`SimConfig::randomised`] bounds flies
    /// its own draw of them each episode (`Env::conditions`).
    pub fn conditions(&self) -> &ConditionsConfig {
        &self.draft.conditions
    }

    pub fn randomised(&self) -> &RandomisedConditions {
        &self.draft.randomised
    }

    /// The quadrotor's parameters when it flies one, `None` for the kinematic point.
    pub fn quadrotor(&self) -> Option<&Quadrotor> {
        (self.draft.motion.dynamics == Dynamics::Quadrotor).then_some(&self.draft.motion.quadrotor)
    }

    /// Side of the drone, the target and generated obstacles.
    pub fn object_size(&self) -> f32 {
        self.draft.generator.object_size
    }

    /// A copy to edit; [`SimConfigDraft::build`] checks it again.
    pub fn draft(&self) -> SimConfigDraft {
        self.draft
    }

    /// This config with `edit` applied, checked again.
    pub fn edited(&self, edit: impl FnOnce(&mut SimConfigDraft)) -> Result<SimConfig, ConfigError> {
        let mut draft = self.draft;
        edit(&mut draft);
        draft.build()
    }

    /// This config in test-grid cell `preset` ([`SimConfigDraft::with_preset`]); a cell's
    /// size holds any object a valid config has.
    pub fn with_preset(&self, preset: EnvPreset) -> Result<SimConfig, ConfigError> {
        self.draft.with_preset(preset).build()
    }

    /// The default config in test-grid cell `preset` (every cell holds the default
    /// objects).
    pub fn for_preset(preset: EnvPreset) -> SimConfig {
        SimConfig {
            draft: SimConfigDraft::default().with_preset(preset),
        }
    }

    /// Whether this config generates the levels of `preset` (its size and obstacle count).
    pub fn is_preset(&self, preset: EnvPreset) -> bool {
        self.generator().size() == preset.level_size(self.object_size())
    }

    /// Floats in one observation.
    pub fn observation_size(&self) -> usize {
        self.observation_blocks().map(|(_, at)| at.len()).sum()
    }

    /// Where `block` lies in the observation, if the observation has it.
    pub fn observation_block(&self, block: ObservationBlock) -> Option<Range<usize>> {
        self.observation_blocks()
            .find_map(|(b, at)| (b == block).then_some(at))
    }

    /// The observation's blocks in order, each with the entries it spans.
    fn observation_blocks(&self) -> impl Iterator<Item = (ObservationBlock, Range<usize>)> {
        let (rays, map_rays) = (self.sensors().rays, self.sensors().map_rays);
        let mut start = 0;
        self.sensors()
            .blocks(self.quadrotor().is_some())
            .map(move |b| {
                let at = start..start + b.len(rays, map_rays);
                start = at.end;
                (b, at)
            })
    }

    /// How many numbers a policy outputs for one action: a logit (or value) per action of
    /// the set, or the continuous set-points' [`CONTINUOUS_ACTION_DIMS`].
    pub fn action_width(&self) -> usize {
        match self.rules().actions {
            Actions::Discrete => self.rules().action_set.len(),
            Actions::Continuous => CONTINUOUS_ACTION_DIMS,
        }
    }

    /// Names of the observation's entries, in the order the env writes them.
    pub fn observation_names(&self) -> Vec<String> {
        let entries = self.sensors().entries(self.quadrotor().is_some());
        entries.into_iter().map(|(name, _)| name).collect()
    }

    /// The least and greatest value of each observation entry, in the order of
    /// [`SimConfig::observation_names`].
    pub fn observation_bounds(&self) -> Vec<(f32, f32)> {
        let entries = self.sensors().entries(self.quadrotor().is_some());
        entries.into_iter().map(|(_, bounds)| bounds).collect()
    }

    /// What the speed reading is a fraction of, in pixels per step: the kinematic top
    /// speed, or the quadrotor's top airspeed.
    pub fn speed_scale(&self) -> f32 {
        match self.quadrotor() {
            Some(q) => q.px_per_step(q.terminal_airspeed()),
            None => self.motion().kinematics.max_speed,
        }
    }

    /// What each observation float means ([`SensorConfig::observation_layout`]); a
    /// quadrotor's velocity readings are fractions of its top airspeed, its yaw rate of
    /// `max_yaw_rate`.
    pub fn observation_layout(&self) -> ObservationLayout {
        let motion = self
            .quadrotor()
            .map(|q| (q.terminal_airspeed(), q.max_yaw_rate));
        self.sensors()
            .observation_layout(self.speed_scale(), motion)
    }

    /// How far out of the drone's centre the lidar's readings start.
    pub fn lidar_margin(&self) -> f32 {
        self.sensors().lidar_margin(self.object_size())
    }

    /// The step limit of a `width`×`height` level: `max_steps` or, by default, three times
    /// the steps needed to fly its width plus height at the initial speed (540 for env
    /// 2.2), generous enough for detours around obstacles while a hovering or circling
    /// agent still times out; at most [`MAX_STEPS`].
    pub fn max_steps_for(&self, width: f32, height: f32) -> u32 {
        self.rules().max_steps.unwrap_or_else(|| {
            ((3.0 * (width + height) / self.motion().kinematics.initial_speed).ceil() as u32)
                .min(MAX_STEPS)
        })
    }

    /// Reads a TOML (`.toml`) or JSON (anything else) config file.
    pub fn load(path: &std::path::Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            ConfigError::new("file", format!("cannot read {}: {e}", path.display()))
        })?;
        if path.extension().is_some_and(|e| e == "toml") {
            let value: serde_json::Value =
                toml::from_str(&text).map_err(|e| ConfigError::new("file", e.to_string()))?;
            SimConfig::from_value(value)
        } else {
            SimConfig::from_json(&text)
        }
    }

    /// A validated config from JSON text (a file's, or the Python package's `config` dict);
    /// fields left out keep their defaults.
    pub fn from_json(text: &str) -> Result<Self, ConfigError> {
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| ConfigError::new("file", e.to_string()))?;
        SimConfig::from_value(value)
    }

    fn from_value(value: serde_json::Value) -> Result<Self, ConfigError> {
        SimConfigDraft::from_value(value)
            .map_err(|message| ConfigError::new("file", message))?
            .build()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with(edit: impl FnOnce(&mut SimConfigDraft)) -> SimConfig {
        SimConfig::default().edited(edit).unwrap()
    }

    #[test]
    fn grid_presets_match_the_thesis() {
        let counts: Vec<usize> = EnvPreset::grid()
            .map(|p| p.level_size(32.0).obstacles)
            .collect();
        assert_eq!(counts, [2, 3, 4, 5, 8, 9, 20, 30, 38]);
        let p: EnvPreset = "3.1".parse().unwrap();
        assert_eq!((p.width(), p.height()), (800.0, 640.0));
        assert_eq!(p.to_string(), "3.1");
        for bad in ["4.1", "1.0", "2", "a.b", "2.2.2"] {
            assert!(bad.parse::<EnvPreset>().is_err(), "{bad}");
        }
        for cell in EnvPreset::grid() {
            let config = SimConfig::for_preset(cell);
            assert_eq!(config.draft().build().unwrap(), config, "{cell}");
            assert!(config.is_preset(cell));
        }
    }

    #[test]
    fn default_config_is_valid_and_the_thesis_state_has_twelve_inputs() {
        let c = SimConfig::default();
        assert_eq!(c.draft().build().unwrap(), c);
        assert_eq!(c.observation_size(), 13);
        let g = c.generator();
        assert_eq!(c.max_steps_for(g.width, g.height), 540);
        let thesis = with(|d| d.sensors.state = StateType::Lidar);
        assert_eq!(thesis.observation_size(), 12);
        assert_ne!(thesis.observation_layout(), c.observation_layout());
        assert_eq!(
            "lidar_stuck".parse::<StateType>(),
            Ok(StateType::LidarStuck)
        );
        let bearing = with(|d| d.sensors.state = "lidar_bearing".parse().unwrap());
        assert_eq!(bearing.observation_size(), 15);
        assert_eq!(
            bearing.observation_layout().to_string(),
            "swept9x40:speed/5:target/400:bearing:spread32/14"
        );
        assert_eq!(
            c.observation_layout().to_string(),
            "swept9x40:speed/5:target/400:spread32/14"
        );
        let rays = thesis
            .edited(|d| d.sensors.lidar_mode = LidarMode::Ray)
            .unwrap();
        // The thesis's sensors keep the layout their checkpoints were saved with.
        assert_eq!(
            rays.observation_layout().to_string(),
            "lidar9x40:speed/5:target/400"
        );
        assert_eq!(rays.lidar_margin(), 0.0);
        assert_eq!("ray".parse::<LidarMode>(), Ok(LidarMode::Ray));
        assert!("box".parse::<LidarMode>().is_err());
    }

    #[test]
    fn layouts_read_back_as_written_and_odd_names_are_refused() {
        for state in StateType::ALL {
            for (lidar_mode, map_view) in LidarMode::ALL.iter().zip(MapView::ALL) {
                let c = with(|d| {
                    d.sensors.state = *state;
                    d.sensors.lidar_mode = *lidar_mode;
                    d.sensors.lidar_range = 62.5;
                    d.sensors.map_view = *map_view;
                });
                let layout = c.observation_layout();
                assert_eq!(layout.to_string().parse::<ObservationLayout>(), Ok(layout));
            }
        }
        let patch = with(|d| {
            d.sensors.state = StateType::LidarMapWaypoint;
            d.sensors.map_view = MapView::Patch;
        });
        assert_eq!(
            patch.observation_layout().to_string(),
            "swept9x40:speed/5:target/400:spread32/14:patch9x16:waypoint40"
        );
        assert_eq!(patch.observation_size(), 13 + 81 + 3);
        assert_eq!(patch.observation_names()[13], "patch 0,0");
        for bad in [
            "",
            "swept9x40",
            "swept9:speed/5:target/400",
            "position:speed/5:x",
            "swept9x40:speed/5:target/400:map16x160:patch9x16",
            "swept9x40:speed/5:target/400:patch9x16:map16x160",
        ] {
            assert!(bad.parse::<ObservationLayout>().is_err(), "{bad}");
        }
    }

    #[test]
    fn every_observation_entry_has_a_name() {
        for &state in StateType::ALL {
            let config = with(|d| d.sensors.state = state);
            assert_eq!(
                config.observation_names().len(),
                config.observation_size(),
                "{state:?}"
            );
            assert_eq!(
                config.observation_bounds().len(),
                config.observation_size(),
                "{state:?}"
            );
        }
        let bearing = with(|d| d.sensors.state = StateType::LidarBearing);
        assert_eq!(
            bearing.observation_names()[9..],
            [
                "speed",
                "target fwd",
                "target lat",
                "bearing fwd",
                "bearing lat",
                "spread"
            ]
        );
    }

    #[test]
    fn bad_fields_are_named() {
        type Case = (&'static str, fn(&mut SimConfigDraft));
        let cases: [Case; 8] = [
            ("width", |c| c.generator.width = f32::NAN),
            ("rays", |c| c.sensors.rays = 0),
            ("lidar_range", |c| c.sensors.lidar_range = -1.0),
            // A swept reading starts at the drone's half side (16 px).
            ("lidar_range", |c| c.sensors.lidar_range = 12.0),
            ("max_speed", |c| c.motion.kinematics.max_speed = 40.0),
            ("initial_speed", |c| {
                c.motion.kinematics.initial_speed = 100.0
            }),
            ("turn_rate_deg", |c| {
                c.motion.kinematics.turn_rate_deg = f32::INFINITY
            }),
            ("spawn", |c| {
                c.generator.spawn = Spawn::Fixed {
                    x: -5.0,
                    y: 10.0,
                    angle_deg: 0.0,
                }
            }),
        ];
        for (field, mutate) in cases {
            let err = SimConfig::default().edited(mutate).unwrap_err();
            assert_eq!(err.field, field, "{err}");
        }
        let err = SimConfig::from_json(r#"{"reward": "nope"}"#).unwrap_err();
        assert!(err.to_string().contains("reward"), "{err}");
    }

    #[test]
    fn config_round_trips_through_toml_and_rejects_unknown_fields() {
        let c = with(|d| {
            d.generator.spawn = Spawn::Fixed {
                x: 50.0,
                y: 60.0,
                angle_deg: 90.0,
            }
        });
        let text = toml::to_string(&c).unwrap();
        assert!(text.contains("[sensors]"), "{text}");
        assert_eq!(toml::from_str::<SimConfig>(&text).unwrap(), c);
        assert!(toml::from_str::<SimConfig>("widht = 3.0").is_err());
        assert!(toml::from_str::<SimConfig>("[sensors]\nwidth = 3.0").is_err());
        let err = SimConfig::from_json(r#"{"sensors": {"rays": "many"}}"#).unwrap_err();
        assert!(err.to_string().contains("sensors.rays"), "{err}");
    }

    #[test]
    fn flat_configs_of_earlier_releases_load_into_the_same_config() {
        let flat = r#"{"width": 300.0, "height": 200.0, "obstacles": 4, "rays": 5,
            "reward": "geodesic_slack", "kinematics": {"max_speed": 6.0}, "spawn": "corner"}"#;
        let c = SimConfig::from_json(flat).unwrap();
        let expected = with(|d| {
            d.generator.width = 300.0;
            d.generator.height = 200.0;
            d.generator.obstacles = 4;
            d.generator.spawn = Spawn::Corner;
            d.sensors.rays = 5;
            d.rules.reward = Reward::GeodesicSlack;
            d.motion.kinematics.max_speed = 6.0;
        });
        assert_eq!(c, expected);
        let split = serde_json::to_string(&c).unwrap();
        assert_eq!(SimConfig::from_json(&split).unwrap(), c);
        let err = SimConfig::from_json(r#"{"widht": 3.0}"#)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("widht") && err.contains("generator, sensors"),
            "{err}"
        );
        let err = SimConfig::from_json(r#"{"sensors": {"rays": 5}, "width": 300.0}"#)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("unknown field `width`"),
            "a part and a flat field: {err}"
        );
    }

    #[test]
    fn the_readmes_config_file_reads() {
        let text = r#"
[generator]
width = 400.0
height = 320.0
obstacles = 8
object_size = 32.0
spawn = { fixed = { x = 40.0, y = 40.0, angle_deg = 0.0 } }
[sensors]
rays = 9
lidar_range = 40.0
state = "lidar_stuck"
[rules]
reward = "geodesic_slack"
max_steps = 600
[motion]
dynamics = "kinematic"
kinematics = { initial_speed = 4.0, min_speed = 2.0, max_speed = 5.0, speed_step = 1.0, turn_rate_deg = 15.0 }
"#;
        let c: SimConfig = toml::from_str(text).unwrap();
        assert_eq!(c.rules().reward, Reward::GeodesicSlack);
        assert_eq!(c.rules().max_steps, Some(600));
        assert_eq!(c.generator().size(), EnvPreset::ENV_2_2.level_size(32.0));
    }

    #[test]
    fn spawn_parses_from_the_command_line() {
        assert_eq!("corner".parse::<Spawn>().unwrap(), Spawn::Corner);
        let fixed = Spawn::Fixed {
            x: 10.0,
            y: 20.0,
            angle_deg: 90.0,
        };
        assert_eq!("10, 20, 90".parse::<Spawn>().unwrap(), fixed);
        assert_eq!(fixed.to_string().parse::<Spawn>().unwrap(), fixed);
        assert!("10,20".parse::<Spawn>().is_err());
    }
}
