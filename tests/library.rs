//! The public API a Rust user calls: [`cylstereo::Converter`] converts a bundled sample in a
//! few calls, and gives exactly what `cylstereo stereo` writes (same eyes, anaglyph, depth,
//! mesh and scale).

mod common;

use cylstereo::pano::{ReadOptions, read_depth_exr, read_panorama};
use cylstereo::{Converter, StereoOptions};

fn png(path: &std::path::Path) -> image::RgbImage {
    image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgb8()
}

#[test]
fn the_converter_gives_what_the_stereo_command_writes() {
    let photo = common::sample("venice.exr");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    common::run_ok(&["stereo", photo.to_str().unwrap(), "-o", out.to_str().unwrap()]);

    let pano = read_panorama(&photo, &ReadOptions::default()).unwrap();
    let converter = Converter::new().unwrap();
    assert!(converter.weights_name().unwrap().contains("bundled"));
    let stereo = converter.convert(pano, &StereoOptions::default()).unwrap();
    assert!(stereo.left == png(&out.join("left.png")), "left eye differs from the CLI's");
    assert!(stereo.right == png(&out.join("right.png")), "right eye differs from the CLI's");
    assert!(stereo.anaglyph == png(&out.join("anaglyph.png")), "anaglyph differs from the CLI's");
    let depth = read_depth_exr(&out.join("depth.exr"), Default::default()).unwrap();
    assert_eq!((depth.width, depth.height), (stereo.scene.depth.width, stereo.scene.depth.height));
    assert!(
        depth.data.iter().zip(&stereo.scene.depth.data).all(|(a, b)| a.to_bits() == b.to_bits()),
        "metric depth differs from the CLI's depth.exr"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["scale_m_per_unit"].as_f64().unwrap(), stereo.scene.scale.metres_per_unit);
    assert_eq!(report["triangles"].as_u64().unwrap(), stereo.scene.mesh.triangle_count() as u64);
}

#[test]
fn given_depth_needs_no_network_and_asking_one_for_depth_is_an_error() {
    let photo = read_panorama(&common::sample("objects.png"), &ReadOptions::default()).unwrap();
    let depth = read_depth_exr(&common::sample("objects_depth.exr"), Default::default()).unwrap();
    let converter = Converter::without_network();
    assert!(converter.weights_name().is_none());
    let opts = StereoOptions::default();
    let e = converter.depth(&photo, &opts).unwrap_err();
    assert!(matches!(e, cylstereo::Error::NoNetwork), "{e}");
    let out = converter.convert_with(photo, Some(depth), &opts, &mut ()).unwrap();
    assert_eq!(out.left.dimensions(), out.right.dimensions());
    assert!(out.left != out.right, "the eyes of a scene with depth differ");
    assert!(out.scene.planes.is_none());
}
