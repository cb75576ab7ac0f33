//! Conditions to fly a config under, by name (`calm`, `breeze`, `gale`, `gusty`, `noisy`,
//! `latent`, `moving`) or from a file: a set of parameter values laid over a config, so
//! that an evaluation flies the same levels and policy in other weather.
//!
//! The named ones are sized for the default airframe, which holds station in a wind up to
//! its top airspeed of 2 m/s ([`super::Quadrotor::terminal_airspeed`]): a gale is three
//! quarters of that, so the drone can still make way against it. `gusty` blows a gale at
//! two gust σ above its mean and the top airspeed at three (so 0.3 % of the time a gust
//! outruns the airframe; at σ 0.8, which it had first, that was 7 %, and no pilot, the
//! oracle included, could fly it: BENCHMARKS.md). `moving` sets a quarter of
//! the obstacles going at 0.3 m/s, slower than either drone (the kinematic point's 4 px per
//! step is 0.4 m/s at 1 cm/px and 10 Hz), so it can keep out of their way.

use std::fmt;
use std::path::Path;

use super::motion::Dynamics;
use super::params::{Param, Value};
use super::randomised::RandomisedConditions;
use super::{SimConfig, SimConfigDraft, param};
use crate::error::ConfigError;

/// A named set of parameter values (the keys of `PARAMS`), laid over a config by
/// [`Conditions::over`].
#[derive(Clone, Debug, PartialEq)]
pub struct Conditions {
    name: String,
    settings: Vec<(&'static str, Value)>,
}

/// The named conditions and what each sets.
const NAMED: &[(&str, &[(&str, f64)])] = &[
    ("calm", &[]),
    ("breeze", &[("wind_mean_x", 0.5), ("wind_turbulence", 0.2)]),
    ("gale", &[("wind_mean_x", 1.5), ("wind_turbulence", 0.3)]),
    (
        "gusty",
        &[
            ("wind_mean_x", 0.5),
            ("wind_turbulence", 0.5),
            ("wind_correlation", 1.0),
            ("kick_probability", 0.02),
            ("kick_force", 0.5),
        ],
    ),
    (
        "noisy",
        &[
            ("lidar_noise", 3.0),
            ("lidar_dropout", 0.05),
            ("lidar_spurious", 0.02),
            ("position_noise", 0.05),
            ("heading_noise_deg", 3.0),
        ],
    ),
    (
        "latent",
        &[("action_latency", 1.0), ("observation_latency", 2.0)],
    ),
    (
        "moving",
        &[("obstacle_motion", 0.25), ("obstacle_speed", 0.3)],
    ),
];

impl Conditions {
    /// The bounds that span every named condition on `dynamics`'s airframe: for each
    /// condition the largest any of them sets (the wind's size up to `gale`'s, the latencies
    /// up to `latent`'s). Every one lies inside it, and [`RandomisedConditions::wide`] reaches
    /// past it on every axis.
    pub fn envelope(dynamics: Dynamics) -> RandomisedConditions {
        let mut bounds = RandomisedConditions::default();
        for (_, settings) in NAMED {
            for &(key, value) in *settings {
                bounds.reach(key, value as f32);
            }
        }
        bounds.for_dynamics(dynamics)
    }

    /// The names [`Conditions::named`] knows.
    pub fn names() -> impl Iterator<Item = &'static str> {
        NAMED.iter().map(|(name, _)| *name)
    }

    /// The named conditions `name`, or an error listing the names.
    pub fn named(name: &str) -> Result<Conditions, ConfigError> {
        let (name, settings) = NAMED.iter().find(|(n, _)| *n == name).ok_or_else(|| {
            ConfigError::new(
                "conditions",
                format!(
                    "`{name}` is not a named condition: expected one of {} or a file",
                    Conditions::names().collect::<Vec<_>>().join(", ")
                ),
            )
        })?;
        let settings = settings
            .iter()
            .map(|&(key, value)| {
                let value = if key.ends_with("latency") {
                    Value::Int(value as i64)
                } else {
                    Value::Float(value)
                };
                (
                    param_key(key).expect("named conditions set parameters"),
                    value,
                )
            })
            .collect();
        Ok(Conditions {
            name: (*name).to_owned(),
            settings,
        })
    }

