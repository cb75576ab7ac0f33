//! Run logs for the rerun viewer: training, curricula and evaluation recorded to `.rrd` or
//! streamed to a running viewer.
//!
//! What goes where:
//! - every column of a run's `metrics.csv` as a scalar under `metrics/<column>`, on the
//!   `env_step` and `update` (training) or `iteration` (UED) timelines;
//! - a curriculum's level parameters under `curriculum/<width|height|obstacles|density>`;
//! - levels as `Boxes2D` (`world/bounds`, `world/obstacles`, `world/target`) and flown
//!   episodes on the `episode_step` timeline: the drone as `Points2D` and `Arrows2D`
//!   (`world/drone`, `world/drone/heading`), its path as `LineStrips2D`
//!   (`world/drone/trail`) and the lidar rays (`world/drone/lidar`);
//! - evaluation figures as images under `eval/`, and the run's config as a text document
//!   under `config`.
//!
//! Rerun's file sink encodes on its own thread, so logging costs the run only the calls
//! themselves; a flush every few seconds bounds what a killed run can lose.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, anyhow};
use rerun::RecordingStream;
use rerun::blueprint::{Blueprint, Horizontal, Spatial2DView, TimeSeriesView, Vertical};

use crate::agent::{ActionMode, EnvSpec, MetricsRow, MlpPolicy, RunConfig};
use crate::csvlog::CsvRow;
use crate::eval::Trajectory;
use crate::sim::{EnvPreset, Level, SimConfig, derive_seed};
use crate::ued::UedRow;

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

/// Colours of the recorded world (the app's palette, in 8 bits).
const OBSTACLE: [u8; 3] = [107, 92, 77];
const TARGET: [u8; 3] = [38, 173, 77];
const DRONE: [u8; 3] = [41, 102, 217];
const RAY: [u8; 3] = [242, 115, 26];
const WALL: [u8; 3] = [71, 77, 87];

pub struct Telemetry {
    rec: RecordingStream,
    last_flush: Instant,
}

/// The layout a recording opens on: the world on the left, curves on the right, grouped
/// so that series of one scale share a plot (step counters would flatten the rest).
fn blueprint() -> Blueprint {
    let plot = |name: &str, series: &[&str]| {
        TimeSeriesView::new(name)
            .with_contents(series.iter().map(|s| format!("+ /metrics/{s}")))
            .into()
    };
    Blueprint::new(Horizontal::new([
        Spatial2DView::new("world").with_origin("/world").into(),
        Vertical::new([
            plot(
                "success",
                &[
                    "success_factor",
                    "protagonist_sf",
                    "antagonist_sf",
                    "**/success_factor",
                ],
            ),
            plot(
                "returns and losses",
                &[
                    "mean_return",
                    "mean_discounted_return",
                    "policy_loss",
                    "value_loss",
                    "entropy",
                    "regret",
                ],
            ),
            TimeSeriesView::new("curriculum")
                .with_origin("/curriculum")
                .into(),
            plot("throughput", &["steps_per_s"]),
        ])
        .into(),
    ]))
}

impl Telemetry {
    /// Opens a recording named `name`. A file that cannot be written is an error here,
    /// before any run starts.
    pub fn open(destination: &Destination, name: &str) -> Result<Telemetry> {
        let builder = rerun::RecordingStreamBuilder::new("quadseek")
            .recording_name(name)
            .with_default_blueprint(blueprint());
        let rec = match destination {
            Destination::File(path) => {
                check_writable(path)?;
                builder
                    .save(path)
                    .with_context(|| format!("cannot record to {}", path.display()))?
            }
            Destination::Connect(url) => builder
                .connect_grpc_opts(url.clone())
                .with_context(|| format!("cannot stream to the rerun viewer at {url}"))?,
        };
        Ok(Telemetry {
            rec,
            last_flush: Instant::now(),
        })
    }

    /// The run's configuration, as a JSON code block.
    pub fn config(&self, json: &str) -> Result<()> {
        self.rec.log_static(
            "config",
            &rerun::TextDocument::from_markdown(format!("```json\n{json}\n```")),
        )?;
        Ok(())
    }

