//! Which run trains next, and the per-run file locks that let several invocations sharing
//! `--out` divide the runs between them.

use std::path::{Path, PathBuf};

use crate::error::Result;

use super::{Arm, UedExperiment, UedProgress};
use crate::run_dir::{self, Sharing};
use quadseek_sim::FileError;

/// One method, agent and seed of the comparison.
pub(super) struct RunSlot {
    pub arm: Arm,
    pub seed: u32,
    /// `METHOD-sSEED` ([`Arm::run_name`]), the run's name in every output folder.
    pub name: String,
    /// `OUT/runs/NAME`, the UED run.
    pub dir: PathBuf,
}

/// Calls `train` for every run of `experiment` ([`UedExperiment::runs`]), in order, each with its run's
/// lock held: first the runs no other invocation is training, then, waiting for each
/// (after [`UedProgress::Waiting`]), the rest.
pub(super) fn each_run(
    experiment: &UedExperiment,
    progress: &mut dyn FnMut(UedProgress<'_>),
    mut train: impl FnMut(&mut dyn FnMut(UedProgress<'_>), &RunSlot) -> Result<()>,
) -> Result<()> {
    let mut pending = experiment.runs();
    for wait in [false, true] {
        let mut busy = Vec::new();
        for (arm, seed) in pending {
            let name = arm.run_name(seed);
            let dir = experiment.out.join("runs").join(&name);
            let Some(_lock) =
                lock_run(&dir, wait, || progress(UedProgress::Waiting { arm, seed }))?
            else {
                busy.push((arm, seed));
                continue;
            };
            let run = RunSlot {
                arm,
                seed,
                name,
                dir,
            };
            train(&mut *progress, &run)?;
        }
        pending = busy;
    }
    Ok(())
}

/// Locks `dir` for this process (released when the process ends, even by a crash), so
/// that no two invocations train one run. If another process holds it, waits for it after
/// calling `waiting`, or returns `None` when not to `wait`.
fn lock_run(dir: &Path, wait: bool, waiting: impl FnOnce()) -> Result<Option<std::fs::File>> {
    std::fs::create_dir_all(dir).map_err(FileError::of("create", dir))?;
    Ok(match run_dir::try_lock(dir, Sharing::Exclusive)? {
        Some(file) => Some(file),
        None if !wait => None,
        None => {
            waiting();
            Some(run_dir::wait_lock(dir)?)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::super::scratch;
    use super::*;

    #[test]
    fn a_locked_run_is_skipped_or_waited_for() {
        let dir = scratch("experiment-lock");
        let held = lock_run(&dir, false, || panic!("nobody holds the lock yet"))
            .unwrap()
            .unwrap();
        let skipped = lock_run(&dir, false, || panic!("not waiting")).unwrap();
        assert!(skipped.is_none(), "another holder: skipped");
        let waited = std::sync::atomic::AtomicBool::new(false);
        std::thread::scope(|s| {
            let second = s.spawn(|| {
                lock_run(&dir, true, || {
                    waited.store(true, std::sync::atomic::Ordering::SeqCst);
                })
            });
            // The second caller only gets the lock once this one lets go of it.
            while !waited.load(std::sync::atomic::Ordering::SeqCst) {
                assert!(!second.is_finished(), "the second caller took a held lock");
                std::thread::yield_now();
            }
            drop(held);
            assert!(second.join().unwrap().unwrap().is_some());
        });
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