    /// A name of [`Conditions::names`], or a JSON or TOML file of parameter values
    /// (`{"wind_mean_x": 1.0, "lidar_noise": 2}`), named for its file's stem.
    pub fn parse(name_or_file: &str) -> Result<Conditions, ConfigError> {
        let path = Path::new(name_or_file);
        if Conditions::names().any(|n| n == name_or_file) || !path.exists() {
            return Conditions::named(name_or_file);
        }
        let text = std::fs::read_to_string(path).map_err(|e| {
            ConfigError::new("conditions", format!("cannot read {}: {e}", path.display()))
        })?;
        let bad = |e: String| ConfigError::new("conditions", format!("{}: {e}", path.display()));
        let table: serde_json::Map<String, serde_json::Value> =
            if path.extension().is_some_and(|e| e == "toml") {
                toml::from_str(&text).map_err(|e| bad(e.to_string()))?
            } else {
                serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?
            };
        let name = path.file_stem().map_or_else(
            || name_or_file.to_owned(),
            |s| s.to_string_lossy().into_owned(),
        );
        Conditions::from_table(&name, &table).map_err(|(_, message)| bad(message))
    }

    /// The conditions `name` of a table of parameter values (a conditions file's, or a level
    /// file's own), each within its bounds; else the key at fault and why.
    pub fn from_table(
        name: &str,
        table: &serde_json::Map<String, serde_json::Value>,
    ) -> Result<Conditions, (String, String)> {
        let mut settings = Vec::with_capacity(table.len());
        let mut scratch = SimConfigDraft::default();
        for (key, value) in table {
            let bad = |message: String| (key.clone(), message);
            let p = param(key).ok_or_else(|| {
                bad(format!(
                    "`{key}` is not a simulation parameter (`quadseek train --help` lists them)"
                ))
            })?;
            let value = match value {
                serde_json::Value::Bool(b) => Value::Bool(*b),
                serde_json::Value::Number(n) if n.is_i64() => Value::Int(n.as_i64().unwrap_or(0)),
                serde_json::Value::Number(n) => Value::Float(n.as_f64().unwrap_or(f64::NAN)),
                serde_json::Value::String(s) => Value::Text(s.clone()),
                serde_json::Value::Null => Value::None,
                other => return Err(bad(format!("`{key}` = {other} is not a value"))),
            };
            p.set(&mut scratch, &value)
                .and_then(|()| p.check(&scratch))
                .map_err(|e| bad(e.to_string()))?;
            settings.push((p.key, value));
        }
        Ok(Conditions {
            name: name.to_owned(),
            settings,
        })
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    /// `config` under these conditions, checked again: the error names the parameter (a
    /// wind for a kinematic drone, for one, asks for `--dynamics quadrotor`). They are
    /// flown as they are: a config's randomised bounds are dropped (trained across
    /// weathers, evaluated in one), unless these conditions set bounds of their own.
    pub fn over(&self, config: &SimConfig) -> Result<SimConfig, ConfigError> {
        let steady = config.edited(|d| d.randomised = Default::default())?;
        self.lay(&steady, |_, _| true)
    }

    /// `config` with these values standing in for the parameters it leaves at their
    /// defaults, as a level file's own conditions are laid: a flag, a run's config or
    /// `eval --conditions` that sets one of them wins.
    pub fn under(&self, config: &SimConfig) -> Result<SimConfig, ConfigError> {
        let defaults = SimConfigDraft::default();
        self.lay(config, |p, draft| p.get(draft) == p.get(&defaults))
    }

    /// `config` with the values set whose parameters `open` leaves open, checked again.
    fn lay(
        &self,
        config: &SimConfig,
        open: impl Fn(&Param, &SimConfigDraft) -> bool,
    ) -> Result<SimConfig, ConfigError> {
        let mut draft = config.draft();
        for (key, value) in &self.settings {
            let p = param(key).expect("settings hold parameter keys");
            if open(p, &draft) {
                p.set(&mut draft, value)?;
            }
        }
        draft.build().map_err(|e| {
            ConfigError::new(
                e.field,
                format!("under the conditions `{}`: {}", self.name, e.message),
            )
        })
    }
}

impl fmt::Display for Conditions {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name)
    }
}

