//! Levels with structure: walls, rooms with doors, cups (U-traps) and mazes, built of
//! rectangles (the level format's `w` and `h`), where Algorithm 9 scatters squares. The
//! drone, any squares and the target are then placed around the walls by Algorithm 9 (with
//! cups, the drone and target then moved to either side of the first), and a caller that
//! needs a flyable level keeps only those the feasibility check solves (`ued::params`).

use glam::{Vec2, Vec2Swizzles};
use rand::RngExt;

use super::generate::{generate_into, unplaced};
use super::{Level, Obstacle, TargetSpec};
use crate::SimRng;
use crate::config::{Family, GeneratorConfig, Spawn, Structure};
use crate::error::PlacementError;
use crate::geometry::Aabb;
use crate::world::World;

/// Thickness of every wall, the hand-made levels' (`assets/levels`).
pub const WALL_THICKNESS: f32 = 16.0;

/// The walls of `structure` in a `width`×`height` world, each inside it.
pub fn build_walls(
    width: f32,
    height: f32,
    structure: &Structure,
    rng: &mut SimRng,
) -> Vec<Obstacle> {
    build_walls_and_cups(width, height, structure, rng).0
}

/// Where a cup's dead end is: its mouth's centre, the outer face of its back wall, the
/// way its mouth opens (a unit axis) and the mouth's width.
#[derive(Clone, Copy, Debug)]
struct Cup {
    mouth: Vec2,
    back: Vec2,
    opens: Vec2,
    width: f32,
}

/// [`build_walls`], and for `traps` the first cup's frame, to put it in the drone's way.
fn build_walls_and_cups(
    width: f32,
    height: f32,
    structure: &Structure,
    rng: &mut SimRng,
) -> (Vec<Obstacle>, Option<Cup>) {
    let t = WALL_THICKNESS;
    let mut out = Vec::new();
    let mut first_cup = None;
    // A rectangle of `size`, centred uniformly where it fits.
    let place = |size: Vec2, rng: &mut SimRng| -> Vec2 {
        let size = size.min(Vec2::new(width, height));
        Vec2::new(
            between(rng, size.x / 2.0, width - size.x / 2.0),
            between(rng, size.y / 2.0, height - size.y / 2.0),
        )
    };
    match structure.family {
        Family::Squares => {}
        Family::Walls => {
            for _ in 0..structure.walls {
                let length = structure.wall_length * width.min(height) * between(rng, 0.7, 1.3);
                let size = if rng.random::<bool>() {
                    Vec2::new(length, t)
                } else {
                    Vec2::new(t, length)
                };
                let size = size.min(Vec2::new(width, height));
                let c = place(size, rng);
                out.push(Obstacle::still(c, size));
            }
        }
        Family::Rooms => {
            // Walls across and along, alternately, evenly spaced: a grid of rooms, each wall
            // between two crossings with its own door.
            let lines = |count: u32, extent: f32| -> Vec<f32> {
                (0..=count + 1)
                    .map(|k| extent * k as f32 / (count + 1) as f32)
                    .collect()
            };
            let xs = lines(structure.walls.div_ceil(2), width);
            let ys = lines(structure.walls / 2, height);
            for (lines, bands, vertical) in [(&xs, &ys, true), (&ys, &xs, false)] {
                for &at in &lines[1..lines.len() - 1] {
                    for band in bands.windows(2) {
                        let (from, to) = (band[0], band[1]);
                        out.extend(wall_with_door(at, from, to, structure.door, vertical, rng));
                    }
                }
            }
        }
        Family::Traps => {
            for _ in 0..structure.walls {
                let (mouth, depth) = (structure.door, structure.cup_depth);
                let span = Vec2::new(depth + t, mouth + 2.0 * t);
                // Opening to +x, −x, +y or −y.
                let turn = rng.random_range(0..4u32);
                let size = if turn < 2 { span } else { span.yx() };
                let c = place(size, rng);
                let sign = if turn % 2 == 0 { 1.0 } else { -1.0 };
                let back = Vec2::new(-sign * depth / 2.0, 0.0);
                let arm = Vec2::new(sign * t / 2.0, (mouth + t) / 2.0);
                let pieces = [
                    (back, Vec2::new(t, mouth + 2.0 * t)),
                    (Vec2::new(arm.x, arm.y), Vec2::new(depth, t)),
                    (Vec2::new(arm.x, -arm.y), Vec2::new(depth, t)),
                ];
                let turned = |v: Vec2| if turn < 2 { v } else { v.yx() };
                for (offset, size) in pieces {
                    out.push(Obstacle::still(c + turned(offset), turned(size)));
                }
                let opens = turned(Vec2::new(sign, 0.0));
                first_cup.get_or_insert(Cup {
                    mouth: c + opens * (depth + t) / 2.0,
                    back: c - opens * (depth + t) / 2.0,
                    opens,
                    width: mouth,
                });
            }
        }
        Family::Maze => maze(width, height, structure.door, rng, &mut out),
    }
    for o in &mut out {
        clamp_inside(o, width, height);
    }
    out.retain(|o| o.w > 0.0 && o.h > 0.0);
    (out, first_cup)
}

