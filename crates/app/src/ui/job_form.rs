//! What the Training tab's form says, and the run it describes ([`JobForm::job_spec`]). No
//! egui here: the form is drawn by `training_tab.rs`, and tested without a window.

use std::collections::BTreeSet;
use std::path::PathBuf;

use crate::error::AppError;

use crate::runner::{JobKind, JobSpec};
use quadseek_learn::agent::{Algorithm, Budget, Recurrent, RunConfig, TrainConfigDraft};
use quadseek_learn::ued::{Method, UedConfigDraft};
use quadseek_learn::workers::available_cores;
use quadseek_sim::config::{Base, Overrides, PARAMS, Value};
use quadseek_sim::{EnvPreset, LevelSource, SimConfigDraft};
use quadseek_telemetry::Destination;

/// Why a UED run cannot train the algorithm picked (DQN).
pub const UED_ALGORITHMS: &str =
    "curricula train A2C or PPO agents; pick one of them for a UED run";

/// What the training tab starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunKind {
    Train,
    Ued(Method),
}

/// The training tab's form.
#[derive(Clone, Debug)]
pub struct JobForm {
    pub kind: RunKind,
    pub algorithm: Algorithm,
    /// A recurrent GRU core of `gru_units` units, or a feedforward agent.
    pub recurrent: bool,
    pub gru_units: usize,
    /// A grid cell, or `None` for the whole grid.
    pub env: Option<EnvPreset>,
    /// Budget in millions of env steps.
    pub million_steps: f64,
    pub max_minutes: f64,
    pub seed: u64,
    pub out_dir: String,
    /// The thesis method's pre-trained antagonist (a run directory).
    pub antagonist: String,
    /// Record the run for the rerun viewer, into `rerun_path`.
    pub record: bool,
    pub rerun_path: String,
}

impl Default for JobForm {
    fn default() -> Self {
        JobForm {
            kind: RunKind::Train,
            algorithm: Algorithm::Ppo,
            recurrent: false,
            gru_units: 64,
            env: Some(EnvPreset::ENV_2_2),
            million_steps: 5.0,
            max_minutes: 5.0,
            seed: 0,
            out_dir: "runs/app".to_owned(),
            antagonist: String::new(),
            record: false,
            rerun_path: "runs/app/run.rrd".to_owned(),
        }
    }
}

impl JobForm {
    /// Whether this kind of run trains `algorithm`: a curriculum trains A2C or PPO.
    pub fn offers(&self, algorithm: Algorithm) -> bool {
        algorithm != Algorithm::Dqn || self.kind == RunKind::Train
    }

