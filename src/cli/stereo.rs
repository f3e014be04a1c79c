//! `cylstereo stereo`: a scene → omnidirectional stereo pair (left/right equirectangular
//! panoramas, over-under with the left eye on top, anaglyph) and `report.json`; from a photo
//! also its metric depth (`depth.exr`, `depth_preview.png`) and mesh (`mesh.glb`). The main
//! job: `cylstereo stereo PHOTO -o DIR` estimates the depth with the bundled network and fills
//! it beyond the network's band with the ground and ceiling planes ([`cylstereo::depth::sphere`]).

use super::scene::{EyeArgs, SceneArgs};
use super::{OutputArgs, Stages, parse_size};
use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use cylstereo::StereoOptions;
use cylstereo::camera::OdsCamera;
use cylstereo::export::headset::{
    DEFAULT_JPEG_QUALITY, LayoutFormat, StereoLayout, stereo_file_name, vr_file_name, write_cardboard_vr,
    write_stereo_layout,
};
use cylstereo::export::write_glb;
use cylstereo::io::{check_output, write_atomic};
use cylstereo::pano::{write_depth_exr, write_depth_preview, write_png};
use cylstereo::pipeline::{eye_size, stereo_pair};
use cylstereo::render::background::Fill;
use cylstereo::render::ods_columns::ColumnOptions;
use cylstereo::render::stereo::OdsMethod;
use cylstereo::render::{AnaglyphMode, Renderer, over_under, side_by_side};
use image::{DynamicImage, RgbImage};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// `--method` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// One pass per eye with the exact ODS projection per vertex (default).
    Fast,
    /// The paper's construction: one slit camera per output column.
    Columns,
}

/// `--anaglyph` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AnaglyphArg {
    /// Dubois' least-squares red–cyan matrices.
    Dubois,
    /// Plain colour anaglyph (red from the left eye, green/blue from the right).
    Color,
}

/// `--fill` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FillArg {
    /// The source panorama at infinity, blended across the band edge.
    Backdrop,
    /// Black.
    Black,
}

/// `--format` values: the file format of the over-under / side-by-side images.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    /// JPEG, 4:4:4, with Photo Sphere XMP (what headset players and phones take).
    Jpg,
    /// Lossless PNG.
    Png,
}

/// Arguments of `stereo`.
#[derive(Debug, Args)]
pub struct StereoArgs {
    /// The scene.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Output folder (created if missing).
    #[arg(short, long)]
    pub output: PathBuf,
    /// The eyes.
    #[command(flatten)]
    pub eyes: EyeArgs,
    /// How the eyes are rendered.
    #[arg(long, value_enum, default_value_t = MethodArg::Fast)]
    pub method: MethodArg,
    /// Size of each eye's equirectangular panorama, WxH (default: the input's width, at most
    /// 8192, 2:1).
    #[arg(long, value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// Anaglyph matrices.
    #[arg(long, value_enum, default_value_t = AnaglyphArg::Dubois)]
    pub anaglyph: AnaglyphArg,
    /// What fills pixels no triangle covers (rows outside a cylinder's band, cut edges).
    #[arg(long, value_enum, default_value_t = FillArg::Backdrop)]
    pub fill: FillArg,
    /// Also write the side-by-side layout NAME_360_LR (left eye on the left).
    #[arg(long)]
    pub side_by_side: bool,
    /// File format of NAME_360_TB (and NAME_360_LR); NAME.vr.jpg is always JPEG.
    #[arg(long, value_enum, default_value_t = FormatArg::Jpg)]
    pub format: FormatArg,
    /// JPEG quality (1-100) of the headset files.
    #[arg(long, default_value_t = DEFAULT_JPEG_QUALITY, value_parser = clap::value_parser!(u8).range(1..=100))]
    pub jpeg_quality: u8,
    /// NAME of the headset files NAME_360_TB.jpg, NAME.vr.jpg (default: the input's file stem).
    #[arg(long)]
    pub name: Option<String>,
    /// Output policy.
    #[command(flatten)]
    pub out: OutputArgs,
}

/// File names written into the output folder.
pub const LEFT: &str = "left.png";
/// Right eye.
pub const RIGHT: &str = "right.png";
/// Red–cyan anaglyph.
pub const ANAGLYPH: &str = "anaglyph.png";
/// Sizes, scale and timings.
pub const REPORT: &str = "report.json";

