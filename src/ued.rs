//! `quadseek ued`: train a protagonist on a curriculum.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;

use quadseek_learn::agent::{Algorithm, Control, TrainConfigDraft};
use quadseek_learn::run_dir::Sharing;
use quadseek_learn::ued::accel::AccelStart;
use quadseek_learn::ued::dr::DrParams;
use quadseek_learn::ued::level_buffer::ScoreFunction;
use quadseek_learn::ued::params::{Families, ParamRanges};
use quadseek_learn::ued::plr::ExploratoryUpdates;
use quadseek_learn::ued::{BudgetCounts, Method, UedConfig, UedConfigDraft, UedRow, UedRun};
use quadseek_telemetry::UedLog;

use super::agent_args::{AgentArgs, set};
use super::rerun_args::RerunArgs;
use super::sim_args::{BudgetArgs, SimArgs};

/// `--buffer-size`: a number of levels, or scaled to the budget.
#[derive(Clone, Copy, Debug)]
pub enum BufferSize {
    Levels(usize),
    Scaled,
}

impl std::str::FromStr for BufferSize {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "scaled" => Ok(BufferSize::Scaled),
            _ => s.parse().map(BufferSize::Levels).map_err(|_| {
                format!("buffer size: expected a number of levels or `scaled`, got `{s}`")
            }),
        }
    }
}

