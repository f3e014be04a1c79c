//! Nature worlds: parks, forest paths and gardens on uneven ground, walked through by a
//! hand-held camera.
//!
//! # Styles
//! Each seed draws one [`NatureStyle`] (weights [`NatureConfig::styles`]):
//! * **Park** — lawn on gently rolling ground; a gravel loop 2–3 m wide with one to three spurs
//!   1.6–2.4 m wide out to the woods; mature trees, one per 180–320 m² of lawn, a third of them
//!   with a group of one to four more; groups of bushes; benches every 25–45 m along the loop;
//!   in some parks lamp posts every 30 m (60 %), a pond 20–30 m across with stones on its bank
//!   (65 %, a fence along part of it in 40 % of those), a hedge along 20–45 m of the loop (45 %),
//!   flower beds (50 %); and [`NatureConfig::walkers`] people walking on the lawns.
//! * **Forest** — one trail across the forest (two in half of them) 1–1.6 m wide, partly under
//!   the forest floor where it crosses a slope; mature trees 4.5–6.5 m apart (240–490 a
//!   hectare); an understory of young trees (one per 70 m²) and bushes (one per 40 m²); ferns
//!   within 15 m of the trail; 20–60 rocks; 8–20 fallen logs and stumps.
//! * **Garden** — a garden 30–42 m wide and 32–55 m long on a terraced hillside, in a world 0.7
//!   times the size of the others: a gravel main path 1.4–1.8 m wide straight up the slope, with
//!   stone steps (15 cm risers) wherever the slope reaches 0.07, out through gaps in the
//!   boundary and 6 m on; gravel paths 1.2–1.6 m wide along the two flat terraces; per side a
//!   hedge 1.3–2 m high (60 %), a picket fence (25 %) or a low stone wall (15 %); a low wall
//!   along the top of the middle bank with its gap for the steps; flower beds beside the paths;
//!   clipped balls and cones along the main path (60 %), a pergola over a terrace path (50 %),
//!   vegetable beds (50 %); a shed, fruit trees, one to three ornamental spruces or birches,
//!   bushes along the boundary, benches; outside, a meadow with trees.
//!
//! Every world is ringed by a belt of dense woodland ([`NatureConfig::belt`] wide, crowns
//! reaching down to 2 m or lower, bushes beneath) so that no ray from the walkable area sees flat
//! ground run to the horizon: the skyline is the belt's crowns, with the sky above.
//!
//! # Plants (as generated)
//! * Broadleaf trees (oak, lime, beech, maple shapes): a trunk, a thinner upper trunk, two or
//!   three limbs forking into the crown, two to four bare branches under it, and a crown of a
//!   central clump with four to six more around it. In parks and gardens mature trees are
//!   8–20 m tall with trunk diameters 0.3–1 m, clear trunks 2.5–5 m and crowns 0.55–0.8 of their
//!   height wide; in forests 15–28 m, trunks 0.3–0.65 m, clear for half their height, crowns a
//!   third of their height wide. Garden fruit trees are 4–7 m.
//! * Spruces: 12–30 m in forests, 10–24 m in the belt, 6–16 m elsewhere; trunks 0.3–0.9 m;
//!   five to nine tiers of shrinking flattened clumps from 0.2–0.45 of the height in forests
//!   (with dead branches below) and from 0.02–0.3 elsewhere; base radius 0.12–0.23 of the height.
//! * Pines: 14–28 m, trunks 0.5–0.9 m, a grey-brown lower trunk and an orange upper one, a crown of four to six
//!   clumps in the top third, on orange branches.
//! * Birches: 8–18 m, white trunks 0.2–0.4 m thick with a dark foot, a narrow crown of two to
//!   five upright clumps in light green.
//! * Young trees 2–7 m, bushes 0.6–2.5 m (three to six clumps, one in eight flowering), ferns
//!   0.3–0.8 m, flower and vegetable clumps 0.2–0.4 m on beds.
//!
//! Species shares: parks 65 % broadleaf, 15 % spruce, 20 % birch; forests one of four mixes
//! (70 % spruce; 45 % broadleaf, 30 % spruce; 60 % pine; 80 % broadleaf, the rest split among
//! the others); the woodland belt 45 % broadleaf, 40 % spruce, 15 % birch. One park or forest in
//! six ([`NatureConfig::autumn`]) is autumnal: broadleaf crowns yellow to orange, lawns browner.
//!
//! Plants farther than 30 m from every walk are built with fewer clumps and no branches. With
//! [`Assets`] holding tree, bush or bench models, [`NatureConfig::model_share`] of those objects
//! are models (trees scaled to the drawn height), and grass, gravel, bark, stone and foliage
//! photos replace the procedural materials of lawns, paths, trunks, walls and hedges. Empty
//! assets give fully procedural worlds.
//!
//! # Walks
//! [`World::walks`] run along the middle of the laid paths, a point every 2 m on the ground.
//! Every object is tested as it is placed: anything reaching into 0.6–2.4 m above a walk's
//! ground ([`WALK_CLEARANCE`]'s 1.0–2.0 m band widened for a camera at 1.1–1.9 m that must see
//! nothing within 0.3 m, and for the ground between walk points) must keep [`WALK_CLEARANCE`]
//! plus 5 cm from the walk, and nothing standing on the ground may stand on a laid path. What
//! fails is not placed (so a hedge has its gap where a path crosses it); a last pass re-measures
//! every walk and removes any object still too near. [`path_clearance`] measures a walk.
//!
//! # Ground
//! One [`Terrain`] per world of two or three parts (Gaussian hills and hollows, undulations):
//! every part costs the tracer's march an evaluation per step. Its gradient bound is at most
//! 0.12 (park), 0.14 (forest) or 0.15 (garden), so every walk's slope stays under the 0.25 a
//! walk may have (walks are still split where a measured slope would not), and the march
//! takes few steps. The terrain carries one material (lawn, meadow or forest floor); paths are
//! slabs laid in segments that follow the ground, shorter where it is steeper, so one segment
//! stands at most 3 cm (gravel) or 4 cm (trails) above the next, or 15 cm on steps.
//!
//! # Cost
//! Rendering is slower than in towns (measured by `tests::profile`, CPU time of 512 × 128
//! cylinder frames with shadows and 8 occlusion rays on 2 cores: towns 26 frames/s, parks 7,
//! gardens 7, forests 5). Half of a nature frame is ambient occlusion, and most of that is the
//! terrain march of the occlusion rays (35–63 ms of a frame, `tests::profile_ao_without_terrain`);
//! the rest is open views whose rays cross many grid cells of tree crowns.

