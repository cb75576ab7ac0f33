//! The comparison users come for: the five UED methods trained with the same total
//! env-step budget (the thesis method's antagonist pre-training included, as in section
//! 5.2), each protagonist evaluated on the 3×3 grid and on the level suite, over several
//! seeds, in one `report.md`.
//!
//! The thesis method's antagonist is a normal agent trained at env 2.2 for 70 % of the
//! budget — the thesis's 35k of 50k episodes — and UED uses the rest. While training, every
//! protagonist is tested every tenth of the budget on a small grid (10 levels per cell) for
//! the test-success curves. A run that finished is not repeated when the command runs
//! again, an interrupted one resumes from its last checkpoint, and one that another
//! invocation is training is left to it, then waited for at the end.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use crate::agent::checkpoint::{CHECKPOINT_FILE, CONFIG_FILE, POLICY_FILE};
use crate::agent::{
    ActionMode, Algorithm, Budget, Control, EnvSpec, MetricsRow, RunConfig, TrainConfig, Trainer,
    load_policy,
};
use crate::eval::levels::{GridCell, NamedLevel, feasibility, load_suite};
use crate::eval::report::{self, GridHeader, GridResults, SuiteResults, Training};
use crate::eval::{EvalOptions, THESIS_GRID_SEED, evaluate_grid, evaluate_suite, thesis_grid};
use crate::plot::{Heatmap, boxplot, curves, heatmaps};
use crate::sim::level::feasible_with;
use crate::sim::{EnvPreset, SimConfig, derive_seed, rng_from_seed};
use crate::ued::dr::random_level;
use crate::ued::params::ParamRanges;
use crate::ued::runner::{UED_METRICS_FILE, read_ued_metrics};
use crate::ued::{Method, Step, UedConfig, UedRow, UedRun};

/// Env steps per method and seed at scale 1.
pub const BUDGET: u64 = 20_000_000;
/// The thesis method's share of the budget spent pre-training its antagonist.
pub const ANTAGONIST_SHARE: f64 = 0.7;
/// Test points along each run.
const TEST_POINTS: u64 = 10;
/// A run's test-success curve, point by point; complete, it marks the run finished.
const CURVE_FILE: &str = "test_curve.json";
/// Locked by the process training a run.
const LOCK_FILE: &str = "experiment.lock";
/// Levels per cell of the test-success curves.
const CURVE_LEVELS_PER_CELL: u32 = 10;
/// Checkpoints per run flown on the validation levels: one every 5 % of the budget.
const VALIDATION_POINTS: u64 = 2 * TEST_POINTS;
/// A run's validation points and what it selected.
const SELECTION_FILE: &str = "selection.json";
/// The protagonist checkpoint with the best validation success (`policy.safetensors` and
/// `config.json`, loadable like any run).
pub const SELECTED_DIR: &str = "selected";

#[derive(Clone, Debug, PartialEq)]
pub struct UedExperiment {
    pub out: PathBuf,
    pub scale: f64,
    pub seeds: u32,
    /// The methods compared, in the report's order.
    pub methods: Vec<Method>,
    pub algorithm: Algorithm,
    /// Levels per cell of the final grid evaluation.
    pub levels_per_cell: u32,
    /// The level suite (the repository's `assets/levels`).
    pub suite: PathBuf,
    /// Sampled-action episodes per suite level, besides the greedy one (0: none). One
    /// greedy episode per level tells only whether a policy flies it; a rate over sampled
    /// episodes also tells how close one that fails comes.
    pub suite_sampled: u32,
    /// Levels of checkpoint selection ([`HeldOut`]).
    pub validation_levels: usize,
    pub threads: usize,
}

/// What the caller hears while the comparison runs.
pub enum UedProgress<'a> {
    Started {
        method: Method,
        seed: u32,
        budget: u64,
    },
    /// Another process is training this run; this one waits for it.
    Waiting {
        method: Method,
        seed: u32,
    },
    Iteration(&'a UedRow),
    Finished {
        method: Method,
        seed: u32,
        mean_success_factor: f64,
    },
}

/// One method and seed's results.
struct Outcome {
    method: Method,
    grid: GridResults,
    suite: SuiteResults,
    /// The suite flown with sampled actions (`suite_sampled` episodes a level).
    suite_sampled: Option<SuiteResults>,
    /// The checkpoint with the best validation success, flown the same way.
    selected: Option<Selected>,
    /// `(env steps, mean test success)` along the run.
    test_curve: Vec<(f64, f64)>,
    metrics: Vec<UedRow>,
}

