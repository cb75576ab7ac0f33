//! Level parameters that curricula choose (size, obstacle count, for structured levels the
//! family's walls, and where the run designs them the conditions), their ranges, and
//! generating a feasible level from them.

use crate::error::LearnError;
use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::designed_conditions;
use quadseek_sim::bounds::MAX_WORLD_SIDE;
use quadseek_sim::config::{Choice, obstacle_count, obstacle_count_within};
use quadseek_sim::level::MAX_WALLS;
use quadseek_sim::level::{Family, Feasibility, Structure, feasible_with, generate_structured};
use quadseek_sim::{
    ConditionsConfig, ConfigError, GeneratorConfig, Level, LevelSize, PlacementError,
    RandomisedConditions, SimConfig, SimRng,
};

/// The difficulty knobs of a generated level.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LevelParams {
    pub width: f32,
    pub height: f32,
    /// Squares, besides any walls.
    pub obstacles: usize,
    /// The walls (none for [`Family::Squares`]).
    #[serde(default)]
    pub structure: Structure,
    /// The conditions the level is flown in, where the curriculum designs them
    /// ([`super::designed_conditions`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub conditions: Option<ConditionsConfig>,
}

impl LevelParams {
    /// Fraction of the area the obstacles cover.
    pub fn density(&self, object_size: f32) -> f32 {
        LevelSize {
            width: self.width,
            height: self.height,
            obstacles: self.obstacles,
        }
        .density(object_size)
    }

    /// The generator: `base`'s object size and spawn rules at this size, count and
    /// structure.
    pub fn generator(&self, base: &SimConfig) -> GeneratorConfig {
        GeneratorConfig {
            structure: self.structure,
            ..base.generator().with_size(LevelSize {
                width: self.width,
                height: self.height,
                obstacles: self.obstacles,
            })
        }
    }

    pub fn of_level(level: &Level) -> LevelParams {
        LevelParams {
            width: level.width(),
            height: level.height(),
            obstacles: level.obstacles().len(),
            structure: Structure::default(),
            conditions: None,
        }
    }

    /// `level` with these parameters' conditions as its own, where they have any.
    pub fn flown_in_its_conditions(&self, level: Level) -> crate::error::Result<Level> {
        match &self.conditions {
            Some(c) => Ok(level.with_conditions(c)?),
            None => Ok(level),
        }
    }

    /// The level of these parameters drawn from `seed`.
    pub fn generate(&self, base: &SimConfig, seed: u64) -> Result<Level, PlacementError> {
        generate_structured(&self.generator(base), seed)
    }
}

/// The level families a curriculum draws from, each equally likely.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Families(u8);

impl Families {
    /// Algorithm 9's squares alone: the thesis's generator.
    pub const SQUARES: Families = Families(1);

    pub fn of(families: &[Family]) -> Families {
        Families(families.iter().fold(0, |bits, &f| bits | Families::bit(f)))
    }

    fn bit(family: Family) -> u8 {
        1 << <Family as Choice>::ALL
            .iter()
            .position(|&f| f == family)
            .expect("a family of ALL")
    }

    pub fn list(self) -> Vec<Family> {
        <Family as Choice>::ALL
            .iter()
            .copied()
            .filter(|&f| self.0 & Families::bit(f) != 0)
            .collect()
    }
}

impl Default for Families {
    fn default() -> Self {
        Families::SQUARES
    }
}

impl std::str::FromStr for Families {
    type Err = String;
    /// A comma-separated list: `squares,maze`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let list = s
            .split(',')
            .map(|name| name.trim().parse())
            .collect::<Result<Vec<Family>, _>>()?;
        Ok(Families::of(&list))
    }
}

impl Serialize for Families {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.list().serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for Families {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        Ok(Families::of(&Vec::<Family>::deserialize(deserializer)?))
    }
}

/// The ranges a structured level's knobs are drawn from.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StructureRanges {
    /// Walls (segments, walls across, cups) from 1 to this.
    pub max_walls: u32,
    pub min_wall_length: f32,
    pub max_wall_length: f32,
    /// Doors, cup mouths and corridors, px.
    pub min_door: f32,
    pub max_door: f32,
    pub min_cup_depth: f32,
    pub max_cup_depth: f32,
}

impl Default for StructureRanges {
    /// Doors from a little over the drone (48 px for 32) to five drones wide,
    /// cups from two to six drones deep.
    fn default() -> Self {
        StructureRanges {
            max_walls: 5,
            min_wall_length: 0.3,
            max_wall_length: 0.8,
            min_door: 48.0,
            max_door: 160.0,
            min_cup_depth: 64.0,
            max_cup_depth: 192.0,
        }
    }
}