/// A uniform draw from `[lo, hi)`, or `lo` when the range is empty.
fn between(rng: &mut SimRng, lo: f32, hi: f32) -> f32 {
    if hi > lo {
        rng.random_range(lo..hi)
    } else {
        lo
    }
}

/// Shrinks `o` to the part inside the world, a thousandth of a px clear of its edges so
/// that rounding the centre and size back into a box cannot make the level invalid.
fn clamp_inside(o: &mut Obstacle, width: f32, height: f32) {
    const MARGIN: f32 = 1e-3;
    let lo = Vec2::new(o.x - o.w / 2.0, o.y - o.h / 2.0).max(Vec2::splat(MARGIN));
    let hi = Vec2::new(o.x + o.w / 2.0, o.y + o.h / 2.0).min(Vec2::new(width, height) - MARGIN);
    *o = Obstacle::still((lo + hi) / 2.0, (hi - lo).max(Vec2::ZERO));
}

/// A wall at `at` from `from` to `to` (vertical, at x = `at`, when `vertical`), with a
/// door of width `door` at a random place along it.
fn wall_with_door(
    at: f32,
    from: f32,
    to: f32,
    door: f32,
    vertical: bool,
    rng: &mut SimRng,
) -> [Obstacle; 2] {
    let door = door.min(to - from);
    let start = between(rng, from, to - door);
    let piece = |a: f32, b: f32| {
        let (c, len) = ((a + b) / 2.0, b - a);
        if vertical {
            Obstacle::still(Vec2::new(at, c), Vec2::new(WALL_THICKNESS, len))
        } else {
            Obstacle::still(Vec2::new(c, at), Vec2::new(len, WALL_THICKNESS))
        }
    };
    [piece(from, start), piece(start + door, to)]
}

/// A perfect maze over a grid of cells one door plus one wall wide, its outer walls the
/// world's edges, carved by a randomised depth-first search.
fn maze(width: f32, height: f32, door: f32, rng: &mut SimRng, out: &mut Vec<Obstacle>) {
    let t = WALL_THICKNESS;
    let cols = ((width / (door + t)).floor() as usize).max(1);
    let rows = ((height / (door + t)).floor() as usize).max(1);
    let (cw, ch) = (width / cols as f32, height / rows as f32);
    // open_east[c] / open_south[c]: the wall east of / below cell c is carved away.
    let mut open_east = vec![false; cols * rows];
    let mut open_south = vec![false; cols * rows];
    let mut seen = vec![false; cols * rows];
    let mut stack = vec![0usize];
    seen[0] = true;
    while let Some(&cell) = stack.last() {
        let (i, j) = (cell % cols, cell / cols);
        let mut next = [(0usize, 0u8); 4];
        let mut n = 0;
        for (ok, to, dir) in [
            (i + 1 < cols, cell + 1, 0u8),
            (i > 0, cell.wrapping_sub(1), 1),
            (j + 1 < rows, cell + cols, 2),
            (j > 0, cell.wrapping_sub(cols), 3),
        ] {
            if ok && !seen[to] {
                next[n] = (to, dir);
                n += 1;
            }
        }
        if n == 0 {
            stack.pop();
            continue;
        }
        let (to, dir) = next[rng.random_range(0..n)];
        match dir {
            0 => open_east[cell] = true,
            1 => open_east[to] = true,
            2 => open_south[cell] = true,
            _ => open_south[to] = true,
        }
        seen[to] = true;
        stack.push(to);
    }
    for j in 0..rows {
        for i in 0..cols {
            let cell = j * cols + i;
            if i + 1 < cols && !open_east[cell] {
                let c = Vec2::new((i + 1) as f32 * cw, (j as f32 + 0.5) * ch);
                out.push(Obstacle::still(c, Vec2::new(t, ch + t)));
            }
            if j + 1 < rows && !open_south[cell] {
                let c = Vec2::new((i as f32 + 0.5) * cw, (j + 1) as f32 * ch);
                out.push(Obstacle::still(c, Vec2::new(cw + t, t)));
            }
        }
    }
}

