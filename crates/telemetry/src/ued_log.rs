//! A curriculum run's recording.

use super::train_log::TrainLog;
use super::{EpisodeRecorder, Telemetry};
use quadseek_learn::agent::Trainer;
use quadseek_learn::ued::{Step, UedConfig, UedRow};
use quadseek_sim::error::describe;

/// A curriculum run's recording: every iteration's row and level, and every K protagonist
/// episodes one episode of the protagonist on the level just proposed.
pub struct UedLog {
    log: TrainLog,
}

impl UedLog {
    pub fn new(
        telemetry: Telemetry,
        config: &UedConfig,
        protagonist: &Trainer,
        every: u64,
    ) -> Self {
        let json = serde_json::to_string_pretty(config).unwrap_or_default();
        let episodes =
            EpisodeRecorder::new(protagonist.run_config(), every, protagonist.episodes());
        UedLog {
            log: TrainLog::with_config(telemetry, episodes, &json),
        }
    }

    pub fn iteration(&mut self, row: &UedRow, step: &Step, protagonist: &Trainer) {
        let level = step.levels().first();
        let object_size = protagonist.run_config().sim().object_size();
        self.log
            .attempt(|telemetry, _| telemetry.ued_row(None, row, level.map(|l| (l, object_size))));
        if self.log.telemetry.is_some()
            && self.log.episodes.due(protagonist.episodes())
            && let Some(level) = level
        {
            match protagonist.policy() {
                Ok(policy) => self.log.attempt(|telemetry, episodes| {
                    episodes.record(telemetry, protagonist.episodes(), &policy, Some(level))
                }),
                Err(e) => eprintln!("warning: no policy to record: {}", describe(&e)),
            }
        }
    }

    pub fn finish(&mut self) {
        self.log.finish();
    }
}
