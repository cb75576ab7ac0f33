//! What each fuzz target does with its input, shared with `tests/fuzz_regressions.rs` so
//! that every corpus entry and crash found is replayed by `cargo test`. Each function must
//! return (an error is fine) for any input: a panic, an abort or a hang is the bug.

use std::path::{Path, PathBuf};

use quadseek_learn::agent::checkpoint::{CONFIG_FILE, POLICY_FILE, load_policy};
use quadseek_learn::agent::{ActionMode, Policy, Trainer};
use quadseek_learn::eval::Trajectory;
use quadseek_sim::config::Conditions;
use quadseek_sim::level::{Feasibility, check};
use quadseek_sim::{Actions, Dynamics, Env, Level, LevelSource, SimConfig};

/// Steps flown on every level or config that loads: enough to reach collision and
/// success handling.
const STEPS: usize = 20;

/// `quadseek level check`'s whole path: parse and validate, the feasibility verdict, and
/// a short flight.
pub fn level(bytes: &[u8]) {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    let Ok(level) = Level::from_json(text, 32.0) else {
        return;
    };
    let _ = check(&level, &Feasibility::for_object_size(32.0));
    if let Ok(mut env) = Env::from_level(SimConfig::default(), level) {
        fly(&mut env);
    }
}

/// A `SimConfig` as TOML and as JSON (what `--config` reads), validated, and an env built
/// from it where its random placement is small enough to finish quickly (placement cost
/// grows with obstacles × tries, both bounded but far apart).
pub fn sim_config(bytes: &[u8]) {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    let parsed = [
        toml::from_str::<SimConfig>(text).ok(),
        serde_json::from_str::<SimConfig>(text).ok(),
    ];
    for config in parsed.into_iter().flatten() {
        // Reading a config checked it.
        if config.generator().obstacles > 64 || config.generator().placement_tries > 100 {
            continue;
        }
        if let Ok(mut env) = Env::new(config, LevelSource::Generated, 0) {
            fly(&mut env);
        }
    }
}

/// A conditions file (`eval --conditions FILE`), as JSON and as TOML, laid over the
/// quadrotor in both kinds of action, then flown.
pub fn conditions(bytes: &[u8]) {
    let dir = scratch_dir();
    for name in ["conditions.json", "conditions.toml"] {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        let Ok(conditions) = Conditions::parse(path.to_str().unwrap()) else {
            continue;
        };
        for actions in [Actions::Discrete, Actions::Continuous] {
            let quadrotor = SimConfig::default().edited(|d| {
                d.motion.dynamics = Dynamics::Quadrotor;
                d.rules.actions = actions;
            });
            let Ok(config) = quadrotor.and_then(|q| conditions.over(&q)) else {
                continue;
            };
            if let Ok(mut env) = Env::new(config, LevelSource::Generated, 0) {
                fly(&mut env);
            }
        }
    }
}

/// A run folder's files, as eval, the app and `--resume` load them: `config.json`, then
/// `policy.safetensors` (a policy acts once) or `checkpoint.safetensors` (the trainer
/// resumes). The input is the config, a 0xFF byte, then the tensor file.
pub fn run_files(bytes: &[u8]) {
    let (config, tensors) = match bytes.iter().position(|&b| b == 0xFF) {
        Some(i) => (&bytes[..i], &bytes[i + 1..]),
        None => (bytes, &[][..]),
    };
    let dir = scratch_dir();
    // The resumed trainer's log, left by the last input.
    let _ = std::fs::remove_file(dir.join("metrics.csv"));
    let write = |name: &str, data: &[u8]| std::fs::write(dir.join(name), data).unwrap();
    write(CONFIG_FILE, config);
    write(POLICY_FILE, tensors);
    write("checkpoint.safetensors", tensors);
    if let Ok((run, mut policy)) = load_policy(&dir, None, 0) {
        let observation = vec![0.0; run.observation_size()];
        policy.act(
            &observation,
            ActionMode::Greedy,
            &mut [quadseek_sim::Action::Index(0)],
        );
    }
    let _ = Trainer::resume(&dir);
}

/// A trajectory file (`eval --save-trajectories`), and its level validated.
pub fn trajectory(bytes: &[u8]) {
    let dir = scratch_dir();
    let path = dir.join("trajectory.json");
    std::fs::write(&path, bytes).unwrap();
    if let Ok(t) = Trajectory::load(&path) {
        let _ = t.level.validate(32.0);
    }
}

/// Set-points a continuous env is flown with: inside, on and outside [−1, 1], and not
/// numbers at all (the env clips them, and takes NaN as 0).
const SET_POINTS: [[f32; 3]; 5] = [
    [1.0, 0.0, 0.0],
    [0.3, -0.8, 1.0],
    [7.0, -7.0, 0.5],
    [f32::NAN, f32::INFINITY, f32::NEG_INFINITY],
    [-1.0, 1.0, -1.0],
];

fn fly(env: &mut Env) {
    let actions = env.config().rules().action_set.len() as u32;
    let continuous = env.config().rules().actions == Actions::Continuous;
    for step in 0..STEPS {
        let stepped = if continuous {
            env.step_continuous(&SET_POINTS[step % SET_POINTS.len()])
                .map(|_| ())
        } else {
            env.step(step as u32 % actions).map(|_| ())
        };
        if stepped.is_err() {
            return;
        }
    }
}

/// One folder per process, reused by every input.
fn scratch_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("quadseek-fuzz-{}", std::process::id()));
    if !Path::new(&dir).is_dir() {
        std::fs::create_dir_all(&dir).unwrap();
    }
    dir
}