/// A run's selected checkpoint and its results.
struct Selected {
    /// Env steps (millions) at which it was saved.
    env_steps: f64,
    grid: GridResults,
    suite: SuiteResults,
}

pub fn run_ued_comparison(
    experiment: &UedExperiment,
    progress: &mut dyn FnMut(UedProgress<'_>),
) -> Result<PathBuf> {
    anyhow::ensure!(
        experiment.scale > 0.0 && experiment.scale.is_finite(),
        "--scale must be a positive number, got {}",
        experiment.scale
    );
    anyhow::ensure!(experiment.seeds > 0, "--seeds must be at least 1");
    anyhow::ensure!(!experiment.methods.is_empty(), "--methods names no method");
    let budget = ((BUDGET as f64 * experiment.scale).round() as u64).max(1);
    let size = SimConfig::default().object_size;
    let grid = thesis_grid(experiment.levels_per_cell, size, THESIS_GRID_SEED)?;
    anyhow::ensure!(
        experiment.validation_levels > 0,
        "--validation-levels must be at least 1"
    );
    let held_out = HeldOut::new(CURVE_LEVELS_PER_CELL, experiment.validation_levels, size)?;
    let suite = load_suite(&experiment.suite, size)
        .with_context(|| format!("cannot load the level suite {}", experiment.suite.display()))?;
    let mut outcomes = Vec::new();
    let mut pending: Vec<(Method, u32)> = experiment
        .methods
        .iter()
        .flat_map(|&m| (0..experiment.seeds).map(move |s| (m, s)))
        .collect();
    // First the runs no other invocation is training, then, waiting, the rest: invocations
    // sharing `--out` divide the runs between them.
    for wait in [false, true] {
        let mut busy = Vec::new();
        for (method, seed) in pending {
            let name = format!("{method}-s{seed}");
            let dir = experiment.out.join("runs").join(&name);
            let Some(_lock) = lock_run(&dir, wait, || {
                progress(UedProgress::Waiting { method, seed })
            })?
            else {
                busy.push((method, seed));
                continue;
            };
            progress(UedProgress::Started {
                method,
                seed,
                budget,
            });
            let test_curve =
                train_method(experiment, method, seed, budget, &dir, &held_out, progress)?;
            let outcome = evaluate(experiment, method, &name, &dir, &grid, &suite, test_curve)?;
            progress(UedProgress::Finished {
                method,
                seed,
                mean_success_factor: outcome.grid.mean_success_factor,
            });
            outcomes.push((seed, outcome));
        }
        pending = busy;
    }
    // The report's order: methods as given, seeds in turn.
    outcomes.sort_by_key(|(seed, o)| {
        let method = experiment.methods.iter().position(|&m| m == o.method);
        (method, *seed)
    });
    let outcomes: Vec<Outcome> = outcomes.into_iter().map(|(_, o)| o).collect();
    write_report(experiment, budget, &outcomes)
}

/// Trains one method and seed, or resumes it from its last checkpoint, or, when its test
/// curve is complete, only returns that. The caller holds the run's lock ([`lock_run`]).
///
/// At every [`VALIDATION_POINTS`]-th of the budget the protagonist is flown greedily on the
/// validation levels, and the best so far is kept in `selected/` (see [`Selection`]); every
/// second of those points is also a point of the test curve.
fn train_method(
    experiment: &UedExperiment,
    method: Method,
    seed: u32,
    budget: u64,
    dir: &Path,
    held_out: &HeldOut,
    progress: &mut dyn FnMut(UedProgress<'_>),
) -> Result<Vec<(f64, f64)>> {
    let curve_file = dir.join(CURVE_FILE);
    let selection_file = dir.join(SELECTION_FILE);
    let mut curve: Vec<(f64, f64)> = read_json(&curve_file).unwrap_or_default();
    let mut selection: Selection = read_json(&selection_file).unwrap_or_default();
    if curve.len() as u64 == TEST_POINTS {
        return Ok(curve);
    }
    let mut config = UedConfig::new(method, u64::from(seed));
    config.train = TrainConfig::defaults(experiment.algorithm);
    let pre = PathBuf::from(format!("{}-antagonist", dir.display()));
    if method == Method::Thesis {
        config.antagonist = Some(pre.clone());
    }
    let mut run = if UedRun::has_checkpoint(dir) {
        let run = UedRun::resume(dir)?;
        anyhow::ensure!(
            *run.config() == config,
            "{} holds a run with other settings than this experiment's; move it away or choose another --out",
            dir.display()
        );
        run
    } else {
        curve.clear();
        selection = Selection::default();
        if method == Method::Thesis {
            pretrain_antagonist(seed, &config.train, budget, &pre)?;
        }
        UedRun::new(config, dir)?
    };
    // A crash between the two writes below leaves the curve one point ahead.
    curve.truncate(selection.points.len() / 2);
    let options = EvalOptions {
        threads: experiment.threads,
        ..EvalOptions::default()
    };
    for point in selection.points.len() as u64 + 1..=VALIDATION_POINTS {
        let target = budget * point / VALIDATION_POINTS;
        if run.env_steps() < target {
            let chunk = Budget {
                env_steps: Some(target),
                ..Budget::default()
            };
            run.run(chunk, &mut |row: &UedRow, _: &Step, _: &Trainer| {
                progress(UedProgress::Iteration(row));
                Control::Continue
            })?;
        }
        let policy = run.protagonist().policy()?;
        let sim = run.config().sim.clone();
        let env_steps = run.env_steps() as f64 / 1e6;
        if point % 2 == 0 {
            let cells = evaluate_grid(&sim, &held_out.curve_grid, &options, |s| {
                policy.with_seed(s)
            })?;
            let mean =
                cells.iter().map(|c| c.tally.success_factor()).sum::<f64>() / cells.len() as f64;
            curve.push((env_steps, mean));
            write_json(&curve_file, &curve)?;
        }
        let validation = match selection.points.last() {
            // Not trained since (the thesis method's antagonist took this part of the budget).
            Some(last) if last.env_steps == env_steps => last.validation,
            _ => {
                let flown = evaluate_suite(&sim, &held_out.validation, &options, |s| {
                    policy.with_seed(s)
                })?;
                flown.iter().map(|l| l.tally.success_factor()).sum::<f64>() / flown.len() as f64
            }
        };
        if selection
            .best()
            .is_none_or(|best| validation >= best.validation)
        {
            // The run's checkpoint at the end of the chunk wrote these.
            let to = dir.join(SELECTED_DIR);
            std::fs::create_dir_all(&to)
                .with_context(|| format!("cannot create {}", to.display()))?;
            for file in [POLICY_FILE, CONFIG_FILE] {
                let bytes = std::fs::read(dir.join(file))
                    .with_context(|| format!("cannot read {}", dir.join(file).display()))?;
                crate::fsutil::write_atomic(&to.join(file), &bytes)
                    .with_context(|| format!("cannot write {}", to.join(file).display()))?;
            }
        }
        selection.points.push(ValidationPoint {
            env_steps,
            validation,
        });
        write_json(&selection_file, &selection)?;
    }
    Ok(curve)
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Option<T> {
    serde_json::from_str(&std::fs::read_to_string(path).ok()?).ok()
}

fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    crate::fsutil::write_atomic(path, serde_json::to_string_pretty(value)?.as_bytes())
        .with_context(|| format!("cannot write {}", path.display()))
}

/// The levels every protagonist is flown on while it trains, drawn once per experiment.
pub struct HeldOut {
    /// The test curve's small grid (10 levels per cell, not the final grid's levels).
    curve_grid: Vec<GridCell>,
    /// Checkpoint selection's levels: feasible draws from the parameter ranges that every
    /// method is given, so selection knows nothing of the grid or the suite.
    validation: Vec<NamedLevel>,
}

impl HeldOut {
    pub fn new(per_cell: u32, validation: usize, object_size: f32) -> Result<HeldOut> {
        let curve_grid = thesis_grid(per_cell, object_size, derive_seed(THESIS_GRID_SEED, 1))?;
        let ranges = ParamRanges::default();
        let base = SimConfig {
            object_size,
            ..SimConfig::default()
        };
        let feasibility = feasibility(object_size);
        let mut rng = rng_from_seed(derive_seed(THESIS_GRID_SEED, 2));
        let mut levels = Vec::with_capacity(validation);
        for draw in 0.. {
            if levels.len() == validation {
                break;
            }
            anyhow::ensure!(
                draw < 100 * validation,
                "only {} feasible validation levels in {draw} draws",
                levels.len()
            );
            let level = random_level(&ranges, &base, &mut rng)?;
            if feasible_with(&level, &feasibility) {
                levels.push(NamedLevel {
                    name: format!("validation-{}", levels.len()),
                    level,
                });
            }
        }
        Ok(HeldOut {
            curve_grid,
            validation: levels,
        })
    }
}

/// Where a run's checkpoint selection stands, in `selection.json`.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
struct Selection {
    points: Vec<ValidationPoint>,
}

#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
struct ValidationPoint {
    /// Env steps, in millions.
    env_steps: f64,
    /// Greedy success factor on the validation levels.
    validation: f64,
}

impl Selection {
    /// The selected checkpoint: the best validation, the later one of equals.
    fn best(&self) -> Option<ValidationPoint> {
        self.points.iter().copied().reduce(|best, p| {
            if p.validation >= best.validation {
                p
            } else {
                best
            }
        })
    }
}

/// The thesis method's antagonist: a normal agent trained at env 2.2 for
/// [`ANTAGONIST_SHARE`] of the budget, resumed if an earlier invocation was interrupted.
fn pretrain_antagonist(seed: u32, train: &TrainConfig, budget: u64, dir: &Path) -> Result<()> {
    let steps = (budget as f64 * ANTAGONIST_SHARE).round() as u64;
    let mut trainer = if dir.join(CHECKPOINT_FILE).exists() {
        Trainer::resume(dir)?
    } else {
        let sim = SimConfig::preset(EnvPreset {
            size: 2,
            density: 2,
        });
        let run = RunConfig::new(
            derive_seed(u64::from(seed), 0xA5),
            EnvSpec::Single,
            sim,
            train.clone(),
        );
        Trainer::new(run, dir)?
    };
    trainer.train(
        Budget {
            env_steps: Some(steps),
            ..Budget::default()
        },
        &mut |_: &MetricsRow| Control::Continue,
    )?;
    Ok(())
}

/// Locks `dir` for this process (an OS file lock, released when the process ends, even by
/// a crash), so that no two invocations train one run. If another process holds it, waits
/// for it after calling `waiting`, or returns `None` when not to `wait`.
fn lock_run(dir: &Path, wait: bool, waiting: impl FnOnce()) -> Result<Option<std::fs::File>> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let path = dir.join(LOCK_FILE);
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .with_context(|| format!("cannot open {}", path.display()))?;
    match file.try_lock() {
        Ok(()) => Ok(Some(file)),
        Err(std::fs::TryLockError::WouldBlock) if !wait => Ok(None),
        Err(std::fs::TryLockError::WouldBlock) => {
            waiting();
            file.lock()
                .with_context(|| format!("cannot lock {}", path.display()))?;
            Ok(Some(file))
        }
        Err(std::fs::TryLockError::Error(e)) => {
            Err(e).with_context(|| format!("cannot lock {}", path.display()))
        }
    }
}

fn evaluate(
    experiment: &UedExperiment,
    method: Method,
    name: &str,
    dir: &Path,
    grid: &[GridCell],
    suite: &[NamedLevel],
    test_curve: Vec<(f64, f64)>,
) -> Result<Outcome> {
    let (grid_results, suite_results, suite_sampled) = fly(
        experiment,
        method,
        name,
        (dir, dir),
        (grid, suite),
        experiment.suite_sampled,
    )?;
    // Runs of versions before checkpoint selection have none.
    let selection: Option<Selection> = read_json(&dir.join(SELECTION_FILE));
    let selected = match selection.as_ref().and_then(Selection::best) {
        Some(best) if dir.join(SELECTED_DIR).join(POLICY_FILE).exists() => {
            let (grid, suite, _) = fly(
                experiment,
                method,
                &format!("{name}-selected"),
                (dir, &dir.join(SELECTED_DIR)),
                (grid, suite),
                0,
            )?;
            Some(Selected {
                env_steps: best.env_steps,
                grid,
                suite,
            })
        }
        _ => None,
    };
    Ok(Outcome {
        method,
        grid: grid_results,
        suite: suite_results,
        suite_sampled,
        selected,
        test_curve,
        metrics: read_ued_metrics(&dir.join(UED_METRICS_FILE))?,
    })
}

/// Flies the policy in `policy_dir` (of the run in `run_dir`) on the grid and the suite,
/// greedily, and `sampled` times a suite level with sampled actions (none for 0), writing
/// each result under `name`.
fn fly(
    experiment: &UedExperiment,
    method: Method,
    name: &str,
    (run_dir, policy_dir): (&Path, &Path),
    (grid, suite): (&[GridCell], &[NamedLevel]),
    sampled: u32,
) -> Result<(GridResults, SuiteResults, Option<SuiteResults>)> {
    let (run, policy) = load_policy(policy_dir, None, 0)?;
    let options = EvalOptions {
        threads: experiment.threads,
        gamma: run.train.gamma,
        ..EvalOptions::default()
    };
    let cells = evaluate_grid(&run.sim, grid, &options, |s| policy.with_seed(s))?;
    let training = Training::of_run(&run_dir.join("protagonist"), &run).map(|t| Training {
        env: method.to_string(),
        ..t
    });
    let header = GridHeader {
        policy: name.to_owned(),
        grid_seed: THESIS_GRID_SEED,
        levels_per_cell: experiment.levels_per_cell,
        episodes_per_level: 1,
        mode: options.mode,
        training: training.clone(),
    };
    let grid_results = GridResults::new(header, &cells);
    report::write_grid(&experiment.out.join("eval").join(name), &grid_results, &[])?;
    let levels = evaluate_suite(&run.sim, suite, &options, |s| policy.with_seed(s))?;
    let suite_results = SuiteResults::new(name.to_owned(), 1, options.mode, training, &levels);
    report::write_suite(
        &experiment.out.join("suite").join(name),
        &suite_results,
        &[],
    )?;
    let suite_sampled = match sampled {
        0 => None,
        episodes => {
            let sampled = EvalOptions {
                mode: ActionMode::Sample,
                episodes_per_level: episodes,
                ..options
            };
            let levels = evaluate_suite(&run.sim, suite, &sampled, |s| policy.with_seed(s))?;
            let results = SuiteResults::new(name.to_owned(), episodes, sampled.mode, None, &levels);
            report::write_suite(
                &experiment.out.join("suite_sampled").join(name),
                &results,
                &[],
            )?;
            Some(results)
        }
    };
    Ok((grid_results, suite_results, suite_sampled))
}

/// Two-sided 95 % Student-t quantiles for 1–10 degrees of freedom.
const T95: [f64; 10] = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
];

