//! Running a curriculum: the agents, the outer loop, `metrics.csv`, level samples,
//! checkpoints and resume.
//!
//! A run directory holds `ued.json` (the whole config), `protagonist/` and, for methods
//! with one, `antagonist/` (ordinary training runs), the generator's state, `metrics.csv`
//! (one row per outer iteration), `levels/` (a sample of the proposed levels) and, copied
//! at every checkpoint, the protagonist's `config.json` and `policy.safetensors`, so the
//! directory loads in `eval` and the app like any trained policy.
//!
//! Budgets count the protagonist's env steps, or with [`BudgetCounts::All`] (the thesis
//! method's default) every agent's, evaluation episodes and the thesis antagonist's
//! pre-training included (section 5.2 compares at equal cost). A run stops at the first
//! whole iteration past its budget, which for the rollout methods is the same step count
//! (cycles cost the same); the thesis method's long training phase stops at the budget
//! itself and carries on from there when the run is resumed with more.

use std::path::{Path, PathBuf};
use std::sync::mpsc::Receiver;
use std::time::Instant;

use crate::error::{Context, LearnError, Result};
use serde::{Deserialize, Serialize};

use super::accel::Accel;
use super::config::UedConfig;
use super::dr::DomainRandomisation;
use super::metrics::UedRow;
use super::paired::{Paired, regret};
use super::params::LevelParams;
use super::plr::Plr;
use super::score::{CycleScorer, LevelScore};
use super::sfl::Sfl;
use super::submission::{BufferView, Submission};
use super::thesis::ThesisCurriculum;
use super::{BudgetCounts, Feedback, LevelGenerator, Method, Step};
use crate::agent::checkpoint::{POLICY_FILES, RUN_FILES, read_config};
use crate::agent::{Budget, Control, RunConfig, Trainer};
use crate::csvlog::CsvLog;
use crate::eval::{EvalOptionsDraft, fly_levels};
use crate::fsutil::{copy_files, read_json, write_json};
use quadseek_sim::FileError;
use quadseek_sim::{ConditionsConfig, Level, LevelSource, SimRng, derive_seed, rng_from_seed};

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
    /// The thesis method's iteration whose training the budget cut short.
    #[serde(default)]
    training: Option<PendingTraining>,
}

/// An iteration of the thesis method between its evaluation (observed by the curriculum)
/// and the end of both agents' training, which is when its metrics row is written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct PendingTraining {
    step: Step,
    feedback: Feedback,
    /// The episode counts the protagonist and the antagonist train to.
    targets: [u64; 2],
}

pub struct UedRun {
    config: UedConfig,
    dir: PathBuf,
    protagonist: Trainer,
    antagonist: Option<Trainer>,
    generator: Box<dyn LevelGenerator>,
    state: RunState,
    metrics: CsvLog<UedRow>,
    /// Levels sent in while the run goes ([`UedRun::accept_submissions`]).
    inbox: Option<Receiver<Submission>>,
}

fn build_generator(config: &UedConfig, rng: &mut SimRng) -> Result<Box<dyn LevelGenerator>> {
    let (ranges, base, envs) = (config.ranges, config.sim.clone(), config.train.envs);
    Ok(match config.method {
        Method::Thesis => Box::new(ThesisCurriculum::new(config.thesis, ranges, base, envs)),
        Method::Dr => Box::new(DomainRandomisation::new(ranges, config.dr, base, envs)),
        Method::Plr => Box::new(Plr::new(config.plr, ranges, base, envs)),
        Method::Accel => Box::new(Accel::new(config.plr, config.accel, ranges, base, envs)),
        Method::Paired => Box::new(Paired::new(config.paired, ranges, base, envs, rng)?),
        Method::Sfl => Box::new(Sfl::new(config.sfl, ranges, base, envs)),
    })
}