impl StructureRanges {
    fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::count(
            "ranges.structure.max_walls",
            u64::from(self.max_walls),
            u64::from(MAX_WALLS),
        )?;
        let ordered = |field, lo: f32, hi: f32| {
            ConfigError::check(lo.is_finite() && hi.is_finite() && lo <= hi, field, || {
                format!("must be finite and at least its minimum ({lo}), got {hi}")
            })
        };
        ordered(
            "ranges.structure.max_wall_length",
            self.min_wall_length,
            self.max_wall_length,
        )?;
        ordered("ranges.structure.max_door", self.min_door, self.max_door)?;
        ordered(
            "ranges.structure.max_cup_depth",
            self.min_cup_depth,
            self.max_cup_depth,
        )?;
        // The extremes must make valid structures.
        for (walls, wall_length, door, cup_depth) in [
            (1, self.min_wall_length, self.min_door, self.min_cup_depth),
            (
                self.max_walls,
                self.max_wall_length,
                self.max_door,
                self.max_cup_depth,
            ),
        ] {
            Structure {
                family: Family::Walls,
                walls,
                wall_length,
                door,
                cup_depth,
            }
            .validate()
            .map_err(|e| ConfigError::new("ranges.structure", e.to_string()))?;
        }
        Ok(())
    }

    /// Uniform knobs of `family`.
    fn sample(&self, family: Family, rng: &mut SimRng) -> Structure {
        Structure {
            family,
            walls: rng.random_range(1..=self.max_walls),
            wall_length: uniform(rng, self.min_wall_length, self.max_wall_length),
            door: uniform(rng, self.min_door, self.max_door),
            cup_depth: uniform(rng, self.min_cup_depth, self.max_cup_depth),
        }
    }
}

/// The space every method draws from: the thesis grid's sizes and densities, and the
/// aspect ratios of a curriculum that grows width and height independently.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ParamRanges {
    pub min_width: f32,
    pub max_width: f32,
    /// Height ÷ width.
    pub min_aspect: f32,
    pub max_aspect: f32,
    /// Of the squares (walls come on top).
    pub max_density: f32,
    /// What the levels are made of.
    #[serde(default)]
    pub families: Families,
    #[serde(default)]
    pub structure: StructureRanges,
    /// The bounds of the conditions designed with each level (all 0: layouts alone).
    #[serde(default, skip_serializing_if = "designs_nothing")]
    pub conditions: RandomisedConditions,
}

fn designs_nothing(conditions: &RandomisedConditions) -> bool {
    !conditions.is_on()
}

impl Default for ParamRanges {
    /// From env 1.x (250×200) to env 3.x (800×640), aspect 0.6–1.0 around the grid's
    /// 0.8, up to the grid's densest 7.5 %. Reaching 15 % (to put `dense_small`'s 10 % in
    /// reach) cost DR 6 points on the grid and gained nothing on the suite or the held-out
    /// levels over six seeds (BENCHMARKS.md, "The default ranges, decided").
    fn default() -> Self {
        ParamRanges {
            min_width: 250.0,
            max_width: 800.0,
            min_aspect: 0.6,
            max_aspect: 1.0,
            max_density: 0.075,
            families: Families::SQUARES,
            structure: StructureRanges::default(),
            conditions: RandomisedConditions::default(),
        }
    }
}

impl ParamRanges {
    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        let at_least = |field, min: f32, name, max: f32| {
            ConfigError::check(max.is_finite() && min <= max, field, || {
                format!("must be a finite number of at least {name} ({min}), got {max}")
            })
        };
        ConfigError::positive("ranges.min_width", f64::from(self.min_width))?;
        at_least(
            "ranges.max_width",
            self.min_width,
            "min_width",
            self.max_width,
        )?;
        ConfigError::check(self.max_width <= MAX_WORLD_SIDE, "ranges.max_width", || {
            format!(
                "must be at most {MAX_WORLD_SIDE} px, got {}",
                self.max_width
            )
        })?;
        ConfigError::positive("ranges.min_aspect", f64::from(self.min_aspect))?;
        at_least(
            "ranges.max_aspect",
            self.min_aspect,
            "min_aspect",
            self.max_aspect,
        )?;
        let d = self.max_density;
        ConfigError::check(d > 0.0 && d < 0.5, "ranges.max_density", || {
            format!("must be in (0, 0.5), got {d}")
        })?;
        ConfigError::check(!self.families.list().is_empty(), "ranges.families", || {
            "names no level family".to_owned()
        })?;
        self.structure.validate()
    }

    /// The most obstacles of side `object_size` a `width`×`height` level may hold.
    pub fn max_obstacles(&self, width: f32, height: f32, object_size: f32) -> usize {
        obstacle_count_within(width, height, self.max_density, object_size)
    }

    /// A uniform family (drawn only when there is a choice), width, aspect ratio and
    /// density, then the family's knobs and the designed conditions (domain
    /// randomisation).
    pub fn sample(&self, object_size: f32, rng: &mut SimRng) -> LevelParams {
        let families = self.families.list();
        let family = match families.len() {
            1 => families[0],
            n => families[rng.random_range(0..n)],
        };
        let width = uniform(rng, self.min_width, self.max_width);
        let height = width * uniform(rng, self.min_aspect, self.max_aspect);
        let density = uniform(rng, 0.0, self.max_density);
        let mut params = self.params_at(width, height, density, object_size);
        if family != Family::Squares {
            params.structure = self.structure.sample(family, rng);
        }
        params.conditions = self.designs_conditions().then(|| {
            let point = designed_conditions::sample_point(&self.conditions, rng);
            designed_conditions::conditions_at(&self.conditions, &point)
        });
        params
    }

    /// Whether each level comes with conditions of its own.
    pub fn designs_conditions(&self) -> bool {
        self.conditions.is_on()
    }

    /// The level of `width`×`height` closest to `density`, never above the maximum.
    pub fn params_at(
        &self,
        width: f32,
        height: f32,
        density: f32,
        object_size: f32,
    ) -> LevelParams {
        let count = obstacle_count(width, height, density, object_size);
        LevelParams {
            width,
            height,
            obstacles: count.min(self.max_obstacles(width, height, object_size)),
            structure: Structure::default(),
            conditions: None,
        }
    }
}

