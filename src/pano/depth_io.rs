//! Depth map files.
//!
//! * **EXR**: float32, one channel named `Z` holding `d` (distance from the vertical axis, scene
//!   units), `NaN` where unknown. Readers also accept a single channel of any name.
//! * **16-bit PNG**: `value = round(d · 256)` (the KITTI convention), `0` = unknown; depths above
//!   `65535/256 ≈ 256` units saturate.
//! * **Preview PNG**: 8-bit RGB, inverse depth mapped through the Turbo colour map between its
//!   2nd and 98th percentiles (near = red, far = blue), unknown pixels black.

use super::DepthMap;
use super::write_png;
use crate::io::{MemoryBudget, OutputError, write_atomic};
use exr::prelude::traits::*;
use exr::prelude::{AnyChannel, AnyChannels, Encoding, FlatSamples, Image, Layer, LayerAttributes, MetaData, SmallVec};
use std::path::Path;

/// Scale of the 16-bit PNG encoding: `value = round(d · DEPTH_PNG_SCALE)`.
pub const DEPTH_PNG_SCALE: f32 = 256.0;
/// The preview's colour range ignores this fraction of the darkest and brightest pixels, so a
/// few outliers do not flatten the picture.
const PREVIEW_CLIP: f64 = 0.02;

/// Errors reading a depth file.
#[derive(Debug, thiserror::Error)]
pub enum DepthReadError {
    /// Could not open or decode.
    #[error("{}: cannot read depth: {message}", path.display())]
    Decode {
        /// The file.
        path: std::path::PathBuf,
        /// What went wrong.
        message: String,
    },
    /// Too large for the budget.
    #[error(transparent)]
    Budget(#[from] crate::io::BudgetError),
}

fn decode_err(path: &Path, message: impl std::fmt::Display) -> DepthReadError {
    DepthReadError::Decode { path: path.to_owned(), message: message.to_string() }
}

/// Reads a depth map, choosing the format by extension (`.exr` or `.png`).
pub fn read_depth(path: &Path, budget: MemoryBudget) -> Result<DepthMap, DepthReadError> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("exr") => read_depth_exr(path, budget),
        Some("png") => read_depth_png16(path, budget),
        _ => Err(decode_err(path, "unknown depth format: use a .exr (float32) or 16-bit .png file")),
    }
}

/// Reads a single-channel float EXR depth map.
pub fn read_depth_exr(path: &Path, budget: MemoryBudget) -> Result<DepthMap, DepthReadError> {
    let meta = MetaData::read_from_file(path, false).map_err(|e| decode_err(path, e))?;
    let header = meta.headers.first().ok_or_else(|| decode_err(path, "no image layer"))?;
    let size = header.layer_size;
    let channels = header.channels.list.len() as u64;
    budget.check(path, "the depth map", (size.0 * size.1) as u64, 4 * channels.max(1) + 4)?;
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .map_err(|e| decode_err(path, e))?;
    let list = &image.layer_data.channel_data.list;
    let channel = list
        .iter()
        .find(|c| c.name.eq("Z"))
        .or_else(|| if list.len() == 1 { list.first() } else { None })
        .ok_or_else(|| decode_err(path, "no depth channel (expected one named Z, or a single channel)"))?;
    let (w, h) = (image.layer_data.size.0, image.layer_data.size.1);
    let data: Vec<f32> = channel.sample_data.values_as_f32().collect();
    if data.len() != w * h || w == 0 || h == 0 {
        return Err(decode_err(path, "channel size does not match the layer size"));
    }
    Ok(DepthMap { width: w as u32, height: h as u32, data })
}

/// Writes `depth` as a float32 EXR with one channel `Z` (atomic; `force` allows overwriting).
pub fn write_depth_exr(path: &Path, depth: &DepthMap, force: bool) -> Result<(), OutputError> {
    write_atomic(path, force, |w| {
        let channel = AnyChannel::new("Z", FlatSamples::F32(depth.data.clone()));
        let layer = Layer::new(
            (depth.width as usize, depth.height as usize),
            LayerAttributes::named("depth"),
            // ZIP: float depth barely compresses with run-length encoding.
            Encoding::SMALL_LOSSLESS,
            AnyChannels::sort(SmallVec::from_vec(vec![channel])),
        );
        let mut buf = std::io::Cursor::new(Vec::new());
        Image::from_layer(layer).write().to_buffered(&mut buf).map_err(|e| e.to_string())?;
        w.write_all(buf.get_ref()).map_err(|e| e.to_string())
    })
}

/// Reads a 16-bit grayscale PNG depth map (`d = value / 256`, `0` → NaN).
pub fn read_depth_png16(path: &Path, budget: MemoryBudget) -> Result<DepthMap, DepthReadError> {
    let reader = image::ImageReader::open(path).map_err(|e| decode_err(path, e))?;
    let (w, h) = reader.into_dimensions().map_err(|e| decode_err(path, e))?;
    budget.check(path, "the depth map", u64::from(w) * u64::from(h), 8)?;
    let img = image::open(path).map_err(|e| decode_err(path, e))?;
    let image::DynamicImage::ImageLuma16(gray) = img else {
        return Err(decode_err(path, format!("expected a 16-bit grayscale PNG depth map, found {:?}", img.color())));
    };
    let data = gray.as_raw().iter().map(|&v| if v == 0 { f32::NAN } else { f32::from(v) / DEPTH_PNG_SCALE }).collect();
    Ok(DepthMap { width: w, height: h, data })
}

