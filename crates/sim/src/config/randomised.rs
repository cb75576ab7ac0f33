//! Domain randomisation of the conditions: bounds from which every episode draws its own
//! wind, kicks, sensor noise, observation latency, obstacle motion and airframe, so that one
//! run trains across weathers rather than in one (Tobin et al. 2017; OmniDrones draws its
//! wind and disturbances per episode the same way). Each bound defaults to 0, which leaves
//! its condition as the config sets it and draws nothing, so a run without them is bit for
//! bit as before.
//!
//! A positive bound replaces its condition at every reset with a draw uniform from 0 to the
//! bound, from the env's noise stream: the mean wind's size (its direction uniform), the
//! gust σ, the kicks' chance and force, the lidar's noise scale, dropouts and spurious
//! returns, the pose noise, the observation latency, and the share and speed of moving
//! obstacles. Those are the axes of the space a curriculum designs conditions in
//! ([`ConditionAxis`]). The airframe's mass, drag and lags are scaled by a factor within a
//! spread of 1 and its action latency drawn up to its bound ([`RandomisedConditions::draw_airframe`]):
//! randomised every episode, never designed.

use std::f32::consts::TAU;

use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::conditions::{ConditionsConfig, MAX_LATENCY};
use super::motion::{Dynamics, MotionConfig, Quadrotor};
use crate::SimRng;
use crate::error::ConfigError;

/// The widest spread of the airframe's mass, drag and lags: each stays above a tenth of
/// its own.
pub const MAX_AIRFRAME_SPREAD: f32 = 0.9;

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
    /// The largest observation latency, control steps.
    pub dr_observation_latency: u32,
    /// The largest action latency, control steps (the airframe's).
    pub dr_action_latency: u32,
    /// The airframe's mass is scaled by a factor uniform in [1 − this, 1 + this].
    pub dr_mass: f32,
    /// So are its linear and quadratic drag, by one factor.
    pub dr_drag: f32,
    /// And its acceleration and yaw-rate lags, by one factor.
    pub dr_lag: f32,
}

/// An axis of the space of designed conditions, each spanned by a coordinate in [0, 1]
/// from nothing to its bound (the wind's direction from 0 to a full turn).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConditionAxis {
    WindSize,
    WindDirection,
    WindTurbulence,
    KickProbability,
    KickForce,
    LidarNoise,
    LidarDropout,
    LidarSpurious,
    PositionNoise,
    HeadingNoise,
    ObstacleMotion,
    ObstacleSpeed,
    ObservationLatency,
}

/// The number of [`ConditionAxis`] values.
pub const CONDITION_AXES: usize = 13;

/// A point of the designed conditions' space: a coordinate in [0, 1] per
/// [`ConditionAxis::ALL`] axis (those whose bound is 0 are not read).
pub type ConditionPoint = [f32; CONDITION_AXES];

impl ConditionAxis {
    /// In the order an episode draws them.
    pub const ALL: [ConditionAxis; CONDITION_AXES] = [
        ConditionAxis::WindSize,
        ConditionAxis::WindDirection,
        ConditionAxis::WindTurbulence,
        ConditionAxis::KickProbability,
        ConditionAxis::KickForce,
        ConditionAxis::LidarNoise,
        ConditionAxis::LidarDropout,
        ConditionAxis::LidarSpurious,
        ConditionAxis::PositionNoise,
        ConditionAxis::HeadingNoise,
        ConditionAxis::ObstacleMotion,
        ConditionAxis::ObstacleSpeed,
        ConditionAxis::ObservationLatency,
    ];

    /// The axis's index in a [`ConditionPoint`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Whether the coordinate wraps around (a direction) rather than stopping at its ends.
    pub fn wraps(self) -> bool {
        self == ConditionAxis::WindDirection
    }

    /// The condition's parameter key.
    pub fn key(self) -> &'static str {
        match self {
            ConditionAxis::WindSize => "wind_mean",
            ConditionAxis::WindDirection => "wind_direction",
            ConditionAxis::WindTurbulence => "wind_turbulence",
            ConditionAxis::KickProbability => "kick_probability",
            ConditionAxis::KickForce => "kick_force",
            ConditionAxis::LidarNoise => "lidar_noise",
            ConditionAxis::LidarDropout => "lidar_dropout",
            ConditionAxis::LidarSpurious => "lidar_spurious",
            ConditionAxis::PositionNoise => "position_noise",
            ConditionAxis::HeadingNoise => "heading_noise_deg",
            ConditionAxis::ObstacleMotion => "obstacle_motion",
            ConditionAxis::ObstacleSpeed => "obstacle_speed",
            ConditionAxis::ObservationLatency => "observation_latency",
        }
    }
}

