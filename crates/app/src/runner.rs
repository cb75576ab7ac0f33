//! Training and UED runs on a background thread, so the UI never waits on them.
//!
//! The worker owns the [`Trainer`] or [`UedRun`] and talks to the UI through a channel of
//! [`Progress`] messages; the UI controls it through two atomic flags (pause, stop) read
//! between updates, and sends levels to a curriculum's buffer through a second channel
//! ([`Job::submit`]). Runs are split into short chunks so the worker can hand the UI a fresh
//! copy of the policy (the live policy flying in the sandbox) between them; every chunk ends
//! with the run's usual checkpoint, so a run started here writes the same files as the CLI
//! and can be resumed by it.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::error::Result;

use quadseek_learn::agent::{Budget, Control, MetricsRow, NetworkPolicy, RunConfig, Trainer};
use quadseek_learn::ued::{BufferView, Submission, UedConfig, UedRow, UedRun};
use quadseek_sim::Level;
use quadseek_sim::error::describe;
use quadseek_telemetry::{Destination, Logged, Telemetry, TrainLog, UedLog};

/// Env steps between two copies of the live policy.
const POLICY_EVERY_STEPS: u64 = 100_000;

/// What to run.
#[derive(Clone, Debug)]
pub struct JobSpec {
    pub kind: JobKind,
    pub budget: Budget,
    pub dir: PathBuf,
    /// Also record the run for the rerun viewer.
    pub rerun: Option<Destination>,
}

#[derive(Clone, Debug)]
pub enum JobKind {
    Train(Box<RunConfig>),
    Ued(Box<UedConfig>),
}

/// Training episodes between two recorded episodes (as `--rerun-episode-every`).
const RERUN_EPISODE_EVERY: u64 = 5000;
/// Levels of the buffer listed in the curriculum view.
const BUFFER_VIEW_TOP: usize = 8;

/// A message from the worker.
#[derive(Debug)]
pub enum Progress {
    Train(MetricsRow),
    /// A UED iteration and the first level it proposed.
    Ued(Box<UedRow>, Box<Level>),
    /// The curriculum's buffer after an iteration (methods that keep levels).
    Curriculum(Box<BufferView>),
    /// The policy as trained so far, with the run it belongs to.
    Policy(Box<NetworkPolicy>, Box<RunConfig>),
    /// The run ended (budget spent or stopped); its files are complete.
    Finished {
        env_steps: u64,
    },
    Failed(String),
}

#[derive(Default)]
struct Flags {
    pause: AtomicBool,
    stop: AtomicBool,
}

/// A run in progress.
pub struct Job {
    pub spec: JobSpec,
    receiver: Receiver<Progress>,
    submissions: Sender<Submission>,
    flags: Arc<Flags>,
    handle: Option<JoinHandle<()>>,
}

impl Job {
    /// Starts the run in `spec.dir`, or, where that holds files, in the first free
    /// `DIR-2`, `DIR-3`, … (the returned job's `spec.dir`): a run started here never lands
    /// on an earlier one. A rerun file inside the folder moves with it.
    pub fn spawn(mut spec: JobSpec) -> Result<Job> {
        let claim = quadseek_learn::run_dir::claim_next_free(&spec.dir)?;
        if let Some(Destination::File(file)) = &mut spec.rerun
            && let Ok(inside) = file.strip_prefix(&spec.dir)
        {
            *file = claim.path().join(inside);
        }
        spec.dir = claim.path().to_path_buf();
        let (sender, receiver) = channel();
        let (submissions, inbox) = channel();
        let flags = Arc::new(Flags::default());
        let worker = Worker {
            sender,
            flags: Arc::clone(&flags),
        };
        let job_spec = spec.clone();
        let handle = std::thread::Builder::new()
            .name("quadseek-run".to_owned())
            .spawn(move || {
                // Held until the run ends, so no other writer can enter its folder.
                let _claim = claim;
                let sender = worker.sender.clone();
                let message = match worker.run(job_spec, inbox) {
                    Ok(env_steps) => Progress::Finished { env_steps },
                    Err(e) => Progress::Failed(describe(&e)),
                };
                let _ = sender.send(message);
            })
            .expect("the OS can start a thread");
        Ok(Job {
            spec,
            receiver,
            submissions,
            flags,
            handle: Some(handle),
        })
    }

