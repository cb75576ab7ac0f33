//! Files of a run directory, all written atomically (temp file, then rename):
//! - `config.json`: the [`RunConfig`];
//! - `policy.safetensors`: the acting network (`actor.*` or `q.*`), all eval and the app need;
//! - `checkpoint.safetensors`: every network, the optimiser moments, the replay buffer and,
//!   as a `u8` tensor named `state.json`, the counters, generator states and environment
//!   snapshots, so one rename makes the whole checkpoint current at once;
//! - `metrics.csv`, appended by [`super::metrics::MetricsWriter`].

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use candle_core::{DType, Device, Tensor};

use super::config::{Algorithm, RunConfig};
use super::learner::ActingNet;
use super::mlp::Mlp;
use super::policy::{NetworkPolicy, OutputKind};
use super::recurrent_core::RecurrentCore;
use quadseek_sim::SimConfig;

pub const CONFIG_FILE: &str = "config.json";
pub const POLICY_FILE: &str = "policy.safetensors";
pub const CHECKPOINT_FILE: &str = "checkpoint.safetensors";
pub const METRICS_FILE: &str = "metrics.csv";
/// What a policy needs to be flown elsewhere (eval, the app, a curriculum's opponent).
pub const POLICY_FILES: [&str; 2] = [CONFIG_FILE, POLICY_FILE];
/// Everything of a training run, to resume it from another directory.
pub const RUN_FILES: [&str; 4] = [CONFIG_FILE, POLICY_FILE, CHECKPOINT_FILE, METRICS_FILE];
/// Name of the tensor holding the JSON training state inside the checkpoint.
pub const STATE_TENSOR: &str = "state.json";

/// Writes tensors to `path` atomically.
pub fn save_tensors(path: &Path, tensors: Vec<(String, Tensor)>) -> Result<()> {
    let map: HashMap<String, Tensor> = tensors.into_iter().collect();
    let tmp = temp_path(path);
    candle_core::safetensors::save(&map, &tmp)
        .with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp{}", std::process::id()))
}

/// Reads a safetensors file; a missing, truncated or corrupt file is an error naming it.
pub fn load_tensors(path: &Path) -> Result<HashMap<String, Tensor>> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    candle_core::safetensors::load_buffer(&bytes, &Device::Cpu).map_err(|e| {
        anyhow::anyhow!(
            "{} is not a valid safetensors file (truncated or corrupt?): {e}",
            path.display()
        )
    })
}

/// The tensor `name` of a loaded file; missing, an error naming it.
pub fn named<'a>(tensors: &'a HashMap<String, Tensor>, name: &str) -> Result<&'a Tensor> {
    tensors
        .get(name)
        .ok_or_else(|| anyhow::anyhow!("tensor `{name}` is missing"))
}

/// Checks that tensor `name` is f32 of shape `dims`.
pub fn check_shape(name: &str, t: &Tensor, dims: &[usize]) -> Result<()> {
    if t.dims() != dims || t.dtype() != DType::F32 {
        bail!(
            "tensor `{name}` has shape {:?} ({:?}), expected {dims:?} (f32)",
            t.dims(),
            t.dtype(),
        );
    }
    Ok(())
}

/// A JSON string as a `u8` tensor, to travel inside a safetensors file.
pub fn json_tensor(json: &str) -> Result<(String, Tensor)> {
    let bytes = json.as_bytes().to_vec();
    let n = bytes.len();
    Ok((
        STATE_TENSOR.to_owned(),
        Tensor::from_vec(bytes, n, &Device::Cpu)?,
    ))
}

/// The JSON string stored by [`json_tensor`].
pub fn tensor_json(tensors: &HashMap<String, Tensor>) -> Result<String> {
    let t = tensors
        .get(STATE_TENSOR)
        .ok_or_else(|| anyhow::anyhow!("the checkpoint has no `{STATE_TENSOR}`"))?;
    if t.dtype() != DType::U8 {
        bail!("`{STATE_TENSOR}` in the checkpoint is not a byte string");
    }
    String::from_utf8(t.to_vec1::<u8>()?).context("the checkpoint's state is not UTF-8")
}

pub fn write_config(dir: &Path, run: &RunConfig) -> Result<()> {
    crate::fsutil::write_json(&dir.join(CONFIG_FILE), run)
}

pub fn read_config(dir: &Path) -> Result<RunConfig> {
    let path = dir.join(CONFIG_FILE);
    let text = std::fs::read_to_string(&path).with_context(|| {
        format!(
            "cannot read {}: is {} a training run directory?",
            path.display(),
            dir.display()
        )
    })?;
    let mut json = serde_json::Deserializer::from_str(&text);
    let run: RunConfig = serde_path_to_error::deserialize(&mut json)
        .map_err(|e| anyhow::anyhow!("{} at `{}`: {}", path.display(), e.path(), e.inner()))?;
    // A hand-edited file is checked as a new run's flags are (reading `sim` checked it):
    // the networks are sized from it.
    run.train
        .validate()
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let (observations, actions) = (run.sim.observation_size(), run.sim.rules().action_set.len());
    if (run.observation_size, run.action_count) != (observations, actions) {
        bail!(
            "{}: `observation_size` {} and `action_count` {} do not match `sim`, which gives {observations} and {actions}",
            path.display(),
            run.observation_size,
            run.action_count,
        );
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
        if layout != run.observation_layout {
            bail!(
                "the policy in {} was trained on observations `{}`, but this environment gives `{}`",
                dir.display(),
                run.observation_layout,
                layout
            );
        }
        if sim.rules().action_set.len() != run.action_count {
            bail!(
                "the policy in {} has {} actions, but this environment's action set has {}",
                dir.display(),
                run.action_count,
                sim.rules().action_set.len()
            );
        }
    }
    let path = dir.join(POLICY_FILE);
    let tensors = load_tensors(&path)?;
    let (o, a) = (run.observation_size, run.action_count);
    let mut rng = quadseek_sim::rng_from_seed(0);
    let core = RecurrentCore::for_config(&run.train, o, &mut rng)?;
    let head = Mlp::init(&run.train.head_widths(o, a), 1.0, &mut rng)?;
    let net = ActingNet {
        core: core.as_ref(),
        head: &head,
    };
    let prefix = policy_prefix(run.train.algorithm);
    head.load_named(prefix, &tensors)
        .and_then(|()| core.iter().try_for_each(|core| core.load_named(&tensors)))
        .with_context(|| {
            format!(
                "in {} (does its `config.json`, `train.hidden` {:?} and `train.recurrent` {}, describe it?)",
                path.display(),
                run.train.hidden,
                run.train.recurrent.map_or("none".to_owned(), |r| r.to_string())
            )
        })?;
    let policy = net.policy(OutputKind::of(run.train.algorithm), seed)?;
    Ok((run, policy))
}
