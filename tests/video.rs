//! `cylstereo video` and the temporal filter on synthetic drives: a short MP4 with audio becomes
//! an over-under stereo MP4 whose Spherical Video V2 boxes ffprobe reads, with the left eye on
//! top and the audio kept; Ctrl-C leaves nothing; and depth over time is steadier on a still
//! scene and no worse on a moving one than each frame's own depth.

use crate::common;

use cylstereo::camera::{PanoCamera, ProjectionKind};
use cylstereo::pano::{DepthMap, Panorama};
use cylstereo::synth::dataset::{DatasetConfig, drive_samples_for, generate_world};
use cylstereo::synth::shade::ShadeOptions;
use cylstereo::synth::{Assets, RenderOptions, Scene, WorldKind, render};
use cylstereo::video::{TemporalFilter, TemporalOptions};
use cylstereo::{Converter, StereoOptions};
use image::{Rgb32FImage, RgbImage};
use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

/// Frames per second of the synthetic videos: a hand-held camera's rate.
const FPS: f64 = 30.0;

/// A synthetic frame with its ground truth.
struct Shot {
    pano: Panorama,
    depth: DepthMap,
    moving: Vec<bool>,
}

/// `n` equirect `w×h` frames of walk or drive 0 of world 0 of `kind` at [`FPS`], with sensor
/// noise; `still` holds the first pose and time (only the noise changes).
fn shots(kind: WorldKind, n: usize, (w, h): (u32, u32), still: bool) -> Vec<Shot> {
    let cfg = DatasetConfig { frames: n, fps: FPS, ..DatasetConfig::v2() };
    let scene = Scene::new(generate_world(&cfg, kind, 0, &Assets::default()));
    let drive = drive_samples_for(&cfg, &scene, kind, 0, 11);
    assert!(drive.len() >= n, "{} poses", drive.len());
    let camera = PanoCamera::new(ProjectionKind::Equirect, w, h).unwrap();
    (0..n)
        .map(|i| {
            let s = if still { &drive[0] } else { &drive[i] };
            let opts = RenderOptions { noise: 0.02, seed: 3, frame: i as u64, shade: ShadeOptions::default() };
            let f = render(&scene.at(s.time), &camera, &s.pose, &opts);
            let image = Rgb32FImage::from_raw(w, h, f.rgb).unwrap();
            Shot { pano: Panorama::from_srgb(camera, image), depth: f.depth, moving: f.moving }
        })
        .collect()
}

/// Each shot's relative depth and ground-plane scale from the bundled network.
fn network(conv: &Converter, shots: &[Shot]) -> Vec<(DepthMap, f64)> {
    let opts = StereoOptions { mirror: false, ..StereoOptions::default() };
    shots
        .iter()
        .map(|s| {
            let d = conv.depth(&s.pano, &opts).unwrap();
            (d.depth, d.scale.expect("a ground plane under every synthetic camera").metres_per_unit)
        })
        .collect()
}

/// Metric depth of each shot through a temporal filter with `opts` (off: per frame).
fn filtered(shots: &[Shot], net: &[(DepthMap, f64)], opts: TemporalOptions) -> Vec<DepthMap> {
    let mut filter = TemporalFilter::new(opts);
    shots.iter().zip(net).map(|(s, (d, scale))| filter.filter(&s.pano.image, d, *scale)).collect()
}

/// Mean relative change `|a − b| / b` over pixels valid in both and static in `shot`.
fn change(a: &DepthMap, b: &DepthMap, shot: &Shot) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for i in 0..a.data.len() {
        let (x, y) = (a.data[i], b.data[i]);
        if x.is_finite() && y.is_finite() && shot.depth.data[i].is_finite() && !shot.moving[i] {
            sum += f64::from((x - y).abs() / y);
            n += 1;
        }
    }
    sum / n as f64
}

/// abs_rel against the shot's ground truth: metric as it is, and after per-frame median scaling.
fn abs_rel(d: &DepthMap, shot: &Shot) -> (f64, f64) {
    let pairs: Vec<(f32, f32)> = d
        .data
        .iter()
        .zip(&shot.depth.data)
        .filter(|(p, g)| p.is_finite() && g.is_finite() && **g < 80.0)
        .map(|(&p, &g)| (p, g))
        .collect();
    let mut ratios: Vec<f32> = pairs.iter().map(|(p, g)| g / p).collect();
    ratios.sort_by(f32::total_cmp);
    let k = ratios[ratios.len() / 2];
    let mean = |k: f32| pairs.iter().map(|(p, g)| f64::from((p * k - g).abs() / g)).sum::<f64>() / pairs.len() as f64;
    (mean(1.0), mean(k))
}

