//! Levels and flown episodes, drawn in the app's colours.

use crate::error::Result;

use super::Telemetry;
use crate::palette;
use quadseek_learn::eval::Trajectory;
use quadseek_sim::Level;

impl Telemetry {
    /// A level's walls, obstacles and target at the current time.
    pub fn level(&self, level: &Level, object_size: f32) -> Result<()> {
        self.rec.log(
            "world/bounds",
            &rerun::Boxes2D::from_centers_and_sizes(
                [[level.width() / 2.0, level.height() / 2.0]],
                [[level.width(), level.height()]],
            )
            .with_colors([rgb(palette::WALL)]),
        )?;
        self.rec.log(
            "world/obstacles",
            &rerun::Boxes2D::from_centers_and_sizes(
                level.obstacles().iter().map(|o| [o.x, o.y]),
                level.obstacles().iter().map(|o| [o.w, o.h]),
            )
            .with_colors([rgb(palette::OBSTACLE)]),
        )?;
        let side = object_size;
        self.rec.log(
            "world/target",
            &rerun::Boxes2D::from_centers_and_sizes(
                [[level.target().x, level.target().y]],
                [[side, side]],
            )
            .with_colors([rgb(palette::TARGET)]),
        )?;
        Ok(())
    }

    /// A whole episode: its level now, then one row per step on `episode_step`.
    pub fn episode(&mut self, trajectory: &Trajectory, object_size: f32) -> Result<()> {
        self.level(&trajectory.level, object_size)?;
        let drone = rgb(palette::DRONE);
        let ray = rgb(palette::RAY);
        let (sensed, wind) = (rgb(palette::RAY_SENSED), rgb(palette::WIND));
        let mut trail: Vec<[f32; 2]> = Vec::with_capacity(trajectory.steps.len());
        for (i, step) in trajectory.steps.iter().enumerate() {
            self.rec.set_time_sequence("episode_step", i as i64);
            let at = [step.x, step.y];
            trail.push(at);
            let (sin, cos) = step.angle_deg.to_radians().sin_cos();
            self.rec.log(
                "world/drone",
                &rerun::Points2D::new([at])
                    .with_radii([object_size / 2.0])
                    .with_colors([drone]),
            )?;
            self.rec.log(
                "world/drone/heading",
                &rerun::Arrows2D::from_vectors([[cos * object_size, -sin * object_size]])
                    .with_origins([at])
                    .with_colors([drone]),
            )?;
            // Each row holds the whole path so far, so scrubbing to any step shows it.
            self.rec.log(
                "world/drone/trail",
                &rerun::LineStrips2D::new([trail.clone()]).with_colors([drone]),
            )?;
            self.rec.log(
                "world/drone/lidar",
                &rerun::LineStrips2D::new(step.lidar_hits.iter().map(|hit| vec![at, *hit]))
                    .with_colors([ray]),
            )?;
            if !step.moving.is_empty() {
                let mut centres: Vec<[f32; 2]> = (trajectory.level.obstacles().iter())
                    .map(|o| [o.x, o.y])
                    .collect();
                for m in &step.moving {
                    if let Some(c) = centres.get_mut(m.index) {
                        *c = [m.x, m.y];
                    }
                }
                self.rec.log(
                    "world/obstacles",
                    &rerun::Boxes2D::from_centers_and_sizes(
                        centres,
                        trajectory.level.obstacles().iter().map(|o| [o.w, o.h]),
                    )
                    .with_colors([rgb(palette::OBSTACLE)]),
                )?;
            }
            if !step.sensed_hits.is_empty() {
                self.rec.log(
                    "world/drone/lidar_sensed",
                    &rerun::LineStrips2D::new(step.sensed_hits.iter().map(|hit| vec![at, *hit]))
                        .with_colors([sensed]),
                )?;
            }
            // m/s drawn a drone's side per m/s, as the app draws the wind.
            for (path, vector, color) in [
                ("world/drone/velocity", step.velocity, drone),
                ("world/drone/wind", step.wind, wind),
            ] {
                if let Some([x, y]) = vector {
                    self.rec.log(
                        path,
                        &rerun::Arrows2D::from_vectors([[x * object_size, y * object_size]])
                            .with_origins([at])
                            .with_colors([color]),
                    )?;
                }
            }
        }
        self.rec.disable_timeline("episode_step");
        self.maybe_flush();
        Ok(())
    }
}

/// A world colour of the palette in 8 bits, as the app's images show it.
fn rgb(c: [f32; 4]) -> rerun::Color {
    let [r, g, b] = palette::to_rgb8(c);
    rerun::Color::from_rgb(r, g, b)
}