/// Mean and the half-width of its 95 % interval across seeds (none for one seed).
pub fn mean_interval(values: &[f64]) -> (f64, Option<f64>) {
    let n = values.len();
    let mean = values.iter().sum::<f64>() / n.max(1) as f64;
    if n < 2 {
        return (mean, None);
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    let t = T95.get(n - 2).copied().unwrap_or(1.96);
    (mean, Some(t * (var / n as f64).sqrt()))
}

/// The selected checkpoints' results per method; empty when no run has one.
fn selected_table(experiment: &UedExperiment, outcomes: &[Outcome]) -> String {
    if outcomes.iter().all(|o| o.selected.is_none()) {
        return String::new();
    }
    let mut s = format!(
        "\n## Selected checkpoints\n\nEvery {}th of its budget each protagonist is flown greedily on {} \
         feasible levels drawn from the parameter ranges every method is given (none of them a grid \
         or suite level); the checkpoint that did best there is evaluated like the final one.\n\n",
        VALIDATION_POINTS, experiment.validation_levels
    );
    s.push_str("| method | grid mean(SF) | 95 % interval across seeds | per seed | level suite mean(SF) | selected at (M steps) |\n| --- | ---: | --- | --- | ---: | --- |\n");
    for &method in &experiment.methods {
        let runs: Vec<&Selected> = outcomes
            .iter()
            .filter(|o| o.method == method)
            .filter_map(|o| o.selected.as_ref())
            .collect();
        if runs.is_empty() {
            continue;
        }
        let grid: Vec<f64> = runs.iter().map(|r| r.grid.mean_success_factor).collect();
        let suite: Vec<f64> = runs.iter().map(|r| r.suite.mean_success_factor).collect();
        let at: Vec<String> = runs.iter().map(|r| format!("{:.1}", r.env_steps)).collect();
        let (mean, interval, per_seed) = seed_summary(&grid);
        let _ = writeln!(
            s,
            "| {method} | **{:.1} %** | {interval} | {per_seed} | {:.1} % | {} |",
            mean * 100.0,
            mean_interval(&suite).0 * 100.0,
            at.join(", ")
        );
    }
    s
}

/// Mean, its 95 % interval and the per-seed values of `values`, formatted in percent.
fn seed_summary(values: &[f64]) -> (f64, String, String) {
    let (mean, half) = mean_interval(values);
    let interval = half.map_or_else(
        || "–".into(),
        |h| {
            format!(
                "[{:.1}, {:.1}]",
                (mean - h).max(0.0) * 100.0,
                (mean + h).min(1.0) * 100.0
            )
        },
    );
    let per_seed: Vec<String> = values.iter().map(|v| format!("{:.1}", v * 100.0)).collect();
    (mean, interval, per_seed.join(", "))
}

/// Each suite level's successes per method, summed over seeds: which levels set the
/// methods apart, which the suite's mean hides. Empty when no outcome has `results`.
fn suite_table(
    experiment: &UedExperiment,
    outcomes: &[Outcome],
    title: &str,
    results: impl Fn(&Outcome) -> Option<&SuiteResults>,
) -> String {
    let Some(first) = outcomes.first().and_then(&results) else {
        return String::new();
    };
    let mut s = format!("\n## {title}\n\nSuccessful episodes over all seeds.\n\n| level |");
    for method in &experiment.methods {
        let _ = write!(s, " {method} |");
    }
    s.push_str("\n| --- |");
    s.push_str(&" ---: |".repeat(experiment.methods.len()));
    s.push('\n');
    for (i, level) in first.levels.iter().enumerate() {
        let _ = write!(s, "| {} |", level.file.trim_end_matches(".json"));
        for &method in &experiment.methods {
            let (successes, episodes) = outcomes
                .iter()
                .filter(|o| o.method == method)
                .filter_map(|o| results(o)?.levels.get(i))
                .fold((0, 0), |(s, e), l| (s + l.successes, e + l.episodes));
            let _ = write!(s, " {successes}/{episodes} |");
        }
        s.push('\n');
    }
    s
}

fn write_report(experiment: &UedExperiment, budget: u64, outcomes: &[Outcome]) -> Result<PathBuf> {
    let out = &experiment.out;
    let of = |m: Method| outcomes.iter().filter(move |o| o.method == m);
    let mut maps = Vec::new();
    let mut groups = Vec::new();
    let mut s = String::from("# UED methods compared at equal budgets\n\n");
    let _ = writeln!(
        s,
        "Each method trains a {} protagonist for {budget} env steps of all its agents (the thesis \
         method's antagonist pre-training at env 2.2, {:.0} % of it, included), {} seed(s). Every \
         protagonist is evaluated greedily on the thesis grid ({} feasible levels per cell) and on \
         the {} levels of `{}`.{}\n",
        experiment.algorithm,
        ANTAGONIST_SHARE * 100.0,
        experiment.seeds,
        experiment.levels_per_cell,
        outcomes.first().map_or(0, |o| o.suite.levels.len()),
        experiment.suite.display(),
        match experiment.suite_sampled {
            0 => String::new(),
            k => format!(" Each suite level is also flown {k} times with sampled actions."),
        }
    );
    let sampled = experiment.suite_sampled > 0;
    s.push_str(
        "| method | grid mean(SF) | 95 % interval across seeds | per seed | level suite mean(SF) |",
    );
    if sampled {
        let _ = write!(s, " suite, sampled ×{} |", experiment.suite_sampled);
    }
    s.push_str("\n| --- | ---: | --- | --- | ---: |");
    s.push_str(if sampled { " ---: |\n" } else { "\n" });
    for &method in &experiment.methods {
        let grid: Vec<f64> = of(method).map(|o| o.grid.mean_success_factor).collect();
        let suite: Vec<f64> = of(method).map(|o| o.suite.mean_success_factor).collect();
        let (mean, interval, per_seed) = seed_summary(&grid);
        let _ = write!(
            s,
            "| {method} | **{:.1} %** | {interval} | {per_seed} | {:.1} % |",
            mean * 100.0,
            mean_interval(&suite).0 * 100.0
        );
        if sampled {
            let rates: Vec<f64> = of(method)
                .filter_map(|o| o.suite_sampled.as_ref())
                .map(|r| r.mean_success_factor)
                .collect();
            let _ = write!(s, " {:.1} % |", mean_interval(&rates).0 * 100.0);
        }
        s.push('\n');
        let mut matrix = [[0.0; 3]; 3];
        let runs: Vec<&Outcome> = of(method).collect();
        for o in &runs {
            for (row, r) in matrix.iter_mut().zip(o.grid.matrix()) {
                for (v, x) in row.iter_mut().zip(r) {
                    *v += x / runs.len() as f64;
                }
            }
        }
        maps.push(Heatmap {
            title: format!("{method}: mean {:.1} %", mean * 100.0),
            values: matrix,
        });
        groups.push((
            method.to_string(),
            runs.iter()
                .flat_map(|o| o.grid.cells.iter().map(|c| c.success_factor))
                .collect(),
        ));
    }
    s.push_str(&selected_table(experiment, outcomes));
    s.push_str(&suite_table(
        experiment,
        outcomes,
        "The level suite, level by level (greedy)",
        |o| Some(&o.suite),
    ));
    s.push_str(&suite_table(
        experiment,
        outcomes,
        "The level suite, level by level (sampled actions)",
        |o| o.suite_sampled.as_ref(),
    ));
    s.push_str(&suite_table(
        experiment,
        outcomes,
        "The level suite, level by level (selected checkpoints, greedy)",
        |o| o.selected.as_ref().map(|x| &x.suite),
    ));
    heatmaps(&maps, &out.join("heatmaps.png"))?;
    boxplot(
        &groups,
        "success factor per cell (all seeds)",
        &out.join("boxplot.png"),
    )?;
    let seed0 = |m: Method| outcomes.iter().find(|o| o.method == m);
    let series = |f: &dyn Fn(&UedRow) -> f64| -> Vec<(String, Vec<(f64, f64)>)> {
        experiment
            .methods
            .iter()
            .filter_map(|&m| seed0(m).map(|o| (m.to_string(), binned(&o.metrics, f))))
            .collect()
    };
    curves(
        &series(&|r| f64::from(r.density) * 100.0),
        "curriculum: obstacle density of the proposed levels (seed 0)",
        "env steps (millions)",
        "density (%)",
        &out.join("difficulty_density.png"),
    )?;
    curves(
        &series(&|r| f64::from(r.width)),
        "curriculum: width of the proposed levels (seed 0)",
        "env steps (millions)",
        "width (px)",
        &out.join("difficulty_width.png"),
    )?;
    let test: Vec<(String, Vec<(f64, f64)>)> = experiment
        .methods
        .iter()
        .filter_map(|&m| seed0(m).map(|o| (m.to_string(), o.test_curve.clone())))
        .collect();
    curves(
        &test,
        "test success on a small grid (10 levels per cell) over training (seed 0)",
        "env steps (millions)",
        "mean success factor",
        &out.join("test_success.png"),
    )?;
    s.push_str("\n## Heatmaps (seed mean; size down, density across)\n\n![heatmaps](heatmaps.png)\n\n![box plots](boxplot.png)\n\n");
    s.push_str("## Curricula and test success over training\n\n![density](difficulty_density.png)\n\n![width](difficulty_width.png)\n\n![test success](test_success.png)\n\n");
    s.push_str("Per run: `runs/METHOD-sSEED/` (the UED run: `metrics.csv`, `levels/`, agents), `eval/…/summary.md` (grid with intervals), `suite/…/summary.md` (each level).\n");
    let path = out.join("report.md");
    crate::fsutil::write_atomic(&path, s.as_bytes())
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(path)
}

/// `(env steps in millions, value)` averaged over at most 200 bins of rows.
fn binned(rows: &[UedRow], value: &dyn Fn(&UedRow) -> f64) -> Vec<(f64, f64)> {
    let per_bin = rows.len().div_ceil(200).max(1);
    rows.chunks(per_bin)
        .map(|bin| {
            let n = bin.len() as f64;
            let x = bin.iter().map(|r| r.env_steps as f64).sum::<f64>() / n / 1e6;
            (x, bin.iter().map(value).sum::<f64>() / n)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intervals_across_seeds_use_student_t() {
        assert_eq!(mean_interval(&[0.5]), (0.5, None));
        let (mean, half) = mean_interval(&[0.6, 0.7, 0.8]);
        assert!((mean - 0.7).abs() < 1e-12);
        // sd 0.1, n 3: 4.303 × 0.1 / √3.
        assert!((half.unwrap() - 0.248_434).abs() < 1e-5);
    }

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("quadseek-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn a_locked_run_is_skipped_or_waited_for() {
        let dir = scratch("experiment-lock");
        let held = lock_run(&dir, false, || panic!("nobody holds the lock yet"))
            .unwrap()
            .unwrap();
        let skipped = lock_run(&dir, false, || panic!("not waiting")).unwrap();
        assert!(skipped.is_none(), "another holder: skipped");
        let waited = std::sync::atomic::AtomicBool::new(false);
        std::thread::scope(|s| {
            let second = s.spawn(|| {
                lock_run(&dir, true, || {
                    waited.store(true, std::sync::atomic::Ordering::SeqCst);
                })
            });
            // The second caller only gets the lock once this one lets go of it.
            while !waited.load(std::sync::atomic::Ordering::SeqCst) {
                assert!(!second.is_finished(), "the second caller took a held lock");
                std::thread::yield_now();
            }
            drop(held);
            assert!(second.join().unwrap().unwrap().is_some());
        });
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_interrupted_run_resumes_where_it_stopped() {
        let dir = scratch("experiment-resume");
        let experiment = UedExperiment {
            out: dir.clone(),
            scale: 1.0,
            seeds: 1,
            methods: vec![Method::Dr],
            algorithm: Algorithm::Ppo,
            levels_per_cell: 1,
            suite: PathBuf::new(),
            suite_sampled: 0,
            validation_levels: 4,
            threads: 1,
        };
        let held_out = HeldOut::new(1, 4, SimConfig::default().object_size).unwrap();
        // One 16,384-step iteration (64 envs × 256 steps) per validation point.
        let budget = VALIDATION_POINTS * 16_384;
        // Trains run `run`, panicking at iteration `stop_at`; returns the curve and the
        // iterations flown.
        let train = |run: &str, stop_at: Option<u64>| {
            let mut flown = Vec::new();
            let mut progress = |p: UedProgress<'_>| {
                if let UedProgress::Iteration(row) = p {
                    assert_ne!(Some(row.iteration), stop_at, "interrupted");
                    flown.push(row.iteration);
                }
            };
            let dir = dir.join(run);
            let curve = train_method(
                &experiment,
                Method::Dr,
                0,
                budget,
                &dir,
                &held_out,
                &mut progress,
            );
            (curve.unwrap(), flown)
        };
        let (whole, _) = train("whole", None);
        assert_eq!(whole.len() as u64, TEST_POINTS);
        let interrupted =
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| train("split", Some(6))));
        assert!(interrupted.is_err());
        let split = dir.join("split");
        let partial: Vec<(f64, f64)> = read_json(&split.join(CURVE_FILE)).unwrap();
        assert_eq!(
            partial.len(),
            2,
            "the points before the interruption are kept"
        );
        let mut quiet = |_: UedProgress<'_>| {};
        let other_seed = train_method(
            &experiment,
            Method::Dr,
            1,
            budget,
            &split,
            &held_out,
            &mut quiet,
        );
        let message = other_seed.unwrap_err().to_string();
        assert!(message.contains("other settings"), "{message}");
        let (resumed, flown) = train("split", None);
        let rest: Vec<u64> = (6..=VALIDATION_POINTS).collect();
        assert_eq!(flown, rest, "from the last checkpoint");
        assert_eq!(resumed, whole);
        assert_eq!(
            std::fs::read(split.join(POLICY_FILE)).unwrap(),
            std::fs::read(dir.join("whole").join(POLICY_FILE)).unwrap()
        );
        let selection: Selection = read_json(&split.join(SELECTION_FILE)).unwrap();
        assert_eq!(selection.points.len() as u64, VALIDATION_POINTS);
        let best = selection.best().unwrap();
        assert!(
            selection
                .points
                .iter()
                .all(|p| p.validation <= best.validation)
        );
        assert!(split.join(SELECTED_DIR).join(POLICY_FILE).exists());
        // Finished, it is not trained again.
        assert_eq!(train("split", Some(1)).0, whole);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
