//! Fuzzing every loader on stable Rust: proptest mutates valid seed files (bit flips,
//! truncations, spliced chunks, huge declared sizes, odd numbers in text) and each mutated case
//! must load or fail cleanly — no panic, no hang ([`TIME_BOUND`]), peak memory under [`BUDGET`]
//! (counted by the allocator below) and an error naming the file.
//!
//! `cargo test --release --test fuzz` runs a short pass ([`SHORT_CASES`] per loader, the CI
//! run); `cargo test --release --test fuzz -- --ignored --exact long_fuzz_run --nocapture` runs
//! the long one (`CYLSTEREO_FUZZ_SECONDS`, default 600). See docs/reliability.md for what they
//! found.

mod common;

use cylstereo::camera::{Equirect, PanoCamera, read_tum};
use cylstereo::depth::{DispNetConfig, WeightsInfo, load_weights_bytes, read_weights_info, save_weights};
use cylstereo::export::{write_glb, write_obj};
use cylstereo::io::MemoryBudget;
use cylstereo::mesh::{Mesh, load_mesh};
use cylstereo::pano::{DepthMap, ReadOptions, read_depth, read_panorama, srgb8, write_depth_exr, write_depth_png16};
use cylstereo::render::raycast::AnalyticScene;
use cylstereo::train::data::{Dataset, load_sample};
use cylstereo::train::video::{VideoConfig, prepare_video};
use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use std::alloc::{GlobalAlloc, Layout, System};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

/// Memory one load may use: what `--memory-budget-mib 64` would allow. The seeds are ≤ 400 kB
/// and load in a few MiB, so a case that needs more has let a declared size drive an allocation.
const BUDGET: u64 = 64 << 20;
/// Longest one load may take. The slowest seed (the dataset) loads in ~20 ms; on this 2-core
/// machine with a training run beside it a case can be 50× slower, so 10 s only trips on a hang.
const TIME_BOUND: Duration = Duration::from_secs(10);
/// Cases per loader in the short (CI) run: 15 loaders × 128 cases take 12 s here (22 s with
/// another fuzz run beside it), well inside the 2 minutes CI allows.
const SHORT_CASES: u32 = 128;
/// Cases per target through the binary: each is a process start (~30 ms, a render ~0.3 s).
const BINARY_CASES: u32 = 12;
/// Allocations beyond this are refused (the process aborts with "memory allocation failed"),
/// so a runaway size cannot take the machine down before the budget check reports it.
const HARD_CAP: usize = 2 << 30;

/// The global allocator, counting live bytes and their peak.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

fn grew(n: usize) {
    let now = LIVE.fetch_add(n, Ordering::Relaxed) + n;
    PEAK.fetch_max(now, Ordering::Relaxed);
}

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if LIVE.load(Ordering::Relaxed) + l.size() > HARD_CAP {
            return std::ptr::null_mut();
        }
        let p = unsafe { System.alloc(l) };
        if !p.is_null() {
            grew(l.size());
        }
        p
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        if LIVE.load(Ordering::Relaxed) + l.size() > HARD_CAP {
            return std::ptr::null_mut();
        }
        let p = unsafe { System.alloc_zeroed(l) };
        if !p.is_null() {
            grew(l.size());
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) };
        LIVE.fetch_sub(l.size(), Ordering::Relaxed);
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        if new > l.size() && LIVE.load(Ordering::Relaxed) + (new - l.size()) > HARD_CAP {
            return std::ptr::null_mut();
        }
        let q = unsafe { System.realloc(p, l, new) };
        if !q.is_null() {
            if new >= l.size() {
                grew(new - l.size());
            } else {
                LIVE.fetch_sub(l.size() - new, Ordering::Relaxed);
            }
        }
        q
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// The fuzz tests run one at a time, so the allocator's peak belongs to one case.
static SERIAL: Mutex<()> = Mutex::new(());

