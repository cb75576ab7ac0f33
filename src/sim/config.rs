//! Simulation parameters (section 3.2.3 of the thesis) and the 3×3 test-grid presets.
//!
//! A [`SimConfig`] is plain data: it serialises to TOML/JSON, every field has a documented
//! default, and [`SimConfig::validate`] rejects impossible values with the field's name before
//! an environment is ever built.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::action::ActionSet;
use super::bounds::{
    MAX_OBSTACLES, MAX_PLACEMENT_TRIES, MAX_RANGE, MAX_RAYS, MAX_STEPS, MAX_WORLD_SIDE,
    MIN_OBJECT_SIZE,
};
use super::error::ConfigError;
use super::level::LevelSize;

/// Side of the drone, the target and a default obstacle, in pixels (thesis 3.2.3).
pub const DEFAULT_OBJECT_SIZE: f32 = 32.0;

/// Where the drone starts an episode.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Spawn {
    /// Uniform over the free space, uniform heading.
    Random,
    /// The top-left corner, facing the world's centre.
    Corner,
    /// A fixed pose; `angle_deg` 0 = +x, 90 = up on screen.
    Fixed { x: f32, y: f32, angle_deg: f32 },
}

impl FromStr for Spawn {
    type Err = String;

    /// `random`, `corner` or `X,Y,ANGLE_DEG`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "random" => Ok(Spawn::Random),
            "corner" => Ok(Spawn::Corner),
            _ => {
                let parts: Vec<&str> = s.split(',').map(str::trim).collect();
                let parse = |p: &str| {
                    p.parse::<f32>()
                        .map_err(|_| format!("spawn: `{p}` is not a number"))
                };
                match parts.as_slice() {
                    [x, y, a] => Ok(Spawn::Fixed {
                        x: parse(x)?,
                        y: parse(y)?,
                        angle_deg: parse(a)?,
                    }),
                    _ => Err(format!(
                        "spawn: expected `random`, `corner` or `X,Y,ANGLE_DEG`, got `{s}`"
                    )),
                }
            }
        }
    }
}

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

impl LidarMode {
    pub const ALL: [LidarMode; 2] = [LidarMode::Swept, LidarMode::Ray];

    pub fn name(self) -> &'static str {
        match self {
            LidarMode::Ray => "ray",
            LidarMode::Swept => "swept",
        }
    }
}

impl FromStr for LidarMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        LidarMode::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("lidar mode: expected `swept` or `ray`, got `{s}`"))
    }
}

/// What the agent observes (thesis 3.2.3, "agent state type").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StateType {
    /// The thesis's state: `rays` normalised lidar readings, normalised speed, forward and
    /// lateral target distance (12 floats with 9 rays).
    Lidar,
    /// The thesis's state plus one float: how far the drone has wandered over the stuck
    /// test's window (the larger mean absolute deviation of its last
    /// [`STUCK_WINDOW`](super::reward::STUCK_WINDOW) positions ÷
    /// [`SPREAD_SCALE`](super::reward::SPREAD_SCALE), at most 1; 1 until the window fills;
    /// under 0.5 the stuck penalty fires).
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
}

impl StateType {
    pub const ALL: [StateType; 4] = [
        StateType::Lidar,
        StateType::LidarStuck,
        StateType::LidarBearing,
        StateType::Position,
    ];

    /// Number of floats in one observation.
    pub fn observation_size(self, rays: usize) -> usize {
        match self {
            StateType::Lidar => rays + 3,
            StateType::LidarStuck => rays + 4,
            StateType::LidarBearing => rays + 6,
            StateType::Position => 7,
        }
    }
}

impl FromStr for StateType {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "lidar" => Ok(StateType::Lidar),
            "lidar_stuck" => Ok(StateType::LidarStuck),
            "lidar_bearing" => Ok(StateType::LidarBearing),
            "position" => Ok(StateType::Position),
            _ => Err(format!(
                "state: expected `lidar_stuck`, `lidar_bearing`, `lidar` or `position`, got `{s}`"
            )),
        }
    }
}

