//! What an evaluation writes: `results.json`, `summary.md`, `heatmap.png`, `boxplot.png`
//! and recorded trajectories; the side-by-side comparison of several evaluations; and a
//! training run's learning curve (what its folder says of its training is
//! [`super::training`]).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::error::{Context, LearnError, Result};
use serde::{Deserialize, Serialize};

use super::training::{Training, TrainingEnv};
use super::trajectory::Trajectory;
use super::{CellOutcome, LevelOutcome, Tally, wilson_interval};
use crate::agent::checkpoint::METRICS_FILE;
use crate::agent::metrics::read_metrics;
use crate::agent::{ActionMode, RunConfig};
use crate::fsutil::{read_json, write_json};
use crate::plot::{Heatmap, boxplot, heatmaps};
use quadseek_sim::EnvPreset;
use quadseek_sim::FileError;

pub const RESULTS_FILE: &str = "results.json";
pub const SUMMARY_FILE: &str = "summary.md";
pub const HEATMAP_FILE: &str = "heatmap.png";
pub const BOXPLOT_FILE: &str = "boxplot.png";
pub const TRAJECTORY_DIR: &str = "trajectories";

/// A run's learning curve in its folder: `quadseek train` and the app's training draw it
/// there when they finish, and `quadseek curve` redraws it ([`draw_learning_curve`]).
pub const LEARNING_CURVE_FILE: &str = "learning_curve.png";

/// Draws a run's learning curve from its `metrics.csv` into `out`.
pub fn draw_learning_curve(dir: &Path, run: &RunConfig, out: &Path) -> Result<()> {
    let rows = read_metrics(&dir.join(METRICS_FILE))?;
    let title = format!(
        "{} on env {}, seed {}",
        run.train().algorithm,
        TrainingEnv::of_run(run),
        run.seed()
    );
    crate::plot::learning_curve(&rows, &title, out)
        .with_context(|| format!("cannot draw {}", out.display()))
}

/// One cell of the test grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CellResult {
    pub env: EnvPreset,
    pub width: f32,
    pub height: f32,
    pub obstacles: usize,
    /// The cell's nominal density (0.04, 0.06 or 0.075).
    pub density: f32,
    pub episodes: u32,
    pub successes: u32,
    pub success_factor: f64,
    pub ci95: [f64; 2],
    pub collisions: u32,
    pub timeouts: u32,
    pub collision_rate: f64,
    pub timeout_rate: f64,
    pub mean_steps_to_success: Option<f64>,
}

/// `results.json` of a grid evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridResults {
    pub policy: String,
    pub grid: String,
    pub grid_seed: u64,
    pub levels_per_cell: u32,
    pub episodes_per_level: u32,
    pub mode: ActionMode,
    pub training: Option<Training>,
    /// The conditions flown under (`eval --conditions`), where they were given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub conditions: Option<String>,
    pub cells: Vec<CellResult>,
    pub mean_success_factor: f64,
    /// Wilson interval of all episodes pooled: every cell has the same number, so the
    /// pooled rate is the mean over cells.
    pub mean_ci95: [f64; 2],
}

/// One level file of a suite.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LevelResult {
    pub file: String,
    pub episodes: u32,
    pub successes: u32,
    pub success_factor: f64,
    pub ci95: [f64; 2],
    /// Mean episode length.
    pub steps: f64,
    pub collisions: u32,
    pub timeouts: u32,
    pub mean_steps_to_success: Option<f64>,
}

/// `results.json` of a suite evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SuiteResults {
    pub policy: String,
    pub episodes_per_level: u32,
    pub mode: ActionMode,
    pub training: Option<Training>,
    /// The conditions flown under (`eval --conditions`), where they were given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub conditions: Option<String>,
    pub levels: Vec<LevelResult>,
    pub mean_success_factor: f64,
}

/// The box plot's title over a grid's cells.
const GRID_BOXPLOT_TITLE: &str = "success factor over the nine cells";
/// The box plot's title over a suite's levels.
const SUITE_BOXPLOT_TITLE: &str = "success factor over the levels";

