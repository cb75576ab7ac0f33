//! Memory the sensors build: an occupancy map the drone fuses from its own lidar returns
//! over an episode ([`OccupancyMap`]), the rays the policy reads from it, and the classical
//! planner on it ([`Planner`]), whose next waypoint is an observation too.
//!
//! Nothing here reads the level: the map holds only what the lidar returned (with the
//! conditions' noise) from where the drone's own sensors put it, and the planner knows the
//! world's edges and the target the target sensor gives.

mod occupancy;
mod patch;
mod planner;

use glam::Vec2;

pub use occupancy::{Cell, MAP_CELL, OccupancyMap};
pub use planner::{Planner, WAYPOINT_LOOKAHEAD, Waypoint};

use crate::config::{MAP_PATCH_SIDE, MapView, SensorConfig};
use crate::lidar::{Lidar, ray_offsets_deg};
use crate::world::Nearby;

/// One drone's map sensor: the fused map, the map rays read from it, and the planner where
/// the observation or a pilot asks for it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MapSensor {
    map: OccupancyMap,
    planner: Option<Planner>,
    /// The lidar's rays as a real lidar casts them, from the drone's centre: the map fuses
    /// where a ray meets an obstacle, not where the drone's box would (the swept readings
    /// the policy reads), since a swept return does not say where on the box it touched and
    /// put pillars met off the ray into the gaps between them.
    returns: Lidar,
    /// The returns as sensed (with the conditions' noise), fractions of the lidar's range.
    sensed_returns: Vec<f32>,
    /// cos/sin of each lidar ray's and each map ray's offset from the heading.
    lidar_offsets: Vec<(f32, f32)>,
    lidar_range: f32,
    ray_offsets: Vec<(f32, f32)>,
    map_range: f32,
    view: MapView,
    /// The last readings of the map: its rays' (fractions of `map_range`) or its patch's.
    readings: Vec<f32>,
    drone_size: f32,
    target: Vec2,
}

/// The unit direction of a ray at offset (cos, sin) from a heading of (cos, sin), as the
/// lidar casts it (y down on screen).
fn ray_direction(cos: f32, sin: f32, (co, so): (f32, f32)) -> Vec2 {
    Vec2::new(cos * co - sin * so, -(sin * co + cos * so))
}

impl MapSensor {
    /// The map sensor of `sensors` for a drone (and target) of side `object_size`, with the
    /// planner when `plans`.
    pub fn new(sensors: &SensorConfig, object_size: f32, plans: bool) -> MapSensor {
        let offsets = |degrees: &mut dyn Iterator<Item = f32>| {
            degrees
                .map(|deg: f32| {
                    let (sin, cos) = deg.to_radians().sin_cos();
                    (cos, sin)
                })
                .collect()
        };
        let rays = sensors.map_rays;
        let readings = match sensors.map_view {
            MapView::Rays => rays,
            MapView::Patch => MAP_PATCH_SIDE * MAP_PATCH_SIDE,
        };
        // A scan flips each cell a ray crosses at most once, and a ray crosses at most two
        // cells per cell side of its length (a diagonal walk), plus its ends.
        let mut map = OccupancyMap::default();
        let cells_per_ray = 2 * (sensors.lidar_range / MAP_CELL).ceil() as usize + 3;
        map.reserve_changes(sensors.rays * cells_per_ray);
        MapSensor {
            map,
            returns: Lidar::new(sensors.rays, sensors.lidar_range, 0.0),
            sensed_returns: vec![1.0; sensors.rays],
            lidar_offsets: offsets(&mut ray_offsets_deg(sensors.rays)),
            lidar_range: sensors.lidar_range,
            // Round the whole drone, from its heading.
            ray_offsets: offsets(&mut (0..rays).map(|k| 360.0 * k as f32 / rays as f32)),
            map_range: sensors.map_range,
            view: sensors.map_view,
            readings: vec![1.0; readings],
            planner: plans.then(Planner::default),
            drone_size: object_size,
            ..MapSensor::default()
        }
    }

    /// Forgets the map: a new episode in a `world`-sized level with the target at
    /// `target`.
    pub fn reset(&mut self, world: Vec2, target: Vec2) {
        self.map.reset(world);
        self.target = target;
        if let Some(planner) = &mut self.planner {
            planner.reset(&self.map, self.drone_size, self.drone_size, target);
        }
        let unseen = match self.view {
            MapView::Rays => 1.0,
            MapView::Patch => 0.5,
        };
        self.readings.fill(unseen);
    }

    /// Scans the lidar's centre rays from the drone's true `origin` with the heading's
    /// `cos`/`sin`, against the walls of a `world`-sized box and the `nearby` obstacles;
    /// `noise` writes the returns as sensed (its second argument) from the exact ones.
    pub fn scan(
        &mut self,
        origin: Vec2,
        (cos, sin): (f32, f32),
        world: Vec2,
        nearby: &Nearby,
        noise: impl FnOnce(&[f32], &mut [f32]),
    ) {
        self.returns.scan(origin, cos, sin, world, nearby);
        noise(self.returns.readings(), &mut self.sensed_returns);
    }

