//! Metrics rows and scalars: every `metrics.csv` column under `metrics/`, a curriculum's
//! level parameters under `curriculum/`.

use crate::error::Result;
use serde::Serialize;

use super::Telemetry;
use quadseek_learn::agent::MetricsRow;
use quadseek_learn::ued::UedRow;
use quadseek_sim::Level;

impl Telemetry {
    /// One training update: every `metrics.csv` column on `env_step` and `update`, under
    /// `metrics/` (or `metrics/<run>/` when a recording holds several runs).
    pub fn train_row(&mut self, run: Option<&str>, row: &MetricsRow) -> Result<()> {
        self.rec.set_time_sequence("env_step", row.env_steps as i64);
        self.rec.set_time_sequence("update", row.update as i64);
        self.columns(&under("metrics", run), row)?;
        self.maybe_flush();
        Ok(())
    }

    /// One curriculum iteration: its metrics, its level parameters and conditions, and its
    /// first level.
    pub fn ued_row(
        &mut self,
        run: Option<&str>,
        row: &UedRow,
        level: Option<(&Level, f32)>,
    ) -> Result<()> {
        self.rec.set_time_sequence("env_step", row.env_steps as i64);
        self.rec
            .set_time_sequence("iteration", row.iteration as i64);
        self.columns(&under("metrics", run), row)?;
        let curriculum = under("curriculum", run);
        for (name, value) in [
            ("width", row.width),
            ("height", row.height),
            ("obstacles", row.obstacles),
            ("density", row.density),
            ("wind", row.wind),
            ("turbulence", row.turbulence),
            ("lidar_noise", row.lidar_noise),
            ("latency", row.latency),
            ("obstacle_motion", row.obstacle_motion),
        ] {
            self.rec.log(
                format!("{curriculum}/{name}"),
                &rerun::Scalars::single(f64::from(value)),
            )?;
        }
        if let Some((level, object_size)) = level {
            self.level(level, object_size)?;
        }
        self.maybe_flush();
        Ok(())
    }

    /// Every numeric column of a CSV row, as `PREFIX/<column>`: the values as the log file
    /// writes them.
    fn columns<R: Serialize>(&self, prefix: &str, row: &R) -> Result<()> {
        for (name, value) in quadseek_learn::csvlog::columns(row)? {
            if let Ok(v) = value.parse::<f64>() {
                self.rec
                    .log(format!("{prefix}/{name}"), &rerun::Scalars::single(v))?;
            }
        }
        Ok(())
    }

    /// A scalar at the current time (evaluation summaries).
    pub fn scalar(&self, path: &str, value: f64) -> Result<()> {
        self.rec.log(path, &rerun::Scalars::single(value))?;
        Ok(())
    }
}

/// `root` or `root/<run>`.
fn under(root: &str, run: Option<&str>) -> String {
    run.map_or(root.to_owned(), |r| format!("{root}/{r}"))
}
