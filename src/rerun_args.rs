//! `--rerun FILE.rrd` / `--rerun-connect [ADDR]`, shared by every command that runs.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use quadseek_telemetry::{Destination, Telemetry};

#[derive(Args, Debug, Clone)]
pub struct RerunArgs {
    /// Record the run for the rerun viewer into this .rrd file (`rerun FILE.rrd` opens it).
    #[arg(long, value_name = "FILE.rrd", conflicts_with = "rerun_connect")]
    pub rerun: Option<PathBuf>,
    /// Stream the run to a running rerun viewer instead (default: the local viewer,
    /// rerun+http://127.0.0.1:9876/proxy).
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "")]
    pub rerun_connect: Option<String>,
    /// Record one episode of the current policy every K training episodes.
    #[arg(long, value_name = "K", default_value_t = 5000)]
    pub rerun_episode_every: u64,
}

impl RerunArgs {
    /// The recording these flags ask for, opened now so a bad path fails before the run.
    pub fn open(&self, name: &str) -> Result<Option<Telemetry>> {
        let destination = match (&self.rerun, &self.rerun_connect) {
            (Some(path), _) => Destination::File(path.clone()),
            (None, Some(addr)) => Destination::connect(Some(addr)),
            (None, None) => return Ok(None),
        };
        Ok(Telemetry::open(&destination, name).map(Some)?)
    }
}
