//! Cylindrical projective inverse warp: the source frame seen from the target camera.
//!
//! For each target pixel with ray `r = (sin θ, h, cos θ)` and predicted axis distance `d`:
//! `p_t = d·r`, `p_s = R·p_t + t` ([`super::pose_vec`]), `(x_s, y_s) = π(p_s)`
//! ([`super::view::CylView::project`]), and the warped value is the source sampled bilinearly at
//! `(x_s, y_s)` with horizontal wrap ([`super::sample::sample_wrap`]; a crop masks columns
//! beyond its edges instead). Gradients flow to the
//! depth, the pose and the source image. A pixel is valid when its source row lies inside the
//! band and its point is off the axis ([`super::cyl::MIN_AXIS_DISTANCE`]).

use super::cyl::MIN_AXIS_DISTANCE;
use super::pose_vec::pose_vec_to_rt;
use super::sample::sample_wrap;
use super::view::CylView;
use burn::tensor::{Device, Tensor};

/// A warped source image and its validity mask.
#[derive(Debug, Clone)]
pub struct Warped {
    /// Source colours at the target pixels, `[B, C, H, W]`.
    pub image: Tensor<4>,
    /// 1 where the warp is valid, else 0, `[B, 1, H, W]`.
    pub valid: Tensor<4>,
}

/// The inverse warp for one image size, with its pixel rays computed once.
#[derive(Debug, Clone)]
pub struct CylWarp {
    view: CylView,
    rays: Tensor<3>,
}

impl CylWarp {
    /// The warp for `view` (whose network size is that of the depth maps and images it sees).
    pub fn new(view: CylView, device: &Device) -> Self {
        let n = view.size.0 as usize * view.size.1 as usize;
        Self { view, rays: view.rays(device).reshape([1, 3, n]) }
    }

    /// The view this warp works on.
    pub fn view(&self) -> &CylView {
        &self.view
    }

    /// Warps `source` (`[B, C, H, W]`) into the target frame given the target's axis distance
    /// `depth` (`[B, 1, H, W]`) and target→source poses `[B, 6]`.
    pub fn warp(&self, source: Tensor<4>, depth: Tensor<4>, pose: Tensor<2>) -> Warped {
        let [b, _, h, w] = depth.dims();
        assert_eq!((w, h), (self.view.size.0 as usize, self.view.size.1 as usize), "depth size ≠ warp size");
        let n = h * w;
        let points = depth.reshape([b, 1, n]) * self.rays.clone();
        let (r, t) = pose_vec_to_rt(pose);
        let moved = r.matmul(points) + t;
        let p = self.view.project(moved);
        let off_axis = p.dist.greater_elem(MIN_AXIS_DISTANCE).float().reshape([b, 1, h, w]);
        let s = sample_wrap(source, p.x, p.y, [h, w], self.view.wraps());
        Warped { image: s.image, valid: s.valid * off_axis }
    }
}

#[cfg(test)]
mod tests {
    use super::super::pose_vec::pose_vecs;
    use super::*;
    use crate::camera::Cylinder;
    use burn::tensor::Distribution;
    use std::f32::consts::PI;

    /// A pure yaw `a` moves every point from `θ` to `θ + a`, i.e. `a·W/2π` columns; a shift of
    /// k + ½ columns must blend columns across the seam exactly like elsewhere.
    #[test]
    fn yaw_is_a_wrapped_column_shift() {
        let dev = Device::flex();
        let (w, h) = (16usize, 4usize);
        let warp = CylWarp::new(CylView::full(Cylinder::new(w as u32, h as u32, 1.0).unwrap()), &dev);
        let src = Tensor::<4>::random([1, 1, h, w], Distribution::Uniform(0.0, 1.0), &dev);
        let depth = Tensor::<4>::random([1, 1, h, w], Distribution::Uniform(1.0, 3.0), &dev);
        let shift = 3.5f32;
        let yaw = shift * 2.0 * PI / w as f32;
        let out = warp.warp(src.clone(), depth, pose_vecs(&[[0.0, 0.0, 0.0, 0.0, yaw, 0.0]], &dev));
        let s = src.into_data().try_to_vec::<f32>().unwrap();
        let o = out.image.into_data().try_to_vec::<f32>().unwrap();
        assert!(out.valid.into_data().try_to_vec::<f32>().unwrap().iter().all(|&v| v == 1.0));
        for y in 0..h {
            for x in 0..w {
                let a = s[y * w + (x + 3) % w];
                let b = s[y * w + (x + 4) % w];
                let want = 0.5 * (a + b);
                assert!((o[y * w + x] - want).abs() < 1e-4, "({x},{y}) {} vs {want}", o[y * w + x]);
            }
        }
    }

