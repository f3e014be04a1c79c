//! The scene every render command draws: a panorama with its depth map (meshed here), or any
//! mesh file; plus the mesh-cutting and metric-scale flags they share.

use super::depth::DeviceArg;
use super::{InputArgs, Stages, parse_size};
use anyhow::{Result, bail};
use clap::Args;
use cylstereo::camera::{DEFAULT_IPD_M, DEFAULT_MERGE_FROM_DEG, DEFAULT_MERGE_TO_DEG};
use cylstereo::depth::{SpherePlanes, WeightsSource};
use cylstereo::mesh::{
    CutOptions, DEFAULT_MAX_TRIANGLES, Mesh, Scale, ScaleOptions, ScaleSource, Simplify, grid_size, load_mesh,
};
use cylstereo::pano::{DepthMap, Panorama, read_depth, read_panorama};
use cylstereo::{Converter, StereoOptions};
use std::path::{Path, PathBuf};

/// Bytes per pixel of a mesh under construction: grid vertex (20), position (12), colour or UV
/// (12), remap (4) and two triangles of indices (24), rounded up for vector slack.
const MESH_BYTES_PER_PIXEL: u64 = 96;

/// Reads a panorama and checks that a per-pixel mesh of it fits the memory budget.
pub fn read_pano_for_mesh(image: &Path, input: &InputArgs) -> Result<Panorama> {
    read_pano_for_grid(image, input, u64::MAX).map(|(pano, _)| pano)
}

/// Reads a panorama and checks that its mesh on the grid of at most `max_triangles` triangles
/// ([`grid_size`]) fits the memory budget; returns the panorama and that grid size.
fn read_pano_for_grid(image: &Path, input: &InputArgs, max_triangles: u64) -> Result<(Panorama, (u32, u32))> {
    let pano = read_panorama(image, &input.read_options())?;
    let (w, h) = pano.size();
    let (gw, gh) = grid_size(w, h, max_triangles);
    input.budget().check(image, "the mesh", u64::from(gw) * u64::from(gh), MESH_BYTES_PER_PIXEL)?;
    Ok((pano, (gw, gh)))
}

/// Reads a panorama and its depth map, checks that they match and that the mesh of them fits
/// the memory budget.
pub fn read_pano_and_depth(
    image: &Path,
    depth_path: &Path,
    input: &InputArgs,
    allow_missing: bool,
) -> Result<(Panorama, DepthMap)> {
    let pano = read_pano_for_mesh(image, input)?;
    let (w, h) = pano.size();
    let depth = read_depth(depth_path, input.budget())?;
    depth.check_size(depth_path, w, h)?;
    depth.validate_with(depth_path, allow_missing)?;
    Ok((pano, depth))
}

/// The ODS eyes: their separation and the pole merge (`stereo`, `video`).
#[derive(Debug, Clone, Args)]
pub struct EyeArgs {
    /// Interpupillary distance in metres.
    #[arg(long, default_value_t = DEFAULT_IPD_M)]
    pub ipd: f64,
    /// Elevation (degrees) where the IPD starts fading to zero towards the poles.
    #[arg(long, default_value_t = DEFAULT_MERGE_FROM_DEG)]
    pub merge_from: f64,
    /// Elevation (degrees) where the IPD reaches zero.
    #[arg(long, default_value_t = DEFAULT_MERGE_TO_DEG)]
    pub merge_to: f64,
}

