//! The network's view of a dataset's cylinder: columns `x₀ … x₀ + W_c − 1` of the full
//! `W × H` frame (all of them for 360°, a field-of-view crop otherwise), resized to the
//! network's `w × h`.
//!
//! Network pixel `(u, v)` sits at frame coordinate `x = x₀ + (u + ½)·W_c/w − ½`,
//! `y = (v + ½)·H/h − ½` (the centre-aligned resize of [`super::data::load_rgb`]). Rays and
//! projections go through the frame's [`Cylinder`]; only this affine map between the two pixel
//! grids is added. A projected column is first wrapped into `[x₀ − ½, x₀ + W − ½)` so that a
//! full view wraps at its seam and a crop sees points beyond its edges as out of view.

use super::cyl::{Projected, project};
use crate::camera::Cylinder;
use burn::tensor::{Device, Tensor, TensorData};

/// A crop of a cylinder at network resolution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CylView {
    /// The full 360° frame on disk.
    pub frame: Cylinder,
    /// First frame column of the crop.
    pub x0: u32,
    /// Crop width in frame columns (`frame.width` for 360°).
    pub crop_width: u32,
    /// Network size `(w, h)`.
    pub size: (u32, u32),
}

impl CylView {
    /// The whole of `cyl` at its own size.
    pub fn full(cyl: Cylinder) -> Self {
        Self { frame: cyl, x0: 0, crop_width: cyl.width, size: (cyl.width, cyl.height) }
    }

    /// True when the view covers all longitudes (columns wrap).
    pub fn wraps(&self) -> bool {
        self.crop_width == self.frame.width
    }

    /// The view at scale `1/2^s`: network size `(w >> s, ⌈h / 2^s⌉)`.
    pub fn scaled(&self, s: usize) -> Self {
        let (w, h) = self.size;
        Self { size: (w >> s, h.div_ceil(1 << s)), ..*self }
    }

    fn col_scale(&self) -> f64 {
        f64::from(self.crop_width) / f64::from(self.size.0)
    }

    fn row_scale(&self) -> f64 {
        f64::from(self.frame.height) / f64::from(self.size.1)
    }

    /// Frame coordinate of network pixel coordinate `(u, v)`.
    pub fn net_to_frame(&self, u: f64, v: f64) -> (f64, f64) {
        (f64::from(self.x0) + (u + 0.5) * self.col_scale() - 0.5, (v + 0.5) * self.row_scale() - 0.5)
    }

    /// Unit-axis-distance rays `(sin θ, h, cos θ)` of every network pixel centre, `[3, h·w]` in
    /// row-major order (from [`Cylinder::ray`]).
    pub fn rays(&self, device: &Device) -> Tensor<2> {
        let (w, h) = (self.size.0 as usize, self.size.1 as usize);
        let mut data = vec![0.0f32; 3 * w * h];
        for v in 0..h {
            for u in 0..w {
                let (x, y) = self.net_to_frame(u as f64, v as f64);
                let r = self.frame.ray(x, y);
                let i = v * w + u;
                data[i] = r.x as f32;
                data[w * h + i] = r.y as f32;
                data[2 * w * h + i] = r.z as f32;
            }
        }
        Tensor::from_data(TensorData::new(data, [3, w * h]), device)
    }

    /// Network pixel coordinates of camera-frame points `[B, 3, N]`.
    pub fn project(&self, points: Tensor<3>) -> Projected {
        let p = project(&self.frame, points);
        let w = f64::from(self.frame.width);
        // Column relative to the crop's left edge, wrapped into [0, W).
        let rel = p.x - (f64::from(self.x0) - 0.5);
        let rel = rel.clone() - (rel / w).floor().detach() * w;
        let x = rel / self.col_scale() - 0.5;
        let y = (p.y + 0.5) / self.row_scale() - 0.5;
        Projected { x, y, dist: p.dist }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rays of every network pixel project back onto that pixel, for a full view at another
    /// resolution and for a crop.
    #[test]
    fn net_pixels_project_back_to_themselves() {
        let dev = Device::flex();
        let frame = Cylinder::new(64, 16, 0.9).unwrap();
        let views = [
            CylView { size: (32, 8), ..CylView::full(frame) },
            CylView { frame, x0: 40, crop_width: 32, size: (16, 8) },
        ];
        for view in views {
            let (w, h) = (view.size.0 as usize, view.size.1 as usize);
            let pts = view.rays(&dev).reshape([1, 3, w * h]) * 3.0;
            let p = view.project(pts);
            let xs = p.x.into_data().try_to_vec::<f32>().unwrap();
            let ys = p.y.into_data().try_to_vec::<f32>().unwrap();
            for i in 0..w * h {
                assert!((xs[i] - (i % w) as f32).abs() < 1e-3, "{view:?} x {i}: {}", xs[i]);
                assert!((ys[i] - (i / w) as f32).abs() < 1e-3, "{view:?} y {i}: {}", ys[i]);
            }
        }
    }
}
