//! Stereo files that VR players and photo apps recognise as 360° content.
//!
//! - `NAME_360_TB.jpg`: over-under, left eye on top, each eye a 2:1 equirectangular panorama,
//!   so the picture is square; `NAME_360_LR.jpg`: side by side, left eye on the left (4:1). The
//!   `_360_TB` / `_360_LR` filename markers are the public convention that Meta Quest's media
//!   player, Skybox VR, DeoVR and others use to pick the projection and stereo layout.
//! - `NAME.vr.jpg`: a Cardboard Camera VR photo (see [`super::xmp`]): the left eye as the image,
//!   the right eye in its XMP; Google Photos and other Photo Sphere viewers show the left eye as
//!   a 360° photo.
//! - Every equirectangular JPEG carries Photo Sphere XMP (`GPano`). In the stereo layouts it
//!   says `UsePanoramaViewer=False`: a mono panorama viewer would wrap both eyes round one
//!   sphere, while stereo players go by the filename marker.
//!
//! JPEGs are baseline with 4:4:4 chroma (no subsampling: `image`'s encoder samples every
//! component 1×1) and the IJG quantisation tables scaled to `quality` (1–100; default
//! [`DEFAULT_JPEG_QUALITY`]).

use super::xmp::{PhotoSphere, cardboard_segments, insert_app1, photo_sphere_segment};
use crate::io::{OutputError, write_atomic};
use crate::pano::write_png;
use image::RgbImage;
use std::path::Path;

/// Default JPEG quality of the headset files.
pub const DEFAULT_JPEG_QUALITY: u8 = 95;

/// Stereo layout of a two-eye image.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StereoLayout {
    /// Left eye on top (`_360_TB`).
    OverUnder,
    /// Left eye on the left (`_360_LR`).
    SideBySide,
}

impl StereoLayout {
    /// The filename marker players key on.
    pub fn marker(self) -> &'static str {
        match self {
            Self::OverUnder => "_360_TB",
            Self::SideBySide => "_360_LR",
        }
    }
}

/// File format of the stereo layouts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LayoutFormat {
    /// Baseline JPEG, 4:4:4, at this quality (1–100), with GPano XMP.
    Jpeg(u8),
    /// Lossless PNG (no XMP).
    Png,
}

impl LayoutFormat {
    /// The file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Self::Jpeg(_) => "jpg",
            Self::Png => "png",
        }
    }
}

/// `NAME_360_TB.jpg` and the like.
pub fn stereo_file_name(name: &str, layout: StereoLayout, format: LayoutFormat) -> String {
    format!("{name}{}.{}", layout.marker(), format.extension())
}

/// `NAME.vr.jpg`, the Cardboard Camera VR photo.
pub fn vr_file_name(name: &str) -> String {
    format!("{name}.vr.jpg")
}

/// Baseline JPEG bytes of `img` at `quality` (clamped to 1–100), 4:4:4.
pub fn encode_jpeg(img: &RgbImage, quality: u8) -> Result<Vec<u8>, String> {
    let mut buf = std::io::Cursor::new(Vec::new());
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut buf, quality.clamp(1, 100))
        .encode_image(img)
        .map_err(|e| e.to_string())?;
    Ok(buf.into_inner())
}

/// JPEG bytes of an equirectangular panorama with Photo Sphere XMP `sphere`.
pub fn encode_photo_sphere(img: &RgbImage, quality: u8, sphere: &PhotoSphere) -> Result<Vec<u8>, String> {
    let jpeg = encode_jpeg(img, quality)?;
    let seg = photo_sphere_segment(sphere).map_err(|e| e.to_string())?;
    insert_app1(&jpeg, &[seg]).map_err(|e| e.to_string())
}

/// Writes `img`, a two-eye layout (over-under or side by side), to `path` in `format`,
/// atomically.
pub fn write_stereo_layout(path: &Path, img: &RgbImage, format: LayoutFormat, force: bool) -> Result<(), OutputError> {
    let LayoutFormat::Jpeg(quality) = format else {
        return write_png(path, force, &image::DynamicImage::ImageRgb8(img.clone()));
    };
    let (w, h) = img.dimensions();
    let sphere = PhotoSphere { use_panorama_viewer: false, ..PhotoSphere::full(w, h) };
    let bytes = encode_photo_sphere(img, quality, &sphere)
        .map_err(|message| OutputError::Encode { path: path.to_owned(), message })?;
    write_atomic(path, force, |w| w.write_all(&bytes).map_err(|e| e.to_string()))
}

/// Writes a Cardboard Camera VR photo of the equally sized `left` and `right` eyes to `path`:
/// the left eye is the image, the right eye (a JPEG with its own GPano) is in the XMP.
pub fn write_cardboard_vr(
    path: &Path,
    left: &RgbImage,
    right: &RgbImage,
    quality: u8,
    force: bool,
) -> Result<(), OutputError> {
    let encode_err = |message: String| OutputError::Encode { path: path.to_owned(), message };
    if left.dimensions() != right.dimensions() {
        return Err(encode_err(format!(
            "the eyes differ in size ({:?} and {:?})",
            left.dimensions(),
            right.dimensions()
        )));
    }
    let sphere = PhotoSphere::full(left.width(), left.height());
    let right_jpeg = encode_photo_sphere(right, quality, &sphere).map_err(encode_err)?;
    let segments = cardboard_segments(&sphere, &right_jpeg).map_err(|e| encode_err(e.to_string()))?;
    let bytes = insert_app1(&encode_jpeg(left, quality).map_err(encode_err)?, &segments)
        .map_err(|e| encode_err(e.to_string()))?;
    write_atomic(path, force, |w| w.write_all(&bytes).map_err(|e| e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sampling factors (h, v) of each component in the SOF0 frame header.
    fn sampling(jpeg: &[u8]) -> Vec<(u8, u8)> {
        let at = jpeg.windows(2).position(|w| w == [0xFF, 0xC0]).expect("baseline SOF0");
        let n = usize::from(jpeg[at + 9]);
        (0..n).map(|i| jpeg[at + 11 + 3 * i]).map(|f| (f >> 4, f & 15)).collect()
    }

    #[test]
    fn names_carry_the_player_markers() {
        assert_eq!(stereo_file_name("venice", StereoLayout::OverUnder, LayoutFormat::Jpeg(95)), "venice_360_TB.jpg");
        assert_eq!(stereo_file_name("a.b", StereoLayout::SideBySide, LayoutFormat::Png), "a.b_360_LR.png");
        assert_eq!(vr_file_name("venice"), "venice.vr.jpg");
    }

    #[test]
    fn jpegs_are_4_4_4() {
        let img = RgbImage::from_fn(32, 16, |x, y| image::Rgb([x as u8 * 8, y as u8 * 16, 128]));
        assert_eq!(sampling(&encode_jpeg(&img, 95).unwrap()), vec![(1, 1); 3]);
    }

    #[test]
    fn eyes_of_different_sizes_are_an_error_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.vr.jpg");
        let err = write_cardboard_vr(&path, &RgbImage::new(8, 4), &RgbImage::new(4, 2), 95, false).unwrap_err();
        assert!(err.to_string().contains("x.vr.jpg") && err.to_string().contains("differ in size"), "{err}");
        assert!(!path.exists());
    }
}
