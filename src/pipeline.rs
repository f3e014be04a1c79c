//! The whole job in a few calls: a panorama → its depth → a metric mesh → an omnidirectional
//! stereo pair, with the network and the renderer loaded once in a [`Converter`].
//!
//! The steps are those of `cylstereo stereo` (which runs on this module):
//! 1. **depth** ([`Converter::depth`]): the network's relative depth on its cylinder, upsampled
//!    to the photo's own camera, and (unless [`StereoOptions::band_only`]) the floor and
//!    ceiling planes beyond its band ([`crate::depth::sphere`]);
//! 2. **mesh** ([`Converter::mesh`]; [`Converter::scene`] is steps 1 and 2): the metric scale ([`crate::mesh::estimate_scale`]: from the ground
//!    plane at [`crate::mesh::ScaleOptions::camera_height`], else the median), one vertex per
//!    pixel of the photo or of a coarser grid when the photo's mesh would exceed
//!    [`StereoOptions::max_triangles`] (then coloured from the full photo as a texture), depth
//!    edges cut, and the far layer behind them ([`StereoOptions::layers`]; on a grid it is
//!    coloured from the grid's photo);
//! 3. **stereo** ([`Converter::stereo`]): both ODS eyes rendered ([`crate::render::stereo`]),
//!    what no triangle covers filled from the photo at infinity, and the anaglyph; or any
//!    other [`View`] of the scene from any pose ([`Converter::render_view`]).
//!
//! Each step is a call of its own, so a caller can change what flows between them:
//!
//! ```
//! use cylstereo::camera::{Pinhole, Pose};
//! use cylstereo::pano::{ReadOptions, read_panorama};
//! use cylstereo::render::background::Fill;
//! use cylstereo::{Converter, StereoOptions, View};
//! # fn main() -> Result<(), cylstereo::Error> {
//! let photo = read_panorama("assets/samples/venice.exr".as_ref(), &ReadOptions::default())?;
//! let converter = Converter::new()?;
//! let opts = StereoOptions::default();
//! let depth = converter.depth(&photo, &opts)?; // relative depth, the floor and ceiling planes
//! let scene = converter.mesh(photo, depth, &opts)?; // metres: 1.6 m to the floor plane
//! // A 90° view looking right (yaw +90°) from 30 cm forward of the photo's centre.
//! let pose = Pose::from_yaw_pitch_roll(90f64.to_radians(), 0.0, 0.0, glam::DVec3::new(0.0, 0.0, 0.3));
//! let view = View::Pinhole(Pinhole::from_hfov(320, 240, 90.0)?);
//! let image = converter.render_view(&scene.mesh, Some(&scene.pano), &view, &pose, Fill::Backdrop)?;
//! assert_eq!(image.dimensions(), (320, 240));
//! # Ok(())
//! # }
//! ```
//!
//! ```
//! use cylstereo::pano::{ReadOptions, read_panorama};
//! use cylstereo::{Converter, StereoOptions};
//! # fn main() -> Result<(), cylstereo::Error> {
//! let photo = read_panorama("assets/samples/venice.exr".as_ref(), &ReadOptions::default())?;
//! let converter = Converter::new()?; // the bundled model, on the CPU
//! let out = converter.convert(photo, &StereoOptions::default())?;
//! assert_eq!(out.left.dimensions(), (512, 256)); // each eye as wide as the photo, 2:1
//! println!("scale: {}; {} triangles", out.scene.scale, out.scene.mesh.triangle_count());
//! # Ok(())
//! # }
//! ```

use crate::Error;
use crate::camera::{
    DEFAULT_IPD_M, DEFAULT_MERGE_FROM_DEG, DEFAULT_MERGE_TO_DEG, OdsCamera, PanoCamera, Pinhole, Pose,
};
use crate::depth::{
    DeviceChoice, InferOptions, InferenceNet, OutputCamera, SpherePlanes, WeightsInfo, WeightsSource, estimate_depth,
    fill_with,
};
use crate::mesh::{
    ColorMode, CutOptions, DEFAULT_MAX_TRIANGLES, LayerOptions, Mesh, MeshOptions, Scale, ScaleOptions, Simplify,
    build_mesh, build_mesh_textured, estimate_scale, grid_size, scale_from_ground,
};
use crate::pano::{DepthMap, Interp, Panorama, resample_depth, resample_rgb};
use crate::render::background::{Backdrop, Fill};
use crate::render::stereo::{OdsMethod, render_eyes};
use crate::render::view::{render_panorama, render_pinhole};
use crate::render::{AnaglyphMode, Frame, RenderLimits, Renderer, Scene, anaglyph};
use glam::DVec3;
use image::RgbImage;

