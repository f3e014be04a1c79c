//! Furnished indoor worlds: homes and hotel rooms with doors, corridors, windows onto a
//! garden or a street, furniture and lamps, for training the depth network on interiors
//! (homes, hotels, real-estate tours) as well as streets.
//!
//! # Plans (`plan`)
//! A plan is drawn on a 0.1 m grid. A **home** has 2–6 rooms ([`IndoorConfig::rooms`]): its
//! rectangle (floor area from a 16–35 m² living room plus 9–20 m² per other room, aspect
//! 1–1.8) is cut by a slicing tree — each cut across the longer side at 30–70 %, no room side
//! under 2.6 m, no room but a corridor more than 2.6 times as long as wide — optionally after
//! taking out a corridor strip 1.3–1.8 m wide along the long side (which may stop short at a
//! room spanning the whole depth); two rooms that share part of an edge can merge into an L.
//! The largest room at least 3.2 m wide is the living room (sometimes with a kitchen corner),
//! the smallest of three or more a bathroom, then a kitchen, bedrooms (the first in the
//! squarest room left: a bed is 2 m long), an office or a dining room. A **hotel** is a
//! corridor with one or two rooms on one side, each an L of entry and bedroom with a bathroom
//! off the entry, and doors of other rooms drawn on the far wall. Rooms are joined along a
//! random spanning tree (bathrooms are leaves) by walkable doorways 1.05–1.2 m wide (or
//! 1.4–2.4 m openings between living spaces) and 2.25–2.4 m high, plus a few extra doorways
//! that make loops; outside walls get windows (sill 0.8–1.0 m, 1.2–1.6 m high, at least
//! 0.15 m under the ceiling) and, in living rooms and bedrooms, sometimes glass doors to the
//! floor. Ceilings are 2.4–2.8 m (a fifth of buildings 3–4 m), dropped by up to 0.25 m over
//! corridors and bathrooms. In some homes ([`IndoorConfig::stair_probability`]) 4.6 m of a
//! living or dining room wall is kept free of openings for a staircase.
//!
//! # Shell (`shell`)
//! Every room is closed: walls stand on every grid line between different spaces, each side a
//! separate slab (6 cm on a room side, 20 cm outside), cut only where there is an opening, with
//! sills and lintels; floors are 1 cm slabs (planks 12–22 cm wide, tiles, carpet or photo
//! textures), ceilings slabs up to a common roof. Door leaves stand swung back against the
//! wall (150–175°), or square to it, where they keep the walk clear; windows have frames and
//! are otherwise open, so the sky, the sun (which casts window-shaped patches on the floors)
//! and the outside (`outdoor`: lawn or paving, a hedge, trees and neighbouring houses 10–30 m
//! away) show through them.
//!
//! # Furniture (`furnish`, `props`)
//! Each room kind gets its pieces in order of importance, with real sizes: dining tables
//! 0.72–0.76 m high with chairs (seat 0.45 m, back 0.85–0.95 m), sofas 1.8–2.4 m wide,
//! 0.85–0.95 m deep and 0.8–0.9 m high facing a TV (43–65″ on a 0.42–0.55 m stand or on the
//! wall) 2–3.6 m away, coffee tables 0.4–0.45 m, beds in the European mattress sizes (90, 140,
//! 160 or 180 × 200 cm) with the mattress top at 0.5–0.6 m and a 0.9–1.2 m headboard,
//! nightstands 0.5–0.6 m, wardrobes 2.0–2.2 m high and 0.6 m deep (a coat hanger's width),
//! bookcases 0.3 m deep with books 16–30 cm tall, kitchen counters 0.9 m high and 0.6 m deep
//! (the co-ordinating sizes of EN 1116) with wall cabinets from 1.45 m, desks 0.72–0.76 m,
//! floor lamps 1.5–1.7 m, plants, 5 mm rugs, pictures with their lower edge at 1.05–1.4 m,
//! radiators under windows, curtains, baths 1.6–1.7 × 0.75 m, toilets (seat 0.4 m) and basins
//! (rim 0.85 m), and straight stairs of 18–20 cm rises whose runs follow Blondel's rule
//! (2 × rise + run = 63 cm) up into a stairwell. Most pieces stand against walls, some free
//! (tables with chairs round them, the sofa group). With models in [`Assets`]
//! ([`IndoorConfig::model_share`]) a real model of about the wanted size stands in for part
//! of the pieces of each class.
//!
//! # Light
//! The sun of [`Lighting::random`] lowered to 15–50° (so it reaches into rooms) and 1.6–2.6
//! times as strong as outdoors relative to the interior light, as a camera exposed for the
//! room sees it (a quarter of worlds are overcast instead); an ambient term of 0.16–0.24 for
//! the light bounced round the rooms (it is the sky term of the shading, so it also lights the
//! outside's shadows); a ceiling light per room (about 1 unit of irradiance at 1 m per 15 m²
//! of floor: a panel with its light just under it and a weaker one over it for the glow on
//! the ceiling), floor and table lamps, all with shadows. Walls of albedo 0.5 then come out at
//! a linear radiance of about 0.1–0.4.
//!
//! # Walk paths
//! [`World::walks`] holds one tour (`paths::tour`) from the corridor or living room through
//! every doorway, depth first and back: in each room from its most open spot (and a second
//! stop in big rooms) round the furniture to 0.7 m in front of a doorway, straight through its
//! middle, and on to the next room's open spot. Inside a room the path is planned after the
//! furniture (`paths::plan_room`: a 0.1 m grid of cells with the clearance plus half a cell
//! diagonal, Dijkstra, then pulled straight wherever a segment keeps the clearance exactly);
//! if furniture blocks a doorway, the piece whose removal opens it goes. Every segment is
//! [`WALK_CLEARANCE`] (plus 5 mm) from every static shape reaching between 0.98 m and 2.25 m
//! above the floor and 0.35 m from lower furniture; the generator checks the guarantee —
//! [`path_clearance`] ≥ [`WALK_CLEARANCE`] for shapes between 1.0 m and 2.0 m — at the end
//! and removes any piece that breaks it. Passages are at least 2.25 m high, ceilings at least
//! 2.3 m, and nothing else over a walk hangs lower than 2.25 m (ceiling lights), so a camera
//! at 1.9 m bobbing 3 cm also keeps 0.3 m from lintels, lights and ceilings. People walking
//! about ([`IndoorConfig::walkers`]) keep 1.5 m from the path.
//!
//! # Determinism
//! Every random choice comes from [`Rng::derive`]`(seed, stream)` streams in a fixed order,
//! and no hash-map order is used, so the same configuration, seed and assets give the same
//! world.

