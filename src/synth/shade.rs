//! Irradiance at a surface point with shadows and ambient occlusion.
//!
//! `E(p, n) = A(p, n)·E_sky(n) + V(p, s)·E_sun(n) + Σ_lamps V(p, ℓ)·E_ℓ(p, n)`:
//! * `E_sky`, `E_sun`, `E_ℓ` are the unshadowed terms of [`Lighting`];
//! * `V(p, ·) ∈ {0, 1}` is a shadow ray towards the sun (to infinity) or a lamp (to its bulb);
//! * `A(p, n) = 1 − (1/K) Σₖ w(tₖ)` is ambient obscurance (by everything but a terrain, which
//!   is too smooth to occlude itself within the range) over `K` fixed directions `ωₖ` of the
//!   cosine-weighted hemisphere about `n` (a spherical Fibonacci set in the tangent frame of
//!   Duff et al. 2017): `tₖ` is the distance to the first hit within the range `R`
//!   ([`Lighting::ao_radius`]) and `w(t) = (1 − t/R)²` (0 without a hit), so nearby occluders
//!   darken most and the term fades smoothly with distance instead of banding. The `K` rays
//!   share one gathering of the primitives near the half ball they stay in.
//!
//! Every term is a function of `p`, `n` and the scene alone — the directions are the same for
//! every point, never random per pixel or frame — so a static point has the same radiance in
//! every frame (brightness constancy), and only moving actors' shadows move.

use super::light::Lighting;
use super::material::Rgb;
use super::pattern::smoothstep;
use super::primitive::Ray;
use super::scene::{PrimRef, Snapshot};
use glam::DVec3;
use std::cell::RefCell;

/// Lamps whose unshadowed light at a point is below `LAMP_FADE.0` of the point's sky and
/// ambient light are skipped (no shadow ray), fading in smoothly up to `LAMP_FADE.1`: a
/// table lamp two rooms away adds under 1 % there, well under one 8-bit step after the tone
/// curve, and the fade keeps the radiance continuous. Depends on the point alone, so
/// brightness constancy holds.
const LAMP_FADE: (f64, f64) = (0.01, 0.03);

/// Shadow and occlusion rays start this far along the normal (m): above the 1e-6 m the terrain
/// march stops at and the rounding of hit points, below any modelled gap (1 cm).
const OFFSET: f64 = 1e-3;

/// How much lighting work a frame does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShadeOptions {
    /// Trace shadow rays towards the sun and the lamps.
    pub shadows: bool,
    /// Ambient-occlusion directions per point (0 = none).
    pub ao_rays: u32,
}

impl Default for ShadeOptions {
    /// Shadows and 8 occlusion rays: with the `(1 − t/R)²` falloff 8 directions give smooth
    /// contact shadows at a quarter of the cost of 32 (measured in `benches/synth.rs`).
    fn default() -> Self {
        Self { shadows: true, ao_rays: 8 }
    }
}

impl ShadeOptions {
    /// Unshadowed Lambertian shading, as the first generator (towns of datasets v1).
    pub const FLAT: ShadeOptions = ShadeOptions { shadows: false, ao_rays: 0 };
}

/// Orthonormal tangent frame `(t, b)` of a unit normal (Duff et al. 2017, branch-free).
fn tangent_frame(n: DVec3) -> (DVec3, DVec3) {
    let sign = 1f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x), DVec3::new(b, sign + n.y * n.y * a, -n.y))
}

/// Direction `k` of `count` on the cosine-weighted hemisphere about +Z: a spherical Fibonacci
/// spiral, `r = √((k + ½)/K)`, `φ = k·golden angle`.
fn hemisphere(k: u32, count: u32) -> DVec3 {
    let r2 = (f64::from(k) + 0.5) / f64::from(count);
    let phi = f64::from(k) * std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let r = r2.sqrt();
    DVec3::new(r * phi.cos(), r * phi.sin(), (1.0 - r2).max(0.0).sqrt())
}

