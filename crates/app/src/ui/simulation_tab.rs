//! The Simulation tab: every parameter of the simulation, applied as it is edited (an
//! impossible value is a red notice and the previous world stays), and level files. The
//! rows are the simulation's one list of parameters (`quadseek_sim::config::PARAMS`): its
//! labels, help, bounds and units, as the command line and Python read them.

use std::path::PathBuf;

use egui::Ui;

use super::SandboxApp;
use crate::sandbox::Sandbox;
use quadseek_sim::bounds::MAX_OBSTACLES;
use quadseek_sim::config::{
    CountField, Kind, LevelSize, Lower, PARAMS, Param, Section, obstacle_count, param,
};
use quadseek_sim::error::describe;
use quadseek_sim::level::Family;
use quadseek_sim::{Dynamics, EnvPreset, LevelSource, SimConfigDraft, Spawn};

/// The row of parameter `p` of `draft`; true when it was changed. `auto_steps` is what an
/// automatic step limit comes to on the level flown.
fn param_row(ui: &mut Ui, p: &Param, draft: &mut SimConfigDraft, auto_steps: u32) -> bool {
    ui.label(p.label).on_hover_text(p.help);
    let changed = match p.kind {
        Kind::Float {
            min,
            max,
            unit,
            field,
        } => {
            let low = match min {
                Lower::AtLeast(m) => m,
                // A drag cannot stop short of an open bound; a hundredth above it will do.
                Lower::Above(m) => m + 0.01,
            };
            let speed = ((max - low) / 1000.0).clamp(0.001, 1.0);
            ui.add(
                egui::DragValue::new(field(draft))
                    .range(low..=max)
                    .speed(speed)
                    .suffix(unit),
            )
            .changed()
        }
        Kind::Count { min, max, field } => match field(draft) {
            CountField::Usize(v) => ui.add(egui::DragValue::new(v).range(min..=max)).changed(),
            CountField::U32(v) => ui.add(egui::DragValue::new(v).range(min..=max)).changed(),
        },
        Kind::OptionalCount {
            min, max, field, ..
        } => {
            let steps = field(draft);
            ui.horizontal(|ui| {
                let mut limited = steps.is_some();
                let toggled = ui.checkbox(&mut limited, "").changed();
                if toggled {
                    *steps = limited.then_some(auto_steps);
                }
                let edited = match steps {
                    Some(v) => ui.add(egui::DragValue::new(v).range(min..=max)).changed(),
                    None => {
                        ui.label(format!("auto ({auto_steps})"));
                        false
                    }
                };
                toggled || edited
            })
            .inner
        }
        Kind::Switch { given, field } => {
            let value = field(draft);
            let mut on = *value == given;
            let changed = ui.checkbox(&mut on, "").changed();
            if changed {
                *value = if on { given } else { !given };
            }
            changed
        }
        Kind::Text { .. } if p.key == "spawn" => {
            spawn_row(ui, &mut draft.generator.spawn, draft.generator.object_size)
        }
        Kind::Text { names, get, set } => {
            let current = get(draft);
            let mut picked = None;
            egui::ComboBox::from_id_salt(p.key)
                .selected_text(current.clone())
                .show_ui(ui, |ui| {
                    for name in names() {
                        if ui.selectable_label(current == name, name).clicked() {
                            picked = Some(name);
                        }
                    }
                });
            picked.is_some_and(|name| name != current && set(draft, name).is_ok())
        }
    };
    ui.end_row();
    changed
}

/// Random, corner or a fixed pose; true when it was changed.
fn spawn_row(ui: &mut Ui, spawn: &mut Spawn, object_size: f32) -> bool {
    let mut changed = false;
    ui.horizontal(|ui| {
        changed |= ui.radio_value(spawn, Spawn::Random, "random").changed();
        changed |= ui.radio_value(spawn, Spawn::Corner, "corner").changed();
        let fixed = matches!(spawn, Spawn::Fixed { .. });
        if ui.radio(fixed, "fixed").clicked() && !fixed {
            *spawn = Spawn::Fixed {
                x: object_size,
                y: object_size,
                angle_deg: 0.0,
            };
            changed = true;
        }
        if let Spawn::Fixed { x, y, angle_deg } = spawn {
            changed |= ui.add(egui::DragValue::new(x).prefix("x ")).changed();
            changed |= ui.add(egui::DragValue::new(y).prefix("y ")).changed();
            changed |= ui
                .add(egui::DragValue::new(angle_deg).suffix("°"))
                .changed();
        }
    });
    changed
}

