//! Running a curriculum: the agents, the outer loop, `metrics.csv`, level samples,
//! checkpoints and resume.
//!
//! A run directory holds `ued.json` (the whole config), `protagonist/` and, for methods
//! with one, `antagonist/` (ordinary training runs), the generator's state, `metrics.csv`
//! (one row per outer iteration), `levels/` (a sample of the proposed levels) and, copied
//! at every checkpoint, the protagonist's `config.json` and `policy.safetensors`, so the
//! directory loads in `eval` and the app like any trained policy.
//!
//! Budgets count every env step of every agent, evaluation episodes included, and the
//! antagonist's pre-training for the thesis method (section 5.2 compares at equal cost).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use super::accel::Accel;
use super::config::UedConfig;
use super::dr::DomainRandomisation;
use super::metrics::UedRow;
use super::paired::Paired;
use super::params::LevelParams;
use super::plr::Plr;
use super::score::LevelScore;
use super::sfl::Sfl;
use super::thesis::ThesisCurriculum;
use super::{Feedback, LevelGenerator, Method, Step};
use crate::agent::checkpoint::{POLICY_FILES, RUN_FILES, read_config};
use crate::agent::{Budget, Control, RunConfig, Trainer};
use crate::csvlog::CsvLog;
use crate::eval::{EvalOptions, fly_levels};
use crate::fsutil::{copy_files, read_json, write_json};
use crate::sim::{Level, LevelSource, SimRng, derive_seed, rng_from_seed};

pub const UED_CONFIG_FILE: &str = "ued.json";
const STATE_FILE: &str = "ued_state.json";
pub const UED_METRICS_FILE: &str = "metrics.csv";
pub const LEVELS_DIR: &str = "levels";
const PROTAGONIST_DIR: &str = "protagonist";
const ANTAGONIST_DIR: &str = "antagonist";

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct RunState {
    iteration: u64,
    /// Env steps of evaluation episodes (the thesis method's E_val).
    eval_steps: u64,
    rng: SimRng,
    elapsed_s: f64,
}

pub struct UedRun {
    config: UedConfig,
    dir: PathBuf,
    protagonist: Trainer,
    antagonist: Option<Trainer>,
    generator: Box<dyn LevelGenerator>,
    state: RunState,
    metrics: CsvLog<UedRow>,
}

fn build_generator(config: &UedConfig, rng: &mut SimRng) -> Result<Box<dyn LevelGenerator>> {
    let (ranges, base, envs) = (config.ranges, config.sim.clone(), config.train.envs);
    Ok(match config.method {
        Method::Thesis => Box::new(ThesisCurriculum::new(config.thesis, ranges, base, envs)),
        Method::Dr => Box::new(DomainRandomisation::new(ranges, base, envs)),
        Method::Plr => Box::new(Plr::new(config.plr, ranges, base, envs)),
        Method::Accel => Box::new(Accel::new(config.plr, config.accel, ranges, base, envs)),
        Method::Paired => Box::new(Paired::new(config.paired, ranges, base, envs, rng)?),
        Method::Sfl => Box::new(Sfl::new(config.sfl, ranges, base, envs)),
    })
}

