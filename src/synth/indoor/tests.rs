use super::plan::{Axis, DM, OpeningKind};
use super::props::PieceKind;
use super::*;
use crate::camera::{PanoCamera, Pose, ProjectionKind};
use crate::synth::primitive::Ray;
use crate::synth::render::{RenderOptions, render};
use crate::synth::scene::Scene;
use crate::synth::shade::ShadeOptions;
use crate::synth::trimesh::{MeshMaterial, Triangle};

fn world(seed: u64) -> World {
    generate(&IndoorConfig::default(), seed, &Assets::default())
}

/// Points every `step` metres along a path.
fn samples(path: &WalkPath, step: f64) -> Vec<DVec3> {
    let mut out = Vec::new();
    for w in path.windows(2) {
        let n = ((w[1] - w[0]).length() / step).ceil().max(1.0) as usize;
        for i in 0..n {
            out.push(w[0].lerp(w[1], i as f64 / n as f64));
        }
    }
    out.extend(path.last().copied());
    out
}

/// 64 directions: 16 azimuths at 4 elevations (−45°, −15°, 15°, 45°).
fn directions() -> Vec<DVec3> {
    let mut v = Vec::new();
    for e in [-45f64, -15.0, 15.0, 45.0] {
        for a in 0..16 {
            let az = f64::from(a) * std::f64::consts::TAU / 16.0 + 0.1;
            let (ce, se) = (e.to_radians().cos(), e.to_radians().sin());
            v.push(DVec3::new(az.sin() * ce, -se, az.cos() * ce));
        }
    }
    v
}

#[test]
fn worlds_differ_by_seed_and_repeat_for_a_seed() {
    let (a, b, c) = (world(1), world(1), world(2));
    assert_eq!(a.statics, b.statics);
    assert_eq!(a.materials, b.materials);
    assert_eq!(a.walks, b.walks);
    assert_eq!(a.light, b.light);
    assert!(a.statics != c.statics);
    assert_eq!(a.kind, WorldKind::Indoor);
    assert!(!a.walks.is_empty() && a.walks[0].len() >= 3);
    assert!(a.statics.len() > 100, "{}", a.statics.len());
    assert!(!a.light.lamps.is_empty());
}

#[test]
fn plans_have_the_documented_sizes() {
    let cfg = IndoorConfig::default();
    let mut kinds = std::collections::BTreeSet::new();
    let mut l_rooms = 0;
    for seed in 0..60 {
        let plan = plan::generate(&cfg, &mut Rng::derive(seed, 0));
        assert!((2..=7).contains(&plan.rooms.len()), "seed {seed}: {} rooms", plan.rooms.len());
        for room in &plan.rooms {
            kinds.insert(room.kind);
            l_rooms += usize::from(room.rects.len() == 2);
            assert!((2.3..=4.0).contains(&room.ceiling), "seed {seed}: ceiling {}", room.ceiling);
            for r in &room.rects {
                let (w, d) = (f64::from(r.w()) * DM, f64::from(r.d()) * DM);
                assert!(w.min(d) >= 1.3 - 1e-9, "seed {seed}: {w} × {d}");
                if room.kind != Kind::Hallway {
                    assert!(w.max(d) <= 12.0 + 1e-9, "seed {seed}: {w} × {d}");
                }
            }
        }
        for o in &plan.openings {
            if o.kind.passage() {
                assert!(o.width() >= plan::PASSAGE_MIN - 1e-9 && o.top >= 2.25 - 1e-9, "seed {seed}: {o:?}");
            } else if o.kind == OpeningKind::Window {
                assert!((0.8..=1.2).contains(&o.bottom) && o.top - o.bottom <= 1.6 + 1e-9, "seed {seed}: {o:?}");
            }
        }
    }
    assert!(kinds.len() >= 7, "{kinds:?}");
    assert!(l_rooms > 5, "{l_rooms}");
}

/// Whether `ray` leaves through a window or glass door of the plan (the frame can be hit
/// instead, so only escaping rays are checked).
fn through_window(plan: &Plan, ray: &Ray) -> bool {
    plan.openings.iter().filter(|o| !o.kind.passage()).any(|o| {
        let l = f64::from(o.line) * DM;
        let t = match o.axis {
            Axis::X => (l - ray.origin.z) / ray.dir.z,
            Axis::Z => (l - ray.origin.x) / ray.dir.x,
        };
        if t.is_nan() || t <= 0.0 || !t.is_finite() {
            return false;
        }
        let p = ray.at(t);
        let h = -p.y - FLOOR;
        let s = if o.axis == Axis::X { p.x } else { p.z };
        s >= o.a - 0.01 && s <= o.b + 0.01 && h >= o.bottom - 0.01 && h <= o.top + 0.01
    })
}