#[derive(Args, Debug)]
pub struct UedArgs {
    /// thesis, dr, paired, plr, accel or sfl.
    #[arg(long, required_unless_present = "resume")]
    pub method: Option<Method>,
    /// The thesis method's pre-trained antagonist (a `train` run directory).
    #[arg(long, value_name = "DIR")]
    pub antagonist: Option<PathBuf>,
    /// The budget; the thesis antagonist's pre-training counts towards --env-steps.
    #[command(flatten)]
    pub budget: BudgetArgs,
    /// Whose env steps --env-steps counts: protagonist (the references', the default
    /// but for the thesis method) or all (every agent's, the thesis's equal cost).
    #[arg(long)]
    pub budget_counts: Option<BudgetCounts>,
    #[command(flatten)]
    pub rerun: RerunArgs,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output directory: missing or empty, unless --force.
    #[arg(long, required_unless_present = "resume")]
    pub out: Option<PathBuf>,
    /// Replace what --out holds: the old contents are moved aside, and deleted once this
    /// run finishes.
    #[arg(long, conflicts_with = "resume")]
    pub force: bool,
    /// Continue the run in DIR from its last checkpoint.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["method", "out"])]
    pub resume: Option<PathBuf>,
    /// The agents' algorithm: ppo or a2c.
    #[arg(long, default_value = "ppo")]
    pub algo: Algorithm,
    /// Every agent's hyperparameters (protagonist, antagonist; the thesis method's
    /// pre-trained antagonist keeps its own).
    #[command(flatten)]
    pub agent: AgentArgs,
    /// Steps each env flies a proposed level before the next proposal.
    #[arg(long, default_value_t = 256)]
    pub cycle_steps: usize,
    /// Maximum obstacle density of generated levels (all methods).
    #[arg(long, default_value_t = ParamRanges::default().max_density)]
    pub density_max: f32,
    /// DR: widen the density range in N steps up to --density-max as the protagonist
    /// succeeds, as Aerial Gym's obstacle curriculum does (two steps up over 70 % success in
    /// a window of episodes, one down under 60 %); 0 draws from the whole range throughout.
    #[arg(long, value_name = "N", default_value_t = DrParams::default().widen_levels)]
    pub widen_levels: u32,
    /// The level families generated (all methods), comma-separated: squares (Algorithm 9),
    /// walls, rooms, traps, maze; each drawn equally often.
    #[arg(long, default_value = "squares")]
    pub families: Families,
    /// Every method designs the conditions with its levels (wind, gusts, kicks, sensor
    /// noise, observation latency, obstacle motion): within the --dr-* bounds where any is
    /// given, else within bounds that reach past every named condition of `eval
    /// --conditions` (the quadrotor's airframe then drawn every episode too).
    #[arg(long)]
    pub design_conditions: bool,
    /// Thesis: success factor that lets difficulty grow (SF).
    #[arg(long)]
    pub sf: Option<f32>,
    /// Thesis: training episodes per level and iteration (E_train).
    #[arg(long)]
    pub e_train: Option<u32>,
    /// Thesis: evaluation episodes (a fresh level each) per agent and iteration (E_val).
    #[arg(long)]
    pub e_val: Option<u32>,
    /// Thesis: median regret at or above which difficulty drops (REGRET).
    #[arg(long)]
    pub regret: Option<f32>,
    /// Thesis: iterations at one difficulty before its shape changes.
    #[arg(long)]
    pub tries: Option<u32>,
    /// Thesis: smallest and largest growth factor of width and height.
    #[arg(long)]
    pub increase_min: Option<f32>,
    #[arg(long)]
    pub increase_max: Option<f32>,
    /// PLR/ACCEL: level buffer capacity, a number (default 4000, the references') or
    /// `scaled`: JaxUED's share of the levels proposed over --env-steps (BENCHMARKS.md).
    #[arg(long)]
    pub buffer_size: Option<BufferSize>,
    /// PLR/ACCEL: probability of replaying from the buffer.
    #[arg(long)]
    pub replay_prob: Option<f32>,
    /// PLR/ACCEL: rank temperature β.
    #[arg(long)]
    pub temperature: Option<f32>,
    /// PLR/ACCEL: staleness mixing ρ.
    #[arg(long)]
    pub staleness: Option<f32>,
    /// PLR/ACCEL: fraction of the buffer filled before replay (and learning) starts.
    #[arg(long)]
    pub min_fill: Option<f32>,
    /// PLR/ACCEL: level score, pvl (positive value loss), maxmc or learnability.
    #[arg(long)]
    pub score: Option<ScoreFunction>,
    /// PLR/ACCEL/SFL: envs flying each proposed (SFL: scored) level together.
    #[arg(long)]
    pub envs_per_level: Option<usize>,
    /// PLR/ACCEL: which scored-only levels are also learned from: none (PLR⊥), fresh
    /// (the random ones) or all (fresh and ACCEL's edits, plain PLR).
    #[arg(long)]
    pub exploratory_updates: Option<ExploratoryUpdates>,
    /// SFL: random levels scored at each refresh.
    #[arg(long)]
    pub scored_levels: Option<usize>,
    /// SFL: the most learnable levels kept.
    #[arg(long)]
    pub keep: Option<usize>,
    /// SFL: training iterations between refreshes.
    #[arg(long)]
    pub refresh_every: Option<u32>,
    /// SFL: fraction of each training batch drawn from the kept levels.
    #[arg(long)]
    pub sampled_fraction: Option<f32>,
    /// ACCEL: edits per replayed level.
    #[arg(long)]
    pub num_edits: Option<u32>,
    /// ACCEL, with --design-conditions: its fresh levels' conditions, calm (the edits add
    /// them, the paper's simple start) or drawn from the whole space as DR's are [default: calm]
    #[arg(long, value_name = "calm|drawn")]
    pub accel_start: Option<AccelStart>,
    #[command(flatten)]
    pub sim: SimArgs,
}

