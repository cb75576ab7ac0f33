//! Domain randomisation of the conditions: bounds from which every episode draws its own
//! wind, kicks, sensor noise and obstacle motion, so that one run trains across weathers
//! rather than in one (Tobin et al. 2017; OmniDrones draws its wind and disturbances per
//! episode the same way). Each bound defaults to 0, which leaves its condition as the
//! config sets it and draws nothing, so a run without them is bit for bit as before.
//!
//! A positive bound replaces its condition at every reset with a draw uniform from 0 to the
//! bound, from the env's noise stream: the mean wind's size (its direction uniform), the
//! gust σ, the kicks' chance and force, the lidar's noise scale, dropouts and spurious
//! returns, the pose noise, and the share and speed of moving obstacles.

use std::f32::consts::TAU;

use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::conditions::ConditionsConfig;
use super::motion::MotionConfig;
use crate::SimRng;
use crate::error::ConfigError;

/// The upper bounds of each episode's conditions (0: not randomised).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RandomisedConditions {
    /// The mean wind's largest size, m/s; its direction is uniform.
    pub dr_wind_mean: f32,
    /// The largest gust σ, m/s.
    pub dr_wind_turbulence: f32,
    /// The largest chance per physics step of a kick.
    pub dr_kick_probability: f32,
    /// The largest kick force, N.
    pub dr_kick_force: f32,
    /// The largest scale of the lidar's range noise σ(r).
    pub dr_lidar_noise: f32,
    /// The largest dropout chance per reading.
    pub dr_lidar_dropout: f32,
    /// The largest spurious-return chance per reading.
    pub dr_lidar_spurious: f32,
    /// The largest σ of the position noise, m.
    pub dr_position_noise: f32,
    /// The largest σ of the heading noise, degrees.
    pub dr_heading_noise_deg: f32,
    /// The largest share of still obstacles set moving.
    pub dr_obstacle_motion: f32,
    /// The largest speed of the paths drawn, m/s.
    pub dr_obstacle_speed: f32,
}

impl RandomisedConditions {
    /// Whether any condition is drawn per episode.
    pub fn is_on(&self) -> bool {
        *self != RandomisedConditions::default()
    }

