//! A level file's own conditions: parameter values, as a conditions file of
//! `eval --conditions` holds them (`"conditions": {"wind_mean_x": 1.0}`), so that a
//! hand-designed windy level is one file.
//!
//! They stand in for the parameters that the config flying the level leaves at their
//! defaults ([`Conditions::under`]): a flag, a run's own config or `eval --conditions` that
//! sets one of them wins over the file, and the file wins over a default.

use serde::{Deserialize, Serialize};

use super::Level;
use crate::config::{Conditions, ConditionsConfig, SimConfig};
use crate::error::{ConfigError, LevelError};

/// What the errors of a level's own conditions call them.
const NAME: &str = "of the level file";

/// Parameter values by key, checked against their bounds when the level is built.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct LevelConditions(serde_json::Map<String, serde_json::Value>);

impl LevelConditions {
    /// `Ok` once every key is a parameter and every value within its bounds; else the error
    /// naming the key (`conditions.wind_mean_x`).
    pub(super) fn validate(&self) -> Result<(), LevelError> {
        self.conditions()
            .map(drop)
            .map_err(|(key, message)| LevelError::new(format!("conditions.{key}"), message))
    }

    fn conditions(&self) -> Result<Conditions, (String, String)> {
        Conditions::from_table(NAME, &self.0)
    }

    /// The conditions of `c` that differ from the defaults, by key: a curriculum's design
    /// written into its level.
    pub fn of(c: &ConditionsConfig) -> LevelConditions {
        // Through the JSON text, so that each f32 is written as its shortest decimal.
        let table = |c: &ConditionsConfig| -> serde_json::Map<String, serde_json::Value> {
            serde_json::to_string(c)
                .and_then(|text| serde_json::from_str(&text))
                .expect("the conditions are a table of numbers")
        };
        let defaults = table(&ConditionsConfig::default());
        LevelConditions(
            table(c)
                .into_iter()
                .filter(|(key, value)| defaults.get(key) != Some(value))
                .collect(),
        )
    }
}

impl Level {
    /// The level's own conditions, if its file carries any.
    pub fn conditions(&self) -> Option<&LevelConditions> {
        self.conditions.as_ref()
    }

    /// This level flown in `conditions`, its own from now on ([`LevelConditions::of`]);
    /// the error names the condition outside its bounds.
    pub fn with_conditions(mut self, conditions: &ConditionsConfig) -> Result<Level, LevelError> {
        let own = LevelConditions::of(conditions);
        own.validate()?;
        self.conditions = Some(own);
        Ok(self)
    }

    /// The config to fly this level with: `config`, its defaults replaced by the level's own
    /// conditions where it has any; the error names the parameter (a wind for a kinematic
    /// drone asks for `--dynamics quadrotor`).
    pub fn config_for(&self, config: &SimConfig) -> Result<SimConfig, ConfigError> {
        let Some(own) = &self.conditions else {
            return Ok(config.clone());
        };
        own.conditions()
            .map_err(|(_, message)| ConfigError::new("conditions", message))?
            .under(config)
    }
}

#[cfg(test)]
mod tests {
    use crate::config::Dynamics;
    use crate::level::open_test_level;
    use crate::{Level, SimConfig};

    fn windy(conditions: &str) -> Result<Level, crate::LevelError> {
        let mut json: serde_json::Value =
            serde_json::from_str(&open_test_level().to_json()).expect("a level writes JSON");
        json["conditions"] = serde_json::from_str(conditions).expect("the test's JSON");
        Level::from_json(&json.to_string(), 32.0)
    }

    #[test]
    fn a_level_carries_its_conditions_and_they_yield_to_a_config_that_sets_them() {
        let level = windy(r#"{"wind_mean_x": 1.0, "wind_turbulence": 0.2}"#).unwrap();
        assert_eq!(Level::from_json(&level.to_json(), 32.0).unwrap(), level);
        let quadrotor = SimConfig::default()
            .edited(|d| d.motion.dynamics = Dynamics::Quadrotor)
            .unwrap();
        let flown = level.config_for(&quadrotor).unwrap();
        assert_eq!(flown.conditions().wind_mean_x, 1.0);
        assert_eq!(flown.conditions().wind_turbulence, 0.2);
        // A config that sets a parameter keeps it; the others come from the file.
        let gale = quadrotor
            .edited(|d| d.conditions.wind_mean_x = 1.5)
            .unwrap();
        let flown = level.config_for(&gale).unwrap();
        assert_eq!(flown.conditions().wind_mean_x, 1.5);
        assert_eq!(flown.conditions().wind_turbulence, 0.2);
        // Wind needs an airframe with mass: the kinematic point is refused, by name.
        let error = level.config_for(&SimConfig::default()).unwrap_err();
        assert_eq!(error.field, "wind_mean_x", "{error}");
        assert!(error.message.contains("of the level file"), "{error}");
        // A level without conditions flies the config as it is.
        assert_eq!(open_test_level().config_for(&gale).unwrap(), gale);
        assert!(!open_test_level().to_json().contains("conditions"));
    }

    #[test]
    fn a_wrong_key_or_value_is_refused_naming_it() {
        for (conditions, field, needle) in [
            (
                r#"{"wind": 1.0}"#,
                "conditions.wind",
                "not a simulation parameter",
            ),
            (
                r#"{"wind_mean_x": 500.0}"#,
                "conditions.wind_mean_x",
                "at most 100",
            ),
            (
                r#"{"lidar_noise": [1]}"#,
                "conditions.lidar_noise",
                "not a value",
            ),
        ] {
            let error = windy(conditions).unwrap_err();
            assert_eq!(error.field, field, "{error}");
            assert!(error.message.contains(needle), "{error}");
        }
    }
}
