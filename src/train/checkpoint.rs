//! Atomic checkpoints (`RUN/checkpoint.bin`) that `--resume` continues bit for bit.
//!
//! One file, written with [`crate::io::write_atomic`] so an interruption leaves the previous
//! checkpoint intact: the magic line [`MAGIC`], then three little-endian `u64`-length-prefixed
//! blocks: the JSON [`TrainState`] (configuration and step count — the data cursor, since the
//! sample order is a function of seed and step, [`super::order`]), the networks as safetensors,
//! and the Adam state as burnpack. Parameter ids are structural ([`TrainModels::renumbered`]) so
//! the optimiser state finds its parameters again.

use super::config::TrainConfig;
use super::models::TrainModels;
use super::pose_net::PoseNetConfig;
use crate::depth::DispNetConfig;
use crate::io::{OutputError, write_atomic};
use burn::optim::ModuleOptimizer;
use burn::store::{ModuleSnapshot, SafetensorsStore};
use burn::tensor::{Bytes, Device};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// File name inside the run folder.
pub const CHECKPOINT_FILE: &str = "checkpoint.bin";
/// First bytes of a checkpoint (format version 1).
pub const MAGIC: &[u8] = b"cylstereo-train-checkpoint 1\n";

/// Where a run stands.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainState {
    /// The run's options.
    pub config: TrainConfig,
    /// Steps completed.
    pub step: u64,
    /// `h_max` of the training cylinder (from the dataset).
    pub h_max: f64,
}

impl TrainState {
    /// The depth network's configuration.
    pub fn depth_config(&self) -> DispNetConfig {
        DispNetConfig::new(self.config.width).with_wrap(self.config.wrap())
    }

    /// The pose network's configuration.
    pub fn pose_config(&self) -> PoseNetConfig {
        PoseNetConfig { sources: 2, explainability: self.config.explainability, wrap: self.config.wrap() }
    }
}

/// Checkpoint errors; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// Writing failed.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// Reading failed.
    #[error("{path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not a complete checkpoint.
    #[error("{path}: not a cylstereo training checkpoint ({message})")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
}

/// Serialises `models` to safetensors bytes.
pub fn models_to_bytes(models: &TrainModels) -> Result<Vec<u8>, String> {
    let mut store = SafetensorsStore::from_bytes(None);
    models.save_into(&mut store).map_err(|e| e.to_string())?;
    store.get_bytes().map_err(|e| e.to_string())
}

/// Writes the checkpoint of `state` into `run` atomically.
pub fn save_checkpoint(
    run: &Path,
    state: &TrainState,
    models: &TrainModels,
    optim: &ModuleOptimizer,
) -> Result<(), CheckpointError> {
    let path = run.join(CHECKPOINT_FILE);
    write_atomic(&path, true, |w| {
        let header = serde_json::to_vec(state).map_err(|e| e.to_string())?;
        let weights = models_to_bytes(models)?;
        let adam = optim.into_bytes().map_err(|e| e.to_string())?;
        w.write_all(MAGIC).map_err(|e| e.to_string())?;
        for block in [&header[..], &weights[..], &adam[..]] {
            w.write_all(&(block.len() as u64).to_le_bytes()).map_err(|e| e.to_string())?;
            w.write_all(block).map_err(|e| e.to_string())?;
        }
        Ok(())
    })?;
    Ok(())
}

/// Splits a checkpoint file into its three blocks.
fn blocks(path: &Path, bytes: &[u8]) -> Result<[Vec<u8>; 3], CheckpointError> {
    let corrupt = |m: &str| CheckpointError::Corrupt { path: path.to_owned(), message: m.to_string() };
    let mut rest = bytes.strip_prefix(MAGIC).ok_or_else(|| corrupt("bad magic"))?;
    let mut out: [Vec<u8>; 3] = Default::default();
    for block in &mut out {
        let (len, tail) = rest.split_at_checked(8).ok_or_else(|| corrupt("truncated"))?;
        let len = u64::from_le_bytes(len.try_into().expect("8 bytes")) as usize;
        let (data, tail) = tail.split_at_checked(len).ok_or_else(|| corrupt("truncated"))?;
        *block = data.to_vec();
        rest = tail;
    }
    if !rest.is_empty() {
        return Err(corrupt("trailing bytes"));
    }
    Ok(out)
}

/// Loads `run`'s checkpoint onto `device`: state, networks and the optimiser `optim` (a fresh
/// one of the same kind) with its saved state.
pub fn load_checkpoint(
    run: &Path,
    device: &Device,
    optim: ModuleOptimizer,
) -> Result<(TrainState, TrainModels, ModuleOptimizer), CheckpointError> {
    let path = run.join(CHECKPOINT_FILE);
    let bytes = std::fs::read(&path).map_err(|source| CheckpointError::Io { path: path.clone(), source })?;
    let [header, weights, adam] = blocks(&path, &bytes)?;
    let corrupt = |m: String| CheckpointError::Corrupt { path: path.clone(), message: m };
    let state: TrainState = serde_json::from_slice(&header).map_err(|e| corrupt(format!("state: {e}")))?;
    let mut models = TrainModels::init(state.depth_config(), state.pose_config(), device);
    let mut store = SafetensorsStore::from_bytes(Some(weights)).validate(false);
    let result = models.load_from(&mut store).map_err(|e| corrupt(format!("weights: {e}")))?;
    if !result.errors.is_empty() || !result.missing.is_empty() {
        return Err(corrupt(format!(
            "weights: {} errors, {} missing tensors",
            result.errors.len(),
            result.missing.len()
        )));
    }
    let optim = optim.from_bytes(Bytes::from_bytes_vec(adam)).map_err(|e| corrupt(format!("optimiser: {e}")))?;
    Ok((state, models.renumbered(), optim))
}
