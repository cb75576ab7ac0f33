//! Evaluation: how often a policy reaches the target without a collision (the thesis's
//! success factor) on fresh seeded levels.

use crate::agent::{ActionMode, Policy};
use crate::sim::{Env, EnvPreset, Outcome, SimConfig, SimError, derive_seed};

/// Outcomes of a batch of evaluation episodes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Tally {
    pub episodes: u32,
    pub successes: u32,
    pub collisions: u32,
    pub timeouts: u32,
}

impl Tally {
    pub fn success_factor(&self) -> f32 {
        if self.episodes == 0 {
            0.0
        } else {
            self.successes as f32 / self.episodes as f32
        }
    }
}

/// Flies `episodes` levels of `config`, level `k` drawn from `derive_seed(seed, k)`, one
/// episode each with the policy acting in `mode`.
pub fn evaluate(
    policy: &mut dyn Policy,
    config: &SimConfig,
    episodes: u32,
    seed: u64,
    mode: ActionMode,
) -> Result<Tally, SimError> {
    let mut env = Env::new(config.clone(), derive_seed(seed, 0))?;
    let mut tally = Tally::default();
    for k in 0..episodes {
        if k > 0 {
            env.reset(Some(derive_seed(seed, u64::from(k))))?;
        }
        tally.add(run_episode(policy, &mut env, mode)?);
    }
    Ok(tally)
}

/// `episodes` episodes in `env` as it stands (a fixed level flies the same level each time).
pub fn evaluate_env(
    policy: &mut dyn Policy,
    env: &mut Env,
    episodes: u32,
    mode: ActionMode,
) -> Result<Tally, SimError> {
    let mut tally = Tally::default();
    for k in 0..episodes {
        if k > 0 {
            env.reset(None)?;
        }
        tally.add(run_episode(policy, env, mode)?);
    }
    Ok(tally)
}

/// Flies the episode `env` is in to its end.
fn run_episode(
    policy: &mut dyn Policy,
    env: &mut Env,
    mode: ActionMode,
) -> Result<Outcome, SimError> {
    let mut action = [0u32];
    loop {
        policy.act(env.observation(), mode, &mut action);
        let step = env.step(action[0])?;
        if step.terminated || step.truncated {
            return Ok(step.info.outcome);
        }
    }
}

impl Tally {
    fn add(&mut self, outcome: Outcome) {
        self.episodes += 1;
        match outcome {
            Outcome::ReachedTarget => self.successes += 1,
            Outcome::Collided => self.collisions += 1,
            Outcome::TimedOut | Outcome::Running => self.timeouts += 1,
        }
    }
}

/// [`evaluate`] on every cell of the 3×3 grid (`base` gives all but size and density).
pub fn evaluate_grid(
    policy: &mut dyn Policy,
    base: &SimConfig,
    episodes_per_cell: u32,
    seed: u64,
) -> Result<Vec<(EnvPreset, Tally)>, SimError> {
    EnvPreset::grid()
        .enumerate()
        .map(|(i, preset)| {
            let config = SimConfig {
                width: preset.width(),
                height: preset.height(),
                obstacles: preset.obstacle_count(base.object_size),
                ..base.clone()
            };
            let tally = evaluate(
                policy,
                &config,
                episodes_per_cell,
                derive_seed(seed, i as u64),
                ActionMode::Greedy,
            )?;
            Ok((preset, tally))
        })
        .collect()
}
