//! `quadseek experiment thesis|ued`: a whole protocol in one command, the thesis's or the
//! comparison of the UED methods.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use indicatif::ProgressBar;
use quadseek_sim::config::StateType;
use quadseek_sim::{Dynamics, Reward, SimConfig};

use quadseek_learn::agent::{Algorithm, Recurrent};
use quadseek_learn::error::LearnError;
use quadseek_learn::eval::THESIS_LEVELS_PER_CELL;
use quadseek_learn::experiment::thesis::{Progress, agents};
use quadseek_learn::experiment::ued::UedProgress;
use quadseek_learn::experiment::{ThesisExperiment, UedExperiment, run_thesis, run_ued_comparison};
use quadseek_learn::run_dir::{Existing, RunDir, Sharing};
use quadseek_learn::ued::Method;
use quadseek_learn::ued::params::Families;
use quadseek_telemetry::Telemetry;
use quadseek_telemetry::error::TelemetryError;

use super::rerun_args::RerunArgs;

#[derive(Subcommand, Debug)]
pub enum ExperimentCommand {
    /// Section 5.1.1: normal agents trained at env 1.1, 2.2 and 3.3 for the thesis's 35k
    /// and 50k episodes (mapped to env steps), UED agents with them as antagonists, every
    /// agent evaluated on the grid, one report.md.
    Thesis(ThesisArgs),
    /// The six UED methods (thesis, dr, paired, plr, accel, sfl) at the same env-step budget,
    /// every protagonist on the grid and the level suite, several seeds, one report.md.
    Ued(UedArgs),
}

/// Where an experiment writes, and what to do with what is there.
#[derive(Args, Debug)]
pub struct ExperimentOut {
    /// Output folder: missing or empty, unless --resume or --force.
    #[arg(long)]
    pub out: PathBuf,
    /// Continue the experiment in OUT (or start it there): finished runs are kept,
    /// interrupted ones go on from their last checkpoint.
    #[arg(long, conflicts_with = "force")]
    pub resume: bool,
    /// Replace what OUT holds: the old contents are moved aside, and deleted once this
    /// experiment's report is written.
    #[arg(long)]
    pub force: bool,
}

impl ExperimentOut {
    /// Claims OUT; `resume` is how to continue this experiment after an interruption.
    fn claim(&self, sharing: Sharing, resume: &str) -> Result<RunDir> {
        if self.resume {
            quadseek_learn::interrupt::set_continue_with(resume.to_owned());
            std::fs::create_dir_all(&self.out)
                .with_context(|| format!("cannot create {}", self.out.display()))?;
            Ok(RunDir::claim(&self.out, Existing::Continue, sharing)?)
        } else {
            super::claim_out(&self.out, self.force, sharing, Some(resume))
        }
    }
}

/// The command line that continues this invocation: its own arguments with `--resume`.
fn resume_command() -> String {
    let mut args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--force")
        .collect();
    if !args.iter().any(|a| a == "--resume") {
        args.push("--resume".to_owned());
    }
    format!("quadseek {}", args.join(" "))
}

/// The experiment's error, or, where Ctrl-C stopped it, how to continue.
fn or_stopped(error: anyhow::Error) -> anyhow::Error {
    if super::was_interrupted(&error) {
        super::stopped(&resume_command())
    } else {
        error
    }
}

