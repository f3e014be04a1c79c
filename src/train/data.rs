//! Training samples from a dataset folder ([`crate::dataset`]: written by `cylstereo synth` or
//! `cylstereo prepare-video`): the manifest's camera and crops, a sample list (frames
//! `t − 1, t, t + 1` of a drive), `<drive>/<crop>/rgb/<frame>.png` and, when ground truth
//! exists, `<drive>/<crop>/depth/<frame>.exr`.
//!
//! Images are resized to the network size (bilinear) on load; ground-truth depth keeps its own
//! size and is sampled at the network's pixel centres (nearest pixel) for validation and for the
//! ground-truth loss ([`Sample::gt`]). Both resizes are centre-aligned over the crop, so a
//! network pixel's colour and depth come from the same place of the frame.

use super::validate::sample_to_grid;
use crate::dataset::{Header, ManifestError, Split, SplitError, read_split};
use crate::io::MemoryBudget;
use crate::pano::{DepthMap, read_depth_exr};
use burn::tensor::{Device, Tensor, TensorData};
use image::Rgb32FImage;
use image::imageops::FilterType;
use std::path::{Path, PathBuf};

/// Frames per sample: target and one source on each side.
pub const SEQUENCE_LENGTH: usize = 3;

/// Data errors; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    /// A file could not be read.
    #[error("{path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The manifest cannot be read or is not a dataset manifest.
    #[error(transparent)]
    Manifest(#[from] ManifestError),
    /// The frames are not on the cylinder the network trains on.
    #[error(
        "{path}: its frames are {model}, and the network trains on cylinders: make the dataset with --projection cylinder (and --h-max)"
    )]
    NotCylinder {
        /// The manifest.
        path: PathBuf,
        /// The frames' camera model.
        model: String,
    },
    /// A sample list cannot be read or has a malformed line.
    #[error(transparent)]
    List(#[from] SplitError),
    /// The dataset has no crop of the requested field of view.
    #[error("{path}: no {fov}° crop (available: {available:?})")]
    NoCrop {
        /// The manifest.
        path: PathBuf,
        /// Requested FOV (degrees).
        fov: u32,
        /// FOVs present.
        available: Vec<u32>,
    },
    /// An image could not be decoded.
    #[error("{path}: {message}")]
    Image {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// A sample list is empty.
    #[error("{path}: no samples")]
    Empty {
        /// The list.
        path: PathBuf,
    },
}

/// The parts of the manifest training needs (other fields are ignored).
/// One training sample on disk.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleFiles {
    /// RGB frames `t − 1, t, t + 1`.
    pub frames: [PathBuf; SEQUENCE_LENGTH],
    /// Ground-truth depth of the target, when present.
    pub depth: Option<PathBuf>,
}

/// A split of a dataset.
#[derive(Debug, Clone)]
pub struct Dataset {
    /// The samples in list order.
    pub samples: Vec<SampleFiles>,
    /// `h_max` of the cylinder.
    pub h_max: f64,
    /// Full 360° frame size on disk.
    pub full_size: (u32, u32),
    /// First frame column of the chosen crop.
    pub crop_x0: u32,
    /// Width of the chosen crop on disk.
    pub crop_width: u32,
    /// Horizontal field of view of the crop (degrees).
    pub fov: u32,
    /// The dataset folder.
    pub root: PathBuf,
    /// Folder of the chosen crop inside each drive (e.g. `fov360`).
    pub crop_dir: String,
    /// Drive folders of the split relative to `root`, in order of first appearance.
    pub drives: Vec<String>,
    /// Frame rate (Hz), when the manifest records it.
    pub fps: Option<f64>,
}

impl Dataset {
    /// Opens split `split` (`"train"`, `"val"`, …: the list `<split>.txt`) of `dir`, using the
    /// `fov`° crop. A missing list gives an empty split; a present but empty list is an error
    /// only for `"train"`.
    pub fn open(dir: &Path, split: &str, fov: u32) -> Result<Self, DataError> {
        let m = Header::read(dir)?;
        let mpath = dir.join(crate::dataset::MANIFEST);
        if m.camera.model != "cylinder" {
            return Err(DataError::NotCylinder { path: mpath, model: m.camera.model });
        }
        let crop = m.crops.iter().find(|c| c.fov_deg == fov).ok_or_else(|| DataError::NoCrop {
            path: mpath.clone(),
            fov,
            available: m.crops.iter().map(|c| c.fov_deg).collect(),
        })?;
        let split = Split::from(split);
        let list = dir.join(split.file_name());
        let mut samples = Vec::new();
        let mut drives: Vec<String> = Vec::new();
        for s in read_split(dir, &split)?.unwrap_or_default() {
            if !drives.contains(&s.drive) {
                drives.push(s.drive.clone());
            }
            let base = dir.join(&s.drive).join(&crop.dir);
            let frame = |k: usize| base.join("rgb").join(format!("{k:06}.png"));
            let depth = base.join("depth").join(format!("{:06}.exr", s.target));
            samples.push(SampleFiles {
                frames: [frame(s.target - 1), frame(s.target), frame(s.target + 1)],
                depth: depth.exists().then_some(depth),
            });
        }
        if samples.is_empty() && split == Split::Train {
            return Err(DataError::Empty { path: list });
        }
        Ok(Self {
            samples,
            h_max: m.camera.h_max,
            full_size: (m.camera.width, m.camera.height),
            crop_x0: crop.x0,
            crop_width: crop.width,
            fov,
            root: dir.to_owned(),
            crop_dir: crop.dir.clone(),
            drives,
            fps: m.fps,
        })
    }
}

