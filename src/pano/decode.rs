//! Strict image decoding: damage the decoder would paper over is reported, not hidden.
//!
//! `image`'s JPEG decoder (zune-jpeg in lenient mode) fills whatever a truncated or corrupt file
//! lacks with grey and reports success, so a half-copied photo would silently become a grey
//! panorama. JPEGs are therefore decoded here with zune-jpeg in strict mode, which refuses
//! premature ends, markers inside the entropy-coded data and bad Huffman codes. PNG, OpenEXR and
//! Radiance HDR already fail on truncation in `image`, so they go through it unchanged.

use image::{DynamicImage, RgbImage};
use std::path::Path;
use zune_core::bytestream::ZCursor;
use zune_core::colorspace::ColorSpace;
use zune_core::options::DecoderOptions;

/// Whether `bytes` start like a JPEG (SOI marker followed by another marker).
pub fn is_jpeg(bytes: &[u8]) -> bool {
    bytes.starts_with(&[0xFF, 0xD8, 0xFF])
}

/// Decodes a JPEG strictly to 8-bit RGB; `Err` holds the decoder's description of the damage.
pub fn decode_jpeg_strict(bytes: &[u8]) -> Result<DynamicImage, String> {
    let options = DecoderOptions::default()
        .set_strict_mode(true)
        .set_max_width(usize::from(u16::MAX))
        .set_max_height(usize::from(u16::MAX))
        // Every input colour space converts to RGB (what the panorama and textures hold).
        .jpeg_set_out_colorspace(ColorSpace::RGB);
    let mut decoder = zune_jpeg::JpegDecoder::new_with_options(ZCursor::new(bytes), options);
    let pixels = decoder.decode().map_err(|e| format!("{e:?}"))?;
    let (w, h) = decoder.dimensions().ok_or("no image header")?;
    let img = RgbImage::from_raw(w as u32, h as u32, pixels)
        .ok_or_else(|| format!("decoder returned the wrong number of pixels for {w}x{h}"))?;
    Ok(DynamicImage::ImageRgb8(img))
}

/// Opens an image file (any format `image` reads), decoding JPEGs strictly; `Err` is the
/// problem in words, for the caller to wrap with the file's name.
pub fn open_image_strict(path: &Path) -> Result<DynamicImage, String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    if is_jpeg(&bytes) {
        return decode_jpeg_strict(&bytes).map_err(damaged);
    }
    image::load_from_memory(&bytes).map_err(|e| e.to_string())
}

/// The message for a strict decoder's complaint.
pub fn damaged(problem: String) -> String {
    format!("damaged JPEG data ({problem}): the file is truncated or corrupt")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn jpeg() -> Vec<u8> {
        let img = RgbImage::from_fn(96, 48, |x, y| image::Rgb([(x * 2) as u8, (y * 5) as u8, (x ^ y) as u8]));
        let mut buf = std::io::Cursor::new(Vec::new());
        img.write_to(&mut buf, image::ImageFormat::Jpeg).unwrap();
        buf.into_inner()
    }

    #[test]
    fn intact_jpeg_decodes_like_image_does() {
        let bytes = jpeg();
        let ours = decode_jpeg_strict(&bytes).unwrap().to_rgb8();
        let theirs = image::load_from_memory(&bytes).unwrap().to_rgb8();
        assert_eq!(ours.dimensions(), (96, 48));
        assert_eq!(ours.as_raw(), theirs.as_raw());
    }

    #[test]
    fn truncated_jpeg_is_refused() {
        let bytes = jpeg();
        // `image` accepts the cut file (grey fill); the strict decoder must not.
        let cut = &bytes[..bytes.len() * 2 / 3];
        assert!(image::load_from_memory(cut).is_ok());
        assert!(decode_jpeg_strict(cut).is_err());
    }
}
