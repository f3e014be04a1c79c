//! What generators may dress worlds with: photo textures for surfaces and real 3D models,
//! each classified, shared by every world of a dataset.
//!
//! An empty [`Assets`] (no textures, no models) is valid: generators then fall back to their
//! procedural materials and shapes, so `cargo test` and a machine without the fetched assets
//! still produce every kind of world. `scripts/fetch-synth-assets.sh` fetches the real ones
//! (Sweet Home 3D's furniture and textures, CC0 panoramas); see README for their licences.

use super::furniture::{FurnitureError, FurnitureLibrary};
use super::texture::TextureLibrary;
use super::trimesh::TriMesh;
use glam::DVec3;
use std::path::Path;
use std::sync::Arc;

/// What a photo texture shows, so a generator knows where it fits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SurfaceClass {
    /// Wooden floors, floor tiles, carpet.
    Floor,
    /// Plaster, roughcast, wallpaper, wall tiles.
    Wall,
    /// Brick walls.
    Brick,
    /// Stone walls.
    Stone,
    /// Paving stones, cobbles, concrete.
    Paving,
    /// Grass and meadow.
    Grass,
    /// Gravel, pebbles, bare earth.
    Gravel,
    /// Leaves, hedges.
    Foliage,
    /// Bark.
    Bark,
    /// A crop of a real photograph of any content (from the CC0 panoramas).
    Photo,
}

/// A photo texture with its real-world size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhotoTexture {
    /// Index into [`Assets::textures`].
    pub texture: u32,
    /// What it shows.
    pub class: SurfaceClass,
    /// Metres one repeat of the texture covers.
    pub repeat: f64,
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
}

/// Loads the models under `dir` (made by `scripts/fetch-synth-assets.sh DIR`).
pub fn load(dir: &Path) -> Result<Assets, AssetsError> {
    if !dir.is_dir() {
        return Err(AssetsError::Missing(dir.to_owned()));
    }
    let mut textures = TextureLibrary::default();
    let furniture = FurnitureLibrary::load(dir, &mut textures)?;
    let models = furniture
        .items
        .into_iter()
        .map(|item| {
            let (lo, hi) = item.mesh.bounds();
            Model {
                name: item.entry.name,
                class: item.class,
                mesh: item.mesh,
                size: hi - lo,
                elevation: item.entry.elevation_m,
                licence: super::furniture::licence_of(&item.entry.library).unwrap_or("unknown"),
            }
        })
        .collect();
    Ok(Assets { textures: Arc::new(textures), photos: Vec::new(), models })
}
