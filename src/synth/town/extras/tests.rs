use super::super::{LANE_WIDTH, generate, generate_with};
use super::*;
use crate::synth::assets::{Assets, PhotoTexture};
use crate::synth::texture::{Texture, TextureLibrary};
use crate::synth::world::World;
use std::sync::Arc;

/// FNV-1a over the bits of every static primitive's numbers, plus the material table's debug
/// text: `(statics, movers, materials, hash)`; any change to a generated town changes it.
fn fingerprint(w: &World) -> (usize, usize, usize, u64) {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: u64| {
        for b in x.to_le_bytes() {
            h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    };
    for p in &w.statics {
        eat(u64::from(p.material));
        eat(u64::from(p.object));
        let nums: Vec<f64> = match p.shape {
            Shape::Box(b) => vec![b.centre.x, b.centre.y, b.centre.z, b.half.x, b.half.y, b.half.z, b.cos, b.sin],
            Shape::Cylinder(c) => vec![c.x, c.z, c.radius, c.y0, c.y1],
            Shape::Ellipsoid(e) => vec![e.centre.x, e.centre.y, e.centre.z, e.radii.x, e.radii.y, e.radii.z],
            Shape::Mesh(m) => vec![m.origin.x, m.origin.y, m.origin.z, m.scale.x, m.cos, m.sin, f64::from(m.mesh)],
        };
        for x in nums {
            eat(x.to_bits());
        }
    }
    for c in format!("{:?}", w.materials).bytes() {
        eat(u64::from(c));
    }
    (w.statics.len(), w.movers.len(), w.materials.len(), h)
}

/// Assets with one grey photo texture of each class the towns use.
fn fake_photos() -> Assets {
    let mut textures = TextureLibrary::default();
    let mut photos = Vec::new();
    for class in [SurfaceClass::Brick, SurfaceClass::Stone, SurfaceClass::Paving, SurfaceClass::Wall] {
        let t = textures.push(Texture::from_linear("grey", 2, 2, vec![[0.4, 0.4, 0.4]; 4]));
        photos.push(PhotoTexture { texture: t, class, repeat: 1.5 });
    }
    Assets { textures: Arc::new(textures), photos, models: Vec::new() }
}

#[test]
fn default_towns_are_those_of_the_first_datasets() {
    // Fingerprints of `generate(&TownConfig::default(), seed)` computed before the additions.
    let before = [
        (1476, 34, 882, 6_577_580_353_369_722_548),
        (1540, 34, 935, 5_167_937_810_592_373_293),
        (1689, 34, 1008, 5_858_958_304_583_092_343),
    ];
    let photos = fake_photos();
    for (seed, want) in before.into_iter().enumerate() {
        let seed = seed as u64;
        let cfg = TownConfig::default();
        let plain = generate(&cfg, seed);
        assert_eq!(fingerprint(&plain), want, "seed {seed}");
        assert_eq!(plain.statics, generate_with(&cfg, seed, &Assets::default()).statics);
        // Assets alone change nothing while the additions are off.
        let dressed = generate_with(&cfg, seed, &photos);
        assert_eq!(fingerprint(&dressed), want, "seed {seed} with assets");
        assert_eq!(plain.movers, dressed.movers);
    }
}

/// The primitives of `v2` that `v1` lacks.
fn added<'a>(v1: &World, v2: &'a World) -> Vec<&'a Primitive> {
    v2.statics.iter().filter(|p| !v1.statics.contains(p)).collect()
}

#[test]
fn additions_keep_off_every_road() {
    let (cfg, photos) = (TownConfig::v2(), fake_photos());
    let hw = cfg.road_width * 0.5;
    for seed in 0..20 {
        let v1 = generate(&TownConfig::default(), seed);
        let v2 = generate_with(&cfg, seed, &photos);
        let streets = v2.streets().unwrap();
        let new = added(&v1, &v2);
        assert!(!new.is_empty());
        for p in new {
            let fp = p.shape.footprint();
            for &x in &streets.xs {
                assert!(fp[2] <= x - hw + 1e-9 || fp[0] >= x + hw - 1e-9, "seed {seed}: {p:?} on street x = {x}");
            }
            for &z in &streets.zs {
                assert!(fp[3] <= z - hw + 1e-9 || fp[1] >= z + hw - 1e-9, "seed {seed}: {p:?} on street z = {z}");
            }
        }
    }
}

