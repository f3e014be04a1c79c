//! A photo to a stereo pair with the library alone: `cargo run --release --example convert --
//! PHOTO OUT_DIR` writes `left.png`, `right.png`, `over_under.png` (left eye on top) and
//! `anaglyph.png` (the bundled model, the CPU, the default renderer).

use cylstereo::pano::{ReadOptions, read_panorama, write_png};
use cylstereo::render::over_under;
use cylstereo::{Converter, StereoOptions};
use image::DynamicImage;
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<PathBuf> = std::env::args_os().skip(1).map(PathBuf::from).collect();
    let [photo, out] = args.as_slice() else {
        return Err("usage: convert PHOTO OUT_DIR".into());
    };
    let pano = read_panorama(photo, &ReadOptions::default())?;
    let converter = Converter::new()?;
    let stereo = converter.convert(pano, &StereoOptions::default())?;
    println!("scale: {}", stereo.scene.scale);
    std::fs::create_dir_all(out)?;
    let ou = over_under(&stereo.left, &stereo.right)?;
    for (name, img) in
        [("left", &stereo.left), ("right", &stereo.right), ("over_under", &ou), ("anaglyph", &stereo.anaglyph)]
    {
        let path = out.join(format!("{name}.png"));
        write_png(&path, true, &DynamicImage::ImageRgb8(img.clone()))?;
        println!("{}", path.display());
    }
    Ok(())
}
