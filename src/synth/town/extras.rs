//! Town additions ([`TownConfig::v2`]): squares, pedestrian lanes, arcades, shop fronts, parked
//! bicycles and photo textures.
//!
//! They are made after the first generator has finished the whole town, from its records of
//! blocks and lots, each from its own random stream (`Rng::derive(seed, 5..)`): the streams of
//! the first generator (0–4) are drawn exactly as before, so a town with the additions is the
//! town without them, edited — and with every addition off nothing here runs at all.
//!
//! Nothing is placed on the roads: squares and lanes replace what stood inside blocks, arcades
//! recess ground floors behind pillars on the buildings' own lines (3 m from the kerb), shop
//! fronts stand out at most [`AWNING_MAX`] from a facade, and bicycles stand on the sidewalk
//! [`BIKE_KERB`] inside the kerb.

use super::{Builder, TownConfig, jitter};
use crate::rng::Rng;
use crate::synth::actor::{Actor, Motion};
use crate::synth::assets::{ModelClass, SurfaceClass};
use crate::synth::material::{Material, Rgb};
use crate::synth::primitive::{Ellipsoid, Footprint, MeshInstance, Primitive, Shape, VCylinder, YawBox};
use crate::synth::route::StreetGrid;
use glam::{DVec2, DVec3};
use std::f64::consts::{PI, TAU};
use std::ops::Range;

/// A block as the first generator made it.
#[derive(Debug, Clone)]
pub(super) struct BlockRec {
    /// Its footprint, kerb to kerb.
    pub bounds: Footprint,
    /// Indices into the statics of its lots' primitives (buildings, park fences and trees; not
    /// the slab nor the sidewalk furniture).
    pub prims: Range<usize>,
    /// Indices into the builder's lots.
    pub lots: Range<usize>,
}

/// A lot along the side of a block.
#[derive(Debug, Clone)]
pub(super) struct LotRec {
    /// Start of its front (on the inner edge of the sidewalk).
    pub a: DVec2,
    /// End of its front.
    pub b: DVec2,
    /// Unit direction into the block.
    pub inward: DVec2,
    /// Its building (`None` for a park).
    pub building: Option<Building>,
}

/// A lot's building box.
#[derive(Debug, Clone)]
pub(super) struct Building {
    /// Index into the statics.
    pub prim: usize,
    /// Distance of its front behind the sidewalk (m).
    pub setback: f64,
    /// Gap left between it and its neighbours (m, half on each side).
    pub gap: f64,
    /// Depth from the lot's front (m).
    pub depth: f64,
    /// Height above the block (m).
    pub height: f64,
}

/// Random streams of the additions, one each so that turning one on leaves the others alone.
const STREAM_SQUARES: u64 = 5;
const STREAM_LANES: u64 = 6;
const STREAM_ARCADES: u64 = 7;
const STREAM_SHOPS: u64 = 8;
const STREAM_BICYCLES: u64 = 9;
const STREAM_PHOTOS: u64 = 10;

/// Paving laid over a block's top (m): thick enough not to fight with the block's own face.
const PAVING: f64 = 0.02;
/// Bicycle centre line inside the kerb (m): its 0.5 m handlebar keeps 0.3 m from the kerb edge
/// and clears the street lights 0.4 m inside the kerb only where none stands.
const BIKE_KERB: f64 = 0.55;
/// Farthest an awning reaches out from its facade (m): on a 3 m sidewalk it ends 1.4 m from
/// the kerb, above the walkers 1.8 m from it.
const AWNING_MAX: f64 = 1.6;

/// An axis-aligned box between ground-plane corners `p`, `q` and heights `h0 < h1` above `Y=0`.
fn slab(p: DVec2, q: DVec2, h0: f64, h1: f64) -> Shape {
    let (lo, hi) = (p.min(q), p.max(q));
    Shape::Box(YawBox::from_corners(DVec3::new(lo.x, -h1, lo.y), DVec3::new(hi.x, -h0, hi.y)))
}

fn overlaps(a: Footprint, b: Footprint) -> bool {
    a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3]
}

/// Heights above `Y = 0` a shape spans.
fn heights(s: &Shape) -> (f64, f64) {
    match *s {
        Shape::Box(b) => (-(b.centre.y + b.half.y), -(b.centre.y - b.half.y)),
        Shape::Cylinder(c) => (-c.y1, -c.y0),
        Shape::Ellipsoid(e) => (-(e.centre.y + e.radii.y), -(e.centre.y - e.radii.y)),
        Shape::Mesh(m) => (-m.hi.y, -m.lo.y),
    }
}

