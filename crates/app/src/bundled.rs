//! The policy shipped inside the binary, so the window has one to fly whatever folder it
//! is opened from (or wherever `cargo install` put it).

use std::path::{Path, PathBuf};

use crate::error::Result;

use quadseek_learn::agent::checkpoint::{CONFIG_FILE, POLICY_FILE};
use quadseek_sim::FileError;

/// Where the bundled policy lives in a checkout, relative to the repository root.
pub const BUNDLED_POLICY: &str = "assets/policies/ppo_grid";

const FILES: [(&str, &[u8]); 2] = [
    (
        CONFIG_FILE,
        include_bytes!("../../../assets/policies/ppo_grid/config.json"),
    ),
    (
        POLICY_FILE,
        include_bytes!("../../../assets/policies/ppo_grid/policy.safetensors"),
    ),
];

/// A run folder holding the bundled policy: the checkout's own when the working directory
/// is one, else the copy in the binary, written (once per version) under the system's
/// temporary folder.
pub fn bundled_policy_dir() -> Result<PathBuf> {
    let local = Path::new(BUNDLED_POLICY);
    if local.join(POLICY_FILE).is_file() {
        return Ok(local.to_path_buf());
    }
    let dir = std::env::temp_dir()
        .join(format!("quadseek-{}", env!("CARGO_PKG_VERSION")))
        .join("ppo_grid");
    std::fs::create_dir_all(&dir).map_err(FileError::of("create", &dir))?;
    for (name, bytes) in FILES {
        let path = dir.join(name);
        if std::fs::read(&path).ok().as_deref() != Some(bytes) {
            quadseek_learn::fsutil::write_file(&path, bytes)?;
        }
    }
    Ok(dir)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_copy_is_the_checkouts_policy() {
        let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).join(BUNDLED_POLICY);
        for (name, bytes) in FILES {
            assert_eq!(std::fs::read(root.join(name)).unwrap(), bytes, "{name}");
        }
    }
}