/// The parameter key `key` as the list spells it (a `&'static str`).
fn param_key(key: &str) -> Option<&'static str> {
    param(key).map(|p| p.key)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Dynamics;

    #[test]
    fn the_wide_bounds_reach_past_every_named_condition() {
        let envelope = Conditions::envelope(Dynamics::Quadrotor);
        assert_eq!(envelope.dr_wind_mean, 1.5, "gale's");
        assert_eq!(envelope.dr_wind_turbulence, 0.5, "gusty's");
        assert_eq!(
            (envelope.dr_observation_latency, envelope.dr_action_latency),
            (2, 1),
            "latent's"
        );
        let wide = RandomisedConditions::wide(Dynamics::Quadrotor);
        for axis in crate::config::ConditionAxis::ALL {
            assert!(
                wide.bound(axis) > envelope.bound(axis) || axis.wraps(),
                "{axis:?}: {} does not reach past {}",
                wide.bound(axis),
                envelope.bound(axis)
            );
        }
        assert!(wide.dr_action_latency > envelope.dr_action_latency);
        let point = Conditions::envelope(Dynamics::Kinematic);
        assert_eq!(point.dr_wind_mean, 0.0, "the point feels no wind");
        assert_eq!(point.dr_lidar_noise, 3.0);
        // Both build, at their worst, on the airframe they are for.
        for (dynamics, bounds) in [
            (Dynamics::Quadrotor, wide),
            (
                Dynamics::Kinematic,
                RandomisedConditions::wide(Dynamics::Kinematic),
            ),
        ] {
            let mut d = SimConfigDraft::default();
            d.motion.dynamics = dynamics;
            d.randomised = bounds;
            d.build().unwrap();
        }
    }

    #[test]
    fn every_named_condition_holds_over_the_quadrotor_and_winds_refuse_the_point() {
        let quadrotor = SimConfig::default()
            .edited(|d| d.motion.dynamics = Dynamics::Quadrotor)
            .unwrap();
        for name in Conditions::names() {
            let c = Conditions::named(name).unwrap();
            let flown = c.over(&quadrotor).unwrap();
            assert_eq!(flown.generator(), quadrotor.generator(), "{name}");
            assert_eq!(name == "calm", flown == quadrotor, "{name}");
        }
        let gale = Conditions::named("gale").unwrap().over(&quadrotor).unwrap();
        assert_eq!(gale.conditions().wind_mean_x, 1.5);
        assert!(gale.conditions().wind_mean_x < gale.motion().quadrotor.terminal_airspeed());
        let latent = Conditions::parse("latent")
            .unwrap()
            .over(&quadrotor)
            .unwrap();
        assert_eq!(latent.motion().quadrotor.action_latency, 1);
        assert_eq!(latent.conditions().observation_latency, 2);
        let error = Conditions::named("gale")
            .unwrap()
            .over(&SimConfig::default())
            .unwrap_err();
        assert!(error.message.contains("quadrotor"), "{error}");
        let error = Conditions::parse("hurricane").unwrap_err().to_string();
        assert!(error.contains("calm, breeze"), "{error}");
    }

    #[test]
    fn named_conditions_fly_a_randomising_config_in_one_weather() {
        let randomising = SimConfig::default()
            .edited(|d| {
                d.motion.dynamics = Dynamics::Quadrotor;
                d.randomised.dr_wind_mean = 1.5;
                d.randomised.dr_lidar_noise = 3.0;
            })
            .unwrap();
        let gusty = Conditions::named("gusty").unwrap();
        let flown = gusty.over(&randomising).unwrap();
        assert!(!flown.randomised().is_on());
        assert_eq!(flown.conditions().wind_turbulence, 0.5);
        let own = Conditions::from_table(
            "wide",
            &serde_json::from_str(r#"{"dr_wind_mean": 1.0}"#).unwrap(),
        )
        .unwrap();
        assert_eq!(
            own.over(&randomising).unwrap().randomised().dr_wind_mean,
            1.0
        );
    }

    #[test]
    fn a_conditions_file_sets_its_parameters_and_names_a_wrong_one() {
        let dir = std::env::temp_dir().join(format!("qs-conditions-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("windy.json");
        std::fs::write(&file, r#"{"wind_mean_y": -1.0, "observation_latency": 3}"#).unwrap();
        let windy = Conditions::parse(file.to_str().unwrap()).unwrap();
        assert_eq!(windy.name(), "windy");
        let quadrotor = SimConfig::default()
            .edited(|d| d.motion.dynamics = Dynamics::Quadrotor)
            .unwrap();
        let flown = windy.over(&quadrotor).unwrap();
        assert_eq!(flown.conditions().wind_mean_y, -1.0);
        assert_eq!(flown.conditions().observation_latency, 3);
        std::fs::write(&file, r#"{"wind": 1.0}"#).unwrap();
        let error = Conditions::parse(file.to_str().unwrap())
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("`wind` is not a simulation parameter"),
            "{error}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
