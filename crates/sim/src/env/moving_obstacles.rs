//! The episode's moving obstacles: the level's own motions ([`Motion`]) and the paths that
//! the `obstacle_motion` condition draws at every reset, moved in the world before every
//! contact test, so that contact, the lidar and the broad phase all meet them where they are
//! at that instant.
//!
//! Their clock counts contact tests since the reset: one per kinematic step, one per
//! physics step of the quadrotor ([`MotionConfig::contact_hz`](crate::config::MotionConfig::contact_hz)
//! a second). A position is worked out from the clock, never accumulated, so that a
//! snapshot's clock puts every obstacle back bit for bit. A level with none pays one test
//! of an empty list per contact test.

use glam::Vec2;
use rand::RngExt;
use serde::{Deserialize, Serialize};

use super::Env;
use crate::SimRng;
use crate::config::{ConditionsConfig, SimConfig};
use crate::error::{ConfigError, SimError};
use crate::geometry::Aabb;
use crate::level::{Level, Motion, Obstacle, PathEnd};
use crate::world::World;

/// A drawn path's length in object sizes, uniform in this range: long enough to close a
/// gap the drone would fly through, short enough to stay a local hazard.
const DRAWN_LENGTH: std::ops::Range<f32> = 2.0..4.0;

/// One moving obstacle: its path in the world's pixels and its pace.
#[derive(Clone, Copy, Debug)]
struct Mover {
    /// The obstacle's index in the level and in the world.
    index: usize,
    motion: Motion,
    from: Vec2,
    /// The far end minus `from`.
    span: Vec2,
    length: f32,
    /// Pixels per contact test.
    step: f32,
    size: Vec2,
}

impl Mover {
    fn new(index: usize, o: &Obstacle, motion: Motion, config: &SimConfig) -> Mover {
        let span = motion.end() - o.center();
        Mover {
            index,
            motion,
            from: o.center(),
            span,
            length: span.length(),
            step: config.motion().px_per_contact(motion.speed),
            size: Vec2::new(o.w, o.h),
        }
    }

    /// The centre after `clock` contact tests: out along the path and back, again and again.
    fn center(&self, clock: u64) -> Vec2 {
        // In f64, so that a long episode's phase keeps its precision.
        let lap = 2.0 * f64::from(self.length);
        let travelled = (clock as f64 * f64::from(self.step)).rem_euclid(lap) as f32;
        let along = if travelled <= self.length {
            travelled
        } else {
            2.0 * self.length - travelled
        };
        self.from + self.span * (along / self.length)
    }
}

/// What a snapshot keeps of the motion: the drawn paths (the level holds its own) and the
/// clock.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct MotionState {
    drawn: Vec<(u32, Motion)>,
    clock: u64,
}

#[derive(Debug, Default)]
pub(super) struct MovingObstacles {
    /// The level's own motions first, then the drawn ones.
    movers: Vec<Mover>,
    own: usize,
    clock: u64,
}

impl MovingObstacles {
    /// Puts every obstacle back at its start and forgets the drawn paths, and the level's
    /// own unless `keep_own` (the same level is flown again).
    pub(super) fn rewind(&mut self, world: &mut World, keep_own: bool) {
        for m in &self.movers {
            world.move_obstacle(m.index, m.from, m.size);
        }
        self.movers.truncate(if keep_own { self.own } else { 0 });
        self.own = self.movers.len();
        self.clock = 0;
    }

    /// Takes up the motions of `level`, just installed in the world.
    pub(super) fn adopt(&mut self, level: &Level, config: &SimConfig) {
        self.movers.clear();
        for (i, o) in level.obstacles().iter().enumerate() {
            if let Some(motion) = o.motion {
                self.movers.push(Mover::new(i, o, motion, config));
            }
        }
        self.own = self.movers.len();
        self.clock = 0;
    }

    /// Gives each still obstacle of `level`, with chance `obstacle_motion`, a path drawn
    /// from `rng` (none where the condition is off, which draws nothing).
    pub(super) fn draw(
        &mut self,
        level: &Level,
        config: &SimConfig,
        conditions: &ConditionsConfig,
        rng: &mut SimRng,
    ) {
        if conditions.obstacle_motion <= 0.0 {
            return;
        }
        // Room for every obstacle up front, so that a reset allocates only the first time.
        self.movers.reserve(level.obstacles().len());
        for (i, o) in level.obstacles().iter().enumerate() {
            if o.motion.is_none()
                && let Some(motion) = drawn_motion(o, level, config, conditions, rng)
            {
                self.movers.push(Mover::new(i, o, motion, config));
            }
        }
    }