mod garden;
mod geom;
mod materials;
mod plants;
mod props;
mod styles;

use super::actor::Actor;
use super::assets::Assets;
use super::light::Lighting;
use super::material::{Material, Rgb};
use super::primitive::{Primitive, Shape};
use super::terrain::Terrain;
use super::trimesh::TriMesh;
use super::world::{Ground, WALK_CLEARANCE, WalkPath, World, WorldKind};
use crate::rng::Rng;
use geom::{Discs, Plan, Seg, SegmentIndex, y_range};
use glam::{DVec2, DVec3};
use materials::{Mats, Palette};
use std::sync::Arc;

/// Grid cell of nature worlds (m): trees stand 4–15 m apart and crowns are 2–8 m wide, so a
/// 2 m cell holds a handful of clumps while a ray across the 200 m area crosses about a
/// hundred cells.
pub const NATURE_CELL: f64 = 2.0;

/// Height band above a path's ground (m) kept clear while placing: [`WALK_CLEARANCE`]'s band
/// 1.0–2.0 m widened by 0.4 m, for a camera at 1.1–1.9 m that must see nothing within 0.3 m,
/// and for the ground between path points.
const BAND: (f64, f64) = (0.6, 2.4);
/// Extra margin over [`WALK_CLEARANCE`] while placing (m), so rounding never decides.
const MARGIN: f64 = 0.05;
/// Plants farther than this from every walk (m) get fewer parts: at 512 columns a pixel there
/// spans 0.37 m, so a crown of two clumps looks like one of six, at a third of the tracing
/// cost; up to a third of a forest's rays go that far.
const LOD_DISTANCE: f64 = 30.0;
/// Spacing of walk points (m).
const WALK_STEP: f64 = 2.0;
/// Steepest slope a walk may have (rise over run): [`World::walks`]'s contract.
const MAX_WALK_SLOPE: f64 = 0.25;
/// Shortest walk kept (m): a few seconds of video at walking pace.
const MIN_WALK: f64 = 12.0;