impl UedRun {
    /// A fresh run in `dir`.
    pub fn new(config: UedConfig, dir: &Path) -> Result<UedRun> {
        std::fs::create_dir_all(dir).map_err(FileError::of("create", dir))?;
        let mut rng = rng_from_seed(derive_seed(config.seed, 0x0ED));
        let antagonist = match (config.method, &config.antagonist) {
            (Method::Thesis, Some(from)) => {
                let pre = read_config(from)
                    .with_context(|| format!("cannot load the antagonist in {}", from.display()))?;
                if pre.observation_layout() != config.sim.observation_layout()
                    || pre.action_count() != config.sim.action_width()
                {
                    return Err(LearnError::Checkpoint(format!(
                        "the antagonist in {} observes `{}` with {} actions, but this run's agents observe `{}` with {}",
                        from.display(),
                        pre.observation_layout(),
                        pre.action_count(),
                        config.sim.observation_layout(),
                        config.sim.action_width()
                    )));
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
                )?;
                Some(Trainer::new(run, &dir.join(ANTAGONIST_DIR))?)
            }
            _ => None,
        };
        let run = RunConfig::new(
            derive_seed(config.seed, 1),
            LevelSource::Generated,
            config.sim.clone(),
            config.train.clone(),
        )?;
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
                training: None,
            },
            inbox: None,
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
            inbox: None,
        })
    }

    /// Takes the levels sent on `inbox` into the curriculum, each at the start of the
    /// next iteration ([`LevelGenerator::submit`]); refused, saying why, for a method that
    /// keeps no levels ([`Method::keeps_levels`]).
    pub fn accept_submissions(&mut self, inbox: Receiver<Submission>) -> Result<()> {
        if let Some(reason) = self.config.method.no_buffer_reason() {
            return Err(LearnError::Usage(reason.to_string()));
        }
        self.inbox = Some(inbox);
        Ok(())
    }

    /// The curriculum's buffer, its `top` best levels listed; `None` without one.
    pub fn buffer_view(&self, top: usize) -> Option<BufferView> {
        self.generator.buffer_view(top)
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

    /// The env steps the budget counts ([`UedConfig::budget_counts`]).
    pub fn budget_steps(&self) -> u64 {
        match self.config.budget_counts {
            BudgetCounts::Protagonist => self.protagonist.env_steps(),
            BudgetCounts::All => self.env_steps(),
        }
    }

    /// What is left of `budget`'s env steps.
    fn steps_left(&self, budget: &Budget) -> Option<u64> {
        budget
            .steps_cap()
            .map(|cap| cap.saturating_sub(self.budget_steps()))
    }

    pub fn protagonist(&self) -> &Trainer {
        &self.protagonist
    }

    /// Runs outer iterations until `budget` is spent (the env steps it counts, protagonist
    /// episodes, wall time), `observer` stops it or Ctrl-C asks to ([`crate::interrupt`]),
    /// then checkpoints. The observer also sees the run, to take a copy of the
    /// protagonist's policy or a look at the buffer.
    pub fn run(
        &mut self,
        budget: Budget,
        observer: &mut dyn FnMut(&UedRow, &Step, &UedRun) -> Control,
    ) -> Result<UedRow> {
        let _deferral = crate::interrupt::defer();
        let start = Instant::now();
        let elapsed_before = self.state.elapsed_s;
        let mut last = UedRow::default();
        while !budget.spent(self.budget_steps(), self.protagonist.episodes(), start) {
            let elapsed = || elapsed_before + start.elapsed().as_secs_f64();
            let Some((row, step)) = self.iterate(&budget, start, elapsed)? else {
                break;
            };
            last = row;
            if self
                .state
                .iteration
                .is_multiple_of(self.config.checkpoint_every)
            {
                self.checkpoint()?;
            }
            if observer(&last, &step, self) == Control::Stop || crate::interrupt::requested() {
                break;
            }
        }
        self.state.elapsed_s = elapsed_before + start.elapsed().as_secs_f64();
        self.checkpoint()?;
        Ok(last)
    }

    /// One outer iteration: propose, fly, observe, log; `None` when the budget ran out
    /// inside the thesis method's training, which the next call goes on with.
    fn iterate(
        &mut self,
        budget: &Budget,
        start: Instant,
        elapsed: impl Fn() -> f64,
    ) -> Result<Option<(UedRow, Step)>> {
        if self.state.training.is_none() {
            if let Some(inbox) = &self.inbox {
                for submission in inbox.try_iter() {
                    self.generator.submit(submission)?;
                }
            }
            let step = self.generator.propose(&mut self.state.rng)?;
            let feedback = self.carry_out(&step)?;
            self.generator
                .observe(&step, &feedback, &mut self.state.rng)?;
            let Step::EvaluateThenTrain { train_episodes, .. } = step else {
                return self.finish(step, &feedback, elapsed()).map(Some);
            };
            let episodes = u64::from(train_episodes);
            let antagonist = self.antagonist.as_ref().map_or(0, Trainer::episodes);
            self.state.training = Some(PendingTraining {
                step,
                feedback,
                targets: [
                    self.protagonist.episodes() + episodes,
                    antagonist + episodes,
                ],
            });
        }
        if !self.train_pending(budget, start)? {
            return Ok(None);
        }
        let pending = self.state.training.take().expect("training was pending");
        self.finish(pending.step, &pending.feedback, elapsed())
            .map(Some)
    }

    /// Counts the iteration, writes its metrics row and now and then a sample level.
    fn finish(&mut self, step: Step, feedback: &Feedback, elapsed: f64) -> Result<(UedRow, Step)> {
        self.state.iteration += 1;
        self.state.elapsed_s = elapsed;
        let row = self.row(&step, feedback);
        self.metrics.write(&row)?;
        if (self.state.iteration - 1).is_multiple_of(self.config.sample_every) {
            let dir = self.dir.join(LEVELS_DIR);
            std::fs::create_dir_all(&dir).map_err(FileError::of("create", &dir))?;
            let path = dir.join(format!("iteration_{:06}.json", self.state.iteration));
            step.levels()[0]
                .save(&path)
                .map_err(FileError::of("write", &path))?;
        }
        Ok((row, step))
    }

    /// The thesis method's training phase: each agent trains on the step's training
    /// levels up to its episode target, the protagonist first, stopping where `budget`
    /// runs out. Returns whether both reached their targets.
    fn train_pending(&mut self, budget: &Budget, start: Instant) -> Result<bool> {
        let mut left = self.steps_left(budget);
        let pending = self.state.training.as_ref().expect("training is pending");
        let antagonist = self
            .antagonist
            .as_mut()
            .ok_or_else(|| LearnError::Usage("the thesis method needs an antagonist".into()))?;
        for (i, trainer) in [&mut self.protagonist, antagonist].into_iter().enumerate() {
            let target = pending.targets[i];
            if trainer.episodes() >= target {
                continue;
            }
            let counts = i == 0 || self.config.budget_counts == BudgetCounts::All;
            let before = trainer.env_steps();
            let limit = Budget {
                episodes: Some(target),
                env_steps: left.filter(|_| counts).map(|l| before + l),
                max_minutes: budget
                    .max_minutes
                    .map(|m| m - start.elapsed().as_secs_f64() / 60.0),
            };
            trainer.train(limit, &mut |_: &crate::agent::MetricsRow| Control::Continue)?;
            if counts {
                left = left.map(|l| l.saturating_sub(trainer.env_steps() - before));
            }
            if trainer.episodes() < target {
                return Ok(false);
            }
        }
        Ok(true)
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
                    .ok_or_else(|| LearnError::Usage("PAIRED needs an antagonist".into()))?;
                let protagonist = cycle(&mut self.protagonist, levels, true, rollouts)?;
                let antagonist = cycle(antagonist, levels, true, rollouts)?;
                let regret = protagonist
                    .iter()
                    .zip(&antagonist)
                    .map(|(p, a)| regret(p, a))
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
                ..
            } => {
                let feedback = self.evaluate(eval_levels)?;
                // Neither agent acts again before its training, so both go on the
                // training levels now.
                self.protagonist.set_levels(train_levels)?;
                self.antagonist
                    .as_mut()
                    .ok_or_else(|| {
                        LearnError::Usage("the thesis method needs an antagonist".into())
                    })?
                    .set_levels(train_levels)?;
                Ok(feedback)
            }
        }
    }

    /// The thesis method's evaluation: both agents fly each level once, greedily.
    fn evaluate(&mut self, eval_levels: &[Level]) -> Result<Feedback> {
        let antagonist = self
            .antagonist
            .as_ref()
            .ok_or_else(|| LearnError::Usage("the thesis method needs an antagonist".into()))?;
        // Greedy, as the thesis tests its agents (eq. 4.5); the same on any thread count.
        let options = EvalOptionsDraft {
            threads: self.config.train.threads,
            gamma: self.config.train.gamma,
            ..EvalOptionsDraft::default()
        }
        .build()?;
        let levels: Vec<(String, &Level)> = eval_levels
            .iter()
            .enumerate()
            .map(|(i, l)| (format!("ued {i}"), l))
            .collect();
        let mut per_agent = Vec::with_capacity(2);
        for trainer in [&self.protagonist, antagonist] {
            let policy = trainer.policy()?;
            let runs = fly_levels(&self.config.sim, &levels, &options, |s| policy.with_seed(s))?;
            let scores: Vec<LevelScore> = runs
                .iter()
                .map(|run| {
                    let mut score = LevelScore::default();
                    for e in &run.episodes {
                        let success = e.outcome == quadseek_sim::Outcome::ReachedTarget;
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
        let size = self.config.sim.object_size();
        let sf = |scores: &[LevelScore]| {
            let mut total = LevelScore::default();
            scores.iter().for_each(|s| total.merge(s));
            total.success_factor().unwrap_or(f32::NAN)
        };
        let flown: Vec<ConditionsConfig> = levels
            .iter()
            .map(|l| {
                // Every level was validated for the run's sim when it was loaded.
                l.config_for(&self.config.sim)
                    .map_or(*self.config.sim.conditions(), |c| *c.conditions())
            })
            .collect();
        let condition = |f: &dyn Fn(&ConditionsConfig) -> f32| flown.iter().map(f).sum::<f32>() / n;
        let stats = self.generator.stats();
        UedRow {
            iteration: self.state.iteration,
            env_steps: self.env_steps(),
            protagonist_env_steps: self.protagonist.env_steps(),
            protagonist_episodes: self.protagonist.episodes(),
            step: step.kind(),
            levels: levels.len(),
            width: mean(&|p| p.width),
            height: mean(&|p| p.height),
            obstacles: mean(&|p| p.obstacles as f32),
            density: mean(&|p| p.density(size)),
            wind: condition(&|c| c.wind_mean_x.hypot(c.wind_mean_y)),
            turbulence: condition(&|c| c.wind_turbulence),
            lidar_noise: condition(&|c| c.lidar_noise),
            latency: condition(&|c| c.observation_latency as f32),
            obstacle_motion: condition(&|c| c.obstacle_motion),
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

/// One cycle of `trainer` on `levels`, scored per level.
fn cycle(
    trainer: &mut Trainer,
    levels: &[Level],
    learn: bool,
    rollouts: usize,
) -> Result<Vec<LevelScore>> {
    trainer.set_levels(levels)?;
    let mut scorer = CycleScorer::new(trainer.run_config().train().envs);
    for _ in 0..rollouts {
        let (_, record) = trainer.rollout(learn)?;
        scorer.add(&record);
    }
    Ok(scorer.per_level(levels.len()))
}