impl RandomisedConditions {
    /// Bounds that reach past every named condition of an evaluation (`gale`'s 1.5 m/s wind,
    /// `gusty`'s 0.5 m/s gusts and kicks, `noisy`'s sensors, `latent`'s latencies and
    /// `moving`'s obstacles: [`super::Conditions::envelope`]), for `dynamics`.
    pub fn wide(dynamics: Dynamics) -> RandomisedConditions {
        RandomisedConditions {
            dr_wind_mean: 2.0,
            dr_wind_turbulence: 0.7,
            dr_kick_probability: 0.04,
            dr_kick_force: 1.0,
            dr_lidar_noise: 4.0,
            dr_lidar_dropout: 0.1,
            dr_lidar_spurious: 0.04,
            dr_position_noise: 0.08,
            dr_heading_noise_deg: 5.0,
            dr_obstacle_motion: 0.5,
            dr_obstacle_speed: 0.35,
            dr_observation_latency: 3,
            dr_action_latency: 2,
            dr_mass: 0.3,
            dr_drag: 0.3,
            dr_lag: 0.5,
        }
        .for_dynamics(dynamics)
    }

    /// These bounds as `dynamics` can fly them: the kinematic point has no mass to push, so
    /// its wind, kicks and airframe stay off.
    pub fn for_dynamics(self, dynamics: Dynamics) -> RandomisedConditions {
        match dynamics {
            Dynamics::Quadrotor => self,
            Dynamics::Kinematic => RandomisedConditions {
                dr_wind_mean: 0.0,
                dr_wind_turbulence: 0.0,
                dr_kick_probability: 0.0,
                dr_kick_force: 0.0,
                ..self.without_airframe()
            },
        }
    }

    /// Widens the bound of the condition `key` to reach `value` (a mean wind along either
    /// axis widens the wind's size); a key that is no randomised condition is left alone.
    pub fn reach(&mut self, key: &str, value: f32) {
        let value = value.abs();
        let bound = match key {
            "wind_mean_x" | "wind_mean_y" => &mut self.dr_wind_mean,
            "wind_turbulence" => &mut self.dr_wind_turbulence,
            "kick_probability" => &mut self.dr_kick_probability,
            "kick_force" => &mut self.dr_kick_force,
            "lidar_noise" => &mut self.dr_lidar_noise,
            "lidar_dropout" => &mut self.dr_lidar_dropout,
            "lidar_spurious" => &mut self.dr_lidar_spurious,
            "position_noise" => &mut self.dr_position_noise,
            "heading_noise_deg" => &mut self.dr_heading_noise_deg,
            "obstacle_motion" => &mut self.dr_obstacle_motion,
            "obstacle_speed" => &mut self.dr_obstacle_speed,
            "observation_latency" => {
                self.dr_observation_latency = self.dr_observation_latency.max(value as u32);
                return;
            }
            "action_latency" => {
                self.dr_action_latency = self.dr_action_latency.max(value as u32);
                return;
            }
            _ => return,
        };
        *bound = bound.max(value);
    }

    /// Whether any condition is drawn per episode.
    pub fn is_on(&self) -> bool {
        *self != RandomisedConditions::default()
    }

    /// Whether the airframe is drawn per episode.
    pub fn randomises_airframe(&self) -> bool {
        self.dr_action_latency > 0 || self.dr_mass > 0.0 || self.dr_drag > 0.0 || self.dr_lag > 0.0
    }

    /// These bounds with the airframe's left out: the designed conditions alone.
    pub fn without_airframe(&self) -> RandomisedConditions {
        RandomisedConditions {
            dr_action_latency: 0,
            dr_mass: 0.0,
            dr_drag: 0.0,
            dr_lag: 0.0,
            ..*self
        }
    }

    /// The bound of `axis`: 0 where it is not randomised.
    pub fn bound(&self, axis: ConditionAxis) -> f32 {
        match axis {
            ConditionAxis::WindSize => self.dr_wind_mean,
            ConditionAxis::WindDirection if self.dr_wind_mean > 0.0 => TAU,
            ConditionAxis::WindDirection => 0.0,
            ConditionAxis::WindTurbulence => self.dr_wind_turbulence,
            ConditionAxis::KickProbability => self.dr_kick_probability,
            ConditionAxis::KickForce => self.dr_kick_force,
            ConditionAxis::LidarNoise => self.dr_lidar_noise,
            ConditionAxis::LidarDropout => self.dr_lidar_dropout,
            ConditionAxis::LidarSpurious => self.dr_lidar_spurious,
            ConditionAxis::PositionNoise => self.dr_position_noise,
            ConditionAxis::HeadingNoise => self.dr_heading_noise_deg,
            ConditionAxis::ObstacleMotion => self.dr_obstacle_motion,
            ConditionAxis::ObstacleSpeed => self.dr_obstacle_speed,
            ConditionAxis::ObservationLatency => self.dr_observation_latency as f32,
        }
    }

