//! Procedural furniture from boxes, vertical cylinders and ellipsoids, with real proportions.
//!
//! Every piece is built in its own frame: origin on the floor at the middle of its back, +Z
//! forward (away from the wall it stands against), +X to its right when seen from the front
//! — the frame Sweet Home 3D models use, so a model can stand in for any piece. Heights are
//! metres above the floor.

use super::{FLOOR, y};
use crate::rng::Rng;
use crate::synth::light::Lamp;
use crate::synth::primitive::{Ellipsoid, Shape, VCylinder, YawBox};
use glam::{DVec2, DVec3};

/// A piece's frame in the world: origin (x, z) and yaw (as [`YawBox`]: local +Z turns
/// towards +X).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Frame {
    pub o: DVec2,
    pub yaw: f64,
    cos: f64,
    sin: f64,
}

impl Frame {
    pub fn new(o: DVec2, yaw: f64) -> Self {
        let (sin, cos) = yaw.sin_cos();
        Self { o, yaw, cos, sin }
    }

    /// World point of local `(x, z)`.
    pub fn at(&self, x: f64, z: f64) -> DVec2 {
        self.o + DVec2::new(self.cos * x + self.sin * z, -self.sin * x + self.cos * z)
    }

    /// World direction of local `(x, z)`.
    pub fn dir(&self, x: f64, z: f64) -> DVec2 {
        DVec2::new(self.cos * x + self.sin * z, -self.sin * x + self.cos * z)
    }

    /// A frame at local `(x, z)` turned by `yaw` more.
    pub fn child(&self, x: f64, z: f64, yaw: f64) -> Self {
        Self::new(self.at(x, z), self.yaw + yaw)
    }

    /// True when the frame is turned a quarter (local X along world Z).
    fn quarter(&self) -> bool {
        self.sin.abs() > std::f64::consts::FRAC_1_SQRT_2
    }
}

/// What a piece is (for the furnishing report and the tests).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum PieceKind {
    /// Dining and kitchen tables.
    Table,
    /// Dining and desk chairs.
    Chair,
    /// Sofas.
    Sofa,
    /// Armchairs.
    Armchair,
    /// Coffee and side tables.
    CoffeeTable,
    /// Beds.
    Bed,
    /// Nightstands.
    Nightstand,
    /// Wardrobes.
    Wardrobe,
    /// Chests of drawers, sideboards, shoe cabinets.
    Sideboard,
    /// Bookshelves.
    Shelf,
    /// Kitchen counter runs (with their wall cabinets).
    Kitchen,
    /// Desks.
    Desk,
    /// TVs with their stands.
    Tv,
    /// Floor lamps.
    FloorLamp,
    /// Potted plants.
    Plant,
    /// Rugs.
    Rug,
    /// Pictures and mirrors on walls.
    Picture,
    /// Radiators.
    Radiator,
    /// Ceiling lights.
    CeilingLight,
    /// Baths, showers, toilets, basins.
    Sanitary,
    /// Curtains.
    Curtain,
    /// Coat racks, consoles and other small pieces.
    Misc,
    /// Staircases.
    Stair,
}

/// Parts and lights of one piece, in the world.
#[derive(Debug, Clone, Default)]
pub(super) struct Kit {
    pub parts: Vec<(Shape, u16)>,
    pub lamps: Vec<Lamp>,
    /// How many of the first parts make up the piece proper (what the report measures; 0:
    /// all), before additions such as chairs or a monitor.
    pub main: usize,
}

impl Kit {
    /// A box centred at local `(x, z)`, `w` wide (local X), `d` deep (local Z), from height
    /// `h0` to `h1`.
    #[allow(clippy::too_many_arguments)]
    pub fn bx(&mut self, f: &Frame, x: f64, z: f64, w: f64, d: f64, h0: f64, h1: f64, m: u16) {
        if w <= 0.0 || d <= 0.0 || h1 <= h0 {
            return;
        }
        let c = f.at(x, z);
        let shape =
            YawBox::new(DVec3::new(c.x, y(0.5 * (h0 + h1)), c.y), DVec3::new(0.5 * w, 0.5 * (h1 - h0), 0.5 * d), f.yaw);
        self.parts.push((Shape::Box(shape), m));
    }

    /// A vertical cylinder at local `(x, z)`.
    #[allow(clippy::too_many_arguments)]
    pub fn cyl(&mut self, f: &Frame, x: f64, z: f64, r: f64, h0: f64, h1: f64, m: u16) {
        let c = f.at(x, z);
        self.parts.push((Shape::Cylinder(VCylinder { x: c.x, z: c.y, radius: r, y0: y(h1), y1: y(h0) }), m));
    }

    /// An ellipsoid centred at local `(x, z)` and height `h`, semi-axes `(rx, ry, rz)` in the
    /// local frame (ellipsoids stay axis-aligned: a quarter-turned frame swaps X and Z, other
    /// turns round them to the larger).
    #[allow(clippy::too_many_arguments)]
    pub fn ell(&mut self, f: &Frame, x: f64, z: f64, h: f64, rx: f64, ry: f64, rz: f64, m: u16) {
        let c = f.at(x, z);
        let diagonal = (f.sin.abs() - f.cos.abs()).abs() < 0.5;
        let (wx, wz) = if diagonal {
            (rx.max(rz), rx.max(rz))
        } else if f.quarter() {
            (rz, rx)
        } else {
            (rx, rz)
        };
        self.parts.push((
            Shape::Ellipsoid(Ellipsoid { centre: DVec3::new(c.x, y(h), c.y), radii: DVec3::new(wx, ry, wz) }),
            m,
        ));
    }

