//! A contact sheet of a synthetic dataset: for each world kind, frames of its held-out drives
//! beside their ground-truth depth (near red, far blue, sky black), one PNG.
//!
//! ```sh
//! cargo run --release --example contact_sheet -- DATASET OUT.png [FRAMES_PER_KIND]
//! ```

use cylstereo::io::MemoryBudget;
use cylstereo::pano::{depth_preview, read_depth};
use cylstereo::synth::Manifest;
use image::{RgbImage, imageops};
use std::path::PathBuf;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(data), Some(out)) = (args.first(), args.get(1)) else {
        anyhow::bail!("usage: contact_sheet DATASET OUT.png [FRAMES_PER_KIND]");
    };
    let per_kind: usize = args.get(2).map_or(Ok(2), |s| s.parse())?;
    let data = PathBuf::from(data);
    let m = Manifest::read(&data)?;
    let crop = m.header.crops.iter().find(|c| c.fov_deg == 360).unwrap_or(&m.header.crops[0]);
    let mut rows: Vec<RgbImage> = Vec::new();
    for kind in &m.worlds {
        // Frames spread over the held-out world's drives (then the training worlds').
        let drives: Vec<_> = m.towns.iter().filter(|w| w.kind == *kind).rev().flat_map(|w| w.drives.iter()).collect();
        for k in 0..per_kind {
            let drive = drives[k % drives.len()];
            let frame = format!("{:06}", (drive.frames / (per_kind + 1)) * (k + 1));
            let base = data.join(&drive.dir).join(&crop.dir);
            let rgb = image::open(base.join("rgb").join(format!("{frame}.png")))?.to_rgb8();
            let depth = read_depth(&base.join("depth").join(format!("{frame}.exr")), MemoryBudget::default())?;
            let preview = depth_preview(&depth);
            let mut row = RgbImage::new(rgb.width() * 2 + 8, rgb.height());
            imageops::replace(&mut row, &rgb, 0, 0);
            imageops::replace(&mut row, &preview, i64::from(rgb.width()) + 8, 0);
            rows.push(row);
        }
    }
    let w = rows.iter().map(|r| r.width()).max().unwrap_or(1);
    let h: u32 = rows.iter().map(|r| r.height() + 8).sum();
    let mut sheet = RgbImage::from_pixel(w, h, image::Rgb([255, 255, 255]));
    let mut y = 0;
    for r in &rows {
        imageops::replace(&mut sheet, r, 0, i64::from(y));
        y += r.height() + 8;
    }
    sheet.save(out)?;
    eprintln!("{out}: {} rows ({} kinds × {per_kind})", rows.len(), m.worlds.len());
    Ok(())
}
