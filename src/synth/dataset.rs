//! The training layout writer: towns → drives → frames on disk, with sample lists and a
//! manifest.
//!
//! # On-disk layout (version 1)
//! ```text
//! DIR/
//!   dataset.json                    manifest (see crate::synth::manifest::Manifest)
//!   train.txt  val.txt  test.txt    one sample per line: "<drive dir> <frame>", e.g.
//!                                   "train/town00_drive03 000117" (target t = 117)
//!   train/<town>_<drive>/           drives of the training towns (train or val)
//!   test/<town>_<drive>/            drives of the held-out test town
//!     poses.txt                     TUM trajectory, one line per frame:
//!                                   "time tx ty tz qx qy qz qw", camera-to-world, time = i/fps
//!     fov360/ fov270/ fov180/ fov100/   one folder per horizontal FOV crop
//!       rgb/<frame>.png             8-bit sRGB cylinder, crop width × H
//!       depth/<frame>.exr           float32 EXR, channel "Z" = d (m, distance from the
//!                                   vertical axis), NaN for the sky
//!       moving/<frame>.png          8-bit mask: 255 where a moving car or person was hit
//! ```
//! `<frame>` is the zero-padded 6-digit frame index `i` (`000000` …). A sample `"<dir> <t>"`
//! means frames `t − 1, t, t + 1` of `<dir>`; its files are `<dir>/fov<F>/rgb/<t±1>.png` etc.
//! Every crop shares the rows of the full frame and keeps columns `x0 … x0 + width − 1`
//! (listed per crop in the manifest), so crop column `x` looks along
//! `θ = 2π(x0 + x + 0.5)/W − π` with `W` the full width, and row `y` along
//! `h = h_max(2(y + 0.5)/H − 1)`; a point is `d·(sin θ, h, cos θ)` in the camera frame
//! (X right, Y down, Z forward).
//!
//! The world frame is [`crate::synth`]'s (metres, X east, Y down, Z north). The last town is
//! the held-out test town: its drives appear only in `test.txt`, never in `train.txt` or
//! `val.txt`; validation holds whole drives of the training towns
//! ([`super::split::validation_drives`]). Samples exclude static frames
//! ([`super::split::moving_targets`]). All frames are written, static or not, so trajectories
//! stay complete for pose evaluation.

use super::clearance::{CLEARANCE, movers_in_the_way};
use super::crop::Crop;
use super::drive::{DriveConfig, DriveSample, Rig, simulate};
use super::manifest::{
    CameraInfo, CropInfo, DriveInfo, FORMAT, MANIFEST_FILE, Manifest, SplitCounts, SplitInfo, TownInfo, VERSION,
};
use super::render::{Frame, RenderOptions, render};
use crate::rng::hash;
use super::scene::Scene;
use super::split::{moving_targets, validation_drives};
use super::town::{Town, TownConfig};
use crate::camera::{CameraError, Cylinder, StampedPose, write_tum};
use crate::io::{OutputError, write_atomic};
use crate::pano::{DepthMap, write_depth_exr, write_png};
use std::path::{Path, PathBuf};

/// Default horizontal fields of view of the crops (degrees): the paper's FOV experiment.
pub const DEFAULT_FOVS: [u32; 4] = [360, 270, 180, 100];
/// Frame rate of every drive (Hz), as the paper's data.
pub const DEFAULT_FPS: f64 = 5.0;
/// Default minimum camera motion per frame for a training sample (m): at 5 fps, 0.5 m/s. A
/// 0.1 m baseline moves a point 8 m to the side by 0.7°, about one column at 512 wide, the
/// one-pixel motion below which SfMLearner counts a frame as static.
pub const DEFAULT_MIN_STEP: f64 = 0.1;
/// Default share of the training drives held out for validation.
pub const DEFAULT_VAL_FRACTION: f64 = 0.1;

/// What to generate.
#[derive(Debug, Clone, PartialEq)]
pub struct DatasetConfig {
    /// Towns, the last of which is the held-out test town (at least 2).
    pub towns: usize,
    /// Drives per town (at least 1).
    pub drives: usize,
    /// Frames per drive (at least 3, one sample's worth).
    pub frames: usize,
    /// Full frame width (360°).
    pub width: u32,
    /// Frame height.
    pub height: u32,
    /// `tan` of the half vertical field of view.
    pub h_max: f64,
    /// Frame rate (Hz).
    pub fps: f64,
    /// Master seed: the same seed gives byte-identical files.
    pub seed: u64,
    /// Sensor noise standard deviation on sRGB values in `[0, 1]` (0 = none).
    pub noise: f64,
    /// Crop fields of view (degrees, each in `(0, 360]`, no duplicates).
    pub fovs: Vec<u32>,
    /// Minimum camera motion between consecutive frames of a sample (m).
    pub min_step: f64,
    /// Movers within this distance (m) of a drive's camera are left out of the drive
    /// ([`super::clearance`]; 0 = none).
    pub clearance: f64,
    /// Share of the training drives used for validation.
    pub val_fraction: f64,
    /// Chance of stopping at a crossing.
    pub stop_probability: f64,
    /// Range of waiting times at a stop (s).
    pub stop_duration: (f64, f64),
    /// Town generation parameters.
    pub town: TownConfig,
}

