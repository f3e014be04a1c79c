//! Tensor forms of the cylindrical camera's formulas, for batched, differentiable warping.
//!
//! [`crate::camera::Cylinder`] is the reference: pixel rays are taken from [`Cylinder::ray`]
//! directly ([`super::view`]), and the only formula restated here — projection of camera-frame
//! points to continuous pixel coordinates — is tested against [`Cylinder::project`].
//!
//! Projection: `θ = atan2(X, Z)`, `d = √(X² + Z²)`, `h = Y/d`, then
//! `x = (θ + π)·W/2π − ½` and `y = (h/h_max + 1)·H/2 − ½` ([`Cylinder::angles_to_pixel`]).
//! `x` is left unwrapped in `(−½, W − ½]`; the sampler wraps it.

use crate::camera::Cylinder;
use burn::tensor::Tensor;
use std::f64::consts::PI;

/// Squared axis distance below which `d` is clamped before `√` (scene units²): keeps the
/// gradient of `√` finite for points on the axis, which [`MIN_AXIS_DISTANCE`] masks anyway.
const AXIS_DIST2_FLOOR: f32 = 1e-12;

/// Projected points closer than this to the cylinder axis (scene units) have no reliable `θ`
/// and are masked. Depths from the network are ≥ 1/10.01 ≈ 0.1, so this only catches points
/// carried onto the axis by the pose.
pub const MIN_AXIS_DISTANCE: f32 = 1e-3;

/// Continuous pixel coordinates of camera-frame points.
#[derive(Debug, Clone)]
pub struct Projected {
    /// Column `x` (unwrapped), `[B, N]`.
    pub x: Tensor<2>,
    /// Row `y`, `[B, N]`; may fall outside the image.
    pub y: Tensor<2>,
    /// Axis distance `d = √(X² + Z²)`, `[B, N]`.
    pub dist: Tensor<2>,
}

/// Projects points `[B, 3, N]` (camera frame) onto `cyl` (see the module doc for the maths).
pub fn project(cyl: &Cylinder, points: Tensor<3>) -> Projected {
    let [b, _, n] = points.dims();
    let px = points.clone().narrow(1, 0, 1).reshape([b, n]);
    let py = points.clone().narrow(1, 1, 1).reshape([b, n]);
    let pz = points.narrow(1, 2, 1).reshape([b, n]);
    let dist = (px.clone().square() + pz.clone().square()).clamp_min(AXIS_DIST2_FLOOR).sqrt();
    let theta = px.atan2(pz);
    let h = py / dist.clone();
    let w = f64::from(cyl.width);
    let x = (theta + PI) * (w / (2.0 * PI)) - 0.5;
    let y = (h / cyl.h_max + 1.0) * (f64::from(cyl.height) * 0.5) - 0.5;
    Projected { x, y, dist }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::{Device, TensorData};
    use glam::DVec3;

    #[test]
    fn projection_agrees_with_cylinder() {
        let dev = Device::flex();
        let cyl = Cylinder::new(64, 16, 0.8).unwrap();
        let pts = [
            DVec3::new(1.0, 0.2, 2.0),
            DVec3::new(-3.0, -1.0, -0.5),
            DVec3::new(0.01, 0.3, -2.0),
            DVec3::new(-0.01, 0.3, -2.0),
            DVec3::new(5.0, 9.0, 0.0),
        ];
        let mut data = vec![0.0f32; 3 * pts.len()];
        for (i, p) in pts.iter().enumerate() {
            data[i] = p.x as f32;
            data[pts.len() + i] = p.y as f32;
            data[2 * pts.len() + i] = p.z as f32;
        }
        let t = Tensor::<3>::from_data(TensorData::new(data, [1, 3, pts.len()]), &dev);
        let pr = project(&cyl, t);
        let xs = pr.x.into_data().try_to_vec::<f32>().unwrap();
        let ys = pr.y.into_data().try_to_vec::<f32>().unwrap();
        let ds = pr.dist.into_data().try_to_vec::<f32>().unwrap();
        for (i, p) in pts.iter().enumerate() {
            let (x, y, d) = cyl.project(*p).unwrap();
            // Same column modulo the width (the tensor form leaves x unwrapped).
            let dx = (f64::from(xs[i]) - x).rem_euclid(64.0);
            assert!(dx.min(64.0 - dx) < 1e-3, "x {i}: {} vs {x}", xs[i]);
            assert!((f64::from(ys[i]) - y).abs() < 1e-3, "y {i}: {} vs {y}", ys[i]);
            assert!((f64::from(ds[i]) - d).abs() < 1e-4, "d {i}");
        }
    }
}
