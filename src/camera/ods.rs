//! Omnidirectional stereo (ODS): one equirectangular image per eye, every column seen from an
//! eye on the viewing circle.
//!
//! Pixel `(x, y)` ↔ `(θ, φ)` exactly as [`Equirect`]. The ray of pixel `(x, y)` for eye sign
//! `s` (−1 left, +1 right) starts at `o = s·r(φ)·(cos θ, 0, −sin θ)` — the right vector of
//! the horizontal viewing direction `(sin θ, 0, cos θ)` — and runs along the equirectangular
//! direction `(cos φ sin θ, sin φ, cos φ cos θ)`.
//!
//! Near the poles every column's eye would look at the same point from a different place, so
//! the viewing-circle radius shrinks linearly to zero ("pole merge"):
//! `r(φ) = ipd/2 · clamp((to − |φ|)/(to − from), 0, 1)`, full stereo below `from`, none above
//! `to` (both elevations in degrees on the struct, radians in the formulas).

use super::{CameraError, Equirect, wrap_angle};
use glam::DVec3;

/// Typical adult interpupillary distance in metres (Dodgson 2004: mean 63–64 mm).
pub const DEFAULT_IPD_M: f64 = 0.064;
/// Default elevation where the pole merge starts: above 60° a seated viewer rarely looks, and
/// the stereo there is distorted by the head's roll anyway.
pub const DEFAULT_MERGE_FROM_DEG: f64 = 60.0;
/// Default elevation where stereo has vanished: 15° of ramp hides the transition.
pub const DEFAULT_MERGE_TO_DEG: f64 = 75.0;

/// Projection stops once the bracket on `r` is this narrow (scene units): far below any pixel
/// for scenes in metres (1e-4 px at 4096 columns and 1 cm distance is ~1e-9 m).
const RADIUS_TOL: f64 = 1e-14;
/// Upper bound on projection iterations: the bracket shrinks at least as fast as bisection
/// every other step, and `ipd/2 · 2⁻³²` (≈ 7e-12 m for 64 mm) is far below a pixel.
const MAX_PROJECT_STEPS: u32 = 64;

/// Which eye.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Eye {
    /// Left eye, at `−r` along the right vector.
    Left,
    /// Right eye, at `+r` along the right vector.
    Right,
}

impl Eye {
    /// −1 for the left eye, +1 for the right.
    pub fn sign(self) -> f64 {
        match self {
            Self::Left => -1.0,
            Self::Right => 1.0,
        }
    }
}

/// Why an ODS camera cannot be built.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum OdsError {
    /// Size problem.
    #[error(transparent)]
    Camera(#[from] CameraError),
    /// IPD must be finite and ≥ 0.
    #[error("interpupillary distance {0} must be finite and ≥ 0 (scene units, metres for metric depth)")]
    BadIpd(f64),
    /// The merge elevations must satisfy `0 ≤ from < to ≤ 90`.
    #[error("pole merge {from}°→{to}° must satisfy 0 ≤ from < to ≤ 90")]
    BadMerge {
        /// Elevation where the merge starts, degrees.
        from: f64,
        /// Elevation where stereo has vanished, degrees.
        to: f64,
    },
}

/// An equirectangular ODS camera for both eyes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdsCamera {
    /// Width in pixels (covers 2π).
    pub width: u32,
    /// Height in pixels (covers π).
    pub height: u32,
    /// Interpupillary distance (scene units): the viewing circle has radius `ipd/2`.
    pub ipd: f64,
    /// |Elevation| in degrees where the radius starts to shrink.
    pub merge_from_deg: f64,
    /// |Elevation| in degrees where the radius reaches zero.
    pub merge_to_deg: f64,
}

impl OdsCamera {
    /// An ODS camera; rejects empty sizes, negative or non-finite IPD and merge elevations
    /// outside `0 ≤ from < to ≤ 90`.
    ///
    /// ```
    /// use cylstereo::camera::{Eye, OdsCamera};
    /// let ods = OdsCamera::new(64, 32, 0.064, 60.0, 75.0).unwrap();
    /// let (o, d) = ods.ray(31.5, 15.5, Eye::Left); // looking forward (+Z) at the horizon
    /// assert!((o.x + 0.032).abs() < 1e-12 && (d.z - 1.0).abs() < 1e-12);
    /// ```
    pub fn new(width: u32, height: u32, ipd: f64, merge_from_deg: f64, merge_to_deg: f64) -> Result<Self, OdsError> {
        Equirect::new(width, height)?;
        if !(ipd.is_finite() && ipd >= 0.0) {
            return Err(OdsError::BadIpd(ipd));
        }
        let ok = merge_from_deg >= 0.0 && merge_from_deg < merge_to_deg && merge_to_deg <= 90.0;
        if !ok {
            return Err(OdsError::BadMerge { from: merge_from_deg, to: merge_to_deg });
        }
        Ok(Self { width, height, ipd, merge_from_deg, merge_to_deg })
    }

