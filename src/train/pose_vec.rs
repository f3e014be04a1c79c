//! SfMLearner's 6-vector pose `[tx, ty, tz, rx, ry, rz]` as a rigid transform.
//!
//! `R = Rx(rx)·Ry(ry)·Rz(rz)` (right-handed rotations about the camera axes, angles in radians;
//! SfMLearner's `euler2mat`), and a target-frame point maps to the source frame as
//! `p_s = R·p_t + t`. For camera-to-world poses `T_t, T_s` the ground truth is
//! `T_s⁻¹ ∘ T_t` ([`crate::camera::Pose::relative_to`]).

use crate::camera::Pose;
use burn::tensor::{Device, Tensor, TensorData};
use glam::{DMat3, DQuat, DVec3};

/// Rotation `[B, 3, 3]` and translation `[B, 3, 1]` of pose vectors `[B, 6]`.
pub fn pose_vec_to_rt(pose: Tensor<2>) -> (Tensor<3>, Tensor<3>) {
    let [b, _] = pose.dims();
    let col = |i: usize| pose.clone().narrow(1, i, 1);
    let t = pose.clone().narrow(1, 0, 3).reshape([b, 3, 1]);
    let (rx, ry, rz) = (col(3), col(4), col(5));
    let (cx, sx) = (rx.clone().cos(), rx.sin());
    let (cy, sy) = (ry.clone().cos(), ry.sin());
    let (cz, sz) = (rz.clone().cos(), rz.sin());
    // Rx·Ry·Rz expanded.
    let entries = vec![
        cy.clone() * cz.clone(),
        -(cy.clone() * sz.clone()),
        sy.clone(),
        sx.clone() * sy.clone() * cz.clone() + cx.clone() * sz.clone(),
        -(sx.clone() * sy.clone() * sz.clone()) + cx.clone() * cz.clone(),
        -(sx.clone() * cy.clone()),
        -(cx.clone() * sy.clone() * cz.clone()) + sx.clone() * sz.clone(),
        cx.clone() * sy * sz + sx * cz,
        cx * cy,
    ];
    let r = Tensor::cat(entries, 1).reshape([b, 3, 3]);
    (r, t)
}

/// The 6-vector of a rigid transform whose rotation is `Rx·Ry·Rz` (inverse of
/// [`pose_vec_to_rt`] away from gimbal lock): for ground-truth poses in tests and validation.
pub fn pose_to_vec(pose: &Pose) -> [f32; 6] {
    let m = pose.rotation_matrix();
    // With R = Rx·Ry·Rz: R[0][2] = sin ry, R[0][1] = −cos ry sin rz, R[0][0] = cos ry cos rz,
    // R[1][2] = −sin rx cos ry, R[2][2] = cos rx cos ry (row, column).
    let r = |row: usize, c: usize| m.col(c)[row];
    let ry = r(0, 2).clamp(-1.0, 1.0).asin();
    let rz = (-r(0, 1)).atan2(r(0, 0));
    let rx = (-r(1, 2)).atan2(r(2, 2));
    let t = pose.translation;
    [t.x as f32, t.y as f32, t.z as f32, rx as f32, ry as f32, rz as f32]
}

/// The rigid transform of one pose vector (the host-side twin of [`pose_vec_to_rt`]): a
/// [`Pose`] whose `transform_point` maps target-frame points into the source frame.
pub fn vec_to_pose(v: [f32; 6]) -> Pose {
    let [tx, ty, tz, rx, ry, rz] = v.map(f64::from);
    let r = DMat3::from_rotation_x(rx) * DMat3::from_rotation_y(ry) * DMat3::from_rotation_z(rz);
    Pose::new(DQuat::from_mat3(&r), DVec3::new(tx, ty, tz))
}

/// Pose vectors `[B, 6]` from rows of 6 numbers.
pub fn pose_vecs(rows: &[[f32; 6]], device: &Device) -> Tensor<2> {
    let data: Vec<f32> = rows.iter().flatten().copied().collect();
    Tensor::from_data(TensorData::new(data, [rows.len(), 6]), device)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_glam_rotation_and_round_trips() {
        let dev = Device::flex();
        let v = [0.3f32, -0.2, 1.1, 0.25, -0.4, 0.7];
        let (r, t) = pose_vec_to_rt(pose_vecs(&[v], &dev));
        let r = r.into_data().try_to_vec::<f32>().unwrap();
        let t = t.into_data().try_to_vec::<f32>().unwrap();
        let m = DMat3::from_rotation_x(0.25) * DMat3::from_rotation_y(-0.4) * DMat3::from_rotation_z(0.7);
        for row in 0..3 {
            for c in 0..3 {
                assert!((f64::from(r[row * 3 + c]) - m.col(c)[row]).abs() < 1e-5);
            }
        }
        assert_eq!(t, vec![0.3, -0.2, 1.1]);
        let pose = Pose::new(DQuat::from_mat3(&m), DVec3::new(0.3, -0.2, 1.1));
        let back = pose_to_vec(&pose);
        for (a, b) in back.iter().zip(v) {
            assert!((a - b).abs() < 1e-5, "{back:?}");
        }
        let host = vec_to_pose(v);
        let p = DVec3::new(0.7, -1.3, 2.9);
        // f32 inputs: agreement to single precision.
        assert!((host.transform_point(p) - pose.transform_point(p)).length() < 1e-6);
    }
}