/// The kinds of nature world.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NatureStyle {
    /// Lawns, trees, a gravel loop, benches, a pond.
    Park,
    /// Dense trees, undergrowth and a winding earth trail.
    Forest,
    /// Hedges, flower beds, steps and a shed on a terraced slope.
    Garden,
}

impl NatureStyle {
    /// Every style, in [`NatureConfig::styles`] order.
    pub const ALL: [NatureStyle; 3] = [NatureStyle::Park, NatureStyle::Forest, NatureStyle::Garden];
}

/// Parameters of nature worlds (lengths in metres). `Default` gives worlds about 200 m
/// across, a third of each style.
#[derive(Debug, Clone, PartialEq)]
pub struct NatureConfig {
    /// Relative weights of park, forest and garden.
    pub styles: [f64; 3],
    /// Range of the side of the square world, belt included.
    pub size: (f64, f64),
    /// Width of the woodland belt along the world's edge.
    pub belt: f64,
    /// Multiplies the number of trees (1 = the densities of the module docs).
    pub tree_density: f64,
    /// People walking on park lawns.
    pub walkers: usize,
    /// Share of trees, bushes and benches that are 3D models when the assets have some.
    pub model_share: f64,
    /// Chance of an autumn palette.
    pub autumn: f64,
}

impl Default for NatureConfig {
    fn default() -> Self {
        Self {
            styles: [1.0, 1.0, 1.0],
            size: (170.0, 220.0),
            belt: 20.0,
            tree_density: 1.0,
            walkers: 4,
            model_share: 0.35,
            autumn: 0.17,
        }
    }
}

/// The style `generate(cfg, seed, _)` builds.
pub fn style_of(cfg: &NatureConfig, seed: u64) -> NatureStyle {
    let mut rng = Rng::derive(seed, 0);
    let total: f64 = cfg.styles.iter().map(|w| w.max(0.0)).sum();
    if total <= 0.0 {
        return NatureStyle::Park;
    }
    let mut u = rng.range(0.0, total);
    for (style, w) in NatureStyle::ALL.into_iter().zip(cfg.styles) {
        u -= w.max(0.0);
        if u < 0.0 {
            return style;
        }
    }
    NatureStyle::Garden
}

/// Generates the nature world for `seed`: a [`World`] of kind [`WorldKind::Nature`] on
/// [`Ground::Terrain`] with at least one walk, dressed with `assets` where they fit.
pub fn generate(cfg: &NatureConfig, seed: u64, assets: &Assets) -> World {
    styles::build(cfg, seed, assets, style_of(cfg, seed))
}

/// Least horizontal distance (m) from the walk `path` to the plan of any static primitive
/// that reaches into the band 1.0–2.0 m above the path's ground: yawed boxes as rectangles,
/// cylinders as circles, ellipsoids as the circle of their larger horizontal semi-axis, meshes
/// as their bounds. A segment's band spans the bands at its two ends. ∞ when nothing reaches
/// the band.
pub fn path_clearance(world: &World, path: &WalkPath) -> f64 {
    let mut index = SegmentIndex::new(8.0);
    index.push_polyline(path, 0.0);
    clearance(&world.statics, &index, (1.0, 2.0)).0
}

/// Least distance from the segments of `index` to the primitives reaching into `band`, and
/// the objects nearer than [`WALK_CLEARANCE`] + [`MARGIN`].
fn clearance(statics: &[Primitive], index: &SegmentIndex, band: (f64, f64)) -> (f64, Vec<u32>) {
    // Nearby segments first (exact below REACH), everything else only if nothing was near.
    const REACH: f64 = 6.0;
    let mut best = f64::INFINITY;
    let mut near = Vec::new();
    let mut nearby = Vec::new();
    for p in statics {
        let plan = Plan::of(&p.shape);
        let (lo, hi) = plan.bounds();
        nearby.clear();
        index.near(lo, hi, REACH, |s| nearby.push(*s));
        let d = distance(p, &plan, &nearby, band);
        if d < WALK_CLEARANCE + MARGIN {
            near.push(p.object);
        }
        best = best.min(d);
    }
    if best >= REACH {
        best = statics.iter().map(|p| distance(p, &Plan::of(&p.shape), index.segments(), band)).fold(best, f64::min);
    }
    near.sort_unstable();
    near.dedup();
    (best, near)
}

