//! The sandbox's egui layout: parameters and tools on the left, the live readings on the
//! right, training curves at the bottom while a run has some, the world in the middle.
//!
//! [`SandboxApp::ui`] is the whole frame. The window, offscreen rendering and the GUI tests
//! all call it, so what the tests and screenshots see is what the window shows.
//!
//! This file holds the app's state, the frame's layout and the notice line; each panel is an
//! `impl SandboxApp` block of its own file, named for it: `simulation_tab.rs`,
//! `flight_tab.rs`, `level_tab.rs` (the workshop: editing, saving, sending, racing),
//! `training_tab.rs` (the form and the run's status) with `curriculum_view.rs` (the
//! curriculum's buffer), `readings.rs` (right), `curves.rs` (bottom), `world_view.rs`
//! (middle) with `edit_view.rs` (its edit mode). `keys.rs` turns egui's key events into
//! [`Playback`] and editor calls and `training_run.rs` starts the run and takes in what it
//! reports. Nothing is decided in the views that a test would need a window for: playback
//! is [`super::playback`], editing [`super::editor`] and [`super::workshop`], racing
//! [`super::race`], the job a form describes [`job_form`].

use std::time::Instant;

use egui::{RichText, Ui};
use glam::Vec2;

use super::camera::Camera;
use super::playback::{Complaint, Playback};
use super::sandbox::Sandbox;
use super::scene::Layers;
use super::workshop::Workshop;
use quadseek_sim::Outcome;
use quadseek_sim::error::describe;

mod curriculum_view;
pub mod curves;
mod edit_view;
mod flight_tab;
pub mod job_form;
mod keys;
mod level_tab;
mod readings;
mod simulation_tab;
mod training_run;
mod training_tab;
mod world_view;

pub use job_form::{JobForm, RunKind};
pub use training_tab::TrainingPanel;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tab {
    Simulation,
    Flight,
    Level,
    Training,
}

/// A message line under the tabs: what the last action did, or why it failed.
#[derive(Clone, Debug, PartialEq)]
pub struct Notice {
    pub text: String,
    pub error: bool,
}

pub struct SandboxApp {
    pub sandbox: Sandbox,
    pub camera: Camera,
    pub layers: Layers,
    pub tab: Tab,
    /// Play, pause and speed of the policy, and the timing of keyboard steps.
    pub playback: Playback,
    pub notice: Option<Notice>,
    pub level_path: String,
    pub policy_path: String,
    pub training: TrainingPanel,
    pub workshop: Workshop,
    /// Where the world view was drawn last frame, and the points-to-pixels scale.
    world_rect: egui::Rect,
    pixels_per_point: f32,
    /// `Tab` toggled edit mode last frame (whose focus move egui still makes).
    tabbed: bool,
    last_frame: Option<Instant>,
}

impl SandboxApp {
    pub fn new(sandbox: Sandbox) -> SandboxApp {
        let level = sandbox.env().level();
        let world = Vec2::new(level.width(), level.height());
        SandboxApp {
            camera: Camera::fit(world, Vec2::new(800.0, 600.0)),
            workshop: Workshop::new(&sandbox),
            sandbox,
            layers: Layers::default(),
            tab: Tab::Simulation,
            playback: Playback::default(),
            notice: None,
            level_path: "assets/levels/".to_owned(),
            policy_path: String::new(),
            training: TrainingPanel::default(),
            world_rect: egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(800.0, 600.0)),
            pixels_per_point: 1.0,
            tabbed: false,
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

    /// Shows a playback call's complaint, if it had one.
    fn report(&mut self, result: Result<(), Complaint>) {
        if let Err(complaint) = result {
            self.complain(complaint);
        }
    }

    /// Starts or stops edit mode (`Tab`); editing pauses the policy.
    pub fn set_editing(&mut self, on: bool) {
        self.workshop.set_editing(on, &self.sandbox);
        if on {
            self.playback.playing = false;
            self.tell("editing: click adds, drag moves or resizes, right-click removes, Tab flies");
        } else {
            self.tell("flying the level as edited: keys, or a policy from the Flight tab");
        }
    }

    fn try_do(&mut self, what: impl FnOnce(&mut Sandbox) -> crate::error::Result<()>) {
        if let Err(e) = what(&mut self.sandbox) {
            self.complain(describe(&e));
        }
    }

    /// The whole frame.
    pub fn ui(&mut self, ui: &mut Ui) {
        let now = Instant::now();
        let dt = self
            .last_frame
            .map_or(0.0, |t| (now - t).as_secs_f32().min(0.1));
        self.last_frame = Some(now);
        self.training.note_run();
        self.poll_job();
        self.keyboard(ui, dt);
        let played = self.playback.play(&mut self.sandbox, dt);
        self.report(played);
        if self
            .workshop
            .race
            .as_ref()
            .is_some_and(|r| r.level() != self.sandbox.env().level())
        {
            self.workshop.race = None;
            self.tell("the race ended: the sandbox flies another level now");
        }
        if let Err(e) = self.workshop.fly_race(dt) {
            self.workshop.race = None;
            self.complain(format!("the race stopped: {}", describe(&e)));
        }

        egui::Panel::left("controls")
            .default_size(330.0)
            .show(ui, |ui| self.left_panel(ui));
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
        // After the panels, so an edit made this frame is flown (and checked) at once.
        if self.workshop.editing
            && let Err(e) = self.workshop.sync(&mut self.sandbox)
        {
            self.complain(describe(&e));
        }

        let busy = self.playback.playing
            || self.training.job.is_some()
            || self.workshop.race_playback.playing
            || ui.input(|i| i.keys_down.iter().any(|k| keys::is_motion_key(*k)));
        if busy {
            ui.ctx().request_repaint();
        } else if self.workshop.editing && self.workshop.watch.pending() {
            // Soon, not at once: the A* verdict comes from another thread.
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(15));
        }
    }

    /// The left panel: the tabs, the notice line and the open tab.
    fn left_panel(&mut self, ui: &mut Ui) {
        ui.horizontal(|ui| {
            ui.heading("quadseek");
            ui.label(RichText::new(env!("CARGO_PKG_VERSION")).weak());
        });
        ui.horizontal(|ui| {
            ui.selectable_value(&mut self.tab, Tab::Simulation, "Simulation");
            ui.selectable_value(&mut self.tab, Tab::Flight, "Flight");
            ui.selectable_value(&mut self.tab, Tab::Level, "Level");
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
            Tab::Level => self.level_tab(ui),
            Tab::Training => self.training_tab(ui),
        });
    }
}

/// How an ended episode reads in the panels, and its colour.
fn outcome_text(outcome: Outcome, visuals: &egui::Visuals) -> (&'static str, egui::Color32) {
    match outcome {
        Outcome::ReachedTarget => (
            "reached the target",
            color32(quadseek_telemetry::palette::SUCCESS_TEXT),
        ),
        Outcome::Collided => ("collided", visuals.error_fg_color),
        Outcome::TimedOut => ("timed out", visuals.warn_fg_color),
        Outcome::Running => ("flying", visuals.text_color()),
    }
}

/// A colour of [`quadseek_telemetry::palette`]'s panel colours as egui takes it.
fn color32([r, g, b]: [u8; 3]) -> egui::Color32 {
    egui::Color32::from_rgb(r, g, b)
}