/// Either kind of `results.json`, as `--compare` reads them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Results {
    Grid(GridResults),
    Suite(SuiteResults),
}

impl Results {
    /// The results of a grid evaluation.
    pub fn into_grid(self) -> Option<GridResults> {
        match self {
            Results::Grid(g) => Some(g),
            Results::Suite(_) => None,
        }
    }

    /// The results of a suite evaluation.
    pub fn into_suite(self) -> Option<SuiteResults> {
        match self {
            Results::Suite(s) => Some(s),
            Results::Grid(_) => None,
        }
    }

    /// The success factor of each cell or level, as its box plot shows them.
    fn success_factors(&self) -> Vec<f64> {
        match self {
            Results::Grid(g) => g.success_factors(),
            Results::Suite(s) => s.success_factors(),
        }
    }

    fn boxplot_title(&self) -> &'static str {
        match self {
            Results::Grid(_) => GRID_BOXPLOT_TITLE,
            Results::Suite(_) => SUITE_BOXPLOT_TITLE,
        }
    }
}

/// What the grid results are about, besides the cells.
#[derive(Clone, Debug, PartialEq)]
pub struct GridHeader {
    pub policy: String,
    /// `thesis`, or `thesis/FAMILY` for a held-out family grid.
    pub grid: String,
    pub grid_seed: u64,
    pub levels_per_cell: u32,
    pub episodes_per_level: u32,
    pub mode: ActionMode,
    pub training: Option<Training>,
    pub conditions: Option<String>,
}

impl GridResults {
    pub fn new(header: GridHeader, cells: &[CellOutcome]) -> GridResults {
        let cells: Vec<CellResult> = cells.iter().map(cell_result).collect();
        let (successes, episodes) = cells
            .iter()
            .fold((0, 0), |(s, e), c| (s + c.successes, e + c.episodes));
        let mean = cells.iter().map(|c| c.success_factor).sum::<f64>() / cells.len().max(1) as f64;
        GridResults {
            policy: header.policy,
            grid: header.grid,
            grid_seed: header.grid_seed,
            levels_per_cell: header.levels_per_cell,
            episodes_per_level: header.episodes_per_level,
            mode: header.mode,
            training: header.training,
            conditions: header.conditions,
            cells,
            mean_success_factor: mean,
            mean_ci95: wilson_interval(successes, episodes),
        }
    }

    /// The success factor of each cell.
    pub fn success_factors(&self) -> Vec<f64> {
        self.cells.iter().map(|c| c.success_factor).collect()
    }

    /// Success factors as `[size - 1][density - 1]`.
    pub fn matrix(&self) -> [[f64; 3]; 3] {
        let mut m = [[0.0; 3]; 3];
        for cell in &self.cells {
            let p = cell.env;
            m[usize::from(p.size() - 1)][usize::from(p.density() - 1)] = cell.success_factor;
        }
        m
    }
}

fn cell_result(cell: &CellOutcome) -> CellResult {
    let t = &cell.tally;
    CellResult {
        env: cell.preset,
        width: cell.preset.width(),
        height: cell.preset.height(),
        obstacles: cell.obstacles,
        density: cell.preset.density_fraction(),
        episodes: t.episodes,
        successes: t.successes,
        success_factor: t.success_factor(),
        ci95: t.ci95(),
        collisions: t.collisions,
        timeouts: t.timeouts,
        collision_rate: t.collision_rate(),
        timeout_rate: t.timeout_rate(),
        mean_steps_to_success: t.mean_steps_to_success(),
    }
}

impl SuiteResults {
    pub fn new(
        policy: String,
        episodes_per_level: u32,
        mode: ActionMode,
        training: Option<Training>,
        conditions: Option<String>,
        levels: &[LevelOutcome],
    ) -> SuiteResults {
        let levels: Vec<LevelResult> = levels.iter().map(level_result).collect();
        let mean =
            levels.iter().map(|l| l.success_factor).sum::<f64>() / levels.len().max(1) as f64;
        SuiteResults {
            policy,
            episodes_per_level,
            mode,
            training,
            conditions,
            levels,
            mean_success_factor: mean,
        }
    }