    /// A point light at local `(x, z)`, height `h`.
    pub fn lamp(&mut self, f: &Frame, x: f64, z: f64, h: f64, power: [f64; 3], radius: f64) {
        let c = f.at(x, z);
        self.lamps.push(Lamp { pos: DVec3::new(c.x, -(FLOOR + h), c.y), power, radius });
    }
}

/// Materials furniture is made of (indices into the world's table), drawn per world.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Mats {
    pub woods: Vec<u16>,
    pub lacquer: Vec<u16>,
    pub fabrics: Vec<u16>,
    pub cushions: Vec<u16>,
    pub bedding: Vec<u16>,
    pub books: Vec<u16>,
    pub pots: Vec<u16>,
    pub foliage: Vec<u16>,
    pub rugs: Vec<u16>,
    pub curtains: Vec<u16>,
    pub art: Vec<u16>,
    pub frames: Vec<u16>,
    /// Photo textures for pictures (texture indices).
    pub photos: Vec<u32>,
    pub metal: u16,
    pub steel: u16,
    pub black: u16,
    pub screen: u16,
    pub ceramic: u16,
    pub shade: u16,
    pub diffuser: u16,
    pub worktop: u16,
    pub fronts: u16,
    pub splash: u16,
    pub mirror: u16,
    pub radiator: u16,
    pub soil: u16,
    pub leather: u16,
}

fn pick(rng: &mut Rng, v: &[u16]) -> u16 {
    *rng.pick(v)
}

/// A dining or kitchen table `w × d`, `h` high (top 3–4 cm thick, legs inset 6 cm); round if
/// `round` (diameter `w`, one pedestal). Local origin at the middle of one long side.
#[allow(clippy::too_many_arguments)]
pub(super) fn table(k: &mut Kit, f: &Frame, w: f64, d: f64, h: f64, round: bool, top: u16, legs: u16) {
    let t = 0.035;
    if round {
        k.cyl(f, 0.0, 0.5 * d, 0.5 * w, h - t, h, top);
        k.cyl(f, 0.0, 0.5 * d, 0.05, 0.03, h - t, legs);
        k.cyl(f, 0.0, 0.5 * d, 0.25, 0.0, 0.03, legs);
        return;
    }
    k.bx(f, 0.0, 0.5 * d, w, d, h - t, h, top);
    let (lx, lz) = (0.5 * w - 0.06, 0.5 * d - 0.06);
    for (sx, sz) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
        k.bx(f, sx * lx, 0.5 * d + sz * lz, 0.055, 0.055, 0.0, h - t, legs);
    }
    // Apron under the top.
    k.bx(f, 0.0, 0.5 * d, w - 0.16, d - 0.16, h - t - 0.08, h - t, legs);
}

/// A dining chair facing local +Z: seat 0.45 m high, 0.44 m square, back to 0.9 m.
pub(super) fn chair(k: &mut Kit, f: &Frame, wood: u16, seat: u16, back_h: f64) {
    let (w, d, sh) = (0.44, 0.44, 0.45);
    for (sx, sz) in [(-1.0, 0.0), (1.0, 0.0), (1.0, 1.0), (-1.0, 1.0)] {
        k.bx(f, sx * (0.5 * w - 0.03), 0.03 + sz * (d - 0.06), 0.035, 0.035, 0.0, sh - 0.04, wood);
    }
    k.bx(f, 0.0, 0.5 * d, w, d, sh - 0.04, sh, seat);
    k.bx(f, 0.0, 0.02, w, 0.03, sh, back_h, wood);
}

/// An office chair: a five-star base (a disc), gas column, seat at 0.47 m, back to 0.95 m.
pub(super) fn office_chair(k: &mut Kit, f: &Frame, fabric: u16, metal: u16) {
    k.cyl(f, 0.0, 0.3, 0.3, 0.0, 0.06, metal);
    k.cyl(f, 0.0, 0.3, 0.03, 0.06, 0.4, metal);
    k.bx(f, 0.0, 0.3, 0.5, 0.48, 0.4, 0.48, fabric);
    k.bx(f, 0.0, 0.05, 0.46, 0.06, 0.55, 0.95, fabric);
}

/// A sofa `w` wide (1.8–2.4 m), `d` deep (0.9 m), back `h` high (0.85 m), seat at 0.45 m,
/// arms at 0.62 m, with loose cushions.
#[allow(clippy::too_many_arguments)]
pub(super) fn sofa(
    k: &mut Kit,
    f: &Frame,
    w: f64,
    d: f64,
    h: f64,
    fabric: u16,
    cushion: u16,
    feet: u16,
    rng: &mut Rng,
) {
    let arm = rng.range(0.14, 0.24);
    for (sx, sz) in [(-1.0, 0.05), (1.0, 0.05), (1.0, d - 0.05), (-1.0, d - 0.05)] {
        k.bx(f, sx * (0.5 * w - 0.06), sz, 0.05, 0.05, 0.0, 0.1, feet);
    }
    k.bx(f, 0.0, 0.5 * d, w, d, 0.1, 0.38, fabric);
    k.bx(f, 0.0, 0.12, w - 2.0 * arm, 0.24, 0.38, h, fabric);
    for s in [-1.0, 1.0] {
        k.bx(f, s * (0.5 * w - 0.5 * arm), 0.5 * d, arm, d, 0.38, 0.62, fabric);
    }
    let seats = if w > 2.0 {
        3
    } else if w > 1.2 {
        2
    } else {
        1
    };
    let inner = w - 2.0 * arm;
    let cw = inner / f64::from(seats);
    for i in 0..seats {
        let x = -0.5 * inner + cw * (f64::from(i) + 0.5);
        k.bx(f, x, 0.24 + 0.5 * (d - 0.26), cw - 0.01, d - 0.26, 0.38, 0.46, fabric);
        k.bx(f, x, 0.3, cw - 0.02, 0.14, 0.46, h - 0.02, fabric);
    }
    if seats > 1 {
        for s in [-1.0, 1.0] {
            k.ell(f, s * (0.5 * inner - 0.22), 0.42, 0.62, 0.2, 0.18, 0.07, cushion);
        }
    }
}

