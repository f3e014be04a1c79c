//! Surface materials: procedural albedo (linear RGB in `[0, 1]`) of every primitive.
//!
//! Each function takes the hit's [`Surface`] coordinates in metres and the pixel footprint `fw`
//! (metres) and returns a band-limited colour (see [`super::pattern`]). Albedo depends only on
//! the surface point, never on the viewer, so a point looks the same from every frame except for
//! detail finer than a pixel, which fades to its mean.

use super::pattern::{cell_random, detail, fbm, mix, pulse, scale};
use super::primitive::{Footprint, Surface};
use super::texture::TextureLibrary;
use glam::DVec3;

/// Linear RGB.
pub type Rgb = [f64; 3];

/// Size of one brick with its mortar joint (m): a standard 215 × 65 mm brick plus 10 mm joints.
const BRICK: (f64, f64) = (0.225, 0.075);
/// Mortar joint width (m).
const MORTAR: f64 = 0.01;
/// Door height (m).
const DOOR_HEIGHT: f64 = 2.2;

/// A building facade.
#[derive(Debug, Clone, PartialEq)]
pub struct Facade {
    /// Wall colour.
    pub wall: Rgb,
    /// Window frames and floor cornices.
    pub trim: Rgb,
    /// Glass.
    pub glass: Rgb,
    /// Door colour.
    pub door: Rgb,
    /// Brick (true) or rendered plaster (false).
    pub brick: bool,
    /// Storey height (m).
    pub floor_height: f64,
    /// Target width of one window bay (m).
    pub bay: f64,
    /// Fraction of the bay width that is window.
    pub window_width: f64,
    /// Seed of the per-window and per-brick variation.
    pub salt: u64,
}

/// What a primitive is made of.
#[derive(Debug, Clone, PartialEq)]
pub enum Material {
    /// A photo texture from the world's [`TextureLibrary`], repeating every `repeat` metres
    /// along the surface's `u` and `v`, multiplied by `tint`; `noise` adds large-scale
    /// variation so repeats are less obvious.
    Photo {
        /// Texture index.
        texture: u32,
        /// Metres per repeat along `u` and `v`.
        repeat: (f64, f64),
        /// Colour multiplier (1 = the photo's own colours).
        tint: Rgb,
        /// Contrast of the large-scale noise (0 = none).
        noise: f64,
        /// Salt of the noise.
        salt: u64,
    },
    /// A triangle mesh's own materials (colour and texture per triangle, see
    /// [`super::trimesh::MeshMaterial`]), times `tint`.
    Model {
        /// Colour multiplier.
        tint: Rgb,
    },
    /// A building: facade on the walls, gravel roof on top.
    Building {
        /// Walls.
        facade: Facade,
        /// Roof colour.
        roof: Rgb,
    },
    /// A raised block: paving tiles along its edge (the sidewalk), grass or plaza inside.
    Block {
        /// The block's footprint, to measure the distance from the kerb.
        bounds: Footprint,
        /// Sidewalk width (m).
        sidewalk: f64,
        /// Tile colour.
        tile: Rgb,
        /// Inner area colour.
        inner: Rgb,
        /// Salt of the noise.
        salt: u64,
    },
    /// Plain noisy surface (kerb sides, poles, metal).
    Plain {
        /// Base colour.
        color: Rgb,
        /// Contrast of the noise (0 = flat).
        noise: f64,
        /// Salt of the noise.
        salt: u64,
    },
    /// Tree bark: vertical streaks.
    Bark {
        /// Base colour.
        color: Rgb,
    },
    /// Tree crown: blotchy leaves.
    Foliage {
        /// Base colour.
        color: Rgb,
        /// Salt of the noise.
        salt: u64,
    },
    /// A picket fence.
    Fence {
        /// Colour of the pickets.
        color: Rgb,
    },
    /// Car body: paint above a dark band standing for the wheels.
    CarBody {
        /// Paint.
        paint: Rgb,
    },
    /// Car cabin: pillars of paint around a band of windows.
    CarCabin {
        /// Paint.
        paint: Rgb,
    },
    /// A person: shirt over trousers (by height above the ground).
    Person {
        /// Shirt.
        shirt: Rgb,
        /// Trousers.
        trousers: Rgb,
    },
}