/// One change to a file's bytes. Positions are drawn near the start half the time, where the
/// headers and declared sizes live.
#[derive(Debug, Clone)]
enum Mutation {
    /// Flip one bit.
    Flip { at: Pos, bit: u8 },
    /// Cut the file.
    Truncate { at: Pos },
    /// Copy a chunk of the file over another place (a spliced or duplicated chunk).
    Splice { from: Pos, to: Pos, len: usize },
    /// Overwrite 2, 4 or 8 bytes with a huge value (a declared size or count).
    Huge { at: Pos, width: usize, big_endian: bool, value: u64 },
    /// Replace the number at or after a position with an odd one (text formats' sizes, counts
    /// and indices).
    Number { at: Pos, text: &'static str },
    /// Delete a chunk.
    Delete { at: Pos, len: usize },
}

/// A position: within the first 1 kB (`head`) or anywhere.
#[derive(Debug, Clone)]
struct Pos {
    head: bool,
    index: Index,
}

impl Pos {
    fn get(&self, len: usize) -> usize {
        if len == 0 {
            return 0;
        }
        self.index.index(if self.head { len.min(1024) } else { len })
    }
}

/// Numbers that break parsers and size computations.
const ODD_NUMBERS: [&str; 10] =
    ["99999999999", "-1", "0", "4294967295", "4294967296", "1e308", "nan", "-0", "18446744073709551616", "65536"];

fn pos() -> impl Strategy<Value = Pos> {
    (any::<bool>(), any::<Index>()).prop_map(|(head, index)| Pos { head, index })
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        3 => (pos(), 0u8..8).prop_map(|(at, bit)| Mutation::Flip { at, bit }),
        2 => pos().prop_map(|at| Mutation::Truncate { at }),
        1 => (pos(), pos(), 1usize..512).prop_map(|(from, to, len)| Mutation::Splice { from, to, len }),
        2 => (pos(), prop_oneof![Just(2usize), Just(4), Just(8)], any::<bool>(),
              prop_oneof![Just(u64::MAX), Just(0x7FFF_FFFF), Just(0xFFFF_FFFF), Just(1 << 31), Just(0x10000), Just(0)])
            .prop_map(|(at, width, big_endian, value)| Mutation::Huge { at, width, big_endian, value }),
        2 => (pos(), prop::sample::select(&ODD_NUMBERS[..])).prop_map(|(at, text)| Mutation::Number { at, text }),
        1 => (pos(), 1usize..256).prop_map(|(at, len)| Mutation::Delete { at, len }),
    ]
}

/// Applies `m` to `b`.
fn apply(b: &mut Vec<u8>, m: &Mutation) {
    let len = b.len();
    match m {
        Mutation::Flip { at, bit } => {
            if len > 0 {
                let i = at.get(len);
                b[i] ^= 1 << bit;
            }
        }
        Mutation::Truncate { at } => b.truncate(at.get(len)),
        Mutation::Splice { from, to, len: n } => {
            let (f, t) = (from.get(len), to.get(len));
            let chunk: Vec<u8> = b[f..(f + n).min(len)].to_vec();
            let end = (t + chunk.len()).min(len);
            b[t..end].copy_from_slice(&chunk[..end - t]);
        }
        Mutation::Huge { at, width, big_endian, value } => {
            let bytes = if *big_endian { value.to_be_bytes() } else { value.to_le_bytes() };
            let bytes = if *big_endian { &bytes[8 - width..] } else { &bytes[..*width] };
            let i = at.get(len);
            let end = (i + bytes.len()).min(len);
            b[i..end].copy_from_slice(&bytes[..end - i]);
        }
        Mutation::Number { at, text } => {
            let start = at.get(len);
            if let Some(s) = b[start..].iter().position(u8::is_ascii_digit).map(|s| s + start) {
                let e = b[s..].iter().position(|c| !c.is_ascii_digit() && *c != b'.').map_or(len, |e| e + s);
                b.splice(s..e, text.bytes());
            }
        }
        Mutation::Delete { at, len: n } => {
            let i = at.get(len);
            b.drain(i..(i + n).min(len));
        }
    }
}

/// A loader under test.
struct Target {
    name: &'static str,
    /// Folder of valid files (the seed).
    seed: PathBuf,
    /// Files (relative to the seed) mutations go into; one per case.
    mutable: Vec<&'static str>,
    /// Loads the case folder; `Err` is the error's message.
    load: fn(&Path) -> Result<(), String>,
    /// Whether the error must name the mutated file itself; otherwise naming any file of the
    /// case folder is enough (e.g. a corrupt sample list naming the frame it points at).
    names_file: bool,
}