/// A level of `generator`'s size whose walls follow its structure, with
/// `generator.obstacles` squares, the drone and the target placed round them by
/// Algorithm 9. For [`Family::Squares`] it is [`super::generate`]'s level of the same seed.
pub fn generate_structured(
    generator: &GeneratorConfig,
    seed: u64,
) -> Result<Level, PlacementError> {
    let mut rng = crate::rng_from_seed(seed);
    let mut level = unplaced(generator);
    generate_structured_into(
        &mut level,
        generator,
        &mut rng,
        false,
        &mut World::default(),
    )?;
    Ok(level)
}

/// Draws a new level of `generator` (its walls, then Algorithm 9's squares, drone and
/// target round them) into `level`, reusing its allocations; with `keep_layout` the walls
/// and squares already in `level` stay and only the drone and the target are placed again.
pub fn generate_structured_into(
    level: &mut Level,
    generator: &GeneratorConfig,
    rng: &mut SimRng,
    keep_layout: bool,
    world: &mut World,
) -> Result<(), PlacementError> {
    let (requested, first_cup) = if keep_layout {
        (level.obstacles.len(), None)
    } else {
        let (walls, first_cup) =
            build_walls_and_cups(generator.width, generator.height, &generator.structure, rng);
        level.obstacles = walls;
        (level.obstacles.len() + generator.obstacles, first_cup)
    };
    let with_walls = GeneratorConfig {
        obstacles: requested,
        ..*generator
    };
    generate_into(level, &with_walls, rng, true, world)?;
    if let Some(cup) = first_cup
        && generator.spawn == Spawn::Random
        && !generator.easy
    {
        put_in_the_way(
            level,
            &cup,
            generator.structure.cup_depth,
            world,
            generator,
            rng,
        );
    }
    Ok(())
}