/// Drone kinematics. Speeds are pixels per step, the turn rate degrees per step.
///
/// The defaults make all three test sizes flyable: at the initial 4 px/step a 250×200 world
/// is crossed in ~60 steps and an 800×640 one in ~250; a 90° turn takes 6 steps. The maximum
/// speed stays below the object size so the drone can never tunnel through an obstacle
/// (validated). It is 5 px/step because the 40 px lidar sees 24 px past the drone's box:
/// at 8 px/step that is three steps of warning, and most crashes of trained agents were at
/// full speed (agents trained at a maximum of 5 crash about a third less, BENCHMARKS.md).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Kinematics {
    pub initial_speed: f32,
    pub min_speed: f32,
    pub max_speed: f32,
    /// Speed change of one accelerate / decelerate action.
    pub speed_step: f32,
    pub turn_rate_deg: f32,
}

impl Default for Kinematics {
    fn default() -> Self {
        Kinematics {
            initial_speed: 4.0,
            min_speed: 2.0,
            max_speed: 5.0,
            speed_step: 1.0,
            turn_rate_deg: 15.0,
        }
    }
}

/// Every parameter of a simulation. Defaults are the thesis's (section 4.2) where it gives
/// one, and documented choices where it does not.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimConfig {
    pub width: f32,
    pub height: f32,
    /// Obstacles placed by the generator (ignored for levels loaded from files).
    pub obstacles: usize,
    /// Side of the drone, the target and generated obstacles.
    pub object_size: f32,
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
    pub action_set: ActionSet,
    /// Name of a reward function in [`super::reward::REWARD_NAMES`].
    pub reward: String,
    /// γ of the `geodesic` reward's potential-based shaping, which keeps the optimal
    /// policies only under the agent's own discount: a training run sets it to its
    /// `train.gamma` ([`crate::agent::RunConfig::new`]).
    pub shaping_discount: f32,
    /// Easy mode: the target spawns within `easy_radius` of the drone.
    pub easy: bool,
    pub easy_radius: f32,
    /// Re-place obstacles at every reset (true) or keep the first layout (false).
    pub replace_obstacles: bool,
    pub spawn: Spawn,
    pub state: StateType,
    /// Step limit; `None` means the default for the size of the level flown
    /// ([`SimConfig::max_steps_for`]).
    pub max_steps: Option<u32>,
    pub kinematics: Kinematics,
    /// Attempts per object before placement gives up with an error (Algorithm 9, bounded).
    pub placement_tries: u32,
}

impl Default for SimConfig {
    /// Env 2.2's generator and the thesis's sensors.
    fn default() -> Self {
        SimConfig {
            width: 0.0,
            height: 0.0,
            obstacles: 0,
            object_size: DEFAULT_OBJECT_SIZE,
            rays: 9,
            lidar_range: 40.0,
            lidar_mode: LidarMode::Swept,
            target_range: 400.0,
            action_set: ActionSet::Thesis12,
            reward: "thesis".to_owned(),
            shaping_discount: 0.99,
            easy: false,
            easy_radius: 128.0,
            replace_obstacles: true,
            spawn: Spawn::Random,
            state: StateType::LidarStuck,
            max_steps: None,
            kinematics: Kinematics::default(),
            placement_tries: 1000,
        }
        .with_preset(EnvPreset {
            size: 2,
            density: 2,
        })
    }
}

impl SimConfig {
    /// This config in test-grid cell `preset`: its size and its density's obstacle count for
    /// this config's object size; every other field is kept.
    pub fn with_preset(self, preset: EnvPreset) -> Self {
        let size = preset.level_size(self.object_size);
        SimConfig {
            width: size.width,
            height: size.height,
            obstacles: size.obstacles,
            ..self
        }
    }

    /// Whether this config generates the levels of `preset` (its size and obstacle count).
    pub fn is_preset(&self, preset: EnvPreset) -> bool {
        self.level_size() == preset.level_size(self.object_size)
    }

    /// Floats in one observation.
    pub fn observation_size(&self) -> usize {
        self.state.observation_size(self.rays)
    }

    /// A short, stable description of what each observation float means. Checkpoints store
    /// it so that a policy is never fed observations of another layout.
    pub fn observation_layout(&self) -> String {
        match self.state {
            StateType::Lidar => format!(
                "{}:speed/{}:target/{}",
                self.lidar_layout(),
                self.kinematics.max_speed,
                self.target_range
            ),
            StateType::LidarStuck | StateType::LidarBearing => format!(
                "{}:speed/{}:target/{}{}:spread{}/{}",
                self.lidar_layout(),
                self.kinematics.max_speed,
                self.target_range,
                if self.state == StateType::LidarBearing {
                    ":bearing"
                } else {
                    ""
                },
                super::reward::STUCK_WINDOW,
                super::reward::SPREAD_SCALE
            ),
            StateType::Position => format!("position:speed/{}", self.kinematics.max_speed),
        }
    }

