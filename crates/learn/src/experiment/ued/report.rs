//! `report.md` of the comparison and its figures: the methods' grid, suite and held-out
//! results across seeds, the selected checkpoints, the suite and the held-out levels level
//! by level, heatmaps, box plots, the curricula and the test-success curves.

use std::fmt::Write as _;
use std::path::PathBuf;

use crate::error::Result;

use super::evaluate::{Baseline, RunResult, Selected};
use super::hard_tests::tail_success;
use super::stats::mean_interval;
use super::{ANTAGONIST_SHARE, Arm, UedExperiment, VALIDATION_POINTS};
use crate::eval::report::SuiteResults;
use crate::plot::{Heatmap, boxplot, curves, heatmaps};
use crate::ued::params::Families;
use crate::ued::{Method, UedConfigDraft, UedRow};
use crate::worst_case::CvarResults;
use quadseek_sim::SimConfig;
use quadseek_sim::config::Conditions;

/// The selected checkpoints' results per method; empty when no run has one.
fn selected_table(experiment: &UedExperiment, results: &[RunResult]) -> String {
    if results.iter().all(|o| o.selected.is_none()) {
        return String::new();
    }
    let mut s = format!(
        "\n## Selected checkpoints\n\nEvery {}th of its budget each protagonist is flown greedily on {} \
         feasible levels drawn from the parameter ranges every method is given (none of them a grid \
         or suite level); the checkpoint that did best there is evaluated like the final one.\n\n",
        VALIDATION_POINTS, experiment.validation_levels
    );
    s.push_str("| method | grid mean(SF) | 95 % interval across seeds | per seed | level suite mean(SF) | selected at (M steps) |\n| --- | ---: | --- | --- | ---: | --- |\n");
    for arm in experiment.reported_arms() {
        let runs: Vec<&Selected> = results
            .iter()
            .filter(|o| o.arm == arm)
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
            "| {arm} | **{:.1} %** | {interval} | {per_seed} | {:.1} % | {} |",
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
/// methods apart, which the suite's mean hides. Empty when the first run has no such
/// results (`pick` gives `None`). The `baselines` (the oracle, the planner) fly one
/// episode a level.
fn suite_table(
    experiment: &UedExperiment,
    results: &[RunResult],
    title: &str,
    pick: impl Fn(&RunResult) -> Option<&SuiteResults>,
    baselines: &[(&str, &SuiteResults)],
) -> String {
    let Some(first) = results.first().and_then(&pick) else {
        return String::new();
    };
    let mut s = format!("\n## {title}\n\nSuccessful episodes over all seeds.\n\n| level |");
    for arm in experiment.reported_arms() {
        let _ = write!(s, " {arm} |");
    }
    let columns = experiment.reported_arms().len() + baselines.len();
    for (name, _) in baselines {
        let _ = write!(s, " {name} (one episode) |");
    }
    s.push_str("\n| --- |");
    s.push_str(&" ---: |".repeat(columns));
    s.push('\n');
    for (i, level) in first.levels.iter().enumerate() {
        let _ = write!(s, "| {} |", level.file.trim_end_matches(".json"));
        for arm in experiment.reported_arms() {
            let (successes, episodes) = results
                .iter()
                .filter(|o| o.arm == arm)
                .filter_map(|o| pick(o)?.levels.get(i))
                .fold((0, 0), |(s, e), l| (s + l.successes, e + l.episodes));
            let _ = write!(s, " {successes}/{episodes} |");
        }
        for l in baselines.iter().filter_map(|(_, b)| b.levels.get(i)) {
            let _ = write!(s, " {}/{} |", l.successes, l.episodes);
        }
        s.push('\n');
    }
    s
}

/// Writes `report.md` and its figures into the experiment's folder, the oracle's grid and
/// suite results beside the methods'; returns the report's path.
pub(super) fn write_report(
    experiment: &UedExperiment,
    budget: u64,
    results: &[RunResult],
    oracle: &Baseline,
    planner: &Baseline,
) -> Result<PathBuf> {
    let out = &experiment.out;
    let mut s = String::from("# UED methods compared at equal budgets\n\n");
    s.push_str(&protocol(experiment, budget, results));
    let table = results_table(experiment, results, oracle, planner);
    s.push_str(&table.markdown);
    s.push_str(&selected_table(experiment, results));
    s.push_str(&hard_tests_section(
        experiment,
        results,
        &[("oracle", oracle), ("planner", planner)],
    ));
    let hard: Vec<_> = results.iter().map(|r| (r.arm, &r.hard)).collect();
    s.push_str(&super::versus_dr::versus_dr_section(experiment, &hard));
    s.push_str(&level_tables(experiment, results, (oracle, planner)));
    heatmaps(&table.heatmaps, &out.join("heatmaps.png"))?;
    boxplot(
        &table.boxplot,
        "success factor per cell (all seeds)",
        &out.join("boxplot.png"),
    )?;
    draw_curves(experiment, results)?;
    s.push_str("\n## Heatmaps (seed mean; size down, density across)\n\n![heatmaps](heatmaps.png)\n\n![box plots](boxplot.png)\n\n");
    s.push_str("## Curricula and test success over training\n\n![density](difficulty_density.png)\n\n![width](difficulty_width.png)\n\n![test success](test_success.png)\n\n");
    s.push_str("Per run: `runs/METHOD-sSEED/` (`METHOD-gruH-sSEED/` for a recurrent protagonist; the UED run: `metrics.csv`, `levels/`, agents), `eval/…/summary.md` (grid with intervals), `suite/…/summary.md` (each level).\n");
    let path = out.join("report.md");
    crate::fsutil::write_file(&path, s.as_bytes())?;
    Ok(path)
}

/// What the methods were given: budget, seeds, evaluation, and where the agents, level
/// families or reward differ from the defaults.
fn protocol(experiment: &UedExperiment, budget: u64, results: &[RunResult]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Each method trains a {} protagonist for {budget} env steps, its own as dcd counts them, \
         but for the thesis method's, which count every agent's (its antagonist's pre-training at \
         env 2.2, {:.0} % of them, included), {} seed(s). Every \
         protagonist is evaluated greedily on the thesis grid ({} feasible levels per cell) and on \
         the {} levels of `{}`.{}\n",
        experiment.algorithm,
        ANTAGONIST_SHARE * 100.0,
        experiment.seeds,
        experiment.levels_per_cell,
        results.first().map_or(0, |o| o.suite.levels.len()),
        experiment.suite.display(),
        match experiment.suite_sampled {
            0 => String::new(),
            k => format!(" Each suite level is also flown {k} times with sampled actions."),
        }
    );
    if experiment.agents != [None] {
        let names: Vec<String> = experiment.agents.iter().map(|a| agent_name(*a)).collect();
        let _ = writeln!(
            s,
            "Every method trains each protagonist network, side by side: {}.\n",
            names.join(", ")
        );
    }
    if experiment.families != Families::SQUARES {
        let names: Vec<String> = experiment
            .families
            .list()
            .iter()
            .map(|f| f.to_string())
            .collect();
        let _ = writeln!(
            s,
            "Every method's levels are drawn from the families {}, each equally often.\n",
            names.join(", ")
        );
    }
    if experiment.reward != SimConfig::default().rules().reward {
        let _ = writeln!(
            s,
            "Every protagonist trains with the `{}` reward.\n",
            experiment.reward
        );
    }
    s
}

/// The methods' grid and suite results across seeds, the oracle's last, with the figures
/// drawn from the same numbers.
struct ResultsTable {
    markdown: String,
    /// Each method's seed-mean grid.
    heatmaps: Vec<Heatmap>,
    /// Each method's cell success factors, all seeds.
    boxplot: Vec<(String, Vec<f64>)>,
}

fn results_table(
    experiment: &UedExperiment,
    results: &[RunResult],
    oracle: &Baseline,
    planner: &Baseline,
) -> ResultsTable {
    let of = |a: Arm| results.iter().filter(move |o| o.arm == a);
    let mut maps = Vec::new();
    let mut groups = Vec::new();
    let mut s = String::new();
    let sampled = experiment.suite_sampled > 0;
    s.push_str(
        "| method | grid mean(SF) | 95 % interval across seeds | per seed | level suite mean(SF) | held-out levels mean(SF) |",
    );
    if sampled {
        let _ = write!(s, " suite, sampled ×{} |", experiment.suite_sampled);
    }
    s.push_str("\n| --- | ---: | --- | --- | ---: | ---: |");
    s.push_str(if sampled { " ---: |\n" } else { "\n" });
    for arm in experiment.reported_arms() {
        let grid: Vec<f64> = of(arm).map(|o| o.grid.mean_success_factor).collect();
        let suite: Vec<f64> = of(arm).map(|o| o.suite.mean_success_factor).collect();
        let held_out: Vec<f64> = of(arm).map(|o| o.held_out.mean_success_factor).collect();
        let (mean, interval, per_seed) = seed_summary(&grid);
        let _ = write!(
            s,
            "| {arm} | **{:.1} %** | {interval} | {per_seed} | {:.1} % | {:.1} % |",
            mean * 100.0,
            mean_interval(&suite).0 * 100.0,
            mean_interval(&held_out).0 * 100.0
        );
        if sampled {
            let rates: Vec<f64> = of(arm)
                .filter_map(|o| o.suite_sampled.as_ref())
                .map(|r| r.mean_success_factor)
                .collect();
            let _ = write!(s, " {:.1} % |", mean_interval(&rates).0 * 100.0);
        }
        s.push('\n');
        let mut matrix = [[0.0; 3]; 3];
        let runs: Vec<&RunResult> = of(arm).collect();
        for o in &runs {
            for (row, r) in matrix.iter_mut().zip(o.grid.matrix()) {
                for (v, x) in row.iter_mut().zip(r) {
                    *v += x / runs.len() as f64;
                }
            }
        }
        maps.push(Heatmap {
            title: format!("{arm}: mean {:.1} %", mean * 100.0),
            values: matrix,
        });
        groups.push((
            arm.to_string(),
            runs.iter()
                .flat_map(|o| o.grid.cells.iter().map(|c| c.success_factor))
                .collect(),
        ));
    }
    for (name, baseline) in [
        ("oracle (the ceiling)", oracle),
        ("planner (on the fused map)", planner),
    ] {
        let suite = baseline.suite.mean_success_factor * 100.0;
        let _ = write!(
            s,
            "| {name} | {:.1} % | – | – | {suite:.1} % | {:.1} % |",
            baseline.grid.mean_success_factor * 100.0,
            baseline.held_out.mean_success_factor * 100.0,
        );
        if sampled {
            let _ = write!(s, " {suite:.1} % |");
        }
        s.push('\n');
    }
    let _ = writeln!(
        s,
        "\nThe oracle sees the whole level and flies the shortest path on the feasibility \
         lattice with the drone's own actions (`quadseek eval --policy oracle`). The planner \
         flies the same way on the map its own lidar fused, unknown cells free, replanning as \
         the map fills (`quadseek eval --policy planner`). Neither samples, so a sampled rate \
         is the greedy one. The held-out levels (`{}`) were kept out of every tuning \
         decision.",
        experiment.held_out_levels.display()
    );
    ResultsTable {
        markdown: s,
        heatmaps: maps,
        boxplot: groups,
    }
}

/// Which of a run's suite results a table shows.
type Pick = dyn Fn(&RunResult) -> Option<&SuiteResults>;

/// The level suite level by level: greedy, with sampled actions and at the selected
/// checkpoints; then the held-out levels.
fn level_tables(
    experiment: &UedExperiment,
    results: &[RunResult],
    (oracle, planner): (&Baseline, &Baseline),
) -> String {
    let suites = [("oracle", &oracle.suite), ("planner", &planner.suite)];
    let held_out = [("oracle", &oracle.held_out), ("planner", &planner.held_out)];
    let tables: [(&str, &Pick, &[_]); 4] = [
        (
            "The level suite, level by level (greedy)",
            &|o| Some(&o.suite),
            &suites,
        ),
        (
            "The level suite, level by level (sampled actions)",
            &|o| o.suite_sampled.as_ref(),
            &suites,
        ),
        (
            "The level suite, level by level (selected checkpoints, greedy)",
            &|o| o.selected.as_ref().map(|x| &x.suite),
            &[],
        ),
        (
            "The held-out levels, level by level (greedy; kept out of every tuning decision)",
            &|o| Some(&o.held_out),
            &held_out,
        ),
    ];
    let mut s = String::new();
    for (title, pick, baselines) in tables {
        s.push_str(&suite_table(experiment, results, title, pick, baselines));
    }
    s
}

/// The curricula (density and width of the proposed levels) and the test-success curves
/// of each method's first seed.
fn draw_curves(experiment: &UedExperiment, results: &[RunResult]) -> Result<()> {
    let out = &experiment.out;
    let seed0 = |a: Arm| results.iter().find(|o| o.arm == a);
    let series = |f: &dyn Fn(&UedRow) -> f64| -> Vec<(String, Vec<(f64, f64)>)> {
        experiment
            .reported_arms()
            .into_iter()
            .filter_map(|a| seed0(a).map(|o| (a.to_string(), binned(a.method, &o.metrics, f))))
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
        .reported_arms()
        .into_iter()
        .filter_map(|a| seed0(a).map(|o| (a.to_string(), o.test_curve.clone())))
        .collect();
    curves(
        &test,
        "test success on a small grid (10 levels per cell) over training (seed 0)",
        "env steps (millions)",
        "mean success factor",
        &out.join("test_success.png"),
    )?;
    Ok(())
}

/// `feedforward` or the recurrent core (`gru:64`), as `--agents` names them.
pub(super) fn agent_name(recurrent: Option<crate::agent::Recurrent>) -> String {
    recurrent.map_or_else(|| "feedforward".to_owned(), |r| r.to_string())
}

/// `(env steps in millions, value)` averaged over at most 200 bins of `method`'s rows, the
/// steps those its budget counts.
fn binned(method: Method, rows: &[UedRow], value: &dyn Fn(&UedRow) -> f64) -> Vec<(f64, f64)> {
    let counts = UedConfigDraft::new(method, 0).budget_counts;
    let per_bin = rows.len().div_ceil(200).max(1);
    rows.chunks(per_bin)
        .map(|bin| {
            let n = bin.len() as f64;
            let x = bin
                .iter()
                .map(|r| r.budget_steps(counts) as f64)
                .sum::<f64>()
                / n
                / 1e6;
            (x, bin.iter().map(value).sum::<f64>() / n)
        })
        .collect()
}

/// `mean [lo, hi]` across seeds, in percent (the mean alone for one seed).
fn across(values: &[f64]) -> String {
    let (mean, interval, _) = seed_summary(values);
    match values.len() {
        0 | 1 => format!("{:.1}", mean * 100.0),
        _ => format!("{:.1} {interval}", mean * 100.0),
    }
}

/// The report's sections of the hard tests (`hard_tests`); empty where the experiment flew neither.
fn hard_tests_section(
    experiment: &UedExperiment,
    results: &[RunResult],
    baselines: &[(&str, &Baseline)],
) -> String {
    let mut s = String::new();
    let arms = experiment.reported_arms();
    if experiment.cvar_levels > 0 {
        let _ = write!(
            s,
            "\n## Worst case: CVaR on {} sampled levels and conditions\n\nEvery family, solvable layouts, each level with conditions drawn from a space past every named condition, the airframe drawn every episode (`quadseek eval --cvar {}`). The worst 10 % and 1 % of levels are picked on one seed of episodes and scored on another (the SFL protocol); seed means with 95 % intervals across seeds, in percent.\n\n| method | mean | CVaR 10 % | CVaR 1 % |\n| --- | ---: | ---: | ---: |\n",
            experiment.cvar_levels, experiment.cvar_levels
        );
        for &arm in &arms {
            let runs: Vec<&CvarResults> = results
                .iter()
                .filter(|o| o.arm == arm)
                .filter_map(|o| o.hard.cvar.as_ref())
                .collect();
            let of = |f: &dyn Fn(&CvarResults) -> f64| {
                across(&runs.iter().map(|r| f(r)).collect::<Vec<_>>())
            };
            let _ = writeln!(
                s,
                "| {arm} | {} | {} | {} |",
                of(&|r| r.mean),
                of(&|r| tail_success(r, 0)),
                of(&|r| tail_success(r, 1))
            );
        }
        for (name, baseline) in baselines {
            if let Some(r) = &baseline.hard.cvar {
                let _ = writeln!(
                    s,
                    "| {name} | {:.1} | {:.1} | {:.1} |",
                    r.mean * 100.0,
                    tail_success(r, 0) * 100.0,
                    tail_success(r, 1) * 100.0
                );
            }
        }
    }
    if experiment.conditions_grid {
        let names: Vec<&str> = Conditions::names().collect();
        let _ = write!(
            s,
            "\n## The held-out conditions grid\n\nThe grid under each named condition (`quadseek eval --conditions-grid`), which no curriculum trains on: seed means of the grid's mean success factor with 95 % intervals across seeds, in percent.\n\n| method | {} |\n| --- |{}\n",
            names.join(" | "),
            " ---: |".repeat(names.len())
        );
        for &arm in &arms {
            let _ = write!(s, "| {arm} |");
            for condition in &names {
                let values: Vec<f64> = results
                    .iter()
                    .filter(|o| o.arm == arm)
                    .filter_map(|o| o.hard.under(condition))
                    .collect();
                let _ = write!(s, " {} |", across(&values));
            }
            s.push('\n');
        }
        for (name, baseline) in baselines {
            let _ = write!(s, "| {name} |");
            for (_, v) in &baseline.hard.conditions {
                let _ = write!(s, " {:.1} |", v * 100.0);
            }
            s.push('\n');
        }
    }
    s
}
