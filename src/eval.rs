//! `quadseek eval`: a policy on the thesis grid or on level files, or a comparison of
//! earlier evaluations.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};

use quadseek_learn::agent::ActionMode;
use quadseek_learn::agent::checkpoint::read_config;
use quadseek_learn::eval::report::{self, Results};
use quadseek_learn::eval::training::Training;
use quadseek_learn::eval::{
    EvalLevels, EvalOptionsDraft, PolicySource, RunEval, THESIS_GRID_SEED, THESIS_LEVELS_PER_CELL,
    evaluate_run,
    levels::{family_grid, load_suite},
    oracle_run,
};
use quadseek_learn::run_dir::Sharing;
use quadseek_learn::worst_case::{
    CVAR_FILE, MAX_CVAR_LEVELS, evaluate_cvar, sample_levels, sampled_conditions,
};
use quadseek_sim::config::{Base, Conditions};
use quadseek_sim::level::Family;
use quadseek_telemetry::Telemetry;

use super::rerun_args::RerunArgs;
use super::sim_args::{FlightParams, ParamFlags};

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum GridName {
    /// The thesis's 3 sizes × 3 densities (section 5.1).
    Thesis,
}

#[derive(Args, Debug)]
pub struct EvalArgs {
    /// A training run directory (its config.json and policy.safetensors), `oracle`: the
    /// privileged planner that sees the whole level, the ceiling of every learned policy,
    /// or `planner`: the classical planner on the map fused from the drone's own lidar,
    /// the baseline a roboticist would pick (a run folder named `oracle` or `planner` is
    /// `./oracle`, `./planner`).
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
    /// What the grid's levels are made of: the thesis's squares, or a held-out family of
    /// structured levels (walls, rooms, traps, maze) at the grid's nine sizes.
    #[arg(long, default_value = "squares", conflicts_with = "levels")]
    pub family: Family,
    /// Seed of the grid's levels (the fixed thesis grid by default).
    #[arg(long, default_value_t = THESIS_GRID_SEED)]
    pub grid_seed: u64,
    /// Worker threads (default: one per core). Results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Record the first N episodes as trajectories in OUT/trajectories/.
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub save_trajectories: usize,
    /// Output folder (for --compare: default `compare`): missing or empty, unless --force.
    #[arg(long, value_name = "OUT")]
    pub out: Option<PathBuf>,
    /// Replace what --out holds: the old contents are moved aside, and deleted once this
    /// evaluation is written.
    #[arg(long)]
    pub force: bool,
    /// Compare earlier evaluation folders instead.
    #[arg(long, num_args = 2.., value_name = "OUT", conflicts_with_all = ["policy", "levels", "grid"])]
    pub compare: Option<Vec<PathBuf>>,
    /// Fly under these conditions, laid over the policy's own simulation config: a name
    /// (calm, breeze, gale, gusty, noisy, latent, moving) or a JSON/TOML file of parameter
    /// values (`{"wind_mean_x": 1.0}`); the report names them.
    #[arg(long, value_name = "NAME|FILE")]
    pub conditions: Option<String>,
    /// The held-out conditions grid: the grid flown under each named condition in turn,
    /// each into OUT/NAME, then compared in OUT (a table of the means, heatmaps, box plots).
    /// Wind and kicks need a quadrotor: give a kinematic pilot `--dynamics quadrotor`.
    #[arg(long, conflicts_with_all = ["conditions", "levels", "compare"])]
    pub conditions_grid: bool,
    /// Worst-case evaluation, the SFL paper's protocol: N levels sampled from the whole
    /// space (every family, solvable layouts, each with conditions drawn within the span of
    /// the named ones, the action latency drawn every episode) from --grid-seed; the worst 10 %
    /// and 1 % picked on --seed's episodes and scored on another seed. CVaR 10 % and 1 %
    /// with intervals beside the mean go to OUT/cvar.json and OUT/cvar.md, the two passes
    /// to OUT/pick and OUT/score.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=MAX_CVAR_LEVELS as i64), conflicts_with_all = ["conditions", "conditions_grid", "levels", "grid", "compare"])]
    pub cvar: Option<u32>,
    /// Simulation parameters laid over the policy's own config (the oracle's is the
    /// default), before `--conditions`: `--dynamics quadrotor --actions continuous` flies
    /// the oracle as a quadrotor. A trained policy must still fit them.
    #[command(flatten)]
    pub params: ParamFlags<FlightParams>,
    #[command(flatten)]
    pub rerun: RerunArgs,
}