/// Axis-aligned bounds of the half ball `{o + v : |v| ≤ r, v·n ≥ 0}` about the unit normal
/// `n`: along an axis `e` it reaches `r` on the side `n` faces and `r·√(1 − (e·n)²)` on the
/// other, padded by [`BOUNDS_PAD`].
fn half_ball_bounds(o: DVec3, n: DVec3, r: f64) -> (DVec3, DVec3) {
    let side = (DVec3::ONE - n * n).max(DVec3::ZERO).map(f64::sqrt) * r;
    let up = DVec3::select(n.cmpge(DVec3::ZERO), DVec3::splat(r), side);
    let down = DVec3::select(n.cmple(DVec3::ZERO), DVec3::splat(r), side);
    (o - down - BOUNDS_PAD, o + up + BOUNDS_PAD)
}

/// Margin (m) of [`half_ball_bounds`]: far above the rounding of a unit direction times a
/// metre-sized radius (~1e-15 m), so no occluder an occlusion ray can reach is left out, and far
/// below any gap between objects, so the bounds stay tight.
const BOUNDS_PAD: f64 = 1e-6;

/// Ambient obscurance `A(p, n) ∈ [0, 1]` (1 = open). Every ray stays within `radius` of its
/// origin on the side `n` faces, so the primitives near that half ball are gathered once
/// ([`Snapshot::occluders_near`]) and each ray tests only those: the same nearest hits as
/// tracing each ray through the grid, at a fraction of the cost.
pub fn ambient_occlusion(snap: &Snapshot<'_>, p: DVec3, n: DVec3, radius: f64, rays: u32) -> f64 {
    if rays == 0 || radius <= 0.0 {
        return 1.0;
    }
    let (t, b) = tangent_frame(n);
    let origin = p + n * OFFSET;
    let (lo, hi) = half_ball_bounds(origin, n, radius);
    NEAR.with_borrow_mut(|near| {
        snap.occluders_near(lo, hi, near);
        let mut dark = 0.0;
        for k in 0..rays {
            let h = hemisphere(k, rays);
            let dir = t * h.x + b * h.y + n * h.z;
            if let Some(t_hit) = snap.nearest_occluder(&Ray::new(origin, dir), radius, near) {
                let f = 1.0 - t_hit / radius;
                dark += f * f;
            }
        }
        1.0 - dark / f64::from(rays)
    })
}

thread_local! {
    /// This thread's gathering of [`ambient_occlusion`]'s nearby primitives (reused).
    static NEAR: RefCell<Vec<PrimRef>> = const { RefCell::new(Vec::new()) };
    /// The primitive that last blocked this thread's shadow ray towards each light (the sun,
    /// then the lamps). Neighbouring pixels' shadow rays are mostly blocked by the same wall or
    /// crown, and a hint is only tried first, so hints speed shadow rays up without changing
    /// any answer ([`Snapshot::occluded`]).
    static SHADOW_HINTS: RefCell<Vec<Option<PrimRef>>> = const { RefCell::new(Vec::new()) };
}

/// `E(p, n)` of the module docs.
pub fn irradiance(snap: &Snapshot<'_>, light: &Lighting, p: DVec3, n: DVec3, opts: &ShadeOptions) -> Rgb {
    SHADOW_HINTS.with_borrow_mut(|hints| {
        if hints.len() <= light.lamps.len() {
            hints.resize(light.lamps.len() + 1, None);
        }
        irradiance_with(snap, light, p, n, opts, hints)
    })
}

