//! Moving obstacles: where they are at every instant, what the lidar and contact make of
//! them, snapshots taken mid-motion, the `obstacle_motion` condition, and the levels of
//! `assets/levels/moving` and `assets/levels/windy`.

mod common;

use std::path::Path;

use common::moving::{HOVER, moving, quadrotor, room, sliding};
use glam::Vec2;
use quadseek_sim::config::Conditions;
use quadseek_sim::geometry::Aabb;
use quadseek_sim::level::{Feasibility, Obstacle, Undecided, Verdict, check};
use quadseek_sim::{Env, EnvSnapshot, Level, LevelSource, Outcome, SimConfig};

/// Steps `env` once holding still: the kinematic hover, or no set-point.
fn hold(env: &mut Env) -> Outcome {
    let step = if env.config().quadrotor().is_some() {
        env.step_continuous(&[0.0; 3]).unwrap()
    } else {
        env.step(HOVER).unwrap()
    };
    step.info.outcome
}

fn center(env: &Env, i: usize) -> Vec2 {
    env.obstacle_boxes().nth(i).unwrap().center()
}

/// Both motion models. 0.3 m/s at 1 cm/px is 3 px per 10 Hz control step: one kinematic
/// step, or the quadrotor's five physics steps of 0.6 px.
fn both_models() -> [SimConfig; 2] {
    [SimConfig::default(), quadrotor(|_| {})]
}

/// A door sliding 240 px down and back at 0.3 m/s.
fn door() -> Level {
    sliding(
        Vec2::new(200.0, 40.0),
        Vec2::new(16.0, 80.0),
        Vec2::new(200.0, 280.0),
        0.3,
    )
}

#[test]
fn an_obstacle_is_where_its_motion_puts_it_at_every_instant_and_back_after_a_reset() {
    let door = door();
    for config in both_models() {
        let mut env = Env::from_level(config, door.clone()).unwrap();
        let start = env.drone().position;
        assert_eq!(center(&env, 0), Vec2::new(200.0, 40.0));
        for k in 1..=200u32 {
            assert_eq!(hold(&mut env), Outcome::Running);
            let travelled = (3 * k) % 480;
            let along = if travelled <= 240 {
                travelled
            } else {
                480 - travelled
            };
            let at = center(&env, 0);
            assert!(
                (at - Vec2::new(200.0, 40.0 + along as f32)).length() < 0.01,
                "step {k}: at {at}"
            );
        }
        assert_eq!(env.drone().position, start, "the drone held still");
        assert_eq!(env.level(), &door, "the level keeps the door's start");
        env.reset(None).unwrap();
        assert_eq!(center(&env, 0), Vec2::new(200.0, 40.0), "back at t = 0");
    }
}

#[test]
fn what_a_planner_foresees_is_where_the_obstacle_goes_and_trajectories_record_it() {
    let door = door();
    for config in both_models() {
        let mut env = Env::from_level(config.clone(), door.clone()).unwrap();
        let tests_per_step = config.quadrotor().map_or(1, |q| q.substeps());
        let foreseen: Vec<(usize, Aabb)> = (1..=200)
            .map(|k| {
                let ahead = env.moving_obstacles_ahead(u64::from(k * tests_per_step));
                ahead.collect::<Vec<_>>()[0]
            })
            .collect();
        for (k, &(index, ahead)) in foreseen.iter().enumerate() {
            assert_eq!(hold(&mut env), Outcome::Running);
            assert_eq!(index, 0);
            assert_eq!(
                env.obstacle_boxes().next().unwrap(),
                ahead,
                "step {}",
                k + 1
            );
        }
        let step = quadseek_learn::eval::TrajectoryStep::of(&env, None, 0.0);
        assert_eq!(step.moving.len(), 1);
        assert_eq!(
            Vec2::new(step.moving[0].x, step.moving[0].y),
            center(&env, 0)
        );
    }
}

