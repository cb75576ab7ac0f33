//! Where a recording goes, and getting what was logged there.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::error::{Result, TelemetryError};
use rerun::RecordingStream;

/// Where a recording goes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Destination {
    /// An `.rrd` file, written as the run goes.
    File(PathBuf),
    /// A running viewer (`rerun`), at `rerun+http://HOST:PORT/proxy` or `HOST:PORT`.
    Connect(String),
}

impl Destination {
    /// The viewer's gRPC address for `addr` (`None`: the local default).
    pub fn connect(addr: Option<&str>) -> Destination {
        let url = match addr {
            None | Some("") => rerun::DEFAULT_CONNECT_URL.to_owned(),
            Some(a) if a.contains("://") => a.to_owned(),
            Some(a) => format!("rerun+http://{a}/proxy"),
        };
        Destination::Connect(url)
    }
}

/// How long logged data may sit in memory before it is pushed to the sink.
const FLUSH_EVERY: Duration = Duration::from_secs(2);

/// An open recording. What it logs is in the sibling files, one `impl` per concern.
pub struct Telemetry {
    pub(super) rec: RecordingStream,
    last_flush: Instant,
}

impl Telemetry {
    /// Opens a recording named `name`. A file that cannot be written is an error here,
    /// before any run starts.
    pub fn open(destination: &Destination, name: &str) -> Result<Telemetry> {
        let builder = rerun::RecordingStreamBuilder::new("quadseek")
            .recording_name(name)
            .with_default_blueprint(super::blueprint::blueprint());
        let rec = match destination {
            Destination::File(path) => {
                check_writable(path)?;
                builder.save(path).map_err(|source| TelemetryError::Open {
                    what: format!("record to {}", path.display()),
                    source,
                })?
            }
            Destination::Connect(url) => {
                builder
                    .connect_grpc_opts(url.clone())
                    .map_err(|source| TelemetryError::Open {
                        what: format!("stream to the rerun viewer at {url}"),
                        source,
                    })?
            }
        };
        Ok(Telemetry {
            rec,
            last_flush: Instant::now(),
        })
    }

    /// Sets a sequence timeline for what is logged next.
    pub fn set_time(&self, timeline: &'static str, value: u64) {
        self.rec.set_time_sequence(timeline, value as i64);
    }

    /// Hands what was logged to the sink when the last flush is [`FLUSH_EVERY`] old.
    pub(super) fn maybe_flush(&mut self) {
        if self.last_flush.elapsed() >= FLUSH_EVERY {
            // Hands the batched rows to the sink's thread without waiting for the write.
            let _ = self.rec.flush_async();
            self.last_flush = Instant::now();
        }
    }

    /// Pushes everything to the sink; call before the process ends.
    pub fn finish(&self) -> Result<()> {
        self.rec
            .flush_blocking()
            .map_err(|e| TelemetryError::Finish(e.to_string()))
    }
}

/// Creates (or truncates) `path` now, so an unwritable destination fails before the run.
fn check_writable(path: &Path) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(TelemetryError::recording(format!(
            "{} for the rerun recording",
            dir.display()
        )))?;
    }
    std::fs::File::create(path)
        .map(drop)
        .map_err(TelemetryError::recording(format!(
            "the rerun recording {}",
            path.display()
        )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viewer_addresses_become_grpc_urls() {
        let url = |a| match Destination::connect(a) {
            Destination::Connect(url) => url,
            Destination::File(_) => unreachable!(),
        };
        assert_eq!(url(None), rerun::DEFAULT_CONNECT_URL);
        assert_eq!(url(Some("")), rerun::DEFAULT_CONNECT_URL);
        assert_eq!(
            url(Some("10.0.0.2:9876")),
            "rerun+http://10.0.0.2:9876/proxy"
        );
        assert_eq!(
            url(Some("rerun+http://host:1234/proxy")),
            "rerun+http://host:1234/proxy"
        );
    }
}