    /// Messages since the last call (never blocks).
    pub fn poll(&self) -> Vec<Progress> {
        self.receiver.try_iter().collect()
    }

    /// Waits up to `timeout` for the next message (tests, headless screenshots).
    pub fn next(&self, timeout: Duration) -> Option<Progress> {
        self.receiver.recv_timeout(timeout).ok()
    }

    pub fn set_paused(&self, paused: bool) {
        self.flags.pause.store(paused, Ordering::Relaxed);
    }

    pub fn paused(&self) -> bool {
        self.flags.pause.load(Ordering::Relaxed)
    }

    /// Asks the worker to stop after the current update (it checkpoints first).
    pub fn stop(&self) {
        self.flags.stop.store(true, Ordering::Relaxed);
    }

    pub fn is_finished(&self) -> bool {
        self.handle.as_ref().is_none_or(JoinHandle::is_finished)
    }

    /// Sends `level` to the curriculum's buffer, to be scored at its next iteration; says
    /// why not for a training run, a method without a buffer or a level the run's agents
    /// cannot fly.
    pub fn submit(&self, name: &str, level: &Level) -> Result<(), String> {
        let JobKind::Ued(config) = &self.spec.kind else {
            return Err("this is a training run, which has no curriculum: start a PLR, ACCEL or SFL run in the Training tab".to_owned());
        };
        if let Some(reason) = config.method.no_buffer_reason() {
            return Err(reason.to_owned());
        }
        if name.trim().is_empty() {
            return Err("give the level a name first".to_owned());
        }
        let object_size = config.sim.object_size();
        level.validate(object_size).map_err(|e| {
            format!("the run's agents (object size {object_size}) cannot fly this level: {e}")
        })?;
        if self.is_finished() {
            return Err("the run has ended".to_owned());
        }
        self.submissions
            .send(Submission {
                name: name.trim().to_owned(),
                level: level.clone(),
            })
            .map_err(|_| "the run has ended".to_owned())
    }
}

impl Drop for Job {
    /// Closing the app stops the run cleanly rather than killing it mid-write.
    fn drop(&mut self) {
        self.stop();
        if let Some(handle) = self.handle.take() {
            let _ = handle.join();
        }
    }
}

struct Worker {
    sender: Sender<Progress>,
    flags: Arc<Flags>,
}