pub fn uniform(rng: &mut SimRng, lo: f32, hi: f32) -> f32 {
    if hi > lo {
        rng.random_range(lo..hi)
    } else {
        lo
    }
}

/// A level of `params`, flown in its conditions. A layout that cannot be placed loses a
/// square, and walls that leave no room for the drone and the target, without squares, are
/// dropped.
pub fn place(
    params: LevelParams,
    base: &SimConfig,
    rng: &mut SimRng,
) -> crate::error::Result<Level> {
    let mut p = params;
    loop {
        match p.generate(base, rng.random()) {
            Ok(level) => return p.flown_in_its_conditions(level),
            Err(_) if p.obstacles > 0 => p.obstacles -= 1,
            Err(_) if p.structure.family != Family::Squares => p.structure = Structure::default(),
            Err(e) => return Err(e.into()),
        }
    }
}

/// A level of `params` that the A* check can solve: up to `tries` layouts, each from the
/// next seed of `rng`. `None` if every layout was blocked or could not be placed.
pub fn feasible_level(
    params: &LevelParams,
    base: &SimConfig,
    tries: u32,
    rng: &mut SimRng,
) -> Option<Level> {
    let check = Feasibility::for_object_size(base.object_size());
    (0..tries).find_map(|_| {
        let level = params.generate(base, rng.random()).ok()?;
        feasible_with(&level, &check).then_some(level)
    })
}

/// Like [`feasible_level`], but removing obstacles (the thesis: "lower the density")
/// until a layout is feasible. Fails only when not even an empty level of that size is.
pub fn feasible_level_lowering(
    params: &LevelParams,
    base: &SimConfig,
    tries: u32,
    rng: &mut SimRng,
) -> crate::error::Result<Level> {
    let mut p = *params;
    loop {
        if let Some(level) = feasible_level(&p, base, tries, rng) {
            return Ok(level);
        }
        if p.obstacles == 0 {
            return Err(LearnError::Usage(format!(
                "no feasible {}×{} level even without obstacles",
                p.width, p.height
            )));
        }
        p.obstacles -= 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn families_are_drawn_and_built_as_asked() {
        let ranges = ParamRanges {
            families: "maze,traps".parse().unwrap(),
            ..ParamRanges::default()
        };
        ranges.validate().unwrap();
        assert_eq!(ranges.families.list(), [Family::Traps, Family::Maze]);
        let base = SimConfig::default();
        let mut rng = quadseek_sim::rng_from_seed(1);
        let mut seen = std::collections::HashSet::new();
        let mut walled = 0;
        for _ in 0..40 {
            let params = ranges.sample(base.object_size(), &mut rng);
            seen.insert(params.structure.family);
            let level = place(params, &base, &mut rng).unwrap();
            level.validate(base.object_size()).unwrap();
            // Walls are longer than wide; squares are not. A small world may have room for
            // no wall (a maze of one row of two cells) or lose them to placement.
            walled += usize::from(level.obstacles().iter().any(|o| o.w != o.h));
        }
        assert_eq!(seen.len(), 2, "both families drawn");
        assert!(walled >= 30, "{walled} of 40 levels have walls");
        let json = serde_json::to_string(&ranges).unwrap();
        assert!(json.contains(r#""families":["traps","maze"]"#), "{json}");
        assert_eq!(serde_json::from_str::<ParamRanges>(&json).unwrap(), ranges);
        let none = ParamRanges {
            families: Families::of(&[]),
            ..ParamRanges::default()
        };
        assert_eq!(none.validate().unwrap_err().field, "ranges.families");
        assert!("squares,nope".parse::<Families>().is_err());
    }
}
