//! The reliability repros of issue 19 through the binary: a truncated JPEG photo or video frame
//! is refused (and accepted with `--allow-truncated`), and a bug (a panic) is one error line with
//! exit status 70, not a backtrace. The third repro, the 8K photo that panicked inside wgpu, now
//! renders: `tests/large_photos.rs` runs it end to end with every output, and tests the typed
//! error for what still cannot fit a device's limits.

use crate::common;

use common::run;
use std::path::Path;
use std::process::Output;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A `w×h` JPEG of noise over a gradient (the noise keeps it from compressing to nothing).
fn write_jpeg(path: &Path, w: u32, h: u32) {
    let mut state = 0x9E37_79B9u32;
    let img = image::RgbImage::from_fn(w, h, |x, y| {
        state ^= state << 13;
        state ^= state >> 17;
        state ^= state << 5;
        let n = (state & 63) as u8;
        image::Rgb([(x * 255 / w) as u8 / 2 + n, (y * 255 / h) as u8 / 2 + n, 128 - n])
    });
    img.save(path).unwrap();
}

fn files_in(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .map_or(Vec::new(), |d| d.map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect())
}

#[test]
fn a_jpeg_cut_after_20_kb_is_refused_unless_allowed() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.jpg");
    write_jpeg(&full, 1024, 512);
    let bytes = std::fs::read(&full).unwrap();
    assert!(bytes.len() > 100_000, "{} bytes: too small to cut", bytes.len());
    let cut = dir.path().join("half-copied.jpg");
    std::fs::write(&cut, &bytes[..20_000]).unwrap();

    let out_dir = dir.path().join("out");
    let out = run(&["stereo", s(&cut), "-o", s(&out_dir)]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("half-copied.jpg") && err.contains("truncated") && err.contains("--allow-truncated"), "{err}");
    assert!(files_in(&out_dir).is_empty(), "outputs written: {:?}", files_in(&out_dir));

    // The intact file reads; the cut one reads only when allowed, with a warning naming it.
    let ok = run(&["info", s(&full)]);
    assert!(ok.status.success(), "{}", stderr(&ok));
    let allowed = run(&["info", "--allow-truncated", s(&cut)]);
    let warn = stderr(&allowed);
    assert!(allowed.status.success(), "{warn}");
    assert!(warn.contains("warning") && warn.contains("half-copied.jpg") && warn.contains("truncated"), "{warn}");
    assert!(String::from_utf8_lossy(&allowed.stdout).contains("panorama 1024x512"));
}

#[test]
fn a_panic_is_one_error_line_with_an_issue_hint() {
    let out = std::process::Command::new(common::bin())
        .args(["info", "whatever.png"])
        .env("CYLSTEREO_TEST_PANIC", "1")
        .env_remove("RUST_BACKTRACE")
        .output()
        .unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(70), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.starts_with("error: internal error") && err.contains("please open an issue"), "{err}");
    assert!(!err.contains("panicked at") && !err.contains("stack backtrace"), "{err}");
}

#[test]
fn prepare_video_refuses_a_truncated_frame_unless_allowed() {
    let dir = tempfile::tempdir().unwrap();
    let frames = dir.path().join("frames");
    std::fs::create_dir_all(&frames).unwrap();
    for k in 0..4 {
        write_jpeg(&frames.join(format!("{k:03}.jpg")), 512, 256);
    }
    let cut = frames.join("002.jpg");
    let bytes = std::fs::read(&cut).unwrap();
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let out_dir = dir.path().join("data");
    let args = ["prepare-video", s(&frames), "-o", s(&out_dir), "--size", "128x32", "--min-diff", "0"];
    let out = run(&args);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("002.jpg") && err.contains("truncated"), "{err}");
    let out = run(&[&args[..], &["--allow-truncated", "--force"]].concat());
    let warn = stderr(&out);
    assert!(out.status.success(), "{warn}");
    assert!(warn.contains("warning") && warn.contains("002.jpg"), "{warn}");
}
