//! `quadseek render` (one offscreen image of a level, optionally with a policy flying it and
//! the app's panels around it) and `quadseek screenshots` (the README's images).

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use clap::Args;
use image::ImageEncoder;

use quadseek_app::race::Entrant;
use quadseek_app::scene::{Layers, Scene};
use quadseek_app::ui::{RunKind, Tab};
use quadseek_app::{AdapterChoice, Offscreen, Sandbox, SandboxApp};
use quadseek_learn::agent::ActionMode;
use quadseek_learn::ued::Method;
use quadseek_sim::config::{MapView, StateType};
use quadseek_sim::{EnvPreset, Level, SimConfig};

use super::sim_args::SimArgs;

#[derive(Args, Debug)]
pub struct RenderArgs {
    #[command(flatten)]
    pub sim: SimArgs,
    /// A level file to draw instead of a generated one.
    #[arg(long, value_name = "FILE")]
    pub level: Option<PathBuf>,
    /// Seed of the generated level (and of sampled actions).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// A training run whose policy flies the level first.
    #[arg(long, value_name = "DIR")]
    pub policy: Option<PathBuf>,
    /// Policy steps before the image is taken (stops early when the episode ends).
    #[arg(long, default_value_t = 0, requires = "policy")]
    pub steps: u32,
    /// greedy or sample.
    #[arg(long, default_value = "greedy")]
    pub mode: ActionMode,
    /// Image size in pixels, WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x800", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Draw the whole app (panels included), not only the world.
    #[arg(long)]
    pub with_panel: bool,
    /// Overlay the A* path from the start to the target.
    #[arg(long)]
    pub path: bool,
    /// Which adapter renders: auto (a software rasteriser if present), vulkan, gl or gpu.
    #[arg(long, default_value = "auto")]
    pub adapter: AdapterChoice,
    /// Output PNG.
    #[arg(long)]
    pub out: PathBuf,
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("size: expected WIDTHxHEIGHT such as 1280x800, got `{s}`"))?;
    let parse = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|n| (16..=8192).contains(n))
            .ok_or_else(|| format!("size: `{v}` is not a whole number of pixels in 16..=8192"))
    };
    Ok((parse(w)?, parse(h)?))
}

pub fn run(args: RenderArgs) -> Result<()> {
    let mut sandbox = match &args.level {
        Some(path) => {
            let sim = args.sim.config()?;
            let level = Level::load(path, sim.object_size())?;
            let mut sandbox = Sandbox::new(level.config_for(&sim)?, args.seed)?;
            sandbox.load_level(level)?;
            sandbox
        }
        None => Sandbox::new(args.sim.single_config()?, args.seed)?,
    };
    if let Some(dir) = &args.policy {
        let note = sandbox.load_policy(dir)?;
        eprintln!("{note}");
        fly(&mut sandbox, args.mode, args.steps)?;
    }
    let offscreen = Offscreen::new(args.adapter)?;
    eprintln!("adapter: {}", offscreen.adapter());
    let (width, height) = args.size;
    let image = if args.with_panel {
        let mut app = SandboxApp::new(sandbox);
        app.layers.path = args.path;
        app.tab = if args.policy.is_some() {
            Tab::Flight
        } else {
            Tab::Simulation
        };
        render_app(&offscreen, &mut app, width, height)?
    } else {
        let layers = Layers {
            path: args.path,
            ..Layers::default()
        };
        let path = if args.path {
            sandbox.path().map(<[_]>::to_vec)
        } else {
            None
        };
        let scene = Scene::of_env(sandbox.env(), &sandbox.trail, path.as_deref(), layers);
        offscreen.render_world(&scene, None, width, height)?
    };
    save_png(&image, &args.out)?;
    println!("wrote {}", args.out.display());
    Ok(())
}

/// Up to `steps` policy steps in the current episode.
fn fly(sandbox: &mut Sandbox, mode: ActionMode, steps: u32) -> Result<()> {
    if let quadseek_app::sandbox::Pilot::Policy(p) = &mut sandbox.pilot {
        p.mode = mode;
    }
    sandbox.auto_reset = false;
    for _ in 0..steps {
        if sandbox.policy_step()?.is_none() {
            break;
        }
    }
    Ok(())
}

