//! `quadseek train`: one training run, with a progress bar, a final greedy evaluation and
//! a learning-curve plot.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use clap::Args;
use indicatif::ProgressBar;

use quadseek_learn::agent::checkpoint::{CHECKPOINT_FILE, RUN_FILES};
use quadseek_learn::agent::{
    Algorithm, Budget, Control, MetricsRow, RunConfig, TrainConfig, Trainer,
};
use quadseek_learn::eval::report::{LEARNING_CURVE_FILE, draw_learning_curve};
use quadseek_learn::eval::{EvalOptions, evaluate_fresh, evaluate_grid, thesis_grid};
use quadseek_learn::run_dir::Sharing;
use quadseek_sim::{Actions, Level, LevelSource};

use quadseek_telemetry::{Logged, TrainLog};

use super::agent_args::{AgentArgs, set};
use super::rerun_args::RerunArgs;
use super::sim_args::{BudgetArgs, SimArgs};

#[derive(Args, Debug)]
pub struct TrainArgs {
    #[command(flatten)]
    pub sim: SimArgs,
    /// a2c (the thesis's), ppo or dqn.
    #[arg(long, default_value = "ppo")]
    pub algo: Algorithm,
    #[command(flatten)]
    pub budget: BudgetArgs,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[command(flatten)]
    pub agent: AgentArgs,
    /// Updates between checkpoints.
    #[arg(long)]
    pub checkpoint_every: Option<u64>,
    /// Output directory: missing or empty, unless --force.
    #[arg(long, required_unless_present = "resume")]
    pub out: Option<PathBuf>,
    /// Replace what --out holds: the old contents are moved aside, and deleted once this
    /// run finishes.
    #[arg(long)]
    pub force: bool,
    /// Continue the run in DIR from its last checkpoint (into --out if given, else in place).
    #[arg(long, value_name = "DIR")]
    pub resume: Option<PathBuf>,
    /// Train on this level file only (instead of random levels of `--env`).
    #[arg(long, value_name = "FILE", conflicts_with = "resume")]
    pub level: Option<PathBuf>,
    /// Greedy evaluation episodes after training (per grid cell with `--env grid`);
    /// default 200, or the resumed run's own.
    #[arg(long)]
    pub eval_episodes: Option<u32>,
    #[command(flatten)]
    pub rerun: RerunArgs,
}

impl TrainArgs {
    /// The training flags over the defaults for the env's `actions`.
    fn train_config(&self, actions: Actions) -> Result<TrainConfig> {
        let mut t = quadseek_learn::agent::TrainConfigDraft::defaults_for(self.algo, actions);
        self.agent.apply(&mut t);
        set(&mut t.checkpoint_every, self.checkpoint_every);
        Ok(t.build()?)
    }
}

/// Trains as `args` say; `on_update` sees every metrics row and may stop the run early,
/// which then ends checkpointed and evaluated as if its budget were spent.
pub fn run(args: TrainArgs, on_update: &mut dyn FnMut(&MetricsRow) -> Control) -> Result<()> {
    let name = args
        .out
        .as_ref()
        .or(args.resume.as_ref())
        .map_or("train".to_owned(), |d| format!("train {}", d.display()));
    let dir = args
        .out
        .clone()
        .or(args.resume.clone())
        .expect("clap requires --out without --resume");
    // A new run's config is checked before its folder is touched.
    let fresh = match &args.resume {
        Some(_) => None,
        None => {
            let mut sim = args.sim.config()?;
            let env = match &args.level {
                Some(path) => {
                    let level = Level::load(path, sim.object_size())?;
                    // The file's own conditions become the run's, where the flags leave
                    // their defaults.
                    sim = level.config_for(&sim)?;
                    LevelSource::Level(level)
                }
                None => args.sim.env.source(),
            };
            let train = args.train_config(sim.rules().actions)?;
            Some(RunConfig::new(args.seed, env, sim, train)?.with_eval_episodes(args.eval_episodes))
        }
    };
    let resume = format!("quadseek train --resume {}", dir.display());
    let mut claim = match &args.resume {
        Some(from) if *from == dir => super::claim_to_continue(&dir, &resume)?,
        _ => super::claim_out(&dir, args.force, Sharing::Exclusive, Some(&resume))?,
    };
    let telemetry = args.rerun.open(&name)?;
    let mut trainer = match fresh {
        Some(run) => Trainer::new(run, &dir)?,
        None => {
            let from = args
                .resume
                .as_ref()
                .expect("without a new config, a run resumes");
            if dir != *from {
                copy_run(from, &dir)?;
            }
            Trainer::resume(&dir)?
        }
    };
    let budget = args.budget.budget();
    let bar = progress_bar(budget, trainer.env_steps());
    let progress = |row: &MetricsRow| {
        bar.set_position(row.env_steps);
        bar.set_message(format!(
            "SF {:.2} | return {:.1} | {:.0} steps/s",
            row.success_factor, row.mean_return, row.steps_per_s
        ));
        on_update(row)
    };
    let mut log = telemetry.map(|t| {
        TrainLog::new(
            t,
            trainer.run_config(),
            args.rerun.rerun_episode_every,
            trainer.episodes(),
        )
    });
    let mut observer = Logged {
        inner: progress,
        log: log.as_mut(),
    };
    let last = trainer.train(budget, &mut observer)?;
    if let Some(log) = &mut log {
        log.finish();
    }
    bar.finish_and_clear();
    if quadseek_learn::interrupt::requested() {
        return Err(super::stopped(&resume));
    }
    println!(
        "trained: {} updates, {} env steps, {} episodes, {:.0} s; last training SF {:.3}",
        last.update, last.env_steps, last.episodes, last.elapsed_s, last.success_factor
    );

    let curve = dir.join(LEARNING_CURVE_FILE);
    draw_learning_curve(&dir, trainer.run_config(), &curve)?;
    println!("wrote {}", curve.display());

    let episodes = args
        .eval_episodes
        .or(trainer.run_config().eval_episodes())
        .unwrap_or(DEFAULT_EVAL_EPISODES);
    if episodes > 0 {
        greedy_report(&mut trainer, episodes)?;
    }
    claim.commit()?;
    Ok(())
}