#[test]
fn the_lidar_reads_a_moving_obstacle_where_it_is() {
    // A block sliding away from the drone along its centre ray.
    let block = sliding(
        Vec2::new(150.0, 160.0),
        Vec2::splat(32.0),
        Vec2::new(300.0, 160.0),
        0.3,
    );
    for config in both_models() {
        let config = config.edited(|d| d.sensors.lidar_range = 300.0).unwrap();
        let mut env = Env::from_level(config, block.clone()).unwrap();
        let centre_ray = env.config().sensors().rays / 2;
        let seen = |env: &Env| env.lidar().readings()[centre_ray] * env.lidar().range();
        assert!((seen(&env) - (134.0 - 48.0)).abs() < 0.01, "{}", seen(&env));
        for k in 1..=40 {
            hold(&mut env);
            let face = 134.0 + 3.0 * k as f32;
            assert!(
                (seen(&env) - (face - 48.0)).abs() < 0.01,
                "step {k}: reads {} for a face at {face}",
                seen(&env)
            );
        }
    }
}

#[test]
fn a_moving_obstacle_that_meets_the_drone_ends_the_episode() {
    // A block at 114..146 px sliding at the drone's box (32..64 px): touching after 16
    // steps of 3 px, overlapping in the 17th.
    let ram = sliding(
        Vec2::new(130.0, 160.0),
        Vec2::splat(32.0),
        Vec2::new(30.0, 160.0),
        0.3,
    );
    for config in both_models() {
        let mut env = Env::from_level(config, ram.clone()).unwrap();
        for _ in 1..17 {
            assert_eq!(hold(&mut env), Outcome::Running);
        }
        assert_eq!(hold(&mut env), Outcome::Collided);
        assert_eq!(env.last_info().episode_steps, 17);
    }
}

/// Flies `env` for `steps` pseudo-random actions, resetting on done, and returns every
/// observation and every obstacle box after each step.
fn trace(env: &mut Env, mut seed: u32, steps: usize) -> Vec<(Vec<f32>, Vec<Aabb>)> {
    let mut out = Vec::with_capacity(steps);
    for _ in 0..steps {
        seed = seed.wrapping_mul(1_103_515_245).wrapping_add(12_345);
        let done = if env.config().quadrotor().is_some() {
            let u = |s: u32| (s % 200) as f32 / 100.0 - 1.0;
            let action = [u(seed >> 4), u(seed >> 12), u(seed >> 20)];
            env.step_continuous(&action).unwrap().info.outcome.done()
        } else {
            env.step((seed >> 16) % 12).unwrap().info.outcome.done()
        };
        out.push((env.observation().to_vec(), env.obstacle_boxes().collect()));
        if done {
            env.reset(None).unwrap();
        }
    }
    out
}

#[test]
fn a_snapshot_taken_mid_motion_resumes_bit_for_bit() {
    let pillar = Obstacle::still(Vec2::new(280.0, 80.0), Vec2::splat(24.0));
    let door = moving(
        Obstacle::still(Vec2::new(200.0, 40.0), Vec2::new(16.0, 80.0)),
        Vec2::new(200.0, 280.0),
        0.4,
    );
    let level = room(&[door, pillar]);
    let kinematic = SimConfig::default()
        .edited(|d| {
            d.conditions.obstacle_motion = 1.0;
            d.conditions.obstacle_speed = 0.2;
        })
        .unwrap();
    let quadrotor = quadrotor(|d| {
        d.conditions.obstacle_motion = 0.6;
        d.conditions.lidar_noise = 2.0;
    });
    let sources = [
        (kinematic.clone(), LevelSource::Level(level.clone())),
        (quadrotor.clone(), LevelSource::Level(level)),
        (kinematic, LevelSource::Generated),
        (quadrotor, LevelSource::Generated),
    ];
    for (config, source) in sources {
        let mut env = Env::new(config.clone(), source.clone(), 7).unwrap();
        trace(&mut env, 1, 37);
        assert!(env.obstacle_paths().count() > 0, "something moves");
        // Through a file, as a checkpoint is.
        let json = serde_json::to_string(&env.snapshot()).unwrap();
        let snapshot: EnvSnapshot = serde_json::from_str(&json).unwrap();
        let mut resumed = Env::new(config, source, 99).unwrap();
        resumed.restore(&snapshot).unwrap();
        assert_eq!(resumed.observation(), env.observation());
        assert!(resumed.obstacle_boxes().eq(env.obstacle_boxes()));
        assert_eq!(trace(&mut resumed, 2, 300), trace(&mut env, 2, 300));
    }
}

