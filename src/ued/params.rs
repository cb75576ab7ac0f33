//! Level parameters that curricula choose (size and obstacle count), their ranges, and
//! generating a feasible level from them.

use rand::RngExt;
use serde::{Deserialize, Serialize};

use crate::sim::bounds::MAX_WORLD_SIDE;
use crate::sim::level::{Feasibility, feasible_with, generate};
use crate::sim::{ConfigError, Level, SimConfig, SimRng};

/// The difficulty knobs of a generated level.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LevelParams {
    pub width: f32,
    pub height: f32,
    pub obstacles: usize,
}

impl LevelParams {
    /// Fraction of the area the obstacles cover.
    pub fn density(&self, object_size: f32) -> f32 {
        self.obstacles as f32 * object_size * object_size / (self.width * self.height)
    }

    /// The generator config: `base`'s object size and spawn rules at this size and count.
    pub fn config(&self, base: &SimConfig) -> SimConfig {
        SimConfig {
            width: self.width,
            height: self.height,
            obstacles: self.obstacles,
            ..base.clone()
        }
    }

    pub fn of_level(level: &Level) -> LevelParams {
        LevelParams {
            width: level.width,
            height: level.height,
            obstacles: level.obstacles.len(),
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
    pub max_density: f32,
}

impl Default for ParamRanges {
    /// From env 1.x (250×200) to env 3.x (800×640), aspect 0.6–1.0 around the grid's
    /// 0.8, up to the grid's densest 7.5 %.
    fn default() -> Self {
        ParamRanges {
            min_width: 250.0,
            max_width: 800.0,
            min_aspect: 0.6,
            max_aspect: 1.0,
            max_density: 0.075,
        }
    }
}

impl ParamRanges {
    pub fn validate(&self) -> Result<(), ConfigError> {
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
        })
    }

    /// The most obstacles of side `object_size` a `width`×`height` level may hold.
    pub fn max_obstacles(&self, width: f32, height: f32, object_size: f32) -> usize {
        ((self.max_density * width * height) / (object_size * object_size)).floor() as usize
    }

    /// Uniform width, aspect ratio and density (domain randomisation).
    pub fn sample(&self, object_size: f32, rng: &mut SimRng) -> LevelParams {
        let width = uniform(rng, self.min_width, self.max_width);
        let height = width * uniform(rng, self.min_aspect, self.max_aspect);
        let density = uniform(rng, 0.0, self.max_density);
        self.params_at(width, height, density, object_size)
    }

    /// The level of `width`×`height` closest to `density`, never above the maximum.
    pub fn params_at(
        &self,
        width: f32,
        height: f32,
        density: f32,
        object_size: f32,
    ) -> LevelParams {
        let count = ((density * width * height) / (object_size * object_size)).round() as usize;
        LevelParams {
            width,
            height,
            obstacles: count.min(self.max_obstacles(width, height, object_size)),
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

/// A level of `params` that the A* check can solve: up to `tries` layouts, each from the
/// next seed of `rng`. `None` if every layout was blocked or could not be placed.
pub fn feasible_level(
    params: &LevelParams,
    base: &SimConfig,
    tries: u32,
    rng: &mut SimRng,
) -> Option<Level> {
    let config = params.config(base);
    let check = Feasibility::for_object_size(base.object_size);
    (0..tries).find_map(|_| {
        let level = generate(&config, rng.random()).ok()?;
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
) -> anyhow::Result<Level> {
    let mut p = *params;
    loop {
        if let Some(level) = feasible_level(&p, base, tries, rng) {
            return Ok(level);
        }
        if p.obstacles == 0 {
            anyhow::bail!(
                "no feasible {}×{} level even without obstacles",
                p.width,
                p.height
            );
        }
        p.obstacles -= 1;
    }
}