    /// The run the form describes on `draft` (the Simulation tab's config). A training run
    /// on one grid cell takes that cell's size and obstacle count, except for the world's
    /// parameters in `explicit` (set by hand in the tab), which win over the cell as a flag
    /// wins over `--env`.
    pub fn job_spec(
        &self,
        draft: &SimConfigDraft,
        explicit: &BTreeSet<&'static str>,
    ) -> crate::error::Result<JobSpec> {
        let mut overrides = Overrides::default();
        for p in PARAMS.iter().filter(|p| explicit.contains(p.key)) {
            overrides.set(p.key, Value::Text(p.get(draft)))?;
        }
        let budget = Budget {
            env_steps: Some((self.million_steps * 1e6) as u64),
            episodes: None,
            max_minutes: Some(self.max_minutes),
        };
        let dir = PathBuf::from(&self.out_dir);
        if self.out_dir.trim().is_empty() {
            return Err(AppError::Usage(
                "give an output directory for the run".into(),
            ));
        }
        if !self.offers(self.algorithm) {
            return Err(AppError::Usage(UED_ALGORITHMS.into()));
        }
        let train = TrainConfigDraft {
            recurrent: self.recurrent.then_some(Recurrent::Gru {
                units: self.gru_units,
            }),
            // Every core but the one that draws the frames.
            threads: available_cores().saturating_sub(1).max(1),
            ..TrainConfigDraft::defaults_for(self.algorithm, draft.rules.actions)
        }
        .build()?;
        let rerun = self
            .record
            .then(|| Destination::File(PathBuf::from(&self.rerun_path)));
        let kind = match self.kind {
            RunKind::Train => {
                let (env, base) = match self.env {
                    Some(cell) => (LevelSource::Generated, Base::InCell(*draft, cell)),
                    None => (LevelSource::Grid, Base::Config(*draft)),
                };
                let sim = overrides.over(base)?;
                JobKind::Train(Box::new(RunConfig::new(self.seed, env, sim, train)?))
            }
            RunKind::Ued(method) => {
                let mut config = UedConfigDraft::new(method, self.seed);
                config.sim = draft.build()?;
                config.train = train;
                if method == Method::Thesis {
                    config.antagonist = Some(PathBuf::from(&self.antagonist));
                }
                JobKind::Ued(Box::new(config.build()?))
            }
        };
        Ok(JobSpec {
            kind,
            budget,
            dir,
            rerun,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn form(kind: RunKind, algorithm: Algorithm) -> JobForm {
        JobForm {
            kind,
            algorithm,
            ..JobForm::default()
        }
    }

    #[test]
    fn the_memory_row_makes_a_recurrent_agent_and_dqn_refuses_it() {
        let sensors = SimConfigDraft::default();
        let mut f = form(RunKind::Ued(Method::Plr), Algorithm::Ppo);
        (f.recurrent, f.gru_units) = (true, 16);
        let JobKind::Ued(config) = f.job_spec(&sensors, &BTreeSet::new()).unwrap().kind else {
            panic!("a UED run");
        };
        assert_eq!(config.train.recurrent, Some(Recurrent::Gru { units: 16 }));
        let cores = available_cores();
        assert_eq!(
            config.train.threads,
            (cores - 1).max(1),
            "one core left for the frame"
        );
        let mut f = form(RunKind::Train, Algorithm::Dqn);
        f.recurrent = true;
        let err = f
            .job_spec(&sensors, &BTreeSet::new())
            .unwrap_err()
            .to_string();
        assert!(err.contains("train.recurrent"), "{err}");
    }

    #[test]
    fn a_ued_run_refuses_dqn_rather_than_train_something_else() {
        let sensors = SimConfigDraft::default();
        let ued = form(RunKind::Ued(Method::Plr), Algorithm::Dqn);
        assert!(!ued.offers(Algorithm::Dqn));
        let err = ued
            .job_spec(&sensors, &BTreeSet::new())
            .unwrap_err()
            .to_string();
        assert_eq!(err, UED_ALGORITHMS);
        for algorithm in [Algorithm::Ppo, Algorithm::A2c] {
            let spec = form(RunKind::Ued(Method::Plr), algorithm)
                .job_spec(&sensors, &BTreeSet::new())
                .unwrap();
            let JobKind::Ued(config) = spec.kind else {
                panic!("a UED job");
            };
            assert_eq!(config.train.algorithm, algorithm);
        }
    }

    #[test]
    fn a_training_run_takes_dqn_and_its_cell() {
        let mut sensors = SimConfigDraft::default();
        sensors.sensors.rays = 15;
        let cell: EnvPreset = "3.3".parse().unwrap();
        let train = JobForm {
            env: Some(cell),
            ..form(RunKind::Train, Algorithm::Dqn)
        };
        assert!(train.offers(Algorithm::Dqn));
        let spec = train.job_spec(&sensors, &BTreeSet::new()).unwrap();
        let JobKind::Train(run) = spec.kind else {
            panic!("a training job");
        };
        assert_eq!(run.train().algorithm, Algorithm::Dqn);
        let mut expected = sensors.with_preset(cell);
        expected.rules.shaping_discount = run.train().gamma;
        assert_eq!(run.sim().draft(), expected);
        assert_eq!(run.sim().sensors().rays, 15, "the Simulation tab's sensors");
        assert_eq!(spec.budget.env_steps, Some(5_000_000));
    }

    #[test]
    fn the_simulation_tabs_width_wins_over_the_cell_as_a_flag_over_env() {
        let mut tab = SimConfigDraft::default();
        tab.generator.width = 600.0;
        let train = JobForm {
            env: Some(EnvPreset::ENV_1_2),
            ..form(RunKind::Train, Algorithm::Ppo)
        };
        let explicit = BTreeSet::from(["width"]);
        let JobKind::Train(run) = train.job_spec(&tab, &explicit).unwrap().kind else {
            panic!("a training job");
        };
        let g = run.sim().generator();
        // The cell's height and 6 % density, at the tab's width.
        assert_eq!((g.width, g.height, g.obstacles), (600.0, 200.0, 7));
        let JobKind::Train(run) = train.job_spec(&tab, &BTreeSet::new()).unwrap().kind else {
            panic!("a training job");
        };
        assert_eq!(
            run.sim().generator().width,
            250.0,
            "nothing explicit: the cell's"
        );
    }

    #[test]
    fn an_empty_output_directory_is_an_error() {
        let nowhere = JobForm {
            out_dir: " ".to_owned(),
            ..JobForm::default()
        };
        assert!(
            nowhere
                .job_spec(&SimConfigDraft::default(), &BTreeSet::new())
                .is_err()
        );
    }
}