    /// The success factor of each level.
    pub fn success_factors(&self) -> Vec<f64> {
        self.levels.iter().map(|l| l.success_factor).collect()
    }
}

fn level_result(level: &LevelOutcome) -> LevelResult {
    let t: &Tally = &level.tally;
    LevelResult {
        file: level.name.clone(),
        episodes: t.episodes,
        successes: t.successes,
        success_factor: t.success_factor(),
        ci95: t.ci95(),
        steps: t.mean_steps().unwrap_or(0.0),
        collisions: t.collisions,
        timeouts: t.timeouts,
        mean_steps_to_success: t.mean_steps_to_success(),
    }
}

fn mode_name(mode: ActionMode) -> &'static str {
    match mode {
        ActionMode::Greedy => "greedy",
        ActionMode::Sample => "sampled",
    }
}

fn percent(v: f64) -> String {
    format!("{:.1} %", v * 100.0)
}

fn interval(ci: [f64; 2]) -> String {
    format!("[{:.1}, {:.1}]", ci[0] * 100.0, ci[1] * 100.0)
}

fn episodes_label(training: Option<&Training>) -> (String, String) {
    match training {
        Some(t) => (
            format!(
                "{:.1} k ({:.1} M steps)",
                t.episodes as f64 / 1e3,
                t.env_steps as f64 / 1e6
            ),
            t.env.to_string(),
        ),
        None => ("?".into(), "?".into()),
    }
}

/// The thesis's layout, size down and density across, `value` formatting each cell.
fn grid_table(out: &mut String, cells: &[CellResult], value: impl Fn(&CellResult) -> String) {
    out.push_str(
        "| size \\ density | 1 (≈4 %) | 2 (≈6 %) | 3 (≈7.5 %) |\n| --- | ---: | ---: | ---: |\n",
    );
    for row in EnvPreset::GRID.chunks(3) {
        let _ = write!(
            out,
            "| {} ({}×{}) ",
            row[0].size(),
            row[0].width(),
            row[0].height()
        );
        for preset in row {
            let cell = cells.iter().find(|c| c.env == *preset);
            let _ = write!(out, "| {} ", cell.map_or_else(|| "–".into(), &value));
        }
        out.push_str("|\n");
    }
}

/// The line that names the conditions flown under, where there were any.
fn conditions_line(s: &mut String, conditions: Option<&str>) {
    if let Some(name) = conditions {
        let _ = writeln!(s, "Flown under the conditions `{name}`.\n");
    }
}

/// `summary.md` of a grid evaluation: the Table 5.5 row, the grid and the per-cell detail.
pub fn grid_summary(results: &GridResults) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Evaluation of `{}`\n", results.policy);
    let _ = writeln!(
        s,
        "The thesis grid (seed {:#x}): {} feasible levels per cell, {} {} episode(s) per level.\n",
        results.grid_seed,
        results.levels_per_cell,
        results.episodes_per_level,
        mode_name(results.mode)
    );
    conditions_line(&mut s, results.conditions.as_deref());
    s.push_str("| Episodes trained | Env trained | mean(SF) | 95 % interval |\n| --- | --- | ---: | --- |\n");
    let (episodes, env) = episodes_label(results.training.as_ref());
    let _ = writeln!(
        s,
        "| {episodes} | {env} | **{}** | {} |\n",
        percent(results.mean_success_factor),
        interval(results.mean_ci95)
    );
    s.push_str("Success factor per cell:\n\n");
    grid_table(&mut s, &results.cells, |c| {
        format!("{:.0} % {}", c.success_factor * 100.0, interval(c.ci95))
    });
    s.push_str("\n| env | obstacles | episodes | successes | SF | 95 % interval | collisions | timeouts | mean steps to success |\n| --- | ---: | ---: | ---: | ---: | --- | ---: | ---: | ---: |\n");
    for c in &results.cells {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            c.env,
            c.obstacles,
            c.episodes,
            c.successes,
            percent(c.success_factor),
            interval(c.ci95),
            c.collisions,
            c.timeouts,
            c.mean_steps_to_success
                .map_or_else(|| "–".into(), |v| format!("{v:.1}"))
        );
    }
    s
}

