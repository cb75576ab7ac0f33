//! The world-to-screen transform of the world view: fit, zoom about the cursor, pan.
//!
//! One isotropic scale and a centre. Screen coordinates are physical pixels relative to the
//! view's top-left corner, y down like the simulation's, so no axis flips between the two;
//! the flip to clip space (y up) happens only in [`Camera::uniform`].

use glam::Vec2;

/// Fraction of the view left empty around a fitted world, so the walls stay visible.
const FIT_MARGIN: f32 = 0.04;
/// Zoom limits relative to the fitted scale.
const MIN_ZOOM: f32 = 0.2;
const MAX_ZOOM: f32 = 40.0;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// World point at the centre of the view.
    pub center: Vec2,
    /// Screen pixels per world unit.
    pub pixels_per_unit: f32,
    /// Refit whenever the view or world changes size, until the user zooms or pans.
    pub follow_fit: bool,
    fitted_scale: f32,
}

/// What the shader needs: clip = world × scale + offset, and the viewport size in pixels.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct CameraUniform {
    pub scale: [f32; 2],
    pub offset: [f32; 2],
    pub viewport: [f32; 2],
    pub pad: [f32; 2],
}

impl Camera {
    /// A camera showing all of a `world`-sized level in a `viewport`-sized view.
    pub fn fit(world: Vec2, viewport: Vec2) -> Camera {
        let usable = viewport * (1.0 - 2.0 * FIT_MARGIN);
        let scale = (usable.x / world.x)
            .min(usable.y / world.y)
            .max(f32::MIN_POSITIVE);
        Camera {
            center: world / 2.0,
            pixels_per_unit: scale,
            follow_fit: true,
            fitted_scale: scale,
        }
    }

    /// Refits if the user has not taken over the camera.
    pub fn keep_fitted(&mut self, world: Vec2, viewport: Vec2) {
        if self.follow_fit {
            *self = Camera::fit(world, viewport);
        }
    }

    pub fn world_to_screen(&self, p: Vec2, viewport: Vec2) -> Vec2 {
        viewport / 2.0 + (p - self.center) * self.pixels_per_unit
    }

    pub fn screen_to_world(&self, s: Vec2, viewport: Vec2) -> Vec2 {
        self.center + (s - viewport / 2.0) / self.pixels_per_unit
    }

    /// Zooms by `factor` keeping the world point under `cursor` (screen pixels) in place.
    pub fn zoom_at(&mut self, cursor: Vec2, viewport: Vec2, factor: f32) {
        let anchor = self.screen_to_world(cursor, viewport);
        let limits = (self.fitted_scale * MIN_ZOOM, self.fitted_scale * MAX_ZOOM);
        self.pixels_per_unit = (self.pixels_per_unit * factor).clamp(limits.0, limits.1);
        self.center = anchor - (cursor - viewport / 2.0) / self.pixels_per_unit;
        self.follow_fit = false;
    }

    /// Moves the view by a drag of `delta` screen pixels (the world follows the cursor).
    pub fn pan(&mut self, delta: Vec2) {
        self.center -= delta / self.pixels_per_unit;
        self.follow_fit = false;
    }

    pub fn uniform(&self, viewport: Vec2) -> CameraUniform {
        let scale = Vec2::new(
            2.0 * self.pixels_per_unit / viewport.x,
            -2.0 * self.pixels_per_unit / viewport.y,
        );
        CameraUniform {
            scale: scale.to_array(),
            offset: (-self.center * scale).to_array(),
            viewport: viewport.to_array(),
            pad: [0.0; 2],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const VIEW: Vec2 = Vec2::new(1000.0, 500.0);

    #[test]
    fn fit_shows_the_whole_world_centred() {
        let world = Vec2::new(400.0, 320.0);
        let camera = Camera::fit(world, VIEW);
        let top_left = camera.world_to_screen(Vec2::ZERO, VIEW);
        let bottom_right = camera.world_to_screen(world, VIEW);
        assert!(top_left.cmpge(Vec2::ZERO).all(), "{top_left}");
        assert!(bottom_right.cmple(VIEW).all(), "{bottom_right}");
        // Height is the limiting side: 92 % of it is used.
        assert!((bottom_right.y - top_left.y - 0.92 * VIEW.y).abs() < 1e-3);
        assert_eq!(camera.world_to_screen(world / 2.0, VIEW), VIEW / 2.0);
    }

    #[test]
    fn screen_and_world_round_trip() {
        let mut camera = Camera::fit(Vec2::new(800.0, 640.0), VIEW);
        camera.zoom_at(Vec2::new(123.0, 45.0), VIEW, 3.0);
        camera.pan(Vec2::new(-17.0, 9.0));
        let p = Vec2::new(321.5, 77.25);
        let back = camera.screen_to_world(camera.world_to_screen(p, VIEW), VIEW);
        assert!((back - p).length() < 1e-3, "{back}");
    }

    #[test]
    fn zoom_keeps_the_point_under_the_cursor() {
        let mut camera = Camera::fit(Vec2::new(800.0, 640.0), VIEW);
        let cursor = Vec2::new(700.0, 100.0);
        let before = camera.screen_to_world(cursor, VIEW);
        camera.zoom_at(cursor, VIEW, 2.5);
        let after = camera.screen_to_world(cursor, VIEW);
        assert!((before - after).length() < 1e-3);
        assert!(!camera.follow_fit);
        // Zoom is bounded.
        camera.zoom_at(cursor, VIEW, 1e9);
        assert!(camera.pixels_per_unit <= camera.fitted_scale * MAX_ZOOM + 1e-3);
    }

    #[test]
    fn uniform_maps_world_corners_to_clip_corners() {
        let world = Vec2::new(400.0, 200.0);
        let view = Vec2::new(800.0, 400.0);
        let camera = Camera {
            pixels_per_unit: 2.0,
            ..Camera::fit(world, view)
        };
        let u = camera.uniform(view);
        let clip = |p: Vec2| p * Vec2::from(u.scale) + Vec2::from(u.offset);
        assert_eq!(clip(Vec2::ZERO), Vec2::new(-1.0, 1.0));
        assert_eq!(clip(world), Vec2::new(1.0, -1.0));
    }
}