/// A loaded sample: planar RGB `[3, H, W]` frames at the network size, and the target's
/// ground-truth depth at its own size.
#[derive(Debug, Clone)]
pub struct Sample {
    /// Frames `t − 1, t, t + 1`, each `3·H·W` values in `[0, 1]`.
    pub frames: [Vec<f32>; SEQUENCE_LENGTH],
    /// Ground truth of the target at its own size.
    pub depth: Option<DepthMap>,
    /// Ground truth of the target on the network grid, row-major `W·H` values, NaN where unknown
    /// ([`sample_to_grid`]); what the ground-truth loss and [`super::augment`] use.
    pub gt: Option<Vec<f32>>,
}

/// Reads an image as planar RGB at `size` (`W, H`).
pub fn load_rgb(path: &Path, size: (u32, u32)) -> Result<Vec<f32>, DataError> {
    Ok(planar_rgb(&open_rgb(path)?, size))
}

/// Reads an image as float RGB at its own size.
pub fn open_rgb(path: &Path) -> Result<Rgb32FImage, DataError> {
    let img =
        crate::pano::open_image_strict(path).map_err(|message| DataError::Image { path: path.to_owned(), message })?;
    Ok(img.to_rgb32f())
}

/// `img` as planar RGB at `size` (`W, H`; resized with a triangle filter when it differs),
/// values clamped to `[0, 1]`.
pub fn planar_rgb(img: &Rgb32FImage, size: (u32, u32)) -> Vec<f32> {
    let resized;
    let rgb = if img.dimensions() == size {
        img
    } else {
        resized = image::imageops::resize(img, size.0, size.1, FilterType::Triangle);
        &resized
    };
    let n = (size.0 * size.1) as usize;
    let mut out = vec![0.0f32; 3 * n];
    for (i, px) in rgb.pixels().enumerate() {
        for c in 0..3 {
            out[c * n + i] = px.0[c].clamp(0.0, 1.0);
        }
    }
    out
}

/// Loads sample `files` at network size `size`.
pub fn load_sample(files: &SampleFiles, size: (u32, u32)) -> Result<Sample, DataError> {
    let [a, b, c] = &files.frames;
    let frames = [load_rgb(a, size)?, load_rgb(b, size)?, load_rgb(c, size)?];
    let depth = match &files.depth {
        Some(p) => Some(
            read_depth_exr(p, MemoryBudget::default())
                .map_err(|e| DataError::Image { path: p.clone(), message: e.to_string() })?,
        ),
        None => None,
    };
    let gt = depth.as_ref().map(|d| sample_to_grid(d, size.0, size.1).data);
    Ok(Sample { frames, depth, gt })
}

/// A batch as tensors.
#[derive(Debug, Clone)]
pub struct Batch {
    /// Targets `[B, 3, H, W]`.
    pub target: Tensor<4>,
    /// Sources (frames `t − 1` and `t + 1`), each `[B, 3, H, W]`.
    pub sources: Vec<Tensor<4>>,
    /// Ground truth of each target, when every sample has it.
    pub depth: Option<Vec<DepthMap>>,
}

/// Stacks samples into a batch on `device`.
pub fn to_batch(samples: Vec<Sample>, size: (u32, u32), device: &Device) -> Batch {
    let b = samples.len();
    let (w, h) = (size.0 as usize, size.1 as usize);
    let stack = |k: usize| {
        let data: Vec<f32> = samples.iter().flat_map(|s| s.frames[k].iter().copied()).collect();
        Tensor::<4>::from_data(TensorData::new(data, [b, 3, h, w]), device)
    };
    let (prev, target, next) = (stack(0), stack(1), stack(2));
    let depth = samples.into_iter().map(|s| s.depth).collect::<Option<Vec<_>>>();
    Batch { target, sources: vec![prev, next], depth }
}
