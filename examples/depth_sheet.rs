//! Depth previews of panoramas from several models side by side, one JPEG: per panorama a row
//! of the (tone-mapped) photo and each model's whole-sphere depth (near red, far blue, sky
//! black), as `cylstereo depth --preview` draws it.
//!
//! ```sh
//! cargo run --release --example depth_sheet -- OUT.jpg --model A.safetensors \
//!     --model B.safetensors PANO...
//! ```
//!
//! Without `--model` the bundled model is used. Each panorama is shown at 512 columns.

use cylstereo::depth::{DeviceChoice, InferOptions, InferenceNet, WeightsSource, estimate_depth, fill_beyond_band};
use cylstereo::pano::{ReadOptions, depth_preview, read_panorama, srgb8};
use image::{RgbImage, imageops};
use std::path::PathBuf;

/// Width of each panel (pixels).
const PANEL_WIDTH: u32 = 512;
/// White gap between panels (pixels).
const GAP: u32 = 6;

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let out = args.next().ok_or_else(|| anyhow::anyhow!("usage: depth_sheet OUT.jpg [--model W]... PANO..."))?;
    let (mut models, mut panos) = (Vec::new(), Vec::new());
    while let Some(a) = args.next() {
        if a == "--model" {
            models.push(PathBuf::from(args.next().ok_or_else(|| anyhow::anyhow!("--model needs a file"))?));
        } else {
            panos.push(PathBuf::from(a));
        }
    }
    let sources: Vec<WeightsSource> = if models.is_empty() {
        vec![WeightsSource::resolve(None)?]
    } else {
        models.into_iter().map(|m| WeightsSource::resolve(Some(m))).collect::<Result<_, _>>()?
    };
    let choice = DeviceChoice::Cpu;
    let device = choice.device()?;
    let nets = sources
        .iter()
        .map(|s| {
            let (net, info) = s.load(&device)?;
            Ok((InferenceNet::new(net, choice, &device), info))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let mut rows = Vec::new();
    for path in &panos {
        let pano = read_panorama(path, &ReadOptions::default())?;
        let mut panels = vec![srgb8(&pano.image).to_rgb8()];
        for (net, info) in &nets {
            let mut est = estimate_depth(net, info, &pano, &InferOptions::default())?;
            fill_beyond_band(&est.camera, &mut est.depth, est.net.h_max)?;
            panels.push(depth_preview(&est.depth));
        }
        let scaled: Vec<RgbImage> = panels
            .iter()
            .map(|p| {
                let h = (u64::from(p.height()) * u64::from(PANEL_WIDTH) / u64::from(p.width())) as u32;
                imageops::resize(p, PANEL_WIDTH, h.max(1), imageops::FilterType::Triangle)
            })
            .collect();
        let h = scaled.iter().map(RgbImage::height).max().unwrap_or(1);
        let mut row = RgbImage::from_pixel(scaled.len() as u32 * (PANEL_WIDTH + GAP) - GAP, h, image::Rgb([255; 3]));
        for (i, p) in scaled.iter().enumerate() {
            imageops::replace(&mut row, p, i64::from(i as u32 * (PANEL_WIDTH + GAP)), 0);
        }
        rows.push(row);
        eprintln!("{}: done", path.display());
    }
    let w = rows.iter().map(RgbImage::width).max().unwrap_or(1);
    let h: u32 = rows.iter().map(|r| r.height() + GAP).sum::<u32>().saturating_sub(GAP).max(1);
    let mut sheet = RgbImage::from_pixel(w, h, image::Rgb([255; 3]));
    let mut y = 0;
    for r in &rows {
        imageops::replace(&mut sheet, r, 0, i64::from(y));
        y += r.height() + GAP;
    }
    sheet.save(&out)?;
    eprintln!("{out}: {} panoramas × {} models", rows.len(), nets.len());
    Ok(())
}