    /// Each randomised condition's slot in `c`, its bound and its key, in the order they
    /// are drawn (the mean wind, drawn as a size and a direction, aside).
    fn scalars<'a>(&self, c: &'a mut ConditionsConfig) -> [(&'a mut f32, f32, &'static str); 10] {
        [
            (
                &mut c.wind_turbulence,
                self.dr_wind_turbulence,
                "dr_wind_turbulence",
            ),
            (
                &mut c.kick_probability,
                self.dr_kick_probability,
                "dr_kick_probability",
            ),
            (&mut c.kick_force, self.dr_kick_force, "dr_kick_force"),
            (&mut c.lidar_noise, self.dr_lidar_noise, "dr_lidar_noise"),
            (
                &mut c.lidar_dropout,
                self.dr_lidar_dropout,
                "dr_lidar_dropout",
            ),
            (
                &mut c.lidar_spurious,
                self.dr_lidar_spurious,
                "dr_lidar_spurious",
            ),
            (
                &mut c.position_noise,
                self.dr_position_noise,
                "dr_position_noise",
            ),
            (
                &mut c.heading_noise_deg,
                self.dr_heading_noise_deg,
                "dr_heading_noise_deg",
            ),
            (
                &mut c.obstacle_motion,
                self.dr_obstacle_motion,
                "dr_obstacle_motion",
            ),
            (
                &mut c.obstacle_speed,
                self.dr_obstacle_speed,
                "dr_obstacle_speed",
            ),
        ]
    }

    /// An episode's conditions: `base` with each randomised one drawn from `rng`. Nothing
    /// is drawn for a bound of 0.
    pub fn draw(&self, base: &ConditionsConfig, rng: &mut SimRng) -> ConditionsConfig {
        let mut c = *base;
        if self.dr_wind_mean > 0.0 {
            let size = self.dr_wind_mean * rng.random::<f32>();
            let (sin, cos) = (TAU * rng.random::<f32>()).sin_cos();
            (c.wind_mean_x, c.wind_mean_y) = (size * cos, size * sin);
        }
        for (slot, bound, key) in self.scalars(&mut c) {
            if bound > 0.0 {
                // A path's speed is drawn from (0, bound]: a moving obstacle moves.
                let u = rng.random::<f32>();
                *slot = bound
                    * if key == "dr_obstacle_speed" {
                        1.0 - u
                    } else {
                        u
                    };
            }
        }
        c
    }

    /// The worst conditions an episode can draw: every randomised one at its bound, the
    /// mean wind along x.
    fn envelope(&self, base: &ConditionsConfig) -> ConditionsConfig {
        let mut c = *base;
        if self.dr_wind_mean > 0.0 {
            (c.wind_mean_x, c.wind_mean_y) = (self.dr_wind_mean, 0.0);
        }
        for (slot, bound, _) in self.scalars(&mut c) {
            if bound > 0.0 {
                *slot = bound;
            }
        }
        c
    }

    /// Checks the bounds as the conditions are checked, at their worst: the error names
    /// the bound that breaks a rule, and the condition's own key where the bound is off.
    pub fn validate(
        &self,
        base: &ConditionsConfig,
        motion: &MotionConfig,
        object_size: f32,
    ) -> Result<(), ConfigError> {
        let keys = {
            let mut scratch = ConditionsConfig::default();
            let wind = ("wind_mean_x", self.dr_wind_mean, "dr_wind_mean");
            let scalars = self.scalars(&mut scratch).map(|(_, bound, key)| {
                let condition = key.trim_start_matches("dr_");
                (condition, bound, key)
            });
            std::iter::once(wind).chain(scalars).collect::<Vec<_>>()
        };
        self.envelope(base)
            .validate(motion, object_size)
            .map_err(
                |e| match keys.iter().find(|(c, b, _)| *c == e.field && *b > 0.0) {
                    Some((_, _, dr_key)) => ConfigError::new(dr_key, e.message),
                    None => e,
                },
            )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{Dynamics, SimConfigDraft};
    use crate::rng_from_seed;

    fn bounds() -> RandomisedConditions {
        RandomisedConditions {
            dr_wind_mean: 1.5,
            dr_wind_turbulence: 0.8,
            dr_lidar_noise: 3.0,
            dr_obstacle_speed: 0.3,
            ..Default::default()
        }
    }

    #[test]
    fn off_draws_nothing_and_keeps_the_base() {
        let base = ConditionsConfig {
            wind_turbulence: 0.4,
            ..Default::default()
        };
        let mut rng = rng_from_seed(3);
        let before = rng.clone();
        assert_eq!(RandomisedConditions::default().draw(&base, &mut rng), base);
        assert_eq!(rng, before);
    }

    #[test]
    fn each_episode_draws_within_the_bounds_and_the_same_seed_the_same() {
        let dr = bounds();
        let base = ConditionsConfig {
            lidar_dropout: 0.1,
            ..Default::default()
        };
        let mut rng = rng_from_seed(7);
        let draws: Vec<_> = (0..200).map(|_| dr.draw(&base, &mut rng)).collect();
        for c in &draws {
            assert!(c.wind_mean_x.hypot(c.wind_mean_y) <= 1.5);
            assert!((0.0..=0.8).contains(&c.wind_turbulence));
            assert!((0.0..=3.0).contains(&c.lidar_noise));
            assert!(c.obstacle_speed > 0.0 && c.obstacle_speed <= 0.3);
            assert_eq!(c.lidar_dropout, 0.1, "not randomised: the base's");
            assert_eq!(c.kick_probability, 0.0);
        }
        let spread = |f: fn(&ConditionsConfig) -> f32| {
            let (lo, hi) = draws
                .iter()
                .map(f)
                .fold((f32::MAX, f32::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
            hi - lo
        };
        assert!(spread(|c| c.wind_turbulence) > 0.6, "draws span the range");
        assert!(spread(|c| c.wind_mean_y) > 2.0, "the wind blows every way");
        let mut again = rng_from_seed(7);
        assert_eq!(dr.draw(&base, &mut again), draws[0]);
    }

    #[test]
    fn a_bound_past_what_the_airframe_flies_is_named() {
        let mut d = SimConfigDraft::default();
        d.motion.dynamics = Dynamics::Quadrotor;
        d.randomised.dr_wind_mean = 60.0;
        let e = d.build().unwrap_err();
        assert_eq!(e.field, "dr_wind_mean", "{e}");
        let mut d = SimConfigDraft::default();
        d.randomised.dr_wind_turbulence = 0.5;
        let e = d.build().unwrap_err();
        assert_eq!(
            e.field, "dr_wind_turbulence",
            "the kinematic point feels no wind: {e}"
        );
        d.motion.dynamics = Dynamics::Quadrotor;
        d.build().expect("the quadrotor flies gusts up to 0.5 m/s");
    }
}