/// `summary.md` of a suite evaluation.
pub fn suite_summary(results: &SuiteResults) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Evaluation of `{}` on level files\n", results.policy);
    let _ = writeln!(
        s,
        "{} {} episode(s) per level. Mean success factor **{}**.\n",
        results.episodes_per_level,
        mode_name(results.mode),
        percent(results.mean_success_factor)
    );
    conditions_line(&mut s, results.conditions.as_deref());
    s.push_str("| level | episodes | successes | SF | 95 % interval | mean steps | collisions | timeouts |\n| --- | ---: | ---: | ---: | --- | ---: | ---: | ---: |\n");
    for l in &results.levels {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {:.1} | {} | {} |",
            l.file,
            l.episodes,
            l.successes,
            percent(l.success_factor),
            interval(l.ci95),
            l.steps,
            l.collisions,
            l.timeouts
        );
    }
    s
}

fn write_trajectories(out: &Path, trajectories: &[Trajectory]) -> Result<()> {
    if trajectories.is_empty() {
        return Ok(());
    }
    let dir = out.join(TRAJECTORY_DIR);
    std::fs::create_dir_all(&dir).map_err(FileError::of("create", &dir))?;
    for (i, t) in trajectories.iter().enumerate() {
        let path = dir.join(format!("{i:04}.json"));
        t.save(&path).map_err(FileError::of("write", &path))?;
    }
    Ok(())
}

fn create_dir(out: &Path) -> Result<()> {
    Ok(std::fs::create_dir_all(out).map_err(FileError::of("create", out))?)
}

/// Writes a grid evaluation into `out`.
pub fn write_grid(out: &Path, results: &GridResults, trajectories: &[Trajectory]) -> Result<()> {
    create_dir(out)?;
    write_json(&out.join(RESULTS_FILE), results)?;
    crate::fsutil::write_file(&out.join(SUMMARY_FILE), grid_summary(results).as_bytes())?;
    heatmaps(
        &[Heatmap {
            title: format!(
                "{}: mean {}",
                short_name(&results.policy),
                percent(results.mean_success_factor)
            ),
            values: results.matrix(),
        }],
        &out.join(HEATMAP_FILE),
    )?;
    boxplot(
        &[(short_name(&results.policy), results.success_factors())],
        GRID_BOXPLOT_TITLE,
        &out.join(BOXPLOT_FILE),
    )?;
    write_trajectories(out, trajectories)
}

/// Writes a suite evaluation into `out`.
pub fn write_suite(out: &Path, results: &SuiteResults, trajectories: &[Trajectory]) -> Result<()> {
    create_dir(out)?;
    write_json(&out.join(RESULTS_FILE), results)?;
    crate::fsutil::write_file(&out.join(SUMMARY_FILE), suite_summary(results).as_bytes())?;
    boxplot(
        &[(short_name(&results.policy), results.success_factors())],
        SUITE_BOXPLOT_TITLE,
        &out.join(BOXPLOT_FILE),
    )?;
    write_trajectories(out, trajectories)
}

/// The last component of a path, for figure labels.
pub fn short_name(path: &str) -> String {
    Path::new(path)
        .file_name()
        .map_or_else(|| path.to_string(), |n| n.to_string_lossy().into_owned())
}

/// The `results.json` in folder `dir`, or the file `dir` itself.
pub fn read_results(dir: &Path) -> Result<Results> {
    let path = if dir.is_dir() {
        dir.join(RESULTS_FILE)
    } else {
        dir.to_path_buf()
    };
    read_json(&path)
}

/// Files written by [`compare`].
pub const COMPARE_HEATMAPS: &str = "heatmaps.png";