/// Least distance from the primitive's plan to the segments its `Y` range meets in `band`.
fn distance(p: &Primitive, plan: &Plan, segs: &[Seg], band: (f64, f64)) -> f64 {
    let (top, bottom) = y_range(&p.shape);
    segs.iter()
        .filter(|s| s.band_overlaps(top, bottom, band.0, band.1))
        .map(|s| plan.distance_to_segment(s.a, s.b))
        .fold(f64::INFINITY, f64::min)
}

/// Generation state.
struct Builder<'a> {
    cfg: &'a NatureConfig,
    assets: &'a Assets,
    style: NatureStyle,
    seed: u64,
    rng: Rng,
    terrain: Terrain,
    palette: Palette,
    mats: Mats,
    statics: Vec<Primitive>,
    movers: Vec<Actor>,
    materials: Vec<Material>,
    meshes: Vec<Arc<TriMesh>>,
    next_object: u32,
    walks: Vec<WalkPath>,
    /// Walk segments (half width 0) and laid path segments (with their half widths).
    walk_index: SegmentIndex,
    path_index: SegmentIndex,
    discs: Discs,
    /// Build plants with fewer parts (set for those farther than [`LOD_DISTANCE`] from walks).
    simple: bool,
    /// `[x_min, z_min, x_max, z_max]` of the world.
    extent: [f64; 4],
    /// The walkable area inside the belt.
    inner: [f64; 4],
}

impl<'a> Builder<'a> {
    fn new(cfg: &'a NatureConfig, assets: &'a Assets, style: NatureStyle, seed: u64, side: f64) -> Self {
        let mut rng = Rng::derive(seed, 1);
        let autumn = style != NatureStyle::Garden && rng.chance(cfg.autumn);
        let palette = Palette::random(&mut rng, style, autumn);
        let belt = cfg.belt.clamp(5.0, side * 0.3);
        let mut b = Self {
            cfg,
            assets,
            style,
            seed,
            rng: Rng::derive(seed, 2),
            terrain: Terrain::new(DVec2::ZERO, Vec::new(), Vec::new(), 0),
            palette,
            mats: Mats::default(),
            statics: Vec::new(),
            movers: Vec::new(),
            materials: Vec::new(),
            meshes: Vec::new(),
            next_object: 0,
            walks: Vec::new(),
            walk_index: SegmentIndex::new(8.0),
            path_index: SegmentIndex::new(8.0),
            discs: Discs::new(4.0),
            simple: false,
            extent: [0.0, 0.0, side, side],
            inner: [belt, belt, side - belt, side - belt],
        };
        b.make_materials();
        b
    }

    fn material(&mut self, m: Material) -> u16 {
        self.materials.push(m);
        (self.materials.len() - 1) as u16
    }

    /// Ground height at `(x, z)`.
    fn h(&self, x: f64, z: f64) -> f64 {
        self.terrain.height(x, z)
    }

    /// Lowest and highest ground over a disc of radius `r` about `c` (centre and 8 rim points).
    fn h_range(&self, c: DVec2, r: f64) -> (f64, f64) {
        let mut lo = self.h(c.x, c.y);
        let mut hi = lo;
        for k in 0..8 {
            let a = f64::from(k) * std::f64::consts::FRAC_PI_4;
            let h = self.h(c.x + r * a.cos(), c.y + r * a.sin());
            lo = lo.min(h);
            hi = hi.max(h);
        }
        (lo, hi)
    }

