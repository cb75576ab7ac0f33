//! The keyboard: egui's key events become [`Playback`](crate::playback::Playback)
//! calls, or in edit mode [`Editor`](crate::editor::Editor) calls. Which action the
//! held keys name is [`crate::controls`]'s business.

use egui::{Key, Modifiers, Ui};

use super::SandboxApp;
use crate::controls::held_command;
use crate::sandbox::Sandbox;

impl SandboxApp {
    /// Keys when no text field has the keyboard.
    pub(super) fn keyboard(&mut self, ui: &Ui, dt: f32) {
        if std::mem::take(&mut self.tabbed) {
            // egui moved its focus on along with our Tab, at the end of the last frame.
            surrender_focus(ui);
        }
        // A focused button does not take the keys; a text field being typed in does.
        if ui.ctx().text_edit_focused() {
            return;
        }
        if ui.input(|i| i.key_pressed(Key::Tab)) {
            surrender_focus(ui);
            self.tabbed = true;
            self.set_editing(!self.workshop.editing);
        }
        if self.workshop.editing {
            self.edit_keys(ui);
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
        if toggle && !self.playback.toggle(&self.sandbox) {
            self.tell("load a policy (Flight tab) to play it");
        }
        if single {
            let stepped = self.playback.single_step(&mut self.sandbox, command);
            self.report(stepped);
        }
        let flown = self
            .playback
            .fly_keys(&mut self.sandbox, command, pressed_motion, dt);
        self.report(flown);
    }

    /// Edit mode's keys: `Delete` (or backspace) removes the selected obstacle,
    /// `Ctrl+Z` undoes, `Ctrl+Shift+Z` (or `Ctrl+Y`) redoes, `Escape` deselects.
    fn edit_keys(&mut self, ui: &Ui) {
        let editor = &mut self.workshop.editor;
        let (redo, undo, delete, escape) = ui.input_mut(|i| {
            let redo = i.consume_key(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z)
                || i.consume_key(Modifiers::COMMAND, Key::Y);
            (
                redo,
                i.consume_key(Modifiers::COMMAND, Key::Z),
                i.key_pressed(Key::Delete) || i.key_pressed(Key::Backspace),
                i.key_pressed(Key::Escape),
            )
        });
        if redo {
            editor.redo();
        }
        if undo {
            editor.undo();
        }
        if delete {
            editor.remove_selected();
        }
        if escape {
            editor.selected = None;
        }
    }
}

/// Takes the keyboard focus from whichever widget holds it.
fn surrender_focus(ui: &Ui) {
    ui.memory_mut(|m| {
        if let Some(id) = m.focused() {
            m.surrender_focus(id);
        }
    });
}

/// The keys that fly the drone (and keep the frame repainting while held).
pub(super) fn is_motion_key(key: Key) -> bool {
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