mod furnish;
mod outdoor;
mod paths;
mod plan;
mod props;
mod shell;
#[cfg(test)]
mod tests;

use super::assets::{Assets, SurfaceClass};
use super::light::{Lamp, Lighting};
use super::material::{Material, Rgb};
use super::primitive::{Primitive, Shape, YawBox};
use super::trimesh::TriMesh;
use super::world::{Ground, WALK_CLEARANCE, WalkPath, World, WorldKind};
use crate::rng::Rng;
use glam::{DVec2, DVec3};
use plan::{Plan, RoomKind as Kind, label_of};
use shell::{FloorStyle, RoomStyle, SlabRun};
use std::sync::Arc;

/// Thickness of the floor boards (m): the floor's top is at `Y = −FLOOR`.
const FLOOR: f64 = 0.01;
/// Clearance the placement keeps between walk segments and shapes in the camera's height
/// band (m): the guaranteed [`WALK_CLEARANCE`] and 5 mm for rounding.
const WALK_MARGIN: f64 = WALK_CLEARANCE + 0.005;
/// Clearance the placement keeps between walk segments and lower furniture (m): a walker's
/// legs and hips.
const LOW_MARGIN: f64 = 0.35;
/// Lower and upper edge of the camera's height band (m above the floor) of
/// [`path_clearance`].
const BAND: (f64, f64) = (1.0, 2.0);

/// World `Y` of a height `h` above the floor.
fn y(h: f64) -> f64 {
    -(FLOOR + h)
}

/// Parameters of indoor worlds (lengths in metres).
#[derive(Debug, Clone, PartialEq)]
pub struct IndoorConfig {
    /// Range of the number of rooms of a home, corridor included (2–6).
    pub rooms: (usize, usize),
    /// Smallest and largest room side (corridors may be longer).
    pub room_side: (f64, f64),
    /// Range of ceiling heights.
    pub ceiling: (f64, f64),
    /// Range of corridor widths (m); a drawn width under `paths::MIN_CORRIDOR` (1.41 m: the
    /// walk clearance each side of the middle plus the wall slabs and door trim) is raised to it.
    pub corridor_width: (f64, f64),
    /// Chance of a hotel instead of a home.
    pub hotel_probability: f64,
    /// Chance of a corridor in a home of four rooms or more.
    pub corridor_probability: f64,
    /// Chance that two rooms of a home of three or more merge into an L-shaped one.
    pub l_room_probability: f64,
    /// Chance that a living room, dining room or bedroom's outside wall has a glass door.
    pub glass_door_probability: f64,
    /// Chance that a home's living room has a staircase up along a wall.
    pub stair_probability: f64,
    /// Share of the pieces of a class that are real models when [`Assets`] has models of it.
    pub model_share: f64,
    /// People walking about (in rooms of 15 m² or more, 1.5 m from the walk path).
    pub walkers: usize,
    /// How far the outside scene reaches from the building (m).
    pub outdoor_radius: f64,
}

