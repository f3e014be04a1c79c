//! The README's far-layer picture: crops of both ODS eyes beside a pillar of the ray caster's
//! pillar room, without the far layer (`--no-layers`), with it, and the exact ODS render.
//!
//! ```sh
//! cargo run --release --example layers_crop -- assets/readme/layers_pillar.jpg
//! ```
//!
//! The room is ray-cast as a 2048×1024 panorama with exact depth, meshed with default cuts and
//! rendered at 2048×1024 per eye (IPD 64 mm). Rows: left eye, right eye; columns: no far layer,
//! far layer, ray caster. Each crop is 160×120 pixels around the pillar 1 m ahead, shown 2×.

use cylstereo::camera::{DEFAULT_MERGE_FROM_DEG, DEFAULT_MERGE_TO_DEG, Equirect, Eye, OdsCamera, PanoCamera};
use cylstereo::mesh::{LayerOptions, MeshOptions, build_mesh};
use cylstereo::pano::Panorama;
use cylstereo::render::Scene;
use cylstereo::render::background::{Backdrop, Fill};
use cylstereo::render::raycast::AnalyticScene;
use cylstereo::render::stereo::{OdsMethod, render_eyes};
use image::{DynamicImage, RgbImage, imageops};

/// Panorama and eye size.
const SIZE: (u32, u32) = (2048, 1024);
/// The crop: left column, top row, width, height (pixels of a 2048×1024 eye), around the
/// pillar at longitude 14° and the horizon.
const CROP: (u32, u32, u32, u32) = (1030, 452, 160, 120);
/// Magnification of the crops.
const ZOOM: u32 = 2;
/// White gap between panels (pixels).
const GAP: u32 = 4;

fn main() -> anyhow::Result<()> {
    let out = std::env::args().nth(1).ok_or_else(|| anyhow::anyhow!("usage: layers_crop OUT.jpg"))?;
    let scene = AnalyticScene::pillar_room();
    let cam = PanoCamera::Equirect(Equirect::new(SIZE.0, SIZE.1)?);
    let (img, depth) = scene.render_panorama(&cam);
    let pano = Panorama::from_srgb(cam, img);
    let ods = OdsCamera::with_default_merge(SIZE.0, SIZE.1, 0.064)?;
    let layers =
        LayerOptions { eye_radius: 0.032, merge_deg: (DEFAULT_MERGE_FROM_DEG, DEFAULT_MERGE_TO_DEG), moves: 0.0 };
    let eq = ods.equirect();
    let mut panels: Vec<[RgbImage; 3]> = Vec::new();
    let mut rendered = Vec::new();
    for l in [None, Some(layers)] {
        let mesh = build_mesh(&pano, &depth, &MeshOptions { allow_missing: true, layers: l, ..Default::default() })?;
        let eyes = render_eyes(&Scene::new(&mesh)?, &ods, OdsMethod::Fast)?;
        let backdrop = Backdrop::new(&pano, Fill::Backdrop);
        rendered.push(eyes.map(|f| backdrop.composite(&f, |x, y| eq.direction(f64::from(x), f64::from(y)))));
    }
    for (k, eye) in [Eye::Left, Eye::Right].into_iter().enumerate() {
        let truth = DynamicImage::ImageRgb32F(scene.render_ods(&ods, eye)).to_rgb8();
        let crop = |img: &RgbImage| {
            let c = imageops::crop_imm(img, CROP.0, CROP.1, CROP.2, CROP.3).to_image();
            imageops::resize(&c, CROP.2 * ZOOM, CROP.3 * ZOOM, imageops::FilterType::Nearest)
        };
        panels.push([crop(&rendered[0][k]), crop(&rendered[1][k]), crop(&truth)]);
    }
    let (pw, ph) = (CROP.2 * ZOOM, CROP.3 * ZOOM);
    let mut sheet = RgbImage::from_pixel(3 * pw + 2 * GAP, 2 * ph + GAP, image::Rgb([255, 255, 255]));
    for (row, p) in panels.iter().enumerate() {
        for (col, img) in p.iter().enumerate() {
            imageops::replace(&mut sheet, img, i64::from(col as u32 * (pw + GAP)), i64::from(row as u32 * (ph + GAP)));
        }
    }
    let file = std::fs::File::create(&out)?;
    image::codecs::jpeg::JpegEncoder::new_with_quality(std::io::BufWriter::new(file), 85).encode_image(&sheet)?;
    println!("{out}: {}x{}", sheet.width(), sheet.height());
    Ok(())
}
