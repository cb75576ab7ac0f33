//! The conditions and airframe an episode flies: a fixed level's own where its file carries
//! them (a curriculum's design, [`crate::Level::config_for`]), else the config's conditions
//! or their draw from its randomised bounds; the airframe the config's (or the level's),
//! drawn within its spreads where the config randomises it.

use super::quadrotor::Rates;
use super::{ConditionsConfig, Env, Quadrotor};

/// A fixed level's own conditions and airframe, laid under the env's config once, when the
/// level is installed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct LevelOwn {
    conditions: ConditionsConfig,
    airframe: Quadrotor,
}

impl Env {
    /// Takes up the installed level's own conditions, if it has any; it was validated for
    /// the config when it was handed over, so they fly.
    pub(super) fn adopt_level_conditions(&mut self) {
        self.level_own = self
            .level
            .conditions()
            .and_then(|_| self.level.config_for(&self.config).ok())
            .map(|config| LevelOwn {
                conditions: *config.conditions(),
                airframe: config.motion().quadrotor,
            });
        if let Some(own) = &self.level_own {
            self.delayed
                .reserve(own.conditions.observation_latency as usize);
            self.orders.reserve(own.airframe.action_latency as usize);
        }
    }

    /// Sets this episode's conditions and airframe, drawing from the noise stream only
    /// what the config randomises, and the delay lines to their latencies.
    pub(super) fn draw_episode_conditions(&mut self) {
        let randomised = self.config.randomised();
        let (base_conditions, base_airframe) = match &self.level_own {
            Some(own) => (own.conditions, own.airframe),
            None => (*self.config.conditions(), self.config.motion().quadrotor),
        };
        self.conditions = match self.level_own {
            // A level's own conditions are its design: flown as they are.
            Some(_) => base_conditions,
            None if randomised.is_on() => randomised.draw(&base_conditions, &mut self.noise_rng),
            None => base_conditions,
        };
        self.airframe = if randomised.randomises_airframe() {
            randomised.draw_airframe(&base_airframe, &mut self.noise_rng)
        } else {
            base_airframe
        };
        self.rates = Rates::new(&self.airframe, &self.conditions);
        self.delayed
            .set_latency(self.conditions.observation_latency as usize);
    }

    /// Control steps before a command reaches the airframe (none for the kinematic point).
    pub(super) fn action_latency(&self) -> usize {
        match self.config.quadrotor() {
            Some(_) => self.airframe.action_latency as usize,
            None => 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::config::{ConditionsConfig, Dynamics, SimConfig};
    use crate::level::open_test_level;
    use crate::{Env, LevelSource};

    /// The quadrotor drawing its conditions and airframe every episode.
    fn randomising() -> SimConfig {
        SimConfig::default()
            .edited(|d| {
                d.motion.dynamics = Dynamics::Quadrotor;
                let r = &mut d.randomised;
                (r.dr_wind_mean, r.dr_lidar_noise) = (1.0, 2.0);
                (r.dr_observation_latency, r.dr_action_latency) = (3, 2);
                (r.dr_mass, r.dr_drag, r.dr_lag) = (0.3, 0.3, 0.5);
            })
            .unwrap()
    }

    fn designed() -> ConditionsConfig {
        ConditionsConfig {
            wind_mean_x: -0.6,
            wind_turbulence: 0.2,
            lidar_dropout: 0.05,
            observation_latency: 5,
            ..Default::default()
        }
    }

    #[test]
    fn a_level_flies_its_own_conditions_over_the_drawn_ones_and_the_airframe_is_drawn() {
        let level = open_test_level().with_conditions(&designed()).unwrap();
        let mut env = Env::new(randomising(), LevelSource::Level(level), 3).unwrap();
        let nominal = randomising().motion().quadrotor;
        let mut masses = Vec::new();
        for _ in 0..20 {
            env.reset(None).unwrap();
            assert_eq!(*env.conditions(), designed(), "the design, never a draw");
            let q = env.airframe;
            assert!((q.mass / nominal.mass - 1.0).abs() <= 0.3 + 1e-6);
            assert!((q.accel_lag / nominal.accel_lag - 1.0).abs() <= 0.5 + 1e-6);
            assert!(q.action_latency <= 2);
            masses.push(q.mass);
        }
        masses.dedup();
        assert!(masses.len() > 10, "the airframe is drawn every episode");
        // A level without conditions of its own draws them.
        let mut env = Env::new(randomising(), LevelSource::Level(open_test_level()), 3).unwrap();
        let latencies: std::collections::BTreeSet<u32> = (0..40)
            .map(|_| {
                env.reset(None).unwrap();
                env.conditions().observation_latency
            })
            .collect();
        assert_eq!(latencies.into_iter().collect::<Vec<_>>(), [0, 1, 2, 3]);
    }

    #[test]
    fn each_episode_sees_the_world_its_own_latency_late() {
        let mut env = Env::new(randomising(), LevelSource::Level(open_test_level()), 8).unwrap();
        for _ in 0..12 {
            let first = env.reset(None).unwrap().to_vec();
            let latency = env.conditions().observation_latency as usize;
            // Full thrust ahead: the world the drone senses changes every step.
            for step in 0..=latency {
                let obs = env.step(0).unwrap().obs.to_vec();
                assert_eq!(
                    obs == first,
                    step < latency,
                    "step {step} of latency {latency}"
                );
            }
        }
    }

    #[test]
    fn a_snapshot_of_a_designed_level_with_a_drawn_airframe_continues_bit_for_bit() {
        let level = open_test_level().with_conditions(&designed()).unwrap();
        let mut env = Env::new(randomising(), LevelSource::Level(level.clone()), 5).unwrap();
        for _ in 0..3 {
            env.step(0).unwrap();
        }
        let snapshot = env.snapshot();
        let ahead = |env: &mut Env| -> Vec<Vec<f32>> {
            (0..6).map(|_| env.step(1).unwrap().obs.to_vec()).collect()
        };
        let expected = ahead(&mut env);
        let mut other = Env::new(randomising(), LevelSource::Level(level), 99).unwrap();
        other.restore(&snapshot).unwrap();
        assert_eq!(other.airframe, snapshot_airframe(&snapshot));
        assert_eq!(ahead(&mut other), expected);
    }

    fn snapshot_airframe(snapshot: &crate::EnvSnapshot) -> crate::config::Quadrotor {
        let json = serde_json::to_value(snapshot).unwrap();
        serde_json::from_value(json["dynamic"]["airframe"].clone()).unwrap()
    }
}