/// One case: a copy of the seed with `file` mutated, loaded under the time and memory bounds.
/// Returns whether the load failed (cleanly).
fn run_case(t: &Target, file: usize, muts: &[Mutation]) -> Result<bool, TestCaseError> {
    let dir = tempfile::tempdir().unwrap();
    copy_dir(&t.seed, dir.path());
    let rel = t.mutable[file % t.mutable.len()];
    let path = dir.path().join(rel);
    let mut bytes = std::fs::read(&path).unwrap();
    for m in muts {
        apply(&mut bytes, m);
    }
    std::fs::write(&path, &bytes).unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    let case_dir = dir.path().to_owned();
    let load = t.load;
    let base = LIVE.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    std::thread::spawn(move || {
        let r = std::panic::catch_unwind(|| load(&case_dir));
        let _ = tx.send(r);
    });
    let result = match rx.recv_timeout(TIME_BOUND) {
        Ok(r) => r,
        Err(_) => {
            return Err(TestCaseError::fail(format!("{}: {rel} hung (> {TIME_BOUND:?})", t.name)));
        }
    };
    let used = PEAK.load(Ordering::Relaxed).saturating_sub(base) as u64;
    let result = result.map_err(|p| {
        let msg = p.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| p.downcast_ref::<String>().cloned());
        let place = LAST_PANIC.lock().ok().and_then(|l| l.clone()).unwrap_or_default();
        TestCaseError::fail(format!("{}: {rel} panicked at {place}: {}", t.name, msg.unwrap_or_default()))
    })?;
    if used > BUDGET {
        return Err(TestCaseError::fail(format!(
            "{}: {rel} used {} MiB, over the {} MiB budget",
            t.name,
            used >> 20,
            BUDGET >> 20
        )));
    }
    if let Err(e) = &result {
        if std::env::var_os("CYLSTEREO_FUZZ_VERBOSE").is_some() {
            println!("  {}: {}", t.name, e.trim());
        }
        let want = if t.names_file {
            path.file_name().unwrap().to_str().unwrap().to_owned()
        } else {
            dir.path().display().to_string()
        };
        if !e.contains(&want) {
            return Err(TestCaseError::fail(format!("{}: error for {rel} does not name {want}: {e}", t.name)));
        }
    }
    Ok(result.is_err())
}

/// Runs `cases` cases of `t` with proptest's RNG seeded by `seed`; returns (cases, refused loads).
fn fuzz(t: &Target, cases: u32, seed: u64) -> Result<(u32, u32), String> {
    let mut cfg = Config::with_cases(cases);
    cfg.failure_persistence = None;
    // Shrinking re-runs the load many times; a few hundred steps find a small case.
    cfg.max_shrink_iters = 256;
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&seed.to_le_bytes());
    let mut runner = TestRunner::new_with_rng(cfg, TestRng::from_seed(RngAlgorithm::ChaCha, &key));
    let errors = std::cell::Cell::new(0u32);
    let strategy = (any::<usize>(), prop::collection::vec(mutation(), 1..4));
    runner
        .run(&strategy, |(file, muts)| {
            if run_case(t, file, &muts)? {
                errors.set(errors.get() + 1);
            }
            Ok(())
        })
        .map_err(|e| format!("{}: {e}", t.name))?;
    Ok((cases, errors.get()))
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let dst = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &dst);
        } else {
            std::fs::copy(e.path(), dst).unwrap();
        }
    }
}

fn msg<E: std::fmt::Display>(r: Result<impl Sized, E>) -> Result<(), String> {
    r.map(|_| ()).map_err(|e| e.to_string())
}

fn budget() -> MemoryBudget {
    MemoryBudget { bytes: BUDGET }
}

fn pano_opts() -> ReadOptions {
    ReadOptions { budget: budget(), ..ReadOptions::default() }
}

/// The seed folders, made once per test process.
struct Seeds {
    _dir: tempfile::TempDir,
    root: PathBuf,
}

fn seeds() -> &'static Seeds {
    static SEEDS: OnceLock<Seeds> = OnceLock::new();
    SEEDS.get_or_init(make_seeds)
}

/// A small textured panorama (the analytic scene) and its depth, the base of most seeds.
fn scene(w: u32, h: u32) -> (image::Rgb32FImage, DepthMap) {
    AnalyticScene::floor_and_objects().render_panorama(&PanoCamera::Equirect(Equirect::new(w, h).unwrap()))
}

