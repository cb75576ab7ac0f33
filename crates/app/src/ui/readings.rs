//! The right panel: the live readings of the env on screen.

use egui::{RichText, Ui};

use super::{SandboxApp, color32, outcome_text};
use crate::sandbox::Pilot;
use quadseek_learn::agent::Policy;
use quadseek_sim::Actions;
use quadseek_sim::config::{MAP_PATCH_SIDE, ObservationBlock};
use quadseek_telemetry::palette;

/// The continuous action's entries, in order ([`quadseek_sim::env::Setpoint::from_unit`]).
const SET_POINT_NAMES: [&str; 3] = ["forward accel", "left accel", "yaw rate"];

impl SandboxApp {
    /// The observation, the last step's reward terms, the episode so far, how the last one
    /// ended, the policy's action probabilities and a recurrent policy's memory.
    pub(super) fn readings(&mut self, ui: &mut Ui) {
        let env = self.sandbox.env();
        let config = env.config();
        ui.label(RichText::new("Observation").strong());
        let obs = env.observation();
        let names = config.observation_names();
        let names: Vec<&str> = names.iter().map(String::as_str).collect();
        // The map patch reads as a picture of itself, not 81 rows.
        match config.observation_block(ObservationBlock::MapPatch) {
            Some(at) => {
                let (at, end) = (at.start, at.end);
                value_rows(ui, "obs", names[..at].iter().copied(), &obs[..at]);
                ui.label("map patch (the heading up)").on_hover_text(
                    "The fused map round the drone as the policy reads it: occupied cells \
                     dark red, cells seen free pale blue, the unseen grey",
                );
                patch_grid(ui, &obs[at..end]);
                value_rows(ui, "obs_after", names[end..].iter().copied(), &obs[end..]);
            }
            None => value_rows(ui, "obs", names, obs),
        }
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
                ("slack", terms.slack),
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
        if config.quadrotor().is_some() {
            let d = env.drone();
            let wind = env.wind();
            ui.label(format!(
                "velocity ({:+.2}, {:+.2}) m/s · yaw rate {:+.2} rad/s",
                d.velocity.x, d.velocity.y, d.yaw_rate
            ));
            ui.label(format!(
                "accel ({:+.2}, {:+.2}) m/s² · wind ({:+.2}, {:+.2}) m/s",
                d.accel.x, d.accel.y, wind.x, wind.y
            ));
            let queued: Vec<String> = env
                .queued_setpoints()
                .map(|u| format!("({:+.1}, {:+.1}, {:+.1})", u.forward, u.left, u.yaw_rate))
                .collect();
            if !queued.is_empty() {
                ui.label(format!("on the way (fwd, left, yaw): {}", queued.join(" ")));
            }
        }
        let latency = config.conditions().observation_latency;
        if latency > 0 {
            ui.label(format!("observations read {latency} control steps late"));
        }
        if let Some(end) = self.sandbox.last_end {
            let (text, color) = outcome_text(end.outcome, ui.visuals());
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
            match config.rules().actions {
                Actions::Discrete => {
                    ui.label(RichText::new("Action probabilities").strong());
                    let set = config.rules().action_set;
                    for (i, prob) in p.probabilities.iter().enumerate() {
                        let name = set.action_name(i).unwrap_or("?");
                        ui.add(
                            egui::ProgressBar::new(*prob)
                                .desired_height(14.0)
                                .text(format!("{name} {:.0}%", prob * 100.0)),
                        );
                    }
                }
                Actions::Continuous => {
                    ui.label(RichText::new("Mean set-points").strong())
                        .on_hover_text(
                            "The Gaussian policy's means, before the env clips them to [-1, 1]",
                        );
                    value_rows(ui, "set_points", SET_POINT_NAMES, &p.probabilities);
                }
            }
            if let Some(norm) = p.policy.memory_norm() {
                ui.label(format!("memory |h|: {norm:.2} (resets each episode)"))
                    .on_hover_text(
                        "The Euclidean norm of the recurrent policy's hidden state: zero at an \
                         episode's start, then what it carries from step to step",
                    );
            }
        }
    }
}

/// A grid of named values, each with its number and a signed bar.
fn value_rows<'a>(ui: &mut Ui, id: &str, names: impl IntoIterator<Item = &'a str>, values: &[f32]) {
    egui::Grid::new(id).num_columns(3).show(ui, |ui| {
        for (name, value) in names.into_iter().zip(values) {
            ui.monospace(name);
            ui.monospace(format!("{value:+.3}"));
            signed_bar(ui, *value);
            ui.end_row();
        }
    });
}

/// The map patch's cells as squares, row 0 (farthest ahead) at the top: a value of 1 in the
/// occupied colour, else between the free colour (0) and grey (0.5, unseen).
fn patch_grid(ui: &mut Ui, cells: &[f32]) {
    const SQUARE: f32 = 12.0;
    let side = MAP_PATCH_SIDE as f32 * SQUARE;
    let (rect, _) = ui.allocate_exact_size(egui::vec2(side, side), egui::Sense::hover());
    let painter = ui.painter();
    let free = opaque(palette::MAP_FREE);
    let unseen = egui::Color32::GRAY;
    for (i, &value) in cells.iter().enumerate() {
        let (row, col) = (i / MAP_PATCH_SIDE, i % MAP_PATCH_SIDE);
        let min = rect.min + egui::vec2(col as f32, row as f32) * SQUARE;
        let square = egui::Rect::from_min_size(min, egui::vec2(SQUARE, SQUARE)).shrink(0.5);
        let color = if value >= 1.0 {
            opaque(palette::MAP_OCCUPIED)
        } else {
            free.lerp_to_gamma(unseen, (value * 2.0).clamp(0.0, 1.0))
        };
        painter.rect_filled(square, 0.0, color);
    }
    // The drone: the centre cell's outline.
    let centre = rect.center();
    let outline = egui::Rect::from_center_size(centre, egui::vec2(SQUARE, SQUARE));
    let stroke = egui::Stroke::new(1.5, opaque(palette::DRONE));
    painter.rect_stroke(outline, 0.0, stroke, egui::StrokeKind::Inside);
}

/// A scene colour (sRGB components in [0, 1]) for the panel, without its alpha.
fn opaque([r, g, b, _]: [f32; 4]) -> egui::Color32 {
    let byte = |c: f32| (c.clamp(0.0, 1.0) * 255.0).round() as u8;
    egui::Color32::from_rgb(byte(r), byte(g), byte(b))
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
        color32(palette::BAR_POSITIVE)
    } else {
        color32(palette::BAR_NEGATIVE)
    };
    painter.rect_filled(bar, 0.0, color);
}
