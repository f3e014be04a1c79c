//! Procedural towns: a street grid, blocks with buildings, street furniture, cars and people.
//!
//! Generation, all from one seed:
//! 1. **Streets**: `streets.0` north–south and `streets.1` east–west streets whose spacing is
//!    drawn per gap from `block_size`, plus a ring of border blocks so every street has
//!    buildings on both sides.
//! 2. **Blocks**: each gap between streets is a block raised by `kerb` (its edge band of width
//!    `sidewalk` is paved, the inside grass or plaza). Along each side, lots of random width
//!    hold a building of random depth, height, setback and facade, or (with `park_probability`)
//!    a fenced park with trees.
//! 3. **Furniture**: rows of trees and street lights on the sidewalks.
//! 4. **Traffic**: parked cars in the parking lanes, cars driving closed loops around blocks,
//!    people standing or walking along sidewalks.
//!
//! 5. **Additions** ([`TownConfig::v2`], all off by default): squares, pedestrian lanes, arcades,
//!    shop fronts, parked bicycles and photo textures, made after everything else from their own
//!    random streams (see `extras`), so `TownConfig::default()` towns are exactly those of the
//!    first datasets.
//!
//! The palette (wall colours, brick share, glass, paving, grass, paint, sky and sun) is drawn per
//! town too, so towns differ in layout and look.

mod extras;

use super::actor::{Actor, Motion};
use super::assets::Assets;
use super::light::Lighting;
use super::material::{Facade, Material, Rgb};
use super::pattern::scale;
use super::primitive::{Ellipsoid, Footprint, Primitive, Shape, VCylinder, YawBox};
use super::road::{LANE_WIDTH, RoadStyle};
use super::route::{Route, StreetGrid};
use super::scene::CELL;
use super::trimesh::TriMesh;
use super::world::{Ground, World, WorldKind};
use crate::rng::Rng;
use glam::{DVec2, DVec3};
use std::sync::Arc;

/// Parameters of town generation (lengths in metres). `Default` gives a town about
/// 300 m × 300 m with four streets each way.
#[derive(Debug, Clone, PartialEq)]
pub struct TownConfig {
    /// Number of north–south and east–west streets.
    pub streets: (usize, usize),
    /// Range of block sizes between streets.
    pub block_size: (f64, f64),
    /// Depth of the ring of blocks outside the outer streets.
    pub border: f64,
    /// Kerb-to-kerb road width: two 3.5 m lanes and two parking lanes.
    pub road_width: f64,
    /// Sidewalk width.
    pub sidewalk: f64,
    /// Kerb height.
    pub kerb: f64,
    /// Range of lot widths along a street.
    pub lot_width: (f64, f64),
    /// Range of building depths.
    pub building_depth: (f64, f64),
    /// Range of building heights.
    pub height: (f64, f64),
    /// Chance that a lot is a park instead of a building.
    pub park_probability: f64,
    /// Chance that a block side has a row of trees.
    pub tree_row_probability: f64,
    /// Tree spacing in a row.
    pub tree_spacing: f64,
    /// Street light spacing.
    pub pole_spacing: f64,
    /// Chance that a 6.5 m parking slot holds a car.
    pub parking_probability: f64,
    /// Cars driving around blocks.
    pub moving_cars: usize,
    /// People walking along sidewalks.
    pub walkers: usize,
    /// People standing still.
    pub standers: usize,
    /// Chance that a block with streets on all four sides is a square (paved, with a fountain
    /// or monument, benches, trees and lamps) instead of buildings.
    pub squares: f64,
    /// Chance that a block is cut by a cobbled pedestrian lane 3–6 m wide between two streets.
    pub lanes: f64,
    /// Chance that a building flush with the sidewalk has an arcade: a ground floor recessed
    /// behind a row of pillars.
    pub arcades: f64,
    /// Chance that a ground floor along a town's two main streets is a shop front (display
    /// windows, door, sign, awning); along other streets it is a third of this.
    pub shops: f64,
    /// Chance that a kerb along a street has a row of 1–4 parked bicycles.
    pub bicycles: f64,
    /// Chance that a surface which may take a photo texture (square and lane paving,
    /// sidewalks, shop ground floors, monuments) takes one, when the assets have photos.
    pub photos: f64,
}

