//! A level is data: the world's size, the drone's start, the target and the obstacles.
//!
//! All coordinates are object centres in pixels, y pointing down; `angle_deg` 0 = +x and
//! 90 = up on screen. The JSON form is exactly the struct's shape; `w`/`h` of an obstacle
//! may be left out and default to the object size (32), so a hand-written level can hold
//! walls and corridors. An obstacle may carry a `motion` ([`motion`]) and a level its own
//! `conditions` ([`conditions`]); both are left out of the JSON when absent, so a level
//! without them reads and writes as before.
//!
//! A [`Level`] holds its invariants: finite numbers, a world within bounds, obstacles of
//! positive size inside it. Only [`LevelDraft::build`] makes one from free numbers (a file,
//! an editor's gesture, a curriculum's edit), and its fields are read through accessors.
//! What depends on the size of the drone and the target (that they fit, apart and clear
//! of every obstacle) is [`Level::validate`]'s, which the environment runs as it installs
//! a level: generated levels ([`generate`]) and file levels alike.

mod conditions;
mod distance_field;
mod feasible;
pub(crate) mod flood;
mod generate;
mod lattice;
mod motion;
mod source;
mod structure;

use std::path::Path;

use glam::Vec2;
use serde::{Deserialize, Serialize};

pub use conditions::LevelConditions;
pub use distance_field::DistanceField;
pub use feasible::{
    Feasibility, PITCH, Undecided, Verdict, check, feasible, feasible_with, shortest_path,
};
pub use generate::generate;
pub(crate) use generate::generate_into;
pub(crate) use motion::check_speed;
pub use motion::{MAX_OBSTACLE_SPEED, Motion, PathEnd};
pub use source::LevelSource;
// The family and its knobs are the generator's parameters; the level module builds them.
pub use super::config::{Family, MAX_WALLS, Structure};
pub use structure::{WALL_THICKNESS, build_walls, generate_structured, generate_structured_into};

use super::bounds::{MAX_OBSTACLES, MAX_WORLD_SIDE, MIN_OBJECT_SIZE};
use super::config::DEFAULT_OBJECT_SIZE;
use super::error::LevelError;
use super::geometry::Aabb;

/// The drone's starting pose.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DroneStart {
    pub x: f32,
    pub y: f32,
    pub angle_deg: f32,
}

/// The target's centre.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    pub x: f32,
    pub y: f32,
}

fn default_side() -> f32 {
    DEFAULT_OBJECT_SIZE
}

/// An obstacle: centre, size and, for one that moves, its [`Motion`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    pub x: f32,
    pub y: f32,
    #[serde(default = "default_side")]
    pub w: f32,
    #[serde(default = "default_side")]
    pub h: f32,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion: Option<Motion>,
}

impl Obstacle {
    /// A still obstacle of `size` centred at `center`.
    pub fn still(center: Vec2, size: Vec2) -> Obstacle {
        Obstacle {
            x: center.x,
            y: center.y,
            w: size.x,
            h: size.y,
            motion: None,
        }
    }

    /// Longer than wide: a wall segment ([`structure`]) rather than a square.
    pub fn is_wall(&self) -> bool {
        self.w != self.h
    }

    pub fn center(&self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }

    pub fn aabb(&self) -> Aabb {
        Aabb::from_center(self.center(), Vec2::new(self.w, self.h))
    }
}

/// A checked level ([`LevelDraft::build`]); it reads and writes as the draft's JSON.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "LevelDraft")]
pub struct Level {
    pub(crate) width: f32,
    pub(crate) height: f32,
    pub(crate) drone: DroneStart,
    pub(crate) target: TargetSpec,
    pub(crate) obstacles: Vec<Obstacle>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) conditions: Option<LevelConditions>,
}

/// A level as written in a file or being edited: free numbers, checked by
/// [`LevelDraft::build`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LevelDraft {
    pub width: f32,
    pub height: f32,
    pub drone: DroneStart,
    pub target: TargetSpec,
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
    /// The conditions this level is flown in ([`Level::config_for`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub conditions: Option<LevelConditions>,
}

impl LevelDraft {
    /// An empty `width`×`height` level with the drone and target at the given points.
    pub fn empty(width: f32, height: f32, drone: DroneStart, target: TargetSpec) -> LevelDraft {
        LevelDraft {
            width,
            height,
            drone,
            target,
            obstacles: Vec::new(),
            conditions: None,
        }
    }

