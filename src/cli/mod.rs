//! The command line. Every subcommand is a thin layer over the library.

mod agent_args;
mod bench;
mod eval;
mod experiment;
mod level;
mod render;
mod rerun_args;
mod sim_args;
mod train;
mod ued;

use std::process::ExitCode;

use anyhow::Result;
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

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
    let demo = std::path::Path::new(DEMO_POLICY);
    if demo.is_dir() {
        app.policy_path = DEMO_POLICY.to_owned();
    }
    quadseek::app::window::run(app)
}

/// A small policy trained on the whole grid, shipped so the app has one to fly at once.
const DEMO_POLICY: &str = "assets/policies/ppo_grid";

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