/// What a conversion does; the defaults are `cylstereo stereo`'s.
#[derive(Debug, Clone, PartialEq)]
pub struct StereoOptions {
    /// Interpupillary distance (m).
    pub ipd: f64,
    /// Elevations (degrees) over which the IPD fades to 0 towards the poles.
    pub merge_deg: (f64, f64),
    /// Size of each eye; `None`: as wide as the photo (at most 8192, every adapter's texture
    /// limit), half as high.
    pub size: Option<(u32, u32)>,
    /// How the eyes are rendered.
    pub method: OdsMethod,
    /// What pixels no triangle covers show.
    pub fill: Fill,
    /// The anaglyph's colour matrices.
    pub anaglyph: AnaglyphMode,
    /// Depth units → metres.
    pub scale: ScaleOptions,
    /// Which triangles are cut at depth edges.
    pub cut: CutOptions,
    /// Most triangles of the photo's mesh (see the module docs).
    pub max_triangles: u64,
    /// A photo over `max_triangles`, meshed on the coarser grid and textured, gets large
    /// triangles where its surface is flat ([`crate::mesh::Simplify`]); `None`: two per grid
    /// cell.
    pub simplify: Option<Simplify>,
    /// Network cylinder size; `None`: the weights' training size.
    pub net_size: Option<(u32, u32)>,
    /// Average the network's disparity with that of the mirror image.
    pub mirror: bool,
    /// Keep the network's depth alone (NaN beyond its band) instead of filling the rows beyond
    /// it with the fitted floor and ceiling.
    pub band_only: bool,
    /// Build the far layer behind depth edges ([`crate::mesh::layer`]) wide enough for the ODS
    /// eyes at `ipd` and `merge_deg` and for view centres `layer_moves_m` off the capture point;
    /// `false`: the mesh alone, holes beside near objects show the photo at infinity.
    pub layers: bool,
    /// Largest move of a view centre from the capture point (metres, any direction) the far
    /// layer covers, at most [`MAX_LAYER_MOVES_M`]; 0 covers the ODS eyes alone.
    pub layer_moves_m: f64,
}

/// The most head motion the far layer is built for (metres): `render --pose` farther away gets
/// this band (the rest of a hole shows the backdrop). Bands are also capped at 22.5° of
/// longitude ([`crate::mesh::layer`]), which this move reaches at 1.3 m.
pub const MAX_LAYER_MOVES_M: f64 = 0.5;

impl Default for StereoOptions {
    fn default() -> Self {
        Self {
            ipd: DEFAULT_IPD_M,
            merge_deg: (DEFAULT_MERGE_FROM_DEG, DEFAULT_MERGE_TO_DEG),
            size: None,
            method: OdsMethod::Fast,
            fill: Fill::Backdrop,
            anaglyph: AnaglyphMode::Dubois,
            scale: ScaleOptions::default(),
            cut: CutOptions::default(),
            max_triangles: DEFAULT_MAX_TRIANGLES,
            simplify: Some(Simplify::default()),
            net_size: None,
            mirror: true,
            band_only: false,
            layers: true,
            layer_moves_m: 0.0,
        }
    }
}

