//! Where an environment's levels come from: the one way an [`Env`](crate::Env) gets
//! them. A run records its source in `config.json`, so resuming or evaluating it flies the
//! same kind of level.

use serde::{Deserialize, Serialize};

use super::Level;
use crate::config::SimConfig;
use crate::error::SimError;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LevelSource {
    /// A level drawn by Algorithm 9 at every reset, of the config's size and obstacle count:
    /// a test-grid cell ([`SimConfig::with_preset`]) or custom sizes. Run configs call it
    /// `single`, as they always have.
    #[serde(rename = "single")]
    Generated,
    /// Like `Generated`, in a test-grid cell drawn uniformly at every reset (`--env grid`).
    Grid,
    /// Every episode on this one level (a level file, or a curriculum's pick).
    Level(Level),
}

impl LevelSource {
    /// Rejects what no environment of `config` could fly: a fixed level that does not fit
    /// its objects or moves an obstacle too fast (naming the field at fault).
    pub fn validate(&self, config: &SimConfig) -> Result<(), SimError> {
        if let LevelSource::Level(level) = self {
            level.validate_for(config)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::level::open_test_level;

    #[test]
    fn run_configs_name_the_sources_as_they_always_have() {
        let json = |s: &LevelSource| serde_json::to_string(s).unwrap();
        assert_eq!(json(&LevelSource::Generated), r#""single""#);
        assert_eq!(json(&LevelSource::Grid), r#""grid""#);
        let fixed = LevelSource::Level(open_test_level());
        assert!(json(&fixed).starts_with(r#"{"level":"#));
        assert_eq!(
            serde_json::from_str::<LevelSource>(&json(&fixed)).unwrap(),
            fixed
        );
    }

    #[test]
    fn a_level_that_cannot_be_flown_is_refused_naming_its_field() {
        let mut level = open_test_level();
        level.drone.x = 5.0;
        let err = LevelSource::Level(level.clone())
            .validate(&SimConfig::default())
            .unwrap_err();
        assert!(err.to_string().contains("drone"), "{err}");
        level.drone.x = 40.0;
        LevelSource::Level(level)
            .validate(&SimConfig::default())
            .unwrap();
    }
}
