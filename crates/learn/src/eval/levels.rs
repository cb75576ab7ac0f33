//! The levels an evaluation flies: the thesis's seeded 3×3 grid, or level files.

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::EvalError;

/// The most levels per grid cell an evaluation draws (README, "Limits").
pub const MAX_LEVELS_PER_CELL: u32 = 100_000;
use quadseek_sim::level::{Family, Feasibility, Structure, feasible_with, generate_structured};
use quadseek_sim::{
    ConfigError, EnvPreset, GeneratorConfig, Level, SimConfig, SimConfigDraft, derive_seed,
};

/// The seed of the thesis grid. Fixed, so that every policy meets the same 450 levels.
pub const THESIS_GRID_SEED: u64 = 0x005E_ED0F_7E57;

/// Levels per cell in the thesis (section 5.1).
pub const THESIS_LEVELS_PER_CELL: u32 = 50;

/// Draws per feasible level before a cell is given up as (almost) never solvable.
const DRAWS_PER_LEVEL: u32 = 100;

/// One level to fly, and the name it is reported under.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedLevel {
    pub name: String,
    pub level: Level,
}

/// A grid cell and its levels.
#[derive(Clone, Debug, PartialEq)]
pub struct GridCell {
    pub preset: EnvPreset,
    pub obstacles: usize,
    pub levels: Vec<Level>,
}

/// The level config of a grid cell: its size and obstacle count, the thesis's random spawn.
pub fn cell_config(preset: EnvPreset, object_size: f32) -> Result<SimConfig, ConfigError> {
    let mut draft = SimConfigDraft::default();
    draft.generator.object_size = object_size;
    draft.with_preset(preset).build()
}

/// The nine cells of the test grid, `per_cell` feasible levels each (the A* check),
/// drawn from `seed`. Cell `c`'s `k`-th draw uses stream `c·2³² + k`, so the grid depends
/// only on the seed and the object size, never on the thread count.
pub fn thesis_grid(per_cell: u32, object_size: f32, seed: u64) -> Result<Vec<GridCell>, EvalError> {
    family_grid(Family::Squares, per_cell, object_size, seed)
}

/// The grid's nine sizes and densities built as `family` ([`Structure::for_cell`]: walls
/// instead of the cell's squares, denser cells with more walls and narrower doors), a
/// held-out set no curriculum trains on; [`Family::Squares`] is the thesis grid.
pub fn family_grid(
    family: Family,
    per_cell: u32,
    object_size: f32,
    seed: u64,
) -> Result<Vec<GridCell>, EvalError> {
    if !(1..=MAX_LEVELS_PER_CELL).contains(&per_cell) {
        return Err(EvalError::Grid(format!(
            "levels per cell must be between 1 and {MAX_LEVELS_PER_CELL}, got {per_cell}"
        )));
    }
    let presets: Vec<EnvPreset> = EnvPreset::grid().collect();
    // The A* checks dominate; every core takes a cell.
    super::runner::thread_pool(0)?.install(|| {
        presets
            .par_iter()
            .enumerate()
            .map(|(c, &preset)| {
                let mut config = cell_config(preset, object_size)?;
                let structure = Structure::for_cell(family, preset.density());
                if family != Family::Squares {
                    config = config.edited(|d| d.generator.obstacles = 0)?;
                }
                let levels = draw_feasible(&config, &structure, per_cell, |draw| {
                    derive_seed(seed, ((c as u64) << 32) | draw)
                })
                .map_err(|e| EvalError::Grid(format!("env {preset}: {e}")))?;
                Ok(GridCell {
                    preset,
                    obstacles: config.generator().obstacles,
                    levels,
                })
            })
            .collect()
    })
}

/// `count` fresh feasible levels of `config` from `seed` (training's final report).
pub fn fresh_levels(config: &SimConfig, count: u32, seed: u64) -> Result<Vec<Level>, EvalError> {
    draw_feasible(config, &Structure::default(), count, |draw| {
        derive_seed(seed, draw)
    })
    .map_err(EvalError::Grid)
}

/// Generates levels of `structure` from the seeds `seed_of(0)`, `seed_of(1)`, … until
/// `count` pass the A* check.
fn draw_feasible(
    config: &SimConfig,
    structure: &Structure,
    count: u32,
    seed_of: impl Fn(u64) -> u64,
) -> Result<Vec<Level>, String> {
    let feasibility = Feasibility::for_object_size(config.object_size());
    let mut levels = Vec::with_capacity(count as usize);
    let mut draw = 0u64;
    while levels.len() < count as usize {
        if draw >= u64::from(count) * u64::from(DRAWS_PER_LEVEL) {
            return Err(format!(
                "only {} feasible levels in {draw} draws",
                levels.len()
            ));
        }
        let generator = GeneratorConfig {
            structure: *structure,
            ..*config.generator()
        };
        let level = generate_structured(&generator, seed_of(draw)).map_err(|e| e.to_string())?;
        draw += 1;
        if feasible_with(&level, &feasibility) {
            levels.push(level);
        }
    }
    Ok(levels)
}

/// The level files at `path`: the file itself, or every `*.json` in the folder, by name.
pub fn load_suite(path: &Path, object_size: f32) -> Result<Vec<NamedLevel>, EvalError> {
    let metadata = std::fs::metadata(path).map_err(|e| EvalError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let files: Vec<PathBuf> = if metadata.is_dir() {
        let entries = std::fs::read_dir(path).map_err(|e| EvalError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let mut files: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "json") && p.is_file())
            .collect();
        files.sort();
        if files.is_empty() {
            return Err(EvalError::Io {
                path: path.to_path_buf(),
                message: "holds no .json level files".into(),
            });
        }
        files
    } else {
        vec![path.to_path_buf()]
    };
    files
        .into_iter()
        .map(|file| {
            let level = Level::load(&file, object_size).map_err(|e| EvalError::Level {
                path: file.clone(),
                message: e.to_string(),
            })?;
            let name = file.file_name().map_or_else(
                || file.display().to_string(),
                |n| n.to_string_lossy().into(),
            );
            Ok(NamedLevel { name, level })
        })
        .collect()
}