    /// The level, once its numbers are finite, its world within bounds and its obstacles
    /// of positive size inside it, every motion's path inside it too and its own conditions
    /// parameters; else the error naming the field (`width`, `drone.x`, `obstacles[3].w`,
    /// `obstacles[1].motion.speed`, `conditions.wind_mean_x`).
    pub fn build(self) -> Result<Level, LevelError> {
        let finite = |field: &'static str, v: f32| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(LevelError::new(
                    field,
                    format!("must be a finite number, got {v}"),
                ))
            }
        };
        for (field, v) in [("width", self.width), ("height", self.height)] {
            finite(field, v)?;
            if v <= 0.0 {
                return Err(LevelError::new(field, format!("must be positive, got {v}")));
            }
            if v > MAX_WORLD_SIDE {
                return Err(LevelError::new(
                    field,
                    format!("must be at most {MAX_WORLD_SIDE} px, got {v}"),
                ));
            }
        }
        if self.obstacles.len() > MAX_OBSTACLES {
            return Err(LevelError::new(
                "obstacles",
                format!(
                    "holds {} obstacles, at most {MAX_OBSTACLES} are allowed",
                    self.obstacles.len()
                ),
            ));
        }
        finite("drone.x", self.drone.x)?;
        finite("drone.y", self.drone.y)?;
        finite("drone.angle_deg", self.drone.angle_deg)?;
        finite("target.x", self.target.x)?;
        finite("target.y", self.target.y)?;
        let world = Aabb {
            min: Vec2::ZERO,
            max: Vec2::new(self.width, self.height),
        };
        if let Some(i) = self
            .obstacles
            .iter()
            .position(|o| !obstacle_fits(o, &world))
        {
            return Err(misfit_error(i, &self.obstacles[i]));
        }
        if let Some(error) = (self.obstacles.iter().enumerate())
            .find_map(|(i, o)| motion::motion_error(i, o, &world))
        {
            return Err(error);
        }
        if let Some(conditions) = &self.conditions {
            conditions.validate()?;
        }
        Ok(Level {
            width: self.width,
            height: self.height,
            drone: self.drone,
            target: self.target,
            obstacles: self.obstacles,
            conditions: self.conditions,
        })
    }
}

impl LevelDraft {
    /// [`LevelDraft::build`], then [`Level::validate`] for objects of side `object_size`:
    /// a level that the environment flies as it is.
    pub fn build_for(self, object_size: f32) -> Result<Level, LevelError> {
        let level = self.build()?;
        level.validate(object_size)?;
        Ok(level)
    }
}

/// Whether the draft holds the level's numbers (an editor's gesture that changed nothing).
impl PartialEq<Level> for LevelDraft {
    fn eq(&self, level: &Level) -> bool {
        (self.width, self.height, self.drone, self.target)
            == (level.width, level.height, level.drone, level.target)
            && self.obstacles == level.obstacles
            && self.conditions == level.conditions
    }
}

impl TryFrom<LevelDraft> for Level {
    type Error = LevelError;

    fn try_from(draft: LevelDraft) -> Result<Level, LevelError> {
        draft.build()
    }
}

/// Whether an obstacle has a positive finite size and lies inside `world`. NaN fails every
/// comparison, so this also rejects non-finite numbers. Shared by [`LevelDraft::build`] and
/// the environment's world so the two can never disagree.
pub(crate) fn obstacle_fits(o: &Obstacle, world: &Aabb) -> bool {
    (o.w > 0.0) & (o.h > 0.0) & o.w.is_finite() & o.h.is_finite() & o.aabb().inside(world)
}

/// Why obstacle `i` does not fit its world.
fn misfit_error(i: usize, o: &Obstacle) -> LevelError {
    let field = |name: &str| format!("obstacles[{i}].{name}");
    for (name, v) in [("x", o.x), ("y", o.y), ("w", o.w), ("h", o.h)] {
        if !v.is_finite() {
            return LevelError::new(field(name), format!("must be a finite number, got {v}"));
        }
    }
    for (name, v) in [("w", o.w), ("h", o.h)] {
        if v <= 0.0 {
            return LevelError::new(field(name), format!("must be positive, got {v}"));
        }
    }
    LevelError::new(
        format!("obstacles[{i}]"),
        format!("the obstacle at ({}, {}) sticks out of the world", o.x, o.y),
    )
}

impl Level {
    /// An empty `width`×`height` level with the drone and target at the given points, from
    /// numbers this crate has checked.
    pub(crate) fn empty(width: f32, height: f32, drone: DroneStart, target: TargetSpec) -> Level {
        Level {
            width,
            height,
            drone,
            target,
            obstacles: Vec::new(),
            conditions: None,
        }
    }

    /// An empty `width`×`height` level for `object_size` objects: the drone at the left,
    /// facing the target at the right, each a size and a half from its wall.
    pub fn open(width: f32, height: f32, object_size: f32) -> Result<Level, LevelError> {
        let margin = object_size * 1.5;
        LevelDraft::empty(
            width,
            height,
            DroneStart {
                x: margin,
                y: height / 2.0,
                angle_deg: 0.0,
            },
            TargetSpec {
                x: width - margin,
                y: height / 2.0,
            },
        )
        .build_for(object_size)
    }

