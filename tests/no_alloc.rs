//! Stepping a `VecEnv`, auto-resets and level regeneration included, allocates nothing once
//! its buffers have grown to size. A counting global allocator checks it.

use quadseek_sim::alloc_count::{Counting, allocations};
use quadseek_sim::{LevelSource, SimConfig, VecBuffers, VecEnv};

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn stepping_allocates_nothing() {
    for config in [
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
    ] {
        let mut env = VecEnv::for_source(&config, &LevelSource::Generated, 32, 9).unwrap();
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