/// The street a block side faces: `(axis, index)` with axis 0 for the north–south streets.
fn street_facing(streets: &StreetGrid, bx: Footprint, inward: DVec2) -> Option<(usize, usize)> {
    let hw = streets.road_width * 0.5;
    let find = |v: &[f64], c: f64| v.iter().position(|&s| (s - c).abs() < 1e-6);
    if inward.y > 0.5 {
        find(&streets.zs, bx[1] - hw).map(|i| (1, i))
    } else if inward.y < -0.5 {
        find(&streets.zs, bx[3] + hw).map(|i| (1, i))
    } else if inward.x > 0.5 {
        find(&streets.xs, bx[0] - hw).map(|i| (0, i))
    } else {
        find(&streets.xs, bx[2] + hw).map(|i| (0, i))
    }
}

/// Colours of signs and awnings: red, green, blue, yellow, white, black, burgundy, teal.
const SIGN_COLOURS: [Rgb; 8] = [
    [0.6, 0.05, 0.04],
    [0.05, 0.35, 0.1],
    [0.05, 0.12, 0.45],
    [0.75, 0.55, 0.05],
    [0.8, 0.8, 0.78],
    [0.03, 0.03, 0.03],
    [0.3, 0.03, 0.06],
    [0.04, 0.3, 0.3],
];

/// A lot's local frame: `s` along the front from `a`, `d` into the block from the front.
struct Frame {
    a: DVec2,
    along: DVec2,
    inward: DVec2,
    len: f64,
}

impl Frame {
    fn of(l: &LotRec) -> Self {
        let len = l.a.distance(l.b);
        Self { a: l.a, along: (l.b - l.a) / len, inward: l.inward, len }
    }

    fn at(&self, s: f64, d: f64) -> DVec2 {
        self.a + self.along * s + self.inward * d
    }

    /// A box over `s ∈ [s0, s1]`, `d ∈ [d0, d1]`, heights `h0..h1`.
    fn slab(&self, s: (f64, f64), d: (f64, f64), h: (f64, f64)) -> Shape {
        slab(self.at(s.0, d.0), self.at(s.1, d.1), h.0, h.1)
    }
}

