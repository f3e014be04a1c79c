//! Ray-traced panoramas (cylindrical or equirectangular) with exact ground truth.
//!
//! Pixel `(x, y)` looks along [`PanoCamera::direction`] (camera frame), turned into the world by
//! the camera-to-world [`Pose`]. The ray is traced through the [`Snapshot`]; the hit point,
//! mapped back into the camera frame, gives the ground-truth depth `d` by [`point_to_cyl`] (the
//! axis distance the network predicts, for both projections). One sample per pixel at the pixel
//! centre; textures are band-limited to the pixel footprint instead of supersampled (see
//! [`super::pattern`]).
//!
//! Radiance = albedo × irradiance ([`super::shade`]: sun, sky and lamps with shadows and
//! ambient occlusion, or flat Lambertian shading). [`Frame::linear`] keeps it for the camera
//! effects ([`super::effects`]); [`Frame::rgb`] is its plain sRGB encoding by
//! [`linear_to_srgb`] plus optional sensor noise that depends only on `(seed, frame, pixel)`.

use super::material::Rgb;
use super::primitive::{Ray, Surface};
use super::road::ground_albedo;
use super::scene::{Snapshot, Target};
use super::shade::{ShadeOptions, irradiance};
use super::world::Ground;
use crate::camera::{PanoCamera, Pose, point_to_cyl};
use crate::pano::{DepthMap, linear_to_srgb};
use crate::rng::hash_unit;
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
    /// Shadows and ambient occlusion.
    pub shade: ShadeOptions,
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
    /// Row-major interleaved linear radiance (before encoding and noise; may exceed 1).
    pub linear: Vec<f32>,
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
    linear: [f32; 3],
    depth: f32,
    moving: bool,
}

/// Renders the panorama seen by `camera` at `pose` (camera-to-world) in `snap`.
pub fn render(snap: &Snapshot<'_>, camera: &PanoCamera, pose: &Pose, opts: &RenderOptions) -> Frame {
    let (w, h) = camera.size();
    // Angle subtended by the prefilter: one pixel's larger side, times the filter width.
    let side = match camera {
        PanoCamera::Cylinder(c) => 2.0 * c.h_max / f64::from(h),
        PanoCamera::Equirect(_) => std::f64::consts::PI / f64::from(h),
    };
    let pixel_angle = FILTER_PIXELS * (std::f64::consts::TAU / f64::from(w)).max(side);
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
    let mut linear = Vec::with_capacity(pixels.len() * 3);
    let mut depth = Vec::with_capacity(pixels.len());
    let mut moving = Vec::with_capacity(pixels.len());
    for p in pixels {
        rgb.extend_from_slice(&p.rgb);
        linear.extend_from_slice(&p.linear);
        depth.push(p.depth);
        moving.push(p.moving);
    }
    Frame { width: w, height: h, rgb, linear, depth: DepthMap { width: w, height: h, data: depth }, moving }
}

/// Albedo of the ground at `p` (unit normal `normal`), footprint `fw` metres.
fn ground_albedo_at(snap: &Snapshot<'_>, p: DVec3, normal: DVec3, fw: f64) -> Rgb {
    let world = &snap.scene.world;
    let material = match &world.ground {
        Ground::Streets { grid, road } => return ground_albedo(grid, road, &world.extent, p.x, p.z, fw),
        Ground::Plane { material } => *material,
        Ground::Terrain(t) => t.material,
    };
    let s = Surface { normal, u: p.x, v: p.z, width: 0.0, top: true, mesh: None };
    world.materials[usize::from(material)].albedo(&s, p, fw, &world.textures)
}

