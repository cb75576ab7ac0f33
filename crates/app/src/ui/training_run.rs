//! The Training tab's run: starting it, and taking in what it reports each frame (rows for
//! the curves, the curriculum's latest level, fresh copies of the policy to fly here).

use std::path::PathBuf;

use super::SandboxApp;
use crate::runner::{Job, Progress};
use quadseek_learn::agent::{NetworkPolicy, RunConfig};
use quadseek_sim::error::describe;

impl SandboxApp {
    /// Starts the run the training form describes, or says in the status why it cannot.
    pub fn start_job(&mut self) {
        match self
            .training
            .form
            .job_spec(&self.sandbox.draft, &self.sandbox.explicit)
            .and_then(Job::spawn)
        {
            Ok(job) => {
                let t = &mut self.training;
                t.metrics.clear();
                t.ued_rows.clear();
                t.live_level = None;
                t.curriculum = None;
                t.status = format!("running into {}", job.spec.dir.display());
                t.job = Some(job);
            }
            Err(e) => self.training.status = describe(&e),
        }
    }

    /// Takes in what the run reported since the last frame.
    pub(super) fn poll_job(&mut self) {
        let Some(job) = &self.training.job else {
            return;
        };
        // Read before polling: a worker that had ended has sent all it ever will.
        let ended = job.is_finished();
        let messages = job.poll();
        let dir = job.spec.dir.clone();
        let mut finished = false;
        for message in messages {
            match message {
                Progress::Train(row) => self.training.metrics.push(row),
                Progress::Ued(row, level) => {
                    self.training.ued_rows.push(*row);
                    self.training.live_level = Some(*level);
                }
                Progress::Curriculum(view) => self.training.curriculum = Some(*view),
                Progress::Policy(policy, run) => {
                    if self.training.watch_live {
                        self.fly_live(*policy, *run, dir.clone());
                    }
                }
                Progress::Finished { env_steps } => {
                    self.training.status = format!(
                        "finished: {env_steps} env steps; files in {}",
                        dir.display()
                    );
                    finished = true;
                }
                Progress::Failed(e) => {
                    self.training.status = format!("failed: {e}");
                    finished = true;
                }
            }
        }
        // A worker that ended without a last word panicked; say so rather than wait.
        let vanished = ended && !finished;
        if vanished {
            self.training.status = "the run stopped unexpectedly (see the terminal)".to_owned();
        }
        if finished || vanished {
            self.training.job = None;
        }
    }

    /// Flies a fresh copy of the run's policy, in the curriculum's latest level if there is one.
    fn fly_live(&mut self, policy: NetworkPolicy, run: RunConfig, dir: PathBuf) {
        if let Some(level) = self.training.live_level.clone()
            && let Err(e) = self.sandbox.load_level(level)
        {
            self.complain(describe(&e));
        }
        self.sandbox.install_policy(policy, run, dir);
        self.playback.playing = true;
    }
}
