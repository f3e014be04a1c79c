//! The player-ready files of `cylstereo stereo`, read back by independent tools: exiftool (the
//! Photo Sphere and Cardboard Camera XMP, the chroma sampling) and the `image` decoder.

use crate::common;

use common::{exiftool_json, require_tool};
use cylstereo::camera::{Equirect, PanoCamera};
use cylstereo::pano::{srgb8, write_depth_exr, write_png};
use cylstereo::render::psnr;
use cylstereo::render::raycast::AnalyticScene;
use image::RgbImage;
use std::path::{Path, PathBuf};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn load(p: &Path) -> RgbImage {
    image::open(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())).to_rgb8()
}

/// The analytic floor scene as `room.png` + `room_depth.exr`, and `stereo` of it into `out`.
fn stereo(dir: &Path, out: &str, extra: &[&str]) -> PathBuf {
    let (pano, depth) = (dir.join("room.png"), dir.join("room_depth.exr"));
    if !pano.exists() {
        let (img, d) =
            AnalyticScene::floor_and_objects().render_panorama(&PanoCamera::Equirect(Equirect::new(256, 128).unwrap()));
        write_png(&pano, false, &srgb8(&img)).unwrap();
        write_depth_exr(&depth, &d, false).unwrap();
    }
    let out = dir.join(out);
    let mut args = vec!["stereo", s(&pano), "--depth", s(&depth), "--allow-missing", "-o", s(&out)];
    args.extend(extra);
    common::run_ok(&args);
    out
}

/// The luminance quantisation table (natural order) of a baseline JPEG.
fn luma_table(jpeg: &[u8]) -> Vec<u16> {
    let at = jpeg.windows(2).position(|w| w == [0xFF, 0xDB]).expect("DQT");
    assert_eq!(jpeg[at + 4], 0, "8-bit table 0 first");
    const ZIGZAG: [usize; 64] = [
        0, 1, 8, 16, 9, 2, 3, 10, 17, 24, 32, 25, 18, 11, 4, 5, 12, 19, 26, 33, 40, 48, 41, 34, 27, 20, 13, 6, 7, 14,
        21, 28, 35, 42, 49, 56, 57, 50, 43, 36, 29, 22, 15, 23, 30, 37, 44, 51, 58, 59, 52, 45, 38, 31, 39, 46, 53, 60,
        61, 54, 47, 55, 62, 63,
    ];
    let mut t = vec![0u16; 64];
    for (k, &pos) in ZIGZAG.iter().enumerate() {
        t[pos] = u16::from(jpeg[at + 5 + k]);
    }
    t
}

/// The IJG luminance table (JPEG standard Annex K) scaled to `quality` as libjpeg does.
fn ijg_luma(quality: u32) -> Vec<u16> {
    const K1: [u32; 64] = [
        16, 11, 10, 16, 24, 40, 51, 61, 12, 12, 14, 19, 26, 58, 60, 55, 14, 13, 16, 24, 40, 57, 69, 56, 14, 17, 22, 29,
        51, 87, 80, 62, 18, 22, 37, 56, 68, 109, 103, 77, 24, 35, 55, 64, 81, 104, 113, 92, 49, 64, 78, 87, 103, 121,
        120, 101, 72, 92, 95, 98, 112, 100, 103, 99,
    ];
    let scale = if quality < 50 { 5000 / quality } else { 200 - 2 * quality };
    K1.iter().map(|&q| ((q * scale + 50) / 100).clamp(1, 255) as u16).collect()
}