    pub fn width(&self) -> f32 {
        self.width
    }

    pub fn height(&self) -> f32 {
        self.height
    }

    pub fn drone(&self) -> DroneStart {
        self.drone
    }

    pub fn target(&self) -> TargetSpec {
        self.target
    }

    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// The level's numbers, to edit and [`LevelDraft::build`] again.
    pub fn to_draft(&self) -> LevelDraft {
        LevelDraft {
            width: self.width,
            height: self.height,
            drone: self.drone,
            target: self.target,
            obstacles: self.obstacles.clone(),
            conditions: self.conditions.clone(),
        }
    }

    /// This level with `edit` applied, checked again.
    pub fn edited(&self, edit: impl FnOnce(&mut LevelDraft)) -> Result<Level, LevelError> {
        let mut draft = self.to_draft();
        edit(&mut draft);
        draft.build()
    }

    pub fn world(&self) -> Aabb {
        Aabb {
            min: Vec2::ZERO,
            max: Vec2::new(self.width, self.height),
        }
    }

    pub fn drone_position(&self) -> Vec2 {
        Vec2::new(self.drone.x, self.drone.y)
    }

    pub fn target_position(&self) -> Vec2 {
        Vec2::new(self.target.x, self.target.y)
    }

    /// Fraction of the world's area covered by obstacles (overlaps counted twice).
    pub fn density(&self) -> f32 {
        let covered: f32 = self.obstacles.iter().map(|o| o.w * o.h).sum();
        covered / (self.width * self.height)
    }

    /// Rejects what cannot be flown with objects of side `object_size` (the drone and the
    /// target): a world smaller than them, either outside it, the two overlapping, or an
    /// obstacle over either. The error names the field: `width`, `drone`, `obstacles[3]`.
    pub fn validate(&self, object_size: f32) -> Result<(), LevelError> {
        let [drone, target] = self.validate_frame(object_size)?;
        match self
            .obstacles
            .iter()
            .position(|o| o.aabb().overlaps(&drone) || o.aabb().overlaps(&target))
        {
            None => Ok(()),
            Some(i) if self.obstacles[i].aabb().overlaps(&drone) => Err(LevelError::new(
                format!("obstacles[{i}]"),
                "overlaps the drone at spawn",
            )),
            Some(i) => Err(LevelError::new(
                format!("obstacles[{i}]"),
                "overlaps the target",
            )),
        }
    }

    /// The checks of [`Level::validate`] that do not look at obstacles; returns the drone's
    /// and the target's boxes.
    pub(crate) fn validate_frame(&self, object_size: f32) -> Result<[Aabb; 2], LevelError> {
        if !(object_size >= MIN_OBJECT_SIZE && object_size.is_finite()) {
            return Err(LevelError::new(
                "object_size",
                format!("must be a number of at least {MIN_OBJECT_SIZE} px, got {object_size}"),
            ));
        }
        for (field, v) in [("width", self.width), ("height", self.height)] {
            if v < object_size {
                return Err(LevelError::new(
                    field,
                    format!("{v} is smaller than the object size {object_size}"),
                ));
            }
        }
        let world = self.world();
        let drone = Aabb::square(self.drone_position(), object_size);
        if !drone.inside(&world) {
            return Err(LevelError::new(
                "drone",
                format!(
                    "the drone at ({}, {}) does not fit inside the {}×{} world",
                    self.drone.x, self.drone.y, self.width, self.height
                ),
            ));
        }
        let target = Aabb::square(self.target_position(), object_size);
        if !target.inside(&world) {
            return Err(LevelError::new(
                "target",
                format!(
                    "the target at ({}, {}) does not fit inside the {}×{} world",
                    self.target.x, self.target.y, self.width, self.height
                ),
            ));
        }
        if drone.overlaps(&target) {
            return Err(LevelError::new("target", "overlaps the drone at spawn"));
        }
        Ok([drone, target])
    }

    /// Parses and validates a level from JSON text.
    pub fn from_json(text: &str, object_size: f32) -> Result<Level, LevelError> {
        let mut json = serde_json::Deserializer::from_str(text);
        let draft: LevelDraft = serde_path_to_error::deserialize(&mut json).map_err(|e| {
            // The path names the field (`obstacles[2].x`); `.` means the document itself.
            let field = e.path().to_string();
            LevelError::new(
                if field == "." { "json".into() } else { field },
                e.into_inner().to_string(),
            )
        })?;
        draft.build_for(object_size)
    }