/// An armchair (a one-seat sofa, 0.8–0.9 m wide and deep).
pub(super) fn armchair(k: &mut Kit, f: &Frame, fabric: u16, cushion: u16, feet: u16, rng: &mut Rng) {
    let w = rng.range(0.8, 0.92);
    sofa(k, f, w, rng.range(0.8, 0.9), rng.range(0.78, 0.95), fabric, cushion, feet, rng);
}

/// A coffee table `w × d`, 0.4–0.45 m high, with a lower shelf.
#[allow(clippy::too_many_arguments)]
pub(super) fn coffee_table(
    k: &mut Kit,
    f: &Frame,
    w: f64,
    d: f64,
    h: f64,
    top: u16,
    legs: u16,
    deco: &[u16],
    rng: &mut Rng,
) {
    table(k, f, w, d, h, false, top, legs);
    k.bx(f, 0.0, 0.5 * d, w - 0.1, d - 0.1, 0.1, 0.12, top);
    if rng.chance(0.7) {
        // A stack of magazines or a bowl.
        let (x, z) = (rng.range(-0.25, 0.25) * w, 0.5 * d + rng.range(-0.2, 0.2) * d);
        if rng.chance(0.5) {
            k.bx(f, x, z, 0.3, 0.22, h, h + 0.03, pick(rng, deco));
        } else {
            k.ell(f, x, z, h + 0.05, 0.14, 0.05, 0.14, pick(rng, deco));
        }
    }
}

/// A bed `w` wide (0.9 single, 1.4–1.8 double) and 2.0 m long, mattress top at `top`
/// (0.5–0.6 m), headboard `head` high at the back, duvet and pillows.
#[allow(clippy::too_many_arguments)]
pub(super) fn bed(
    k: &mut Kit,
    f: &Frame,
    w: f64,
    top: f64,
    head: f64,
    frame: u16,
    bedding: u16,
    pillow: u16,
    throw: u16,
) {
    let l = 2.0;
    k.bx(f, 0.0, 0.03, w + 0.06, 0.06, 0.0, head, frame);
    k.bx(f, 0.0, 0.06 + 0.5 * l, w + 0.04, l, 0.05, top - 0.2, frame);
    k.bx(f, 0.0, 0.06 + 0.5 * l, w, l - 0.02, top - 0.2, top, bedding);
    // The duvet hangs 0.2 m over the sides and the foot and covers three quarters.
    let (d0, d1) = (0.5, l + 0.08);
    k.bx(f, 0.0, 0.06 + 0.5 * (d0 + d1), w + 0.04, d1 - d0, top - 0.22, top + 0.05, bedding);
    k.bx(f, 0.0, 0.06 + l - 0.3, w + 0.06, 0.45, top + 0.05, top + 0.06, throw);
    let n = if w > 1.2 { 2 } else { 1 };
    for i in 0..n {
        let x = if n == 1 { 0.0 } else { (f64::from(i) - 0.5) * 0.5 * w };
        k.ell(f, x, 0.28, top + 0.07, (0.5 * w / f64::from(n)).min(0.36) - 0.04, 0.07, 0.17, pillow);
    }
}

/// A nightstand (0.45 × 0.4 m, 0.5–0.6 m high) with a drawer; returns its top height.
pub(super) fn nightstand(k: &mut Kit, f: &Frame, h: f64, body: u16, handle: u16) -> f64 {
    k.bx(f, 0.0, 0.2, 0.45, 0.38, 0.05, h, body);
    for s in [-1.0, 1.0] {
        k.bx(f, s * 0.2, 0.2, 0.03, 0.36, 0.0, 0.05, body);
    }
    k.bx(f, 0.0, 0.39, 0.41, 0.02, h - 0.17, h - 0.03, body);
    k.bx(f, 0.0, 0.405, 0.1, 0.015, h - 0.11, h - 0.09, handle);
    h
}

/// A table lamp standing at height `base` (a 20 cm foot, a shade 14–18 cm in radius) with a
/// 25–40 W-like light just under the shade.
#[allow(clippy::too_many_arguments)]
pub(super) fn table_lamp(
    k: &mut Kit,
    f: &Frame,
    x: f64,
    z: f64,
    base: f64,
    foot: u16,
    shade: u16,
    diffuser: u16,
    power: f64,
) {
    let r = 0.15;
    k.cyl(f, x, z, 0.06, base, base + 0.22, foot);
    k.cyl(f, x, z, r, base + 0.24, base + 0.44, shade);
    k.ell(f, x, z, base + 0.245, r * 0.9, 0.004, r * 0.9, diffuser);
    k.lamp(f, x, z, base + 0.2, [power, power * 0.86, power * 0.66], 0.03);
}

