//! The sandbox's egui layout: parameters and tools on the left, the live readings on the
//! right, training curves at the bottom while a run has some, the world in the middle.
//!
//! [`SandboxApp::ui`] is the whole frame. The window, offscreen rendering and the GUI tests
//! all call it, so what the tests and screenshots see is what the window shows.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use egui::{Color32, Key, RichText, Ui};
use glam::Vec2;

use super::camera::Camera;
use super::controls::{KEY_HELP, action_for, held_command};
use super::render::WorldCallback;
use super::runner::{Job, JobKind, JobSpec, Progress};
use super::sandbox::{Pilot, Sandbox};
use super::scene::{Layers, Scene};
use crate::agent::{ActionMode, Algorithm, Budget, EnvSpec, MetricsRow, RunConfig, TrainConfig};
use crate::sim::config::obstacles_for_density;
use crate::sim::reward::REWARD_NAMES;
use crate::sim::{ActionSet, EnvPreset, Level, LidarMode, Outcome, SimConfig, Spawn, StateType};
use crate::telemetry::Destination;
use crate::ued::{Method, UedConfig, UedRow};

/// Policy steps per second at 1× playback.
const BASE_STEPS_PER_S: f32 = 30.0;
/// Keyboard steps per second while a motion key is held.
const KEYBOARD_STEPS_PER_S: f32 = 15.0;
/// Time a frame may spend stepping at "max" speed.
const MAX_SPEED_FRAME_BUDGET: Duration = Duration::from_millis(8);

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tab {
    Simulation,
    Flight,
    Training,
}

/// A message line under the tabs: what the last action did, or why it failed.
#[derive(Clone, Debug, PartialEq)]
pub struct Notice {
    pub text: String,
    pub error: bool,
}

/// What the training tab starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunKind {
    Train,
    Ued(Method),
}

/// The training tab's form, the job it started and what the job reported.
pub struct TrainingPanel {
    pub kind: RunKind,
    pub algorithm: Algorithm,
    /// A grid cell, or `None` for the whole grid.
    pub env: Option<EnvPreset>,
    /// Budget in millions of env steps.
    pub million_steps: f64,
    pub max_minutes: f64,
    pub seed: u64,
    pub out_dir: String,
    pub antagonist: String,
    pub job: Option<Job>,
    pub metrics: Vec<MetricsRow>,
    pub ued_rows: Vec<UedRow>,
    /// The level the curriculum proposed last.
    pub live_level: Option<Level>,
    /// Fly each fresh copy of the policy in the sandbox.
    pub watch_live: bool,
    pub save_to: String,
    pub status: String,
    /// Record the run for the rerun viewer, into `rerun_path`.
    pub record: bool,
    pub rerun_path: String,
}

impl Default for TrainingPanel {
    fn default() -> Self {
        TrainingPanel {
            kind: RunKind::Train,
            algorithm: Algorithm::Ppo,
            env: Some(EnvPreset {
                size: 2,
                density: 2,
            }),
            million_steps: 5.0,
            max_minutes: 5.0,
            seed: 0,
            out_dir: "runs/app".to_owned(),
            antagonist: String::new(),
            job: None,
            metrics: Vec::new(),
            ued_rows: Vec::new(),
            live_level: None,
            watch_live: true,
            save_to: String::new(),
            status: String::new(),
            record: false,
            rerun_path: "runs/app/run.rrd".to_owned(),
        }
    }
}

pub struct SandboxApp {
    pub sandbox: Sandbox,
    pub camera: Camera,
    pub layers: Layers,
    pub tab: Tab,
    /// The policy steps by itself.
    pub playing: bool,
    /// Playback speed as a multiple of [`BASE_STEPS_PER_S`].
    pub speed: f32,
    pub max_speed: bool,
    pub notice: Option<Notice>,
    pub level_path: String,
    pub policy_path: String,
    pub training: TrainingPanel,
    step_budget: f32,
    last_frame: Option<Instant>,
}

impl SandboxApp {
    pub fn new(sandbox: Sandbox) -> SandboxApp {
        let level = sandbox.env().level();
        let world = Vec2::new(level.width, level.height);
        SandboxApp {
            camera: Camera::fit(world, Vec2::new(800.0, 600.0)),
            sandbox,
            layers: Layers::default(),
            tab: Tab::Simulation,
            playing: false,
            speed: 1.0,
            max_speed: false,
            notice: None,
            level_path: "assets/levels/".to_owned(),
            policy_path: String::new(),
            training: TrainingPanel::default(),
            step_budget: 0.0,
            last_frame: None,
        }
    }

    fn tell(&mut self, text: impl Into<String>) {
        self.notice = Some(Notice {
            text: text.into(),
            error: false,
        });
    }

    fn complain(&mut self, error: impl std::fmt::Display) {
        self.notice = Some(Notice {
            text: error.to_string(),
            error: true,
        });
    }

    fn try_do(&mut self, what: impl FnOnce(&mut Sandbox) -> anyhow::Result<()>) {
        if let Err(e) = what(&mut self.sandbox) {
            self.complain(format!("{e:#}"));
        }
    }

