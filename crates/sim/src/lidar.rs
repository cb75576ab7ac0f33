//! The lidar: N rays from the drone's centre, cast against obstacles and walls, limited
//! to `range`. Odd N spreads the rays over the 180° in front (rightmost first, -90° to
//! +90°), even N over 360° starting at the heading. Readings are distances ÷ range, in
//! [0, 1]; the hit points are kept for drawing.
//!
//! A swept lidar ([`LidarMode::Swept`](super::LidarMode::Swept)) measures how far the
//! drone's box can fly along each ray instead: the box against a box is a point against the
//! box grown by the drone's half side (their Minkowski sum), so the same ray cast against
//! grown obstacles and shrunk walls gives the free flight distance, and the half side
//! (`margin`) is added back.
//!
//! The hot loop is a hand-written slab test over the struct-of-arrays boxes that
//! [`World::gather`](super::world::World::gather) collected, because `quadseek bench lidar`
//! measures it several times faster than one parry2d `cast_ray` per shape (see
//! BENCHMARKS.md). [`reference_scan`] does the same scan with parry2d and is what the tests
//! hold the hot path to.

use glam::Vec2;
use parry2d::math::Pose;
use parry2d::query::{Ray, RayCast};
use parry2d::shape::Cuboid;

use super::level::Obstacle;
use super::world::Nearby;

/// A direction component of exactly zero would make `0 × ∞ = NaN` in the slab test; this
/// stand-in keeps every product finite and changes no distance measurably.
const TINY: f32 = 1e-30;

#[derive(Clone, Debug, Default, PartialEq)]
pub struct Lidar {
    range: f32,
    /// The drone's half side for swept readings, 0 for centre rays.
    margin: f32,
    /// cos/sin of each ray's offset from the heading.
    offset_cos: Vec<f32>,
    offset_sin: Vec<f32>,
    readings: Vec<f32>,
    hits: Vec<Vec2>,
    /// Scratch of the last scan: ray directions, their inverses, nearest hits.
    dirs: Vec<Vec2>,
    inv_x: Vec<f32>,
    inv_y: Vec<f32>,
    best: Vec<f32>,
}

/// Offsets of the rays from the heading, in degrees.
pub fn ray_offsets_deg(rays: usize) -> impl Iterator<Item = f32> {
    (0..rays).map(move |k| {
        if rays % 2 == 1 {
            if rays == 1 {
                0.0
            } else {
                -90.0 + 180.0 * k as f32 / (rays - 1) as f32
            }
        } else {
            360.0 * k as f32 / rays as f32
        }
    })
}

impl Lidar {
    pub fn new(rays: usize, range: f32, margin: f32) -> Lidar {
        let (offset_sin, offset_cos) = ray_offsets_deg(rays)
            .map(|deg| deg.to_radians().sin_cos())
            .unzip();
        Lidar {
            range,
            margin,
            offset_cos,
            offset_sin,
            readings: vec![1.0; rays],
            hits: vec![Vec2::ZERO; rays],
            dirs: vec![Vec2::ZERO; rays],
            inv_x: vec![0.0; rays],
            inv_y: vec![0.0; rays],
            best: vec![0.0; rays],
        }
    }

    pub fn range(&self) -> f32 {
        self.range
    }

    /// Normalised readings of the last scan.
    pub fn readings(&self) -> &[f32] {
        &self.readings
    }

    /// Hit points (or ray ends at full range) of the last scan.
    pub fn hits(&self) -> &[Vec2] {
        &self.hits
    }

    /// Where the last scan's rays end if they read `readings` (fractions of the range,
    /// such as a noisy lidar's), from the scan's `origin`: the hits for its own readings.
    pub fn ends_at<'a>(
        &'a self,
        origin: Vec2,
        readings: &'a [f32],
    ) -> impl Iterator<Item = Vec2> + 'a {
        let range = self.range;
        (self.dirs.iter().zip(readings))
            .map(move |(dir, reading)| origin + *dir * (reading * range))
    }

    /// Scans from `origin` with the heading's cos/sin (of the angle in degrees, y up),
    /// against the walls of a `world`-sized box and the `nearby` obstacles.
    pub fn scan(&mut self, origin: Vec2, cos: f32, sin: f32, world: Vec2, nearby: &Nearby) {
        let rays = self.readings.len();
        let inv_x = &mut self.inv_x[..rays];
        let inv_y = &mut self.inv_y[..rays];
        let best = &mut self.best[..rays];
        let m = self.margin;
        for k in 0..rays {
            let (co, so) = (self.offset_cos[k], self.offset_sin[k]);
            let d = Vec2::new(cos * co - sin * so, -(sin * co + cos * so));
            self.dirs[k] = d;
            let dx = if d.x == 0.0 { TINY } else { d.x };
            let dy = if d.y == 0.0 { TINY } else { d.y };
            (inv_x[k], inv_y[k]) = (1.0 / dx, 1.0 / dy);
            // Walls: the exit distance through the world box (shrunk by the margin).
            let wall_x = if dx > 0.0 {
                world.x - m - origin.x
            } else {
                m - origin.x
            } * inv_x[k];
            let wall_y = if dy > 0.0 {
                world.y - m - origin.y
            } else {
                m - origin.y
            } * inv_y[k];
            best[k] = min(wall_x, wall_y).clamp(0.0, self.range);
        }
        // Boxes outside, rays inside: the inner loop is element-wise over rays and
        // compiles to packed SSE. `min`/`max` are plain comparisons (one `minps` each)
        // rather than `f32::min`, whose NaN rules cost a blend per call; no NaN can occur
        // since every factor is finite.
        for j in 0..nearby.len() {
            let x0 = nearby.min_x[j] - m - origin.x;
            let x1 = nearby.max_x[j] + m - origin.x;
            let y0 = nearby.min_y[j] - m - origin.y;
            let y1 = nearby.max_y[j] + m - origin.y;
            // The cached candidate set covers whole grid cells; skip boxes out of reach.
            let r = self.range;
            if x0 > r || x1 < -r || y0 > r || y1 < -r {
                continue;
            }
            for k in 0..rays {
                let (tx1, tx2) = (x0 * inv_x[k], x1 * inv_x[k]);
                let (ty1, ty2) = (y0 * inv_y[k], y1 * inv_y[k]);
                let near = max(max(min(tx1, tx2), min(ty1, ty2)), 0.0);
                let far = min(max(tx1, tx2), max(ty1, ty2));
                // Strict: a ray that only grazes a box, or leaves the face a swept drone
                // touches, is not blocked (boxes that only touch do not collide).
                let t = if far > near { near } else { f32::INFINITY };
                best[k] = min(best[k], t);
            }
        }
        let rows = self.readings.iter_mut().zip(&mut self.hits).zip(&self.dirs);
        for (((reading, hit), dir), &t) in rows.zip(best.iter()) {
            let t = min(t + m, self.range);
            *reading = t / self.range;
            *hit = origin + *dir * t;
        }
    }
}

