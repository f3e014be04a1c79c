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

use super::assets::Assets;
use super::clearance::{CLEARANCE, movers_in_the_way};
use super::crop::Crop;
use super::drive::{DriveConfig, DriveSample, Rig, simulate};
use super::effects::{self, CameraLook};
use super::indoor::{self, IndoorConfig};
use super::manifest::{DriveInfo, KindList, Manifest, ShadingInfo, SplitCounts, SplitInfo, TownInfo};
use super::nature::{self, NatureConfig};
use super::render::{Frame, RenderOptions, render};
use super::scene::Scene;
use super::shade::ShadeOptions;
use super::split::{moving_targets, validation_drives};
use super::town::{self, TownConfig};
use super::walk::simulate_walk;
use super::world::{World, WorldKind};
use crate::camera::{CameraError, Cylinder, Equirect, PanoCamera, StampedPose, write_tum};
use crate::dataset::{CameraInfo, CropInfo, Format, Header, SampleRef, Split, write_manifest, write_split};
use crate::io::OutputError;
use crate::pano::{DepthMap, write_depth_exr, write_png};
use crate::rng::Rng;
use crate::rng::hash;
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
    /// Worlds per kind, the last of each kind held out for testing (at least 2).
    pub towns: usize,
    /// Drives (or walks) per world (at least 1).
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
    /// Indoor generation parameters.
    pub indoor: IndoorConfig,
    /// Nature generation parameters.
    pub nature: NatureConfig,
    /// World kinds to mix (each gets `towns` worlds, its last one held out).
    pub worlds: Vec<WorldKind>,
    /// Render equirectangular frames (whole sphere, `width = 2·height`) instead of the
    /// cylinder of `h_max`.
    pub equirect: bool,
    /// Shadows and ambient occlusion ([`ShadeOptions::FLAT`], the default, reproduces
    /// version-1 frames).
    pub shade: ShadeOptions,
    /// Give each drive a random camera look ([`CameraLook::random`]: exposure, white balance,
    /// tone curve, vignetting, sensor noise, blur, JPEG); off reproduces version-1 frames.
    pub looks: bool,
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
            indoor: IndoorConfig::default(),
            nature: NatureConfig::default(),
            worlds: vec![WorldKind::Town],
            equirect: false,
            shade: ShadeOptions::FLAT,
            looks: false,
        }
    }
}

