//! A trained run's predictions on a dataset split, written where `cylstereo eval` looks for
//! them (the ground truth's relative paths):
//!
//! - **depth**: `OUT/<drive>/<crop>/depth/<frame>.exr` for every frame of every drive of the
//!   split: the depth network's `1/D` (finest scale; by default averaged with that of the
//!   mirror image, [`crate::depth::mirror`]) at network size, resized bilinearly to the
//!   frame's size on disk (across the seam for 360° frames), as SfMLearner's evaluation
//!   resizes its predictions. The depth is
//!   relative (`eval depth` median-scales it).
//! - **poses**: `OUT/<drive>/poses.txt`, a TUM trajectory chained from the pose network's
//!   motions between consecutive frames. Run on frames `(t − 1, t, t + 1)` the network gives
//!   `M = T_{t→t+1}` with `p_{t+1} = M·p_t` ([`super::pose_vec`]); for camera-to-world poses
//!   `P_{t+1}⁻¹ ∘ P_t = M`, so `P_{t+1} = P_t ∘ M⁻¹`. The chain starts at `P_0 = I`, and its
//!   first link comes from the snippet centred on frame 1 (`T_{1→0}`, `P_1 = P_0 ∘ T_{1→0}`).
//!   Timestamps are those of the drive's ground-truth `poses.txt` when it has one, else
//!   `i / fps` (the manifest's frame rate, 1 Hz when it records none).

use super::checkpoint::{CheckpointError, TrainState, load_checkpoint};
use super::data::{DataError, Dataset, load_rgb, open_rgb, planar_rgb};
use super::models::TrainModels;
use super::pose_vec::vec_to_pose;
use super::video::{VideoError, list_frames};
use crate::camera::{Cylinder, PanoCamera, Pose, StampedPose, TrajectoryError, read_tum, write_tum};
use crate::depth::{GuidedConfig, check_input_size, guided_upsample, mirror_average};
use crate::io::OutputError;
use crate::pano::{DepthMap, sample_bilinear, write_depth_exr};
use burn::module::Module;
use burn::optim::AdamConfig;
use burn::tensor::{Device, Tensor, TensorData};
use image::Rgb32FImage;
use std::path::{Path, PathBuf};

/// Name of a drive's trajectory, in the dataset and in the predictions.
pub const POSES_FILE: &str = "poses.txt";

/// How a disparity at network size is brought to the frame's size.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Upsample {
    /// Depth `1/D` resized bilinearly (SfMLearner's evaluation protocol).
    #[default]
    Bilinear,
    /// Joint bilateral upsampling of `D` guided by the frame at full size, as `cylstereo depth`
    /// does ([`crate::depth::guided`]); 360° frames only.
    Guided,
}

/// What to predict.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PredictOptions {
    /// Split whose drives are predicted (the list `<split>.txt`).
    pub split: String,
    /// Frames (depth) or snippets (poses) per network call.
    pub batch: usize,
    /// Write depth maps.
    pub depth: bool,
    /// Write trajectories.
    pub poses: bool,
    /// Average each disparity with that of the mirror image ([`crate::depth::mirror`]), as
    /// `cylstereo depth` and `stereo` do by default.
    pub mirror: bool,
    /// Size `(W, H)` the depth network runs at; `None` = the run's training size. (Poses are
    /// always predicted at the training size.)
    pub net_size: Option<(u32, u32)>,
    /// How depth maps are brought to the frame's size.
    pub upsample: Upsample,
    /// Overwrite existing outputs.
    pub force: bool,
}

/// What was written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PredictSummary {
    /// Drives predicted.
    pub drives: usize,
    /// Depth maps written.
    pub depth_maps: usize,
    /// Trajectories written.
    pub trajectories: usize,
}