pub fn run(args: EvalArgs) -> Result<()> {
    if let Some(inputs) = &args.compare {
        let out = args.out.clone().unwrap_or_else(|| PathBuf::from("compare"));
        let mut claim = super::claim_out(&out, args.force, Sharing::Exclusive, None)?;
        report::compare(inputs, &out)?;
        claim.commit()?;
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
    let options = EvalOptionsDraft {
        mode: args.mode,
        episodes_per_level: args.episodes,
        seed: args.seed,
        threads: args.threads,
        save_trajectories: args.save_trajectories,
        ..EvalOptionsDraft::default()
    }
    .build()?;
    let policy = PolicySource::named(&dir);
    let conditions = args
        .conditions
        .as_deref()
        .map(Conditions::parse)
        .transpose()?;
    // The levels are drawn for the policy's own object size.
    let object_size = match policy {
        PolicySource::Run(dir) => read_config(dir)?.sim().object_size(),
        PolicySource::Oracle | PolicySource::Planner => oracle_run()?.sim().object_size(),
    };
    let grid;
    let suite;
    let levels = match &args.levels {
        Some(path) => {
            suite = load_suite(path, object_size)
                .with_context(|| format!("cannot load the levels at {}", path.display()))?;
            EvalLevels::Suite(&suite)
        }
        None => {
            grid = family_grid(
                args.family,
                args.levels_per_cell,
                object_size,
                args.grid_seed,
            )?;
            EvalLevels::Grid {
                cells: &grid,
                grid_seed: args.grid_seed,
                levels_per_cell: args.levels_per_cell,
                family: args.family,
            }
        }
    };
    let eval = RunEval {
        policy,
        name: dir.display().to_string(),
        levels,
        options,
        out: &out,
        params: Some(args.params.overrides()),
        conditions: conditions.as_ref(),
    };
    let mut claim = super::claim_out(&out, args.force, Sharing::Exclusive, None)?;
    if let Some(count) = args.cvar {
        worst_case(&eval, &dir, count as usize, args.grid_seed)?;
        claim.commit()?;
        return Ok(());
    }
    if args.conditions_grid {
        conditions_grid(&eval, &dir)?;
        claim.commit()?;
        return Ok(());
    }
    let mut telemetry = args.rerun.open(&format!("eval {}", dir.display()))?;
    let evaluated = evaluate_run(&eval, |run| Training::of_run(&dir, run))?;
    let (scalars, mean) = success_factors(&evaluated.results);
    if let Some(t) = &mut telemetry {
        t.config(&serde_json::to_string_pretty(&evaluated.run)?)?;
        for (path, value) in &scalars {
            t.scalar(path, *value)?;
        }
        t.scalar("eval/mean_success_factor", mean)?;
        let object_size = evaluated.run.sim().object_size();
        log_figures(t, &out, &evaluated.trajectories, object_size)?;
    }
    match &evaluated.results {
        Results::Suite(results) => {
            for l in &results.levels {
                println!(
                    "{}: {}/{} ({:.0} steps)",
                    l.file, l.successes, l.episodes, l.steps
                );
            }
        }
        Results::Grid(results) => {
            for c in &results.cells {
                println!(
                    "env {}: {:.3} [{:.2}, {:.2}]",
                    c.env, c.success_factor, c.ci95[0], c.ci95[1]
                );
            }
        }
    }
    println!("mean_success_factor: {mean:.3}");
    println!("wrote {}", out.join(report::RESULTS_FILE).display());
    claim.commit()?;
    Ok(())
}

/// Flies `eval`'s grid under every named condition, each into its folder of `eval.out`,
/// and compares them there.
fn conditions_grid(eval: &RunEval<'_>, dir: &Path) -> Result<()> {
    let mut folders = Vec::new();
    for name in Conditions::names() {
        let conditions = Conditions::named(name)?;
        let folder = eval.out.join(name);
        let under = RunEval {
            out: &folder,
            conditions: Some(&conditions),
            ..eval.clone()
        };
        let evaluated = evaluate_run(&under, |run| Training::of_run(dir, run))
            .with_context(|| format!("the conditions grid, under `{name}`"))?;
        let (_, mean) = success_factors(&evaluated.results);
        println!("{name}: {mean:.3}");
        folders.push(folder);
    }
    report::compare(&folders, eval.out)?;
    println!("wrote {}", eval.out.join(report::SUMMARY_FILE).display());
    Ok(())
}

/// `eval --cvar`: the SFL protocol on `count` levels sampled from `level_seed` for the
/// drone `eval`'s policy flies.
fn worst_case(eval: &RunEval<'_>, dir: &Path, count: usize, level_seed: u64) -> Result<()> {
    let own = match eval.policy {
        PolicySource::Run(dir) => read_config(dir)?.sim().clone(),
        PolicySource::Oracle | PolicySource::Planner => oracle_run()?.sim().clone(),
    };
    let flown = match eval.params {
        Some(params) => params.over(Base::Config(own.draft()))?,
        None => own,
    };
    let sampled = sample_levels(count, level_seed, &flown)?;
    let conditions = sampled_conditions(flown.motion().dynamics)?;
    let eval = RunEval {
        conditions: Some(&conditions),
        ..eval.clone()
    };
    let r = evaluate_cvar(&eval, &sampled, level_seed, |run| {
        Training::of_run(dir, run)
    })?;
    println!(
        "mean: {:.3} [{:.2}, {:.2}] over {} levels",
        r.mean, r.mean_ci95[0], r.mean_ci95[1], r.levels
    );
    for t in &r.tails {
        println!(
            "cvar {}%: {:.3} [{:.2}, {:.2}] over {} levels (as picked {:.3})",
            100.0 * t.alpha,
            t.success,
            t.ci95[0],
            t.ci95[1],
            t.levels,
            t.picked_success
        );
    }
    println!("wrote {}", eval.out.join(CVAR_FILE).display());
    Ok(())
}

/// Each level's or cell's success factor under its rerun path, and the mean.
fn success_factors(results: &Results) -> (Vec<(String, f64)>, f64) {
    match results {
        Results::Suite(r) => (
            r.levels
                .iter()
                .map(|l| (format!("eval/{}/success_factor", l.file), l.success_factor))
                .collect(),
            r.mean_success_factor,
        ),
        Results::Grid(r) => (
            r.cells
                .iter()
                .map(|c| {
                    (
                        format!("eval/env_{}/success_factor", c.env),
                        c.success_factor,
                    )
                })
                .collect(),
            r.mean_success_factor,
        ),
    }
}

/// The report's figures as images and each kept trajectory as an episode, the k-th at
/// `eval_episode` = k.
fn log_figures(
    t: &mut Telemetry,
    out: &Path,
    trajectories: &[quadseek_learn::eval::Trajectory],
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
    Ok(t.finish()?)
}
