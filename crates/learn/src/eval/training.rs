//! What a training run's folder says of its training, as an evaluation's results record
//! it ([`Training`]).

use std::fmt;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::agent::checkpoint::METRICS_FILE;
use crate::agent::metrics::read_metrics;
use crate::agent::{Algorithm, RunConfig};
use quadseek_sim::{EnvPreset, LevelSource};

/// How the evaluated policy was trained, when its run says so.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Training {
    pub algorithm: Algorithm,
    pub env: TrainingEnv,
    pub env_steps: u64,
    pub episodes: u64,
}

impl Training {
    /// What a run directory says of its training: its config and the last metrics row.
    pub fn of_run(dir: &Path, run: &RunConfig) -> Option<Training> {
        let rows = read_metrics(&dir.join(METRICS_FILE)).ok()?;
        let last = rows.last()?;
        Some(Training {
            algorithm: run.train().algorithm,
            env: TrainingEnv::of_run(run),
            env_steps: last.env_steps,
            episodes: last.episodes,
        })
    }
}

/// What a policy was trained on, stored as its name: a grid cell (`2.2`), `grid`,
/// `level`, `WIDTH×HEIGHT/OBSTACLES`, or a curriculum's name (`plr`, `accel-gru:64`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "String", into = "String")]
pub enum TrainingEnv {
    /// One cell of the test grid.
    Cell(EnvPreset),
    /// The whole grid, one cell per env.
    Grid,
    /// A level file.
    Level,
    /// One generated config that is no grid cell.
    Generated {
        width: f32,
        height: f32,
        obstacles: usize,
    },
    /// The levels of a curriculum (a UED comparison's arm).
    Curriculum(String),
}

impl TrainingEnv {
    /// A run's training env, for a single config its grid cell when it matches one.
    pub fn of_run(run: &RunConfig) -> TrainingEnv {
        match &run.env() {
            LevelSource::Grid => TrainingEnv::Grid,
            LevelSource::Level(_) => TrainingEnv::Level,
            LevelSource::Generated => EnvPreset::grid()
                .find(|&p| run.sim().is_preset(p))
                .map_or_else(
                    || {
                        let generator = run.sim().generator();
                        TrainingEnv::Generated {
                            width: generator.width,
                            height: generator.height,
                            obstacles: generator.obstacles,
                        }
                    },
                    TrainingEnv::Cell,
                ),
        }
    }

    /// `WIDTH×HEIGHT/OBSTACLES`, as [`TrainingEnv::Generated`] is written.
    fn parse_generated(name: &str) -> Option<TrainingEnv> {
        let (size, obstacles) = name.split_once('/')?;
        let (width, height) = size.split_once('×')?;
        Some(TrainingEnv::Generated {
            width: width.parse().ok()?,
            height: height.parse().ok()?,
            obstacles: obstacles.parse().ok()?,
        })
    }
}

impl fmt::Display for TrainingEnv {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TrainingEnv::Cell(preset) => write!(f, "{preset}"),
            TrainingEnv::Grid => f.write_str("grid"),
            TrainingEnv::Level => f.write_str("level"),
            TrainingEnv::Generated {
                width,
                height,
                obstacles,
            } => write!(f, "{width}×{height}/{obstacles}"),
            TrainingEnv::Curriculum(name) => f.write_str(name),
        }
    }
}

/// Every name reads back: what is no cell, `grid`, `level` or generated config is a
/// curriculum's, so results written before the enum existed still load.
impl From<String> for TrainingEnv {
    fn from(name: String) -> TrainingEnv {
        match name.as_str() {
            "grid" => TrainingEnv::Grid,
            "level" => TrainingEnv::Level,
            _ => name
                .parse()
                .map(TrainingEnv::Cell)
                .ok()
                .or_else(|| TrainingEnv::parse_generated(&name))
                .unwrap_or(TrainingEnv::Curriculum(name)),
        }
    }
}

impl From<TrainingEnv> for String {
    fn from(env: TrainingEnv) -> String {
        env.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_name_written_reads_back_as_itself() {
        for name in [
            "2.2",
            "grid",
            "level",
            "640×480/12",
            "612.5×480/3",
            "plr",
            "accel-gru:64",
        ] {
            let env = TrainingEnv::from(name.to_owned());
            assert_eq!(env.to_string(), name);
            let json = serde_json::to_string(&env).unwrap();
            assert_eq!(json, format!("\"{name}\""));
            assert_eq!(serde_json::from_str::<TrainingEnv>(&json).unwrap(), env);
        }
        assert_eq!(
            TrainingEnv::from("3.1".to_owned()),
            TrainingEnv::Cell("3.1".parse().unwrap())
        );
        assert!(matches!(
            TrainingEnv::from("dr".to_owned()),
            TrainingEnv::Curriculum(_)
        ));
    }
}
