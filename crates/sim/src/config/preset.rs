//! The thesis's 3×3 test grid: three world sizes by three obstacle densities.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::generator::LevelSize;

/// A cell of the thesis's 3×3 test grid, named `"size.density"` (e.g. `"2.3"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct EnvPreset {
    /// 1 = 250×200, 2 = 400×320, 3 = 800×640.
    size: u8,
    /// 1 ≈ 4 %, 2 ≈ 6 %, 3 ≈ 7.5 % of the area covered by obstacles.
    density: u8,
}

impl EnvPreset {
    pub const ENV_1_1: EnvPreset = EnvPreset::cell(1, 1);
    pub const ENV_1_2: EnvPreset = EnvPreset::cell(1, 2);
    pub const ENV_1_3: EnvPreset = EnvPreset::cell(1, 3);
    pub const ENV_2_1: EnvPreset = EnvPreset::cell(2, 1);
    /// The cell the thesis trains and tunes on, and every default's.
    pub const ENV_2_2: EnvPreset = EnvPreset::cell(2, 2);
    pub const ENV_2_3: EnvPreset = EnvPreset::cell(2, 3);
    pub const ENV_3_1: EnvPreset = EnvPreset::cell(3, 1);
    pub const ENV_3_2: EnvPreset = EnvPreset::cell(3, 2);
    pub const ENV_3_3: EnvPreset = EnvPreset::cell(3, 3);

    /// All nine cells, size-major (the thesis's row order).
    pub const GRID: [EnvPreset; 9] = [
        EnvPreset::ENV_1_1,
        EnvPreset::ENV_1_2,
        EnvPreset::ENV_1_3,
        EnvPreset::ENV_2_1,
        EnvPreset::ENV_2_2,
        EnvPreset::ENV_2_3,
        EnvPreset::ENV_3_1,
        EnvPreset::ENV_3_2,
        EnvPreset::ENV_3_3,
    ];

    const fn cell(size: u8, density: u8) -> EnvPreset {
        EnvPreset { size, density }
    }

    /// The cell of size `size` and density `density` (each 1 to 3).
    pub fn new(size: u8, density: u8) -> Option<EnvPreset> {
        ((1..=3).contains(&size) && (1..=3).contains(&density))
            .then_some(EnvPreset { size, density })
    }

    /// 1 = 250×200, 2 = 400×320, 3 = 800×640.
    pub fn size(self) -> u8 {
        self.size
    }

    /// 1 ≈ 4 %, 2 ≈ 6 %, 3 ≈ 7.5 % of the area covered by obstacles.
    pub fn density(self) -> u8 {
        self.density
    }

    /// [`EnvPreset::GRID`]'s cells in order.
    pub fn grid() -> impl Iterator<Item = EnvPreset> {
        EnvPreset::GRID.into_iter()
    }

    pub fn width(self) -> f32 {
        [250.0, 400.0, 800.0][usize::from(self.size - 1)]
    }

    pub fn height(self) -> f32 {
        [200.0, 320.0, 640.0][usize::from(self.size - 1)]
    }

    /// Fraction of the world's area covered by obstacles.
    pub fn density_fraction(self) -> f32 {
        [0.04, 0.06, 0.075][usize::from(self.density - 1)]
    }

    /// What the generator draws in this cell for objects of side `object_size`.
    pub fn level_size(self, object_size: f32) -> LevelSize {
        LevelSize::at_density(
            self.width(),
            self.height(),
            self.density_fraction(),
            object_size,
        )
    }
}

impl fmt::Display for EnvPreset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.size, self.density)
    }
}

impl FromStr for EnvPreset {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let bad =
            || format!("env: expected a grid cell like `2.3` (size 1-3, density 1-3), got `{s}`");
        let (size, density) = s.split_once('.').ok_or_else(bad)?;
        let size: u8 = size.parse().map_err(|_| bad())?;
        let density: u8 = density.parse().map_err(|_| bad())?;
        EnvPreset::new(size, density).ok_or_else(bad)
    }
}

impl TryFrom<String> for EnvPreset {
    type Error = String;
    fn try_from(s: String) -> Result<Self, Self::Error> {
        s.parse()
    }
}

impl From<EnvPreset> for String {
    fn from(p: EnvPreset) -> String {
        p.to_string()
    }
}