impl EyeArgs {
    /// `(--merge-from, --merge-to)`, as [`StereoOptions::merge_deg`].
    pub fn merge_deg(&self) -> (f64, f64) {
        (self.merge_from, self.merge_to)
    }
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

/// The depth network, for scenes given as a photo without a depth map.
#[derive(Debug, Clone, Args)]
pub struct DepthNetArgs {
    /// Depth network weights (.safetensors from `export-weights` or `init-weights`); default:
    /// the model bundled with the binary, if this build has one.
    #[arg(long)]
    pub weights: Option<PathBuf>,
    /// Where the depth network runs.
    #[arg(long, value_enum, default_value_t)]
    pub device: DeviceArg,
    /// Network cylinder size WxH (width a multiple of 128); default: the weights' training size.
    #[arg(long, value_parser = parse_size)]
    pub net_size: Option<(u32, u32)>,
    /// Use the network's disparity alone, not its mean with that of the mirror image
    /// (θ → −θ): one forward pass instead of two, slightly less accurate.
    #[arg(long)]
    pub no_mirror: bool,
    /// Keep the network's depth alone: NaN beyond its band (the rows towards the poles) instead
    /// of the ground and ceiling planes fitted to it, and no cross-fade into them.
    #[arg(long)]
    pub band_only: bool,
}

impl DepthNetArgs {
    /// The network these flags choose, loaded once for the scene.
    pub fn converter(&self) -> Result<Converter> {
        Ok(Converter::with_weights(&WeightsSource::resolve(self.weights.clone())?, self.device.choice())?)
    }
}

/// Which scene to draw.
#[derive(Debug, Clone, Args)]
pub struct SceneArgs {
    /// The photo: a 360° panorama (JPEG/PNG/EXR/HDR, equirectangular or cylindrical). Its depth
    /// comes from --depth, or else from the depth network.
    #[arg(value_name = "PHOTO", conflicts_with = "image")]
    pub photo: Option<PathBuf>,
    /// The panorama, as a flag (same as PHOTO).
    #[arg(long)]
    pub image: Option<PathBuf>,
    /// Its depth map (EXR float32 or 16-bit PNG), same projection and size; omitted, the depth
    /// network estimates it.
    #[arg(long)]
    pub depth: Option<PathBuf>,
    /// Any mesh (OBJ, glTF, GLB; Y-up, viewer at the origin looking along −Z) instead of a
    /// panorama. Vertex colours or base-colour textures, unlit.
    #[arg(long, conflicts_with_all = ["photo", "image", "depth"], required_unless_present_any = ["photo", "image"])]
    pub mesh: Option<PathBuf>,
    /// Mesh cutting.
    #[command(flatten)]
    pub cut: CutArgs,
    /// Metric scale.
    #[command(flatten)]
    pub scale: ScaleArgs,
    /// Depth network.
    #[command(flatten)]
    pub net: DepthNetArgs,
    /// Input interpretation.
    #[command(flatten)]
    pub input: InputArgs,
    /// Most triangles of a photo's mesh: a photo whose per-pixel mesh would have more is meshed
    /// on a coarser grid of its projection (1024x512 for any larger 2:1 photo by default) and
    /// coloured by the full-size photo as a texture; its depth is estimated at that grid.
    #[arg(long, default_value_t = DEFAULT_MAX_TRIANGLES)]
    pub max_triangles: u64,
    /// Two triangles per cell of that coarser grid, instead of large triangles where the surface
    /// is flat (within 0.05 % across and 1 % along the line of sight).
    #[arg(long)]
    pub uniform_mesh: bool,
    /// No far layer behind depth edges: what a moved eye sees beside a near object shows the
    /// photo at infinity, as before layers (a mesh file's far layer is dropped too).
    #[arg(long)]
    pub no_layers: bool,
}

/// A scene ready to render ([`cylstereo::PanoScene`] for a photo, or a mesh file): the mesh in
/// metres, the panorama it came from (the backdrop, at full size), its depth in metres (at the
/// mesh's grid size: the photo's, unless the photo was larger than `--max-triangles` allows),
/// and the scale that was applied.
#[derive(Debug)]
pub struct LoadedScene {
    /// The mesh, camera frame, metres.
    pub mesh: Mesh,
    /// The source panorama and its metric depth, if the scene came from one.
    pub pano: Option<(Panorama, DepthMap)>,
    /// The weights of the depth network when it estimated the depth (`None`: read from a file,
    /// or a mesh input).
    pub weights: Option<String>,
    /// Metres per input unit and how it was chosen.
    pub scale: Scale,
    /// The planes that filled the network's depth beyond its band (`None`: `--band-only`, a
    /// depth map from `--depth`, or a mesh input).
    pub planes: Option<SpherePlanes>,
}

impl SceneArgs {
    /// The panorama's path (PHOTO or --image).
    pub fn image_path(&self) -> Option<&Path> {
        self.photo.as_deref().or(self.image.as_deref())
    }

    /// Reads (or estimates) the depth, meshes and scales the scene, reporting stages to
    /// `stages` (`read`, `depth`, `mesh`); the far layer is built for the eyes and moves of
    /// `view` ([`StereoOptions::ipd`], `merge_deg`, `layer_moves_m`) unless `--no-layers`.
    pub fn load(&self, stages: &mut Stages, view: &StereoOptions) -> Result<LoadedScene> {
        let scale_opts = self.scale.options()?;
        let cut = self.cut.options()?;
        if let Some(path) = &self.mesh {
            stages.start("read");
            let mut mesh = load_mesh(path)?;
            if self.no_layers {
                mesh.far = None;
            }
            let s = scale_opts.scale.unwrap_or(1.0);
            mesh.scale(s as f32);
            stages.done("read");
            let scale = Scale { metres_per_unit: s, source: ScaleSource::Given };
            return Ok(LoadedScene { mesh, pano: None, weights: None, scale, planes: None });
        }
        let Some(image) = self.image_path() else { bail!("give a PHOTO (or --image), or --mesh") };
        if self.max_triangles == 0 {
            bail!("--max-triangles must be at least 1");
        }
        stages.start("read");
        let (pano, _) = read_pano_for_grid(image, &self.input, self.max_triangles)?;
        let given = match &self.depth {
            Some(depth_path) => {
                let (w, h) = pano.size();
                let depth = read_depth(depth_path, self.input.budget())?;
                depth.check_size(depth_path, w, h)?;
                depth.validate_with(depth_path, self.cut.allow_missing)?;
                Some(depth)
            }
            None => None,
        };
        stages.done("read");
        let converter = match given {
            Some(_) => Converter::without_network(),
            None => self.net.converter()?,
        };
        let opts = StereoOptions {
            scale: scale_opts,
            cut,
            max_triangles: self.max_triangles,
            simplify: if self.uniform_mesh { None } else { Some(Simplify::default()) },
            net_size: self.net.net_size,
            mirror: !self.net.no_mirror,
            band_only: self.net.band_only,
            layers: view.layers && !self.no_layers,
            ..view.clone()
        };
        let scene = match converter.scene(pano, given, &opts, stages) {
            Err(cylstereo::Error::NoDepth) => {
                bail!("{}: no valid depth values", self.depth.as_deref().unwrap_or(image).display())
            }
            other => other?,
        };
        Ok(LoadedScene {
            mesh: scene.mesh,
            pano: Some((scene.pano, scene.depth)),
            weights: converter.weights_name().map(str::to_owned),
            scale: scene.scale,
            planes: scene.planes,
        })
    }
}
