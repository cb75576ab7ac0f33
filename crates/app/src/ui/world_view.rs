//! The middle: the world drawn by our own wgpu pipeline as a paint callback
//! ([`WorldCallback`]), zoomed and panned by the pointer, with a caption of the level and
//! who flies it. In edit mode the pointer edits the level instead (`edit_view.rs`); in a
//! race the world shows both pilots.

use std::sync::Arc;

use egui::Ui;
use glam::Vec2;

use super::{SandboxApp, color32};
use crate::camera::Camera;
use crate::render::WorldCallback;
use crate::sandbox::Pilot;
use crate::scene::{Layers, Scene};
use quadseek_learn::agent::ActionMode;
use quadseek_sim::level::Verdict;
use quadseek_telemetry::palette;

impl SandboxApp {
    /// The world through the camera, with the pointer's zoom and pan, and a caption line.
    pub(super) fn world_view(&mut self, ui: &mut Ui) {
        let rect = ui.available_rect_before_wrap();
        let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
        let ppp = ui.ctx().pixels_per_point();
        let viewport = Vec2::new(rect.width(), rect.height()) * ppp;
        (self.world_rect, self.pixels_per_point) = (rect, ppp);
        let level = self.sandbox.env().level();
        let world = Vec2::new(level.width(), level.height());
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
        let pans = if self.workshop.editing {
            self.edit_pointer(ui, &response)
        } else {
            response.dragged()
        };
        if pans {
            let d = response.drag_delta();
            self.camera.pan(Vec2::new(d.x, d.y) * ppp);
        }
        if response.double_clicked() {
            self.camera.follow_fit = true;
        }
        if self.workshop.split
            && let Some(race) = &self.workshop.race
            && let [first, second] = &race.lanes[..]
        {
            // Side by side: each lane fitted into its half, with its own caption.
            let halves = [
                rect.with_max_x(rect.center().x - 2.0),
                rect.with_min_x(rect.center().x + 2.0),
            ];
            let scenes = [
                Scene::of_env(first.env(), &first.trail, None, self.layers),
                Scene::of_rival(second.env(), &second.trail, self.layers),
            ];
            for (view, (half, scene)) in halves.into_iter().zip(scenes).enumerate() {
                let viewport = Vec2::new(half.width(), half.height()) * ppp;
                ui.painter().add(egui_wgpu::Callback::new_paint_callback(
                    half,
                    WorldCallback {
                        camera: Camera::fit(scene.world, viewport),
                        scene: Arc::new(scene),
                        viewport_px: viewport,
                        view,
                    },
                ));
            }
            for (half, lane) in halves.iter().zip([first, second]) {
                ui.painter().text(
                    half.left_bottom() + egui::vec2(8.0, -8.0),
                    egui::Align2::LEFT_BOTTOM,
                    format!("{} · {} steps", lane.name, lane.steps()),
                    egui::FontId::proportional(14.0),
                    color32(palette::WORLD_CAPTION),
                );
            }
            self.caption(ui, rect);
            return;
        }
        let scene = self.scene();
        ui.painter().add(egui_wgpu::Callback::new_paint_callback(
            rect,
            WorldCallback {
                scene: Arc::new(scene),
                camera: self.camera,
                viewport_px: viewport,
                view: 0,
            },
        ));
        if self.workshop.editing {
            self.edit_overlay(ui.painter());
        }
        self.caption(ui, rect);
    }

    /// What the world view draws: the sandbox's env, or the race's first pilot with the
    /// second over it; the A* path where the layer is on, and always while editing.
    fn scene(&mut self) -> Scene {
        if let Some(race) = &self.workshop.race
            && let [first, rest @ ..] = &race.lanes[..]
        {
            let mut scene = Scene::of_env(first.env(), &first.trail, None, self.layers);
            for lane in rest {
                scene.add_rival(lane.env(), &lane.trail);
            }
            return scene;
        }
        let path = if self.workshop.editing {
            match self.workshop.verdict() {
                Some((Verdict::Feasible(path), _)) => Some(path.clone()),
                _ => None,
            }
        } else if self.layers.path {
            self.sandbox.path().map(<[Vec2]>::to_vec)
        } else {
            None
        };
        let layers = Layers {
            path: self.layers.path || self.workshop.editing,
            ..self.layers
        };
        let mut scene = Scene::of_env(
            self.sandbox.env(),
            &self.sandbox.trail,
            path.as_deref(),
            layers,
        );
        if let Some(map) = self.sandbox.map() {
            scene.add_map(map, layers);
        }
        scene
    }

    /// The caption line: the level, who flies it and what the view is doing.
    fn caption(&self, ui: &Ui, rect: egui::Rect) {
        let level = self.sandbox.env().level();
        let pilot = match &self.sandbox.pilot {
            Pilot::Keyboard => "keyboard".to_owned(),
            Pilot::Planner(_) => "planner".to_owned(),
            Pilot::Policy(p) => format!(
                "{} policy ({})",
                p.run.train().algorithm,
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
                level.width(),
                level.height(),
                level.obstacles().len(),
                level.density() * 100.0,
                self.sandbox.seed,
                if self.workshop.editing {
                    " · editing (Tab flies)"
                } else if self.workshop.race.is_some() {
                    " · racing"
                } else if self.playback.playing {
                    " · playing"
                } else {
                    ""
                }
            ),
            egui::FontId::proportional(13.0),
            color32(palette::WORLD_CAPTION),
        );
    }
}
