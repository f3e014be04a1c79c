//! `cylstereo stereo`: a scene → omnidirectional stereo pair (left/right equirectangular
//! panoramas, over-under with the left eye on top, anaglyph) and `report.json`.

use super::scene::SceneArgs;
use super::{OutputArgs, parse_size, progress_bar};
use crate::camera::{DEFAULT_IPD_M, DEFAULT_MERGE_FROM_DEG, DEFAULT_MERGE_TO_DEG, OdsCamera};
use crate::io::{check_output, write_atomic};
use crate::pano::write_png;
use crate::render::background::{Backdrop, Fill};
use crate::render::ods_columns::ColumnOptions;
use crate::render::stereo::{OdsMethod, render_eyes};
use crate::render::{AnaglyphMode, Frame, Renderer, Scene, anaglyph, over_under, side_by_side};
use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use image::{DynamicImage, RgbImage};
use std::path::{Path, PathBuf};
use std::time::Instant;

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

/// Arguments of `stereo`.
#[derive(Debug, Args)]
pub struct StereoArgs {
    /// The scene.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Output folder (created if missing).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Interpupillary distance in metres.
    #[arg(long, default_value_t = DEFAULT_IPD_M)]
    pub ipd: f64,
    /// How the eyes are rendered.
    #[arg(long, value_enum, default_value_t = MethodArg::Fast)]
    pub method: MethodArg,
    /// Size of each eye's equirectangular panorama, WxH (default: the input's width, 2:1).
    #[arg(long, value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// Elevation (degrees) where the IPD starts fading to zero towards the poles.
    #[arg(long, default_value_t = DEFAULT_MERGE_FROM_DEG)]
    pub merge_from: f64,
    /// Elevation (degrees) where the IPD reaches zero.
    #[arg(long, default_value_t = DEFAULT_MERGE_TO_DEG)]
    pub merge_to: f64,
    /// Anaglyph matrices.
    #[arg(long, value_enum, default_value_t = AnaglyphArg::Dubois)]
    pub anaglyph: AnaglyphArg,
    /// What fills pixels no triangle covers (rows outside a cylinder's band, cut edges).
    #[arg(long, value_enum, default_value_t = FillArg::Backdrop)]
    pub fill: FillArg,
    /// Also write the side-by-side layout (left eye on the left).
    #[arg(long)]
    pub side_by_side: bool,
    /// Output policy.
    #[command(flatten)]
    pub out: OutputArgs,
}

/// File names written into the output folder.
pub const LEFT: &str = "left.png";
/// Right eye.
pub const RIGHT: &str = "right.png";
/// Over-under, left eye on top.
pub const OVER_UNDER: &str = "stereo_over_under.png";
/// Side-by-side, left eye on the left.
pub const SIDE_BY_SIDE: &str = "stereo_side_by_side.png";
/// Red–cyan anaglyph.
pub const ANAGLYPH: &str = "anaglyph.png";
/// Sizes, scale and timings.
pub const REPORT: &str = "report.json";

/// Runs `stereo`.
pub fn run(args: StereoArgs) -> Result<()> {
    let dir = &args.output;
    let mut names = vec![LEFT, RIGHT, OVER_UNDER, ANAGLYPH, REPORT];
    if args.side_by_side {
        names.push(SIDE_BY_SIDE);
    }
    let paths: Vec<PathBuf> = names.iter().map(|n| dir.join(n)).collect();
    if dir.exists() && !dir.is_dir() {
        bail!("{}: exists and is not a folder", dir.display());
    }
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create the output folder", dir.display()))?;
    for p in &paths {
        check_output(p, args.out.force)?;
    }
    let bar = progress_bar(5, "stereo");
    let mut timings = Vec::new();
    let mut t = Instant::now();
    let mut lap = |name: &str, bar: &indicatif::ProgressBar| {
        timings.push((name.to_owned(), t.elapsed().as_secs_f64()));
        t = Instant::now();
        bar.inc(1);
    };

    let scene_in = args.scene.load()?;
    bar.println(format!("scale: {}", scene_in.scale));
    let (w, h) = args.size.unwrap_or_else(|| {
        let w = scene_in.pano.as_ref().map_or(2048, |p| p.size().0);
        (w, (w / 2).max(1))
    });
    let ods = OdsCamera::new(w, h, args.ipd, args.merge_from, args.merge_to)
        .context("--ipd/--merge-from/--merge-to/--size")?;
    lap("load+mesh", &bar);

    let renderer = Renderer::shared()?;
    let scene = Scene::new(&scene_in.mesh)?;
    lap("upload", &bar);
    let method = match args.method {
        MethodArg::Fast => OdsMethod::Fast,
        MethodArg::Columns => OdsMethod::Columns(ColumnOptions::default()),
    };
    let [left, right] = render_eyes(&scene, &ods, method)?;
    lap("render", &bar);

    let fill = match args.fill {
        FillArg::Backdrop => Fill::Backdrop,
        FillArg::Black => Fill::Black,
    };
    let eq = ods.equirect();
    let finish = |f: &Frame| match &scene_in.pano {
        Some(p) => Backdrop::new(p, fill).composite(f, |x, y| eq.direction(f64::from(x), f64::from(y))),
        None => f.to_rgb(),
    };
    let (left, right) = (finish(&left), finish(&right));
    let mode = match args.anaglyph {
        AnaglyphArg::Dubois => AnaglyphMode::Dubois,
        AnaglyphArg::Color => AnaglyphMode::Color,
    };
    let ana = anaglyph(&left, &right, mode)?;
    let ou = over_under(&left, &right)?;
    let sbs = args.side_by_side.then(|| side_by_side(&left, &right)).transpose()?;
    lap("composite", &bar);

    let write = |name: &str, img: &RgbImage| write_png(&dir.join(name), args.out.force, &DynamicImage::ImageRgb8(img.clone()));
    write(LEFT, &left)?;
    write(RIGHT, &right)?;
    write(OVER_UNDER, &ou)?;
    write(ANAGLYPH, &ana)?;
    if let Some(s) = &sbs {
        write(SIDE_BY_SIDE, s)?;
    }
    lap("write", &bar);
    bar.finish_and_clear();

    let report = serde_json::json!({
        "adapter": renderer.ctx.describe(),
        "eye_size": [w, h],
        "over_under_size": [ou.width(), ou.height()],
        "ipd_m": args.ipd,
        "method": format!("{:?}", args.method).to_lowercase(),
        "scale_m_per_unit": scene_in.scale.metres_per_unit,
        "scale_source": scene_in.scale.to_string(),
        "triangles": scene_in.mesh.triangle_count(),
        "timings_s": timings.iter().map(|(k, v)| (k.clone(), serde_json::json!(v))).collect::<serde_json::Map<_, _>>(),
    });
    write_report(&dir.join(REPORT), &report, args.out.force)?;
    println!("scale: {}", scene_in.scale);
    for p in &paths {
        println!("{}", p.display());
    }
    Ok(())
}

/// Writes `report` as pretty JSON, atomically.
pub fn write_report(path: &Path, report: &serde_json::Value, force: bool) -> Result<()> {
    write_atomic(path, force, |w| serde_json::to_writer_pretty(&mut *w, report).map_err(|e| e.to_string()))?;
    Ok(())
}
