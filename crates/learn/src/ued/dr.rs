//! Domain randomisation: every level drawn uniformly from the parameter ranges (family,
//! width, aspect ratio, density, walls), with no feasibility check: the baseline every UED
//! paper reports. Optionally the density range widens as the agent succeeds, as Aerial
//! Gym's obstacle curriculum does ([`DrParams::widen_levels`]).

use std::path::Path;

use crate::error::Result;
use serde::{Deserialize, Serialize};

use super::params::{ParamRanges, place};
use super::{Feedback, LevelGenerator, Method, Step, load_state, save_state};
use quadseek_sim::{ConfigError, Level, SimConfig, SimRng};

/// Finished protagonist episodes between two moves of the widening range (Aerial Gym checks
/// after 2,048 across its envs; ours are fewer and shorter).
pub const WIDEN_WINDOW: u32 = 512;
/// Aerial Gym's thresholds and steps: two levels up over 70 % success, one down under 60 %.
const WIDEN_ABOVE: f32 = 0.7;
const WIDEN_BELOW: f32 = 0.6;
const WIDEN_UP: u32 = 2;
const WIDEN_DOWN: u32 = 1;
const STATE_FILE: &str = "dr_state.json";

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DrParams {
    /// Steps by which the density range widens to the maximum: the densest level drawn is
    /// `level / widen_levels` of `ranges.max_density`, from level 1 up. 0 draws from the
    /// whole range from the start.
    pub widen_levels: u32,
}

impl DrParams {
    pub fn is_off(&self) -> bool {
        self.widen_levels == 0
    }

    pub(crate) fn validate(&self) -> Result<(), ConfigError> {
        ConfigError::check(self.widen_levels <= 1000, "dr.widen_levels", || {
            format!("must be at most 1000, got {}", self.widen_levels)
        })
    }
}

/// Where the widening range stands, and the episodes counted towards its next move.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct Widening {
    level: u32,
    episodes: u32,
    successes: u32,
}

impl Widening {
    /// Counts `episodes` with `successes`, and moves the level once a window is full.
    fn count(&mut self, episodes: u32, successes: u32, levels: u32) {
        self.episodes = self.episodes.saturating_add(episodes);
        self.successes = self.successes.saturating_add(successes);
        if self.episodes < WIDEN_WINDOW {
            return;
        }
        let rate = self.successes as f32 / self.episodes as f32;
        if rate > WIDEN_ABOVE {
            self.level = (self.level + WIDEN_UP).min(levels);
        } else if rate < WIDEN_BELOW {
            self.level = self.level.saturating_sub(WIDEN_DOWN).max(1);
        }
        (self.episodes, self.successes) = (0, 0);
    }
}

pub struct DomainRandomisation {
    ranges: ParamRanges,
    base: SimConfig,
    envs: usize,
    params: DrParams,
    widening: Option<Widening>,
}

impl DomainRandomisation {
    pub fn new(
        ranges: ParamRanges,
        params: DrParams,
        base: SimConfig,
        envs: usize,
    ) -> DomainRandomisation {
        let widening = (!params.is_off()).then_some(Widening {
            level: 1,
            episodes: 0,
            successes: 0,
        });
        DomainRandomisation {
            ranges,
            base,
            envs,
            params,
            widening,
        }
    }

    /// The ranges drawn from now: the densest narrowed to the widening range's level.
    fn ranges_now(&self) -> ParamRanges {
        let mut ranges = self.ranges;
        if let Some(w) = self.widening {
            ranges.max_density *= w.level as f32 / self.params.widen_levels as f32;
        }
        ranges
    }
}

/// One uniformly random level ([`place`]d).
pub fn random_level(ranges: &ParamRanges, base: &SimConfig, rng: &mut SimRng) -> Result<Level> {
    place(ranges.sample(base.object_size(), rng), base, rng)
}

impl LevelGenerator for DomainRandomisation {
    fn method(&self) -> Method {
        Method::Dr
    }

    fn propose(&mut self, rng: &mut SimRng) -> Result<Step> {
        let ranges = self.ranges_now();
        let levels = (0..self.envs)
            .map(|_| random_level(&ranges, &self.base, rng))
            .collect::<Result<_>>()?;
        Ok(Step::Rollout {
            levels,
            learn: true,
        })
    }