#[test]
fn depth_over_time_is_steadier_on_a_still_scene_and_no_worse_on_a_walk() {
    let conv = Converter::new().unwrap();
    let variants: Vec<(String, TemporalOptions)> = [0.8f32, 0.6, 0.5]
        .iter()
        .map(|&a| (format!("α {a}"), TemporalOptions { depth_memory: a, ..TemporalOptions::default() }))
        .chain(
            [0.9f64, 0.8, 0.7, 0.5]
                .iter()
                .map(|&b| (format!("β {b}"), TemporalOptions { scale_memory: b, ..TemporalOptions::default() })),
        )
        .collect();
    let still = shots(WorldKind::Indoor, 16, (512, 256), true);
    let net = network(&conv, &still);
    let mean_change = |d: &[DepthMap], shots: &[Shot]| {
        (1..d.len()).map(|t| change(&d[t], &d[t - 1], &shots[t])).sum::<f64>() / (d.len() - 1) as f64
    };
    let raw = mean_change(&filtered(&still, &net, TemporalOptions::off()), &still);
    let filt = mean_change(&filtered(&still, &net, TemporalOptions::default()), &still);
    println!(
        "still room, noise σ 0.02: mean frame-to-frame depth change {raw:.4} per frame, {filt:.4} filtered ({:.1}× lower)",
        raw / filt
    );
    for (name, o) in &variants {
        println!("  {name}: {:.4}", mean_change(&filtered(&still, &net, *o), &still));
    }
    assert!(raw / filt >= 3.0, "{raw} vs {filt}");

    let mut worse = Vec::new();
    for kind in [WorldKind::Indoor, WorldKind::Town] {
        let walk = shots(kind, 16, (512, 256), false);
        let net = network(&conv, &walk);
        let errors = |d: &[DepthMap]| {
            let e: Vec<(f64, f64)> = d.iter().zip(&walk).map(|(d, s)| abs_rel(d, s)).collect();
            let n = e.len() as f64;
            (e.iter().map(|e| e.0).sum::<f64>() / n, e.iter().map(|e| e.1).sum::<f64>() / n)
        };
        let per_frame = filtered(&walk, &net, TemporalOptions::off());
        let (raw_m, raw_s) = errors(&per_frame);
        println!(
            "{kind} walk at {FPS} frames/s, per frame: abs_rel metric {raw_m:.4}, median-scaled {raw_s:.4}, change {:.4}",
            mean_change(&per_frame, &walk)
        );
        for (name, o) in &variants {
            let f = filtered(&walk, &net, *o);
            let (m, s) = errors(&f);
            println!("  {name}: abs_rel metric {m:.4}, median-scaled {s:.4}, change {:.4}", mean_change(&f, &walk));
        }
        let f = filtered(&walk, &net, TemporalOptions::default());
        let (filt_m, filt_s) = errors(&f);
        // No worse: within 1 % of the per-frame error, metric and median-scaled.
        if filt_s > raw_s * 1.01 || filt_m > raw_m * 1.01 {
            worse.push(format!("{kind}: median-scaled {filt_s} vs {raw_s}, metric {filt_m} vs {raw_m}"));
        }
    }
    assert!(worse.is_empty(), "{worse:?}");
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Encodes `frames` as an H.264 MP4 at [`FPS`] with a 440 Hz AAC tone as its audio.
fn encode(frames: &[RgbImage], path: &Path) {
    common::require_tool("ffmpeg", "ffmpeg");
    let (w, h) = frames[0].dimensions();
    let mut child = Command::new("ffmpeg")
        .args(["-hide_banner", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24"])
        .args(["-s", &format!("{w}x{h}"), "-r", &FPS.to_string(), "-i", "pipe:0"])
        .args(["-f", "lavfi", "-i", "sine=frequency=440:sample_rate=48000"])
        .args(["-c:v", "libx264", "-crf", "12", "-pix_fmt", "yuv420p", "-c:a", "aac", "-shortest", s(path)])
        .stdin(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    for f in frames {
        stdin.write_all(f.as_raw()).unwrap();
    }
    drop(stdin);
    assert!(child.wait().unwrap().success());
}

fn to_rgb8(p: &Panorama) -> RgbImage {
    image::DynamicImage::ImageRgb32F(p.image.clone()).to_rgb8()
}

/// ffprobe's streams of `path`.
fn streams(path: &Path) -> Vec<serde_json::Value> {
    let out = Command::new("ffprobe").args(["-v", "error", "-of", "json", "-show_streams", s(path)]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    v["streams"].as_array().unwrap().clone()
}

/// Frame `index` of `path`, decoded by ffmpeg.
fn frame_of(path: &Path, index: usize, dir: &Path) -> RgbImage {
    let png = dir.join(format!("frame{index}.png"));
    let st = Command::new("ffmpeg")
        .args(["-hide_banner", "-loglevel", "error", "-y", "-i", s(path), "-vf", &format!("select=eq(n\\,{index})")])
        .args(["-frames:v", "1", s(&png)])
        .status()
        .unwrap();
    assert!(st.success());
    image::open(&png).unwrap().to_rgb8()
}

fn psnr8(a: &RgbImage, b: &RgbImage) -> f64 {
    let f = |i: &RgbImage| i.as_raw().iter().map(|&v| f32::from(v)).collect::<Vec<_>>();
    common::psnr(&f(a), &f(b), 255.0, None)
}

#[test]
fn a_synthetic_drive_becomes_a_stereo_mp4_players_recognise() {
    let dir = tempfile::tempdir().unwrap();
    let frames: Vec<RgbImage> = shots(WorldKind::Town, 8, (512, 256), false).iter().map(|s| to_rgb8(&s.pano)).collect();
    let input = dir.path().join("drive.mp4");
    encode(&frames, &input);
    let output = dir.path().join("drive_360_TB.mp4");
    let run = common::run_ok(&["video", s(&input), "-o", s(&output), "--size", "256x128"]);
    assert!(String::from_utf8_lossy(&run.stdout).contains("8 frames"), "{}", String::from_utf8_lossy(&run.stdout));

    let st = streams(&output);
    let video = st.iter().find(|s| s["codec_type"] == "video").unwrap();
    assert_eq!((video["width"].as_u64(), video["height"].as_u64()), (Some(256), Some(256)));
    assert_eq!(video["codec_name"], "h264");
    assert_eq!(video["nb_frames"], "8");
    let side: Vec<&serde_json::Value> = video["side_data_list"].as_array().expect("side data").iter().collect();
    assert!(side.iter().any(|d| d["side_data_type"] == "Stereo 3D" && d["type"] == "top and bottom"), "{side:?}");
    assert!(side.iter().any(|d| d["side_data_type"] == "Spherical Mapping" && d["projection"] == "equirectangular"));
    let audio = st.iter().find(|s| s["codec_type"] == "audio").expect("audio kept");
    assert_eq!(audio["codec_name"], "aac");

    // The first frame's top half is the left eye of `stereo` on the same (decoded) frame.
    let first = dir.path().join("first.png");
    frame_of(&input, 0, dir.path()).save(&first).unwrap();
    let eyes = dir.path().join("eyes");
    common::run_ok(&["stereo", s(&first), "-o", s(&eyes), "--size", "256x128"]);
    let out0 = frame_of(&output, 0, dir.path());
    let top = image::imageops::crop_imm(&out0, 0, 0, 256, 128).to_image();
    let bottom = image::imageops::crop_imm(&out0, 0, 128, 256, 128).to_image();
    let left = image::open(eyes.join("left.png")).unwrap().to_rgb8();
    let right = image::open(eyes.join("right.png")).unwrap().to_rgb8();
    let (tl, tr, bl, br) = (psnr8(&top, &left), psnr8(&top, &right), psnr8(&bottom, &left), psnr8(&bottom, &right));
    println!("first frame: top vs left {tl:.1} dB, vs right {tr:.1} dB; bottom vs left {bl:.1}, vs right {br:.1}");
    assert!(tl >= 30.0 && br >= 30.0, "{tl} {br}");
    assert!(tl > tr + 1.0 && br > bl + 1.0, "left on top: {tl} {tr} {bl} {br}");
}

#[test]
fn ctrl_c_leaves_no_output_and_bad_input_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let frames: Vec<RgbImage> = shots(WorldKind::Town, 4, (512, 256), false).iter().map(|s| to_rgb8(&s.pano)).collect();
    let long: Vec<RgbImage> = frames.iter().cycle().take(120).cloned().collect();
    let input = dir.path().join("long.mp4");
    encode(&long, &input);
    let out_dir = dir.path().join("out");
    std::fs::create_dir(&out_dir).unwrap();
    let output = out_dir.join("long_360_TB.mp4");
    let child = Command::new(common::bin())
        .args(["video", s(&input), "-o", s(&output), "--size", "256x128"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Once the encoder's temporary file exists the run is converting frames.
    let started = std::time::Instant::now();
    while std::fs::read_dir(&out_dir).unwrap().next().is_none() {
        assert!(started.elapsed().as_secs() < 120, "the run never started encoding");
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    std::thread::sleep(std::time::Duration::from_millis(500));
    // Ctrl-C as the terminal sends it to this one process (ffmpeg's children are its to stop).
    assert!(Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap().success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    let left: Vec<_> = std::fs::read_dir(&out_dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert!(left.is_empty(), "left behind: {left:?}");

    let not_video = dir.path().join("notes.mp4");
    std::fs::write(&not_video, b"this is not a video").unwrap();
    let out = common::run(&["video", s(&not_video), "-o", s(&dir.path().join("x.mp4"))]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("notes.mp4") && err.contains("ffprobe"), "{err}");
    assert!(!dir.path().join("x.mp4").exists());

    // Options that cannot make a stereo pair are refused before anything is encoded.
    let bad = out_dir.join("bad_360_TB.mp4");
    let out = common::run(&["video", s(&input), "-o", s(&bad), "--merge-from", "80", "--merge-to", "70"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("long.mp4") && err.contains("pole merge"), "{err}");
    let out = common::run(&["video", s(&input), "-o", s(&bad), "--preset", "quick"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("unknown preset \"quick\"") && err.contains("ultrafast, superfast"), "{err}");
    let left: Vec<_> = std::fs::read_dir(&out_dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}
