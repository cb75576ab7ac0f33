//! The quadrotor's physics against its closed forms (`env/quadrotor.rs`'s equations), and
//! the conditions it flies in: latency, turbulence, noise and snapshots.

use quadseek_sim::{Actions, Dynamics, Env, Level, SimConfig, SimConfigDraft};

/// A quadrotor config with `edit` applied; continuous actions so that "no command" exists.
fn quadrotor(edit: impl FnOnce(&mut SimConfigDraft)) -> SimConfig {
    SimConfig::default()
        .edited(|d| {
            d.motion.dynamics = Dynamics::Quadrotor;
            d.rules.actions = Actions::Continuous;
            d.rules.max_steps = Some(100_000);
            edit(d);
        })
        .unwrap()
}

/// A world wide enough to fly in for a minute without meeting its walls.
fn wide_open() -> Level {
    Level::open(10_000.0, 10_000.0, 32.0)
        .unwrap()
        .edited(|d| {
            d.drone.x = 5_000.0;
            d.drone.y = 5_000.0;
            d.target.x = 9_900.0;
            d.target.y = 9_900.0;
        })
        .unwrap()
}

fn fly(config: SimConfig) -> Env {
    Env::from_level(config, wide_open()).unwrap()
}

const HOLD: [f32; 3] = [0.0, 0.0, 0.0];
const FULL_FORWARD: [f32; 3] = [1.0, 0.0, 0.0];
const FULL_TURN: [f32; 3] = [0.0, 0.0, 1.0];

#[test]
fn acceleration_and_yaw_rate_follow_their_first_order_step_response() {
    // No drag to speak of is needed: the lags act on the set-points, not on the velocity.
    let config = quadrotor(|_| {});
    let q = config.motion().quadrotor;
    let h = 1.0 / q.physics_hz as f32;
    let mut env = fly(config.clone());
    for k in 1..=10 {
        env.step_continuous(&FULL_FORWARD).unwrap();
        let t = (k * q.substeps()) as f32 * h;
        let expected = q.max_accel * (1.0 - (-t / q.accel_lag).exp());
        let accel = env.drone().accel;
        assert!(
            (accel.length() - expected).abs() < 1e-4 * q.max_accel,
            "t = {t}: |a| = {} against {expected}",
            accel.length()
        );
        assert!(
            accel.y.abs() < 1e-6,
            "facing +x, the push is along x: {accel}"
        );
    }
    let mut env = fly(config);
    for k in 1..=10 {
        env.step_continuous(&FULL_TURN).unwrap();
        let t = (k * q.substeps()) as f32 * h;
        let expected = q.max_yaw_rate * (1.0 - (-t / q.yaw_lag).exp());
        assert!(
            (env.drone().yaw_rate - expected).abs() < 1e-4 * q.max_yaw_rate,
            "t = {t}: ω = {} against {expected}",
            env.drone().yaw_rate
        );
        assert_eq!(
            env.drone().accel,
            glam::Vec2::ZERO,
            "turning pushes nothing"
        );
    }
}

#[test]
fn terminal_speeds_match_the_closed_form_of_the_velocity_update() {
    // In a steady wind with no command the drone drifts at the wind's speed (v_rel → 0).
    let config = quadrotor(|d| {
        d.conditions.wind_mean_x = 1.5;
        d.conditions.wind_mean_y = -0.5;
    });
    let mut env = fly(config);
    for _ in 0..600 {
        env.step_continuous(&HOLD).unwrap();
    }
    let v = env.drone().velocity;
    assert!(
        (v - glam::Vec2::new(1.5, -0.5)).length() < 1e-3,
        "drifts with the wind: {v}"
    );
    assert!((env.wind() - glam::Vec2::new(1.5, -0.5)).length() < 1e-6);

    // In calm air at full push, drag balances max_accel at the root of
    // drag_quadratic·v² + drag_linear·v = max_accel.
    let config = quadrotor(|_| {});
    let q = config.motion().quadrotor;
    let (c1, c2, a) = (q.drag_linear, q.drag_quadratic, q.max_accel);
    let closed_form = (-c1 + (c1 * c1 + 4.0 * c2 * a).sqrt()) / (2.0 * c2);
    assert!((q.terminal_airspeed() - closed_form).abs() < 1e-6);
    let mut env = fly(config);
    for _ in 0..300 {
        env.step_continuous(&FULL_FORWARD).unwrap();
    }
    let speed = env.drone().velocity.length();
    assert!(
        (speed - closed_form).abs() < 1e-3,
        "top speed {speed} against {closed_form}"
    );
    // The speed reading is a fraction of that top speed.
    let rays = env.config().sensors().rays;
    assert!((env.observation()[rays] - 1.0).abs() < 1e-3);
}

