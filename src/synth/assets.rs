//! What generators may dress worlds with: photo textures for surfaces and real 3D models,
//! each classified, shared by every world of a dataset.
//!
//! An empty [`Assets`] (no textures, no models) is valid: generators then fall back to their
//! procedural materials and shapes, so `cargo test` and a machine without the fetched assets
//! still produce every kind of world. `scripts/fetch-synth-assets.sh` fetches the real ones
//! (Sweet Home 3D's furniture and textures, CC0 panoramas); see `docs/synthetic-data.md`
//! ("Sources and licences") for their licences.

use super::furniture::{FurnitureError, FurnitureLibrary};
use super::photos::{PhotoError, PhotoTextures, crops_from_panorama};
use super::texture::TextureLibrary;
use super::trimesh::TriMesh;
use glam::DVec3;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// What a photo texture shows, so a generator knows where it fits.
pub use super::photos::SurfaceClass;

/// A photo texture with its real-world size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhotoTexture {
    /// Index into [`Assets::textures`].
    pub texture: u32,
    /// What it shows.
    pub class: SurfaceClass,
    /// Metres one repeat of the texture covers (the mean of its two sides).
    pub repeat: f64,
}

impl PhotoTexture {
    /// A material of this photo repeating at its real size, times `tint`, with large-scale
    /// noise of contrast `noise` (salt `salt`) so the repeats show less.
    pub fn material(&self, tint: [f64; 3], noise: f64, salt: u64) -> super::material::Material {
        super::material::Material::Photo {
            texture: self.texture,
            repeat: (self.repeat, self.repeat),
            tint,
            noise,
            salt,
        }
    }
}

/// What a 3D model is, for placing it (the furniture catalogue's classes).
pub use super::furniture::FurnitureClass as ModelClass;

/// A 3D model, normalised: metres, Y down, its bounding box's bottom centre at the mesh
/// origin, so `MeshInstance::new(id, mesh, DVec3::ONE, yaw, DVec3::ZERO, floor_point)` stands
/// it on the floor.
#[derive(Debug, Clone)]
pub struct Model {
    /// Catalogue name.
    pub name: String,
    /// Class.
    pub class: ModelClass,
    /// The mesh (textures index [`Assets::textures`]).
    pub mesh: Arc<TriMesh>,
    /// Size `(width X, height, depth Z)` in metres.
    pub size: DVec3,
    /// Height above the floor it is meant to stand at (m; wall cabinets, ceiling lights).
    pub elevation: f64,
    /// Licence of its source.
    pub licence: &'static str,
}

/// Everything generators may use.
#[derive(Debug, Clone, Default)]
pub struct Assets {
    /// Every texture (photo textures and the models' own).
    pub textures: Arc<TextureLibrary>,
    /// Photo textures for surfaces.
    pub photos: Vec<PhotoTexture>,
    /// 3D models.
    pub models: Vec<Model>,
}

impl Assets {
    /// Photo textures of `class`.
    pub fn photos_of(&self, class: SurfaceClass) -> Vec<PhotoTexture> {
        self.photos.iter().copied().filter(|p| p.class == class).collect()
    }

    /// Models of `class`.
    pub fn models_of(&self, class: ModelClass) -> Vec<&Model> {
        self.models.iter().filter(|m| m.class == class).collect()
    }
}

