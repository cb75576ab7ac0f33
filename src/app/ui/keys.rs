//! The keyboard: egui's key events become [`Playback`](crate::app::playback::Playback)
//! calls. Which action the held keys name is [`crate::app::controls`]'s business.

use egui::{Key, Ui};

use super::SandboxApp;
use crate::app::controls::held_command;
use crate::app::sandbox::Sandbox;

impl SandboxApp {
    /// Keys when no text field has the keyboard.
    pub(super) fn keyboard(&mut self, ui: &Ui, dt: f32) {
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
