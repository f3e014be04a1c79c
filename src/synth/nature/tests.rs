use super::*;
use crate::camera::{PanoCamera, Pose, ProjectionKind};
use crate::synth::assets::{Model, ModelClass};
use crate::synth::primitive::Ray;
use crate::synth::render::{RenderOptions, render};
use crate::synth::scene::Scene;
use crate::synth::shade::ShadeOptions;
use crate::synth::trimesh::{MeshMaterial, Triangle};

fn world(seed: u64) -> World {
    generate(&NatureConfig::default(), seed, &Assets::default())
}

fn of_style(style: NatureStyle) -> NatureConfig {
    let mut styles = [0.0; 3];
    styles[NatureStyle::ALL.iter().position(|&s| s == style).expect("listed")] = 1.0;
    NatureConfig { styles, ..NatureConfig::default() }
}

/// A 1 m cube model standing on its base (Y down, bottom-centre at the origin).
fn cube_model(class: ModelClass) -> Model {
    let c = |x: f64, y: f64, z: f64| DVec3::new(x - 0.5, -y, z - 0.5);
    let mut tris = Vec::new();
    let quads = [
        [c(0., 0., 0.), c(1., 0., 0.), c(1., 1., 0.), c(0., 1., 0.)],
        [c(0., 0., 1.), c(1., 0., 1.), c(1., 1., 1.), c(0., 1., 1.)],
        [c(0., 0., 0.), c(0., 1., 0.), c(0., 1., 1.), c(0., 0., 1.)],
        [c(1., 0., 0.), c(1., 1., 0.), c(1., 1., 1.), c(1., 0., 1.)],
        [c(0., 1., 0.), c(1., 1., 0.), c(1., 1., 1.), c(0., 1., 1.)],
    ];
    for q in quads {
        for t in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
            tris.push(Triangle { p: t, uv: [DVec2::ZERO; 3], material: 0 });
        }
    }
    let mesh = Arc::new(TriMesh::new(tris, vec![MeshMaterial { color: [0.3, 0.3, 0.3], texture: None }]));
    Model { name: "cube".into(), class, mesh, size: DVec3::ONE, elevation: 0.0, licence: "test" }
}

#[test]
fn worlds_differ_by_seed_and_repeat_for_a_seed() {
    let (a, b, c) = (world(1), world(1), world(2));
    assert_eq!(a.statics, b.statics);
    assert_eq!(a.walks, b.walks);
    assert_eq!(a.materials, b.materials);
    assert_eq!(a.movers, b.movers);
    assert_eq!(a.ground.height(37.0, 51.0), b.ground.height(37.0, 51.0));
    assert!(a.statics != c.statics);
    assert_eq!(a.kind, WorldKind::Nature);
    assert!(!a.walks.is_empty() && a.statics.len() > 100);
    // Every style comes up.
    let styles: std::collections::HashSet<_> = (0..30).map(|s| style_of(&NatureConfig::default(), s)).collect();
    assert_eq!(styles.len(), 3);
}

#[test]
fn walks_keep_their_clearance_over_50_seeds() {
    for seed in 0..50 {
        let w = world(seed);
        assert!(!w.walks.is_empty(), "seed {seed}: no walk");
        let Ground::Terrain(t) = &w.ground else { panic!("terrain") };
        assert!(t.lipschitz() < MAX_WALK_SLOPE, "seed {seed}: L = {}", t.lipschitz());
        for (i, walk) in w.walks.iter().enumerate() {
            let c = path_clearance(&w, walk);
            assert!(c >= WALK_CLEARANCE - 1e-9, "seed {seed} walk {i}: clearance {c}");
            for p in walk {
                assert!((p.y + t.height(p.x, p.z)).abs() < 1e-9, "walk points lie on the ground");
            }
            for s in walk.windows(2) {
                let run = DVec2::new(s[1].x - s[0].x, s[1].z - s[0].z).length();
                assert!((s[1].y - s[0].y).abs() < MAX_WALK_SLOPE * run, "seed {seed}: steep walk");
                assert!(run <= WALK_STEP + 1e-9);
            }
        }
    }
}

