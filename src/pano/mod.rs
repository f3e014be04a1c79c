//! Panoramas and depth maps: reading, tone mapping, sampling and reprojection.
//!
//! Colour is held as `image::Rgb32FImage`. [`Panorama::image`] is display-referred sRGB-encoded
//! in `[0, 1]` (what the network and vertex colours use); for HDR/EXR sources
//! [`Panorama::linear`] also keeps the scene-linear radiance.

mod decode;
mod depth;
mod depth_io;
pub mod ffmpeg;
mod read;
mod resample;
mod sample;
mod size;
mod tonemap;
mod write;

pub use decode::{damaged, decode_jpeg_strict, is_jpeg, open_image_strict};
pub use depth::{DepthError, DepthMap};
pub use depth_io::{
    DEPTH_PNG_SCALE, DepthReadError, depth_preview, read_depth, read_depth_exr, read_depth_png16, write_depth_exr,
    write_depth_png16, write_depth_preview,
};
pub use read::{PanoError, ReadOptions, detect_projection, read_panorama};
pub use resample::{Interp, resample_depth, resample_rgb};
pub use sample::{sample_bilinear, sample_nearest};
pub use size::{SizeError, parse_size};
pub use tonemap::{linear_to_srgb, reinhard_tonemap, srgb_to_linear};
pub use write::{srgb8, write_image, write_png, write_srgb_png};

use crate::camera::PanoCamera;
use image::Rgb32FImage;
use std::path::PathBuf;

/// A loaded panorama: pixels plus the camera that explains them.
#[derive(Debug, Clone)]
pub struct Panorama {
    /// Projection and size.
    pub camera: PanoCamera,
    /// sRGB-encoded colour in `[0, 1]` (tone-mapped for HDR sources).
    pub image: Rgb32FImage,
    /// Scene-linear colour for HDR/EXR sources, `None` for 8/16-bit sources.
    pub linear: Option<Rgb32FImage>,
    /// Where it came from, for messages.
    pub source: PathBuf,
}

impl Panorama {
    /// Wraps an sRGB image already in memory (no HDR data).
    pub fn from_srgb(camera: PanoCamera, image: Rgb32FImage) -> Self {
        Self { camera, image, linear: None, source: PathBuf::from("<memory>") }
    }

    /// `(width, height)`.
    pub fn size(&self) -> (u32, u32) {
        self.image.dimensions()
    }

    /// The panorama reprojected to `camera` (bilinear, wrapping in longitude). Rows of the
    /// target that the source does not cover are black.
    pub fn reprojected(&self, camera: PanoCamera) -> Self {
        Self {
            camera,
            image: resample_rgb(&self.image, &self.camera, &camera, Interp::Bilinear),
            linear: self.linear.as_ref().map(|l| resample_rgb(l, &self.camera, &camera, Interp::Bilinear)),
            source: self.source.clone(),
        }
    }
}
