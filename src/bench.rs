//! `quadseek bench sim|lidar`: the throughput figures recorded in BENCHMARKS.md.

use std::time::Instant;

use anyhow::{Result, bail};
use clap::{Args, Subcommand};
use glam::Vec2;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg32;

use candle_core::{Device, Tensor};
use quadseek_learn::agent::mlp::Mlp;
use quadseek_learn::agent::{
    Algorithm, Budget, Control, Recurrent, RunConfig, TrainConfig, Trainer,
};
use quadseek_sim::level::generate;
use quadseek_sim::lidar::{Lidar, reference_scan};
use quadseek_sim::world::Nearby;
use quadseek_sim::{
    Actions, CONTINUOUS_ACTION_DIMS, LevelSource, SimConfig, VecBuffers, VecEnv, derive_seed,
};

use super::sim_args::SimArgs;

#[derive(Subcommand, Debug)]
pub enum BenchCommand {
    /// Random actions with auto-reset; the last line is `steps_per_s: N`.
    Sim(SimBench),
    /// The hand-written lidar against one parry2d ray cast per shape, on the same poses.
    Lidar(LidarBench),
    /// Choosing actions: candle's forward pass against the hand-written one, same weights.
    Policy(PolicyBench),
    /// The full training loop (stepping, acting, forward, backward, optimiser); the last
    /// line is `steps_per_s: N`.
    Train(TrainBench),
    /// Frame times of the app (UI pass, scene, GPU render) on a large world, offscreen.
    #[cfg(feature = "app")]
    Frame(FrameBench),
}

#[cfg(feature = "app")]
#[derive(Args, Debug)]
pub struct FrameBench {
    #[arg(long, default_value_t = 4000.0)]
    pub width: f32,
    #[arg(long, default_value_t = 3200.0)]
    pub height: f32,
    #[arg(long, default_value_t = 1000)]
    pub obstacles: usize,
    /// Frame size in pixels.
    #[arg(long, default_value_t = 1440)]
    pub frame_width: u32,
    #[arg(long, default_value_t = 900)]
    pub frame_height: u32,
    #[arg(long, default_value_t = 100)]
    pub frames: usize,
    #[arg(long, default_value = "auto")]
    pub adapter: quadseek_app::AdapterChoice,
}

#[derive(Args, Debug)]
pub struct PolicyBench {
    /// Observations per batch.
    #[arg(long, default_value_t = 256)]
    pub batch: usize,
    /// Hidden layer widths, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "32")]
    pub hidden: Vec<usize>,
    #[arg(long, default_value_t = 2000)]
    pub iterations: usize,
}

#[derive(Args, Debug)]
pub struct TrainBench {
    #[command(flatten)]
    pub sim: SimArgs,
    #[arg(long, default_value = "ppo")]
    pub algo: Algorithm,
    #[arg(long, default_value_t = 2_000_000)]
    pub env_steps: u64,
    /// Hidden layer widths, comma-separated (default: the thesis's 32).
    #[arg(long, value_delimiter = ',')]
    pub hidden: Option<Vec<usize>>,
    /// Also train this recurrent agent (e.g. `gru:64`), alternating with the feedforward
    /// one for `--rounds` rounds, and report both medians and their ratio.
    #[arg(long, value_name = "gru:UNITS")]
    pub recurrent: Option<Recurrent>,
    /// Worker threads, comma-separated to compare counts (e.g. `1,2`): every count is
    /// trained in each round, and the medians' ratio to the first count is reported
    /// (default: one per core).
    #[arg(long, value_delimiter = ',')]
    pub threads: Option<Vec<usize>>,
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
    pub rounds: u32,
}