/// Unit directions of a 64-ray sphere (spherical Fibonacci).
fn sphere64() -> Vec<DVec3> {
    (0..64)
        .map(|k| {
            let y = 1.0 - 2.0 * (f64::from(k) + 0.5) / 64.0;
            let r = (1.0 - y * y).sqrt();
            let phi = f64::from(k) * std::f64::consts::PI * (3.0 - 5f64.sqrt());
            DVec3::new(r * phi.cos(), y, r * phi.sin())
        })
        .collect()
}

#[test]
fn cameras_on_the_walks_see_nothing_within_30_cm() {
    let dirs = sphere64();
    for seed in 0..50 {
        let scene = Scene::new(world(seed));
        let snap = scene.at(0.0);
        for walk in &scene.world.walks {
            // Every walk point and the middle of every segment.
            let mids = walk.windows(2).map(|w| (w[0] + w[1]) * 0.5);
            for p in walk.iter().copied().chain(mids).step_by(2) {
                let g = -scene.world.ground.height(p.x, p.z);
                for h in [1.1, 1.5, 1.9] {
                    let o = DVec3::new(p.x, g - h, p.z);
                    for &d in &dirs {
                        let hit = snap.trace_between(&Ray::new(o, d), 1e-9, 0.3);
                        assert!(hit.is_none(), "seed {seed}: hit {:?} within 0.3 m of {o}", hit.map(|h| h.t));
                    }
                }
            }
        }
    }
}

/// True when `y` (world) is at or below the ground at every `(x, z)` of `pts`.
fn grounded(t: &Terrain, y: f64, pts: &[(f64, f64)]) -> bool {
    pts.iter().all(|&(x, z)| y >= -t.height(x, z) - 1e-9)
}

fn foot_points(shape: &Shape) -> (f64, Vec<(f64, f64)>) {
    match *shape {
        Shape::Cylinder(c) => {
            let mut pts = vec![(c.x, c.z)];
            for k in 0..8 {
                let a = f64::from(k) * std::f64::consts::FRAC_PI_4;
                pts.push((c.x + c.radius * a.cos(), c.z + c.radius * a.sin()));
            }
            (c.y1, pts)
        }
        Shape::Box(b) => {
            let mut pts = Vec::new();
            for (i, j) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0), (0.0, 0.0)] {
                let (lx, lz) = (i * b.half.x, j * b.half.z);
                pts.push((b.centre.x + b.cos * lx + b.sin * lz, b.centre.z - b.sin * lx + b.cos * lz));
            }
            (b.centre.y + b.half.y, pts)
        }
        Shape::Ellipsoid(e) => (e.centre.y + e.radii.y, vec![(e.centre.x, e.centre.z)]),
        Shape::Mesh(m) => (m.hi.y, vec![(0.5 * (m.lo.x + m.hi.x), 0.5 * (m.lo.z + m.hi.z))]),
    }
}

#[test]
fn objects_sit_on_the_terrain() {
    for seed in 0..12 {
        let w = world(seed);
        let Ground::Terrain(t) = &w.ground else { panic!("terrain") };
        let water = w.materials.iter().position(|m| *m == Material::Plain { color: [0.02, 0.045, 0.045], noise: 0.15, salt: 9 });
        let mut objects: std::collections::BTreeMap<u32, bool> = std::collections::BTreeMap::new();
        for p in &w.statics {
            let (bottom, pts) = foot_points(&p.shape);
            let on = grounded(t, bottom, &pts);
            *objects.entry(p.object).or_default() |= on || water == Some(usize::from(p.material));
            // Trunks (bark cylinders starting near the ground) reach into it all round.
            if let (Shape::Cylinder(c), Material::Bark { .. }) = (&p.shape, &w.materials[usize::from(p.material)])
                && c.y1 > -t.height(c.x, c.z) - 0.3
            {
                assert!(on, "seed {seed}: trunk at ({}, {}) floats", c.x, c.z);
            }
        }
        let floating: Vec<_> = objects.iter().filter(|&(_, &on)| !on).map(|(o, _)| *o).collect();
        assert!(floating.is_empty(), "seed {seed}: objects {floating:?} touch no ground");
    }
}