impl Worker {
    /// Pauses while asked to; says whether to stop.
    fn control(&self) -> Control {
        while self.flags.pause.load(Ordering::Relaxed) && !self.flags.stop.load(Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(20));
        }
        if self.flags.stop.load(Ordering::Relaxed) {
            Control::Stop
        } else {
            Control::Continue
        }
    }

    fn stopped(&self) -> bool {
        self.flags.stop.load(Ordering::Relaxed)
    }

    fn send(&self, message: Progress) -> Control {
        match self.sender.send(message) {
            Ok(()) => self.control(),
            // The UI is gone.
            Err(_) => Control::Stop,
        }
    }

    /// Runs the job; a UED run takes the levels sent on `inbox`.
    fn run(&self, spec: JobSpec, inbox: Receiver<Submission>) -> Result<u64> {
        let JobSpec {
            kind,
            budget,
            dir,
            rerun,
        } = spec;
        let telemetry = match &rerun {
            Some(destination) => Some(Telemetry::open(
                destination,
                &format!("app run {}", dir.display()),
            )?),
            None => None,
        };
        match kind {
            JobKind::Train(run) => {
                let mut trainer = Trainer::new(*run, &dir)?;
                let mut log = telemetry.map(|telemetry| {
                    TrainLog::new(telemetry, trainer.run_config(), RERUN_EPISODE_EVERY, 0)
                });
                let chunks = Chunks::new(budget);
                while !self.stopped() {
                    let Some(chunk) = chunks.next(trainer.env_steps(), trainer.episodes()) else {
                        break;
                    };
                    let mut observer = Logged {
                        inner: |row: &MetricsRow| self.send(Progress::Train(row.clone())),
                        log: log.as_mut(),
                    };
                    trainer.train(chunk, &mut observer)?;
                    let policy = trainer.policy()?;
                    let run = trainer.run_config().clone();
                    self.send(Progress::Policy(Box::new(policy), Box::new(run)));
                }
                if let Some(log) = &mut log {
                    log.finish();
                }
                let curve = dir.join(quadseek_learn::eval::report::LEARNING_CURVE_FILE);
                quadseek_learn::eval::report::draw_learning_curve(
                    &dir,
                    trainer.run_config(),
                    &curve,
                )?;
                Ok(trainer.env_steps())
            }
            JobKind::Ued(config) => {
                let keeps_levels = config.method.keeps_levels();
                let mut run = UedRun::new(*config, &dir)?;
                if keeps_levels {
                    run.accept_submissions(inbox)?;
                }
                let mut log = telemetry.map(|telemetry| {
                    UedLog::new(
                        telemetry,
                        run.config(),
                        run.protagonist(),
                        RERUN_EPISODE_EVERY,
                    )
                });
                let chunks = Chunks::new(budget);
                while !self.stopped() {
                    let Some(chunk) = chunks.next(run.env_steps(), run.protagonist().episodes())
                    else {
                        break;
                    };
                    let mut observer =
                        |row: &UedRow, step: &quadseek_learn::ued::Step, run: &UedRun| {
                            if let Some(log) = &mut log {
                                log.iteration(row, step, run.protagonist());
                            }
                            if let Some(view) = run.buffer_view(BUFFER_VIEW_TOP)
                                && self.send(Progress::Curriculum(Box::new(view))) == Control::Stop
                            {
                                return Control::Stop;
                            }
                            match step.levels().first().cloned() {
                                Some(level) => {
                                    self.send(Progress::Ued(Box::new(row.clone()), Box::new(level)))
                                }
                                None => self.control(),
                            }
                        };
                    run.run(chunk, &mut observer)?;
                    let protagonist = run.protagonist();
                    self.send(Progress::Policy(
                        Box::new(protagonist.policy()?),
                        Box::new(protagonist.run_config().clone()),
                    ));
                }
                if let Some(log) = &mut log {
                    log.finish();
                }
                Ok(run.env_steps())
            }
        }
    }
}

/// Splits a budget into chunks of [`POLICY_EVERY_STEPS`] env steps.
struct Chunks {
    budget: Budget,
    start: Instant,
}

impl Chunks {
    fn new(budget: Budget) -> Chunks {
        Chunks {
            budget,
            start: Instant::now(),
        }
    }

    /// The next chunk for a run at `env_steps` and `episodes`, or `None` when spent.
    fn next(&self, env_steps: u64, episodes: u64) -> Option<Budget> {
        if self.budget.spent(env_steps, episodes, self.start) {
            return None;
        }
        let steps_cap = self.budget.steps_cap();
        let minutes_left = self
            .budget
            .max_minutes
            .map(|m| m - self.start.elapsed().as_secs_f64() / 60.0);
        let chunk_end = env_steps + POLICY_EVERY_STEPS;
        Some(Budget {
            env_steps: Some(steps_cap.map_or(chunk_end, |s| s.min(chunk_end))),
            episodes: self.budget.episodes,
            max_minutes: minutes_left,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_end_at_the_budget() {
        let chunks = Chunks::new(Budget {
            env_steps: Some(250_000),
            ..Budget::default()
        });
        assert_eq!(chunks.next(0, 0).unwrap().env_steps, Some(100_000));
        assert_eq!(chunks.next(200_000, 9).unwrap().env_steps, Some(250_000));
        assert!(chunks.next(250_000, 10).is_none());
        let episodes = Chunks::new(Budget {
            episodes: Some(50),
            ..Budget::default()
        });
        assert_eq!(episodes.next(10, 0).unwrap().episodes, Some(50));
        assert!(episodes.next(10, 50).is_none());
    }
}