/// The metric depth map (EXR, metres from the vertical axis).
pub const DEPTH: &str = "depth.exr";
/// Its colour preview.
pub const DEPTH_PREVIEW: &str = "depth_preview.png";
/// The metric mesh.
pub const MESH: &str = "mesh.glb";

/// Runs `stereo`.
pub fn run(args: StereoArgs) -> Result<()> {
    let dir = &args.output;
    let from_photo = args.scene.mesh.is_none();
    let format = match args.format {
        FormatArg::Jpg => LayoutFormat::Jpeg(args.jpeg_quality),
        FormatArg::Png => LayoutFormat::Png,
    };
    let name = headset_name(&args)?;
    let (over_under_name, side_by_side_name, vr_name) = (
        stereo_file_name(&name, StereoLayout::OverUnder, format),
        stereo_file_name(&name, StereoLayout::SideBySide, format),
        vr_file_name(&name),
    );
    let mut names = vec![LEFT, RIGHT, over_under_name.as_str(), vr_name.as_str(), ANAGLYPH, REPORT];
    if from_photo {
        names.extend([DEPTH, DEPTH_PREVIEW, MESH]);
    }
    if args.side_by_side {
        names.push(side_by_side_name.as_str());
    }
    let paths: Vec<PathBuf> = names.iter().map(|n| dir.join(n)).collect();
    if dir.exists() && !dir.is_dir() {
        bail!("{}: exists and is not a folder", dir.display());
    }
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create the output folder", dir.display()))?;
    for p in &paths {
        check_output(p, args.out.force)?;
    }
    let estimating = from_photo && args.scene.depth.is_none();
    // read, [depth,] [mesh,] render, composite, write.
    let mut stages = Stages::new(4 + u64::from(from_photo) + u64::from(estimating), "stereo");

    let view = StereoOptions { ipd: args.eyes.ipd, merge_deg: args.eyes.merge_deg(), ..StereoOptions::default() };
    let loaded = args.scene.load(&mut stages, &view)?;
    stages.println(format!("scale: {}", loaded.scale));
    if let Some(planes) = &loaded.planes {
        stages.println(format!("beyond the band: {planes}"));
    }
    let backdrop = loaded.pano.as_ref().map(|(p, _)| p);
    let (w, h) = eye_size(args.size, backdrop);
    OdsCamera::new(w, h, args.eyes.ipd, args.eyes.merge_from, args.eyes.merge_to)
        .context("--ipd/--merge-from/--merge-to/--size")?;
    let opts = StereoOptions {
        ipd: args.eyes.ipd,
        merge_deg: args.eyes.merge_deg(),
        size: Some((w, h)),
        method: match args.method {
            MethodArg::Fast => OdsMethod::Fast,
            MethodArg::Columns => OdsMethod::Columns(ColumnOptions::default()),
        },
        fill: match args.fill {
            FillArg::Backdrop => Fill::Backdrop,
            FillArg::Black => Fill::Black,
        },
        anaglyph: match args.anaglyph {
            AnaglyphArg::Dubois => AnaglyphMode::Dubois,
            AnaglyphArg::Color => AnaglyphMode::Color,
        },
        ..StereoOptions::default()
    };
    let renderer = Renderer::shared()?;
    let force = args.out.force;
    // Each output is encoded and written on its own (a temporary file, then a rename), so they
    // go in parallel; the first error is reported once all have finished. The depth, its
    // preview and the mesh do not wait for the eyes: they are written while the eyes render
    // (on lavapipe the render's front end is single-threaded, which leaves a core free).
    type Job<'a> = Box<dyn FnOnce() -> Result<()> + Send + 'a>;
    let run_all = |jobs: Vec<Job>| jobs.into_par_iter().map(|job| job()).collect::<Result<Vec<()>>>().map(drop);
    let early: Vec<Job> = match &loaded.pano {
        Some((_, depth)) => vec![
            Box::new(|| Ok(write_depth_exr(&dir.join(DEPTH), depth, force)?)),
            Box::new(|| Ok(write_depth_preview(&dir.join(DEPTH_PREVIEW), depth, force)?)),
            Box::new(|| Ok(write_glb(&dir.join(MESH), &loaded.mesh, force)?)),
        ],
        None => Vec::new(),
    };
    let (eyes, early) = std::thread::scope(|scope| {
        let early = scope.spawn(|| run_all(early));
        let eyes = stereo_pair(&loaded.mesh, backdrop, &opts, &mut stages);
        (eyes, early.join().expect("writing does not panic"))
    });
    let [left, right, ana] = match eyes {
        Ok(eyes) => eyes,
        Err(e) => {
            // No folder of some outputs and not others: what was written beside is removed.
            for name in [DEPTH, DEPTH_PREVIEW, MESH] {
                let _ = std::fs::remove_file(dir.join(name));
            }
            return Err(e.into());
        }
    };
    let ou = over_under(&left, &right)?;
    let sbs = args.side_by_side.then(|| side_by_side(&left, &right)).transpose()?;

    stages.start("write");
    let write = |name: &str, img: &RgbImage| write_png(&dir.join(name), force, &DynamicImage::ImageRgb8(img.clone()));
    let mut jobs: Vec<Job> = vec![
        Box::new(|| Ok(write(LEFT, &left)?)),
        Box::new(|| Ok(write(RIGHT, &right)?)),
        Box::new(|| Ok(write_stereo_layout(&dir.join(&over_under_name), &ou, format, force)?)),
        Box::new(|| Ok(write_cardboard_vr(&dir.join(&vr_name), &left, &right, args.jpeg_quality, force)?)),
        Box::new(|| Ok(write(ANAGLYPH, &ana)?)),
    ];
    if let Some(s) = &sbs {
        jobs.push(Box::new(|| Ok(write_stereo_layout(&dir.join(&side_by_side_name), s, format, force)?)));
    }
    let late = run_all(jobs);
    early?;
    late?;
    stages.done("write");
    stages.finish();

    let report = serde_json::json!({
        "input": args.scene.image_path().or(args.scene.mesh.as_deref()).map(|p| p.display().to_string()),
        "input_size": loaded.pano.as_ref().map(|(p, _)| [p.size().0, p.size().1]),
        "depth": match (loaded.weights.is_some(), args.scene.net.no_mirror) {
            (true, false) => "estimated by the depth network, averaged with its mirror image's",
            (true, true) => "estimated by the depth network (no mirror averaging)",
            _ if from_photo => "read from --depth",
            _ => "none (mesh input)",
        },
        "weights": loaded.weights,
        "beyond_band": match &loaded.planes {
            Some(planes) => planes.to_json(),
            None if loaded.weights.is_some() => serde_json::json!("NaN (--band-only)"),
            None => serde_json::Value::Null,
        },
        "adapter": renderer.ctx.describe(),
        "eye_size": [w, h],
        "over_under_size": [w, 2 * h],
        "headset_files": {
            "over_under": over_under_name,
            "side_by_side": args.side_by_side.then_some(&side_by_side_name),
            "cardboard_vr": vr_name,
            "jpeg_quality": args.jpeg_quality,
        },
        "ipd_m": args.eyes.ipd,
        "method": format!("{:?}", args.method).to_lowercase(),
        "scale_m_per_unit": loaded.scale.metres_per_unit,
        "scale_source": loaded.scale.to_string(),
        "triangles": loaded.mesh.triangle_count(),
        "far_layer_triangles": loaded.mesh.far_triangle_count(),
        "timings_s": stages.timings_json(),
        "total_s": stages.timings.iter().map(|(_, t)| t).sum::<f64>(),
    });
    write_report(&dir.join(REPORT), &report, force)?;
    println!("scale: {}", loaded.scale);
    if let Some(planes) = &loaded.planes {
        println!("beyond the band: {planes}");
    }
    for p in &paths {
        println!("{}", p.display());
    }
    Ok(())
}

/// NAME of the headset files: `--name`, else the input's file stem.
fn headset_name(args: &StereoArgs) -> Result<String> {
    if let Some(n) = &args.name {
        if n.is_empty() || n.contains(['/', '\\']) {
            bail!("--name {n:?}: must be a non-empty file name without folders");
        }
        return Ok(n.clone());
    }
    let input = args.scene.image_path().or(args.scene.mesh.as_deref());
    Ok(input.and_then(|p| p.file_stem()).map_or_else(|| "stereo".to_owned(), |s| s.to_string_lossy().into_owned()))
}

/// Writes `report` as pretty JSON, atomically.
pub fn write_report(path: &Path, report: &serde_json::Value, force: bool) -> Result<()> {
    write_atomic(path, force, |w| serde_json::to_writer_pretty(&mut *w, report).map_err(|e| e.to_string()))?;
    Ok(())
}
