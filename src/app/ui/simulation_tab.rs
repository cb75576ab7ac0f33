//! The Simulation tab: every parameter of the simulation, applied as it is edited (an
//! impossible value is a red notice and the previous world stays), and level files.

use std::path::PathBuf;

use egui::Ui;

use super::SandboxApp;
use crate::app::sandbox::Sandbox;
use crate::sim::bounds::{
    MAX_OBSTACLES, MAX_RANGE, MAX_RAYS, MAX_STEPS, MAX_WORLD_SIDE, MIN_OBJECT_SIZE,
};
use crate::sim::config::obstacles_for_density;
use crate::sim::level::{Family, MAX_WALLS, Structure};
use crate::sim::reward::{REWARD_NAMES, uses_shaping_discount};
use crate::sim::{ActionSet, EnvPreset, LevelSource, LidarMode, Spawn, StateType};

/// The family of generated levels and its knobs; true when one was changed.
fn structure_rows(ui: &mut Ui, s: &mut Structure) -> bool {
    let mut changed = false;
    ui.label("Family")
        .on_hover_text("What generated levels are made of besides the squares above");
    egui::ComboBox::from_id_salt("family")
        .selected_text(s.family.name())
        .show_ui(ui, |ui| {
            for family in Family::ALL {
                changed |= ui
                    .selectable_value(&mut s.family, family, family.name())
                    .changed();
            }
        });
    ui.end_row();
    let rows: &[&str] = match s.family {
        Family::Squares => &[],
        Family::Walls => &["Walls", "Wall length"],
        Family::Rooms => &["Walls", "Door"],
        Family::Traps => &["Cups", "Mouth", "Cup depth"],
        Family::Maze => &["Corridor"],
    };
    for &label in rows {
        ui.label(format!("  {label}"));
        let drag = match label {
            "Walls" | "Cups" => egui::DragValue::new(&mut s.walls).range(1..=MAX_WALLS),
            "Wall length" => egui::DragValue::new(&mut s.wall_length)
                .range(0.05..=1.0)
                .speed(0.01),
            "Cup depth" => egui::DragValue::new(&mut s.cup_depth)
                .range(MIN_OBJECT_SIZE..=MAX_WORLD_SIDE)
                .suffix(" px"),
            _ => egui::DragValue::new(&mut s.door)
                .range(MIN_OBJECT_SIZE..=MAX_WORLD_SIDE)
                .suffix(" px"),
        };
        changed |= ui.add(drag).changed();
        ui.end_row();
    }
    changed
}