impl TownConfig {
    /// The defaults with every addition on: squares on 15 % of inner blocks, lanes through 30 %
    /// of blocks, arcades on 20 % of flush buildings, shops on half the ground floors of the
    /// main streets, bicycles on 35 % of kerbs and photo textures on half the surfaces that
    /// may take them.
    pub fn v2() -> Self {
        Self { squares: 0.15, lanes: 0.3, arcades: 0.2, shops: 0.5, bicycles: 0.35, photos: 0.5, ..Self::default() }
    }

    /// Whether any addition is on (else the town is exactly the first generator's).
    fn has_additions(&self) -> bool {
        [self.squares, self.lanes, self.arcades, self.shops, self.bicycles, self.photos].iter().any(|&p| p > 0.0)
    }
}

impl Default for TownConfig {
    fn default() -> Self {
        Self {
            streets: (4, 4),
            block_size: (40.0, 70.0),
            border: 30.0,
            road_width: 12.0,
            sidewalk: 3.0,
            kerb: 0.15,
            lot_width: (8.0, 22.0),
            building_depth: (10.0, 18.0),
            height: (6.0, 36.0),
            park_probability: 0.12,
            tree_row_probability: 0.6,
            tree_spacing: 10.0,
            pole_spacing: 25.0,
            parking_probability: 0.45,
            moving_cars: 10,
            walkers: 24,
            standers: 12,
            squares: 0.0,
            lanes: 0.0,
            arcades: 0.0,
            shops: 0.0,
            bicycles: 0.0,
            photos: 0.0,
        }
    }
}

/// Per-town colour choices.
struct Palette {
    walls: Vec<Rgb>,
    brick_share: f64,
    trims: Vec<Rgb>,
    glass: Rgb,
    tile: Rgb,
    inner: Rgb,
    foliage: Rgb,
    cars: Vec<Rgb>,
    clothes: Vec<Rgb>,
}

fn jitter(rng: &mut Rng, c: Rgb, amount: f64) -> Rgb {
    let s = 1.0 + rng.range(-amount, amount);
    [c[0] * s * rng.range(0.92, 1.08), c[1] * s * rng.range(0.92, 1.08), c[2] * s * rng.range(0.92, 1.08)]
}

impl Palette {
    fn random(rng: &mut Rng) -> Self {
        // Base wall colours (linear RGB): brick red, sandstone, concrete grey, white render,
        // ochre, pastel blue, dark brown.
        let bases: [Rgb; 7] = [
            [0.35, 0.12, 0.07],
            [0.55, 0.45, 0.3],
            [0.4, 0.4, 0.4],
            [0.7, 0.68, 0.62],
            [0.6, 0.4, 0.15],
            [0.35, 0.45, 0.55],
            [0.2, 0.12, 0.08],
        ];
        let walls = (0..4)
            .map(|_| {
                let i = rng.below(bases.len());
                jitter(rng, bases[i], 0.2)
            })
            .collect();
        let trims = (0..3).map(|_| jitter(rng, [0.75, 0.73, 0.68], 0.25)).collect();
        let grass = rng.chance(0.6);
        Self {
            walls,
            brick_share: rng.range(0.2, 0.7),
            trims,
            glass: jitter(rng, [0.06, 0.09, 0.12], 0.3),
            tile: jitter(rng, [0.45, 0.43, 0.4], 0.2),
            inner: if grass { jitter(rng, [0.08, 0.2, 0.04], 0.2) } else { jitter(rng, [0.35, 0.3, 0.25], 0.2) },
            foliage: jitter(rng, [0.06, 0.16, 0.04], 0.3),
            cars: (0..6).map(|_| [rng.range(0.02, 0.7), rng.range(0.02, 0.7), rng.range(0.02, 0.7)]).collect(),
            clothes: (0..6).map(|_| [rng.range(0.02, 0.5), rng.range(0.02, 0.5), rng.range(0.02, 0.5)]).collect(),
        }
    }
}

