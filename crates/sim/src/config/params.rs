//! The one list of the simulation's parameters. Each is declared here once, with its key,
//! its help, its bounds and where it lives in the config, and everything that sets or
//! shows a parameter reads this list: the command line's flags (`--lidar-range`), the
//! Python keywords (`lidar_range=…`), the app's Simulation tab, and the bounds that
//! [`SimConfigDraft::build`] checks. A parameter's default is [`SimConfigDraft::default`]'s
//! value.

use super::choice::Choice;
use super::{
    ActionSet, Dynamics, EnvPreset, LidarMode, Reward, SimConfig, SimConfigDraft, Spawn, StateType,
};
use crate::bounds::{
    MAX_OBSTACLES, MAX_PLACEMENT_TRIES, MAX_RANGE, MAX_RAYS, MAX_STEPS, MAX_WORLD_SIDE,
    MIN_OBJECT_SIZE,
};
use crate::error::ConfigError;

/// The part of the config a parameter belongs to (and the app's section it is shown in).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Section {
    Generator,
    Sensors,
    Rules,
    Motion,
}

impl Section {
    pub const ALL: [Section; 4] = [
        Section::Generator,
        Section::Sensors,
        Section::Rules,
        Section::Motion,
    ];

    pub fn title(self) -> &'static str {
        match self {
            Section::Generator => "World",
            Section::Sensors => "Sensors",
            Section::Rules => "Rules",
            Section::Motion => "Motion",
        }
    }
}

/// The least value a number may take.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Lower {
    AtLeast(f32),
    Above(f32),
}

/// A count field of the config.
pub enum CountField<'a> {
    Usize(&'a mut usize),
    U32(&'a mut u32),
}

/// What a parameter holds, with its bounds and its place in the config.
#[derive(Clone, Copy)]
pub enum Kind {
    /// A number from `min` to `max` (inclusive), in `unit`.
    Float {
        min: Lower,
        max: f32,
        unit: &'static str,
        field: fn(&mut SimConfigDraft) -> &mut f32,
    },
    /// A whole number from `min` to `max`.
    Count {
        min: u64,
        max: u64,
        field: fn(&mut SimConfigDraft) -> CountField<'_>,
    },
    /// A whole number from `min` to `max`, or none for the automatic value.
    OptionalCount {
        min: u32,
        max: u32,
        auto: &'static str,
        field: fn(&mut SimConfigDraft) -> &mut Option<u32>,
    },
    /// A switch: giving it (the flag, or the keyword `true`) sets `field` to `given`.
    Switch {
        given: bool,
        field: fn(&mut SimConfigDraft) -> &mut bool,
    },
    /// Text: one of `names` where there are any, else free text parsed by `set`.
    Text {
        names: fn() -> Vec<&'static str>,
        get: fn(&SimConfigDraft) -> String,
        set: fn(&mut SimConfigDraft, &str) -> Result<(), String>,
    },
}

/// One simulation parameter.
#[derive(Clone, Copy)]
pub struct Param {
    /// The config field it sets, the Python keyword, and (dashed) the command-line flag;
    /// errors name it.
    pub key: &'static str,
    pub section: Section,
    /// The app's label.
    pub label: &'static str,
    pub help: &'static str,
    pub kind: Kind,
}

/// A value given for a parameter: typed (Python keywords) or as text (flags).
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Bool(bool),
    Int(i64),
    Float(f64),
    Text(String),
    /// No value: the automatic one, where the parameter has one.
    None,
}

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
        "The action set: thesis12, basic8, move6 or move4",
        |d| d.rules.action_set
    ),
    choice!(
        "reward",
        Rules,
        "Reward",
        Reward,
        "Reward function: thesis, progress, sparse, geodesic, geodesic_progress, geodesic_slack or geodesic_clock",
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
        help: "Step limit per episode (default: 3 × (width + height) / initial speed)",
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
        "The motion model: kinematic (the thesis's)",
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

impl std::fmt::Debug for Param {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Param({})", self.key)
    }
}

impl PartialEq for Param {
    fn eq(&self, other: &Param) -> bool {
        self.key == other.key
    }
}

/// The parameter of key `key`.
pub fn param(key: &str) -> Option<&'static Param> {
    PARAMS.iter().find(|p| p.key == key)
}

impl Param {
    /// The command-line flag, without its dashes: the key, dashed.
    pub fn flag(&self) -> String {
        self.key.replace('_', "-")
    }

    /// The value `draft` holds, as text (a switch's is whether it is given).
    pub fn get(&self, draft: &SimConfigDraft) -> String {
        let mut copy = *draft;
        match self.kind {
            Kind::Float { field, .. } => field(&mut copy).to_string(),
            Kind::Count { field, .. } => match field(&mut copy) {
                CountField::Usize(v) => v.to_string(),
                CountField::U32(v) => v.to_string(),
            },
            Kind::OptionalCount { field, .. } => match field(&mut copy) {
                Some(v) => v.to_string(),
                None => "auto".to_owned(),
            },
            Kind::Switch { given, field } => (*field(&mut copy) == given).to_string(),
            Kind::Text { get, .. } => get(draft),
        }
    }