#[inline(always)]
fn min(a: f32, b: f32) -> f32 {
    if a < b { a } else { b }
}

#[inline(always)]
fn max(a: f32, b: f32) -> f32 {
    if a > b { a } else { b }
}

/// The same scan done shape by shape with parry2d ray casts (obstacles as solid cuboids
/// grown by `margin`, the world as a hollow one shrunk by it). Normalised readings, slowest
/// but independent of the hot path.
pub fn reference_scan(
    rays: usize,
    range: f32,
    margin: f32,
    origin: Vec2,
    angle_deg: f32,
    world: Vec2,
    obstacles: &[Obstacle],
) -> Vec<f32> {
    let walls = Cuboid::new(world / 2.0 - Vec2::splat(margin));
    let walls_pose = Pose::from_translation(world / 2.0);
    ray_offsets_deg(rays)
        .map(|offset| {
            let ray = Ray::new(origin, super::geometry::heading_vector(angle_deg + offset));
            let mut best = walls
                .cast_ray(&walls_pose, &ray, range, false)
                .unwrap_or(range);
            for o in obstacles {
                let shape = Cuboid::new(Vec2::new(o.w, o.h) / 2.0 + Vec2::splat(margin));
                let pose = Pose::from_translation(Vec2::new(o.x, o.y));
                if let Some(t) = shape.cast_ray(&pose, &ray, range, true) {
                    best = best.min(t);
                }
            }
            (best + margin).min(range) / range
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_layouts_follow_the_parity_rule() {
        let nine: Vec<f32> = ray_offsets_deg(9).collect();
        assert_eq!(nine.first(), Some(&-90.0));
        assert_eq!(nine.last(), Some(&90.0));
        assert_eq!(nine[4], 0.0);
        let four: Vec<f32> = ray_offsets_deg(4).collect();
        assert_eq!(four, [0.0, 90.0, 180.0, 270.0]);
        assert_eq!(ray_offsets_deg(1).collect::<Vec<_>>(), [0.0]);
    }

    /// One ray from (100, 100) in a 400×400 world, heading `angle_deg`, against one 32 px
    /// obstacle centred at `obstacle`: (ray reading, swept reading) in pixels.
    fn both_readings(angle_deg: f32, obstacle: Vec2) -> (f32, f32) {
        let nearby = Nearby::from_obstacles(&[Obstacle {
            x: obstacle.x,
            y: obstacle.y,
            w: 32.0,
            h: 32.0,
            motion: None,
        }]);
        let (sin, cos) = angle_deg.to_radians().sin_cos();
        let read = |margin| {
            let mut lidar = Lidar::new(1, 40.0, margin);
            lidar.scan(Vec2::splat(100.0), cos, sin, Vec2::splat(400.0), &nearby);
            lidar.readings()[0] * 40.0
        };
        (read(0.0), read(16.0))
    }

    #[test]
    fn swept_readings_equal_rays_dead_ahead_and_see_the_corner_a_ray_misses() {
        // Facing +x, the obstacle's face 34 px ahead: the box flies 18 px, plus its half side.
        let (ray, swept) = both_readings(0.0, Vec2::new(150.0, 100.0));
        assert!((ray - 34.0).abs() < 1e-4 && (swept - 34.0).abs() < 1e-4);
        // Facing 45° up-right past an obstacle on the right: the ray passes above it, but
        // after 8 px in x (11.3 px along the ray) the box's right side touches its left face.
        let (ray, swept) = both_readings(45.0, Vec2::new(140.0, 100.0));
        assert_eq!(ray, 40.0, "the centre ray sees nothing");
        let travel = 8.0 * std::f32::consts::SQRT_2;
        assert!((swept - (travel + 16.0)).abs() < 1e-3, "{swept}");
    }
}
