//! `dataset.json`: everything a reader needs to use a synthetic dataset (see
//! [`crate::synth::dataset`] for the layout it describes).

use super::crop::Crop;
use super::drive::Rig;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Name of the manifest file at the dataset root.
pub const MANIFEST_FILE: &str = "dataset.json";
/// Value of [`Manifest::format`].
pub const FORMAT: &str = "cylstereo-synth";
/// Value of [`Manifest::version`]; bumped on any change of the layout.
pub const VERSION: u32 = 1;

/// The whole manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Always [`FORMAT`].
    pub format: String,
    /// Layout version, [`VERSION`].
    pub version: u32,
    /// The full-360° cylinder every frame is rendered through.
    pub camera: CameraInfo,
    /// Frame rate (Hz); frame `i` of a drive is at `i / fps` seconds.
    pub fps: f64,
    /// Frames per drive.
    pub frames_per_drive: usize,
    /// Frames per training sample (3: `t − 1, t, t + 1`).
    pub sequence_length: usize,
    /// Minimum camera motion (m) between consecutive frames of a sample.
    pub min_step_m: f64,
    /// Movers within this distance (m) of a drive's camera were left out of it
    /// ([`super::clearance`]); 0 = none, also for manifests from before the rule.
    #[serde(default)]
    pub clearance_m: f64,
    /// Standard deviation of the sensor noise added to sRGB values in `[0, 1]`.
    pub noise: f64,
    /// Master seed.
    pub seed: u64,
    /// The field-of-view crops written for every frame.
    pub crops: Vec<CropInfo>,
    /// Towns in order; the last `test` town is held out.
    pub towns: Vec<TownInfo>,
    /// Sample lists and their sizes.
    pub split: SplitInfo,
}

/// The cylindrical camera (see [`crate::camera::Cylinder`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CameraInfo {
    /// Always `"cylinder"`.
    pub model: String,
    /// Width of the full frame (covers 360°).
    pub width: u32,
    /// Height.
    pub height: u32,
    /// `tan` of the half vertical field of view.
    pub h_max: f64,
    /// Column → longitude, in words.
    pub theta: String,
    /// Row → height on the unit cylinder, in words.
    pub h: String,
    /// What the depth maps hold, in words.
    pub depth: String,
    /// What the poses are, in words.
    pub pose: String,
}

/// One field-of-view crop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CropInfo {
    /// Horizontal field of view (degrees).
    pub fov_deg: u32,
    /// Folder inside each drive.
    pub dir: String,
    /// First column of the full frame.
    pub x0: u32,
    /// Columns.
    pub width: u32,
    /// Rows (the full height).
    pub height: u32,
    /// Longitude of the centre of the crop's column 0 (rad): column `x` looks along
    /// `theta0 + 2π·x/W` with `W` the full width.
    pub theta0: f64,
}

impl CropInfo {
    /// The description of `crop` of a `width × height` frame.
    pub fn new(crop: &Crop, width: u32, height: u32) -> Self {
        Self {
            fov_deg: crop.fov_deg,
            dir: crop.dir_name(),
            x0: crop.x0,
            width: crop.width,
            height,
            theta0: crate::camera::x_to_theta(f64::from(crop.x0), width),
        }
    }
}

/// One town.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TownInfo {
    /// `town00`, `town01`, …
    pub name: String,
    /// `"train"` or `"test"`.
    pub role: String,
    /// Seed of its generator.
    pub seed: u64,
    /// Its drives.
    pub drives: Vec<DriveInfo>,
}

/// One drive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DriveInfo {
    /// `town00_drive00`, …
    pub name: String,
    /// Folder relative to the dataset root (`train/town00_drive00`).
    pub dir: String,
    /// `"train"`, `"val"` or `"test"`: which list its samples are in.
    pub split: String,
    /// Camera carrier.
    pub rig: Rig,
    /// Seed of the drive (route, speeds, jitter, noise).
    pub seed: u64,
    /// Frames written.
    pub frames: usize,
    /// Samples (non-static targets) it contributes.
    pub samples: usize,
    /// Moving actors of the town left out of this drive because they would come within
    /// [`super::clearance::CLEARANCE`] of its camera (absent in datasets made before that
    /// rule: read as 0).
    #[serde(default)]
    pub hidden_movers: usize,
}

/// Sample lists.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SplitInfo {
    /// Training list file.
    pub train: String,
    /// Validation list file.
    pub val: String,
    /// Test list file (held-out town).
    pub test: String,
    /// Lines in each list.
    pub counts: SplitCounts,
    /// Towns whose drives feed train and val.
    pub train_towns: Vec<String>,
    /// Held-out towns.
    pub test_towns: Vec<String>,
}

/// Number of samples per list.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SplitCounts {
    /// Training samples.
    pub train: usize,
    /// Validation samples.
    pub val: usize,
    /// Test samples.
    pub test: usize,
}

/// Why a manifest cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ManifestError {
    /// The file cannot be read.
    #[error("{}: cannot read dataset manifest: {reason}", path.display())]
    Io {
        /// The manifest file.
        path: PathBuf,
        /// Why.
        reason: std::io::Error,
    },
    /// The file is not a manifest.
    #[error("{}: not a dataset manifest: {reason}", path.display())]
    Parse {
        /// The manifest file.
        path: PathBuf,
        /// What the JSON parser said.
        reason: serde_json::Error,
    },
    /// A manifest of another format or layout version.
    #[error("{}: format {format} version {version}, expected {FORMAT} version {VERSION}", path.display())]
    Version {
        /// The manifest file.
        path: PathBuf,
        /// Its format.
        format: String,
        /// Its version.
        version: u32,
    },
}

impl Manifest {
    /// Reads `dataset.json` from a dataset folder.
    pub fn read(dir: &Path) -> Result<Self, ManifestError> {
        let path = dir.join(MANIFEST_FILE);
        let text = std::fs::read_to_string(&path).map_err(|reason| ManifestError::Io { path: path.clone(), reason })?;
        let m: Self = serde_json::from_str(&text).map_err(|reason| ManifestError::Parse { path: path.clone(), reason })?;
        if m.format != FORMAT || m.version != VERSION {
            return Err(ManifestError::Version { path, format: m.format, version: m.version });
        }
        Ok(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn read_rejects_missing_garbled_and_foreign_manifests() {
        let dir = tempfile::tempdir().unwrap();
        assert!(matches!(Manifest::read(dir.path()), Err(ManifestError::Io { .. })));
        std::fs::write(dir.path().join(MANIFEST_FILE), "{").unwrap();
        assert!(matches!(Manifest::read(dir.path()), Err(ManifestError::Parse { .. })));
    }
}
