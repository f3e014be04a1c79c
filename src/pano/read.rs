//! Reading panoramas: JPEG, PNG (8/16-bit), OpenEXR and Radiance HDR.
//!
//! The format is found from the file's contents, not its name. Float sources (EXR, HDR) are
//! kept scene-linear in [`Panorama::linear`] and tone-mapped with
//! [`reinhard_tonemap`](super::reinhard_tonemap) for [`Panorama::image`]. JPEGs are decoded
//! strictly ([`super::decode_jpeg_strict`]): a truncated or corrupt one is refused.

use super::decode::{damaged, decode_jpeg_strict};
use super::{Panorama, reinhard_tonemap};
use crate::camera::{PanoCamera, ProjectionKind};
use crate::io::{BudgetError, MemoryBudget};
use image::{DynamicImage, ImageDecoder};
use std::path::{Path, PathBuf};

/// A 2:1 image within this relative tolerance is taken as equirectangular (cameras crop or pad
/// by a few pixels, e.g. 5376×2688 vs 5376×2690).
const EQUIRECT_ASPECT_TOLERANCE: f64 = 0.01;
/// Bytes per pixel while decoding: the decoder's RGBA32F buffer (16), our linear copy (12) and the
/// tone-mapped copy (12).
const DECODE_BYTES_PER_PIXEL: u64 = 40;

/// Errors reading a panorama.
#[derive(Debug, thiserror::Error)]
pub enum PanoError {
    /// The file could not be opened.
    #[error("{}: cannot open", path.display())]
    Open {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The contents are not a readable image.
    #[error("{}: cannot decode image ({message}); is the file corrupt or truncated?", path.display())]
    Decode {
        /// The file.
        path: PathBuf,
        /// What the decoder said.
        message: String,
    },
    /// The aspect ratio rules out an equirectangular panorama and no projection was given.
    #[error(
        "{}: a {width}x{height} image (aspect {aspect:.3}:1) cannot be a 360° equirectangular \
         panorama, which is 2:1; if it is a cylindrical panorama pass --projection cylinder \
         (and --h-max, tan of its half vertical field of view)",
        path.display()
    )]
    Aspect {
        /// The file.
        path: PathBuf,
        /// Width.
        width: u32,
        /// Height.
        height: u32,
        /// `width/height`.
        aspect: f64,
    },
    /// The decoder reported damage it could paper over (e.g. a JPEG cut off early, which
    /// would otherwise decode with its missing part filled grey).
    #[error(
        "{}: {message}; refusing to use it (pass --allow-truncated to accept it anyway)",
        path.display()
    )]
    Damaged {
        /// The file.
        path: PathBuf,
        /// What the strict decoder said.
        message: String,
    },
    /// Too big for the memory budget.
    #[error(transparent)]
    Budget(#[from] BudgetError),
    /// The projection parameters are impossible.
    #[error("{}", path.display())]
    Camera {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: crate::camera::CameraError,
    },
}

/// How to read a panorama.
#[derive(Debug, Clone, Copy, Default)]
pub struct ReadOptions {
    /// The projection, if the user said; otherwise it is inferred from the aspect ratio.
    pub projection: Option<ProjectionKind>,
    /// Refuse images that would need more memory than this.
    pub budget: MemoryBudget,
    /// Accept a damaged (truncated or corrupt) image as the lenient decoder fills it, with a
    /// warning on stderr, instead of refusing it with [`PanoError::Damaged`].
    pub allow_truncated: bool,
}

/// The projection of a `width×height` image: `given` if set, else equirectangular when the
/// aspect ratio is 2:1 (±1 %), else an [`PanoError::Aspect`] error naming `path`.
pub fn detect_projection(
    path: &Path,
    width: u32,
    height: u32,
    given: Option<ProjectionKind>,
) -> Result<ProjectionKind, PanoError> {
    if let Some(kind) = given {
        return Ok(kind);
    }
    let aspect = f64::from(width) / f64::from(height.max(1));
    if (aspect / 2.0 - 1.0).abs() <= EQUIRECT_ASPECT_TOLERANCE {
        Ok(ProjectionKind::Equirect)
    } else {
        Err(PanoError::Aspect { path: path.to_owned(), width, height, aspect })
    }
}

/// Reads and decodes a panorama, checking the memory budget before decoding pixels.
pub fn read_panorama(path: &Path, opts: &ReadOptions) -> Result<Panorama, PanoError> {
    let decode_err = |message: String| PanoError::Decode { path: path.to_owned(), message };
    let reader = image::ImageReader::open(path)
        .map_err(|source| PanoError::Open { path: path.to_owned(), source })?
        .with_guessed_format()
        .map_err(|source| PanoError::Open { path: path.to_owned(), source })?;
    if reader.format().is_none() {
        return Err(decode_err("not a JPEG, PNG, EXR or Radiance HDR file".into()));
    }
    let reader_is_jpeg = reader.format() == Some(image::ImageFormat::Jpeg);
    let mut decoder = reader.into_decoder().map_err(|e| decode_err(e.to_string()))?;
    let (width, height) = decoder.dimensions();
    if width == 0 || height == 0 {
        return Err(decode_err(format!("image is {width}x{height}")));
    }
    opts.budget.check(
        path,
        &format!("decoding a {width}x{height} image"),
        u64::from(width) * u64::from(height),
        DECODE_BYTES_PER_PIXEL,
    )?;
    let kind = detect_projection(path, width, height, opts.projection)?;
    let mut limits = image::Limits::default();
    limits.max_alloc = Some(opts.budget.bytes);
    decoder.set_limits(limits).map_err(|e| decode_err(e.to_string()))?;
    let is_float = matches!(decoder.color_type(), image::ColorType::Rgb32F | image::ColorType::Rgba32F);
    let img = if reader_is_jpeg {
        let bytes = std::fs::read(path).map_err(|source| PanoError::Open { path: path.to_owned(), source })?;
        match decode_jpeg_strict(&bytes) {
            Ok(img) => img,
            Err(problem) if opts.allow_truncated => {
                // The user asked for damaged files to be used; say so where they will see it.
                eprintln!("warning: {}: {}; using it anyway (--allow-truncated)", path.display(), damaged(problem));
                DynamicImage::from_decoder(decoder).map_err(|e| decode_err(e.to_string()))?
            }
            Err(problem) => return Err(PanoError::Damaged { path: path.to_owned(), message: damaged(problem) }),
        }
    } else {
        DynamicImage::from_decoder(decoder).map_err(|e| decode_err(e.to_string()))?
    };
    let camera =
        PanoCamera::new(kind, width, height).map_err(|source| PanoError::Camera { path: path.to_owned(), source })?;
    let (image, linear) = if is_float {
        let linear = img.to_rgb32f();
        (reinhard_tonemap(&linear), Some(linear))
    } else {
        (img.to_rgb32f(), None)
    };
    Ok(Panorama { camera, image, linear, source: path.to_owned() })
}
