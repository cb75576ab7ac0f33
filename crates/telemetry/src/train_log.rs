//! A training run's recording, and the observer that feeds it.

use crate::error::Result;

use super::{EpisodeRecorder, Telemetry};
use quadseek_learn::agent::{MetricsRow, NetworkPolicy, RunConfig};
use quadseek_sim::error::describe;

/// A training run's recording: every metrics row, and an episode now and then. A logging
/// failure (a viewer that went away, a full disk) is reported once and ends the recording,
/// never the run.
pub struct TrainLog {
    pub(super) telemetry: Option<Telemetry>,
    pub(super) episodes: EpisodeRecorder,
}

impl TrainLog {
    pub fn new(telemetry: Telemetry, run: &RunConfig, every: u64, episodes_done: u64) -> Self {
        let json = serde_json::to_string_pretty(run).unwrap_or_default();
        TrainLog::with_config(
            telemetry,
            EpisodeRecorder::new(run, every, episodes_done),
            &json,
        )
    }

    /// A log that records `episodes`, its config `json` logged first.
    pub(super) fn with_config(
        telemetry: Telemetry,
        episodes: EpisodeRecorder,
        json: &str,
    ) -> TrainLog {
        let mut log = TrainLog {
            telemetry: Some(telemetry),
            episodes,
        };
        log.attempt(|telemetry, _| telemetry.config(json));
        log
    }

    /// Runs `f` on the recording if it is still open; a failure ends it with a warning.
    pub(super) fn attempt(
        &mut self,
        f: impl FnOnce(&mut Telemetry, &mut EpisodeRecorder) -> Result<()>,
    ) {
        if let Some(telemetry) = &mut self.telemetry
            && let Err(e) = f(telemetry, &mut self.episodes)
        {
            eprintln!("warning: rerun logging stopped: {}", describe(&e));
            self.telemetry = None;
        }
    }

    pub fn row(&mut self, row: &MetricsRow) {
        self.attempt(|telemetry, _| telemetry.train_row(None, row));
    }

    pub fn wants_policy(&self, row: &MetricsRow) -> bool {
        self.telemetry.is_some() && self.episodes.due(row.episodes)
    }

    pub fn policy(&mut self, row: &MetricsRow, policy: &NetworkPolicy) {
        self.attempt(|telemetry, episodes| episodes.record(telemetry, row.episodes, policy, None));
    }

    /// Flushes the recording to its sink.
    pub fn finish(&mut self) {
        self.attempt(|telemetry, _| telemetry.finish());
    }
}

/// An observer that also records to a [`TrainLog`].
pub struct Logged<'a, O> {
    pub inner: O,
    pub log: Option<&'a mut TrainLog>,
}

impl<O: quadseek_learn::agent::Observer> quadseek_learn::agent::Observer for Logged<'_, O> {
    fn on_update(&mut self, row: &MetricsRow) -> quadseek_learn::agent::Control {
        if let Some(log) = &mut self.log {
            log.row(row);
        }
        self.inner.on_update(row)
    }

    fn wants_policy(&mut self, row: &MetricsRow) -> bool {
        let logged = self.log.as_ref().is_some_and(|l| l.wants_policy(row));
        self.inner.wants_policy(row) || logged
    }

    fn on_policy(
        &mut self,
        row: &MetricsRow,
        policy: NetworkPolicy,
    ) -> quadseek_learn::error::Result<()> {
        if let Some(log) = &mut self.log
            && log.wants_policy(row)
        {
            log.policy(row, &policy);
        }
        if self.inner.wants_policy(row) {
            self.inner.on_policy(row, policy)?;
        }
        Ok(())
    }
}
