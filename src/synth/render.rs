//! Ray-traced cylindrical panoramas with exact ground truth.
//!
//! Pixel `(x, y)` looks along [`Cylinder::ray`] (camera frame), turned into the world by the
//! camera-to-world [`Pose`]. The ray is traced through the [`Snapshot`]; the hit point, mapped
//! back into the camera frame, gives the ground-truth depth `d` by [`point_to_cyl`] (the axis
//! distance the network predicts). One sample per pixel at the pixel centre; textures are
//! band-limited to the pixel footprint instead of supersampled (see [`super::pattern`]).
//!
//! Colour = albedo × Lambertian irradiance (see [`super::light`]), sRGB-encoded by
//! [`linear_to_srgb`], plus optional sensor noise that depends only on `(seed, frame, pixel)`.

use super::primitive::Ray;
use crate::rng::hash_unit;
use super::road::ground_albedo;
use super::scene::{Snapshot, Target};
use crate::camera::{Cylinder, Pose, point_to_cyl};
use crate::pano::{DepthMap, linear_to_srgb};
use glam::DVec3;
use rayon::prelude::*;

/// Cosine below which a surface counts as seen at a grazing angle: the footprint stretches by
/// at most 1/0.5 = 2×. The stretch changes quickly with distance on the road near the camera,
/// so a larger one would blur the same road point very differently in consecutive frames and
/// break brightness constancy; 2× keeps the far road from aliasing much.
const MIN_COS: f64 = 0.5;
/// Distance (m) below which the texture prefilter stops shrinking: closer surfaces are filtered
/// as if seen face-on from this far. A footprint proportional to distance would blur a point differently
/// in consecutive frames wherever its distance changes a lot between them (the road right beside
/// the camera), so within this range the filter is fixed in the world and near surfaces look the
/// same from every frame. With 512 columns and [`FILTER_PIXELS`] that is 0.2 m.
const MIN_FILTER_DISTANCE: f64 = 8.0;
/// Width of the texture prefilter in pixels: every texture is box-filtered over this many
/// pixel footprints. A one-pixel box keeps detail up to one cycle per pixel, which aliases and
/// which bilinear warping between frames reproduces poorly; two pixels remove most of it, at the
/// cost of slightly softer textures, and raise the warp PSNR of facades by about 3 dB.
pub const FILTER_PIXELS: f64 = 2.0;

/// How to render.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderOptions {
    /// Standard deviation of additive sensor noise on sRGB values in `[0, 1]` (0 = none).
    pub noise: f64,
    /// Seed of the noise.
    pub seed: u64,
    /// Frame number (the noise differs per frame).
    pub frame: u64,
}

/// One rendered panorama with its ground truth.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major interleaved sRGB in `[0, 1]`.
    pub rgb: Vec<f32>,
    /// Axis distance `d` (m); NaN for the sky.
    pub depth: DepthMap,
    /// True where a moving car or person was hit (these pixels break the static-scene model).
    pub moving: Vec<bool>,
}

impl Frame {
    /// The colour as an 8-bit image.
    pub fn to_rgb8(&self) -> image::RgbImage {
        let raw = self.rgb.iter().map(|&v| (v.clamp(0.0, 1.0) * 255.0).round() as u8).collect();
        image::RgbImage::from_raw(self.width, self.height, raw).expect("buffer matches the size")
    }
}

struct Pixel {
    rgb: [f32; 3],
    depth: f32,
    moving: bool,
}

/// Renders the panorama seen by `camera` at `pose` (camera-to-world) in `snap`.
pub fn render(snap: &Snapshot<'_>, camera: &Cylinder, pose: &Pose, opts: &RenderOptions) -> Frame {
    let (w, h) = (camera.width, camera.height);
    // Angle subtended by the prefilter: one pixel's larger side, times the filter width.
    let pixel_angle =
        FILTER_PIXELS * (std::f64::consts::TAU / f64::from(w)).max(2.0 * camera.h_max / f64::from(h));
    let world_to_cam = pose.inverse();
    let mut pixels: Vec<Pixel> = Vec::with_capacity(w as usize * h as usize);
    (0..w as usize * h as usize)
        .into_par_iter()
        .map(|i| {
            let (x, y) = ((i % w as usize) as u32, (i / w as usize) as u32);
            shade_pixel(snap, camera, pose, &world_to_cam, pixel_angle, opts, x, y)
        })
        .collect_into_vec(&mut pixels);
    let mut rgb = Vec::with_capacity(pixels.len() * 3);
    let mut depth = Vec::with_capacity(pixels.len());
    let mut moving = Vec::with_capacity(pixels.len());
    for p in pixels {
        rgb.extend_from_slice(&p.rgb);
        depth.push(p.depth);
        moving.push(p.moving);
    }
    Frame { width: w, height: h, rgb, depth: DepthMap { width: w, height: h, data: depth }, moving }
}

#[allow(clippy::too_many_arguments)]
fn shade_pixel(
    snap: &Snapshot<'_>,
    camera: &Cylinder,
    pose: &Pose,
    world_to_cam: &Pose,
    pixel_angle: f64,
    opts: &RenderOptions,
    x: u32,
    y: u32,
) -> Pixel {
    let town = &snap.scene.town;
    let dir = pose.transform_vector(camera.ray(f64::from(x), f64::from(y)));
    let ray = Ray::new(pose.translation, dir);
    let unit = dir.normalize();
    let near_fw = MIN_FILTER_DISTANCE * pixel_angle;
    let (linear, depth, moving) = match snap.trace(&ray) {
        None => (town.light.sky(unit, pixel_angle), f32::NAN, false),
        Some(hit) => {
            let p = ray.at(hit.t);
            let dist = hit.t * dir.length();
            let (albedo, normal, moving) = match hit.target {
                Target::Ground => {
                    let fw = (dist * pixel_angle / unit.y.abs().max(MIN_COS)).max(near_fw);
                    (ground_albedo(&town.streets, &town.road, &town.extent, p.x, p.z, fw), DVec3::NEG_Y, false)
                }
                Target::Primitive { prim, face, moving } => {
                    let s = prim.shape.surface(p, face);
                    let fw = (dist * pixel_angle / s.normal.dot(unit).abs().max(MIN_COS)).max(near_fw);
                    (town.materials[usize::from(prim.material)].albedo(&s, p, fw), s.normal, moving)
                }
            };
            let e = town.light.irradiance(normal);
            let d = point_to_cyl(world_to_cam.transform_point(p)).map_or(f32::NAN, |(_, _, d)| d as f32);
            ([albedo[0] * e[0], albedo[1] * e[1], albedo[2] * e[2]], d, moving)
        }
    };
    let mut rgb = linear.map(|v| linear_to_srgb(v as f32));
    if opts.noise > 0.0 {
        for (c, v) in rgb.iter_mut().enumerate() {
            let key = [opts.seed, opts.frame, u64::from(y), u64::from(x), c as u64];
            // Sum of two uniforms (triangular, variance 1/6) scaled to the requested deviation.
            let n = hash_unit(&key) + hash_unit(&[key[0] ^ 0x5bd1_e995, key[1], key[2], key[3], key[4]]) - 1.0;
            *v = (*v + (n * opts.noise * 6f64.sqrt()) as f32).clamp(0.0, 1.0);
        }
    }
    Pixel { rgb, depth, moving }
}
