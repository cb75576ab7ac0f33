//! The sandbox's model: the env on screen, who flies it (keyboard or a policy) and what the
//! last step reported. No egui or wgpu here, so flight and playback are tested directly.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use crate::error::Result;
use glam::Vec2;

use quadseek_learn::agent::{ActionMode, NetworkPolicy, Oracle, Policy, RunConfig, checkpoint};
use quadseek_sim::FileError;
use quadseek_sim::level::{Feasibility, shortest_path};
use quadseek_sim::map::MapSensor;
use quadseek_sim::{
    Action, Env, GeneratorConfig, Level, LevelSource, Outcome, SimConfig, SimConfigDraft, StepInfo,
};

/// Who picks the actions.
pub enum Pilot {
    Keyboard,
    Policy(Box<LoadedPolicy>),
    /// The classical planner on the map it fuses from the lidar ([`Oracle::planner`]).
    Planner(Box<Oracle>),
}

impl Pilot {
    /// Whether it picks actions itself (and can be played), rather than the keys.
    pub fn flies_itself(&self) -> bool {
        !matches!(self, Pilot::Keyboard)
    }
}

/// A trained policy and where it came from.
pub struct LoadedPolicy {
    pub policy: NetworkPolicy,
    pub run: RunConfig,
    pub source: PathBuf,
    pub mode: ActionMode,
    /// The action distribution at the current observation.
    pub probabilities: Vec<f32>,
}

/// How the last episode ended, for the panel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpisodeEnd {
    pub outcome: Outcome,
    pub steps: u32,
    pub episode_return: f32,
}

pub struct Sandbox {
    /// The parameters being edited; `env` is rebuilt from them by [`Sandbox::rebuild`]
    /// once they build (until then the env keeps the last config that did).
    pub draft: SimConfigDraft,
    /// The parameters of `draft` set by hand (and, of the world's, since a preset was last
    /// picked): a training run in a grid cell keeps them, as an explicit flag wins over
    /// `--env` on the command line.
    pub explicit: BTreeSet<&'static str>,
    /// What is flown: levels generated from `draft`, or a loaded level.
    pub source: LevelSource,
    pub seed: u64,
    env: Env,
    pub pilot: Pilot,
    /// Positions flown this episode.
    pub trail: Vec<Vec2>,
    /// The A* path of the current level, computed when first asked for.
    path: Option<Option<Vec<Vec2>>>,
    /// Last step's report (`None` right after a reset).
    pub last: Option<StepInfo>,
    pub last_reward: f32,
    pub last_end: Option<EpisodeEnd>,
    pub episodes: u32,
    /// Start the next episode by itself when one ends (policy playback).
    pub auto_reset: bool,
}

impl Sandbox {
    pub fn new(config: SimConfig, seed: u64) -> Result<Sandbox> {
        let source = LevelSource::Generated;
        let env = Env::new(config.clone(), source.clone(), seed)?;
        let mut sandbox = Sandbox {
            draft: config.draft(),
            explicit: BTreeSet::new(),
            source,
            seed,
            env,
            pilot: Pilot::Keyboard,
            trail: Vec::new(),
            path: None,
            last: None,
            last_reward: 0.0,
            last_end: None,
            episodes: 0,
            auto_reset: true,
        };
        sandbox.start_episode();
        Ok(sandbox)
    }

    pub fn env(&self) -> &Env {
        &self.env
    }

    /// Rebuilds the env from the edited config, source and seed (a loaded level stays);
    /// on error the old env stays.
    pub fn rebuild(&mut self) -> Result<()> {
        self.env = Env::new(self.draft.build()?, self.source.clone(), self.seed)?;
        self.start_episode();
        Ok(())
    }

    /// Draws a new level from the config with the next seed (leaving a loaded level).
    pub fn regenerate(&mut self) -> Result<()> {
        self.seed = self.seed.wrapping_add(1);
        self.generate()
    }

    /// Flies levels generated from the config (its family's walls included) from now on.
    pub fn generate(&mut self) -> Result<()> {
        let loaded = std::mem::replace(&mut self.source, LevelSource::Generated);
        self.rebuild().inspect_err(|_| self.source = loaded)
    }