#[test]
fn a_walk_view_has_ground_below_the_horizon_and_plausible_depths() {
    let camera = PanoCamera::new(ProjectionKind::Equirect, 256, 128).expect("camera");
    for style in NatureStyle::ALL {
        for seed in [3u64, 4] {
            let w = generate(&of_style(style), seed, &Assets::default());
            let walk = &w.walks[0];
            let p = walk[walk.len() / 2];
            let pose = Pose::from_yaw_pitch_roll(0.4, 0.0, 0.0, p - DVec3::Y * 1.5);
            let scene = Scene::new(w);
            let snap = scene.at(0.0);
            let opts = RenderOptions { noise: 0.0, seed: 0, frame: 0, shade: ShadeOptions::default() };
            let frame = render(&snap, &camera, &pose, &opts);
            let mut depths = Vec::new();
            for y in 0..128 {
                for x in 0..256 {
                    let d = frame.depth.data[(y * 256 + x) as usize];
                    let dir = pose.transform_vector(camera.direction(f64::from(x) + 0.5, f64::from(y) + 0.5));
                    if dir.y > 0.05 {
                        assert!(d.is_finite(), "{style:?} seed {seed}: sky below the horizon at ({x}, {y})");
                    }
                    // The band within 30° of the horizon, where depth tells open from closed.
                    if d.is_finite() && dir.y.abs() < 0.5 {
                        depths.push(d);
                    }
                }
            }
            assert!(frame.rgb.iter().all(|v| v.is_finite()));
            depths.sort_by(f32::total_cmp);
            let median = depths[depths.len() / 2];
            assert!((3.0..=40.0).contains(&median), "{style:?} seed {seed}: median depth {median}");
        }
    }
}

#[test]
fn models_mix_with_procedural_plants() {
    let assets = Assets {
        models: vec![cube_model(ModelClass::Tree), cube_model(ModelClass::Bench), cube_model(ModelClass::Bush)],
        ..Assets::default()
    };
    let cfg = NatureConfig { styles: [1.0, 0.0, 0.0], ..NatureConfig::default() };
    let w = generate(&cfg, 7, &assets);
    let meshes = w.statics.iter().filter(|p| matches!(p.shape, Shape::Mesh(_))).count();
    assert!(meshes > 10, "{meshes} model instances");
    assert!(w.meshes.len() <= 3, "meshes are shared");
    assert!(w.statics.iter().any(|p| matches!(p.shape, Shape::Ellipsoid(_))));
    for walk in &w.walks {
        assert!(path_clearance(&w, walk) >= WALK_CLEARANCE - 1e-9);
    }
}

#[test]
fn resampling_keeps_ends_and_spacing() {
    let line = [DVec2::ZERO, DVec2::new(3.0, 0.0), DVec2::new(3.0, 4.5)];
    let r = resample(&line, 2.0);
    assert_eq!(r[0], DVec2::ZERO);
    assert_eq!(*r.last().unwrap(), DVec2::new(3.0, 4.5));
    assert!(r.windows(2).all(|w| w[0].distance(w[1]) <= 2.0 + 1e-9));
    assert_eq!(r.len(), 5);
}

/// Renders three worlds per style at 1024 × 512 to /tmp/nature_*.png and times a 512 × 128
/// cylinder frame (`cargo test --release --lib nature::tests::look -- --ignored --nocapture`).
#[test]
#[ignore = "writes images and measures time"]
fn look() {
    let big = PanoCamera::new(ProjectionKind::Equirect, 1024, 512).expect("camera");
    let cyl = PanoCamera::new(ProjectionKind::Cylinder { h_max: 1.0 }, 512, 128).expect("camera");
    let opts = RenderOptions { noise: 0.0, seed: 0, frame: 0, shade: ShadeOptions::default() };
    let seeds: Vec<u64> = std::env::var("NATURE_SEEDS")
        .map(|s| s.split(',').filter_map(|v| v.parse().ok()).collect())
        .unwrap_or_else(|_| vec![1, 2, 3]);
    for style in NatureStyle::ALL {
        for &seed in &seeds {
            let t0 = std::time::Instant::now();
            let w = generate(&of_style(style), seed, &Assets::default());
            let gen_ms = t0.elapsed().as_secs_f64() * 1e3;
            let n = w.statics.len();
            let walk = w.walks[0].clone();
            let p = walk[walk.len() / 3];
            let q = walk[walk.len() / 3 + 1];
            let yaw = (q.x - p.x).atan2(q.z - p.z);
            let pose = Pose::from_yaw_pitch_roll(yaw, 0.0, 0.0, p - DVec3::Y * 1.5);
            let t0 = std::time::Instant::now();
            let scene = Scene::new(w);
            let grid_ms = t0.elapsed().as_secs_f64() * 1e3;
            let snap = scene.at(0.0);
            let frame = render(&snap, &big, &pose, &opts);
            let name = format!("/tmp/nature_{style:?}_{seed}.png").to_lowercase();
            frame.to_rgb8().save(&name).expect("png");
            let t0 = std::time::Instant::now();
            let reps = 5;
            for k in 0..reps {
                let pose = Pose::from_yaw_pitch_roll(yaw, 0.0, 0.0, walk[(walk.len() / 3 + k).min(walk.len() - 1)] - DVec3::Y * 1.5);
                render(&snap, &cyl, &pose, &opts);
            }
            let fps = f64::from(reps as u32) / t0.elapsed().as_secs_f64();
            println!(
                "{name}: {n} statics, gen {gen_ms:.0} ms, grid {grid_ms:.0} ms, 512x128 cylinder {fps:.1} frames/s, \
                 L = {:.3}, max height {:.1}",
                match &scene.world.ground { Ground::Terrain(t) => t.lipschitz(), _ => 0.0 },
                scene.world.max_height
            );
        }
    }
}