fn render_app(
    offscreen: &Offscreen,
    app: &mut SandboxApp,
    width: u32,
    height: u32,
) -> Result<image::RgbaImage> {
    let ctx = egui::Context::default();
    Ok(offscreen.render_ui(&ctx, width, height, 1.0, 3, |ui| app.ui(ui))?)
}

/// Encodes in memory and writes atomically.
pub fn save_png(image: &image::RgbaImage, path: &Path) -> Result<()> {
    let mut encoded = Vec::new();
    image::codecs::png::PngEncoder::new(&mut encoded).write_image(
        image.as_raw(),
        image.width(),
        image.height(),
        image::ColorType::Rgba8,
    )?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    Ok(quadseek_learn::fsutil::write_file(path, &encoded)?)
}

#[derive(Args, Debug)]
pub struct ScreenshotsArgs {
    /// Folder for the PNGs.
    #[arg(long, default_value = "screenshots")]
    pub out: PathBuf,
    /// The policy shown flying a hand-designed level.
    #[arg(long, default_value = "assets/policies/ppo_grid")]
    pub policy: PathBuf,
    /// Env steps of the short live-training run shown in `training.png`.
    #[arg(long, default_value_t = 300_000)]
    pub training_steps: u64,
    #[arg(long, default_value = "auto")]
    pub adapter: AdapterChoice,
}

const SCREEN: (u32, u32) = (1440, 900);