    /// A new episode: a new layout if the config re-places obstacles.
    pub fn reset(&mut self) -> Result<()> {
        self.env.reset(None)?;
        self.start_episode();
        Ok(())
    }

    fn start_episode(&mut self) {
        match &mut self.pilot {
            // A recurrent policy forgets the last episode.
            Pilot::Policy(p) => p.policy.begin_episode(0, &self.env),
            Pilot::Planner(planner) => {
                // Made anew for the env's config (its actions and dynamics may have changed).
                **planner = Oracle::planner(self.env.config());
                planner.begin_episode(0, &self.env);
            }
            Pilot::Keyboard => {}
        }
        self.trail.clear();
        self.trail.push(self.env.drone().position);
        self.path = None;
        self.last = None;
        self.last_reward = 0.0;
        self.refresh_probabilities();
    }

    /// Flies this level from now on, with the config's sensors and rules.
    pub fn load_level(&mut self, level: Level) -> Result<()> {
        let source = LevelSource::Level(level);
        self.env = Env::new(self.draft.build()?, source.clone(), self.seed)?;
        self.source = source;
        self.start_episode();
        Ok(())
    }

    /// Flies the level file at `path`, its own conditions set in the Simulation tab where
    /// the tab leaves their defaults.
    pub fn load_level_file(&mut self, path: &Path) -> Result<()> {
        let level = Level::load(path, self.draft.generator.object_size)?;
        self.draft = level.config_for(&self.draft.build()?)?.draft();
        self.load_level(level)
    }

    pub fn save_level(&self, path: &Path) -> Result<()> {
        let level = self.env.level();
        Ok(level.save(path).map_err(FileError::of("write", path))?)
    }

    /// Loads the policy of a training run (its directory or its `policy.safetensors`).
    /// A policy trained on other sensors brings its own: the env takes the policy's
    /// sensor, action and reward settings and keeps its world.
    pub fn load_policy(&mut self, path: &Path) -> Result<String> {
        let dir = if path.is_file() {
            path.parent().unwrap_or(Path::new(".")).to_path_buf()
        } else {
            path.to_path_buf()
        };
        let (run, policy) = checkpoint::load_policy(&dir, None, self.seed)?;
        let mut note = format!(
            "loaded {} policy from {}",
            run.train().algorithm,
            dir.display()
        );
        if run.observation_layout() != self.env.config().observation_layout()
            || run.action_count() != self.env.config().action_width()
        {
            // The policy's sensors and actions, in this world.
            let mut adopted = run.sim().draft();
            adopted.generator = GeneratorConfig {
                object_size: adopted.generator.object_size,
                ..self.draft.generator
            };
            adopted.rules.max_steps = self.draft.rules.max_steps;
            self.draft = adopted;
            self.rebuild()?;
            note.push_str("; switched to the sensors and actions it was trained with");
        }
        self.install_policy(policy, run, dir);
        Ok(note)
    }

    /// Flies `policy` from now on (also used for the live policy of a training run).
    pub fn install_policy(&mut self, policy: NetworkPolicy, run: RunConfig, source: PathBuf) {
        let mode = match &self.pilot {
            Pilot::Policy(p) => p.mode,
            Pilot::Keyboard | Pilot::Planner(_) => ActionMode::Greedy,
        };
        let probabilities = vec![0.0; policy.action_count()];
        self.pilot = Pilot::Policy(Box::new(LoadedPolicy {
            policy,
            run,
            source,
            mode,
            probabilities,
        }));
        self.refresh_probabilities();
    }

    /// Flies the classical planner from now on, from the start of a new episode (its map
    /// holds only what it senses from there).
    pub fn fly_planner(&mut self) -> Result<()> {
        self.pilot = Pilot::Planner(Box::new(Oracle::planner(self.env.config())));
        self.reset()
    }

    /// The fused map on screen: the planner's where it flies, else the env's own where
    /// the state reads one.
    pub fn map(&self) -> Option<&MapSensor> {
        match &self.pilot {
            Pilot::Planner(planner) => planner.map(),
            _ => self.env.map(),
        }
    }

