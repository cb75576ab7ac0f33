//! Run folders: claimed by one writer at a time, never overwritten unless asked.
//!
//! A command that writes a folder (a training run, a curriculum, an evaluation, an
//! experiment) claims it first. The claim is an OS file lock on [`LOCK_FILE`] inside the
//! folder, held until the claim is dropped or the process ends (a crash or SIGKILL
//! included), with the holder's pid written in the file so that a second writer is told
//! who has it. A folder that already holds files is refused unless the caller continues
//! what is there ([`Existing::Continue`]) or replaces it ([`Existing::Replace`]: the old
//! contents are moved aside and deleted only when the new run [`RunDir::commit`]s).

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use quadseek_sim::FileError;

/// The lock file inside a claimed folder. It is left behind when the claim ends (removing
/// it would let a waiting process and a new one lock two different files).
pub const LOCK_FILE: &str = ".quadseek.lock";

/// What to do with a folder that already holds files.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Existing {
    /// Refuse it: the run must start in a missing or empty folder.
    Refuse,
    /// Continue what it holds (the caller resumes the run there).
    Continue,
    /// Move its contents aside now and delete them when the new run commits.
    Replace,
}

/// Whether other processes may hold the folder at the same time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sharing {
    /// One writer (a training run, an evaluation).
    Exclusive,
    /// Cooperating writers that divide the work inside (`experiment ued` invocations, each
    /// locking its own runs); replacing the folder still needs it to be free.
    Shared,
}

#[derive(Debug, thiserror::Error)]
pub enum ClaimError {
    #[error("{} already holds files ({entry}, …)", path.display())]
    NotEmpty { path: PathBuf, entry: String },
    #[error("{} does not exist, so there is no run there to continue", path.display())]
    NothingToContinue { path: PathBuf },
    #[error(
        "{} is in use by another quadseek process{}; wait for it to finish or choose another folder",
        path.display(),
        match holder { Some(pid) => format!(" (pid {pid})"), None => String::new() }
    )]
    Locked { path: PathBuf, holder: Option<u32> },
    #[error(transparent)]
    File(#[from] FileError),
}

