//! The app without a window: offscreen renders checked pixel by pixel, the panel against a
//! snapshot, keyboard flight through synthesised egui events, and background runs.
//!
//! Rendering uses Mesa's software rasterisers (lavapipe, else llvmpipe), which CI installs;
//! the adapter is printed so a failing snapshot names the rasteriser that drew it.

mod common;

use std::path::PathBuf;
use std::time::Duration;

use egui::Key;
use egui_kittest::kittest::Queryable;
use egui_kittest::{Harness, SnapshotOptions};
use glam::Vec2;

use common::{scratch, small_ppo};
use quadseek_app::camera::Camera;
use quadseek_app::runner::{Job, JobKind, JobSpec, Progress};
use quadseek_app::scene::{Layers, Scene};
use quadseek_app::ui::Tab;
use quadseek_app::{AdapterChoice, Offscreen, Sandbox, SandboxApp, gpu, offscreen};
use quadseek_learn::agent::{Algorithm, Budget, RunConfig, TrainConfig};
use quadseek_sim::config::{MapView, StateType};
use quadseek_sim::level::{DroneStart, Obstacle, TargetSpec};
use quadseek_sim::{Level, LevelDraft, LevelSource, SimConfig, Spawn};
use quadseek_telemetry::palette;

fn level() -> Level {
    LevelDraft {
        width: 250.0,
        height: 200.0,
        drone: DroneStart {
            x: 40.0,
            y: 100.0,
            angle_deg: 0.0,
        },
        target: TargetSpec { x: 210.0, y: 40.0 },
        obstacles: vec![Obstacle {
            x: 130.0,
            y: 100.0,
            w: 32.0,
            h: 32.0,
            motion: None,
        }],
        conditions: None,
    }
    .build()
    .unwrap()
}

fn sim() -> SimConfig {
    SimConfig::default()
        .edited(|d| d.sensors.lidar_range = 160.0)
        .unwrap()
}

fn offscreen() -> Offscreen {
    let o = Offscreen::new(AdapterChoice::Auto).expect("a software rasteriser (Mesa)");
    eprintln!("adapter: {}", o.adapter());
    o
}

fn close(actual: [u8; 4], expected: [f32; 4], what: &str, at: Vec2) {
    let expected = palette::to_rgba8(expected);
    let ok = actual
        .iter()
        .zip(expected)
        .take(3)
        .all(|(a, e)| (i16::from(*a) - i16::from(e)).abs() <= 3);
    assert!(ok, "{what} at {at}: got {actual:?}, expected {expected:?}");
}

#[test]
fn rendered_level_has_each_colour_where_the_level_puts_it() {
    let o = offscreen();
    let mut sandbox = Sandbox::new(sim(), 0).unwrap();
    sandbox.load_level(level()).unwrap();
    let scene = Scene::of_env(sandbox.env(), &sandbox.trail, None, Layers::default());
    let (w, h) = (500, 400);
    let view = Vec2::new(w as f32, h as f32);
    let camera = Camera::fit(scene.world, view);
    let image = o.render_world(&scene, Some(camera), w, h).unwrap();
    assert_eq!(image.dimensions(), (w, h));
    let pixel = |world: Vec2| {
        let s = camera.world_to_screen(world, view);
        image.get_pixel(s.x as u32, s.y as u32).0
    };
    let check = |world: Vec2, colour, what| close(pixel(world), colour, what, world);
    check(Vec2::new(130.0, 110.0), palette::OBSTACLE, "obstacle");
    check(Vec2::new(210.0, 40.0), palette::TARGET, "target centre");
    check(Vec2::new(40.0, 100.0), palette::DRONE, "drone body");
    check(Vec2::new(80.0, 100.0), palette::RAY, "forward ray");
    check(
        Vec2::new(114.0, 100.0),
        palette::RAY_HIT,
        "the forward ray's hit on the obstacle",
    );
    check(Vec2::new(150.0, 180.0), palette::FLOOR, "floor");
    check(Vec2::new(125.0, -3.0), palette::WALL, "top wall");
    check(
        Vec2::new(-10.0, 100.0),
        palette::OUTSIDE,
        "outside the world",
    );
}

#[test]
fn a_large_world_renders() {
    let o = offscreen();
    let config = SimConfig::default()
        .edited(|d| {
            d.generator.width = 4000.0;
            d.generator.height = 3200.0;
            d.generator.obstacles = 1000;
        })
        .unwrap();
    let sandbox = Sandbox::new(config, 1).unwrap();
    let scene = Scene::of_env(sandbox.env(), &sandbox.trail, None, Layers::default());
    assert_eq!(scene.under.len(), 1000 + 6);
    let image = o.render_world(&scene, None, 800, 640).unwrap();
    let obstacle = palette::to_rgba8(palette::OBSTACLE);
    let obstacle_pixels = image
        .pixels()
        .filter(|p| p.0.iter().zip(obstacle).all(|(a, b)| a.abs_diff(b) <= 2))
        .count();
    assert!(
        obstacle_pixels > 10_000,
        "{obstacle_pixels} obstacle pixels"
    );
}