    /// One training update: every `metrics.csv` column on `env_step` and `update`, under
    /// `metrics/` (or `metrics/<run>/` when a recording holds several runs).
    pub fn train_row(&mut self, run: Option<&str>, row: &MetricsRow) -> Result<()> {
        self.rec.set_time_sequence("env_step", row.env_steps as i64);
        self.rec.set_time_sequence("update", row.update as i64);
        self.columns(&under("metrics", run), row)?;
        self.maybe_flush();
        Ok(())
    }

    /// One curriculum iteration: its metrics, its level parameters, and its first level.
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

    /// Every numeric column of a CSV row, as `PREFIX/<column>`.
    fn columns<R: CsvRow>(&self, prefix: &str, row: &R) -> Result<()> {
        let line = row.csv();
        for (name, value) in R::HEADER.split(',').zip(line.split(',')) {
            if let Ok(v) = value.parse::<f64>() {
                self.rec
                    .log(format!("{prefix}/{name}"), &rerun::Scalars::single(v))?;
            }
        }
        Ok(())
    }

    /// A level's walls, obstacles and target at the current time.
    pub fn level(&self, level: &Level, object_size: f32) -> Result<()> {
        self.rec.log(
            "world/bounds",
            &rerun::Boxes2D::from_centers_and_sizes(
                [[level.width / 2.0, level.height / 2.0]],
                [[level.width, level.height]],
            )
            .with_colors([rgb(WALL)]),
        )?;
        self.rec.log(
            "world/obstacles",
            &rerun::Boxes2D::from_centers_and_sizes(
                level.obstacles.iter().map(|o| [o.x, o.y]),
                level.obstacles.iter().map(|o| [o.w, o.h]),
            )
            .with_colors([rgb(OBSTACLE)]),
        )?;
        let side = object_size;
        self.rec.log(
            "world/target",
            &rerun::Boxes2D::from_centers_and_sizes(
                [[level.target.x, level.target.y]],
                [[side, side]],
            )
            .with_colors([rgb(TARGET)]),
        )?;
        Ok(())
    }

    /// A whole episode: its level now, then one row per step on `episode_step`.
    pub fn episode(&mut self, trajectory: &Trajectory, object_size: f32) -> Result<()> {
        self.level(&trajectory.level, object_size)?;
        let mut trail: Vec<[f32; 2]> = Vec::with_capacity(trajectory.steps.len());
        for (i, step) in trajectory.steps.iter().enumerate() {
            self.rec.set_time_sequence("episode_step", i as i64);
            let at = [step.x, step.y];
            trail.push(at);
            let (sin, cos) = step.angle_deg.to_radians().sin_cos();
            self.rec.log(
                "world/drone",
                &rerun::Points2D::new([at])
                    .with_radii([object_size / 2.0])
                    .with_colors([rgb(DRONE)]),
            )?;
            self.rec.log(
                "world/drone/heading",
                &rerun::Arrows2D::from_vectors([[cos * object_size, -sin * object_size]])
                    .with_origins([at])
                    .with_colors([rgb(DRONE)]),
            )?;
            // Each row holds the whole path so far, so scrubbing to any step shows it.
            self.rec.log(
                "world/drone/trail",
                &rerun::LineStrips2D::new([trail.clone()]).with_colors([rgb(DRONE)]),
            )?;
            self.rec.log(
                "world/drone/lidar",
                &rerun::LineStrips2D::new(step.lidar_hits.iter().map(|hit| vec![at, *hit]))
                    .with_colors([rgb(RAY)]),
            )?;
        }
        self.rec.disable_timeline("episode_step");
        self.maybe_flush();
        Ok(())
    }

    /// A PNG file as an image under `eval/<name>`.
    pub fn image(&self, name: &str, png: &Path) -> Result<()> {
        let image = rerun::EncodedImage::from_file(png)
            .with_context(|| format!("cannot read {}", png.display()))?;
        self.rec.log(format!("eval/{name}"), &image)?;
        Ok(())
    }