/// Whether parameter `key` means anything under `draft` (the easy radius outside easy
/// mode, the shaping discount of a reward without a potential, a knob its family does not
/// read do not).
fn applies(key: &str, draft: &SimConfigDraft) -> bool {
    let family = draft.generator.structure.family;
    let quadrotor = draft.motion.dynamics == Dynamics::Quadrotor;
    if let Some(p) = param(key)
        && p.section == Section::Dynamics
    {
        return quadrotor;
    }
    match key {
        "initial_speed" | "min_speed" | "max_speed" | "speed_step" | "turn_rate_deg" => !quadrotor,
        "wind_mean_x"
        | "wind_mean_y"
        | "wind_turbulence"
        | "wind_correlation"
        | "kick_probability"
        | "kick_force"
        | "actions"
        | "dr_wind_mean"
        | "dr_wind_turbulence"
        | "dr_kick_probability"
        | "dr_kick_force" => quadrotor,
        "lidar_noise_a" | "lidar_noise_b" | "lidar_noise_c" => {
            draft.conditions.lidar_noise > 0.0 || draft.randomised.dr_lidar_noise > 0.0
        }
        "easy_radius" => draft.generator.easy,
        "shaping_discount" => draft.rules.reward.uses_shaping_discount(),
        "walls" => matches!(family, Family::Walls | Family::Rooms | Family::Traps),
        "wall_length" => family == Family::Walls,
        "door" => matches!(family, Family::Rooms | Family::Traps | Family::Maze),
        "cup_depth" => family == Family::Traps,
        _ => true,
    }
}

