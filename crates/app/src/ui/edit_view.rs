//! The world view in edit mode: the pointer's gestures become [`Editor`] calls, and the
//! handles, outlines and the reason of a refused change are drawn over the world.
//!
//! - Click on the floor: a new obstacle. Click on one: select it.
//! - Drag a body (obstacle, drone, target) to move it, an obstacle's edge or corner to
//!   resize it, the handle ahead of the drone to turn it; drag the floor to pan.
//! - Shift+drag an obstacle to set its motion: the drag places its path's far end, whose
//!   handle can be dragged again; dropped back on the obstacle, it stands still.
//! - Right-click an obstacle: remove it (`Delete` removes the selected one).
//!
//! [`Editor`]: crate::editor::Editor

use egui::{Pos2, Response, Stroke, Ui};
use glam::Vec2;

use super::{SandboxApp, color32};
use crate::editor::{Edge, Grip};
use quadseek_sim::geometry::Aabb;
use quadseek_telemetry::palette;

/// How close to something, in screen points, a press still takes hold of it.
const REACH_POINTS: f32 = 6.0;

impl SandboxApp {
    /// The world point under screen position `pos` (egui points), by the last frame's view.
    pub fn screen_to_world(&self, pos: Pos2) -> Vec2 {
        let (rect, ppp) = (self.world_rect, self.pixels_per_point);
        let viewport = Vec2::new(rect.width(), rect.height()) * ppp;
        let local = Vec2::new(pos.x - rect.min.x, pos.y - rect.min.y) * ppp;
        self.camera.screen_to_world(local, viewport)
    }

    /// The screen position (egui points) of world point `p`, by the last frame's view.
    pub fn world_to_screen(&self, p: Vec2) -> Pos2 {
        let (rect, ppp) = (self.world_rect, self.pixels_per_point);
        let viewport = Vec2::new(rect.width(), rect.height()) * ppp;
        let s = self.camera.world_to_screen(p, viewport) / ppp;
        Pos2::new(rect.min.x + s.x, rect.min.y + s.y)
    }

    /// Where the world view was drawn last frame, in egui points.
    pub fn world_view_rect(&self) -> egui::Rect {
        self.world_rect
    }

    /// [`REACH_POINTS`] in world pixels at the current zoom.
    fn reach(&self) -> f32 {
        REACH_POINTS * self.pixels_per_point / self.camera.pixels_per_unit
    }

    /// Turns this frame's pointer gestures into edits; says whether the view should pan
    /// (a drag that started on the floor, or with the middle button).
    pub(super) fn edit_pointer(&mut self, ui: &Ui, response: &Response) -> bool {
        let reach = self.reach();
        let pointer = response
            .interact_pointer_pos()
            .map(|p| self.screen_to_world(p));
        // A drag takes hold of what lay under the press, not where the pointer is now.
        let origin = response
            .drag_started_by(egui::PointerButton::Primary)
            .then(|| ui.input(|i| i.pointer.press_origin()))
            .flatten()
            .map(|p| self.screen_to_world(p));
        let editor = &mut self.workshop.editor;
        if let Some(origin) = origin {
            if ui.input(|i| i.modifiers.shift) {
                editor.press_path(origin, reach);
            } else {
                editor.press(origin, reach);
            }
        }
        let mut pans = response.dragged_by(egui::PointerButton::Middle);
        if response.dragged_by(egui::PointerButton::Primary) {
            match (editor.dragging(), pointer) {
                (Some(_), Some(p)) => editor.drag_to(p),
                (Some(_), None) => {}
                (None, _) => pans = true,
            }
        }
        if response.drag_stopped() {
            editor.release();
        }
        let hovered = response
            .hover_pos()
            .map(|p| self.screen_to_world(p))
            .and_then(|p| self.workshop.editor.pick(p, reach));
        if let Some(grip) = self.workshop.editor.dragging().or(hovered) {
            ui.ctx().set_cursor_icon(cursor_for(grip));
        }
        let editor = &mut self.workshop.editor;
        if let Some(p) = pointer {
            if response.clicked() {
                if editor.press(p, reach) {
                    editor.release();
                } else {
                    editor.add_obstacle(p);
                }
            }
            if response.secondary_clicked() {
                editor.remove_at(p, reach);
            }
        }
        pans
    }

    /// Outlines of the drone, the target and the selected obstacle, their handles, and a
    /// refused change's reason along the bottom.
    pub(super) fn edit_overlay(&self, painter: &egui::Painter) {
        let editor = &self.workshop.editor;
        let level = editor.level();
        let color = color32(palette::EDIT_HANDLE);
        let outline = |b: Aabb, width: f32| {
            let rect =
                egui::Rect::from_two_pos(self.world_to_screen(b.min), self.world_to_screen(b.max));
            painter.rect_stroke(
                rect,
                0.0,
                Stroke::new(width, color),
                egui::StrokeKind::Outside,
            );
            rect
        };
        let side = editor.object_size();
        outline(Aabb::square(level.drone_position(), side), 1.0);
        outline(Aabb::square(level.target_position(), side), 1.0);
        let drone = self.world_to_screen(level.drone_position());
        let heading = self.world_to_screen(editor.heading_handle());
        painter.line_segment([drone, heading], Stroke::new(1.5, color));
        painter.circle_filled(heading, 4.5, color);
        let held = editor.dragging();
        for (index, o) in level.obstacles().iter().enumerate() {
            if let Some(motion) = o.motion {
                let end = self.world_to_screen(motion.end());
                painter.circle_filled(end, 4.5, color);
                if editor.selected == Some(index) {
                    let size = Vec2::new(o.w, o.h);
                    outline(Aabb::from_center(motion.end(), size), 1.0);
                }
            }
        }
        if let Some(o) = editor.selected.and_then(|i| level.obstacles().get(i)) {
            let rect = outline(o.aabb(), 2.0);
            for corner in [
                rect.left_top(),
                rect.right_top(),
                rect.left_bottom(),
                rect.right_bottom(),
                rect.center_top(),
                rect.center_bottom(),
                rect.left_center(),
                rect.right_center(),
            ] {
                painter.rect_filled(
                    egui::Rect::from_center_size(corner, egui::vec2(6.0, 6.0)),
                    0.0,
                    color,
                );
            }
        }
        if matches!(held, Some(Grip::Heading)) {
            painter.circle_stroke(drone, (heading - drone).length(), Stroke::new(1.0, color));
        }
        if let Some(why) = &editor.refusal {
            let rect = self.world_rect;
            painter.text(
                rect.left_bottom() + egui::vec2(8.0, -8.0),
                egui::Align2::LEFT_BOTTOM,
                why,
                egui::FontId::proportional(14.0),
                color32(palette::EDIT_REFUSAL),
            );
        }
    }
}

/// The pointer's shape over what a press would take hold of.
fn cursor_for(grip: Grip) -> egui::CursorIcon {
    use egui::CursorIcon as C;
    match grip {
        Grip::Obstacle { x, y, .. } => match (x, y) {
            (Edge::Fixed, Edge::Fixed) => C::Grab,
            (Edge::Fixed, _) => C::ResizeVertical,
            (_, Edge::Fixed) => C::ResizeHorizontal,
            (Edge::Min, Edge::Min) | (Edge::Max, Edge::Max) => C::ResizeNwSe,
            _ => C::ResizeNeSw,
        },
        Grip::Heading | Grip::PathEnd { .. } => C::Crosshair,
        Grip::Drone | Grip::Target => C::Grab,
    }
}
