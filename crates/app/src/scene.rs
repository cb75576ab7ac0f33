//! What the world view draws, as plain instance lists built from an [`Env`]. Obstacles are
//! drawn where the env has them at this instant, so moving ones are animated as it steps,
//! each over the line of its path.
//!
//! Keeping this free of wgpu means the layout of a frame (where each obstacle, ray and mark
//! goes, in which colour) is tested without a GPU, and the renderer only uploads and draws.

use glam::Vec2;

use quadseek_sim::Env;
use quadseek_sim::map::{Cell, MapSensor};
use quadseek_telemetry::palette;

/// Shapes of [`Quad::shape`], matching the `SHAPE_*` constants of the shader.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum Shape {
    Rect = 0,
    Disc = 1,
    Drone = 2,
    Target = 3,
}

/// One instanced quad (vertex layout of `vs_quad`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Quad {
    pub center: [f32; 2],
    pub half_size: [f32; 2],
    /// Radians, counter-clockwise on screen like the drone's heading.
    pub angle: f32,
    /// Smallest half size in screen pixels.
    pub min_half_px: f32,
    pub shape: u32,
    pub color: [f32; 4],
}

/// One instanced line segment (vertex layout of `vs_line`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Line {
    pub start: [f32; 2],
    pub end: [f32; 2],
    pub width_px: f32,
    pub color: [f32; 4],
}

impl Quad {
    fn rect(center: Vec2, size: Vec2, color: [f32; 4]) -> Quad {
        Quad {
            center: center.to_array(),
            half_size: (size / 2.0).to_array(),
            angle: 0.0,
            min_half_px: 0.0,
            shape: Shape::Rect as u32,
            color,
        }
    }
}

/// Which optional layers a frame shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layers {
    pub rays: bool,
    /// The rays as a noisy lidar read them, beside the true ones.
    pub sensed: bool,
    /// The wind's arrow at the drone and its streaks.
    pub wind: bool,
    pub trail: bool,
    pub path: bool,
    /// The fused map's cells, seen free (under the obstacles) and occupied (over them).
    pub map: bool,
    /// The planner's path on the fused map.
    pub plan: bool,
}

impl Default for Layers {
    fn default() -> Self {
        Layers {
            rays: true,
            sensed: true,
            wind: true,
            trail: true,
            path: false,
            map: false,
            plan: true,
        }
    }
}

/// Streaks of the wind in a cell this many object sides wide.
const STREAK_CELL_SIDES: f32 = 4.0;

/// A frame of the world: quads under the lines (floor, walls, obstacles, target), the lines
/// (A* path, trail, rays) and quads over them (hit marks, the drone).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    pub world: Vec2,
    pub under: Vec<Quad>,
    pub lines: Vec<Line>,
    pub over: Vec<Quad>,
}