    /// Sets this parameter in `draft` to `value`; the error names the key.
    pub fn set(&self, draft: &mut SimConfigDraft, value: &Value) -> Result<(), ConfigError> {
        let bad = |expected: &str| {
            ConfigError::new(self.key, format!("expected {expected}, got {value:?}"))
        };
        match (self.kind, value) {
            (_, Value::Text(text)) => return self.set_text(draft, text),
            (Kind::Float { field, .. }, Value::Float(v)) => *field(draft) = *v as f32,
            (Kind::Float { field, .. }, Value::Int(v)) => *field(draft) = *v as f32,
            (Kind::Float { .. }, _) => return Err(bad("a number")),
            (Kind::Count { field, .. }, Value::Int(v)) => {
                let v = u64::try_from(*v).map_err(|_| bad("a count"))?;
                set_count(field(draft), v, self.key)?;
            }
            (Kind::Count { .. }, _) => return Err(bad("a whole number")),
            (Kind::OptionalCount { field, .. }, Value::Int(v)) => {
                *field(draft) = Some(u32::try_from(*v).map_err(|_| bad("a step count"))?);
            }
            (Kind::OptionalCount { field, .. }, Value::None) => *field(draft) = None,
            (Kind::OptionalCount { .. }, _) => return Err(bad("a whole number or none")),
            (Kind::Switch { given, field }, Value::Bool(on)) => {
                *field(draft) = if *on { given } else { !given };
            }
            (Kind::Switch { .. }, _) => return Err(bad("true or false")),
            (Kind::Text { .. }, _) => return Err(bad("text")),
        }
        Ok(())
    }

    /// Sets this parameter from text, as a flag gives it (a switch's text is `true` or
    /// `false`; numbers parse straight to the field's type).
    pub fn set_text(&self, draft: &mut SimConfigDraft, text: &str) -> Result<(), ConfigError> {
        let bad = |expected: &str| {
            ConfigError::new(self.key, format!("expected {expected}, got `{text}`"))
        };
        match self.kind {
            Kind::Float { field, .. } => {
                *field(draft) = text.trim().parse().map_err(|_| bad("a number"))?;
            }
            Kind::Count { field, .. } => {
                let v = text.trim().parse().map_err(|_| bad("a whole number"))?;
                set_count(field(draft), v, self.key)?;
            }
            Kind::OptionalCount { field, .. } => {
                *field(draft) = match text.trim() {
                    "auto" => None,
                    t => Some(t.parse().map_err(|_| bad("a whole number or `auto`"))?),
                };
            }
            Kind::Switch { given, field } => {
                let on: bool = text.trim().parse().map_err(|_| bad("true or false"))?;
                *field(draft) = if on { given } else { !given };
            }
            Kind::Text { set, .. } => {
                set(draft, text).map_err(|message| ConfigError::new(self.key, message))?;
            }
        }
        Ok(())
    }

    /// Whether `draft`'s value lies within this parameter's bounds; the error names the
    /// key and the bounds.
    pub fn check(&self, draft: &SimConfigDraft) -> Result<(), ConfigError> {
        let mut copy = *draft;
        match self.kind {
            Kind::Float {
                min,
                max,
                unit,
                field,
            } => {
                let v = *field(&mut copy);
                let (above_min, lowest) = match min {
                    Lower::AtLeast(m) => (v >= m, format!("from {m}")),
                    Lower::Above(m) => (v > m, format!("above {m}")),
                };
                ConfigError::check(v.is_finite() && above_min && v <= max, self.key, || {
                    format!("must be a number {lowest} to {max}{unit}, got {v}")
                })
            }
            Kind::Count { min, max, field } => {
                let v = match field(&mut copy) {
                    CountField::Usize(v) => *v as u64,
                    CountField::U32(v) => u64::from(*v),
                };
                ConfigError::check((min..=max).contains(&v), self.key, || {
                    format!("must be between {min} and {max}, got {v}")
                })
            }
            Kind::OptionalCount {
                min, max, field, ..
            } => match *field(&mut copy) {
                Some(v) => ConfigError::check((min..=max).contains(&v), self.key, || {
                    format!("must be between {min} and {max}, got {v}")
                }),
                None => Ok(()),
            },
            Kind::Switch { .. } | Kind::Text { .. } => Ok(()),
        }
    }
}

fn set_count(field: CountField<'_>, v: u64, key: &'static str) -> Result<(), ConfigError> {
    let too_big = || ConfigError::new(key, format!("{v} is too large"));
    match field {
        CountField::Usize(f) => *f = usize::try_from(v).map_err(|_| too_big())?,
        CountField::U32(f) => *f = u32::try_from(v).map_err(|_| too_big())?,
    }
    Ok(())
}