/// A floor lamp `h` high (1.5–1.7 m): disc foot, pole, shade with the light under it.
pub(super) fn floor_lamp(k: &mut Kit, f: &Frame, h: f64, metal: u16, shade: u16, diffuser: u16, power: f64) {
    let r = 0.2;
    k.cyl(f, 0.0, 0.2, 0.15, 0.0, 0.03, metal);
    k.cyl(f, 0.0, 0.2, 0.013, 0.03, h - 0.3, metal);
    k.cyl(f, 0.0, 0.2, r, h - 0.32, h, shade);
    k.ell(f, 0.0, 0.2, h - 0.315, r * 0.92, 0.005, r * 0.92, diffuser);
    k.lamp(f, 0.0, 0.2, h - 0.36, [power, power * 0.86, power * 0.66], 0.04);
}

/// A wardrobe `w` wide, 0.6 m deep, `h` high (2.0–2.2 m): carcass, doors 2 cm proud with
/// 5 mm gaps, bar handles at 1.0 m.
#[allow(clippy::too_many_arguments)]
pub(super) fn wardrobe(k: &mut Kit, f: &Frame, w: f64, h: f64, body: u16, doors: u16, handle: u16) {
    let d = 0.6;
    k.bx(f, 0.0, 0.5 * (d - 0.02), w, d - 0.02, 0.08, h, body);
    k.bx(f, 0.0, 0.5 * (d - 0.06), w - 0.04, d - 0.06, 0.0, 0.08, body);
    let n = ((w / 0.5).round() as usize).max(1);
    let dw = w / n as f64;
    for i in 0..n {
        let x = -0.5 * w + dw * (i as f64 + 0.5);
        k.bx(f, x, d - 0.01, dw - 0.005, 0.02, 0.085, h - 0.005, doors);
        let hx = if i % 2 == 0 { x + 0.5 * dw - 0.06 } else { x - 0.5 * dw + 0.06 };
        k.bx(f, hx, d + 0.01, 0.015, 0.02, 0.9, 1.2, handle);
    }
}

/// A chest of drawers or sideboard `w × d`, `h` high, with fronts and a top.
#[allow(clippy::too_many_arguments)]
pub(super) fn sideboard(
    k: &mut Kit,
    f: &Frame,
    w: f64,
    d: f64,
    h: f64,
    body: u16,
    fronts: u16,
    handle: u16,
    drawers: bool,
) {
    k.bx(f, 0.0, 0.5 * d, w, d - 0.02, 0.1, h - 0.02, body);
    for s in [-1.0, 1.0] {
        k.bx(f, s * (0.5 * w - 0.04), 0.5 * d, 0.04, d - 0.06, 0.0, 0.1, body);
    }
    k.bx(f, 0.0, 0.5 * d, w + 0.02, d, h - 0.02, h, body);
    let (rows, cols) = if drawers {
        (((h - 0.15) / 0.2).floor().max(2.0) as usize, 1)
    } else {
        (1, ((w / 0.5).round() as usize).max(1))
    };
    let (fw, fh) = (w / cols as f64, (h - 0.14) / rows as f64);
    for r in 0..rows {
        for c in 0..cols {
            let x = -0.5 * w + fw * (c as f64 + 0.5);
            let h0 = 0.11 + fh * r as f64;
            k.bx(f, x, d - 0.005, fw - 0.006, 0.012, h0 + 0.003, h0 + fh - 0.003, fronts);
            k.bx(f, x, d + 0.008, 0.12, 0.012, h0 + fh - 0.06, h0 + fh - 0.045, handle);
        }
    }
}

/// A bookcase of `bays` bays (each 0.8 m), 0.3 m deep, `h` high, shelves every 0.3–0.38 m,
/// filled with books 2–6 cm thick and 16–30 cm tall, a few stacks and ornaments.
#[allow(clippy::too_many_arguments)]
pub(super) fn bookcase(k: &mut Kit, f: &Frame, bays: usize, h: f64, wood: u16, m: &Mats, rng: &mut Rng) {
    let (bw, d, t) = (0.8, 0.3, 0.02);
    let w = bw * bays as f64;
    k.bx(f, 0.0, 0.01, w, 0.02, 0.0, h, wood);
    for i in 0..=bays {
        k.bx(f, -0.5 * w + bw * i as f64, 0.5 * d, t, d, 0.0, h, wood);
    }
    let gap = rng.range(0.3, 0.38);
    let shelves = (((h - 0.08) / gap).floor() as usize).max(1);
    let gap = (h - 0.08) / shelves as f64;
    for s in 0..=shelves {
        let hs = 0.06 + gap * s as f64;
        k.bx(f, 0.0, 0.5 * d, w, d, hs - t, hs, wood);
    }
    k.bx(f, 0.0, 0.5 * d, w, d, 0.0, 0.06, wood);
    for bay in 0..bays {
        let x0 = -0.5 * w + bw * bay as f64 + 0.5 * t + 0.005;
        let x1 = x0 + bw - t - 0.01;
        for s in 0..shelves {
            let base = 0.06 + gap * s as f64;
            let room = gap - t - 0.02;
            if rng.chance(0.12) {
                continue;
            }
            let mut x = x0 + rng.range(0.0, 0.06);
            while x < x1 - 0.03 {
                let roll = rng.unit();
                if roll < 0.08 {
                    // An ornament: a vase or a box.
                    let r = rng.range(0.04, 0.07);
                    if x + 2.0 * r > x1 {
                        break;
                    }
                    k.cyl(f, x + r, 0.16, r, base, base + rng.range(0.1, room.min(0.25)), pick(rng, &m.pots));
                    x += 2.0 * r + 0.03;
                } else if roll < 0.16 {
                    // A stack of books lying flat.
                    let (bwid, bdep) = (rng.range(0.16, 0.24), rng.range(0.13, 0.2));
                    if x + bwid > x1 {
                        break;
                    }
                    let mut hh = base;
                    for _ in 0..2 + rng.below(4) {
                        let th = rng.range(0.02, 0.045);
                        if hh + th > base + room {
                            break;
                        }
                        k.bx(f, x + 0.5 * bwid, 0.02 + 0.5 * bdep, bwid, bdep, hh, hh + th, pick(rng, &m.books));
                        hh += th;
                    }
                    x += bwid + 0.02;
                } else if roll < 0.22 {
                    x += rng.range(0.04, 0.15);
                } else {
                    let th = rng.range(0.02, 0.06);
                    if x + th > x1 {
                        break;
                    }
                    let bh = rng.range(0.16, 0.3).min(room);
                    let bd = rng.range(0.14, 0.22);
                    k.bx(f, x + 0.5 * th, 0.02 + 0.5 * bd, th - 0.002, bd, base, base + bh, pick(rng, &m.books));
                    x += th;
                }
            }
        }
    }
}

