//! A user's panoramic video as a training dataset (`cylstereo prepare-video`): a folder of
//! equirectangular frames (sorted by name) or a video file decoded by the system `ffmpeg` at a
//! chosen frame rate, reprojected once to the training cylinder and written in the layout of
//! [`super::data`] (one drive `video/`, crop `fov360`, no ground truth).
//!
//! Static frames are skipped: a frame is kept only when its mean absolute sRGB difference from
//! the last kept frame (on the cylinder) is at least `min_diff` — SfMLearner's removal of
//! frames without camera motion, which carry no depth signal.

use crate::camera::{Cylinder, PanoCamera};
use crate::dataset::{CameraInfo, CropInfo, Format, Header, SampleRef, Split, write_manifest, write_split};
use crate::io::OutputError;
use crate::pano::{PanoError, ReadOptions, ffmpeg, read_panorama, write_srgb_png};
use image::Rgb32FImage;
use serde::{Deserialize, Serialize};

use std::path::{Path, PathBuf};
use std::process::Stdio;

/// Drive folder of a prepared video.
pub const DRIVE_DIR: &str = "video";
/// Crop folder (the full cylinder).
pub const CROP_DIR: &str = "fov360";
/// Default static-frame threshold: mean |ΔsRGB| of 0.01 is above 8-bit quantisation and typical
/// compression noise (≈ 0.004) yet below the change a few pixels of camera motion makes on
/// textured scenes.
pub const DEFAULT_MIN_DIFF: f64 = 0.01;
/// Image extensions read from a frame folder.
const FRAME_EXTENSIONS: [&str; 5] = ["png", "jpg", "jpeg", "exr", "hdr"];

/// What to produce.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VideoConfig {
    /// Cylinder size `(W, H)`.
    pub size: (u32, u32),
    /// Cylinder `h_max`.
    pub h_max: f64,
    /// Frame rate for decoding video files (Hz).
    pub fps: f64,
    /// Static-frame threshold (mean absolute sRGB difference).
    pub min_diff: f64,
    /// Overwrite existing files.
    pub force: bool,
    /// Use truncated or corrupt frames anyway (see [`ReadOptions::allow_truncated`]).
    pub allow_truncated: bool,
}

/// `prepare-video` errors.
#[derive(Debug, thiserror::Error)]
pub enum VideoError {
    /// `ffmpeg` is missing or failed.
    #[error(transparent)]
    Ffmpeg(#[from] crate::pano::ffmpeg::FfmpegError),
    /// Too few frames survive.
    #[error("{input}: {kept} moving frames after skipping static ones (need at least 3)")]
    TooFewFrames {
        /// The input.
        input: PathBuf,
        /// Frames kept.
        kept: usize,
    },
    /// A folder could not be read or created.
    #[error("{path}")]
    Io {
        /// The path.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A frame could not be read.
    #[error(transparent)]
    Pano(#[from] PanoError),
    /// An output could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The cylinder is invalid.
    #[error(transparent)]
    Camera(#[from] crate::camera::CameraError),
}

/// `dataset.json` of a prepared video: the [`Header`] and where the frames came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VideoManifest {
    /// Format ([`Format::Video`]), camera and the one 360° crop; no frame rate (frames are
    /// kept by motion, not by time).
    #[serde(flatten)]
    pub header: Header,
    /// The video file or frame folder.
    pub source: String,
    /// Frames decoded.
    pub frames: usize,
    /// Frames kept (moving enough).
    pub kept: usize,
    /// The motion threshold frames were kept by (mean absolute sRGB difference).
    pub min_diff: f64,
}

/// What was written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct VideoSummary {
    /// Input frames.
    pub frames: usize,
    /// Frames written.
    pub kept: usize,
    /// Training samples listed.
    pub samples: usize,
}

/// Image files of `dir`, sorted by name.
pub fn list_frames(dir: &Path) -> Result<Vec<PathBuf>, VideoError> {
    let io = |source| VideoError::Io { path: dir.to_owned(), source };
    let mut frames: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(io)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension()
                .and_then(|e| e.to_str())
                .is_some_and(|e| FRAME_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()))
        })
        .collect();
    frames.sort();
    Ok(frames)
}