    /// One contact test later: every moving obstacle to where it is now.
    #[inline]
    pub(super) fn advance(&mut self, world: &mut World) {
        if self.movers.is_empty() {
            return;
        }
        self.clock += 1;
        self.place(world);
    }

    fn place(&self, world: &mut World) {
        for m in &self.movers {
            world.move_obstacle(m.index, m.center(self.clock), m.size);
        }
    }

    /// The state to snapshot; `None` when nothing moves, so still levels' snapshots stay
    /// as they were.
    pub(super) fn state(&self) -> Option<MotionState> {
        (!self.movers.is_empty()).then(|| MotionState {
            drawn: (self.movers[self.own..].iter())
                .map(|m| (m.index as u32, m.motion))
                .collect(),
            clock: self.clock,
        })
    }

    /// `Ok` where `state`'s drawn paths fit `level` under `config`: each moves a still
    /// obstacle the level has, inside the world, slowly enough.
    pub(super) fn check(
        state: &MotionState,
        level: &Level,
        config: &SimConfig,
    ) -> Result<(), SimError> {
        let count = level.obstacles().len();
        if let Some(&(i, _)) = (state.drawn.iter())
            .find(|&&(i, _)| i as usize >= count || level.obstacles()[i as usize].motion.is_some())
        {
            return Err(ConfigError::new(
                "snapshot",
                format!(
                    "draws a path for obstacle {i}, which is not a still obstacle of its level"
                ),
            )
            .into());
        }
        let drawn = level.edited(|d| {
            for &(i, motion) in &state.drawn {
                d.obstacles[i as usize].motion = Some(motion);
            }
        })?;
        Ok(drawn.validate_for(config)?)
    }

    /// Resumes `state` (checked by [`MovingObstacles::check`]) on `level`, whose own motions
    /// were just adopted, and moves the obstacles to where they were.
    pub(super) fn resume(
        &mut self,
        state: &MotionState,
        level: &Level,
        config: &SimConfig,
        world: &mut World,
    ) {
        for &(i, motion) in &state.drawn {
            let i = i as usize;
            self.movers
                .push(Mover::new(i, &level.obstacles()[i], motion, config));
        }
        self.clock = state.clock;
        self.place(world);
    }
}

/// With chance `obstacle_motion`, a path for `o` at `obstacle_speed`: a random heading and
/// length ([`DRAWN_LENGTH`]), its end kept inside the world. None where the path would
/// sweep over the drone's start or the target, so an episode never begins with a hit it
/// cannot avoid, nor a target that is covered.
fn drawn_motion(
    o: &Obstacle,
    level: &Level,
    config: &SimConfig,
    c: &ConditionsConfig,
    rng: &mut SimRng,
) -> Option<Motion> {
    if rng.random::<f32>() >= c.obstacle_motion {
        return None;
    }
    let side = config.object_size();
    let heading = Vec2::from_angle(std::f32::consts::TAU * rng.random::<f32>());
    let length = side * rng.random_range(DRAWN_LENGTH);
    let half = Vec2::new(o.w, o.h) / 2.0;
    let far = Vec2::new(level.width(), level.height()) - half;
    let end = (o.center() + length * heading).clamp(half, far);
    let motion = Motion {
        to: PathEnd { x: end.x, y: end.y },
        speed: c.obstacle_speed,
    };
    let swept = Obstacle {
        motion: Some(motion),
        ..*o
    }
    .swept();
    let clear = |p: Vec2| !swept.overlaps(&Aabb::square(p, side));
    (end != o.center() && clear(level.drone_position()) && clear(level.target_position()))
        .then_some(motion)
}

impl Env {
    /// Every obstacle's box where it is at this instant, in the level's order: a moving
    /// obstacle away from the level's position for it.
    pub fn obstacle_boxes(&self) -> impl ExactSizeIterator<Item = Aabb> + '_ {
        self.world.boxes()
    }

    /// The paths of this episode's moving obstacles (the level's own and the drawn ones):
    /// the obstacle's index, its start and its far end, centres in px.
    pub fn obstacle_paths(&self) -> impl Iterator<Item = (usize, Vec2, Vec2)> + '_ {
        (self.moving.movers.iter()).map(|m| (m.index, m.from, m.from + m.span))
    }

    /// Where each moving obstacle will be `ahead` contact tests from now (0: where it is),
    /// with its index in the level: what a planner that knows the paths foresees.
    pub fn moving_obstacles_ahead(&self, ahead: u64) -> impl Iterator<Item = (usize, Aabb)> + '_ {
        let clock = self.moving.clock + ahead;
        (self.moving.movers.iter())
            .map(move |m| (m.index, Aabb::from_center(m.center(clock), m.size)))
    }
}
