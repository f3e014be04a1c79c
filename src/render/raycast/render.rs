//! Rendering analytic scenes through every camera of the crate, in parallel over rows.
//!
//! Each pixel averages `k×k` stratified rays (offsets `(i + ½)/k − ½` in both directions,
//! [`AnalyticScene::subsamples`]) in linear light, then sRGB-encodes. Depth and visibility are
//! taken from the pixel-centre ray only: averaging depth across an edge would invent surfaces.

use super::AnalyticScene;
use crate::camera::{Eye, OdsCamera, PanoCamera, Pinhole, Pose};
use crate::pano::{DepthMap, linear_to_srgb};
use glam::DVec3;
use image::Rgb32FImage;
use rayon::prelude::*;

impl AnalyticScene {
    /// Antialiased sRGB image of `width×height` pixels whose ray through continuous pixel
    /// coordinate `(x, y)` is `ray(x, y) = (origin, direction)`.
    fn render_rays(&self, width: u32, height: u32, ray: impl Fn(f64, f64) -> (DVec3, DVec3) + Sync) -> Rgb32FImage {
        let k = self.subsamples.max(1);
        let offsets: Vec<f64> = (0..k).map(|i| (f64::from(i) + 0.5) / f64::from(k) - 0.5).collect();
        let weight = 1.0 / (k * k) as f32;
        let mut img = Rgb32FImage::new(width, height);
        img.par_chunks_mut(width as usize * 3).enumerate().for_each(|(y, row)| {
            for (x, px) in row.chunks_exact_mut(3).enumerate() {
                let mut acc = [0.0f32; 3];
                for oy in &offsets {
                    for ox in &offsets {
                        let (o, d) = ray(x as f64 + ox, y as f64 + oy);
                        let c = self.intersect(o, d).map_or(self.background, |h| h.color);
                        for ch in 0..3 {
                            acc[ch] += c[ch] * weight;
                        }
                    }
                }
                for ch in 0..3 {
                    px[ch] = linear_to_srgb(acc[ch]);
                }
            }
        });
        img
    }

    /// Per-pixel map of `f(hit)` for the pixel-centre ray, `None` where it hits nothing.
    fn map_centres<T: Clone + Send + Sync>(
        &self,
        width: u32,
        height: u32,
        ray: impl Fn(f64, f64) -> (DVec3, DVec3) + Sync,
        f: impl Fn(DVec3, super::Hit) -> T + Sync,
        miss: T,
    ) -> Vec<T> {
        (0..width as usize * height as usize)
            .into_par_iter()
            .map(|i| {
                let (x, y) = ((i % width as usize) as f64, (i / width as usize) as f64);
                let (o, d) = ray(x, y);
                self.intersect(o, d).map_or_else(|| miss.clone(), |h| f(o, h))
            })
            .collect()
    }

    /// The panorama seen from the origin through `camera`: sRGB-encoded colour and the exact
    /// axis distance `d = √(X² + Z²)` of the surface at each pixel centre (`NaN` for sky).
    pub fn render_panorama(&self, camera: &PanoCamera) -> (Rgb32FImage, DepthMap) {
        let (w, h) = camera.size();
        let ray = |x, y| (DVec3::ZERO, camera.direction(x, y));
        let image = self.render_rays(w, h, ray);
        let data = self.map_centres(w, h, ray, |_, hit| hit.point.x.hypot(hit.point.z) as f32, f32::NAN);
        (image, DepthMap { width: w, height: h, data })
    }

    /// One eye of an omnidirectional-stereo panorama (rays from [`OdsCamera::ray`]).
    pub fn render_ods(&self, camera: &OdsCamera, eye: Eye) -> Rgb32FImage {
        self.render_rays(camera.width, camera.height, |x, y| camera.ray(x, y, eye))
    }

    /// A perspective view through `camera` placed at `pose` (camera-to-world; camera frame X
    /// right, Y down, Z forward).
    pub fn render_pinhole(&self, camera: &Pinhole, pose: &Pose) -> Rgb32FImage {
        self.render_rays(camera.width, camera.height, |x, y| pinhole_ray(camera, pose, x, y))
    }

    /// Row-major mask over an ODS eye image: true where the pixel-centre ray hits a surface
    /// point that is also visible from the panorama centre (the origin), i.e. that a mesh built
    /// from the panorama can show. False for disoccluded pixels and sky.
    pub fn ods_visibility_mask(&self, camera: &OdsCamera, eye: Eye) -> Vec<bool> {
        self.visibility_mask(camera.width, camera.height, |x, y| camera.ray(x, y, eye))
    }

    /// [`Self::ods_visibility_mask`] for a perspective view.
    pub fn pinhole_visibility_mask(&self, camera: &Pinhole, pose: &Pose) -> Vec<bool> {
        self.visibility_mask(camera.width, camera.height, |x, y| pinhole_ray(camera, pose, x, y))
    }

    fn visibility_mask(&self, width: u32, height: u32, ray: impl Fn(f64, f64) -> (DVec3, DVec3) + Sync) -> Vec<bool> {
        self.map_centres(width, height, ray, |_, hit| self.visible_from(DVec3::ZERO, hit.point), false)
    }

    /// Row-major mask over an ODS eye image: true where the pixel-centre ray hits a surface
    /// point hidden from the panorama centre (disoccluded: what a mesh of the panorama does not
    /// hold). Sky is false.
    pub fn ods_disocclusion_mask(&self, camera: &OdsCamera, eye: Eye) -> Vec<bool> {
        self.disocclusion_mask(camera.width, camera.height, |x, y| camera.ray(x, y, eye))
    }