    /// An ODS camera with the default pole merge
    /// ([`DEFAULT_MERGE_FROM_DEG`]→[`DEFAULT_MERGE_TO_DEG`]).
    pub fn with_default_merge(width: u32, height: u32, ipd: f64) -> Result<Self, OdsError> {
        Self::new(width, height, ipd, DEFAULT_MERGE_FROM_DEG, DEFAULT_MERGE_TO_DEG)
    }

    /// The equirectangular pixel grid both eyes share.
    pub fn equirect(&self) -> Equirect {
        Equirect { width: self.width, height: self.height }
    }

    /// Viewing-circle radius at elevation `phi` (radians):
    /// `ipd/2 · clamp((to − |φ|)/(to − from), 0, 1)`.
    pub fn radius(&self, phi: f64) -> f64 {
        let (from, to) = (self.merge_from_deg.to_radians(), self.merge_to_deg.to_radians());
        0.5 * self.ipd * ((to - phi.abs()) / (to - from)).clamp(0.0, 1.0)
    }

    /// Ray `(origin, unit direction)` of pixel `(x, y)` for `eye`:
    /// `o = s·r(φ)·(cos θ, 0, −sin θ)`, `dir = (cos φ sin θ, sin φ, cos φ cos θ)`.
    pub fn ray(&self, x: f64, y: f64, eye: Eye) -> (DVec3, DVec3) {
        let e = self.equirect();
        let (theta, phi) = e.pixel_to_angles(x, y);
        let (s, c) = theta.sin_cos();
        let origin = DVec3::new(c, 0.0, -s) * (eye.sign() * self.radius(phi));
        (origin, e.direction(x, y))
    }