/// A harness rendering with our own device, so the world's paint callback finds its renderer.
fn harness(app: SandboxApp, size: egui::Vec2) -> Harness<'static, SandboxApp> {
    let state =
        gpu::headless(AdapterChoice::Auto, egui_wgpu::RendererOptions::PREDICTABLE).unwrap();
    eprintln!("adapter: {}", gpu::adapter_summary(&state));
    offscreen::install_world_renderer(&state);
    Harness::builder()
        .with_size(size)
        .renderer(egui_kittest::wgpu::WgpuTestRenderer::from_render_state(
            state,
        ))
        .with_accessibility_check(false)
        .build_ui_state(|ui, app: &mut SandboxApp| app.ui(ui), app)
}

fn keyboard_app() -> SandboxApp {
    let config = sim()
        .edited(|d| {
            d.generator.spawn = Spawn::Fixed {
                x: 60.0,
                y: 100.0,
                angle_deg: 0.0,
            };
            d.generator.obstacles = 0;
            d.generator.width = 400.0;
            d.generator.height = 200.0;
        })
        .unwrap();
    let mut sandbox = Sandbox::new(config, 0).unwrap();
    let level = (sandbox.env().level())
        .edited(|d| d.target = TargetSpec { x: 360.0, y: 170.0 })
        .unwrap();
    sandbox.load_level(level).unwrap();
    SandboxApp::new(sandbox)
}

#[test]
fn keys_fly_the_drone_as_the_mapping_says() {
    let mut h = harness(keyboard_app(), egui::vec2(1100.0, 700.0));
    h.run();
    let drone = |h: &Harness<'_, SandboxApp>| *h.state().sandbox.env().drone();
    assert_eq!(drone(&h).position, Vec2::new(60.0, 100.0));

    h.key_press(Key::W);
    h.run();
    assert_eq!(
        drone(&h).position,
        Vec2::new(64.0, 100.0),
        "W flies forward one step"
    );

    h.key_press(Key::ArrowDown);
    h.run();
    assert_eq!(
        drone(&h).position,
        Vec2::new(60.0, 100.0),
        "↓ flies backward"
    );

    h.key_press(Key::A);
    h.run();
    assert_eq!(
        drone(&h).position,
        Vec2::new(60.0, 96.0),
        "A moves left (up on screen)"
    );

    h.key_press(Key::E);
    h.run();
    assert_eq!(drone(&h).angle_deg, 345.0, "E rotates clockwise");
    h.key_press(Key::Q);
    h.run();
    assert_eq!(drone(&h).angle_deg, 0.0, "Q rotates back");

    h.key_press(Key::Plus);
    h.run();
    assert_eq!(drone(&h).speed, 5.0, "+ speeds up");
    h.key_press(Key::Minus);
    h.run();
    assert_eq!(drone(&h).speed, 4.0, "- slows down");

    assert!(h.state().sandbox.trail.len() > 1);
    h.key_press(Key::R);
    h.run();
    assert_eq!(drone(&h).position, Vec2::new(60.0, 100.0), "R resets");
    assert_eq!(h.state().sandbox.trail.len(), 1);

    // Space toggles playback; with no policy loaded nothing flies.
    h.key_press(Key::Space);
    h.run();
    assert!(
        !h.state().playback.playing,
        "nothing plays without a policy"
    );
    assert!(
        h.state()
            .notice
            .as_ref()
            .unwrap()
            .text
            .contains("load a policy")
    );
}

#[test]
fn the_panel_matches_its_snapshot() {
    let app = SandboxApp::new(Sandbox::new(SimConfig::default(), 7).unwrap());
    let mut h = harness(app, egui::vec2(1280.0, 800.0));
    h.run();
    // Software rasterisers differ in the last bit of anti-aliased edges and text.
    let options = SnapshotOptions::new().threshold(1.5).max_failed_pixels(800);
    h.snapshot_options("panel_simulation", &options);
    h.state_mut().tab = Tab::Flight;
    h.run();
    h.snapshot_options("panel_flight", &options);
}

#[test]
fn a_bad_policy_file_is_a_message_in_the_panel() {
    let mut app = SandboxApp::new(Sandbox::new(SimConfig::default(), 7).unwrap());
    app.tab = Tab::Flight;
    app.policy_path = "/no/such/run".to_owned();
    let mut h = harness(app, egui::vec2(1280.0, 800.0));
    h.run();
    h.get_by_label("Load").click();
    h.run();
    let notice = h.state().notice.clone().expect("a notice");
    assert!(notice.error);
    assert!(notice.text.contains("/no/such/run"), "{}", notice.text);
}

