//! An obstacle's motion: back and forth along a straight path, from where the level puts it
//! to the centre `to` and back, at `speed` m/s, for as long as the episode lasts (a sliding
//! door, a patrol). A level stays in pixels; the environment converts the speed with the
//! config's `metres_per_px` and moves the obstacle at every contact test
//! ([`MotionConfig::px_per_contact`]).
//!
//! The feasibility check decides the still part of a level and treats each path's swept box
//! as blocked ([`Level::still_and_swept`]).

use glam::Vec2;
use serde::{Deserialize, Serialize};

use super::{Level, Obstacle};
use crate::config::{MotionConfig, SimConfig};
use crate::error::LevelError;
use crate::geometry::Aabb;

/// The fastest an obstacle may move, m/s (a config may allow less: an obstacle must move
/// less than half the drone's side between two contact tests).
pub const MAX_OBSTACLE_SPEED: f32 = 20.0;

/// A back-and-forth path from the obstacle's own centre to `to`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Motion {
    /// The obstacle's centre at the far end of its path, px.
    pub to: PathEnd,
    /// Along the path, m/s.
    pub speed: f32,
}

/// The far end of a [`Motion`]'s path: a centre in px.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathEnd {
    pub x: f32,
    pub y: f32,
}

impl Motion {
    /// The path's far end as a point.
    pub fn end(&self) -> Vec2 {
        Vec2::new(self.to.x, self.to.y)
    }
}

impl Obstacle {
    /// The box the obstacle covers somewhere along its path (its own box when still).
    pub fn swept(&self) -> Aabb {
        let own = self.aabb();
        match self.motion {
            None => own,
            Some(m) => {
                let end = Aabb::from_center(m.end(), Vec2::new(self.w, self.h));
                Aabb {
                    min: own.min.min(end.min),
                    max: own.max.max(end.max),
                }
            }
        }
    }
}

/// Why obstacle `i`'s motion cannot be flown in `world`, if it cannot: the error names the
/// field (`obstacles[2].motion.speed`) and the fix.
pub(super) fn motion_error(i: usize, o: &Obstacle, world: &Aabb) -> Option<LevelError> {
    let m = o.motion?;
    let field = |name: &str| format!("obstacles[{i}].motion.{name}");
    for (name, v) in [("to.x", m.to.x), ("to.y", m.to.y), ("speed", m.speed)] {
        if !v.is_finite() {
            return Some(LevelError::new(
                field(name),
                format!("must be a finite number, got {v}"),
            ));
        }
    }
    if !(m.speed > 0.0 && m.speed <= MAX_OBSTACLE_SPEED) {
        return Some(LevelError::new(
            field("speed"),
            format!(
                "must be above 0 and at most {MAX_OBSTACLE_SPEED} m/s, got {}",
                m.speed
            ),
        ));
    }
    if m.end() == o.center() {
        return Some(LevelError::new(
            field("to"),
            "is the obstacle's own centre: leave `motion` out for a still obstacle",
        ));
    }
    if !o.swept().inside(world) {
        return Some(LevelError::new(
            field("to"),
            format!(
                "at ({}, {}) the obstacle sticks out of the world: move `to` inside",
                m.to.x, m.to.y
            ),
        ));
    }
    None
}

impl Level {
    /// Whether any obstacle moves.
    pub fn has_motion(&self) -> bool {
        self.obstacles.iter().any(|o| o.motion.is_some())
    }

    /// For a level with moving obstacles: the level without them, and the level with each
    /// in its place as a still box over its whole path. The feasibility check decides the
    /// first and flies round the second.
    pub fn still_and_swept(&self) -> Option<[Level; 2]> {
        if !self.has_motion() {
            return None;
        }
        let mut still = self.clone();
        still.obstacles.retain(|o| o.motion.is_none());
        let mut swept = self.clone();
        for o in &mut swept.obstacles {
            let b = o.swept();
            *o = Obstacle::still(b.center(), b.size());
        }
        Some([still, swept])
    }