#[test]
fn a_drone_in_calm_air_with_no_command_keeps_its_position() {
    let mut env = fly(quadrotor(|_| {}));
    let start = env.drone().position;
    for _ in 0..500 {
        let step = env.step_continuous(&HOLD).unwrap();
        assert!(!step.terminated);
    }
    assert_eq!(env.drone().position, start);
    assert_eq!(env.drone().velocity, glam::Vec2::ZERO);
}

#[test]
fn latency_delays_commands_and_observations_by_exactly_their_control_steps() {
    let trace = |action_latency: u32, observation_latency: u32| {
        let mut env = fly(quadrotor(|d| {
            d.motion.quadrotor.action_latency = action_latency;
            d.conditions.observation_latency = observation_latency;
        }));
        let mut positions = Vec::new();
        let mut observations = vec![env.observation().to_vec()];
        for k in 0..20 {
            let action = if k % 7 < 3 { FULL_FORWARD } else { FULL_TURN };
            env.step_continuous(&action).unwrap();
            positions.push(env.drone().position);
            observations.push(env.observation().to_vec());
        }
        (positions, observations)
    };
    let (now, seen_now) = trace(0, 0);
    let (late, _) = trace(3, 0);
    // Nothing moves for three control steps, then the same flight three steps late.
    assert!(late[..3].iter().all(|&p| p == late[0]));
    assert_eq!(&late[3..], &now[..now.len() - 3]);
    let (_, seen_late) = trace(0, 2);
    // The policy reads the first observation until two steps have passed, then each one
    // two steps late.
    assert_eq!(seen_late[1], seen_now[0]);
    assert_eq!(seen_late[2], seen_now[0]);
    assert_eq!(&seen_late[2..], &seen_now[..seen_now.len() - 2]);
}

#[test]
fn the_same_seed_gives_the_same_turbulence_and_another_seed_does_not() {
    let config = quadrotor(|d| {
        d.conditions.wind_turbulence = 0.8;
        d.conditions.wind_correlation = 1.0;
        d.conditions.kick_probability = 0.05;
        d.conditions.kick_force = 0.5;
        d.conditions.lidar_noise = 3.0;
        d.conditions.lidar_dropout = 0.05;
        d.conditions.position_noise = 0.02;
    });
    let winds = |seed: u64| {
        let mut env = Env::new(
            config.clone(),
            quadseek_sim::LevelSource::Level(wide_open()),
            seed,
        )
        .unwrap();
        (0..50)
            .map(|_| {
                env.step_continuous(&HOLD).unwrap();
                (env.wind(), env.drone().position)
            })
            .collect::<Vec<_>>()
    };
    let first = winds(5);
    assert_eq!(first, winds(5));
    assert_ne!(first, winds(6));
    // The gust has the spread it was given: over many steps its σ is near 0.8 m/s.
    let mut env = Env::new(
        config.clone(),
        quadseek_sim::LevelSource::Level(wide_open()),
        9,
    )
    .unwrap();
    let gusts: Vec<f32> = (0..4_000)
        .map(|_| {
            env.step_continuous(&HOLD).unwrap();
            env.wind().x
        })
        .collect();
    let mean = gusts.iter().sum::<f32>() / gusts.len() as f32;
    let sd = (gusts.iter().map(|g| (g - mean).powi(2)).sum::<f32>() / gusts.len() as f32).sqrt();
    assert!((0.6..1.0).contains(&sd), "gust σ {sd}");
}

#[test]
fn a_snapshot_under_conditions_continues_the_same_flight() {
    let config = quadrotor(|d| {
        d.conditions.wind_turbulence = 0.5;
        d.conditions.lidar_noise = 2.0;
        d.conditions.lidar_spurious = 0.1;
        d.conditions.heading_noise_deg = 3.0;
        d.conditions.observation_latency = 2;
        d.motion.quadrotor.action_latency = 1;
    });
    let mut env = Env::new(
        config.clone(),
        quadseek_sim::LevelSource::Level(wide_open()),
        4,
    )
    .unwrap();
    for _ in 0..7 {
        env.step_continuous(&FULL_FORWARD).unwrap();
    }
    let snapshot = env.snapshot();
    let mut restored = Env::from_level(config.clone(), wide_open()).unwrap();
    restored.restore(&snapshot).unwrap();
    assert_eq!(restored.observation(), env.observation());
    for k in 0..20 {
        let action = if k % 2 == 0 { FULL_TURN } else { FULL_FORWARD };
        let a = env.step_continuous(&action).unwrap().obs.to_vec();
        let b = restored.step_continuous(&action).unwrap().obs.to_vec();
        assert_eq!(a, b, "step {k}");
    }
    // A kinematic env refuses it and changes nothing.
    let mut kinematic = Env::from_level(SimConfig::default(), wide_open()).unwrap();
    assert!(kinematic.restore(&snapshot).is_err());
}

