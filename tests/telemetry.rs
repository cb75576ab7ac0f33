//! Recordings decoded with rerun's own decoder: the entity paths, timelines and row counts
//! a run promises, a clear error for an unwritable file, and a readable file after a kill.

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::io::BufReader;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use common::scratch;
use quadseek_learn::agent::{
    Algorithm, Budget, Control, MetricsRow, RunConfig, TrainConfig, TrainConfigDraft, Trainer,
};
use quadseek_learn::ued::{Method, UedConfigDraft, UedRow, UedRun};
use quadseek_sim::{LevelSource, SimConfig};
use quadseek_telemetry::{Destination, Logged, Telemetry, TrainLog, UedLog};
use rerun::log::{Chunk, LogMsg};

/// What a recording holds: rows per entity path and the timelines seen.
#[derive(Debug, Default)]
struct Contents {
    rows: BTreeMap<String, usize>,
    timelines: BTreeSet<String>,
    /// Whether the file ended in the middle of a message.
    truncated: bool,
    /// Messages of the layout sent with the recording.
    blueprint_messages: usize,
}

fn decode(path: &Path) -> Contents {
    let file = std::fs::File::open(path).unwrap();
    let mut contents = Contents::default();
    for message in re_log_encoding::DecoderApp::decode_lazy(BufReader::new(file)) {
        let message = match message {
            Ok(m) => m,
            Err(_) => {
                contents.truncated = true;
                break;
            }
        };
        if message.store_id().kind() == rerun::StoreKind::Blueprint {
            contents.blueprint_messages += 1;
            continue;
        }
        if let LogMsg::ArrowMsg(store, arrow) = message
            && store.is_recording()
        {
            let chunk = Chunk::from_arrow_msg(&arrow).unwrap();
            let entity = chunk.entity_path().to_string();
            *contents
                .rows
                .entry(entity.trim_start_matches('/').to_owned())
                .or_default() += chunk.num_rows();
            contents
                .timelines
                .extend(chunk.timelines().keys().map(|t| t.to_string()));
        }
    }
    contents
}

fn small_train() -> TrainConfig {
    TrainConfigDraft {
        envs: 8,
        rollout_steps: 32,
        ..TrainConfigDraft::defaults(Algorithm::Ppo)
    }
    .build()
    .unwrap()
}

#[test]
fn a_training_recording_holds_metrics_levels_and_episodes() {
    let dir = scratch("train");
    let rrd = dir.join("run.rrd");
    let telemetry = Telemetry::open(&Destination::File(rrd.clone()), "test").unwrap();
    let run = RunConfig::new(
        1,
        LevelSource::Generated,
        SimConfig::default(),
        small_train(),
    )
    .unwrap();
    let mut trainer = Trainer::new(run, &dir.join("run")).unwrap();
    let mut log = TrainLog::new(telemetry, trainer.run_config(), 5, 0);
    let mut observer = Logged {
        inner: |_: &MetricsRow| Control::Continue,
        log: Some(&mut log),
    };
    let budget = Budget {
        env_steps: Some(6 * 256),
        ..Budget::default()
    };
    trainer.train(budget, &mut observer).unwrap();
    log.finish();
    drop(log);

    let c = decode(&rrd);
    assert!(!c.truncated);
    assert!(c.blueprint_messages > 0, "the recording carries its layout");
    for timeline in ["env_step", "update", "episode_step"] {
        assert!(
            c.timelines.contains(timeline),
            "{timeline} in {:?}",
            c.timelines
        );
    }
    // One row per update for every metrics.csv column.
    let row = quadseek_learn::agent::MetricsRow::default();
    for (column, _) in quadseek_learn::csvlog::columns(&row).unwrap() {
        assert_eq!(
            c.rows.get(&format!("metrics/{column}")),
            Some(&6),
            "metrics/{column}"
        );
    }
    for entity in [
        "config",
        "world/bounds",
        "world/obstacles",
        "world/target",
        "world/drone",
        "world/drone/heading",
        "world/drone/trail",
        "world/drone/lidar",
    ] {
        assert!(
            c.rows.contains_key(entity),
            "{entity} in {:?}",
            c.rows.keys()
        );
    }
    // Each recorded episode logs the drone once per step, its start included.
    assert_eq!(c.rows["world/drone"], c.rows["world/drone/trail"]);
    assert!(c.rows["world/drone"] > c.rows["world/obstacles"]);
}