    /// [`Level::validate`], every motion slow enough for `config`'s contact tests (an
    /// obstacle moving half the drone's side between two could pass through it), and the
    /// level's own conditions flyable under `config` ([`Level::config_for`]).
    pub fn validate_for(&self, config: &SimConfig) -> Result<(), LevelError> {
        self.validate(config.object_size())?;
        for (i, o) in self.obstacles.iter().enumerate() {
            if let Some(m) = o.motion {
                check_speed(config.motion(), m.speed, config.object_size())
                    .map_err(|why| LevelError::new(format!("obstacles[{i}].motion.speed"), why))?;
            }
        }
        if self.conditions.is_some() {
            self.config_for(config)
                .map_err(|e| LevelError::new(format!("conditions.{}", e.field), e.message))?;
        }
        Ok(())
    }
}

/// `Ok` where an obstacle at `speed` m/s moves less than half the drone's side between two
/// contact tests, else why not and what to change.
pub(crate) fn check_speed(
    motion: &MotionConfig,
    speed: f32,
    object_size: f32,
) -> Result<(), String> {
    let per_test = motion.px_per_contact(speed);
    if per_test < object_size / 2.0 {
        return Ok(());
    }
    Err(format!(
        "{speed} m/s moves an obstacle {per_test:.1} px between two contact tests ({} a second), half the drone's side ({object_size} px) or more: lower the speed, or raise {}",
        motion.contact_hz(),
        motion.contact_rate_key()
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::level::LevelDraft;

    /// An empty 400×320 room ([`Level::open`]) with a 16×80 door at (200, 40) sliding to
    /// (200, `to_y`).
    fn door(to_y: f32, speed: f32) -> LevelDraft {
        let mut draft = Level::open(400.0, 320.0, 32.0).unwrap().to_draft();
        draft.obstacles.push(Obstacle {
            motion: Some(Motion {
                to: PathEnd { x: 200.0, y: to_y },
                speed,
            }),
            ..Obstacle::still(Vec2::new(200.0, 40.0), Vec2::new(16.0, 80.0))
        });
        draft
    }

    #[test]
    fn a_motion_is_checked_field_by_field() {
        door(280.0, 0.3).build_for(32.0).unwrap();
        for (draft, field) in [
            (door(f32::NAN, 0.3), "obstacles[0].motion.to.y"),
            (door(280.0, 0.0), "obstacles[0].motion.speed"),
            (door(280.0, 99.0), "obstacles[0].motion.speed"),
            (door(40.0, 0.3), "obstacles[0].motion.to"),
            (door(300.0, 0.3), "obstacles[0].motion.to"),
        ] {
            let error = draft.build().unwrap_err();
            assert_eq!(error.field, field, "{error}");
        }
    }

    #[test]
    fn the_swept_box_covers_the_whole_path() {
        let level = door(280.0, 0.3).build().unwrap();
        let swept = level.obstacles()[0].swept();
        assert_eq!(swept.min, Vec2::new(192.0, 0.0));
        assert_eq!(swept.max, Vec2::new(208.0, 320.0));
        let [still, blocked] = level.still_and_swept().unwrap();
        assert!(still.obstacles().is_empty());
        assert_eq!(blocked.obstacles()[0].aabb(), swept);
        assert!(door(280.0, 0.3).obstacles[0].motion.is_some());
    }

    #[test]
    fn a_motion_too_fast_for_the_contact_tests_is_refused_naming_the_fix() {
        let level = door(280.0, 1.0).build().unwrap();
        let kinematic = SimConfig::default();
        // 1 m/s at 1 cm/px is 10 px per 10 Hz control step: under half the drone's 32 px.
        level.validate_for(&kinematic).unwrap();
        let level = door(280.0, 2.0).build().unwrap();
        let error = level.validate_for(&kinematic).unwrap_err();
        assert_eq!(error.field, "obstacles[0].motion.speed");
        assert!(error.message.contains("control_hz"), "{error}");
        // The quadrotor tests contact at 50 Hz: 0.4 px at 2 m/s.
        let quadrotor = kinematic
            .edited(|d| d.motion.dynamics = crate::config::Dynamics::Quadrotor)
            .unwrap();
        level.validate_for(&quadrotor).unwrap();
    }
}
