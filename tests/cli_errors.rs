//! Bad input: every case gets a clear error naming the file, a non-zero exit, no panic and no
//! output file left behind.

use crate::common;

use cylstereo::pano::{DepthMap, write_depth_exr};
use std::path::{Path, PathBuf};

struct Case {
    dir: tempfile::TempDir,
}

impl Case {
    /// A valid 64×16 cylindrical image and matching depth in a fresh folder.
    fn new() -> Self {
        let dir = tempfile::tempdir().unwrap();
        let img = image::RgbImage::from_fn(64, 16, |x, y| image::Rgb([(x * 4) as u8, (y * 16) as u8, 90]));
        img.save(dir.path().join("img.png")).unwrap();
        write_depth_exr(&dir.path().join("depth.exr"), &DepthMap::filled(64, 16, 2.0), false).unwrap();
        Self { dir }
    }

    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    fn s(&self, name: &str) -> String {
        self.path(name).to_string_lossy().into_owned()
    }

    fn mesh(&self, image: &str, depth: &str, out: &str, extra: &[&str]) -> (bool, String) {
        let (i, d, o) = (self.s(image), self.s(depth), self.s(out));
        let mut args = vec!["mesh", "--image", &i, "--depth", &d, "-o", &o, "--projection", "cylinder"];
        args.extend_from_slice(extra);
        let out = common::run(&args);
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(!stderr.contains("panicked"), "panic: {stderr}");
        (out.status.success(), stderr)
    }

