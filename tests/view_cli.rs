//! `cylstereo view` from the outside: the real server, and its page in headless Chromium
//! (Debian's `chromium`, driven by `scripts/viewer-check.mjs` through playwright-core; WebXR
//! through the IWER emulator). The screenshots are compared with the eye images sampled on the
//! CPU along each canvas pixel's ray.

use crate::common;

use common::require_tool;
use cylstereo::camera::{Equirect, PanoCamera};
use cylstereo::pano::{srgb8, write_depth_exr, write_png};
use cylstereo::render::psnr;
use cylstereo::render::raycast::AnalyticScene;
use image::RgbImage;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn load(p: &Path) -> RgbImage {
    image::open(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())).to_rgb8()
}

/// A running `cylstereo view`, killed when dropped.
struct Server {
    child: Child,
    url: String,
    port: u16,
}

impl Server {
    fn start(folder: &Path, extra: &[&str]) -> Self {
        let mut child = Command::new(common::bin())
            .args(["view", s(folder), "--port", "0"])
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // `view PHOTO` prints the conversion's lines first.
        let mut reader = BufReader::new(child.stdout.as_mut().unwrap());
        let mut line = String::new();
        while !line.starts_with("serving ") {
            line.clear();
            assert!(reader.read_line(&mut line).unwrap() > 0, "view exited without serving");
        }
        let url = line.split_whitespace().find(|w| w.starts_with("http://")).unwrap_or_else(|| panic!("{line}"));
        let url = url.trim_end_matches('/').to_owned();
        let port = url.rsplit(':').next().unwrap().parse().unwrap();
        Self { child, url, port }
    }