impl Default for IndoorConfig {
    fn default() -> Self {
        Self {
            rooms: (2, 6),
            room_side: (2.5, 12.0),
            ceiling: (2.3, 4.0),
            corridor_width: (1.5, 1.8),
            hotel_probability: 0.2,
            corridor_probability: 0.5,
            l_room_probability: 0.5,
            glass_door_probability: 0.25,
            stair_probability: 0.3,
            model_share: 0.6,
            walkers: 1,
            outdoor_radius: 30.0,
        }
    }
}

/// Builder state shared by the parts of the generator.
struct Builder<'a> {
    pub assets: &'a Assets,
    pub statics: Vec<Primitive>,
    pub materials: Vec<Material>,
    pub meshes: Vec<Arc<TriMesh>>,
    /// The asset model of each mesh.
    mesh_models: Vec<usize>,
    pub lamps: Vec<Lamp>,
    next_object: u32,
    pub max_height: f64,
}

impl<'a> Builder<'a> {
    fn new(assets: &'a Assets) -> Self {
        Self {
            assets,
            statics: Vec::new(),
            materials: Vec::new(),
            meshes: Vec::new(),
            mesh_models: Vec::new(),
            lamps: Vec::new(),
            next_object: 0,
            max_height: 0.0,
        }
    }

    /// Index of material `m` (shared with an equal one already in the table).
    pub fn material(&mut self, m: Material) -> u16 {
        if let Some(i) = self.materials.iter().position(|x| *x == m) {
            return i as u16;
        }
        self.materials.push(m);
        (self.materials.len() - 1) as u16
    }

    /// A plain material.
    pub fn plain(&mut self, color: Rgb, noise: f64, salt: u64) -> u16 {
        self.material(Material::Plain { color, noise, salt })
    }

    pub fn object(&mut self) -> u32 {
        self.next_object += 1;
        self.next_object
    }

    pub fn add(&mut self, shape: Shape, material: u16, object: u32) {
        self.max_height = self.max_height.max(-shape.top_y());
        self.statics.push(Primitive { shape, material, object });
    }

    /// An axis-aligned box between two corners.
    pub fn add_box(&mut self, a: DVec3, b: DVec3, m: u16, obj: u32) {
        self.add(Shape::Box(YawBox::from_corners(a, b)), m, obj);
    }

    /// A yawed box.
    pub fn add_shape_box(&mut self, centre: DVec3, half: DVec3, yaw: f64, m: u16, obj: u32) {
        self.add(Shape::Box(YawBox::new(centre, half, yaw)), m, obj);
    }

    /// Mesh index of asset model `model` (one mesh per model used).
    pub fn mesh(&mut self, model: usize) -> u32 {
        if let Some(i) = self.mesh_models.iter().position(|&m| m == model) {
            return i as u32;
        }
        self.mesh_models.push(model);
        self.meshes.push(self.assets.models[model].mesh.clone());
        (self.meshes.len() - 1) as u32
    }
}

/// A colour scaled by `1 ± amount` with a little per-channel variation.
fn jitter(rng: &mut Rng, c: Rgb, amount: f64) -> Rgb {
    let s = 1.0 + rng.range(-amount, amount);
    [c[0] * s * rng.range(0.95, 1.05), c[1] * s * rng.range(0.95, 1.05), c[2] * s * rng.range(0.95, 1.05)]
}

/// Generates the indoor world for `seed`: a [`World`] of kind [`WorldKind::Indoor`] on a
/// [`Ground::Plane`] (the garden or the street; rooms have their own floors), dressed with
/// `assets` where they have photo textures and models (an empty [`Assets`] gives a fully
/// procedural world).
pub fn generate(cfg: &IndoorConfig, seed: u64, assets: &Assets) -> World {
    build(cfg, seed, assets).0
}

