//! Domain randomisation: every level drawn uniformly from the parameter ranges (family,
//! width, aspect ratio, density, walls), with no feasibility check: the baseline every UED
//! paper reports.

use std::path::Path;

use crate::error::Result;

use super::params::{ParamRanges, place};
use super::{Feedback, LevelGenerator, Method, Step};
use quadseek_sim::{Level, SimConfig, SimRng};

pub struct DomainRandomisation {
    ranges: ParamRanges,
    base: SimConfig,
    envs: usize,
}

impl DomainRandomisation {
    pub fn new(ranges: ParamRanges, base: SimConfig, envs: usize) -> DomainRandomisation {
        DomainRandomisation { ranges, base, envs }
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
        let levels = (0..self.envs)
            .map(|_| random_level(&self.ranges, &self.base, rng))
            .collect::<Result<_>>()?;
        Ok(Step::Rollout {
            levels,
            learn: true,
        })
    }

    fn observe(&mut self, _: &Step, _: &Feedback, _: &mut SimRng) -> Result<()> {
        Ok(())
    }

    /// Stateless: the run's generator state is all it draws from.
    fn save(&self, _dir: &Path) -> Result<()> {
        Ok(())
    }

    fn load(&mut self, _dir: &Path) -> Result<()> {
        Ok(())
    }
}