#[test]
fn v2_towns_have_every_addition_and_repeat() {
    let cfg = TownConfig::v2();
    let photos = fake_photos();
    let (mut wheels, mut paved, mut photo, mut pillars, mut awnings, mut squares) = (0, 0, 0, 0, 0, 0);
    for seed in 0..6 {
        let v1 = generate(&TownConfig::default(), seed);
        let v2 = generate_with(&cfg, seed, &photos);
        assert_eq!(fingerprint(&v2), fingerprint(&generate_with(&cfg, seed, &photos)));
        assert_eq!(v1.movers, v2.movers, "traffic is the first generator's");
        // Moderate primitive counts keep the tracer fast.
        assert!(v2.statics.len() < v1.statics.len() * 2, "{} vs {}", v2.statics.len(), v1.statics.len());
        let base = cfg.kerb;
        for p in added(&v1, &v2) {
            let (h0, h1) = heights(&p.shape);
            match (&p.shape, &v2.materials[usize::from(p.material)]) {
                (Shape::Ellipsoid(e), _) if (e.radii.y - 0.34).abs() < 1e-9 => wheels += 1,
                (Shape::Cylinder(c), _) if (h1 - h0 - 0.5).abs() < 1e-9 && c.radius >= 2.0 => squares += 1,
                (Shape::Box(_), Material::Plain { .. } | Material::Photo { .. }) if h0 == base && h1 - h0 > 2.0 => {
                    pillars += usize::from((p.shape.footprint()[2] - p.shape.footprint()[0]) < 0.7);
                }
                (Shape::Cylinder(c), _) if c.radius >= 0.2 && c.radius <= 0.3 && h0 == base => pillars += 1,
                (Shape::Box(_), Material::Fence { .. } | Material::Plain { .. }) if (h1 - base - 2.88).abs() < 1e-9 => {
                    awnings += 1
                }
                (Shape::Box(_), Material::Block { sidewalk, .. }) if *sidewalk > 1e8 => paved += 1,
                (_, Material::Photo { .. }) => photo += 1,
                _ => {}
            }
        }
    }
    assert!(wheels >= 20, "{wheels} wheels");
    assert!(paved > 0 && photo > 0, "{paved} paved, {photo} photo");
    assert!(pillars > 0 && awnings > 0, "{pillars} pillars, {awnings} awnings");
    assert!(squares + paved > 0, "{squares} fountains");
}

#[test]
fn lanes_and_squares_clear_the_block_interior() {
    // Only lanes: every building box stays out of every lane's cobbles.
    let cfg = TownConfig { lanes: 1.0, ..TownConfig::default() };
    for seed in 0..5 {
        let w = generate(&cfg, seed);
        let lanes: Vec<Footprint> = w
            .statics
            .iter()
            .filter_map(|p| match &w.materials[usize::from(p.material)] {
                // Less 1 µm of rounding where buildings were cut at the lane's edges.
                Material::Block { bounds: b, sidewalk, .. } if *sidewalk > 1e8 => {
                    Some([b[0] + 1e-6, b[1] + 1e-6, b[2] - 1e-6, b[3] - 1e-6])
                }
                _ => None,
            })
            .collect();
        assert!(!lanes.is_empty(), "seed {seed} has no lane");
        for p in &w.statics {
            if matches!(w.materials[usize::from(p.material)], Material::Building { .. }) {
                let fp = p.shape.footprint();
                assert!(lanes.iter().all(|l| !overlaps(fp, *l)), "seed {seed}: building {fp:?} on a lane");
            }
        }
    }
}

/// A pose on the lane of the street nearest `at` on its side, 8 m before it, facing along it.
fn pose_towards(w: &World, at: DVec2) -> crate::camera::Pose {
    let grid = w.streets().unwrap();
    let near = |v: &[f64], c: f64| v.iter().copied().min_by(|a, b| (a - c).abs().total_cmp(&(b - c).abs())).unwrap();
    let (x, z) = (near(&grid.xs, at.x), near(&grid.zs, at.y));
    let lane = LANE_WIDTH * 0.5;
    let (o, yaw) = if (x - at.x).abs() < (z - at.y).abs() {
        (DVec3::new(x + lane * (at.x - x).signum(), -1.6, at.y - 8.0), 0.0)
    } else {
        (DVec3::new(at.x - 8.0, -1.6, z + lane * (at.y - z).signum()), PI * 0.5)
    };
    crate::camera::Pose::from_yaw_pitch_roll(yaw, 0.0, 0.0, o)
}

