//! Reprojection quality on a real panorama.

use crate::common;

use cylstereo::camera::{PanoCamera, ProjectionKind};
use cylstereo::pano::{Interp, ReadOptions, read_panorama, resample_rgb};

#[test]
fn equirect_to_cylinder_and_back_keeps_35_db_inside_the_band() {
    let pano = read_panorama(&common::sample("city.exr"), &ReadOptions::default()).unwrap();
    let (w, h) = pano.size();
    for h_max in [0.5, 1.0, 1.5] {
        // Enough rows that the cylinder does not undersample the equirectangular band.
        let cyl_h = ((f64::from(h) * 2.0 * h_max) as u32).max(8);
        let cyl = PanoCamera::new(ProjectionKind::Cylinder { h_max }, 2 * w, cyl_h).unwrap();
        let there = resample_rgb(&pano.image, &pano.camera, &cyl, Interp::Bilinear);
        let back = resample_rgb(&there, &cyl, &pano.camera, Interp::Bilinear);
        // Inside the band: rows whose elevation is within atan(h_max), one pixel margin.
        let half = h_max.atan();
        let mask: Vec<bool> = (0..h)
            .flat_map(|y| {
                let phi = (std::f64::consts::PI * (f64::from(y) + 0.5) / f64::from(h)) - std::f64::consts::FRAC_PI_2;
                let inside = phi.abs() < half - std::f64::consts::PI / f64::from(h);
                std::iter::repeat_n(inside, 3 * w as usize)
            })
            .collect();
        let p = common::psnr(pano.image.as_raw(), back.as_raw(), 1.0, Some(&mask));
        assert!(p >= 35.0, "h_max {h_max}: PSNR {p:.1} dB");
        // Outside the band nothing comes back: black, not smeared edge rows.
        let top = back.get_pixel(w / 2, 0);
        assert_eq!(top.0, [0.0, 0.0, 0.0]);
    }
}

#[test]
fn cylinder_sizes_and_h_max_are_free() {
    let pano = read_panorama(&common::sample("venice.exr"), &ReadOptions::default()).unwrap();
    for (w, h, h_max) in [(7, 3, 0.2), (1000, 17, 3.0), (64, 64, 1.0)] {
        let cyl = PanoCamera::new(ProjectionKind::Cylinder { h_max }, w, h).unwrap();
        let out = resample_rgb(&pano.image, &pano.camera, &cyl, Interp::Bilinear);
        assert_eq!(out.dimensions(), (w, h));
        assert!(out.as_raw().iter().all(|v| v.is_finite() && (0.0..=1.0).contains(v)));
    }
}