/// Builder state while generating.
struct Builder<'a> {
    cfg: &'a TownConfig,
    assets: &'a Assets,
    /// Meshes of placed models.
    meshes: Vec<Arc<TriMesh>>,
    /// Every block made, for the additions.
    blocks: Vec<extras::BlockRec>,
    /// Every lot made, for the additions.
    lots: Vec<extras::LotRec>,
    rng: Rng,
    palette: Palette,
    statics: Vec<Primitive>,
    movers: Vec<Actor>,
    materials: Vec<Material>,
    next_object: u32,
    max_height: f64,
    /// Shared materials.
    bark: u16,
    metal: u16,
    fence: u16,
    skin: u16,
}

impl Builder<'_> {
    fn material(&mut self, m: Material) -> u16 {
        self.materials.push(m);
        (self.materials.len() - 1) as u16
    }

    fn object(&mut self) -> u32 {
        self.next_object += 1;
        self.next_object
    }

    fn add(&mut self, shape: Shape, material: u16, object: u32) {
        self.max_height = self.max_height.max(-shape.top_y());
        self.statics.push(Primitive { shape, material, object });
    }

    fn add_actor(&mut self, actor: Actor) {
        if actor.motion.moves() {
            self.movers.push(actor);
        } else {
            let mut prims = Vec::new();
            actor.place(0.0, &mut prims);
            for p in prims {
                self.add(p.shape, p.material, p.object);
            }
        }
    }

    fn tree(&mut self, x: f64, z: f64, base: f64) {
        let id = self.object();
        let trunk_h = self.rng.range(2.0, 3.5);
        let trunk = VCylinder { x, z, radius: self.rng.range(0.12, 0.25), y0: -(base + trunk_h + 0.5), y1: -base };
        self.add(Shape::Cylinder(trunk), self.bark, id);
        let r = self.rng.range(1.5, 3.0);
        let crown = Ellipsoid {
            centre: DVec3::new(x, -(base + trunk_h + r * 0.8), z),
            radii: DVec3::new(r, r * self.rng.range(0.8, 1.3), r),
        };
        let tint = jitter(&mut self.rng, self.palette.foliage, 0.25);
        let salt = self.rng.next_u64();
        let m = self.material(Material::Foliage { color: tint, salt });
        self.add(Shape::Ellipsoid(crown), m, id);
    }

    fn pole(&mut self, x: f64, z: f64, base: f64, arm: DVec2) {
        let id = self.object();
        let h = self.rng.range(5.0, 7.0);
        self.add(Shape::Cylinder(VCylinder { x, z, radius: 0.08, y0: -(base + h), y1: -base }), self.metal, id);
        // The lamp arm reaches 1.2 m over the road.
        let c = DVec3::new(x + arm.x * 0.6, -(base + h - 0.1), z + arm.y * 0.6);
        let half = DVec3::new(0.6 * arm.x.abs() + 0.12, 0.1, 0.6 * arm.y.abs() + 0.12);
        self.add(Shape::Box(YawBox::new(c, half, 0.0)), self.metal, id);
    }

    fn person(&mut self, motion: Motion) {
        let id = self.object();
        let shirt = *self.rng.pick(&self.palette.clothes);
        let trousers = *self.rng.pick(&self.palette.clothes);
        let m = self.material(Material::Person { shirt, trousers: scale(trousers, 0.6) });
        self.add_actor(Actor::person(m, self.skin, motion, id));
    }

    fn car(&mut self, motion: Motion) {
        let id = self.object();
        let paint = *self.rng.pick(&self.palette.cars);
        let body = self.material(Material::CarBody { paint });
        let cabin = self.material(Material::CarCabin { paint });
        self.add_actor(Actor::car(body, cabin, motion, id));
    }

    fn facade(&mut self) -> Material {
        let rng = &mut self.rng;
        let base = self.palette.walls[rng.below(self.palette.walls.len())];
        let wall = jitter(rng, base, 0.1);
        let facade = Facade {
            wall,
            trim: self.palette.trims[rng.below(self.palette.trims.len())],
            glass: jitter(rng, self.palette.glass, 0.3),
            door: jitter(rng, [0.15, 0.08, 0.04], 0.4),
            brick: rng.chance(self.palette.brick_share),
            floor_height: rng.range(2.9, 3.8),
            bay: rng.range(2.2, 4.0),
            window_width: rng.range(0.35, 0.65),
            salt: rng.next_u64(),
        };
        Material::Building { facade, roof: jitter(rng, [0.2, 0.2, 0.2], 0.3) }
    }

    /// A lot of the side of a block: `front` is the lot's kerb-side edge (a segment along
    /// the inner rectangle), `inward` the unit direction into the block, `depth` the room.
    fn lot(&mut self, a: DVec2, b: DVec2, inward: DVec2, room: f64, base: f64) {
        let along = (b - a).normalize();
        if self.rng.chance(self.cfg.park_probability) {
            let fence_id = self.object();
            let mid = (a + b) * 0.5 + inward * 0.05;
            let len = a.distance(b);
            let half = DVec3::new((along.x * len * 0.5).abs() + 0.03, 0.6, (along.y * len * 0.5).abs() + 0.03);
            self.add(Shape::Box(YawBox::new(DVec3::new(mid.x, -(base + 0.6), mid.y), half, 0.0)), self.fence, fence_id);
            let n = (len / 7.0).floor() as usize;
            for k in 0..n {
                let p = a + along * (3.5 + 7.0 * k as f64) + inward * self.rng.range(3.0, room.clamp(3.5, 12.0));
                self.tree(p.x, p.y, base);
            }
            self.lots.push(extras::LotRec { a, b, inward, building: None });
            return;
        }
        let id = self.object();
        let setback = if self.rng.chance(0.3) { self.rng.range(0.5, 3.0) } else { 0.0 };
        let gap = if self.rng.chance(0.25) { self.rng.range(0.5, 2.0) } else { 0.0 };
        let depth = self.rng.range(self.cfg.building_depth.0, self.cfg.building_depth.1).min(room);
        let height = self.rng.range(self.cfg.height.0, self.cfg.height.1);
        let p0 = a + along * gap * 0.5 + inward * setback;
        let p1 = b - along * gap * 0.5 + inward * depth;
        let (lo, hi) = (p0.min(p1), p0.max(p1));
        let m = self.facade();
        let mat = self.material(m);
        let shape = YawBox::from_corners(DVec3::new(lo.x, -(base + height), lo.y), DVec3::new(hi.x, -base, hi.y));
        let building = extras::Building { prim: self.statics.len(), setback, gap, depth, height };
        self.add(Shape::Box(shape), mat, id);
        self.lots.push(extras::LotRec { a, b, inward, building: Some(building) });
    }

    fn block(&mut self, bx: Footprint) {
        let cfg = self.cfg;
        let base = cfg.kerb;
        let id = self.object();
        let salt = self.rng.next_u64();
        let tile = jitter(&mut self.rng, self.palette.tile, 0.05);
        let inner = self.palette.inner;
        let m = self.material(Material::Block { bounds: bx, sidewalk: cfg.sidewalk, tile, inner, salt });
        self.add(
            Shape::Box(YawBox::from_corners(DVec3::new(bx[0], -base, bx[1]), DVec3::new(bx[2], 0.0, bx[3]))),
            m,
            id,
        );
        let s = cfg.sidewalk;
        let inner_rect = [bx[0] + s, bx[1] + s, bx[2] - s, bx[3] - s];
        let (w, d) = (inner_rect[2] - inner_rect[0], inner_rect[3] - inner_rect[1]);
        let (first_prim, first_lot) = (self.statics.len(), self.lots.len());
        if w < 4.0 || d < 4.0 {
            // Too small for buildings (below about a room's size).
            self.blocks.push(extras::BlockRec {
                bounds: bx,
                prims: first_prim..first_prim,
                lots: first_lot..first_lot,
            });
            return;
        }
        // South and north sides span the full width; west and east fit between them.
        let dep_s = self.rng.range(cfg.building_depth.0, cfg.building_depth.1).min(d * 0.5);
        let dep_n = self.rng.range(cfg.building_depth.0, cfg.building_depth.1).min(d * 0.5);
        let sides = [
            (DVec2::new(inner_rect[0], inner_rect[1]), DVec2::new(inner_rect[2], inner_rect[1]), DVec2::Y, dep_s),
            (DVec2::new(inner_rect[0], inner_rect[3]), DVec2::new(inner_rect[2], inner_rect[3]), DVec2::NEG_Y, dep_n),
            (
                DVec2::new(inner_rect[0], inner_rect[1] + dep_s),
                DVec2::new(inner_rect[0], inner_rect[3] - dep_n),
                DVec2::X,
                w * 0.5,
            ),
            (
                DVec2::new(inner_rect[2], inner_rect[1] + dep_s),
                DVec2::new(inner_rect[2], inner_rect[3] - dep_n),
                DVec2::NEG_X,
                w * 0.5,
            ),
        ];
        for (a, b, inward, room) in sides {
            let len = a.distance(b);
            if len < 1.0 {
                continue;
            }
            let dir = (b - a) / len;
            let mut s0 = 0.0;
            while s0 < len - 1e-6 {
                let mut lw = self.rng.range(cfg.lot_width.0, cfg.lot_width.1);
                // A remainder shorter than the smallest lot joins this one.
                if len - s0 - lw < cfg.lot_width.0 {
                    lw = len - s0;
                }
                self.lot(a + dir * s0, a + dir * (s0 + lw), inward, room, base);
                s0 += lw;
            }
        }
        let (prims, lots) = (first_prim..self.statics.len(), first_lot..self.lots.len());
        self.blocks.push(extras::BlockRec { bounds: bx, prims, lots });
        self.sidewalk_furniture(bx, base);
    }

    /// Trees, street lights and standing or walking people along the block's four kerbs.
    fn sidewalk_furniture(&mut self, bx: Footprint, base: f64) {
        let cfg = self.cfg;
        // Each kerb: start corner, direction along it, outward direction (towards the road).
        let kerbs = [
            (DVec2::new(bx[0], bx[1]), DVec2::X, DVec2::NEG_Y, bx[2] - bx[0]),
            (DVec2::new(bx[0], bx[3]), DVec2::X, DVec2::Y, bx[2] - bx[0]),
            (DVec2::new(bx[0], bx[1]), DVec2::Y, DVec2::NEG_X, bx[3] - bx[1]),
            (DVec2::new(bx[2], bx[1]), DVec2::Y, DVec2::X, bx[3] - bx[1]),
        ];
        // Furniture keeps clear of block corners where the kerbs meet (m).
        let margin = 4.0;
        for (corner, along, out, len) in kerbs {
            if len < 2.0 * margin + 1.0 {
                continue;
            }
            if self.rng.chance(cfg.tree_row_probability) {
                let mut s = margin + self.rng.range(0.0, cfg.tree_spacing * 0.5);
                while s < len - margin {
                    let p = corner + along * s - out * 0.9;
                    self.tree(p.x, p.y, base);
                    s += cfg.tree_spacing * self.rng.range(0.8, 1.2);
                }
            }
            let mut s = margin + self.rng.range(0.0, cfg.pole_spacing * 0.5);
            while s < len - margin {
                let p = corner + along * s - out * 0.4;
                self.pole(p.x, p.y, base, out);
                s += cfg.pole_spacing * self.rng.range(0.9, 1.1);
            }
        }
    }
}

