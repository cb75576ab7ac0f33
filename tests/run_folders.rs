//! Run folders as a user meets them: nothing overwritten unless asked, one writer at a
//! time, and Ctrl-C leaving a checkpoint to resume from.

mod common;

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::{quadseek, scratch, stderr, stdout};

/// Starts `quadseek args` in the background, its output captured.
fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_quadseek"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts")
}

/// Waits until `file` has at least `lines` lines (a run's metrics rows).
fn wait_for_lines(child: &mut Child, file: &Path, lines: usize) {
    let start = Instant::now();
    loop {
        let seen = std::fs::read_to_string(file).map_or(0, |t| t.lines().count());
        if seen >= lines {
            return;
        }
        if let Some(status) = child.try_wait().unwrap() {
            panic!(
                "the run ended ({status}) before {} had {lines} lines",
                file.display()
            );
        }
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "{} stays short",
            file.display()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Resumes the training run in `dir` without training more: its checkpoint loads.
fn assert_resumes(dir: &Path) {
    let dir = dir.to_str().unwrap();
    let o = quadseek(&[
        "train",
        "--resume",
        dir,
        "--env-steps",
        "1",
        "--eval-episodes",
        "0",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

fn interrupt(child: &Child) {
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
}

/// `metrics.csv` without its wall-clock columns.
fn rows_without_timing(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let timing: Vec<usize> = ["steps_per_s", "elapsed_s"]
        .iter()
        .map(|c| header.iter().position(|h| h == c).unwrap())
        .collect();
    lines
        .map(|l| {
            l.split(',')
                .enumerate()
                .filter(|(i, _)| !timing.contains(i))
                .map(|(_, v)| v)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

fn replaced_siblings(dir: &Path) -> usize {
    let name = dir.file_name().unwrap().to_string_lossy().into_owned();
    std::fs::read_dir(dir.parent().unwrap())
        .unwrap()
        .filter(|e| {
            let other = e.as_ref().unwrap().file_name();
            other
                .to_string_lossy()
                .starts_with(&format!("{name}.replaced-"))
        })
        .count()
}

const TINY_TRAIN: [&str; 8] = [
    "train",
    "--algo",
    "a2c",
    "--env",
    "1.1",
    "--env-steps",
    "2000",
    "--eval-episodes",
];

#[test]
fn a_folder_with_a_run_is_refused_unless_resumed_or_replaced() {
    let dir = scratch("refuse");
    let run = dir.join("run");
    let run_arg = run.to_str().unwrap();
    let train = |extra: &[&str]| {
        let mut args = TINY_TRAIN.to_vec();
        args.extend_from_slice(&["0", "--out", run_arg]);
        args.extend_from_slice(extra);
        quadseek(&args)
    };
    let o = train(&[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let before = std::fs::read(run.join("metrics.csv")).unwrap();

    // train, ued, eval and both experiments refuse it, and leave it as it was.
    let refusals = [
        train(&["--seed", "1"]),
        quadseek(&["ued", "--method", "dr", "--out", run_arg]),
        quadseek(&["eval", "--policy", run_arg, "--out", run_arg]),
        quadseek(&["experiment", "ued", "--out", run_arg]),
        quadseek(&["experiment", "thesis", "--out", run_arg]),
    ];
    for (i, o) in refusals.iter().enumerate() {
        assert_eq!(o.status.code(), Some(2), "{i}: {}", stderr(o));
        let message = stderr(o);
        assert!(message.contains("already holds files"), "{i}: {message}");
        assert!(message.contains("--force"), "{i}: {message}");
        assert!(message.contains(run_arg), "{i}: {message}");
    }
    assert!(stderr(&refusals[0]).contains(&format!("quadseek train --resume {run_arg}")));
    assert!(stderr(&refusals[3]).contains("--resume"));
    assert_eq!(std::fs::read(run.join("metrics.csv")).unwrap(), before);

    // --force replaces it, and the old run is gone once the new one finished.
    let o = train(&["--seed", "7", "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("kept in"), "{}", stderr(&o));
    let config = std::fs::read_to_string(run.join("config.json")).unwrap();
    assert!(config.contains("\"seed\": 7"), "{config}");
    assert_eq!(replaced_siblings(&run), 0);

    // A resumed run flies its own final evaluation (5 episodes), not the default 200.
    let fresh = dir.join("fresh");
    let mut args = TINY_TRAIN.to_vec();
    args.extend_from_slice(&["5", "--out", fresh.to_str().unwrap()]);
    let o = quadseek(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = quadseek(&[
        "train",
        "--resume",
        fresh.to_str().unwrap(),
        "--env-steps",
        "3000",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("on 5 fresh feasible levels"),
        "{}",
        stdout(&o)
    );

    // --resume of a folder that does not exist creates nothing.
    let missing = dir.join("missing");
    let o = quadseek(&["train", "--resume", missing.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!missing.exists());
}

#[test]
fn a_second_writer_is_told_the_holders_pid() {
    let dir = scratch("locked");
    let run = dir.join("run");
    let run_arg = run.to_str().unwrap();
    let mut holder = spawn(&[
        "train",
        "--algo",
        "a2c",
        "--env",
        "1.1",
        "--env-steps",
        "100000000",
        "--out",
        run_arg,
    ]);
    wait_for_lines(&mut holder, &run.join("metrics.csv"), 2);
    let pid = format!("pid {}", holder.id());
    let experiment = dir.join("experiment");
    let experiment_arg = experiment.to_str().unwrap();
    let mut sharer = spawn(&[
        "experiment",
        "ued",
        "--out",
        experiment_arg,
        "--methods",
        "dr",
        "--seeds",
        "1",
    ]);
    wait_for_lines(&mut sharer, &experiment.join("runs/dr-s0/metrics.csv"), 2);
    let sharer_pid = format!("pid {}", sharer.id());
    let attempts = [
        (quadseek(&["train", "--resume", run_arg]), &pid),
        (quadseek(&["train", "--out", run_arg, "--force"]), &pid),
        (quadseek(&["ued", "--resume", run_arg]), &pid),
        (
            quadseek(&["eval", "--policy", run_arg, "--out", run_arg, "--force"]),
            &pid,
        ),
        (
            quadseek(&["experiment", "thesis", "--out", experiment_arg, "--resume"]),
            &sharer_pid,
        ),
        (
            quadseek(&["experiment", "ued", "--out", experiment_arg, "--force"]),
            &sharer_pid,
        ),
    ];
    holder.kill().unwrap();
    sharer.kill().unwrap();
    holder.wait().unwrap();
    sharer.wait().unwrap();
    for (i, (o, pid)) in attempts.iter().enumerate() {
        assert_eq!(o.status.code(), Some(2), "{i}: {}", stderr(o));
        let message = stderr(o);
        assert!(
            message.contains("in use by another quadseek process"),
            "{i}: {message}"
        );
        assert!(message.contains(pid.as_str()), "{i}: {message}");
    }
    // The holder was killed: its lock went with it, and the run resumes.
    assert_resumes(&run);
}

#[test]
fn ctrl_c_checkpoints_and_the_resumed_run_matches_an_uninterrupted_one() {
    let dir = scratch("sigint");
    let train = |out: &Path| {
        vec![
            "train".to_owned(),
            "--algo".to_owned(),
            "a2c".to_owned(),
            "--env".to_owned(),
            "1.1".to_owned(),
            "--env-steps".to_owned(),
            "150000".to_owned(),
            "--eval-episodes".to_owned(),
            "0".to_owned(),
            "--out".to_owned(),
            out.display().to_string(),
        ]
    };
    let straight = dir.join("straight");
    let args = train(&straight);
    let o = quadseek(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(o.status.success(), "{}", stderr(&o));

    let split = dir.join("split");
    let args = train(&split);
    let mut child = spawn(&args.iter().map(String::as_str).collect::<Vec<_>>());
    wait_for_lines(&mut child, &split.join("metrics.csv"), 4);
    interrupt(&child);
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let resume = format!(
        "continue with `quadseek train --resume {}`",
        split.display()
    );
    assert!(stderr(&o).contains(&resume), "{}", stderr(&o));
    let stopped_at = rows_without_timing(&split).len();
    assert!(stopped_at < rows_without_timing(&straight).len());

    let o = quadseek(&[
        "train",
        "--resume",
        split.to_str().unwrap(),
        "--env-steps",
        "150000",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(rows_without_timing(&split), rows_without_timing(&straight));
    // (The checkpoint differs only in its training seconds.)
    assert!(
        std::fs::read(split.join("policy.safetensors")).unwrap()
            == std::fs::read(straight.join("policy.safetensors")).unwrap(),
        "the policy differs from the uninterrupted run's"
    );
}

#[test]
fn a_second_ctrl_c_exits_at_once() {
    use std::io::{BufRead, BufReader};
    let dir = scratch("sigint-twice");
    let out = dir.join("run");
    // Updates of a large net on many envs: the second Ctrl-C lands inside one.
    let mut child = spawn(&[
        "train",
        "--env",
        "2.2",
        "--envs",
        "128",
        "--rollout-steps",
        "128",
        "--hidden",
        "128,128",
        "--env-steps",
        "100000000",
        "--out",
        out.to_str().unwrap(),
    ]);
    wait_for_lines(&mut child, &out.join("metrics.csv"), 2);
    interrupt(&child);
    // Signals sent together would merge into one: the second waits for the first's word.
    let mut stderr_lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let mut said = Vec::new();
    for line in stderr_lines.by_ref() {
        let line = line.unwrap();
        said.push(line.clone());
        if line.starts_with("stopping after this update") {
            break;
        }
    }
    interrupt(&child);
    said.extend(stderr_lines.map(Result::unwrap));
    let status = child.wait().unwrap();
    let message = said.join("\n");
    assert_eq!(status.code(), Some(130), "{message}");
    assert!(
        message.contains(
            "interrupted; continue from the last checkpoint with `quadseek train --resume"
        ),
        "{message}"
    );
    assert!(!message.contains("after writing a checkpoint"), "{message}");
    // Its last checkpoint is still whole.
    assert_resumes(&out);
}

#[test]
fn ctrl_c_stops_a_curriculum_and_an_experiment_resumably() {
    let dir = scratch("sigint-ued");
    let ued = dir.join("ued");
    let ued_arg = ued.to_str().unwrap();
    let mut child = spawn(&[
        "ued",
        "--method",
        "dr",
        "--env-steps",
        "100000000",
        "--out",
        ued_arg,
    ]);
    wait_for_lines(&mut child, &ued.join("metrics.csv"), 3);
    interrupt(&child);
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(&format!("continue with `quadseek ued --resume {ued_arg}`")),
        "{}",
        stderr(&o)
    );
    let rows = std::fs::read_to_string(ued.join("metrics.csv"))
        .unwrap()
        .lines()
        .count();
    let o = quadseek(&["ued", "--resume", ued_arg, "--env-steps", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let resumed = std::fs::read_to_string(ued.join("metrics.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(
        resumed, rows,
        "already past its budget: nothing more is trained"
    );

    let experiment = dir.join("experiment");
    let args = [
        "experiment",
        "ued",
        "--out",
        experiment.to_str().unwrap(),
        "--methods",
        "dr",
        "--seeds",
        "1",
        "--scale",
        "0.005",
        "--levels-per-cell",
        "1",
        "--validation-levels",
        "2",
        "--levels",
        concat!(env!("CARGO_MANIFEST_DIR"), "/assets/levels"),
    ];
    let mut child = spawn(&args);
    wait_for_lines(&mut child, &experiment.join("runs/dr-s0/metrics.csv"), 3);
    interrupt(&child);
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(stderr(&o).contains("--resume`"), "{}", stderr(&o));
    let mut resumed = args.to_vec();
    resumed.push("--resume");
    let o = quadseek(&resumed);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(experiment.join("report.md").exists());
}

/// A CSV's rows as numbers by column, the wall-clock columns left out.
/// The columns of `ued` metrics that follow the designed conditions.
const DESIGNED_COLUMNS: [&str; 5] = [
    "wind",
    "turbulence",
    "lidar_noise",
    "latency",
    "obstacle_motion",
];

fn metrics_rows(path: &Path) -> Vec<Vec<(String, String)>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines
        .map(|line| {
            header
                .iter()
                .zip(line.split(','))
                .filter(|(name, _)| !["steps_per_s", "elapsed_s"].contains(name))
                // The designed conditions' columns came later; these runs design none.
                .filter(|(name, value)| !(DESIGNED_COLUMNS.contains(name) && *value == "0.0"))
                .map(|(name, value)| (name.to_string(), value.to_string()))
                .collect()
        })
        .collect()
}

/// Copies the folder `from` (and its subfolders) to `to`.
fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_tree(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), &target).unwrap();
        }
    }
}

#[test]
fn run_folders_written_before_the_config_split_resume_as_they_did() {
    let fixtures =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/written_before_the_split");
    let dir = scratch("before-split");
    // A grid run: its config is the flat form, its env snapshots hold each episode's cell.
    copy_tree(&fixtures.join("a2c-grid"), &dir.join("a2c-grid"));
    let out = dir.join("a2c-grid-resumed");
    let o = quadseek(&[
        "train",
        "--resume",
        dir.join("a2c-grid").to_str().unwrap(),
        "--env-steps",
        "90000",
        "--eval-episodes",
        "0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        metrics_rows(&out.join("metrics.csv")),
        metrics_rows(&fixtures.join("a2c-grid-resumed-to-90000.csv")),
        "the same training as the binary that wrote the folder"
    );
    // A curriculum: ued.json and its protagonist's config in the flat form.
    copy_tree(&fixtures.join("ued-dr"), &dir.join("ued-dr"));
    let o = quadseek(&[
        "ued",
        "--resume",
        dir.join("ued-dr").to_str().unwrap(),
        "--env-steps",
        "160000",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        metrics_rows(&dir.join("ued-dr/metrics.csv")),
        metrics_rows(&fixtures.join("ued-dr-resumed-to-160000.csv")),
    );
    let _ = std::fs::remove_dir_all(&dir);
}