/// A TV 0.95–1.45 m wide (43–65″, 16:9) on a low stand `w` wide, 0.4 m deep, 0.45–0.55 m
/// high; or wall-mounted with its centre at 1.1–1.3 m when `wall` (no stand).
#[allow(clippy::too_many_arguments)]
pub(super) fn tv(
    k: &mut Kit,
    f: &Frame,
    stand_w: f64,
    stand_h: f64,
    tv_w: f64,
    wall: bool,
    m: &Mats,
    body: u16,
    rng: &mut Rng,
) {
    let th = tv_w * 9.0 / 16.0 + 0.02;
    if wall {
        let c = rng.range(1.1, 1.3);
        k.bx(f, 0.0, 0.04, tv_w, 0.035, c - 0.5 * th, c + 0.5 * th, m.black);
        k.bx(f, 0.0, 0.058, tv_w - 0.02, 0.002, c - 0.5 * th + 0.01, c + 0.5 * th - 0.01, m.screen);
        if stand_w > 0.0 {
            sideboard(k, f, stand_w, 0.4, stand_h, body, body, m.metal, false);
        }
        return;
    }
    sideboard(k, f, stand_w, 0.4, stand_h, body, body, m.metal, false);
    let base = stand_h;
    k.bx(f, 0.0, 0.2, 0.35, 0.22, base, base + 0.02, m.black);
    k.bx(f, 0.0, 0.2, 0.06, 0.04, base + 0.02, base + 0.1, m.black);
    k.bx(f, 0.0, 0.2, tv_w, 0.04, base + 0.08, base + 0.08 + th, m.black);
    k.bx(f, 0.0, 0.2205, tv_w - 0.02, 0.002, base + 0.09, base + 0.07 + th, m.screen);
    if rng.chance(0.5) {
        let x = 0.5 * stand_w - 0.15;
        k.cyl(f, x, 0.2, rng.range(0.05, 0.08), base, base + rng.range(0.15, 0.3), pick(rng, &m.pots));
    }
}

/// A desk `w × d`, 0.72–0.76 m high, with a monitor or a laptop and a lamp.
#[allow(clippy::too_many_arguments)]
pub(super) fn desk(k: &mut Kit, f: &Frame, w: f64, d: f64, h: f64, top: u16, legs: u16, m: &Mats, rng: &mut Rng) {
    k.bx(f, 0.0, 0.5 * d, w, d, h - 0.03, h, top);
    for s in [-1.0, 1.0] {
        k.bx(f, s * (0.5 * w - 0.03), 0.5 * d, 0.04, d - 0.04, 0.0, h - 0.03, legs);
    }
    k.bx(f, 0.0, 0.05, w - 0.1, 0.02, h - 0.4, h - 0.03, legs);
    if rng.chance(0.6) {
        let sw = rng.range(0.5, 0.65);
        k.bx(f, 0.0, 0.15, 0.2, 0.16, h, h + 0.015, m.black);
        k.bx(f, 0.0, 0.13, 0.05, 0.03, h + 0.015, h + 0.12, m.black);
        k.bx(f, 0.0, 0.15, sw, 0.03, h + 0.1, h + 0.1 + sw * 0.56, m.black);
        k.bx(f, 0.0, 0.166, sw - 0.02, 0.002, h + 0.11, h + 0.09 + sw * 0.56, m.screen);
        k.bx(f, 0.0, 0.45, 0.44, 0.14, h, h + 0.02, m.black);
    } else {
        k.bx(f, rng.range(-0.2, 0.2), 0.35, 0.34, 0.24, h, h + 0.02, m.metal);
    }
}

