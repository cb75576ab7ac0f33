//! Safetensors files and the tensors in them: atomic writes, reads that name the file,
//! shape checks, a JSON string as a tensor. The networks load and save through these, and
//! the run's files ([`super::checkpoint`]) are made of them.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::error::{Context, LearnError, Result};
use candle_core::{DType, Device, Tensor};
use quadseek_sim::FileError;

/// Name of the tensor holding the JSON training state inside the checkpoint.
pub const STATE_TENSOR: &str = "state.json";

/// Writes tensors to `path` atomically.
pub fn save_tensors(path: &Path, tensors: Vec<(String, Tensor)>) -> Result<()> {
    let map: HashMap<String, Tensor> = tensors.into_iter().collect();
    let tmp = temp_path(path);
    candle_core::safetensors::save(&map, &tmp)
        .with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, path).map_err(FileError::of("write", path))?;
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
    let bytes = std::fs::read(path).map_err(FileError::of("read", path))?;
    candle_core::safetensors::load_buffer(&bytes, &Device::Cpu).map_err(|e| {
        LearnError::malformed(
            path,
            format!(" is not a valid safetensors file (truncated or corrupt?): {e}"),
        )
    })
}

/// The tensor `name` of a loaded file; missing, an error naming it.
pub fn named<'a>(tensors: &'a HashMap<String, Tensor>, name: &str) -> Result<&'a Tensor> {
    tensors
        .get(name)
        .ok_or_else(|| LearnError::Checkpoint(format!("tensor `{name}` is missing")))
}

/// Checks that tensor `name` is f32 of shape `dims`.
pub fn check_shape(name: &str, t: &Tensor, dims: &[usize]) -> Result<()> {
    if t.dims() != dims || t.dtype() != DType::F32 {
        return Err(LearnError::Checkpoint(format!(
            "tensor `{name}` has shape {:?} ({:?}), expected {dims:?} (f32)",
            t.dims(),
            t.dtype()
        )));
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
        .ok_or_else(|| LearnError::Checkpoint(format!("the checkpoint has no `{STATE_TENSOR}`")))?;
    if t.dtype() != DType::U8 {
        return Err(LearnError::Checkpoint(format!(
            "`{STATE_TENSOR}` in the checkpoint is not a byte string"
        )));
    }
    String::from_utf8(t.to_vec1::<u8>()?)
        .map_err(|_| LearnError::Checkpoint("the checkpoint's state is not UTF-8".into()))
}
