//! Which training episodes are flown again for the recording, and flying them.

use crate::error::Result;

use super::Telemetry;
use quadseek_learn::agent::{ActionMode, NetworkPolicy, RunConfig};
use quadseek_sim::{Env, Level, SimConfig, derive_seed};

/// Records an episode of the training policy every `every` training episodes: the level of
/// the run's own distribution, flown with sampled actions as in training.
pub struct EpisodeRecorder {
    every: u64,
    next_at: u64,
    recorded: u64,
    run: RunConfig,
}

impl EpisodeRecorder {
    pub fn new(run: &RunConfig, every: u64, episodes_done: u64) -> EpisodeRecorder {
        let every = every.max(1);
        EpisodeRecorder {
            every,
            next_at: (episodes_done / every + 1) * every,
            recorded: 0,
            run: run.clone(),
        }
    }

    /// Whether the run has passed the next recording point.
    pub fn due(&self, episodes: u64) -> bool {
        episodes >= self.next_at
    }

    /// Flies and logs one episode of `policy`, on `level` or one drawn like the run's.
    pub fn record(
        &mut self,
        telemetry: &mut Telemetry,
        episodes: u64,
        policy: &NetworkPolicy,
        level: Option<&Level>,
    ) -> Result<()> {
        self.next_at = (episodes / self.every + 1) * self.every;
        let seed = derive_seed(self.run.seed(), 0x7E1E_0000 + self.recorded);
        self.recorded += 1;
        let (sim, level) = match level {
            Some(level) => (self.run.sim().clone(), level.clone()),
            None => episode_level(&self.run, seed)?,
        };
        let mut policy = policy.with_seed(seed);
        let trajectory = quadseek_learn::eval::runner::record_episode(
            &sim,
            &level,
            &mut policy,
            ActionMode::Sample,
            format!("training episode {episodes}"),
        )?;
        telemetry.episode(&trajectory, sim.object_size())
    }
}

/// A level like the ones the run trains on, drawn from its own source with `seed`.
fn episode_level(run: &RunConfig, seed: u64) -> Result<(SimConfig, Level)> {
    let env = Env::new(run.sim().clone(), run.env().clone(), seed)?;
    Ok((run.sim().clone(), env.level().clone()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadseek_sim::LevelSource;

    #[test]
    fn recorded_episodes_come_every_k_training_episodes() {
        let run = RunConfig::new(
            0,
            LevelSource::Generated,
            SimConfig::default(),
            quadseek_learn::agent::TrainConfig::defaults(quadseek_learn::agent::Algorithm::Ppo),
        )
        .unwrap();
        let recorder = EpisodeRecorder::new(&run, 100, 250);
        assert!(!recorder.due(299));
        assert!(recorder.due(300));
        let fresh = EpisodeRecorder::new(&run, 100, 0);
        assert!(!fresh.due(99) && fresh.due(100));
    }
}