/// What explicit parameter values are given over.
#[derive(Clone, Debug, PartialEq)]
pub enum Base {
    /// A whole config (a `--config` file's, the Python package's `config` dict, the app's
    /// Simulation tab for a grid run).
    Config(SimConfigDraft),
    /// A config whose world is a test-grid cell's (`--env 2.3`, the Training tab's cell):
    /// its size and its density's obstacle count.
    InCell(SimConfigDraft, EnvPreset),
}

impl Base {
    /// The defaults in test-grid cell `cell`.
    pub fn preset(cell: EnvPreset) -> Base {
        Base::InCell(SimConfigDraft::default(), cell)
    }
}

/// Explicit values for parameters, by key. An explicit value always wins over its base's,
/// whoever gives it (a flag, a Python keyword, the app's job form); a world resized
/// without an explicit obstacle count keeps its base's density.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    values: Vec<(&'static Param, Value)>,
}

impl Overrides {
    /// Gives `key` the value `value` (the last given wins); an unknown key is an error
    /// naming it.
    pub fn set(&mut self, key: &str, value: Value) -> Result<(), ConfigError> {
        let param = param(key).ok_or_else(|| {
            let keys: Vec<&str> = PARAMS.iter().map(|p| p.key).collect();
            ConfigError::new(
                "parameter",
                format!(
                    "`{key}` is not a simulation parameter; they are {}",
                    keys.join(", ")
                ),
            )
        })?;
        self.values.retain(|(p, _)| p.key != param.key);
        self.values.push((param, value));
        Ok(())
    }

    /// Whether `key` has an explicit value.
    pub fn has(&self, key: &str) -> bool {
        self.values.iter().any(|(p, _)| p.key == key)
    }

    /// The validated config of these values over `base`.
    pub fn over(&self, base: Base) -> Result<SimConfig, ConfigError> {
        let (mut draft, density) = match base {
            Base::InCell(draft, cell) => (draft.with_preset(cell), cell.density_fraction()),
            Base::Config(draft) => {
                let g = &draft.generator;
                (draft, g.size().density(g.object_size))
            }
        };
        for (param, value) in &self.values {
            param.set(&mut draft, value)?;
        }
        let resized = ["width", "height", "object_size"]
            .iter()
            .any(|k| self.has(k));
        if resized && !self.has("obstacles") {
            let g = &mut draft.generator;
            *g = g.with_size(super::LevelSize::at_density(
                g.width,
                g.height,
                density,
                g.object_size,
            ));
        }
        draft.build()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_parameter_reads_back_what_it_was_given_and_its_default_is_in_bounds() {
        let defaults = SimConfigDraft::default();
        for p in PARAMS {
            p.check(&defaults).unwrap();
            let mut draft = defaults;
            let text = p.get(&defaults);
            p.set_text(&mut draft, &text).unwrap();
            assert_eq!(draft, defaults, "{}", p.key);
        }
        let mut keys: Vec<&str> = PARAMS.iter().map(|p| p.key).collect();
        keys.sort_unstable();
        keys.dedup();
        assert_eq!(keys.len(), PARAMS.len(), "keys are unique");
    }

    #[test]
    fn explicit_values_win_and_a_resized_world_keeps_its_density() {
        let mut o = Overrides::default();
        o.set("width", Value::Text("300".into())).unwrap();
        o.set("reward", Value::Text("sparse".into())).unwrap();
        o.set("keep_obstacles", Value::Bool(true)).unwrap();
        let c = o.over(Base::preset(EnvPreset::ENV_1_2)).unwrap();
        assert_eq!(c.generator().size().width, 300.0);
        // 6 % of 300×200 in 32 px squares.
        assert_eq!(c.generator().obstacles, 4);
        assert_eq!(c.rules().reward, Reward::Sparse);
        assert!(!c.generator().replace_obstacles);
        o.set("obstacles", Value::Int(7)).unwrap();
        let c = o.over(Base::preset(EnvPreset::ENV_1_2)).unwrap();
        assert_eq!(c.generator().obstacles, 7);
        let err = o.set("widht", Value::Int(3)).unwrap_err();
        assert!(err.to_string().contains("widht"), "{err}");
        o.set("rays", Value::Int(0)).unwrap();
        assert_eq!(
            o.over(Base::preset(EnvPreset::ENV_2_2)).unwrap_err().field,
            "rays"
        );
        let mut o = Overrides::default();
        o.set("lidar_range", Value::Float(f64::NAN)).unwrap();
        assert_eq!(
            o.over(Base::preset(EnvPreset::ENV_2_2)).unwrap_err().field,
            "lidar_range"
        );
    }
}