/// CPU seconds this process has used (user + system, from /proc/self/stat): unlike wall time
/// it hardly changes with what else the machine runs.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").expect("procfs");
    let fields: Vec<&str> = stat.rsplit_once(')').expect("comm").1.split_whitespace().collect();
    let ticks: f64 = fields[11].parse::<f64>().expect("utime") + fields[12].parse::<f64>().expect("stime");
    ticks / 100.0
}

/// Frames per second on 2 cores of `f` (a frame's rendering), from CPU time over `n` frames.
fn fps_on_two_cores(n: usize, mut f: impl FnMut(usize)) -> f64 {
    let c0 = cpu_seconds();
    for k in 0..n {
        f(k);
    }
    2.0 * n as f64 / (cpu_seconds() - c0)
}

#[test]
#[ignore = "measures time"]
fn profile() {
    let cyl = PanoCamera::new(ProjectionKind::Cylinder { h_max: 1.0 }, 512, 128).expect("camera");
    let town = crate::synth::town::generate(&crate::synth::TownConfig::default(), 1);
    let street = town.streets().expect("streets").clone();
    let town_pose = Pose::from_yaw_pitch_roll(0.3, 0.0, 0.0, DVec3::new(street.xs[1] + 1.75, -1.6, street.zs[1] + 10.0));
    let scenes: Vec<(String, Scene, Pose)> = std::iter::once(("town".to_string(), Scene::new(town), town_pose))
        .chain(NatureStyle::ALL.into_iter().map(|s| {
            let w = generate(&of_style(s), 2, &Assets::default());
            let walk = &w.walks[0];
            let p = walk[walk.len() / 3];
            (format!("{s:?}"), Scene::new(w.clone()), Pose::from_yaw_pitch_roll(0.3, 0.0, 0.0, p - DVec3::Y * 1.5))
        }))
        .collect();
    for (name, scene, pose) in &scenes {
        let snap = scene.at(0.0);
        for (label, shade) in [
            ("flat", ShadeOptions::FLAT),
            ("shadows", ShadeOptions { shadows: true, ao_rays: 0 }),
            ("default", ShadeOptions::default()),
        ] {
            let opts = RenderOptions { noise: 0.0, seed: 0, frame: 0, shade };
            let fps = fps_on_two_cores(8, |_| drop(render(&snap, &cyl, pose, &opts)));
            println!("{name} {label}: {fps:.1} frames/s on 2 cores");
        }
    }
}