#[test]
fn a_recurrent_policy_plays_back_with_its_memory_reset_each_episode() {
    use quadseek_app::sandbox::Pilot;
    use quadseek_learn::agent::{Control, MetricsRow, Policy, Recurrent, Trainer};
    let dir = scratch("recurrent-playback");
    let train = small_ppo()
        .edited(|t| t.recurrent = Some(Recurrent::Gru { units: 8 }))
        .unwrap();
    let run = RunConfig::new(0, LevelSource::Level(level()), sim(), train).unwrap();
    let budget = Budget {
        env_steps: Some(512),
        ..Budget::default()
    };
    Trainer::new(run, &dir)
        .unwrap()
        .train(budget, &mut |_: &MetricsRow| Control::Continue)
        .unwrap();

    let mut sandbox = Sandbox::new(sim(), 3).unwrap();
    sandbox.load_level(level()).unwrap();
    sandbox.load_policy(&dir).unwrap();
    let norm = |s: &Sandbox| match &s.pilot {
        Pilot::Policy(p) => p.policy.memory_norm().expect("a recurrent policy"),
        Pilot::Keyboard | Pilot::Planner(_) => panic!("the policy is loaded"),
    };
    assert_eq!(norm(&sandbox), 0.0);
    sandbox.policy_step().unwrap().expect("a step");
    assert!(norm(&sandbox) > 0.0, "the memory moved");
    // R: a new episode, a fresh memory.
    sandbox.reset().unwrap();
    assert_eq!(norm(&sandbox), 0.0);
    // An episode that ends starts the next one with a fresh memory too.
    sandbox.auto_reset = true;
    let episodes = sandbox.episodes;
    while sandbox.episodes == episodes {
        sandbox.policy_step().unwrap().expect("a step");
    }
    assert_eq!(norm(&sandbox), 0.0);
    sandbox.policy_step().unwrap().expect("a step");

    // The readings show the memory's norm.
    let app = SandboxApp::new(sandbox);
    let mut h = harness(app, egui::vec2(1280.0, 800.0));
    h.run();
    assert!(h.query_by_label_contains("memory |h|").is_some());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_readings_show_the_map_rays_or_the_patch_as_a_picture() {
    for (view, shown) in [(MapView::Rays, "map ray 0"), (MapView::Patch, "map patch")] {
        let config = sim()
            .edited(|d| {
                d.sensors.state = StateType::LidarMap;
                d.sensors.map_view = view;
            })
            .unwrap();
        let mut sandbox = Sandbox::new(config, 0).unwrap();
        sandbox.load_level(level()).unwrap();
        let mut h = harness(SandboxApp::new(sandbox), egui::vec2(1280.0, 900.0));
        h.run();
        assert!(h.query_by_label_contains(shown).is_some(), "{view:?}");
        assert!(
            h.query_by_label("patch 0,0").is_none(),
            "no rows for the patch"
        );
    }
}

#[test]
fn the_training_tab_keeps_a_feedforward_agent_until_asked() {
    let mut app = SandboxApp::new(Sandbox::new(sim(), 1).unwrap());
    app.tab = Tab::Training;
    let mut h = harness(app, egui::vec2(1280.0, 800.0));
    h.run();
    h.run();
    let form = &h.state().training.form;
    assert!(
        !form.recurrent,
        "drawing the memory row must not switch it on"
    );
    let spec = form
        .job_spec(&sim().draft(), &std::collections::BTreeSet::new())
        .unwrap();
    let quadseek_app::runner::JobKind::Train(run) = spec.kind else {
        panic!("a training run");
    };
    assert_eq!(run.train().recurrent, None);
}

fn tiny_run(steps: u64, dir: PathBuf) -> JobSpec {
    let train = TrainConfig::defaults(Algorithm::Ppo)
        .edited(|t| (t.envs, t.rollout_steps) = (8, 32))
        .unwrap();
    JobSpec {
        kind: JobKind::Train(Box::new(
            RunConfig::new(3, LevelSource::Generated, sim(), train).unwrap(),
        )),
        budget: Budget {
            env_steps: Some(steps),
            ..Budget::default()
        },
        dir,
        rerun: None,
    }
}

#[test]
fn a_background_run_reports_progress_and_writes_the_cli_files() {
    let dir = scratch("train");
    let mut spec = tiny_run(1024, dir.clone());
    // The Training tab's "Rerun log" switch.
    spec.rerun = Some(quadseek_telemetry::Destination::File(dir.join("run.rrd")));
    let job = Job::spawn(spec).unwrap();
    let (mut rows, mut policies) = (0, 0);
    loop {
        match job.next(Duration::from_secs(120)).expect("the run reports") {
            Progress::Train(row) => {
                rows += 1;
                assert_eq!(row.env_steps, rows * 256);
            }
            Progress::Policy(..) => policies += 1,
            Progress::Finished { env_steps } => {
                assert_eq!(env_steps, 1024);
                break;
            }
            other => panic!("unexpected {other:?}"),
        }
    }
    assert_eq!(rows, 4);
    assert!(policies >= 1);
    for file in [
        "config.json",
        "metrics.csv",
        "policy.safetensors",
        "checkpoint.safetensors",
        "learning_curve.png",
    ] {
        assert!(dir.join(file).exists(), "{file} is written");
    }
    let rrd = std::fs::metadata(dir.join("run.rrd")).expect("the rerun recording");
    assert!(rrd.len() > 1000, "{} bytes", rrd.len());
    // The CLI's loader reads what the app wrote.
    quadseek_learn::agent::load_policy(&dir, Some(&sim()), 0).unwrap();
}

#[test]
fn a_background_run_can_be_paused_and_stopped() {
    let dir = scratch("stop");
    let job = Job::spawn(tiny_run(100_000_000, dir)).unwrap();
    assert!(matches!(
        job.next(Duration::from_secs(120)),
        Some(Progress::Train(_))
    ));
    job.set_paused(true);
    assert!(job.paused());
    job.stop();
    let mut finished = None;
    while let Some(message) = job.next(Duration::from_secs(120)) {
        if let Progress::Finished { env_steps } = message {
            finished = Some(env_steps);
            break;
        }
    }
    let steps = finished.expect("a stopped run finishes");
    assert!(steps < 100_000_000, "{steps}");
}

/// A PLR⊥ run of a small PPO agent with a buffer of `capacity` levels.
fn small_plr(capacity: usize) -> quadseek_learn::ued::UedConfigDraft {
    use quadseek_learn::ued::{Method, UedConfigDraft};
    let mut config = UedConfigDraft::new(Method::Plr, 5);
    config.train = small_ppo();
    config.cycle_steps = 64;
    config.plr.capacity = capacity;
    config
}

#[test]
fn a_background_ued_run_reports_its_levels() {
    let dir = scratch("ued");
    let job = Job::spawn(JobSpec {
        kind: JobKind::Ued(Box::new(small_plr(16).build().unwrap())),
        budget: Budget {
            env_steps: Some(3_000),
            ..Budget::default()
        },
        dir: dir.clone(),
        rerun: None,
    })
    .unwrap();
    let (mut iterations, mut curricula) = (0, 0);
    loop {
        match job.next(Duration::from_secs(120)).expect("the run reports") {
            Progress::Ued(row, level) => {
                iterations += 1;
                assert_eq!(row.iteration, iterations);
                // One of the step's levels, within the curriculum's ranges.
                assert!(
                    (250.0..=800.0).contains(&level.width()),
                    "{}",
                    level.width()
                );
                assert!(level.validate(32.0).is_ok());
            }
            Progress::Policy(..) => {}
            Progress::Curriculum(view) => {
                assert_eq!(view.capacity, 16);
                assert!(view.size <= 16 && view.top.len() <= 8);
                curricula += 1;
            }
            Progress::Finished { env_steps } => {
                assert!(env_steps >= 3_000);
                break;
            }
            other => panic!("unexpected {other:?}"),
        }
    }
    assert!(iterations > 0);
    assert_eq!(curricula, iterations, "the buffer after every iteration");
    for file in [
        "ued.json",
        "metrics.csv",
        "policy.safetensors",
        "config.json",
    ] {
        assert!(dir.join(file).exists(), "{file} is written");
    }
}

/// An empty 400×320 level, the drone at (48, 160) facing +x, the target at (352, 160).
fn workshop_app() -> SandboxApp {
    let mut sandbox = Sandbox::new(sim(), 0).unwrap();
    sandbox
        .load_level(Level::open(400.0, 320.0, 32.0).unwrap())
        .unwrap();
    let mut app = SandboxApp::new(sandbox);
    app.tab = Tab::Level;
    app
}

/// The screen position of world point `(x, y)` in the harness's last frame.
fn at(h: &Harness<'_, SandboxApp>, x: f32, y: f32) -> egui::Pos2 {
    h.state().world_to_screen(Vec2::new(x, y))
}

/// A click of the mouse's `button` at world point `(x, y)`.
fn click(h: &mut Harness<'_, SandboxApp>, x: f32, y: f32, button: egui::PointerButton) {
    let pos = at(h, x, y);
    h.hover_at(pos);
    for pressed in [true, false] {
        h.event(egui::Event::PointerButton {
            pos,
            button,
            pressed,
            modifiers: egui::Modifiers::NONE,
        });
        h.step();
    }
    // As `drop_at` does: a widget's press and release in one frame (kittest's `click`)
    // count only when the pointer was not last seen elsewhere.
    h.remove_cursor();
}

/// A click on the button labelled `label`, with the pointer coming from outside the
/// window, as in [`click`].
fn press_button(h: &mut Harness<'_, SandboxApp>, label: &str) {
    h.remove_cursor();
    h.step();
    h.get_by_label(label).click();
    h.step();
}

/// A drag with the primary button from one world point to another, in a few moves.
fn drag(h: &mut Harness<'_, SandboxApp>, from: (f32, f32), to: (f32, f32)) {
    drag_holding(h, from, to, egui::Modifiers::NONE);
}

/// [`drag`] with `modifiers` held throughout.
fn drag_holding(
    h: &mut Harness<'_, SandboxApp>,
    from: (f32, f32),
    to: (f32, f32),
    modifiers: egui::Modifiers,
) {
    let start = at(h, from.0, from.1);
    let end = at(h, to.0, to.1);
    h.event(egui::Event::ModifiersChanged(modifiers));
    h.hover_at(start);
    h.step();
    h.drag_at(start);
    h.step();
    for t in [0.25, 0.5, 0.75, 1.0] {
        h.hover_at(start + (end - start) * t);
        h.step();
    }
    h.drop_at(end);
    h.event(egui::Event::ModifiersChanged(egui::Modifiers::NONE));
    h.step();
}

#[test]
fn a_shift_drag_sets_an_obstacles_path_and_flight_animates_it() {
    let mut h = harness(workshop_app(), egui::vec2(1280.0, 800.0));
    h.run();
    h.key_press(Key::Tab);
    h.run();
    click(&mut h, 208.0, 80.0, egui::PointerButton::Primary);
    drag_holding(
        &mut h,
        (208.0, 80.0),
        (208.0, 240.0),
        egui::Modifiers::SHIFT,
    );
    let door = h.state().sandbox.env().level().obstacles()[0];
    assert_eq!((door.x, door.y), (208.0, 80.0), "the body stays");
    let motion = door.motion.expect("the shift-drag set a path");
    assert_eq!(motion.end(), Vec2::new(208.0, 240.0));
    // Flown, the obstacle leaves its start along the path, and the scene draws it there.
    h.key_press(Key::Tab);
    h.run();
    for _ in 0..5 {
        h.key_press(Key::Q);
        h.run();
    }
    let env = h.state().sandbox.env();
    let now = env.obstacle_boxes().next().unwrap().center();
    assert!(now.x == 208.0 && now.y > 80.0, "moved to {now}");
    assert_eq!(env.obstacle_paths().count(), 1);
}

#[test]
fn a_wall_drawn_with_the_mouse_the_target_moved_and_undone_saves_a_level_that_checks() {
    let mut h = harness(workshop_app(), egui::vec2(1280.0, 800.0));
    h.run();
    let level = |h: &Harness<'_, SandboxApp>| h.state().sandbox.env().level().clone();
    h.key_press(Key::Tab);
    h.run();
    assert!(h.state().workshop.editing, "Tab turns edit mode on");

    // A click on the floor adds a square; pulling its bottom edge down makes it a wall.
    click(&mut h, 208.0, 80.0, egui::PointerButton::Primary);
    let obstacles = level(&h).obstacles().to_vec();
    assert_eq!(obstacles.len(), 1, "the click added an obstacle");
    assert_eq!((obstacles[0].x, obstacles[0].y), (208.0, 80.0));
    drag(&mut h, (208.0, 95.0), (208.0, 250.0));
    let wall = level(&h).obstacles()[0];
    assert_eq!((wall.w, wall.h, wall.y), (32.0, 192.0, 160.0), "{wall:?}");

    // The A* verdict follows the edit: the wall leaves a way around.
    assert!(h.state_mut().workshop.watch.wait(Duration::from_secs(30)));
    h.run();
    assert!(h.query_by_label_contains("feasible: A* path").is_some());

    // Dragged onto the wall, the target stops where it last fitted, against the wall's
    // face, and the reason is shown; undo puts it back.
    drag(&mut h, (352.0, 160.0), (208.0, 160.0));
    assert_eq!(level(&h).target(), TargetSpec { x: 240.0, y: 160.0 });
    let why = h
        .state()
        .workshop
        .editor
        .refusal
        .clone()
        .expect("a refusal");
    assert!(why.contains("overlaps the target"), "{why}");
    h.run();
    assert!(h.query_all_by_label_contains("overlaps the target").count() >= 1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(level(&h).target(), TargetSpec { x: 352.0, y: 160.0 });
    drag(&mut h, (352.0, 160.0), (336.0, 60.0));
    assert_eq!(level(&h).target(), TargetSpec { x: 336.0, y: 64.0 });
    h.key_press_modifiers(egui::Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(
        level(&h).target(),
        TargetSpec { x: 352.0, y: 160.0 },
        "undone"
    );
    h.key_press_modifiers(egui::Modifiers::COMMAND | egui::Modifiers::SHIFT, Key::Z);
    h.run();
    assert_eq!(
        level(&h).target(),
        TargetSpec { x: 336.0, y: 64.0 },
        "redone"
    );
    h.key_press_modifiers(egui::Modifiers::COMMAND, Key::Z);
    h.run();

    // A right-click removes an obstacle, and undo brings it back.
    click(&mut h, 208.0, 200.0, egui::PointerButton::Secondary);
    assert!(level(&h).obstacles().is_empty());
    h.key_press_modifiers(egui::Modifiers::COMMAND, Key::Z);
    h.run();
    assert_eq!(level(&h).obstacles(), vec![wall]);

    // Saved under a name, the file passes `quadseek level check`.
    let dir = scratch("workshop-save");
    let file = dir.join("wall.json");
    h.state_mut().workshop.name = file.display().to_string();
    press_button(&mut h, "Save level");
    let notice = h.state().notice.clone().unwrap();
    assert!(notice.text.starts_with("saved"), "{}", notice.text);
    let check = common::quadseek(&["level", "check", file.to_str().unwrap()]);
    assert!(check.status.success(), "{}", common::stderr(&check));
    assert_eq!(common::stdout(&check).trim(), "feasible");
    let saved = Level::load(&file, 32.0).unwrap();
    assert_eq!(saved, level(&h));
    assert_eq!(saved.obstacles(), vec![wall]);

    // Tab again: the keys fly the drone on the edited level.
    h.key_press(Key::Tab);
    h.run();
    assert!(!h.state().workshop.editing);
    h.key_press(Key::W);
    h.run();
    assert_eq!(
        h.state().sandbox.env().drone().position,
        Vec2::new(52.0, 160.0)
    );
    assert_eq!(level(&h), saved);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_policy_races_the_oracle_on_the_edited_level() {
    use quadseek_app::race::Entrant;
    let mut app = workshop_app();
    let policy = quadseek_app::bundled::bundled_policy_dir().unwrap();
    app.workshop.entrants = [
        Entrant::Policy(policy.display().to_string()),
        Entrant::Oracle,
    ];
    let mut h = harness(app, egui::vec2(1280.0, 800.0));
    h.run();
    press_button(&mut h, "Start race");
    assert!(h.state().workshop.race.is_some(), "{:?}", h.state().notice);
    h.state_mut().workshop.race_playback.max_speed = true;
    for _ in 0..200 {
        h.step();
        if h.state().workshop.race.as_ref().unwrap().finished() {
            break;
        }
    }
    let race = h.state().workshop.race.as_ref().unwrap();
    assert!(race.finished());
    let [policy, oracle] = &race.lanes[..] else {
        panic!("two lanes")
    };
    assert!(policy.name.contains("ppo"), "{}", policy.name);
    assert_eq!(oracle.name, "oracle");
    assert_eq!(
        oracle.end.unwrap().outcome,
        quadseek_sim::Outcome::ReachedTarget
    );
    assert!(policy.trail.len() > 1 && oracle.trail.len() > 1);
    // Each lane's step count is shown.
    h.run();
    for lane in &h.state().workshop.race.as_ref().unwrap().lanes {
        let steps = format!("{} steps", lane.steps());
        assert!(h.query_by_label(&steps).is_some(), "{steps}");
    }
    // Side by side: the policy's drone in the left view, the oracle's in the right.
    h.state_mut().workshop.split = true;
    h.run();
    let image = h.render().unwrap();
    let rect = h.state().world_view_rect();
    let count = |colour: [f32; 4], left: bool| {
        let want = palette::to_rgba8(colour);
        let (x0, x1) = if left {
            (rect.min.x, rect.center().x)
        } else {
            (rect.center().x, rect.max.x)
        };
        let mut n = 0;
        for y in rect.min.y as u32..rect.max.y as u32 {
            for x in x0 as u32..x1 as u32 {
                let p = image.get_pixel(x, y).0;
                n += usize::from(p.iter().zip(want).take(3).all(|(a, b)| a.abs_diff(b) <= 3));
            }
        }
        n
    };
    assert!(
        count(palette::DRONE, true) > 50,
        "the policy's drone on the left"
    );
    assert_eq!(count(palette::DRONE, false), 0, "not on the right");
    assert!(
        count(palette::RIVAL, false) > 50,
        "the oracle's drone on the right"
    );
    assert_eq!(count(palette::RIVAL, true), 0, "not on the left");
}

#[test]
fn a_level_sent_to_a_running_plr_run_lands_in_its_buffer_file() {
    use quadseek_learn::ued::{Method, UedConfigDraft};
    let dir = scratch("send-plr");
    let mut config = small_plr(64);
    // Every env ends an episode within a cycle, so the level gets a score.
    config.sim = config.sim.edited(|d| d.rules.max_steps = Some(32)).unwrap();
    let spec = |config: UedConfigDraft, dir: PathBuf| JobSpec {
        kind: JobKind::Ued(Box::new(config.build().unwrap())),
        budget: Budget {
            env_steps: Some(50_000_000),
            ..Budget::default()
        },
        dir,
        rerun: None,
    };
    let mut app = workshop_app();
    app.workshop.name = "dead end".into();
    // Without a run, and with a method that keeps no levels, the app says why not.
    app.send_to_curriculum();
    assert!(app.notice.as_ref().unwrap().text.contains("No curriculum"));
    let mut dr = config.clone();
    dr.method = Method::Dr;
    app.training.job = Some(Job::spawn(spec(dr, dir.join("dr"))).unwrap());
    app.send_to_curriculum();
    let said = app.notice.clone().unwrap();
    assert!(
        said.error && said.text.contains("no level buffer"),
        "{}",
        said.text
    );
    app.training.job = None;

    app.training.job = Some(Job::spawn(spec(config, dir.join("plr"))).unwrap());
    app.send_to_curriculum();
    let said = app.notice.clone().unwrap();
    assert!(!said.error, "{}", said.text);
    let sent = app.sandbox.env().level().clone();
    app.tab = Tab::Training;
    let mut h = harness(app, egui::vec2(1280.0, 800.0));
    let deadline = std::time::Instant::now() + Duration::from_secs(120);
    loop {
        h.step();
        let view = h.state().training.curriculum.clone();
        if let Some(view) = view
            && let Some((verdict, held)) = view.verdicts.first()
        {
            assert_eq!(verdict.name, "dead end");
            assert!(verdict.admitted && *held, "{verdict:?}");
            assert!(verdict.score.is_some());
            break;
        }
        assert!(std::time::Instant::now() < deadline, "no verdict came");
        std::thread::sleep(Duration::from_millis(20));
    }
    h.step();
    assert!(
        h.query_all_by_label_contains("`dead end`").count() >= 1,
        "the curriculum view shows it"
    );
    let job = h.state_mut().training.job.take().unwrap();
    job.stop();
    drop(job);
    let buffer = common::read_json(&dir.join("plr/level_buffer.json"));
    let entries = buffer["buffer"]["entries"].as_array().unwrap();
    let ours: Vec<_> = entries
        .iter()
        .filter(|e| e["submitted_as"] == "dead end")
        .collect();
    assert_eq!(ours.len(), 1, "{entries:?}");
    assert_eq!(ours[0]["level"], serde_json::to_value(&sent).unwrap());
    assert!(ours[0]["score"].is_number());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_curves_draw_only_what_each_run_records() {
    use quadseek_app::ui::curves::{CurvesOf, Series, curve_columns};
    use quadseek_learn::ued::Method;
    let series = |of| -> Vec<Series> {
        curve_columns(of)
            .into_iter()
            .flatten()
            .flat_map(|plot| plot.series)
            .collect()
    };
    let training = series(CurvesOf::Training);
    assert!(training.contains(&Series::SuccessFactor));
    assert!(!training.contains(&Series::ProtagonistSf));
    for method in Method::ALL {
        let drawn = series(CurvesOf::Ued(method));
        // Only PAIRED and the thesis method train an antagonist, and their regret comes
        // from it; the buffer methods' rows carry the buffer's mean score instead.
        let antagonist = matches!(method, Method::Paired | Method::Thesis);
        let buffer = matches!(method, Method::Plr | Method::Accel | Method::Sfl);
        assert!(drawn.contains(&Series::ProtagonistSf), "{method}");
        assert_eq!(
            drawn.contains(&Series::AntagonistSf),
            antagonist,
            "{method}"
        );
        assert_eq!(drawn.contains(&Series::Regret), antagonist, "{method}");
        assert_eq!(drawn.contains(&Series::BufferScore), buffer, "{method}");
        assert!(!drawn.contains(&Series::SuccessFactor), "{method}");
        // Obstacle counts, density and size each on an axis of their own.
        let levels = [Series::Obstacles, Series::Density, Series::Width];
        for plot in curve_columns(CurvesOf::Ued(method)).into_iter().flatten() {
            let mixed = levels.iter().filter(|s| plot.series.contains(s)).count();
            assert!(mixed <= 1, "{method}: {plot:?}");
        }
        for s in levels {
            assert!(drawn.contains(&s), "{method}: {s:?}");
        }
    }
}

#[test]
fn a_narrow_plot_labels_its_axes_with_short_values() {
    use quadseek_app::ui::curves::{tick_label, tick_marks};
    let labelled = |bounds: (f64, f64), px: f64, label_px: f64| -> Vec<f64> {
        let per_px = (bounds.1 - bounds.0) / px;
        tick_marks(bounds, per_px, label_px)
            .into_iter()
            .filter(|m| m.step_size / per_px >= label_px)
            .map(|m| m.value)
            .collect()
    };
    // A curriculum's first iterations, 60 k env steps across a 170-point plot: powers of
    // ten would label 0 alone.
    assert_eq!(labelled((0.0, 60_000.0), 170.0, 80.0), [0.0, 50_000.0]);
    assert_eq!(labelled((0.0, 1.0), 60.0, 30.0), [0.0, 0.5, 1.0]);
    let range = 0.0..=60_000.0;
    assert_eq!(tick_label(50_000.0, 50_000.0, &range), "50k");
    assert_eq!(tick_label(0.0, 50_000.0, &range), "0");
    assert_eq!(tick_label(1_500_000.0, 500_000.0, &(0.0..=2e6)), "1.5M");
    assert_eq!(tick_label(0.5, 0.5, &(0.0..=1.0)), "0.5");
    assert_eq!(tick_label(250.0, 50.0, &(0.0..=800.0)), "250");
}

/// The app as a finished UED run of `method` left it: a few rows, no job.
fn ued_curves_app(method: quadseek_learn::ued::Method) -> SandboxApp {
    use quadseek_app::ui::curves::CurvesOf;
    let mut app = SandboxApp::new(Sandbox::new(sim(), 1).unwrap());
    app.tab = Tab::Training;
    app.training.curves_of = CurvesOf::Ued(method);
    let antagonist = method.has_antagonist();
    app.training.ued_rows = (1..=5u32)
        .map(|i| quadseek_learn::ued::UedRow {
            iteration: u64::from(i),
            env_steps: u64::from(i) * 12_000,
            width: 250.0 + 20.0 * i as f32,
            height: 200.0 + 10.0 * i as f32,
            obstacles: i as f32,
            density: 0.02 * i as f32,
            regret: if antagonist { 0.5 * i as f32 } else { 0.0 },
            protagonist_sf: 0.1 * i as f32,
            antagonist_sf: if antagonist {
                0.15 * i as f32
            } else {
                f32::NAN
            },
            ..Default::default()
        })
        .collect();
    app
}

#[test]
fn a_dr_run_draws_no_antagonist_and_a_paired_run_does() {
    use quadseek_learn::ued::Method;
    for (method, antagonist) in [(Method::Dr, false), (Method::Paired, true)] {
        let mut h = harness(ued_curves_app(method), egui::vec2(1280.0, 800.0));
        h.run();
        // Legends name the curves of the plots that hold several.
        assert!(h.query_by_label("width").is_some(), "{method}");
        assert!(h.query_by_label("height").is_some(), "{method}");
        assert_eq!(
            h.query_by_label("antagonist SF").is_some(),
            antagonist,
            "{method}"
        );
        let status = if antagonist { "regret 2.50" } else { "regret" };
        assert_eq!(
            h.query_by_label_contains(status).is_some(),
            antagonist,
            "{method}: the status line's regret"
        );
    }
}

#[test]
fn the_left_panel_keeps_its_width_under_a_long_notice_and_status() {
    let mut app = ued_curves_app(quadseek_learn::ued::Method::Dr);
    let rows = std::mem::take(&mut app.training.ued_rows);
    let mut h = harness(app, egui::vec2(1280.0, 800.0));
    h.run();
    let edge = |h: &Harness<'_, SandboxApp>| h.state().world_view_rect().min.x;
    let before = edge(&h);
    // The run ends: its rows, a status naming its folder and the "Save policy" row appear.
    let long = format!(
        "finished: 3000 env steps; files in {}",
        "/a/very/long/path/without/breaks".repeat(12)
    );
    h.state_mut().training.ued_rows = rows;
    h.state_mut().training.save_to = long.clone();
    h.state_mut().training.status = long.clone();
    h.state_mut().notice = Some(quadseek_app::ui::Notice {
        text: long,
        error: true,
    });
    for _ in 0..3 {
        h.run();
    }
    assert_eq!(edge(&h), before, "the world view's left edge moved");
}