    /// The whole frame.
    pub fn ui(&mut self, ui: &mut Ui) {
        let now = Instant::now();
        let dt = self
            .last_frame
            .map_or(0.0, |t| (now - t).as_secs_f32().min(0.1));
        self.last_frame = Some(now);
        self.poll_job();
        self.keyboard(ui, dt);
        self.play(dt);

        egui::Panel::left("controls")
            .default_size(330.0)
            .show(ui, |ui| self.controls(ui));
        egui::Panel::right("readings")
            .default_size(230.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.readings(ui));
            });
        if !self.training.metrics.is_empty() || !self.training.ued_rows.is_empty() {
            egui::Panel::bottom("curves")
                .resizable(true)
                .default_size(240.0)
                .min_size(160.0)
                .show(ui, |ui| self.curves(ui));
        }
        egui::CentralPanel::no_frame().show(ui, |ui| self.world_view(ui));

        let busy = self.playing
            || self.training.job.is_some()
            || ui.input(|i| i.keys_down.iter().any(|k| is_motion_key(*k)));
        if busy {
            ui.ctx().request_repaint();
        }
    }

    /// Keys when no text field has the keyboard.
    fn keyboard(&mut self, ui: &Ui, dt: f32) {
        if ui.ctx().egui_wants_keyboard_input() {
            return;
        }
        let (reset, toggle, single, pressed_motion, command) = ui.input(|i| {
            (
                i.key_pressed(Key::R),
                i.key_pressed(Key::Space),
                i.key_pressed(Key::N),
                i.events.iter().any(|e| {
                    matches!(e, egui::Event::Key { key, pressed: true, repeat: false, .. } if is_motion_key(*key))
                }),
                held_command(i),
            )
        });
        if reset {
            self.try_do(Sandbox::reset);
        }
        if toggle {
            if matches!(self.sandbox.pilot, Pilot::Policy(_)) {
                self.playing = !self.playing;
            } else {
                self.tell("load a policy (Flight tab) to play it");
            }
        }
        if single {
            self.playing = false;
            self.single_step(command);
        }
        // Keys fly the drone whenever the policy is not playing.
        if self.playing {
            return;
        }
        let Some(action) = action_for(self.sandbox.env().config().action_set, command) else {
            self.step_budget = 0.0;
            return;
        };
        if pressed_motion {
            // A tap is one step, at once.
            self.step_budget = 0.0;
            self.manual_step(action);
        } else {
            self.step_budget += dt * KEYBOARD_STEPS_PER_S;
            while self.step_budget >= 1.0 {
                self.step_budget -= 1.0;
                self.manual_step(action);
            }
        }
    }

    fn manual_step(&mut self, action: u32) {
        if self.sandbox.episode_over() {
            self.try_do(Sandbox::reset);
        }
        let auto_reset = std::mem::replace(&mut self.sandbox.auto_reset, false);
        if let Err(e) = self.sandbox.step(action) {
            self.complain(e);
        }
        self.sandbox.auto_reset = auto_reset;
    }

    /// `N`: one policy step, or one keyboard step with the held keys.
    fn single_step(&mut self, command: crate::sim::Command) {
        match self.sandbox.pilot {
            Pilot::Policy(_) => self.policy_steps(1),
            Pilot::Keyboard => {
                if let Some(action) = action_for(self.sandbox.env().config().action_set, command) {
                    self.manual_step(action);
                }
            }
        }
    }

    fn play(&mut self, dt: f32) {
        if !self.playing {
            return;
        }
        if self.max_speed {
            let start = Instant::now();
            while start.elapsed() < MAX_SPEED_FRAME_BUDGET && self.playing {
                self.policy_steps(64);
            }
        } else {
            self.step_budget += dt * BASE_STEPS_PER_S * self.speed;
            let steps = self.step_budget.floor();
            self.step_budget -= steps;
            self.policy_steps(steps as u32);
        }
    }

    fn policy_steps(&mut self, n: u32) {
        for _ in 0..n {
            if self.sandbox.episode_over() {
                if self.sandbox.auto_reset {
                    self.try_do(Sandbox::reset);
                } else {
                    self.playing = false;
                    return;
                }
            }
            match self.sandbox.policy_step() {
                Ok(Some(_)) => {}
                Ok(None) => {
                    if !self.sandbox.policy_fits() {
                        self.complain("the policy does not fit this env's sensors or actions");
                    }
                    self.playing = false;
                    return;
                }
                Err(e) => {
                    self.complain(e);
                    self.playing = false;
                    return;
                }
            }
        }
    }

    // ---------------------------------------------------------------- left panel

    fn controls(&mut self, ui: &mut Ui) {
        ui.horizontal(|ui| {
            ui.heading("quadseek");
            ui.label(RichText::new(env!("CARGO_PKG_VERSION")).weak());
        });
        ui.horizontal(|ui| {
            ui.selectable_value(&mut self.tab, Tab::Simulation, "Simulation");
            ui.selectable_value(&mut self.tab, Tab::Flight, "Flight");
            ui.selectable_value(&mut self.tab, Tab::Training, "Training");
        });
        if let Some(notice) = &self.notice {
            let color = if notice.error {
                ui.visuals().error_fg_color
            } else {
                ui.visuals().weak_text_color()
            };
            ui.label(RichText::new(&notice.text).color(color));
        }
        ui.separator();
        egui::ScrollArea::vertical().show(ui, |ui| match self.tab {
            Tab::Simulation => self.simulation_tab(ui),
            Tab::Flight => self.flight_tab(ui),
            Tab::Training => self.training_tab(ui),
        });
    }

    fn simulation_tab(&mut self, ui: &mut Ui) {
        let mut changed = false;
        let c = &mut self.sandbox.config;
        egui::CollapsingHeader::new("World")
            .default_open(true)
            .show(ui, |ui| {
                egui::Grid::new("world").num_columns(2).show(ui, |ui| {
                    ui.label("Preset");
                    let current = EnvPreset::grid()
                        .find(|p| {
                            p.width() == c.width
                                && p.height() == c.height
                                && p.obstacle_count(c.object_size) == c.obstacles
                        })
                        .map_or("custom".to_owned(), |p| format!("env {p}"));
                    egui::ComboBox::from_id_salt("preset")
                        .selected_text(current)
                        .show_ui(ui, |ui| {
                            for preset in EnvPreset::grid() {
                                if ui.button(format!("env {preset}")).clicked() {
                                    c.width = preset.width();
                                    c.height = preset.height();
                                    c.obstacles = preset.obstacle_count(c.object_size);
                                    changed = true;
                                }
                            }
                        });
                    ui.end_row();
                    ui.label("Width");
                    changed |= ui
                        .add(
                            egui::DragValue::new(&mut c.width)
                                .range(64.0..=8000.0)
                                .suffix(" px"),
                        )
                        .changed();
                    ui.end_row();
                    ui.label("Height");
                    changed |= ui
                        .add(
                            egui::DragValue::new(&mut c.height)
                                .range(64.0..=8000.0)
                                .suffix(" px"),
                        )
                        .changed();
                    ui.end_row();
                    ui.label("Obstacles");
                    changed |= ui
                        .add(egui::DragValue::new(&mut c.obstacles).range(0..=5000))
                        .changed();
                    ui.end_row();
                    ui.label("Density");
                    let area = c.width * c.height;
                    let mut density =
                        100.0 * c.obstacles as f32 * c.object_size * c.object_size / area;
                    if ui
                        .add(
                            egui::DragValue::new(&mut density)
                                .range(0.0..=40.0)
                                .speed(0.1)
                                .suffix(" %")
                                .max_decimals(1),
                        )
                        .changed()
                    {
                        c.obstacles = obstacles_for_density(
                            c.width,
                            c.height,
                            density / 100.0,
                            c.object_size,
                        );
                        changed = true;
                    }
                    ui.end_row();
                    ui.label("Object size");
                    changed |= ui
                        .add(
                            egui::DragValue::new(&mut c.object_size)
                                .range(4.0..=128.0)
                                .suffix(" px"),
                        )
                        .changed();
                    ui.end_row();
                    ui.label("Spawn");
                    let mut fixed = matches!(c.spawn, Spawn::Fixed { .. });
                    ui.horizontal(|ui| {
                        changed |= ui
                            .radio_value(&mut c.spawn, Spawn::Random, "random")
                            .changed();
                        changed |= ui
                            .radio_value(&mut c.spawn, Spawn::Corner, "corner")
                            .changed();
                        if ui.radio(fixed, "fixed").clicked() && !fixed {
                            c.spawn = Spawn::Fixed {
                                x: c.object_size,
                                y: c.object_size,
                                angle_deg: 0.0,
                            };
                            fixed = true;
                            changed = true;
                        }
                    });
                    ui.end_row();
                    if fixed && let Spawn::Fixed { x, y, angle_deg } = &mut c.spawn {
                        ui.label("  x, y, angle");
                        ui.horizontal(|ui| {
                            changed |= ui.add(egui::DragValue::new(x)).changed();
                            changed |= ui.add(egui::DragValue::new(y)).changed();
                            changed |= ui
                                .add(egui::DragValue::new(angle_deg).suffix("°"))
                                .changed();
                        });
                        ui.end_row();
                    }
                    ui.label("Re-place obstacles");
                    changed |= ui
                        .checkbox(&mut c.replace_obstacles, "at every reset")
                        .changed();
                    ui.end_row();
                    ui.label("Easy mode");
                    ui.horizontal(|ui| {
                        changed |= ui.checkbox(&mut c.easy, "").changed();
                        changed |= ui
                            .add_enabled(
                                c.easy,
                                egui::DragValue::new(&mut c.easy_radius)
                                    .range(8.0..=4000.0)
                                    .suffix(" px"),
                            )
                            .changed();
                    });
                    ui.end_row();
                });
            });
        egui::CollapsingHeader::new("Sensors")
            .default_open(true)
            .show(ui, |ui| {
                egui::Grid::new("sensors").num_columns(2).show(ui, |ui| {
                    ui.label("State");
                    let states = [
                        (StateType::LidarStuck, "lidar + spread"),
                        (StateType::LidarBearing, "lidar + bearing + spread"),
                        (StateType::Lidar, "lidar"),
                        (StateType::Position, "position"),
                    ];
                    let selected = states.iter().find(|(s, _)| *s == c.state);
                    egui::ComboBox::from_id_salt("state")
                        .selected_text(selected.map_or("", |(_, name)| *name))
                        .show_ui(ui, |ui| {
                            for (state, name) in states {
                                changed |= ui.selectable_value(&mut c.state, state, name).changed();
                            }
                        });
                    ui.end_row();
                    ui.label("Rays");
                    ui.horizontal(|ui| {
                        changed |= ui
                            .add(egui::DragValue::new(&mut c.rays).range(1..=360))
                            .changed();
                        ui.label(if c.rays % 2 == 1 {
                            "180° front"
                        } else {
                            "360°"
                        });
                    });
                    ui.end_row();
                    ui.label("Lidar");
                    ui.horizontal(|ui| {
                        changed |= ui
                            .radio_value(&mut c.lidar_mode, LidarMode::Swept, "swept")
                            .on_hover_text("How far the drone's box can fly along each ray")
                            .changed();
                        changed |= ui
                            .radio_value(&mut c.lidar_mode, LidarMode::Ray, "ray")
                            .on_hover_text("The thesis's distance from the drone's centre")
                            .changed();
                    });
                    ui.end_row();
                    ui.label("Lidar range");
                    changed |= ui
                        .add(
                            egui::DragValue::new(&mut c.lidar_range)
                                .range(1.0..=4000.0)
                                .suffix(" px"),
                        )
                        .changed();
                    ui.end_row();
                    ui.label("Target range");
                    changed |= ui
                        .add(
                            egui::DragValue::new(&mut c.target_range)
                                .range(1.0..=8000.0)
                                .suffix(" px"),
                        )
                        .changed();
                    ui.end_row();
                });
            });
        egui::CollapsingHeader::new("Rules")
            .default_open(true)
            .show(ui, |ui| {
                egui::Grid::new("rules").num_columns(2).show(ui, |ui| {
                    ui.label("Actions");
                    egui::ComboBox::from_id_salt("actions")
                        .selected_text(c.action_set.name())
                        .show_ui(ui, |ui| {
                            for set in ActionSet::ALL {
                                changed |= ui
                                    .selectable_value(
                                        &mut c.action_set,
                                        set,
                                        format!("{} ({})", set.name(), set.len()),
                                    )
                                    .changed();
                            }
                        });
                    ui.end_row();
                    ui.label("Reward");
                    egui::ComboBox::from_id_salt("reward")
                        .selected_text(c.reward.as_str())
                        .show_ui(ui, |ui| {
                            for name in REWARD_NAMES {
                                if ui.selectable_label(c.reward == name, name).clicked() {
                                    c.reward = name.to_owned();
                                    changed = true;
                                }
                            }
                        });
                    ui.end_row();
                    ui.label("Step limit");
                    let mut limited = c.max_steps.is_some();
                    ui.horizontal(|ui| {
                        if ui.checkbox(&mut limited, "").changed() {
                            c.max_steps = limited.then(|| c.default_max_steps());
                            changed = true;
                        }
                        match &mut c.max_steps {
                            Some(steps) => {
                                changed |= ui
                                    .add(egui::DragValue::new(steps).range(1..=100_000))
                                    .changed();
                            }
                            None => {
                                ui.label(format!("auto ({})", c.default_max_steps()));
                            }
                        }
                    });
                    ui.end_row();
                    ui.label("Speed (px/step)");
                    let k = &mut c.kinematics;
                    ui.horizontal(|ui| {
                        changed |= ui
                            .add(egui::DragValue::new(&mut k.min_speed).prefix("min "))
                            .changed();
                        changed |= ui
                            .add(egui::DragValue::new(&mut k.initial_speed).prefix("start "))
                            .changed();
                        changed |= ui
                            .add(egui::DragValue::new(&mut k.max_speed).prefix("max "))
                            .changed();
                    });
                    ui.end_row();
                    ui.label("Turn rate");
                    changed |= ui
                        .add(
                            egui::DragValue::new(&mut k.turn_rate_deg)
                                .range(0.1..=180.0)
                                .suffix("°/step"),
                        )
                        .changed();
                    ui.end_row();
                });
            });
        ui.horizontal(|ui| {
            ui.label("Seed");
            changed |= ui
                .add(egui::DragValue::new(&mut self.sandbox.seed))
                .changed();
            if ui.button("New seed").clicked() {
                let result = self.sandbox.regenerate();
                if let Err(e) = result {
                    self.complain(format!("{e:#}"));
                }
            }
            if ui.button("Reset (R)").clicked() {
                self.try_do(Sandbox::reset);
            }
        });
        if changed {
            match self.sandbox.apply() {
                Ok(()) => self.notice = None,
                Err(e) => self.complain(format!("{e:#}")),
            }
        }
        ui.separator();
        ui.label("Level file");
        ui.text_edit_singleline(&mut self.level_path);
        ui.horizontal(|ui| {
            let path = PathBuf::from(&self.level_path);
            if ui.button("Load level").clicked() {
                match self.sandbox.load_level_file(&path) {
                    Ok(()) => self.tell(format!("loaded {}", path.display())),
                    Err(e) => self.complain(format!("{e:#}")),
                }
            }
            if ui.button("Save level").clicked() {
                match self.sandbox.save_level(&path) {
                    Ok(()) => self.tell(format!("saved {}", path.display())),
                    Err(e) => self.complain(format!("{e:#}")),
                }
            }
        });
    }

    fn flight_tab(&mut self, ui: &mut Ui) {
        ui.label(RichText::new("Keyboard").strong());
        egui::Grid::new("keys")
            .num_columns(2)
            .striped(true)
            .show(ui, |ui| {
                for (keys, what) in KEY_HELP {
                    ui.monospace(keys);
                    ui.label(what);
                    ui.end_row();
                }
            });
        ui.separator();
        ui.label(RichText::new("Policy").strong());
        ui.horizontal(|ui| {
            ui.add(egui::TextEdit::singleline(&mut self.policy_path).hint_text("run directory"));
            if ui.button("Load").clicked() {
                let path = PathBuf::from(&self.policy_path);
                match self.sandbox.load_policy(&path) {
                    Ok(note) => self.tell(note),
                    Err(e) => self.complain(format!("{e:#}")),
                }
            }
        });
        let loaded = matches!(self.sandbox.pilot, Pilot::Policy(_));
        ui.add_enabled_ui(loaded, |ui| {
            ui.horizontal(|ui| {
                let label = if self.playing { "Pause" } else { "Play" };
                if ui.button(label).clicked() {
                    self.playing = !self.playing;
                }
                if ui.button("Step (N)").clicked() {
                    self.playing = false;
                    self.policy_steps(1);
                }
                if ui.button("Keyboard").clicked() {
                    self.playing = false;
                    self.sandbox.pilot = Pilot::Keyboard;
                }
            });
            ui.horizontal(|ui| {
                ui.label("Speed");
                ui.add_enabled(
                    !self.max_speed,
                    egui::Slider::new(&mut self.speed, 1.0..=50.0)
                        .logarithmic(true)
                        .suffix("×"),
                );
                ui.checkbox(&mut self.max_speed, "max");
            });
            if let Pilot::Policy(p) = &mut self.sandbox.pilot {
                ui.horizontal(|ui| {
                    ui.radio_value(&mut p.mode, ActionMode::Greedy, "greedy");
                    ui.radio_value(&mut p.mode, ActionMode::Sample, "sampled");
                });
                ui.label(RichText::new(p.source.display().to_string()).weak());
            }
            ui.checkbox(&mut self.sandbox.auto_reset, "Next episode when one ends");
        });
        ui.separator();
        ui.label(RichText::new("Show").strong());
        ui.checkbox(&mut self.layers.rays, "Lidar rays");
        ui.checkbox(&mut self.layers.trail, "Trail");
        ui.checkbox(&mut self.layers.path, "A* path");
        if ui.button("Fit view").clicked() {
            self.camera.follow_fit = true;
        }
    }

    fn training_tab(&mut self, ui: &mut Ui) {
        let running = self.training.job.is_some();
        ui.add_enabled_ui(!running, |ui| self.training_form(ui));
        ui.separator();
        let t = &mut self.training;
        match &t.job {
            None => {
                if ui.button("Start").clicked() {
                    self.start_job();
                }
            }
            Some(job) => {
                ui.horizontal(|ui| {
                    let paused = job.paused();
                    if ui.button(if paused { "Resume" } else { "Pause" }).clicked() {
                        job.set_paused(!paused);
                    }
                    if ui.button("Stop").clicked() {
                        job.stop();
                        t.status = "stopping after this update…".to_owned();
                    }
                });
            }
        }
        let t = &mut self.training;
        if !t.status.is_empty() {
            ui.label(&t.status);
        }
        ui.checkbox(&mut t.watch_live, "Fly the live policy here");
        if let Some(row) = t.metrics.last() {
            ui.label(format!(
                "{} env steps · {} episodes · SF {:.2} · {:.0} steps/s",
                row.env_steps, row.episodes, row.success_factor, row.steps_per_s
            ));
        }
        if let Some(row) = t.ued_rows.last() {
            ui.label(format!(
                "iteration {} · {:.0}×{:.0}, {:.1} obstacles · SF {:.2} · regret {:.2}",
                row.iteration, row.width, row.height, row.obstacles, row.protagonist_sf, row.regret
            ));
        }
        if t.job.is_none() && (!t.metrics.is_empty() || !t.ued_rows.is_empty()) {
            ui.horizontal(|ui| {
                ui.add(egui::TextEdit::singleline(&mut t.save_to).hint_text("copy policy to…"));
                if ui.button("Save policy").clicked() {
                    let result =
                        copy_policy(&PathBuf::from(&t.out_dir), &PathBuf::from(&t.save_to));
                    match result {
                        Ok(()) => t.status = format!("saved the policy to {}", t.save_to),
                        Err(e) => t.status = format!("{e:#}"),
                    }
                }
            });
        }
    }

    fn training_form(&mut self, ui: &mut Ui) {
        let t = &mut self.training;
        egui::Grid::new("training").num_columns(2).show(ui, |ui| {
            ui.label("Run");
            egui::ComboBox::from_id_salt("run kind")
                .selected_text(match t.kind {
                    RunKind::Train => "train".to_owned(),
                    RunKind::Ued(m) => format!("ued: {}", m.name()),
                })
                .show_ui(ui, |ui| {
                    ui.selectable_value(&mut t.kind, RunKind::Train, "train");
                    for method in Method::ALL {
                        ui.selectable_value(
                            &mut t.kind,
                            RunKind::Ued(method),
                            format!("ued: {}", method.name()),
                        );
                    }
                });
            ui.end_row();
            ui.label("Algorithm");
            ui.horizontal(|ui| {
                for algo in [Algorithm::Ppo, Algorithm::A2c, Algorithm::Dqn] {
                    let allowed = algo != Algorithm::Dqn || t.kind == RunKind::Train;
                    ui.add_enabled_ui(allowed, |ui| {
                        ui.radio_value(&mut t.algorithm, algo, algo.name());
                    });
                }
            });
            ui.end_row();
            if t.kind == RunKind::Train {
                ui.label("Env");
                egui::ComboBox::from_id_salt("train env")
                    .selected_text(t.env.map_or("grid".to_owned(), |p| format!("env {p}")))
                    .show_ui(ui, |ui| {
                        ui.selectable_value(&mut t.env, None, "grid");
                        for preset in EnvPreset::grid() {
                            ui.selectable_value(&mut t.env, Some(preset), format!("env {preset}"));
                        }
                    });
                ui.end_row();
            }
            if t.kind == RunKind::Ued(Method::Thesis) {
                ui.label("Antagonist");
                ui.add(
                    egui::TextEdit::singleline(&mut t.antagonist)
                        .hint_text("trained run directory"),
                );
                ui.end_row();
            }
            ui.label("Env steps");
            ui.add(
                egui::DragValue::new(&mut t.million_steps)
                    .range(0.01..=1000.0)
                    .speed(0.1)
                    .suffix(" M"),
            );
            ui.end_row();
            ui.label("Minutes");
            ui.add(
                egui::DragValue::new(&mut t.max_minutes)
                    .range(0.1..=1440.0)
                    .speed(0.1),
            );
            ui.end_row();
            ui.label("Seed");
            ui.add(egui::DragValue::new(&mut t.seed));
            ui.end_row();
            ui.label("Output");
            ui.text_edit_singleline(&mut t.out_dir);
            ui.end_row();
            ui.checkbox(&mut t.record, "Rerun log");
            ui.add_enabled(
                t.record,
                egui::TextEdit::singleline(&mut t.rerun_path).hint_text("FILE.rrd"),
            );
            ui.end_row();
        });
        ui.label(RichText::new("Sensors, actions and reward come from the Simulation tab.").weak());
    }

    /// The job the training form describes.
    pub fn job_spec(&self) -> anyhow::Result<JobSpec> {
        let t = &self.training;
        let sensors = self.sandbox.config.clone();
        let budget = Budget {
            env_steps: Some((t.million_steps * 1e6) as u64),
            episodes: None,
            max_minutes: Some(t.max_minutes),
        };
        let dir = PathBuf::from(&t.out_dir);
        if t.out_dir.trim().is_empty() {
            anyhow::bail!("give an output directory for the run");
        }
        let mut train = TrainConfig::defaults(t.algorithm);
        train.validate().map_err(anyhow::Error::msg)?;
        let rerun = t
            .record
            .then(|| Destination::File(PathBuf::from(&t.rerun_path)));
        let kind = match t.kind {
            RunKind::Train => {
                let (env, sim) = match t.env {
                    Some(preset) => (
                        EnvSpec::Single,
                        SimConfig {
                            width: preset.width(),
                            height: preset.height(),
                            obstacles: preset.obstacle_count(sensors.object_size),
                            ..sensors
                        },
                    ),
                    None => (EnvSpec::Grid, sensors),
                };
                sim.validate()?;
                JobKind::Train(Box::new(RunConfig::new(t.seed, env, sim, train)))
            }
            RunKind::Ued(method) => {
                if t.algorithm == Algorithm::Dqn {
                    train = TrainConfig::defaults(Algorithm::Ppo);
                }
                let mut config = UedConfig::new(method, t.seed);
                config.sim = sensors;
                config.train = train;
                if method == Method::Thesis {
                    config.antagonist = Some(PathBuf::from(&t.antagonist));
                }
                config.validate()?;
                JobKind::Ued(Box::new(config))
            }
        };
        Ok(JobSpec {
            kind,
            budget,
            dir,
            rerun,
        })
    }

    pub fn start_job(&mut self) {
        match self.job_spec() {
            Ok(spec) => {
                let t = &mut self.training;
                t.metrics.clear();
                t.ued_rows.clear();
                t.live_level = None;
                t.status = format!("running into {}", spec.dir.display());
                t.job = Some(Job::spawn(spec));
            }
            Err(e) => self.training.status = format!("{e:#}"),
        }
    }

    fn poll_job(&mut self) {
        let Some(job) = &self.training.job else {
            return;
        };
        // Read before polling: a worker that had ended has sent all it ever will.
        let ended = job.is_finished();
        let messages = job.poll();
        let dir = job.spec.dir.clone();
        let mut finished = false;
        for message in messages {
            match message {
                Progress::Train(row) => self.training.metrics.push(row),
                Progress::Ued(row, level) => {
                    self.training.ued_rows.push(*row);
                    self.training.live_level = Some(*level);
                }
                Progress::Policy(policy, run) => {
                    if self.training.watch_live {
                        self.fly_live(*policy, *run, dir.clone());
                    }
                }
                Progress::Finished { env_steps } => {
                    self.training.status = format!(
                        "finished: {env_steps} env steps; files in {}",
                        dir.display()
                    );
                    finished = true;
                }
                Progress::Failed(e) => {
                    self.training.status = format!("failed: {e}");
                    finished = true;
                }
            }
        }
        // A worker that ended without a last word panicked; say so rather than wait.
        let vanished = ended && !finished;
        if vanished {
            self.training.status = "the run stopped unexpectedly (see the terminal)".to_owned();
        }
        if finished || vanished {
            self.training.job = None;
        }
    }

    /// Flies a fresh copy of the run's policy, in the curriculum's latest level if there is one.
    fn fly_live(&mut self, policy: crate::agent::MlpPolicy, run: RunConfig, dir: PathBuf) {
        if let Some(level) = self.training.live_level.clone()
            && let Err(e) = self.sandbox.load_level(level)
        {
            self.complain(format!("{e:#}"));
        }
        self.sandbox.install_policy(policy, run, dir);
        self.playing = true;
    }

    // --------------------------------------------------------------- right panel

    fn readings(&mut self, ui: &mut Ui) {
        let env = self.sandbox.env();
        let config = env.config();
        ui.label(RichText::new("Observation").strong());
        let obs = env.observation();
        let names = observation_names(config);
        egui::Grid::new("obs").num_columns(3).show(ui, |ui| {
            for (name, value) in names.iter().zip(obs) {
                ui.monospace(name);
                ui.monospace(format!("{value:+.3}"));
                signed_bar(ui, *value);
                ui.end_row();
            }
        });
        ui.separator();
        ui.label(RichText::new("Reward").strong());
        let terms = self
            .sandbox
            .last
            .map(|i| i.reward_terms)
            .unwrap_or_default();
        egui::Grid::new("reward").num_columns(3).show(ui, |ui| {
            for (name, value) in [
                ("finish", terms.finish),
                ("closer", terms.closer),
                ("laser", terms.laser),
                ("stuck", terms.stuck),
                ("total", terms.total()),
            ] {
                ui.monospace(name);
                ui.monospace(format!("{value:+.3}"));
                signed_bar(ui, value / 10.0);
                ui.end_row();
            }
        });
        let info = self.sandbox.last.unwrap_or_default();
        ui.label(format!(
            "step {} / {} · return {:+.2}",
            info.episode_steps,
            env.max_steps(),
            info.episode_return
        ));
        ui.label(format!(
            "speed {:.1} px/step · heading {:.0}°",
            env.drone().speed,
            env.drone().angle_deg
        ));
        if let Some(end) = self.sandbox.last_end {
            let (text, color) = match end.outcome {
                Outcome::ReachedTarget => ("reached the target", Color32::from_rgb(40, 160, 80)),
                Outcome::Collided => ("collided", ui.visuals().error_fg_color),
                _ => ("timed out", ui.visuals().warn_fg_color),
            };
            ui.label(
                RichText::new(format!(
                    "last episode: {text} in {} steps, return {:+.1}",
                    end.steps, end.episode_return
                ))
                .color(color),
            );
        }
        ui.label(format!("episodes flown: {}", self.sandbox.episodes));
        if let Pilot::Policy(p) = &self.sandbox.pilot {
            ui.separator();
            ui.label(RichText::new("Action probabilities").strong());
            let set = config.action_set;
            for (i, prob) in p.probabilities.iter().enumerate() {
                let name = set.action_name(i).unwrap_or("?");
                ui.add(
                    egui::ProgressBar::new(*prob)
                        .desired_height(14.0)
                        .text(format!("{name} {:.0}%", prob * 100.0)),
                );
            }
        }
    }

    // -------------------------------------------------------------- bottom panel

    fn curves(&mut self, ui: &mut Ui) {
        use egui_plot::{Legend, Line, Plot, PlotPoints};
        let t = &self.training;
        let series = |f: &dyn Fn(&MetricsRow) -> f64| -> PlotPoints<'static> {
            t.metrics
                .iter()
                .map(|r| [r.env_steps as f64, f(r)])
                .collect()
        };
        let ued = |f: &dyn Fn(&UedRow) -> f64| -> PlotPoints<'static> {
            t.ued_rows
                .iter()
                .map(|r| [r.env_steps as f64, f(r)])
                .collect()
        };
        let height = (ui.available_height() - 8.0).max(150.0);
        ui.columns(3, |columns| {
            Plot::new("success")
                .height(height)
                .legend(Legend::default())
                .x_axis_label("env steps")
                .show(&mut columns[0], |plot| {
                    if t.ued_rows.is_empty() {
                        plot.line(Line::new(
                            "success factor",
                            series(&|r| f64::from(r.success_factor)),
                        ));
                    } else {
                        plot.line(Line::new(
                            "protagonist SF",
                            ued(&|r| f64::from(r.protagonist_sf)),
                        ));
                        plot.line(Line::new(
                            "antagonist SF",
                            ued(&|r| f64::from(r.antagonist_sf)),
                        ));
                    }
                });
            Plot::new("return")
                .height(height)
                .legend(Legend::default())
                .x_axis_label("env steps")
                .show(&mut columns[1], |plot| {
                    if t.ued_rows.is_empty() {
                        plot.line(Line::new(
                            "mean return",
                            series(&|r| f64::from(r.mean_return)),
                        ));
                        plot.line(Line::new(
                            "policy loss",
                            series(&|r| f64::from(r.policy_loss)),
                        ));
                        plot.line(Line::new(
                            "value loss",
                            series(&|r| f64::from(r.value_loss)),
                        ));
                        plot.line(Line::new("entropy", series(&|r| f64::from(r.entropy))));
                    } else {
                        plot.line(Line::new("regret", ued(&|r| f64::from(r.regret))));
                    }
                });
            Plot::new("difficulty")
                .height(height)
                .legend(Legend::default())
                .x_axis_label("env steps")
                .show(&mut columns[2], |plot| {
                    if t.ued_rows.is_empty() {
                        plot.line(Line::new(
                            "steps/s (k)",
                            series(&|r| f64::from(r.steps_per_s) / 1e3),
                        ));
                    } else {
                        plot.line(Line::new("obstacles", ued(&|r| f64::from(r.obstacles))));
                        plot.line(Line::new(
                            "density %",
                            ued(&|r| f64::from(r.density) * 100.0),
                        ));
                        plot.line(Line::new(
                            "width / 100",
                            ued(&|r| f64::from(r.width) / 100.0),
                        ));
                    }
                });
        });
    }

    // ------------------------------------------------------------------- centre

    fn world_view(&mut self, ui: &mut Ui) {
        let rect = ui.available_rect_before_wrap();
        let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
        let ppp = ui.ctx().pixels_per_point();
        let viewport = Vec2::new(rect.width(), rect.height()) * ppp;
        let level = self.sandbox.env().level();
        let world = Vec2::new(level.width, level.height);
        self.camera.keep_fitted(world, viewport);
        if response.hovered() {
            let (scroll, zoom, pointer) = ui.input(|i| {
                (
                    i.smooth_scroll_delta.y,
                    i.zoom_delta(),
                    i.pointer.hover_pos(),
                )
            });
            let factor = zoom * (scroll * 0.002).exp();
            if (factor - 1.0).abs() > 1e-4
                && let Some(pointer) = pointer
            {
                let cursor = Vec2::new(pointer.x - rect.min.x, pointer.y - rect.min.y) * ppp;
                self.camera.zoom_at(cursor, viewport, factor);
            }
        }
        if response.dragged() {
            let d = response.drag_delta();
            self.camera.pan(Vec2::new(d.x, d.y) * ppp);
        }
        if response.double_clicked() {
            self.camera.follow_fit = true;
        }
        let path = if self.layers.path {
            self.sandbox.path().map(<[Vec2]>::to_vec)
        } else {
            None
        };
        let scene = Scene::of_env(
            self.sandbox.env(),
            &self.sandbox.trail,
            path.as_deref(),
            self.layers,
        );
        ui.painter().add(egui_wgpu::Callback::new_paint_callback(
            rect,
            WorldCallback {
                scene: Arc::new(scene),
                camera: self.camera,
                viewport_px: viewport,
            },
        ));
        let level = self.sandbox.env().level();
        let pilot = match &self.sandbox.pilot {
            Pilot::Keyboard => "keyboard".to_owned(),
            Pilot::Policy(p) => format!(
                "{} policy ({})",
                p.run.train.algorithm,
                if p.mode == ActionMode::Greedy {
                    "greedy"
                } else {
                    "sampled"
                }
            ),
        };
        ui.painter().text(
            rect.left_top() + egui::vec2(8.0, 6.0),
            egui::Align2::LEFT_TOP,
            format!(
                "{:.0}×{:.0} · {} obstacles ({:.1} %) · seed {} · {pilot}{}",
                level.width,
                level.height,
                level.obstacles.len(),
                level.density() * 100.0,
                self.sandbox.seed,
                if self.playing { " · playing" } else { "" }
            ),
            egui::FontId::proportional(13.0),
            Color32::from_gray(225),
        );
    }
}