/// Moves the drone before `cup`'s mouth and the target behind its back wall, each up to
/// `reach` px away, so that the straight way to the target ends in the dead end, as in
/// `u_trap`: a cup dropped anywhere seldom lies across the way, and then teaches nothing
/// about backing out. `world` holds the level's obstacles (Algorithm 9 left them there).
/// Keeps Algorithm 9's places when no draw fits the world clear of every obstacle.
fn put_in_the_way(
    level: &mut Level,
    cup: &Cup,
    reach: f32,
    world: &World,
    config: &GeneratorConfig,
    rng: &mut SimRng,
) {
    let (side, bounds) = (config.object_size, level.world());
    let fits = |p: Vec2| {
        let b = Aabb::square(p, side);
        b.inside(&bounds) && !world.overlaps(&b)
    };
    let across = cup.opens.perp();
    let lateral = cup.width / 2.0;
    for _ in 0..config.placement_tries {
        let drone = cup.mouth
            + cup.opens * (side / 2.0 + between(rng, 0.0, reach))
            + across * between(rng, -lateral, lateral);
        let target = cup.back - cup.opens * (side / 2.0 + between(rng, 0.0, reach))
            + across * between(rng, -lateral, lateral);
        if fits(drone) && fits(target) {
            (level.drone.x, level.drone.y) = (drone.x, drone.y);
            level.target = TargetSpec {
                x: target.x,
                y: target.y,
            };
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SimConfig;
    use crate::config::Choice;
    use crate::level::{Feasibility, check};

    #[test]
    fn every_family_builds_valid_levels_and_most_are_flyable() {
        let config = SimConfig::default()
            .edited(|d| d.generator.obstacles = 2)
            .unwrap();
        for &family in Family::ALL {
            let structure = Structure {
                family,
                ..Structure::default()
            };
            let generator = GeneratorConfig {
                structure,
                ..*config.generator()
            };
            let mut feasible = 0;
            for seed in 0..20 {
                let Ok(level) = generate_structured(&generator, seed) else {
                    continue;
                };
                level.validate(config.object_size()).unwrap();
                let walls = level.obstacles.len() - config.generator().obstacles;
                match family {
                    Family::Squares => assert_eq!(walls, 0),
                    Family::Rooms => assert!(walls >= 2 * structure.walls as usize),
                    Family::Traps => assert_eq!(walls, 3 * structure.walls as usize),
                    _ => assert!(walls > 0, "{family}"),
                }
                let verdict = check(&level, &Feasibility::for_object_size(config.object_size()));
                feasible += usize::from(verdict.is_feasible());
            }
            assert!(feasible >= 5, "{family}: {feasible} of 20 flyable");
        }
    }

    #[test]
    fn the_first_cup_lies_across_the_drones_way() {
        let config = SimConfig::default();
        let structure = Structure {
            family: Family::Traps,
            walls: 1,
            ..Structure::default()
        };
        let generator = GeneratorConfig {
            structure,
            ..*config.generator()
        };
        let (mut across, mut drawn) = (0, 0);
        for seed in 0..40 {
            let Ok(level) = generate_structured(&generator, seed) else {
                continue;
            };
            drawn += 1;
            let mut rng = crate::rng_from_seed(seed);
            let (_, cup) = build_walls_and_cups(
                config.generator().width,
                config.generator().height,
                &structure,
                &mut rng,
            );
            let cup = cup.unwrap();
            let (drone, target) = (level.drone_position(), level.target_position());
            let lateral = |p: Vec2| (p - cup.mouth).dot(cup.opens.perp()).abs();
            if (drone - cup.mouth).dot(cup.opens) > 0.0
                && (target - cup.back).dot(cup.opens) < 0.0
                && lateral(drone) <= cup.width / 2.0
                && lateral(target) <= cup.width / 2.0
            {
                across += 1;
            }
        }
        assert!(across * 2 >= drawn, "{across} of {drawn} across the way");
        // Easy mode puts the target beside the drone, so it keeps Algorithm 9's places.
        let easy = config.edited(|d| d.generator.easy = true).unwrap();
        let level = generate_structured(
            &GeneratorConfig {
                structure,
                ..*easy.generator()
            },
            1,
        )
        .unwrap();
        assert!(
            level.drone_position().distance(level.target_position())
                <= easy.generator().easy_radius
        );
    }

    #[test]
    fn a_maze_has_one_way_between_its_cells() {
        // A perfect maze of c cells has c − 1 passages, so (cols − 1)·rows + cols·(rows − 1)
        // − (c − 1) walls inside it.
        let mut rng = crate::rng_from_seed(3);
        let mut out = Vec::new();
        maze(400.0, 320.0, 64.0, &mut rng, &mut out);
        let (cols, rows) = (5, 4);
        let cells = cols * rows;
        assert_eq!(
            out.len(),
            (cols - 1) * rows + cols * (rows - 1) - (cells - 1)
        );
    }

    #[test]
    fn squares_are_algorithm_9s_levels() {
        let config = SimConfig::default();
        for seed in 0..5 {
            assert_eq!(
                generate_structured(config.generator(), seed),
                crate::level::generate(&config, seed)
            );
        }
        assert_eq!(
            Structure {
                door: 0.5,
                ..Structure::default()
            }
            .validate()
            .unwrap_err()
            .field,
            "door"
        );
    }

    #[test]
    fn families_parse_by_name() {
        for &family in Family::ALL {
            assert_eq!(family.name().parse::<Family>(), Ok(family));
        }
        assert!("nope".parse::<Family>().unwrap_err().contains("maze"));
    }
}