    /// Loads and validates a level file.
    pub fn load(path: &Path, object_size: f32) -> Result<Level, LevelError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| LevelError::new("file", format!("cannot read {}: {e}", path.display())))?;
        Level::from_json(&text, object_size).map_err(|e| LevelError {
            message: format!("{} (in {})", e.message, path.display()),
            ..e
        })
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a level always serialises")
    }

    /// Writes the level as JSON, atomically (a temp file renamed into place).
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        crate::atomic_write::write_atomic(path, format!("{}\n", self.to_json()).as_bytes())
    }
}

/// An empty 250×200 level, the drone on the left facing the target on the right (a
/// fixture of the workspace's tests).
pub fn open_test_level() -> Level {
    Level::empty(
        250.0,
        200.0,
        DroneStart {
            x: 40.0,
            y: 100.0,
            angle_deg: 0.0,
        },
        TargetSpec { x: 200.0, y: 100.0 },
    )
}

/// A 400×320 level, the drone at the left and the target at the right, with a 16 px wall
/// at x = 200 from the floor up to `top` (0 closes it; a fixture of the workspace's tests).
pub fn walled_test_level(top: f32) -> Level {
    Level {
        width: 400.0,
        height: 320.0,
        drone: DroneStart {
            x: 50.0,
            y: 160.0,
            angle_deg: 0.0,
        },
        target: TargetSpec { x: 350.0, y: 160.0 },
        obstacles: vec![Obstacle {
            x: 200.0,
            y: (top + 320.0) / 2.0,
            w: 16.0,
            h: 320.0 - top,
            motion: None,
        }],
        conditions: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn level() -> Level {
        Level {
            width: 400.0,
            height: 320.0,
            drone: DroneStart {
                x: 50.0,
                y: 50.0,
                angle_deg: 0.0,
            },
            target: TargetSpec { x: 350.0, y: 270.0 },
            obstacles: vec![Obstacle {
                x: 200.0,
                y: 160.0,
                w: 32.0,
                h: 100.0,
                motion: None,
            }],
            conditions: None,
        }
    }

    #[test]
    fn obstacle_size_defaults_to_the_object_size() {
        let text = r#"{"width": 250, "height": 200, "drone": {"x": 30, "y": 30, "angle_deg": 0},
            "target": {"x": 200, "y": 150}, "obstacles": [{"x": 120, "y": 100}]}"#;
        let level = Level::from_json(text, 32.0).unwrap();
        assert_eq!((level.obstacles[0].w, level.obstacles[0].h), (32.0, 32.0));
    }

    #[test]
    fn json_round_trips() {
        let l = level();
        assert_eq!(Level::from_json(&l.to_json(), 32.0).unwrap(), l);
    }

    #[test]
    fn every_bad_case_names_its_field() {
        type Case = (&'static str, Box<dyn Fn(&mut LevelDraft)>);
        let cases: Vec<Case> = vec![
            ("width", Box::new(|l| l.width = f32::NAN)),
            (
                "height",
                Box::new(|l| {
                    l.height = 10.0;
                    l.obstacles.clear();
                }),
            ),
            ("height", Box::new(|l| l.height = -1.0)),
            ("drone.x", Box::new(|l| l.drone.x = f32::INFINITY)),
            ("drone", Box::new(|l| l.drone.x = 5.0)),
            ("target", Box::new(|l| l.target.y = 1000.0)),
            (
                "target",
                Box::new(|l| l.target = TargetSpec { x: 60.0, y: 60.0 }),
            ),
            ("obstacles[0].w", Box::new(|l| l.obstacles[0].w = -2.0)),
            ("obstacles[0].h", Box::new(|l| l.obstacles[0].h = f32::NAN)),
            ("obstacles[0]", Box::new(|l| l.obstacles[0].x = 399.0)),
            (
                "obstacles[0]",
                Box::new(|l| {
                    l.obstacles[0].x = 60.0;
                    l.obstacles[0].y = 60.0;
                }),
            ),
            (
                "obstacles[1]",
                Box::new(|l| {
                    l.obstacles.push(Obstacle {
                        x: 350.0,
                        y: 250.0,
                        w: 32.0,
                        h: 32.0,
                        motion: None,
                    })
                }),
            ),
        ];
        for (field, mutate) in cases {
            let err = level()
                .edited(&*mutate)
                .and_then(|l| l.validate(32.0))
                .unwrap_err();
            assert_eq!(err.field, field, "{err}");
        }
    }

    #[test]
    fn malformed_json_is_an_error_naming_the_problem() {
        let err = Level::from_json(r#"{"width": 10}"#, 32.0).unwrap_err();
        assert!(err.message.contains("missing field"), "{err}");
        let err = Level::from_json(r#"{"widht": 10}"#, 32.0).unwrap_err();
        assert!(err.message.contains("unknown field"), "{err}");
    }
}
