//! The map patch ([`MapView::Patch`](crate::config::MapView::Patch)): a square of the fused
//! map round the drone, turned with its heading, read cell by cell.

use glam::Vec2;

use super::occupancy::OccupancyMap;
use crate::config::{MAP_PATCH_CELL, MAP_PATCH_SIDE};

/// Writes the patch centred on `position`, with `forward` and `left` the drone's unit axes,
/// into `out` ([`MAP_PATCH_SIDE`]² floats): row 0 lies farthest ahead, column 0 farthest
/// left. Each patch cell is sampled a map cell apart, so that no occupied cell it covers
/// goes unread (the fused walls are one cell thick).
///
/// The samples walk in cell units and are counted without branching on what they find:
/// `glam`'s `floor` and an early exit at the first occupied sample made the patch 93 % of a
/// `lidar_map` step (`bench sim --state lidar_map --map-view patch`: 27 k steps/s).
pub fn read_patch(map: &OccupancyMap, position: Vec2, forward: Vec2, left: Vec2, out: &mut [f32]) {
    let inv_cell = 1.0 / map.cell_size();
    let (cols, rows) = map.shape();
    let evidence = map.evidence();
    let per_side = (MAP_PATCH_CELL * inv_cell).round().max(1.0) as usize;
    let step = MAP_PATCH_CELL / per_side as f32;
    let samples = (per_side * per_side) as f32;
    let half = MAP_PATCH_SIDE as f32 / 2.0;
    // One sample to the next, in cells: back along the heading, or rightwards.
    let (back, right) = (-forward * step * inv_cell, -left * step * inv_cell);
    for (i, value) in out.iter_mut().enumerate() {
        let (row, col) = (i / MAP_PATCH_SIDE, i % MAP_PATCH_SIDE);
        // The patch cell's corner farthest ahead and to the left, then its first sample.
        let ahead = (half - row as f32) * MAP_PATCH_CELL;
        let leftward = (half - col as f32) * MAP_PATCH_CELL;
        let corner = (position + forward * ahead + left * leftward) * inv_cell;
        let first = corner + (back + right) * 0.5;
        let (mut blocked, mut unseen) = (false, 0u32);
        for a in 0..per_side {
            let mut q = first + back * a as f32;
            for _ in 0..per_side {
                let (x, y) = (q.x as usize, q.y as usize);
                let inside = q.x >= 0.0 && q.y >= 0.0 && x < cols && y < rows;
                let e = if inside { evidence[y * cols + x] } else { 1 };
                blocked |= e > 0;
                unseen += u32::from(e == 0);
                q += right;
            }
        }
        *value = if blocked {
            1.0
        } else {
            0.5 * unseen as f32 / samples
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_patch_marks_what_was_seen_ahead_and_turns_with_the_heading() {
        let mut map = OccupancyMap::default();
        map.reset(Vec2::new(400.0, 320.0));
        let origin = Vec2::new(200.0, 160.0);
        // Free 30 px ahead (+x), then an obstacle.
        map.fuse_ray(origin, Vec2::X, 30.0, true);
        let mut patch = vec![0.0; MAP_PATCH_SIDE * MAP_PATCH_SIDE];
        let centre = MAP_PATCH_SIDE / 2;
        let at = |patch: &[f32], row: usize, col: usize| patch[row * MAP_PATCH_SIDE + col];
        // Heading +x: forward is +x, left is -y (y down on screen).
        read_patch(&map, origin, Vec2::X, Vec2::NEG_Y, &mut patch);
        // The hit lies 30-34 px ahead: the second patch cell ahead of the centre one.
        assert_eq!(at(&patch, centre - 2, centre), 1.0);
        // Seen free along the ray, partly: less unseen than a cell never looked at.
        assert!(at(&patch, centre - 1, centre) < at(&patch, centre, 0));
        assert_eq!(at(&patch, centre, 0), 0.5, "nothing seen off to the left");
        // Turned to face -y, the hit lies to the right.
        read_patch(&map, origin, Vec2::NEG_Y, Vec2::NEG_X, &mut patch);
        assert_eq!(at(&patch, centre, centre + 2), 1.0);
        assert_eq!(at(&patch, centre - 2, centre), 0.5);
        // Near the world's edge, what lies outside reads occupied.
        read_patch(
            &map,
            Vec2::new(10.0, 160.0),
            Vec2::X,
            Vec2::NEG_Y,
            &mut patch,
        );
        assert_eq!(at(&patch, centre, centre), 0.5);
        assert_eq!(
            at(&patch, centre + 1, centre),
            1.0,
            "behind: outside the world"
        );
    }
}
