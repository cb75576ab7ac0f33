//! The Flight tab: the key map, loading a policy, its playback (play, pause, single step,
//! speed, greedy or sampled actions) and which layers the world view draws.

use std::path::PathBuf;

use egui::{RichText, Ui};

use super::SandboxApp;
use crate::controls::KEY_HELP;
use crate::sandbox::Pilot;
use quadseek_learn::agent::ActionMode;
use quadseek_sim::error::describe;

impl SandboxApp {
    /// The key map, the policy and its playback, and what the world view shows.
    pub(super) fn flight_tab(&mut self, ui: &mut Ui) {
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
        // The button first: the field then takes the width left, never more.
        ui.horizontal(|ui| {
            if ui.button("Load").clicked() {
                let path = PathBuf::from(&self.policy_path);
                match self.sandbox.load_policy(&path) {
                    Ok(note) => self.tell(note),
                    Err(e) => self.complain(describe(&e)),
                }
            }
            ui.add(egui::TextEdit::singleline(&mut self.policy_path).hint_text("run directory"));
        });
        let planner_hint = "The classical pilot: shortest paths on the map it fuses from its \
                            own lidar (unknown is free), replanned as the map fills";
        if ui
            .button("Fly the planner")
            .on_hover_text(planner_hint)
            .clicked()
        {
            let flown = self.sandbox.fly_planner();
            self.report(flown.map_err(|e| describe(&e)));
        }
        let loaded = self.sandbox.pilot.flies_itself();
        ui.add_enabled_ui(loaded, |ui| {
            ui.horizontal(|ui| {
                let label = if self.playback.playing {
                    "Pause"
                } else {
                    "Play"
                };
                if ui.button(label).clicked() {
                    self.playback.playing = !self.playback.playing;
                }
                if ui.button("Step (N)").clicked() {
                    self.playback.playing = false;
                    let stepped = self.playback.policy_steps(&mut self.sandbox, 1);
                    self.report(stepped);
                }
                if ui.button("Keyboard").clicked() {
                    self.playback.playing = false;
                    self.sandbox.pilot = Pilot::Keyboard;
                }
            });
            ui.horizontal(|ui| {
                ui.label("Speed");
                ui.add_enabled(
                    !self.playback.max_speed,
                    egui::Slider::new(&mut self.playback.speed, 1.0..=50.0)
                        .logarithmic(true)
                        .suffix("×"),
                );
                ui.checkbox(&mut self.playback.max_speed, "max");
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
        let conditions = self.sandbox.env().conditions();
        ui.add_enabled_ui(conditions.has_lidar_noise(), |ui| {
            ui.checkbox(&mut self.layers.sensed, "Rays as sensed")
                .on_hover_text(
                    "The noisy lidar's readings beside the true rays (with lidar noise on)",
                );
        });
        ui.add_enabled_ui(self.sandbox.env().config().quadrotor().is_some(), |ui| {
            ui.checkbox(&mut self.layers.wind, "Wind").on_hover_text(
                "An arrow at the drone (a drone's side per m/s) and streaks the air carries",
            );
        });
        ui.add_enabled_ui(self.sandbox.map().is_some(), |ui| {
            ui.checkbox(&mut self.layers.map, "Fused map")
                .on_hover_text(
                    "What the drone has sensed: cells seen free and occupied (the lidar_map \
                 states, or the planner flying)",
                );
            ui.checkbox(&mut self.layers.plan, "Planner's path");
        });
        ui.checkbox(&mut self.layers.trail, "Trail");
        ui.checkbox(&mut self.layers.path, "A* path");
        if ui.button("Fit view").clicked() {
            self.camera.follow_fit = true;
        }
    }
}
