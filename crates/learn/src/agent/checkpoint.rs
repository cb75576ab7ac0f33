//! Files of a run directory, all written atomically (temp file, then rename):
//! - `config.json`: the [`RunConfig`];
//! - `policy.safetensors`: the acting network (`actor.*` or `q.*`), all eval and the app need;
//! - `checkpoint.safetensors`: every network, the optimiser moments, the replay buffer and,
//!   as a `u8` tensor named `state.json` ([`super::tensors::json_tensor`]), the counters, generator states and environment
//!   snapshots, so one rename makes the whole checkpoint current at once;
//! - `metrics.csv`, appended by [`super::metrics::MetricsWriter`].

use std::path::Path;

use crate::error::{Context, LearnError, Result};

use super::config::{Algorithm, RunConfig};
use super::learner::ActingNet;
use super::mlp::Mlp;
use super::policy::{NetworkPolicy, OutputKind};
use super::policy_head::PolicyHead;
use super::recurrent_core::RecurrentCore;
use super::tensors::load_tensors;
use quadseek_sim::SimConfig;

pub const CONFIG_FILE: &str = "config.json";
pub const POLICY_FILE: &str = "policy.safetensors";
pub const CHECKPOINT_FILE: &str = "checkpoint.safetensors";
pub const METRICS_FILE: &str = "metrics.csv";
/// What a policy needs to be flown elsewhere (eval, the app, a curriculum's opponent).
pub const POLICY_FILES: [&str; 2] = [CONFIG_FILE, POLICY_FILE];
/// Everything of a training run, to resume it from another directory.
pub const RUN_FILES: [&str; 4] = [CONFIG_FILE, POLICY_FILE, CHECKPOINT_FILE, METRICS_FILE];
pub fn write_config(dir: &Path, run: &RunConfig) -> Result<()> {
    crate::fsutil::write_json(&dir.join(CONFIG_FILE), run)
}

pub fn read_config(dir: &Path) -> Result<RunConfig> {
    let path = dir.join(CONFIG_FILE);
    let text = std::fs::read_to_string(&path).map_err(|source| LearnError::NotARun {
        path: path.clone(),
        dir: dir.to_path_buf(),
        source,
    })?;
    let mut json = serde_json::Deserializer::from_str(&text);
    let run: RunConfig = serde_path_to_error::deserialize(&mut json)
        .map_err(|e| LearnError::malformed(&path, format!(" at `{}`: {}", e.path(), e.inner())))?;
    // Reading `sim` and `train` checked them as a new run's flags are: a hand-edited file
    // sizes the networks.
    let (observations, actions) = (run.sim().observation_size(), run.sim().action_width());
    if (run.observation_size(), run.action_count()) != (observations, actions) {
        return Err(LearnError::Checkpoint(format!(
            "{}: `observation_size` {} and `action_count` {} do not match `sim`, which gives {observations} and {actions}",
            path.display(),
            run.observation_size(),
            run.action_count()
        )));
    }
    Ok(run)
}

/// The name prefix of the acting network in `policy.safetensors`.
pub fn policy_prefix(algorithm: Algorithm) -> &'static str {
    match algorithm {
        Algorithm::Dqn => "q",
        Algorithm::A2c | Algorithm::Ppo => "actor",
    }
}

/// Loads the trained policy of a run directory. With `sim`, refuses (with both layouts in
/// the message) a policy trained on observations of another layout.
pub fn load_policy(
    dir: &Path,
    sim: Option<&SimConfig>,
    seed: u64,
) -> Result<(RunConfig, NetworkPolicy)> {
    let run = read_config(dir)?;
    if let Some(sim) = sim {
        let layout = sim.observation_layout();
        if layout != run.observation_layout() {
            return Err(LearnError::Checkpoint(format!(
                "the policy in {} was trained on observations `{}`, but this environment gives `{}`",
                dir.display(),
                run.observation_layout(),
                layout
            )));
        }
        let (trained, flown) = (run.sim().rules().actions, sim.rules().actions);
        if (trained, run.action_count()) != (flown, sim.action_width()) {
            return Err(LearnError::Checkpoint(format!(
                "the policy in {} gives {} {trained} actions, but this environment takes {} {flown} ones",
                dir.display(),
                run.action_count(),
                sim.action_width()
            )));
        }
    }
    let path = dir.join(POLICY_FILE);
    let tensors = load_tensors(&path)?;
    let (o, a) = (run.observation_size(), run.action_count());
    let mut rng = quadseek_sim::rng_from_seed(0);
    let core = RecurrentCore::for_config(run.train(), o, &mut rng)?;
    let head = Mlp::init(&run.train().head_widths(o, a), 1.0, &mut rng)?;
    let actions = run.sim().rules().actions;
    let distribution = PolicyHead::new(actions, a)?;
    let net = ActingNet {
        core: core.as_ref(),
        head: &head,
        kind: OutputKind::of(run.train().algorithm, actions),
        log_std: distribution.log_std(),
    };
    let prefix = policy_prefix(run.train().algorithm);
    head.load_named(prefix, &tensors)
        .and_then(|()| distribution.load_named(prefix, &tensors))
        .and_then(|()| core.iter().try_for_each(|core| core.load_named(&tensors)))
        .with_context(|| {
            format!(
                "in {} (does its `config.json`, `train.hidden` {:?} and `train.recurrent` {}, describe it?)",
                path.display(),
                run.train().hidden,
                run.train().recurrent.map_or("none".to_owned(), |r| r.to_string())
            )
        })?;
    let policy = net.policy(seed)?;
    Ok((run, policy))
}