    /// Names of the observation's entries, in the order the env writes them.
    pub fn observation_names(&self) -> Vec<String> {
        match self.state {
            StateType::Lidar | StateType::LidarStuck | StateType::LidarBearing => {
                let mut names: Vec<String> = (0..self.rays).map(|i| format!("ray {i}")).collect();
                names.extend(["speed", "target fwd", "target lat"].map(str::to_owned));
                if self.state == StateType::LidarBearing {
                    names.extend(["bearing fwd", "bearing lat"].map(str::to_owned));
                }
                if self.state != StateType::Lidar {
                    names.push("spread".to_owned());
                }
                names
            }
            StateType::Position => ["x", "y", "cos", "sin", "speed", "target x", "target y"]
                .map(str::to_owned)
                .to_vec(),
        }
    }

    /// The least and greatest value of each observation entry, in the order of
    /// [`SimConfig::observation_names`]: lidar readings, speed and spread are fractions of
    /// their range; target readings and directions lie in [-1, 1] (the target sensor's
    /// readings become a unit direction beyond its range).
    pub fn observation_bounds(&self) -> Vec<(f32, f32)> {
        let unit = (0.0, 1.0);
        let signed = (-1.0, 1.0);
        match self.state {
            StateType::Lidar | StateType::LidarStuck | StateType::LidarBearing => {
                let mut bounds = vec![unit; self.rays];
                bounds.extend([unit, signed, signed]);
                if self.state == StateType::LidarBearing {
                    bounds.extend([signed, signed]);
                }
                if self.state != StateType::Lidar {
                    bounds.push(unit);
                }
                bounds
            }
            StateType::Position => vec![unit, unit, signed, signed, unit, unit, unit],
        }
    }

    /// `lidar9x40` for the thesis's centre rays, `swept9x40` for swept readings.
    fn lidar_layout(&self) -> String {
        let kind = match self.lidar_mode {
            LidarMode::Ray => "lidar",
            LidarMode::Swept => "swept",
        };
        format!("{kind}{}x{}", self.rays, self.lidar_range)
    }

    /// How far out of the drone's centre the lidar's readings start: half the drone's side
    /// for swept readings (see [`LidarMode::Swept`]), 0 for centre rays.
    pub fn lidar_margin(&self) -> f32 {
        match self.lidar_mode {
            LidarMode::Ray => 0.0,
            LidarMode::Swept => self.object_size / 2.0,
        }
    }

    /// What the generator draws when a level is generated from this config alone.
    pub fn level_size(&self) -> LevelSize {
        LevelSize {
            width: self.width,
            height: self.height,
            obstacles: self.obstacles,
        }
    }