/// Reports the stages of a conversion as they start and end (`"depth"`, `"mesh"`,
/// `"render"`, `"composite"`), e.g. to a progress bar; `()` ignores them.
pub trait Progress {
    /// `stage` starts.
    fn start(&mut self, stage: &'static str);
    /// `stage` is done.
    fn done(&mut self, stage: &'static str);
}

impl Progress for () {
    fn start(&mut self, _: &'static str) {}
    fn done(&mut self, _: &'static str) {}
}

/// Depth of a panorama in its own camera, as the network and the fill give it.
#[derive(Debug, Clone)]
pub struct PanoDepth {
    /// Relative depth (network units), NaN where there is none (the sky; beyond the band with
    /// [`StereoOptions::band_only`]).
    pub depth: DepthMap,
    /// The planes that filled the rows beyond the network's band (`None` with `band_only`).
    pub planes: Option<SpherePlanes>,
    /// The metric scale, taken from the network's band alone (before the fill), so the filled
    /// floor lies exactly [`ScaleOptions::camera_height`] below the eyes.
    pub scale: Option<Scale>,
}

/// A panorama ready to render: its metric mesh, the photo it came from, and its depth.
#[derive(Debug, Clone)]
pub struct PanoScene {
    /// The mesh, camera frame, metres.
    pub mesh: Mesh,
    /// The photo at full size (the backdrop, and the mesh's texture when it is on a grid).
    pub pano: Panorama,
    /// Depth in metres, at the mesh's grid (the photo's size unless it was over the triangle
    /// budget).
    pub depth: DepthMap,
    /// Metres per depth unit and how it was chosen.
    pub scale: Scale,
    /// The planes that filled the network's depth beyond its band (`None`: depth given, or
    /// `band_only`).
    pub planes: Option<SpherePlanes>,
}

/// Everything a conversion makes.
#[derive(Debug, Clone)]
pub struct StereoOutput {
    /// Left eye (at `−IPD/2` on the viewing circle), equirectangular sRGB.
    pub left: RgbImage,
    /// Right eye.
    pub right: RgbImage,
    /// Red–cyan anaglyph of the pair.
    pub anaglyph: RgbImage,
    /// The scene the eyes were rendered from.
    pub scene: PanoScene,
}

/// A camera to render a scene through ([`Converter::render_view`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum View {
    /// A perspective image.
    Pinhole(Pinhole),
    /// A whole panorama, equirectangular or cylindrical.
    Panorama(PanoCamera),
}

/// The loaded depth network, reused over any number of photos, and the renderer: the process's
/// shared one ([`Renderer::shared`]: a GPU, else lavapipe, set up on the first render) unless
/// [`Converter::with_renderer`] gave one, e.g. on the application's own wgpu device.
#[derive(Debug)]
pub struct Converter {
    net: Option<(InferenceNet, WeightsInfo, String)>,
    renderer: Option<Renderer>,
}

impl Converter {
    /// The bundled model on the CPU.
    pub fn new() -> Result<Self, Error> {
        Self::with_weights(&WeightsSource::resolve(None)?, DeviceChoice::Cpu)
    }

    /// The network `source` on `device`.
    pub fn with_weights(source: &WeightsSource, device: DeviceChoice) -> Result<Self, Error> {
        let burn_device = device.device()?;
        let (model, info) = source.load(&burn_device)?;
        let net = InferenceNet::new(model, device, &burn_device);
        Ok(Self { net: Some((net, info, source.name())), renderer: None })
    }

    /// No network, for photos whose depth is given ([`Converter::scene`] with a depth map) and
    /// for rendering meshes.
    pub fn without_network() -> Self {
        Self { net: None, renderer: None }
    }

    /// This converter rendering with `renderer` (e.g. [`Renderer::new`] on the caller's
    /// device) instead of the shared one.
    pub fn with_renderer(self, renderer: Renderer) -> Self {
        Self { renderer: Some(renderer), ..self }
    }

    /// The renderer the views are drawn with.
    pub fn renderer(&self) -> Result<&Renderer, Error> {
        match &self.renderer {
            Some(r) => Ok(r),
            None => Ok(Renderer::shared()?),
        }
    }

    /// The name of the network's weights (a path, or the bundled model's), if one is loaded.
    pub fn weights_name(&self) -> Option<&str> {
        self.net.as_ref().map(|(_, _, name)| name.as_str())
    }

    /// Depth of `pano` in its own camera (step 1 of the module docs), with the scale taken
    /// from the band.
    pub fn depth(&self, pano: &Panorama, opts: &StereoOptions) -> Result<PanoDepth, Error> {
        let Some((net, info, _)) = &self.net else { return Err(Error::NoNetwork) };
        let infer = InferOptions {
            net_size: opts.net_size,
            output: OutputCamera::Input,
            mirror: opts.mirror,
            ..Default::default()
        };
        let est = estimate_depth(net, info, pano, &infer)?;
        let mut depth = est.depth;
        if opts.band_only {
            return Ok(PanoDepth { depth, planes: None, scale: None });
        }
        let planes = SpherePlanes::fit(&pano.camera, &depth, est.net.h_max);
        let scale = scale_from_ground(planes.ground.as_ref(), &depth, &opts.scale);
        fill_with(&pano.camera, &mut depth, est.net.h_max, &planes)?;
        Ok(PanoDepth { depth, planes: Some(planes), scale })
    }

    /// Steps 1 and 2: the metric mesh of `pano` from `depth` (in `pano`'s camera and size, any
    /// units; NaN = none) or else from the network's depth ([`Converter::depth`] of the mesh's
    /// grid, see [`Converter::mesh`]), reporting the stages `depth` and `mesh`.
    pub fn scene(
        &self,
        pano: Panorama,
        depth: Option<DepthMap>,
        opts: &StereoOptions,
        progress: &mut dyn Progress,
    ) -> Result<PanoScene, Error> {
        let grid = Grid::new(pano, opts)?;
        let depth = match depth {
            Some(depth) => PanoDepth { depth, planes: None, scale: None },
            None => {
                progress.start("depth");
                let d = self.depth(grid.geometry(), opts)?;
                progress.done("depth");
                d
            }
        };
        progress.start("mesh");
        let scene = grid.mesh(depth, opts)?;
        progress.done("mesh");
        Ok(scene)
    }

    /// Step 2: the metric mesh of `pano` from `depth`, its depth in `pano`'s camera at `pano`'s
    /// size, or at the mesh's grid (a photo over [`StereoOptions::max_triangles`] is meshed on
    /// the coarser grid of [`grid_size`] and coloured from the full photo as a texture; depth at
    /// the photo's size is then resampled to the grid, nearest). The scale is `depth.scale`
    /// when the depth was filled beyond the band (`depth.planes`), else
    /// [`estimate_scale`]'s.
    pub fn mesh(&self, pano: Panorama, depth: PanoDepth, opts: &StereoOptions) -> Result<PanoScene, Error> {
        Grid::new(pano, opts)?.mesh(depth, opts)
    }

    /// Both eyes of `scene` (step 3) and their anaglyph, `[left, right, anaglyph]`: what no
    /// triangle covers shows the photo ([`stereo_pair`]).
    pub fn stereo(
        &self,
        scene: &PanoScene,
        opts: &StereoOptions,
        progress: &mut dyn Progress,
    ) -> Result<[RgbImage; 3], Error> {
        eyes_and_anaglyph(self.renderer()?, &scene.mesh, Some(&scene.pano), opts, progress)
    }

    /// Both eyes of `scene`, `[left, right]`: [`Converter::stereo`] without the anaglyph (what
    /// a stereo video encodes).
    pub fn eyes(
        &self,
        scene: &PanoScene,
        opts: &StereoOptions,
        progress: &mut dyn Progress,
    ) -> Result<[RgbImage; 2], Error> {
        Ok(eyes(self.renderer()?, &scene.mesh, Some(&scene.pano), opts, false, progress)?.0)
    }

    /// `mesh` (camera frame, metres) seen through `view` at `pose` (camera-to-world: the camera
    /// sits at `pose.translation` and looks along `pose.rotation·Z`; see
    /// [`crate::render::view`]), as sRGB. Pixels no triangle covers show `backdrop` at infinity
    /// with [`Fill::Backdrop`], else black.
    pub fn render_view(
        &self,
        mesh: &Mesh,
        backdrop: Option<&Panorama>,
        view: &View,
        pose: &Pose,
        fill: Fill,
    ) -> Result<RgbImage, Error> {
        let scene = Scene::with_renderer(self.renderer()?, mesh, &RenderLimits::default())?;
        let pose = *pose;
        let (frame, direction): (Frame, Box<dyn Fn(u32, u32) -> DVec3 + Sync>) = match *view {
            View::Pinhole(cam) => (
                render_pinhole(&scene, &cam, &pose)?,
                Box::new(move |x, y| pose.transform_vector(cam.ray(f64::from(x), f64::from(y))).normalize()),
            ),
            View::Panorama(cam) => (
                render_panorama(&scene, &cam, &pose)?,
                Box::new(move |x, y| pose.transform_vector(cam.direction(f64::from(x), f64::from(y)))),
            ),
        };
        Ok(match backdrop {
            Some(p) => Backdrop::new(p, fill).composite(&frame, direction),
            None => frame.to_rgb(),
        })
    }

    /// [`Converter::scene`] from the network, then [`Converter::stereo`].
    pub fn convert(&self, pano: Panorama, opts: &StereoOptions) -> Result<StereoOutput, Error> {
        self.convert_with(pano, None, opts, &mut ())
    }

    /// [`Converter::convert`] with a depth map (or the network when `None`) and progress.
    pub fn convert_with(
        &self,
        pano: Panorama,
        depth: Option<DepthMap>,
        opts: &StereoOptions,
        progress: &mut dyn Progress,
    ) -> Result<StereoOutput, Error> {
        let scene = self.scene(pano, depth, opts, progress)?;
        let [left, right, anaglyph] = self.stereo(&scene, opts, progress)?;
        Ok(StereoOutput { left, right, anaglyph, scene })
    }
}

/// The size of each eye: `size`, else as wide as `backdrop` (2048 without one), at most 8192
/// (WebGPU's guaranteed `max_texture_dimension_2d`, so it fits every adapter), half as high.
pub fn eye_size(size: Option<(u32, u32)>, backdrop: Option<&Panorama>) -> (u32, u32) {
    size.unwrap_or_else(|| {
        let w = backdrop.map_or(2048, |p| p.size().0).min(8192);
        (w, (w / 2).max(1))
    })
}

/// Both ODS eyes of `mesh` (camera frame, metres) at [`eye_size`], and their anaglyph:
/// `[left, right, anaglyph]`. Pixels no triangle covers show `backdrop` at infinity (with
/// [`Fill::Backdrop`]) or black (with [`Fill::Black`], or without a backdrop).
/// Drawn by the shared renderer ([`Converter::stereo`] draws with the converter's).
pub fn stereo_pair(
    mesh: &Mesh,
    backdrop: Option<&Panorama>,
    opts: &StereoOptions,
    progress: &mut dyn Progress,
) -> Result<[RgbImage; 3], Error> {
    eyes_and_anaglyph(Renderer::shared()?, mesh, backdrop, opts, progress)
}

/// [`eyes`] with the anaglyph: `[left, right, anaglyph]`.
fn eyes_and_anaglyph(
    renderer: &Renderer,
    mesh: &Mesh,
    backdrop: Option<&Panorama>,
    opts: &StereoOptions,
    progress: &mut dyn Progress,
) -> Result<[RgbImage; 3], Error> {
    let ([left, right], ana) = eyes(renderer, mesh, backdrop, opts, true, progress)?;
    Ok([left, right, ana.expect("asked for")])
}

/// [`stereo_pair`] drawn by `renderer`, with the anaglyph only when `with_anaglyph`.
fn eyes(
    renderer: &Renderer,
    mesh: &Mesh,
    backdrop: Option<&Panorama>,
    opts: &StereoOptions,
    with_anaglyph: bool,
    progress: &mut dyn Progress,
) -> Result<([RgbImage; 2], Option<RgbImage>), Error> {
    let (w, h) = eye_size(opts.size, backdrop);
    let ods = OdsCamera::new(w, h, opts.ipd, opts.merge_deg.0, opts.merge_deg.1)?;
    progress.start("render");
    let gpu_scene = Scene::with_renderer(renderer, mesh, &RenderLimits::default())?;
    let [left, right] = render_eyes(&gpu_scene, &ods, opts.method)?;
    progress.done("render");
    progress.start("composite");
    let eq = ods.equirect();
    let finish = |f: &Frame| match backdrop {
        Some(p) => Backdrop::new(p, opts.fill).composite(f, |x, y| eq.direction(f64::from(x), f64::from(y))),
        None => f.to_rgb(),
    };
    let (left, right) = (finish(&left), finish(&right));
    let ana = with_anaglyph.then(|| anaglyph(&left, &right, opts.anaglyph)).transpose()?;
    progress.done("composite");
    Ok(([left, right], ana))
}

/// A photo and the grid its mesh is built on: the photo itself, or (over the triangle budget)
/// the photo downsampled to [`grid_size`] for the geometry, the full photo kept for the colour.
pub(crate) struct Grid {
    /// The photo at full size.
    pano: Panorama,
    /// The downsampled photo and the full photo's 8-bit texture, when the grid is coarser.
    coarse: Option<(Panorama, RgbImage)>,
}

impl Grid {
    pub(crate) fn new(pano: Panorama, opts: &StereoOptions) -> Result<Self, Error> {
        let (w, h) = pano.size();
        let grid = grid_size(w, h, opts.max_triangles);
        let coarse =
            if grid == (w, h) { None } else { Some((grid_panorama(&pano, grid)?, srgb8_texture(&pano.image))) };
        Ok(Self { pano, coarse })
    }

    /// What the depth network and the mesh's geometry see.
    pub(crate) fn geometry(&self) -> &Panorama {
        self.coarse.as_ref().map_or(&self.pano, |(g, _)| g)
    }

    /// The metric mesh from `depth` ([`Converter::mesh`]).
    pub(crate) fn mesh(self, depth: PanoDepth, opts: &StereoOptions) -> Result<PanoScene, Error> {
        let PanoDepth { mut depth, planes, scale } = depth;
        let geometry = self.geometry();
        if (depth.width, depth.height) != geometry.size() && (depth.width, depth.height) == self.pano.size() {
            // Nearest: averaging across a depth edge would invent depths of neither side.
            depth = resample_depth(&depth, &self.pano.camera, &geometry.camera, Interp::Nearest);
        }
        let scale = match &planes {
            Some(_) => scale,
            None => estimate_scale(&geometry.camera, &depth, &opts.scale),
        }
        .ok_or(Error::NoDepth)?;
        let units = |metres: f64| metres / scale.metres_per_unit;
        let layers = opts.layers.then(|| LayerOptions {
            eye_radius: units(0.5 * opts.ipd),
            merge_deg: opts.merge_deg,
            moves: units(opts.layer_moves_m.clamp(0.0, MAX_LAYER_MOVES_M)),
        });
        let mesh_opts =
            MeshOptions { cut: opts.cut, allow_missing: true, color: ColorMode::Vertex, layers, ..Default::default() };
        let (mut mesh, pano) = match self.coarse {
            None => (build_mesh(&self.pano, &depth, &mesh_opts)?, self.pano),
            Some((geometry, texture)) => {
                let mesh_opts = MeshOptions { simplify: opts.simplify, ..mesh_opts };
                (build_mesh_textured(&geometry, &depth, &mesh_opts, texture)?, self.pano)
            }
        };
        mesh.scale(scale.metres_per_unit as f32);
        depth.data.iter_mut().for_each(|d| *d *= scale.metres_per_unit as f32);
        Ok(PanoScene { mesh, pano, depth, scale, planes })
    }
}

/// `pano` downsampled (area-averaged, see [`resample_rgb`]) to the `gw×gh` grid of its own
/// projection: what the depth network and the mesh's geometry see of a large photo.
pub fn grid_panorama(pano: &Panorama, (gw, gh): (u32, u32)) -> Result<Panorama, Error> {
    let camera = PanoCamera::new(pano.camera.kind(), gw, gh)?;
    let image = resample_rgb(&pano.image, &pano.camera, &camera, Interp::Bilinear);
    Ok(Panorama { camera, image, linear: None, source: pano.source.clone() })
}

/// The 8-bit texture of an sRGB float image (clamped, rounded, as `image`'s conversion), made
/// without the float copy that conversion takes (1.6 GB for a 16384×8192 photo).
pub fn srgb8_texture(img: &image::Rgb32FImage) -> RgbImage {
    use rayon::prelude::*;
    let raw = img.as_raw().par_iter().map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8).collect();
    RgbImage::from_raw(img.width(), img.height(), raw).expect("3 channels per pixel")
}
