//! File helpers shared by every layer.

use std::path::Path;

use crate::error::{Context, Result};
use quadseek_sim::FileError;
use serde::Serialize;
use serde::de::DeserializeOwned;

pub use quadseek_sim::atomic_write::write_atomic;

/// [`write_atomic`], its error naming the file.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    Ok(write_atomic(path, bytes).map_err(FileError::of("write", path))?)
}

/// Writes `value` as pretty JSON (with a final newline), atomically.
pub fn write_json(path: &Path, value: &impl Serialize) -> Result<()> {
    let text = serde_json::to_string_pretty(value)?;
    write_file(path, format!("{text}\n").as_bytes())
}

/// Reads a JSON file; the error names the file and, for malformed JSON, what is wrong.
pub fn read_json<T: DeserializeOwned>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(FileError::of("read", path))?;
    serde_json::from_str(&text).with_context(|| format!("{} is malformed", path.display()))
}

/// Copies the files `names` of directory `from` into `to` (created if needed), each
/// atomically, so an interrupted copy never leaves half a file behind.
pub fn copy_files(from: &Path, to: &Path, names: &[&str]) -> Result<()> {
    std::fs::create_dir_all(to).map_err(FileError::of("create", to))?;
    for name in names {
        let source = from.join(name);
        let bytes = std::fs::read(&source).map_err(FileError::of("read", &source))?;
        write_file(&to.join(name), &bytes)?;
    }
    Ok(())
}