    fn observe(&mut self, _: &Step, feedback: &Feedback, _: &mut SimRng) -> Result<()> {
        if let Some(w) = &mut self.widening {
            let scores = feedback.protagonist.iter();
            let (episodes, successes) = scores.fold((0, 0), |(e, s), score| {
                (e + score.episodes, s + score.successes)
            });
            w.count(episodes, successes, self.params.widen_levels);
        }
        Ok(())
    }

    /// Plain DR is stateless (the run's generator state is all it draws from); the
    /// widening range keeps its level.
    fn save(&self, dir: &Path) -> Result<()> {
        match &self.widening {
            Some(w) => save_state(dir, STATE_FILE, w),
            None => Ok(()),
        }
    }

    fn load(&mut self, dir: &Path) -> Result<()> {
        match &mut self.widening {
            Some(w) => load_state(dir, STATE_FILE, w),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ued::LevelScore;

    fn feedback(episodes: u32, successes: u32) -> Feedback {
        let mut score = LevelScore::default();
        (0..episodes).for_each(|i| score.add_episode(i < successes, 0.0));
        Feedback {
            protagonist: vec![score],
            ..Feedback::default()
        }
    }

    /// Aerial Gym's rule: two levels up over 70 %, one down under 60 %, checked once a
    /// window of episodes is full; the densest level drawn follows.
    #[test]
    fn the_density_range_widens_as_the_agent_succeeds_and_narrows_when_it_fails() {
        let params = DrParams { widen_levels: 4 };
        let (ranges, base) = (ParamRanges::default(), SimConfig::default());
        let mut dr = DomainRandomisation::new(ranges, params, base.clone(), 8);
        let mut rng = quadseek_sim::rng_from_seed(3);
        let densest = |dr: &DomainRandomisation| dr.ranges_now().max_density;
        assert_eq!(densest(&dr), ranges.max_density / 4.0);
        let step = dr.propose(&mut rng).unwrap();
        let size = SimConfig::default().object_size();
        for level in step.levels() {
            let params = crate::ued::params::LevelParams::of_level(level);
            assert!(params.density(size) <= ranges.max_density / 4.0 + 1e-3);
        }
        let mut observe = |dr: &mut DomainRandomisation, episodes, successes| {
            dr.observe(&step, &feedback(episodes, successes), &mut rng)
                .unwrap()
        };
        observe(&mut dr, WIDEN_WINDOW - 1, WIDEN_WINDOW - 1);
        assert_eq!(
            densest(&dr),
            ranges.max_density / 4.0,
            "the window is not full"
        );
        observe(&mut dr, 1, 1);
        assert_eq!(densest(&dr), ranges.max_density * 3.0 / 4.0, "two up");
        observe(&mut dr, WIDEN_WINDOW, WIDEN_WINDOW);
        assert_eq!(
            densest(&dr),
            ranges.max_density,
            "no further than the maximum"
        );
        observe(&mut dr, WIDEN_WINDOW, WIDEN_WINDOW * 65 / 100);
        assert_eq!(densest(&dr), ranges.max_density, "held between 60 and 70 %");
        observe(&mut dr, WIDEN_WINDOW, WIDEN_WINDOW / 2);
        assert_eq!(densest(&dr), ranges.max_density * 3.0 / 4.0, "one down");
        // Its level is saved and read back for a resume.
        let dir = std::env::temp_dir().join(format!("quadseek-dr-widen-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dr.save(&dir).unwrap();
        let mut resumed = DomainRandomisation::new(ranges, params, base, 8);
        resumed.load(&dir).unwrap();
        assert_eq!(densest(&resumed), densest(&dr));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn only_dr_takes_a_widening_range() {
        let mut config = crate::ued::UedConfigDraft::new(Method::Plr, 0);
        config.dr.widen_levels = 3;
        let error = config.clone().build().unwrap_err().to_string();
        assert!(error.contains("dr.widen_levels"), "{error}");
        config.method = Method::Dr;
        assert!(config.build().is_ok());
    }
}