    /// The step limit of a `width`×`height` level: `max_steps` or, by default, three times
    /// the steps needed to fly its width plus height at the initial speed (540 for env
    /// 2.2), generous enough for detours around obstacles while a hovering or circling
    /// agent still times out; at most [`MAX_STEPS`].
    pub fn max_steps_for(&self, width: f32, height: f32) -> u32 {
        self.max_steps.unwrap_or_else(|| {
            ((3.0 * (width + height) / self.kinematics.initial_speed).ceil() as u32).min(MAX_STEPS)
        })
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let at_most = |field: &'static str, v: f32, max: f32| {
            ConfigError::check(v <= max, field, || {
                format!("must be at most {max} px, got {v}")
            })
        };
        let positive = |field: &'static str, v: f32| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ConfigError::new(
                    field,
                    format!("must be a positive number, got {v}"),
                ))
            }
        };
        positive("object_size", self.object_size)?;
        positive("width", self.width)?;
        positive("height", self.height)?;
        at_most("width", self.width, MAX_WORLD_SIDE)?;
        at_most("height", self.height, MAX_WORLD_SIDE)?;
        if self.object_size < MIN_OBJECT_SIZE {
            return Err(ConfigError::new(
                "object_size",
                format!(
                    "must be at least {MIN_OBJECT_SIZE} px, got {}",
                    self.object_size
                ),
            ));
        }
        if self.obstacles > MAX_OBSTACLES {
            return Err(ConfigError::new(
                "obstacles",
                format!("must be at most {MAX_OBSTACLES}, got {}", self.obstacles),
            ));
        }
        if self.width < self.object_size || self.height < self.object_size {
            return Err(ConfigError::new(
                "width",
                format!(
                    "a {}×{} world cannot hold an object of size {}",
                    self.width, self.height, self.object_size
                ),
            ));
        }
        if self.rays == 0 || self.rays > MAX_RAYS {
            return Err(ConfigError::new(
                "rays",
                format!("must be between 1 and {MAX_RAYS}, got {}", self.rays),
            ));
        }
        positive("lidar_range", self.lidar_range)?;
        at_most("lidar_range", self.lidar_range, MAX_RANGE)?;
        if self.lidar_range <= self.lidar_margin() {
            return Err(ConfigError::new(
                "lidar_range",
                format!(
                    "a swept lidar must reach past half the drone's side ({}), got {}",
                    self.lidar_margin(),
                    self.lidar_range
                ),
            ));
        }
        positive("target_range", self.target_range)?;
        at_most("target_range", self.target_range, MAX_RANGE)?;
        positive("easy_radius", self.easy_radius)?;
        at_most("easy_radius", self.easy_radius, MAX_RANGE)?;
        super::reward::check_name(&self.reward)?;
        if !(self.shaping_discount > 0.0 && self.shaping_discount <= 1.0) {
            return Err(ConfigError::new(
                "shaping_discount",
                format!("must be in (0, 1], got {}", self.shaping_discount),
            ));
        }
        let k = &self.kinematics;
        positive("kinematics.min_speed", k.min_speed)?;
        positive("kinematics.max_speed", k.max_speed)?;
        if !(k.speed_step.is_finite() && k.speed_step >= 0.0) {
            return Err(ConfigError::new(
                "kinematics.speed_step",
                format!("must be a non-negative number, got {}", k.speed_step),
            ));
        }
        if !k.turn_rate_deg.is_finite() {
            return Err(ConfigError::new(
                "kinematics.turn_rate_deg",
                "must be finite",
            ));
        }
        if k.min_speed > k.max_speed {
            return Err(ConfigError::new(
                "kinematics.min_speed",
                format!("{} exceeds max_speed {}", k.min_speed, k.max_speed),
            ));
        }
        if !(k.min_speed..=k.max_speed).contains(&k.initial_speed) {
            return Err(ConfigError::new(
                "kinematics.initial_speed",
                format!(
                    "{} is outside [min_speed, max_speed] = [{}, {}]",
                    k.initial_speed, k.min_speed, k.max_speed
                ),
            ));
        }
        if k.max_speed >= self.object_size {
            return Err(ConfigError::new(
                "kinematics.max_speed",
                format!(
                    "{} must stay below object_size {} or the drone could tunnel through obstacles",
                    k.max_speed, self.object_size
                ),
            ));
        }
        if let Spawn::Fixed { x, y, angle_deg } = self.spawn {
            let half = self.object_size / 2.0;
            let inside = x.is_finite()
                && y.is_finite()
                && (half..=self.width - half).contains(&x)
                && (half..=self.height - half).contains(&y);
            if !inside || !angle_deg.is_finite() {
                return Err(ConfigError::new(
                    "spawn",
                    format!(
                        "fixed spawn ({x}, {y}, {angle_deg}°) puts the drone outside the world"
                    ),
                ));
            }
        }
        if let Some(steps) = self.max_steps
            && !(1..=MAX_STEPS).contains(&steps)
        {
            return Err(ConfigError::new(
                "max_steps",
                format!("must be between 1 and {MAX_STEPS}, got {steps}"),
            ));
        }
        if !(1..=MAX_PLACEMENT_TRIES).contains(&self.placement_tries) {
            return Err(ConfigError::new(
                "placement_tries",
                format!(
                    "must be between 1 and {MAX_PLACEMENT_TRIES}, got {}",
                    self.placement_tries
                ),
            ));
        }
        Ok(())
    }

    /// Reads a TOML (`.toml`) or JSON (anything else) config file.
    pub fn load(path: &std::path::Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            ConfigError::new("file", format!("cannot read {}: {e}", path.display()))
        })?;
        if path.extension().is_some_and(|e| e == "toml") {
            let config: SimConfig =
                toml::from_str(&text).map_err(|e| ConfigError::new("file", e.to_string()))?;
            config.validate()?;
            Ok(config)
        } else {
            SimConfig::from_json(&text)
        }
    }

    /// A validated config from JSON text (a file's, or the Python package's `config` dict);
    /// fields left out keep their defaults.
    pub fn from_json(text: &str) -> Result<Self, ConfigError> {
        let mut json = serde_json::Deserializer::from_str(text);
        let config: SimConfig = serde_path_to_error::deserialize(&mut json)
            .map_err(|e| ConfigError::new("file", format!("at `{}`: {}", e.path(), e.inner())))?;
        config.validate()?;
        Ok(config)
    }
}