impl UedRun {
    /// A fresh run in `dir`.
    pub fn new(config: UedConfig, dir: &Path) -> Result<UedRun> {
        config.validate()?;
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        let mut rng = rng_from_seed(derive_seed(config.seed, 0x0ED));
        let antagonist = match (config.method, &config.antagonist) {
            (Method::Thesis, Some(from)) => {
                let pre = read_config(from)
                    .with_context(|| format!("cannot load the antagonist in {}", from.display()))?;
                if pre.observation_layout != config.sim.observation_layout()
                    || pre.action_count != config.sim.action_set.len()
                {
                    bail!(
                        "the antagonist in {} observes `{}` with {} actions, but this run's agents observe `{}` with {}",
                        from.display(),
                        pre.observation_layout,
                        pre.action_count,
                        config.sim.observation_layout(),
                        config.sim.action_set.len()
                    );
                }
                // The thesis's antagonist joins the run as a copy of its training run.
                let to = dir.join(ANTAGONIST_DIR);
                copy_files(from, &to, &RUN_FILES)?;
                Some(Trainer::resume(&to)?)
            }
            (Method::Paired, _) => {
                let run = RunConfig::new(
                    derive_seed(config.seed, 2),
                    LevelSource::Generated,
                    config.sim.clone(),
                    config.train.clone(),
                );
                Some(Trainer::new(run, &dir.join(ANTAGONIST_DIR))?)
            }
            _ => None,
        };
        let run = RunConfig::new(
            derive_seed(config.seed, 1),
            LevelSource::Generated,
            config.sim.clone(),
            config.train.clone(),
        );
        let protagonist = Trainer::new(run, &dir.join(PROTAGONIST_DIR))?;
        let generator = build_generator(&config, &mut rng)?;
        write_json(&dir.join(UED_CONFIG_FILE), &config)?;
        let mut run = UedRun {
            metrics: CsvLog::open(&dir.join(UED_METRICS_FILE), None)?,
            config,
            dir: dir.to_path_buf(),
            protagonist,
            antagonist,
            generator,
            state: RunState {
                iteration: 0,
                eval_steps: 0,
                rng,
                elapsed_s: 0.0,
            },
        };
        run.checkpoint()?;
        Ok(run)
    }

    /// Whether `dir` holds a run that [`UedRun::resume`] can continue.
    pub fn has_checkpoint(dir: &Path) -> bool {
        dir.join(UED_CONFIG_FILE).exists() && dir.join(STATE_FILE).exists()
    }

    /// Continues the run in `dir` from its last checkpoint.
    pub fn resume(dir: &Path) -> Result<UedRun> {
        let config: UedConfig = read_json(&dir.join(UED_CONFIG_FILE))?;
        config.validate()?;
        let state: RunState = read_json(&dir.join(STATE_FILE))?;
        let protagonist = Trainer::resume(&dir.join(PROTAGONIST_DIR))?;
        let antagonist = if config.method.has_antagonist() {
            Some(Trainer::resume(&dir.join(ANTAGONIST_DIR))?)
        } else {
            None
        };
        let mut scratch = rng_from_seed(0);
        let mut generator = build_generator(&config, &mut scratch)?;
        generator.load(dir)?;
        Ok(UedRun {
            metrics: CsvLog::open(&dir.join(UED_METRICS_FILE), Some(state.iteration))?,
            config,
            dir: dir.to_path_buf(),
            protagonist,
            antagonist,
            generator,
            state,
        })
    }

    pub fn config(&self) -> &UedConfig {
        &self.config
    }

    pub fn iteration(&self) -> u64 {
        self.state.iteration
    }

    /// Every agent's env steps so far.
    pub fn env_steps(&self) -> u64 {
        self.protagonist.env_steps()
            + self.antagonist.as_ref().map_or(0, Trainer::env_steps)
            + self.state.eval_steps
    }

    pub fn protagonist(&self) -> &Trainer {
        &self.protagonist
    }

    /// Runs outer iterations until `budget` is spent (env steps of all agents, protagonist
    /// episodes, wall time) or `observer` stops it, then checkpoints. The observer also sees
    /// the protagonist, to take a copy of its policy.
    pub fn run(
        &mut self,
        budget: Budget,
        observer: &mut dyn FnMut(&UedRow, &Step, &Trainer) -> Control,
    ) -> Result<UedRow> {
        let start = Instant::now();
        let elapsed_before = self.state.elapsed_s;
        let mut last = UedRow::default();
        // Budgets count every agent's env steps and the protagonist's episodes.
        while !budget.spent(self.env_steps(), self.protagonist.episodes(), start) {
            let (row, step) = self.iterate(|| elapsed_before + start.elapsed().as_secs_f64())?;
            last = row;
            if self
                .state
                .iteration
                .is_multiple_of(self.config.checkpoint_every)
            {
                self.checkpoint()?;
            }
            if observer(&last, &step, &self.protagonist) == Control::Stop {
                break;
            }
        }
        self.state.elapsed_s = elapsed_before + start.elapsed().as_secs_f64();
        self.checkpoint()?;
        Ok(last)
    }

