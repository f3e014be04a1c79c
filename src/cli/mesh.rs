//! `cylstereo mesh`: panorama + depth → GLB or OBJ mesh.

use super::{InputArgs, OutputArgs, progress_bar};
use crate::export::{MeshFormat, write_glb, write_obj};
use crate::io::check_output;
use crate::mesh::{ColorMode, CutOptions, MeshOptions, build_mesh};
use crate::pano::{read_depth, read_panorama};
use anyhow::{Result, bail};
use clap::Args;
use std::path::PathBuf;

/// Bytes per pixel of a mesh under construction: grid vertex (20), position (12), colour or UV
/// (12), remap (4) and two triangles of indices (24), rounded up for vector slack.
const MESH_BYTES_PER_PIXEL: u64 = 96;

/// Arguments of `mesh`.
#[derive(Debug, Args)]
pub struct MeshArgs {
    /// The panorama (JPEG/PNG/EXR/HDR).
    #[arg(long)]
    pub image: PathBuf,
    /// Its depth map, same projection and size (EXR float32 or 16-bit PNG; NaN/0 = no depth).
    #[arg(long)]
    pub depth: PathBuf,
    /// Output mesh: `.glb` (glTF 2.0 binary) or `.obj` (+ `.mtl`/`.png` when textured).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Use every N-th pixel in both directions.
    #[arg(long, default_value_t = 1)]
    pub step: u32,
    /// Drop triangles whose largest/smallest vertex depth exceeds this ratio.
    #[arg(long, default_value_t = 1.3)]
    pub max_depth_ratio: f32,
    /// Drop triangles seen more edge-on than this angle (degrees between normal and view ray).
    #[arg(long, default_value_t = 88.0)]
    pub max_grazing_deg: f32,
    /// Keep every triangle (no discontinuity cutting).
    #[arg(long)]
    pub no_cut: bool,
    /// Close the top and bottom of the cylinder with caps.
    #[arg(long)]
    pub caps: bool,
    /// Accept scattered NaN depth values as "no depth here" (whole NaN rows always are).
    #[arg(long)]
    pub allow_missing: bool,
    /// Embed the panorama as a texture with UVs instead of per-vertex colours.
    #[arg(long)]
    pub texture: bool,
    /// Input interpretation.
    #[command(flatten)]
    pub input: InputArgs,
    /// Output policy.
    #[command(flatten)]
    pub out: OutputArgs,
}

/// Runs `mesh`.
pub fn run(args: MeshArgs) -> Result<()> {
    let Some(format) = MeshFormat::from_path(&args.output) else {
        bail!("{}: unknown mesh format (use .glb or .obj)", args.output.display());
    };
    check_output(&args.output, args.out.force)?;
    if args.max_depth_ratio.is_nan() || args.max_depth_ratio <= 1.0 {
        bail!("--max-depth-ratio must be > 1 (got {})", args.max_depth_ratio);
    }
    if !(0.0..=90.0).contains(&args.max_grazing_deg) || args.max_grazing_deg == 0.0 {
        bail!("--max-grazing-deg must be in (0, 90] (got {})", args.max_grazing_deg);
    }
    let bar = progress_bar(4, "mesh");
    let pano = read_panorama(&args.image, &args.input.read_options())?;
    bar.inc(1);
    let depth = read_depth(&args.depth, args.input.budget())?;
    depth.check_size(&args.depth, pano.size().0, pano.size().1)?;
    depth.validate_with(&args.depth, args.allow_missing)?;
    bar.inc(1);
    let (w, h) = pano.size();
    args.input.budget().check(
        &args.image,
        "the mesh",
        u64::from(w) * u64::from(h),
        MESH_BYTES_PER_PIXEL,
    )?;
    let opts = MeshOptions {
        step: args.step,
        cut: if args.no_cut {
            CutOptions::NONE
        } else {
            CutOptions {
                max_depth_ratio: Some(args.max_depth_ratio),
                max_grazing_deg: Some(args.max_grazing_deg),
            }
        },
        caps: args.caps,
        color: if args.texture { ColorMode::Texture } else { ColorMode::Vertex },
        allow_missing: args.allow_missing,
    };
    let mesh = build_mesh(&pano, &depth, &opts)?;
    bar.inc(1);
    match format {
        MeshFormat::Glb => write_glb(&args.output, &mesh, args.out.force)?,
        MeshFormat::Obj => write_obj(&args.output, &mesh, args.out.force)?,
    }
    bar.finish_and_clear();
    println!(
        "{}: {} vertices, {} triangles",
        args.output.display(),
        mesh.positions.len(),
        mesh.triangle_count()
    );
    Ok(())
}