/// The world with its plan and the list of placed pieces.
fn build(cfg: &IndoorConfig, seed: u64, assets: &Assets) -> (World, Plan, Vec<furnish::Reported>) {
    let plan = plan::generate(cfg, &mut Rng::derive(seed, 0));
    let mut b = Builder::new(assets);
    let mut style_rng = Rng::derive(seed, 1);
    let runs = shell::slab_runs(&plan);
    let styles = room_styles(&mut b, &plan, &runs, &mut style_rng);
    let roof = plan.rooms.iter().map(|r| r.ceiling).fold(0.0, f64::max) + 0.35;
    let ext_base = *style_rng.pick(&EXTERIOR);
    let ext_colour = jitter(&mut style_rng, ext_base, 0.1);
    let ext = b.plain(ext_colour, 0.12, style_rng.next_u64());
    shell::walls(&mut b, &plan, &runs, &styles, ext, roof);
    shell::floors_and_ceilings(&mut b, &plan, &styles, roof, &mut Rng::derive(seed, 2));
    let frame_colour = *style_rng.pick(&[[0.8, 0.8, 0.78], [0.05, 0.05, 0.05], [0.3, 0.18, 0.08], [0.35, 0.36, 0.37]]);
    let frame = b.plain(frame_colour, 0.03, 3);
    let sill = b.plain([0.75, 0.74, 0.7], 0.05, 4);
    shell::window_frames(&mut b, &plan, frame, sill);
    let segments = paths::door_segments(&plan);
    let door_colour = *style_rng.pick(&[[0.78, 0.78, 0.76], [0.75, 0.74, 0.7], [0.35, 0.22, 0.12], [0.2, 0.2, 0.21]]);
    let door = b.plain(door_colour, 0.04, 5);
    let handle = b.plain([0.5, 0.5, 0.52], 0.05, 6);
    let trim = b.plain(jitter(&mut style_rng, [0.8, 0.8, 0.78], 0.05), 0.03, 7);
    let ctx = shell::LeafContext { segments: &segments, door, handle, trim };
    let leaves = shell::doors(&mut b, &plan, &ctx, &mut Rng::derive(seed, 4));
    shell::closed_doors(&mut b, &plan, door, trim, handle);
    let mats = mats(&mut b, &mut style_rng);
    // Each room's doorway fronts, and which front of its room each doorway side is.
    let doorways = paths::doorways(&plan);
    let mut fronts: Vec<Vec<DVec2>> = vec![Vec::new(); plan.rooms.len()];
    let mut front_of = Vec::with_capacity(doorways.len());
    for d in &doorways {
        let mut idx = [0; 2];
        for (side, &(room, p)) in d.iter().enumerate() {
            idx[side] = fronts[room].len();
            fronts[room].push(p);
        }
        front_of.push(idx);
    }
    let centres: Vec<DVec2> =
        plan.openings.iter().filter(|o| o.kind.passage()).map(|o| o.point(o.centre(), 0.0, o.neg)).collect();
    let first_furniture = b.next_object + 1;
    let (report, walks) = {
        let paint = styles.iter().map(|s| s.wall).collect();
        let mut f =
            furnish::Furnisher::new(&mut b, &plan, &runs, &mats, Rng::derive(seed, 5), cfg, &leaves, fronts, paint);
        f.all();
        (f.report, f.walks)
    };
    let root = plan
        .rooms
        .iter()
        .position(|r| r.kind == Kind::Hallway)
        .or_else(|| plan.rooms.iter().position(|r| r.kind == Kind::Living))
        .unwrap_or(0);
    let tour = paths::tour(&walks, &doorways, &centres, &front_of, root, &mut Rng::derive(seed, 3));
    let last_furniture = b.next_object;
    let hotel = plan.rooms.iter().any(|r| r.kind == Kind::Hotel);
    let ground = outdoor::build(&mut b, &plan, hotel, cfg.outdoor_radius, &mut Rng::derive(seed, 6));
    let light = lighting(&mut Rng::derive(seed, 7), std::mem::take(&mut b.lamps));
    let (w, d) = (f64::from(plan.nx) * plan::DM, f64::from(plan.nz) * plan::DM);
    let r = cfg.outdoor_radius;
    let walk: WalkPath = tour.iter().map(|p| DVec3::new(p.x, -FLOOR, p.y)).collect();
    let mut world = World {
        kind: WorldKind::Indoor,
        extent: [-r, -r, w + r, d + r],
        statics: b.statics,
        movers: Vec::new(),
        materials: b.materials,
        meshes: b.meshes,
        textures: assets.textures.clone(),
        ground: Ground::Plane { material: ground },
        light,
        walks: vec![walk],
        max_height: b.max_height,
        cell: 1.0,
        seed,
    };
    let leaf_objects: Vec<u32> = leaves.iter().map(|l| l.object).collect();
    enforce_clearance(&mut world, first_furniture..=last_furniture, &leaf_objects);
    walkers(cfg, &mut world, &plan, &mut Rng::derive(seed, 8));
    (world, plan, report)
}

/// Outside wall renders: white, cream, grey, ochre, brick red.
const EXTERIOR: [Rgb; 5] =
    [[0.7, 0.68, 0.62], [0.62, 0.55, 0.42], [0.42, 0.42, 0.41], [0.55, 0.4, 0.18], [0.35, 0.13, 0.08]];

