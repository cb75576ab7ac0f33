//! UED: every method runs, writes its files and resumes; bad configurations are errors.

mod common;

use std::path::{Path, PathBuf};

use common::{scratch, small_ppo};
use quadseek_learn::agent::Algorithm;
use quadseek_learn::agent::{Budget, Control, RunConfig, TrainConfig, Trainer, load_policy};
use quadseek_learn::ued::accel::AccelStart;
use quadseek_learn::ued::runner::{LEVELS_DIR, UED_METRICS_FILE};
use quadseek_learn::ued::{Method, Step, UedConfigDraft, UedRow, UedRun, read_ued_metrics};
use quadseek_sim::config::{Dynamics, StateType};
use quadseek_sim::{LevelSource, SimConfig};

/// Small agents and short cycles so that a test iteration takes milliseconds.
fn small(method: Method, seed: u64) -> UedConfigDraft {
    let mut c = UedConfigDraft::new(method, seed);
    c.train = small_ppo();
    c.cycle_steps = 64;
    c.plr.capacity = 16;
    c.sfl.scored_levels = 4;
    c.sfl.keep = 2;
    c.sfl.refresh_every = 2;
    c.thesis.train_episodes = 10;
    c.thesis.eval_episodes = 3;
    c.checkpoint_every = 3;
    c.sample_every = 2;
    c
}

fn iterations(n: u64) -> impl FnMut(&UedRow, &quadseek_learn::ued::Step, &UedRun) -> Control {
    move |row, _, _| {
        if row.iteration >= n {
            Control::Stop
        } else {
            Control::Continue
        }
    }
}

/// The rows without their wall times, as text (NaN ≠ NaN).
fn rows_but_time(rows: Vec<UedRow>) -> String {
    let rows: Vec<UedRow> = rows
        .into_iter()
        .map(|r| UedRow {
            elapsed_s: 0.0,
            ..r
        })
        .collect();
    format!("{rows:?}")
}

fn budget() -> Budget {
    Budget {
        env_steps: Some(u64::MAX),
        ..Budget::default()
    }
}

/// A short pre-training run to serve as the thesis method's antagonist.
fn antagonist(dir: &Path) -> PathBuf {
    antagonist_sensing(dir, &small(Method::Dr, 0).sim)
}

/// The same, with the sensors of `sim`.
fn antagonist_sensing(dir: &Path, sim: &SimConfig) -> PathBuf {
    let out = dir.join("pretrained");
    let c = small(Method::Dr, 0);
    let run = RunConfig::new(7, LevelSource::Generated, sim.clone(), c.train.clone()).unwrap();
    let mut t = Trainer::new(run, &out).unwrap();
    t.train(
        Budget {
            env_steps: Some(5_000),
            ..Budget::default()
        },
        &mut |_: &quadseek_learn::agent::MetricsRow| Control::Continue,
    )
    .unwrap();
    out
}