    /// [`Self::ods_disocclusion_mask`] for a perspective view.
    pub fn pinhole_disocclusion_mask(&self, camera: &Pinhole, pose: &Pose) -> Vec<bool> {
        self.disocclusion_mask(camera.width, camera.height, |x, y| pinhole_ray(camera, pose, x, y))
    }

    fn disocclusion_mask(&self, width: u32, height: u32, ray: impl Fn(f64, f64) -> (DVec3, DVec3) + Sync) -> Vec<bool> {
        self.map_centres(width, height, ray, |_, hit| !self.visible_from(DVec3::ZERO, hit.point), false)
    }
}

/// World-frame ray of pinhole pixel `(x, y)` for a camera at `pose`.
fn pinhole_ray(camera: &Pinhole, pose: &Pose, x: f64, y: f64) -> (DVec3, DVec3) {
    (pose.translation, pose.transform_vector(camera.ray(x, y)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::{Cylinder, Equirect};

    #[test]
    fn cylinder_room_walls_are_at_the_radius() {
        let scene = AnalyticScene::cylinder_room(2.5, 1.5, 1.0).with_subsamples(1);
        let cam = PanoCamera::Cylinder(Cylinder::new(64, 16, 0.35).unwrap());
        let (img, depth) = scene.render_panorama(&cam);
        assert_eq!(img.dimensions(), (64, 16));
        // |h| ≤ 0.35 reaches the wall before the floor (h = 0.6) or ceiling (h = −0.4).
        assert!(depth.data.iter().all(|&d| (d - 2.5).abs() < 1e-5), "{:?}", depth.data);
    }

    #[test]
    fn box_room_depth_matches_closed_form() {
        let (min, max) = (DVec3::new(-2.0, -1.2, -3.0), DVec3::new(3.5, 1.6, 2.5));
        let scene = AnalyticScene::box_room(min, max).with_subsamples(1);
        let e = Equirect::new(48, 24).unwrap();
        let (_, depth) = scene.render_panorama(&PanoCamera::Equirect(e));
        for y in 0..24 {
            for x in 0..48 {
                let d = e.direction(f64::from(x), f64::from(y));
                // Exit distance of the box from inside: the nearest wall along each axis.
                let t = (0..3)
                    .map(|k| if d[k] > 0.0 { max[k] / d[k] } else { min[k] / d[k] })
                    .fold(f64::INFINITY, f64::min);
                let expect = (t * d.x.hypot(d.z)) as f32;
                let got = depth.get(x, y);
                assert!((got - expect).abs() <= 1e-5 * expect, "({x}, {y}): {got} vs {expect}");
            }
        }
    }

    #[test]
    fn zero_ipd_ods_is_the_panorama_and_eyes_differ_otherwise() {
        let scene = AnalyticScene::floor_and_objects().with_subsamples(2);
        let flat = OdsCamera::with_default_merge(64, 32, 0.0).unwrap();
        let (pano, _) = scene.render_panorama(&PanoCamera::Equirect(flat.equirect()));
        assert_eq!(scene.render_ods(&flat, Eye::Left), pano);
        assert_eq!(scene.render_ods(&flat, Eye::Right), pano);
        let ods = OdsCamera::with_default_merge(64, 32, 0.3).unwrap();
        assert_ne!(scene.render_ods(&ods, Eye::Left), scene.render_ods(&ods, Eye::Right));
    }

    #[test]
    fn sky_has_no_depth_and_sky_colour() {
        let scene = AnalyticScene::floor_and_objects().with_subsamples(1);
        let cam = PanoCamera::Equirect(Equirect::new(16, 8).unwrap());
        let (img, depth) = scene.render_panorama(&cam);
        assert!(depth.get(3, 0).is_nan());
        assert!(depth.get(3, 7).is_finite());
        let sky = scene.background.map(linear_to_srgb);
        assert_eq!(img.get_pixel(3, 0).0, sky);
    }

    #[test]
    fn pinhole_matches_panorama_at_the_origin_and_masks_disocclusions() {
        let scene = AnalyticScene::floor_and_objects().with_subsamples(1);
        let pin = Pinhole::from_hfov(33, 33, 60.0).unwrap();
        let img = scene.render_pinhole(&pin, &Pose::IDENTITY);
        // The centre pixel looks along +Z, as the panorama's centre column at the horizon.
        let e = Equirect::new(64, 32).unwrap();
        let pano_centre = scene.render_rays(1, 1, |_, _| (DVec3::ZERO, e.direction(31.5, 15.5)));
        assert_eq!(img.get_pixel(16, 16).0, pano_centre.get_pixel(0, 0).0);
        // From the origin everything hit is visible; from a step sideways, floor behind the
        // first sphere is revealed.
        let mask = scene.pinhole_visibility_mask(&pin, &Pose::IDENTITY);
        let hits = scene.map_centres(33, 33, |x, y| pinhole_ray(&pin, &Pose::IDENTITY, x, y), |_, _| true, false);
        assert_eq!(mask, hits);
        let moved = Pose::new(glam::DQuat::IDENTITY, DVec3::new(0.4, 0.0, 0.0));
        let mask = scene.pinhole_visibility_mask(&pin, &moved);
        let hidden = mask.iter().zip(&hits).filter(|(m, h)| !**m && **h).count();
        assert!(hidden > 0);
    }
}
