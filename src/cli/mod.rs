//! The command line. Every subcommand is a thin layer over the library.

mod bench;
mod level;
mod sim_args;
mod train;

use std::process::ExitCode;

use anyhow::Result;
use clap::{CommandFactory, Parser, Subcommand};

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
    /// Redraw a run's learning curve from its metrics.csv.
    Curve(train::CurveArgs),
}

pub fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        None => {
            // Reserved for the interactive app; until it lands, say how to use the CLI.
            Cli::command().print_help()?;
            println!("\nThe interactive app is not part of this build yet; use a subcommand.");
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
        Some(Command::Curve(args)) => {
            train::curve(&args)?;
            Ok(ExitCode::SUCCESS)
        }
    }
}