fn make_seeds() -> Seeds {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().to_owned();
    let sub = |name: &str| {
        let p = root.join(name);
        std::fs::create_dir_all(&p).unwrap();
        p
    };
    let (img, depth) = scene(128, 64);
    let rgb8 = srgb8(&img).to_rgb8();
    rgb8.save(sub("jpeg").join("pano.jpg")).unwrap();
    rgb8.save(sub("png").join("pano.png")).unwrap();
    image::DynamicImage::ImageRgb32F(img.clone()).save(sub("hdr").join("pano.hdr")).unwrap();
    image::DynamicImage::ImageRgb32F(img.clone()).save(sub("exr").join("pano.exr")).unwrap();
    write_depth_exr(&sub("depth-exr").join("depth.exr"), &depth, false).unwrap();
    write_depth_png16(&sub("depth-png").join("depth.png"), &depth, false).unwrap();

    // Meshes: a textured quad strip (OBJ with MTL and PNG texture; GLB; glTF with a .bin).
    let mesh = textured_mesh(&rgb8);
    write_obj(&sub("obj").join("scene.obj"), &mesh, false).unwrap();
    let glb = sub("glb").join("scene.glb");
    write_glb(&glb, &mesh, false).unwrap();
    glb_to_gltf(&glb, &sub("gltf"));

    // Weights: a tiny untrained network (82 k parameters).
    let cfg = DispNetConfig { width: 0.05, ..DispNetConfig::default() };
    let dev = burn::tensor::Device::flex();
    let model = cfg.init(&dev);
    save_weights(&sub("weights").join("w.safetensors"), &model, &WeightsInfo::untrained(cfg, (128, 32), 0.8, 1), false)
        .unwrap();

    // A synthetic dataset (manifest, lists, frames, depth, poses) from the binary.
    let ds = root.join("dataset");
    common::run_ok(&[
        "synth",
        "--towns",
        "2",
        "--drives",
        "1",
        "--frames",
        "4",
        "--size",
        "128x32",
        "--fov",
        "360",
        "--min-step",
        "0",
        "-o",
        ds.to_str().unwrap(),
    ]);
    std::fs::copy(ds.join("dataset.json"), sub("manifest").join("dataset.json")).unwrap();
    let mut tum = String::from("# timestamp tx ty tz qx qy qz qw\n");
    tum += &std::fs::read_to_string(ds.join("train/town00_drive00/poses.txt")).unwrap();
    std::fs::write(sub("tum").join("poses.txt"), tum).unwrap();

    // A video frame folder: four moving equirectangular frames, JPEG and PNG.
    let frames = sub("video").join("frames");
    std::fs::create_dir_all(&frames).unwrap();
    for k in 0..4u32 {
        let shifted = image::RgbImage::from_fn(64, 32, |x, y| *rgb8.get_pixel((x * 2 + k * 9) % 128, y * 2));
        let ext = if k % 2 == 0 { "jpg" } else { "png" };
        shifted.save(frames.join(format!("{k:03}.{ext}"))).unwrap();
    }
    Seeds { _dir: dir, root }
}

/// A 16×4 grid on a cylinder textured with `tex`.
fn textured_mesh(tex: &image::RgbImage) -> Mesh {
    let (w, h) = (16u32, 4u32);
    let mut m = Mesh { uvs: Some(Vec::new()), texture: Some(tex.clone()), ..Default::default() };
    for y in 0..h {
        for x in 0..=w {
            let a = x as f32 / w as f32 * std::f32::consts::TAU;
            m.positions.push([a.sin() * 3.0, y as f32 - 1.5, a.cos() * 3.0]);
            m.uvs.as_mut().unwrap().push([x as f32 / w as f32, y as f32 / (h - 1) as f32]);
        }
    }
    for y in 0..h - 1 {
        for x in 0..w {
            let (a, b) = (y * (w + 1) + x, y * (w + 1) + x + 1);
            m.indices.extend([a, a + w + 1, b, b, a + w + 1, b + w + 1]);
        }
    }
    m
}

/// Rewrites a GLB as `scene.gltf` (JSON) + `scene.bin` in `dir`.
fn glb_to_gltf(glb: &Path, dir: &Path) {
    let bytes = std::fs::read(glb).unwrap();
    let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let mut json: serde_json::Value = serde_json::from_slice(&bytes[20..20 + json_len]).unwrap();
    let bin_start = 20 + json_len + 8;
    let bin_len = u32::from_le_bytes(bytes[20 + json_len..24 + json_len].try_into().unwrap()) as usize;
    std::fs::write(dir.join("scene.bin"), &bytes[bin_start..bin_start + bin_len]).unwrap();
    json["buffers"][0]["uri"] = "scene.bin".into();
    std::fs::write(dir.join("scene.gltf"), serde_json::to_vec_pretty(&json).unwrap()).unwrap();
}

