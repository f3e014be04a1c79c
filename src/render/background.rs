//! Filling what no triangle covered: the source panorama treated as infinitely far away (no
//! parallax), so rows outside a cylindrical panorama's band and holes left by cut triangles
//! show the scene's own colours instead of black.
//!
//! The backdrop colour of a direction is the source pixel of that direction, with rows clamped
//! to the band (the band's edge rows extend towards the poles). Near a cylindrical band's edge
//! the rendered mesh is blended into the backdrop so the edge leaves no seam.

use super::Frame;
use crate::camera::PanoCamera;
use crate::pano::{Panorama, sample_bilinear};
use glam::DVec3;
use image::RgbImage;
use rayon::prelude::*;

/// Width of the blend at a cylindrical band's edge, as a fraction of the band's height: wide
/// enough to hide the few pixels of parallax between mesh and backdrop at the edge, narrow
/// enough to keep the band's stereo (4% of a 512-row band is 20 rows).
const BAND_BLEND: f64 = 0.04;

/// What fills pixels no triangle covered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Fill {
    /// The source panorama at infinity, blended across the band edge.
    #[default]
    Backdrop,
    /// Black, no blending.
    Black,
}

/// The source panorama as an infinitely distant backdrop.
#[derive(Debug, Clone, Copy)]
pub struct Backdrop<'a> {
    pano: &'a Panorama,
    fill: Fill,
}

impl<'a> Backdrop<'a> {
    /// A backdrop from `pano` (directions in its camera frame) with fill policy `fill`.
    pub fn new(pano: &'a Panorama, fill: Fill) -> Self {
        Self { pano, fill }
    }

    /// sRGB colour in `[0, 1]` seen along `dir`: the bilinear source sample at
    /// `camera.project(dir)`, rows clamped to the image.
    pub fn sample(&self, dir: DVec3) -> [f32; 3] {
        let (w, h) = self.pano.size();
        let (x, y) = self.pano.camera.project(dir).unwrap_or((0.0, 0.0));
        sample_bilinear::<3>(self.pano.image.as_raw(), w, h, x, y)
    }

    /// Weight of the rendered mesh along `dir`: 1 inside a cylindrical band (and everywhere for
    /// equirectangular sources), falling linearly to 0 across the last `BAND_BLEND` of the
    /// band at its top and bottom edges, 0 outside.
    pub fn mesh_weight(&self, dir: DVec3) -> f32 {
        let PanoCamera::Cylinder(c) = self.pano.camera else { return 1.0 };
        let Some((_, y)) = self.pano.camera.project(dir) else { return 0.0 };
        let rows = f64::from(c.height);
        // Distance (rows) inside the band from its nearer edge, the edges at −0.5 and H − 0.5.
        let inside = (y + 0.5).min(rows - 0.5 - y);
        (inside / (BAND_BLEND * rows)).clamp(0.0, 1.0) as f32
    }

    /// The final image: `frame` where covered, blended with the backdrop by
    /// [`Self::mesh_weight`], the backdrop where uncovered. `direction(x, y)` is the viewing
    /// direction of output pixel `(x, y)` in the source camera frame. With [`Fill::Black`]
    /// uncovered pixels are black and nothing is blended.
    pub fn composite(&self, frame: &Frame, direction: impl Fn(u32, u32) -> DVec3 + Sync) -> RgbImage {
        let w = frame.width;
        // An equirectangular source has no band edge: covered pixels keep the mesh whole
        // (weight 1), so their direction is not even computed.
        let banded = matches!(self.pano.camera, PanoCamera::Cylinder(_));
        let mut out = frame.to_rgb();
        out.par_chunks_mut(3).enumerate().for_each(|(i, px)| {
            let (x, y) = (i as u32 % w, i as u32 / w);
            let covered = frame.covered(x, y);
            if self.fill == Fill::Black {
                if !covered {
                    px.fill(0);
                }
                return;
            }
            if covered && !banded {
                return;
            }
            let dir = direction(x, y);
            let wgt = if covered { self.mesh_weight(dir) } else { 0.0 };
            if wgt >= 1.0 {
                return;
            }
            let back = self.sample(dir);
            for (c, b) in px.iter_mut().zip(back) {
                let v = f32::from(*c) / 255.0 * wgt + b * (1.0 - wgt);
                *c = (v.clamp(0.0, 1.0) * 255.0).round() as u8;
            }
        });
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::{Cylinder, Equirect};

    fn striped_cylinder() -> Panorama {
        let cam = PanoCamera::Cylinder(Cylinder::new(16, 8, 1.0).unwrap());
        let img = image::Rgb32FImage::from_fn(16, 8, |x, _| image::Rgb([x as f32 / 15.0, 0.5, 0.25]));
        Panorama::from_srgb(cam, img)
    }

    #[test]
    fn weights_fall_off_outside_the_band() {
        let pano = striped_cylinder();
        let b = Backdrop::new(&pano, Fill::Backdrop);
        assert_eq!(b.mesh_weight(DVec3::Z), 1.0);
        assert_eq!(b.mesh_weight(DVec3::new(0.0, -2.0, 1.0)), 0.0); // h = −2 is above the band
        let edge = b.mesh_weight(DVec3::new(0.0, 0.999, 1.0));
        assert!(edge > 0.0 && edge < 1.0);
    }

    #[test]
    fn uncovered_pixels_take_the_backdrop_or_black() {
        let pano = striped_cylinder();
        let frame = Frame { width: 2, height: 1, rgba: vec![10, 20, 30, 255, 0, 0, 0, 0] };
        let eq = Equirect::new(2, 1).unwrap();
        let dir = |x: u32, y: u32| eq.direction(f64::from(x), f64::from(y));
        let filled = Backdrop::new(&pano, Fill::Backdrop).composite(&frame, dir);
        assert_eq!(filled.get_pixel(0, 0).0, [10, 20, 30]);
        assert_eq!(filled.get_pixel(1, 0).0[1], 128); // the backdrop's green 0.5
        let black = Backdrop::new(&pano, Fill::Black).composite(&frame, dir);
        assert_eq!(black.get_pixel(1, 0).0, [0, 0, 0]);
    }
}
