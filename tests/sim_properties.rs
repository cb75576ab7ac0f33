//! Property tests of the simulation against brute-force references.

use std::collections::VecDeque;

use glam::Vec2;
use proptest::prelude::*;
use quadseek_sim::geometry::Aabb;
use quadseek_sim::level::{DroneStart, Feasibility, Obstacle, TargetSpec, feasible_with, generate};
use quadseek_sim::lidar::reference_scan;
use quadseek_sim::{
    Choice, Env, Level, LevelDraft, LevelSource, LidarMode, Outcome, SimConfig, SimError,
    VecBuffers, VecEnv,
};

const SIZE: f32 = 32.0;

/// A random valid level: obstacles of any size (possibly overlapping each other), the drone
/// and the target clear of them.
fn arb_level() -> impl Strategy<Value = Level> {
    (150.0f32..700.0, 150.0f32..600.0).prop_flat_map(|(w, h)| {
        // Mostly obstacle-sized boxes, some walls longer than a broad-phase cell.
        let side = || prop_oneof![3 => 4.0f32..90.0, 1 => 90.0f32..300.0];
        let obstacle = (0.0f32..1.0, 0.0f32..1.0, side(), side());
        (
            Just((w, h)),
            prop::collection::vec(obstacle, 0..25),
            (0.0f32..1.0, 0.0f32..1.0, 0.0f32..360.0),
            (0.0f32..1.0, 0.0f32..1.0),
        )
            .prop_filter_map("drone or target blocked", |((w, h), obs, d, t)| {
                let place = |u: f32, extent: f32, side: f32| side / 2.0 + u * (extent - side);
                let drone = DroneStart {
                    x: place(d.0, w, SIZE),
                    y: place(d.1, h, SIZE),
                    angle_deg: d.2,
                };
                let target = TargetSpec {
                    x: place(t.0, w, SIZE),
                    y: place(t.1, h, SIZE),
                };
                let drone_box = Aabb::square(Vec2::new(drone.x, drone.y), SIZE);
                let target_box = Aabb::square(Vec2::new(target.x, target.y), SIZE);
                let obstacles = obs
                    .into_iter()
                    .map(|(u, v, ow, oh)| (u, v, ow.min(w), oh.min(h)))
                    .map(|(u, v, ow, oh)| Obstacle {
                        x: place(u, w, ow),
                        y: place(v, h, oh),
                        w: ow,
                        h: oh,
                        motion: None,
                    })
                    .filter(|o| !o.aabb().overlaps(&drone_box) && !o.aabb().overlaps(&target_box))
                    .collect();
                let level = LevelDraft {
                    width: w,
                    height: h,
                    drone,
                    target,
                    obstacles,
                    conditions: None,
                };
                level.build_for(SIZE).ok()
            })
    })
}

fn overlaps_anything(level: &Level, p: Vec2) -> bool {
    touches_anything(level, p, 0.0)
}