/// A cell of the thesis's 3×3 test grid, named `"size.density"` (e.g. `"2.3"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct EnvPreset {
    /// 1 = 250×200, 2 = 400×320, 3 = 800×640.
    pub size: u8,
    /// 1 ≈ 4 %, 2 ≈ 6 %, 3 ≈ 7.5 % of the area covered by obstacles.
    pub density: u8,
}

impl EnvPreset {
    /// All nine cells, size-major (the thesis's row order).
    pub const GRID: [EnvPreset; 9] = {
        let mut cells = [EnvPreset {
            size: 1,
            density: 1,
        }; 9];
        let mut i = 0;
        while i < 9 {
            cells[i] = EnvPreset {
                size: 1 + i as u8 / 3,
                density: 1 + i as u8 % 3,
            };
            i += 1;
        }
        cells
    };

    /// [`EnvPreset::GRID`]'s cells in order.
    pub fn grid() -> impl Iterator<Item = EnvPreset> {
        EnvPreset::GRID.into_iter()
    }

    pub fn width(self) -> f32 {
        [250.0, 400.0, 800.0][usize::from(self.size - 1)]
    }

    pub fn height(self) -> f32 {
        [200.0, 320.0, 640.0][usize::from(self.size - 1)]
    }

    /// Fraction of the world's area covered by obstacles.
    pub fn density_fraction(self) -> f32 {
        [0.04, 0.06, 0.075][usize::from(self.density - 1)]
    }

    /// What the generator draws in this cell for objects of side `object_size`.
    pub fn level_size(self, object_size: f32) -> LevelSize {
        LevelSize {
            width: self.width(),
            height: self.height(),
            obstacles: self.obstacle_count(object_size),
        }
    }

    /// Obstacles of side `object_size` that cover the cell's density, rounded to nearest
    /// (env 2.2 gives the thesis's 8 obstacles).
    pub fn obstacle_count(self, object_size: f32) -> usize {
        obstacles_for_density(
            self.width(),
            self.height(),
            self.density_fraction(),
            object_size,
        )
    }
}

/// Obstacles of side `object_size` covering `density` of a `width`×`height` world, at least 1.
pub fn obstacles_for_density(width: f32, height: f32, density: f32, object_size: f32) -> usize {
    ((density * width * height) / (object_size * object_size))
        .round()
        .max(1.0) as usize
}

impl fmt::Display for EnvPreset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.size, self.density)
    }
}

impl FromStr for EnvPreset {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad =
            || format!("env: expected a grid cell like `2.3` (size 1-3, density 1-3), got `{s}`");
        let (size, density) = s.split_once('.').ok_or_else(bad)?;
        let size: u8 = size.parse().map_err(|_| bad())?;
        let density: u8 = density.parse().map_err(|_| bad())?;
        if (1..=3).contains(&size) && (1..=3).contains(&density) {
            Ok(EnvPreset { size, density })
        } else {
            Err(bad())
        }
    }
}

impl TryFrom<String> for EnvPreset {
    type Error = String;
    fn try_from(s: String) -> Result<Self, Self::Error> {
        s.parse()
    }
}