#[derive(Args, Debug)]
pub struct SimBench {
    #[command(flatten)]
    pub sim: SimArgs,
    /// Environments in total (split evenly over the threads).
    #[arg(long, default_value_t = 256)]
    pub envs: usize,
    /// Environment steps in total.
    #[arg(long, default_value_t = 10_000_000)]
    pub steps: u64,
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

#[derive(Args, Debug)]
pub struct LidarBench {
    #[command(flatten)]
    pub sim: SimArgs,
    /// Scans per implementation.
    #[arg(long, default_value_t = 200_000)]
    pub scans: usize,
}

pub fn run(command: BenchCommand) -> Result<()> {
    match command {
        BenchCommand::Sim(args) => bench_sim(&args),
        BenchCommand::Lidar(args) => bench_lidar(&args),
        BenchCommand::Policy(args) => bench_policy(&args),
        BenchCommand::Train(args) => bench_train(&args),
        #[cfg(feature = "app")]
        BenchCommand::Frame(args) => bench_frame(&args),
    }
}

/// Counts from one worker thread.
struct Worker {
    steps: u64,
    episodes: u64,
}

fn bench_sim(args: &SimBench) -> Result<()> {
    if args.steps == 0 {
        bail!("--steps must be at least 1");
    }
    if args.threads == 0 || args.envs < args.threads {
        bail!(
            "--threads must be at least 1 and at most --envs ({} threads, {} envs)",
            args.threads,
            args.envs
        );
    }
    let config = args.sim.single_config()?;
    println!(
        "world: {}×{}, {} obstacles, {} rays, lidar range {}",
        config.generator().width,
        config.generator().height,
        config.generator().obstacles,
        config.sensors().rays,
        config.sensors().lidar_range
    );
    println!(
        "threads: {}, envs: {}, steps: {}",
        args.threads, args.envs, args.steps
    );
    let mut workers = Vec::with_capacity(args.threads);
    for t in 0..args.threads {
        let envs = args.envs / args.threads + usize::from(t < args.envs % args.threads);
        let steps = args.steps / args.threads as u64;
        let env = VecEnv::for_source(
            &config,
            &LevelSource::Generated,
            envs,
            derive_seed(args.seed, t as u64),
        )?;
        workers.push((env, steps));
    }
    let start = Instant::now();
    let results: Vec<Result<Worker>> = std::thread::scope(|scope| {
        let handles: Vec<_> = workers
            .into_iter()
            .enumerate()
            .map(|(t, (env, steps))| scope.spawn(move || run_worker(env, steps, t as u64)))
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("bench worker panicked"))
            .collect()
    });
    let elapsed = start.elapsed().as_secs_f64();
    let (mut steps, mut episodes) = (0, 0);
    for r in results {
        let w = r?;
        steps += w.steps;
        episodes += w.episodes;
    }
    println!(
        "episodes: {episodes} (mean length {:.1} steps)",
        steps as f64 / episodes.max(1) as f64
    );
    println!("elapsed_s: {elapsed:.3}");
    println!("ns_per_step: {:.1}", elapsed * 1e9 / steps as f64);
    println!("steps_per_s: {:.0}", steps as f64 / elapsed);
    Ok(())
}

/// Steps `env` with uniformly random actions (indices, or set-points in [−1, 1]³).
fn run_worker(mut env: VecEnv, steps: u64, stream: u64) -> Result<Worker> {
    let mut buffers = VecBuffers::for_env(&env);
    let config = env.envs()[0].config();
    let (kind, actions_count) = (
        config.rules().actions,
        config.rules().action_set.len() as u32,
    );
    let mut rng = Pcg32::seed_from_u64(stream);
    let mut actions = vec![0u32; env.num_envs()];
    let mut set_points = vec![0.0f32; env.num_envs() * CONTINUOUS_ACTION_DIMS];
    let n = env.num_envs() as u64;
    let iterations = steps.div_ceil(n);
    let mut episodes = 0;
    for _ in 0..iterations {
        match kind {
            Actions::Discrete => {
                for a in &mut actions {
                    *a = rng.random_range(0..actions_count);
                }
                env.step(&actions, buffers.step_buffers())?;
            }
            Actions::Continuous => {
                for v in &mut set_points {
                    *v = rng.random_range(-1.0..=1.0);
                }
                env.step_continuous(&set_points, buffers.step_buffers())?;
            }
        }
        episodes += buffers.infos.iter().filter(|i| i.outcome.done()).count() as u64;
    }
    Ok(Worker {
        steps: iterations * n,
        episodes,
    })
}