impl Default for DatasetConfig {
    fn default() -> Self {
        Self {
            towns: 4,
            drives: 5,
            frames: 1000,
            width: 512,
            height: 128,
            h_max: 1.0,
            fps: DEFAULT_FPS,
            seed: 0,
            noise: 0.0,
            fovs: DEFAULT_FOVS.to_vec(),
            min_step: DEFAULT_MIN_STEP,
            clearance: CLEARANCE,
            val_fraction: DEFAULT_VAL_FRACTION,
            stop_probability: 0.3,
            stop_duration: (2.0, 6.0),
            town: TownConfig::default(),
        }
    }
}

/// What was written.
#[derive(Debug, Clone, PartialEq)]
pub struct DatasetSummary {
    /// The manifest (also written as `dataset.json`).
    pub manifest: Manifest,
    /// Frames rendered.
    pub frames: usize,
}

/// Why a dataset could not be written.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    /// The configuration is impossible.
    #[error("{0}")]
    Config(String),
    /// The camera parameters are invalid.
    #[error(transparent)]
    Camera(#[from] CameraError),
    /// A file could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A folder could not be created.
    #[error("{}: cannot create folder: {reason}", path.display())]
    Folder {
        /// The folder.
        path: PathBuf,
        /// Why.
        reason: std::io::Error,
    },
}

impl DatasetConfig {
    /// The crops, checked.
    pub fn crops(&self) -> Result<Vec<Crop>, SynthError> {
        let mut out: Vec<Crop> = Vec::new();
        for &f in &self.fovs {
            let c = Crop::centred(self.width, f).ok_or_else(|| {
                SynthError::Config(format!(
                    "field of view {f}° must lie in (0, 360] and cover at least one of {} columns",
                    self.width
                ))
            })?;
            if out.iter().any(|o| o.fov_deg == f) {
                return Err(SynthError::Config(format!("field of view {f}° is listed twice")));
            }
            out.push(c);
        }
        if out.is_empty() {
            return Err(SynthError::Config("at least one field of view is needed".into()));
        }
        Ok(out)
    }

    /// Checks the counts and rates.
    pub fn validate(&self) -> Result<(), SynthError> {
        let bad = |m: String| Err(SynthError::Config(m));
        if self.towns < 2 {
            return bad(format!("{} town(s): need at least 2 (training towns plus one held-out test town)", self.towns));
        }
        if self.drives == 0 {
            return bad("need at least 1 drive per town".into());
        }
        if self.frames < 3 {
            return bad(format!("{} frames per drive: need at least 3 (one t−1, t, t+1 sample)", self.frames));
        }
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return bad(format!("frame rate {} must be > 0", self.fps));
        }
        if !(self.noise.is_finite() && (0.0..=1.0).contains(&self.noise)) {
            return bad(format!("noise {} must lie in [0, 1]", self.noise));
        }
        if !(self.min_step.is_finite() && self.min_step >= 0.0) {
            return bad(format!("minimum step {} m must be ≥ 0", self.min_step));
        }
        if !(self.clearance.is_finite() && self.clearance >= 0.0) {
            return bad(format!("clearance {} m must be ≥ 0", self.clearance));
        }
        if !(0.0..1.0).contains(&self.val_fraction) {
            return bad(format!("validation fraction {} must lie in [0, 1)", self.val_fraction));
        }
        Cylinder::new(self.width, self.height, self.h_max)?;
        self.crops()?;
        Ok(())
    }

    /// Seed of town `k`.
    pub fn town_seed(&self, k: usize) -> u64 {
        hash(&[self.seed, 1, k as u64])
    }

    /// Seed of drive `d` of town `k`.
    pub fn drive_seed(&self, k: usize, d: usize) -> u64 {
        hash(&[self.seed, 2, k as u64, d as u64])
    }

    /// The rig of drive `d`: cars and bicycle helmets alternate, so every town has both once it
    /// has two drives.
    pub fn rig(d: usize) -> Rig {
        if d.is_multiple_of(2) { Rig::Car } else { Rig::Bike }
    }
}