/// Minimum horizontal distance (m) from the walk path to any static shape that reaches
/// between 1.0 m and 2.0 m above the floor under the path (the path's `y`): boxes as turned
/// rectangles, cylinders as circles, ellipsoids by their bounding circle, meshes by their world
/// box. Infinite for a world without such shapes.
pub fn path_clearance(world: &World, path: &WalkPath) -> f64 {
    let mut best = f64::INFINITY;
    let segs: Vec<(DVec2, DVec2, f64)> = if path.len() == 1 {
        vec![(DVec2::new(path[0].x, path[0].z), DVec2::new(path[0].x, path[0].z), path[0].y)]
    } else {
        path.windows(2)
            .map(|w| (DVec2::new(w[0].x, w[0].z), DVec2::new(w[1].x, w[1].z), 0.5 * (w[0].y + w[1].y)))
            .collect()
    };
    for p in &world.statics {
        let (outline, y_top, y_bottom) = paths::flat(&p.shape);
        for &(a, b, floor) in &segs {
            let (top, bottom) = (floor - y_top, floor - y_bottom);
            if top > BAND.0 && bottom < BAND.1 {
                best = best.min(outline.seg_distance(a, b));
            }
        }
    }
    best
}

/// Removes furniture (objects `furniture`) and door leaves nearer than [`WALK_CLEARANCE`] to the walk path
/// in the camera's band; if anything else is that near, the path ends before it.
fn enforce_clearance(world: &mut World, furniture: std::ops::RangeInclusive<u32>, leaves: &[u32]) {
    let Some(path) = world.walks.first().cloned() else {
        return;
    };
    let mut bad: Vec<u32> = Vec::new();
    let mut cut = path.len();
    for (i, w) in path.windows(2).enumerate() {
        let (a, b, floor) = (DVec2::new(w[0].x, w[0].z), DVec2::new(w[1].x, w[1].z), 0.5 * (w[0].y + w[1].y));
        for p in &world.statics {
            let (outline, y_top, y_bottom) = paths::flat(&p.shape);
            let (top, bottom) = (floor - y_top, floor - y_bottom);
            if top > BAND.0 && bottom < BAND.1 && outline.seg_distance(a, b) < WALK_CLEARANCE {
                if furniture.contains(&p.object) || leaves.contains(&p.object) {
                    bad.push(p.object);
                } else {
                    cut = cut.min(i + 1);
                }
            }
        }
    }
    if !bad.is_empty() {
        world.statics.retain(|p| !bad.contains(&p.object));
    }
    world.walks[0].truncate(cut.max(1));
}

/// People walking back and forth across big rooms, kept 1.5 m from the walk path.
fn walkers(cfg: &IndoorConfig, world: &mut World, plan: &Plan, rng: &mut Rng) {
    use super::actor::{Actor, Motion};
    if cfg.walkers == 0 {
        return;
    }
    let path: Vec<DVec2> = world.walks[0].iter().map(|p| DVec2::new(p.x, p.z)).collect();
    let near_path = |p: DVec2| path.windows(2).any(|w| paths::seg_point(w[0], w[1], p) < 1.5);
    let mut placed = 0;
    for room in plan.rooms.iter().filter(|r| r.area() >= 15.0 && r.kind != Kind::Hallway) {
        if placed >= cfg.walkers {
            break;
        }
        let r = room.rects[0].metres();
        for _ in 0..20 {
            let a = DVec2::new(rng.range(r[0] + 0.7, r[2] - 0.7), rng.range(r[1] + 0.7, r[3] - 0.7));
            let b = DVec2::new(rng.range(r[0] + 0.7, r[2] - 0.7), rng.range(r[1] + 0.7, r[3] - 0.7));
            if a.distance(b) < 1.5 {
                continue;
            }
            // The walker's line must be clear of the path and of every piece of furniture.
            let steps = (a.distance(b) / 0.1).ceil() as usize;
            let pts: Vec<DVec2> = (0..=steps).map(|i| a.lerp(b, i as f64 / steps as f64)).collect();
            if pts.iter().any(|&p| near_path(p)) {
                continue;
            }
            let blocked = world.statics.iter().any(|p| {
                let (outline, y_top, y_bottom) = paths::flat(&p.shape);
                let (top, bottom) = (-y_top - FLOOR, -y_bottom - FLOOR);
                top > 0.01 && bottom < 2.0 && outline.seg_distance(a, b) < 0.35
            });
            if blocked {
                continue;
            }
            let object = world.statics.iter().map(|p| p.object).max().unwrap_or(0) + 1 + placed as u32;
            let shirt = [rng.range(0.03, 0.5), rng.range(0.03, 0.5), rng.range(0.03, 0.5)];
            let trousers = [rng.range(0.02, 0.2), rng.range(0.02, 0.2), rng.range(0.02, 0.25)];
            world.materials.push(Material::Person { shirt, trousers });
            let body = (world.materials.len() - 1) as u16;
            world.materials.push(Material::Plain { color: jitter(rng, [0.45, 0.3, 0.22], 0.3), noise: 0.1, salt: 5 });
            let skin = (world.materials.len() - 1) as u16;
            let motion = Motion::Walk { a, b, speed: rng.range(0.6, 1.2), phase: rng.unit() };
            world.movers.push(Actor::person(body, skin, motion, object));
            placed += 1;
            break;
        }
    }
}