#[allow(clippy::too_many_arguments)]
fn shade_pixel(
    snap: &Snapshot<'_>,
    camera: &PanoCamera,
    pose: &Pose,
    world_to_cam: &Pose,
    pixel_angle: f64,
    opts: &RenderOptions,
    x: u32,
    y: u32,
) -> Pixel {
    let world = &snap.scene.world;
    let dir = pose.transform_vector(camera.direction(f64::from(x), f64::from(y)));
    let ray = Ray::new(pose.translation, dir);
    let unit = dir.normalize();
    let near_fw = MIN_FILTER_DISTANCE * pixel_angle;
    let (linear, depth, moving) = match snap.trace(&ray) {
        None => (world.light.sky(unit, pixel_angle), f32::NAN, false),
        Some(hit) => {
            let p = ray.at(hit.t);
            let dist = hit.t * dir.length();
            let (albedo, normal, moving) = match hit.target {
                Target::Ground => {
                    let n = world.ground.normal(p.x, p.z);
                    let fw = (dist * pixel_angle / n.dot(unit).abs().max(MIN_COS)).max(near_fw);
                    (ground_albedo_at(snap, p, n, fw), n, false)
                }
                Target::Primitive { prim, face, id } => {
                    let s = prim.shape.surface(p, face, &world.meshes, unit);
                    let fw = (dist * pixel_angle / s.normal.dot(unit).abs().max(MIN_COS)).max(near_fw);
                    (
                        world.materials[usize::from(prim.material)].albedo(&s, p, fw, &world.textures),
                        s.normal,
                        id.moving,
                    )
                }
            };
            let e = if opts.shade == ShadeOptions::FLAT {
                world.light.irradiance(normal)
            } else {
                irradiance(snap, &world.light, p, normal, &opts.shade)
            };
            let d = point_to_cyl(world_to_cam.transform_point(p)).map_or(f32::NAN, |(_, _, d)| d as f32);
            ([albedo[0] * e[0], albedo[1] * e[1], albedo[2] * e[2]], d, moving)
        }
    };
    let linear = linear.map(|v| v as f32);
    let mut rgb = linear.map(linear_to_srgb);
    if opts.noise > 0.0 {
        for (c, v) in rgb.iter_mut().enumerate() {
            let key = [opts.seed, opts.frame, u64::from(y), u64::from(x), c as u64];
            // Sum of two uniforms (triangular, variance 1/6) scaled to the requested deviation.
            let n = hash_unit(&key) + hash_unit(&[key[0] ^ 0x5bd1_e995, key[1], key[2], key[3], key[4]]) - 1.0;
            *v = (*v + (n * opts.noise * 6f64.sqrt()) as f32).clamp(0.0, 1.0);
        }
    }
    Pixel { rgb, linear, depth, moving }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::ProjectionKind;
    use crate::rng::Rng;
    use crate::synth::light::Lighting;
    use crate::synth::material::Material;
    use crate::synth::primitive::{Primitive, Shape, YawBox};
    use crate::synth::scene::Scene;
    use crate::synth::texture::TextureLibrary;
    use crate::synth::trimesh::{MeshMaterial, TriMesh, Triangle};
    use crate::synth::world::{World, WorldKind};
    use glam::DVec2;
    use std::sync::Arc;

    /// A world of `statics` on a grey floor plane, lit by a fixed sun.
    fn world(statics: Vec<Primitive>, meshes: Vec<Arc<TriMesh>>) -> World {
        let mut light = Lighting::random(&mut Rng::new(4));
        light.sun = DVec3::new(0.5, -1.0, 0.3).normalize();
        World {
            kind: WorldKind::Indoor,
            extent: [-10.0, -10.0, 10.0, 10.0],
            statics,
            movers: Vec::new(),
            materials: vec![
                Material::Plain { color: [0.5; 3], noise: 0.0, salt: 0 },
                Material::Model { tint: [1.0; 3] },
            ],
            meshes,
            textures: Arc::new(TextureLibrary::default()),
            ground: Ground::Plane { material: 0 },
            light,
            walks: Vec::new(),
            max_height: 4.0,
            cell: 1.0,
            seed: 0,
        }
    }

    /// A closed box room `[x0, x1] × [0, height] × [z0, z1]` of 0.2 m slabs (floor = the plane).
    fn box_room(x0: f64, x1: f64, z0: f64, z1: f64, height: f64) -> Vec<Primitive> {
        let t = 0.2;
        let slab =
            |a: DVec3, b: DVec3| Primitive { shape: Shape::Box(YawBox::from_corners(a, b)), material: 0, object: 1 };
        vec![
            slab(DVec3::new(x0 - t, -height - t, z0 - t), DVec3::new(x0, 0.0, z1 + t)),
            slab(DVec3::new(x1, -height - t, z0 - t), DVec3::new(x1 + t, 0.0, z1 + t)),
            slab(DVec3::new(x0, -height - t, z0 - t), DVec3::new(x1, 0.0, z0)),
            slab(DVec3::new(x0, -height - t, z1), DVec3::new(x1, 0.0, z1 + t)),
            slab(DVec3::new(x0, -height - t, z0), DVec3::new(x1, -height, z1)),
        ]
    }

    fn opts() -> RenderOptions {
        RenderOptions { noise: 0.0, seed: 0, frame: 0, shade: ShadeOptions::default() }
    }

    fn cameras() -> [PanoCamera; 2] {
        [
            PanoCamera::new(ProjectionKind::Equirect, 128, 64).unwrap(),
            PanoCamera::new(ProjectionKind::Cylinder { h_max: 2.0 }, 128, 64).unwrap(),
        ]
    }

    /// Axis distance of the first hit of a ray from `o` along unit `dir` inside the room
    /// (floor `Y = 0`, ceiling `Y = −height`).
    fn box_truth(o: DVec3, dir: DVec3, x: (f64, f64), z: (f64, f64), height: f64) -> f64 {
        let mut t = f64::INFINITY;
        for (oa, da, lo, hi) in [(o.x, dir.x, x.0, x.1), (o.z, dir.z, z.0, z.1), (o.y, dir.y, -height, 0.0)] {
            if da > 0.0 {
                t = t.min((hi - oa) / da);
            } else if da < 0.0 {
                t = t.min((lo - oa) / da);
            }
        }
        (dir * t).truncate_y().length()
    }

    trait Horizontal {
        fn truncate_y(self) -> DVec2;
    }
    impl Horizontal for DVec3 {
        fn truncate_y(self) -> DVec2 {
            DVec2::new(self.x, self.z)
        }
    }

    #[test]
    fn depth_is_exact_in_a_box_room_for_both_projections() {
        let (x, z, height) = ((-2.0, 3.5), (-1.5, 4.0), 2.7);
        let scene = Scene::new(world(box_room(x.0, x.1, z.0, z.1, height), Vec::new()));
        let o = DVec3::new(0.7, -1.55, 0.4);
        let pose = Pose::from_yaw_pitch_roll(0.3, 0.0, 0.0, o);
        for cam in cameras() {
            let f = render(&scene.at(0.0), &cam, &pose, &opts());
            let (w, h) = cam.size();
            let mut worst: f64 = 0.0;
            for yy in 0..h {
                for xx in 0..w {
                    let dir = pose.transform_vector(cam.direction(f64::from(xx), f64::from(yy)));
                    let truth = box_truth(o, dir, x, z, height);
                    let d = f64::from(f.depth.data[(yy * w + xx) as usize]);
                    worst = worst.max((d - truth).abs() / truth);
                }
            }
            // f32 storage: 6e-8 relative; the rest is rounding of the ray casts.
            assert!(worst < 1e-6, "{:?}: worst relative error {worst}", cam.kind());
        }
    }

    #[test]
    fn depth_is_exact_on_a_floor_plane_and_the_sky_is_nan_for_both_projections() {
        let scene = Scene::new(World { max_height: 0.0, ..world(Vec::new(), Vec::new()) });
        let cam_h = 1.6;
        let pose = Pose::from_yaw_pitch_roll(0.0, 0.0, 0.0, DVec3::new(0.0, -cam_h, 0.0));
        for cam in cameras() {
            let f = render(&scene.at(0.0), &cam, &pose, &opts());
            let (w, h) = cam.size();
            for y in 0..h {
                let dir = cam.direction(0.0, f64::from(y));
                let d = f.depth.data[(y * w) as usize];
                if dir.y > 0.0 {
                    // Axis distance of the floor point: cam_h / tan φ.
                    let truth = cam_h * dir.truncate_y().length() / dir.y;
                    assert!((f64::from(d) - truth).abs() / truth < 1e-6, "{:?} row {y}: {d} vs {truth}", cam.kind());
                } else {
                    assert!(d.is_nan(), "{:?} row {y} is sky", cam.kind());
                }
            }
        }
    }

    #[test]
    fn depth_is_exact_in_a_cylindrical_room_of_triangles() {
        // A 2048-sided prism of radius 3 m, 3 m high: its flat faces are within
        // R(1 − cos(π/2048)) = 3.5 µm of the circle.
        let (n, r, height) = (2048, 3.0, 3.0);
        let mut tris = Vec::new();
        for k in 0..n {
            let (a0, a1) =
                (k as f64 / n as f64 * std::f64::consts::TAU, (k + 1) as f64 / n as f64 * std::f64::consts::TAU);
            let p = |a: f64, y: f64| DVec3::new(r * a.sin(), y, r * a.cos());
            let uv = [DVec2::ZERO; 3];
            tris.push(Triangle { p: [p(a0, 0.0), p(a1, 0.0), p(a1, -height)], uv, material: 0 });
            tris.push(Triangle { p: [p(a0, 0.0), p(a1, -height), p(a0, -height)], uv, material: 0 });
        }
        let mesh = Arc::new(TriMesh::new(tris, vec![MeshMaterial { color: [0.6; 3], texture: None }]));
        let inst = crate::synth::primitive::MeshInstance::new(0, &mesh, DVec3::ONE, 0.0, DVec3::ZERO, DVec3::ZERO);
        let prims = vec![Primitive { shape: Shape::Mesh(inst), material: 1, object: 1 }];
        let scene = Scene::new(world(prims, vec![mesh]));
        let pose = Pose::from_yaw_pitch_roll(0.0, 0.0, 0.0, DVec3::new(0.0, -1.5, 0.0));
        let cams = [
            PanoCamera::new(ProjectionKind::Cylinder { h_max: 0.45 }, 256, 64).unwrap(),
            PanoCamera::new(ProjectionKind::Equirect, 256, 128).unwrap(),
        ];
        for cam in cams {
            let f = render(&scene.at(0.0), &cam, &pose, &opts());
            let (w, h) = cam.size();
            let mut wall = 0;
            for y in 0..h {
                // Rays reaching the wall below its top (1.5 m up) and above the floor (1.5 m down).
                let dir = cam.direction(0.0, f64::from(y));
                let rise = dir.y / dir.truncate_y().length();
                let d = f.depth.data[(y * w) as usize..((y + 1) * w) as usize].to_vec();
                if rise.abs() * r < 1.5 - 1e-6 {
                    // Every column looks exactly along an edge shared by two triangles: no
                    // pinholes.
                    assert!(d.iter().all(|&v| (f64::from(v) - r).abs() < 1e-5), "{:?} row {y}: {d:?}", cam.kind());
                    wall += 1;
                } else if rise > 0.0 && rise * r > 1.5 + 1e-6 {
                    // The floor inside the room.
                    let truth = 1.5 / rise;
                    assert!(d.iter().all(|&v| (f64::from(v) - truth).abs() / truth < 1e-6), "{:?} row {y}", cam.kind());
                }
            }
            assert!(wall > 10, "{:?}: {wall} wall rows", cam.kind());
            // The wall is lit: nothing reads as black (the mesh surface's normal faces the camera).
            let band = (h / 2 - 2) as usize * w as usize * 3..(h / 2 + 2) as usize * w as usize * 3;
            assert!(f.linear[band].iter().all(|&v| v > 0.01), "{:?}", cam.kind());
        }
    }

    #[test]
    fn static_radiance_does_not_depend_on_the_camera() {
        let mut prims = box_room(-3.0, 3.0, -3.0, 3.0, 2.6);
        prims.push(Primitive {
            shape: Shape::Box(YawBox::from_corners(DVec3::new(0.5, -0.8, 0.5), DVec3::new(1.4, 0.0, 1.2))),
            material: 0,
            object: 2,
        });
        let scene = Scene::new(world(prims, Vec::new()));
        let cam = PanoCamera::new(ProjectionKind::Equirect, 64, 32).unwrap();
        let o = DVec3::new(-0.5, -1.5, -0.8);
        // A quarter turn moves every column by exactly W/4: the same rays, the same points.
        let a = render(&scene.at(0.0), &cam, &Pose::from_yaw_pitch_roll(0.0, 0.0, 0.0, o), &opts());
        let b =
            render(&scene.at(3.0), &cam, &Pose::from_yaw_pitch_roll(std::f64::consts::FRAC_PI_2, 0.0, 0.0, o), &opts());
        for y in 0..32 {
            for x in 0..64 {
                let xb = (x + 64 - 16) % 64;
                for c in 0..3 {
                    let (va, vb) = (a.linear[(y * 64 + x) * 3 + c], b.linear[(y * 64 + xb) * 3 + c]);
                    assert!((va - vb).abs() <= 1e-5 * va.abs().max(1e-3), "({x}, {y}): {va} vs {vb}");
                }
            }
        }
    }
}