#[test]
fn sensed_readings_are_noisy_while_the_exact_ones_stay() {
    let level = Level::open(250.0, 200.0, 32.0)
        .unwrap()
        .edited(|d| d.drone.y = 26.0)
        .unwrap();
    let noisy = quadrotor(|d| {
        d.rules.actions = Actions::Discrete;
        d.conditions.lidar_noise = 20.0;
        d.conditions.lidar_dropout = 0.2;
    });
    let mut env = Env::from_level(noisy, level.clone()).unwrap();
    let mut differ = 0;
    for _ in 0..20 {
        env.step(6).unwrap();
        let exact = env.lidar().readings();
        let sensed = env.sensed_readings();
        assert!(sensed.iter().all(|r| (0.0..=1.0).contains(r)));
        differ += exact.iter().zip(sensed).filter(|(a, b)| a != b).count();
        let rays = exact.len();
        assert_eq!(&env.observation()[..rays], sensed);
    }
    assert!(differ > 10, "noise and dropouts show: {differ}");
    // Exact sensors give the lidar's own readings.
    let exact = quadrotor(|d| d.rules.actions = Actions::Discrete);
    let mut env = Env::from_level(exact, level).unwrap();
    env.step(6).unwrap();
    assert_eq!(env.sensed_readings(), env.lidar().readings());
}

#[test]
fn the_wrong_kind_of_action_is_a_clear_error() {
    let mut env = fly(quadrotor(|_| {}));
    let error = env.step(2).unwrap_err().to_string();
    assert!(error.contains("continuous"), "{error}");
    assert!(env.step_continuous(&[1.0, 0.0]).is_err());
    let mut discrete = Env::from_level(SimConfig::default(), wide_open()).unwrap();
    assert!(discrete.step_continuous(&HOLD).is_err());
    let refused = SimConfig::default()
        .edited(|d| d.rules.actions = Actions::Continuous)
        .unwrap_err();
    assert_eq!(refused.field, "actions");
    let windy_point = SimConfig::default()
        .edited(|d| d.conditions.wind_mean_x = 1.0)
        .unwrap_err();
    assert_eq!(windy_point.field, "wind_mean_x");
    let slow_physics = SimConfig::default()
        .edited(|d| {
            d.motion.dynamics = Dynamics::Quadrotor;
            d.motion.quadrotor.physics_hz = 15;
        })
        .unwrap_err();
    assert_eq!(slow_physics.field, "physics_hz");
}

#[test]
fn randomised_conditions_are_drawn_anew_each_episode_and_resume_bit_for_bit() {
    let config = quadrotor(|d| {
        d.randomised.dr_wind_mean = 1.5;
        d.randomised.dr_wind_turbulence = 0.8;
        d.randomised.dr_lidar_noise = 3.0;
        d.randomised.dr_lidar_dropout = 0.05;
    });
    let source = || quadseek_sim::LevelSource::Level(wide_open());
    let mut env = Env::new(config.clone(), source(), 9).unwrap();
    let mut winds = Vec::new();
    for _ in 0..20 {
        let c = *env.conditions();
        assert!(c.wind_mean_x.hypot(c.wind_mean_y) <= 1.5);
        assert!((0.0..=0.8).contains(&c.wind_turbulence));
        assert!((0.0..=3.0).contains(&c.lidar_noise));
        assert_eq!(c.kick_probability, 0.0, "not randomised");
        winds.push(c.wind_mean_x);
        env.reset(None).unwrap();
    }
    winds.dedup();
    assert_eq!(winds.len(), 20, "every episode draws its own wind");
    // The draw is the episode's: a snapshot carries it, and the env reseeded draws again.
    for _ in 0..5 {
        env.step_continuous(&FULL_FORWARD).unwrap();
    }
    let snapshot = env.snapshot();
    let mut restored = Env::new(config.clone(), source(), 1).unwrap();
    assert_ne!(restored.conditions(), env.conditions());
    restored.restore(&snapshot).unwrap();
    assert_eq!(restored.conditions(), env.conditions());
    for k in 0..20 {
        let a = env.step_continuous(&FULL_TURN).unwrap().obs.to_vec();
        let b = restored.step_continuous(&FULL_TURN).unwrap().obs.to_vec();
        assert_eq!(a, b, "step {k}");
    }
    assert_eq!(
        Env::new(config.clone(), source(), 9).unwrap().conditions(),
        Env::new(config, source(), 9).unwrap().conditions(),
        "the same seed, the same draw"
    );
    // Without bounds the configured conditions stand, episode after episode.
    let mut calm = fly(quadrotor(|d| d.conditions.wind_mean_x = 0.5));
    calm.reset(None).unwrap();
    assert_eq!(calm.conditions(), calm.config().conditions());
}
