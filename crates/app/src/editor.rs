//! The level workshop's editor: a level shaped by pointer gestures in world coordinates,
//! with grid snap, undo and redo. Every change goes through [`Level::validate`], the check
//! level files get: a change that would make an invalid level (an obstacle over the drone
//! or the target, anything outside the world) is refused on the spot, the level stays as it
//! was and [`Editor::refusal`] says why.
//!
//! An obstacle's motion is set by dragging its path's end: from the obstacle itself with
//! [`Editor::press_path`] (Shift in the world view), or from the end's handle once it has
//! one; dropped back on the obstacle, the end makes it still again.
//!
//! No egui here: the world view turns pointer events into these calls (`ui/edit_view.rs`)
//! and the tests call them directly. Positions are world pixels; `reach` is how far from
//! a point a press still grabs something, in world pixels (a few screen pixels at the
//! view's zoom).

use glam::Vec2;

use quadseek_sim::geometry::Aabb;
use quadseek_sim::level::{Motion, Obstacle, PathEnd};
use quadseek_sim::{ConditionsConfig, Level, LevelDraft};

/// The snap grid's default pitch: half the default object size, so a wall of
/// [`quadseek_sim::level::WALL_THICKNESS`] and a drone both sit on it.
pub const DEFAULT_GRID: f32 = 16.0;
/// The smallest side a resize leaves an obstacle.
const MIN_SIDE: f32 = 4.0;
/// Snapped headings are multiples of this.
const HEADING_STEP_DEG: f32 = 15.0;
/// Undo steps kept.
const UNDO_DEPTH: usize = 200;

/// Which of an obstacle's edges a resize moves along one axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Edge {
    Min,
    Fixed,
    Max,
}

/// What a press took hold of.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Grip {
    /// Obstacle `index`: its body to move it, or edges (a corner is two) to resize it.
    Obstacle {
        index: usize,
        x: Edge,
        y: Edge,
    },
    /// The far end of obstacle `index`'s path, which sets its motion.
    PathEnd {
        index: usize,
    },
    Drone,
    /// The handle ahead of the drone that turns its heading.
    Heading,
    Target,
}

impl Grip {
    /// Whether the grip carries a whole thing along (rather than an edge or the heading).
    fn moves_body(self) -> bool {
        matches!(
            self,
            Grip::Drone
                | Grip::Target
                | Grip::Obstacle {
                    x: Edge::Fixed,
                    y: Edge::Fixed,
                    ..
                }
        )
    }
}

#[derive(Clone, Debug)]
struct Drag {
    grip: Grip,
    /// The grabbed point minus the pointer at the press, so a body does not jump.
    offset: Vec2,
    before: Level,
}

#[derive(Clone, Debug)]
pub struct Editor {
    level: Level,
    object_size: f32,
    pub snap: bool,
    /// The snap grid's pitch in world pixels.
    pub grid: f32,
    /// The obstacle `Delete` removes.
    pub selected: Option<usize>,
    /// Why the last change was refused, until one is accepted.
    pub refusal: Option<String>,
    undo: Vec<Level>,
    redo: Vec<Level>,
    drag: Option<Drag>,
    /// Counts accepted changes, so the app knows when to re-check and re-install the level.
    revision: u64,
}

impl Editor {
    /// Edits `level`, whose drone and target are `object_size` wide.
    pub fn new(level: Level, object_size: f32) -> Editor {
        Editor {
            level,
            object_size,
            snap: true,
            grid: DEFAULT_GRID,
            selected: None,
            refusal: None,
            undo: Vec::new(),
            redo: Vec::new(),
            drag: None,
            revision: 0,
        }
    }

    pub fn level(&self) -> &Level {
        &self.level
    }

    pub fn revision(&self) -> u64 {
        self.revision
    }

    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    /// Whether a drag gesture is under way.
    pub fn dragging(&self) -> Option<Grip> {
        self.drag.as_ref().map(|d| d.grip)
    }