fn is_motion_key(key: Key) -> bool {
    matches!(
        key,
        Key::W
            | Key::A
            | Key::S
            | Key::D
            | Key::Q
            | Key::E
            | Key::ArrowUp
            | Key::ArrowDown
            | Key::ArrowLeft
            | Key::ArrowRight
            | Key::Plus
            | Key::Equals
            | Key::Minus
    )
}

/// Names of the observation's entries, in the env's order.
pub fn observation_names(config: &SimConfig) -> Vec<String> {
    match config.state {
        StateType::Lidar | StateType::LidarStuck | StateType::LidarBearing => {
            let mut names: Vec<String> = (0..config.rays).map(|i| format!("ray {i}")).collect();
            names.extend(["speed", "target fwd", "target lat"].map(str::to_owned));
            if config.state == StateType::LidarBearing {
                names.extend(["bearing fwd", "bearing lat"].map(str::to_owned));
            }
            if config.state != StateType::Lidar {
                names.push("spread".to_owned());
            }
            names
        }
        StateType::Position => ["x", "y", "cos", "sin", "speed", "target x", "target y"]
            .map(str::to_owned)
            .to_vec(),
    }
}

/// A bar for a value in [-1, 1], growing right (positive) or left (negative) from the middle.
fn signed_bar(ui: &mut Ui, value: f32) {
    let (rect, _) = ui.allocate_exact_size(egui::vec2(70.0, 10.0), egui::Sense::hover());
    let painter = ui.painter();
    painter.rect_filled(rect, 2.0, ui.visuals().extreme_bg_color);
    let v = value.clamp(-1.0, 1.0);
    let mid = rect.center().x;
    let end = mid + v * rect.width() / 2.0;
    let bar = egui::Rect::from_x_y_ranges(mid.min(end)..=mid.max(end), rect.y_range());
    let color = if v >= 0.0 {
        Color32::from_rgb(70, 140, 220)
    } else {
        Color32::from_rgb(220, 110, 60)
    };
    painter.rect_filled(bar, 0.0, color);
}