    /// Lowest and highest ground over a yawed rectangle (corners, edge middles and centre).
    fn h_range_rect(&self, c: DVec2, half: DVec2, yaw: f64) -> (f64, f64) {
        let (s, co) = yaw.sin_cos();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for i in -1..=1 {
            for j in -1..=1 {
                let (lx, lz) = (f64::from(i) * half.x, f64::from(j) * half.y);
                // Box frame → world, as YawBox::to_world.
                let p = c + DVec2::new(co * lx + s * lz, -s * lx + co * lz);
                let h = self.h(p.x, p.y);
                lo = lo.min(h);
                hi = hi.max(h);
            }
        }
        (lo, hi)
    }

    /// True when `p` is in the walkable area, `margin` inside its edge.
    fn inside(&self, p: DVec2, margin: f64) -> bool {
        within(self.inner, p, margin)
    }

    fn in_world(&self, p: DVec2, margin: f64) -> bool {
        within(self.extent, p, margin)
    }

    /// Distance from `p` to the nearest laid path's edge (negative on it), up to `reach`.
    fn path_gap(&self, p: DVec2, reach: f64) -> f64 {
        let mut d = reach;
        self.path_index.near(p, p, reach, |s| d = d.min(geom::point_segment(p, s.a, s.b) - s.half_width));
        d
    }

    /// Distance from `p` to the nearest walk, up to `reach`.
    fn walk_gap(&self, p: DVec2, reach: f64) -> f64 {
        let mut d = reach;
        self.walk_index.near(p, p, reach, |s| d = d.min(geom::point_segment(p, s.a, s.b)));
        d
    }

    /// Adds the parts as one object when they keep clear of the walks and (for parts standing
    /// on the ground) off the laid paths; returns whether they were added.
    fn commit(&mut self, parts: &[(Shape, u16)]) -> bool {
        if !parts.iter().all(|(s, _)| self.clear_of_paths(s)) {
            return false;
        }
        self.next_object += 1;
        for &(shape, material) in parts {
            self.statics.push(Primitive { shape, material, object: self.next_object });
        }
        true
    }

    /// Adds parts without the path test (the path slabs themselves).
    fn commit_unchecked(&mut self, parts: &[(Shape, u16)]) {
        self.next_object += 1;
        for &(shape, material) in parts {
            self.statics.push(Primitive { shape, material, object: self.next_object });
        }
    }

    fn clear_of_paths(&self, shape: &Shape) -> bool {
        let plan = Plan::of(shape);
        let (top, bottom) = y_range(shape);
        let (lo, hi) = plan.bounds();
        let mut ok = true;
        self.walk_index.near(lo, hi, WALK_CLEARANCE + MARGIN, |s| {
            if ok
                && s.band_overlaps(top, bottom, BAND.0, BAND.1)
                && plan.distance_to_segment(s.a, s.b) < WALK_CLEARANCE + MARGIN
            {
                ok = false;
            }
        });
        if !ok {
            return false;
        }
        // Standing on the ground: its bottom within 0.3 m of the ground under its middle.
        let c = (lo + hi) * 0.5;
        if bottom > -self.h(c.x, c.y) - 0.3 {
            self.path_index.near(lo, hi, 4.0, |s| {
                if ok && plan.distance_to_segment(s.a, s.b) < s.half_width + 0.1 {
                    ok = false;
                }
            });
        }
        ok
    }

    /// Index of `mesh` in the world's mesh table (added once).
    fn mesh_index(&mut self, mesh: &Arc<TriMesh>) -> u32 {
        if let Some(i) = self.meshes.iter().position(|m| Arc::ptr_eq(m, mesh)) {
            return i as u32;
        }
        self.meshes.push(mesh.clone());
        (self.meshes.len() - 1) as u32
    }

    /// Registers a laid path (for keeping objects off it) along the dense polyline `line`.
    fn register_path(&mut self, line: &[DVec2], half_width: f64) {
        for w in line.windows(2) {
            self.path_index.push(Seg { a: w[0], b: w[1], y_min: 0.0, y_max: 0.0, half_width });
        }
    }

