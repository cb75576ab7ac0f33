//! Every input the fuzzers keep (`fuzz/corpus/TARGET/`) and every crash they found
//! (`fuzz/regressions/TARGET/`), replayed through the fuzz targets' own harness: each must
//! return without a panic.

#[path = "../fuzz/harness.rs"]
mod harness;

use std::path::Path;

fn replay(target: &str, run: fn(&[u8])) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    let mut inputs = 0;
    for folder in ["corpus", "regressions"] {
        let Ok(entries) = std::fs::read_dir(root.join(folder).join(target)) else {
            continue;
        };
        for entry in entries {
            let path = entry.unwrap().path();
            let bytes = std::fs::read(&path).unwrap();
            let outcome = std::panic::catch_unwind(|| run(&bytes));
            assert!(outcome.is_ok(), "{} panicked", path.display());
            inputs += 1;
        }
    }
    assert!(inputs > 0, "no inputs kept for {target}");
}

#[test]
fn level_inputs() {
    replay("level", harness::level);
}

#[test]
fn sim_config_inputs() {
    replay("sim_config", harness::sim_config);
}

#[test]
fn run_files_inputs() {
    replay("run_files", harness::run_files);
}

#[test]
fn conditions_inputs() {
    replay("conditions", harness::conditions);
}

#[test]
fn trajectory_inputs() {
    replay("trajectory", harness::trajectory);
}
