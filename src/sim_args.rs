//! The simulation flags every sim command takes: a grid preset plus overrides.

use std::marker::PhantomData;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::builder::PossibleValuesParser;
use clap::{Arg, ArgAction, ArgMatches, Args, FromArgMatches};

use quadseek_sim::config::{Base, Kind, Overrides, PARAMS, Param, Section, Value};
use quadseek_sim::{EnvPreset, LevelSource, SimConfig, SimConfigDraft};

/// A grid cell, or the whole grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EnvChoice {
    Cell(EnvPreset),
    Grid,
}

impl std::str::FromStr for EnvChoice {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s == "grid" {
            Ok(EnvChoice::Grid)
        } else {
            s.parse().map(EnvChoice::Cell)
        }
    }
}

impl EnvChoice {
    /// Where a run on this choice gets its levels.
    pub fn source(self) -> LevelSource {
        match self {
            EnvChoice::Cell(_) => LevelSource::Generated,
            EnvChoice::Grid => LevelSource::Grid,
        }
    }

    /// The cell whose size and density fill the config (env 2.2 stands for the grid's
    /// per-episode cells).
    pub fn preset(self) -> EnvPreset {
        match self {
            EnvChoice::Cell(p) => p,
            EnvChoice::Grid => EnvPreset::ENV_2_2,
        }
    }
}

#[derive(Args, Debug, Clone)]
pub struct SimArgs {
    /// Test-grid cell `SIZE.DENSITY`: sizes 1-3 = 250×200, 400×320, 800×640; densities
    /// 1-3 ≈ 4 %, 6 %, 7.5 % of the area covered. `grid` (training only): every episode in
    /// a cell drawn uniformly from all nine.
    #[arg(long, default_value = "2.2", value_name = "CELL")]
    pub env: EnvChoice,
    /// A TOML or JSON simulation config; flags given here override it.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    #[command(flatten)]
    pub params: ParamFlags,
}

impl SimArgs {
    /// The config of a command that runs one cell: `grid` is refused.
    pub fn single_config(&self) -> Result<SimConfig> {
        if self.env == EnvChoice::Grid {
            anyhow::bail!(
                "`--env grid` is for training; this command needs one cell such as `2.2`"
            );
        }
        self.config()
    }

    /// The validated config these flags describe.
    pub fn config(&self) -> Result<SimConfig> {
        let file = match &self.config {
            Some(path) => Some(SimConfig::load(path)?),
            None => None,
        };
        self.config_over(file)
    }

    /// The validated config of these flags over `base` (a `--config` file's), or over the
    /// preset's cell without one.
    pub fn config_over(&self, base: Option<SimConfig>) -> Result<SimConfig> {
        let base = match base {
            Some(config) => Base::Config(config.draft()),
            None => Base::preset(self.env.preset()),
        };
        self.params
            .overrides
            .over(base)
            .context("invalid simulation parameters")
    }
}

/// Which simulation parameters a command takes as flags.
pub trait ParamSelection {
    fn covers(p: &Param) -> bool;
}

/// Every parameter: the commands that make levels as well as fly them.
#[derive(Debug, Clone, Default)]
pub struct AllParams;

impl ParamSelection for AllParams {
    fn covers(_: &Param) -> bool {
        true
    }
}

/// Everything but level generation: `eval`'s, whose levels come from the grid or files.
#[derive(Debug, Clone, Default)]
pub struct FlightParams;

impl ParamSelection for FlightParams {
    fn covers(p: &Param) -> bool {
        p.section != Section::Generator
    }
}

/// A flag for every simulation parameter of `S`, made from the simulation's one list of
/// them (`quadseek_sim::config::PARAMS`): `--lidar-range` for `lidar_range`, with its help.
#[derive(Debug, Clone, Default)]
pub struct ParamFlags<S = AllParams> {
    overrides: Overrides,
    selection: PhantomData<S>,
}

impl<S: ParamSelection> ParamFlags<S> {
    /// Whether the parameter `key` was given.
    pub fn has(&self, key: &str) -> bool {
        self.overrides.has(key)
    }

    /// The values given.
    pub fn overrides(&self) -> &Overrides {
        &self.overrides
    }

    fn selected() -> impl Iterator<Item = &'static Param> {
        PARAMS.iter().filter(|p| S::covers(p))
    }

    fn arg(p: &Param) -> Arg {
        let arg = Arg::new(p.key).long(p.flag());
        let default = p.get(&SimConfigDraft::default());
        match p.kind {
            Kind::Switch { .. } => arg.action(ArgAction::SetTrue).help(p.help),
            _ => {
                let help = match p.section {
                    Section::Generator if ["width", "height", "obstacles"].contains(&p.key) => {
                        format!("{} [default: the cell's]", p.help)
                    }
                    _ => format!("{} [default: {default}]", p.help),
                };
                let arg = arg
                    .action(ArgAction::Set)
                    .value_name(p.key.to_uppercase())
                    .help(help);
                match p.kind {
                    Kind::Text { names, .. } if !names().is_empty() => {
                        arg.value_parser(PossibleValuesParser::new(names()))
                    }
                    _ => arg,
                }
            }
        }
    }
}

impl<S: ParamSelection + Default> FromArgMatches for ParamFlags<S> {
    fn from_arg_matches(matches: &ArgMatches) -> Result<Self, clap::Error> {
        let mut flags = ParamFlags::default();
        flags.update_from_arg_matches(matches)?;
        Ok(flags)
    }

    fn update_from_arg_matches(&mut self, matches: &ArgMatches) -> Result<(), clap::Error> {
        for p in Self::selected() {
            let value = match p.kind {
                Kind::Switch { .. } => matches.get_flag(p.key).then_some(Value::Bool(true)),
                _ => matches
                    .get_one::<String>(p.key)
                    .map(|text| Value::Text(text.clone())),
            };
            if let Some(value) = value {
                self.overrides
                    .set(p.key, value)
                    .map_err(|e| clap::Error::raw(clap::error::ErrorKind::InvalidValue, e))?;
            }
        }
        Ok(())
    }
}

impl<S: ParamSelection + Default> Args for ParamFlags<S> {
    fn augment_args(cmd: clap::Command) -> clap::Command {
        cmd.args(Self::selected().map(Self::arg))
    }

    fn augment_args_for_update(cmd: clap::Command) -> clap::Command {
        Self::augment_args(cmd)
    }
}

/// A run's budget: whatever is reached first ends it (10 M env steps when none is given).
#[derive(Args, Debug, Clone, Copy)]
pub struct BudgetArgs {
    /// Budget in environment steps (for curricula: the protagonist's, or every agent's
    /// with `--budget-counts all`, the thesis method's default).
    #[arg(long)]
    pub env_steps: Option<u64>,
    /// Budget in finished (protagonist) episodes: the thesis's E_tot.
    #[arg(long)]
    pub episodes: Option<u64>,
    /// Stop after this many minutes of wall time (with a final checkpoint).
    #[arg(long)]
    pub max_minutes: Option<f64>,
}

impl BudgetArgs {
    pub fn budget(&self) -> quadseek_learn::agent::Budget {
        quadseek_learn::agent::Budget {
            env_steps: self.env_steps,
            episodes: self.episodes,
            max_minutes: self.max_minutes,
        }
    }
}