/// A kitchen run `w` long: base units 0.9 m high (worktop 4 cm) and 0.6 m deep on a 10 cm
/// plinth, a sink and a hob in the worktop, optionally a 2 m fridge column at the right end,
/// and wall cabinets 0.7 m high and 0.33 m deep from 1.45 m.
#[allow(clippy::too_many_arguments)]
pub(super) fn kitchen_run(
    k: &mut Kit,
    f: &Frame,
    w: f64,
    fridge: bool,
    wall_units: bool,
    m: &Mats,
    handle: u16,
    rng: &mut Rng,
) {
    let (d, h) = (0.6, 0.9);
    let col = if fridge { 0.62 } else { 0.0 };
    let base_w = w - col;
    let x0 = -0.5 * w;
    k.bx(f, x0 + 0.5 * base_w, 0.5 * (d - 0.06), base_w, d - 0.06, 0.0, 0.1, m.black);
    k.bx(f, x0 + 0.5 * base_w, 0.5 * (d - 0.02), base_w, d - 0.02, 0.1, h - 0.04, m.fronts);
    k.bx(f, x0 + 0.5 * base_w, 0.5 * (d + 0.02), base_w, d + 0.02, h - 0.04, h, m.worktop);
    let units = ((base_w / 0.6).floor() as usize).max(1);
    let uw = base_w / units as f64;
    for i in 0..units {
        let x = x0 + uw * (i as f64 + 0.5);
        k.bx(f, x, d - 0.01, uw - 0.004, 0.02, 0.105, h - 0.045, m.fronts);
        k.bx(f, x, d + 0.008, 0.16, 0.014, h - 0.12, h - 0.105, handle);
    }
    // Sink and hob each take a unit.
    if units >= 2 {
        let sink = rng.below(units);
        let mut hob = rng.below(units);
        if hob == sink {
            hob = (sink + 1) % units;
        }
        let xs = x0 + uw * (sink as f64 + 0.5);
        k.bx(f, xs, 0.32, 0.5, 0.4, h, h + 0.004, m.steel);
        k.cyl(f, xs, 0.08, 0.015, h, h + 0.3, m.steel);
        k.bx(f, xs, 0.14, 0.03, 0.14, h + 0.26, h + 0.29, m.steel);
        let xh = x0 + uw * (hob as f64 + 0.5);
        k.bx(f, xh, 0.31, 0.58, 0.5, h, h + 0.006, m.black);
        if wall_units {
            k.bx(f, xh, 0.25, 0.6, 0.5, 1.55, 1.65, m.steel);
        }
    }
    if fridge {
        let xf = 0.5 * w - 0.5 * col;
        k.bx(f, xf, 0.5 * d + 0.01, col, d + 0.02, 0.0, 2.0, m.fronts);
        k.bx(f, xf, d + 0.025, col - 0.01, 0.01, 0.02, 1.0, m.fronts);
        k.bx(f, xf - 0.5 * col + 0.06, d + 0.04, 0.015, 0.02, 0.7, 1.2, handle);
    }
    k.bx(f, x0 + 0.5 * base_w, 0.005, base_w, 0.01, h, 1.45, m.splash);
    if wall_units {
        let (b0, b1, wd) = (1.45, 2.15, 0.33);
        k.bx(f, x0 + 0.5 * base_w, 0.5 * wd, base_w, wd - 0.02, b0, b1, m.fronts);
        for i in 0..units {
            let x = x0 + uw * (i as f64 + 0.5);
            k.bx(f, x, wd - 0.01, uw - 0.004, 0.02, b0 + 0.003, b1 - 0.003, m.fronts);
            k.bx(f, x, wd + 0.008, 0.14, 0.014, b0 + 0.03, b0 + 0.045, handle);
        }
    }
}

/// A plant in a pot `pot_r` in radius and `pot_h` high, foliage 2–4 blobs up to `h`.
#[allow(clippy::too_many_arguments)]
pub(super) fn plant(
    k: &mut Kit,
    f: &Frame,
    x: f64,
    z: f64,
    base: f64,
    pot_r: f64,
    pot_h: f64,
    h: f64,
    m: &Mats,
    rng: &mut Rng,
) {
    k.cyl(f, x, z, pot_r, base, base + pot_h, pick(rng, &m.pots));
    k.cyl(f, x, z, pot_r - 0.01, base + pot_h, base + pot_h + 0.005, m.soil);
    let leaf = pick(rng, &m.foliage);
    let blobs = 2 + rng.below(3);
    let span = (h - base - pot_h).max(0.1);
    for i in 0..blobs {
        let t = (i as f64 + 0.5) / blobs as f64;
        let r = (pot_r * rng.range(1.3, 2.2)).min(0.5) * (1.1 - 0.5 * t);
        let hc = base + pot_h + span * t;
        let (ox, oz) = (rng.range(-0.3, 0.3) * pot_r, rng.range(-0.3, 0.3) * pot_r);
        k.ell(f, x + ox, z + oz, hc, r, (0.5 * span / blobs as f64 + 0.05).max(r * 0.7), r, leaf);
    }
}

/// A rug `w × d`, 5 mm thick, with a border 8–15 cm wide in a second colour.
pub(super) fn rug(k: &mut Kit, f: &Frame, w: f64, d: f64, field: u16, border: u16, rng: &mut Rng) {
    let b = rng.range(0.08, 0.15);
    k.bx(f, 0.0, 0.5 * d, w, d, 0.0, 0.004, border);
    k.bx(f, 0.0, 0.5 * d, w - 2.0 * b, d - 2.0 * b, 0.004, 0.005, field);
}