fn targets() -> Vec<Target> {
    let root = &seeds().root;
    let t = |name: &'static str,
             dir: &str,
             mutable: Vec<&'static str>,
             load: fn(&Path) -> Result<(), String>,
             names_file: bool| Target { name, seed: root.join(dir), mutable, load, names_file };
    vec![
        t("panorama-jpeg", "jpeg", vec!["pano.jpg"], |d| msg(read_panorama(&d.join("pano.jpg"), &pano_opts())), true),
        t("panorama-png", "png", vec!["pano.png"], |d| msg(read_panorama(&d.join("pano.png"), &pano_opts())), true),
        t("panorama-exr", "exr", vec!["pano.exr"], |d| msg(read_panorama(&d.join("pano.exr"), &pano_opts())), true),
        t("panorama-hdr", "hdr", vec!["pano.hdr"], |d| msg(read_panorama(&d.join("pano.hdr"), &pano_opts())), true),
        t("depth-exr", "depth-exr", vec!["depth.exr"], |d| msg(read_depth(&d.join("depth.exr"), budget())), true),
        t("depth-png", "depth-png", vec!["depth.png"], |d| msg(read_depth(&d.join("depth.png"), budget())), true),
        t(
            "mesh-obj",
            "obj",
            vec!["scene.obj", "scene.mtl", "scene.png"],
            |d| msg(load_mesh(&d.join("scene.obj"))),
            false,
        ),
        t("mesh-glb", "glb", vec!["scene.glb"], |d| msg(load_mesh(&d.join("scene.glb"))), true),
        t("mesh-gltf", "gltf", vec!["scene.gltf", "scene.bin"], |d| msg(load_mesh(&d.join("scene.gltf"))), false),
        t("weights-info", "weights", vec!["w.safetensors"], |d| msg(read_weights_info(&d.join("w.safetensors"))), true),
        t(
            "weights-load",
            "weights",
            vec!["w.safetensors"],
            |d| {
                let p = d.join("w.safetensors");
                msg(load_weights_bytes(&p, std::fs::read(&p).unwrap(), &burn::tensor::Device::flex()))
            },
            true,
        ),
        t("manifest", "manifest", vec!["dataset.json"], |d| msg(cylstereo::synth::manifest::Manifest::read(d)), true),
        t(
            "dataset",
            "dataset",
            vec![
                "dataset.json",
                "train.txt",
                "train/town00_drive00/fov360/rgb/000001.png",
                "train/town00_drive00/fov360/depth/000001.exr",
            ],
            |d| {
                let ds = Dataset::open(d, "train", 360).map_err(|e| e.to_string())?;
                for s in &ds.samples {
                    load_sample(s, (128, 32)).map_err(|e| e.to_string())?;
                }
                Ok(())
            },
            false,
        ),
        t("tum", "tum", vec!["poses.txt"], |d| msg(read_tum(&d.join("poses.txt"))), true),
        t(
            "video-frames",
            "video",
            vec!["frames/000.jpg", "frames/001.png", "frames/002.jpg"],
            |d| {
                let cfg = VideoConfig {
                    size: (64, 16),
                    h_max: 0.8,
                    fps: 5.0,
                    min_diff: 0.0,
                    force: false,
                    allow_truncated: false,
                };
                msg(prepare_video(&d.join("frames"), &d.join("out"), &cfg, &mut |_, _| {}))
            },
            true,
        ),
    ]
}

/// Where the last case thread panicked.
static LAST_PANIC: Mutex<Option<String>> = Mutex::new(None);

/// Panics of the (unnamed) case threads are reported as test failures with their message, so
/// the default hook's message and backtrace for each of them (many, while shrinking) is dropped;
/// the test threads (named after their test) keep the default hook.
fn quiet_case_panics() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if std::thread::current().name().is_some() {
                default(info);
            } else if let Ok(mut last) = LAST_PANIC.lock() {
                *last = info.location().map(ToString::to_string);
            }
        }));
    });
}

