//! The command line. Every subcommand is a thin layer over the library.

mod agent_args;
mod bench;
mod eval;
mod experiment;
mod level;
mod render;
mod rerun_args;
mod sim_args;
mod structure_args;
mod train;
mod ued;

use std::path::Path;
use std::process::ExitCode;

use anyhow::Result;
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use quadseek::interrupt::Interrupted;
use quadseek::run_dir::{ClaimError, Existing, RunDir, Sharing};

/// A 2D quadrotor that learns to seek a target among obstacles, and the machinery to
/// design its training levels.
#[derive(Parser, Debug)]
#[command(name = "quadseek", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Throughput benchmarks.
    #[command(subcommand)]
    Bench(bench::BenchCommand),
    /// Generate and check level files.
    #[command(subcommand)]
    Level(level::LevelCommand),
    /// Train an agent (A2C, PPO or DQN).
    Train(Box<train::TrainArgs>),
    /// Train a protagonist on a curriculum (UED): thesis, dr, paired, plr, accel or sfl.
    Ued(Box<ued::UedArgs>),
    /// Redraw a run's learning curve from its metrics.csv.
    Curve(train::CurveArgs),
    /// Evaluate a policy on the thesis grid or on level files, or compare evaluations.
    Eval(Box<eval::EvalArgs>),
    /// Whole experimental protocols: train, evaluate on the grid, report.
    #[command(subcommand)]
    Experiment(experiment::ExperimentCommand),
    /// Draw a level (and a policy flying it, and optionally the app's panels) to a PNG,
    /// offscreen: no window or GPU needed.
    Render(Box<render::RenderArgs>),
    /// Regenerate the README's screenshots.
    Screenshots(render::ScreenshotsArgs),
}

/// The sandbox window, on env 2.2 with the bundled policy ready to load.
fn open_window() -> Result<()> {
    use quadseek::app::{Sandbox, SandboxApp};
    let mut app = SandboxApp::new(Sandbox::new(quadseek::sim::SimConfig::default(), 0)?);
    match quadseek::app::bundled::bundled_policy_dir() {
        Ok(dir) => app.policy_path = dir.display().to_string(),
        Err(e) => eprintln!("warning: the bundled policy is not available: {e:#}"),
    }
    quadseek::app::window::run(app)
}

pub fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        None => {
            open_window()?;
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Render(args)) => {
            render::run(*args)?;
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Screenshots(args)) => {
            render::screenshots(args)?;
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Bench(command)) => {
            bench::run(command)?;
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Level(command)) => level::run(command),
        Some(Command::Train(args)) => {
            train::run(*args)?;
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Eval(args)) => {
            eval::run(*args)?;
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Experiment(command)) => {
            experiment::run(command)?;
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Ued(args)) => {
            ued::run(*args)?;
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Curve(args)) => {
            train::curve(&args)?;
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// A progress bar over `total` (a spinner when unknown), `unit` after the counts.
fn progress_bar(total: Option<u64>, unit: &str) -> ProgressBar {
    let bar = match total {
        Some(total) => ProgressBar::new(total),
        None => ProgressBar::new_spinner(),
    };
    let template =
        format!("{{elapsed_precise}} [{{bar:30}}] {{human_pos}}/{{human_len}}{unit} {{msg}}");
    bar.set_style(
        ProgressStyle::with_template(&template)
            .expect("a valid template")
            .progress_chars("=> "),
    );
    bar
}

/// Claims the folder `out` a command writes ([`quadseek::run_dir`]). A folder that holds
/// files is refused unless `force` (then replaced), with the flags that resolve it in the
/// message: `resume`, where the command can continue a run, is how to continue this one
/// (also what a Ctrl-C says).
fn claim_out(out: &Path, force: bool, sharing: Sharing, resume: Option<&str>) -> Result<RunDir> {
    if let Some(resume) = resume {
        quadseek::interrupt::set_continue_with(resume.to_owned());
    }
    let existing = if force {
        Existing::Replace
    } else {
        Existing::Refuse
    };
    let claim = RunDir::claim(out, existing, sharing).map_err(|e| match e {
        ClaimError::NotEmpty { .. } => match resume {
            Some(resume) => anyhow::anyhow!(
                "{e}: continue it with `{resume}`, replace it with `--force`, or choose another --out"
            ),
            None => anyhow::anyhow!("{e}: replace it with `--force` or choose another --out"),
        },
        e => e.into(),
    })?;
    if let Some(aside) = claim.replaced() {
        eprintln!(
            "--force: the old contents of {} are kept in {} until this run finishes",
            out.display(),
            aside.display()
        );
    }
    Ok(claim)
}

/// Claims a run folder that the command continues (`--resume DIR`); `resume` is how to
/// continue it again (what a Ctrl-C says).
fn claim_to_continue(dir: &Path, resume: &str) -> Result<RunDir> {
    quadseek::interrupt::set_continue_with(resume.to_owned());
    Ok(RunDir::claim(dir, Existing::Continue, Sharing::Exclusive)?)
}

/// Whether Ctrl-C stopped the command (its error then says how to go on).
pub fn was_interrupted(error: &anyhow::Error) -> bool {
    error.chain().any(|e| e.is::<Interrupted>())
}

/// The error of a command whose training Ctrl-C stopped after its checkpoint: how to go on.
fn stopped(continue_with: &str) -> anyhow::Error {
    anyhow::Error::new(Interrupted).context(format!(
        "stopped by Ctrl-C after writing a checkpoint; continue with `{continue_with}`"
    ))
}