    /// Fuses the last scan's sensed returns as taken at `position` with the heading's
    /// `cos`/`sin` (the pose the drone's sensors give, taken into the world where noise
    /// put it outside), when `fuse`; then reads the map (its rays or its patch) and plans
    /// from there.
    pub fn sense(&mut self, position: Vec2, cos: f32, sin: f32, fuse: bool) {
        let position = self.map.inside(position);
        if fuse {
            for (&offset, &reading) in self.lidar_offsets.iter().zip(&self.sensed_returns) {
                let dir = ray_direction(cos, sin, offset);
                let distance = reading * self.lidar_range;
                self.map.fuse_ray(position, dir, distance, reading < 1.0);
            }
        }
        if let Some(planner) = &mut self.planner {
            planner.update(self.map.take_changes());
            planner.plan(position);
        } else {
            self.map.take_changes().for_each(drop);
        }
        match self.view {
            MapView::Rays => {
                for (reading, &offset) in self.readings.iter_mut().zip(&self.ray_offsets) {
                    let dir = ray_direction(cos, sin, offset);
                    *reading = self.map.cast(position, dir, self.map_range) / self.map_range;
                }
            }
            MapView::Patch => {
                let forward = ray_direction(cos, sin, (1.0, 0.0));
                let left = ray_direction(cos, sin, (0.0, 1.0));
                patch::read_patch(&self.map, position, forward, left, &mut self.readings);
            }
        }
    }

    /// The map's readings of the last [`MapSensor::sense`]: the map rays' (fractions of the
    /// map range) or the patch's.
    pub fn readings(&self) -> &[f32] {
        &self.readings
    }

    /// The planner's waypoint for a drone at `position`, where this sensor plans.
    pub fn waypoint(&self, position: Vec2) -> Option<Waypoint> {
        (self.planner.as_ref()).map(|planner| planner.waypoint(position, self.target))
    }

    pub fn map(&self) -> &OccupancyMap {
        &self.map
    }

    pub fn planner(&self) -> Option<&Planner> {
        self.planner.as_ref()
    }

    /// The planner, for a pilot that ranks its moves by the planned distance.
    pub fn planner_mut(&mut self) -> Option<&mut Planner> {
        self.planner.as_mut()
    }

    /// The target the planner seeks.
    pub fn target(&self) -> Vec2 {
        self.target
    }

    /// The map's evidence, for a snapshot.
    pub fn evidence(&self) -> &[i8] {
        self.map.evidence()
    }

    /// Takes up a snapshot's `evidence` (false, and nothing changed, where it does not fit
    /// this map) and plans on it afresh.
    pub fn restore(&mut self, evidence: &[i8]) -> bool {
        if !self.map.restore(evidence) {
            return false;
        }
        if let Some(planner) = &mut self.planner {
            planner.reset(&self.map, self.drone_size, self.drone_size, self.target);
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Senses `readings` as the lidar's returns from `origin`, heading (`cos`, 0).
    fn sense_returns(sensor: &mut MapSensor, origin: Vec2, cos: f32, readings: &[f32], fuse: bool) {
        let world = Vec2::new(400.0, 320.0);
        let nearby = Nearby::default();
        sensor.scan(origin, (cos, 0.0), world, &nearby, |_, sensed| {
            sensed.copy_from_slice(readings)
        });
        sensor.sense(origin, cos, 0.0, fuse);
    }

    #[test]
    fn the_lidar_fills_the_map_and_the_map_rays_look_all_round() {
        let sensors = SensorConfig::default();
        let mut sensor = MapSensor::new(&sensors, 32.0, true);
        sensor.reset(Vec2::new(400.0, 320.0), Vec2::new(350.0, 160.0));
        // An obstacle dead ahead (+x), 20 px from the drone's centre; the rest clear.
        let mut readings = vec![1.0; sensors.rays];
        readings[sensors.rays / 2] = 0.5;
        let origin = Vec2::new(101.0, 161.0);
        sense_returns(&mut sensor, origin, 1.0, &readings, true);
        let ahead = sensor.readings()[0] * sensors.map_range;
        assert!((ahead - 20.0).abs() <= MAP_CELL, "{ahead}");
        // Behind: nothing seen, so the map ray runs to the world's edge or its range.
        let behind = sensor.readings()[sensors.map_rays / 2] * sensors.map_range;
        assert_eq!(behind, 101.0);
        // Turned round, the same cell is still there: memory.
        sense_returns(&mut sensor, origin, -1.0, &vec![1.0; sensors.rays], false);
        let behind_now = sensor.readings()[sensors.map_rays / 2] * sensors.map_range;
        assert!((behind_now - 20.0).abs() <= MAP_CELL, "{behind_now}");
        let waypoint = sensor.waypoint(origin).unwrap();
        assert!(waypoint.reachable);
        assert!(waypoint.position.distance(origin) > 0.0);
    }

    #[test]
    fn a_restored_map_plans_as_the_one_it_came_from() {
        let sensors = SensorConfig::default();
        let mut sensor = MapSensor::new(&sensors, 32.0, true);
        sensor.reset(Vec2::new(400.0, 320.0), Vec2::new(350.0, 160.0));
        let origin = Vec2::new(100.0, 160.0);
        sense_returns(&mut sensor, origin, 1.0, &vec![0.5; sensors.rays], true);
        let mut copy = MapSensor::new(&sensors, 32.0, true);
        copy.reset(Vec2::new(400.0, 320.0), Vec2::new(350.0, 160.0));
        assert!(copy.restore(sensor.evidence()));
        sense_returns(&mut copy, origin, 1.0, &vec![0.5; sensors.rays], false);
        sense_returns(&mut sensor, origin, 1.0, &vec![0.5; sensors.rays], false);
        assert_eq!(copy.readings(), sensor.readings());
        assert_eq!(copy.waypoint(origin), sensor.waypoint(origin));
        assert!(!copy.restore(&[0; 3]), "a map of another size");
    }
}