/// Whether the drone's box at `p`, grown by `tolerance` on every side, overlaps a wall or
/// an obstacle.
fn touches_anything(level: &Level, p: Vec2, tolerance: f32) -> bool {
    let drone = Aabb::square(p, SIZE + 2.0 * tolerance);
    !drone.inside(&level.world()) || level.obstacles().iter().any(|o| o.aabb().overlaps(&drone))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// The hot lidar (broad phase + slab test) equals parry2d's shape-by-shape ray casts,
    /// along a random flight, and every reading is in [0, 1].
    #[test]
    fn lidar_matches_the_parry_reference(
        level in arb_level(),
        rays in 1usize..24,
        range in 20.0f32..400.0,
        lidar_mode in prop::sample::select(<LidarMode as Choice>::ALL.to_vec()),
        actions in prop::collection::vec(0u32..12, 1..40),
    ) {
        let config = SimConfig::default().edited(|d| {
            d.sensors.rays = rays;
            d.sensors.lidar_range = range;
            d.sensors.lidar_mode = lidar_mode;
        }).unwrap();
        let margin = config.lidar_margin();
        let mut env = Env::from_level(config, level.clone()).unwrap();
        for a in actions {
            let d = *env.drone();
            let reference = reference_scan(
                rays, range, margin, d.position, d.angle_deg,
                Vec2::new(level.width(), level.height()), level.obstacles(),
            );
            for (got, want) in env.lidar().readings().iter().zip(&reference) {
                prop_assert!((0.0..=1.0).contains(got), "reading {got}");
                prop_assert!((got - want).abs() < 1e-3, "got {got}, parry {want} at {d:?}");
            }
            if env.step(a).unwrap().info.outcome.done() {
                break;
            }
        }
    }

    /// A swept reading is the free flight distance: the drone's box can move that far along
    /// the ray (less the half side the reading adds) without touching anything, and a
    /// little further it would touch something, unless the ray ran out of range. (Only
    /// touch: a ray that grazes a corner of the grown box is clear again within 0.01 px.)
    #[test]
    fn swept_readings_are_how_far_the_drone_can_fly(
        level in arb_level(),
        rays in 1usize..24,
        actions in prop::collection::vec(0u32..12, 1..40),
    ) {
        let config = SimConfig::default().edited(|d| {
            d.sensors.rays = rays;
            d.sensors.lidar_mode = LidarMode::Swept;
        }).unwrap();
        let (range, margin) = (config.sensors().lidar_range, config.lidar_margin());
        let mut env = Env::from_level(config, level.clone()).unwrap();
        for a in actions {
            let d = *env.drone();
            let offsets = quadseek_sim::lidar::ray_offsets_deg(rays);
            for (&reading, offset) in env.lidar().readings().iter().zip(offsets) {
                let dir = quadseek_sim::geometry::heading_vector(d.angle_deg + offset);
                let free = reading * range - margin;
                if free > 0.01 {
                    prop_assert!(
                        !overlaps_anything(&level, d.position + dir * (free - 0.01)),
                        "reading {reading} at {d:?}, offset {offset}: blocked short of it"
                    );
                }
                if reading < 0.999 {
                    prop_assert!(
                        touches_anything(&level, d.position + dir * (free + 0.01), 0.02),
                        "reading {reading} at {d:?}, offset {offset}: free beyond it"
                    );
                }
            }
            if env.step(a).unwrap().info.outcome.done() {
                break;
            }
        }
    }

    /// Observations stay finite and in range, and the outcome of every step is exactly what
    /// a brute-force overlap test says.
    #[test]
    fn outcomes_follow_brute_force_collision_and_observations_are_finite(
        level in arb_level(),
        actions in prop::collection::vec(0u32..12, 1..120),
    ) {
        let mut env = Env::from_level(SimConfig::default(), level.clone()).unwrap();
        let target = Aabb::square(level.target_position(), SIZE);
        for a in actions {
            let step = env.step(a).unwrap();
            let obs = step.obs.to_vec();
            let outcome = step.info.outcome;
            prop_assert!(obs.iter().all(|v| v.is_finite()), "{obs:?}");
            prop_assert!(obs[..9].iter().all(|v| (0.0..=1.0).contains(v)));
            prop_assert!(obs[9..].iter().all(|v| (-1.0..=1.0).contains(v)));
            let p = env.drone().position;
            if overlaps_anything(&level, p) {
                prop_assert_eq!(outcome, Outcome::Collided);
            } else if Aabb::square(p, SIZE).overlaps(&target) {
                prop_assert_eq!(outcome, Outcome::ReachedTarget);
            } else {
                prop_assert!(!outcome.terminated());
            }
            if outcome.done() {
                break;
            }
        }
    }

    /// Generated levels never overlap, hold the requested obstacles, and validate.
    #[test]
    fn placement_never_overlaps(
        w in 100.0f32..900.0,
        h in 100.0f32..700.0,
        density in 0.0f32..0.12,
        easy in any::<bool>(),
        seed in any::<u64>(),
    ) {
        let obstacles = ((density * w * h) / (SIZE * SIZE)) as usize;
        let config = SimConfig::default().edited(|d| {
            d.generator.width = w;
            d.generator.height = h;
            d.generator.obstacles = obstacles;
            d.generator.easy = easy;
        }).unwrap();
        let level = generate(&config, seed).unwrap();
        prop_assert_eq!(level.obstacles().len(), obstacles);
        level.validate(SIZE).unwrap();
        let boxes: Vec<Aabb> = level.obstacles().iter().map(Obstacle::aabb).collect();
        for (i, a) in boxes.iter().enumerate() {
            for b in &boxes[i + 1..] {
                prop_assert!(!a.overlaps(b));
            }
        }
        if easy {
            prop_assert!(level.drone_position().distance(level.target_position()) <= config.generator().easy_radius);
        }
    }

    /// Level JSON round-trips exactly.
    #[test]
    fn level_json_round_trips(level in arb_level()) {
        let back = Level::from_json(&level.to_json(), SIZE).unwrap();
        prop_assert_eq!(back, level);
    }

    /// The A* check agrees with a brute-force flood fill over the same lattice.
    #[test]
    fn astar_agrees_with_flood_fill(level in arb_level()) {
        let params = Feasibility { resolution: Some(8.0), ..Feasibility::default() };
        prop_assert_eq!(feasible_with(&level, &params), flood_fill(&level, 8.0));
    }
}

