//! Explicit parameter values over a base config: how the command line's flags, the Python
//! keywords and the app's Training tab turn into a config, with one precedence for all.

use super::param_list::{PARAMS, param};
use super::params::{Param, Value};
use super::{EnvPreset, Family, SimConfig, SimConfigDraft};
use crate::error::ConfigError;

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
/// whoever gives it (a flag, a Python keyword, the app's job form); without an explicit
/// obstacle count, a world resized keeps its base's density, and a family given brings its
/// walls and no squares.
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
        let structured = draft.generator.structure.family != Family::Squares;
        if structured && self.has("family") && !self.has("obstacles") {
            // A family given here brings its walls, and only the squares asked for.
            draft.generator.obstacles = 0;
        } else if resized && !self.has("obstacles") {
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
    use crate::config::{EnvPreset, Reward};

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
        o.set("family", Value::Text("maze".into())).unwrap();
        let maze = o.over(Base::preset(EnvPreset::ENV_2_2)).unwrap();
        assert_eq!(
            maze.generator().obstacles,
            0,
            "the maze's walls, no squares"
        );
        o.set("obstacles", Value::Int(3)).unwrap();
        let maze = o.over(Base::preset(EnvPreset::ENV_2_2)).unwrap();
        assert_eq!(maze.generator().obstacles, 3);
        let mut o = Overrides::default();
        o.set("lidar_range", Value::Float(f64::NAN)).unwrap();
        assert_eq!(
            o.over(Base::preset(EnvPreset::ENV_2_2)).unwrap_err().field,
            "lidar_range"
        );
    }
}