    /// The status line and body of `GET target` sent as raw bytes (no client-side normalising).
    fn get(&self, target: &str) -> (String, Vec<u8>) {
        let mut s = TcpStream::connect(("127.0.0.1", self.port)).unwrap();
        write!(s, "GET {target} HTTP/1.1\r\nHost: 127.0.0.1:{}\r\n\r\n", self.port).unwrap();
        let mut buf = Vec::new();
        s.read_to_end(&mut buf).unwrap();
        let split = buf.windows(4).position(|w| w == b"\r\n\r\n").unwrap();
        let status = String::from_utf8_lossy(&buf[..split]).lines().next().unwrap().to_owned();
        (status, buf[split + 4..].to_vec())
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// `stereo` of the analytic floor scene (256×128 eyes) into `dir/out`.
fn stereo_output(dir: &Path) -> PathBuf {
    let (pano, depth) = (dir.join("room.png"), dir.join("room_depth.exr"));
    let (img, d) =
        AnalyticScene::floor_and_objects().render_panorama(&PanoCamera::Equirect(Equirect::new(256, 128).unwrap()));
    write_png(&pano, false, &srgb8(&img)).unwrap();
    write_depth_exr(&depth, &d, false).unwrap();
    let out = dir.join("out");
    common::run_ok(&["stereo", s(&pano), "--depth", s(&depth), "--allow-missing", "-o", s(&out)]);
    out
}

/// Runs the page scenarios against `server`; the files land in `shots`.
fn browse(server: &Server, shots: &Path, scenarios: &[&str]) {
    require_tool("chromium", "chromium");
    assert!(
        common::root().join("scripts/node_modules/playwright-core").is_dir()
            && common::root().join("scripts/node_modules/iwer").is_dir(),
        "playwright-core / iwer are not installed: run `npm ci --prefix scripts` (done by .ci/run)"
    );
    std::fs::create_dir_all(shots).unwrap();
    let t = Instant::now();
    let out = Command::new("node")
        .arg(common::root().join("scripts/viewer-check.mjs"))
        .args([&server.url, s(shots)])
        .args(scenarios)
        .output()
        .expect("node runs");
    assert!(out.status.success(), "viewer-check {scenarios:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    eprintln!("browser {scenarios:?}: {:.1} s", t.elapsed().as_secs_f64());
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
}

/// Bilinear sample of an equirectangular image along the three.js-frame direction `d` (Y up,
/// −Z forward), as the page's shader does: u = ½ + atan2(x, −z)/2π, row from the top
/// (½ − asin(y)/π)·H; columns wrap, rows clamp.
fn sample(img: &RgbImage, d: [f64; 3]) -> [f64; 3] {
    let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let (w, h) = (f64::from(img.width()), f64::from(img.height()));
    let u = 0.5 + d[0].atan2(-d[2]) / std::f64::consts::TAU;
    let v = 0.5 - (d[1] / n).clamp(-1.0, 1.0).asin() / std::f64::consts::PI;
    let (x, y) = (u * w - 0.5, (v * h - 0.5).clamp(0.0, h - 1.0));
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let px = |xi: f64, yi: f64| {
        let xi = xi.rem_euclid(w) as u32;
        let yi = yi.clamp(0.0, h - 1.0) as u32;
        img.get_pixel(xi, yi).0.map(f64::from)
    };
    let (a, b, c, e) = (px(x0, y0), px(x0 + 1.0, y0), px(x0, y0 + 1.0), px(x0 + 1.0, y0 + 1.0));
    [0, 1, 2].map(|k| (a[k] * (1.0 - fx) + b[k] * fx) * (1.0 - fy) + (c[k] * (1.0 - fx) + e[k] * fx) * fy)
}

/// What a pinhole camera with vertical `fov_deg`, turned `yaw_deg` right and `pitch_deg` up
/// (three.js Euler order YXZ), sees of the panorama `img` on a `w`×`h` canvas.
fn desktop_reference(img: &RgbImage, w: u32, h: u32, yaw_deg: f64, pitch_deg: f64, fov_deg: f64) -> RgbImage {
    let t = (fov_deg.to_radians() / 2.0).tan();
    let aspect = f64::from(w) / f64::from(h);
    let (sy, cy) = (-yaw_deg.to_radians()).sin_cos();
    let (sp, cp) = pitch_deg.to_radians().sin_cos();
    RgbImage::from_fn(w, h, |i, j| {
        let x = (2.0 * (f64::from(i) + 0.5) / f64::from(w) - 1.0) * t * aspect;
        let y = (1.0 - 2.0 * (f64::from(j) + 0.5) / f64::from(h)) * t;
        // Rx(pitch) then Ry(−yaw) of (x, y, −1).
        let (y1, z1) = (y * cp + sp, y * sp - cp);
        let d = [x * cy + z1 * sy, y1, -x * sy + z1 * cy];
        image::Rgb(sample(img, d).map(|v| v.round().clamp(0.0, 255.0) as u8))
    })
}

/// What an XR eye (the page's reported projection and camera-to-world matrices, column-major,
/// and its viewport in canvas pixels from the bottom) sees of `img`, over that viewport.
fn eye_reference(img: &RgbImage, eye: &serde_json::Value, canvas_h: u32) -> (RgbImage, [u32; 4]) {
    let m = |k: &str| eye[k].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect::<Vec<f64>>();
    let (p, world, vp) = (m("projection"), m("world"), m("viewport"));
    let [vx, vy, vw, vh] = [vp[0], vp[1], vp[2], vp[3]].map(|v| v as u32);
    let top = canvas_h - vy - vh;
    let img = RgbImage::from_fn(vw, vh, |i, j| {
        let nx = 2.0 * (f64::from(i) + 0.5) / f64::from(vw) - 1.0;
        let ny = 1.0 - 2.0 * (f64::from(j) + 0.5) / f64::from(vh);
        let (x, y, z) = ((nx + p[8]) / p[0], (ny + p[9]) / p[5], -1.0);
        let d = [0, 1, 2].map(|r| world[r] * x + world[4 + r] * y + world[8 + r] * z);
        image::Rgb(sample(img, d).map(|v| v.round().clamp(0.0, 255.0) as u8))
    });
    (img, [vx, top, vw, vh])
}

fn crop(img: &RgbImage, [x, y, w, h]: [u32; 4]) -> RgbImage {
    image::imageops::crop_imm(img, x, y, w, h).to_image()
}

#[test]
fn the_page_shows_each_mode_as_the_outputs_are() {
    let dir = tempfile::tempdir().unwrap();
    let out = stereo_output(dir.path());
    let server = Server::start(&out, &[]);
    assert!(server.url.starts_with("http://127.0.0.1:"), "loopback by default: {}", server.url);
    let shots = dir.path().join("shots");
    browse(&server, &shots, &["mono", "anaglyph", "sbs", "6dof"]);
    let (left, right, ana) =
        (load(&out.join("left.png")), load(&out.join("right.png")), load(&out.join("anaglyph.png")));

    // Mono: the left eye at yaw 30°, pitch 10°, fov 80° (the page's URL).
    let mono = load(&shots.join("mono.png"));
    let (w, h) = mono.dimensions();
    let state = json(&shots.join("mono.json"));
    assert_eq!(
        (state["yaw"].as_f64(), state["pitch"].as_f64(), state["fov"].as_f64()),
        (Some(30.0), Some(10.0), Some(80.0))
    );
    let ref_left = desktop_reference(&left, w, h, 30.0, 10.0, 80.0);
    let db_mono = psnr(&mono, &ref_left, None).unwrap();
    // Turned the other way the same picture does not match: the direction is checked too.
    let db_wrong = psnr(&mono, &desktop_reference(&left, w, h, -30.0, 10.0, 80.0), None).unwrap();
    eprintln!("mono {w}x{h}: {db_mono:.1} dB vs the left eye ({db_wrong:.1} dB at yaw −30°)");
    assert!(db_mono >= 25.0, "mono vs left eye: {db_mono:.1} dB");
    assert!(db_wrong < db_mono - 5.0, "{db_wrong:.1} dB at the wrong yaw");

    // Anaglyph: our anaglyph.png, not an eye.
    let shot = load(&shots.join("anaglyph.png"));
    let db_ana = psnr(&shot, &desktop_reference(&ana, w, h, 30.0, 10.0, 80.0), None).unwrap();
    let db_ana_left = psnr(&shot, &ref_left, None).unwrap();
    eprintln!("anaglyph: {db_ana:.1} dB vs anaglyph.png ({db_ana_left:.1} dB vs the left eye)");
    assert!(db_ana >= 25.0 && db_ana > db_ana_left + 5.0, "{db_ana:.1} / {db_ana_left:.1} dB");

    // Side by side: left eye in the left half, right eye in the right half.
    let sbs = load(&shots.join("sbs.png"));
    let half = w / 2;
    let (l, r) = (crop(&sbs, [0, 0, half, h]), crop(&sbs, [half, 0, w - half, h]));
    let db_l = psnr(&l, &desktop_reference(&left, half, h, 30.0, 10.0, 80.0), None).unwrap();
    let db_r = psnr(&r, &desktop_reference(&right, w - half, h, 30.0, 10.0, 80.0), None).unwrap();
    eprintln!("side by side: {db_l:.1} / {db_r:.1} dB");
    assert!(db_l >= 25.0 && db_r >= 25.0, "{db_l:.1} / {db_r:.1} dB");

    // 6-DoF: the mesh is drawn (not the background colour), and walking right changes the view.
    let (a, b) = (load(&shots.join("6dof.png")), load(&shots.join("6dof-moved.png")));
    let background = image::Rgb([0x10, 0x10, 0x18]);
    let drawn = a.pixels().filter(|&&p| p != background).count() as f64 / f64::from(a.width() * a.height());
    let moved = json(&shots.join("6dof-moved.json"));
    let x = moved["position"][0].as_f64().unwrap();
    let changed = a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count() as f64 / f64::from(a.width() * a.height());
    eprintln!(
        "6-DoF: {:.0}% of pixels drawn; walked {x:.2} m right, {:.0}% of pixels changed",
        100.0 * drawn,
        100.0 * changed
    );
    assert!(drawn > 0.3, "mesh covers {:.1}% of the canvas", 100.0 * drawn);
    assert!(x > 0.05 && x <= 0.5 + 1e-9, "walked {x} m");
    assert!(changed > 0.05, "{:.1}% changed", 100.0 * changed);
}

/// In an emulated headset (IWER's Meta Quest 3) the left eye sees left.png and the right eye
/// right.png. The folder's right eye is the left eye's negative, so swapped eyes cannot pass.
#[test]
fn in_webxr_each_eye_sees_its_own_image() {
    let dir = tempfile::tempdir().unwrap();
    let out = stereo_output(dir.path());
    let mut negative = load(&out.join("left.png"));
    negative.pixels_mut().for_each(|p| p.0 = p.0.map(|v| 255 - v));
    std::fs::remove_file(out.join("right.png")).unwrap();
    write_png(&out.join("right.png"), false, &image::DynamicImage::ImageRgb8(negative.clone())).unwrap();
    let server = Server::start(&out, &[]);
    let shots = dir.path().join("shots");
    browse(&server, &shots, &["xr"]);
    let shot = load(&shots.join("xr.png"));
    let state = json(&shots.join("xr.json"));
    assert_eq!(state["presenting"], true);
    let eyes = state["eyes"].as_array().unwrap();
    assert_eq!(eyes.len(), 2, "{state}");
    let left = load(&out.join("left.png"));
    for (eye, (img, name)) in eyes.iter().zip([(&left, "left"), (&negative, "right")]) {
        let (reference, rect) = eye_reference(img, eye, shot.height());
        let view = crop(&shot, rect);
        let other = if name == "left" { &negative } else { &left };
        let db = psnr(&view, &reference, None).unwrap();
        let db_other = psnr(&view, &eye_reference(other, eye, shot.height()).0, None).unwrap();
        eprintln!("XR {name} eye {rect:?}: {db:.1} dB vs its image, {db_other:.1} dB vs the other");
        assert!(db >= 25.0 && db_other < 15.0, "{name} eye: {db:.1} dB, other {db_other:.1} dB");
    }
    // The two eyes sit IPD apart along x (camera-to-world translations).
    let tx = |e: &serde_json::Value| e["world"][12].as_f64().unwrap();
    assert!(tx(&eyes[0]) < tx(&eyes[1]), "left eye left of right eye");
}

#[test]
fn an_empty_folder_shows_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let server = Server::start(&empty, &[]);
    let shots = dir.path().join("shots");
    browse(&server, &shots, &["empty"]);
    let v = json(&shots.join("empty.json"));
    let msg = v["message"].as_str().unwrap();
    assert_eq!(v["visible"], true);
    assert!(msg.contains("No stereo outputs") && msg.contains("empty") && msg.contains("cylstereo stereo"), "{msg}");
}

#[test]
fn the_server_serves_only_the_folder_and_stops_on_ctrl_c() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("left.png"), b"left").unwrap();
    std::fs::write(dir.path().join("secret.txt"), b"secret").unwrap();
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(dir.path().join("secret.txt"), out.join("link.txt")).unwrap();
        std::os::unix::fs::symlink(dir.path(), out.join("up")).unwrap();
    }
    let mut server = Server::start(&out, &[]);
    assert!(server.url.starts_with("http://127.0.0.1:"), "{}", server.url);
    let (status, body) = server.get("/out/left.png");
    assert_eq!((status.as_str(), body.as_slice()), ("HTTP/1.1 200 OK", &b"left"[..]));
    for bad in [
        "/out/../secret.txt",
        "/out/%2e%2e/secret.txt",
        "/out/..%2fsecret.txt",
        "/../secret.txt",
        "/out/link.txt",
        "/out/up/secret.txt",
    ] {
        let (status, body) = server.get(bad);
        assert!(status.contains("403") || status.contains("404"), "{bad}: {status}");
        assert!(!String::from_utf8_lossy(&body).contains("secret"), "{bad} leaked the file");
    }
    assert!(server.get("/out/link.txt").0.contains("403"));
    let listing: serde_json::Value = serde_json::from_slice(&server.get("/api/outputs").1).unwrap();
    assert_eq!(listing["files"], serde_json::json!(["left.png"]), "symlinks out of the folder are not listed");
    // Only loopback: nothing listens on the machine's other addresses (when it has one).
    if let Ok(sock) = std::net::UdpSocket::bind("0.0.0.0:0")
        && sock.connect("192.0.2.1:9").is_ok()
        && let Ok(local) = sock.local_addr()
        && !local.ip().is_loopback()
        && !local.ip().is_unspecified()
    {
        let r = TcpStream::connect_timeout(&std::net::SocketAddr::new(local.ip(), server.port), Duration::from_secs(2));
        assert!(r.is_err(), "reachable on {}", local.ip());
    }

    // Ctrl-C (SIGINT): a clean exit with status 0.
    #[cfg(unix)]
    {
        let pid = server.child.id().to_string();
        assert!(Command::new("kill").args(["-INT", &pid]).status().unwrap().success());
        let t = Instant::now();
        let status = loop {
            if let Some(st) = server.child.try_wait().unwrap() {
                break st;
            }
            assert!(t.elapsed() < Duration::from_secs(5), "still running 5 s after Ctrl-C");
            std::thread::sleep(Duration::from_millis(20));
        };
        let mut rest = String::new();
        server.child.stdout.as_mut().unwrap().read_to_string(&mut rest).unwrap();
        assert!(status.success(), "{status:?}");
        assert!(rest.contains("stopped"), "{rest}");
    }
}