#[test]
fn a_curriculum_recording_holds_its_iterations() {
    let dir = scratch("ued");
    let rrd = dir.join("ued.rrd");
    let telemetry = Telemetry::open(&Destination::File(rrd.clone()), "test").unwrap();
    let mut config = UedConfigDraft::new(Method::Dr, 2);
    config.train = TrainConfigDraft {
        hidden: vec![16],
        minibatches: 2,
        epochs: 2,
        ..small_train().into_draft()
    }
    .build()
    .unwrap();
    config.cycle_steps = 64;
    let mut run = UedRun::new(config.build().unwrap(), &dir.join("run")).unwrap();
    let mut log = UedLog::new(telemetry, run.config(), run.protagonist(), 1);
    let mut observer = |row: &UedRow, step: &quadseek_learn::ued::Step, run: &UedRun| {
        log.iteration(row, step, run.protagonist());
        if row.iteration >= 4 {
            Control::Stop
        } else {
            Control::Continue
        }
    };
    let budget = Budget {
        env_steps: Some(u64::MAX),
        ..Budget::default()
    };
    run.run(budget, &mut observer).unwrap();
    log.finish();
    drop(log);

    let c = decode(&rrd);
    assert!(c.timelines.contains("iteration"), "{:?}", c.timelines);
    for param in ["width", "height", "obstacles", "density"] {
        assert_eq!(
            c.rows.get(&format!("curriculum/{param}")),
            Some(&4),
            "{param}"
        );
    }
    assert_eq!(c.rows.get("metrics/regret"), Some(&4));
    assert!(c.rows["world/obstacles"] >= 4, "each iteration's level");
    assert!(
        c.rows.contains_key("world/drone/trail"),
        "episodes of the protagonist"
    );
}

fn quadseek(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_quadseek"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn an_unwritable_recording_fails_before_the_run() {
    let dir = scratch("unwritable");
    let out = dir.join("run");
    let blocker = dir.join("file");
    std::fs::write(&blocker, "not a folder").unwrap();
    let rrd = blocker.join("run.rrd");
    let o = quadseek(&[
        "train",
        "--env-steps",
        "1000",
        "--rerun",
        rrd.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("rerun recording"), "{err}");
    assert!(err.contains(blocker.to_str().unwrap()), "{err}");
    // The folder was claimed, then the recording failed: nothing of a run was written.
    let written: Vec<_> = std::fs::read_dir(&out)
        .map(|entries| entries.map(|e| e.unwrap().file_name()).collect())
        .unwrap_or_default();
    assert!(
        written
            .iter()
            .all(|name| name == quadseek_learn::run_dir::LOCK_FILE),
        "the run never started: {written:?}"
    );
}

#[test]
fn a_killed_run_leaves_a_readable_recording() {
    let dir = scratch("killed");
    let rrd = dir.join("run.rrd");
    let out = dir.join("run");
    let mut child = Command::new(env!("CARGO_BIN_EXE_quadseek"))
        .args([
            "train",
            "--env-steps",
            "1000000000",
            "--envs",
            "8",
            "--rerun",
            rrd.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Kill it once an update has reached the file (the log is flushed every 2 s).
    let started = Instant::now();
    while !rrd.exists() || !decode(&rrd).rows.contains_key("metrics/update") {
        assert!(
            started.elapsed() < Duration::from_secs(300),
            "no update recorded in 5 minutes"
        );
        assert!(child.try_wait().unwrap().is_none(), "the run ended early");
        std::thread::sleep(Duration::from_millis(200));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let c = decode(&rrd);
    let updates = c.rows.get("metrics/update").copied().unwrap_or(0);
    assert!(updates > 0, "rows recorded before the kill: {:?}", c.rows);
}