impl SandboxApp {
    /// Every parameter of the simulation, applied as it is edited; level files.
    pub(super) fn simulation_tab(&mut self, ui: &mut Ui) {
        // World edits draw a new level (leaving a loaded one); other edits keep the level.
        let (mut world_changed, mut changed) = (false, false);
        let flown = self.sandbox.env().level();
        let flown_size = (flown.width, flown.height);
        let loaded = matches!(self.sandbox.source, LevelSource::Level(_))
            .then(|| (flown.width, flown.height, flown.obstacles.len()));
        let c = &mut self.sandbox.config;
        let structure = &mut self.sandbox.structure;
        egui::CollapsingHeader::new("World")
            .default_open(true)
            .show(ui, |ui| {
                egui::Grid::new("world").num_columns(2).show(ui, |ui| {
                    if let Some((w, h, n)) = loaded {
                        ui.label("Flying");
                        ui.label(format!("a {w}×{h} level file, {n} obstacles"))
                            .on_hover_text("Editing the world draws a new level");
                        ui.end_row();
                    }
                    ui.label("Preset");
                    let current = EnvPreset::grid()
                        .find(|p| c.is_preset(*p))
                        .map_or("custom".to_owned(), |p| format!("env {p}"));
                    egui::ComboBox::from_id_salt("preset")
                        .selected_text(current)
                        .show_ui(ui, |ui| {
                            for preset in EnvPreset::grid() {
                                if ui.button(format!("env {preset}")).clicked() {
                                    *c = c.clone().with_preset(preset);
                                    world_changed = true;
                                }
                            }
                        });
                    ui.end_row();
                    ui.label("Width");
                    world_changed |= ui
                        .add(
                            egui::DragValue::new(&mut c.width)
                                .range(64.0..=MAX_WORLD_SIDE)
                                .suffix(" px"),
                        )
                        .changed();
                    ui.end_row();
                    ui.label("Height");
                    world_changed |= ui
                        .add(
                            egui::DragValue::new(&mut c.height)
                                .range(64.0..=MAX_WORLD_SIDE)
                                .suffix(" px"),
                        )
                        .changed();
                    ui.end_row();
                    ui.label("Obstacles");
                    world_changed |= ui
                        .add(egui::DragValue::new(&mut c.obstacles).range(0..=MAX_OBSTACLES))
                        .changed();
                    ui.end_row();
                    ui.label("Density");
                    let area = c.width * c.height;
                    let mut density =
                        100.0 * c.obstacles as f32 * c.object_size * c.object_size / area;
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
                        c.obstacles = obstacles_for_density(
                            c.width,
                            c.height,
                            density / 100.0,
                            c.object_size,
                        )
                        .min(MAX_OBSTACLES);
                        world_changed = true;
                    }
                    ui.end_row();
                    world_changed |= structure_rows(ui, structure);
                    ui.label("Object size");
                    world_changed |= ui
                        .add(
                            egui::DragValue::new(&mut c.object_size)
                                .range(MIN_OBJECT_SIZE..=128.0)
                                .suffix(" px"),
                        )
                        .changed();
                    ui.end_row();
                    ui.label("Spawn");
                    let mut fixed = matches!(c.spawn, Spawn::Fixed { .. });
                    ui.horizontal(|ui| {
                        world_changed |= ui
                            .radio_value(&mut c.spawn, Spawn::Random, "random")
                            .changed();
                        world_changed |= ui
                            .radio_value(&mut c.spawn, Spawn::Corner, "corner")
                            .changed();
                        if ui.radio(fixed, "fixed").clicked() && !fixed {
                            c.spawn = Spawn::Fixed {
                                x: c.object_size,
                                y: c.object_size,
                                angle_deg: 0.0,
                            };
                            fixed = true;
                            world_changed = true;
                        }
                    });
                    ui.end_row();
                    if fixed && let Spawn::Fixed { x, y, angle_deg } = &mut c.spawn {
                        ui.label("  x, y, angle");
                        ui.horizontal(|ui| {
                            world_changed |= ui.add(egui::DragValue::new(x)).changed();
                            world_changed |= ui.add(egui::DragValue::new(y)).changed();
                            world_changed |= ui
                                .add(egui::DragValue::new(angle_deg).suffix("°"))
                                .changed();
                        });
                        ui.end_row();
                    }
                    ui.label("Re-place obstacles");
                    world_changed |= ui
                        .checkbox(&mut c.replace_obstacles, "at every reset")
                        .changed();
                    ui.end_row();
                    ui.label("Easy mode");
                    ui.horizontal(|ui| {
                        world_changed |= ui.checkbox(&mut c.easy, "").changed();
                        world_changed |= ui
                            .add_enabled(
                                c.easy,
                                egui::DragValue::new(&mut c.easy_radius)
                                    .range(8.0..=MAX_RANGE)
                                    .suffix(" px"),
                            )
                            .changed();
                    });
                    ui.end_row();
                });
            });
        egui::CollapsingHeader::new("Sensors")
            .default_open(true)
            .show(ui, |ui| {
                egui::Grid::new("sensors").num_columns(2).show(ui, |ui| {
                    ui.label("State");
                    let states = [
                        (StateType::LidarStuck, "lidar + spread"),
                        (StateType::LidarBearing, "lidar + bearing + spread"),
                        (StateType::Lidar, "lidar"),
                        (StateType::Position, "position"),
                    ];
                    let selected = states.iter().find(|(s, _)| *s == c.state);
                    egui::ComboBox::from_id_salt("state")
                        .selected_text(selected.map_or("", |(_, name)| *name))
                        .show_ui(ui, |ui| {
                            for (state, name) in states {
                                changed |= ui.selectable_value(&mut c.state, state, name).changed();
                            }
                        });
                    ui.end_row();
                    ui.label("Rays");
                    ui.horizontal(|ui| {
                        changed |= ui
                            .add(egui::DragValue::new(&mut c.rays).range(1..=MAX_RAYS))
                            .changed();
                        ui.label(if c.rays % 2 == 1 {
                            "180° front"
                        } else {
                            "360°"
                        });
                    });
                    ui.end_row();
                    ui.label("Lidar");
                    ui.horizontal(|ui| {
                        changed |= ui
                            .radio_value(&mut c.lidar_mode, LidarMode::Swept, "swept")
                            .on_hover_text("How far the drone's box can fly along each ray")
                            .changed();
                        changed |= ui
                            .radio_value(&mut c.lidar_mode, LidarMode::Ray, "ray")
                            .on_hover_text("The thesis's distance from the drone's centre")
                            .changed();
                    });
                    ui.end_row();
                    ui.label("Lidar range");
                    changed |= ui
                        .add(
                            egui::DragValue::new(&mut c.lidar_range)
                                .range(1.0..=MAX_RANGE)
                                .suffix(" px"),
                        )
                        .changed();
                    ui.end_row();
                    ui.label("Target range");
                    changed |= ui
                        .add(
                            egui::DragValue::new(&mut c.target_range)
                                .range(1.0..=MAX_RANGE)
                                .suffix(" px"),
                        )
                        .changed();
                    ui.end_row();
                });
            });
        egui::CollapsingHeader::new("Rules")
            .default_open(true)
            .show(ui, |ui| {
                egui::Grid::new("rules").num_columns(2).show(ui, |ui| {
                    ui.label("Actions");
                    egui::ComboBox::from_id_salt("actions")
                        .selected_text(c.action_set.name())
                        .show_ui(ui, |ui| {
                            for set in ActionSet::ALL {
                                changed |= ui
                                    .selectable_value(
                                        &mut c.action_set,
                                        set,
                                        format!("{} ({})", set.name(), set.len()),
                                    )
                                    .changed();
                            }
                        });
                    ui.end_row();
                    ui.label("Reward");
                    egui::ComboBox::from_id_salt("reward")
                        .selected_text(c.reward.as_str())
                        .show_ui(ui, |ui| {
                            for name in REWARD_NAMES {
                                if ui.selectable_label(c.reward == name, name).clicked() {
                                    c.reward = name.to_owned();
                                    changed = true;
                                }
                            }
                        });
                    ui.end_row();
                    if uses_shaping_discount(&c.reward) {
                        ui.label("Shaping γ")
                            .on_hover_text("The potential's discount; training uses the agent's γ");
                        changed |= ui
                            .add(
                                egui::DragValue::new(&mut c.shaping_discount)
                                    .range(0.5..=1.0)
                                    .speed(0.001),
                            )
                            .changed();
                        ui.end_row();
                    }
                    ui.label("Step limit");
                    let mut limited = c.max_steps.is_some();
                    ui.horizontal(|ui| {
                        let auto = c.max_steps_for(flown_size.0, flown_size.1);
                        if ui.checkbox(&mut limited, "").changed() {
                            c.max_steps = limited.then_some(auto);
                            changed = true;
                        }
                        match &mut c.max_steps {
                            Some(steps) => {
                                changed |= ui
                                    .add(egui::DragValue::new(steps).range(1..=MAX_STEPS))
                                    .changed();
                            }
                            None => {
                                ui.label(format!("auto ({auto})"));
                            }
                        }
                    });
                    ui.end_row();
                    ui.label("Speed (px/step)");
                    let k = &mut c.kinematics;
                    ui.horizontal(|ui| {
                        changed |= ui
                            .add(egui::DragValue::new(&mut k.min_speed).prefix("min "))
                            .changed();
                        changed |= ui
                            .add(egui::DragValue::new(&mut k.initial_speed).prefix("start "))
                            .changed();
                        changed |= ui
                            .add(egui::DragValue::new(&mut k.max_speed).prefix("max "))
                            .changed();
                    });
                    ui.end_row();
                    ui.label("Turn rate");
                    changed |= ui
                        .add(
                            egui::DragValue::new(&mut k.turn_rate_deg)
                                .range(0.1..=180.0)
                                .suffix("°/step"),
                        )
                        .changed();
                    ui.end_row();
                });
            });
        ui.horizontal(|ui| {
            ui.label("Seed");
            changed |= ui
                .add(egui::DragValue::new(&mut self.sandbox.seed))
                .changed();
            if ui.button("New seed").clicked() {
                let result = self.sandbox.regenerate();
                if let Err(e) = result {
                    self.complain(format!("{e:#}"));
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
                Err(e) => self.complain(format!("{e:#}")),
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
                    Err(e) => self.complain(format!("{e:#}")),
                }
            }
            if ui.button("Save level").clicked() {
                match self.sandbox.save_level(&path) {
                    Ok(()) => self.tell(format!("saved {}", path.display())),
                    Err(e) => self.complain(format!("{e:#}")),
                }
            }
        });
    }
}