fn bench_lidar(args: &LidarBench) -> Result<()> {
    if args.scans == 0 {
        bail!("--scans must be at least 1");
    }
    let config: SimConfig = args.sim.single_config()?;
    let level = generate(&config, 0)?;
    let world = Vec2::new(level.width(), level.height());
    let mut rng = Pcg32::seed_from_u64(1);
    let half = config.object_size() / 2.0;
    let poses: Vec<(Vec2, f32)> = (0..1024)
        .map(|_| {
            let p = Vec2::new(
                rng.random_range(half..world.x - half),
                rng.random_range(half..world.y - half),
            );
            (p, rng.random_range(0.0..360.0))
        })
        .collect();
    println!(
        "world: {}×{}, {} obstacles, {} rays, {} scans each",
        level.width(),
        level.height(),
        config.generator().obstacles,
        config.sensors().rays,
        args.scans
    );

    let mut lidar = Lidar::new(
        config.sensors().rays,
        config.sensors().lidar_range,
        config.lidar_margin(),
    );
    let nearby = Nearby::from_obstacles(level.obstacles());
    let mut checksum = 0.0f32;
    let start = Instant::now();
    for i in 0..args.scans {
        let (p, angle) = poses[i % poses.len()];
        let (sin, cos) = angle.to_radians().sin_cos();
        lidar.scan(p, cos, sin, world, &nearby);
        checksum += lidar.readings()[0];
    }
    let hand = start.elapsed().as_secs_f64() / args.scans as f64;

    let start = Instant::now();
    for i in 0..args.scans {
        let (p, angle) = poses[i % poses.len()];
        let r = reference_scan(
            config.sensors().rays,
            config.sensors().lidar_range,
            config.lidar_margin(),
            p,
            angle,
            world,
            level.obstacles(),
        );
        checksum -= r[0];
    }
    let parry = start.elapsed().as_secs_f64() / args.scans as f64;
    println!("checksum (≈0 when both agree): {checksum:.3}");
    println!("hand_written_ns_per_scan: {:.1}", hand * 1e9);
    println!("parry2d_ns_per_scan: {:.1}", parry * 1e9);
    println!("speedup: {:.2}", parry / hand);
    Ok(())
}

fn bench_policy(args: &PolicyBench) -> Result<()> {
    if args.batch == 0 || args.iterations == 0 || args.hidden.contains(&0) {
        bail!("--batch, --iterations and every --hidden width must be at least 1");
    }
    let widths: Vec<usize> = std::iter::once(12)
        .chain(args.hidden.iter().copied())
        .chain(std::iter::once(12))
        .collect();
    let net = Mlp::init(&widths, 1.0, &mut quadseek_sim::rng_from_seed(0))?;
    let mut weights = net.weights()?;
    let mut rng = Pcg32::seed_from_u64(2);
    let obs: Vec<f32> = (0..args.batch * 12)
        .map(|_| rng.random_range(0.0..1.0))
        .collect();
    println!(
        "network {widths:?}, batch {}, {} iterations",
        args.batch, args.iterations
    );

    let mut checksum = 0.0f32;
    let start = Instant::now();
    for _ in 0..args.iterations {
        let x = Tensor::from_slice(&obs, (args.batch, 12), &Device::Cpu)?;
        let out = net.forward(&x)?.to_vec2::<f32>()?;
        checksum += out[0][0];
    }
    let candle = start.elapsed().as_secs_f64() / (args.iterations * args.batch) as f64;

    let mut out = [0.0f32; 12];
    let start = Instant::now();
    for _ in 0..args.iterations {
        for row in obs.chunks_exact(12) {
            weights.forward(row, &mut out);
        }
        checksum -= out[0];
    }
    let hand = start.elapsed().as_secs_f64() / (args.iterations * args.batch) as f64;
    println!("checksum: {checksum:.3}");
    println!("candle_ns_per_observation: {:.1}", candle * 1e9);
    println!("hand_written_ns_per_observation: {:.1}", hand * 1e9);
    println!("speedup: {:.2}", candle / hand);
    Ok(())
}