/// Regenerates every image of `screenshots/`.
pub fn screenshots(args: ScreenshotsArgs) -> Result<()> {
    let offscreen = Offscreen::new(args.adapter)?;
    eprintln!("adapter: {}", offscreen.adapter());
    let (w, h) = SCREEN;
    let write = |name: &str, image: &image::RgbaImage| -> Result<()> {
        let path = args.out.join(name);
        save_png(image, &path)?;
        println!("wrote {}", path.display());
        Ok(())
    };

    // The world with its rays, env 3.3, a policy part-way through an episode.
    let mut sandbox = Sandbox::new(SimConfig::for_preset(EnvPreset::ENV_3_3), 5)?;
    sandbox.load_policy(&args.policy)?;
    fly(&mut sandbox, ActionMode::Greedy, 30)?;
    let scene = Scene::of_env(sandbox.env(), &sandbox.trail, None, Layers::default());
    write(
        "world_rays.png",
        &offscreen.render_world(&scene, None, 1280, 1024)?,
    )?;

    // The panel: every simulation parameter, the live readings.
    let mut app = SandboxApp::new(Sandbox::new(SimConfig::default(), 7)?);
    write("panel.png", &render_app(&offscreen, &mut app, w, h)?)?;

    // A policy flying a hand-designed level, with the A* path and action probabilities.
    let mut sandbox = Sandbox::new(SimConfig::default(), 0)?;
    sandbox.load_policy(&args.policy)?;
    sandbox.load_level_file(Path::new("assets/levels/zigzag.json"))?;
    fly(&mut sandbox, ActionMode::Greedy, 90)?;
    let mut app = SandboxApp::new(sandbox);
    app.tab = Tab::Flight;
    app.layers.path = true;
    write("policy_level.png", &render_app(&offscreen, &mut app, w, h)?)?;

    // The planner flying the U-trap on what it has sensed: its fused map and its plan; the
    // Readings draw the env's own map as the `--map-view patch` policy reads it.
    let patch = SimConfig::default().edited(|d| {
        d.sensors.state = StateType::LidarMap;
        d.sensors.map_view = MapView::Patch;
    })?;
    let mut sandbox = Sandbox::new(patch, 0)?;
    sandbox.load_level_file(Path::new("assets/levels/u_trap.json"))?;
    sandbox.auto_reset = false;
    sandbox.fly_planner()?;
    for _ in 0..40 {
        sandbox.policy_step()?;
    }
    let mut app = SandboxApp::new(sandbox);
    app.tab = Tab::Flight;
    app.layers.map = true;
    write("planner_map.png", &render_app(&offscreen, &mut app, w, h)?)?;

    // The workshop: the dead end of `u_trap.json` being edited, its back wall selected,
    // the live A* path around it.
    let mut app = SandboxApp::new(Sandbox::new(SimConfig::default(), 0)?);
    app.sandbox
        .load_level_file(Path::new("assets/levels/u_trap.json"))?;
    app.tab = Tab::Level;
    app.set_editing(true);
    app.workshop.name = "u_trap_wide".to_owned();
    app.workshop.editor.selected = Some(0);
    let ctx = egui::Context::default();
    offscreen.run_frames(&ctx, w, h, 1.0, 1, |ui| app.ui(ui));
    if !app.workshop.watch.wait(Duration::from_secs(60)) {
        bail!("the A* check of u_trap.json did not answer");
    }
    write(
        "workshop.png",
        &offscreen.render_ui(&ctx, w, h, 1.0, 2, |ui| app.ui(ui))?,
    )?;

    // A race on it: the bundled policy (blue) against the oracle (teal), part-way.
    app.set_editing(false);
    app.workshop.entrants = [
        Entrant::Policy(args.policy.display().to_string()),
        Entrant::Oracle,
    ];
    app.workshop.start_race(&app.sandbox)?;
    app.workshop.race_playback.playing = false;
    if let Some(race) = &mut app.workshop.race {
        for _ in 0..60 {
            race.step()?;
        }
    }
    write("race.png", &render_app(&offscreen, &mut app, w, h)?)?;

    // The same level sent to a PLR⊥ run training in the background: the Training tab's
    // buffer view with what became of it.
    app.workshop.race = None;
    let plr_dir =
        std::env::temp_dir().join(format!("quadseek-screenshots-plr-{}", std::process::id()));
    app.tab = Tab::Training;
    app.training.watch_live = false;
    app.training.form.kind = RunKind::Ued(Method::Plr);
    app.training.form.million_steps = args.training_steps as f64 / 1e6;
    app.training.form.out_dir = plr_dir.display().to_string();
    app.start_job();
    if app.training.job.is_none() {
        bail!("the PLR run did not start: {}", app.training.status);
    }
    app.send_to_curriculum();
    // A context of its own: the renderer holds one font atlas, the last context's.
    let ctx = egui::Context::default();
    frames_while_running(&offscreen, &ctx, &mut app, |app| {
        app.training
            .curriculum
            .as_ref()
            .is_some_and(|view| !view.verdicts.is_empty() && view.size >= 40)
    });
    if app.training.curriculum.is_none() {
        bail!("the PLR run showed no buffer: {}", app.training.status);
    }
    write(
        "curriculum.png",
        &offscreen.render_ui(&ctx, w, h, 1.0, 2, |ui| app.ui(ui))?,
    )?;
    app.training.job = None;
    let _ = std::fs::remove_dir_all(&plr_dir);

    // Live training: a short PPO run on env 2.2 started from the training tab.
    let run_dir = std::env::temp_dir().join(format!("quadseek-screenshots-{}", std::process::id()));
    let mut app = SandboxApp::new(Sandbox::new(SimConfig::default(), 1)?);
    app.tab = Tab::Training;
    app.training.form.million_steps = args.training_steps as f64 / 1e6;
    app.training.form.out_dir = run_dir.display().to_string();
    app.start_job();
    if app.training.job.is_none() {
        bail!("the training run did not start: {}", app.training.status);
    }
    let ctx = egui::Context::default();
    // Taken while the run is still going, most of the way through.
    let almost = args.training_steps * 4 / 5;
    frames_while_running(&offscreen, &ctx, &mut app, |app| {
        app.training
            .metrics
            .last()
            .is_some_and(|r| r.env_steps >= almost)
    });
    if app.training.metrics.is_empty() {
        bail!("the training run reported nothing: {}", app.training.status);
    }
    write(
        "training.png",
        &offscreen.render_ui(&ctx, w, h, 1.0, 2, |ui| app.ui(ui))?,
    )?;
    app.training.job = None; // stops and joins the run
    let _ = std::fs::remove_dir_all(&run_dir);
    Ok(())
}

/// Frames of `app`, 30 ms apart, while its background run goes, until `ready` says so
/// (or ten minutes have passed).
fn frames_while_running(
    offscreen: &Offscreen,
    ctx: &egui::Context,
    app: &mut SandboxApp,
    ready: impl Fn(&SandboxApp) -> bool,
) {
    let (w, h) = SCREEN;
    let deadline = Instant::now() + Duration::from_secs(600);
    while app.training.job.is_some() && Instant::now() < deadline && !ready(app) {
        offscreen.run_frames(ctx, w, h, 1.0, 1, |ui| app.ui(ui));
        std::thread::sleep(Duration::from_millis(30));
    }
}