/// The light of an indoor world with the lamps of its furniture (see the module docs).
fn lighting(rng: &mut Rng, lamps: Vec<Lamp>) -> Lighting {
    let mut l = Lighting::random(rng);
    let azimuth = rng.range(0.0, std::f64::consts::TAU);
    let elevation = rng.range(15f64.to_radians(), 50f64.to_radians());
    l.sun = DVec3::new(azimuth.sin() * elevation.cos(), -elevation.sin(), azimuth.cos() * elevation.cos());
    let warm = rng.range(0.0, 0.2);
    let overcast = rng.chance(0.25);
    let s = if overcast { rng.range(0.3, 0.7) } else { rng.range(1.6, 2.6) };
    l.sun_color = [s, s * (1.0 - 0.3 * warm), s * (1.0 - warm)];
    if overcast {
        l.clouds = rng.range(0.7, 1.0);
    }
    let a = rng.range(0.16, 0.24) * if overcast { 1.3 } else { 1.0 };
    l.ambient = [a, a * 0.98, a * 0.95];
    // Contact shadows under furniture and in corners, without darkening whole walls.
    l.ao_radius = 0.6;
    l.lamps = lamps;
    l
}

/// Neutral wall paints (linear albedo): white, warm white, cream, beige, light grey, greige.
const PAINTS: [Rgb; 6] = [
    [0.8, 0.8, 0.78],
    [0.78, 0.74, 0.66],
    [0.72, 0.66, 0.55],
    [0.58, 0.5, 0.38],
    [0.55, 0.56, 0.56],
    [0.5, 0.47, 0.42],
];
/// Accent paints: sage, navy, terracotta, dusty blue, mustard, forest green, blush, charcoal.
const ACCENTS: [Rgb; 8] = [
    [0.28, 0.36, 0.26],
    [0.05, 0.08, 0.16],
    [0.45, 0.2, 0.12],
    [0.3, 0.4, 0.5],
    [0.55, 0.38, 0.1],
    [0.06, 0.14, 0.1],
    [0.65, 0.45, 0.4],
    [0.1, 0.1, 0.1],
];
/// Wood floors: oak, light oak, walnut, dark oak, white-washed, grey-washed.
const WOODS: [Rgb; 6] = [
    [0.42, 0.26, 0.12],
    [0.55, 0.38, 0.2],
    [0.16, 0.08, 0.04],
    [0.28, 0.16, 0.07],
    [0.6, 0.52, 0.4],
    [0.36, 0.32, 0.27],
];
/// Floor tiles: white, grey, anthracite, beige, terracotta.
const TILES: [Rgb; 5] = [[0.7, 0.7, 0.68], [0.4, 0.4, 0.4], [0.1, 0.1, 0.11], [0.55, 0.48, 0.38], [0.4, 0.17, 0.08]];
/// Carpets: beige, grey, blue-grey, sand.
const CARPETS: [Rgb; 4] = [[0.45, 0.4, 0.32], [0.3, 0.3, 0.3], [0.18, 0.22, 0.3], [0.5, 0.45, 0.35]];

fn shades(b: &mut Builder<'_>, rng: &mut Rng, base: Rgb, n: usize, spread: f64, noise: f64) -> Vec<u16> {
    (0..n)
        .map(|_| {
            let c = jitter(rng, base, spread);
            let salt = rng.next_u64();
            b.plain(c, noise, salt)
        })
        .collect()
}