const DEFAULT_EVAL_EPISODES: u32 = 200;

#[derive(Args, Debug)]
pub struct CurveArgs {
    /// A training run directory.
    pub run: PathBuf,
    /// Output PNG (default: RUN/learning_curve.png).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn curve(args: &CurveArgs) -> Result<()> {
    let run = quadseek_learn::agent::checkpoint::read_config(&args.run)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| args.run.join(LEARNING_CURVE_FILE));
    draw_learning_curve(&args.run, &run, &out)?;
    println!("wrote {}", out.display());
    Ok(())
}

/// Greedy success on fresh levels (seeds the training never used).
fn greedy_report(trainer: &mut Trainer, episodes: u32) -> Result<()> {
    let run = trainer.run_config().clone();
    let mut policy = trainer.policy()?;
    let seed = quadseek_sim::derive_seed(run.seed(), 0xE7A1);
    match run.env() {
        LevelSource::Level(level) => {
            let mut env = quadseek_sim::Env::from_level(run.sim().clone(), level.clone())?;
            let tally = quadseek_learn::eval::evaluate_env(
                &mut policy,
                &mut env,
                1,
                quadseek_learn::agent::ActionMode::Greedy,
            )?;
            println!(
                "greedy evaluation on the training level: {}",
                if tally.successes == 1 {
                    "reached the target"
                } else {
                    "failed"
                }
            );
            println!("greedy_success_factor: {:.3}", tally.success_factor());
        }
        LevelSource::Generated => {
            let options = EvalOptions::default();
            let tally =
                evaluate_fresh(run.sim(), episodes, seed, &options, |s| policy.with_seed(s))?;
            println!(
                "greedy evaluation on {episodes} fresh feasible levels: {} successes, {} collisions, {} timeouts",
                tally.successes, tally.collisions, tally.timeouts
            );
            println!("greedy_success_factor: {:.3}", tally.success_factor());
        }
        LevelSource::Grid => {
            let grid = thesis_grid(episodes, run.sim().object_size(), seed)?;
            let cells = evaluate_grid(run.sim(), &grid, &EvalOptions::default(), |s| {
                policy.with_seed(s)
            })?;
            let mut sum = 0.0;
            for cell in &cells {
                println!("env {}: {:.3}", cell.preset, cell.tally.success_factor());
                sum += cell.tally.success_factor();
            }
            println!("greedy_success_factor: {:.3}", sum / cells.len() as f64);
        }
    }
    Ok(())
}

fn progress_bar(budget: Budget, done: u64) -> ProgressBar {
    let bar = super::progress_bar(budget.env_steps, "");
    bar.set_position(done);
    bar
}

/// Copies a run's files so that resuming into another directory keeps the original.
fn copy_run(from: &Path, to: &Path) -> Result<()> {
    if !from.join(CHECKPOINT_FILE).exists() {
        bail!("{} holds no checkpoint to resume from", from.display());
    }
    Ok(quadseek_learn::fsutil::copy_files(from, to, &RUN_FILES)?)
}