/// A framed picture `w × h` centred at height `c`, its frame 2.5 cm deep (on the wall):
/// a photo (`art`) or, with `blocks`, an abstract painting of coloured fields over `art`.
#[allow(clippy::too_many_arguments)]
pub(super) fn picture(
    k: &mut Kit,
    f: &Frame,
    w: f64,
    h: f64,
    c: f64,
    frame: u16,
    art: u16,
    mount: Option<u16>,
    blocks: &[u16],
    rng: &mut Rng,
) {
    k.bx(f, 0.0, 0.0125, w + 0.05, 0.025, c - 0.5 * h - 0.025, c + 0.5 * h + 0.025, frame);
    let (aw, ah) = if let Some(mm) = mount {
        k.bx(f, 0.0, 0.026, w - 0.01, 0.002, c - 0.5 * h + 0.005, c + 0.5 * h - 0.005, mm);
        (0.7 * w, 0.7 * h)
    } else {
        (w - 0.01, h - 0.01)
    };
    k.bx(f, 0.0, 0.0275, aw, 0.002, c - 0.5 * ah, c + 0.5 * ah, art);
    if blocks.is_empty() {
        return;
    }
    // Two to five fields, each a random part of the canvas, a millimetre apart in depth.
    for i in 0..2 + rng.below(4) {
        let (fw, fh) = (aw * rng.range(0.2, 0.7), ah * rng.range(0.15, 0.6));
        let (x, hc) = (rng.range(-0.5, 0.5) * (aw - fw), c + rng.range(-0.5, 0.5) * (ah - fh));
        let z = 0.029 + 0.001 * i as f64;
        k.bx(f, x, z, fw, 0.001, hc - 0.5 * fh, hc + 0.5 * fh, blocks[rng.below(blocks.len())]);
    }
}

/// A panel radiator `w` wide, 0.6 m high from 0.12 m, 10 cm deep, 4 cm off the wall.
pub(super) fn radiator(k: &mut Kit, f: &Frame, w: f64, h: f64, m: u16) {
    k.bx(f, 0.0, 0.09, w, 0.1, 0.12, 0.12 + h, m);
    let n = (w / 0.1).floor() as usize;
    for i in 0..n {
        let x = -0.5 * w + 0.1 * (i as f64 + 0.5);
        k.bx(f, x, 0.142, 0.03, 0.006, 0.14, 0.1 + h, m);
    }
}

/// A ceiling light under a ceiling `ceiling` high: a square panel `2r` wide on a stem, its
/// bottom at least 2.26 m up, or a pendant shade whose bottom is at `drop` above the floor.
/// The main light is just under the panel (so its flat underside is evenly bright and it
/// shades the ceiling as a real fitting's opaque top does) or the shade; a panel has a weaker
/// light between it and the ceiling for the glow a real fitting spreads round it.
#[allow(clippy::too_many_arguments)]
pub(super) fn ceiling_light(k: &mut Kit, f: &Frame, ceiling: f64, drop: Option<f64>, m: &Mats, power: f64, r: f64) {
    let warm = |p: f64| [p, p * 0.88, p * 0.7];
    match drop {
        None => {
            let t = 0.03;
            let stem = (ceiling - super::paths::OVERHEAD - 0.01 - t).clamp(0.005, 0.12);
            let bottom = ceiling - stem - t;
            k.cyl(f, 0.0, 0.0, 0.015, bottom + t, ceiling, m.metal);
            k.bx(f, 0.0, 0.0, 2.0 * r, 2.0 * r, bottom, bottom + t, m.diffuser);
            // 12 mm under the panel: the panel's shadow on the ceiling reaches some 15 panel
            // widths out, so the ceiling shows only the upper light's soft glow.
            k.lamp(f, 0.0, 0.0, bottom - 0.012, warm(power), 0.02);
            k.lamp(f, 0.0, 0.0, 0.5 * (ceiling + bottom + t), warm(0.2 * power), 0.01);
        }
        Some(bottom) => {
            let sh = 0.22;
            k.cyl(f, 0.0, 0.0, 0.004, bottom + sh, ceiling, m.black);
            k.cyl(f, 0.0, 0.0, 0.06, ceiling - 0.03, ceiling, m.black);
            k.cyl(f, 0.0, 0.0, r, bottom, bottom + sh, m.shade);
            k.ell(f, 0.0, 0.0, bottom + 0.01, r * 0.9, 0.006, r * 0.9, m.diffuser);
            k.lamp(f, 0.0, 0.0, bottom - 0.06, warm(power), 0.05);
        }
    }
}

/// One curtain `panel` wide beside a window (local X offset `x` of its middle): folds about
/// 10 cm wide of alternating depth from 2 cm above the floor to `top`, and a rod `rod_w`
/// long over the window when `rod_w > 0`.
#[allow(clippy::too_many_arguments)]
pub(super) fn curtain(k: &mut Kit, f: &Frame, x: f64, panel: f64, top: f64, rod_w: f64, cloth: u16, rod: u16) {
    let folds = (panel / 0.1).round().max(2.0) as usize;
    let fw = panel / folds as f64;
    for i in 0..folds {
        let xi = x - 0.5 * panel + fw * (i as f64 + 0.5);
        let depth = if i % 2 == 0 { 0.07 } else { 0.045 };
        k.bx(f, xi, 0.02 + 0.5 * depth, fw, depth, 0.02, top, cloth);
    }
    if rod_w > 0.0 {
        k.bx(f, 0.0, 0.08, rod_w, 0.02, top + 0.01, top + 0.03, rod);
    }
}