/// Runs the binary with `args` (those starting with `@` are paths in the case folder `dir`):
/// `Err(stderr)` on an ordinary failure
/// (exit 1); a panic, which `main` reports with exit status 70, or a signal fails the case.
fn binary(dir: &Path, args: &[&str]) -> Result<(), String> {
    let args: Vec<String> = args
        .iter()
        .map(|a| a.strip_prefix('@').map_or_else(|| (*a).to_owned(), |p| dir.join(p).display().to_string()))
        .collect();
    let out = std::process::Command::new(common::bin()).args(&args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    match out.status.code() {
        Some(0) => Ok(()),
        Some(1) => Err(err),
        other => panic!("{args:?} exited with {other:?}: {err}"),
    }
}

/// The same mutations through the binary: the photo and depth formats through `info`, the
/// meshes through `stereo --mesh` (rendered on the GPU, small) and the weights through `depth`.
fn binary_targets() -> Vec<Target> {
    let root = &seeds().root;
    let t = |name: &'static str, dir: &str, mutable: Vec<&'static str>, load: fn(&Path) -> Result<(), String>| Target {
        name,
        seed: root.join(dir),
        mutable,
        load,
        names_file: true,
    };
    vec![
        t("bin-jpeg", "jpeg", vec!["pano.jpg"], |d| binary(d, &["info", "@pano.jpg"])),
        t("bin-png", "png", vec!["pano.png"], |d| binary(d, &["info", "@pano.png"])),
        t("bin-exr", "exr", vec!["pano.exr"], |d| binary(d, &["info", "@pano.exr"])),
        t("bin-hdr", "hdr", vec!["pano.hdr"], |d| binary(d, &["info", "@pano.hdr"])),
        t("bin-depth-exr", "depth-exr", vec!["depth.exr"], |d| binary(d, &["info", "@depth.exr"])),
        t("bin-glb", "glb", vec!["scene.glb"], |d| {
            binary(d, &["stereo", "--mesh", "@scene.glb", "--size", "64x32", "-o", "@out"])
        }),
        t("bin-obj", "obj", vec!["scene.obj"], |d| {
            binary(d, &["stereo", "--mesh", "@scene.obj", "--size", "64x32", "-o", "@out"])
        }),
        t("bin-weights", "weights", vec!["w.safetensors"], |d| {
            std::fs::copy(seeds().root.join("png/pano.png"), d.join("pano.png")).unwrap();
            binary(d, &["depth", "@pano.png", "--weights", "@w.safetensors", "-o", "@depth.exr"])
        }),
    ]
}

#[test]
fn the_binary_never_panics_on_mutated_inputs() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    quiet_case_panics();
    let started = Instant::now();
    let mut findings = Vec::new();
    for t in binary_targets() {
        let dir = tempfile::tempdir().unwrap();
        copy_dir(&t.seed, dir.path());
        (t.load)(dir.path()).unwrap_or_else(|e| panic!("{}: seed does not load: {e}", t.name));
        match fuzz(&t, BINARY_CASES, 7) {
            Ok((n, refused)) => println!("{:<14} {n:>4} cases, {refused:>4} refused", t.name),
            Err(e) => findings.push(e),
        }
    }
    println!("binary fuzz run: {:.1} s", started.elapsed().as_secs_f64());
    assert!(findings.is_empty(), "{}", findings.join("\n"));
}

/// Runs every target for `cases` cases; prints per-target counts and returns (cases, refused
/// loads, findings). A finding stops its target's run, after proptest has shrunk it.
fn run_all(cases: u32, seed: u64) -> (u32, u32, Vec<String>) {
    quiet_case_panics();
    let (mut n, mut refused, mut findings) = (0, 0, Vec::new());
    for t in targets() {
        let started = Instant::now();
        match fuzz(&t, cases, seed) {
            Ok((a, b)) => {
                println!("{:<14} {a:>6} cases, {b:>6} refused, {:.1} s", t.name, started.elapsed().as_secs_f64());
                n += a;
                refused += b;
            }
            Err(e) => {
                println!("{:<14} FINDING: {e}", t.name);
                findings.push(e);
            }
        }
    }
    (n, refused, findings)
}

#[test]
fn every_loader_survives_mutated_seeds() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let started = Instant::now();
    let (n, refused, findings) = run_all(SHORT_CASES, 19);
    println!("short fuzz run: {n} cases, {refused} refused with an error, {:.1} s", started.elapsed().as_secs_f64());
    assert!(findings.is_empty(), "{}", findings.join("\n"));
    // Most mutations must actually break the file, or the harness is not testing the loaders.
    assert!(refused > n / 3, "only {refused} of {n} mutated files were refused");
}

