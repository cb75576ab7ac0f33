//! The colours of quadseek's pictures, in one place for everything that draws: the app's
//! world view and panels, and the run logs for rerun. Plain numbers, no GUI types.
//!
//! World colours are linear RGBA in [0, 1], as the world shader gets them (the target is not
//! sRGB; see `shaders/world.wgsl`); [`to_rgba8`] gives the 8 bits they land as in an image.
//! Panel colours are 8-bit sRGB, as egui takes them.

/// Around the world (the view's clear colour).
pub const OUTSIDE: [f32; 4] = [0.10, 0.11, 0.13, 1.0];
/// The world's floor.
pub const FLOOR: [f32; 4] = [0.93, 0.93, 0.90, 1.0];
/// The walls around the world.
pub const WALL: [f32; 4] = [0.28, 0.30, 0.34, 1.0];
pub const OBSTACLE: [f32; 4] = [0.42, 0.36, 0.30, 1.0];
pub const TARGET: [f32; 4] = [0.15, 0.68, 0.30, 1.0];
/// The drone and its heading.
pub const DRONE: [f32; 4] = [0.16, 0.40, 0.85, 1.0];
/// A lidar ray, from the drone to where it stopped.
pub const RAY: [f32; 4] = [0.95, 0.45, 0.10, 1.0];
/// The mark of a ray that hit something.
pub const RAY_HIT: [f32; 4] = [0.85, 0.10, 0.10, 1.0];
/// A lidar ray as the noisy sensor read it, beside the true one.
pub const RAY_SENSED: [f32; 4] = [0.60, 0.15, 0.75, 0.9];
/// The wind: its arrow at the drone and the streaks it carries across the world.
pub const WIND: [f32; 4] = [0.25, 0.55, 0.75, 0.7];
/// The path flown so far (the drone's colour, translucent).
pub const TRAIL: [f32; 4] = [0.16, 0.40, 0.85, 0.55];
/// The A* path to the target.
pub const PATH: [f32; 4] = [0.55, 0.20, 0.70, 0.85];
/// The fused map's cells seen free (a tint on the floor) and seen occupied.
pub const MAP_FREE: [f32; 4] = [0.55, 0.75, 0.95, 0.35];
pub const MAP_OCCUPIED: [f32; 4] = [0.80, 0.15, 0.45, 0.75];
/// The planner's path on the fused map.
pub const PLAN: [f32; 4] = [0.08, 0.08, 0.10, 0.85];
/// The second drone of a race, and its trail.
pub const RIVAL: [f32; 4] = [0.05, 0.62, 0.66, 1.0];
pub const RIVAL_TRAIL: [f32; 4] = [0.05, 0.62, 0.66, 0.55];

/// A world colour as 8-bit RGBA, as it lands in a rendered image.
pub fn to_rgba8(c: [f32; 4]) -> [u8; 4] {
    c.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)
}

/// A world colour's 8-bit red, green and blue (its alpha dropped).
pub fn to_rgb8(c: [f32; 4]) -> [u8; 3] {
    let [r, g, b, _] = to_rgba8(c);
    [r, g, b]
}

/// "Reached the target" in the readings panel.
pub const SUCCESS_TEXT: [u8; 3] = [40, 160, 80];
/// The bar of a positive value (an observation entry, a reward term) in the readings.
pub const BAR_POSITIVE: [u8; 3] = [70, 140, 220];
/// The bar of a negative value in the readings.
pub const BAR_NEGATIVE: [u8; 3] = [220, 110, 60];
/// The level caption drawn over the world view (a light grey).
pub const WORLD_CAPTION: [u8; 3] = [225, 225, 225];
/// The edit mode's outlines and handles over the world view.
pub const EDIT_HANDLE: [u8; 3] = [250, 200, 40];
/// The edit mode's refusals over the world view.
pub const EDIT_REFUSAL: [u8; 3] = [255, 110, 90];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn world_colours_in_eight_bits() {
        assert_eq!(to_rgb8(OBSTACLE), [107, 92, 77]);
        assert_eq!(to_rgb8(TARGET), [38, 173, 77]);
        assert_eq!(to_rgb8(DRONE), [41, 102, 217]);
        assert_eq!(to_rgb8(RAY), [242, 115, 26]);
        assert_eq!(to_rgb8(WALL), [71, 77, 87]);
        assert_eq!(to_rgba8(TRAIL)[3], 140);
    }
}
