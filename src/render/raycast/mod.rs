//! An exact CPU ray caster for analytic scenes: the ground truth that mesh renderers and depth
//! pipelines are measured against.
//!
//! A scene is a list of [`Object`]s (a [`Shape`] with a procedural [`Texture`] in linear RGB),
//! viewed from any camera of [`crate::camera`]: panoramas with exact depth, ODS eyes and
//! posed pinhole views, antialiased with `k×k` rays per pixel. Visibility masks mark pixels
//! whose surface the panorama centre also sees, so comparisons can leave out disocclusions.

mod render;
mod scene;
mod shapes;
mod texture;

pub use scene::{AnalyticScene, DEFAULT_SUBSAMPLES, FLOOR_SCENE_CAMERA_HEIGHT_M, Hit, Object};
pub use shapes::Shape;
pub use texture::Texture;