impl Material {
    /// Albedo at surface `s` (point `p`) seen with footprint `fw` metres; photo textures come
    /// from `textures`.
    pub fn albedo(&self, s: &Surface, p: DVec3, fw: f64, textures: &TextureLibrary) -> Rgb {
        match self {
            Material::Photo { texture, repeat, tint, noise, salt } => {
                let c = textures.sample(*texture, s.u / repeat.0, -s.v / repeat.1, fw / repeat.0.min(repeat.1));
                let n = if *noise > 0.0 { 1.0 + noise * fbm(*salt, s.u, s.v, 3.0, 2, fw) } else { 1.0 };
                [c[0] * tint[0] * n, c[1] * tint[1] * n, c[2] * tint[2] * n]
            }
            Material::Model { tint } => {
                let Some((m, per_metre)) = s.mesh else { return *tint };
                let c = match m.texture {
                    // OBJ texture coordinates have v up; images have row 0 on top.
                    Some(t) => textures.sample(t, s.u, 1.0 - s.v, fw * per_metre),
                    None => [1.0; 3],
                };
                [c[0] * m.color[0] * tint[0], c[1] * m.color[1] * tint[1], c[2] * m.color[2] * tint[2]]
            }
            Material::Building { facade, roof } => {
                if s.top {
                    scale(*roof, 1.0 + 0.25 * fbm(7, s.u, s.v, 2.0, 4, fw))
                } else {
                    facade_albedo(facade, s, fw)
                }
            }
            Material::Block { bounds, sidewalk, tile, inner, salt } => {
                if !s.top {
                    return scale(*tile, 0.8 + 0.15 * fbm(*salt, s.u, s.v, 0.5, 3, fw));
                }
                let edge = (p.x - bounds[0]).min(bounds[2] - p.x).min(p.z - bounds[1]).min(bounds[3] - p.z);
                if edge < *sidewalk {
                    // 0.5 m paving slabs with 2 cm joints.
                    let slab = pulse(p.x + 0.01, 0.5, 0.96, fw) * pulse(p.z + 0.01, 0.5, 0.96, fw);
                    let c = scale(*tile, 0.55 + 0.45 * slab);
                    scale(c, 1.0 + 0.2 * fbm(*salt, p.x, p.z, 1.5, 4, fw))
                } else {
                    scale(*inner, 1.0 + 0.35 * fbm(*salt + 1, p.x, p.z, 2.0, 5, fw))
                }
            }
            Material::Plain { color, noise, salt } => scale(*color, 1.0 + noise * fbm(*salt, s.u, s.v, 1.0, 3, fw)),
            Material::Bark { color } => scale(*color, 1.0 + 0.4 * fbm(11, s.u * 6.0, s.v * 0.5, 1.0, 3, fw * 6.0)),
            Material::Foliage { color, salt } => {
                let n = fbm(*salt, s.u, s.v, 0.8, 5, fw);
                scale(*color, 0.8 + 0.6 * n)
            }
            Material::Fence { color } => {
                // 8 cm pickets every 15 cm with dark gaps.
                let picket = pulse(s.u, 0.15, 0.55, fw);
                scale(*color, 0.25 + 0.75 * picket)
            }
            Material::CarBody { paint } => {
                let wheels = 1.0 - pulse(s.v - 0.45, 10.0, 0.9, fw);
                mix(*paint, [0.02, 0.02, 0.02], wheels)
            }
            Material::CarCabin { paint } => {
                // Windows from 1.15 m to 1.45 m, pillars every 0.9 m.
                let band = pulse(s.v - 1.15, 10.0, 0.03, fw);
                let pane = pulse(s.u - 0.1, 0.9, 0.8, fw);
                mix(*paint, [0.05, 0.07, 0.1], band * pane)
            }
            Material::Person { shirt, trousers } => {
                let t = pulse(s.v - 0.9, 10.0, 0.1, fw);
                mix(*trousers, *shirt, t)
            }
        }
    }
}