    /// Adds walks along the polyline `line`: points every [`WALK_STEP`] on the ground, split
    /// where the slope would exceed [`MAX_WALK_SLOPE`]; pieces under [`MIN_WALK`] are dropped.
    fn add_walk(&mut self, line: &[DVec2]) {
        let pts = resample(line, WALK_STEP);
        let mut piece: Vec<DVec3> = Vec::new();
        let mut pieces = Vec::new();
        for &p in &pts {
            let q = DVec3::new(p.x, -self.h(p.x, p.y), p.y);
            if let Some(&last) = piece.last()
                && !self.walkable(last, q)
            {
                pieces.push(std::mem::take(&mut piece));
            }
            piece.push(q);
        }
        pieces.push(piece);
        for piece in pieces {
            let len: f64 = piece.windows(2).map(|w| (w[1] - w[0]).length()).sum();
            if piece.len() >= 2 && len >= MIN_WALK {
                self.walk_index.push_polyline(&piece, 0.0);
                self.walks.push(piece);
            }
        }
    }

    /// Slope between two walk points, and the terrain's along the way, under the limit.
    fn walkable(&self, a: DVec3, b: DVec3) -> bool {
        let run = DVec2::new(b.x - a.x, b.z - a.z);
        let len = run.length();
        if len <= 0.0 {
            return true;
        }
        let dir = run / len;
        (0..=4).all(|k| {
            let p = DVec2::new(a.x, a.z) + run * (f64::from(k) / 4.0);
            self.terrain.gradient(p.x, p.y).dot(dir).abs() < MAX_WALK_SLOPE
        }) && (b.y - a.y).abs() / len < MAX_WALK_SLOPE
    }

    /// Removes every object still too near a walk (none, unless a check above missed one).
    fn enforce_clearance(&mut self) {
        let (_, near) = clearance(&self.statics, &self.walk_index, BAND);
        if !near.is_empty() {
            self.statics.retain(|p| near.binary_search(&p.object).is_err());
        }
    }

    fn finish(mut self, light: Lighting) -> World {
        self.enforce_clearance();
        let mut max_height = self.statics.iter().map(|p| -p.shape.top_y()).fold(0.0, f64::max);
        // Terrain peaks over the world and a margin around it (the belt hides what is beyond).
        let e = self.extent;
        let mut x = e[0] - 40.0;
        while x <= e[2] + 40.0 {
            let mut z = e[1] - 40.0;
            while z <= e[3] + 40.0 {
                max_height = max_height.max(self.h(x, z));
                z += 4.0;
            }
            x += 4.0;
        }
        for hill in &self.terrain.hills {
            max_height = max_height.max(self.h(hill.centre.x, hill.centre.y));
        }
        for a in &self.movers {
            let mut parts = Vec::new();
            a.place(0.0, &mut parts);
            for p in parts {
                max_height = max_height.max(-p.shape.top_y());
            }
        }
        World {
            kind: WorldKind::Nature,
            extent: self.extent,
            statics: self.statics,
            movers: self.movers,
            materials: self.materials,
            meshes: self.meshes,
            textures: self.assets.textures.clone(),
            ground: Ground::Terrain(self.terrain),
            light,
            walks: self.walks,
            max_height: max_height + 0.2,
            cell: NATURE_CELL,
            seed: self.seed,
        }
    }
}

/// True when `p` lies in the rectangle `r`, `margin` inside its edge.
fn within(r: [f64; 4], p: DVec2, margin: f64) -> bool {
    p.x >= r[0] + margin && p.x <= r[2] - margin && p.y >= r[1] + margin && p.y <= r[3] - margin
}

fn scale3(c: Rgb, s: f64) -> Rgb {
    [c[0] * s, c[1] * s, c[2] * s]
}

/// Points along the polyline every `step` (m) of arc length, with its last point.
fn resample(line: &[DVec2], step: f64) -> Vec<DVec2> {
    let mut out = Vec::new();
    let Some(&first) = line.first() else { return out };
    out.push(first);
    let mut carry = 0.0;
    for w in line.windows(2) {
        let len = w[0].distance(w[1]);
        let mut s = step - carry;
        while s <= len {
            out.push(w[0].lerp(w[1], s / len));
            s += step;
        }
        carry = len - (s - step);
    }
    let last = *line.last().expect("non-empty");
    if out.last().is_none_or(|p| p.distance(last) > 0.25 * step) {
        out.push(last);
    }
    out
}

#[cfg(test)]
mod tests;