fn bench_train(args: &TrainBench) -> Result<()> {
    let sim = args.sim.single_config()?;
    let mut train = quadseek_learn::agent::TrainConfigDraft::defaults(args.algo);
    if let Some(h) = &args.hidden {
        train.hidden = h.clone();
    }
    let train = train.build()?;
    println!(
        "{} on {}×{}, {} obstacles, hidden {:?}, {} envs × {} steps per update",
        args.algo,
        sim.generator().width,
        sim.generator().height,
        sim.generator().obstacles,
        train.hidden,
        train.envs,
        train.rollout_steps
    );
    let counts = args.threads.clone().unwrap_or_else(|| vec![train.threads]);
    let agents: Vec<(String, Option<Recurrent>)> = std::iter::once(("feedforward".into(), None))
        .chain(args.recurrent.map(|r| (r.to_string(), Some(r))))
        .collect();
    // Every variant: each agent at each thread count.
    let mut variants = Vec::new();
    for &threads in &counts {
        for (name, recurrent) in &agents {
            let config = train.edited(|t| {
                t.threads = threads;
                t.recurrent = *recurrent;
            })?;
            variants.push((format!("{name} at {threads} threads"), config, Vec::new()));
        }
    }
    if let [(_, config, _)] = &variants[..] {
        let steps_per_s = train_steps_per_s(&sim, config, args.env_steps)?;
        println!("steps_per_s: {steps_per_s:.0}");
        return Ok(());
    }
    // Alternated, so every variant sees the same load on shared cores.
    for round in 1..=args.rounds {
        for (name, config, rates) in &mut variants {
            rates.push(train_steps_per_s(&sim, config, args.env_steps)?);
            println!(
                "round {round}: {name}: {:.0} steps/s",
                rates.last().unwrap_or(&0.0)
            );
        }
    }
    let medians: Vec<f64> = variants.iter_mut().map(|(_, _, r)| median(r)).collect();
    for ((name, _, _), m) in variants.iter().zip(&medians) {
        println!("median: {name}: {m:.0} steps/s");
    }
    let per_count = agents.len();
    for (a, (name, _)) in agents.iter().enumerate() {
        for (c, threads) in counts.iter().enumerate().skip(1) {
            let ratio = medians[c * per_count + a] / medians[a];
            println!("{name}_threads_{threads}_over_{}: {ratio:.3}", counts[0]);
        }
    }
    if per_count == 2 {
        let last = medians.len() - 2;
        let ratio = medians[last + 1] / medians[last];
        println!("recurrent_over_feedforward: {ratio:.3}");
    }
    Ok(())
}

/// The middle value (the upper of the two middle ones for an even count).
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Trains a fresh run of `train` for `env_steps` steps in a scratch folder; its steps/s.
fn train_steps_per_s(sim: &SimConfig, train: &TrainConfig, env_steps: u64) -> Result<f64> {
    let dir = std::env::temp_dir().join(format!("quadseek-bench-train-{}", std::process::id()));
    let run = RunConfig::new(0, LevelSource::Generated, sim.clone(), train.clone())?;
    let mut trainer = Trainer::new(run, &dir)?;
    let start = Instant::now();
    let budget = Budget {
        env_steps: Some(env_steps),
        ..Budget::default()
    };
    let last = trainer.train(budget, &mut |_: &quadseek_learn::agent::MetricsRow| {
        Control::Continue
    })?;
    let elapsed = start.elapsed().as_secs_f64();
    let _ = std::fs::remove_dir_all(&dir);
    println!(
        "updates: {}, env steps: {}, elapsed_s: {elapsed:.2}",
        last.update, last.env_steps
    );
    Ok(last.env_steps as f64 / elapsed)
}

