//! `cylstereo synth`: render synthetic panoramic drives with ground truth in the training layout
//! (see [`cylstereo::synth::dataset`]).

use super::{OutputArgs, parse_size, progress_bar};
use anyhow::{Context, Result, bail};
use clap::Args;
use cylstereo::synth::shade::ShadeOptions;
use cylstereo::synth::{Assets, DatasetConfig, TownConfig, WorldKind, write_dataset_with};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `synth`.
#[derive(Debug, Args)]
pub struct SynthArgs {
    /// World kinds to mix, comma-separated: town, indoor, nature (datasets version 2). Each
    /// kind gets --towns worlds, the last of which is held out for testing. Without it `synth`
    /// makes version-1 towns exactly as before: flat shading, no camera looks, the first towns.
    #[arg(long, value_delimiter = ',')]
    pub worlds: Option<Vec<WorldKind>>,
    /// Worlds per kind (towns, rooms, parks); the last of each kind is held out (at least 2).
    #[arg(long, alias = "per-kind", default_value_t = 4)]
    pub towns: usize,
    /// Drives or walks per world (towns: cars and bicycle helmets alternate; indoors:
    /// hand-held, monopod and helmet cameras; nature: helmet and hand-held).
    #[arg(long, default_value_t = 5)]
    pub drives: usize,
    /// Frames per drive, at 5 fps.
    #[arg(long, default_value_t = 1000)]
    pub frames: usize,
    /// Full 360° frame size WIDTHxHEIGHT of the cylindrical panoramas.
    #[arg(long, value_parser = parse_size, default_value = "512x128")]
    pub size: (u32, u32),
    /// Output folder (created; must be empty or missing unless --force).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Master seed: the same seed and flags give byte-identical files.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Standard deviation of additive sensor noise on sRGB values in [0, 1] (0 = none); only
    /// with --camera-fx none (camera looks have their own noise).
    #[arg(long, default_value_t = 0.0)]
    pub noise: f64,
    /// tan of the half vertical field of view of the cylinder (1 = ±45°, 2 = ±63°).
    #[arg(long, default_value_t = 1.0)]
    pub h_max: f64,
    /// Projection of the frames: `cylinder` (of --h-max) or `equirect` (the whole sphere;
    /// --size must be 2:1).
    #[arg(long, default_value = "cylinder", value_parser = ["cylinder", "equirect"])]
    pub projection: String,
    /// Lighting: `full` traces shadows from the sun and lamps and ambient occlusion; `flat` is
    /// unshadowed Lambertian shading (version 1, e.g. the default model's data). Default:
    /// `full` with --worlds, `flat` without.
    #[arg(long, value_parser = ["full", "flat"])]
    pub shading: Option<String>,
    /// Camera looks: `random` gives each drive its own exposure, white balance, tone curve,
    /// vignetting, sensor noise, blur and JPEG compression (recorded in the manifest); `none`
    /// encodes radiance as plain sRGB (version 1; needed for --noise). Default: `random` with
    /// --worlds, `none` without.
    #[arg(long, value_parser = ["random", "none"])]
    pub camera_fx: Option<String>,
    /// Ambient-occlusion rays per pixel with --shading full.
    #[arg(long, default_value_t = ShadeOptions::default().ao_rays)]
    pub ao_rays: u32,
    /// Folder of photo textures and 3D models made by `scripts/fetch-synth-assets.sh DIR`;
    /// without it worlds use procedural materials and shapes only.
    #[arg(long)]
    pub assets: Option<PathBuf>,
    /// Horizontal fields of view (degrees) of the crops written for every frame.
    #[arg(long, value_delimiter = ',', default_values_t = cylstereo::synth::dataset::DEFAULT_FOVS)]
    pub fov: Vec<u32>,
    /// Minimum camera motion (m) between consecutive frames of a training sample; targets with
    /// less motion on either side are static and left out of the lists.
    #[arg(long, default_value_t = cylstereo::synth::dataset::DEFAULT_MIN_STEP)]
    pub min_step: f64,
    /// Moving cars and people that come within this distance (m) of a drive's camera are left
    /// out of that drive, so none drives through the camera; 0 keeps them all (datasets made
    /// before this rule, e.g. the default model's).
    #[arg(long, default_value_t = cylstereo::synth::clearance::CLEARANCE)]
    pub clearance: f64,
    /// Share of the training towns' drives listed in val.txt instead of train.txt.
    #[arg(long, default_value_t = cylstereo::synth::dataset::DEFAULT_VAL_FRACTION)]
    pub val_fraction: f64,
    /// Output policy.
    #[command(flatten)]
    pub out: OutputArgs,
}

/// Runs `synth`.
pub fn run(args: SynthArgs) -> Result<()> {
    let v2 = args.worlds.is_some();
    let cfg = DatasetConfig {
        towns: args.towns,
        drives: args.drives,
        frames: args.frames,
        width: args.size.0,
        height: args.size.1,
        h_max: args.h_max,
        seed: args.seed,
        noise: args.noise,
        fovs: args.fov,
        min_step: args.min_step,
        clearance: args.clearance,
        val_fraction: args.val_fraction,
        equirect: args.projection == "equirect",
        looks: args.camera_fx.as_deref().unwrap_or(if v2 { "random" } else { "none" }) == "random",
        shade: if args.shading.as_deref().unwrap_or(if v2 { "full" } else { "flat" }) == "flat" {
            ShadeOptions::FLAT
        } else {
            ShadeOptions { shadows: true, ao_rays: args.ao_rays }
        },
        worlds: args.worlds.unwrap_or_else(|| vec![WorldKind::Town]),
        town: if v2 { TownConfig::v2() } else { TownConfig::default() },
        ..DatasetConfig::default()
    };
    cfg.validate()?;
    let assets = match &args.assets {
        Some(dir) => cylstereo::synth::assets::load(dir)?,
        None => Assets::default(),
    };
    if !args.out.force && !is_empty_or_missing(&args.output)? {
        bail!("{}: output folder exists and is not empty (pass --force to write into it)", args.output.display());
    }
    let total = (cfg.worlds.len() * cfg.towns * cfg.drives * cfg.frames) as u64;
    let bar = progress_bar(total, "frames");
    let start = Instant::now();
    let summary = write_dataset_with(&cfg, &assets, &args.output, args.out.force, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let secs = start.elapsed().as_secs_f64();
    let c = summary.manifest.split.counts;
    eprintln!(
        "{}: {} frames in {secs:.1} s ({:.1} frames/s); samples: {} train, {} val, {} test",
        args.output.display(),
        summary.frames,
        summary.frames as f64 / secs.max(1e-9),
        c.train,
        c.val,
        c.test
    );
    Ok(())
}

fn is_empty_or_missing(dir: &Path) -> Result<bool> {
    if !dir.exists() {
        return Ok(true);
    }
    if !dir.is_dir() {
        bail!("{}: output exists and is not a folder", dir.display());
    }
    let mut entries = std::fs::read_dir(dir).with_context(|| format!("{}: cannot list folder", dir.display()))?;
    Ok(entries.next().is_none())
}