#[test]
#[ignore = "measures time"]
fn profile_terrain() {
    let cyl = PanoCamera::new(ProjectionKind::Cylinder { h_max: 1.0 }, 512, 128).expect("camera");
    for s in NatureStyle::ALL {
        let w = generate(&of_style(s), 2, &Assets::default());
        let walk = &w.walks[0];
        let p = walk[walk.len() / 3];
        let pose = Pose::from_yaw_pitch_roll(0.3, 0.0, 0.0, p - DVec3::Y * 1.5);
        let Ground::Terrain(t) = &w.ground else { panic!() };
        println!("{s:?}: {} hills, {} waves, L {:.3}", t.hills.len(), t.waves.len(), t.lipschitz());
        let t0 = std::time::Instant::now();
        let mut acc = 0.0;
        for i in 0..1_000_000 {
            acc += t.height(f64::from(i % 1000) * 0.1, f64::from(i / 1000) * 0.1);
        }
        println!("  height(): {:.1} ns ({acc:.0})", t0.elapsed().as_secs_f64() * 1e3);
        let mut bare = w.clone();
        bare.statics.clear();
        for (name, world) in [("bare", bare), ("full", w)] {
            let scene = Scene::new(world);
            let snap = scene.at(0.0);
            for (label, shade) in [
                ("flat", ShadeOptions::FLAT),
                ("shadows", ShadeOptions { shadows: true, ao_rays: 0 }),
                ("default", ShadeOptions::default()),
            ] {
                let opts = RenderOptions { noise: 0.0, seed: 0, frame: 0, shade };
                let fps = fps_on_two_cores(8, |_| drop(render(&snap, &cyl, &pose, &opts)));
                println!("  {name} {label}: {fps:.1} frames/s on 2 cores");
            }
        }
    }
}

#[test]
#[ignore = "measures time"]
fn profile_counts() {
    let cyl = PanoCamera::new(ProjectionKind::Cylinder { h_max: 1.0 }, 512, 128).expect("camera");
    for s in NatureStyle::ALL {
        let w = generate(&of_style(s), 2, &Assets::default());
        let Ground::Terrain(t) = &w.ground else { panic!() };
        let walk = &w.walks[0];
        let p = walk[walk.len() / 3] - DVec3::Y * 1.5;
        // Mean march steps of primary rays over the bare terrain (a copy of Terrain::intersect).
        let (mut steps, mut rays) = (0usize, 0usize);
        for y in (0..128).step_by(4) {
            for x in (0..512).step_by(4) {
                let d = cyl.direction(f64::from(x), f64::from(y));
                let rate = t.lipschitz() * DVec2::new(d.x, d.z).length() + d.y.abs();
                let mut tt = 0.05;
                for _ in 0..400 {
                    steps += 1;
                    let q = p + d * tt;
                    let g = -q.y - t.height(q.x, q.z);
                    if g < 1e-6 {
                        break;
                    }
                    tt += g / rate;
                    if tt > 400.0 {
                        break;
                    }
                }
                rays += 1;
            }
        }
        let cells: f64 = w.statics.iter().map(|p| {
            let f = p.shape.footprint();
            (((f[2] / 2.0).floor() - (f[0] / 2.0).floor() + 1.0) * ((f[3] / 2.0).floor() - (f[1] / 2.0).floor() + 1.0)).max(1.0)
        }).sum();
        let n_cells = (w.extent[2] - w.extent[0]) * (w.extent[3] - w.extent[1]) / 4.0;
        let mut by_kind = std::collections::BTreeMap::new();
        for p in &w.statics {
            let f = p.shape.footprint();
            let c = (((f[2] / 2.0).floor() - (f[0] / 2.0).floor() + 1.0) * ((f[3] / 2.0).floor() - (f[1] / 2.0).floor() + 1.0)).max(1.0);
            let kind = match (&p.shape, &w.materials[usize::from(p.material)]) {
                (Shape::Ellipsoid(_), Material::Foliage { .. }) => "foliage",
                (Shape::Ellipsoid(_), _) => "ellipsoid",
                (Shape::Cylinder(_), _) => "cylinder",
                (Shape::Box(_), Material::Bark { .. }) => "branch",
                (Shape::Box(_), _) => "box",
                (Shape::Mesh(_), _) => "mesh",
            };
            let e = by_kind.entry(kind).or_insert((0usize, 0.0f64));
            e.0 += 1;
            e.1 += c / n_cells;
        }
        println!("  {by_kind:?}");
        println!(
            "{s:?}: {} statics, {:.1} per cell, {} hills {} waves, {:.1} march steps per primary ray",
            w.statics.len(), cells / n_cells, t.hills.len(), t.waves.len(), steps as f64 / rays as f64
        );
    }
}
