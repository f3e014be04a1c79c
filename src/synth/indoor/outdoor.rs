//! What the windows look out on: a garden (grass, a terrace, a hedge, trees) with
//! neighbouring houses at 10–30 m, or, for hotels, a street of taller buildings.

use super::plan::Plan;
use super::{Builder, jitter};
use crate::rng::Rng;
use crate::synth::assets::SurfaceClass;
use crate::synth::material::{Facade, Material};
use crate::synth::primitive::{Ellipsoid, Shape, VCylinder};
use glam::{DVec2, DVec3};

/// A photo texture of `class` (if any) as a material repeating every `repeat` metres, else
/// `fallback`.
fn photo_or(b: &mut Builder<'_>, rng: &mut Rng, class: SurfaceClass, fallback: Material) -> u16 {
    let photos = b.assets.photos_of(class);
    if !photos.is_empty() && rng.chance(0.7) {
        let p = photos[rng.below(photos.len())];
        let m = p.material([1.0; 3], 0.15, rng.next_u64());
        return b.material(m);
    }
    b.material(fallback)
}

/// The ground material (grass, or paving for a town hotel) and the outside scene around the
/// plan; `radius` bounds how far it reaches (m).
pub(super) fn build(b: &mut Builder<'_>, plan: &Plan, hotel: bool, radius: f64, rng: &mut Rng) -> u16 {
    let (w, d) = (f64::from(plan.nx) * super::plan::DM, f64::from(plan.nz) * super::plan::DM);
    let grass = Material::Plain { color: jitter(rng, [0.07, 0.15, 0.035], 0.2), noise: 0.35, salt: rng.next_u64() };
    let paving = Material::Plain { color: jitter(rng, [0.32, 0.3, 0.27], 0.2), noise: 0.15, salt: rng.next_u64() };
    let ground = if hotel {
        photo_or(b, rng, SurfaceClass::Paving, paving.clone())
    } else {
        photo_or(b, rng, SurfaceClass::Grass, grass)
    };
    // A paved terrace 1.5–3 m round the house, 5 mm above the ground (under the 1 cm floors).
    let terrace = photo_or(b, rng, SurfaceClass::Paving, paving);
    let p = rng.range(1.5, 3.0);
    let obj = b.object();
    b.add_box(DVec3::new(-p, -0.005, -p), DVec3::new(w + p, 0.0, d + p), terrace, obj);
    let foliage: Vec<u16> = (0..3)
        .map(|_| {
            let c = jitter(rng, [0.05, 0.13, 0.03], 0.3);
            let salt = rng.next_u64();
            b.material(Material::Foliage { color: c, salt })
        })
        .collect();
    let bark = b.material(Material::Bark { color: [0.12, 0.07, 0.04] });
    // Occupied ground: the house with its terrace, and whatever is placed.
    let mut taken: Vec<[f64; 4]> = vec![[-p - 1.0, -p - 1.0, w + p + 1.0, d + p + 1.0]];
    let free = |taken: &[[f64; 4]], r: [f64; 4]| {
        taken.iter().all(|t| r[2] <= t[0] || r[0] >= t[2] || r[3] <= t[1] || r[1] >= t[3])
    };
    // Neighbouring buildings in a ring 10–30 m out (8–22 m and taller for a hotel's street).
    let (near, count, heights) = if hotel { (8.0, 6, (12.0, 30.0)) } else { (10.0, 2 + rng.below(4), (5.5, 12.0)) };
    let mut placed = 0;
    for _ in 0..60 {
        if placed >= count {
            break;
        }
        let (bw, bd) = (rng.range(8.0, 20.0), rng.range(7.0, 12.0));
        let dist = rng.range(near, (radius - 6.0).max(near + 1.0));
        let a = rng.range(0.0, std::f64::consts::TAU);
        let c = DVec2::new(0.5 * w + a.sin() * (dist + 0.5 * w), 0.5 * d + a.cos() * (dist + 0.5 * d));
        let r = [c.x - 0.5 * bw, c.y - 0.5 * bd, c.x + 0.5 * bw, c.y + 0.5 * bd];
        if !free(&taken, [r[0] - 2.0, r[1] - 2.0, r[2] + 2.0, r[3] + 2.0]) {
            continue;
        }
        taken.push(r);
        let h = rng.range(heights.0, heights.1);
        let base = *rng.pick(&[[0.7, 0.68, 0.62], [0.55, 0.45, 0.3], [0.35, 0.12, 0.07], [0.45, 0.45, 0.44]]);
        let facade = Facade {
            wall: jitter(rng, base, 0.15),
            trim: jitter(rng, [0.75, 0.73, 0.68], 0.2),
            glass: jitter(rng, [0.06, 0.09, 0.12], 0.3),
            door: jitter(rng, [0.15, 0.08, 0.04], 0.4),
            brick: rng.chance(0.4),
            floor_height: rng.range(2.8, 3.4),
            bay: rng.range(2.2, 3.6),
            window_width: rng.range(0.35, 0.6),
            salt: rng.next_u64(),
        };
        let m = b.material(Material::Building { facade, roof: jitter(rng, [0.2, 0.15, 0.12], 0.3) });
        let obj = b.object();
        b.add_box(DVec3::new(r[0], -h, r[1]), DVec3::new(r[2], 0.0, r[3]), m, obj);
        placed += 1;
    }
    if !hotel {
        // A hedge along one to three sides of the garden, 4–8 m out.
        let sides = 1 + rng.below(3);
        let start = rng.below(4);
        for s in 0..sides {
            let side = (start + s) % 4;
            let off = rng.range(4.0, 8.0);
            let (hh, ht) = (rng.range(1.2, 2.2), rng.range(0.6, 1.0));
            let r = match side {
                0 => [-off - 3.0, -off - ht, w + off + 3.0, -off],
                1 => [-off - 3.0, d + off, w + off + 3.0, d + off + ht],
                2 => [-off - ht, -off, -off, d + off],
                _ => [w + off, -off, w + off + ht, d + off],
            };
            let obj = b.object();
            let m = foliage[rng.below(foliage.len())];
            b.add_box(DVec3::new(r[0], -hh, r[1]), DVec3::new(r[2], 0.0, r[3]), m, obj);
            taken.push(r);
        }
    }
    // Trees 5–25 m out.
    let trees = if hotel { 3 } else { 4 + rng.below(7) };
    let mut planted = 0;
    for _ in 0..80 {
        if planted >= trees {
            break;
        }
        let dist = rng.range(5.0, (radius - 5.0).max(6.0));
        let a = rng.range(0.0, std::f64::consts::TAU);
        let c = DVec2::new(0.5 * w + a.sin() * (dist + 0.5 * w), 0.5 * d + a.cos() * (dist + 0.5 * d));
        let cr = rng.range(1.5, 3.5);
        let r = [c.x - 0.5, c.y - 0.5, c.x + 0.5, c.y + 0.5];
        if !free(&taken, r) {
            continue;
        }
        taken.push(r);
        let trunk = rng.range(2.0, 4.0);
        let obj = b.object();
        b.add(
            Shape::Cylinder(VCylinder { x: c.x, z: c.y, radius: rng.range(0.12, 0.3), y0: -(trunk + cr), y1: 0.0 }),
            bark,
            obj,
        );
        let m = foliage[rng.below(foliage.len())];
        let crown = Ellipsoid {
            centre: DVec3::new(c.x, -(trunk + 0.8 * cr), c.y),
            radii: DVec3::new(cr, cr * rng.range(0.8, 1.3), cr),
        };
        b.add(Shape::Ellipsoid(crown), m, obj);
        planted += 1;
    }
    ground
}