/// `view PHOTO` converts the photo with `stereo` (depth from the bundled network) into `-o DIR`
/// and serves that folder; a second run reuses the outputs.
#[test]
fn view_of_a_photo_converts_it_first() {
    let dir = tempfile::tempdir().unwrap();
    let conv = dir.path().join("conv");
    let venice = common::sample("venice.exr");
    if cylstereo::depth::BUNDLED.is_none() {
        let out = common::run(&["view", s(&venice), "-o", s(&conv)]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains("--weights") && !err.contains("panicked"), "{err}");
        return;
    }
    let server = Server::start(&venice, &["-o", s(&conv)]);
    for name in ["left.png", "right.png", "venice_360_TB.jpg", "venice.vr.jpg", "mesh.glb"] {
        assert!(conv.join(name).is_file(), "{name} missing");
    }
    let listing: serde_json::Value = serde_json::from_slice(&server.get("/api/outputs").1).unwrap();
    assert!(listing["files"].as_array().unwrap().iter().any(|f| f == "venice_360_TB.jpg"), "{listing}");
    drop(server);
    let before = std::fs::metadata(conv.join("left.png")).unwrap().modified().unwrap();
    drop(Server::start(&venice, &["-o", s(&conv)]));
    assert_eq!(std::fs::metadata(conv.join("left.png")).unwrap().modified().unwrap(), before, "outputs reused");
}

#[test]
fn view_errors_name_the_path() {
    let out = common::run(&["view", "/nonexistent-cylstereo-folder"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("/nonexistent-cylstereo-folder") && !err.contains("panicked"),
        "{err}"
    );
}
