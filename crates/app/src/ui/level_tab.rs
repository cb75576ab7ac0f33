//! The Level tab, the workshop: edit mode and its snap grid, undo and redo, the level's
//! size, obstacle count, density and A* verdict (live while dragging), saving it under a
//! name, sending it to the running curriculum, and racing two pilots on it.

use egui::{RichText, Ui};
use quadseek_sim::error::describe;

use super::{SandboxApp, color32, outcome_text};
use crate::race::Entrant;
use crate::runner::JobKind;
use quadseek_sim::level::Verdict;
use quadseek_sim::{Level, Outcome};
use quadseek_telemetry::palette;

impl SandboxApp {
    pub(super) fn level_tab(&mut self, ui: &mut Ui) {
        self.edit_section(ui);
        ui.separator();
        self.facts_section(ui);
        ui.separator();
        self.save_section(ui);
        ui.separator();
        self.race_section(ui);
    }

    /// Edit mode, the grid, undo and redo, and a fresh level to draw on.
    fn edit_section(&mut self, ui: &mut Ui) {
        ui.label(RichText::new("Edit").strong());
        let mut editing = self.workshop.editing;
        if ui
            .toggle_value(&mut editing, "Edit the level (Tab)")
            .on_hover_text(
                "Click: add an obstacle · drag: move · drag an edge or corner: resize · \
                 right-click or Delete: remove · drag the drone, its heading handle or the target",
            )
            .changed()
        {
            self.set_editing(editing);
        }
        let editor = &mut self.workshop.editor;
        ui.horizontal(|ui| {
            ui.checkbox(&mut editor.snap, "Snap to grid");
            ui.add_enabled(
                editor.snap,
                egui::DragValue::new(&mut editor.grid)
                    .range(1.0..=128.0)
                    .suffix(" px"),
            );
        });
        ui.horizontal(|ui| {
            if ui
                .add_enabled(editor.can_undo(), egui::Button::new("Undo (Ctrl+Z)"))
                .clicked()
            {
                editor.undo();
            }
            if ui
                .add_enabled(editor.can_redo(), egui::Button::new("Redo (Ctrl+Shift+Z)"))
                .clicked()
            {
                editor.redo();
            }
        });
        ui.horizontal(|ui| {
            if ui.button("Clear obstacles").clicked() {
                let cleared = self.workshop.editor.level().edited(|d| d.obstacles.clear());
                match cleared {
                    Ok(level) => self.edit_to(level),
                    Err(e) => self.complain(describe(&e)),
                }
            }
            if ui
                .button("New empty level")
                .on_hover_text(
                    "The Simulation tab's width and height, the drone left, the target right",
                )
                .clicked()
            {
                let g = &self.sandbox.draft.generator;
                match Level::open(g.width, g.height, g.object_size) {
                    Ok(level) => self.edit_to(level),
                    Err(e) => self.complain(describe(&e)),
                }
            }
        });
    }

    /// Replaces the edited level (an undo step) and turns edit mode on.
    fn edit_to(&mut self, level: Level) {
        self.set_editing(true);
        self.workshop.editor.replace(level);
    }

    /// Size, obstacles, density, the A* verdict and the last refusal.
    fn facts_section(&mut self, ui: &mut Ui) {
        let level = self.sandbox.env().level();
        let walls = level.obstacles().iter().filter(|o| o.is_wall()).count();
        ui.label(format!(
            "{:.0}×{:.0} px · {} obstacles ({walls} walls) · {:.1} % covered",
            level.width(),
            level.height(),
            level.obstacles().len(),
            100.0 * level.density()
        ));
        if !self.workshop.editing {
            ui.label(RichText::new("Edit the level to check it live with A*.").weak());
            return;
        }
        let (text, good) = match self.workshop.verdict() {
            None => ("checking…".to_owned(), true),
            Some((verdict, current)) => {
                let stale = if current { "" } else { " (checking…)" };
                match verdict {
                    Verdict::Feasible(path) => {
                        let length: f32 = path.windows(2).map(|w| w[0].distance(w[1])).sum();
                        (format!("feasible: A* path {length:.0} px{stale}"), true)
                    }
                    Verdict::Infeasible => (
                        format!("infeasible: no way from the drone to the target{stale}"),
                        false,
                    ),
                    Verdict::Undecided(why) => {
                        (format!("undecided: {}{stale}", why.reason()), false)
                    }
                }
            }
        };
        let color = if good {
            color32(palette::SUCCESS_TEXT)
        } else {
            ui.visuals().error_fg_color
        };
        ui.label(RichText::new(text).color(color));
        if let Some(why) = &self.workshop.editor.refusal {
            ui.label(RichText::new(why).color(ui.visuals().error_fg_color));
        }
    }