#[test]
fn rooms_are_closed_except_for_windows() {
    for seed in 0..20 {
        let (w, plan, _) = build(&IndoorConfig::default(), seed, &Assets::default());
        let scene = Scene::new(w);
        let snap = scene.at(0.0);
        let path = scene.world.walks[0].clone();
        for p in samples(&path, 1.0) {
            let o = p + DVec3::new(0.0, -1.6, 0.0);
            for k in 0..200 {
                let az = f64::from(k) * 2.399_963;
                let up = -1.0 + 2.0 * (f64::from(k) + 0.5) / 200.0;
                let r = (1.0 - up * up).sqrt();
                let dir = DVec3::new(az.sin() * r, up, az.cos() * r);
                let ray = Ray::new(o, dir);
                if snap.trace(&ray).is_none() {
                    assert!(dir.y > -0.9, "seed {seed}: a steep ray up from {o} escapes");
                    assert!(through_window(&plan, &ray), "seed {seed}: ray {dir} from {o} escapes through a wall");
                }
            }
        }
    }
}

#[test]
fn walk_paths_keep_their_clearance() {
    for seed in 0..50 {
        let w = world(seed);
        for path in &w.walks {
            assert!(path.len() >= 2, "seed {seed}");
            let c = path_clearance(&w, path);
            assert!(c >= WALK_CLEARANCE - 1e-9, "seed {seed}: clearance {c}");
        }
    }
}