#[derive(Args, Debug)]
pub struct UedArgs {
    #[command(flatten)]
    pub out: ExperimentOut,
    /// Multiplies the budget of 20 M env steps per method and seed.
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    #[arg(long, default_value_t = 3)]
    pub seeds: u32,
    /// The methods to train, comma-separated (default: all six). With --resume, finished
    /// runs in OUT are kept and runs another invocation is training are left to it, so
    /// processes sharing OUT (each given --resume) divide the work; the report covers the
    /// methods of the invocation that writes it.
    #[arg(long, value_delimiter = ',', default_values_t = Method::ALL)]
    pub methods: Vec<Method>,
    /// The agents' algorithm: ppo or a2c.
    #[arg(long, default_value = "ppo")]
    pub algo: Algorithm,
    /// The protagonists' networks, comma-separated, each trained by every method and
    /// reported side by side: `feedforward` (the MLP) or a recurrent core, `gru:UNITS`.
    #[arg(long, value_delimiter = ',', default_value = "feedforward", value_parser = parse_agent)]
    pub agents: Vec<Option<Recurrent>>,
    /// Feasible levels per grid cell of the final evaluation.
    #[arg(long, default_value_t = THESIS_LEVELS_PER_CELL)]
    pub levels_per_cell: u32,
    /// The hand-designed level suite.
    #[arg(long, default_value = "assets/levels")]
    pub levels: PathBuf,
    /// Hand-designed levels kept out of every tuning decision, flown greedily and
    /// reported apart.
    #[arg(long, default_value = "assets/levels_held_out")]
    pub held_out_levels: PathBuf,
    /// Also fly every suite level this many times with sampled actions (0: only the
    /// greedy episode); the report then gets a sampled column and table.
    #[arg(long, default_value_t = 0)]
    pub suite_sampled: u32,
    /// Levels drawn from the training ranges on which every protagonist is flown greedily
    /// at each 5 % of its budget; the best checkpoint is also evaluated, as "selected"
    /// (default: as many as the grid's 450).
    #[arg(long, default_value_t = 450, value_parser = clap::value_parser!(u32).range(1..))]
    pub validation_levels: u32,
    /// The level families every method trains on, comma-separated (squares, walls, rooms,
    /// traps, maze); each is drawn equally often.
    #[arg(long, default_value = "squares")]
    pub families: Families,
    /// The reward every protagonist trains with: thesis, progress, sparse, geodesic,
    /// geodesic_progress, geodesic_slack or geodesic_clock (evaluation counts success only).
    #[arg(long, default_value = "thesis")]
    pub reward: Reward,
    /// The airframe every protagonist flies, and the oracle and the planner beside them:
    /// kinematic (the thesis's point) or quadrotor.
    #[arg(long, default_value = "kinematic")]
    pub dynamics: Dynamics,
    /// What every protagonist observes (`quadseek train --help` lists the states; the map
    /// agent is lidar_map_waypoint).
    #[arg(long, default_value_t = SimConfig::default().sensors().state)]
    pub state: StateType,
    /// Every method designs the conditions with its levels (`quadseek ued
    /// --design-conditions`), within bounds past every named condition.
    #[arg(long)]
    pub design_conditions: bool,
    /// Every policy is also flown on N levels and conditions sampled from the whole space
    /// the named conditions span,
    /// the worst 10 % and 1 % reported as CVaR (`quadseek eval --cvar N`; 0: not flown).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub cvar: usize,
    /// Every policy also flies the held-out conditions grid (`quadseek eval
    /// --conditions-grid`), reported per condition.
    #[arg(long)]
    pub conditions_grid: bool,
    /// Worker threads of each training run and of the evaluations (default: one per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Only these runs, comma-separated, named as in OUT/runs (`dr-s0`, `plr-gru32-s1`):
    /// trained, evaluated and reported alone. A finished run's evaluations already in OUT
    /// are read back, not flown again, so runs trained elsewhere and copied into OUT (as
    /// `python -m quadseek.ray experiment-ued` does) get their report with `--resume`.
    #[arg(long, value_delimiter = ',', value_name = "RUNS")]
    pub only: Vec<String>,
    #[command(flatten)]
    pub rerun: RerunArgs,
}

#[derive(Args, Debug)]
pub struct ThesisArgs {
    #[command(flatten)]
    pub out: ExperimentOut,
    /// Multiplies every training budget (0.1 for a quick run).
    #[arg(long, default_value_t = 1.0)]
    pub scale: f64,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Training algorithm of the agents.
    #[arg(long, default_value = "ppo")]
    pub algo: Algorithm,
    /// Feasible levels per grid cell.
    #[arg(long, default_value_t = THESIS_LEVELS_PER_CELL)]
    pub levels_per_cell: u32,
    /// Worker threads of each training run and of the evaluations (default: one per core).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    #[command(flatten)]
    pub rerun: RerunArgs,
}

pub fn run(command: ExperimentCommand) -> Result<()> {
    match command {
        ExperimentCommand::Thesis(args) => thesis(args),
        ExperimentCommand::Ued(args) => ued(args),
    }
}

impl UedArgs {
    /// The experiment these flags describe.
    pub fn experiment(&self) -> UedExperiment {
        UedExperiment {
            out: self.out.out.clone(),
            scale: self.scale,
            seeds: self.seeds,
            methods: unique(&self.methods),
            algorithm: self.algo,
            agents: unique(&self.agents),
            levels_per_cell: self.levels_per_cell,
            suite: self.levels.clone(),
            held_out_levels: self.held_out_levels.clone(),
            suite_sampled: self.suite_sampled,
            validation_levels: self.validation_levels as usize,
            families: self.families,
            reward: self.reward,
            dynamics: self.dynamics,
            state: self.state,
            design_conditions: self.design_conditions,
            cvar_levels: self.cvar,
            conditions_grid: self.conditions_grid,
            threads: self.threads,
            only: self.only.clone(),
        }
    }
}

