//! The curriculum's buffer under the Training tab's run: how full it is, the levels sent
//! to it from the Level tab and what became of them, and its best levels, each of which
//! can be flown here.

use egui::{RichText, Ui};
use quadseek_sim::error::describe;

use super::{SandboxApp, color32};
use quadseek_telemetry::palette;

impl SandboxApp {
    pub(super) fn curriculum_view(&mut self, ui: &mut Ui) {
        let Some(view) = &self.training.curriculum else {
            return;
        };
        ui.separator();
        ui.label(RichText::new(format!("{} buffer", view.method)).strong());
        ui.label(format!(
            "{} of {} levels · mean {} {:.3}",
            view.size, view.capacity, view.score_name, view.mean_score
        ));
        for name in &view.queued {
            ui.label(format!("`{name}`: waiting to be scored"));
        }
        for (verdict, held) in &view.verdicts {
            let score = verdict
                .score
                .map_or("no score (no episode finished)".to_owned(), |s| {
                    format!("{} {s:.3}", view.score_name)
                });
            let success = verdict
                .success_rate
                .map_or(String::new(), |p| format!(", success {:.0} %", 100.0 * p));
            let (fate, color) = match (verdict.admitted, held) {
                (true, true) => ("in the buffer", color32(palette::SUCCESS_TEXT)),
                (true, false) => ("admitted, since replaced", ui.visuals().warn_fg_color),
                (false, _) => ("not admitted", ui.visuals().warn_fg_color),
            };
            ui.label(
                RichText::new(format!("`{}`: {score}{success}: {fate}", verdict.name)).color(color),
            );
        }
        let mut fly = None;
        egui::Grid::new("buffer")
            .num_columns(3)
            .striped(true)
            .show(ui, |ui| {
                for (rank, entry) in view.top.iter().enumerate() {
                    let score = entry.score.map_or("-".to_owned(), |s| format!("{s:.3}"));
                    let name = entry
                        .submitted_as
                        .as_ref()
                        .map_or(String::new(), |n| format!(" `{n}`"));
                    ui.label(format!("{}. {score}{name}", rank + 1));
                    let l = &entry.level;
                    ui.label(format!(
                        "{:.0}×{:.0}, {}",
                        l.width(),
                        l.height(),
                        l.obstacles().len()
                    ));
                    if ui.small_button("Fly").clicked() {
                        fly = Some(l.clone());
                    }
                    ui.end_row();
                }
            });
        if let Some(level) = fly {
            self.training.watch_live = false;
            match self.sandbox.load_level(level) {
                Ok(()) => self.tell("flying a level of the buffer (live flight paused)"),
                Err(e) => self.complain(describe(&e)),
            }
        }
    }
}