/// Name of frame `i`'s files (without extension).
pub fn frame_name(i: usize) -> String {
    format!("{i:06}")
}

/// Generates the dataset into `out` (created if missing). Existing files are replaced only when
/// `force` is true. `progress` is called once per rendered frame.
pub fn write_dataset(
    cfg: &DatasetConfig,
    out: &Path,
    force: bool,
    progress: &(dyn Fn() + Sync),
) -> Result<DatasetSummary, SynthError> {
    cfg.validate()?;
    let camera = Cylinder::new(cfg.width, cfg.height, cfg.h_max)?;
    let crops = cfg.crops()?;
    mkdir(out)?;
    let test_town = cfg.towns - 1;
    let n_train_drives = test_town * cfg.drives;
    let val = validation_drives(n_train_drives, cfg.val_fraction);
    let mut lists: [Vec<String>; 3] = Default::default();
    let mut towns = Vec::with_capacity(cfg.towns);
    let mut frames = 0;
    for k in 0..cfg.towns {
        let role = if k == test_town { "test" } else { "train" };
        let town_name = format!("town{k:02}");
        let scene = Scene::new(Town::generate(&cfg.town, cfg.town_seed(k)));
        let mut drives = Vec::with_capacity(cfg.drives);
        for d in 0..cfg.drives {
            let name = format!("{town_name}_drive{d:02}");
            let dir = format!("{role}/{name}");
            let split = match role {
                "test" => 2,
                _ if val.contains(&(k * cfg.drives + d)) => 1,
                _ => 0,
            };
            let seed = cfg.drive_seed(k, d);
            let rig = DatasetConfig::rig(d);
            let drive_cfg = DriveConfig {
                rig,
                frames: cfg.frames,
                fps: cfg.fps,
                stop_probability: cfg.stop_probability,
                stop_duration: cfg.stop_duration,
            };
            let samples = simulate(&scene.town.streets, &drive_cfg, seed);
            let hidden = movers_in_the_way(&scene.town, &samples, cfg.clearance);
            write_drive(&scene, &hidden, &camera, &crops, &samples, cfg.noise, seed, &out.join(&dir), force, progress)?;
            frames += samples.len();
            let targets = moving_targets(&samples, cfg.min_step);
            lists[split].extend(targets.iter().map(|&t| format!("{dir} {}", frame_name(t))));
            drives.push(DriveInfo {
                name,
                dir,
                split: ["train", "val", "test"][split].into(),
                rig,
                seed,
                frames: samples.len(),
                samples: targets.len(),
                hidden_movers: hidden.iter().filter(|&&h| h).count(),
            });
        }
        towns.push(TownInfo { name: town_name, role: role.into(), seed: cfg.town_seed(k), drives });
    }
    let files = ["train.txt", "val.txt", "test.txt"];
    for (file, lines) in files.iter().zip(&lists) {
        let text: String = lines.iter().map(|l| format!("{l}\n")).collect();
        write_atomic(&out.join(file), force, |w| w.write_all(text.as_bytes()).map_err(|e| e.to_string()))?;
    }
    let manifest = Manifest {
        format: FORMAT.into(),
        version: VERSION,
        camera: CameraInfo {
            model: "cylinder".into(),
            width: cfg.width,
            height: cfg.height,
            h_max: cfg.h_max,
            theta: "column x of the full frame looks along theta = 2*pi*(x + 0.5)/width - pi (0 = forward, +Z)".into(),
            h: "row y has h = h_max*(2*(y + 0.5)/height - 1) (row 0 is up); point = d*(sin theta, h, cos theta), camera X right, Y down, Z forward".into(),
            depth: "d = distance from the camera's vertical axis, metres, float32 EXR channel Z; NaN = sky".into(),
            pose: "TUM 'time tx ty tz qx qy qz qw', camera-to-world, world X east, Y down, Z north, metres".into(),
        },
        fps: cfg.fps,
        frames_per_drive: cfg.frames,
        sequence_length: 3,
        min_step_m: cfg.min_step,
        clearance_m: cfg.clearance,
        noise: cfg.noise,
        seed: cfg.seed,
        crops: crops.iter().map(|c| CropInfo::new(c, cfg.width, cfg.height)).collect(),
        split: SplitInfo {
            train: files[0].into(),
            val: files[1].into(),
            test: files[2].into(),
            counts: SplitCounts { train: lists[0].len(), val: lists[1].len(), test: lists[2].len() },
            train_towns: towns.iter().filter(|t| t.role == "train").map(|t| t.name.clone()).collect(),
            test_towns: towns.iter().filter(|t| t.role == "test").map(|t| t.name.clone()).collect(),
        },
        towns,
    };
    let json = serde_json::to_string_pretty(&manifest).expect("the manifest serialises");
    write_atomic(&out.join(MANIFEST_FILE), force, |w| {
        w.write_all(json.as_bytes()).and_then(|()| w.write_all(b"\n")).map_err(|e| e.to_string())
    })?;
    Ok(DatasetSummary { manifest, frames })
}