fn ued(args: UedArgs) -> Result<()> {
    // Shared: invocations given --resume divide the runs, each locking the one it trains.
    let mut claim = args.out.claim(Sharing::Shared, &resume_command())?;
    let mut telemetry = args
        .rerun
        .open(&format!("experiment ued {}", args.out.out.display()))?;
    let experiment = args.experiment();
    let runs = match experiment.only.len() {
        0 => u64::from(args.seeds) * (experiment.methods.len() * experiment.agents.len()) as u64,
        only => only as u64,
    };
    let bar = super::progress_bar(Some(runs), " runs");
    let mut current = String::new();
    let report = run_ued_comparison(&experiment, &mut |p| match p {
        UedProgress::Started { arm, seed, .. } => {
            current = format!("{arm} seed {seed}");
            bar.set_message(current.clone());
        }
        UedProgress::Waiting { arm: method, seed } => {
            bar.set_message(format!(
                "{method} seed {seed}: waiting for the other invocation that trains it"
            ));
        }
        UedProgress::Iteration(row) => {
            if let Some(t) = &mut telemetry {
                warn(t.ued_row(Some(&current.replace(' ', "_")), row, None));
            }
            bar.set_message(format!(
                "{current}: {:.1} M steps, {:.0}×{:.0}, {:.1} obstacles",
                row.env_steps as f64 / 1e6,
                row.width,
                row.height,
                row.obstacles
            ));
        }
        UedProgress::Finished {
            arm: method,
            seed,
            mean_success_factor,
        } => {
            bar.inc(1);
            bar.println(format!(
                "{method} seed {seed}: mean success factor {mean_success_factor:.3} over the grid"
            ));
        }
    });
    finish(report, &bar, &mut telemetry, &experiment.out, &mut claim)
}

/// What both experiments do once their protocol returned: the figures to the recording,
/// the report's path printed, the output folder committed.
fn finish(
    report: Result<PathBuf, LearnError>,
    bar: &ProgressBar,
    telemetry: &mut Option<Telemetry>,
    out: &Path,
    claim: &mut RunDir,
) -> Result<()> {
    let report = report.map_err(|e| or_stopped(e.into()))?;
    bar.finish_and_clear();
    if let Some(t) = telemetry {
        t.experiment(out)?;
    }
    println!("wrote {}", report.display());
    claim.commit()?;
    Ok(())
}

/// Live rows of an experiment are best effort: a failed write is reported, not fatal.
fn warn(result: Result<(), TelemetryError>) {
    if let Err(e) = result {
        eprintln!(
            "warning: rerun logging failed: {}",
            quadseek_sim::error::describe(&e)
        );
    }
}

fn thesis(args: ThesisArgs) -> Result<()> {
    let mut claim = args.out.claim(Sharing::Exclusive, &resume_command())?;
    let mut telemetry = args
        .rerun
        .open(&format!("experiment thesis {}", args.out.out.display()))?;
    let experiment = ThesisExperiment {
        out: args.out.out,
        scale: args.scale,
        seed: args.seed,
        algorithm: args.algo,
        levels_per_cell: args.levels_per_cell,
        threads: args.threads,
    };
    let count = if args.scale > 0.0 {
        agents(args.scale).len()
    } else {
        0
    };
    let bar = super::progress_bar(Some(count as u64), " agents");
    let mut name = String::new();
    let report = run_thesis(&experiment, &mut |p| match p {
        Progress::Training { index, agent, .. } => {
            bar.set_position(index as u64);
            name = agent.name();
            bar.set_message(name.clone());
        }
        Progress::Update(row) => {
            if let Some(t) = &mut telemetry {
                warn(t.train_row(Some(&name), row));
            }
            bar.set_message(format!("{name}: {:.2} M steps", row.env_steps as f64 / 1e6));
        }
        Progress::Curriculum(row) => {
            if let Some(t) = &mut telemetry {
                warn(t.ued_row(Some(&name), row, None));
            }
            bar.set_message(format!(
                "{name}: {} episodes, {:.0}×{:.0} with {:.0} obstacles",
                row.protagonist_episodes, row.width, row.height, row.obstacles
            ));
        }
        Progress::Evaluated {
            agent,
            mean_success_factor,
        } => {
            bar.println(format!(
                "{}: mean success factor {:.3} over the grid",
                agent.name(),
                mean_success_factor
            ));
        }
    });
    finish(report, &bar, &mut telemetry, &experiment.out, &mut claim)
}

/// `methods` in their order, each once (`--methods dr,dr` compares DR once).
/// `items` in order, each once.
fn unique<T: PartialEq + Copy>(items: &[T]) -> Vec<T> {
    let mut out: Vec<T> = Vec::with_capacity(items.len());
    for &m in items {
        if !out.contains(&m) {
            out.push(m);
        }
    }
    out
}

/// `--agents`' values: `feedforward`, or a recurrent core such as `gru:64`.
fn parse_agent(s: &str) -> Result<Option<Recurrent>, String> {
    match s {
        "feedforward" => Ok(None),
        _ => s
            .parse()
            .map(Some)
            .map_err(|e| format!("{e}, or `feedforward`")),
    }
}