    /// Where the heading handle is drawn: one object size ahead of the drone.
    pub fn heading_handle(&self) -> Vec2 {
        let angle = self.level.drone().angle_deg.to_radians();
        // y points down, so "up" (90°) is −y.
        self.level.drone_position() + Vec2::new(angle.cos(), -angle.sin()) * self.object_size
    }

    fn snapped(&self, v: f32) -> f32 {
        if self.snap && self.grid > 0.0 {
            (v / self.grid).round() * self.grid
        } else {
            v
        }
    }

    fn snapped_point(&self, p: Vec2) -> Vec2 {
        Vec2::new(self.snapped(p.x), self.snapped(p.y))
    }

    /// What a press at `p` takes hold of: the heading handle, the drone, the target, a
    /// path's end, then the obstacles from the top one drawn (the last); near an obstacle's
    /// edge (within `reach`, and a quarter of its side) the edge, inside it the body.
    pub fn pick(&self, p: Vec2, reach: f32) -> Option<Grip> {
        if p.distance(self.heading_handle()) <= reach {
            return Some(Grip::Heading);
        }
        let side = self.object_size;
        if Aabb::square(self.level.drone_position(), side)
            .inflated(reach.min(side / 4.0))
            .contains(p)
        {
            return Some(Grip::Drone);
        }
        if Aabb::square(self.level.target_position(), side)
            .inflated(reach.min(side / 4.0))
            .contains(p)
        {
            return Some(Grip::Target);
        }
        let ends = self.level.obstacles().iter().enumerate().rev();
        if let Some(index) = ends
            .filter_map(|(index, o)| Some((index, o.motion?.end())))
            .find_map(|(index, end)| (p.distance(end) <= reach).then_some(index))
        {
            return Some(Grip::PathEnd { index });
        }
        self.level
            .obstacles()
            .iter()
            .enumerate()
            .rev()
            .find_map(|(index, o)| {
                let b = o.aabb();
                if !b.inflated(reach).contains(p) {
                    return None;
                }
                let edge = |v: f32, min: f32, max: f32, size: f32| {
                    let near = reach.min(size / 4.0);
                    if (v - min).abs() <= near {
                        Edge::Min
                    } else if (v - max).abs() <= near {
                        Edge::Max
                    } else {
                        Edge::Fixed
                    }
                };
                let (x, y) = (
                    edge(p.x, b.min.x, b.max.x, o.w),
                    edge(p.y, b.min.y, b.max.y, o.h),
                );
                let on_body = x == Edge::Fixed && y == Edge::Fixed;
                (!on_body || b.contains(p)).then_some(Grip::Obstacle { index, x, y })
            })
    }

    /// Starts a drag on what lies at `p`; `false` (nothing starts) on empty floor.
    pub fn press(&mut self, p: Vec2, reach: f32) -> bool {
        let Some(grip) = self.pick(p, reach) else {
            self.selected = None;
            return false;
        };
        self.hold(grip, p);
        true
    }

    /// Starts dragging the path's end of the obstacle at `p` (Shift+drag), giving a still
    /// one a path that starts where it stands; `false` where no obstacle lies there.
    pub fn press_path(&mut self, p: Vec2, reach: f32) -> bool {
        match self.pick(p, reach) {
            Some(Grip::Obstacle { index, .. } | Grip::PathEnd { index }) => {
                self.hold(Grip::PathEnd { index }, p);
                true
            }
            _ => self.press(p, reach),
        }
    }

    /// Takes hold of `grip`, pressed at `p`.
    fn hold(&mut self, grip: Grip, p: Vec2) {
        let anchor = match grip {
            Grip::PathEnd { index } => {
                self.selected = Some(index);
                p
            }
            Grip::Obstacle { index, .. } => {
                self.selected = Some(index);
                let o = &self.level.obstacles()[index];
                Vec2::new(o.x, o.y)
            }
            Grip::Drone => self.level.drone_position(),
            Grip::Target => self.level.target_position(),
            Grip::Heading => p,
        };
        self.drag = Some(Drag {
            grip,
            offset: if grip.moves_body() {
                anchor - p
            } else {
                Vec2::ZERO
            },
            before: self.level.clone(),
        });
    }

