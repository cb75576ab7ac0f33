//! Stepping a `VecEnv`, auto-resets, level regeneration and the fused map included,
//! allocates nothing once its buffers have grown to size. A counting global allocator checks
//! it.

mod common;

use common::moving::{moving, room};
use glam::Vec2;
use quadseek_sim::alloc_count::{Counting, allocations};
use quadseek_sim::config::{MapView, StateType};
use quadseek_sim::level::Obstacle;
use quadseek_sim::{LevelSource, SimConfig, VecBuffers, VecEnv};

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn stepping_allocates_nothing() {
    // A level whose door slides across the room, and a pillar the condition may set moving.
    let door = moving(
        Obstacle::still(Vec2::new(200.0, 40.0), Vec2::new(16.0, 80.0)),
        Vec2::new(200.0, 280.0),
        0.3,
    );
    let moving_level = LevelSource::Level(room(&[
        door,
        Obstacle::still(Vec2::new(300.0, 250.0), Vec2::splat(32.0)),
    ]));
    let moving_obstacles = SimConfig::default()
        .edited(|d| d.conditions.obstacle_motion = 0.5)
        .unwrap();
    let cases = [
        SimConfig::default(),
        SimConfig::default()
            .edited(|d| d.generator.replace_obstacles = false)
            .unwrap(),
        // The quadrotor under every condition: wind, kicks, noisy sensors and latencies.
        SimConfig::default()
            .edited(|d| {
                d.motion.dynamics = quadseek_sim::Dynamics::Quadrotor;
                d.motion.quadrotor.action_latency = 2;
                let c = &mut d.conditions;
                (c.wind_mean_x, c.wind_turbulence) = (0.5, 0.3);
                (c.kick_probability, c.kick_force) = (0.05, 0.5);
                (c.lidar_noise, c.lidar_dropout, c.lidar_spurious) = (2.0, 0.02, 0.02);
                (c.position_noise, c.heading_noise_deg) = (0.02, 2.0);
                c.observation_latency = 3;
            })
            .unwrap(),
        // Each episode drawing its own conditions, moving obstacles included.
        SimConfig::default()
            .edited(|d| {
                d.motion.dynamics = quadseek_sim::Dynamics::Quadrotor;
                let r = &mut d.randomised;
                (r.dr_wind_mean, r.dr_wind_turbulence) = (1.5, 0.5);
                (r.dr_kick_probability, r.dr_kick_force) = (0.05, 0.5);
                (r.dr_lidar_noise, r.dr_lidar_dropout) = (3.0, 0.05);
                (r.dr_obstacle_motion, r.dr_obstacle_speed) = (0.5, 0.3);
                (r.dr_observation_latency, r.dr_action_latency) = (3, 2);
                (r.dr_mass, r.dr_drag, r.dr_lag) = (0.3, 0.3, 0.5);
            })
            .unwrap(),
        // The fused map read as rays or as a patch, and the planner on it.
        SimConfig::default()
            .edited(|d| d.sensors.state = StateType::LidarMap)
            .unwrap(),
        SimConfig::default()
            .edited(|d| {
                d.sensors.state = StateType::LidarMapWaypoint;
                d.sensors.map_view = MapView::Patch;
            })
            .unwrap(),
    ]
    .map(|config| (config, LevelSource::Generated));
    // Obstacles moving: drawn on generated levels at every reset, and a level's own.
    // A level with conditions of its own, a curriculum's design, latency included, flown
    // with the airframe drawn every episode.
    let designed_level = room(&[Obstacle::still(Vec2::new(300.0, 250.0), Vec2::splat(32.0))])
        .with_conditions(&quadseek_sim::ConditionsConfig {
            wind_mean_x: 0.4,
            lidar_noise: 2.0,
            observation_latency: 4,
            obstacle_motion: 0.5,
            ..Default::default()
        })
        .unwrap();
    let airframe_drawn = SimConfig::default()
        .edited(|d| {
            d.motion.dynamics = quadseek_sim::Dynamics::Quadrotor;
            (d.randomised.dr_mass, d.randomised.dr_action_latency) = (0.3, 2);
        })
        .unwrap();
    let moving_cases = [
        (moving_obstacles.clone(), LevelSource::Generated),
        (moving_obstacles, moving_level),
        (airframe_drawn, LevelSource::Level(designed_level)),
    ];
    for (config, source) in cases.into_iter().chain(moving_cases) {
        let mut env = VecEnv::for_source(&config, &source, 32, 9).unwrap();
        let mut buffers = VecBuffers::for_env(&env);
        let mut actions = vec![0u32; 32];
        let mut step = |t: u32, env: &mut VecEnv, buffers: &mut VecBuffers| {
            for (i, a) in actions.iter_mut().enumerate() {
                *a = (t.wrapping_mul(2654435761) >> 7).wrapping_add(i as u32 * 7) % 12;
            }
            env.step(&actions, buffers.step_buffers()).unwrap();
            buffers.infos.iter().filter(|i| i.outcome.done()).count()
        };
        // Warm-up: every buffer reaches its working size.
        for t in 0..2_000 {
            step(t, &mut env, &mut buffers);
        }
        let before = allocations();
        let mut episodes = 0;
        for t in 2_000..12_000 {
            episodes += step(t, &mut env, &mut buffers);
        }
        let made = allocations() - before;
        assert!(
            episodes > 1_000,
            "auto-reset was exercised ({episodes} episodes)"
        );
        assert_eq!(made, 0, "{made} allocations in 320,000 steps");
    }
}
