use super::*;
use crate::camera::{PanoCamera, Pose, ProjectionKind};
use crate::synth::assets::{Model, ModelClass, SurfaceClass};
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
    for seed in 0..50 {
        let w = world(seed);
        let Ground::Terrain(t) = &w.ground else { panic!("terrain") };
        let water_m = Material::Plain { color: [0.02, 0.045, 0.045], noise: 0.15, salt: 9 };
        let water = w.materials.iter().position(|m| *m == water_m);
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
fn photo_textures_dress_the_ground_and_paths() {
    use crate::synth::assets::PhotoTexture;
    use crate::synth::texture::{Texture, TextureLibrary};
    let mut lib = TextureLibrary::default();
    let grass = lib.push(Texture::from_srgb8("grass", 2, 2, &[40, 90, 20, 50, 100, 30, 45, 95, 25, 35, 85, 20]));
    let gravel = lib.push(Texture::from_srgb8("gravel", 1, 1, &[120, 110, 100]));
    let assets = Assets {
        textures: Arc::new(lib),
        photos: vec![
            PhotoTexture { texture: grass, class: SurfaceClass::Grass, repeat: 2.0 },
            PhotoTexture { texture: gravel, class: SurfaceClass::Gravel, repeat: 1.0 },
        ],
        models: Vec::new(),
    };
    let w = generate(&of_style(NatureStyle::Park), 3, &assets);
    let Ground::Terrain(t) = &w.ground else { panic!("terrain") };
    assert!(matches!(w.materials[usize::from(t.material)], Material::Photo { texture, .. } if texture == grass));
    assert!(w.materials.iter().any(|m| matches!(m, Material::Photo { texture, .. } if *texture == gravel)));
    assert!(Arc::ptr_eq(&w.textures, &assets.textures));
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

/// Renders three worlds per style at 1024 × 512, from a third of the way along the first walk
/// and from the middle of the last, to /tmp/nature_<style>_<seed>[_b].png
/// (`NATURE_SEEDS=1,2,3 cargo test --release --lib nature::tests::look -- --ignored --nocapture`).
#[test]
#[ignore = "writes images"]
fn look() {
    let big = PanoCamera::new(ProjectionKind::Equirect, 1024, 512).expect("camera");
    let opts = RenderOptions { noise: 0.0, seed: 0, frame: 0, shade: ShadeOptions::default() };
    let seeds: Vec<u64> = std::env::var("NATURE_SEEDS")
        .map(|s| s.split(',').filter_map(|v| v.parse().ok()).collect())
        .unwrap_or_else(|_| vec![1, 2, 3]);
    let view = |walk: &WalkPath, at: usize, height: f64| {
        let (p, q) = (walk[at], walk[(at + 1).min(walk.len() - 1)]);
        Pose::from_yaw_pitch_roll((q.x - p.x).atan2(q.z - p.z), 0.0, 0.0, p - DVec3::Y * height)
    };
    for style in NatureStyle::ALL {
        for &seed in &seeds {
            let t0 = std::time::Instant::now();
            let w = generate(&of_style(style), seed, &Assets::default());
            let gen_ms = t0.elapsed().as_secs_f64() * 1e3;
            let (first, last) = (w.walks[0].clone(), w.walks.last().expect("walks").clone());
            let scene = Scene::new(w);
            let snap = scene.at(0.0);
            let name = format!("/tmp/nature_{style:?}_{seed}.png").to_lowercase();
            render(&snap, &big, &view(&first, first.len() / 3, 1.5), &opts).to_rgb8().save(&name).expect("png");
            let b = name.replace(".png", "_b.png");
            render(&snap, &big, &view(&last, last.len() / 2, 1.6), &opts).to_rgb8().save(&b).expect("png");
            let world = &scene.world;
            let walked: f64 = world.walks.iter().flat_map(|w| w.windows(2)).map(|s| (s[1] - s[0]).length()).sum();
            println!(
                "{name}: {} statics, {} movers, {} walks ({walked:.0} m), generated in {gen_ms:.0} ms, \
                 max height {:.1} m",
                world.statics.len(),
                world.movers.len(),
                world.walks.len(),
                world.max_height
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

/// What ambient occlusion costs with and without marching the terrain: the same 8 rays per
/// hit point of a 512 × 128 cylinder frame, traced in the world and in a copy whose ground is
/// the plane `Y = 0` (rays from the terrain, nearly all upwards, then meet primitives only).
#[test]
#[ignore = "measures time"]
fn profile_ao_without_terrain() {
    use rayon::prelude::*;
    let cyl = PanoCamera::new(ProjectionKind::Cylinder { h_max: 1.0 }, 512, 128).expect("camera");
    // Shade.rs's cosine-weighted spherical Fibonacci set and Duff et al.'s tangent frame.
    let frame = |n: DVec3| {
        let sign = 1f64.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        (DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x), DVec3::new(b, sign + n.y * n.y * a, -n.y))
    };
    let dirs: Vec<DVec3> = (0..8)
        .map(|k| {
            let r2 = (f64::from(k) + 0.5) / 8.0;
            let phi = f64::from(k) * std::f64::consts::PI * (3.0 - 5f64.sqrt());
            DVec3::new(r2.sqrt() * phi.cos(), r2.sqrt() * phi.sin(), (1.0 - r2).sqrt())
        })
        .collect();
    for style in NatureStyle::ALL {
        for seed in [2u64, 5] {
            let w = generate(&of_style(style), seed, &Assets::default());
            let walk = &w.walks[0];
            let pose = Pose::from_yaw_pitch_roll(0.3, 0.0, 0.0, walk[walk.len() / 3] - DVec3::Y * 1.5);
            let mut plane = w.clone();
            plane.ground = Ground::Plane { material: 0 };
            let (st, sp) = (Scene::new(w), Scene::new(plane));
            let (snap_t, snap_p) = (st.at(0.0), sp.at(0.0));
            let world = &st.world;
            let points: Vec<(DVec3, DVec3)> = (0..512 * 128)
                .into_par_iter()
                .filter_map(|i| {
                    let d = pose.transform_vector(cyl.direction(f64::from(i % 512), f64::from(i / 512)));
                    let ray = Ray::new(pose.translation, d);
                    let hit = snap_t.trace(&ray)?;
                    let p = ray.at(hit.t);
                    let n = match hit.target {
                        crate::synth::scene::Target::Ground => match &world.ground {
                            Ground::Terrain(t) => t.normal(p.x, p.z),
                            _ => DVec3::NEG_Y,
                        },
                        crate::synth::scene::Target::Primitive { prim, face, .. } => {
                            prim.shape.surface(p, face, &world.meshes, d.normalize()).normal
                        }
                    };
                    Some((p, n))
                })
                .collect();
            let ao = |snap: &crate::synth::Snapshot<'_>| {
                fps_on_two_cores(4, |_| {
                    let hits: usize = points
                        .par_iter()
                        .map(|&(p, n)| {
                            let (t, b) = frame(n);
                            dirs.iter()
                                .filter(|h| {
                                    let dir = t * h.x + b * h.y + n * h.z;
                                    snap.trace_between(&Ray::new(p + n * 1e-3, dir), 0.0, 1.2).is_some()
                                })
                                .count()
                        })
                        .sum();
                    std::hint::black_box(hits);
                })
            };
            let (with, without) = (ao(&snap_t), ao(&snap_p));
            println!(
                "{style:?} {seed}: AO alone {:.0} ms/frame with the terrain, {:.0} ms without (2 cores)",
                1e3 / with,
                1e3 / without
            );
        }
    }
}

/// Frames per second on 2 cores of 512 × 128 cylinder frames (CPU time, so other load on the
/// machine matters little), for a town and four worlds per style from three points of their
/// first walk each, flat, with shadows, and with shadows and occlusion (the dataset default);
/// and how many primitives a grid cell lists
/// (`cargo test --release --lib nature::tests::profile -- --ignored --nocapture`).
#[test]
#[ignore = "measures time"]
fn profile() {
    let cyl = PanoCamera::new(ProjectionKind::Cylinder { h_max: 1.0 }, 512, 128).expect("camera");
    let shades = [
        ("flat", ShadeOptions::FLAT),
        ("shadows", ShadeOptions { shadows: true, ao_rays: 0 }),
        ("default", ShadeOptions::default()),
    ];
    let measure = |scene: &Scene, poses: &[Pose]| -> Vec<f64> {
        let snap = scene.at(0.0);
        shades
            .iter()
            .map(|&(_, shade)| {
                let opts = RenderOptions { noise: 0.0, seed: 0, frame: 0, shade };
                fps_on_two_cores(poses.len(), |k| drop(render(&snap, &cyl, &poses[k], &opts)))
            })
            .collect()
    };
    let town = crate::synth::town::generate(&crate::synth::TownConfig::default(), 1);
    let street = town.streets().expect("streets").clone();
    let poses: Vec<Pose> = (0..3)
        .map(|k| {
            let at = DVec3::new(street.xs[1] + 1.75, -1.6, street.zs[1] + 10.0 + 15.0 * f64::from(k));
            Pose::from_yaw_pitch_roll(0.3, 0.0, 0.0, at)
        })
        .collect();
    println!("town: {:.1?} frames/s (flat, shadows, default)", measure(&Scene::new(town), &poses));
    for style in NatureStyle::ALL {
        let mut sum = [0.0; 3];
        let (mut prims, mut entries) = (0.0, 0.0);
        for seed in 1..=4u64 {
            let w = generate(&of_style(style), seed, &Assets::default());
            let walk = &w.walks[0];
            let poses: Vec<Pose> = (1..=3u32)
                .map(|k| {
                    let at = walk[walk.len() * k as usize / 4] - DVec3::Y * 1.5;
                    Pose::from_yaw_pitch_roll(0.3 * f64::from(k), 0.0, 0.0, at)
                })
                .collect();
            let cells = (w.extent[2] - w.extent[0]) * (w.extent[3] - w.extent[1]) / (w.cell * w.cell);
            prims += w.statics.len() as f64 / 4.0;
            entries += w
                .statics
                .iter()
                .map(|p| {
                    let f = p.shape.footprint();
                    let n = |a: f64, b: f64| (b / w.cell).floor() - (a / w.cell).floor() + 1.0;
                    n(f[0], f[2]) * n(f[1], f[3])
                })
                .sum::<f64>()
                / cells
                / 4.0;
            // Frame time adds up: average the times, not the rates.
            for (s, fps) in sum.iter_mut().zip(measure(&Scene::new(w), &poses)) {
                *s += 1.0 / fps / 4.0;
            }
        }
        let fps: Vec<f64> = sum.iter().map(|t| 1.0 / t).collect();
        println!("{style:?}: {fps:.1?} frames/s (flat, shadows, default), {prims:.0} statics, {entries:.1} per cell");
    }
}