    /// Moves what the drag holds to follow the pointer at `p`.
    pub fn drag_to(&mut self, p: Vec2) {
        let Some(drag) = &self.drag else {
            return;
        };
        let (grip, at) = (drag.grip, p + drag.offset);
        let mut candidate = self.level.to_draft();
        match grip {
            Grip::Obstacle { index, x, y } => {
                let o = &mut candidate.obstacles[index];
                *o = if x == Edge::Fixed && y == Edge::Fixed {
                    self.moved(o, at)
                } else {
                    self.resized(o, x, y, p)
                };
            }
            Grip::PathEnd { index } => {
                let o = &mut candidate.obstacles[index];
                o.motion = self.path_to(o, at);
            }
            Grip::Drone => {
                let at = self.snapped_point(at);
                (candidate.drone.x, candidate.drone.y) = (at.x, at.y);
            }
            Grip::Target => {
                let at = self.snapped_point(at);
                (candidate.target.x, candidate.target.y) = (at.x, at.y);
            }
            Grip::Heading => {
                let v = p - self.level.drone_position();
                if v.length() < 1.0 {
                    return;
                }
                let mut angle = (-v.y).atan2(v.x).to_degrees();
                if self.snap {
                    angle = (angle / HEADING_STEP_DEG).round() * HEADING_STEP_DEG;
                }
                candidate.drone.angle_deg = angle.rem_euclid(360.0);
            }
        }
        if candidate != self.level {
            self.accept(candidate);
        }
    }

    /// `o` moved to centre `at`, its top-left corner on the grid when snapping, its path
    /// moved along with it.
    fn moved(&self, o: &Obstacle, at: Vec2) -> Obstacle {
        let center = self.snapped_center(o, at);
        let shift = center - o.center();
        Obstacle {
            x: center.x,
            y: center.y,
            motion: o.motion.map(|m| Motion {
                to: PathEnd {
                    x: m.to.x + shift.x,
                    y: m.to.y + shift.y,
                },
                ..m
            }),
            ..*o
        }
    }

    /// The centre nearest `at` that puts `o`'s top-left corner on the grid when snapping.
    fn snapped_center(&self, o: &Obstacle, at: Vec2) -> Vec2 {
        let half = Vec2::new(o.w, o.h) / 2.0;
        self.snapped_point(at - half) + half
    }

    /// `o`'s motion with its path's end at `at` (snapped as a body is), at its speed or, for
    /// a new path, the conditions' default obstacle speed; none where the end is back on the
    /// obstacle.
    fn path_to(&self, o: &Obstacle, at: Vec2) -> Option<Motion> {
        let end = self.snapped_center(o, at);
        let speed = o
            .motion
            .map_or(ConditionsConfig::default().obstacle_speed, |m| m.speed);
        (end != o.center()).then_some(Motion {
            to: PathEnd { x: end.x, y: end.y },
            speed,
        })
    }

    /// `o` with the gripped edges moved to the pointer at `p` (snapped), the others kept.
    fn resized(&self, o: &Obstacle, x: Edge, y: Edge, p: Vec2) -> Obstacle {
        let b = o.aabb();
        let span = |edge: Edge, min: f32, max: f32, v: f32| match edge {
            Edge::Min => (self.snapped(v).min(max - MIN_SIDE), max),
            Edge::Max => (min, self.snapped(v).max(min + MIN_SIDE)),
            Edge::Fixed => (min, max),
        };
        let (left, right) = span(x, b.min.x, b.max.x, p.x);
        let (top, bottom) = span(y, b.min.y, b.max.y, p.y);
        Obstacle {
            x: (left + right) / 2.0,
            y: (top + bottom) / 2.0,
            w: right - left,
            h: bottom - top,
            motion: o.motion,
        }
    }

    /// Ends the drag: one undo step if it changed the level.
    pub fn release(&mut self) {
        if let Some(drag) = self.drag.take()
            && drag.before != self.level
        {
            self.remember(drag.before);
        }
    }

