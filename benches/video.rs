//! `cylstereo video` throughput: a 2048×1024 panorama video (the analytic sample
//! `assets/samples/objects.png`, panned by 4 columns a frame with sensor noise, encoded as H.264
//! by ffmpeg) converted into 2048×1024 eyes (a 2048×2048 over-under H.264 MP4), in frames per
//! second beside the issue's target of ≥ 1 frame/s on 2 cores: the default (mesh ≤ 2²⁰
//! triangles, a 1024×512 grid textured by the full frame; temporal filter; x264 `faster`),
//! beside x264 `medium` (the encoder's own default, and ours until 15 Dec 2026), a 2¹⁹ mesh, and no
//! temporal filter. Medians of 3 runs; the load average is printed before and after. Run:
//! `cargo bench --bench video`.

use cylstereo::export::video::Preset;
use cylstereo::video::{TemporalOptions, VideoOptions, convert_video};
use cylstereo::{Converter, StereoOptions};
use std::io::Write;
use std::process::{Command, Stdio};
use std::sync::atomic::AtomicBool;

/// Frames of the test video.
const FRAMES: usize = 6;
/// The issue's target (frames/s at 2048×1024 out on 2 cores).
const TARGET_FPS: f64 = 1.0;

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map_or_else(|_| "n/a".into(), |s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
}

fn main() {
    println!("threads: {}, load average before: {}", rayon::current_num_threads(), load());
    let dir = tempfile::tempdir().unwrap();
    let photo = image::open("assets/samples/objects.png").expect("the analytic sample").to_rgb8();
    let (w, h) = photo.dimensions();
    let input = dir.path().join("pan.mp4");
    let mut ffmpeg = Command::new("ffmpeg")
        .args(["-hide_banner", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24"])
        .args(["-s", &format!("{w}x{h}"), "-r", "30", "-i", "pipe:0", "-c:v", "libx264", "-crf", "16"])
        .args(["-pix_fmt", "yuv420p"])
        .arg(&input)
        .stdin(Stdio::piped())
        .spawn()
        .expect("ffmpeg");
    let mut stdin = ffmpeg.stdin.take().unwrap();
    let mut state = 0x2545_F491u32;
    for f in 0..FRAMES as u32 {
        let frame = image::RgbImage::from_fn(w, h, |x, y| {
            state ^= state << 13;
            state ^= state >> 17;
            state ^= state << 5;
            let p = photo.get_pixel((x + w - 4 * f) % w, y).0;
            p.map(|v| (i32::from(v) + (state % 9) as i32 - 4).clamp(0, 255) as u8).into()
        });
        stdin.write_all(frame.as_raw()).unwrap();
    }
    drop(stdin);
    assert!(ffmpeg.wait().unwrap().success());

    let converter = Converter::new().expect("the bundled model");
    let stop = AtomicBool::new(false);
    let cases = [
        ("default (temporal filter, mesh ≤ 2^20 triangles, x264 faster)", VideoOptions::default()),
        ("x264 medium", VideoOptions { preset: Preset::Medium, ..VideoOptions::default() }),
        (
            "mesh ≤ 2^19 triangles",
            VideoOptions {
                stereo: StereoOptions { max_triangles: 1 << 19, ..StereoOptions::default() },
                ..VideoOptions::default()
            },
        ),
        ("--no-temporal", VideoOptions { temporal: TemporalOptions::off(), ..VideoOptions::default() }),
    ];
    for (name, opts) in cases {
        let mut fps: Vec<f64> = (0..3)
            .map(|k| {
                let out = dir.path().join(format!("out{k}.mp4"));
                let opts = VideoOptions { force: true, ..opts.clone() };
                let s = convert_video(&converter, &input, &out, &opts, &mut |_, _| {}, &stop).expect("converts");
                assert_eq!(s.frames, FRAMES as u64);
                s.frames as f64 / s.seconds
            })
            .collect();
        fps.sort_by(f64::total_cmp);
        println!(
            "{name}: {w}x{h} in, 2048x1024 eyes: {:.3} frames/s (median of 3; runs {:.3}–{:.3}); target ≥ {TARGET_FPS}: ×{:.2}",
            fps[1],
            fps[0],
            fps[2],
            fps[1] / TARGET_FPS
        );
    }
    println!("load average after: {}", load());
}
