//! Where the weights come from: a file given on the command line, or the default model
//! compiled into the binary ([`BUNDLED`]: `assets/model/default.safetensors`, trained by
//! `cylstereo train` on the synthetic worlds; its metadata records how, see
//! `docs/depth-model.md`).
//!
//! To ship another default, replace that file (keep it under 20 MB): everything else (`depth`
//! and `stereo` without `--weights`, the metadata checks) works unchanged.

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

/// The default model of this build. An `Option` so a build can ship without one; `--weights`
/// is then required.
pub const BUNDLED: Option<BundledModel> = Some(BundledModel {
    name: "assets/model/default.safetensors",
    bytes: include_bytes!("../../assets/model/default.safetensors"),
});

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
    "no weights: pass --weights W.safetensors (this build bundles no default model; \
     `cylstereo export-weights RUN -o W.safetensors` writes one from a training run)"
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

    /// What to call it in messages and reports: the file, or the bundled model's repository path.
    pub fn name(&self) -> String {
        match self {
            Self::File(path) => path.display().to_string(),
            Self::Bundled(m) => format!("{} (bundled)", m.name),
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