/// Floors, paint and trim per room: one wood floor and one paint for most of a home, tiles in
/// bathrooms and most kitchens, carpet in some bedrooms, an accent wall now and then, photo
/// textures where the assets have them.
fn room_styles(b: &mut Builder<'_>, plan: &Plan, runs: &[SlabRun], rng: &mut Rng) -> Vec<RoomStyle> {
    let floor_photos = b.assets.photos_of(SurfaceClass::Floor);
    let wall_photos = b.assets.photos_of(SurfaceClass::Wall);
    let base_paint = if rng.chance(0.6) { PAINTS[rng.below(2)] } else { *rng.pick(&PAINTS) };
    let wood = *rng.pick(&WOODS);
    let plank_w = rng.range(0.12, 0.22);
    let ceiling = b.plain([0.82, 0.82, 0.8], 0.02, 11);
    let skirting_colour = if rng.chance(0.7) { [0.8, 0.8, 0.78] } else { jitter(rng, wood, 0.1) };
    let skirting = b.plain(skirting_colour, 0.03, 12);
    let wood_floor = shades(b, rng, wood, 5, 0.12, 0.12);
    let mut out = Vec::with_capacity(plan.rooms.len());
    for (k, room) in plan.rooms.iter().enumerate() {
        let label = label_of(k);
        let paint = match room.kind {
            Kind::Bathroom | Kind::Kitchen => PAINTS[rng.below(2)],
            _ if rng.chance(0.3) => *rng.pick(&PAINTS),
            _ => base_paint,
        };
        // Faint noise: each wall piece has its own noise origin, so strong noise shows seams.
        let wall = b.plain(jitter(rng, paint, 0.03), 0.012, rng.next_u64());
        let along_x = room.rects[0].w() >= room.rects[0].d();
        let floor = if !floor_photos.is_empty() && rng.chance(0.6) {
            let p = floor_photos[rng.below(floor_photos.len())];
            let m = p.material([1.0; 3], 0.1, rng.next_u64());
            FloorStyle::Whole(b.material(m))
        } else {
            match room.kind {
                Kind::Bathroom => {
                    let c = *rng.pick(&TILES);
                    FloorStyle::Tiles { shades: shades(b, rng, c, 3, 0.04, 0.05), size: *rng.pick(&[0.3, 0.45, 0.6]) }
                }
                Kind::Kitchen if rng.chance(0.6) => {
                    let c = *rng.pick(&TILES);
                    FloorStyle::Tiles { shades: shades(b, rng, c, 3, 0.04, 0.05), size: *rng.pick(&[0.3, 0.45, 0.6]) }
                }
                Kind::Bedroom | Kind::Hotel | Kind::Office if rng.chance(0.35) => {
                    let base = *rng.pick(&CARPETS);
                    let c = jitter(rng, base, 0.15);
                    FloorStyle::Whole(b.plain(c, 0.2, rng.next_u64()))
                }
                Kind::Hallway if rng.chance(0.3) => {
                    let c = *rng.pick(&TILES);
                    FloorStyle::Tiles { shades: shades(b, rng, c, 3, 0.04, 0.05), size: 0.6 }
                }
                _ => FloorStyle::Planks { shades: wood_floor.clone(), width: plank_w, along_x },
            }
        };
        let accent =
            if matches!(room.kind, Kind::Living | Kind::Bedroom | Kind::Dining | Kind::Hotel) && rng.chance(0.3) {
                let own: Vec<usize> =
                    (0..runs.len()).filter(|&i| runs[i].label == label && runs[i].b - runs[i].a > 2.0).collect();
                if own.is_empty() {
                    None
                } else {
                    let i = own[rng.below(own.len())];
                    let m = if !wall_photos.is_empty() && rng.chance(0.4) {
                        let p = wall_photos[rng.below(wall_photos.len())];
                        b.material(p.material([1.0; 3], 0.0, 0))
                    } else {
                        let base = *rng.pick(&ACCENTS);
                        let c = jitter(rng, base, 0.08);
                        b.plain(c, 0.04, rng.next_u64())
                    };
                    Some((i, m))
                }
            } else {
                None
            };
        let wainscot = (room.kind == Kind::Bathroom).then(|| {
            let base = *rng.pick(&[[0.75, 0.75, 0.73], [0.6, 0.62, 0.62], [0.45, 0.5, 0.5], [0.7, 0.66, 0.58]]);
            let c = jitter(rng, base, 0.04);
            (b.plain(c, 0.03, rng.next_u64()), rng.range(1.2, 2.1).min(room.ceiling - 0.2))
        });
        out.push(RoomStyle {
            wall,
            accent,
            ceiling,
            floor,
            skirting: (room.kind != Kind::Bathroom).then_some(skirting),
            wainscot,
        });
    }
    out
}