/// Generates the town for `seed`: a [`World`] of kind [`WorldKind::Town`] on
/// [`Ground::Streets`], lit by a random sun and sky, without photo textures or models
/// ([`generate_with`] and no assets).
pub fn generate(cfg: &TownConfig, seed: u64) -> World {
    generate_with(cfg, seed, &Assets::default())
}

/// Generates the town for `seed`, dressing its additions with `assets` (photo textures on
/// paving and walls, bicycle and bench models) where [`TownConfig::photos`] and the
/// additions ask for them. With every addition at 0 the town is [`generate`]'s of the first
/// datasets, whatever the assets.
pub fn generate_with(cfg: &TownConfig, seed: u64, assets: &Assets) -> World {
    {
        let mut rng = Rng::derive(seed, 0);
        let palette = Palette::random(&mut rng);
        let light = Lighting::random(&mut Rng::derive(seed, 1));
        let mut style_rng = Rng::derive(seed, 2);
        let road = RoadStyle {
            asphalt: jitter(&mut style_rng, [0.07, 0.07, 0.075], 0.25),
            centre_paint: if style_rng.chance(0.5) { [0.75, 0.55, 0.05] } else { [0.75, 0.75, 0.72] },
            paint: [0.75, 0.75, 0.72],
            field: jitter(&mut style_rng, [0.12, 0.15, 0.06], 0.2),
            salt: style_rng.next_u64(),
        };
        let hw = cfg.road_width * 0.5;
        let positions = |n: usize, rng: &mut Rng| {
            let mut v = Vec::with_capacity(n);
            let mut x = cfg.border + hw;
            for _ in 0..n {
                v.push(x);
                x += cfg.road_width + rng.range(cfg.block_size.0, cfg.block_size.1);
            }
            v
        };
        let mut layout_rng = Rng::derive(seed, 3);
        let xs = positions(cfg.streets.0.max(1), &mut layout_rng);
        let zs = positions(cfg.streets.1.max(1), &mut layout_rng);
        let width = xs.last().copied().unwrap_or(0.0) + hw + cfg.border;
        let depth = zs.last().copied().unwrap_or(0.0) + hw + cfg.border;
        let streets = StreetGrid { xs, zs, road_width: cfg.road_width };
        let mut b = Builder {
            cfg,
            assets,
            meshes: Vec::new(),
            blocks: Vec::new(),
            lots: Vec::new(),
            rng: Rng::derive(seed, 4),
            palette,
            statics: Vec::new(),
            movers: Vec::new(),
            materials: Vec::new(),
            next_object: 0,
            max_height: 0.0,
            bark: 0,
            metal: 0,
            fence: 0,
            skin: 0,
        };
        b.bark = b.material(Material::Bark { color: [0.12, 0.07, 0.04] });
        b.metal = b.material(Material::Plain { color: [0.25, 0.26, 0.28], noise: 0.1, salt: 4 });
        let fence_colour = jitter(&mut b.rng, [0.3, 0.2, 0.1], 0.4);
        b.fence = b.material(Material::Fence { color: fence_colour });
        b.skin = b.material(Material::Plain { color: [0.45, 0.3, 0.22], noise: 0.1, salt: 5 });
        let cuts = |v: &[f64], end: f64| {
            let mut c = vec![0.0];
            for &s in v {
                c.push(s - hw);
                c.push(s + hw);
            }
            c.push(end);
            c
        };
        let (cx, cz) = (cuts(&streets.xs, width), cuts(&streets.zs, depth));
        for i in (0..cx.len()).step_by(2) {
            for j in (0..cz.len()).step_by(2) {
                b.block([cx[i], cz[j], cx[i + 1], cz[j + 1]]);
            }
        }
        b.parked_cars(&streets, width, depth);
        b.traffic(&streets, width, depth);
        if cfg.has_additions() {
            b.additions(&streets, seed);
        }
        World {
            kind: WorldKind::Town,
            extent: [0.0, 0.0, width, depth],
            statics: b.statics,
            movers: b.movers,
            materials: b.materials,
            meshes: b.meshes,
            textures: assets.textures.clone(),
            ground: Ground::Streets { grid: streets, road },
            light,
            walks: Vec::new(),
            max_height: b.max_height,
            cell: CELL,
            seed,
        }
    }
}