fn io(action: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> ClaimError {
    let wrap = FileError::of(action, path);
    move |source| ClaimError::File(wrap(source))
}

/// A claimed folder; the claim ends when it is dropped.
#[derive(Debug)]
pub struct RunDir {
    path: PathBuf,
    _lock: File,
    replaced: Option<PathBuf>,
}

impl RunDir {
    /// Claims `path` for this process: created if missing, but for [`Existing::Continue`],
    /// which needs something to continue.
    pub fn claim(path: &Path, existing: Existing, sharing: Sharing) -> Result<RunDir, ClaimError> {
        if existing == Existing::Continue {
            if !path.is_dir() {
                return Err(ClaimError::NothingToContinue {
                    path: path.to_path_buf(),
                });
            }
        } else {
            std::fs::create_dir_all(path).map_err(io("create", path))?;
        }
        let mut replaced = None;
        let lock = if existing == Existing::Replace && first_entry(path)?.is_some() {
            // Taken exclusively even by a shared claim: nobody may be writing in there.
            let old = lock(path, Sharing::Exclusive)?;
            let aside = aside_path(path);
            std::fs::rename(path, &aside).map_err(io("move aside", path))?;
            drop(old);
            std::fs::create_dir(path).map_err(io("create", path))?;
            replaced = Some(aside);
            lock(path, sharing)?
        } else {
            let lock = lock(path, sharing)?;
            // Checked under the lock: a writer that just finished is seen.
            if existing == Existing::Refuse
                && let Some(entry) = first_entry(path)?
            {
                return Err(ClaimError::NotEmpty {
                    path: path.to_path_buf(),
                    entry,
                });
            }
            lock
        };
        Ok(RunDir {
            path: path.to_path_buf(),
            _lock: lock,
            replaced,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Where the replaced contents wait until [`RunDir::commit`], if any were replaced.
    pub fn replaced(&self) -> Option<&Path> {
        self.replaced.as_deref()
    }

    /// The new run is complete: deletes what it replaced.
    pub fn commit(&mut self) -> Result<(), ClaimError> {
        if let Some(aside) = self.replaced.take() {
            std::fs::remove_dir_all(&aside).map_err(io("delete", &aside))?;
        }
        Ok(())
    }
}

/// A lock on `dir`'s [`LOCK_FILE`], with this process's pid written in it once held.
fn lock(dir: &Path, sharing: Sharing) -> Result<File, ClaimError> {
    match try_lock(dir, sharing)? {
        Some(file) => Ok(file),
        None => Err(ClaimError::Locked {
            path: dir.to_path_buf(),
            holder: holder(dir),
        }),
    }
}

/// [`lock`], or `None` when another process holds it.
pub fn try_lock(dir: &Path, sharing: Sharing) -> Result<Option<File>, ClaimError> {
    let path = dir.join(LOCK_FILE);
    let mut file = open_lock(&path)?;
    let result = match sharing {
        Sharing::Exclusive => file.try_lock(),
        Sharing::Shared => file.try_lock_shared(),
    };
    match result {
        Ok(()) => {
            // Best effort: the pid only makes the message of a second writer clearer (of
            // shared holders, it names the last one).
            let _ = file
                .set_len(0)
                .and_then(|()| write!(file, "{}", std::process::id()));
            Ok(Some(file))
        }
        Err(TryLockError::WouldBlock) => Ok(None),
        Err(TryLockError::Error(e)) => Err(io("lock", &path)(e)),
    }
}

/// Waits for an exclusive lock on `dir` (another process's run ends, or it crashes).
pub fn wait_lock(dir: &Path) -> Result<File, ClaimError> {
    let path = dir.join(LOCK_FILE);
    let file = open_lock(&path)?;
    file.lock().map_err(io("lock", &path))?;
    Ok(file)
}

fn open_lock(path: &Path) -> Result<File, ClaimError> {
    OpenOptions::new()
        .create(true)
        .truncate(false)
        .read(true)
        .write(true)
        .open(path)
        .map_err(io("open", path))
}

/// The pid the holder of `dir`'s lock wrote, if it is readable.
fn holder(dir: &Path) -> Option<u32> {
    let mut text = String::new();
    File::open(dir.join(LOCK_FILE))
        .ok()?
        .read_to_string(&mut text)
        .ok()?;
    text.trim().parse().ok()
}

/// The name of one entry of `dir` other than the lock file, if it has one.
fn first_entry(dir: &Path) -> Result<Option<String>, ClaimError> {
    for entry in std::fs::read_dir(dir).map_err(io("read", dir))? {
        let name = entry.map_err(io("read", dir))?.file_name();
        if name != LOCK_FILE {
            return Ok(Some(name.to_string_lossy().into_owned()));
        }
    }
    Ok(None)
}

/// A sibling of `dir` no other folder has, for its replaced contents.
fn aside_path(dir: &Path) -> PathBuf {
    let name = dir
        .file_name()
        .map_or("run".into(), |n| n.to_string_lossy().into_owned());
    let mut n = 0u32;
    loop {
        let candidate = dir.with_file_name(format!("{name}.replaced-{}-{n}", std::process::id()));
        if !candidate.exists() {
            return candidate;
        }
        n += 1;
    }
}

/// `base`, or the first of `base-2`, `base-3`, … that is missing or empty, claimed
/// exclusively: a new run that never lands on an old one (the app's runs).
pub fn claim_next_free(base: &Path) -> Result<RunDir, ClaimError> {
    let name = base
        .file_name()
        .map_or("run".into(), |n| n.to_string_lossy().into_owned());
    let mut last = None;
    for n in 1..=1000u32 {
        let path = if n == 1 {
            base.to_path_buf()
        } else {
            base.with_file_name(format!("{name}-{n}"))
        };
        match RunDir::claim(&path, Existing::Refuse, Sharing::Exclusive) {
            Ok(dir) => return Ok(dir),
            Err(e @ (ClaimError::NotEmpty { .. } | ClaimError::Locked { .. })) => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.expect("1000 tries were made"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("quadseek-run-dir-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn a_folder_with_files_is_refused_and_left_alone() {
        let dir = scratch("refuse");
        drop(RunDir::claim(&dir, Existing::Refuse, Sharing::Exclusive).unwrap());
        // Only the lock file: still empty.
        drop(RunDir::claim(&dir, Existing::Refuse, Sharing::Exclusive).unwrap());
        std::fs::write(dir.join("config.json"), "{}").unwrap();
        let err = RunDir::claim(&dir, Existing::Refuse, Sharing::Exclusive).unwrap_err();
        assert!(matches!(&err, ClaimError::NotEmpty { entry, .. } if entry == "config.json"));
        assert_eq!(
            std::fs::read_to_string(dir.join("config.json")).unwrap(),
            "{}"
        );
        drop(RunDir::claim(&dir, Existing::Continue, Sharing::Exclusive).unwrap());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_second_writer_is_told_the_holders_pid() {
        let dir = scratch("locked");
        let held = RunDir::claim(&dir, Existing::Refuse, Sharing::Exclusive).unwrap();
        for existing in [Existing::Refuse, Existing::Continue, Existing::Replace] {
            let err = RunDir::claim(&dir, existing, Sharing::Exclusive).unwrap_err();
            assert!(
                matches!(err, ClaimError::Locked { holder: Some(pid), .. } if pid == std::process::id()),
                "{existing:?}: {err}"
            );
        }
        // A shared holder keeps out an exclusive one, not another shared one.
        drop(held);
        let shared = RunDir::claim(&dir, Existing::Continue, Sharing::Shared).unwrap();
        let _second = RunDir::claim(&dir, Existing::Continue, Sharing::Shared).unwrap();
        assert!(RunDir::claim(&dir, Existing::Continue, Sharing::Exclusive).is_err());
        drop(shared);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn replaced_contents_are_kept_until_the_new_run_commits() {
        let dir = scratch("replace");
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        std::fs::write(dir.join("sub/metrics.csv"), "old").unwrap();
        let mut claim = RunDir::claim(&dir, Existing::Replace, Sharing::Exclusive).unwrap();
        let aside = claim.replaced().unwrap().to_path_buf();
        assert_eq!(
            std::fs::read_to_string(aside.join("sub/metrics.csv")).unwrap(),
            "old"
        );
        assert!(!dir.join("sub").exists(), "the new run starts empty");
        claim.commit().unwrap();
        assert!(!aside.exists());
        drop(claim);
        // Replacing an empty folder moves nothing.
        let claim = RunDir::claim(&dir, Existing::Replace, Sharing::Exclusive).unwrap();
        assert!(claim.replaced().is_none());
        drop(claim);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_next_free_folder_skips_used_ones() {
        let base = scratch("next");
        std::fs::create_dir_all(&base).unwrap();
        std::fs::write(base.join("config.json"), "{}").unwrap();
        let first = claim_next_free(&base).unwrap();
        let second = claim_next_free(&base).unwrap();
        let name = base.file_name().unwrap().to_string_lossy().into_owned();
        assert_eq!(first.path(), base.with_file_name(format!("{name}-2")));
        assert_eq!(second.path(), base.with_file_name(format!("{name}-3")));
        for dir in [&base, first.path(), second.path()] {
            std::fs::remove_dir_all(dir).unwrap();
        }
    }
}