fn mkdir(path: &Path) -> Result<(), SynthError> {
    std::fs::create_dir_all(path).map_err(|reason| SynthError::Folder { path: path.to_owned(), reason })
}

/// Renders and writes every frame of one drive, plus its trajectory, without the movers
/// `hidden` marks (those in its way, [`super::clearance`]). Frame `i` is written while
/// frame `i + 1` renders, so encoding overlaps tracing.
#[allow(clippy::too_many_arguments)]
fn write_drive(
    scene: &Scene,
    hidden: &[bool],
    camera: &Cylinder,
    crops: &[Crop],
    samples: &[DriveSample],
    noise: f64,
    seed: u64,
    dir: &Path,
    force: bool,
    progress: &(dyn Fn() + Sync),
) -> Result<(), SynthError> {
    for c in crops {
        for sub in ["rgb", "depth", "moving"] {
            mkdir(&dir.join(c.dir_name()).join(sub))?;
        }
    }
    let mut pending: Option<(usize, Frame)> = None;
    for (i, s) in samples.iter().enumerate() {
        let opts = RenderOptions { noise, seed, frame: i as u64 };
        let (frame, written) = rayon::join(
            || render(&scene.at_without(s.time, hidden), camera, &s.pose, &opts),
            || pending.take().map_or(Ok(()), |(k, f)| write_frame(&f, crops, dir, k, force)),
        );
        written?;
        progress();
        pending = Some((i, frame));
    }
    if let Some((k, f)) = pending {
        write_frame(&f, crops, dir, k, force)?;
    }
    let poses: Vec<StampedPose> = samples.iter().map(|s| StampedPose { time: s.time, pose: s.pose }).collect();
    write_tum(&dir.join("poses.txt"), &poses, force)?;
    Ok(())
}

/// Writes one frame's colour, depth and moving mask for every crop.
fn write_frame(frame: &Frame, crops: &[Crop], dir: &Path, i: usize, force: bool) -> Result<(), SynthError> {
    let name = frame_name(i);
    let rgb8 = frame.to_rgb8();
    let mask: Vec<u8> = frame.moving.iter().map(|&m| if m { 255 } else { 0 }).collect();
    for c in crops {
        let sub = dir.join(c.dir_name());
        let (w, h) = (c.width, frame.height);
        let rgb = image::RgbImage::from_raw(w, h, c.apply(rgb8.as_raw(), frame.width, 3)).expect("crop size");
        write_png(&sub.join("rgb").join(format!("{name}.png")), force, &image::DynamicImage::ImageRgb8(rgb))?;
        let depth = DepthMap { width: w, height: h, data: c.apply(&frame.depth.data, frame.width, 1) };
        write_depth_exr(&sub.join("depth").join(format!("{name}.exr")), &depth, force)?;
        let m = image::GrayImage::from_raw(w, h, c.apply(&mask, frame.width, 1)).expect("crop size");
        write_png(&sub.join("moving").join(format!("{name}.png")), force, &image::DynamicImage::ImageLuma8(m))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_configs_are_refused_with_reasons() {
        let ok = DatasetConfig { frames: 3, ..DatasetConfig::default() };
        assert!(ok.validate().is_ok());
        let msg = |c: DatasetConfig| c.validate().unwrap_err().to_string();
        assert!(msg(DatasetConfig { towns: 1, ..ok.clone() }).contains("held-out"));
        assert!(msg(DatasetConfig { frames: 2, ..ok.clone() }).contains("at least 3"));
        assert!(msg(DatasetConfig { fovs: vec![360, 360], ..ok.clone() }).contains("twice"));
        assert!(msg(DatasetConfig { fovs: vec![400], ..ok.clone() }).contains("(0, 360]"));
        assert!(msg(DatasetConfig { h_max: 0.0, ..ok.clone() }).contains("h_max"));
        assert!(msg(DatasetConfig { clearance: -1.0, ..ok.clone() }).contains("clearance"));
    }

    #[test]
    fn seeds_differ_per_town_and_drive() {
        let c = DatasetConfig::default();
        assert_ne!(c.town_seed(0), c.town_seed(1));
        assert_ne!(c.drive_seed(0, 1), c.drive_seed(1, 0));
        assert_eq!(DatasetConfig::rig(0), Rig::Car);
        assert_eq!(DatasetConfig::rig(1), Rig::Bike);
    }
}