#[test]
fn a_still_level_keeps_its_snapshots_and_the_motion_condition_off_draws_nothing() {
    let still = room(&[Obstacle::still(Vec2::new(200.0, 160.0), Vec2::splat(32.0))]);
    let noisy = quadrotor(|d| {
        d.conditions.lidar_noise = 2.0;
        d.conditions.wind_turbulence = 0.3;
    });
    // Only the speed changed: with obstacle_motion at 0 nothing moves, whatever the speed.
    let other_speed = noisy.edited(|d| d.conditions.obstacle_speed = 1.0).unwrap();
    let mut a = Env::from_level(noisy, still.clone()).unwrap();
    let mut b = Env::from_level(other_speed, still).unwrap();
    assert_eq!(trace(&mut a, 3, 400), trace(&mut b, 3, 400));
    assert_eq!(a.obstacle_paths().count(), 0);
    let json = serde_json::to_value(a.snapshot()).unwrap();
    assert!(json.get("motion").is_none(), "no motion state: {json}");
}

#[test]
fn the_motion_condition_draws_seeded_paths_clear_of_the_start_and_the_target() {
    let config = SimConfig::default()
        .edited(|d| d.conditions.obstacle_motion = 0.5)
        .unwrap();
    let paths = |seed: u64| {
        let env = Env::new(config.clone(), LevelSource::Generated, seed).unwrap();
        let side = env.config().object_size();
        let level = env.level();
        let obstacles = level.obstacles();
        let paths: Vec<(usize, Vec2, Vec2)> = env.obstacle_paths().collect();
        assert!(
            !paths.is_empty() && paths.len() < obstacles.len(),
            "{paths:?}"
        );
        for &(i, from, to) in &paths {
            assert_eq!(from, obstacles[i].center());
            // Up to four object sizes long, shorter where the world's edge stops it.
            assert!(
                from != to && from.distance(to) < 4.0 * side,
                "{from} to {to}"
            );
            let swept = Obstacle {
                motion: Some(quadseek_sim::level::Motion {
                    to: quadseek_sim::level::PathEnd { x: to.x, y: to.y },
                    speed: 0.3,
                }),
                ..obstacles[i]
            }
            .swept();
            for p in [level.drone_position(), level.target_position()] {
                assert!(!swept.overlaps(&Aabb::square(p, side)));
            }
        }
        paths
    };
    assert_eq!(paths(5), paths(5));
    assert_ne!(paths(5), paths(6));
    // `moving` is the condition at a quarter, for either motion model.
    for config in both_models() {
        let flown = Conditions::parse("moving").unwrap().over(&config).unwrap();
        assert_eq!(flown.conditions().obstacle_motion, 0.25);
        Env::new(flown, LevelSource::Generated, 1).unwrap();
    }
    // Too fast for the kinematic point's 10 contact tests a second, and named so.
    let error = SimConfig::default()
        .edited(|d| {
            d.conditions.obstacle_motion = 0.5;
            d.conditions.obstacle_speed = 3.0;
        })
        .unwrap_err();
    assert_eq!(error.field, "obstacle_speed", "{error}");
}

#[test]
fn the_shipped_moving_and_windy_levels_load_and_are_decided() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/levels");
    let load = |name: &str| Level::load(&dir.join(name), 32.0).unwrap();
    let params = Feasibility::default();
    // The door closes the corridor part of the time: only the still part is decided.
    let door = load("moving/sliding_door.json");
    assert_eq!(check(&door, &params), Verdict::Undecided(Undecided::Motion));
    let patrol = load("moving/patrol.json");
    assert!(check(&patrol, &params).is_feasible());
    for level in [&door, &patrol] {
        assert!(level.has_motion() && level.conditions().is_none());
        for config in both_models() {
            Env::from_level(level.config_for(&config).unwrap(), level.clone()).unwrap();
        }
    }
    // The windy level carries its own wind, which needs the quadrotor.
    let windy = load("windy/crosswind.json");
    assert!(check(&windy, &params).is_feasible());
    let flown = windy.config_for(&quadrotor(|_| {})).unwrap();
    assert!(flown.conditions().wind_mean_y != 0.0);
    Env::from_level(flown, windy.clone()).unwrap();
    let error = windy.config_for(&SimConfig::default()).unwrap_err();
    assert!(error.message.contains("quadrotor"), "{error}");
    // The suite's files, which have neither, write as they always have.
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "json") {
            let json = Level::load(&path, 32.0).unwrap().to_json();
            assert!(
                !json.contains("motion") && !json.contains("conditions"),
                "{json}"
            );
        }
    }
}