impl UedArgs {
    fn config(&self, method: Method) -> Result<UedConfig> {
        let mut c = UedConfigDraft::new(method, self.seed);
        c.sim = self.sim.config()?;
        if self.design_conditions {
            c.design_conditions()?;
        }
        let mut train = TrainConfigDraft::defaults_for(self.algo, c.sim.rules().actions);
        self.agent.apply(&mut train);
        c.train = train.build()?;
        c.cycle_steps = self.cycle_steps;
        c.ranges.max_density = self.density_max;
        c.ranges.families = self.families;
        c.dr.widen_levels = self.widen_levels;
        c.antagonist = self.antagonist.clone();
        set(&mut c.budget_counts, self.budget_counts);
        let t = &mut c.thesis;
        set(&mut t.target_sf, self.sf);
        set(&mut t.train_episodes, self.e_train);
        set(&mut t.eval_episodes, self.e_val);
        set(&mut t.regret_threshold, self.regret);
        set(&mut t.tries, self.tries);
        set(&mut t.increase_min, self.increase_min);
        set(&mut t.increase_max, self.increase_max);
        let p = &mut c.plr;
        match self.buffer_size {
            Some(BufferSize::Levels(n)) => p.capacity = n,
            Some(BufferSize::Scaled) => {
                let steps = self
                    .budget
                    .env_steps
                    .context("--buffer-size scaled sizes the buffer for --env-steps; give both")?;
                p.capacity = p.capacity_for_budget(steps, c.train.envs, c.cycle_steps);
            }
            None => {}
        }
        set(&mut p.replay_prob, self.replay_prob);
        set(&mut p.temperature, self.temperature);
        set(&mut p.staleness, self.staleness);
        set(&mut p.min_fill, self.min_fill);
        set(&mut p.score, self.score);
        set(&mut p.envs_per_level, self.envs_per_level);
        set(&mut p.exploratory_updates, self.exploratory_updates);
        let f = &mut c.sfl;
        set(&mut f.envs_per_level, self.envs_per_level);
        set(&mut f.scored_levels, self.scored_levels);
        set(&mut f.keep, self.keep);
        set(&mut f.refresh_every, self.refresh_every);
        set(&mut f.sampled_fraction, self.sampled_fraction);
        set(&mut c.accel.num_edits, self.num_edits);
        set(&mut c.accel.start, self.accel_start);
        Ok(c.build()?)
    }
}

pub fn run(args: UedArgs) -> Result<()> {
    let name = args
        .out
        .as_ref()
        .or(args.resume.as_ref())
        .map_or("ued".to_owned(), |d| format!("ued {}", d.display()));
    let (mut claim, mut run) = match (&args.resume, args.method, &args.out) {
        (Some(dir), ..) => {
            let resume = format!("quadseek ued --resume {}", dir.display());
            (
                super::claim_to_continue(dir, &resume)?,
                UedRun::resume(dir)?,
            )
        }
        (None, Some(method), Some(out)) => {
            let config = args.config(method)?;
            let resume = format!("quadseek ued --resume {}", out.display());
            let claim = super::claim_out(out, args.force, Sharing::Exclusive, Some(&resume))?;
            (claim, UedRun::new(config, out)?)
        }
        _ => bail!("give --method and --out for a new run, or --resume DIR"),
    };
    let telemetry = args.rerun.open(&name)?;
    let budget = args.budget.budget();
    let bar = super::progress_bar(budget.env_steps, "");
    let counts = run.config().budget_counts;
    let mut log = telemetry.map(|t| {
        UedLog::new(
            t,
            run.config(),
            run.protagonist(),
            args.rerun.rerun_episode_every,
        )
    });
    let mut observer = |row: &UedRow, step: &quadseek_learn::ued::Step, run: &UedRun| {
        if let Some(log) = &mut log {
            log.iteration(row, step, run.protagonist());
        }
        bar.set_position(row.budget_steps(counts));
        bar.set_message(format!(
            "it {} | {:.0}×{:.0}, {:.1} obstacles | SF {:.2} | regret {:.1}",
            row.iteration, row.width, row.height, row.obstacles, row.protagonist_sf, row.regret
        ));
        Control::Continue
    };
    let last = run.run(budget, &mut observer)?;
    if let Some(log) = &mut log {
        log.finish();
    }
    bar.finish_and_clear();
    if quadseek_learn::interrupt::requested() {
        return Err(super::stopped(&format!(
            "quadseek ued --resume {}",
            claim.path().display()
        )));
    }
    claim.commit()?;
    println!(
        "{}: {} iterations, {} env steps; last level {:.0}×{:.0} with {:.1} obstacles",
        run.config().method,
        last.iteration,
        last.env_steps,
        last.width,
        last.height,
        last.obstacles
    );
    Ok(())
}