    /// The axes these bounds span, in [`ConditionAxis::ALL`]'s order.
    pub fn axes(&self) -> impl Iterator<Item = ConditionAxis> + '_ {
        ConditionAxis::ALL
            .into_iter()
            .filter(|&axis| self.bound(axis) > 0.0)
    }

    /// `base` with each of [`RandomisedConditions::axes`] at its coordinate in `point`.
    pub fn conditions_at(
        &self,
        base: &ConditionsConfig,
        point: &ConditionPoint,
    ) -> ConditionsConfig {
        let mut c = *base;
        for axis in self.axes() {
            let u = point[axis.index()];
            let v = self.bound(axis) * u;
            match axis {
                ConditionAxis::WindSize | ConditionAxis::WindDirection => {}
                ConditionAxis::WindTurbulence => c.wind_turbulence = v,
                ConditionAxis::KickProbability => c.kick_probability = v,
                ConditionAxis::KickForce => c.kick_force = v,
                ConditionAxis::LidarNoise => c.lidar_noise = v,
                ConditionAxis::LidarDropout => c.lidar_dropout = v,
                ConditionAxis::LidarSpurious => c.lidar_spurious = v,
                ConditionAxis::PositionNoise => c.position_noise = v,
                ConditionAxis::HeadingNoise => c.heading_noise_deg = v,
                ConditionAxis::ObstacleMotion => c.obstacle_motion = v,
                // A moving obstacle moves: a speed above 0 even at the coordinate's end.
                ConditionAxis::ObstacleSpeed => c.obstacle_speed = v.max(f32::MIN_POSITIVE),
                ConditionAxis::ObservationLatency => {
                    let steps = self.dr_observation_latency;
                    c.observation_latency = ((u * (steps + 1) as f32) as u32).min(steps);
                }
            }
        }
        if self.dr_wind_mean > 0.0 {
            let size = self.dr_wind_mean * point[ConditionAxis::WindSize.index()];
            let (sin, cos) = (TAU * point[ConditionAxis::WindDirection.index()]).sin_cos();
            (c.wind_mean_x, c.wind_mean_y) = (size * cos, size * sin);
        }
        c
    }

    /// Where `c` lies on each of [`RandomisedConditions::axes`] (others at 0): the inverse of
    /// [`RandomisedConditions::conditions_at`], clamped into the space.
    pub fn point_of(&self, c: &ConditionsConfig) -> ConditionPoint {
        let mut point = [0.0; CONDITION_AXES];
        for axis in self.axes() {
            let value = match axis {
                ConditionAxis::WindSize => c.wind_mean_x.hypot(c.wind_mean_y),
                ConditionAxis::WindDirection => {
                    let turn = c.wind_mean_y.atan2(c.wind_mean_x) / TAU;
                    point[axis.index()] = turn.rem_euclid(1.0);
                    continue;
                }
                ConditionAxis::WindTurbulence => c.wind_turbulence,
                ConditionAxis::KickProbability => c.kick_probability,
                ConditionAxis::KickForce => c.kick_force,
                ConditionAxis::LidarNoise => c.lidar_noise,
                ConditionAxis::LidarDropout => c.lidar_dropout,
                ConditionAxis::LidarSpurious => c.lidar_spurious,
                ConditionAxis::PositionNoise => c.position_noise,
                ConditionAxis::HeadingNoise => c.heading_noise_deg,
                ConditionAxis::ObstacleMotion => c.obstacle_motion,
                ConditionAxis::ObstacleSpeed => c.obstacle_speed,
                // The middle of the step's share of the coordinate.
                ConditionAxis::ObservationLatency => {
                    let steps = self.dr_observation_latency;
                    point[axis.index()] =
                        (c.observation_latency.min(steps) as f32 + 0.5) / (steps + 1) as f32;
                    continue;
                }
            };
            point[axis.index()] = (value / self.bound(axis)).clamp(0.0, 1.0);
        }
        point
    }

    /// An episode's conditions: `base` with each randomised one drawn from `rng`. Nothing
    /// is drawn for a bound of 0.
    pub fn draw(&self, base: &ConditionsConfig, rng: &mut SimRng) -> ConditionsConfig {
        let mut point = [0.0; CONDITION_AXES];
        for axis in self.axes() {
            let u = rng.random::<f32>();
            // A path's speed is drawn from (0, bound]: a moving obstacle moves.
            point[axis.index()] = if axis == ConditionAxis::ObstacleSpeed {
                1.0 - u
            } else {
                u
            };
        }
        self.conditions_at(base, &point)
    }

    /// An episode's airframe: `q` with its action latency drawn up to its bound and its
    /// mass, drag and lags each scaled within their spread, from `rng`. Nothing is drawn for
    /// a bound of 0.
    pub fn draw_airframe(&self, q: &Quadrotor, rng: &mut SimRng) -> Quadrotor {
        let mut q = *q;
        if self.dr_action_latency > 0 {
            q.action_latency = rng.random_range(0..=self.dr_action_latency);
        }
        let mut factor = |spread: f32| {
            if spread > 0.0 {
                1.0 + spread * (2.0 * rng.random::<f32>() - 1.0)
            } else {
                1.0
            }
        };
        q.mass *= factor(self.dr_mass);
        let drag = factor(self.dr_drag);
        (q.drag_linear, q.drag_quadratic) = (q.drag_linear * drag, q.drag_quadratic * drag);
        let lag = factor(self.dr_lag);
        (q.accel_lag, q.yaw_lag) = (q.accel_lag * lag, q.yaw_lag * lag);
        q
    }

    /// The worst conditions an episode can draw: every randomised one at its bound, the
    /// mean wind along x; and the airframe at its least drag (its fastest, blown furthest).
    fn envelope(
        &self,
        base: &ConditionsConfig,
        motion: &MotionConfig,
    ) -> (ConditionsConfig, MotionConfig) {
        let mut point = [1.0; CONDITION_AXES];
        point[ConditionAxis::WindDirection.index()] = 0.0;
        let mut motion = *motion;
        let q = &mut motion.quadrotor;
        (q.drag_linear, q.drag_quadratic) = (
            q.drag_linear * (1.0 - self.dr_drag),
            q.drag_quadratic * (1.0 - self.dr_drag),
        );
        (self.conditions_at(base, &point), motion)
    }

    /// Checks the bounds as the conditions are checked, at their worst: the error names
    /// the bound that breaks a rule, and the condition's own key where the bound is off.
    pub fn validate(
        &self,
        base: &ConditionsConfig,
        motion: &MotionConfig,
        object_size: f32,
    ) -> Result<(), ConfigError> {
        if motion.dynamics == Dynamics::Kinematic && self.randomises_airframe() {
            let field = [
                ("dr_action_latency", self.dr_action_latency as f32),
                ("dr_mass", self.dr_mass),
                ("dr_drag", self.dr_drag),
                ("dr_lag", self.dr_lag),
            ]
            .into_iter()
            .find(|(_, bound)| *bound > 0.0)
            .map_or("dr_mass", |(key, _)| key);
            return Err(ConfigError::new(
                field,
                "randomises the airframe: it needs --dynamics quadrotor (the kinematic point has none)",
            ));
        }
        for (key, latency) in [
            ("dr_observation_latency", self.dr_observation_latency),
            ("dr_action_latency", self.dr_action_latency),
        ] {
            ConfigError::check(latency <= MAX_LATENCY, key, || {
                format!("must be at most {MAX_LATENCY} control steps, got {latency}")
            })?;
        }
        let (worst, fastest) = self.envelope(base, motion);
        fastest
            .validate(object_size)
            .map_err(|e| ConfigError::new("dr_drag", e.message))?;
        worst.validate(&fastest, object_size).map_err(|e| {
            let axis = ConditionAxis::ALL.into_iter().find(|&axis| {
                let condition = if axis == ConditionAxis::WindSize {
                    "wind_mean_x"
                } else {
                    axis.key()
                };
                condition == e.field && self.bound(axis) > 0.0
            });
            match axis {
                Some(axis) => ConfigError::new(dr_key(axis), e.message),
                None => e,
            }
        })
    }
}

/// The bound's key of `axis` (`dr_wind_mean`, …).
fn dr_key(axis: ConditionAxis) -> &'static str {
    match axis {
        ConditionAxis::WindSize | ConditionAxis::WindDirection => "dr_wind_mean",
        ConditionAxis::WindTurbulence => "dr_wind_turbulence",
        ConditionAxis::KickProbability => "dr_kick_probability",
        ConditionAxis::KickForce => "dr_kick_force",
        ConditionAxis::LidarNoise => "dr_lidar_noise",
        ConditionAxis::LidarDropout => "dr_lidar_dropout",
        ConditionAxis::LidarSpurious => "dr_lidar_spurious",
        ConditionAxis::PositionNoise => "dr_position_noise",
        ConditionAxis::HeadingNoise => "dr_heading_noise_deg",
        ConditionAxis::ObstacleMotion => "dr_obstacle_motion",
        ConditionAxis::ObstacleSpeed => "dr_obstacle_speed",
        ConditionAxis::ObservationLatency => "dr_observation_latency",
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