    /// Whether the current policy (if any) reads this env's observations.
    pub fn policy_fits(&self) -> bool {
        match &self.pilot {
            Pilot::Keyboard | Pilot::Planner(_) => true,
            Pilot::Policy(p) => {
                p.run.observation_layout() == self.env.config().observation_layout()
                    && p.run.action_count() == self.env.config().action_width()
            }
        }
    }

    fn refresh_probabilities(&mut self) {
        let fits = self.policy_fits();
        if let Pilot::Policy(p) = &mut self.pilot {
            if fits {
                p.policy
                    .probabilities(self.env.observation(), &mut p.probabilities);
            } else {
                p.probabilities.fill(0.0);
            }
        }
    }

    /// One step with `action`; ends the episode (and starts the next with `auto_reset`)
    /// when it terminates or is truncated.
    pub fn step(&mut self, action: Action) -> Result<StepInfo> {
        let result = self.env.step_action(action)?;
        let (reward, done, info) = (
            result.reward,
            result.terminated || result.truncated,
            result.info,
        );
        self.last = Some(info);
        self.last_reward = reward;
        self.trail.push(self.env.drone().position);
        if done {
            self.episodes += 1;
            self.last_end = Some(EpisodeEnd {
                outcome: info.outcome,
                steps: info.episode_steps,
                episode_return: info.episode_return,
            });
            if self.auto_reset {
                self.reset()?;
                return Ok(info);
            }
        }
        self.refresh_probabilities();
        Ok(info)
    }

    /// Whether the episode on screen has ended (and waits for a reset).
    pub fn episode_over(&self) -> bool {
        self.last.is_some_and(|info| info.outcome.done())
    }

    /// One step chosen by the policy or the planner; `None` with a keyboard pilot, an
    /// ended episode or a policy that does not fit the env.
    pub fn policy_step(&mut self) -> Result<Option<StepInfo>> {
        if self.episode_over() || !self.policy_fits() {
            return Ok(None);
        }
        let mut action = [Action::zero(self.env.config().rules().actions)];
        match &mut self.pilot {
            Pilot::Keyboard => return Ok(None),
            Pilot::Policy(p) => p.policy.act(self.env.observation(), p.mode, &mut action),
            Pilot::Planner(planner) => {
                planner.before_step(0, &self.env);
                planner.act(self.env.observation(), ActionMode::Greedy, &mut action);
            }
        }
        self.step(action[0]).map(Some)
    }

