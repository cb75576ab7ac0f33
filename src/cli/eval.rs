//! `quadseek eval`: a policy on the thesis grid or on level files, or a comparison of
//! earlier evaluations.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};

use quadseek::agent::{ActionMode, MlpPolicy, RunConfig, load_policy};
use quadseek::telemetry::Telemetry;

use super::rerun_args::RerunArgs;
use quadseek::eval::report::{self, GridHeader, GridResults, SuiteResults, Training};
use quadseek::eval::{
    EvalOptions, THESIS_GRID_SEED, THESIS_LEVELS_PER_CELL, evaluate_grid, evaluate_suite,
    levels::load_suite, thesis_grid,
};

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum GridName {
    /// The thesis's 3 sizes × 3 densities (section 5.1).
    Thesis,
}

#[derive(Args, Debug)]
pub struct EvalArgs {
    /// A training run directory (its config.json and policy.safetensors).
    #[arg(long, value_name = "DIR", required_unless_present = "compare")]
    pub policy: Option<PathBuf>,
    /// The test grid to fly (the default when no --levels is given).
    #[arg(long, value_enum, conflicts_with = "levels")]
    pub grid: Option<GridName>,
    /// A level JSON file, or a folder of them.
    #[arg(long, value_name = "PATH")]
    pub levels: Option<PathBuf>,
    /// Feasible levels per grid cell.
    #[arg(long, default_value_t = THESIS_LEVELS_PER_CELL)]
    pub levels_per_cell: u32,
    /// Episodes per level, each from the level's start.
    #[arg(long, default_value_t = 1)]
    pub episodes: u32,
    /// greedy (the thesis's eq. 4.5) or sample.
    #[arg(long, default_value = "greedy")]
    pub mode: ActionMode,
    /// Seed of sampled actions.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Seed of the grid's levels (the fixed thesis grid by default).
    #[arg(long, default_value_t = THESIS_GRID_SEED)]
    pub grid_seed: u64,
    /// Worker threads (default: one per core). Results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Record the first N episodes as trajectories in OUT/trajectories/.
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub save_trajectories: usize,
    /// Output folder (for --compare: default `compare`).
    #[arg(long, value_name = "OUT")]
    pub out: Option<PathBuf>,
    /// Compare earlier evaluation folders instead.
    #[arg(long, num_args = 2.., value_name = "OUT", conflicts_with_all = ["policy", "levels", "grid"])]
    pub compare: Option<Vec<PathBuf>>,
    #[command(flatten)]
    pub rerun: RerunArgs,
}

pub fn run(args: EvalArgs) -> Result<()> {
    if let Some(inputs) = &args.compare {
        let out = args.out.clone().unwrap_or_else(|| PathBuf::from("compare"));
        report::compare(inputs, &out)?;
        println!("wrote {}", out.join(report::SUMMARY_FILE).display());
        return Ok(());
    }
    let dir = args
        .policy
        .clone()
        .expect("clap requires --policy without --compare");
    let Some(out) = args.out.clone() else {
        bail!("--out is required: the folder for results.json, summary.md and the figures");
    };
    if args.episodes == 0 || args.levels_per_cell == 0 {
        bail!("--episodes and --levels-per-cell must be at least 1");
    }
    let mut telemetry = args.rerun.open(&format!("eval {}", dir.display()))?;
    let (run, policy) = load_policy(&dir, None, args.seed)?;
    if let Some(t) = &telemetry {
        t.config(&serde_json::to_string_pretty(&run)?)?;
    }
    let options = EvalOptions {
        mode: args.mode,
        episodes_per_level: args.episodes,
        seed: args.seed,
        threads: args.threads,
        save_trajectories: args.save_trajectories,
        gamma: run.train.gamma,
    };
    let training = Training::of_run(&dir, &run);
    let name = dir.display().to_string();
    match &args.levels {
        Some(path) => {
            let results = suite(&run, &policy, path, &options, name, training)?;
            report::write_suite(&out, &results.0, &results.1)?;
            if let Some(t) = &mut telemetry {
                for l in &results.0.levels {
                    t.scalar(&format!("eval/{}/success_factor", l.file), l.success_factor)?;
                }
                t.scalar("eval/mean_success_factor", results.0.mean_success_factor)?;
                log_figures(t, &out, &results.1, run.sim.object_size)?;
            }
            for l in &results.0.levels {
                println!(
                    "{}: {}/{} ({:.0} steps)",
                    l.file, l.successes, l.episodes, l.steps
                );
            }
            println!("mean_success_factor: {:.3}", results.0.mean_success_factor);
        }
        None => {
            let grid = thesis_grid(args.levels_per_cell, run.sim.object_size, args.grid_seed)?;
            let cells = evaluate_grid(&run.sim, &grid, &options, |s| policy.with_seed(s))?;
            let header = GridHeader {
                policy: name,
                grid_seed: args.grid_seed,
                levels_per_cell: args.levels_per_cell,
                episodes_per_level: args.episodes,
                mode: args.mode,
                training,
            };
            let results = GridResults::new(header, &cells);
            let trajectories: Vec<_> = cells.into_iter().flat_map(|c| c.trajectories).collect();
            report::write_grid(&out, &results, &trajectories)?;
            if let Some(t) = &mut telemetry {
                for c in &results.cells {
                    t.scalar(
                        &format!("eval/env_{}/success_factor", c.env),
                        c.success_factor,
                    )?;
                }
                t.scalar("eval/mean_success_factor", results.mean_success_factor)?;
                log_figures(t, &out, &trajectories, run.sim.object_size)?;
            }
            for c in &results.cells {
                println!(
                    "env {}: {:.3} [{:.2}, {:.2}]",
                    c.env, c.success_factor, c.ci95[0], c.ci95[1]
                );
            }
            println!("mean_success_factor: {:.3}", results.mean_success_factor);
        }
    }
    println!("wrote {}", out.join(report::RESULTS_FILE).display());
    Ok(())
}

/// The report's figures as images and each kept trajectory as an episode, the k-th at
/// `eval_episode` = k.
fn log_figures(
    t: &mut Telemetry,
    out: &Path,
    trajectories: &[quadseek::eval::Trajectory],
    object_size: f32,
) -> Result<()> {
    for (name, file) in [
        ("heatmap", report::HEATMAP_FILE),
        ("boxplot", report::BOXPLOT_FILE),
    ] {
        let png = out.join(file);
        if png.exists() {
            t.image(name, &png)?;
        }
    }
    for (k, trajectory) in trajectories.iter().enumerate() {
        t.set_time("eval_episode", k as u64);
        t.episode(trajectory, object_size)?;
    }
    t.finish()
}

fn suite(
    run: &RunConfig,
    policy: &MlpPolicy,
    path: &Path,
    options: &EvalOptions,
    name: String,
    training: Option<Training>,
) -> Result<(SuiteResults, Vec<quadseek::eval::Trajectory>)> {
    let levels = load_suite(path, run.sim.object_size)
        .with_context(|| format!("cannot load the levels at {}", path.display()))?;
    let outcomes = evaluate_suite(&run.sim, &levels, options, |s| policy.with_seed(s))?;
    let results = SuiteResults::new(
        name,
        options.episodes_per_level,
        options.mode,
        training,
        &outcomes,
    );
    let trajectories = outcomes.into_iter().flat_map(|l| l.trajectories).collect();
    Ok((results, trajectories))
}
