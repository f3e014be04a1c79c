//! Property tests of the camera models: pixel → ray → point → pixel round trips.

use cylstereo::camera::{Cylinder, Equirect, Pinhole, Pose, wrap_angle};
use glam::DVec3;
use proptest::prelude::*;
use std::f64::consts::PI;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn cylinder_round_trip(
        w in 1u32..8192, h in 1u32..4096, h_max in 0.05f64..4.0,
        fx in 0.0f64..1.0, fy in 0.0f64..1.0, d in 1e-3f64..1e4,
    ) {
        let c = Cylinder::new(w, h, h_max).unwrap();
        // Continuous pixel coordinates over the whole image, edges included.
        let (x, y) = (fx * f64::from(w) - 0.5, fy * f64::from(h) - 0.5);
        let p = c.unproject(x, y, d);
        let (px, py, pd) = c.project(p).unwrap();
        // Column −0.5 and W − 0.5 are the same longitude (the seam).
        let dx = (px - x).abs().min(((px - x).abs() - f64::from(w)).abs());
        prop_assert!(dx < 1e-4, "x {} -> {}", x, px);
        prop_assert!((py - y).abs() < 1e-4, "y {} -> {}", y, py);
        prop_assert!((pd - d).abs() <= 1e-9 * d);
    }

    #[test]
    fn theta_wraps_at_pi(theta in -20.0f64..20.0, w in 2u32..4096) {
        let c = Cylinder::new(w, 8, 1.0).unwrap();
        let t = wrap_angle(theta);
        prop_assert!((-PI..PI).contains(&t));
        let (x1, _) = c.angles_to_pixel(theta, 0.0);
        let (x2, _) = c.angles_to_pixel(theta + 2.0 * PI, 0.0);
        prop_assert!((-0.5..f64::from(w) - 0.5).contains(&x1));
        let d = (x1 - x2).abs();
        prop_assert!(d < 1e-6 || (d - f64::from(w)).abs() < 1e-6);
    }

    #[test]
    fn equirect_round_trip(w in 1u32..8192, h in 1u32..4096, fx in 0.0f64..1.0, fy in 0.001f64..0.999) {
        let e = Equirect::new(w, h).unwrap();
        let (x, y) = (fx * f64::from(w) - 0.5, fy * f64::from(h) - 0.5);
        let (px, py) = e.project(e.direction(x, y) * 7.0).unwrap();
        let dx = (px - x).abs().min(((px - x).abs() - f64::from(w)).abs());
        prop_assert!(dx < 1e-4 && (py - y).abs() < 1e-4);
    }

    #[test]
    fn pinhole_round_trip_through_pose(
        fov in 10.0f64..170.0, x in 0.0f64..640.0, y in 0.0f64..480.0, z in 0.1f64..100.0,
        yaw in -3.0f64..3.0, pitch in -1.5f64..1.5, roll in -1.0f64..1.0,
    ) {
        let cam = Pinhole::from_hfov(640, 480, fov).unwrap();
        let pose = Pose::from_yaw_pitch_roll(yaw, pitch, roll, DVec3::new(1.0, -2.0, 3.0));
        let world = pose.transform_point(cam.ray(x, y) * z);
        let (px, py, pz) = cam.project(pose.inverse().transform_point(world)).unwrap();
        prop_assert!((px - x).abs() < 1e-4 && (py - y).abs() < 1e-4 && (pz - z).abs() < 1e-6 * z);
    }
}