impl Builder<'_> {
    fn plain(&mut self, color: Rgb, noise: f64, rng: &mut Rng) -> u16 {
        let salt = rng.next_u64();
        self.material(Material::Plain { color, noise, salt })
    }

    /// A photo of one of `classes` (by [`TownConfig::photos`]) tinted by `tint`, else `fallback`.
    fn photo_or(&mut self, rng: &mut Rng, classes: &[SurfaceClass], tint: Rgb, fallback: Material) -> u16 {
        let photos: Vec<_> = classes.iter().flat_map(|&c| self.assets.photos_of(c)).collect();
        let m = if !photos.is_empty() && rng.chance(self.cfg.photos) {
            let p = *rng.pick(&photos);
            p.material(tint, 0.2, rng.next_u64())
        } else {
            fallback
        };
        self.material(m)
    }

    /// Paving slabs 0.5 m square of `tile` over the whole of `bounds` (a block material whose
    /// sidewalk covers everything).
    fn paving(&mut self, rng: &mut Rng, bounds: Footprint, tile: Rgb) -> u16 {
        let salt = rng.next_u64();
        let fallback = Material::Block { bounds, sidewalk: 1e9, tile, inner: tile, salt };
        self.photo_or(rng, &[SurfaceClass::Paving, SurfaceClass::Stone], [1.0; 3], fallback)
    }

    /// Index of `mesh` in the world's mesh table (added once).
    fn mesh_index(&mut self, mesh: &std::sync::Arc<crate::synth::trimesh::TriMesh>) -> u32 {
        if let Some(i) = self.meshes.iter().position(|m| std::sync::Arc::ptr_eq(m, mesh)) {
            return i as u32;
        }
        self.meshes.push(mesh.clone());
        (self.meshes.len() - 1) as u32
    }

    /// Places a model of `class` standing at `at` (ground point) turned by `yaw`; `None` when
    /// the assets have none or its footprint is wider than `max_width` across `yaw`.
    fn model(&mut self, class: ModelClass, rng: &mut Rng, at: DVec3, yaw: f64, max_width: f64) -> Option<Shape> {
        let models = self.assets.models_of(class);
        if models.is_empty() {
            return None;
        }
        let model = *rng.pick(&models);
        // The model's long side along the local Z axis that `yaw` turns.
        let (turn, width) = if model.size.x > model.size.z { (PI * 0.5, model.size.z) } else { (0.0, model.size.x) };
        if width > max_width {
            return None;
        }
        let mesh = model.mesh.clone();
        let id = self.mesh_index(&mesh);
        Some(Shape::Mesh(MeshInstance::new(id, &mesh, DVec3::ONE, yaw + turn, DVec3::ZERO, at)))
    }

    /// A tree as [`Builder::tree`] but drawn from `rng`.
    fn tree_from(&mut self, rng: &mut Rng, x: f64, z: f64, base: f64) {
        let id = self.object();
        let trunk_h = rng.range(2.0, 3.5);
        let trunk = VCylinder { x, z, radius: rng.range(0.12, 0.25), y0: -(base + trunk_h + 0.5), y1: -base };
        self.add(Shape::Cylinder(trunk), self.bark, id);
        let r = rng.range(1.5, 2.8);
        let crown = Ellipsoid {
            centre: DVec3::new(x, -(base + trunk_h + r * 0.8), z),
            radii: DVec3::new(r, r * rng.range(0.8, 1.3), r),
        };
        let tint = jitter(rng, self.palette.foliage, 0.25);
        let salt = rng.next_u64();
        let m = self.material(Material::Foliage { color: tint, salt });
        self.add(Shape::Ellipsoid(crown), m, id);
    }

    /// Every addition, in a fixed order: lanes and squares rebuild block interiors first, then
    /// arcades and shops dress the remaining fronts, then bicycles stand where room is left.
    pub(super) fn additions(&mut self, streets: &StreetGrid, seed: u64) {
        let cfg: &TownConfig = self.cfg;
        let mut remove = vec![false; self.statics.len()];
        let mut cut = vec![false; self.statics.len()];
        let blocks = self.blocks.clone();
        let (mut sq_rng, mut lane_rng) = (Rng::derive(seed, STREAM_SQUARES), Rng::derive(seed, STREAM_LANES));
        for blk in &blocks {
            let faces = [DVec2::Y, DVec2::NEG_Y, DVec2::X, DVec2::NEG_X].map(|d| street_facing(streets, blk.bounds, d));
            // One draw per block and addition, whatever happens, so blocks stay independent.
            let (square, lane) = (sq_rng.chance(cfg.squares), lane_rng.chance(cfg.lanes));
            if square && faces.iter().all(Option::is_some) {
                self.square(&mut sq_rng, blk, &mut remove);
            } else if lane {
                self.lane(&mut lane_rng, blk, faces, &mut remove, &mut cut);
            }
        }
        let mut arcade_rng = Rng::derive(seed, STREAM_ARCADES);
        let mut shop_rng = Rng::derive(seed, STREAM_SHOPS);
        // The main streets: one each way.
        let main = (shop_rng.below(streets.xs.len().max(1)), shop_rng.below(streets.zs.len().max(1)));
        let lots = self.lots.clone();
        for blk in &blocks {
            for lot in &lots[blk.lots.clone()] {
                let Some(bld) = &lot.building else { continue };
                let (arcade, shop) = (arcade_rng.chance(cfg.arcades), shop_rng.unit());
                if remove[bld.prim] || cut[bld.prim] {
                    continue;
                }
                let Some((axis, i)) = street_facing(streets, blk.bounds, lot.inward) else {
                    continue;
                };
                let on_main = if axis == 0 { i == main.0 } else { i == main.1 };
                if arcade && bld.setback == 0.0 && bld.depth >= 8.0 && bld.height >= 7.0 {
                    self.arcade(&mut arcade_rng, lot, bld);
                } else if shop < if on_main { cfg.shops } else { cfg.shops / 3.0 } && bld.height >= 6.5 {
                    self.shop(&mut shop_rng, lot, bld);
                }
            }
        }
        let mut bike_rng = Rng::derive(seed, STREAM_BICYCLES);
        for blk in &blocks {
            self.bicycles(&mut bike_rng, streets, blk.bounds, &remove);
        }
        let mut photo_rng = Rng::derive(seed, STREAM_PHOTOS);
        if !self.assets.photos_of(SurfaceClass::Paving).is_empty() {
            for blk in &blocks {
                self.photo_sidewalk(&mut photo_rng, blk.bounds);
            }
        }
        remove.resize(self.statics.len(), false);
        let statics = std::mem::take(&mut self.statics);
        self.statics = statics.into_iter().zip(remove).filter(|(_, r)| !r).map(|(p, _)| p).collect();
    }

    /// A block's sidewalk paved with a photo (four strips over the block's procedural slabs).
    fn photo_sidewalk(&mut self, rng: &mut Rng, bx: Footprint) {
        if !rng.chance(self.cfg.photos) {
            return;
        }
        let photos = self.assets.photos_of(SurfaceClass::Paving);
        let p = *rng.pick(&photos);
        let tint = jitter(rng, [1.0; 3], 0.1);
        let m = self.material(p.material(tint, 0.2, rng.next_u64()));
        let (s, base, id) = (self.cfg.sidewalk, self.cfg.kerb, self.object());
        let v = |x, z| DVec2::new(x, z);
        let strips = [
            (v(bx[0], bx[1]), v(bx[2], bx[1] + s)),
            (v(bx[0], bx[3] - s), v(bx[2], bx[3])),
            (v(bx[0], bx[1] + s), v(bx[0] + s, bx[3] - s)),
            (v(bx[2] - s, bx[1] + s), v(bx[2], bx[3] - s)),
        ];
        for (p, q) in strips {
            self.add(slab(p, q, base, base + 0.01), m, id);
        }
    }

    /// Replaces a block's lots by a paved square: a fountain or monument in the middle, benches
    /// around it, lamps, a ring of trees and a few people standing.
    fn square(&mut self, rng: &mut Rng, blk: &BlockRec, remove: &mut [bool]) {
        for r in &mut remove[blk.prims.clone()] {
            *r = true;
        }
        let (bx, s, base) = (blk.bounds, self.cfg.sidewalk, self.cfg.kerb);
        let inner = [bx[0] + s, bx[1] + s, bx[2] - s, bx[3] - s];
        let tile = jitter(rng, [0.5, 0.46, 0.4], 0.2);
        let pave = self.paving(rng, inner, tile);
        let id = self.object();
        self.add(slab(DVec2::new(inner[0], inner[1]), DVec2::new(inner[2], inner[3]), base, base + PAVING), pave, id);
        let g = base + PAVING;
        let half = DVec2::new(inner[2] - inner[0], inner[3] - inner[1]) * 0.5;
        let c = DVec2::new(inner[0], inner[1]) + half;
        let room = half.min_element();
        let stone_colour = jitter(rng, [0.55, 0.52, 0.47], 0.15);
        let stone = self.photo_or(
            rng,
            &[SurfaceClass::Stone],
            [1.0; 3],
            Material::Plain { color: stone_colour, noise: 0.2, salt: 9 },
        );
        // The centrepiece: up to a quarter of the square's half-size across.
        let r_mid = rng.range(2.5, 4.5).min(room * 0.25);
        let id = self.object();
        if rng.chance(0.6) {
            let cyl =
                |r: f64, h0: f64, h1: f64| Shape::Cylinder(VCylinder { x: c.x, z: c.y, radius: r, y0: -h1, y1: -h0 });
            let water = self.plain(jitter(rng, [0.04, 0.07, 0.09], 0.2), 0.3, rng);
            let h_col = rng.range(1.5, 2.6);
            self.add(cyl(r_mid, g, g + 0.5), stone, id);
            self.add(cyl(r_mid - 0.25, g + 0.5, g + 0.52), water, id);
            self.add(cyl(rng.range(0.2, 0.35), g + 0.52, g + h_col), stone, id);
            self.add(cyl(rng.range(0.7, 1.1), g + h_col, g + h_col + 0.2), stone, id);
        } else {
            let w = rng.range(1.0, 1.5);
            let h = rng.range(1.5, 2.5);
            let d = DVec2::splat(w);
            self.add(slab(c - d, c + d, g, g + h), stone, id);
            if rng.chance(0.5) {
                let bronze = self.plain(jitter(rng, [0.1, 0.14, 0.1], 0.2), 0.3, rng);
                let body = VCylinder { x: c.x, z: c.y, radius: 0.35, y0: -(g + h + 1.75), y1: -(g + h) };
                self.add(Shape::Cylinder(body), bronze, id);
                let head =
                    Ellipsoid { centre: DVec3::new(c.x, -(g + h + 1.95), c.y), radii: DVec3::new(0.2, 0.24, 0.2) };
                self.add(Shape::Ellipsoid(head), bronze, id);
            } else {
                let t = DVec2::splat(w * 0.4);
                self.add(slab(c - t, c + t, g + h, g + h + rng.range(5.0, 10.0)), stone, id);
            }
        }
        // Benches on a ring round the centrepiece, facing it.
        let wood = self.plain(jitter(rng, [0.25, 0.14, 0.07], 0.3), 0.2, rng);
        let r_bench = r_mid + rng.range(2.0, 3.5);
        let n_bench = 4 + rng.below(5);
        let phase = rng.range(0.0, TAU);
        let mut taken: Vec<(DVec2, f64)> = vec![(c, r_mid + 1.0)];
        for k in 0..n_bench {
            let a = phase + TAU * k as f64 / n_bench as f64;
            let out = DVec2::new(a.cos(), a.sin());
            let p = c + out * r_bench;
            taken.push((p, 1.2));
            let yaw = out.x.atan2(out.y);
            let id = self.object();
            let at = DVec3::new(p.x, -g, p.y);
            if rng.chance(0.7)
                && let Some(shape) = self.model(ModelClass::Bench, rng, at, yaw + PI * 0.5, 1.0)
            {
                let tint = jitter(rng, [1.0; 3], 0.1);
                let m = self.material(Material::Model { tint });
                self.add(shape, m, id);
                continue;
            }
            // Seat 1.8 m × 0.45 m at 0.45 m, a back 0.45 m high behind it.
            let seat = YawBox::new(DVec3::new(p.x, -(g + 0.43), p.y), DVec3::new(0.9, 0.03, 0.22), yaw);
            let bp = p + out * 0.22;
            let back = YawBox::new(DVec3::new(bp.x, -(g + 0.7), bp.y), DVec3::new(0.9, 0.22, 0.03), yaw);
            let leg = YawBox::new(DVec3::new(p.x, -(g + 0.2), p.y), DVec3::new(0.8, 0.2, 0.15), yaw);
            self.add(Shape::Box(seat), wood, id);
            self.add(Shape::Box(back), wood, id);
            self.add(Shape::Box(leg), self.metal, id);
        }
        // Lamps: a 4 m post with a globe, on a ring beyond the benches.
        let globe = self.plain([0.85, 0.83, 0.75], 0.05, rng);
        let r_lamp = (r_bench + rng.range(2.0, 4.0)).min(room - 3.0);
        let n_lamp = 4 + 2 * rng.below(2);
        for k in 0..n_lamp {
            let a = phase + TAU * (k as f64 + 0.5) / n_lamp as f64;
            let p = c + DVec2::new(a.cos(), a.sin()) * r_lamp;
            taken.push((p, 0.6));
            let id = self.object();
            self.add(
                Shape::Cylinder(VCylinder { x: p.x, z: p.y, radius: 0.07, y0: -(g + 4.0), y1: -g }),
                self.metal,
                id,
            );
            let ball = Ellipsoid { centre: DVec3::new(p.x, -(g + 4.2), p.y), radii: DVec3::splat(0.25) };
            self.add(Shape::Ellipsoid(ball), globe, id);
        }
        // Trees 2.5 m inside the square's edge, every 7–9 m.
        let spacing = rng.range(7.0, 9.0);
        let e = 2.5;
        let corners = [
            DVec2::new(inner[0] + e, inner[1] + e),
            DVec2::new(inner[2] - e, inner[1] + e),
            DVec2::new(inner[2] - e, inner[3] - e),
            DVec2::new(inner[0] + e, inner[3] - e),
        ];
        if room > 12.0 {
            for k in 0..4 {
                let (p, q) = (corners[k], corners[(k + 1) % 4]);
                let n = (p.distance(q) / spacing).floor().max(1.0) as usize;
                for j in 0..n {
                    let t = p.lerp(q, j as f64 / n as f64);
                    if taken.iter().all(|&(o, r)| o.distance(t) > r + 1.0) {
                        self.tree_from(rng, t.x, t.y, g);
                        taken.push((t, 0.5));
                    }
                }
            }
        }
        // People standing about.
        for _ in 0..3 + rng.below(4) {
            let a = rng.range(0.0, TAU);
            let r = rng.range(r_mid + 1.5, (room - 1.0).max(r_mid + 1.6));
            let p = c + DVec2::new(a.cos(), a.sin()) * r;
            if taken.iter().any(|&(o, rr)| o.distance(p) < rr + 0.6) {
                continue;
            }
            taken.push((p, 0.4));
            let id = self.object();
            let shirt = *rng.pick(&self.palette.clothes);
            let trousers = *rng.pick(&self.palette.clothes);
            let m = self.material(Material::Person { shirt, trousers: scale(trousers, 0.6) });
            let heading = rng.range(0.0, TAU);
            let mut prims = Vec::new();
            Actor::person(m, self.skin, Motion::Parked { pos: p, heading }, id).place(0.0, &mut prims);
            for pr in prims {
                // Standing on the paving (people are made standing on `Y = 0`).
                let shape = match pr.shape {
                    Shape::Cylinder(mut cy) => {
                        cy.y0 -= g;
                        cy.y1 -= g;
                        Shape::Cylinder(cy)
                    }
                    Shape::Ellipsoid(mut el) => {
                        el.centre.y -= g;
                        Shape::Ellipsoid(el)
                    }
                    s => s,
                };
                self.add(shape, pr.material, pr.object);
            }
        }
    }

    /// Cuts a cobbled lane 3–6 m wide through a block between the two streets on opposite sides:
    /// buildings and fences across it are split, trees on it removed.
    fn lane(
        &mut self,
        rng: &mut Rng,
        blk: &BlockRec,
        faces: [Option<(usize, usize)>; 4],
        remove: &mut [bool],
        cut: &mut [bool],
    ) {
        let (bx, s, base) = (blk.bounds, self.cfg.sidewalk, self.cfg.kerb);
        let inner = [bx[0] + s, bx[1] + s, bx[2] - s, bx[3] - s];
        let north_south = faces[0].is_some() && faces[1].is_some();
        let east_west = faces[2].is_some() && faces[3].is_some();
        let along_z = match (north_south, east_west) {
            (true, true) => rng.chance(0.5),
            (ns, ew) if ns || ew => ns,
            _ => return,
        };
        // Across the lane: x for a north–south lane, z for an east–west one.
        let (lo, hi) = if along_z { (inner[0], inner[2]) } else { (inner[1], inner[3]) };
        let width = rng.range(3.0, 6.0);
        // At least 6 m of building on each side of the lane.
        if hi - lo < width + 12.0 {
            return;
        }
        let c0 = rng.range(lo + 6.0, hi - 6.0 - width);
        let c1 = c0 + width;
        let corridor = if along_z { [c0, inner[1], c1, inner[3]] } else { [inner[0], c0, inner[2], c1] };
        let mut gone = Vec::new();
        for i in blk.prims.clone() {
            let p = self.statics[i];
            let fp = p.shape.footprint();
            if remove[i] || !overlaps(fp, corridor) {
                continue;
            }
            let Shape::Box(b) = p.shape else {
                gone.push(p.object);
                continue;
            };
            cut[i] = true;
            // The box's parts before and after the corridor; slivers under 1.5 m go (a fence's
            // thin side stays whole: it runs along the cut).
            let (f0, f1) = if along_z { (fp[0], fp[2]) } else { (fp[1], fp[3]) };
            let mut parts = Vec::new();
            for (p0, p1) in [(f0, c0), (c1, f1)] {
                if p1 - p0 >= 1.5 {
                    let mut nb = b;
                    let (centre, half) = ((p0 + p1) * 0.5, (p1 - p0) * 0.5);
                    if along_z {
                        (nb.centre.x, nb.half.x) = (centre, half);
                    } else {
                        (nb.centre.z, nb.half.z) = (centre, half);
                    }
                    parts.push(nb);
                }
            }
            match parts.as_slice() {
                [] => remove[i] = true,
                [first, rest @ ..] => {
                    self.statics[i].shape = Shape::Box(*first);
                    for r in rest {
                        self.statics.push(Primitive { shape: Shape::Box(*r), ..p });
                    }
                }
            }
        }
        for i in blk.prims.clone() {
            if gone.contains(&self.statics[i].object) {
                remove[i] = true;
            }
        }
        let tile = jitter(rng, [0.3, 0.29, 0.27], 0.25);
        let salt = rng.next_u64();
        let fallback = Material::Block { bounds: corridor, sidewalk: 1e9, tile, inner: tile, salt };
        let m = self.photo_or(rng, &[SurfaceClass::Paving, SurfaceClass::Stone], [0.85; 3], fallback);
        let id = self.object();
        let (p, q) = (DVec2::new(corridor[0], corridor[1]), DVec2::new(corridor[2], corridor[3]));
        self.add(slab(p, q, base, base + PAVING), m, id);
    }

    /// Recesses a building's ground floor 2.5–3.5 m behind a row of pillars on its front line,
    /// under a beam and a ceiling slab, with a paved floor.
    fn arcade(&mut self, rng: &mut Rng, lot: &LotRec, bld: &Building) {
        let f = Frame::of(lot);
        let base = self.cfg.kerb;
        let p = self.statics[bld.prim];
        let (s0, s1) = (bld.gap * 0.5, f.len - bld.gap * 0.5);
        let h = rng.range(3.0, 4.5).min(bld.height - 3.0);
        let deep = rng.range(2.5, 3.5).min(bld.depth - 4.0);
        // The building above the arcade, and its ground floor behind it.
        self.statics[bld.prim].shape = f.slab((s0, s1), (0.0, bld.depth), (base + h, base + bld.height));
        self.add(f.slab((s0, s1), (deep, bld.depth), (base, base + h)), p.material, p.object);
        let trim = match &self.materials[usize::from(p.material)] {
            Material::Building { facade, .. } => facade.trim,
            _ => [0.7; 3],
        };
        let color = jitter(rng, trim, 0.1);
        let fallback = Material::Plain { color, noise: 0.15, salt: 21 };
        let stone = self.photo_or(rng, &[SurfaceClass::Stone, SurfaceClass::Wall], trim, fallback);
        let ceiling = self.plain(jitter(rng, scale(trim, 0.9), 0.1), 0.1, rng);
        let beam = 0.45;
        self.add(f.slab((s0, s1), (0.0, beam), (base + h - 0.5, base + h)), stone, p.object);
        self.add(f.slab((s0, s1), (beam, deep), (base + h - 0.12, base + h)), ceiling, p.object);
        let tile = jitter(rng, [0.45, 0.43, 0.4], 0.15);
        let bounds = {
            let (a, b) = (f.at(s0, 0.0), f.at(s1, deep));
            [a.x.min(b.x), a.y.min(b.y), a.x.max(b.x), a.y.max(b.y)]
        };
        let floor = self.paving(rng, bounds, tile);
        self.add(f.slab((s0, s1), (0.0, deep), (base, base + PAVING)), floor, p.object);
        // Pillars 3–4 m apart (at most 10), their faces on the front line.
        let span = s1 - s0;
        let n = ((span / rng.range(3.0, 4.0)).round() as usize).clamp(1, 9);
        let round = rng.chance(0.5);
        let r = rng.range(0.2, 0.3);
        for k in 0..=n {
            let s = s0 + r + (span - 2.0 * r) * k as f64 / n as f64;
            let c = f.at(s, r);
            let shape = if round {
                Shape::Cylinder(VCylinder { x: c.x, z: c.y, radius: r, y0: -(base + h - 0.5), y1: -base })
            } else {
                slab(c - DVec2::splat(r), c + DVec2::splat(r), base, base + h - 0.5)
            };
            self.add(shape, stone, p.object);
        }
    }

    /// A shop front on a building's ground floor: display windows, a door, a sign above them
    /// and (often) a striped awning stepped down towards the kerb.
    fn shop(&mut self, rng: &mut Rng, lot: &LotRec, bld: &Building) {
        let f = Frame::of(lot);
        let base = self.cfg.kerb;
        let p = self.statics[bld.prim];
        let (s0, s1) = (bld.gap * 0.5, f.len - bld.gap * 0.5);
        let d0 = bld.setback;
        let h = rng.range(3.8, 4.5).min(bld.height - 2.5);
        let (wall, trim) = match &self.materials[usize::from(p.material)] {
            Material::Building { facade, .. } => (facade.wall, facade.trim),
            _ => ([0.5; 3], [0.7; 3]),
        };
        self.statics[bld.prim].shape = f.slab((s0, s1), (d0, bld.depth), (base + h, base + bld.height));
        let ground_colour = if rng.chance(0.5) { jitter(rng, trim, 0.2) } else { jitter(rng, scale(wall, 0.8), 0.2) };
        let ground = self.photo_or(
            rng,
            &[SurfaceClass::Stone, SurfaceClass::Brick, SurfaceClass::Wall],
            [1.0; 3],
            Material::Plain { color: ground_colour, noise: 0.15, salt: 22 },
        );
        self.add(f.slab((s0, s1), (d0, bld.depth), (base, base + h)), ground, p.object);
        let id = self.object();
        // The door (1.1 m × 2.3 m) at one end, the windows over the rest.
        let (e0, e1) = (s0 + 0.35, s1 - 0.35);
        let door_at_start = rng.chance(0.5);
        let (door, win) =
            if door_at_start { ((e0, e0 + 1.1), (e0 + 1.4, e1)) } else { ((e1 - 1.1, e1), (e0, e1 - 1.4)) };
        let door_m = self.plain(jitter(rng, [0.08, 0.06, 0.05], 0.4), 0.1, rng);
        self.add(f.slab(door, (d0 - 0.05, d0), (base, base + 2.3)), door_m, id);
        let glass = self.plain(jitter(rng, [0.04, 0.06, 0.08], 0.3), 0.4, rng);
        if win.1 - win.0 > 1.0 {
            // Panes up to 3.5 m wide with 0.2 m of wall between them, at most 4.
            let n = ((win.1 - win.0) / 3.5).ceil().clamp(1.0, 4.0) as usize;
            let w = (win.1 - win.0 - 0.2 * (n - 1) as f64) / n as f64;
            for k in 0..n {
                let a = win.0 + k as f64 * (w + 0.2);
                self.add(f.slab((a, a + w), (d0 - 0.04, d0), (base + 0.5, base + 2.75)), glass, id);
            }
        }
        let sign_colour = *rng.pick(&SIGN_COLOURS);
        let sign_colour = jitter(rng, sign_colour, 0.15);
        let sign = self.plain(sign_colour, 0.1, rng);
        let half = (e1 - e0) * rng.range(0.3, 0.48);
        let mid = (e0 + e1) * 0.5;
        let top = (base + 3.55).min(base + h - 0.1);
        self.add(f.slab((mid - half, mid + half), (d0 - 0.12, d0), (base + 3.0, top)), sign, id);
        if rng.chance(0.6) {
            let reach = rng.range(1.0, AWNING_MAX);
            let colour = *rng.pick(&SIGN_COLOURS);
            let colour = jitter(rng, colour, 0.15);
            let awning = if rng.chance(0.6) {
                self.material(Material::Fence { color: colour })
            } else {
                self.plain(colour, 0.1, rng)
            };
            let span = if door_at_start { (door.0, win.1) } else { (win.0, door.1) };
            self.add(f.slab(span, (d0 - reach * 0.5, d0), (base + 2.83, base + 2.88)), awning, id);
            self.add(f.slab(span, (d0 - reach, d0 - reach * 0.5), (base + 2.68, base + 2.73)), awning, id);
        }
    }

    /// A row of 1–4 bicycles parked along a kerb of `bx` facing a street, where no pole, tree or
    /// person stands.
    fn bicycles(&mut self, rng: &mut Rng, streets: &StreetGrid, bx: Footprint, remove: &[bool]) {
        let base = self.cfg.kerb;
        // Each kerb: start corner, direction along it, direction into the block.
        let kerbs = [
            (DVec2::new(bx[0], bx[1]), DVec2::X, DVec2::Y, bx[2] - bx[0]),
            (DVec2::new(bx[0], bx[3]), DVec2::X, DVec2::NEG_Y, bx[2] - bx[0]),
            (DVec2::new(bx[0], bx[1]), DVec2::Y, DVec2::X, bx[3] - bx[1]),
            (DVec2::new(bx[2], bx[1]), DVec2::Y, DVec2::NEG_X, bx[3] - bx[1]),
        ];
        // Bicycles keep clear of block corners (m).
        let margin = 5.0;
        let pitch = 1.9;
        for (corner, along, inward, len) in kerbs {
            let (go, n) = (rng.chance(self.cfg.bicycles), 1 + rng.below(4));
            if !go || street_facing(streets, bx, inward).is_none() || len < 2.0 * margin + pitch * n as f64 {
                continue;
            }
            for _try in 0..6 {
                let s = rng.range(margin, len - margin - pitch * n as f64);
                let (p, q) = (corner + along * (s - 0.3) + inward * 0.2, corner + along * (s + pitch * n as f64 + 0.3));
                let q = q + inward * (BIKE_KERB + 0.45);
                let zone = [p.x.min(q.x), p.y.min(q.y), p.x.max(q.x), p.y.max(q.y)];
                let blocked = self.statics.iter().enumerate().any(|(i, pr)| {
                    let (h0, h1) = heights(&pr.shape);
                    !remove.get(i).copied().unwrap_or(false)
                        && h1 > base + 0.05
                        && h0 < base + 1.3
                        && overlaps(pr.shape.footprint(), zone)
                });
                if blocked {
                    continue;
                }
                for k in 0..n {
                    let c = corner + along * (s + pitch * (k as f64 + 0.5)) + inward * BIKE_KERB;
                    self.bicycle(rng, c, along, base);
                }
                break;
            }
        }
    }

    /// One bicycle standing at `c` (ground point) along `along` (±X or ±Z): a model when the
    /// assets have one, else 8 primitives — disc wheels, frame tubes, fork, saddle, handlebar.
    fn bicycle(&mut self, rng: &mut Rng, c: DVec2, along: DVec2, base: f64) {
        let id = self.object();
        let flip = if rng.chance(0.5) { 1.0 } else { -1.0 };
        let yaw = along.x.atan2(along.y) + if flip > 0.0 { 0.0 } else { PI };
        if let Some(shape) = self.model(ModelClass::Bicycle, rng, DVec3::new(c.x, -base, c.y), yaw, 0.7) {
            let tint = jitter(rng, [1.0; 3], 0.15);
            let m = self.material(Material::Model { tint });
            self.add(shape, m, id);
            return;
        }
        let a = along * flip;
        let side = DVec2::new(-a.y, a.x);
        let frame_colour = *rng.pick(&SIGN_COLOURS);
        let frame_colour = jitter(rng, frame_colour, 0.2);
        let frame = self.plain(frame_colour, 0.1, rng);
        let rubber = self.plain([0.02, 0.02, 0.02], 0.1, rng);
        // A part: centre `s` along and height `h` above the sidewalk, half sizes along, up, across.
        let part = |s: f64, h: f64, half: (f64, f64, f64)| {
            let p = c + a * s;
            let hx = (a.x * half.0).abs() + (side.x * half.2).abs();
            let hz = (a.y * half.0).abs() + (side.y * half.2).abs();
            YawBox::new(DVec3::new(p.x, -(base + h), p.y), DVec3::new(hx, half.1, hz), 0.0)
        };
        let wheel_r = 0.34;
        for s in [-0.52, 0.52] {
            let p = c + a * s;
            let radii = DVec3::new(
                (a.x * wheel_r).abs() + (side.x * 0.025).abs(),
                wheel_r,
                (a.y * wheel_r).abs() + (side.y * 0.025).abs(),
            );
            self.add(
                Shape::Ellipsoid(Ellipsoid { centre: DVec3::new(p.x, -(base + wheel_r), p.y), radii }),
                rubber,
                id,
            );
        }
        // Top tube, seat tube, lower tube to the rear hub, fork with head tube.
        self.add(Shape::Box(part(0.1, 0.8, (0.32, 0.02, 0.02))), frame, id);
        self.add(Shape::Box(part(-0.2, 0.6, (0.02, 0.26, 0.02))), frame, id);
        self.add(Shape::Box(part(-0.1, 0.36, (0.42, 0.02, 0.02))), frame, id);
        self.add(Shape::Box(part(0.47, 0.64, (0.02, 0.3, 0.02))), frame, id);
        self.add(Shape::Box(part(-0.22, 0.9, (0.13, 0.03, 0.07))), rubber, id);
        self.add(Shape::Box(part(0.45, 0.96, (0.03, 0.015, 0.25))), rubber, id);
    }
}

fn scale(c: Rgb, k: f64) -> Rgb {
    [c[0] * k, c[1] * k, c[2] * k]
}

#[cfg(test)]
mod tests;
