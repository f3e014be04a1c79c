//! A smooth analytic scene with exact depth, for tests and benchmarks of the warp and the
//! training loop: the inside of a cylindrical room (wall radius `R` around the world axis,
//! floor below, ceiling above), with band-limited sinusoidal textures so that bilinear
//! resampling is accurate.
//!
//! A camera at camera-to-world pose `T` sees through pixel `(x, y)` the world ray
//! `o + t·R_T·r(x, y)` with `o` its position and `r` the unit-axis-distance ray of
//! [`Cylinder::ray`]; the first hit at `t` has camera-frame axis distance exactly `t`.

use crate::camera::{Cylinder, Pose};
use crate::dataset::{CameraInfo, CropInfo, Format, Header, SampleRef, Split, write_manifest, write_split};
use crate::io::OutputError;
use crate::pano::{DepthMap, write_depth_exr, write_srgb_png};
use glam::DVec3;
use image::Rgb32FImage;
use std::path::Path;

/// The room; world frame Y down like the camera's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToyRoom {
    /// Wall radius (scene units).
    pub radius: f64,
    /// Floor at `Y = +floor`.
    pub floor: f64,
    /// Ceiling at `Y = −ceiling`.
    pub ceiling: f64,
}

impl Default for ToyRoom {
    /// A 4 m room with the camera 1.2 m above the floor and 1.5 m below the ceiling.
    fn default() -> Self {
        Self { radius: 4.0, floor: 1.2, ceiling: 1.5 }
    }
}

/// A rendered view: planar RGB `[3, H, W]` in `[0, 1]` and axis distance `[H, W]`.
#[derive(Debug, Clone, PartialEq)]
pub struct ToyView {
    /// Planar RGB, channel-major.
    pub rgb: Vec<f32>,
    /// Camera-frame axis distance per pixel.
    pub depth: Vec<f32>,
}

impl ToyRoom {
    /// Colour of a surface point: sinusoids of low frequency (≤ 6 periods around the room) so
    /// that a 64-pixel-wide view still resolves them.
    fn colour(&self, p: DVec3, on_wall: bool) -> [f32; 3] {
        let v = |a: f64| (0.5 + 0.35 * a.sin()) as f32;
        if on_wall {
            let phi = p.x.atan2(p.z);
            [v(3.0 * phi + 1.5 * p.y), v(5.0 * phi - 2.0 * p.y + 1.0), v(2.0 * phi + 2.5 * p.y + 2.0)]
        } else {
            let s = p.y.signum();
            [v(1.3 * p.x + 0.8 * p.z * s), v(0.9 * p.z - 1.1 * p.x + 0.5), v(1.7 * (p.x + p.z) + 2.5 * s)]
        }
    }

    /// Distance along `dir` from `o` (inside the room) to the first surface, and whether it is
    /// the wall.
    fn hit(&self, o: DVec3, dir: DVec3) -> (f64, bool) {
        let a = dir.x * dir.x + dir.z * dir.z;
        let b = 2.0 * (o.x * dir.x + o.z * dir.z);
        let c = o.x * o.x + o.z * o.z - self.radius * self.radius;
        let wall = if a > 0.0 { (-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a) } else { f64::INFINITY };
        let plane = if dir.y > 0.0 {
            (self.floor - o.y) / dir.y
        } else if dir.y < 0.0 {
            (-self.ceiling - o.y) / dir.y
        } else {
            f64::INFINITY
        };
        if wall <= plane { (wall, true) } else { (plane, false) }
    }

    /// The view through `cyl` from camera-to-world `pose` (which must lie inside the room).
    pub fn render(&self, cyl: &Cylinder, pose: &Pose) -> ToyView {
        let (w, h) = (cyl.width as usize, cyl.height as usize);
        let mut rgb = vec![0.0f32; 3 * w * h];
        let mut depth = vec![0.0f32; w * h];
        let o = pose.translation;
        for y in 0..h {
            for x in 0..w {
                let dir = pose.transform_vector(cyl.ray(x as f64, y as f64));
                let (t, on_wall) = self.hit(o, dir);
                let c = self.colour(o + dir * t, on_wall);
                let i = y * w + x;
                for (ch, v) in c.iter().enumerate() {
                    rgb[ch * w * h + i] = *v;
                }
                depth[i] = t as f32;
            }
        }
        ToyView { rgb, depth }
    }
}