fn irradiance_with(
    snap: &Snapshot<'_>,
    light: &Lighting,
    p: DVec3,
    n: DVec3,
    opts: &ShadeOptions,
    hints: &mut [Option<PrimRef>],
) -> Rgb {
    let sky = light.sky_irradiance(n);
    let ao = ambient_occlusion(snap, p, n, light.ao_radius, opts.ao_rays);
    let mut e = [sky[0] * ao, sky[1] * ao, sky[2] * ao];
    let origin = p + n * OFFSET;
    if n.dot(light.sun) > 0.0
        && !(opts.shadows && snap.occluded(&Ray::new(origin, light.sun), 0.0, f64::INFINITY, &mut hints[0]))
    {
        let s = light.sun_irradiance(n);
        e = [e[0] + s[0], e[1] + s[1], e[2] + s[2]];
    }
    let base = (sky[0] + sky[1] + sky[2]).max(1e-6);
    for (lamp, hint) in light.lamps.iter().zip(&mut hints[1..]) {
        let to = lamp.pos - origin;
        let dist = to.length();
        if n.dot(to) <= 0.0 || dist <= 0.0 {
            continue;
        }
        let l = lamp.irradiance(p, n);
        let share = (l[0] + l[1] + l[2]) / base;
        let w = if opts.shadows { smoothstep(LAMP_FADE.0, LAMP_FADE.1, share) } else { 1.0 };
        if w <= 0.0 {
            continue;
        }
        let reach = dist - lamp.radius;
        if opts.shadows && reach > 0.0 && snap.occluded(&Ray::new(origin, to / dist), 0.0, reach, hint) {
            continue;
        }
        e = [e[0] + w * l[0], e[1] + w * l[1], e[2] + w * l[2]];
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tangent_frames_are_orthonormal_and_directions_in_the_hemisphere() {
        for n in [DVec3::X, DVec3::NEG_Y, DVec3::new(0.3, -0.8, -0.52).normalize(), DVec3::NEG_Z] {
            let (t, b) = tangent_frame(n);
            assert!(t.dot(b).abs() < 1e-12 && t.dot(n).abs() < 1e-12 && b.dot(n).abs() < 1e-12);
            assert!((t.length() - 1.0).abs() < 1e-12 && (b.length() - 1.0).abs() < 1e-12);
        }
        let mean_z: f64 = (0..64).map(|k| hemisphere(k, 64).z).sum::<f64>() / 64.0;
        // Cosine-weighted: E[cos θ] = 2/3.
        assert!((mean_z - 2.0 / 3.0).abs() < 0.01, "{mean_z}");
        assert!((0..8).all(|k| (hemisphere(k, 8).length() - 1.0).abs() < 1e-12));
    }

    #[test]
    fn half_ball_bounds_hold_every_occlusion_ray_and_stay_tight() {
        let o = DVec3::new(1.0, -2.0, 3.0);
        for n in [DVec3::NEG_Y, DVec3::X, DVec3::new(0.3, -0.8, -0.52).normalize(), DVec3::new(-0.6, 0.0, 0.8)] {
            let (lo, hi) = half_ball_bounds(o, n, 0.7);
            let (t, b) = tangent_frame(n);
            for k in 0..64 {
                let h = hemisphere(k, 64);
                let end = o + (t * h.x + b * h.y + n * h.z) * 0.7;
                assert!(end.cmpge(lo).all() && end.cmple(hi).all(), "{n}: {end} outside {lo}..{hi}");
            }
        }
        // Facing up (−Y) the bounds reach the radius above and end at the origin below.
        let (lo, hi) = half_ball_bounds(o, DVec3::NEG_Y, 0.5);
        assert!((lo - DVec3::new(0.5, -2.5, 2.5)).abs().max_element() < 2.0 * BOUNDS_PAD);
        assert!((hi - DVec3::new(1.5, -2.0, 3.5)).abs().max_element() < 2.0 * BOUNDS_PAD);
    }

    /// Occlusion with the gathered neighbourhood is exactly occlusion by every primitive of the
    /// world (and a flat ground), at points the camera sees in a town, a room and a park.
    #[test]
    fn gathered_occlusion_equals_testing_every_primitive() {
        use crate::synth::dataset::{DatasetConfig, drive_samples_for, generate_world};
        use crate::synth::scene::Target;
        use crate::synth::world::{Ground, WorldKind};
        let cfg = DatasetConfig { frames: 8, ..DatasetConfig::v2() };
        for kind in WorldKind::ALL {
            let scene = crate::synth::Scene::new(generate_world(&cfg, kind, 0, &crate::synth::Assets::default()));
            let pose = drive_samples_for(&cfg, &scene, kind, 0, 5)[3].pose;
            let snap = scene.at(3.0);
            let world = &scene.world;
            let mut prims: Vec<_> = world.statics.iter().collect();
            prims.extend((0..).map_while(|index| snap.primitive(PrimRef { moving: true, index })));
            let radius = world.light.ao_radius;
            let (mut points, mut darkened) = (0, 0);
            for k in 0..400 {
                let a = k as f64 * 2.399;
                let dir = DVec3::new(a.sin(), (k % 9) as f64 * 0.2 - 0.8, a.cos());
                let Some(hit) = snap.trace(&Ray::new(pose.translation, dir)) else { continue };
                let p = pose.translation + dir * hit.t;
                let n = match hit.target {
                    Target::Ground => world.ground.normal(p.x, p.z),
                    Target::Primitive { prim, face, .. } => prim.shape.surface(p, face, &world.meshes, dir).normal,
                };
                let (t, b) = tangent_frame(n);
                let origin = p + n * OFFSET;
                let mut dark = 0.0;
                for j in 0..8 {
                    let h = hemisphere(j, 8);
                    let ray = Ray::new(origin, t * h.x + b * h.y + n * h.z);
                    let mut best = radius;
                    if !matches!(world.ground, Ground::Terrain(_)) && ray.dir.y > 0.0 {
                        best = best.min(-ray.origin.y / ray.dir.y);
                    }
                    for prim in &prims {
                        if let Some((t, _)) = prim.shape.intersect(&ray, 0.0, best, &world.meshes) {
                            best = t;
                        }
                    }
                    if best < radius {
                        let f = 1.0 - best / radius;
                        dark += f * f;
                    }
                }
                let expected = 1.0 - dark / 8.0;
                assert_eq!(ambient_occlusion(&snap, p, n, radius, 8), expected, "{kind} point {k} at {p}");
                points += 1;
                darkened += usize::from(expected < 1.0);
            }
            // The check means something: most points were seen and many are occluded.
            assert!(points > 300 && darkened > 30, "{kind}: {points} points, {darkened} darkened");
        }
    }

    /// A 1 m box on the floor under a sun 45° high in the +X direction.
    fn scene_with_box() -> crate::synth::Scene {
        use crate::synth::material::Material;
        use crate::synth::primitive::{Primitive, Shape, YawBox};
        use crate::synth::texture::TextureLibrary;
        use crate::synth::world::{Ground, World, WorldKind};
        let mut light = Lighting::random(&mut crate::rng::Rng::new(2));
        light.sun = DVec3::new(1.0, -1.0, 0.0).normalize();
        let cube = YawBox::from_corners(DVec3::new(-0.5, -1.0, -0.5), DVec3::new(0.5, 0.0, 0.5));
        crate::synth::Scene::new(World {
            kind: WorldKind::Town,
            extent: [-10.0, -10.0, 10.0, 10.0],
            statics: vec![Primitive { shape: Shape::Box(cube), material: 0, object: 1 }],
            movers: Vec::new(),
            materials: vec![Material::Plain { color: [0.5; 3], noise: 0.0, salt: 0 }],
            meshes: Vec::new(),
            textures: std::sync::Arc::new(TextureLibrary::default()),
            ground: Ground::Plane { material: 0 },
            light,
            walks: Vec::new(),
            max_height: 1.0,
            cell: 1.0,
            seed: 0,
        })
    }

    #[test]
    fn a_box_on_the_floor_casts_a_shadow_and_darkens_its_base() {
        let scene = scene_with_box();
        let snap = scene.at(0.0);
        let light = &scene.world.light;
        let opts = ShadeOptions::default();
        let up = DVec3::NEG_Y;
        let open = irradiance(&snap, light, DVec3::new(5.0, 0.0, 5.0), up, &opts);
        // The sun comes from +X: the floor on the −X side, within the box's 1 m shadow, is in it.
        let shadow = irradiance(&snap, light, DVec3::new(-0.9, 0.0, 0.0), up, &opts);
        let sunny_side = irradiance(&snap, light, DVec3::new(0.9, 0.0, 0.0), up, &opts);
        assert!(shadow[1] < 0.6 * open[1], "shadow {shadow:?} vs open {open:?}");
        // Right beside the box on its sunny side, occlusion still darkens the floor a little.
        assert!(sunny_side[1] < open[1] && sunny_side[1] > shadow[1], "{sunny_side:?}");
        assert!(ambient_occlusion(&snap, DVec3::new(0.55, 0.0, 0.0), up, 1.0, 8) < 0.95);
        assert_eq!(ambient_occlusion(&snap, DVec3::new(5.0, 0.0, 5.0), up, 1.0, 8), 1.0);
        // Flat shading ignores the box.
        assert_eq!(irradiance(&snap, light, DVec3::new(-0.9, 0.0, 0.0), up, &ShadeOptions::FLAT), light.irradiance(up));
    }
}
