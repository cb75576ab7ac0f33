//! The thesis's protocol (section 5.1.1): "normal" agents trained at env 1.1, 2.2 and 3.3
//! for 35k and 50k episodes, and UED agents (the thesis's method) trained for 15k episodes
//! with each 35k and each 50k normal agent as antagonist and for 35k episodes with each 35k
//! one; every agent evaluated on the 3×3 grid, summarised like Table 5.5 with the thesis's
//! own figures beside ours, the heatmaps side by side like Tables 5.1–5.4. Every agent
//! observes the thesis's own 12 floats (`StateType::Lidar`) from centre rays
//! (`LidarMode::Ray`).
//!
//! Normal budgets are in env steps: an episode of the thesis maps to `(width + height) /
//! (2 × initial speed)` steps of its cell, the time to fly half the world's perimeter at the
//! starting speed: 56 steps in env 1.1, 90 in 2.2, 180 in 3.3. UED budgets are protagonist
//! episodes, as the thesis counts them (its levels change size as they go). `scale`
//! shrinks every budget for a quick run.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::error::{Context, Result};

use crate::agent::checkpoint::{CHECKPOINT_FILE, METRICS_FILE};
use crate::agent::metrics::read_metrics;
use crate::agent::{Algorithm, Budget, Control, MetricsRow, RunConfig, TrainConfig, Trainer};
use crate::eval::report::GridResults;
use crate::eval::training::{Training, TrainingEnv};
use crate::eval::{
    EvalLevels, EvalOptionsDraft, GridCell, PolicySource, RunEval, THESIS_GRID_SEED, evaluate_run,
    thesis_grid,
};
use crate::plot::{Heatmap, boxplot, heatmaps};
use crate::ued::runner::UED_CONFIG_FILE;
use crate::ued::{Method, Step, UedConfigDraft, UedRow, UedRun};
use crate::workers::or_every_core;
use quadseek_sim::{EnvPreset, LevelSource, LidarMode, SimConfig, StateType};

/// Episode budgets of the thesis's normal agents.
pub const THESIS_EPISODES: [u64; 2] = [35_000, 50_000];

/// The cells the thesis trained on.
pub const TRAINING_CELLS: [EnvPreset; 3] =
    [EnvPreset::ENV_1_1, EnvPreset::ENV_2_2, EnvPreset::ENV_3_3];

/// Table 5.5 of the thesis: episodes trained, env trained, mean success factor over the
/// grid. The thesis reports only these four of its six normal agents.
pub const THESIS_TABLE_5_5: [(u64, EnvPreset, f64); 4] = [
    (50_000, EnvPreset::ENV_2_2, 0.647),
    (35_000, EnvPreset::ENV_2_2, 0.567),
    (35_000, EnvPreset::ENV_3_3, 0.533),
    (50_000, EnvPreset::ENV_1_1, 0.513),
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
    /// Worker threads of each training run and of the evaluations (0: one per core).
    pub threads: usize,
}

/// How an agent of the protocol is trained.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AgentKind {
    /// On its cell only, for `env_steps`.
    Normal { env_steps: u64 },
    /// The thesis's UED with the normal agent of the same cell trained for
    /// `antagonist_episodes` as antagonist, for `episodes` protagonist episodes.
    Ued {
        antagonist_episodes: u64,
        episodes: u64,
    },
}

/// One agent of the protocol.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AgentSpec {
    pub cell: EnvPreset,
    /// The thesis's episode count for this agent.
    pub thesis_episodes: u64,
    pub kind: AgentKind,
}

impl AgentSpec {
    pub fn name(&self) -> String {
        match self.kind {
            AgentKind::Normal { .. } => {
                format!("normal-{}-{}k", self.cell, self.thesis_episodes / 1000)
            }
            AgentKind::Ued {
                antagonist_episodes,
                ..
            } => format!(
                "ued-{}-{}k-antagonist-{}k",
                self.cell,
                self.thesis_episodes / 1000,
                antagonist_episodes / 1000
            ),
        }
    }

