//! `quadseek level gen|check`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};

use quadseek_sim::config::DEFAULT_OBJECT_SIZE;
use quadseek_sim::level::{Feasibility, Verdict, check, feasible_with, generate_structured};
use quadseek_sim::{Level, derive_seed};

use super::sim_args::SimArgs;

#[derive(Subcommand, Debug)]
pub enum LevelCommand {
    /// Draw a random level (Algorithm 9, or a structured family's) and write it as JSON.
    Gen(GenArgs),
    /// Validate a level file and run the A* feasibility check: prints `feasible` (exit 0),
    /// `infeasible` (exit 3) or, where it cannot tell, `undecided` (exit 4); a bad file is
    /// an error (exit 2).
    Check(CheckArgs),
}

#[derive(Args, Debug)]
pub struct GenArgs {
    #[command(flatten)]
    pub sim: SimArgs,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output file (stdout if absent).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Redraw (up to 100 times) until the A* check finds a path.
    #[arg(long)]
    pub feasible: bool,
}

#[derive(Args, Debug)]
pub struct CheckArgs {
    pub file: PathBuf,
    /// Side of the drone and the target.
    #[arg(long, default_value_t = DEFAULT_OBJECT_SIZE)]
    pub object_size: f32,
}

const FEASIBLE_TRIES: u64 = 100;

pub fn run(command: LevelCommand) -> Result<ExitCode> {
    match command {
        LevelCommand::Gen(args) => {
            let config = args.sim.single_config()?;
            let params = Feasibility::for_object_size(config.object_size());
            let generate = |seed| generate_structured(config.generator(), seed);
            let mut level = generate(args.seed)?;
            if args.feasible {
                let mut draw = 0;
                while !feasible_with(&level, &params) {
                    draw += 1;
                    if draw == FEASIBLE_TRIES {
                        bail!("no feasible level in {FEASIBLE_TRIES} draws: lower the density");
                    }
                    level = generate(derive_seed(args.seed, draw))?;
                }
            }
            match &args.out {
                Some(path) => {
                    level
                        .save(path)
                        .with_context(|| format!("cannot write {}", path.display()))?;
                    eprintln!(
                        "wrote {}: {}×{}, {} obstacles ({:.1} % covered)",
                        path.display(),
                        level.width(),
                        level.height(),
                        level.obstacles().len(),
                        100.0 * level.density()
                    );
                }
                None => println!("{}", level.to_json()),
            }
            Ok(ExitCode::SUCCESS)
        }
        LevelCommand::Check(args) => {
            let level = Level::load(&args.file, args.object_size)?;
            let params = Feasibility::for_object_size(args.object_size);
            match check(&level, &params) {
                Verdict::Feasible(_) => {
                    println!("feasible");
                    Ok(ExitCode::SUCCESS)
                }
                Verdict::Infeasible => {
                    println!("infeasible");
                    Ok(ExitCode::from(3))
                }
                Verdict::Undecided(why) => {
                    println!("undecided: {}", why.reason());
                    Ok(ExitCode::from(4))
                }
            }
        }
    }
}