/// The furniture materials of a world.
fn mats(b: &mut Builder<'_>, rng: &mut Rng) -> props::Mats {
    let wood_bases: [Rgb; 5] =
        [[0.42, 0.26, 0.12], [0.55, 0.38, 0.2], [0.16, 0.08, 0.04], [0.3, 0.17, 0.08], [0.6, 0.5, 0.36]];
    let lacquer_bases: [Rgb; 6] = [
        [0.75, 0.75, 0.72],
        [0.75, 0.75, 0.72],
        [0.5, 0.5, 0.5],
        [0.06, 0.06, 0.065],
        [0.3, 0.36, 0.3],
        [0.05, 0.07, 0.13],
    ];
    let fabric_bases: [Rgb; 9] = [
        [0.2, 0.2, 0.21],
        [0.45, 0.38, 0.3],
        [0.04, 0.06, 0.13],
        [0.08, 0.15, 0.09],
        [0.5, 0.32, 0.05],
        [0.35, 0.1, 0.05],
        [0.6, 0.56, 0.48],
        [0.15, 0.07, 0.03],
        [0.15, 0.2, 0.26],
    ];
    let pick_set = |b: &mut Builder<'_>, rng: &mut Rng, bases: &[Rgb], n: usize, noise: f64| -> Vec<u16> {
        (0..n)
            .map(|_| {
                let base = bases[rng.below(bases.len())];
                let c = jitter(rng, base, 0.12);
                let salt = rng.next_u64();
                b.plain(c, noise, salt)
            })
            .collect()
    };
    let woods = pick_set(b, rng, &wood_bases, 3, 0.12);
    let lacquer = pick_set(b, rng, &lacquer_bases, 2, 0.03);
    let fabrics = pick_set(b, rng, &fabric_bases, 3, 0.15);
    let cushions = pick_set(b, rng, &fabric_bases, 3, 0.1);
    let bedding = pick_set(
        b,
        rng,
        &[[0.78, 0.78, 0.76], [0.7, 0.66, 0.58], [0.55, 0.56, 0.57], [0.45, 0.52, 0.6], [0.4, 0.48, 0.4]],
        3,
        0.06,
    );
    let books: Vec<u16> = (0..14)
        .map(|_| {
            let c = [rng.range(0.02, 0.6), rng.range(0.02, 0.5), rng.range(0.02, 0.45)];
            let salt = rng.next_u64();
            b.plain(c, 0.1, salt)
        })
        .collect();
    let pots = pick_set(b, rng, &[[0.4, 0.16, 0.07], [0.75, 0.75, 0.72], [0.3, 0.3, 0.3], [0.04, 0.04, 0.04]], 3, 0.08);
    let foliage: Vec<u16> = (0..3)
        .map(|_| {
            let c = jitter(rng, [0.05, 0.14, 0.03], 0.3);
            let salt = rng.next_u64();
            b.material(Material::Foliage { color: c, salt })
        })
        .collect();
    let rugs = pick_set(
        b,
        rng,
        &[
            [0.5, 0.45, 0.38],
            [0.2, 0.2, 0.22],
            [0.35, 0.1, 0.06],
            [0.1, 0.14, 0.25],
            [0.6, 0.58, 0.52],
            [0.3, 0.25, 0.15],
        ],
        4,
        0.25,
    );
    let curtains = pick_set(
        b,
        rng,
        &[[0.75, 0.73, 0.68], [0.6, 0.55, 0.45], [0.3, 0.3, 0.32], [0.2, 0.28, 0.35], [0.4, 0.35, 0.25]],
        2,
        0.1,
    );
    let art: Vec<u16> = (0..6)
        .map(|_| {
            let c = [rng.range(0.02, 0.75), rng.range(0.02, 0.65), rng.range(0.02, 0.6)];
            let salt = rng.next_u64();
            b.plain(c, 0.15, salt)
        })
        .collect();
    let photos: Vec<u32> = b.assets.photos_of(SurfaceClass::Photo).iter().map(|p| p.texture).collect();
    let frames =
        pick_set(b, rng, &[[0.03, 0.03, 0.03], [0.78, 0.78, 0.76], [0.3, 0.18, 0.08], [0.5, 0.36, 0.12]], 3, 0.05);
    let worktop_c = *rng.pick(&[[0.05, 0.05, 0.05], [0.7, 0.7, 0.68], [0.4, 0.26, 0.12], [0.35, 0.35, 0.34]]);
    let fronts_base = *rng.pick(&lacquer_bases);
    let fronts_c = jitter(rng, fronts_base, 0.05);
    let splash_base = *rng.pick(&[[0.75, 0.75, 0.73], [0.4, 0.45, 0.45], [0.12, 0.12, 0.12], [0.6, 0.55, 0.45]]);
    let splash_c = jitter(rng, splash_base, 0.05);
    props::Mats {
        woods,
        lacquer,
        fabrics,
        cushions,
        bedding,
        books,
        pots,
        foliage,
        rugs,
        curtains,
        art,
        frames,
        photos,
        metal: b.plain([0.3, 0.3, 0.32], 0.05, 21),
        steel: b.plain([0.55, 0.55, 0.57], 0.05, 22),
        black: b.plain([0.025, 0.025, 0.027], 0.05, 23),
        screen: b.plain([0.008, 0.01, 0.013], 0.1, 24),
        ceramic: b.plain([0.78, 0.78, 0.76], 0.02, 25),
        shade: b.plain(jitter(rng, [0.75, 0.68, 0.55], 0.1), 0.05, 26),
        diffuser: b.plain([0.92, 0.9, 0.85], 0.0, 27),
        worktop: b.plain(worktop_c, 0.1, 28),
        fronts: b.plain(fronts_c, 0.03, 29),
        splash: b.plain(splash_c, 0.05, 30),
        mirror: b.plain([0.42, 0.46, 0.5], 0.15, 32),
        radiator: b.plain([0.78, 0.78, 0.76], 0.02, 33),
        soil: b.plain([0.06, 0.04, 0.03], 0.2, 34),
        leather: b.plain([0.15, 0.07, 0.03], 0.1, 35),
    }
}