    fn normal(cell: EnvPreset, episodes: u64) -> AgentSpec {
        AgentSpec {
            cell,
            thesis_episodes: episodes,
            kind: AgentKind::Normal { env_steps: 0 },
        }
    }
}

/// The thesis's UED agents: (protagonist episodes, antagonist episodes).
pub const THESIS_UED: [(u64, u64); 3] = [(15_000, 35_000), (15_000, 50_000), (35_000, 35_000)];

/// Env steps standing for one of the thesis's episodes in `cell`.
pub fn steps_per_episode(cell: EnvPreset) -> f64 {
    let speed = f64::from(quadseek_sim::Kinematics::default().initial_speed);
    f64::from(cell.width() + cell.height()) / (2.0 * speed)
}

/// The fifteen agents in training order: the six normal ones (the UED agents' antagonists)
/// first.
pub fn agents(scale: f64) -> Vec<AgentSpec> {
    let scaled = |x: f64| ((x * scale).round() as u64).max(1);
    let normal = TRAINING_CELLS.iter().flat_map(move |&cell| {
        THESIS_EPISODES.iter().map(move |&episodes| AgentSpec {
            kind: AgentKind::Normal {
                env_steps: scaled(episodes as f64 * steps_per_episode(cell)),
            },
            ..AgentSpec::normal(cell, episodes)
        })
    });
    let ued = TRAINING_CELLS.iter().flat_map(move |&cell| {
        THESIS_UED
            .iter()
            .map(move |&(episodes, antagonist_episodes)| AgentSpec {
                cell,
                thesis_episodes: episodes,
                kind: AgentKind::Ued {
                    antagonist_episodes,
                    episodes: scaled(episodes as f64),
                },
            })
    });
    normal.chain(ued).collect()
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
    /// An outer iteration of a UED agent in training.
    Curriculum(&'a UedRow),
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
    super::check_scale(experiment.scale)?;
    let specs = agents(experiment.scale);
    let grid = thesis_grid(
        experiment.levels_per_cell,
        SimConfig::default().object_size(),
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
        let training_dir = match spec.kind {
            AgentKind::Normal { env_steps } => {
                train_normal(experiment, spec, env_steps, &dir, progress)?;
                dir.clone()
            }
            AgentKind::Ued {
                antagonist_episodes,
                episodes,
            } => {
                let antagonist = AgentSpec::normal(spec.cell, antagonist_episodes).name();
                let antagonist = experiment.out.join("agents").join(antagonist);
                train_ued(experiment, index, &antagonist, episodes, &dir, progress)?;
                dir.join("protagonist")
            }
        };
        let grid_results = evaluate_on_grid(
            experiment,
            &grid,
            PolicySource::Run(&dir),
            &spec.name(),
            |run| {
                Training::of_run(&training_dir, run).map(|t| Training {
                    env: TrainingEnv::Cell(spec.cell),
                    ..t
                })
            },
        )?;
        progress(Progress::Evaluated {
            agent: spec,
            mean_success_factor: grid_results.mean_success_factor,
        });
        results.push((*spec, grid_results));
    }
    let baseline = |source, name| evaluate_on_grid(experiment, &grid, source, name, |_| None);
    let oracle = baseline(PolicySource::Oracle, PolicySource::ORACLE)?;
    let planner = baseline(PolicySource::Planner, PolicySource::PLANNER)?;
    write_report(experiment, &results, &oracle, &planner)
}

/// `policy` flown greedily on `grid`, written to `eval/NAME/`.
fn evaluate_on_grid(
    experiment: &ThesisExperiment,
    grid: &[GridCell],
    policy: PolicySource<'_>,
    name: &str,
    training: impl FnOnce(&RunConfig) -> Option<Training>,
) -> Result<GridResults> {
    let eval = RunEval {
        policy,
        name: name.to_owned(),
        levels: EvalLevels::thesis(grid, experiment.levels_per_cell),
        options: EvalOptionsDraft {
            threads: experiment.threads,
            ..EvalOptionsDraft::default()
        }
        .build()?,
        out: &experiment.out.join("eval").join(name),
        params: None,
        conditions: None,
    };
    Ok(evaluate_run(&eval, training)?
        .results
        .into_grid()
        .expect("a grid evaluation has grid results"))
}

/// Trains (or resumes, or skips when done) UED agent number `index` with `antagonist` for
/// `episodes` protagonist episodes.
fn train_ued(
    experiment: &ThesisExperiment,
    index: usize,
    antagonist: &Path,
    episodes: u64,
    dir: &Path,
    progress: &mut dyn FnMut(Progress<'_>),
) -> Result<()> {
    let mut run = if dir.join(UED_CONFIG_FILE).exists() {
        UedRun::resume(dir)?
    } else {
        // Each agent its own seed, as each is its own training in the thesis.
        let seed = quadseek_sim::derive_seed(experiment.seed, index as u64);
        let mut config = UedConfigDraft::new(Method::Thesis, seed);
        config.train = TrainConfig::defaults(experiment.algorithm)
            .edited(|t| t.threads = or_every_core(experiment.threads))?;
        config.sim = config.sim.edited(|d| {
            d.sensors.state = StateType::Lidar;
            d.sensors.lidar_mode = LidarMode::Ray;
        })?;
        config.antagonist = Some(antagonist.to_path_buf());
        UedRun::new(config.build()?, dir)?
    };
    if run.protagonist().episodes() >= episodes {
        return Ok(());
    }
    let budget = Budget {
        episodes: Some(episodes),
        ..Budget::default()
    };
    run.run(budget, &mut |row: &UedRow, _: &Step, _: &UedRun| {
        progress(Progress::Curriculum(row));
        Control::Continue
    })
    .with_context(|| format!("training {}", dir.display()))?;
    Ok(crate::interrupt::check()?)
}

fn train_normal(
    experiment: &ThesisExperiment,
    spec: &AgentSpec,
    env_steps: u64,
    dir: &Path,
    progress: &mut dyn FnMut(Progress<'_>),
) -> Result<()> {
    let done = read_metrics(&dir.join(METRICS_FILE))
        .ok()
        .and_then(|rows| rows.last().map(|r| r.env_steps))
        .unwrap_or(0);
    if done >= env_steps {
        return Ok(());
    }
    let mut trainer = if done > 0 && dir.join(CHECKPOINT_FILE).exists() {
        Trainer::resume(dir)?
    } else {
        let sim = SimConfig::for_preset(spec.cell).edited(|d| {
            d.sensors.state = StateType::Lidar;
            d.sensors.lidar_mode = LidarMode::Ray;
        })?;
        let train = TrainConfig::defaults(experiment.algorithm)
            .edited(|t| t.threads = or_every_core(experiment.threads))?;
        let seed = quadseek_sim::derive_seed(experiment.seed, env_steps);
        Trainer::new(
            RunConfig::new(seed, LevelSource::Generated, sim, train)?,
            dir,
        )?
    };
    let budget = Budget {
        env_steps: Some(env_steps),
        ..Budget::default()
    };
    let mut observer = |row: &MetricsRow| {
        progress(Progress::Update(row));
        Control::Continue
    };
    trainer
        .train(budget, &mut observer)
        .with_context(|| format!("training {}", spec.name()))?;
    Ok(crate::interrupt::check()?)
}

fn write_report(
    experiment: &ThesisExperiment,
    results: &[(AgentSpec, GridResults)],
    oracle: &GridResults,
    planner: &GridResults,
) -> Result<PathBuf> {
    let out = &experiment.out;
    let (normal, ued): (Vec<_>, Vec<_>) = results
        .iter()
        .partition(|(spec, _)| matches!(spec.kind, AgentKind::Normal { .. }));
    for (agents, file) in [(&normal, "heatmaps.png"), (&ued, "heatmaps_ued.png")] {
        let maps: Vec<Heatmap> = agents
            .iter()
            .map(|(spec, r)| Heatmap {
                title: format!("{}: {:.1} %", spec.name(), r.mean_success_factor * 100.0),
                values: r.matrix(),
            })
            .collect();
        heatmaps(&maps, &out.join(file))?;
    }
    let groups: Vec<(String, Vec<f64>)> = results
        .iter()
        .map(|(spec, r)| {
            let label = match spec.kind {
                AgentKind::Normal { .. } => {
                    format!("{} {}k", spec.cell, spec.thesis_episodes / 1000)
                }
                AgentKind::Ued {
                    antagonist_episodes,
                    ..
                } => format!(
                    "U{} {}k/{}k",
                    spec.cell,
                    spec.thesis_episodes / 1000,
                    antagonist_episodes / 1000
                ),
            };
            (label, r.cells.iter().map(|c| c.success_factor).collect())
        })
        .collect();
    boxplot(
        &groups,
        "success factor over the nine cells",
        &out.join("boxplot.png"),
    )?;

    let mut s = String::from(
        "# The thesis's protocol, reproduced

",
    );
    let _ = writeln!(
        s,
        "Normal agents ({}, quadseek's defaults) trained at env 1.1, 2.2 and 3.3 for the thesis's \
         35k and 50k episodes, mapped to env steps (one episode = (width + height) / (2 × initial \
         speed) steps of the cell), and UED agents (the thesis's method with those as antagonists) \
         trained for 15k and 35k protagonist episodes; every budget scaled by {}; seed {}. Each is \
         evaluated greedily on the thesis grid, {} feasible levels per cell (seed {:#x}).\n",
        experiment.algorithm,
        experiment.scale,
        experiment.seed,
        experiment.levels_per_cell,
        THESIS_GRID_SEED
    );
    s.push_str("## Table 5.5, ours beside the thesis's\n\n");
    s.push_str("| Episodes trained (thesis) | Env trained | env steps | episodes flown | mean(SF) | 95 % interval | thesis mean(SF) |\n| --- | --- | ---: | ---: | ---: | --- | ---: |\n");
    let mut order = normal.clone();
    order.sort_by(|a, b| b.1.mean_success_factor.total_cmp(&a.1.mean_success_factor));
    for (spec, r) in order {
        let thesis = THESIS_TABLE_5_5
            .iter()
            .find(|(e, c, _)| *e == spec.thesis_episodes && *c == spec.cell)
            .map_or_else(
                || "not reported".into(),
                |(_, _, sf)| format!("{:.1} %", sf * 100.0),
            );
        let (steps, flown) = r
            .training
            .as_ref()
            .map_or((0, 0), |t| (t.env_steps, t.episodes));
        let _ = writeln!(
            s,
            "| {}k | {} | {steps} | {flown} | **{:.1} %** | [{:.1}, {:.1}] | {thesis} |",
            spec.thesis_episodes / 1000,
            spec.cell,
            r.mean_success_factor * 100.0,
            r.mean_ci95[0] * 100.0,
            r.mean_ci95[1] * 100.0,
        );
    }
    let _ = writeln!(
        s,
        "| – | oracle (the ceiling) | – | – | {:.1} % | [{:.1}, {:.1}] | – |",
        oracle.mean_success_factor * 100.0,
        oracle.mean_ci95[0] * 100.0,
        oracle.mean_ci95[1] * 100.0,
    );
    let _ = writeln!(
        s,
        "| – | planner (on the fused map) | – | – | {:.1} % | [{:.1}, {:.1}] | – |",
        planner.mean_success_factor * 100.0,
        planner.mean_ci95[0] * 100.0,
        planner.mean_ci95[1] * 100.0,
    );
    s.push_str("\nThe oracle sees the whole level and flies the shortest path on the feasibility lattice with the drone's own actions (`quadseek eval --policy oracle`): the success factor no learned agent can be asked to beat. The planner flies the same way on the map its own lidar fused, unknown cells free, replanning as the map fills (`quadseek eval --policy planner`): the classical baseline.\n");
    s.push_str("\nThe thesis's best agent (50k episodes at env 2.2) averaged 64.7 %; its heatmap had 84 % at env 2.1, 82 % at env 2.2 and 26 % at env 3.3 (section 5.2.6).\n\n");
    s.push_str("![heatmaps](heatmaps.png)\n\n");
    s.push_str("## UED agents (Tables 5.1–5.4)\n\n");
    s.push_str("The thesis found its UED agents below the normal ones at the same total episodes but more even across the grid (section 5.2.1), and better with a more experienced antagonist (5.2.2). Ours, with the normal agent of the same total episodes beside each:\n\n");
    s.push_str("| antagonist | UED episodes | mean(SF) | 95 % interval | normal agent at the same total | its mean(SF) |\n| --- | ---: | ---: | --- | --- | ---: |\n");
    for (spec, r) in &ued {
        let AgentKind::Ued {
            antagonist_episodes,
            ..
        } = spec.kind
        else {
            continue;
        };
        let total = antagonist_episodes + spec.thesis_episodes;
        let same = normal
            .iter()
            .find(|(n, _)| n.cell == spec.cell && n.thesis_episodes == total);
        let (name, sf) = same.map_or_else(
            || ("–".to_owned(), "–".to_owned()),
            |(n, r)| (n.name(), format!("{:.1} %", r.mean_success_factor * 100.0)),
        );
        let _ = writeln!(
            s,
            "| normal {} {}k | {}k | **{:.1} %** | [{:.1}, {:.1}] | {name} | {sf} |",
            spec.cell,
            antagonist_episodes / 1000,
            spec.thesis_episodes / 1000,
            r.mean_success_factor * 100.0,
            r.mean_ci95[0] * 100.0,
            r.mean_ci95[1] * 100.0,
        );
    }
    s.push_str("\n![UED heatmaps](heatmaps_ued.png)\n\n![box plots](boxplot.png)\n\n");
    s.push_str("Per agent: `eval/NAME/summary.md` (cells with intervals, collision and timeout counts) and `agents/NAME/` (the training run; for UED agents a UED run with its curriculum in `metrics.csv`).\n");
    let path = out.join("report.md");
    crate::fsutil::write_file(&path, s.as_bytes())?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn budgets_map_episodes_to_steps() {
        let specs = agents(1.0);
        assert_eq!(specs.len(), 15);
        assert_eq!(steps_per_episode(EnvPreset::ENV_2_2), 90.0);
        let s22 = specs
            .iter()
            .find(|s| s.cell.size() == 2 && s.thesis_episodes == 50_000)
            .unwrap();
        assert_eq!(
            s22.kind,
            AgentKind::Normal {
                env_steps: 4_500_000
            }
        );
        assert_eq!(s22.name(), "normal-2.2-50k");
        assert_eq!(
            agents(0.01)[0].kind,
            AgentKind::Normal { env_steps: 19_688 }
        );
        // The UED agents come after every antagonist they need.
        let first_ued = specs
            .iter()
            .position(|s| matches!(s.kind, AgentKind::Ued { .. }));
        assert_eq!(first_ued, Some(6));
        let u = &specs[7];
        assert_eq!(u.name(), "ued-1.1-15k-antagonist-50k");
        assert_eq!(
            u.kind,
            AgentKind::Ued {
                antagonist_episodes: 50_000,
                episodes: 15_000
            }
        );
    }
}