/// Breadth-first search over drone centres on the lattice anchored at the start, each node
/// tested against every obstacle (inflated by half the pitch) by brute force.
fn flood_fill(level: &Level, pitch: f32) -> bool {
    let start = level.drone_position();
    let world = level.world();
    let free = |p: Vec2| {
        let drone = Aabb::square(p, SIZE);
        drone.inside(&world)
            && !level
                .obstacles()
                .iter()
                .any(|o| o.aabb().overlaps(&drone.inflated(pitch / 2.0)))
    };
    let goal =
        |p: Vec2| Aabb::square(p, SIZE).overlaps(&Aabb::square(level.target_position(), SIZE));
    let (cols, rows) = (
        (2.0 * level.width() / pitch) as i32 + 2,
        (2.0 * level.height() / pitch) as i32 + 2,
    );
    let mut seen = std::collections::HashSet::from([(0i32, 0i32)]);
    let mut queue = VecDeque::from([(0i32, 0i32)]);
    while let Some((i, j)) = queue.pop_front() {
        let p = start + Vec2::new(i as f32, j as f32) * pitch;
        if goal(p) {
            return true;
        }
        for n in [(i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)] {
            let q = start + Vec2::new(n.0 as f32, n.1 as f32) * pitch;
            if n.0.abs() < cols && n.1.abs() < rows && free(q) && seen.insert(n) {
                queue.push_back(n);
            }
        }
    }
    false
}

#[test]
fn same_seed_same_trajectory_bit_for_bit() {
    let config = SimConfig::default();
    let run = |seed: u64| {
        let mut env = VecEnv::for_source(&config, &LevelSource::Generated, 16, seed).unwrap();
        let mut buffers = VecBuffers::for_env(&env);
        let mut trace: Vec<u32> = Vec::new();
        for t in 0..600u32 {
            let actions: Vec<u32> = (0..16).map(|i| (t * 7 + i * 3) % 12).collect();
            env.step(&actions, buffers.step_buffers()).unwrap();
            trace.extend(buffers.obs.iter().map(|v| v.to_bits()));
            trace.extend(buffers.rewards.iter().map(|v| v.to_bits()));
            trace.extend(buffers.terminated.iter().map(|&b| u32::from(b)));
        }
        trace
    };
    assert_eq!(run(42), run(42));
    assert_ne!(run(42), run(43));
}

#[test]
fn vec_env_auto_resets_and_keeps_the_final_observation() {
    let config = SimConfig::default();
    let mut env = VecEnv::for_source(&config, &LevelSource::Generated, 4, 1).unwrap();
    let mut b = VecBuffers::for_env(&env);
    let o = config.observation_size();
    let mut ended = 0;
    for _ in 0..2000 {
        env.step(&[2, 2, 10, 11], b.step_buffers()).unwrap();
        for i in 0..4 {
            if b.terminated[i] || b.truncated[i] {
                ended += 1;
                let fresh = env.envs()[i].observation();
                assert_eq!(
                    &b.obs[i * o..(i + 1) * o],
                    fresh,
                    "row holds the new episode"
                );
                assert_eq!(env.envs()[i].last_info().episode_steps, 0);
                assert!(b.infos[i].episode_steps > 0);
            }
        }
    }
    assert!(ended > 10);
    let err = env.step(&[0; 3], b.step_buffers()).unwrap_err();
    assert!(matches!(
        err,
        SimError::BufferSize {
            name: "actions",
            ..
        }
    ));
    let err = env.step(&[0, 0, 0, 12], b.step_buffers()).unwrap_err();
    assert!(matches!(
        err,
        SimError::InvalidAction {
            action: 12,
            count: 12
        }
    ));
}

#[test]
fn impossible_placement_is_a_bounded_error() {
    let config = SimConfig::default()
        .edited(|d| {
            d.generator.width = 100.0;
            d.generator.height = 100.0;
            d.generator.obstacles = 50;
        })
        .unwrap();
    let err = Env::new(config, LevelSource::Generated, 0).unwrap_err();
    assert!(matches!(err, SimError::Placement(_)), "{err}");
    assert!(
        err.to_string().contains("lower the obstacle count"),
        "{err}"
    );
}

