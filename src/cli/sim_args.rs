//! The simulation flags every sim command takes: a grid preset plus overrides.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;

use crate::sim::config::obstacles_for_density;
use crate::sim::{ActionSet, EnvPreset, LevelSource, LidarMode, SimConfig, Spawn, StateType};

/// A grid cell, or the whole grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EnvChoice {
    Cell(EnvPreset),
    Grid,
}

impl std::str::FromStr for EnvChoice {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s == "grid" {
            Ok(EnvChoice::Grid)
        } else {
            s.parse().map(EnvChoice::Cell)
        }
    }
}

impl EnvChoice {
    /// Where a run on this choice gets its levels.
    pub fn source(self) -> LevelSource {
        match self {
            EnvChoice::Cell(_) => LevelSource::Generated,
            EnvChoice::Grid => LevelSource::Grid,
        }
    }

    /// The cell whose size and density fill the config (env 2.2 stands for the grid's
    /// per-episode cells).
    fn preset(self) -> EnvPreset {
        match self {
            EnvChoice::Cell(p) => p,
            EnvChoice::Grid => EnvPreset {
                size: 2,
                density: 2,
            },
        }
    }
}

#[derive(Args, Debug, Clone)]
pub struct SimArgs {
    /// Test-grid cell `SIZE.DENSITY`: sizes 1-3 = 250×200, 400×320, 800×640; densities
    /// 1-3 ≈ 4 %, 6 %, 7.5 % of the area covered. `grid` (training only): every episode in
    /// a cell drawn uniformly from all nine.
    #[arg(long, default_value = "2.2", value_name = "CELL")]
    pub env: EnvChoice,
    /// A TOML or JSON simulation config; flags given here override it.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// World width in pixels (keeps the density of the preset or the --config file unless
    /// --obstacles is given).
    #[arg(long)]
    pub width: Option<f32>,
    /// World height in pixels.
    #[arg(long)]
    pub height: Option<f32>,
    /// Number of obstacles.
    #[arg(long)]
    pub obstacles: Option<usize>,
    /// Side of the drone, the target and the obstacles, in pixels.
    #[arg(long)]
    pub object_size: Option<f32>,
    /// Lidar rays: odd = 180° in front, even = 360°.
    #[arg(long)]
    pub rays: Option<usize>,
    /// Lidar range in pixels.
    #[arg(long)]
    pub lidar_range: Option<f32>,
    /// What a lidar reading measures: swept (how far the drone's box can fly along the
    /// ray) or ray (the thesis's distance from the drone's centre).
    #[arg(long)]
    pub lidar_mode: Option<LidarMode>,
    /// Target sensor range in pixels (beyond it only the direction is given).
    #[arg(long)]
    pub target_range: Option<f32>,
    /// thesis12, basic8, move6 or move4.
    #[arg(long)]
    pub action_set: Option<ActionSet>,
    /// Reward function: thesis, progress, sparse, geodesic, geodesic_progress,
    /// geodesic_slack or geodesic_clock.
    #[arg(long)]
    pub reward: Option<String>,
    /// Easy mode: the target spawns near the drone.
    #[arg(long)]
    pub easy: bool,
    /// Keep the obstacle layout between episodes instead of re-placing it.
    #[arg(long)]
    pub keep_obstacles: bool,
    /// Drone spawn: random, corner or X,Y,ANGLE_DEG.
    #[arg(long)]
    pub spawn: Option<Spawn>,
    /// Observation: lidar_stuck (the thesis's lidar state plus the recent spread of
    /// positions), lidar_bearing (lidar_stuck plus the unit direction to the target),
    /// lidar (the thesis's 12 floats) or position.
    #[arg(long)]
    pub state: Option<StateType>,
    /// Step limit per episode (default: 3 × (width + height) / initial speed).
    #[arg(long)]
    pub max_steps: Option<u32>,
}

impl SimArgs {
    /// The config of a command that runs one cell: `grid` is refused.
    pub fn single_config(&self) -> Result<SimConfig> {
        if self.env == EnvChoice::Grid {
            anyhow::bail!(
                "`--env grid` is for training; this command needs one cell such as `2.2`"
            );
        }
        self.config()
    }

    /// The validated config these flags describe.
    pub fn config(&self) -> Result<SimConfig> {
        let file = match &self.config {
            Some(path) => Some(SimConfig::load(path)?),
            None => None,
        };
        self.config_over(file)
    }

    /// The validated config of these flags over `base` (a `--config` file's, or the Python
    /// package's `config` dict), or over the preset's cell without one.
    pub fn config_over(&self, base: Option<SimConfig>) -> Result<SimConfig> {
        let from_base = base.is_some();
        let mut c = base.unwrap_or_else(|| SimConfig::default().with_preset(self.env.preset()));
        // A resized world keeps the density of the base's world, or of the preset's cell.
        let density = if from_base {
            (c.obstacles as f32 * c.object_size * c.object_size) / (c.width * c.height)
        } else {
            self.env.preset().density_fraction()
        };
        let resized = self.width.is_some() || self.height.is_some() || self.object_size.is_some();
        if let Some(v) = self.width {
            c.width = v;
        }
        if let Some(v) = self.height {
            c.height = v;
        }
        if let Some(v) = self.object_size {
            c.object_size = v;
        }
        c.obstacles = match self.obstacles {
            Some(n) => n,
            None if resized => obstacles_for_density(c.width, c.height, density, c.object_size),
            None => c.obstacles,
        };
        if let Some(v) = self.rays {
            c.rays = v;
        }
        if let Some(v) = self.lidar_range {
            c.lidar_range = v;
        }
        if let Some(v) = self.lidar_mode {
            c.lidar_mode = v;
        }
        if let Some(v) = self.target_range {
            c.target_range = v;
        }
        if let Some(v) = self.action_set {
            c.action_set = v;
        }
        if let Some(v) = &self.reward {
            c.reward = v.clone();
        }
        c.easy |= self.easy;
        c.replace_obstacles &= !self.keep_obstacles;
        if let Some(v) = self.spawn {
            c.spawn = v;
        }
        if let Some(v) = self.state {
            c.state = v;
        }
        if self.max_steps.is_some() {
            c.max_steps = self.max_steps;
        }
        c.validate().context("invalid simulation parameters")?;
        Ok(c)
    }
}

/// A run's budget: whatever is reached first ends it (10 M env steps when none is given).
#[derive(Args, Debug, Clone, Copy)]
pub struct BudgetArgs {
    /// Budget in environment steps (for curricula: the protagonist's, or every agent's
    /// with `--budget-counts all`, the thesis method's default).
    #[arg(long)]
    pub env_steps: Option<u64>,
    /// Budget in finished (protagonist) episodes: the thesis's E_tot.
    #[arg(long)]
    pub episodes: Option<u64>,
    /// Stop after this many minutes of wall time (with a final checkpoint).
    #[arg(long)]
    pub max_minutes: Option<f64>,
}

impl BudgetArgs {
    pub fn budget(&self) -> crate::agent::Budget {
        crate::agent::Budget {
            env_steps: self.env_steps,
            episodes: self.episodes,
            max_minutes: self.max_minutes,
        }
    }
}