    /// One outer iteration: propose, fly, observe, log.
    fn iterate(&mut self, elapsed: impl Fn() -> f64) -> Result<(UedRow, Step)> {
        let step = self.generator.propose(&mut self.state.rng)?;
        let feedback = self.carry_out(&step)?;
        self.generator
            .observe(&step, &feedback, &mut self.state.rng)?;
        self.state.iteration += 1;
        self.state.elapsed_s = elapsed();
        let row = self.row(&step, &feedback);
        self.metrics.write(&row)?;
        if (self.state.iteration - 1).is_multiple_of(self.config.sample_every) {
            let dir = self.dir.join(LEVELS_DIR);
            std::fs::create_dir_all(&dir)
                .with_context(|| format!("cannot create {}", dir.display()))?;
            let path = dir.join(format!("iteration_{:06}.json", self.state.iteration));
            step.levels()[0]
                .save(&path)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        Ok((row, step))
    }

    fn carry_out(&mut self, step: &Step) -> Result<Feedback> {
        let rollouts = self.config.rollouts_per_cycle();
        match step {
            Step::Rollout { levels, learn } => Ok(Feedback {
                protagonist: cycle(&mut self.protagonist, levels, *learn, rollouts)?,
                ..Feedback::default()
            }),
            Step::Adversarial { levels } => {
                let antagonist = self
                    .antagonist
                    .as_mut()
                    .context("PAIRED needs an antagonist")?;
                let protagonist = cycle(&mut self.protagonist, levels, true, rollouts)?;
                let antagonist = cycle(antagonist, levels, true, rollouts)?;
                let regret = protagonist
                    .iter()
                    .zip(&antagonist)
                    .map(|(p, a)| {
                        let best = a.max_discounted_return.unwrap_or(a.mean_value());
                        best - p.mean_discounted_return().unwrap_or(p.mean_value())
                    })
                    .collect();
                Ok(Feedback {
                    protagonist,
                    antagonist,
                    regret,
                })
            }
            Step::EvaluateThenTrain {
                eval_levels,
                train_levels,
                train_episodes,
            } => self.evaluate_then_train(eval_levels, train_levels, *train_episodes),
        }
    }

    fn evaluate_then_train(
        &mut self,
        eval_levels: &[Level],
        train_levels: &[Level],
        train_episodes: u32,
    ) -> Result<Feedback> {
        let antagonist = self
            .antagonist
            .as_mut()
            .context("the thesis method needs an antagonist")?;
        // Greedy, as the thesis tests its agents (eq. 4.5).
        let options = EvalOptions {
            threads: 1,
            gamma: self.config.train.gamma,
            ..EvalOptions::default()
        };
        let levels: Vec<(String, &Level)> = eval_levels
            .iter()
            .enumerate()
            .map(|(i, l)| (format!("ued {i}"), l))
            .collect();
        let mut per_agent = Vec::with_capacity(2);
        for trainer in [&self.protagonist, &*antagonist] {
            let policy = trainer.policy()?;
            let runs = fly_levels(&self.config.sim, &levels, &options, |s| policy.with_seed(s))?;
            let scores: Vec<LevelScore> = runs
                .iter()
                .map(|run| {
                    let mut score = LevelScore::default();
                    for e in &run.episodes {
                        let success = e.outcome == crate::sim::Outcome::ReachedTarget;
                        score.add_episode(success, e.discounted_return);
                        self.state.eval_steps += u64::from(e.steps);
                    }
                    score
                })
                .collect();
            per_agent.push(scores);
        }
        let antagonist_scores = per_agent.pop().expect("two agents were evaluated");
        let protagonist_scores = per_agent.pop().expect("two agents were evaluated");
        let regret = protagonist_scores
            .iter()
            .zip(&antagonist_scores)
            .map(|(p, a)| {
                a.mean_discounted_return().unwrap_or(0.0)
                    - p.mean_discounted_return().unwrap_or(0.0)
            })
            .collect();
        for trainer in [&mut self.protagonist, antagonist] {
            trainer.set_levels(train_levels)?;
            let target = trainer.episodes() + u64::from(train_episodes);
            let budget = Budget {
                episodes: Some(target),
                ..Budget::default()
            };
            trainer.train(budget, &mut |_: &crate::agent::MetricsRow| {
                Control::Continue
            })?;
        }
        Ok(Feedback {
            protagonist: protagonist_scores,
            antagonist: antagonist_scores,
            regret,
        })
    }

    fn row(&self, step: &Step, feedback: &Feedback) -> UedRow {
        let levels = step.levels();
        let n = levels.len().max(1) as f32;
        let params: Vec<LevelParams> = levels.iter().map(LevelParams::of_level).collect();
        let mean = |f: &dyn Fn(&LevelParams) -> f32| params.iter().map(f).sum::<f32>() / n;
        let size = self.config.sim.object_size;
        let sf = |scores: &[LevelScore]| {
            let mut total = LevelScore::default();
            scores.iter().for_each(|s| total.merge(s));
            total.success_factor().unwrap_or(f32::NAN)
        };
        let stats = self.generator.stats();
        UedRow {
            iteration: self.state.iteration,
            env_steps: self.env_steps(),
            protagonist_env_steps: self.protagonist.env_steps(),
            protagonist_episodes: self.protagonist.episodes(),
            step: step.kind().to_owned(),
            levels: levels.len(),
            width: mean(&|p| p.width),
            height: mean(&|p| p.height),
            obstacles: mean(&|p| p.obstacles as f32),
            density: mean(&|p| p.density(size)),
            regret: if feedback.regret.is_empty() {
                0.0
            } else {
                feedback.regret.iter().sum::<f32>() / feedback.regret.len() as f32
            },
            protagonist_sf: sf(&feedback.protagonist),
            antagonist_sf: if feedback.antagonist.is_empty() {
                f32::NAN
            } else {
                sf(&feedback.antagonist)
            },
            buffer_size: stats.buffer_size,
            buffer_mean_score: stats.buffer_mean_score,
            elapsed_s: self.state.elapsed_s as f32,
        }
    }

    /// Checkpoints every part and exports the protagonist's policy to the run directory.
    fn checkpoint(&mut self) -> Result<()> {
        self.protagonist.save()?;
        if let Some(a) = &self.antagonist {
            a.save()?;
        }
        self.generator.save(&self.dir)?;
        write_json(&self.dir.join(STATE_FILE), &self.state)?;
        copy_files(self.protagonist.dir(), &self.dir, &POLICY_FILES)
    }
}

/// One cycle of `trainer` on `levels`; the scores merged per level, with every env that
/// finished no episode in the whole cycle counted as stalled.
fn cycle(
    trainer: &mut Trainer,
    levels: &[Level],
    learn: bool,
    rollouts: usize,
) -> Result<Vec<LevelScore>> {
    trainer.set_levels(levels)?;
    let mut per_env: Vec<LevelScore> = Vec::new();
    for _ in 0..rollouts {
        let (_, record) = trainer.rollout(learn)?;
        let scores = LevelScore::per_env(&record);
        per_env.resize(scores.len(), LevelScore::default());
        for (total, s) in per_env.iter_mut().zip(&scores) {
            total.merge(s);
        }
    }
    let mut per_level = vec![LevelScore::default(); levels.len()];
    for (i, mut s) in per_env.into_iter().enumerate() {
        s.stalled = u32::from(s.episodes == 0);
        per_level[i % levels.len()].merge(&s);
    }
    Ok(per_level)
}