    /// A scalar at the current time (evaluation summaries).
    pub fn scalar(&self, path: &str, value: f64) -> Result<()> {
        self.rec.log(path, &rerun::Scalars::single(value))?;
        Ok(())
    }

    /// Sets a sequence timeline for what is logged next.
    pub fn set_time(&self, timeline: &'static str, value: u64) {
        self.rec.set_time_sequence(timeline, value as i64);
    }

    fn maybe_flush(&mut self) {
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
            .map_err(|e| anyhow!("cannot finish the rerun recording: {e}"))
    }
}

/// `root` or `root/<run>`.
fn under(root: &str, run: Option<&str>) -> String {
    run.map_or(root.to_owned(), |r| format!("{root}/{r}"))
}

fn rgb(c: [u8; 3]) -> rerun::Color {
    rerun::Color::from_rgb(c[0], c[1], c[2])
}

/// Creates (or truncates) `path` now, so an unwritable destination fails before the run.
fn check_writable(path: &Path) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("cannot create {} for the rerun recording", dir.display()))?;
    }
    std::fs::File::create(path)
        .map(drop)
        .with_context(|| format!("cannot write the rerun recording {}", path.display()))
}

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
        policy: &MlpPolicy,
        level: Option<&Level>,
    ) -> Result<()> {
        self.next_at = (episodes / self.every + 1) * self.every;
        let seed = derive_seed(self.run.seed, 0x7E1E_0000 + self.recorded);
        self.recorded += 1;
        let (sim, level) = match level {
            Some(level) => (self.run.sim.clone(), level.clone()),
            None => episode_level(&self.run, seed)?,
        };
        let mut policy = policy.with_seed(seed);
        let trajectory = crate::eval::runner::record_episode(
            &sim,
            &level,
            &mut policy,
            ActionMode::Sample,
            format!("training episode {episodes}"),
        )?;
        telemetry.episode(&trajectory, sim.object_size)
    }
}

/// A level like the ones the run trains on.
fn episode_level(run: &RunConfig, seed: u64) -> Result<(SimConfig, Level)> {
    let sim = match &run.env {
        EnvSpec::Level(level) => return Ok((run.sim.clone(), level.clone())),
        EnvSpec::Single => run.sim.clone(),
        EnvSpec::Grid => {
            let cells: Vec<EnvPreset> = EnvPreset::grid().collect();
            let cell = cells[(seed % cells.len() as u64) as usize];
            SimConfig {
                width: cell.width(),
                height: cell.height(),
                obstacles: cell.obstacle_count(run.sim.object_size),
                ..run.sim.clone()
            }
        }
    };
    let env = crate::sim::Env::new(sim.clone(), seed)?;
    Ok((sim, env.level().clone()))
}

/// A training run's recording: every metrics row, and an episode now and then. A logging
/// failure (a viewer that went away, a full disk) is reported once and ends the recording,
/// never the run.
pub struct TrainLog {
    telemetry: Option<Telemetry>,
    episodes: EpisodeRecorder,
}

impl TrainLog {
    pub fn new(telemetry: Telemetry, run: &RunConfig, every: u64, episodes_done: u64) -> Self {
        let json = serde_json::to_string_pretty(run).unwrap_or_default();
        let mut log = TrainLog {
            telemetry: Some(telemetry),
            episodes: EpisodeRecorder::new(run, every, episodes_done),
        };
        log.attempt(|t, _| t.config(&json));
        log
    }

    fn attempt(&mut self, f: impl FnOnce(&mut Telemetry, &mut EpisodeRecorder) -> Result<()>) {
        if let Some(t) = &mut self.telemetry
            && let Err(e) = f(t, &mut self.episodes)
        {
            eprintln!("warning: rerun logging stopped: {e:#}");
            self.telemetry = None;
        }
    }

    pub fn row(&mut self, row: &MetricsRow) {
        self.attempt(|t, _| t.train_row(None, row));
    }

