//! Rigid poses: `p_parent = R·p_child + t`.
//!
//! A camera pose maps camera-frame points into the world (camera-to-world), as in the TUM
//! trajectory format. Euler angles follow the camera frame (X right, Y down, Z forward); see
//! [`Pose::from_yaw_pitch_roll`].

use glam::{DMat3, DQuat, DVec3};

/// A rigid transform `p ↦ R·p + t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Rotation `R`.
    pub rotation: DQuat,
    /// Translation `t` (scene units).
    pub translation: DVec3,
}

impl Default for Pose {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Pose {
    /// The identity transform.
    pub const IDENTITY: Self = Self { rotation: DQuat::IDENTITY, translation: DVec3::ZERO };

    /// A pose from rotation and translation.
    pub fn new(rotation: DQuat, translation: DVec3) -> Self {
        Self { rotation: rotation.normalize(), translation }
    }

    /// Camera orientation from yaw, pitch and roll in radians, composed `R = R_yaw·R_pitch·R_roll`:
    /// * yaw about +Y (down): positive yaw turns the forward axis +Z towards +X (to the right);
    /// * pitch about +X (right): positive pitch tilts +Z towards −Y (up);
    /// * roll about +Z (forward): positive roll turns +X towards +Y (clockwise as seen by the camera).
    ///
    /// ```
    /// use cylstereo::camera::Pose;
    /// use glam::DVec3;
    /// let p = Pose::from_yaw_pitch_roll(std::f64::consts::FRAC_PI_2, 0.0, 0.0, DVec3::ZERO);
    /// assert!((p.transform_vector(DVec3::Z) - DVec3::X).length() < 1e-12);
    /// let up = Pose::from_yaw_pitch_roll(0.0, 0.3, 0.0, DVec3::ZERO).transform_vector(DVec3::Z);
    /// assert!(up.y < 0.0);
    /// ```
    pub fn from_yaw_pitch_roll(yaw: f64, pitch: f64, roll: f64, translation: DVec3) -> Self {
        let r = DQuat::from_axis_angle(DVec3::Y, yaw)
            * DQuat::from_axis_angle(DVec3::X, pitch)
            * DQuat::from_axis_angle(DVec3::Z, roll);
        Self::new(r, translation)
    }

    /// `R·p + t`.
    pub fn transform_point(&self, p: DVec3) -> DVec3 {
        self.rotation * p + self.translation
    }

    /// `R·v`.
    pub fn transform_vector(&self, v: DVec3) -> DVec3 {
        self.rotation * v
    }

    /// The inverse transform `p ↦ Rᵀ(p − t)`.
    pub fn inverse(&self) -> Self {
        let r = self.rotation.conjugate();
        Self { rotation: r, translation: -(r * self.translation) }
    }

    /// Composition `self ∘ other`: first `other`, then `self`.
    pub fn compose(&self, other: &Self) -> Self {
        Self::new(self.rotation * other.rotation, self.transform_point(other.translation))
    }

    /// Rotation matrix `R`.
    pub fn rotation_matrix(&self) -> DMat3 {
        DMat3::from_quat(self.rotation)
    }

    /// Pose relative to `reference`: maps points of this frame into `reference`'s frame,
    /// `reference⁻¹ ∘ self` (both camera-to-world).
    pub fn relative_to(&self, reference: &Self) -> Self {
        reference.inverse().compose(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_composes_to_identity() {
        let p = Pose::from_yaw_pitch_roll(0.3, -0.2, 0.1, DVec3::new(1.0, 2.0, -3.0));
        let q = p.compose(&p.inverse());
        assert!(q.translation.length() < 1e-12);
        assert!(q.rotation.angle_between(DQuat::IDENTITY) < 1e-9);
    }

    #[test]
    fn roll_turns_right_towards_down() {
        let p = Pose::from_yaw_pitch_roll(0.0, 0.0, 0.2, DVec3::ZERO);
        assert!(p.transform_vector(DVec3::X).y > 0.0);
    }
}
