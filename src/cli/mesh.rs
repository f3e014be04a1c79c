//! `cylstereo mesh`: panorama + depth → GLB or OBJ mesh.

use super::scene::{CutArgs, read_pano_and_depth};
use super::{InputArgs, OutputArgs, progress_bar};
use anyhow::{Result, bail};
use clap::Args;
use cylstereo::export::{MeshFormat, write_glb, write_obj};
use cylstereo::io::check_output;
use cylstereo::mesh::{ColorMode, MeshOptions, Simplify, build_mesh};
use std::path::PathBuf;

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
    /// Close the top and bottom of the cylinder with caps.
    #[arg(long)]
    pub caps: bool,
    /// Embed the panorama as a texture with UVs instead of per-vertex colours. The mesh is
    /// then adaptive: large triangles where the surface is flat (within 0.05 % across and 1 %
    /// along the line of sight), the per-pixel ones where it is not.
    #[arg(long)]
    pub texture: bool,
    /// With `--texture`: two triangles per grid cell, as with vertex colours (which need every
    /// vertex), instead of the adaptive mesh.
    #[arg(long, requires = "texture")]
    pub uniform_mesh: bool,
    /// Discontinuity cutting.
    #[command(flatten)]
    pub cut: CutArgs,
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
    let cut = args.cut.options()?;
    let bar = progress_bar(4, "mesh");
    let (pano, depth) = read_pano_and_depth(&args.image, &args.depth, &args.input, args.cut.allow_missing)?;
    bar.inc(2);
    let opts = MeshOptions {
        step: args.step,
        cut,
        caps: args.caps,
        color: if args.texture { ColorMode::Texture } else { ColorMode::Vertex },
        allow_missing: args.cut.allow_missing,
        layers: None,
        simplify: (args.texture && !args.uniform_mesh).then(Simplify::default),
    };
    let mesh = build_mesh(&pano, &depth, &opts)?;
    bar.inc(1);
    match format {
        MeshFormat::Glb => write_glb(&args.output, &mesh, args.out.force)?,
        MeshFormat::Obj => write_obj(&args.output, &mesh, args.out.force)?,
    }
    bar.finish_and_clear();
    println!("{}: {} vertices, {} triangles", args.output.display(), mesh.positions.len(), mesh.triangle_count());
    Ok(())
}
