//! Agents: gradients, learning on a tiny level, checkpoints, resume and bad input.

mod common;

use std::path::Path;

use common::scratch;
use quadseek_learn::agent::checkpoint::{CHECKPOINT_FILE, METRICS_FILE, POLICY_FILE};
use quadseek_learn::agent::metrics::read_metrics;
use quadseek_learn::agent::tensors::load_tensors;
use quadseek_learn::agent::{
    ActionMode, Algorithm, Budget, Control, MetricsRow, Policy, Recurrent, RunConfig,
    TrainConfigDraft, Trainer, load_policy,
};
use quadseek_learn::error::LearnError;
use quadseek_learn::eval::evaluate_env;
use quadseek_sim::level::{DroneStart, TargetSpec};
use quadseek_sim::{Action, Env, Level, LevelDraft, LevelSource, Reward, SimConfig};

/// An empty 250×200 world: the target up and to the right of a drone facing +x.
fn tiny_level() -> Level {
    LevelDraft::empty(
        250.0,
        200.0,
        DroneStart {
            x: 40.0,
            y: 150.0,
            angle_deg: 0.0,
        },
        TargetSpec { x: 200.0, y: 50.0 },
    )
    .build()
    .unwrap()
}

fn tiny_run(algorithm: Algorithm, seed: u64) -> RunConfig {
    // The progress reward: the thesis's lidar and stuck terms make circling in place a
    // local optimum that a tiny fixed level cannot pull a fresh agent out of.
    let sim = SimConfig::default()
        .edited(|d| {
            d.generator.width = 250.0;
            d.generator.height = 200.0;
            d.rules.max_steps = Some(150);
            d.rules.reward = Reward::Progress;
            // The walls in sight from anywhere in the small world (the default 40 px sees
            // them only when close), which these short budgets were sized with.
            d.sensors.lidar_range = 160.0;
        })
        .unwrap();
    let train = TrainConfigDraft {
        envs: 8,
        rollout_steps: 32,
        checkpoint_every: 3,
        ..TrainConfigDraft::defaults(algorithm)
    }
    .build()
    .unwrap();
    RunConfig::new(seed, LevelSource::Level(tiny_level()), sim, train).unwrap()
}

fn never_stop(_: &MetricsRow) -> Control {
    Control::Continue
}

fn steps(n: u64) -> Budget {
    Budget {
        env_steps: Some(n),
        ..Budget::default()
    }
}