/// Prediction errors; each names the file.
#[derive(Debug, thiserror::Error)]
pub enum PredictError {
    /// The run's checkpoint could not be read.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
    /// The dataset could not be read.
    #[error(transparent)]
    Data(#[from] DataError),
    /// A drive's frames could not be listed.
    #[error(transparent)]
    Frames(#[from] VideoError),
    /// A ground-truth trajectory could not be read.
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
    /// An output could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// Guided upsampling of a crop narrower than 360°.
    #[error("guided upsampling needs full 360° frames; this run was trained on the {fov}° crop")]
    GuidedCrop {
        /// The run's field of view (degrees).
        fov: u32,
    },
    /// The depth network cannot run at the requested size.
    #[error("--net-size: {0}")]
    NetSize(String),
    /// The split lists no drive.
    #[error("{path}: the split lists no samples")]
    EmptySplit {
        /// The list.
        path: PathBuf,
    },
    /// A drive has too few frames for a pose snippet.
    #[error("{dir}: {frames} frames; a trajectory needs at least 3")]
    TooFewFrames {
        /// The drive's frame folder.
        dir: PathBuf,
        /// Frames found.
        frames: usize,
    },
    /// A ground-truth trajectory does not list one pose per frame.
    #[error("{path}: {poses} poses for {frames} frames")]
    PoseCount {
        /// The trajectory.
        path: PathBuf,
        /// Poses in it.
        poses: usize,
        /// Frames of the drive.
        frames: usize,
    },
}

/// A run's networks, loaded for inference.
pub struct TrainedRun {
    /// Where the run stands (configuration, steps).
    pub state: TrainState,
    /// The networks.
    pub models: TrainModels,
}

impl TrainedRun {
    /// Loads `run`'s checkpoint onto `device`.
    pub fn load(run: &Path, device: &Device) -> Result<Self, PredictError> {
        let (state, models, _) = load_checkpoint(run, device, AdamConfig::new().init())?;
        Ok(Self { state, models: models.valid() })
    }
}

/// Stacks planar RGB frames (each `3·H·W`) into `[B, 3, H, W]`.
fn stack(frames: &[&[f32]], (w, h): (u32, u32), device: &Device) -> Tensor<4> {
    let data: Vec<f32> = frames.iter().flat_map(|f| f.iter().copied()).collect();
    Tensor::from_data(TensorData::new(data, [frames.len(), 3, h as usize, w as usize]), device)
}

/// Depth `1/D` of a `w×h` disparity, resized bilinearly to `out` (pixel centres aligned;
/// across the seam when `wrap`, i.e. for a full 360° frame, else clamped at the crop's edges).
fn depth_at(disp: &[f32], (w, h): (u32, u32), out: (u32, u32), wrap: bool) -> DepthMap {
    let depth: Vec<f32> = disp.iter().map(|d| d.recip()).collect();
    let (sx, sy) = (f64::from(w) / f64::from(out.0), f64::from(h) / f64::from(out.1));
    DepthMap::from_fn(out.0, out.1, |x, y| {
        let mut u = (f64::from(x) + 0.5) * sx - 0.5;
        if !wrap {
            u = u.clamp(0.0, f64::from(w - 1));
        }
        let v = (f64::from(y) + 0.5) * sy - 0.5;
        sample_bilinear::<1>(&depth, w, h, u, v)[0]
    })
}

/// Depth of a 360° frame `guide` (full size, on a cylinder of `h_max`) by guided upsampling of
/// its disparity `disp` (network size `size`, computed from the planar frame `planes`), as
/// `cylstereo depth` does.
fn guided_depth(disp: &[f32], planes: &[f32], size: (u32, u32), guide: &Rgb32FImage, h_max: f64) -> DepthMap {
    let n = (size.0 * size.1) as usize;
    let net_guide = Rgb32FImage::from_fn(size.0, size.1, |x, y| {
        let i = (y * size.0 + x) as usize;
        image::Rgb([planes[i], planes[n + i], planes[2 * n + i]])
    });
    let cylinder = |(w, h): (u32, u32)| Cylinder::new(w, h, h_max).expect("a valid dataset cylinder");
    let target = PanoCamera::Cylinder(cylinder(guide.dimensions()));
    let mut depth = guided_upsample(disp, &cylinder(size), &net_guide, guide, &target, &GuidedConfig::default());
    depth.data.iter_mut().for_each(|d| *d = d.recip());
    depth
}

/// Creates `dir` and its parents.
fn create_dir(dir: &Path) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(|source| OutputError::Io { path: dir.to_owned(), source })
}

/// Writes depth maps of every frame in `frames` below `dir/depth/`.
fn predict_depth(
    run: &TrainedRun,
    frames: &[PathBuf],
    dir: &Path,
    set: &Dataset,
    opts: &PredictOptions,
    device: &Device,
    progress: &mut dyn FnMut(),
) -> Result<usize, PredictError> {
    let size = opts.net_size.unwrap_or(run.state.config.size);
    let n = (size.0 * size.1) as usize;
    let wrap = run.state.config.fov == 360;
    let disk_size = (set.crop_width, set.full_size.1);
    let depth_dir = dir.join("depth");
    create_dir(&depth_dir)?;
    for chunk in frames.chunks(opts.batch.max(1)) {
        // Each frame is decoded once: the network's planar copy and the guide come from it.
        let decoded = chunk.iter().map(|f| open_rgb(f)).collect::<Result<Vec<_>, _>>()?;
        let images: Vec<Vec<f32>> = decoded.iter().map(|img| planar_rgb(img, size)).collect();
        // The chunk is one stack of rows of width `size.0`: the mirror maps all its frames.
        let frames = images.concat();
        let forward = |x: &[f32]| {
            let shape = [chunk.len(), 3, size.1 as usize, size.0 as usize];
            run.models
                .depth
                .forward(Tensor::from_data(TensorData::new(x.to_vec(), shape), device))
                .finest()
                .clone()
                .into_data()
                .try_into_vec::<f32>()
                .expect("f32 disparity")
        };
        let disp = if opts.mirror { mirror_average(&frames, size.0 as usize, forward) } else { forward(&frames) };
        for (k, f) in chunk.iter().enumerate() {
            let disp = &disp[k * n..(k + 1) * n];
            let depth = match opts.upsample {
                Upsample::Bilinear => depth_at(disp, size, disk_size, wrap),
                Upsample::Guided => guided_depth(disp, &images[k], size, &decoded[k], set.h_max),
            };
            let name = f.with_extension("exr");
            let name = name.file_name().expect("frame file name");
            write_depth_exr(&depth_dir.join(name), &depth, opts.force)?;
            progress();
        }
    }
    Ok(frames.len())
}

/// Target→next-frame motions `T_{t→t+1}` for `t = 0 … N − 2`.
fn consecutive_motions(
    run: &TrainedRun,
    frames: &[PathBuf],
    opts: &PredictOptions,
    device: &Device,
    progress: &mut dyn FnMut(),
) -> Result<Vec<Pose>, PredictError> {
    let size = run.state.config.size;
    let centres: Vec<usize> = (1..frames.len() - 1).collect();
    // Per centre t: [T_{t→t−1}, T_{t→t+1}]. Frames are read per chunk (its centres and their
    // two outer neighbours), so memory does not grow with the drive's length.
    let mut around = Vec::with_capacity(centres.len());
    for chunk in centres.chunks(opts.batch.max(1)) {
        let first = chunk[0] - 1;
        let images = frames[first..=chunk[chunk.len() - 1] + 1]
            .iter()
            .map(|f| load_rgb(f, size))
            .collect::<Result<Vec<_>, _>>()?;
        let pick = |d: usize| -> Vec<&[f32]> { chunk.iter().map(|&t| images[t + d - 1 - first].as_slice()).collect() };
        // `pick(d)` is frame `t + d − 1` of each centre `t`.
        let target = stack(&pick(1), size, device);
        let sources = [stack(&pick(0), size, device), stack(&pick(2), size, device)];
        let out = run.models.pose.forward(target, &sources);
        let rows = |p: &Tensor<2>| -> Vec<f32> { p.clone().into_data().try_into_vec::<f32>().expect("f32 poses") };
        let (prev, next) = (rows(&out.poses[0]), rows(&out.poses[1]));
        for k in 0..chunk.len() {
            let v = |r: &[f32]| -> [f32; 6] { r[6 * k..6 * k + 6].try_into().expect("6 values") };
            around.push([vec_to_pose(v(&prev)), vec_to_pose(v(&next))]);
            progress();
        }
    }
    // T_{0→1} = T_{1→0}⁻¹; then T_{t→t+1} from the snippet centred on t.
    let mut motions = vec![around[0][0].inverse()];
    motions.extend(around.iter().map(|[_, next]| *next));
    Ok(motions)
}

/// The chained camera-to-world trajectory of consecutive motions (see the module docs).
pub fn chain_motions(motions: &[Pose]) -> Vec<Pose> {
    let mut poses = vec![Pose::default()];
    for m in motions {
        let last = *poses.last().expect("starts with P_0");
        poses.push(last.compose(&m.inverse()));
    }
    poses
}

/// Timestamps of a drive's `n` frames: the ground truth's, or `i / fps`.
fn timestamps(drive: &Path, n: usize, fps: Option<f64>) -> Result<Vec<f64>, PredictError> {
    let gt = drive.join(POSES_FILE);
    if gt.is_file() {
        let poses = read_tum(&gt)?;
        if poses.len() != n {
            return Err(PredictError::PoseCount { path: gt, poses: poses.len(), frames: n });
        }
        return Ok(poses.iter().map(|p| p.time).collect());
    }
    let fps = fps.unwrap_or(1.0);
    Ok((0..n).map(|i| i as f64 / fps).collect())
}

/// Predicts depth and/or trajectories of every drive in split `opts.split` of `data` with `run`'s
/// networks, below `out` (see the module docs); `progress(done, total)` after each frame.
pub fn predict(
    run: &TrainedRun,
    data: &Path,
    out: &Path,
    opts: &PredictOptions,
    device: &Device,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<PredictSummary, PredictError> {
    let config = &run.state.config;
    if opts.upsample == Upsample::Guided && config.fov != 360 {
        return Err(PredictError::GuidedCrop { fov: config.fov });
    }
    let net_size = opts.net_size.unwrap_or(config.size);
    check_input_size(net_size.0 as usize, net_size.1 as usize).map_err(PredictError::NetSize)?;
    let set = Dataset::open(data, &opts.split, config.fov)?;
    if set.drives.is_empty() {
        return Err(PredictError::EmptySplit { path: data.join(format!("{}.txt", opts.split)) });
    }
    let drives: Vec<(String, Vec<PathBuf>)> = set
        .drives
        .iter()
        .map(|d| {
            let rgb = set.root.join(d).join(&set.crop_dir).join("rgb");
            Ok((d.clone(), list_frames(&rgb)?))
        })
        .collect::<Result<_, PredictError>>()?;
    let per_frame = usize::from(opts.depth) + usize::from(opts.poses);
    let total: usize = drives.iter().map(|(_, f)| f.len() * per_frame).sum();
    let mut done = 0usize;
    let mut tick = || {
        done += 1;
        progress(done, total);
    };
    let mut summary = PredictSummary { drives: drives.len(), ..PredictSummary::default() };
    for (drive, frames) in &drives {
        let rgb_dir = set.root.join(drive).join(&set.crop_dir).join("rgb");
        if frames.len() < 3 {
            return Err(PredictError::TooFewFrames { dir: rgb_dir, frames: frames.len() });
        }
        if opts.depth {
            let dir = out.join(drive).join(&set.crop_dir);
            summary.depth_maps += predict_depth(run, frames, &dir, &set, opts, device, &mut tick)?;
        }
        if opts.poses {
            let motions = consecutive_motions(run, frames, opts, device, &mut tick)?;
            // The first and last frames are no snippet's centre; count them here.
            tick();
            tick();
            let times = timestamps(&set.root.join(drive), frames.len(), set.fps)?;
            let stamped: Vec<StampedPose> =
                chain_motions(&motions).into_iter().zip(times).map(|(pose, time)| StampedPose { time, pose }).collect();
            let dir = out.join(drive);
            create_dir(&dir)?;
            write_tum(&dir.join(POSES_FILE), &stamped, opts.force)?;
            summary.trajectories += 1;
        }
    }
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn chaining_inverts_consecutive_motions_of_known_poses() {
        let truth: Vec<Pose> = (0..5)
            .map(|i| {
                let i = f64::from(i);
                Pose::from_yaw_pitch_roll(0.1 * i, 0.02 * i, -0.01 * i, DVec3::new(0.3 * i, 0.0, i))
            })
            .collect();
        // T_{t→t+1} maps frame-t points into frame t+1: P_{t+1}⁻¹ ∘ P_t.
        let motions: Vec<Pose> = truth.windows(2).map(|w| w[0].relative_to(&w[1])).collect();
        let chained = chain_motions(&motions);
        assert_eq!(chained.len(), truth.len());
        let base = truth[0].inverse();
        for (c, t) in chained.iter().zip(&truth) {
            let expect = base.compose(t);
            assert!((c.translation - expect.translation).length() < 1e-9);
            assert!(c.rotation.angle_between(expect.rotation) < 1e-9);
        }
    }

    #[test]
    fn depth_is_resized_to_the_frame_size_across_the_seam_only_when_wrapping() {
        // Disparities 1 and 0.5 in the two columns: depths 1 and 2.
        let disp = [1.0, 0.5, 1.0, 0.5];
        let wrapped = depth_at(&disp, (2, 2), (4, 2), true);
        assert_eq!((wrapped.width, wrapped.height), (4, 2));
        // Output column 0 (input x = −0.25) blends the last column into the first.
        assert!((wrapped.get(0, 0) - 1.25).abs() < 1e-6, "{}", wrapped.get(0, 0));
        assert!((wrapped.get(1, 1) - 1.25).abs() < 1e-6);
        let crop = depth_at(&disp, (2, 2), (4, 2), false);
        assert_eq!(crop.get(0, 0), 1.0);
        assert_eq!(crop.get(3, 0), 2.0);
    }
}