/// Why the assets could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum AssetsError {
    /// The folder is missing.
    #[error("{}: no such assets folder (make it with scripts/fetch-synth-assets.sh {})", .0.display(), .0.display())]
    Missing(std::path::PathBuf),
    /// The furniture could not be read.
    #[error(transparent)]
    Furniture(#[from] FurnitureError),
    /// The photo textures could not be read.
    #[error(transparent)]
    Photos(#[from] PhotoError),
    /// A CC0 panorama for photo crops could not be read.
    #[error("{}: cannot read panorama for photo crops: {reason}", path.display())]
    Panorama {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        reason: String,
    },
}

/// Crops taken from each bundled CC0 panorama (`assets/samples/*.exr`): squares of its ground
/// and horizon bands, real photographs for facades, ground and foliage. Eight per panorama give
/// a few dozen distinct photos without repeating their content.
const CROPS_PER_PANORAMA: usize = 8;
/// Metres one panorama crop covers on a surface: about what a 512-pixel-high band of a real
/// photo shows of a wall or the ground a few metres away.
const CROP_REPEAT: f64 = 2.0;

/// Loads the models and photo textures under `dir` (made by `scripts/fetch-synth-assets.sh
/// DIR`), plus crops of the CC0 panoramas of `assets/samples` ([`PANORAMAS`]).
pub fn load(dir: &Path) -> Result<Assets, AssetsError> {
    if !dir.is_dir() {
        return Err(AssetsError::Missing(dir.to_owned()));
    }
    let mut textures = TextureLibrary::default();
    let mut photos: Vec<PhotoTexture> = PhotoTextures::load(dir, &mut textures)?
        .list()
        .into_iter()
        .filter(|(_, class, _)| *class != SurfaceClass::Sky)
        .map(|(texture, class, (u, v))| PhotoTexture { texture, class, repeat: 0.5 * (u + v) })
        .collect();
    for (i, (name, bytes)) in PANORAMAS.iter().enumerate() {
        let rgb8 = panorama_rgb8(bytes).map_err(|reason| AssetsError::Panorama {
            path: PathBuf::from(format!("assets/samples/{name}.exr")),
            reason,
        })?;
        for t in crops_from_panorama(name, &rgb8, CROPS_PER_PANORAMA, i as u64) {
            photos.push(PhotoTexture { texture: textures.push(t), class: SurfaceClass::Photo, repeat: CROP_REPEAT });
        }
    }
    let furniture = FurnitureLibrary::load(dir, &mut textures)?;
    let models = furniture
        .items
        .into_iter()
        .map(|item| {
            // The catalogue's size: the mesh was scaled to it (its bounds can be smaller where
            // glass was dropped).
            let e = &item.entry;
            Model {
                size: DVec3::new(e.width_m, e.height_m, e.depth_m),
                name: item.entry.name,
                class: item.class,
                mesh: item.mesh,
                elevation: item.entry.elevation_m,
                licence: super::furniture::licence_of(&item.entry.library).unwrap_or("unknown"),
            }
        })
        .collect();
    Ok(Assets { textures: Arc::new(textures), photos, models })
}

/// The CC0 panoramas of `assets/samples` whose crops are photo textures, `(name, EXR file)` in
/// name order. They are compiled in, so a dataset depends on `DIR` and the seed alone, not on
/// where the binary was built (the samples were once read from the source tree's path, and a
/// binary built elsewhere silently made other worlds).
pub const PANORAMAS: [(&str, &[u8]); 3] = [
    ("city", include_bytes!("../../assets/samples/city.exr")),
    ("forest", include_bytes!("../../assets/samples/forest.exr")),
    ("venice", include_bytes!("../../assets/samples/venice.exr")),
];

/// An HDR panorama file as 8-bit sRGB, tone-mapped as [`crate::pano::read_panorama`] does.
fn panorama_rgb8(bytes: &[u8]) -> Result<image::RgbImage, String> {
    let linear = image::load_from_memory(bytes).map_err(|e| e.to_string())?.to_rgb32f();
    Ok(image::DynamicImage::ImageRgb32F(crate::pano::reinhard_tonemap(&linear)).to_rgb8())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_compiled_in_panoramas_are_the_samples_and_decode() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/samples");
        let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "exr") && !p.to_string_lossy().contains("depth"))
            .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
            .collect();
        on_disk.sort();
        assert_eq!(on_disk, PANORAMAS.map(|(name, _)| name.to_owned()));
        for (name, bytes) in PANORAMAS {
            let img = panorama_rgb8(bytes).unwrap();
            assert_eq!(img.width(), 2 * img.height(), "{name}");
        }
        assert!(panorama_rgb8(&PANORAMAS[0].1[..100]).is_err());
    }
}