impl From<EnvPreset> for String {
    fn from(p: EnvPreset) -> String {
        p.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_presets_match_the_thesis() {
        let counts: Vec<usize> = EnvPreset::grid().map(|p| p.obstacle_count(32.0)).collect();
        assert_eq!(counts, [2, 3, 4, 5, 8, 9, 20, 30, 38]);
        let p: EnvPreset = "3.1".parse().unwrap();
        assert_eq!((p.width(), p.height()), (800.0, 640.0));
        assert_eq!(p.to_string(), "3.1");
        for bad in ["4.1", "1.0", "2", "a.b", "2.2.2"] {
            assert!(bad.parse::<EnvPreset>().is_err(), "{bad}");
        }
    }

    #[test]
    fn default_config_is_valid_and_the_thesis_state_has_twelve_inputs() {
        let c = SimConfig::default();
        c.validate().unwrap();
        assert_eq!(c.observation_size(), 13);
        assert_eq!(c.max_steps_for(c.width, c.height), 540);
        let thesis = SimConfig {
            state: StateType::Lidar,
            ..c.clone()
        };
        assert_eq!(thesis.observation_size(), 12);
        assert_ne!(thesis.observation_layout(), c.observation_layout());
        assert_eq!(
            "lidar_stuck".parse::<StateType>(),
            Ok(StateType::LidarStuck)
        );
        let bearing = SimConfig {
            state: "lidar_bearing".parse().unwrap(),
            ..c.clone()
        };
        assert_eq!(bearing.observation_size(), 15);
        assert_eq!(
            bearing.observation_layout(),
            "swept9x40:speed/5:target/400:bearing:spread32/14"
        );
        assert_eq!(
            c.observation_layout(),
            "swept9x40:speed/5:target/400:spread32/14"
        );
        let rays = SimConfig {
            lidar_mode: LidarMode::Ray,
            ..thesis
        };
        // The thesis's sensors keep the layout their checkpoints were saved with.
        assert_eq!(rays.observation_layout(), "lidar9x40:speed/5:target/400");
        assert_eq!(rays.lidar_margin(), 0.0);
        rays.validate().unwrap();
        assert_eq!("ray".parse::<LidarMode>(), Ok(LidarMode::Ray));
        assert!("box".parse::<LidarMode>().is_err());
    }

    #[test]
    fn every_observation_entry_has_a_name() {
        for state in StateType::ALL {
            let config = SimConfig {
                state,
                ..SimConfig::default()
            };
            assert_eq!(
                config.observation_names().len(),
                config.observation_size(),
                "{state:?}"
            );
        }
        let bearing = SimConfig {
            state: StateType::LidarBearing,
            ..SimConfig::default()
        };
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
        type Case = (&'static str, fn(&mut SimConfig));
        let cases: [Case; 8] = [
            ("width", |c| c.width = f32::NAN),
            ("rays", |c| c.rays = 0),
            ("lidar_range", |c| c.lidar_range = -1.0),
            // A swept reading starts at the drone's half side (16 px).
            ("lidar_range", |c| c.lidar_range = 12.0),
            ("reward", |c| c.reward = "nope".into()),
            ("kinematics.max_speed", |c| c.kinematics.max_speed = 40.0),
            ("kinematics.initial_speed", |c| {
                c.kinematics.initial_speed = 100.0
            }),
            ("spawn", |c| {
                c.spawn = Spawn::Fixed {
                    x: -5.0,
                    y: 10.0,
                    angle_deg: 0.0,
                }
            }),
        ];
        for (field, mutate) in cases {
            let mut c = SimConfig::default();
            mutate(&mut c);
            let err = c.validate().unwrap_err();
            assert_eq!(err.field, field, "{err}");
        }
    }

    #[test]
    fn config_round_trips_through_toml_and_rejects_unknown_fields() {
        let c = SimConfig {
            spawn: Spawn::Fixed {
                x: 50.0,
                y: 60.0,
                angle_deg: 90.0,
            },
            ..SimConfig::default()
        };
        let text = toml::to_string(&c).unwrap();
        assert_eq!(toml::from_str::<SimConfig>(&text).unwrap(), c);
        assert!(toml::from_str::<SimConfig>("widht = 3.0").is_err());
    }

    #[test]
    fn spawn_parses_from_the_command_line() {
        assert_eq!("corner".parse::<Spawn>().unwrap(), Spawn::Corner);
        assert_eq!(
            "10, 20, 90".parse::<Spawn>().unwrap(),
            Spawn::Fixed {
                x: 10.0,
                y: 20.0,
                angle_deg: 90.0
            }
        );
        assert!("10,20".parse::<Spawn>().is_err());
    }
}
