//! Writing images, atomically (see [`crate::io::write_atomic`]).

use crate::io::{OutputError, write_atomic};
use image::{DynamicImage, ImageFormat, Rgb32FImage};
use std::path::Path;

/// Encodes `img` in `format` into `path`.
pub fn write_image(path: &Path, force: bool, img: &DynamicImage, format: ImageFormat) -> Result<(), OutputError> {
    write_atomic(path, force, |w| {
        let mut buf = std::io::Cursor::new(Vec::new());
        img.write_to(&mut buf, format).map_err(|e| e.to_string())?;
        w.write_all(buf.get_ref()).map_err(|e| e.to_string())
    })
}

/// Encodes `img` as PNG into `path` (8 or 16 bits per channel, as `img` holds).
pub fn write_png(path: &Path, force: bool, img: &DynamicImage) -> Result<(), OutputError> {
    write_image(path, force, img, ImageFormat::Png)
}

/// Writes an sRGB-encoded float image (values in `[0, 1]`, clamped) as an 8-bit PNG.
pub fn write_srgb_png(path: &Path, force: bool, img: &Rgb32FImage) -> Result<(), OutputError> {
    write_png(path, force, &srgb8(img))
}

/// The 8-bit image of an sRGB-encoded float image.
pub fn srgb8(img: &Rgb32FImage) -> DynamicImage {
    DynamicImage::ImageRgb8(DynamicImage::ImageRgb32F(img.clone()).to_rgb8())
}