impl Scene {
    /// The env as it is now, with the flown `trail` and an optional A* `path`.
    pub fn of_env(env: &Env, trail: &[Vec2], path: Option<&[Vec2]>, layers: Layers) -> Scene {
        let level = env.level();
        let side = env.config().object_size();
        let world = Vec2::new(level.width(), level.height());
        let mut under = Vec::with_capacity(level.obstacles().len() + 6);
        under.push(Quad::rect(world / 2.0, world, palette::FLOOR));
        let wall = (side / 4.0).max(4.0);
        for (center, size) in [
            (
                Vec2::new(world.x / 2.0, -wall / 2.0),
                Vec2::new(world.x + 2.0 * wall, wall),
            ),
            (
                Vec2::new(world.x / 2.0, world.y + wall / 2.0),
                Vec2::new(world.x + 2.0 * wall, wall),
            ),
            (
                Vec2::new(-wall / 2.0, world.y / 2.0),
                Vec2::new(wall, world.y),
            ),
            (
                Vec2::new(world.x + wall / 2.0, world.y / 2.0),
                Vec2::new(wall, world.y),
            ),
        ] {
            under.push(Quad::rect(center, size, palette::WALL));
        }
        under.extend(
            env.obstacle_boxes()
                .map(|b| Quad::rect(b.center(), b.size(), palette::OBSTACLE)),
        );
        under.push(Quad {
            shape: Shape::Target as u32,
            min_half_px: 3.0,
            ..Quad::rect(level.target_position(), Vec2::splat(side), palette::TARGET)
        });

        let drone = env.drone();
        let mut lines: Vec<Line> = env
            .obstacle_paths()
            .map(|(_, from, to)| Line {
                start: from.to_array(),
                end: to.to_array(),
                width_px: 1.5,
                color: palette::OBSTACLE,
            })
            .collect();
        let mut over = Vec::new();
        if layers.path
            && let Some(path) = path
        {
            lines.extend(path.windows(2).map(|w| Line {
                start: w[0].to_array(),
                end: w[1].to_array(),
                width_px: 3.0,
                color: palette::PATH,
            }));
        }
        if layers.trail {
            lines.extend(trail.windows(2).map(|w| Line {
                start: w[0].to_array(),
                end: w[1].to_array(),
                width_px: 2.0,
                color: palette::TRAIL,
            }));
        }
        if layers.wind {
            wind_lines(env, &mut lines);
        }
        if layers.sensed && env.conditions().has_lidar_noise() {
            let lidar = env.lidar();
            let ends = lidar.ends_at(drone.position, env.sensed_readings());
            lines.extend(ends.map(|end| Line {
                start: drone.position.to_array(),
                end: end.to_array(),
                width_px: 1.5,
                color: palette::RAY_SENSED,
            }));
        }
        if layers.rays {
            let lidar = env.lidar();
            for (hit, reading) in lidar.hits().iter().zip(lidar.readings()) {
                lines.push(Line {
                    start: drone.position.to_array(),
                    end: hit.to_array(),
                    width_px: 1.5,
                    color: palette::RAY,
                });
                // A reading below 1 means the ray stopped on an obstacle or a wall.
                if *reading < 1.0 {
                    over.push(Quad {
                        shape: Shape::Disc as u32,
                        min_half_px: 3.0,
                        ..Quad::rect(*hit, Vec2::splat(side / 8.0), palette::RAY_HIT)
                    });
                }
            }
        }
        over.push(Quad {
            angle: drone.angle_deg.to_radians(),
            shape: Shape::Drone as u32,
            min_half_px: 5.0,
            ..Quad::rect(drone.position, Vec2::splat(side), palette::DRONE)
        });
        Scene {
            world,
            under,
            lines,
            over,
        }
    }

    /// Adds what `sensor` has fused, where the layers ask: cells seen free as a tint on
    /// the floor, cells seen occupied over the obstacles (so that what the drone has not
    /// seen stands out), and the planner's path.
    pub fn add_map(&mut self, sensor: &MapSensor, layers: Layers) {
        if layers.map {
            let map = sensor.map();
            let (cols, rows) = map.shape();
            let size = Vec2::splat(map.cell_size());
            let cell = |index: usize, color| Quad::rect(map.centre(index), size, color);
            let cells = 0..cols * rows;
            let free = cells.clone().filter(|&i| map.cell(i) == Cell::Free);
            // Over the floor (the first quad), under the walls and obstacles.
            let free: Vec<Quad> = free.map(|i| cell(i, palette::MAP_FREE)).collect();
            self.under.splice(1..1, free);
            let occupied = cells.filter(|&i| map.cell(i) == Cell::Occupied);
            self.under
                .extend(occupied.map(|i| cell(i, palette::MAP_OCCUPIED)));
        }
        if layers.plan
            && let Some(planner) = sensor.planner()
        {
            let path: Vec<Vec2> = planner.path().collect();
            self.lines.extend(path.windows(2).map(|w| Line {
                start: w[0].to_array(),
                end: w[1].to_array(),
                width_px: 2.5,
                color: palette::PLAN,
            }));
        }
    }

