//! The thesis's protocol (section 5.1.1): "normal" agents trained at env 1.1, 2.2 and 3.3
//! for 35k and 50k episodes, each evaluated on the 3×3 grid, summarised like Table 5.5 with
//! the thesis's own figures beside ours.
//!
//! Budgets are in env steps. An episode of the thesis maps to `(width + height) / (2 ×
//! initial speed)` steps of its cell, the time to fly half the world's perimeter at the
//! starting speed: 56 steps in env 1.1, 90 in 2.2, 180 in 3.3. `scale` shrinks every
//! budget for a quick run. The UED half of the protocol joins once curricula exist.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use crate::agent::checkpoint::{CHECKPOINT_FILE, METRICS_FILE};
use crate::agent::metrics::read_metrics;
use crate::agent::{
    Algorithm, Budget, Control, EnvSpec, MetricsRow, RunConfig, TrainConfig, Trainer, load_policy,
};
use crate::eval::report::{self, GridHeader, GridResults, Training};
use crate::eval::{EvalOptions, THESIS_GRID_SEED, evaluate_grid, thesis_grid};
use crate::plot::{Heatmap, boxplot, heatmaps};
use crate::sim::{EnvPreset, SimConfig};

/// Episode budgets of the thesis's normal agents.
pub const THESIS_EPISODES: [u64; 2] = [35_000, 50_000];

/// The cells the thesis trained on.
pub const TRAINING_CELLS: [EnvPreset; 3] = [
    EnvPreset {
        size: 1,
        density: 1,
    },
    EnvPreset {
        size: 2,
        density: 2,
    },
    EnvPreset {
        size: 3,
        density: 3,
    },
];

/// Table 5.5 of the thesis: episodes trained, env trained, mean success factor over the
/// grid. The thesis reports only these four of its six normal agents.
pub const THESIS_TABLE_5_5: [(u64, EnvPreset, f64); 4] = [
    (
        50_000,
        EnvPreset {
            size: 2,
            density: 2,
        },
        0.647,
    ),
    (
        35_000,
        EnvPreset {
            size: 2,
            density: 2,
        },
        0.567,
    ),
    (
        35_000,
        EnvPreset {
            size: 3,
            density: 3,
        },
        0.533,
    ),
    (
        50_000,
        EnvPreset {
            size: 1,
            density: 1,
        },
        0.513,
    ),
];

/// How to run the protocol.
#[derive(Clone, Debug, PartialEq)]
pub struct ThesisExperiment {
    pub out: PathBuf,
    /// Multiplies every training budget.
    pub scale: f64,
    pub seed: u64,
    pub algorithm: Algorithm,
    pub levels_per_cell: u32,
    /// Evaluation threads (0: one per core).
    pub threads: usize,
}

/// One agent of the protocol.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgentSpec {
    pub cell: EnvPreset,
    pub thesis_episodes: u64,
    pub env_steps: u64,
}

impl AgentSpec {
    pub fn name(&self) -> String {
        format!("normal-{}-{}k", self.cell, self.thesis_episodes / 1000)
    }
}

/// Env steps standing for one of the thesis's episodes in `cell`.
pub fn steps_per_episode(cell: EnvPreset) -> f64 {
    let speed = f64::from(crate::sim::Kinematics::default().initial_speed);
    f64::from(cell.width() + cell.height()) / (2.0 * speed)
}

/// The six agents, in training order.
pub fn agents(scale: f64) -> Vec<AgentSpec> {
    TRAINING_CELLS
        .iter()
        .flat_map(|&cell| {
            THESIS_EPISODES.iter().map(move |&episodes| AgentSpec {
                cell,
                thesis_episodes: episodes,
                env_steps: ((episodes as f64 * steps_per_episode(cell) * scale).round() as u64)
                    .max(1),
            })
        })
        .collect()
}

