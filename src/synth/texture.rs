//! Photo textures: real photographs (crops of CC0 panoramas, Sweet Home 3D's tiles, bricks and
//! wood, its models' own textures) as mip-mapped linear-RGB images, sampled band-limited to a
//! pixel's footprint like the procedural patterns ([`super::pattern`]).
//!
//! A texture covers texture coordinates `[0, 1)²` and repeats. Level `k` of the pyramid is the
//! 2×2 box average of level `k − 1`; a footprint of `f` texels at level 0 reads the two levels
//! around `log₂ f` with bilinear filtering and blends them (trilinear filtering), so a surface
//! far away shows its mean colour instead of aliasing.

use crate::pano::srgb_to_linear;
use std::path::{Path, PathBuf};

/// One mip-mapped texture.
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    /// Name (the file stem it came from).
    pub name: String,
    /// Mip levels, finest first: `(width, height, linear RGB row-major)`.
    levels: Vec<(u32, u32, Vec<[f32; 3]>)>,
}

/// Why a texture could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum TextureError {
    /// The file could not be decoded.
    #[error("{}: cannot read texture: {reason}", path.display())]
    Decode {
        /// The file.
        path: PathBuf,
        /// What the decoder said.
        reason: String,
    },
    /// The folder could not be listed.
    #[error("{}: cannot list texture folder: {reason}", path.display())]
    Folder {
        /// The folder.
        path: PathBuf,
        /// Why.
        reason: std::io::Error,
    },
}

impl Texture {
    /// A texture from 8-bit sRGB pixels (row-major RGB), `width × height` ≥ 1.
    pub fn from_srgb8(name: &str, width: u32, height: u32, rgb: &[u8]) -> Self {
        let base: Vec<[f32; 3]> = rgb
            .chunks_exact(3)
            .map(|c| {
                [
                    srgb_to_linear(f32::from(c[0]) / 255.0),
                    srgb_to_linear(f32::from(c[1]) / 255.0),
                    srgb_to_linear(f32::from(c[2]) / 255.0),
                ]
            })
            .collect();
        Self::from_linear(name, width, height, base)
    }

    /// A texture from linear RGB pixels.
    pub fn from_linear(name: &str, width: u32, height: u32, base: Vec<[f32; 3]>) -> Self {
        assert_eq!(base.len(), width as usize * height as usize, "texture size");
        let mut levels = vec![(width, height, base)];
        while let Some((w, h, px)) = levels.last()
            && (*w > 1 || *h > 1)
        {
            let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
            let (w, h) = (*w as usize, *h as usize);
            let mut next = Vec::with_capacity(nw as usize * nh as usize);
            for y in 0..nh as usize {
                for x in 0..nw as usize {
                    let mut acc = [0f32; 3];
                    let mut n = 0.0;
                    for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        let (sx, sy) = ((2 * x + dx).min(w - 1), (2 * y + dy).min(h - 1));
                        let p = px[sy * w + sx];
                        for c in 0..3 {
                            acc[c] += p[c];
                        }
                        n += 1.0;
                    }
                    next.push(acc.map(|v| v / n));
                }
            }
            levels.push((nw, nh, next));
        }
        Self { name: name.into(), levels }
    }

    /// Reads a JPEG/PNG file.
    pub fn load(path: &Path) -> Result<Self, TextureError> {
        let img = image::open(path)
            .map_err(|e| TextureError::Decode { path: path.to_owned(), reason: e.to_string() })?
            .to_rgb8();
        let name = path.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned());
        Ok(Self::from_srgb8(&name, img.width(), img.height(), img.as_raw()))
    }

    /// Size of level 0.
    pub fn size(&self) -> (u32, u32) {
        (self.levels[0].0, self.levels[0].1)
    }

    /// Mean colour (the coarsest level).
    pub fn mean(&self) -> [f64; 3] {
        let p = self.levels.last().expect("at least one level").2[0];
        p.map(f64::from)
    }

    fn bilinear(&self, level: usize, u: f64, v: f64) -> [f64; 3] {
        let (w, h, px) = &self.levels[level];
        let (w, h) = (*w as i64, *h as i64);
        let (x, y) = (u * w as f64 - 0.5, v * h as f64 - 0.5);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let at = |i: i64, j: i64| px[(j.rem_euclid(h) * w + i.rem_euclid(w)) as usize].map(f64::from);
        let (i, j) = (x0 as i64, y0 as i64);
        let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
        std::array::from_fn(|k| {
            let top = a[k] + (b[k] - a[k]) * fx;
            let bot = c[k] + (d[k] - c[k]) * fx;
            top + (bot - top) * fy
        })
    }

    /// Linear RGB at texture coordinate `(u, v)` (repeating) seen with a footprint of `fw`
    /// texture units (1 = the whole texture): trilinear over the mip pyramid.
    pub fn sample(&self, u: f64, v: f64, fw: f64) -> [f64; 3] {
        let (u, v) = (u.rem_euclid(1.0), v.rem_euclid(1.0));
        let texels = fw.max(0.0) * f64::from(self.levels[0].0.max(self.levels[0].1));
        let lod = if texels > 1.0 { texels.log2() } else { 0.0 };
        let top = (self.levels.len() - 1) as f64;
        let lod = lod.min(top);
        let l0 = lod.floor() as usize;
        let f = lod - l0 as f64;
        let a = self.bilinear(l0, u, v);
        if f <= 0.0 || l0 + 1 >= self.levels.len() {
            return a;
        }
        let b = self.bilinear(l0 + 1, u, v);
        std::array::from_fn(|k| a[k] + (b[k] - a[k]) * f)
    }
}

/// The textures a set of worlds share, indexed by [`super::material::Material::Photo`] and mesh
/// materials.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TextureLibrary {
    /// Textures in index order.
    pub textures: Vec<Texture>,
}

impl TextureLibrary {
    /// Adds a texture and returns its index.
    pub fn push(&mut self, t: Texture) -> u32 {
        self.textures.push(t);
        (self.textures.len() - 1) as u32
    }

    /// Texture `i`, if present.
    pub fn get(&self, i: u32) -> Option<&Texture> {
        self.textures.get(i as usize)
    }

    /// Index of the texture named `name`.
    pub fn find(&self, name: &str) -> Option<u32> {
        self.textures.iter().position(|t| t.name == name).map(|i| i as u32)
    }

    /// Sample of texture `i`, or mid grey when it is missing.
    pub fn sample(&self, i: u32, u: f64, v: f64, fw: f64) -> [f64; 3] {
        self.get(i).map_or([0.18; 3], |t| t.sample(u, v, fw))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mip_levels_average_and_wide_footprints_give_the_mean() {
        // A 4×4 checkerboard of black and white texels.
        let px: Vec<u8> = (0..16).flat_map(|i| if (i % 4 + i / 4) % 2 == 0 { [255u8; 3] } else { [0u8; 3] }).collect();
        let t = Texture::from_srgb8("check", 4, 4, &px);
        assert_eq!(t.levels.len(), 3);
        let mean = t.mean();
        assert!((mean[0] - 0.5).abs() < 1e-6, "{mean:?}");
        // A texel centre seen sharply is its own colour; seen from far it is the mean.
        assert!((t.sample(0.125, 0.125, 0.0)[0] - 1.0).abs() < 1e-6);
        assert!((t.sample(0.125, 0.125, 4.0)[1] - 0.5).abs() < 1e-6);
        // Repeats.
        assert_eq!(t.sample(1.125, -0.875, 0.0), t.sample(0.125, 0.125, 0.0));
    }
}