/// Every seed is valid: the mutations start from files the loaders accept.
#[test]
fn seeds_load() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    for t in targets() {
        let dir = tempfile::tempdir().unwrap();
        copy_dir(&t.seed, dir.path());
        (t.load)(dir.path()).unwrap_or_else(|e| panic!("{}: seed does not load: {e}", t.name));
    }
}

/// The long run: rounds of every loader with fresh RNG seeds until `CYLSTEREO_FUZZ_SECONDS`
/// (default 600) have passed. Each round runs in a child process ([`fuzz_round`]), so a finding
/// that aborts (an allocation over [`HARD_CAP`]) is recorded and the run goes on.
#[test]
#[ignore]
fn long_fuzz_run() {
    let seconds: u64 = std::env::var("CYLSTEREO_FUZZ_SECONDS").ok().and_then(|s| s.parse().ok()).unwrap_or(600);
    let started = Instant::now();
    let (mut n, mut refused, mut round, mut findings) = (0u64, 0u64, 0u64, Vec::new());
    while started.elapsed() < Duration::from_secs(seconds) {
        round += 1;
        let out = std::process::Command::new(std::env::current_exe().unwrap())
            .args(["--exact", "fuzz_round", "--ignored", "--nocapture", "--test-threads", "1"])
            .env("CYLSTEREO_FUZZ_ROUND", (1000 + round).to_string())
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr);
        for line in text.lines() {
            if let Some(rest) = line.strip_prefix("round totals: ") {
                let v: Vec<u64> = rest.split_whitespace().filter_map(|w| w.parse().ok()).collect();
                n += v[0];
                refused += v[1];
            }
            if line.contains("FINDING") {
                findings.push(format!("round {round}: {line}"));
            }
        }
        if !out.status.success() {
            // The whole report, with proptest's minimal failing input.
            println!("round {round} failed:\n{text}");
        }
        if !out.status.success() && !text.contains("FINDING") {
            let tail: Vec<&str> = text.lines().rev().take(12).collect();
            findings.push(format!(
                "round {round}: child failed ({}): {}",
                out.status,
                tail.into_iter().rev().collect::<Vec<_>>().join(" | ")
            ));
        }
        println!(
            "round {round}: {n} cases so far, {} findings, {:.0} s",
            findings.len(),
            started.elapsed().as_secs_f64()
        );
    }
    println!(
        "long fuzz run: {n} cases in {round} rounds, {refused} refused with an error, {} findings, {:.0} s",
        findings.len(),
        started.elapsed().as_secs_f64()
    );
    assert!(findings.is_empty(), "{}", findings.join("\n"));
}

/// One round of the long run (200 cases per loader, RNG seed `CYLSTEREO_FUZZ_ROUND`); run by
/// [`long_fuzz_run`] in a child process.
#[test]
#[ignore]
fn fuzz_round() {
    let Some(seed) = std::env::var("CYLSTEREO_FUZZ_ROUND").ok().and_then(|s| s.parse().ok()) else {
        return;
    };
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let (n, refused, findings) = run_all(200, seed);
    println!("round totals: {n} {refused}");
    assert!(findings.is_empty(), "{}", findings.join("\n"));
}

/// The findings of the fuzz runs (docs/reliability.md), each as the smallest input that showed it.
mod regressions {
    use super::*;

    fn refused(file: &Path, load: impl FnOnce(&Path) -> Result<(), String>) -> String {
        let e = load(file).expect_err("must be refused");
        assert!(e.contains(file.file_name().unwrap().to_str().unwrap()), "{e}");
        e
    }