    /// Adds an obstacle of the object size centred at `p` (its corner on the grid when
    /// snapping) and selects it; `false` where it is refused.
    pub fn add_obstacle(&mut self, p: Vec2) -> bool {
        let square = Obstacle {
            x: 0.0,
            y: 0.0,
            w: self.object_size,
            h: self.object_size,
            motion: None,
        };
        let mut candidate = self.level.to_draft();
        candidate.obstacles.push(self.moved(&square, p));
        let accepted = self.change(candidate);
        if accepted {
            self.selected = Some(self.level.obstacles().len() - 1);
        }
        accepted
    }

    /// Removes the top obstacle at `p`; `false` where there is none.
    pub fn remove_at(&mut self, p: Vec2, reach: f32) -> bool {
        match self.pick(p, reach) {
            Some(Grip::Obstacle { index, .. }) => self.remove(index),
            _ => false,
        }
    }

    /// Removes the selected obstacle (`Delete`).
    pub fn remove_selected(&mut self) -> bool {
        self.selected.is_some_and(|i| self.remove(i))
    }

    fn remove(&mut self, index: usize) -> bool {
        if index >= self.level.obstacles().len() {
            return false;
        }
        let mut candidate = self.level.to_draft();
        candidate.obstacles.remove(index);
        self.selected = None;
        self.change(candidate)
    }

    /// Replaces the whole level (a level loaded or generated elsewhere), as one undo step.
    pub fn replace(&mut self, level: Level) -> bool {
        self.change(level.to_draft())
    }

    /// A change of its own undo step.
    fn change(&mut self, candidate: LevelDraft) -> bool {
        let before = self.level.clone();
        let accepted = self.accept(candidate);
        if accepted {
            self.remember(before);
        }
        accepted
    }

    /// Takes `candidate` if it is a valid level, else keeps the level and says why.
    fn accept(&mut self, candidate: LevelDraft) -> bool {
        match candidate.build_for(self.object_size) {
            Ok(level) => {
                self.level = level;
                self.refusal = None;
                self.revision += 1;
                true
            }
            Err(e) => {
                self.refusal = Some(format!("refused: {}: {}", e.field, e.message));
                false
            }
        }
    }

    fn remember(&mut self, before: Level) {
        self.undo.push(before);
        if self.undo.len() > UNDO_DEPTH {
            self.undo.remove(0);
        }
        self.redo.clear();
    }

    /// Goes back one step (`Ctrl+Z`); `false` with nothing to undo.
    pub fn undo(&mut self) -> bool {
        self.step_history(true)
    }

    /// Goes forward one undone step (`Ctrl+Shift+Z`).
    pub fn redo(&mut self) -> bool {
        self.step_history(false)
    }

    fn step_history(&mut self, back: bool) -> bool {
        self.release();
        let (from, to) = if back {
            (&mut self.undo, &mut self.redo)
        } else {
            (&mut self.redo, &mut self.undo)
        };
        let Some(level) = from.pop() else {
            return false;
        };
        to.push(std::mem::replace(&mut self.level, level));
        self.selected = self.selected.filter(|&i| i < self.level.obstacles().len());
        self.refusal = None;
        self.revision += 1;
        true
    }

    /// The drone and target side the level is checked with.
    pub fn object_size(&self) -> f32 {
        self.object_size
    }