impl SandboxApp {
    /// Every parameter of the simulation, applied as it is edited; level files.
    pub(super) fn simulation_tab(&mut self, ui: &mut Ui) {
        // World edits draw a new level (leaving a loaded one); other edits keep the level.
        let (mut world_changed, mut changed) = (false, false);
        let auto_steps = self.sandbox.env().max_steps();
        for section in Section::ALL {
            let draft = &self.sandbox.draft;
            if !PARAMS
                .iter()
                .any(|p| p.section == section && applies(p.key, draft))
            {
                continue;
            }
            egui::CollapsingHeader::new(section.title())
                .default_open(true)
                .show(ui, |ui| {
                    egui::Grid::new(section.title())
                        .num_columns(2)
                        .show(ui, |ui| {
                            if section == Section::Generator {
                                world_changed |= self.world_rows(ui);
                            }
                            let draft = &mut self.sandbox.draft;
                            for p in PARAMS.iter().filter(|p| p.section == section) {
                                // The world's size and count have rows of their own.
                                if ["width", "height", "obstacles"].contains(&p.key)
                                    || !applies(p.key, draft)
                                {
                                    continue;
                                }
                                if param_row(ui, p, draft, auto_steps) {
                                    self.sandbox.explicit.insert(p.key);
                                    if section == Section::Generator {
                                        world_changed = true;
                                    } else {
                                        changed = true;
                                    }
                                }
                            }
                        });
                });
        }
        ui.horizontal(|ui| {
            ui.label("Seed");
            changed |= ui
                .add(egui::DragValue::new(&mut self.sandbox.seed))
                .changed();
            if ui.button("New seed").clicked() {
                let result = self.sandbox.regenerate();
                if let Err(e) = result {
                    self.complain(describe(&e));
                }
            }
            if ui.button("Reset (R)").clicked() {
                self.try_do(Sandbox::reset);
            }
        });
        if world_changed || changed {
            let result = if world_changed {
                self.sandbox.generate()
            } else {
                self.sandbox.rebuild()
            };
            match result {
                Ok(()) => self.notice = None,
                Err(e) => self.complain(describe(&e)),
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
                    Err(e) => self.complain(describe(&e)),
                }
            }
            if ui.button("Save level").clicked() {
                match self.sandbox.save_level(&path) {
                    Ok(()) => self.tell(format!("saved {}", path.display())),
                    Err(e) => self.complain(describe(&e)),
                }
            }
        });
    }

    /// The preset, the world's size, obstacle count and density: the flown level's own
    /// while a loaded or edited level is flown (editing one draws a new level of the
    /// edited size), else the generator's. True when one was changed.
    fn world_rows(&mut self, ui: &mut Ui) -> bool {
        let level = self.sandbox.env().level();
        let flown = LevelSize {
            width: level.width(),
            height: level.height(),
            obstacles: level.obstacles().len(),
        };
        let loaded = matches!(self.sandbox.source, LevelSource::Level(_));
        let draft = &mut self.sandbox.draft;
        let object_size = draft.generator.object_size;
        let mut size = if loaded {
            flown
        } else {
            draft.generator.size()
        };
        let mut changed = false;
        if loaded {
            ui.label("Flying");
            ui.label("a level file or an edited level")
                .on_hover_text("Editing the world draws a new level");
            ui.end_row();
        }
        ui.label("Preset");
        let current = EnvPreset::grid()
            .find(|p| !loaded && draft.generator.size() == p.level_size(object_size))
            .map_or("custom".to_owned(), |p| format!("env {p}"));
        egui::ComboBox::from_id_salt("preset")
            .selected_text(current)
            .show_ui(ui, |ui| {
                for preset in EnvPreset::grid() {
                    if ui.button(format!("env {preset}")).clicked() {
                        size = preset.level_size(object_size);
                        // The world is the preset's again: nothing of it is explicit.
                        for key in ["width", "height", "obstacles"] {
                            self.sandbox.explicit.remove(key);
                        }
                        changed = true;
                    }
                }
            });
        ui.end_row();
        for key in ["width", "height"] {
            let Some(p) = param(key) else { continue };
            let Kind::Float { max, unit, .. } = p.kind else {
                continue;
            };
            ui.label(p.label).on_hover_text(p.help);
            let side = if key == "width" {
                &mut size.width
            } else {
                &mut size.height
            };
            if ui
                .add(
                    egui::DragValue::new(side)
                        .range(object_size..=max)
                        .suffix(unit),
                )
                .changed()
            {
                self.sandbox.explicit.insert(key);
                changed = true;
            }
            ui.end_row();
        }
        ui.label("Obstacles").on_hover_text("Number of obstacles");
        if ui
            .add(egui::DragValue::new(&mut size.obstacles).range(0..=MAX_OBSTACLES))
            .changed()
        {
            self.sandbox.explicit.insert("obstacles");
            changed = true;
        }
        ui.end_row();
        ui.label("Density")
            .on_hover_text("The share of the world's area the obstacles cover");
        let mut density = 100.0 * size.density(object_size);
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
            size.obstacles = obstacle_count(size.width, size.height, density / 100.0, object_size)
                .min(MAX_OBSTACLES);
            self.sandbox.explicit.insert("obstacles");
            changed = true;
        }
        ui.end_row();
        if changed {
            draft.generator = draft.generator.with_size(size);
        }
        changed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wind_rows_and_their_randomised_bounds_show_for_the_quadrotor_only() {
        let mut draft = SimConfigDraft::default();
        for key in [
            "wind_mean_x",
            "dr_wind_mean",
            "dr_wind_turbulence",
            "dr_kick_force",
        ] {
            assert!(!applies(key, &draft), "{key}: the point has no mass");
        }
        assert!(applies("dr_lidar_noise", &draft));
        assert!(!applies("lidar_noise_a", &draft));
        draft.randomised.dr_lidar_noise = 2.0;
        assert!(
            applies("lidar_noise_a", &draft),
            "σ(r) shows for a randomised noise"
        );
        draft.motion.dynamics = Dynamics::Quadrotor;
        for key in [
            "wind_mean_x",
            "dr_wind_mean",
            "dr_wind_turbulence",
            "dr_kick_force",
        ] {
            assert!(applies(key, &draft), "{key}");
        }
    }
}