    pub fn wants_policy(&self, row: &MetricsRow) -> bool {
        self.telemetry.is_some() && self.episodes.due(row.episodes)
    }

    pub fn policy(&mut self, row: &MetricsRow, policy: &MlpPolicy) {
        self.attempt(|t, e| e.record(t, row.episodes, policy, None));
    }

    /// Flushes the recording to its sink.
    pub fn finish(&mut self) {
        self.attempt(|t, _| t.finish());
    }
}

/// An observer that also records to a [`TrainLog`].
pub struct Logged<'a, O> {
    pub inner: O,
    pub log: Option<&'a mut TrainLog>,
}

impl<O: crate::agent::Observer> crate::agent::Observer for Logged<'_, O> {
    fn on_update(&mut self, row: &MetricsRow) -> crate::agent::Control {
        if let Some(log) = &mut self.log {
            log.row(row);
        }
        self.inner.on_update(row)
    }

    fn wants_policy(&mut self, row: &MetricsRow) -> bool {
        let logged = self.log.as_ref().is_some_and(|l| l.wants_policy(row));
        self.inner.wants_policy(row) || logged
    }

    fn on_policy(&mut self, row: &MetricsRow, policy: MlpPolicy) -> Result<()> {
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

/// A curriculum run's recording: every iteration's row and level, and every K protagonist
/// episodes one episode of the protagonist on the level just proposed.
pub struct UedLog {
    log: TrainLog,
}

impl UedLog {
    pub fn new(
        telemetry: Telemetry,
        config: &crate::ued::UedConfig,
        protagonist: &crate::agent::Trainer,
        every: u64,
    ) -> Self {
        let json = serde_json::to_string_pretty(config).unwrap_or_default();
        let mut log = TrainLog {
            telemetry: Some(telemetry),
            episodes: EpisodeRecorder::new(protagonist.run_config(), every, protagonist.episodes()),
        };
        log.attempt(|t, _| t.config(&json));
        UedLog { log }
    }

    pub fn iteration(
        &mut self,
        row: &UedRow,
        step: &crate::ued::Step,
        protagonist: &crate::agent::Trainer,
    ) {
        let level = step.levels().first();
        let object_size = protagonist.run_config().sim.object_size;
        self.log
            .attempt(|t, _| t.ued_row(None, row, level.map(|l| (l, object_size))));
        if self.log.telemetry.is_some()
            && self.log.episodes.due(protagonist.episodes())
            && let Some(level) = level
        {
            match protagonist.policy() {
                Ok(policy) => self
                    .log
                    .attempt(|t, e| e.record(t, protagonist.episodes(), &policy, Some(level))),
                Err(e) => eprintln!("warning: no policy to record: {e:#}"),
            }
        }
    }

    pub fn finish(&mut self) {
        self.log.finish();
    }
}

impl Telemetry {
    /// A finished experiment's figures under `eval/<figure>` and its report.
    pub fn experiment(&mut self, out: &Path) -> Result<()> {
        let mut figures: Vec<PathBuf> = std::fs::read_dir(out)
            .with_context(|| format!("cannot read {}", out.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "png"))
            .collect();
        figures.sort();
        for png in figures {
            let stem = png
                .file_stem()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned();
            self.image(&stem, &png)?;
        }
        let report = out.join("report.md");
        if let Ok(text) = std::fs::read_to_string(&report) {
            self.rec
                .log_static("report", &rerun::TextDocument::from_markdown(text))?;
        }
        self.finish()
    }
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

    #[test]
    fn recorded_episodes_come_every_k_training_episodes() {
        let run = RunConfig::new(
            0,
            EnvSpec::Single,
            SimConfig::default(),
            crate::agent::TrainConfig::defaults(crate::agent::Algorithm::Ppo),
        );
        let recorder = EpisodeRecorder::new(&run, 100, 250);
        assert!(!recorder.due(299));
        assert!(recorder.due(300));
        let fresh = EpisodeRecorder::new(&run, 100, 0);
        assert!(!fresh.due(99) && fresh.due(100));
    }
}
