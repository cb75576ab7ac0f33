//! A race: two pilots (trained policies, the oracle or the planner) each fly one greedy episode of the
//! same level from the same start, in envs of their own, step for step, so the world view
//! draws both drones and both trails over one level and the panel compares how each ended
//! and in how many steps. No egui here.

use std::path::Path;

use crate::error::{AppError, Result};
use glam::Vec2;

use super::sandbox::EpisodeEnd;
use quadseek_learn::agent::{ActionMode, Oracle, Policy, checkpoint};
use quadseek_sim::{Action, Env, Level, LevelSource, SimConfig};

/// Who flies a lane.
#[derive(Clone, Debug, PartialEq)]
pub enum Entrant {
    /// The privileged planner ([`Oracle`]): the ceiling a policy is measured against.
    Oracle,
    /// The classical planner on the map fused from the drone's lidar
    /// ([`Oracle::planner`]): the baseline a roboticist would fly.
    Planner,
    /// The policy of a training run (its directory).
    Policy(String),
}

/// One pilot's flight.
pub struct Lane {
    pub name: String,
    policy: Box<dyn Policy>,
    env: Env,
    pub trail: Vec<Vec2>,
    /// How its episode ended; `None` while it flies.
    pub end: Option<EpisodeEnd>,
}

impl Lane {
    pub fn env(&self) -> &Env {
        &self.env
    }

    /// Steps flown so far.
    pub fn steps(&self) -> u32 {
        self.end
            .map_or(self.trail.len().saturating_sub(1) as u32, |e| e.steps)
    }

    fn start(&mut self) -> Result<()> {
        self.env.reset(None)?;
        self.policy.begin_episode(0, &self.env);
        self.trail.clear();
        self.trail.push(self.env.drone().position);
        self.end = None;
        Ok(())
    }

    fn step(&mut self) -> Result<()> {
        if self.end.is_some() {
            return Ok(());
        }
        let mut action = [Action::zero(self.env.config().rules().actions)];
        self.policy.before_step(0, &self.env);
        self.policy
            .act(self.env.observation(), ActionMode::Greedy, &mut action);
        let result = self.env.step_action(action[0])?;
        let (done, info) = (result.terminated || result.truncated, result.info);
        self.trail.push(self.env.drone().position);
        if done {
            self.end = Some(EpisodeEnd {
                outcome: info.outcome,
                steps: info.episode_steps,
                episode_return: info.episode_return,
            });
        }
        Ok(())
    }
}

pub struct Race {
    pub lanes: Vec<Lane>,
}

impl Entrant {
    /// The entrant ready to fly `level`: a policy in the sensors and actions it was
    /// trained with, the oracle and the planner in `sim`'s; both with `sim`'s episode length.
    fn lane(&self, level: &Level, sim: &SimConfig, seed: u64) -> Result<Lane> {
        let (name, policy, config): (String, Box<dyn Policy>, SimConfig) = match self {
            Entrant::Oracle => ("oracle".to_owned(), Box::new(Oracle::new(sim)), sim.clone()),
            Entrant::Planner => {
                let planner = Box::new(Oracle::planner(sim));
                ("planner".to_owned(), planner, sim.clone())
            }
            Entrant::Policy(dir) => {
                if dir.trim().is_empty() {
                    return Err(AppError::Usage(
                        "give a run directory for each policy in the race".into(),
                    ));
                }
                let path = Path::new(dir.trim());
                let (run, policy) = checkpoint::load_policy(path, None, seed)?;
                let config = run
                    .sim()
                    .edited(|d| d.rules.max_steps = sim.rules().max_steps)
                    .unwrap();
                let name = path
                    .file_name()
                    .map_or(dir.clone(), |n| n.to_string_lossy().into_owned());
                (
                    format!("{name} ({})", run.train().algorithm),
                    Box::new(policy),
                    config,
                )
            }
        };
        let env = Env::new(config, LevelSource::Level(level.clone()), seed)
            .map_err(|e| AppError::from(e).context(format!("{name} cannot fly this level")))?;
        if policy.observation_size() != env.observation_size()
            || policy.action_count() != env.config().action_width()
        {
            return Err(AppError::Usage(format!(
                "{name} does not fit its own env: its files disagree with its config"
            )));
        }
        Ok(Lane {
            name,
            policy,
            env,
            trail: Vec::new(),
            end: None,
        })
    }
}

impl Race {
    /// The entrants lined up on `level`, each at the start.
    pub fn new(level: &Level, entrants: &[Entrant], sim: &SimConfig, seed: u64) -> Result<Race> {
        if entrants.is_empty() {
            return Err(AppError::Usage("a race needs at least one entrant".into()));
        }
        let mut lanes = entrants
            .iter()
            .map(|e| e.lane(level, sim, seed))
            .collect::<Result<Vec<_>>>()?;
        for lane in &mut lanes {
            lane.start()?;
        }
        Ok(Race { lanes })
    }

    /// The level raced on.
    pub fn level(&self) -> &Level {
        self.lanes[0].env.level()
    }

    /// One step of every pilot still flying.
    pub fn step(&mut self) -> Result<()> {
        self.lanes.iter_mut().try_for_each(Lane::step)
    }

    /// Whether every pilot's episode has ended.
    pub fn finished(&self) -> bool {
        self.lanes.iter().all(|l| l.end.is_some())
    }

    /// Back to the start line.
    pub fn restart(&mut self) -> Result<()> {
        self.lanes.iter_mut().try_for_each(Lane::start)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadseek_sim::Outcome;
    use quadseek_sim::error::describe;
    use quadseek_sim::level::walled_test_level;

    #[test]
    fn the_oracle_races_itself_to_the_same_finish_and_bad_entrants_are_named() {
        let level = walled_test_level(120.0);
        let sim = SimConfig::default();
        let mut race = Race::new(&level, &[Entrant::Oracle, Entrant::Oracle], &sim, 3).unwrap();
        assert!(!race.finished());
        while !race.finished() {
            race.step().unwrap();
        }
        let [a, b] = &race.lanes[..] else { panic!() };
        assert_eq!(a.end.unwrap().outcome, Outcome::ReachedTarget);
        assert_eq!(a.end, b.end);
        assert_eq!(a.trail, b.trail);
        assert_eq!(a.steps() as usize, a.trail.len() - 1);
        race.restart().unwrap();
        assert!(
            race.lanes
                .iter()
                .all(|l| l.end.is_none() && l.trail.len() == 1)
        );

        let missing = Race::new(&level, &[Entrant::Policy("/no/such/run".into())], &sim, 3);
        assert!(describe(&missing.err().unwrap()).contains("/no/such/run"));
        let empty = Race::new(&level, &[Entrant::Policy(" ".into())], &sim, 3);
        assert!(describe(&empty.err().unwrap()).contains("run directory"));
    }
}