    /// Checks the level with a new object size from now on; a level the new size does not
    /// fit stays, and the next change is refused until it is fixed.
    pub fn set_object_size(&mut self, object_size: f32) {
        self.object_size = object_size;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadseek_sim::level::TargetSpec;

    /// 400×320, the drone at (48, 160) facing +x, the target at (352, 160), no obstacles.
    fn editor() -> Editor {
        Editor::new(Level::open(400.0, 320.0, 32.0).unwrap(), 32.0)
    }

    const REACH: f32 = 4.0;

    #[test]
    fn a_click_adds_a_square_on_the_grid_and_a_corner_drag_makes_it_a_wall() {
        let mut e = editor();
        assert!(e.add_obstacle(Vec2::new(203.0, 77.0)));
        // Corner snapped to (192, 64): a 32 px square centred at (208, 80).
        assert_eq!(
            e.level().obstacles()[0],
            Obstacle {
                x: 208.0,
                y: 80.0,
                w: 32.0,
                h: 32.0,
                motion: None,
            }
        );
        assert_eq!(e.selected, Some(0));
        // Grab the bottom edge and pull it down to y = 250: a wall from 64 to 256.
        assert!(e.press(Vec2::new(208.0, 95.0), REACH));
        assert_eq!(
            e.dragging(),
            Some(Grip::Obstacle {
                index: 0,
                x: Edge::Fixed,
                y: Edge::Max
            })
        );
        e.drag_to(Vec2::new(209.0, 250.0));
        e.release();
        assert_eq!(
            e.level().obstacles()[0],
            Obstacle {
                x: 208.0,
                y: 160.0,
                w: 32.0,
                h: 192.0,
                motion: None,
            }
        );
        // The top-left corner moves both edges.
        e.press(Vec2::new(193.0, 65.0), REACH);
        e.drag_to(Vec2::new(210.0, 30.0));
        e.release();
        assert_eq!(
            e.level().obstacles()[0],
            Obstacle {
                x: 216.0,
                y: 144.0,
                w: 16.0,
                h: 224.0,
                motion: None,
            }
        );
        assert_eq!(e.refusal, None);
    }

    #[test]
    fn dragging_a_path_end_sets_the_motion_and_dropping_it_home_clears_it() {
        let mut e = editor();
        e.add_obstacle(Vec2::new(208.0, 80.0));
        // Shift+drag from the body: the end follows the pointer, snapped as a body.
        assert!(e.press_path(Vec2::new(210.0, 82.0), REACH));
        assert_eq!(e.dragging(), Some(Grip::PathEnd { index: 0 }));
        e.drag_to(Vec2::new(211.0, 243.0));
        e.release();
        let motion = e.level().obstacles()[0].motion.unwrap();
        assert_eq!(motion.end(), Vec2::new(208.0, 240.0));
        assert_eq!(motion.speed, ConditionsConfig::default().obstacle_speed);
        // The end has a handle of its own; an end outside the world is refused.
        assert_eq!(
            e.pick(Vec2::new(209.0, 241.0), REACH),
            Some(Grip::PathEnd { index: 0 })
        );
        e.press(Vec2::new(209.0, 241.0), REACH);
        e.drag_to(Vec2::new(208.0, 330.0));
        assert!(
            e.refusal.as_deref().unwrap().contains("motion.to"),
            "{:?}",
            e.refusal
        );
        // Moving the body carries the path along.
        e.drag_to(Vec2::new(288.0, 240.0));
        e.release();
        e.press(Vec2::new(208.0, 80.0), REACH);
        e.drag_to(Vec2::new(240.0, 80.0));
        e.release();
        assert_eq!(
            e.level().obstacles()[0].motion.unwrap().end(),
            Vec2::new(320.0, 240.0)
        );
        // Dropped back on the obstacle, the end makes it still; undo brings the path back.
        e.press(Vec2::new(320.0, 240.0), REACH);
        e.drag_to(Vec2::new(240.0, 80.0));
        e.release();
        assert_eq!(e.level().obstacles()[0].motion, None);
        assert!(e.undo());
        assert!(e.level().obstacles()[0].motion.is_some());
    }

    #[test]
    fn moves_are_snapped_and_refused_over_the_drone_or_out_of_the_world() {
        let mut e = editor();
        e.add_obstacle(Vec2::new(208.0, 80.0));
        // Pressed off-centre, the body follows without jumping.
        e.press(Vec2::new(200.0, 72.0), REACH);
        e.drag_to(Vec2::new(250.0, 73.0));
        assert_eq!(
            (e.level().obstacles()[0].x, e.level().obstacles()[0].y),
            (256.0, 80.0)
        );
        // Over the drone: refused, the obstacle stays where it last was valid.
        e.drag_to(Vec2::new(40.0, 152.0));
        assert_eq!(
            (e.level().obstacles()[0].x, e.level().obstacles()[0].y),
            (256.0, 80.0)
        );
        let why = e.refusal.clone().expect("a reason");
        assert!(why.contains("overlaps the drone"), "{why}");
        // Out of the world.
        e.drag_to(Vec2::new(392.0, 72.0));
        assert!(
            e.refusal
                .as_ref()
                .unwrap()
                .contains("sticks out of the world")
        );
        e.release();
        assert_eq!(
            (e.level().obstacles()[0].x, e.level().obstacles()[0].y),
            (256.0, 80.0)
        );
        // A square dropped on the target is refused too.
        assert!(!e.add_obstacle(Vec2::new(352.0, 160.0)));
        assert!(e.refusal.as_ref().unwrap().contains("overlaps the target"));
        assert_eq!(e.level().obstacles().len(), 1);
    }

    #[test]
    fn the_drone_target_and_heading_are_dragged() {
        let mut e = editor();
        assert!(e.press(Vec2::new(350.0, 158.0), REACH));
        assert_eq!(e.dragging(), Some(Grip::Target));
        e.drag_to(Vec2::new(330.0, 60.0));
        e.release();
        assert_eq!(e.level().target(), TargetSpec { x: 336.0, y: 64.0 });
        // The heading handle sits one object size ahead (+x); drag it straight up.
        assert_eq!(e.heading_handle(), Vec2::new(80.0, 160.0));
        assert!(e.press(Vec2::new(80.0, 160.0), REACH));
        assert_eq!(e.dragging(), Some(Grip::Heading));
        e.drag_to(Vec2::new(50.0, 100.0));
        e.release();
        assert_eq!(e.level().drone().angle_deg, 90.0, "snapped to 15°");
        e.snap = false;
        e.press(e.heading_handle(), REACH);
        e.drag_to(Vec2::new(48.0 + 10.0, 160.0 + 10.0));
        e.release();
        assert!((e.level().drone().angle_deg - 315.0).abs() < 1e-3);
        e.press(Vec2::new(48.0, 160.0), REACH);
        assert_eq!(e.dragging(), Some(Grip::Drone));
        e.drag_to(Vec2::new(61.5, 170.25));
        e.release();
        assert_eq!((e.level().drone().x, e.level().drone().y), (61.5, 170.25));
    }

    #[test]
    fn undo_and_redo_walk_the_history_one_gesture_at_a_time() {
        let mut e = editor();
        let empty = e.level().clone();
        e.add_obstacle(Vec2::new(208.0, 80.0));
        let one = e.level().clone();
        e.press(Vec2::new(208.0, 80.0), REACH);
        for x in [220.0, 240.0, 260.0] {
            e.drag_to(Vec2::new(x, 80.0));
        }
        e.release();
        let moved = e.level().clone();
        assert!(e.undo());
        assert_eq!(e.level(), &one, "the whole drag is one step");
        assert!(e.undo());
        assert_eq!(e.level(), &empty);
        assert!(!e.undo());
        assert!(e.redo() && e.redo());
        assert_eq!(e.level(), &moved);
        assert!(!e.redo());
        // A new change clears what could be redone.
        e.undo();
        e.remove_at(Vec2::new(208.0, 80.0), REACH);
        assert!(e.level().obstacles().is_empty());
        assert!(!e.can_redo());
        // A press that moves nothing adds no step.
        let steps = e.undo.len();
        e.press(Vec2::new(48.0, 160.0), REACH);
        e.release();
        assert_eq!(e.undo.len(), steps);
    }

    #[test]
    fn delete_removes_the_selected_obstacle_and_an_empty_press_deselects() {
        let mut e = editor();
        e.add_obstacle(Vec2::new(208.0, 80.0));
        e.add_obstacle(Vec2::new(208.0, 240.0));
        assert!(e.press(Vec2::new(208.0, 80.0), REACH));
        e.release();
        assert!(e.remove_selected());
        assert_eq!(e.level().obstacles().len(), 1);
        assert_eq!(e.level().obstacles()[0].y, 240.0);
        assert!(!e.remove_selected(), "nothing selected any more");
        e.press(Vec2::new(208.0, 240.0), REACH);
        e.release();
        assert!(!e.press(Vec2::new(120.0, 300.0), REACH));
        assert_eq!(e.selected, None);
    }
}
