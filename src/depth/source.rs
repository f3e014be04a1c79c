//! Where the weights come from: a file given on the command line, or a model compiled into the
//! binary.
//!
//! No trained model ships yet, so [`BUNDLED`] is `None` and `--weights` is required. To ship
//! one, commit it under `assets/model/` and define
//!
//! ```text
//! pub const BUNDLED: Option<BundledModel> = Some(BundledModel {
//!     name: "assets/model/dispnet-cyl.safetensors",
//!     bytes: include_bytes!("../../assets/model/dispnet-cyl.safetensors"),
//! });
//! ```
//!
//! Everything else (`depth` without `--weights`, the metadata checks) then works unchanged.

use super::model::DispNet;
use super::weights::{WeightsError, WeightsInfo, load_weights, load_weights_bytes};
use burn::tensor::Device;
use std::path::{Path, PathBuf};

/// A weight file embedded in the binary with `include_bytes!`.
#[derive(Debug, Clone, Copy)]
pub struct BundledModel {
    /// Its path in the repository, for messages.
    pub name: &'static str,
    /// The safetensors bytes.
    pub bytes: &'static [u8],
}

/// The default model of this build (none until a trained model is committed).
pub const BUNDLED: Option<BundledModel> = None;

/// A weight source.
#[derive(Debug, Clone)]
pub enum WeightsSource {
    /// A file.
    File(PathBuf),
    /// Compiled into the binary.
    Bundled(BundledModel),
}

/// No weights were given and none are bundled.
#[derive(Debug, thiserror::Error)]
#[error(
    "no weights: pass --weights W.safetensors (this build bundles no trained model yet; \
     `cylstereo init-weights -o W.safetensors` writes an untrained one for testing)"
)]
pub struct NoWeights;

impl WeightsSource {
    /// `explicit` if given, else the bundled model, else [`NoWeights`].
    pub fn resolve(explicit: Option<PathBuf>) -> Result<Self, NoWeights> {
        match (explicit, BUNDLED) {
            (Some(path), _) => Ok(Self::File(path)),
            (None, Some(model)) => Ok(Self::Bundled(model)),
            (None, None) => Err(NoWeights),
        }
    }

    /// Loads the network onto `device`.
    pub fn load(&self, device: &Device) -> Result<(DispNet, WeightsInfo), WeightsError> {
        match self {
            Self::File(path) => load_weights(path, device),
            Self::Bundled(m) => load_weights_bytes(Path::new(m.name), m.bytes.to_vec(), device),
        }
    }
}
