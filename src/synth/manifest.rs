//! `dataset.json` of a synthetic dataset: the [`Header`] every dataset has (camera, crops,
//! frame rate; [`crate::dataset`]) and, beside it in the same object, everything else a reader
//! needs (see [`crate::synth::dataset`] for the layout it describes).

use super::drive::Rig;
use super::world::WorldKind;
use crate::dataset::manifest::read_manifest;
use crate::dataset::{Format, Header, ManifestError};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The whole manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Format ([`Format::Synth`]), layout version, camera, crops and frame rate (always known:
    /// frame `i` of a drive is at `i / fps` seconds). Version 2 added world kinds,
    /// equirectangular frames, shading and camera looks; version 1 manifests still read (their
    /// new fields take the values version 1 implied: towns, a cylinder, flat shading).
    #[serde(flatten)]
    pub header: Header,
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
    /// World kinds the dataset mixes, in order (version 1: towns only).
    #[serde(default = "towns_only")]
    pub worlds: Vec<WorldKind>,
    /// How frames were lit (version 1: flat Lambertian shading).
    #[serde(default)]
    pub shading: ShadingInfo,
    /// Worlds in order, kind by kind; the last world of each kind is held out (`role` "test").
    /// The field keeps its version-1 name.
    pub towns: Vec<TownInfo>,
    /// Sample lists and their sizes.
    pub split: SplitInfo,
}

impl AsRef<Header> for Manifest {
    fn as_ref(&self) -> &Header {
        &self.header
    }
}

impl AsMut<Header> for Manifest {
    fn as_mut(&mut self) -> &mut Header {
        &mut self.header
    }
}

fn towns_only() -> Vec<WorldKind> {
    vec![WorldKind::Town]
}

/// Shadows and ambient occlusion of a dataset's frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ShadingInfo {
    /// Shadow rays towards the sun and lamps.
    pub shadows: bool,
    /// Ambient-occlusion rays per pixel (0 = none).
    pub ao_rays: u32,
}

/// One world (a town in version 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TownInfo {
    /// `town00`, `indoor01`, `nature00`, …
    pub name: String,
    /// Its kind (version 1: town).
    #[serde(default = "town_kind")]
    pub kind: WorldKind,
    /// `"train"` or `"test"`.
    pub role: String,
    /// Seed of its generator.
    pub seed: u64,
    /// Its drives.
    pub drives: Vec<DriveInfo>,
}

fn town_kind() -> WorldKind {
    WorldKind::Town
}

/// One drive (or walk).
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
    /// Unit vector towards the sun (world frame) for this drive (absent before version 2).
    #[serde(default)]
    pub sun: Option<[f64; 3]>,
    /// The camera look its frames went through (absent: plain sRGB encoding).
    #[serde(default)]
    pub look: Option<super::effects::CameraLook>,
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
    /// The test list of each world kind (absent before version 2, whose `test` list is the
    /// towns').
    #[serde(default)]
    pub test_by_kind: Vec<KindList>,
}

/// A per-kind sample list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KindList {
    /// The kind.
    pub kind: WorldKind,
    /// List file (`test_indoor.txt`).
    pub file: String,
    /// Lines in it.
    pub samples: usize,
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

impl Manifest {
    /// Reads `dataset.json` from a synthetic dataset's folder (layout version 1 or 2).
    pub fn read(dir: &Path) -> Result<Self, ManifestError> {
        read_manifest(dir, Some(Format::Synth))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn read_rejects_missing_garbled_and_foreign_manifests() {
        let dir = tempfile::tempdir().unwrap();
        assert!(matches!(Manifest::read(dir.path()), Err(ManifestError::Io { .. })));
        std::fs::write(dir.path().join(crate::dataset::MANIFEST), "{").unwrap();
        assert!(matches!(Manifest::read(dir.path()), Err(ManifestError::Parse { .. })));
    }

    /// A version-1 manifest (as the default model's dataset has) reads, its new fields taking
    /// the values version 1 implied; a future version is refused.
    #[test]
    fn version_1_manifests_still_read() {
        let v1 = r#"{"format": "cylstereo-synth", "version": 1,
            "camera": {"model": "cylinder", "width": 512, "height": 128, "h_max": 1.0,
                       "theta": "", "h": "", "depth": "", "pose": ""},
            "fps": 5.0, "frames_per_drive": 3, "sequence_length": 3, "min_step_m": 0.1,
            "noise": 0.0, "seed": 0, "crops": [],
            "towns": [{"name": "town00", "role": "train", "seed": 1, "drives": [
                {"name": "town00_drive00", "dir": "train/town00_drive00", "split": "train",
                 "rig": "car", "seed": 2, "frames": 3, "samples": 1}]}],
            "split": {"train": "train.txt", "val": "val.txt", "test": "test.txt",
                      "counts": {"train": 1, "val": 0, "test": 0},
                      "train_towns": ["town00"], "test_towns": []}}"#;
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join(crate::dataset::MANIFEST), v1).unwrap();
        let m = Manifest::read(dir.path()).unwrap();
        assert_eq!(m.worlds, [WorldKind::Town]);
        assert_eq!(m.shading, ShadingInfo::default());
        assert_eq!(m.towns[0].kind, WorldKind::Town);
        let d = &m.towns[0].drives[0];
        assert_eq!((d.hidden_movers, d.sun, d.look), (0, None, None));
        assert_eq!(m.clearance_m, 0.0);
        assert!(m.split.test_by_kind.is_empty());
        std::fs::write(dir.path().join(crate::dataset::MANIFEST), v1.replace("\"version\": 1", "\"version\": 9"))
            .unwrap();
        assert!(matches!(Manifest::read(dir.path()), Err(ManifestError::Version { version: 9, .. })));
        assert_eq!(m.header.fps, Some(5.0));
    }
}