#[test]
fn every_method_runs_and_writes_its_files() {
    let dir = scratch("all");
    let pretrained = antagonist(&dir);
    for method in Method::ALL {
        let mut c = small(method, 1);
        if method == Method::Thesis {
            c.antagonist = Some(pretrained.clone());
        }
        let out = dir.join(method.name());
        let max_density = c.ranges.max_density;
        let mut run = UedRun::new(c.build().unwrap(), &out).unwrap();
        let last = run.run(budget(), &mut iterations(6)).unwrap();
        assert_eq!(last.iteration, 6, "{method}");
        let rows = read_ued_metrics(&out.join(UED_METRICS_FILE)).unwrap();
        assert_eq!(rows.len(), 6, "{method}");
        assert!(
            rows.windows(2).all(|w| w[0].env_steps < w[1].env_steps),
            "{method}"
        );
        for row in &rows {
            assert!(
                row.width >= 250.0 && row.width <= 800.0,
                "{method}: {row:?}"
            );
            assert!(
                row.density >= 0.0 && row.density <= max_density + 0.005,
                "{method}: {row:?}"
            );
        }
        if method.has_antagonist() {
            assert!(rows.iter().all(|r| r.antagonist_sf.is_finite()), "{method}");
        }
        if matches!(method, Method::Plr | Method::Accel | Method::Sfl) {
            assert!(rows.last().unwrap().buffer_size > 0, "{method}");
        }
        // The protagonist loads like any trained policy.
        let (config, _) = load_policy(&out, Some(&quadseek_sim::SimConfig::default()), 0).unwrap();
        assert_eq!(config.train().hidden, vec![16]);
        let samples = std::fs::read_dir(out.join(LEVELS_DIR)).unwrap().count();
        assert_eq!(samples, 3, "{method}: iterations 1, 3 and 5 are sampled");
    }
    // The thesis's antagonist pre-training counts towards the budget.
    let rows = read_ued_metrics(&dir.join("thesis").join(UED_METRICS_FILE)).unwrap();
    assert!(rows[0].env_steps > rows[0].protagonist_env_steps + 5_000);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every curriculum trains the hybrid (`lidar_map_waypoint`): its levels come with a fused
/// map and a planner of their own, and the protagonist loads with those sensors.
#[test]
fn every_method_trains_the_hybrid_on_its_own_map() {
    let dir = scratch("hybrid");
    let hybrid = SimConfig::default()
        .edited(|d| d.sensors.state = StateType::LidarMapWaypoint)
        .unwrap();
    let pretrained = antagonist_sensing(&dir, &hybrid);
    for method in Method::ALL {
        let mut c = small(method, 2);
        c.sim = hybrid.clone();
        if method == Method::Thesis {
            c.antagonist = Some(pretrained.clone());
        }
        let out = dir.join(method.name());
        let mut run = UedRun::new(c.build().unwrap(), &out).unwrap();
        assert_eq!(run.run(budget(), &mut iterations(3)).unwrap().iteration, 3);
        let (config, _) = load_policy(&out, None, 0).unwrap();
        assert_eq!(
            config.sim().sensors().state,
            StateType::LidarMapWaypoint,
            "{method}"
        );
        assert_eq!(config.sim().observation_size(), hybrid.observation_size());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// With `design_conditions`, every method's levels come with conditions of their own from
/// the space (PAIRED's from its heads, ACCEL's edits stepping them, PLR⊥'s and SFL's kept in
/// their buffers), and the sim draws the airframe every episode.
#[test]
fn every_method_designs_the_conditions_of_its_levels() {
    let dir = scratch("designed");
    let quadrotor = SimConfig::default()
        .edited(|d| d.motion.dynamics = Dynamics::Quadrotor)
        .unwrap();
    let pretrained = antagonist_sensing(&dir, &quadrotor);
    for method in Method::ALL {
        let mut c = small(method, 3);
        c.sim = quadrotor.clone();
        c.design_conditions().unwrap();
        assert!(c.sim.randomised().randomises_airframe(), "{method}");
        // ACCEL's calm start designs nothing until its edits come (its own unit test);
        // drawn, its fresh levels show the design from the first iteration.
        c.accel.start = AccelStart::Drawn;
        if method == Method::Thesis {
            c.antagonist = Some(pretrained.clone());
        }
        let space = c.ranges.conditions;
        let mut designs = Vec::new();
        let mut run = UedRun::new(c.build().unwrap(), &dir.join(method.name())).unwrap();
        run.run(budget(), &mut |row: &UedRow, step: &Step, _: &UedRun| {
            for level in step.levels() {
                assert!(level.conditions().is_some(), "{method}: {level:?}");
                let flown = *level.config_for(&quadrotor).unwrap().conditions();
                let wind = flown.wind_mean_x.hypot(flown.wind_mean_y);
                assert!(wind <= space.dr_wind_mean + 1e-4, "{method}: {flown:?}");
                assert!(flown.observation_latency <= space.dr_observation_latency);
                assert!(flown.lidar_noise <= space.dr_lidar_noise);
                designs.push(format!("{flown:?}"));
            }
            if row.iteration >= 5 {
                Control::Stop
            } else {
                Control::Continue
            }
        })
        .unwrap();
        designs.sort();
        designs.dedup();
        assert!(designs.len() > 3, "{method}: {} designs", designs.len());
        // metrics.csv follows what the curriculum designs.
        let rows = read_ued_metrics(&dir.join(method.name()).join(UED_METRICS_FILE)).unwrap();
        assert!(
            rows.iter()
                .all(|r| r.wind > 0.0 && r.wind <= space.dr_wind_mean),
            "{method}: {rows:?}"
        );
        assert!(rows.iter().any(|r| r.latency > 0.0 && r.lidar_noise > 0.0));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_resumed_run_continues_as_if_uninterrupted() {
    let dir = scratch("resume");
    for method in [Method::Dr, Method::Plr, Method::Paired, Method::Sfl] {
        let straight = dir.join(format!("{method}-straight"));
        UedRun::new(small(method, 3).build().unwrap(), &straight)
            .unwrap()
            .run(budget(), &mut iterations(6))
            .unwrap();
        let split = dir.join(format!("{method}-split"));
        UedRun::new(small(method, 3).build().unwrap(), &split)
            .unwrap()
            .run(budget(), &mut iterations(3))
            .unwrap();
        UedRun::resume(&split)
            .unwrap()
            .run(budget(), &mut iterations(6))
            .unwrap();
        let a = read_ued_metrics(&straight.join(UED_METRICS_FILE)).unwrap();
        assert_eq!(a.len(), 6);
        let b = read_ued_metrics(&split.join(UED_METRICS_FILE)).unwrap();
        assert_eq!(rows_but_time(a), rows_but_time(b), "{method}");
        assert_eq!(
            std::fs::read(straight.join("policy.safetensors")).unwrap(),
            std::fs::read(split.join("policy.safetensors")).unwrap(),
            "{method}: the same protagonist"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// PAIRED's budget counts its protagonist's steps only; the thesis method stops inside
/// an iteration's training when the budget runs out there and, resumed with more,
/// carries on as if it had not stopped.
#[test]
fn budgets_count_the_configured_agents_and_stop_inside_the_thesis_training() {
    let dir = scratch("budget");
    let steps = |n| Budget {
        env_steps: Some(n),
        ..Budget::default()
    };
    // 8 envs × 64 steps of protagonist per iteration.
    let mut paired = UedRun::new(
        small(Method::Paired, 2).build().unwrap(),
        &dir.join("paired"),
    )
    .unwrap();
    let last = paired.run(steps(2_000), &mut iterations(u64::MAX)).unwrap();
    assert_eq!(last.protagonist_env_steps, 2_048);
    assert_eq!(paired.budget_steps(), 2_048);
    assert!(
        last.env_steps >= 2 * 2_048,
        "the antagonist flew as much: {last:?}"
    );

    let pretrained = antagonist(&dir);
    let thesis = |name: &str| {
        let mut c = small(Method::Thesis, 4);
        c.antagonist = Some(pretrained.clone());
        UedRun::new(c.build().unwrap(), &dir.join(name)).unwrap()
    };
    let straight = dir.join("straight");
    thesis("straight")
        .run(budget(), &mut iterations(4))
        .unwrap();
    let rows = read_ued_metrics(&straight.join(UED_METRICS_FILE)).unwrap();
    // Halfway through the third iteration's training (its evaluation is short).
    let cut = (rows[1].env_steps + rows[2].env_steps) / 2;
    let split = dir.join("split");
    let mut first = thesis("split");
    let last = first.run(steps(cut), &mut iterations(u64::MAX)).unwrap();
    assert_eq!(last.iteration, 2, "the cut iteration is not written yet");
    let rollout = 8 * 32;
    assert!(
        first.budget_steps() >= cut && first.budget_steps() < cut + rollout,
        "stopped at {} for a budget of {cut}",
        first.budget_steps()
    );
    UedRun::resume(&split)
        .unwrap()
        .run(budget(), &mut iterations(4))
        .unwrap();
    assert_eq!(
        rows_but_time(rows),
        rows_but_time(read_ued_metrics(&split.join(UED_METRICS_FILE)).unwrap())
    );
    assert_eq!(
        std::fs::read(straight.join("policy.safetensors")).unwrap(),
        std::fs::read(split.join("policy.safetensors")).unwrap()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_configurations_are_clear_errors() {
    let dir = scratch("bad");
    let err = small(Method::Thesis, 0).build().err().unwrap();
    assert!(err.to_string().contains("--antagonist"), "{err}");
    let mut c = small(Method::Plr, 0);
    c.plr.replay_prob = 2.0;
    let err = c.build().err().unwrap();
    assert!(err.to_string().contains("plr.replay_prob"), "{err}");
    let mut c = small(Method::Sfl, 0);
    c.sfl.sampled_fraction = -0.5;
    let err = c.build().err().unwrap();
    assert!(err.to_string().contains("sfl.sampled_fraction"), "{err}");
    let mut c = small(Method::Dr, 0);
    c.train = TrainConfig::defaults(Algorithm::Dqn);
    let err = c.build().err().unwrap();
    assert!(err.to_string().contains("DQN"), "{err}");
    // Conditions designed past what the drone can feel, or with the airframe in them.
    let mut c = small(Method::Accel, 0);
    c.ranges.conditions.dr_wind_mean = 1.0;
    let err = c.build().err().unwrap();
    let text = err.to_string();
    assert!(
        text.contains("ranges.conditions") && text.contains("--dynamics quadrotor"),
        "{text}"
    );
    let mut c = small(Method::Accel, 0);
    c.sim = c
        .sim
        .edited(|d| d.motion.dynamics = Dynamics::Quadrotor)
        .unwrap();
    c.ranges.conditions.dr_mass = 0.2;
    let err = c.build().err().unwrap();
    assert!(err.to_string().contains("--dr-mass"), "{err}");
    // The kinematic point designs what it can feel: sensors, latency, moving obstacles.
    let mut c = small(Method::Dr, 0);
    c.design_conditions().unwrap();
    assert_eq!(c.ranges.conditions.dr_wind_mean, 0.0);
    assert!(c.ranges.conditions.dr_lidar_noise > 0.0);
    assert!(!c.sim.randomised().is_on(), "no airframe to draw");
    c.build().unwrap();
    // An antagonist that observes something else.
    let pretrained = antagonist(&dir);
    let mut c = small(Method::Thesis, 0);
    c.antagonist = Some(pretrained);
    c.sim = c.sim.edited(|d| d.sensors.rays = 5).unwrap();
    let err = UedRun::new(c.build().unwrap(), &dir.join("run"))
        .err()
        .unwrap();
    assert!(err.to_string().contains("observes"), "{err}");
    let err = UedRun::resume(&dir.join("nothing")).err().unwrap();
    assert!(err.to_string().contains("ued.json"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn levels_sent_to_a_run_are_judged_by_the_buffer_methods_and_refused_by_the_others() {
    use quadseek_learn::ued::Submission;
    let dir = scratch("submit");
    let level = quadseek_sim::Level::open(320.0, 256.0, 32.0).unwrap();
    for method in [
        Method::Dr,
        Method::Paired,
        Method::Plr,
        Method::Accel,
        Method::Sfl,
    ] {
        let mut config = small(method, 3);
        // Episodes end within a cycle, so that the level gets a score.
        config.sim = config.sim.edited(|d| d.rules.max_steps = Some(32)).unwrap();
        let mut run = UedRun::new(config.build().unwrap(), &dir.join(method.name())).unwrap();
        let (send, inbox) = std::sync::mpsc::channel();
        let accepted = run.accept_submissions(inbox);
        if !method.keeps_levels() {
            let why = accepted.unwrap_err().to_string();
            assert!(why.contains("no level buffer"), "{method}: {why}");
            assert!(run.buffer_view(4).is_none());
            continue;
        }
        accepted.unwrap();
        send.send(Submission {
            name: "open".into(),
            level: level.clone(),
        })
        .unwrap();
        run.run(budget(), &mut iterations(2)).unwrap();
        let view = run.buffer_view(4).unwrap();
        assert_eq!(view.method, method);
        let (verdict, _) = &view.verdicts[0];
        assert_eq!(
            (verdict.name.as_str(), &verdict.level),
            ("open", &level),
            "{method}"
        );
        assert!(verdict.score.is_some(), "{method}: {verdict:?}");
    }
}