    /// tobj 4.0.5 panicked on an MTL colour with fewer than three values.
    #[test]
    fn mtl_colour_with_one_value() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("a.mtl"), "newmtl m\nKd 0.5\n").unwrap();
        let obj = dir.path().join("a.obj");
        std::fs::write(&obj, "mtllib a.mtl\nusemtl m\nv 0 0 1\nv 1 0 1\nv 0 1 1\nf 1 2 3\n").unwrap();
        let e = refused(&obj, |p| msg(load_mesh(p)));
        assert!(e.contains("material"), "{e}");
    }

    /// gltf 1.4.1 allocated the length a GLB header declares (here 4 GiB) before reading it.
    #[test]
    fn glb_declaring_4_gib() {
        let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let dir = tempfile::tempdir().unwrap();
        let mut bytes = std::fs::read(seeds().root.join("glb/scene.glb")).unwrap();
        bytes[8..12].copy_from_slice(&0xFFFF_FFF0u32.to_le_bytes());
        let file = dir.path().join("a.glb");
        std::fs::write(&file, &bytes).unwrap();
        let base = LIVE.load(Ordering::Relaxed);
        PEAK.store(base, Ordering::Relaxed);
        refused(&file, |p| msg(load_mesh(p)));
        assert!(PEAK.load(Ordering::Relaxed) - base < BUDGET as usize);
    }

    /// gltf 1.4.1 panicked on an image in a buffer view without a MIME type.
    #[test]
    fn gltf_image_without_mime_type() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("a.gltf");
        std::fs::write(
            &file,
            r#"{"asset":{"version":"2.0"},
            "buffers":[{"byteLength":4,"uri":"data:application/octet-stream;base64,AAAAAA=="}],
            "bufferViews":[{"buffer":0,"byteLength":4}],"images":[{"bufferView":0}],"scenes":[{"nodes":[]}]}"#,
        )
        .unwrap();
        let e = refused(&file, |p| msg(load_mesh(p)));
        assert!(e.contains("mimeType"), "{e}");
    }

    /// gltf 1.4.1 panicked on an image whose buffer view runs past its buffer.
    #[test]
    fn gltf_image_view_past_its_buffer() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("a.gltf");
        std::fs::write(
            &file,
            r#"{"asset":{"version":"2.0"},
            "buffers":[{"byteLength":4,"uri":"data:application/octet-stream;base64,AAAAAA=="}],
            "bufferViews":[{"buffer":0,"byteLength":4294968655}],"images":[{"bufferView":0,"mimeType":"image/png"}],
            "scenes":[{"nodes":[]}]}"#,
        )
        .unwrap();
        let e = refused(&file, |p| msg(load_mesh(p)));
        assert!(e.contains("lies outside its 4-byte buffer"), "{e}");
    }

    /// A glTF triangle: three positions (36 bytes) and, at byte 36, three u16 indices, read
    /// through an index accessor of component type `indices`; `view0` is spliced into the
    /// positions' buffer view.
    fn triangle_gltf(dir: &Path, indices: &str, view0: &str) -> PathBuf {
        let file = dir.join("t.gltf");
        let data = "AAAAAAAAAAAAAIA/AACAPwAAAAAAAIA/AAAAAAAAgD8AAIA/AAABAAIAAAA=";
        let text = format!(
            r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],
            "buffers":[{{"byteLength":44,"uri":"data:application/octet-stream;base64,{data}"}}],
            "bufferViews":[{{"buffer":0,"byteLength":36{view0}}},{{"buffer":0,"byteOffset":36,"byteLength":6}}],
            "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,1],"max":[1,1,1]}},
                         {{"bufferView":1,"componentType":{indices},"count":3,"type":"SCALAR"}}]}}"#
        );
        std::fs::write(&file, text).unwrap();
        file
    }

    /// gltf 1.4.1 hit `unreachable!` reading indices of a float accessor.
    #[test]
    fn gltf_float_indices() {
        let dir = tempfile::tempdir().unwrap();
        // The intact triangle loads: the case differs from it in the one field only.
        load_mesh(&triangle_gltf(dir.path(), "5123", "")).unwrap();
        let e = refused(&triangle_gltf(dir.path(), "5126", ""), |p| msg(load_mesh(p)));
        assert!(e.contains("indices accessor 1 is F32 Scalar"), "{e}");
    }

    /// A byte stride shorter than a position would trip an assertion in gltf's reader.
    #[test]
    fn gltf_stride_shorter_than_a_position() {
        let dir = tempfile::tempdir().unwrap();
        let e = refused(&triangle_gltf(dir.path(), "5123", r#","byteStride":4"#), |p| msg(load_mesh(p)));
        assert!(e.contains("byte stride 4 is shorter than its 12-byte elements"), "{e}");
    }

    /// gltf-json 1.4.1's validator panicked on a POSITION accessor index past the accessors.
    #[test]
    fn gltf_position_accessor_missing() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("a.gltf");
        std::fs::write(
            &file,
            r#"{"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}]}"#,
        )
        .unwrap();
        let e = refused(&file, |p| msg(load_mesh(p)));
        assert!(e.contains("POSITION accessor 0 does not exist"), "{e}");
    }
}