#[test]
fn a2c_and_ppo_solve_the_tiny_level() {
    for algorithm in [Algorithm::Ppo, Algorithm::A2c] {
        let dir = scratch(&format!("solve-{algorithm}"));
        let mut run = tiny_run(algorithm, 1);
        let budget = match algorithm {
            Algorithm::A2c => {
                let train = (run.train())
                    .edited(|t| {
                        (t.envs, t.rollout_steps) = (32, 8);
                        t.learning_rate = 2e-3;
                    })
                    .unwrap();
                run = run.with_train(train).unwrap();
                200_000
            }
            _ => 100_000,
        };
        let mut trainer = Trainer::new(run.clone(), &dir).unwrap();
        trainer.train(steps(budget), &mut never_stop).unwrap();
        let mut policy = trainer.policy().unwrap();
        let mut env = Env::from_level(run.sim().clone(), tiny_level()).unwrap();
        let tally = evaluate_env(&mut policy, &mut env, 1, ActionMode::Greedy).unwrap();
        assert_eq!(
            tally.successes, 1,
            "{algorithm} did not learn to reach the target"
        );
        // The saved policy is the same policy.
        let (_, mut loaded) = load_policy(&dir, Some(run.sim()), 0).unwrap();
        let tally = evaluate_env(&mut loaded, &mut env, 1, ActionMode::Greedy).unwrap();
        assert_eq!(tally.successes, 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

/// Everything of a metrics row except wall-clock figures.
fn deterministic_part(rows: &[MetricsRow]) -> Vec<MetricsRow> {
    rows.iter()
        .map(|r| MetricsRow {
            steps_per_s: 0.0,
            elapsed_s: 0.0,
            ..r.clone()
        })
        .collect()
}

#[test]
fn resume_continues_bit_identically() {
    let gru = Some(Recurrent::Gru { units: 8 });
    for (algorithm, recurrent, threads) in [
        (Algorithm::Ppo, None, 1),
        // Envs stepped and minibatches cut across workers, each block drawing its own
        // actions: still reproducible for a given thread count.
        (Algorithm::Ppo, None, 2),
        (Algorithm::A2c, None, 3),
        (Algorithm::Dqn, None, 1),
        // The in-flight hidden states travel in the checkpoint.
        (Algorithm::Ppo, gru, 1),
        (Algorithm::Ppo, gru, 2),
        (Algorithm::A2c, gru, 1),
    ] {
        let mut run = tiny_run(algorithm, 7);
        let train = (run.train())
            .edited(|t| {
                t.recurrent = recurrent;
                t.threads = threads;
            })
            .unwrap();
        run = run.with_train(train).unwrap();
        let algorithm = format!(
            "{algorithm}{}-t{threads}",
            if recurrent.is_some() { "-gru" } else { "" }
        );
        run = run.with_env(LevelSource::Generated); // random levels: the environments' state must travel too
        let train = (run.train())
            .edited(|t| {
                t.learning_starts = 500;
                t.replay_size = 2_000;
                t.batch_size = 32;
                t.target_update = 1_000;
                t.epsilon_decay_steps = 2_000;
            })
            .unwrap();
        run = run.with_train(train).unwrap();
        let total = 10 * (run.train().envs * run.train().rollout_steps) as u64;

        let straight = scratch(&format!("straight-{algorithm}"));
        Trainer::new(run.clone(), &straight)
            .unwrap()
            .train(steps(total), &mut never_stop)
            .unwrap();

        let split = scratch(&format!("split-{algorithm}"));
        Trainer::new(run.clone(), &split)
            .unwrap()
            .train(steps(total / 2), &mut never_stop)
            .unwrap();
        Trainer::resume(&split)
            .unwrap()
            .train(steps(total), &mut never_stop)
            .unwrap();

        let a = std::fs::read(straight.join(POLICY_FILE)).unwrap();
        let b = std::fs::read(split.join(POLICY_FILE)).unwrap();
        assert!(a == b, "{algorithm}: resumed weights differ");
        let rows_a = read_metrics(&straight.join(METRICS_FILE)).unwrap();
        let rows_b = read_metrics(&split.join(METRICS_FILE)).unwrap();
        assert_eq!(rows_a.len(), 10);
        assert_eq!(
            deterministic_part(&rows_a),
            deterministic_part(&rows_b),
            "{algorithm}"
        );
        for dir in [straight, split] {
            std::fs::remove_dir_all(dir).unwrap();
        }
    }
}

#[test]
fn same_seed_same_run_and_another_seed_differs() {
    let weights = |seed: u64| {
        let dir = scratch(&format!("seed-{seed}"));
        Trainer::new(tiny_run(Algorithm::Ppo, seed), &dir)
            .unwrap()
            .train(steps(2_000), &mut never_stop)
            .unwrap();
        let bytes = std::fs::read(dir.join(POLICY_FILE)).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        bytes
    };
    assert!(weights(3) == weights(3));
    assert!(weights(3) != weights(4));
}

#[test]
fn bad_checkpoints_are_clear_errors() {
    let dir = scratch("bad");
    let run = tiny_run(Algorithm::Ppo, 2);
    Trainer::new(run.clone(), &dir)
        .unwrap()
        .train(steps(300), &mut never_stop)
        .unwrap();

    // Another sensor layout.
    let other = run.sim().edited(|d| d.sensors.rays = 7).unwrap();
    let err = load_policy(&dir, Some(&other), 0)
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("trained on observations"), "{err}");

    // A truncated policy file.
    let policy = dir.join(POLICY_FILE);
    let bytes = std::fs::read(&policy).unwrap();
    std::fs::write(&policy, &bytes[..bytes.len() / 2]).unwrap();
    let err = format!("{:#}", load_policy(&dir, None, 0).err().unwrap());
    assert!(err.contains("not a valid safetensors"), "{err}");

    // Garbage where the checkpoint should be.
    std::fs::write(dir.join(CHECKPOINT_FILE), b"not a checkpoint at all").unwrap();
    let err = format!("{:#}", Trainer::resume(&dir).err().unwrap());
    assert!(err.contains("not a valid safetensors"), "{err}");
    assert!(load_tensors(Path::new("/nonexistent/x.safetensors")).is_err());

    // Not a run directory.
    let err = format!(
        "{:#}",
        load_policy(Path::new("/nonexistent"), None, 0)
            .err()
            .unwrap()
    );
    assert!(err.contains("training run directory"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn divergence_stops_the_run_and_keeps_the_last_good_checkpoint() {
    let dir = scratch("nan");
    let mut run = tiny_run(Algorithm::Ppo, 3);
    let train = (run.train())
        .edited(|t| {
            t.learning_rate = 1e30;
            t.max_grad_norm = 1e30;
            t.checkpoint_every = 1;
        })
        .unwrap();
    run = run.with_train(train).unwrap();
    let mut trainer = Trainer::new(run.clone(), &dir).unwrap();
    let err = trainer
        .train(steps(1_000_000), &mut never_stop)
        .unwrap_err();
    let LearnError::Diverged(diverged) = &err else {
        panic!("a divergence error, got {err}");
    };
    assert!(diverged.update >= 1);
    assert!(err.to_string().contains("non-finite loss at update"));
    // The checkpoint on disk still loads and acts.
    let (_, mut policy) = load_policy(&dir, Some(run.sim()), 0).unwrap();
    let mut actions = [Action::Index(0)];
    policy.act(&[0.5; 12], ActionMode::Greedy, &mut actions);
    assert!(matches!(actions[0], Action::Index(a) if a < 12));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_recurrent_policy_carries_its_memory_and_its_layout_is_checked() {
    let dir = scratch("recurrent-policy");
    let mut run = tiny_run(Algorithm::Ppo, 4);
    let train = (run.train())
        .edited(|t| t.recurrent = Some(Recurrent::Gru { units: 8 }))
        .unwrap();
    run = run.with_train(train).unwrap();
    let mut trainer = Trainer::new(run.clone(), &dir).unwrap();
    trainer.train(steps(512), &mut never_stop).unwrap();

    // The trained policy and the one loaded from its files act alike, step by step, and
    // forget on a new episode.
    let mut live = trainer.policy().unwrap();
    let (_, mut loaded) = load_policy(&dir, Some(run.sim()), 0).unwrap();
    let mut env = Env::from_level(run.sim().clone(), tiny_level()).unwrap();
    for policy in [&mut live, &mut loaded] {
        policy.begin_episode(0, &env);
        assert_eq!(policy.memory_norm(), Some(0.0));
    }
    let (mut a, mut b) = ([Action::Index(0)], [Action::Index(0)]);
    let mut probabilities = [[0.0; 12]; 2];
    for _ in 0..20 {
        live.probabilities(env.observation(), &mut probabilities[0]);
        live.act(env.observation(), ActionMode::Greedy, &mut a);
        loaded.act(env.observation(), ActionMode::Greedy, &mut b);
        assert_eq!(a, b);
        if env.step_action(a[0]).unwrap().info.outcome.done() {
            break;
        }
    }
    assert_eq!(live.memory_norm(), loaded.memory_norm());
    assert!(live.memory_norm().unwrap() > 0.0, "the state moved");
    // Peeking at the distribution does not advance the memory.
    let norm = live.memory_norm();
    live.probabilities(env.observation(), &mut probabilities[1]);
    assert_eq!(live.memory_norm(), norm);
    live.begin_episode(0, &env);
    assert_eq!(live.memory_norm(), Some(0.0));

    // A config that no longer describes the network is refused, naming what to check.
    let config = dir.join("config.json");
    let text = std::fs::read_to_string(&config).unwrap();
    let mut json: serde_json::Value = serde_json::from_str(&text).unwrap();
    json["train"].as_object_mut().unwrap().remove("recurrent");
    std::fs::write(&config, json.to_string()).unwrap();
    let err = format!("{:#}", load_policy(&dir, None, 0).unwrap_err());
    assert!(
        err.contains("train.recurrent") && err.contains("policy.safetensors"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn dqn_refuses_a_recurrent_core() {
    let run = tiny_run(Algorithm::Dqn, 0);
    let gru = Some(Recurrent::Gru { units: 8 });
    let err = run.train().edited(|t| t.recurrent = gru).unwrap_err();
    assert_eq!(err.field, "train.recurrent");
    assert!(err.to_string().contains("ppo or a2c"), "{err}");
    // Nor does a hand-edited `config.json` reach a trainer: reading it checks it.
    let mut json = serde_json::to_value(&run).unwrap();
    json["train"]["recurrent"] = serde_json::to_value(gru).unwrap();
    let err = serde_json::from_value::<RunConfig>(json).unwrap_err();
    assert!(err.to_string().contains("train.recurrent"), "{err}");
}