#[test]
fn cameras_on_the_paths_keep_0_3_m_from_everything() {
    let dirs = directions();
    for seed in 0..16 {
        let scene = Scene::new(world(seed));
        let snap = scene.at(0.0);
        for path in &scene.world.walks {
            for p in samples(path, 0.5) {
                for h in [1.1, 1.5, 1.9] {
                    let o = p + DVec3::new(0.0, -h, 0.0);
                    for d in &dirs {
                        if let Some(hit) = snap.trace_between(&Ray::new(o, *d), 0.0, 0.3) {
                            panic!("seed {seed}: hit at {} from {o} towards {d}", hit.t);
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn furniture_has_real_proportions() {
    let mut seen = std::collections::BTreeMap::new();
    for seed in 0..20 {
        let (_, _, report) = build(&IndoorConfig::default(), seed, &Assets::default());
        for r in report.iter().filter(|r| !r.model) {
            *seen.entry(r.kind).or_insert(0) += 1;
            if r.kind == PieceKind::Stair {
                eprintln!("stair in seed {seed}");
            }
            let (lo, hi) = match r.kind {
                PieceKind::Table => (0.72, 0.76),
                PieceKind::Chair => (0.85, 0.95),
                PieceKind::Sofa => (0.8, 0.95),
                PieceKind::Bed => (0.9, 1.2),
                PieceKind::Nightstand => (0.5, 0.6),
                PieceKind::Wardrobe => (2.0, 2.2),
                PieceKind::Kitchen => (0.9, 0.9),
                PieceKind::Desk => (0.72, 0.76),
                PieceKind::CoffeeTable => (0.4, 0.45 + 0.1),
                PieceKind::Rug => (0.0, 0.005),
                PieceKind::FloorLamp => (1.5, 1.7),
                _ => continue,
            };
            assert!(r.top >= lo - 1e-6 && r.top <= hi + 1e-6, "seed {seed}: {:?} top {}", r.kind, r.top);
        }
    }
    eprintln!("pieces over 20 worlds: {seen:?}");
    for kind in
        [PieceKind::Table, PieceKind::Chair, PieceKind::Sofa, PieceKind::Bed, PieceKind::Wardrobe, PieceKind::Kitchen]
    {
        assert!(seen.get(&kind).copied().unwrap_or(0) >= 5, "{kind:?}: {seen:?}");
    }
    assert!(seen.contains_key(&PieceKind::Stair), "{seen:?}");
}

/// The most open walk vertex of the largest room but corridors (or of the first room of
/// kind `kind`), 1.5 m up.
fn view_in(w: &World, plan: &Plan, kind: Option<Kind>) -> DVec3 {
    let area = |k: usize| {
        if plan.rooms[k].kind == Kind::Hallway { 0.0 } else { plan.rooms[k].area() }
    };
    let big = match kind {
        Some(kind) => plan.rooms.iter().position(|r| r.kind == kind),
        None => (0..plan.rooms.len()).max_by(|&a, &b| area(a).total_cmp(&area(b))),
    }
    .map(label_of);
    let path = &w.walks[0];
    let open = |p: &DVec3| path_clearance(w, &vec![*p]);
    let p = path
        .iter()
        .filter(|p| Some(plan.label_at(glam::DVec2::new(p.x, p.z))) == big)
        .max_by(|a, b| open(a).total_cmp(&open(b)))
        .unwrap_or(&path[0]);
    *p + DVec3::new(0.0, -1.5, 0.0)
}

fn living_room_view(w: &World, plan: &Plan) -> DVec3 {
    view_in(w, plan, None)
}

#[test]
fn a_frame_from_a_walk_point_has_depth_except_in_windows() {
    let mut medians = Vec::new();
    for seed in [1, 2, 3, 4] {
        let (w, plan, _) = build(&IndoorConfig::default(), seed, &Assets::default());
        let p = living_room_view(&w, &plan);
        let scene = Scene::new(w);
        let snap = scene.at(0.0);
        let camera = PanoCamera::new(ProjectionKind::Equirect, 256, 128).unwrap();
        let pose = Pose::from_yaw_pitch_roll(0.3, 0.0, 0.0, p);
        let opts = RenderOptions { noise: 0.0, seed: 0, frame: 0, shade: ShadeOptions::default() };
        let f = render(&snap, &camera, &pose, &opts);
        let finite = f.depth.data.iter().filter(|v| v.is_finite()).count();
        let nan = 1.0 - finite as f64 / f.depth.data.len() as f64;
        assert!(nan < 0.1, "seed {seed}: sky share {nan}");
        // The median over the rows within 45° of the horizon (what the dataset's cylinder with
        // h_max = 1 sees): nearer the poles the axis distance of floor and ceiling tends to 0.
        let mut d: Vec<f32> = f.depth.data[32 * 256..96 * 256].iter().copied().filter(|v| v.is_finite()).collect();
        d.sort_by(f32::total_cmp);
        medians.push(f64::from(d[d.len() / 2]));
    }
    eprintln!("median depths {medians:?}");
    assert!(medians.iter().all(|m| (1.5..=8.0).contains(m)), "median depths {medians:?}");
}

/// A unit box mesh (bottom centre at the origin, Y down) of `size`.
fn box_mesh(size: DVec3) -> TriMesh {
    let (hx, hz) = (0.5 * size.x, 0.5 * size.z);
    let c = |i: usize| {
        DVec3::new(
            if i & 1 == 0 { -hx } else { hx },
            if i & 2 == 0 { 0.0 } else { -size.y },
            if i & 4 == 0 { -hz } else { hz },
        )
    };
    let faces = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]];
    let mut tris = Vec::new();
    for f in faces {
        for t in [[f[0], f[1], f[2]], [f[0], f[2], f[3]]] {
            tris.push(Triangle { p: [c(t[0]), c(t[1]), c(t[2])], uv: [glam::DVec2::ZERO; 3], material: 0 });
        }
    }
    TriMesh::new(tris, vec![MeshMaterial { color: [0.5, 0.4, 0.3], texture: None }])
}

#[test]
fn models_stand_in_for_some_pieces_and_keep_the_guarantee() {
    use crate::synth::assets::{Model, ModelClass};
    let model = |class, size: DVec3| Model {
        name: format!("{class:?}"),
        class,
        mesh: Arc::new(box_mesh(size)),
        size,
        elevation: 0.0,
        licence: "test",
    };
    let assets = Assets {
        models: vec![
            model(ModelClass::Sofa, DVec3::new(2.0, 0.85, 0.9)),
            model(ModelClass::Chair, DVec3::new(0.45, 0.9, 0.5)),
            model(ModelClass::Bed, DVec3::new(1.7, 1.0, 2.1)),
            model(ModelClass::Plant, DVec3::new(0.4, 1.2, 0.4)),
            model(ModelClass::Wardrobe, DVec3::new(1.2, 2.0, 0.6)),
            model(ModelClass::Desk, DVec3::new(1.2, 0.74, 0.7)),
            model(ModelClass::Radiator, DVec3::new(0.8, 0.5, 0.1)),
            model(ModelClass::CeilingLight, DVec3::new(0.4, 0.06, 0.4)),
            model(ModelClass::Tv, DVec3::new(1.6, 1.1, 0.45)),
            model(ModelClass::Shelf, DVec3::new(0.8, 1.9, 0.35)),
            model(ModelClass::Table, DVec3::new(1.6, 0.75, 0.9)),
            model(ModelClass::Lamp, DVec3::new(0.4, 1.6, 0.4)),
        ],
        ..Assets::default()
    };
    let mut meshes = 0;
    for seed in 0..10 {
        let w = generate(&IndoorConfig::default(), seed, &assets);
        meshes += w.statics.iter().filter(|p| matches!(p.shape, Shape::Mesh(_))).count();
        assert!(w.meshes.len() <= assets.models.len());
        for path in &w.walks {
            assert!(path_clearance(&w, path) >= WALK_CLEARANCE - 1e-9, "seed {seed}");
        }
    }
    assert!(meshes >= 30, "{meshes} model instances");
}

/// Renders 1024 × 512 previews of a few seeds to /tmp (run with `--ignored` to look at them).
#[test]
#[ignore]
fn preview_renders() {
    let seeds: Vec<u64> = std::env::var("INDOOR_SEEDS")
        .ok()
        .map(|s| s.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or_else(|| vec![1, 2, 3]);
    let stop: usize = std::env::var("INDOOR_STOP").ok().and_then(|s| s.parse().ok()).unwrap_or(0);
    for seed in seeds {
        let (w, plan, _) = build(&IndoorConfig::default(), seed, &Assets::default());
        let kind = match std::env::var("INDOOR_ROOM").as_deref() {
            Ok("bedroom") => Some(Kind::Bedroom),
            Ok("kitchen") => Some(Kind::Kitchen),
            Ok("bathroom") => Some(Kind::Bathroom),
            Ok("hallway") => Some(Kind::Hallway),
            Ok("hotel") => Some(Kind::Hotel),
            Ok("office") => Some(Kind::Office),
            Ok("dining") => Some(Kind::Dining),
            Ok("living") => Some(Kind::Living),
            _ => None,
        };
        let p = if stop == 0 {
            view_in(&w, &plan, kind)
        } else {
            w.walks[0][stop.min(w.walks[0].len() - 1)] + DVec3::new(0.0, -1.5, 0.0)
        };
        let kinds: Vec<Kind> = plan.rooms.iter().map(|r| r.kind).collect();
        eprintln!("seed {seed}: rooms {kinds:?}");
        let scene = Scene::new(w);
        let snap = scene.at(0.0);
        let camera = PanoCamera::new(ProjectionKind::Equirect, 1024, 512).unwrap();
        let pose = Pose::from_yaw_pitch_roll(0.0, 0.0, 0.0, p);
        let opts = RenderOptions { noise: 0.0, seed: 0, frame: 0, shade: ShadeOptions::default() };
        let t = std::time::Instant::now();
        let f = render(&snap, &camera, &pose, &opts);
        eprintln!(
            "seed {seed}: {} prims, {} lamps, {:?}",
            scene.world.statics.len(),
            scene.world.light.lamps.len(),
            t.elapsed()
        );
        f.to_rgb8().save(format!("/tmp/indoor_seed{seed}.png")).unwrap();
    }
}

/// Milliseconds per 512 × 128 cylinder frame with the default shading.
#[test]
#[ignore]
fn cylinder_frame_timing() {
    let camera = PanoCamera::new(ProjectionKind::Cylinder { h_max: 1.0 }, 512, 128).unwrap();
    let opts = RenderOptions { noise: 0.0, seed: 0, frame: 0, shade: ShadeOptions::default() };
    let mut total = 0.0;
    let n = 8;
    for seed in 0..n {
        let scene = Scene::new(world(seed));
        let snap = scene.at(0.0);
        let path = &scene.world.walks[0];
        let p = path[path.len() / 2] + DVec3::new(0.0, -1.5, 0.0);
        let pose = Pose::from_yaw_pitch_roll(0.0, 0.0, 0.0, p);
        let t = std::time::Instant::now();
        let _ = render(&snap, &camera, &pose, &opts);
        total += t.elapsed().as_secs_f64();
    }
    eprintln!("{:.1} ms per 512×128 cylinder frame", 1000.0 * total / n as f64);
    // A town frame on the same machine, for comparison.
    let town = Scene::new(crate::synth::town::generate(&crate::synth::town::TownConfig::default(), 3));
    let street = town.world.streets().unwrap();
    let p = DVec3::new(street.xs[1] + 1.75, -1.6, street.zs[1] + 10.0);
    let pose = Pose::from_yaw_pitch_roll(0.0, 0.0, 0.0, p);
    let snap = town.at(0.0);
    let t = std::time::Instant::now();
    let _ = render(&snap, &camera, &pose, &opts);
    eprintln!("town: {:.1} ms", 1000.0 * t.elapsed().as_secs_f64());
}

/// Every world has a walk of some metres: 150 seeds and the two that once had none (a door's
/// trim narrowed a 1.3 m corridor below the walk's margins, cutting the tour at its first
/// room).
#[test]
fn every_world_has_a_walk() {
    let seeds = (0..150u64).map(|s| s.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    for seed in seeds.chain([581_554_829_071_332_034, 8_709_371_129_873_690_708]) {
        let w = world(seed);
        let len: f64 = w.walks[0].windows(2).map(|p| p[0].distance(p[1])).sum();
        assert!(len >= 2.0, "seed {seed}: walk of {len:.2} m");
    }
}