/// Where `w` has a square, an arcade, a shop sign, a lane and a bicycle (first of each).
fn features(w: &World) -> Vec<(&'static str, DVec2)> {
    let base = TownConfig::default().kerb;
    let mut found: Vec<(&'static str, DVec2)> = Vec::new();
    for p in &w.statics {
        let (h0, h1) = heights(&p.shape);
        let fp = p.shape.footprint();
        let c = DVec2::new((fp[0] + fp[2]) * 0.5, (fp[1] + fp[3]) * 0.5);
        let (dx, dz) = (fp[2] - fp[0], fp[3] - fp[1]);
        let paved = matches!(w.materials[usize::from(p.material)], Material::Block { sidewalk, .. } if sidewalk > 1e8);
        let kind = match (&p.shape, &w.materials[usize::from(p.material)]) {
            (Shape::Box(_), _) if paved && dx > 20.0 && dz > 20.0 => "square",
            (Shape::Box(_), _) if paved && dx.min(dz) <= 6.0 => "lane",
            (Shape::Cylinder(cy), Material::Plain { .. } | Material::Photo { .. })
                if (0.2..=0.3).contains(&cy.radius) && h0 == base && h1 < base + 4.5 =>
            {
                "arcade"
            }
            (Shape::Box(_), Material::Plain { .. }) if (h0 - base - 3.0).abs() < 1e-9 => "shop",
            (Shape::Ellipsoid(e), _) if (e.radii.y - 0.34).abs() < 1e-9 => "bicycle",
            _ => continue,
        };
        if found.iter().all(|(k, _)| *k != kind) {
            found.push((kind, c));
        }
    }
    found
}

/// Frames per second of 512×128 cylinder frames (h_max 1, shadows and occlusion) along the
/// right lane of the second north–south street of seed 3's town, first generator and v2.
#[test]
#[ignore = "timing; run by hand"]
fn render_speed() {
    use crate::camera::{PanoCamera, Pose, ProjectionKind};
    use crate::synth::render::{RenderOptions, render};
    use crate::synth::scene::Scene;
    use crate::synth::shade::ShadeOptions;
    for (name, cfg) in [("v1", TownConfig::default()), ("v2", TownConfig::v2())] {
        let scene = Scene::new(generate(&cfg, 3));
        let grid = scene.world.streets().unwrap().clone();
        let cam = PanoCamera::new(ProjectionKind::Cylinder { h_max: 1.0 }, 512, 128).unwrap();
        let frames = 20;
        let t = std::time::Instant::now();
        for i in 0..frames {
            let o = DVec3::new(grid.xs[1] + LANE_WIDTH * 0.5, -1.6, grid.zs[0] + 10.0 + 2.0 * i as f64);
            let pose = Pose::from_yaw_pitch_roll(0.0, 0.0, 0.0, o);
            let opts = RenderOptions { noise: 0.0, seed: 0, frame: i, shade: ShadeOptions::default() };
            std::hint::black_box(render(&scene.at(0.0), &cam, &pose, &opts));
        }
        let fps = frames as f64 / t.elapsed().as_secs_f64();
        println!("FPS {name} {fps:.2} with {} statics", scene.world.statics.len());
    }
}

/// Renders 1024×512 views of v2 towns to `/tmp/town_v2_*.png` (with the fetched assets when
/// `/var/tmp/synth-assets` exists) for looking at.
#[test]
#[ignore = "writes images; run by hand"]
fn look_at_v2_towns() {
    use crate::camera::{PanoCamera, ProjectionKind};
    use crate::synth::render::{RenderOptions, render};
    use crate::synth::scene::Scene;
    use crate::synth::shade::ShadeOptions;
    let dir = std::path::Path::new("/var/tmp/synth-assets");
    let assets = if dir.is_dir() { crate::synth::assets::load(dir).unwrap() } else { Assets::default() };
    let cam = PanoCamera::new(ProjectionKind::Equirect, 1024, 512).unwrap();
    for seed in 0..3 {
        let scene = Scene::new(generate_with(&TownConfig::v2(), seed, &assets));
        for (kind, at) in features(&scene.world) {
            let pose = pose_towards(&scene.world, at);
            let opts = RenderOptions { noise: 0.0, seed: 0, frame: 0, shade: ShadeOptions::default() };
            let frame = render(&scene.at(0.0), &cam, &pose, &opts);
            frame.to_rgb8().save(format!("/tmp/town_v2_{seed}_{kind}.png")).unwrap();
        }
    }
}