    /// The pixel whose ray for `eye` passes through `p` (exact inverse of [`Self::ray`]).
    ///
    /// With `ρ = √(pₓ² + p_z²)` and radius `r`, the ray meets `p` when
    /// `θ = atan2(pₓ, p_z) − s·asin(r/ρ)` and `tan φ = p_y / √(ρ² − r²)`. Because `r = r(φ)`,
    /// the radius is the root of `g(r) = r(φ(r)) − r` on `[0, min(ρ, ipd/2)]`; `|φ(r)|` grows
    /// with `r` and `r(φ)` falls with `|φ|`, so `g` is strictly decreasing and the root (the
    /// pixel) is unique. It is found by fixed-point steps `r ← r(φ(r))`, which contract fast
    /// away from the viewing circle (Lipschitz constant ≤ `ipd/2 / (to − from) · r / (2(ρ² − r²))`,
    /// about 0.01 at 0.5 m for a 64 mm IPD), kept inside a bisection bracket so that
    /// convergence is guaranteed even next to the circle.
    ///
    /// `None` for the origin, and for points on the horizon plane inside the viewing circle
    /// (no ray reaches them).
    pub fn project(&self, p: DVec3, eye: Eye) -> Option<(f64, f64)> {
        let e = self.equirect();
        let rho = p.x.hypot(p.z);
        if !(rho.is_finite() && p.y.is_finite()) || (rho == 0.0 && p.y == 0.0) {
            return None;
        }
        let phi_at = |r: f64| p.y.atan2((rho * rho - r * r).max(0.0).sqrt());
        let fixed_point = |r: f64| self.radius(phi_at(r));
        let (mut lo, mut hi) = (0.0, rho.min(0.5 * self.ipd));
        if fixed_point(hi) > hi {
            // g > 0 up to ρ: only a point on the horizon plane inside the circle, no ray meets it.
            return None;
        }
        let mut r = fixed_point(0.0).clamp(lo, hi);
        let mut last_step = f64::INFINITY;
        for _ in 0..MAX_PROJECT_STEPS {
            // `fixed_point` is non-increasing, so the root lies between r and fixed_point(r).
            let next = fixed_point(r);
            lo = lo.max(r.min(next));
            hi = hi.min(r.max(next));
            if hi - lo <= RADIUS_TOL {
                break;
            }
            // Keep fixed-point steps while each is at most half the previous one; otherwise
            // bisect. Either way the bracket keeps shrinking geometrically.
            let step = (next - r).abs();
            r = if step <= 0.5 * last_step { next.clamp(lo, hi) } else { 0.5 * (lo + hi) };
            last_step = step;
        }
        let r = 0.5 * (lo + hi);
        let phi = phi_at(r);
        let theta = if rho == 0.0 { 0.0 } else { p.x.atan2(p.z) - eye.sign() * (r / rho).asin() };
        Some(e.angles_to_pixel(wrap_angle(theta), phi))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn cam(ipd: f64) -> OdsCamera {
        OdsCamera::with_default_merge(512, 256, ipd).unwrap()
    }

    /// Column distance on the wrapped circle of `w` columns.
    fn dx(a: f64, b: f64, w: u32) -> f64 {
        let d = (a - b).rem_euclid(f64::from(w));
        d.min(f64::from(w) - d)
    }

    #[test]
    fn rejects_bad_parameters() {
        assert_eq!(OdsCamera::new(8, 4, -0.1, 60.0, 75.0), Err(OdsError::BadIpd(-0.1)));
        assert!(matches!(OdsCamera::new(8, 4, f64::NAN, 60.0, 75.0), Err(OdsError::BadIpd(_))));
        assert!(matches!(OdsCamera::new(8, 4, 0.06, 75.0, 75.0), Err(OdsError::BadMerge { .. })));
        assert!(matches!(OdsCamera::new(8, 4, 0.06, 60.0, 91.0), Err(OdsError::BadMerge { .. })));
        assert!(matches!(OdsCamera::new(0, 4, 0.06, 60.0, 75.0), Err(OdsError::Camera(_))));
    }

    #[test]
    fn radius_ramps_between_merge_elevations() {
        let c = cam(0.064);
        assert_eq!(c.radius(0.0), 0.032);
        assert_eq!(c.radius(-60f64.to_radians()), 0.032);
        assert!((c.radius(67.5f64.to_radians()) - 0.016).abs() < 1e-12);
        assert_eq!(c.radius(-80f64.to_radians()), 0.0);
    }

    #[test]
    fn eyes_sit_on_the_right_vector() {
        let c = cam(0.064);
        // Column of θ = +90° looks along +X; its right vector is −Z.
        let x = c.equirect().angles_to_pixel(std::f64::consts::FRAC_PI_2, 0.0).0;
        let (o, d) = c.ray(x, 127.5, Eye::Right);
        assert!((d - DVec3::X).length() < 1e-9);
        assert!((o - DVec3::new(0.0, 0.0, -0.032)).length() < 1e-9);
        let (o, _) = c.ray(x, 127.5, Eye::Left);
        assert!((o - DVec3::new(0.0, 0.0, 0.032)).length() < 1e-9);
    }

    #[test]
    fn right_eye_sees_near_points_further_left() {
        // Parallax: a point straight ahead lies to the left of the right eye's forward column.
        let c = cam(0.064);
        let (xr, _) = c.project(DVec3::new(0.0, 0.0, 1.0), Eye::Right).unwrap();
        let (xl, _) = c.project(DVec3::new(0.0, 0.0, 1.0), Eye::Left).unwrap();
        assert!(xr < 255.5 && xl > 255.5, "{xl} {xr}");
    }

    #[test]
    fn unreachable_and_pole_points() {
        let c = cam(0.064);
        assert!(c.project(DVec3::ZERO, Eye::Left).is_none());
        // Inside the viewing circle on the horizon: no ray passes there.
        assert!(c.project(DVec3::new(0.01, 0.0, 0.0), Eye::Left).is_none());
        // Inside the circle but above: seen steeply upwards, where the radius has merged.
        let (_, y) = c.project(DVec3::new(0.01, -1.0, 0.0), Eye::Left).unwrap();
        let phi = c.equirect().y_to_phi(y);
        assert!(phi < -c.merge_to_deg.to_radians());
        // On the axis: the pole row's edge.
        let (_, y) = c.project(DVec3::new(0.0, 2.0, 0.0), Eye::Right).unwrap();
        assert!((y - 255.5).abs() < 1e-9);
    }

    proptest! {
        #[test]
        fn project_inverts_ray(
            x in 0.0f64..512.0, y in -0.49f64..255.49, t in 0.001f64..50.0,
            ipd in 0.0f64..0.2, right in any::<bool>(),
        ) {
            let c = cam(ipd);
            let eye = if right { Eye::Right } else { Eye::Left };
            let (o, d) = c.ray(x, y, eye);
            let p = o + d * t;
            let (px, py) = c.project(p, eye).unwrap();
            prop_assert!(dx(px, x, 512) < 1e-4 && (py - y).abs() < 1e-4,
                "({x}, {y}) -> {p} -> ({px}, {py})");
        }

        #[test]
        fn zero_ipd_is_equirect(x in 0.0f64..512.0, y in -0.49f64..255.49, t in 0.01f64..100.0) {
            let c = cam(0.0);
            let e = c.equirect();
            let (o, d) = c.ray(x, y, Eye::Left);
            prop_assert_eq!(o, DVec3::ZERO);
            prop_assert!((d - e.direction(x, y)).length() < 1e-15);
            let (px, py) = c.project(d * t, Eye::Right).unwrap();
            let (ex, ey) = e.project(d * t).unwrap();
            prop_assert!(dx(px, ex, 512) < 1e-9 && (py - ey).abs() < 1e-9);
        }
    }
}
