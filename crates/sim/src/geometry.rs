//! Axis-aligned boxes and the overlap test of Algorithm 10.

use glam::Vec2;

/// An axis-aligned box. Every object of the simulation is one: the drone's box does not
/// rotate with its heading, exactly as in the thesis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec2,
    pub max: Vec2,
}

impl Aabb {
    pub fn from_center(center: Vec2, size: Vec2) -> Self {
        let half = size * 0.5;
        Aabb {
            min: center - half,
            max: center + half,
        }
    }

    pub fn square(center: Vec2, side: f32) -> Self {
        Aabb::from_center(center, Vec2::splat(side))
    }

    pub fn center(&self) -> Vec2 {
        (self.min + self.max) * 0.5
    }

    pub fn size(&self) -> Vec2 {
        self.max - self.min
    }

    /// Strict overlap (Algorithm 10): boxes that only touch do not collide.
    pub fn overlaps(&self, other: &Aabb) -> bool {
        self.min.x < other.max.x
            && self.max.x > other.min.x
            && self.min.y < other.max.y
            && self.max.y > other.min.y
    }

    /// Whether `self` lies inside `outer` (touching the border counts as inside).
    pub fn inside(&self, outer: &Aabb) -> bool {
        self.min.x >= outer.min.x
            && self.min.y >= outer.min.y
            && self.max.x <= outer.max.x
            && self.max.y <= outer.max.y
    }

    /// Whether point `p` lies in the box (its border included).
    pub fn contains(&self, p: Vec2) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    /// The box grown by `margin` on every side.
    pub fn inflated(&self, margin: f32) -> Aabb {
        Aabb {
            min: self.min - Vec2::splat(margin),
            max: self.max + Vec2::splat(margin),
        }
    }
}

/// The grid cell of coordinate `v` (already divided by the cell size) among `count`,
/// clamped to the grid. Converting through `i32` is measurably cheaper than `as usize`,
/// whose saturation needs extra fix-ups; NaN maps to cell 0.
#[inline]
pub(crate) fn cell_index(v: f32, count: usize) -> usize {
    (v as i32).clamp(0, count as i32 - 1) as usize
}

/// Unit vector of a heading in screen coordinates (y down): 0° = +x, 90° = up.
pub fn heading_vector(angle_deg: f32) -> Vec2 {
    let (sin, cos) = angle_deg.to_radians().sin_cos();
    Vec2::new(cos, -sin)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn touching_boxes_do_not_overlap() {
        let a = Aabb::square(Vec2::new(0.0, 0.0), 32.0);
        let b = Aabb::square(Vec2::new(32.0, 0.0), 32.0);
        let c = Aabb::square(Vec2::new(31.9, 31.9), 32.0);
        assert!(!a.overlaps(&b));
        assert!(a.overlaps(&c) && c.overlaps(&a));
    }

    #[test]
    fn headings_follow_screen_convention() {
        assert!((heading_vector(0.0) - Vec2::X).length() < 1e-6);
        assert!((heading_vector(90.0) - Vec2::new(0.0, -1.0)).length() < 1e-6);
    }
}