    #[test]
    fn rows_pushed_out_of_the_band_are_masked() {
        let dev = Device::flex();
        let warp = CylWarp::new(CylView::full(Cylinder::new(8, 4, 1.0).unwrap()), &dev);
        let src = Tensor::<4>::ones([1, 3, 4, 8], &dev);
        let depth = Tensor::<4>::ones([1, 1, 4, 8], &dev);
        // Moving the points 0.6 down pushes the bottom row (h = 0.75) out of the band only.
        let out = warp.warp(src, depth, pose_vecs(&[[0.0, 0.6, 0.0, 0.0, 0.0, 0.0]], &dev));
        let v = out.valid.into_data().try_to_vec::<f32>().unwrap();
        assert!(v[..24].iter().all(|&m| m == 1.0) && v[24..].iter().all(|&m| m == 0.0), "{v:?}");
    }
}

#[cfg(test)]
mod scene_tests {
    use super::super::pose_vec::{pose_to_vec, pose_vecs};
    use super::super::toy::ToyRoom;
    use super::*;
    use crate::camera::{Cylinder, Pose};
    use burn::tensor::TensorData;
    use glam::DVec3;

    fn tensor(v: Vec<f32>, shape: [usize; 4]) -> Tensor<4> {
        Tensor::from_data(TensorData::new(v, shape), &Device::flex())
    }

    fn crop(v: &[f32], channels: usize, w: usize, h: usize, x0: usize, cw: usize) -> Vec<f32> {
        (0..channels * h).flat_map(|r| v[r * w + x0..r * w + x0 + cw].to_vec()).collect()
    }

    /// The ground-truth depth of the target and the ground-truth relative pose reproduce the
    /// target from the source, on the full cylinder (across the seam) and on a 180° crop; returns
    /// the share of valid pixels.
    fn gt_warp_psnr(x0: usize, crop_width: usize) -> f64 {
        let (w, h) = (256usize, 64usize);
        let cyl = Cylinder::new(w as u32, h as u32, 1.0).unwrap();
        let room = ToyRoom::default();
        let t_pose = Pose::from_yaw_pitch_roll(0.3, 0.0, 0.0, DVec3::new(0.2, 0.0, -0.1));
        let s_pose = Pose::from_yaw_pitch_roll(0.45, 0.02, 0.0, DVec3::new(0.5, 0.05, 0.35));
        let (tgt, src) = (room.render(&cyl, &t_pose), room.render(&cyl, &s_pose));
        let rel = pose_to_vec(&t_pose.relative_to(&s_pose));
        let view =
            CylView { frame: cyl, x0: x0 as u32, crop_width: crop_width as u32, size: (crop_width as u32, h as u32) };
        let cw = crop_width;
        let (t_rgb, t_depth) = (crop(&tgt.rgb, 3, w, h, x0, cw), crop(&tgt.depth, 1, w, h, x0, cw));
        let out = CylWarp::new(view, &Device::flex()).warp(
            tensor(crop(&src.rgb, 3, w, h, x0, cw), [1, 3, h, cw]),
            tensor(t_depth, [1, 1, h, cw]),
            pose_vecs(&[rel], &Device::flex()),
        );
        let img = out.image.into_data().try_to_vec::<f32>().unwrap();
        let valid = out.valid.into_data().try_to_vec::<f32>().unwrap();
        let (mut se, mut n) = (0.0f64, 0usize);
        for i in 0..cw * h {
            if valid[i] > 0.5 {
                for c in 0..3 {
                    se += f64::from(img[c * cw * h + i] - t_rgb[c * cw * h + i]).powi(2);
                }
                n += 3;
            }
        }
        // Forward motion pushes the floor ahead out of the band, so a front crop keeps fewer.
        assert!(n > cw * h * 3 * 6 / 10, "most pixels stay in view: {n} of {}", cw * h * 3);
        let psnr = 10.0 * (1.0 / (se / n as f64)).log10();
        assert!(psnr >= 30.0, "PSNR {psnr:.1} dB");
        n as f64 / (3 * cw * h) as f64
    }

    #[test]
    fn ground_truth_warp_reproduces_the_target() {
        let full = gt_warp_psnr(0, 256);
        // The 180° crop loses the pixels whose source lies beyond its edges (masked, not zeros).
        let cropped = gt_warp_psnr(64, 128);
        assert!(cropped < full, "{cropped} vs {full}");
    }
}