/// Copies a run's policy and config into `to` (the "save the trained policy" button).
fn copy_policy(from: &std::path::Path, to: &std::path::Path) -> anyhow::Result<()> {
    use crate::agent::checkpoint::{CONFIG_FILE, POLICY_FILE};
    use anyhow::Context;
    if to.as_os_str().is_empty() {
        anyhow::bail!("give a directory to save the policy to");
    }
    std::fs::create_dir_all(to).with_context(|| format!("cannot create {}", to.display()))?;
    for name in [CONFIG_FILE, POLICY_FILE] {
        let bytes = std::fs::read(from.join(name))
            .with_context(|| format!("cannot read {}", from.join(name).display()))?;
        crate::fsutil::write_atomic(&to.join(name), &bytes)
            .with_context(|| format!("cannot write {}", to.join(name).display()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_observation_entry_has_a_name() {
        for state in [
            StateType::Lidar,
            StateType::LidarStuck,
            StateType::LidarBearing,
            StateType::Position,
        ] {
            let config = SimConfig {
                state,
                ..SimConfig::default()
            };
            let names = observation_names(&config);
            assert_eq!(names.len(), config.observation_size(), "{state:?}");
        }
        let bearing = SimConfig {
            state: StateType::LidarBearing,
            ..SimConfig::default()
        };
        assert_eq!(
            observation_names(&bearing)[9..],
            [
                "speed",
                "target fwd",
                "target lat",
                "bearing fwd",
                "bearing lat",
                "spread"
            ]
        );
    }
}