    /// A race lane drawn on its own in the rival's colours: the env's world and rays, its
    /// drone and `trail` as [`Scene::add_rival`] draws them.
    pub fn of_rival(env: &Env, trail: &[Vec2], layers: Layers) -> Scene {
        let mut scene = Scene::of_env(
            env,
            &[],
            None,
            Layers {
                trail: false,
                path: false,
                ..layers
            },
        );
        // The drone is the last quad drawn; the rival's takes its place.
        scene.over.pop();
        scene.add_rival(env, trail);
        scene
    }

    /// Adds a race's second drone and its trail, in the rival's colour, over the rest.
    pub fn add_rival(&mut self, env: &Env, trail: &[Vec2]) {
        self.lines.extend(trail.windows(2).map(|w| Line {
            start: w[0].to_array(),
            end: w[1].to_array(),
            width_px: 2.0,
            color: palette::RIVAL_TRAIL,
        }));
        let drone = env.drone();
        self.over.push(Quad {
            angle: drone.angle_deg.to_radians(),
            shape: Shape::Drone as u32,
            min_half_px: 5.0,
            ..Quad::rect(
                drone.position,
                Vec2::splat(env.config().object_size()),
                palette::RIVAL,
            )
        });
    }
}

/// The wind at the drone as an arrow (a side long per m/s), and streaks the air carries
/// across the world, moved by the wind of now over the episode's time: a picture of the
/// flow, not a record of it. Nothing in calm air or for the kinematic point.
fn wind_lines(env: &Env, lines: &mut Vec<Line>) {
    let (Some(q), wind) = (env.config().quadrotor(), env.wind()) else {
        return;
    };
    let speed = wind.length();
    if speed < 1e-3 {
        return;
    }
    let side = env.config().object_size();
    let along = wind / speed;
    let line = |start: Vec2, end: Vec2, width_px: f32| Line {
        start: start.to_array(),
        end: end.to_array(),
        width_px,
        color: palette::WIND,
    };
    let from = env.drone().position;
    let tip = from + wind * side;
    let head = side * 0.3;
    lines.push(line(from, tip, 2.5));
    for turn in [2.6f32, -2.6] {
        let back = Vec2::from_angle(turn).rotate(along);
        lines.push(line(tip, tip + back * head, 2.5));
    }
    let level = env.level();
    let world = Vec2::new(level.width(), level.height());
    let seconds = env.last_info().episode_steps as f32 / q.control_hz as f32;
    let travel = wind * seconds / q.metres_per_px;
    let cell = STREAK_CELL_SIDES * side;
    let half = along * side * (0.25 + 0.25 * speed);
    let (columns, rows) = (
        (world.x / cell).ceil() as u32,
        (world.y / cell).ceil() as u32,
    );
    for (i, j) in (0..columns).flat_map(|i| (0..rows).map(move |j| (i, j))) {
        // Every other row shifted by half a cell, so the streaks do not line up.
        let shift = if j % 2 == 0 { 0.25 } else { 0.75 };
        let base = Vec2::new((i as f32 + shift) * cell, (j as f32 + 0.5) * cell);
        let at = (base + travel).rem_euclid(world);
        lines.push(line(at - half, at + half, 1.5));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadseek_sim::{SimConfig, level::*};

    fn env() -> Env {
        let level = quadseek_sim::LevelDraft {
            width: 250.0,
            height: 200.0,
            drone: DroneStart {
                x: 40.0,
                y: 100.0,
                angle_deg: 0.0,
            },
            target: TargetSpec { x: 210.0, y: 40.0 },
            obstacles: vec![Obstacle {
                x: 100.0,
                y: 100.0,
                w: 32.0,
                h: 32.0,
                motion: None,
            }],
            conditions: None,
        }
        .build()
        .unwrap();
        let config = SimConfig::default()
            .edited(|d| {
                d.sensors.rays = 9;
                d.sensors.lidar_range = 160.0;
            })
            .unwrap();
        Env::from_level(config, level).unwrap()
    }

    #[test]
    fn scene_has_every_object_of_the_level() {
        let env = env();
        let scene = Scene::of_env(&env, &[], None, Layers::default());
        // Floor, 4 walls, 1 obstacle, target.
        assert_eq!(scene.under.len(), 7);
        assert_eq!(scene.under[5].center, [100.0, 100.0]);
        assert_eq!(scene.under[5].color, palette::OBSTACLE);
        assert_eq!(scene.under[6].shape, Shape::Target as u32);
        assert_eq!(scene.lines.len(), 9, "one line per ray");
        let drone = scene.over.last().unwrap();
        assert_eq!(drone.shape, Shape::Drone as u32);
        assert_eq!(drone.center, [40.0, 100.0]);
        // The forward ray hits the obstacle's left face at x = 84.
        let forward = scene.lines[4];
        assert!((forward.end[0] - 84.0).abs() < 1e-3, "{forward:?}");
        assert!(scene.over.len() > 1, "hit marks");
    }

    #[test]
    fn a_moving_obstacle_is_drawn_where_it_is_over_its_path() {
        let still = env();
        let level = (still.level())
            .edited(|d| {
                d.obstacles[0].motion = Some(Motion {
                    to: PathEnd { x: 100.0, y: 170.0 },
                    speed: 0.3,
                });
            })
            .unwrap();
        let mut env = Env::from_level(still.config().clone(), level).unwrap();
        const HOVER: u32 = 4; // accelerate at top speed: the drone stays put
        for _ in 0..5 {
            env.step(HOVER).unwrap();
        }
        let bare = Layers {
            rays: false,
            sensed: false,
            wind: false,
            trail: false,
            path: false,
            map: false,
            plan: false,
        };
        let scene = Scene::of_env(&env, &[], None, bare);
        // 3 px a step (0.3 m/s at 1 cm/px and 10 Hz) for five steps.
        let [x, y] = scene.under[5].center;
        assert!(x == 100.0 && (y - 115.0).abs() < 1e-3, "{x}, {y}");
        assert_eq!(scene.lines.len(), 1, "the path");
        assert_eq!(scene.lines[0].start, [100.0, 100.0]);
        assert_eq!(scene.lines[0].end, [100.0, 170.0]);
    }

    #[test]
    fn a_rival_lane_is_the_world_with_its_drone_and_trail_in_the_rivals_colours() {
        let env = env();
        let trail = [Vec2::new(40.0, 100.0), Vec2::new(44.0, 100.0)];
        let scene = Scene::of_rival(&env, &trail, Layers::default());
        let drones: Vec<&Quad> = scene
            .over
            .iter()
            .filter(|q| q.shape == Shape::Drone as u32)
            .collect();
        assert_eq!(drones.len(), 1);
        assert_eq!(drones[0].color, palette::RIVAL);
        assert_eq!(
            scene.under,
            Scene::of_env(&env, &[], None, Layers::default()).under
        );
        let trails = scene
            .lines
            .iter()
            .filter(|l| l.color == palette::RIVAL_TRAIL);
        assert_eq!(trails.count(), 1);
        assert!(scene.lines.iter().all(|l| l.color != palette::TRAIL));
    }

    #[test]
    fn layers_switch_rays_trail_and_path() {
        let env = env();
        let trail = [
            Vec2::new(10.0, 10.0),
            Vec2::new(20.0, 10.0),
            Vec2::new(30.0, 12.0),
        ];
        let path = [Vec2::new(40.0, 100.0), Vec2::new(210.0, 40.0)];
        let none = Layers {
            rays: false,
            sensed: false,
            wind: false,
            trail: false,
            path: false,
            map: false,
            plan: false,
        };
        let bare = Scene::of_env(&env, &trail, Some(&path), none);
        assert!(bare.lines.is_empty());
        assert_eq!(bare.over.len(), 1, "only the drone");
        let all = Layers {
            rays: true,
            sensed: true,
            wind: true,
            trail: true,
            path: true,
            map: false,
            plan: false,
        };
        let full = Scene::of_env(&env, &trail, Some(&path), all);
        assert_eq!(full.lines.len(), 1 + 2 + 9);
        assert_eq!(full.lines[0].color, palette::PATH);
        assert_eq!(full.lines[1].color, palette::TRAIL);
    }

    /// The hybrid state's env fuses a map from its first scan and plans on it: the map
    /// layer tints the cells seen free, marks those seen occupied on the obstacle's face,
    /// and the plan runs from the drone to the target.
    #[test]
    fn the_fused_map_and_the_plan_are_drawn_when_on() {
        let plain = env();
        let config = (plain.config())
            .edited(|d| d.sensors.state = quadseek_sim::StateType::LidarMapWaypoint)
            .unwrap();
        let env = Env::from_level(config, plain.level().clone()).unwrap();
        let sensor = env.map().unwrap();
        let layers = Layers {
            map: true,
            plan: true,
            ..Layers::default()
        };
        let mut scene = Scene::of_env(&env, &[], None, layers);
        let (quads, lines) = (scene.under.len(), scene.lines.len());
        scene.add_map(sensor, layers);
        assert_eq!(scene.under[0].color, palette::FLOOR);
        assert_eq!(scene.under[1].color, palette::MAP_FREE);
        let occupied: Vec<&Quad> = (scene.under.iter())
            .filter(|q| q.color == palette::MAP_OCCUPIED)
            .collect();
        assert!(!occupied.is_empty());
        for quad in &occupied {
            // The obstacle's left face at x = 84, within a cell.
            assert!((quad.center[0] - 84.0).abs() <= 4.0, "{:?}", quad.center);
        }
        assert!(scene.under.len() > quads + occupied.len());
        let plan = &scene.lines[lines..];
        assert!(plan.iter().all(|l| l.color == palette::PLAN) && plan.len() > 2);
        let end = Vec2::from(plan.last().unwrap().end);
        // It ends where the drone's box touches the target's.
        let miss = (end - Vec2::new(210.0, 40.0)).abs().max_element();
        assert!(miss <= 32.0, "{end}");
        let mut off = Scene::of_env(&env, &[], None, Layers::default());
        off.add_map(
            sensor,
            Layers {
                plan: false,
                ..Layers::default()
            },
        );
        assert_eq!(off, Scene::of_env(&env, &[], None, Layers::default()));
    }

    /// A windy, noisy quadrotor's scene: the wind's arrow and streaks, and each ray twice,
    /// as sensed and as it is.
    #[test]
    fn the_wind_and_the_sensed_rays_are_drawn_when_on() {
        let env = env();
        let windy = env
            .config()
            .edited(|d| {
                d.motion.dynamics = quadseek_sim::Dynamics::Quadrotor;
                d.conditions.wind_mean_x = 1.0;
                d.conditions.lidar_noise = 20.0;
            })
            .unwrap();
        let mut env = Env::from_level(windy, env.level().clone()).unwrap();
        env.step(2).unwrap();
        let scene = Scene::of_env(&env, &[], None, Layers::default());
        let colored = |c| scene.lines.iter().filter(move |l| l.color == c);
        let wind: Vec<&Line> = colored(palette::WIND).collect();
        assert_eq!(
            wind[0].start,
            env.drone().position.to_array(),
            "the arrow at the drone"
        );
        let arrow = Vec2::from(wind[0].end) - Vec2::from(wind[0].start);
        assert!(
            (arrow - Vec2::new(32.0, 0.0)).length() < 1e-3,
            "one side per m/s: {arrow}"
        );
        assert_eq!(
            wind.len(),
            3 + 2 * 2,
            "the arrow, its head and a streak per cell"
        );
        let sensed: Vec<Vec2> = colored(palette::RAY_SENSED)
            .map(|l| Vec2::from(l.end))
            .collect();
        let true_ends: Vec<Vec2> = colored(palette::RAY).map(|l| Vec2::from(l.end)).collect();
        assert_eq!(sensed.len(), 9);
        assert_eq!(true_ends.len(), 9);
        assert!(
            sensed
                .iter()
                .zip(&true_ends)
                .any(|(s, t)| s.distance(*t) > 0.5),
            "noise moves the ends"
        );
        let off = Layers {
            sensed: false,
            wind: false,
            ..Layers::default()
        };
        let plain = Scene::of_env(&env, &[], None, off);
        assert_eq!(plain.lines.len(), 9, "only the true rays");
    }
}