impl DatasetConfig {
    /// Version 2: every world kind, second-generation towns, shadows and ambient occlusion,
    /// a random camera look per drive (`Default` is version 1: towns as they always were, flat
    /// shading, plain sRGB).
    pub fn v2() -> Self {
        Self {
            worlds: WorldKind::ALL.to_vec(),
            town: TownConfig::v2(),
            shade: ShadeOptions::default(),
            looks: true,
            ..Self::default()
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
            return bad(format!(
                "{} world(s) per kind: need at least 2 (training worlds plus one held-out test world)",
                self.towns
            ));
        }
        if self.worlds.is_empty() {
            return bad("at least one world kind is needed (town, indoor, nature)".into());
        }
        for (i, k) in self.worlds.iter().enumerate() {
            if self.worlds[..i].contains(k) {
                return bad(format!("world kind {k} is listed twice"));
            }
        }
        if self.equirect && self.width != 2 * self.height {
            return bad(format!(
                "an equirectangular frame covers 360°×180°, so its width must be twice its height: {}x{} is not 2:1",
                self.width, self.height
            ));
        }
        // Below this the network's 128-column stride and the crops have no room.
        if self.width < 16 || self.height < 4 {
            return bad(format!("frame size {}x{} is too small (at least 16x4)", self.width, self.height));
        }
        // 16384 columns is 0.02° a pixel, finer than any consumer camera; beyond it a frame
        // (with its linear copy) would not fit the memory budget on this project's machines.
        if self.width > 16384 || self.height > 8192 {
            return bad(format!("frame size {}x{} is too large (at most 16384x8192)", self.width, self.height));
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
        if self.noise > 0.0 && self.looks {
            return bad(format!(
                "noise {} is added to plainly encoded frames; with camera looks on, each drive's look brings its own sensor noise (turn the looks off to use it)",
                self.noise
            ));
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
        self.camera()?;
        self.crops()?;
        Ok(())
    }

    /// The camera every frame is rendered through.
    pub fn camera(&self) -> Result<PanoCamera, SynthError> {
        Ok(if self.equirect {
            PanoCamera::Equirect(Equirect::new(self.width, self.height)?)
        } else {
            PanoCamera::Cylinder(Cylinder::new(self.width, self.height, self.h_max)?)
        })
    }

    /// Seed of town `k`.
    pub fn town_seed(&self, k: usize) -> u64 {
        hash(&[self.seed, 1, k as u64])
    }

    /// Seed of drive `d` of town `k`.
    pub fn drive_seed(&self, k: usize, d: usize) -> u64 {
        hash(&[self.seed, 2, k as u64, d as u64])
    }

    /// Seed of world `k` of `kind` (towns keep [`Self::town_seed`], so version-1 commands make
    /// the same towns).
    pub fn world_seed(&self, kind: WorldKind, k: usize) -> u64 {
        match kind {
            WorldKind::Town => self.town_seed(k),
            _ => hash(&[self.seed, 3, kind as u64, k as u64]),
        }
    }

    /// Seed of drive `d` of world `k` of `kind`.
    pub fn world_drive_seed(&self, kind: WorldKind, k: usize, d: usize) -> u64 {
        match kind {
            WorldKind::Town => self.drive_seed(k, d),
            _ => hash(&[self.seed, 4, kind as u64, k as u64, d as u64]),
        }
    }

    /// The rig of drive `d`: cars and bicycle helmets alternate, so every town has both once it
    /// has two drives.
    pub fn rig(d: usize) -> Rig {
        if d.is_multiple_of(2) { Rig::Car } else { Rig::Bike }
    }

    /// The rig of drive `d` in a world of `kind`: cars and bicycles in towns; hand-held,
    /// monopod and helmet cameras in turn indoors; helmet and hand-held in nature.
    pub fn rig_for(kind: WorldKind, d: usize) -> Rig {
        match kind {
            WorldKind::Town => Self::rig(d),
            WorldKind::Indoor => [Rig::Handheld, Rig::Tripod, Rig::Helmet][d % 3],
            WorldKind::Nature => [Rig::Helmet, Rig::Handheld][d % 2],
        }
    }
}

/// Name of frame `i`'s files (without extension).
pub fn frame_name(i: usize) -> String {
    format!("{i:06}")
}

/// Generates the dataset into `out` (created if missing) with no photo textures or models
/// ([`write_dataset_with`]).
pub fn write_dataset(
    cfg: &DatasetConfig,
    out: &Path,
    force: bool,
    progress: &(dyn Fn() + Sync),
) -> Result<DatasetSummary, SynthError> {
    write_dataset_with(cfg, &Assets::default(), out, force, progress)
}

/// The world `k` of `kind`.
pub fn generate_world(cfg: &DatasetConfig, kind: WorldKind, k: usize, assets: &Assets) -> World {
    let seed = cfg.world_seed(kind, k);
    match kind {
        WorldKind::Town => town::generate_with(&cfg.town, seed, assets),
        WorldKind::Indoor => indoor::generate(&cfg.indoor, seed, assets),
        WorldKind::Nature => nature::generate(&cfg.nature, seed, assets),
    }
}

/// The camera samples of drive `d` (seed `seed`) of `scene`'s world of `kind`: its rig
/// ([`DatasetConfig::rig_for`]) drives the streets or walks the paths.
pub fn drive_samples_for(cfg: &DatasetConfig, scene: &Scene, kind: WorldKind, d: usize, seed: u64) -> Vec<DriveSample> {
    drive_samples(cfg, scene, DatasetConfig::rig_for(kind, d), seed)
}

fn drive_samples(cfg: &DatasetConfig, scene: &Scene, rig: Rig, seed: u64) -> Vec<DriveSample> {
    match scene.world.streets() {
        Some(streets) if !rig.walks() => {
            let drive_cfg = DriveConfig {
                rig,
                frames: cfg.frames,
                fps: cfg.fps,
                stop_probability: cfg.stop_probability,
                stop_duration: cfg.stop_duration,
            };
            simulate(streets, &drive_cfg, seed)
        }
        _ => simulate_walk(&scene.world, rig, cfg.frames, cfg.fps, seed),
    }
}

/// Generates the dataset into `out` (created if missing), dressing worlds with `assets`.
/// Existing files are replaced only when `force` is true. `progress` is called once per
/// rendered frame.
pub fn write_dataset_with(
    cfg: &DatasetConfig,
    assets: &Assets,
    out: &Path,
    force: bool,
    progress: &(dyn Fn() + Sync),
) -> Result<DatasetSummary, SynthError> {
    cfg.validate()?;
    let camera = cfg.camera()?;
    let crops = cfg.crops()?;
    mkdir(out)?;
    let test_world = cfg.towns - 1;
    let n_train_drives = cfg.worlds.len() * test_world * cfg.drives;
    let val = validation_drives(n_train_drives, cfg.val_fraction);
    let mut lists: [Vec<SampleRef>; 3] = Default::default();
    let mut kind_tests: Vec<(WorldKind, Vec<SampleRef>)> = Vec::new();
    let mut towns = Vec::with_capacity(cfg.worlds.len() * cfg.towns);
    let mut frames = 0;
    let mut train_drive = 0;
    for &kind in &cfg.worlds {
        let mut kind_test = Vec::new();
        for k in 0..cfg.towns {
            let role = if k == test_world { "test" } else { "train" };
            let world_name = format!("{kind}{k:02}");
            let mut scene = Scene::new(generate_world(cfg, kind, k, assets));
            let mut drives = Vec::with_capacity(cfg.drives);
            for d in 0..cfg.drives {
                let name = format!("{world_name}_drive{d:02}");
                let dir = format!("{role}/{name}");
                let split = match role {
                    "test" => 2,
                    _ if val.contains(&train_drive) => 1,
                    _ => 0,
                };
                if role == "train" {
                    train_drive += 1;
                }
                let seed = cfg.world_drive_seed(kind, k, d);
                let rig = DatasetConfig::rig_for(kind, d);
                // Version-1 towns keep one light per town; otherwise each drive has its own
                // time of day and weather.
                if cfg.shade != ShadeOptions::FLAT || kind != WorldKind::Town {
                    scene.world.light.redraw_sun_and_sky(&mut Rng::derive(seed, 11));
                }
                let samples = drive_samples(cfg, &scene, rig, seed);
                if samples.len() < 3 {
                    return Err(SynthError::Config(format!(
                        "{name}: the world has no path a {rig:?} camera can follow (generator bug: please report)"
                    )));
                }
                let hidden = movers_in_the_way(&scene.world, &samples, cfg.clearance);
                let look = cfg.looks.then(|| CameraLook::random(&mut Rng::derive(seed, 12)));
                let writer = DriveWriter { scene: &scene, hidden: &hidden, camera: &camera, crops: &crops, cfg, look };
                writer.write(&samples, seed, &out.join(&dir), force, progress)?;
                frames += samples.len();
                let targets = moving_targets(&samples, cfg.min_step);
                let lines = targets.iter().map(|&target| SampleRef { drive: dir.clone(), target });
                if split == 2 {
                    kind_test.extend(lines.clone());
                }
                lists[split].extend(lines);
                let sun = scene.world.light.sun;
                drives.push(DriveInfo {
                    name,
                    dir,
                    split: ["train", "val", "test"][split].into(),
                    rig,
                    seed,
                    frames: samples.len(),
                    samples: targets.len(),
                    hidden_movers: hidden.iter().filter(|&&h| h).count(),
                    sun: Some([sun.x, sun.y, sun.z]),
                    look,
                });
            }
            towns.push(TownInfo { name: world_name, kind, role: role.into(), seed: cfg.world_seed(kind, k), drives });
        }
        kind_tests.push((kind, kind_test));
    }
    let splits = [Split::Train, Split::Val, Split::Test];
    for (split, list) in splits.iter().zip(&lists) {
        write_split(out, split, list, force)?;
    }
    let mut test_by_kind = Vec::new();
    for (kind, list) in &kind_tests {
        let split = Split::Named(format!("test_{kind}"));
        write_split(out, &split, list, force)?;
        test_by_kind.push(KindList { kind: *kind, file: split.file_name(), samples: list.len() });
    }
    let mut camera_info = if cfg.equirect {
        CameraInfo::equirect(cfg.width, cfg.height)
    } else {
        CameraInfo::cylinder(cfg.width, cfg.height, cfg.h_max)
    };
    camera_info.depth =
        "d = distance from the camera's vertical axis, metres, float32 EXR channel Z; NaN = sky (nothing hit)".into();
    camera_info.pose = "TUM 'time tx ty tz qx qy qz qw', camera-to-world, world X east, Y down, Z north, metres".into();
    let manifest = Manifest {
        header: Header {
            format: Format::Synth,
            version: Format::Synth.version(),
            camera: camera_info,
            crops: crops
                .iter()
                .map(|c| CropInfo::new(c.fov_deg, &c.dir_name(), c.x0, c.width, cfg.height, cfg.width))
                .collect(),
            fps: Some(cfg.fps),
        },
        frames_per_drive: cfg.frames,
        sequence_length: 3,
        min_step_m: cfg.min_step,
        clearance_m: cfg.clearance,
        noise: cfg.noise,
        seed: cfg.seed,
        worlds: cfg.worlds.clone(),
        shading: ShadingInfo { shadows: cfg.shade.shadows, ao_rays: cfg.shade.ao_rays },
        split: SplitInfo {
            train: Split::Train.file_name(),
            val: Split::Val.file_name(),
            test: Split::Test.file_name(),
            counts: SplitCounts { train: lists[0].len(), val: lists[1].len(), test: lists[2].len() },
            train_towns: towns.iter().filter(|t| t.role == "train").map(|t| t.name.clone()).collect(),
            test_towns: towns.iter().filter(|t| t.role == "test").map(|t| t.name.clone()).collect(),
            test_by_kind,
        },
        towns,
    };
    write_manifest(out, &manifest, force)?;
    Ok(DatasetSummary { manifest, frames })
}

fn mkdir(path: &Path) -> Result<(), SynthError> {
    std::fs::create_dir_all(path).map_err(|reason| SynthError::Folder { path: path.to_owned(), reason })
}

/// What one drive's frames are rendered and written with.
struct DriveWriter<'a> {
    scene: &'a Scene,
    /// Movers left out of the drive (those in its way, [`super::clearance`]).
    hidden: &'a [bool],
    camera: &'a PanoCamera,
    crops: &'a [Crop],
    cfg: &'a DatasetConfig,
    /// The drive's camera look, if any.
    look: Option<CameraLook>,
}

impl DriveWriter<'_> {
    /// Renders and writes every frame of the drive, plus its trajectory. Frame `i` is written
    /// while frame `i + 1` renders, so encoding overlaps tracing.
    fn write(
        &self,
        samples: &[DriveSample],
        seed: u64,
        dir: &Path,
        force: bool,
        progress: &(dyn Fn() + Sync),
    ) -> Result<(), SynthError> {
        for c in self.crops {
            for sub in ["rgb", "depth", "moving"] {
                mkdir(&dir.join(c.dir_name()).join(sub))?;
            }
        }
        let mut pending: Option<(usize, Frame)> = None;
        for (i, s) in samples.iter().enumerate() {
            let opts = RenderOptions { noise: self.cfg.noise, seed, frame: i as u64, shade: self.cfg.shade };
            let (frame, written) = rayon::join(
                || render(&self.scene.at_without(s.time, self.hidden), self.camera, &s.pose, &opts),
                || pending.take().map_or(Ok(()), |(k, f)| self.write_frame(&f, seed, dir, k, force)),
            );
            written?;
            progress();
            pending = Some((i, frame));
        }
        if let Some((k, f)) = pending {
            self.write_frame(&f, seed, dir, k, force)?;
        }
        let poses: Vec<StampedPose> = samples.iter().map(|s| StampedPose { time: s.time, pose: s.pose }).collect();
        write_tum(&dir.join("poses.txt"), &poses, force)?;
        Ok(())
    }

    /// Writes frame `i`'s colour (through the drive's camera look, if any), depth and moving
    /// mask for every crop.
    fn write_frame(&self, frame: &Frame, seed: u64, dir: &Path, i: usize, force: bool) -> Result<(), SynthError> {
        let rgb8 = match &self.look {
            Some(look) => effects::apply(look, frame.width, frame.height, &frame.linear, seed, i as u64),
            None => frame.to_rgb8(),
        };
        write_frame(frame, &rgb8, self.crops, dir, i, force)
    }
}

/// Writes one frame's colour `rgb8`, depth and moving mask for every crop.
fn write_frame(
    frame: &Frame,
    rgb8: &image::RgbImage,
    crops: &[Crop],
    dir: &Path,
    i: usize,
    force: bool,
) -> Result<(), SynthError> {
    let name = frame_name(i);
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