/// One app frame per iteration, the drone stepping forward each frame so rays and trail
/// change. Timed apart: building the world's scene, drawing the world alone (upload, draw,
/// read-back), the egui pass of the whole app (which builds the scene again), and the whole
/// frame (pass, tessellation, upload, drawing, read-back). egui renders with the window's
/// options, not the predictable filtering of snapshots. The read-back is extra work a
/// window does not do, so the GPU figures are an upper bound of a windowed frame on the
/// same adapter.
#[cfg(feature = "app")]
fn bench_frame(args: &FrameBench) -> Result<()> {
    use anyhow::Context as _;
    use quadseek_app::scene::{Layers, Scene};
    use quadseek_app::{Offscreen, Sandbox, SandboxApp};
    use quadseek_sim::SimConfig;
    if args.frames == 0 {
        bail!("--frames must be at least 1");
    }
    let config = SimConfig::default()
        .edited(|d| {
            d.generator.width = args.width;
            d.generator.height = args.height;
            d.generator.obstacles = args.obstacles;
        })
        .unwrap();
    let offscreen = Offscreen::with_options(args.adapter, egui_wgpu::RendererOptions::default())?;
    println!("adapter: {}", offscreen.adapter());
    let mut app = SandboxApp::new(Sandbox::new(config, 0)?);
    let ctx = egui::Context::default();
    let (w, h) = (args.frame_width, args.frame_height);
    offscreen.render_ui(&ctx, w, h, 1.0, 3, |ui| app.ui(ui))?;
    let mut ui_ms = Vec::with_capacity(args.frames);
    let mut frame_ms = Vec::with_capacity(args.frames);
    let mut world_ms = Vec::with_capacity(args.frames);
    let mut scene_ms = Vec::with_capacity(args.frames);
    for _ in 0..args.frames {
        app.sandbox.step(quadseek_sim::Action::Index(2))?; // thesis action 2: forward
        let start = Instant::now();
        let scene = Scene::of_env(
            app.sandbox.env(),
            &app.sandbox.trail,
            None,
            Layers::default(),
        );
        scene_ms.push(start.elapsed().as_secs_f64() * 1e3);
        let start = Instant::now();
        offscreen.render_world(&scene, None, w, h)?;
        world_ms.push(start.elapsed().as_secs_f64() * 1e3);
        let start = Instant::now();
        offscreen.run_frames(&ctx, w, h, 1.0, 1, |ui| app.ui(ui));
        ui_ms.push(start.elapsed().as_secs_f64() * 1e3);
        let start = Instant::now();
        offscreen.render_ui(&ctx, w, h, 1.0, 1, |ui| app.ui(ui))?;
        frame_ms.push(start.elapsed().as_secs_f64() * 1e3);
    }
    // Editing: the same frames in edit mode, an obstacle dragged back and forth, so that
    // every frame re-installs the level, asks for its A* check (answered on the watch's
    // thread) and draws the handles.
    app.set_editing(true);
    offscreen.run_frames(&ctx, w, h, 1.0, 1, |ui| app.ui(ui));
    let (grab, nudge) = movable_obstacle(
        app.sandbox.env().level(),
        app.sandbox.env().config().object_size(),
    )
    .context("no obstacle of this level can be dragged 8 px: give it more room")?;
    let editor = &mut app.workshop.editor;
    editor.snap = false;
    editor.press(grab, 1.0);
    let mut edit_ui_ms = Vec::with_capacity(args.frames);
    let mut edit_frame_ms = Vec::with_capacity(args.frames);
    for frame in 0..args.frames {
        let to = if frame % 2 == 0 { grab + nudge } else { grab };
        app.workshop.editor.drag_to(to);
        let start = Instant::now();
        offscreen.run_frames(&ctx, w, h, 1.0, 1, |ui| app.ui(ui));
        edit_ui_ms.push(start.elapsed().as_secs_f64() * 1e3);
        app.workshop
            .editor
            .drag_to(if frame % 2 == 0 { grab } else { grab + nudge });
        let start = Instant::now();
        offscreen.render_ui(&ctx, w, h, 1.0, 1, |ui| app.ui(ui))?;
        edit_frame_ms.push(start.elapsed().as_secs_f64() * 1e3);
    }
    let edits = app.workshop.editor.revision();
    if edits < args.frames as u64 {
        bail!(
            "only {edits} of the {} drags were accepted",
            2 * args.frames
        );
    }
    println!(
        "world {}x{} with {} obstacles, frame {w}x{h}, {} frames",
        args.width, args.height, args.obstacles, args.frames
    );
    println!("scene_ms_median: {:.3}", median(&mut scene_ms));
    println!("world_render_ms_median: {:.2}", median(&mut world_ms));
    println!("ui_pass_ms_median: {:.2}", median(&mut ui_ms));
    println!("frame_ms_median: {:.2}", median(&mut frame_ms));
    println!("edit_ui_pass_ms_median: {:.2}", median(&mut edit_ui_ms));
    println!("edit_frame_ms_median: {:.2}", median(&mut edit_frame_ms));
    Ok(())
}

/// The centre of an obstacle of `level` that can move 8 px along x or y and stay valid,
/// and that move.
#[cfg(feature = "app")]
fn movable_obstacle(level: &quadseek_sim::Level, object_size: f32) -> Option<(Vec2, Vec2)> {
    let nudges = [
        Vec2::new(8.0, 0.0),
        Vec2::new(0.0, 8.0),
        Vec2::new(-8.0, 0.0),
    ];
    (0..level.obstacles().len()).find_map(|i| {
        nudges.into_iter().find_map(|nudge| {
            let mut moved = level.to_draft();
            moved.obstacles[i].x += nudge.x;
            moved.obstacles[i].y += nudge.y;
            let o = &level.obstacles()[i];
            moved
                .build_for(object_size)
                .is_ok()
                .then(|| (Vec2::new(o.x, o.y), nudge))
        })
    })
}