/// Compares evaluations: heatmaps side by side (the thesis's Tables 5.1–5.4), a box plot
/// per evaluation and `summary.md` with mean success factors and intervals. Grids and
/// suites cannot be mixed.
pub fn compare(inputs: &[PathBuf], out: &Path) -> Result<()> {
    if inputs.len() < 2 {
        return Err(LearnError::Usage(
            "--compare needs at least two evaluation folders".into(),
        ));
    }
    let named: Vec<(String, Results)> = inputs
        .iter()
        .map(|p| Ok((label(p), read_results(p)?)))
        .collect::<Result<_>>()?;
    create_dir(out)?;
    let (mut grids, mut suites) = (Vec::new(), Vec::new());
    for (n, r) in &named {
        match r {
            Results::Grid(g) => grids.push((n, g)),
            Results::Suite(x) => suites.push((n, x)),
        }
    }
    if !grids.is_empty() && !suites.is_empty() {
        return Err(LearnError::Usage(
            "cannot compare grid evaluations with level-suite evaluations".into(),
        ));
    }
    let mut s = String::from("# Comparison\n\n");
    if !grids.is_empty() {
        let maps: Vec<Heatmap> = grids
            .iter()
            .map(|(n, g)| Heatmap {
                title: format!("{n}: mean {}", percent(g.mean_success_factor)),
                values: g.matrix(),
            })
            .collect();
        heatmaps(&maps, &out.join(COMPARE_HEATMAPS))?;
        let _ = write!(s, "![heatmaps]({COMPARE_HEATMAPS})\n\n");
    }
    let groups: Vec<(String, Vec<f64>)> = named
        .iter()
        .map(|(n, r)| (n.clone(), r.success_factors()))
        .collect();
    boxplot(&groups, named[0].1.boxplot_title(), &out.join(BOXPLOT_FILE))?;
    let _ = writeln!(s, "![box plots]({BOXPLOT_FILE})\n");
    if grids.is_empty() {
        suite_comparison(&mut s, &suites);
    } else {
        grid_comparison(&mut s, &grids);
    }
    crate::fsutil::write_file(&out.join(SUMMARY_FILE), s.as_bytes())
}

/// The comparison's table of grid evaluations: training and mean success factor of each.
fn grid_comparison(s: &mut String, grids: &[(&String, &GridResults)]) {
    s.push_str("| evaluation | episodes trained | env trained | mean(SF) | 95 % interval |\n| --- | --- | --- | ---: | --- |\n");
    for (n, g) in grids {
        let (episodes, env) = episodes_label(g.training.as_ref());
        let _ = writeln!(
            s,
            "| {n} | {episodes} | {env} | {} | {} |",
            percent(g.mean_success_factor),
            interval(g.mean_ci95)
        );
    }
}

/// The comparison's table of suite evaluations: each level's success factor per
/// evaluation (the first one's levels), then the means.
fn suite_comparison(s: &mut String, suites: &[(&String, &SuiteResults)]) {
    s.push_str("| level |");
    for (n, _) in suites {
        let _ = write!(s, " {n} |");
    }
    s.push_str("\n| --- |");
    s.push_str(&" ---: |".repeat(suites.len()));
    s.push('\n');
    let files: Vec<&String> = suites[0].1.levels.iter().map(|l| &l.file).collect();
    for file in files {
        let _ = write!(s, "| {file} |");
        for (_, r) in suites {
            let cell = r.levels.iter().find(|l| &l.file == file);
            let _ = write!(
                s,
                " {} |",
                cell.map_or_else(|| "–".into(), |l| percent(l.success_factor))
            );
        }
        s.push('\n');
    }
    s.push_str("| **mean** |");
    for (_, r) in suites {
        let _ = write!(s, " **{}** |", percent(r.mean_success_factor));
    }
    s.push('\n');
}

/// A folder's name as a comparison label (`runs/ppo-s0/eval` gives `ppo-s0/eval`).
fn label(path: &Path) -> String {
    let parts: Vec<String> = path
        .components()
        .rev()
        .take(2)
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    match parts.as_slice() {
        [last, parent] if last == "eval" => format!("{parent}/{last}"),
        [last, ..] => last.clone(),
        [] => path.display().to_string(),
    }
}
