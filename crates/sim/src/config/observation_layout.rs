//! What each observation float means, written down once: the layout a checkpoint stores so
//! that a policy is never fed observations of another, and its short stable name.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::LidarMode;

/// What each observation float means. Checkpoints store it so that a policy is never fed
/// observations of another layout; it is written as a short stable name
/// (`swept9x40:speed/5:target/400:spread32/14`), the one run folders have always held.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum ObservationLayout {
    Lidar {
        lidar_mode: LidarMode,
        rays: usize,
        lidar_range: f32,
        max_speed: f32,
        target_range: f32,
        /// Whether the unit direction to the target follows the target readings.
        bearing: bool,
        /// The spread reading's window and scale, where the state has one.
        spread: Option<(usize, f32)>,
        /// The map rays' count and range, where the state reads the fused map's rays.
        map: Option<(usize, f32)>,
        /// The map patch's side (cells) and cell (px), where it reads a patch of it.
        patch: Option<(usize, f32)>,
        /// The planner's lookahead, where the state reads its waypoint.
        waypoint: Option<f32>,
        /// The motion readings' scales (m/s, rad/s), for a dynamic drone.
        motion: Option<(f32, f32)>,
    },
    Position {
        max_speed: f32,
        motion: Option<(f32, f32)>,
    },
}

impl ObservationLayout {
    fn motion(&self) -> Option<(f32, f32)> {
        match *self {
            ObservationLayout::Lidar { motion, .. }
            | ObservationLayout::Position { motion, .. } => motion,
        }
    }
}

impl fmt::Display for ObservationLayout {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.fmt_sensed(f)?;
        match self.motion() {
            Some((speed, yaw_rate)) => write!(f, ":motion/{speed}/{yaw_rate}"),
            None => Ok(()),
        }
    }
}

impl ObservationLayout {
    /// The layout without its motion readings: the name that kinematic runs have always
    /// held.
    fn fmt_sensed(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ObservationLayout::Lidar {
                lidar_mode,
                rays,
                lidar_range,
                max_speed,
                target_range,
                bearing,
                spread,
                map,
                patch,
                waypoint,
                motion: _,
            } => {
                let kind = match lidar_mode {
                    LidarMode::Ray => "lidar",
                    LidarMode::Swept => "swept",
                };
                write!(
                    f,
                    "{kind}{rays}x{lidar_range}:speed/{max_speed}:target/{target_range}"
                )?;
                if bearing {
                    f.write_str(":bearing")?;
                }
                if let Some((window, scale)) = spread {
                    write!(f, ":spread{window}/{scale}")?;
                }
                if let Some((rays, range)) = map {
                    write!(f, ":map{rays}x{range}")?;
                }
                if let Some((side, cell)) = patch {
                    write!(f, ":patch{side}x{cell}")?;
                }
                if let Some(lookahead) = waypoint {
                    write!(f, ":waypoint{lookahead}")?;
                }
                Ok(())
            }
            ObservationLayout::Position { max_speed, .. } => {
                write!(f, "position:speed/{max_speed}")
            }
        }
    }
}

impl FromStr for ObservationLayout {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad = || format!("observation layout: `{s}` is not one this quadseek writes");
        let number = |text: &str| text.parse::<f32>().map_err(|_| bad());
        let (sensed, motion) = match s.split_once(":motion/") {
            Some((sensed, scales)) => {
                let (speed, yaw_rate) = scales.split_once('/').ok_or_else(bad)?;
                (sensed, Some((number(speed)?, number(yaw_rate)?)))
            }
            None => (s, None),
        };
        let mut parts = sensed.split(':');
        let head = parts.next().ok_or_else(bad)?;
        let speed = parts.next().and_then(|p| p.strip_prefix("speed/"));
        let max_speed = number(speed.ok_or_else(bad)?)?;
        if head == "position" {
            return match parts.next() {
                None => Ok(ObservationLayout::Position { max_speed, motion }),
                Some(_) => Err(bad()),
            };
        }
        let (lidar_mode, lidar) = if let Some(rest) = head.strip_prefix("swept") {
            (LidarMode::Swept, rest)
        } else if let Some(rest) = head.strip_prefix("lidar") {
            (LidarMode::Ray, rest)
        } else {
            return Err(bad());
        };
        let (rays, lidar_range) = lidar.split_once('x').ok_or_else(bad)?;
        let target = parts.next().and_then(|p| p.strip_prefix("target/"));
        // The optional parts, each at most once and in the order they are written.
        let (mut bearing, mut spread, mut map, mut patch, mut waypoint) =
            (false, None, None, None, None);
        let pair = |text: &str| -> Result<(usize, f32), String> {
            let (count, size) = text.split_once('x').ok_or_else(bad)?;
            Ok((count.parse().map_err(|_| bad())?, number(size)?))
        };
        for part in parts {
            let later_written = |order: usize| {
                let seen = [
                    bearing,
                    spread.is_some(),
                    map.is_some(),
                    patch.is_some(),
                    waypoint.is_some(),
                ];
                seen[order..].iter().any(|&seen| seen)
            };
            if part == "bearing" && !later_written(0) {
                bearing = true;
            } else if let Some(rest) = part.strip_prefix("spread")
                && !later_written(1)
            {
                let (window, scale) = rest.split_once('/').ok_or_else(bad)?;
                spread = Some((window.parse().map_err(|_| bad())?, number(scale)?));
            } else if let Some(rest) = part.strip_prefix("map")
                && !later_written(2)
            {
                map = Some(pair(rest)?);
            } else if let Some(rest) = part.strip_prefix("patch")
                && !later_written(3)
                && map.is_none()
            {
                patch = Some(pair(rest)?);
            } else if let Some(rest) = part.strip_prefix("waypoint")
                && !later_written(4)
            {
                waypoint = Some(number(rest)?);
            } else {
                return Err(bad());
            }
        }
        Ok(ObservationLayout::Lidar {
            lidar_mode,
            rays: rays.parse().map_err(|_| bad())?,
            lidar_range: number(lidar_range)?,
            max_speed,
            target_range: number(target.ok_or_else(bad)?)?,
            bearing,
            spread,
            map,
            patch,
            waypoint,
            motion,
        })
    }
}

impl TryFrom<String> for ObservationLayout {
    type Error = String;
    fn try_from(s: String) -> Result<Self, Self::Error> {
        s.parse()
    }
}

impl From<ObservationLayout> for String {
    fn from(layout: ObservationLayout) -> String {
        layout.to_string()
    }
}