#[test]
fn headset_files_carry_photo_sphere_xmp_and_the_player_markers() {
    require_tool("exiftool", "libimage-exiftool-perl");
    let dir = tempfile::tempdir().unwrap();
    let out = stereo(dir.path(), "out", &["--side-by-side"]);
    let (left, right) = (load(&out.join("left.png")), load(&out.join("right.png")));
    let (tb, lr, vr) = (out.join("room_360_TB.jpg"), out.join("room_360_LR.jpg"), out.join("room.vr.jpg"));
    assert_eq!(load(&tb).dimensions(), (256, 256), "over-under of two 2:1 eyes is square");
    assert_eq!(load(&lr).dimensions(), (512, 128));
    // The anaglyph stays PNG (JPEG's chroma would ghost the red-cyan channels).
    assert_eq!(image::ImageFormat::from_path(out.join("anaglyph.png")).unwrap(), image::ImageFormat::Png);
    assert_eq!(
        image::guess_format(&std::fs::read(out.join("anaglyph.png")).unwrap()).unwrap(),
        image::ImageFormat::Png
    );

    // Left eye on top / on the left, within JPEG's loss.
    let half = |img: &RgbImage, x, y| image::imageops::crop_imm(img, x, y, 256, 128).to_image();
    let tb_img = load(&tb);
    let (top, bottom) = (half(&tb_img, 0, 0), half(&tb_img, 0, 128));
    let db_top = psnr(&top, &left, None).unwrap();
    eprintln!("TB top vs left.png {db_top:.1} dB, vs right.png {:.1} dB", psnr(&top, &right, None).unwrap());
    assert!(db_top > 38.0 && db_top > psnr(&top, &right, None).unwrap(), "{db_top:.1} dB");
    assert!(psnr(&bottom, &right, None).unwrap() > psnr(&bottom, &left, None).unwrap());
    assert!(psnr(&half(&load(&lr), 0, 0), &left, None).unwrap() > 38.0);

    let tags = exiftool_json(&[&tb, &lr, &vr]);
    for (t, (w, h, viewer)) in tags.iter().zip([(256, 256, false), (512, 128, false), (256, 128, true)]) {
        let file = t["SourceFile"].as_str().unwrap();
        assert_eq!(t["XMP-GPano:ProjectionType"], "equirectangular", "{file}: {t}");
        assert_eq!(t["XMP-GPano:UsePanoramaViewer"], viewer, "{file}");
        assert_eq!(t["XMP-GPano:FullPanoWidthPixels"], w, "{file}");
        assert_eq!(t["XMP-GPano:FullPanoHeightPixels"], h, "{file}");
        assert_eq!(t["XMP-GPano:CroppedAreaImageWidthPixels"], w, "{file}");
        assert_eq!(t["XMP-GPano:CroppedAreaImageHeightPixels"], h, "{file}");
        assert_eq!(t["XMP-GPano:CroppedAreaLeftPixels"], 0, "{file}");
        assert_eq!(t["XMP-GPano:CroppedAreaTopPixels"], 0, "{file}");
        assert_eq!(t["XMP-GPano:PoseHeadingDegrees"], 0, "{file}");
        assert_eq!(t["File:YCbCrSubSampling"], "YCbCr4:4:4 (1 1)", "{file}");
        assert!(t.get("ExifTool:Warning").is_none(), "{file}: {t}");
    }
    assert_eq!(tags[2]["XMP-GImage:ImageMimeType"], "image/jpeg");
    assert_eq!(tags[2]["XMP-xmpNote:HasExtendedXMP"].as_str().unwrap().len(), 32);

    // The Cardboard photo: the left eye is the image, the right eye exiftool pulls out of the
    // extended XMP decodes to right.png, and has its own GPano.
    let db_left = psnr(&load(&vr), &left, None).unwrap();
    let embedded =
        std::process::Command::new("exiftool").args(["-b", "-XMP-GImage:ImageData", s(&vr)]).output().unwrap();
    assert!(embedded.status.success() && !embedded.stdout.is_empty(), "{}", String::from_utf8_lossy(&embedded.stderr));
    let right_file = dir.path().join("embedded_right.jpg");
    std::fs::write(&right_file, &embedded.stdout).unwrap();
    let embedded_right = load(&right_file);
    let db_right = psnr(&embedded_right, &right, None).unwrap();
    eprintln!(
        "vr.jpg: left {db_left:.1} dB, right {db_right:.1} dB (right vs left.png {:.1} dB); sizes TB {} B, vr {} B",
        psnr(&embedded_right, &left, None).unwrap(),
        std::fs::metadata(&tb).unwrap().len(),
        std::fs::metadata(&vr).unwrap().len()
    );
    assert!(db_left >= 40.0 && db_right >= 40.0, "left {db_left:.1} dB, right {db_right:.1} dB");
    assert!(db_right > psnr(&embedded_right, &left, None).unwrap(), "the embedded eye is the right one");
    assert_eq!(exiftool_json(&[&right_file])[0]["XMP-GPano:ProjectionType"], "equirectangular");
}

#[test]
fn jpeg_quality_and_format_options() {
    let dir = tempfile::tempdir().unwrap();
    let default = stereo(dir.path(), "q95", &[]);
    let q92 = stereo(dir.path(), "q92", &["--jpeg-quality", "92", "--name", "custom"]);
    let tb95 = std::fs::read(default.join("room_360_TB.jpg")).unwrap();
    let tb92 = std::fs::read(q92.join("custom_360_TB.jpg")).unwrap();
    assert_eq!(luma_table(&tb95), ijg_luma(95), "default quality 95");
    assert_eq!(luma_table(&tb92), ijg_luma(92));
    assert_eq!(luma_table(&std::fs::read(q92.join("custom.vr.jpg")).unwrap()), ijg_luma(92));
    assert!(tb92.len() < tb95.len());
    let report: serde_json::Value = serde_json::from_slice(&std::fs::read(q92.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["headset_files"]["over_under"], "custom_360_TB.jpg");
    assert_eq!(report["headset_files"]["jpeg_quality"], 92);

    // --format png: lossless layouts, exactly the eyes.
    let png = stereo(dir.path(), "png", &["--format", "png", "--side-by-side"]);
    let (l, r) = (load(&png.join("left.png")), load(&png.join("right.png")));
    let tb = load(&png.join("room_360_TB.png"));
    assert_eq!(image::imageops::crop_imm(&tb, 0, 0, 256, 128).to_image(), l);
    assert_eq!(image::imageops::crop_imm(&tb, 0, 128, 256, 128).to_image(), r);
    assert_eq!(image::imageops::crop_imm(&load(&png.join("room_360_LR.png")), 256, 0, 256, 128).to_image(), r);
    assert!(png.join("room.vr.jpg").is_file(), "the Cardboard photo is JPEG by definition");

    let (pano, depth, bad_out) =
        (dir.path().join("room.png"), dir.path().join("room_depth.exr"), dir.path().join("bad"));
    for bad in [&["--jpeg-quality", "0"][..], &["--jpeg-quality", "101"], &["--name", "a/b"]] {
        let mut args = vec!["stereo", s(&pano), "--depth", s(&depth), "--allow-missing", "-o", s(&bad_out)];
        args.extend(bad);
        let out = common::run(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && !err.contains("panicked"), "{bad:?}: {err}");
        assert!(err.contains(bad[0]), "{bad:?}: {err}");
    }
}