    /// The folder holds exactly `names` (no partial or temporary files).
    fn holds_only(&self, names: &[&str]) {
        let mut found: Vec<String> = std::fs::read_dir(self.dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        found.sort();
        let mut want: Vec<String> = names.iter().map(|s| s.to_string()).collect();
        want.sort();
        assert_eq!(found, want);
    }
}

fn expect_error(case: &Case, image: &str, depth: &str, extra: &[&str], needles: &[&str]) {
    let (ok, stderr) = case.mesh(image, depth, "out.glb", extra);
    assert!(!ok, "should fail");
    for n in needles {
        assert!(stderr.contains(n), "error should mention {n:?}: {stderr}");
    }
    assert!(!case.path("out.glb").exists(), "no output may be left behind");
}

#[test]
fn valid_input_works_and_existing_output_needs_force() {
    let c = Case::new();
    let (ok, stderr) = c.mesh("img.png", "depth.exr", "out.glb", &[]);
    assert!(ok, "{stderr}");
    let before = std::fs::read(c.path("out.glb")).unwrap();
    let (ok, stderr) = c.mesh("img.png", "depth.exr", "out.glb", &["--step", "2"]);
    assert!(!ok && stderr.contains("out.glb") && stderr.contains("--force"), "{stderr}");
    assert_eq!(std::fs::read(c.path("out.glb")).unwrap(), before, "untouched without --force");
    let (ok, _) = c.mesh("img.png", "depth.exr", "out.glb", &["--step", "2", "--force"]);
    assert!(ok);
    assert_ne!(std::fs::read(c.path("out.glb")).unwrap(), before);
    c.holds_only(&["img.png", "depth.exr", "out.glb"]);
}

#[test]
fn corrupt_and_truncated_images() {
    let c = Case::new();
    std::fs::write(c.path("junk.png"), b"this is not an image at all").unwrap();
    expect_error(&c, "junk.png", "depth.exr", &[], &["junk.png"]);
    let png = std::fs::read(c.path("img.png")).unwrap();
    std::fs::write(c.path("cut.png"), &png[..png.len() / 2]).unwrap();
    expect_error(&c, "cut.png", "depth.exr", &[], &["cut.png", "decode"]);
    expect_error(&c, "missing.png", "depth.exr", &[], &["missing.png"]);
}

#[test]
fn corrupt_and_truncated_depth() {
    let c = Case::new();
    let exr = std::fs::read(c.path("depth.exr")).unwrap();
    std::fs::write(c.path("cut.exr"), &exr[..exr.len() * 2 / 3]).unwrap();
    expect_error(&c, "img.png", "cut.exr", &[], &["cut.exr"]);
    std::fs::write(c.path("junk.exr"), b"v/1\x01 nope").unwrap();
    expect_error(&c, "img.png", "junk.exr", &[], &["junk.exr"]);
}

#[test]
fn mismatched_sizes() {
    let c = Case::new();
    write_depth_exr(&c.path("small.exr"), &DepthMap::filled(32, 16, 2.0), false).unwrap();
    expect_error(&c, "img.png", "small.exr", &[], &["small.exr", "32x16", "64x16"]);
}

#[test]
fn bad_depth_values() {
    let c = Case::new();
    for (name, v) in [("nan.exr", f32::NAN), ("inf.exr", f32::INFINITY), ("neg.exr", -1.0), ("zero.exr", 0.0)] {
        let mut d = DepthMap::filled(64, 16, 2.0);
        d.data[5 * 64 + 7] = v;
        write_depth_exr(&c.path(name), &d, false).unwrap();
        expect_error(&c, "img.png", name, &[], &[name, "(7, 5)"]);
    }
    // Scattered NaN is accepted on request; ∞ never is.
    let (ok, stderr) = c.mesh("img.png", "nan.exr", "ok.glb", &["--allow-missing"]);
    assert!(ok, "{stderr}");
    expect_error(&c, "img.png", "inf.exr", &["--allow-missing"], &["inf.exr"]);
}

#[test]
fn unwritable_output_and_unknown_format() {
    let c = Case::new();
    let (i, d) = (c.s("img.png"), c.s("depth.exr"));
    let out = common::run(&[
        "mesh",
        "--image",
        &i,
        "--depth",
        &d,
        "-o",
        "/nonexistent-dir/x.glb",
        "--projection",
        "cylinder",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("/nonexistent-dir/x.glb"), "{err}");
    let (ok, err) = c.mesh("img.png", "depth.exr", "x.ply", &[]);
    assert!(!ok && err.contains("x.ply"), "{err}");
    // A folder where the file should go.
    std::fs::create_dir(c.path("dir.glb")).unwrap();
    let (ok, err) = c.mesh("img.png", "depth.exr", "dir.glb", &["--force"]);
    assert!(!ok && err.contains("dir.glb"), "{err}");
}

/// A PNG whose header claims `w×h` pixels, with no image data.
fn png_header_only(path: &Path, w: u32, h: u32) {
    fn crc32(bytes: &[u8]) -> u32 {
        let mut c = !0u32;
        for &b in bytes {
            c ^= u32::from(b);
            for _ in 0..8 {
                c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
            }
        }
        !c
    }
    let mut ihdr = b"IHDR".to_vec();
    ihdr.extend_from_slice(&w.to_be_bytes());
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    png.extend_from_slice(&13u32.to_be_bytes());
    png.extend_from_slice(&ihdr);
    png.extend_from_slice(&crc32(&ihdr).to_be_bytes());
    // An empty IDAT and IEND: decoders read the header up to the first IDAT.
    for chunk in [&b"IDAT"[..], &b"IEND"[..]] {
        png.extend_from_slice(&0u32.to_be_bytes());
        png.extend_from_slice(chunk);
        png.extend_from_slice(&crc32(chunk).to_be_bytes());
    }
    std::fs::write(path, png).unwrap();
}

#[test]
fn absurd_sizes_are_refused_before_allocating() {
    let c = Case::new();
    png_header_only(&c.path("huge.png"), 200_000, 100_000);
    expect_error(&c, "huge.png", "depth.exr", &[], &["huge.png", "memory budget"]);
    // The budget is configurable: with none, even the small input is refused.
    expect_error(&c, "img.png", "depth.exr", &["--memory-budget-mib", "0"], &["memory budget"]);
}

#[test]
fn non_panoramic_aspect_needs_a_projection() {
    let c = Case::new();
    let (i, d, o) = (c.s("img.png"), c.s("depth.exr"), c.s("o.glb"));
    let out = common::run(&["mesh", "--image", &i, "--depth", &d, "-o", &o]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("img.png") && err.contains("--projection"), "{err}");
}

#[test]
fn convert_and_info_report_bad_files() {
    let c = Case::new();
    std::fs::write(c.path("junk.exr"), b"garbage").unwrap();
    let j = c.s("junk.exr");
    let out = common::run(&["info", &j]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("junk.exr"));
    let o = c.s("o.png");
    let out = common::run(&["convert", &j, "-o", &o, "--to", "cylinder"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("junk.exr"));
    assert!(!c.path("o.png").exists());
}
