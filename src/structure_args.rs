//! The flags of a structured level: its family and knobs (`sim::level::Structure`).

use clap::Args;

use quadseek_sim::level::{Family, Structure};

#[derive(Args, Debug, Clone)]
pub struct StructureArgs {
    /// What the level is made of: `squares` (Algorithm 9), `walls`, `rooms` (walls across
    /// the world with doors), `traps` (cups, open on one side, the first across the drone's
    /// way) or `maze`.
    #[arg(long, default_value = "squares")]
    pub family: Family,
    /// Wall segments (walls), walls across (rooms) or cups (traps).
    #[arg(long, default_value_t = Structure::default().walls)]
    pub walls: u32,
    /// A wall segment's length ÷ the world's shorter side (walls).
    #[arg(long, default_value_t = Structure::default().wall_length)]
    pub wall_length: f32,
    /// Width of doors, cup mouths and maze corridors, px.
    #[arg(long, default_value_t = Structure::default().door)]
    pub door: f32,
    /// How deep a cup is, px (traps).
    #[arg(long, default_value_t = Structure::default().cup_depth)]
    pub cup_depth: f32,
}

impl StructureArgs {
    pub fn structure(&self) -> Structure {
        Structure {
            family: self.family,
            walls: self.walls,
            wall_length: self.wall_length,
            door: self.door,
            cup_depth: self.cup_depth,
        }
    }
}