/// Facade: bays of windows per storey, frames, cornices, a door, over brick or plaster.
fn facade_albedo(f: &Facade, s: &Surface, fw: f64) -> Rgb {
    let wall = if f.brick { brick(f, s.u, s.v, fw) } else { plaster(f, s.u, s.v, fw) };
    let bays = (s.width / f.bay).round().max(1.0);
    let bay = if s.width > 0.0 { s.width / bays } else { f.bay };
    let fh = f.floor_height;
    let floor = (s.v / fh).floor();
    let (bay_i, floor_i) = ((s.u / bay).floor() as i64, floor as i64);
    // A cornice band 15 cm high at every floor level.
    let cornice = pulse(s.v + 0.075, fh, 0.15 / fh, fw);
    let mut c = mix(wall, f.trim, cornice);
    let door_bay = (cell_random(f.salt, 0, 0).abs() * bays).floor() as i64;
    if floor_i == 0 && bay_i == door_bay {
        let w = pulse(s.u - 0.3 * bay, bay, 0.4, fw) * pulse(s.v, 100.0, DOOR_HEIGHT / 100.0, fw);
        return mix(c, f.door, w);
    }
    let ww = f.window_width;
    let (w0, frame_pad) = ((1.0 - ww) * 0.5, 0.08);
    let frame = pulse(s.u - (w0 * bay - frame_pad), bay, ww + 2.0 * frame_pad / bay, fw)
        * pulse(s.v - (0.28 * fh - frame_pad), fh, 0.55 + 2.0 * frame_pad / fh, fw);
    let glass_cov = pulse(s.u - w0 * bay, bay, ww, fw) * pulse(s.v - 0.28 * fh, fh, 0.55, fw);
    // Each window has its own shade (blinds, reflections), fading out once windows are finer
    // than a pixel.
    let shade = 1.0 + 0.6 * cell_random(f.salt + 1, bay_i, floor_i) * detail(bay, fw);
    let glass = scale(f.glass, shade.max(0.2));
    c = mix(c, f.trim, frame);
    mix(c, glass, glass_cov)
}

fn brick(f: &Facade, u: f64, v: f64, fw: f64) -> Rgb {
    let (bw, bh) = BRICK;
    let row = (v / bh).floor();
    let shift = if (row as i64) % 2 == 0 { 0.0 } else { 0.5 * bw };
    let joint_v = 1.0 - pulse(v, bh, 1.0 - MORTAR / bh, fw);
    let joint_u = (1.0 - pulse(u + shift, bw, 1.0 - MORTAR / bw, fw)) * detail(bh, fw);
    let joint = joint_v.max(joint_u);
    let tint = 1.0 + 0.25 * cell_random(f.salt, ((u + shift) / bw).floor() as i64, row as i64) * detail(bw, fw);
    let base = scale(f.wall, tint * (1.0 + 0.15 * fbm(f.salt, u, v, 3.0, 3, fw)));
    mix(base, [0.55, 0.53, 0.5], joint)
}

fn plaster(f: &Facade, u: f64, v: f64, fw: f64) -> Rgb {
    scale(f.wall, 1.0 + 0.2 * fbm(f.salt, u, v, 4.0, 6, fw))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn facade() -> Facade {
        Facade {
            wall: [0.5, 0.3, 0.2],
            trim: [0.8, 0.8, 0.8],
            glass: [0.1, 0.15, 0.2],
            door: [0.2, 0.1, 0.05],
            brick: true,
            floor_height: 3.0,
            bay: 3.0,
            window_width: 0.5,
            salt: 5,
        }
    }

    #[test]
    fn facade_has_windows_and_walls() {
        let f = facade();
        let at = |u: f64, v: f64| {
            facade_albedo(&f, &Surface { normal: DVec3::X, u, v, width: 30.0, top: false, mesh: None }, 0.0)
        };
        // Centre of a first-floor window is glass-dark; between windows it is wall or brick.
        let glass = at(1.5 + 3.0 * 4.0, 3.0 + 1.7);
        let wall = at(0.1 + 3.0 * 4.0, 3.0 + 1.7);
        assert!(glass[0] < 0.2, "{glass:?}");
        assert!(wall[0] > 0.3, "{wall:?}");
    }

    #[test]
    fn distant_facade_averages_smoothly() {
        // With a footprint much larger than a brick, neighbouring points look alike.
        let f = facade();
        let s = |u| Surface { normal: DVec3::X, u, v: 10.0, width: 30.0, top: false, mesh: None };
        let a = facade_albedo(&f, &s(0.40), 0.5);
        let b = facade_albedo(&f, &s(0.43), 0.5);
        assert!((a[0] - b[0]).abs() < 0.05, "{a:?} {b:?}");
    }
}
