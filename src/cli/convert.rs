//! `cylstereo convert`: reproject a panorama or depth map between equirectangular and cylindrical.

use super::common::ProjectionArg;
use super::{InputArgs, OutputArgs, parse_size, progress_bar};
use anyhow::{Result, bail};
use clap::Args;
use cylstereo::camera::{PanoCamera, ProjectionKind};
use cylstereo::io::check_output;
use cylstereo::pano::{
    Interp, detect_projection, read_depth, read_panorama, resample_depth, srgb_to_linear, srgb8, write_depth_exr,
    write_image,
};
use image::{DynamicImage, ImageFormat};
use std::path::{Path, PathBuf};

/// Arguments of `convert`.
#[derive(Debug, Args)]
pub struct ConvertArgs {
    /// Input panorama (JPEG/PNG/EXR/HDR) or depth map (single-channel EXR, 16-bit PNG).
    pub input: PathBuf,
    /// Output file: .png/.jpg (8-bit sRGB), .exr/.hdr (linear, for HDR inputs); depth → .exr.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Target projection.
    #[arg(long, value_enum)]
    pub to: ProjectionArg,
    /// tan of the half vertical FOV of a cylindrical output.
    #[arg(long, default_value_t = 1.0)]
    pub out_h_max: f64,
    /// Output size WxH; default keeps the width, with square pixels at the equator.
    #[arg(long, value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// Input interpretation (for the input's own projection).
    #[command(flatten)]
    pub input_args: InputArgs,
    /// Output policy.
    #[command(flatten)]
    pub out: OutputArgs,
}

fn target_camera(args: &ConvertArgs, in_width: u32) -> Result<PanoCamera> {
    let kind = args.to.kind(args.out_h_max);
    let (w, h) = args.size.unwrap_or_else(|| match kind {
        ProjectionKind::Equirect => (in_width, (in_width / 2).max(1)),
        // Square pixels at the equator: H/W = 2·h_max / 2π.
        ProjectionKind::Cylinder { h_max } => {
            (in_width, ((f64::from(in_width) * h_max / std::f64::consts::PI).round() as u32).max(1))
        }
    });
    Ok(PanoCamera::new(kind, w, h)?)
}

fn extension(path: &Path) -> String {
    path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase()
}

/// Runs `convert`.
pub fn run(args: ConvertArgs) -> Result<()> {
    check_output(&args.output, args.out.force)?;
    let ext = extension(&args.output);
    let bar = progress_bar(3, "convert");
    // A single-channel EXR or 16-bit gray PNG is a depth map; it is reprojected as depth.
    if let Ok(depth) = read_depth(&args.input, args.input_args.budget()) {
        bar.inc(1);
        if ext != "exr" {
            bail!("{}: a depth map converts to .exr only", args.output.display());
        }
        let kind = detect_projection(&args.input, depth.width, depth.height, args.input_args.projection_kind())?;
        let src = PanoCamera::new(kind, depth.width, depth.height)?;
        let dst = target_camera(&args, depth.width)?;
        let out = resample_depth(&depth, &src, &dst, Interp::Bilinear);
        bar.inc(1);
        write_depth_exr(&args.output, &out, args.out.force)?;
        bar.finish_and_clear();
        println!("{}: depth {}x{} ({})", args.output.display(), out.width, out.height, dst.kind());
        return Ok(());
    }
    let pano = read_panorama(&args.input, &args.input_args.read_options())?;
    bar.inc(1);
    let dst = target_camera(&args, pano.size().0)?;
    let out = pano.reprojected(dst);
    bar.inc(1);
    let (img, format) = match ext.as_str() {
        "png" => (srgb8(&out.image), ImageFormat::Png),
        "jpg" | "jpeg" => (srgb8(&out.image), ImageFormat::Jpeg),
        "exr" | "hdr" => {
            // Keep scene-linear radiance when the source had it; otherwise linearise the sRGB.
            let linear = out.linear.clone().unwrap_or_else(|| {
                let mut l = out.image.clone();
                l.iter_mut().for_each(|v| *v = srgb_to_linear(*v));
                l
            });
            let format = if ext == "exr" { ImageFormat::OpenExr } else { ImageFormat::Hdr };
            (DynamicImage::ImageRgb32F(linear), format)
        }
        other => bail!("{}: unknown image format '.{other}' (use png, jpg, exr or hdr)", args.output.display()),
    };
    write_image(&args.output, args.out.force, &img, format)?;
    bar.finish_and_clear();
    let (w, h) = out.size();
    println!("{}: {w}x{h} ({})", args.output.display(), dst.kind());
    Ok(())
}
