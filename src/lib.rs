//! quadseek's command line, the top layer of the workspace: every subcommand is a thin
//! layer over the library crates below it. The binary (`src/main.rs`) and the Python
//! package run it; the subcommands that draw (`render`, `screenshots`, `bench frame`, the
//! window) need the `app` feature.
//!
//! The layers, each a crate that depends only on those before it, so that the compiler
//! keeps them apart:
//! - `quadseek_sim` (`crates/sim`): the deterministic simulation, levels, their
//!   feasibility check, `Env` and `VecEnv`; no GPU and no neural network.
//! - `quadseek_learn` (`crates/learn`): agents on candle, curricula, evaluation,
//!   experiments and their figures.
//! - `quadseek_telemetry` (`crates/telemetry`): run logs for the rerun viewer.
//! - `quadseek_app` (`crates/app`): the interactive sandbox (winit, egui, wgpu) and its
//!   offscreen renders.
//! - this crate, `quadseek`: the command line; beside it, the Python binding (`python/`).

mod agent_args;
mod bench;
mod eval;
mod experiment;
mod level;
#[cfg(feature = "app")]
mod render;
mod rerun_args;
pub mod sim_args;
mod train;
mod ued;

use std::path::Path;
use std::process::ExitCode;

use anyhow::Result;
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use quadseek_learn::agent::{Control, MetricsRow};
use quadseek_learn::interrupt::Interrupted;
use quadseek_learn::run_dir::{ClaimError, Existing, RunDir, Sharing};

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
    #[cfg(feature = "app")]
    Render(Box<render::RenderArgs>),
    /// Regenerate the README's screenshots.
    #[cfg(feature = "app")]
    Screenshots(render::ScreenshotsArgs),
}

/// The sandbox window, on env 2.2 with the bundled policy ready to load.
#[cfg(feature = "app")]
fn open_window() -> Result<()> {
    use quadseek_app::{Sandbox, SandboxApp};
    let mut app = SandboxApp::new(Sandbox::new(quadseek_sim::SimConfig::default(), 0)?);
    match quadseek_app::bundled::bundled_policy_dir() {
        Ok(dir) => app.policy_path = dir.display().to_string(),
        Err(e) => eprintln!("warning: the bundled policy is not available: {e:#}"),
    }
    Ok(quadseek_app::window::run(app)?)
}

#[cfg(not(feature = "app"))]
fn open_window() -> Result<()> {
    anyhow::bail!(
        "this quadseek was built without the `app` feature, so it has no window; name a subcommand (--help lists them)"
    )
}

pub fn run(cli: Cli) -> Result<ExitCode> {
    run_observed(cli, &mut |_| Control::Continue)
}

/// [`run`], with `on_update` seeing every metrics row of `train` (the Python package's
/// per-update callback); it may stop the training early.
pub fn run_observed(
    cli: Cli,
    on_update: &mut dyn FnMut(&MetricsRow) -> Control,
) -> Result<ExitCode> {
    match cli.command {
        None => {
            open_window()?;
            Ok(ExitCode::SUCCESS)
        }
        #[cfg(feature = "app")]
        Some(Command::Render(args)) => {
            render::run(*args)?;
            Ok(ExitCode::SUCCESS)
        }
        #[cfg(feature = "app")]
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
            train::run(*args, on_update)?;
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

/// The runs `quadseek experiment ued ARGS…` would train, named as in its `runs/` folder
/// (the Python package's Ray fan-out gives each its own task).
pub fn ued_run_names(args: &[String]) -> Result<Vec<String>, clap::Error> {
    let argv = ["quadseek", "experiment", "ued"]
        .map(str::to_owned)
        .into_iter()
        .chain(args.iter().cloned());
    match Cli::try_parse_from(argv)?.command {
        Some(Command::Experiment(experiment::ExperimentCommand::Ued(args))) => {
            Ok(args.experiment().run_names())
        }
        _ => unreachable!("parsed as `experiment ued`"),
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

/// Claims the folder `out` a command writes ([`quadseek_learn::run_dir`]). A folder that holds
/// files is refused unless `force` (then replaced), with the flags that resolve it in the
/// message: `resume`, where the command can continue a run, is how to continue this one
/// (also what a Ctrl-C says).
fn claim_out(out: &Path, force: bool, sharing: Sharing, resume: Option<&str>) -> Result<RunDir> {
    if let Some(resume) = resume {
        quadseek_learn::interrupt::set_continue_with(resume.to_owned());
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
    quadseek_learn::interrupt::set_continue_with(resume.to_owned());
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

/// The error and its causes, each said once: a cause already quoted by the message before
/// it (an OS error that its wrapper prints too) is not repeated.
pub fn error_message(error: &anyhow::Error) -> String {
    quadseek_sim::error::describe(error.as_ref())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An error that prints its source and also returns it as its source.
    #[derive(Debug, thiserror::Error)]
    #[error("write failed: {0}")]
    struct Quoting(#[source] std::io::Error);

    #[test]
    fn an_os_error_quoted_by_its_wrapper_is_said_once() {
        let quoted = anyhow::Error::new(Quoting(std::io::Error::from_raw_os_error(28)));
        let text = error_message(&quoted.context("cannot write run/checkpoint.safetensors"));
        assert_eq!(text.matches("os error 28").count(), 1, "{text}");
        let os = std::io::Error::from_raw_os_error(28);
        let plain = anyhow::Error::new(os).context("cannot write run/config.json");
        assert_eq!(
            error_message(&plain),
            "cannot write run/config.json: No space left on device (os error 28)"
        );
    }
}