impl Builder<'_> {
    /// Parked cars along both kerbs of every street, kept out of intersections.
    fn parked_cars(&mut self, streets: &StreetGrid, width: f64, depth: f64) {
        let hw = self.cfg.road_width * 0.5;
        // Centre of the parking lane, between the driving lane and the kerb.
        let offset = 0.5 * (LANE_WIDTH + hw);
        let slot = 6.5;
        let clear = hw + 5.0; // Keep clear of intersections (m from the crossing street's axis).
        let mut runs = Vec::new();
        for &x in &streets.xs {
            for side in [-1.0, 1.0] {
                runs.push((DVec2::new(x + side * offset, 0.0), DVec2::Y, depth, &streets.zs));
            }
        }
        for &z in &streets.zs {
            for side in [-1.0, 1.0] {
                runs.push((DVec2::new(0.0, z + side * offset), DVec2::X, width, &streets.xs));
            }
        }
        for (start, dir, len, crossings) in runs {
            let mut s = slot * 0.5;
            while s < len - slot * 0.5 {
                let coord = if dir.x > 0.0 { start.x + s } else { start.y + s };
                let near = crossings.iter().any(|&c| (coord - c).abs() < clear);
                if !near && self.rng.chance(self.cfg.parking_probability) {
                    let p = start + dir * s;
                    let heading = dir.x.atan2(dir.y) + if self.rng.chance(0.5) { 0.0 } else { std::f64::consts::PI };
                    self.car(Motion::Parked { pos: p, heading });
                }
                s += slot;
            }
        }
    }

    /// Moving cars around random rectangles of blocks, and people on the sidewalks.
    fn traffic(&mut self, streets: &StreetGrid, width: f64, depth: f64) {
        let (nx, nz) = (streets.xs.len(), streets.zs.len());
        if nx >= 2 && nz >= 2 {
            for _ in 0..self.cfg.moving_cars {
                let i0 = self.rng.below(nx - 1);
                let i1 = i0 + 1 + self.rng.below(nx - 1 - i0);
                let j0 = self.rng.below(nz - 1);
                let j1 = j0 + 1 + self.rng.below(nz - 1 - j0);
                let mut nodes =
                    vec![streets.node(i0, j0), streets.node(i0, j1), streets.node(i1, j1), streets.node(i1, j0)];
                if self.rng.chance(0.5) {
                    nodes.reverse();
                }
                let route = Route::through(&nodes, true, LANE_WIDTH * 0.5, 7.0);
                let s0 = self.rng.range(0.0, route.length());
                let speed = self.rng.range(5.0, 11.0);
                self.car(Motion::Drive { route, s0, speed });
            }
        }
        let hw = self.cfg.road_width * 0.5;
        // People stay in the middle of the sidewalk, this far from the kerb (m).
        let walk = hw + self.cfg.sidewalk * 0.6;
        for k in 0..self.cfg.walkers + self.cfg.standers {
            let along_x = self.rng.chance(0.5);
            let (a, b) = if along_x {
                let z = *self.rng.pick(&streets.zs) + if self.rng.chance(0.5) { walk } else { -walk };
                let x = self.rng.range(0.0, width - 30.0);
                (DVec2::new(x, z), DVec2::new(x + self.rng.range(10.0, 30.0), z))
            } else {
                let x = *self.rng.pick(&streets.xs) + if self.rng.chance(0.5) { walk } else { -walk };
                let z = self.rng.range(0.0, depth - 30.0);
                (DVec2::new(x, z), DVec2::new(x, z + self.rng.range(10.0, 30.0)))
            };
            let motion = if k < self.cfg.walkers {
                Motion::Walk { a, b, speed: self.rng.range(1.0, 1.6), phase: self.rng.unit() }
            } else {
                Motion::Parked { pos: a, heading: 0.0 }
            };
            self.person(motion);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn towns_differ_by_seed_and_repeat_for_a_seed() {
        let cfg = TownConfig::default();
        let a = generate(&cfg, 1);
        let b = generate(&cfg, 1);
        let c = generate(&cfg, 2);
        assert_eq!(a.statics, b.statics);
        assert_ne!(a.statics.len(), 0);
        assert!(a.statics != c.statics);
        assert_eq!(a.movers.len(), cfg.moving_cars + cfg.walkers);
        assert!(a.max_height > cfg.height.0 && a.max_height <= cfg.height.1 + cfg.kerb + 1.0);
    }

    #[test]
    fn parked_cars_stay_out_of_the_driving_lanes() {
        let cfg = TownConfig { moving_cars: 0, walkers: 0, standers: 0, ..TownConfig::default() };
        let t = generate(&cfg, 5);
        let mut cars = 0;
        for p in &t.statics {
            if let (Shape::Box(bx), Material::CarBody { .. }) = (&p.shape, &t.materials[usize::from(p.material)]) {
                cars += 1;
                let fp = Shape::Box(*bx).footprint();
                let north_south = fp[3] - fp[1] > fp[2] - fp[0];
                let (c, streets) = if north_south {
                    (bx.centre.x, &t.streets().unwrap().xs)
                } else {
                    (bx.centre.z, &t.streets().unwrap().zs)
                };
                let off = streets.iter().map(|s| (c - s).abs()).fold(f64::INFINITY, f64::min);
                assert!(off - 0.9 >= LANE_WIDTH - 1e-9, "car at {off} m from the centre line");
            }
        }
        assert!(cars > 10);
    }
}