    /// Saving under a name, and sending to the running curriculum.
    fn save_section(&mut self, ui: &mut Ui) {
        ui.label(RichText::new("Save and share").strong());
        let w = &mut self.workshop;
        ui.horizontal(|ui| {
            ui.add(egui::TextEdit::singleline(&mut w.name).hint_text("name or path.json"));
            ui.checkbox(&mut w.replace, "replace");
        });
        if let Ok(path) = w.save_path() {
            ui.label(RichText::new(format!("saves to {}", path.display())).weak());
        }
        ui.horizontal(|ui| {
            if ui.button("Save level").clicked() {
                match self.workshop.save(&self.sandbox) {
                    Ok(path) => self.tell(format!("saved {}", path.display())),
                    Err(e) => self.complain(describe(&e)),
                }
            }
            let reason = self.send_blocker();
            let send = ui
                .add_enabled(reason.is_none(), egui::Button::new("Send to curriculum"))
                .on_disabled_hover_text(reason.clone().unwrap_or_default());
            if send.clicked() {
                self.send_to_curriculum();
            }
        });
        if let Some(reason) = self.send_blocker() {
            ui.label(RichText::new(reason).weak());
        }
    }

    /// Why the level cannot be sent to a curriculum now (`None` when it can).
    fn send_blocker(&self) -> Option<String> {
        match &self.training.job {
            None => Some(
                "No curriculum is running: start a PLR, ACCEL or SFL run in the Training tab to send levels to it."
                    .to_owned(),
            ),
            Some(job) => match &job.spec.kind {
                JobKind::Train(_) => Some(
                    "The Training tab runs plain training, which has no curriculum to send levels to."
                        .to_owned(),
                ),
                JobKind::Ued(config) => config.method.no_buffer_reason().map(str::to_owned),
            },
        }
    }

    /// Sends the level on screen to the running curriculum's buffer.
    pub fn send_to_curriculum(&mut self) {
        let name = self.workshop.send_name();
        let result = match &self.training.job {
            None => Err(self.send_blocker().unwrap_or_default()),
            Some(job) => job.submit(&name, self.sandbox.env().level()),
        };
        match result {
            Ok(()) => self.tell(format!(
                "sent `{name}`: the curriculum scores it at its next iteration (Training tab)"
            )),
            Err(e) => self.complain(e),
        }
    }

    /// Two pilots on the level: who they are, the start, and how each ended.
    fn race_section(&mut self, ui: &mut Ui) {
        ui.label(RichText::new("Race").strong());
        let default_dir = self.policy_path.clone();
        for (lane, entrant) in self.workshop.entrants.iter_mut().enumerate() {
            ui.horizontal(|ui| {
                let color = if lane == 0 {
                    palette::DRONE
                } else {
                    palette::RIVAL
                };
                let colour = if lane == 0 { "blue" } else { "teal" };
                ui.label(RichText::new(colour).color(color32(palette::to_rgb8(color))));
                // Who flies the lane: a policy's run folder, the oracle or the planner.
                let mut pilot = match entrant {
                    Entrant::Policy(_) => 0,
                    Entrant::Oracle => 1,
                    Entrant::Planner => 2,
                };
                let before = pilot;
                for (value, name) in [(0, "policy"), (1, "oracle"), (2, "planner")] {
                    ui.radio_value(&mut pilot, value, name);
                }
                if pilot != before {
                    *entrant = match pilot {
                        1 => Entrant::Oracle,
                        2 => Entrant::Planner,
                        _ => Entrant::Policy(default_dir.clone()),
                    };
                }
                if let Entrant::Policy(dir) = entrant {
                    ui.add(egui::TextEdit::singleline(dir).hint_text("policy run directory"));
                }
            });
        }
        let racing = self.workshop.race.is_some();
        ui.horizontal(|ui| {
            if ui
                .button(if racing { "Restart" } else { "Start race" })
                .clicked()
            {
                match self.workshop.start_race(&self.sandbox) {
                    Ok(()) => {
                        self.tell("racing: both pilots fly the level greedily, step for step")
                    }
                    Err(e) => self.complain(describe(&e)),
                }
            }
            if racing {
                let playing = &mut self.workshop.race_playback.playing;
                if ui.button(if *playing { "Pause" } else { "Play" }).clicked() {
                    *playing = !*playing;
                }
                if ui.button("End race").clicked() {
                    self.workshop.race = None;
                    self.workshop.race_playback.playing = false;
                }
            }
        });
        ui.checkbox(&mut self.workshop.split, "Side by side")
            .on_hover_text("Each pilot in a view of its own, rather than both over one world");
        ui.add(
            egui::Slider::new(&mut self.workshop.race_playback.speed, 1.0..=50.0)
                .logarithmic(true)
                .text("speed")
                .suffix("×"),
        );
        let Some(race) = &self.workshop.race else {
            return;
        };
        egui::Grid::new("race")
            .num_columns(3)
            .striped(true)
            .show(ui, |ui| {
                for (lane, l) in race.lanes.iter().enumerate() {
                    let color = if lane == 0 {
                        palette::DRONE
                    } else {
                        palette::RIVAL
                    };
                    ui.label(RichText::new(&l.name).color(color32(palette::to_rgb8(color))));
                    let (text, color) =
                        outcome_text(l.end.map_or(Outcome::Running, |e| e.outcome), ui.visuals());
                    ui.label(RichText::new(text).color(color));
                    ui.label(format!("{} steps", l.steps()));
                    ui.end_row();
                }
            });
    }
}