/// A bath 1.7 × 0.75 m, 0.55 m high: four rim walls round a floor so it is hollow.
pub(super) fn bath(k: &mut Kit, f: &Frame, w: f64, d: f64, m: &Mats) {
    let (h, t) = (0.55, 0.07);
    k.bx(f, 0.0, 0.5 * d, w, d, 0.0, 0.12, m.ceramic);
    k.bx(f, 0.0, 0.5 * t, w, t, 0.0, h, m.ceramic);
    k.bx(f, 0.0, d - 0.5 * t, w, t, 0.0, h, m.ceramic);
    k.bx(f, -0.5 * w + 0.5 * t, 0.5 * d, t, d - 2.0 * t, 0.0, h, m.ceramic);
    k.bx(f, 0.5 * w - 0.5 * t, 0.5 * d, t, d - 2.0 * t, 0.0, h, m.ceramic);
    k.cyl(f, 0.5 * w - 0.15, 0.05, 0.015, h, h + 0.15, m.steel);
}

/// A shower: a 0.9 m tray, a 2 m partition on one side and a head on the wall.
pub(super) fn shower(k: &mut Kit, f: &Frame, w: f64, m: &Mats, partition: u16) {
    k.bx(f, 0.0, 0.5 * w, w, w, 0.0, 0.05, m.ceramic);
    k.bx(f, 0.5 * w - 0.03, 0.5 * w, 0.06, w, 0.05, 2.0, partition);
    k.cyl(f, 0.0, 0.03, 0.012, 1.0, 2.0, m.steel);
    k.cyl(f, 0.0, 0.12, 0.09, 1.95, 1.98, m.steel);
}

/// A toilet: bowl 0.4 m high on a pedestal, seat, cistern to 0.8 m against the wall.
pub(super) fn toilet(k: &mut Kit, f: &Frame, m: &Mats) {
    k.bx(f, 0.0, 0.09, 0.38, 0.18, 0.4, 0.8, m.ceramic);
    k.cyl(f, 0.0, 0.42, 0.12, 0.0, 0.3, m.ceramic);
    k.ell(f, 0.0, 0.42, 0.36, 0.19, 0.06, 0.24, m.ceramic);
    k.ell(f, 0.0, 0.42, 0.41, 0.18, 0.015, 0.22, m.ceramic);
}

/// A basin on a 0.6 × 0.45 m vanity unit, rim at 0.85 m, a mirror above.
pub(super) fn basin(k: &mut Kit, f: &Frame, w: f64, m: &Mats, body: u16, handle: u16) {
    let (d, h) = (0.45, 0.85);
    k.bx(f, 0.0, 0.5 * d, w, d, 0.15, h - 0.05, body);
    k.bx(f, 0.0, d - 0.005, w - 0.01, 0.012, 0.16, h - 0.06, body);
    k.bx(f, 0.0, d + 0.008, 0.14, 0.014, h - 0.13, h - 0.115, handle);
    let t = 0.04;
    k.bx(f, 0.0, 0.5 * d, w, d, h - 0.05, h - 0.03, m.ceramic);
    k.bx(f, 0.0, t * 0.5 + 0.02, w, t, h - 0.03, h, m.ceramic);
    k.bx(f, 0.0, d - 0.5 * t, w, t, h - 0.03, h, m.ceramic);
    k.bx(f, -0.5 * w + 0.5 * t, 0.5 * d, t, d - 2.0 * t, h - 0.03, h, m.ceramic);
    k.bx(f, 0.5 * w - 0.5 * t, 0.5 * d, t, d - 2.0 * t, h - 0.03, h, m.ceramic);
    k.cyl(f, 0.0, 0.06, 0.012, h, h + 0.18, m.steel);
    k.bx(f, 0.0, 0.01, w, 0.02, 1.15, 1.9, m.mirror);
}

/// A coat rack on the wall (a board at 1.7 m with coats hanging 0.3 m deep).
pub(super) fn coat_rack(k: &mut Kit, f: &Frame, w: f64, board: u16, coats: &[u16], rng: &mut Rng) {
    k.bx(f, 0.0, 0.01, w, 0.02, 1.65, 1.78, board);
    let n = ((w / 0.3).floor() as usize).max(1);
    for i in 0..n {
        if rng.chance(0.3) {
            continue;
        }
        let x = -0.5 * w + w * (i as f64 + 0.5) / n as f64;
        let len = rng.range(0.8, 1.1);
        k.ell(f, x, 0.14, 1.7 - 0.5 * len, 0.2, 0.5 * len, 0.12, pick(rng, coats));
    }
}

/// A straight flight along a wall, rising towards local +X (−X if `flip`): `steps` solid
/// steps `rise` high and `run` deep, `width` out from the wall, with balusters and a stepped
/// rail 0.9 m above the treads on the open side.
#[allow(clippy::too_many_arguments)]
pub(super) fn stair(
    k: &mut Kit,
    f: &Frame,
    width: f64,
    steps: usize,
    rise: f64,
    run: f64,
    flip: bool,
    tread: u16,
    rail: u16,
) {
    let len = steps as f64 * run;
    for i in 0..steps {
        let x = -0.5 * len + (i as f64 + 0.5) * run;
        let x = if flip { -x } else { x };
        let top = rise * (i + 1) as f64;
        k.bx(f, x, 0.5 * width, run, width, 0.0, top, tread);
        k.cyl(f, x, width - 0.04, 0.015, top, top + 0.88, rail);
        k.bx(f, x, width - 0.04, run, 0.05, top + 0.88, top + 0.93, rail);
    }
}
