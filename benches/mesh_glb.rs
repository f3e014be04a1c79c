//! Benchmark: mesh + GLB write for a 2048×512 cylindrical panorama.
//!
//! Prints the time and peak heap memory of `build_mesh` + `write_glb` (vertex colours, default
//! cuts), the ratio against the targets (300 ms, 300 MB) and against a reference measured in the
//! same run: writing the same number of bytes to the same folder (the I/O floor).
//! Run: `cargo bench --bench mesh_glb`.

use cylstereo::camera::{PanoCamera, ProjectionKind};
use cylstereo::export::write_glb;
use cylstereo::mesh::{MeshOptions, build_mesh};
use cylstereo::pano::{DepthMap, ReadOptions, read_panorama};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// Counts live heap bytes and their peak.
struct Counting;
static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(l) };
        if !p.is_null() {
            let now = LIVE.fetch_add(l.size(), Ordering::Relaxed) + l.size();
            PEAK.fetch_max(now, Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) };
        LIVE.fetch_sub(l.size(), Ordering::Relaxed);
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Repetitions; the minimum is reported (least disturbed by other processes).
const RUNS: usize = 5;

fn main() {
    let (w, h) = (2048u32, 512u32);
    let sample = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/samples/city.exr");
    let pano = read_panorama(&sample, &ReadOptions::default()).expect("bundled sample");
    let cyl = PanoCamera::new(ProjectionKind::Cylinder { h_max: 1.0 }, w, h).unwrap();
    let pano = pano.reprojected(cyl);
    // A room with a foreground object, so the cut tests do real work.
    let depth = DepthMap::from_fn(w, h, |x, y| {
        if (900..1100).contains(&x) && (200..400).contains(&y) { 1.5 } else { 4.0 + (x % 256) as f32 / 128.0 }
    });
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bench.glb");

    let mut best = f64::INFINITY;
    let mut peak_mb = 0.0f64;
    let mut bytes = 0u64;
    for _ in 0..RUNS {
        let _ = std::fs::remove_file(&out);
        let base = LIVE.load(Ordering::Relaxed);
        PEAK.store(base, Ordering::Relaxed);
        let t = Instant::now();
        let mesh = build_mesh(&pano, &depth, &MeshOptions::default()).unwrap();
        write_glb(&out, &mesh, true).unwrap();
        drop(mesh);
        best = best.min(t.elapsed().as_secs_f64());
        peak_mb = peak_mb.max((PEAK.load(Ordering::Relaxed) - base) as f64 / 1e6);
        bytes = std::fs::metadata(&out).unwrap().len();
    }

    let raw = vec![7u8; bytes as usize];
    let raw_path = dir.path().join("raw.bin");
    let mut floor = f64::INFINITY;
    for _ in 0..RUNS {
        let t = Instant::now();
        std::fs::write(&raw_path, &raw).unwrap();
        floor = floor.min(t.elapsed().as_secs_f64());
    }

    println!("mesh + GLB write, {w}x{h}, {} threads, best of {RUNS}", rayon::current_num_threads());
    println!("  time        {:8.1} ms   (target 300 ms: {:.2}x of budget)", best * 1e3, best / 0.3);
    println!("  peak heap   {peak_mb:8.1} MB   (target 300 MB: {:.2}x of budget)", peak_mb / 300.0);
    println!("  GLB size    {:8.1} MB", bytes as f64 / 1e6);
    println!(
        "  reference: writing {:.1} MB raw takes {:.1} ms -> mesh+GLB is {:.1}x the I/O floor",
        bytes as f64 / 1e6,
        floor * 1e3,
        best / floor
    );
}
