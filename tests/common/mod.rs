//! Helpers shared by the integration tests. Each test binary uses some of them.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use quadseek_learn::agent::{Algorithm, TrainConfig, TrainConfigDraft};

/// A fresh, empty directory for one test, unique to this test binary and process.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "quadseek-{}-{name}-{}",
        env!("CARGO_CRATE_NAME"),
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs the `quadseek` binary with `args` and waits for it.
pub fn quadseek(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_quadseek"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// `quadseek eval` of `policy` on the thesis grid, one level per cell, into `out`, with
/// `extra` flags.
pub fn eval_grid_once(policy: &str, out: &Path, extra: &[&str]) -> Output {
    let out = out.to_str().expect("a UTF-8 path");
    let mut args = vec![
        "eval",
        "--policy",
        policy,
        "--grid",
        "thesis",
        "--levels-per-cell",
        "1",
    ];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["--out", out]);
    quadseek(&args)
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A small PPO agent whose updates take milliseconds.
pub fn small_ppo() -> TrainConfig {
    TrainConfigDraft {
        envs: 8,
        hidden: vec![16],
        rollout_steps: 32,
        minibatches: 2,
        epochs: 2,
        ..TrainConfigDraft::defaults(Algorithm::Ppo)
    }
    .build()
    .unwrap()
}

/// A JSON file the binary wrote.
pub fn read_json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The width and height of a PNG file.
pub fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[1..4], b"PNG", "{} is a PNG", path.display());
    let word = |at: usize| u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap());
    (word(16), word(20))
}

pub mod moving;