#[test]
fn kept_obstacles_stay_and_new_seeds_replace_them() {
    let config = SimConfig::default()
        .edited(|d| d.generator.replace_obstacles = false)
        .unwrap();
    let mut env = Env::new(config, LevelSource::Generated, 3).unwrap();
    let first = env.level().obstacles().to_vec();
    let start = env.level().drone();
    env.reset(None).unwrap();
    assert_eq!(env.level().obstacles(), first);
    assert_ne!(env.level().drone(), start, "drone re-placed");
    env.reset(Some(4)).unwrap();
    assert_ne!(env.level().obstacles(), first);

    let mut replacing = Env::new(SimConfig::default(), LevelSource::Generated, 3).unwrap();
    let first = replacing.level().obstacles().to_vec();
    replacing.reset(None).unwrap();
    assert_ne!(replacing.level().obstacles(), first);
}

#[test]
fn spawn_modes_and_position_state() {
    use quadseek_sim::{Spawn, StateType};
    let corner = SimConfig::default()
        .edited(|d| d.generator.spawn = Spawn::Corner)
        .unwrap();
    let env = Env::new(corner, LevelSource::Generated, 0).unwrap();
    assert_eq!(env.drone().position, Vec2::splat(SIZE));
    let fixed = SimConfig::default()
        .edited(|d| {
            d.generator.spawn = Spawn::Fixed {
                x: 100.0,
                y: 200.0,
                angle_deg: 90.0,
            };
            d.sensors.state = StateType::Position;
        })
        .unwrap();
    let env = Env::new(fixed, LevelSource::Generated, 0).unwrap();
    let obs = env.observation();
    assert_eq!(obs.len(), 7);
    assert_eq!(&obs[..2], &[100.0 / 400.0, 200.0 / 320.0]);
    assert!(
        obs[2].abs() < 1e-6 && (obs[3] - 1.0).abs() < 1e-6,
        "heading up"
    );
}

#[test]
fn every_generated_grid_cell_validates_and_most_are_feasible() {
    use quadseek_sim::EnvPreset;
    for preset in EnvPreset::grid() {
        let config = SimConfig::for_preset(preset);
        let feasible = (0..20)
            .filter(|&seed| {
                let level = generate(&config, seed).unwrap();
                level.validate(SIZE).unwrap();
                quadseek_sim::level::feasible(&level)
            })
            .count();
        assert!(feasible >= 14, "env {preset}: {feasible}/20 feasible");
    }
}

#[test]
fn a_snapshot_restores_the_same_trajectory() {
    let config = SimConfig::default();
    let mut env = Env::new(config.clone(), LevelSource::Generated, 11).unwrap();
    let mut actions = (0..).map(|t: u32| (t * 5 + 3) % 12);
    for a in actions.by_ref().take(137) {
        env.step(a).unwrap();
    }
    let snapshot = env.snapshot();
    let json = serde_json::to_string(&snapshot).unwrap();
    let mut copy = Env::new(config, LevelSource::Generated, 999).unwrap();
    copy.restore(&serde_json::from_str(&json).unwrap()).unwrap();
    assert_eq!(copy.observation(), env.observation());
    for a in actions.take(400) {
        let (x, y) = (env.step(a).unwrap(), copy.step(a).unwrap().obs.to_vec());
        assert_eq!(x.obs, y.as_slice());
        if x.terminated || x.truncated {
            env.reset(None).unwrap();
            copy.reset(None).unwrap();
        }
    }
}

#[test]
fn preset_environments_draw_every_grid_cell() {
    use quadseek_sim::EnvPreset;
    let config = SimConfig::default();
    let mut env = Env::new(config.clone(), LevelSource::Grid, 5).unwrap();
    let mut sizes = std::collections::BTreeSet::new();
    for _ in 0..60 {
        let level = env.level();
        sizes.insert((level.width() as u32, level.obstacles().len()));
        // The step limit follows the level flown, not the config's own size.
        assert_eq!(
            env.max_steps(),
            config.max_steps_for(level.width(), level.height())
        );
        env.reset(None).unwrap();
    }
    assert_eq!(sizes.len(), 9, "{sizes:?}");
    assert_eq!(env.config(), &config, "the config is not per-episode state");
    let cells: std::collections::BTreeSet<_> = EnvPreset::grid()
        .map(|p| {
            (
                p.width() as u32,
                p.level_size(config.object_size()).obstacles,
            )
        })
        .collect();
    assert_eq!(sizes, cells);
}
