//! Stereo pairs: both ODS eyes rendered by either method and composited over the backdrop.

use super::background::Backdrop;
use super::ods_columns::{ColumnOptions, render_ods_columns};
use super::ods_fast::render_ods_fast;
use super::{Frame, RenderError, Scene};
use crate::camera::{OdsCamera, Pose};
use image::RgbImage;

/// How the ODS eyes are rendered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OdsMethod {
    /// One pass per eye, exact per-vertex ODS projection ([`super::ods_fast`]).
    #[default]
    Fast,
    /// One slit camera per column ([`super::ods_columns`]).
    Columns(ColumnOptions),
}

/// Left and right equirectangular eye images (sRGB).
#[derive(Debug, Clone, PartialEq)]
pub struct StereoPair {
    /// Left eye.
    pub left: RgbImage,
    /// Right eye.
    pub right: RgbImage,
}

/// Renders both eyes of `ods` (centred at the mesh's origin) with `method`, without backdrop.
pub fn render_eyes(scene: &Scene, ods: &OdsCamera, method: OdsMethod) -> Result<[Frame; 2], RenderError> {
    match method {
        OdsMethod::Fast => render_ods_fast(scene, ods, &Pose::IDENTITY),
        OdsMethod::Columns(opts) => render_ods_columns(scene, ods, &Pose::IDENTITY, &opts),
    }
}

/// Renders both eyes and fills uncovered pixels from `backdrop` (an ODS pixel's direction is its
/// equirectangular direction: at infinity the eye offset does not matter).
pub fn render_stereo(
    scene: &Scene,
    ods: &OdsCamera,
    method: OdsMethod,
    backdrop: &Backdrop,
) -> Result<StereoPair, RenderError> {
    let [left, right] = render_eyes(scene, ods, method)?;
    let eq = ods.equirect();
    let dir = |x: u32, y: u32| eq.direction(f64::from(x), f64::from(y));
    Ok(StereoPair { left: backdrop.composite(&left, dir), right: backdrop.composite(&right, dir) })
}
