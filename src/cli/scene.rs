//! The scene every render command draws: a panorama with its depth map (meshed here), or any
//! mesh file; plus the mesh-cutting and metric-scale flags they share.

use super::InputArgs;
use crate::mesh::{
    ColorMode, CutOptions, Mesh, MeshOptions, Scale, ScaleOptions, ScaleSource, build_mesh, estimate_scale,
    load_mesh,
};
use crate::pano::{DepthMap, Panorama, read_depth, read_panorama};
use anyhow::{Result, bail};
use clap::Args;
use std::path::{Path, PathBuf};

/// Bytes per pixel of a mesh under construction: grid vertex (20), position (12), colour or UV
/// (12), remap (4) and two triangles of indices (24), rounded up for vector slack.
const MESH_BYTES_PER_PIXEL: u64 = 96;

/// Reads a panorama and its depth map, checks that they match and that the mesh of them fits
/// the memory budget.
pub fn read_pano_and_depth(
    image: &Path,
    depth_path: &Path,
    input: &InputArgs,
    allow_missing: bool,
) -> Result<(Panorama, DepthMap)> {
    let pano = read_panorama(image, &input.read_options())?;
    let (w, h) = pano.size();
    let depth = read_depth(depth_path, input.budget())?;
    depth.check_size(depth_path, w, h)?;
    depth.validate_with(depth_path, allow_missing)?;
    input.budget().check(image, "the mesh", u64::from(w) * u64::from(h), MESH_BYTES_PER_PIXEL)?;
    Ok((pano, depth))
}

/// Discontinuity cutting of per-pixel meshes.
#[derive(Debug, Clone, Args)]
pub struct CutArgs {
    /// Drop triangles whose largest/smallest vertex depth exceeds this ratio.
    #[arg(long, default_value_t = 1.3)]
    pub max_depth_ratio: f32,
    /// Drop triangles seen more edge-on than this angle (degrees between normal and view ray).
    #[arg(long, default_value_t = 88.0)]
    pub max_grazing_deg: f32,
    /// Keep every triangle (no discontinuity cutting).
    #[arg(long)]
    pub no_cut: bool,
    /// Accept scattered NaN depth values as "no depth here" (whole NaN rows always are).
    #[arg(long)]
    pub allow_missing: bool,
}

impl CutArgs {
    /// The checked cut options.
    pub fn options(&self) -> Result<CutOptions> {
        if self.max_depth_ratio.is_nan() || self.max_depth_ratio <= 1.0 {
            bail!("--max-depth-ratio must be > 1 (got {})", self.max_depth_ratio);
        }
        if !(0.0..=90.0).contains(&self.max_grazing_deg) || self.max_grazing_deg == 0.0 {
            bail!("--max-grazing-deg must be in (0, 90] (got {})", self.max_grazing_deg);
        }
        Ok(if self.no_cut {
            CutOptions::NONE
        } else {
            CutOptions { max_depth_ratio: Some(self.max_depth_ratio), max_grazing_deg: Some(self.max_grazing_deg) }
        })
    }
}

/// How depth units become metres.
#[derive(Debug, Clone, Args)]
pub struct ScaleArgs {
    /// Metres per depth unit (skips the automatic estimate). Mesh files are taken as metres
    /// unless this is given.
    #[arg(long)]
    pub scale: Option<f64>,
    /// Camera height above the ground in metres, for the automatic scale from the ground plane.
    #[arg(long, default_value_t = 1.6)]
    pub camera_height: f64,
    /// Where the median depth is put (metres) when no ground plane is found.
    #[arg(long, default_value_t = 4.0)]
    pub median_distance: f64,
}

impl ScaleArgs {
    /// The checked scale options.
    pub fn options(&self) -> Result<ScaleOptions> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 { Ok(v) } else { bail!("{name} must be a positive number of metres (got {v})") }
        };
        Ok(ScaleOptions {
            scale: self.scale.map(|s| positive("--scale", s)).transpose()?,
            camera_height: positive("--camera-height", self.camera_height)?,
            median_distance: positive("--median-distance", self.median_distance)?,
        })
    }
}

/// Which scene to draw.
#[derive(Debug, Clone, Args)]
pub struct SceneArgs {
    /// The panorama (JPEG/PNG/EXR/HDR, equirectangular or cylindrical).
    #[arg(long, required_unless_present = "mesh", requires = "depth")]
    pub image: Option<PathBuf>,
    /// Its depth map (EXR float32 or 16-bit PNG), same projection and size.
    #[arg(long, requires = "image")]
    pub depth: Option<PathBuf>,
    /// Any mesh (OBJ, glTF, GLB; Y-up, viewer at the origin looking along −Z) instead of
    /// --image/--depth. Vertex colours or base-colour textures, unlit.
    #[arg(long, conflicts_with_all = ["image", "depth"])]
    pub mesh: Option<PathBuf>,
    /// Mesh cutting.
    #[command(flatten)]
    pub cut: CutArgs,
    /// Metric scale.
    #[command(flatten)]
    pub scale: ScaleArgs,
    /// Input interpretation.
    #[command(flatten)]
    pub input: InputArgs,
}

/// A scene ready to render: the mesh in metres, the panorama it came from (the backdrop) and
/// the scale that was applied.
#[derive(Debug)]
pub struct LoadedScene {
    /// The mesh, camera frame, metres.
    pub mesh: Mesh,
    /// The source panorama, if the scene came from one.
    pub pano: Option<Panorama>,
    /// Metres per input unit and how it was chosen.
    pub scale: Scale,
}

impl SceneArgs {
    /// Reads, meshes and scales the scene.
    pub fn load(&self) -> Result<LoadedScene> {
        let scale_opts = self.scale.options()?;
        let cut = self.cut.options()?;
        if let Some(path) = &self.mesh {
            let mut mesh = load_mesh(path)?;
            let s = scale_opts.scale.unwrap_or(1.0);
            mesh.scale(s as f32);
            return Ok(LoadedScene { mesh, pano: None, scale: Scale { metres_per_unit: s, source: ScaleSource::Given } });
        }
        let (Some(image), Some(depth_path)) = (&self.image, &self.depth) else {
            bail!("give --image and --depth, or --mesh");
        };
        let (pano, depth) = read_pano_and_depth(image, depth_path, &self.input, self.cut.allow_missing)?;
        let Some(scale) = estimate_scale(&pano.camera, &depth, &scale_opts) else {
            bail!("{}: no valid depth values", depth_path.display());
        };
        let opts = MeshOptions { cut, allow_missing: self.cut.allow_missing, color: ColorMode::Vertex, ..Default::default() };
        let mut mesh = build_mesh(&pano, &depth, &opts)?;
        mesh.scale(scale.metres_per_unit as f32);
        Ok(LoadedScene { mesh, pano: Some(pano), scale })
    }
}