/// Writes `depth` as a 16-bit PNG (`value = round(d · 256)`, saturating; unknown → 0).
pub fn write_depth_png16(path: &Path, depth: &DepthMap, force: bool) -> Result<(), OutputError> {
    let raw: Vec<u16> = depth
        .data
        .iter()
        .map(|&d| if d.is_finite() && d > 0.0 { (d * DEPTH_PNG_SCALE).round().clamp(1.0, 65535.0) as u16 } else { 0 })
        .collect();
    let img = image::ImageBuffer::<image::Luma<u16>, _>::from_raw(depth.width, depth.height, raw)
        .expect("buffer length matches the map");
    write_png(path, force, &image::DynamicImage::ImageLuma16(img))
}

/// Writes a colour-mapped preview of `depth` (Turbo colour map of inverse depth).
pub fn write_depth_preview(path: &Path, depth: &DepthMap, force: bool) -> Result<(), OutputError> {
    let img = depth_preview(depth);
    write_png(path, force, &image::DynamicImage::ImageRgb8(img))
}

/// The preview image: Turbo colour map of `1/d` normalised between the 2nd and 98th
/// percentiles of the middle half of the rows (the view around the horizon: on a whole-sphere
/// map the floor under the camera has `d → 0` and would otherwise take the whole range).
pub fn depth_preview(depth: &DepthMap) -> image::RgbImage {
    let (w, h) = (depth.width as usize, depth.height as usize);
    let middle = &depth.data[(h / 4) * w..(h - h / 4) * w];
    let mut inv: Vec<f32> = middle.iter().filter(|d| d.is_finite() && **d > 0.0).map(|d| 1.0 / d).collect();
    let (lo, hi) = if inv.is_empty() {
        (0.0, 1.0)
    } else {
        let n = inv.len() - 1;
        let lo = *inv.select_nth_unstable_by((n as f64 * PREVIEW_CLIP) as usize, f32::total_cmp).1;
        let hi = *inv.select_nth_unstable_by((n as f64 * (1.0 - PREVIEW_CLIP)) as usize, f32::total_cmp).1;
        (lo, if hi > lo { hi } else { lo + 1e-6 })
    };
    let mut img = image::RgbImage::new(depth.width, depth.height);
    for (p, &d) in img.pixels_mut().zip(&depth.data) {
        if d.is_finite() && d > 0.0 {
            let t = ((1.0 / d - lo) / (hi - lo)).clamp(0.0, 1.0);
            let c = turbo(t);
            *p = image::Rgb(c.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8));
        }
    }
    img
}

/// Turbo colour map (Mikhailov 2019), polynomial fit by Ruofei Du: `t ∈ [0, 1]` → sRGB.
fn turbo(t: f32) -> [f32; 3] {
    let v4 = [1.0, t, t * t, t * t * t];
    let v2 = [v4[2] * v4[2], v4[2] * v4[3]];
    let dot =
        |a: [f32; 4], b: [f32; 2]| a.iter().zip(&v4).map(|(x, y)| x * y).sum::<f32>() + b[0] * v2[0] + b[1] * v2[1];
    [
        dot([0.135_721_38, 4.615_392_6, -42.660_324, 132.131_08], [-152.942_4, 59.286_38]),
        dot([0.091_402_61, 2.194_188_4, 4.842_966_6, -14.185_033], [4.277_298_6, 2.829_566]),
        dot([0.106_673_3, 12.641_946, -60.582_05, 110.362_77], [-89.903_11, 27.348_25]),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exr_and_png_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let mut d = DepthMap::from_fn(7, 3, |x, y| 0.5 + x as f32 * 3.1 + y as f32);
        d.data[5] = f32::NAN;
        let exr = dir.path().join("d.exr");
        write_depth_exr(&exr, &d, false).unwrap();
        let back = read_depth_exr(&exr, MemoryBudget::default()).unwrap();
        assert_eq!((back.width, back.height), (7, 3));
        for (a, b) in d.data.iter().zip(&back.data) {
            assert!(a == b || (a.is_nan() && b.is_nan()));
        }
        let png = dir.path().join("d.png");
        write_depth_png16(&png, &d, false).unwrap();
        let back = read_depth_png16(&png, MemoryBudget::default()).unwrap();
        for (a, b) in d.data.iter().zip(&back.data) {
            assert!((a - b).abs() <= 0.5 / DEPTH_PNG_SCALE || (a.is_nan() && b.is_nan()));
        }
    }

    #[test]
    fn preview_is_near_red_far_blue() {
        let d = DepthMap::from_fn(10, 1, |x, _| 1.0 + x as f32);
        let img = depth_preview(&d);
        let near = img.get_pixel(0, 0);
        let far = img.get_pixel(6, 0);
        assert!(near[0] > near[2] && far[2] > far[0], "{near:?} {far:?}");
    }
}