    /// The A* path from the drone's start to the target (cached per level).
    pub fn path(&mut self) -> Option<&[Vec2]> {
        let env = &self.env;
        self.path
            .get_or_insert_with(|| {
                let side = env.config().object_size();
                shortest_path(env.level(), &Feasibility::for_object_size(side))
            })
            .as_deref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use quadseek_sim::level::Family;
    use quadseek_sim::level::open_test_level as open_level;

    #[test]
    fn steps_move_the_drone_and_book_the_episode() {
        let mut sandbox = Sandbox::new(SimConfig::default(), 3).unwrap();
        sandbox.load_level(open_level()).unwrap();
        sandbox.auto_reset = false;
        let forward = Action::Index(2); // thesis action 2
        let mut info = sandbox.step(forward).unwrap();
        assert_eq!(sandbox.env().drone().position, Vec2::new(44.0, 100.0));
        assert_eq!(sandbox.trail.len(), 2);
        while !info.outcome.done() {
            info = sandbox.step(forward).unwrap();
        }
        assert_eq!(info.outcome, Outcome::ReachedTarget);
        assert!(sandbox.episode_over());
        assert_eq!(sandbox.episodes, 1);
        assert_eq!(sandbox.last_end.unwrap().outcome, Outcome::ReachedTarget);
        // An ended episode waits for a reset.
        sandbox.reset().unwrap();
        assert!(!sandbox.episode_over());
        assert_eq!(sandbox.trail.len(), 1);
    }

    #[test]
    fn a_loaded_level_stays_through_sensor_edits_until_a_new_one_is_drawn() {
        let mut sandbox = Sandbox::new(SimConfig::default(), 3).unwrap();
        sandbox.load_level(open_level()).unwrap();
        assert_eq!(
            sandbox.draft,
            SimConfigDraft::default(),
            "the generator is kept"
        );
        sandbox.draft.sensors.rays = 5;
        sandbox.rebuild().unwrap();
        assert_eq!(sandbox.env().level(), &open_level());
        assert_eq!(sandbox.env().lidar().readings().len(), 5);
        sandbox.regenerate().unwrap();
        assert_eq!(sandbox.source, LevelSource::Generated);
        assert_eq!(
            sandbox.env().level().width(),
            SimConfig::default().generator().width
        );
    }

    #[test]
    fn a_family_draws_walls_and_a_new_seed_a_new_layout() {
        let mut sandbox = Sandbox::new(SimConfig::default(), 3).unwrap();
        sandbox.draft.generator.structure.family = Family::Maze;
        sandbox.generate().unwrap();
        let maze = sandbox.env().level().clone();
        assert!(maze.obstacles().iter().any(|o| o.w != o.h), "walls");
        sandbox.regenerate().unwrap();
        assert_ne!(sandbox.env().level(), &maze);
        sandbox.draft.generator.structure.door = 0.0;
        assert!(sandbox.generate().unwrap_err().to_string().contains("door"));
        assert_ne!(sandbox.env().level(), &maze, "the last level stays");
    }

    #[test]
    fn bad_config_keeps_the_old_env() {
        let mut sandbox = Sandbox::new(SimConfig::default(), 3).unwrap();
        let before = sandbox.env().level().clone();
        sandbox.draft.sensors.rays = 0;
        let err = sandbox.rebuild().unwrap_err().to_string();
        assert!(err.contains("rays"), "{err}");
        assert_eq!(sandbox.env().level(), &before);
    }

    #[test]
    fn a_bad_policy_path_is_an_error_not_a_crash() {
        let mut sandbox = Sandbox::new(SimConfig::default(), 3).unwrap();
        let dir = std::env::temp_dir().join("quadseek-sandbox-no-policy");
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("config.json"), "{ not json").unwrap();
        assert!(sandbox.load_policy(&dir).is_err());
        assert!(matches!(sandbox.pilot, Pilot::Keyboard));
        assert!(sandbox.load_policy(Path::new("/no/such/run")).is_err());
    }

    /// The Flight tab's planner flies the U-trap out on the map it fuses, and that map is
    /// what the world view draws.
    #[test]
    fn the_planner_pilot_flies_a_dead_end_on_its_own_map() {
        let mut sandbox = Sandbox::new(SimConfig::default(), 3).unwrap();
        let trap = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../assets/levels/u_trap.json"
        );
        sandbox.load_level_file(Path::new(trap)).unwrap();
        assert!(sandbox.map().is_none(), "the default state fuses no map");
        sandbox.auto_reset = false;
        sandbox.fly_planner().unwrap();
        assert!(sandbox.pilot.flies_itself() && sandbox.policy_fits());
        let mut last = None;
        while let Some(info) = sandbox.policy_step().unwrap() {
            last = Some(info);
        }
        assert_eq!(last.unwrap().outcome, Outcome::ReachedTarget);
        let map = sandbox.map().expect("the planner's map").map();
        let (cols, rows) = map.shape();
        let seen = (0..cols * rows).filter(|&i| map.cell(i) == quadseek_sim::map::Cell::Occupied);
        assert!(seen.count() > 10, "the trap's walls are on the map");
        sandbox.pilot = Pilot::Keyboard;
        assert!(sandbox.map().is_none());
    }

    #[test]
    fn the_path_overlay_reaches_the_target() {
        let mut sandbox = Sandbox::new(SimConfig::default(), 3).unwrap();
        sandbox.load_level(open_level()).unwrap();
        let path = sandbox.path().expect("an open level has a path").to_vec();
        assert_eq!(path[0], Vec2::new(40.0, 100.0));
        assert!(path.last().unwrap().distance(Vec2::new(200.0, 100.0)) <= 32.0);
    }
}