/// Decodes `video` with `ffmpeg` at `fps` into PNGs in `dir`, returning them in order.
pub fn decode_video(video: &Path, fps: f64, dir: &Path) -> Result<Vec<PathBuf>, VideoError> {
    let args: Vec<std::ffi::OsString> = vec![
        "-nostdin".into(),
        "-hide_banner".into(),
        "-loglevel".into(),
        "error".into(),
        "-i".into(),
        video.as_os_str().to_owned(),
        "-vf".into(),
        format!("fps={fps}").into(),
        dir.join("%06d.png").into_os_string(),
    ];
    let child = ffmpeg::spawn("ffmpeg", &args, video, Stdio::null(), Stdio::null())?;
    ffmpeg::finish(child, "ffmpeg", video)?;
    list_frames(dir)
}

/// Mean absolute difference of two same-size images.
fn mean_abs_diff(a: &Rgb32FImage, b: &Rgb32FImage) -> f64 {
    let s: f64 = a.iter().zip(b.iter()).map(|(x, y)| f64::from((x - y).abs())).sum();
    s / a.len().max(1) as f64
}

/// Converts `input` (frame folder or video file) into a dataset at `out`, calling `progress`
/// after each input frame with (done, total).
pub fn prepare_video(
    input: &Path,
    out: &Path,
    cfg: &VideoConfig,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<VideoSummary, VideoError> {
    let scratch;
    let frames = if input.is_dir() {
        list_frames(input)?
    } else {
        scratch = tempfile::tempdir().map_err(|source| VideoError::Io { path: input.to_owned(), source })?;
        decode_video(input, cfg.fps, scratch.path())?
    };
    let cyl = PanoCamera::Cylinder(Cylinder::new(cfg.size.0, cfg.size.1, cfg.h_max)?);
    let rgb_dir = out.join(DRIVE_DIR).join(CROP_DIR).join("rgb");
    std::fs::create_dir_all(&rgb_dir).map_err(|source| VideoError::Io { path: rgb_dir.clone(), source })?;
    let mut last: Option<Rgb32FImage> = None;
    let mut kept = 0usize;
    for (i, f) in frames.iter().enumerate() {
        let pano = read_panorama(f, &ReadOptions { allow_truncated: cfg.allow_truncated, ..ReadOptions::default() })?
            .reprojected(cyl);
        let moving = last.as_ref().is_none_or(|l| mean_abs_diff(l, &pano.image) >= cfg.min_diff);
        if moving {
            write_srgb_png(&rgb_dir.join(format!("{kept:06}.png")), cfg.force, &pano.image)?;
            last = Some(pano.image);
            kept += 1;
        }
        progress(i + 1, frames.len());
    }
    if kept < 3 {
        return Err(VideoError::TooFewFrames { input: input.to_owned(), kept });
    }
    let list: Vec<SampleRef> = (1..kept - 1).map(|target| SampleRef { drive: DRIVE_DIR.into(), target }).collect();
    let (w, h) = cfg.size;
    let manifest = VideoManifest {
        header: Header {
            format: Format::Video,
            version: Format::Video.version(),
            camera: CameraInfo::cylinder(w, h, cfg.h_max),
            crops: vec![CropInfo::new(360, CROP_DIR, 0, w, h, w)],
            fps: None,
        },
        source: input.display().to_string(),
        frames: frames.len(),
        kept,
        min_diff: cfg.min_diff,
    };
    write_split(out, &Split::Train, &list, cfg.force)?;
    write_manifest(out, &manifest, cfg.force)?;
    Ok(VideoSummary { frames: frames.len(), kept, samples: kept - 2 })
}
