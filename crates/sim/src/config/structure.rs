//! What generated levels are made of besides Algorithm 9's squares: a family and its knobs.
//! `crate::level::structure` builds them.

use serde::{Deserialize, Serialize};

use super::choice::{Choice, named_choice};
use super::{PARAMS, SimConfigDraft};
use crate::error::ConfigError;

/// What a generated level is made of.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Family {
    /// Algorithm 9's squares, and nothing else.
    #[default]
    Squares,
    /// Free-standing wall segments.
    Walls,
    /// The world split by walls across it, each with a door.
    Rooms,
    /// Cups: three walls round a dead end, open on one side, the first across the drone's
    /// way to the target.
    Traps,
    /// A perfect maze (one way between any two cells) of corridors a door wide.
    Maze,
}

impl Choice for Family {
    const ALL: &'static [Self] = &[
        Family::Squares,
        Family::Walls,
        Family::Rooms,
        Family::Traps,
        Family::Maze,
    ];
    const WHAT: &'static str = "level family";

    fn name(self) -> &'static str {
        match self {
            Family::Squares => "squares",
            Family::Walls => "walls",
            Family::Rooms => "rooms",
            Family::Traps => "traps",
            Family::Maze => "maze",
        }
    }
}

named_choice!(Family);

/// The knobs of a structured level; each family reads those it names.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Structure {
    pub family: Family,
    /// Wall segments (`walls`), walls across the world (`rooms`) or cups (`traps`).
    pub walls: u32,
    /// A wall segment's length as a fraction of the world's shorter side (`walls`).
    pub wall_length: f32,
    /// Width of doors, cup mouths and maze corridors, in px.
    pub door: f32,
    /// How far a cup's arms reach from its back wall, in px (`traps`).
    pub cup_depth: f32,
}

impl Default for Structure {
    fn default() -> Self {
        Structure {
            family: Family::Squares,
            walls: 3,
            wall_length: 0.5,
            door: 72.0,
            cup_depth: 120.0,
        }
    }
}

impl Structure {
    /// The structure a cell of the thesis grid gets in a held-out family grid: the
    /// cell's density (1–3) sets the walls (2, 3, 4) and narrows the doors (96, 80, 64 px).
    pub fn for_cell(family: Family, density: u8) -> Structure {
        let d = f32::from(density.clamp(1, 3));
        Structure {
            family,
            walls: u32::from(density.clamp(1, 3)) + 1,
            door: 112.0 - 16.0 * d,
            ..Structure::default()
        }
    }

    /// Rejects knobs no level can be built from, by the bounds of their parameters
    /// ([`super::PARAMS`]); the error names the knob.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let mut draft = SimConfigDraft::default();
        draft.generator.structure = *self;
        PARAMS
            .iter()
            .filter(|p| STRUCTURE_KEYS.contains(&p.key))
            .try_for_each(|p| p.check(&draft))
    }
}

/// The parameters of a [`Structure`], by key.
pub const STRUCTURE_KEYS: [&str; 5] = ["family", "walls", "wall_length", "door", "cup_depth"];

/// The most walls, partitions or cups a structure asks for (README, "Limits").
pub const MAX_WALLS: u32 = 1000;