impl ToyView {
    /// The colour as an image.
    pub fn image(&self, width: u32, height: u32) -> Rgb32FImage {
        let n = (width * height) as usize;
        Rgb32FImage::from_fn(width, height, |x, y| {
            let i = (y * width + x) as usize;
            image::Rgb([self.rgb[i], self.rgb[n + i], self.rgb[2 * n + i]])
        })
    }
}

/// A toy dataset: `drives` straight drives of `frames` frames through the room.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToyDataset {
    /// Cylinder size `(W, H)`.
    pub size: (u32, u32),
    /// Cylinder `h_max`.
    pub h_max: f64,
    /// Drives; the last one is listed in `val.txt`, the others in `train.txt`.
    pub drives: usize,
    /// Frames per drive (≥ 3).
    pub frames: usize,
    /// Camera motion per frame (scene units).
    pub step: f64,
}

/// Writes `cfg` to `dir` in the layout of [`super::data`] (with ground-truth depth). Drive `k`
/// starts at `(−0.4 + 0.2k, 0, −1)` heading `0.5k` rad off +Z and moves straight ahead.
pub fn write_toy_dataset(dir: &Path, cfg: &ToyDataset) -> Result<(), OutputError> {
    let room = ToyRoom::default();
    let (w, h) = cfg.size;
    let cyl = Cylinder { width: w, height: h, h_max: cfg.h_max };
    let (mut train, mut val) = (Vec::new(), Vec::new());
    for k in 0..cfg.drives {
        let drive = format!("drive{k:02}");
        let base = dir.join(&drive).join("fov360");
        let yaw = 0.5 * k as f64;
        let heading = DVec3::new(yaw.sin(), 0.0, yaw.cos());
        for sub in ["rgb", "depth"] {
            let d = base.join(sub);
            std::fs::create_dir_all(&d).map_err(|source| OutputError::Io { path: d.clone(), source })?;
        }
        for f in 0..cfg.frames {
            let pos = DVec3::new(-0.4 + 0.2 * k as f64, 0.0, -1.0) + heading * (cfg.step * f as f64);
            let view = room.render(&cyl, &Pose::from_yaw_pitch_roll(yaw, 0.0, 0.0, pos));
            write_srgb_png(&base.join("rgb").join(format!("{f:06}.png")), true, &view.image(w, h))?;
            let depth = DepthMap { width: w, height: h, data: view.depth };
            write_depth_exr(&base.join("depth").join(format!("{f:06}.exr")), &depth, true)?;
        }
        let list = if k + 1 == cfg.drives && cfg.drives > 1 { &mut val } else { &mut train };
        list.extend((1..cfg.frames - 1).map(|target| SampleRef { drive: drive.clone(), target }));
    }
    let header = Header {
        format: Format::Toy,
        version: Format::Toy.version(),
        camera: CameraInfo::cylinder(w, h, cfg.h_max),
        crops: vec![CropInfo::new(360, "fov360", 0, w, h, w)],
        fps: None,
    };
    write_split(dir, &Split::Train, &train, true)?;
    write_split(dir, &Split::Val, &val, true)?;
    write_manifest(dir, &header, true)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_from_the_centre_is_the_wall_radius_at_the_horizon() {
        let room = ToyRoom::default();
        let cyl = Cylinder::new(32, 8, 1.0).unwrap();
        let v = room.render(&cyl, &Pose::default());
        // Rows 3 and 4 (h = ∓0.125) hit the wall at R; the top row (h = −0.875) hits the
        // ceiling at axis distance 1.5/0.875.
        assert!((v.depth[3 * 32] - 4.0).abs() < 1e-5);
        assert!((v.depth[0] - 1.5 / 0.875).abs() < 1e-4);
    }
}