/// What the caller hears while the protocol runs.
pub enum Progress<'a> {
    /// Agent `index` of `count` starts training.
    Training {
        index: usize,
        count: usize,
        agent: &'a AgentSpec,
    },
    /// A metrics row of the agent in training.
    Update(&'a MetricsRow),
    /// The agent's grid evaluation is done.
    Evaluated {
        agent: &'a AgentSpec,
        mean_success_factor: f64,
    },
}

/// Runs the protocol into `experiment.out`: `agents/NAME/` (training runs), `eval/NAME/`
/// (grid evaluations), `heatmaps.png`, `boxplot.png` and `report.md`. An agent whose run
/// already reached its budget is not retrained, and an interrupted one resumes.
pub fn run_thesis(
    experiment: &ThesisExperiment,
    progress: &mut dyn FnMut(Progress<'_>),
) -> Result<PathBuf> {
    anyhow::ensure!(
        experiment.scale > 0.0 && experiment.scale.is_finite(),
        "--scale must be a positive number, got {}",
        experiment.scale
    );
    let specs = agents(experiment.scale);
    let grid = thesis_grid(
        experiment.levels_per_cell,
        SimConfig::default().object_size,
        THESIS_GRID_SEED,
    )?;
    let mut results = Vec::new();
    for (index, spec) in specs.iter().enumerate() {
        progress(Progress::Training {
            index,
            count: specs.len(),
            agent: spec,
        });
        let dir = experiment.out.join("agents").join(spec.name());
        train_agent(experiment, spec, &dir, progress)?;
        let (run, policy) = load_policy(&dir, None, experiment.seed)?;
        let options = EvalOptions {
            threads: experiment.threads,
            ..EvalOptions::default()
        };
        let cells = evaluate_grid(&run.sim, &grid, &options, |s| policy.with_seed(s))?;
        let header = GridHeader {
            policy: spec.name(),
            grid_seed: THESIS_GRID_SEED,
            levels_per_cell: experiment.levels_per_cell,
            episodes_per_level: 1,
            mode: options.mode,
            training: Training::of_run(&dir, &run),
        };
        let grid_results = GridResults::new(header, &cells);
        report::write_grid(
            &experiment.out.join("eval").join(spec.name()),
            &grid_results,
            &[],
        )?;
        progress(Progress::Evaluated {
            agent: spec,
            mean_success_factor: grid_results.mean_success_factor,
        });
        results.push((*spec, grid_results));
    }
    write_report(experiment, &results)
}

fn train_agent(
    experiment: &ThesisExperiment,
    spec: &AgentSpec,
    dir: &Path,
    progress: &mut dyn FnMut(Progress<'_>),
) -> Result<()> {
    let done = read_metrics(&dir.join(METRICS_FILE))
        .ok()
        .and_then(|rows| rows.last().map(|r| r.env_steps))
        .unwrap_or(0);
    if done >= spec.env_steps {
        return Ok(());
    }
    let mut trainer = if done > 0 && dir.join(CHECKPOINT_FILE).exists() {
        Trainer::resume(dir)?
    } else {
        let sim = SimConfig::preset(spec.cell);
        let train = TrainConfig::defaults(experiment.algorithm);
        let seed = crate::sim::derive_seed(experiment.seed, spec.env_steps);
        Trainer::new(RunConfig::new(seed, EnvSpec::Single, sim, train), dir)?
    };
    let budget = Budget {
        env_steps: Some(spec.env_steps),
        ..Budget::default()
    };
    let mut observer = |row: &MetricsRow| {
        progress(Progress::Update(row));
        Control::Continue
    };
    trainer
        .train(budget, &mut observer)
        .with_context(|| format!("training {}", spec.name()))?;
    Ok(())
}

fn write_report(
    experiment: &ThesisExperiment,
    results: &[(AgentSpec, GridResults)],
) -> Result<PathBuf> {
    let out = &experiment.out;
    let maps: Vec<Heatmap> = results
        .iter()
        .map(|(spec, r)| Heatmap {
            title: format!(
                "{}: mean {:.1} %",
                spec.name(),
                r.mean_success_factor * 100.0
            ),
            values: r.matrix(),
        })
        .collect();
    heatmaps(&maps, &out.join("heatmaps.png"))?;
    let groups: Vec<(String, Vec<f64>)> = results
        .iter()
        .map(|(spec, r)| {
            (
                format!("{} {}k", spec.cell, spec.thesis_episodes / 1000),
                r.cells.iter().map(|c| c.success_factor).collect(),
            )
        })
        .collect();
    boxplot(
        &groups,
        "success factor over the nine cells",
        &out.join("boxplot.png"),
    )?;

    let mut s = String::from("# The thesis's protocol, reproduced\n\n");
    let _ = writeln!(
        s,
        "Normal agents ({}, quadseek's defaults) trained at env 1.1, 2.2 and 3.3 for the thesis's \
         35k and 50k episodes, mapped to env steps (one episode = (width + height) / (2 × initial \
         speed) steps of the cell) and scaled by {}; seed {}. Each is evaluated greedily on the \
         thesis grid, {} feasible levels per cell (seed {:#x}).\n",
        experiment.algorithm,
        experiment.scale,
        experiment.seed,
        experiment.levels_per_cell,
        THESIS_GRID_SEED
    );
    s.push_str("## Table 5.5, ours beside the thesis's\n\n");
    s.push_str("| Episodes trained (thesis) | Env trained | env steps | episodes flown | mean(SF) | 95 % interval | thesis mean(SF) |\n| --- | --- | ---: | ---: | ---: | --- | ---: |\n");
    let mut order: Vec<&(AgentSpec, GridResults)> = results.iter().collect();
    order.sort_by(|a, b| b.1.mean_success_factor.total_cmp(&a.1.mean_success_factor));
    for (spec, r) in order {
        let thesis = THESIS_TABLE_5_5
            .iter()
            .find(|(e, c, _)| *e == spec.thesis_episodes && *c == spec.cell)
            .map_or_else(
                || "not reported".into(),
                |(_, _, sf)| format!("{:.1} %", sf * 100.0),
            );
        let flown = r.training.as_ref().map_or(0, |t| t.episodes);
        let _ = writeln!(
            s,
            "| {}k | {} | {} | {} | **{:.1} %** | [{:.1}, {:.1}] | {} |",
            spec.thesis_episodes / 1000,
            spec.cell,
            spec.env_steps,
            flown,
            r.mean_success_factor * 100.0,
            r.mean_ci95[0] * 100.0,
            r.mean_ci95[1] * 100.0,
            thesis
        );
    }
    s.push_str("\nThe thesis's best agent (50k episodes at env 2.2) averaged 64.7 %; its heatmap had 84 % at env 2.1, 82 % at env 2.2 and 26 % at env 3.3 (section 5.2.6).\n\n");
    s.push_str("## Heatmaps (size down, density across)\n\n![heatmaps](heatmaps.png)\n\n![box plots](boxplot.png)\n\n");
    s.push_str("Per agent: `eval/NAME/summary.md` (cells with intervals, collision and timeout counts) and `agents/NAME/` (the training run).\n");
    let path = out.join("report.md");
    crate::fsutil::write_atomic(&path, s.as_bytes())
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn budgets_map_episodes_to_steps() {
        let specs = agents(1.0);
        assert_eq!(specs.len(), 6);
        assert_eq!(
            steps_per_episode(EnvPreset {
                size: 2,
                density: 2
            }),
            90.0
        );
        let s22 = specs
            .iter()
            .find(|s| s.cell.size == 2 && s.thesis_episodes == 50_000)
            .unwrap();
        assert_eq!(s22.env_steps, 4_500_000);
        assert_eq!(s22.name(), "normal-2.2-50k");
        assert_eq!(agents(0.01)[0].env_steps, 19_688);
    }
}
