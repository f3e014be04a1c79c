//! Real 3D furniture for the synthetic worlds: Sweet Home 3D's model libraries (fetched by
//! `scripts/fetch-synth-assets.sh` into `ASSETS/furniture/<library>/`), read from their
//! catalogues, loaded from OBJ/MTL, normalised to metres and classified.
//!
//! # Catalogues
//! Each library folder holds `PluginFurnitureCatalog.properties` (a Java properties file,
//! [`properties`]) describing model `N` by keys `name#N`, `category#N`, `tags#N`, `model#N`
//! (the OBJ's path inside the library), `width#N`/`depth#N`/`height#N` and `elevation#N`
//! (centimetres), `doorOrWindow#N`, `modelRotation#N` (nine numbers, a 3×3 matrix by rows),
//! `creator#N`, `backFaceShown#N`. [`read_catalogs`] turns them into [`CatalogEntry`]s in
//! library-name order, then catalogue order; an entry lacking a size or an OBJ is skipped
//! with the reason.
//!
//! # Normalisation
//! Sweet Home 3D models are Y-up with their front facing +Z, in arbitrary units. A model is
//! sized the way Sweet Home 3D sizes it: every vertex `p` is rotated by `modelRotation` `R`
//! (`p ← R·p`) when there is one, the axis-aligned bounds `[lo, hi]` of the rotated corners are
//! taken, and each axis is scaled on its own so the bounds measure exactly the catalogue's
//! width (X), height (Y) and depth (Z) in metres:
//!
//! `q = ((p − c) ⊙ s)` with `c = ((lo.x + hi.x)/2, lo.y, (lo.z + hi.z)/2)` and
//! `s = (width, height, depth) ⊘ (hi − lo)` (an axis of zero extent keeps `s = 1`),
//!
//! then turned into the synth frame (X right, **Y down**, Z forward) by the half turn about Z,
//! `(x, y, z) ↦ (−x, −y, z)`: a proper rotation, so nothing is mirrored and triangle winding is
//! kept (flipping Y alone would mirror every model). The result has its base at `Y = 0`,
//! extends to `Y = −height`, spans `±width/2` in X and `±depth/2` in Z, and its front faces +Z,
//! so `MeshInstance::new(id, &mesh, DVec3::ONE, yaw, DVec3::ZERO, floor_point)` stands it on
//! the floor facing compass heading `yaw` (+Z is north, +X east). The catalogue's
//! `elevation_m` is *not* applied: a generator adds it (wall cabinets, wall lamps).
//!
//! # Materials
//! The MTL's `Kd` and `map_Kd` make each [`MeshMaterial`]. `Kd` is read as sRGB and converted
//! with [`crate::pano::srgb_to_linear`]. Beside a texture `Kd` is normalised to its largest
//! channel (a tint is kept, its grey level dropped): in these libraries it is mostly the
//! exporter's default 0.64, 0.8 or 1.0 grey, which would only darken the photograph.
//! Materials with dissolve `d < 0.5` (`Tr > 0.5`), glass mostly, are dropped with their
//! triangles: the tracer is opaque and would show panes as grey slabs (after the bounds are
//! taken, so sizes still match the catalogue). Textures are read once per file (deduplicated
//! by path), downscaled to [`FurnitureOptions::max_texture_size`], and pushed into the caller's
//! [`TextureLibrary`] in catalogue order, so indices do not depend on thread timing. A missing
//! or unreadable texture leaves its material untextured and is listed in
//! [`FurnitureLibrary::warnings`]. Textures whose alpha channel cuts out more than
//! [`CUTOUT_FRACTION`] of the texels (leaves, lace) mark their model [`FurnitureItem::cutout`]:
//! the tracer draws them as opaque cards.
//!
//! # Cost
//! Meshes are parsed and their BVHs built in parallel (rayon); a model over
//! [`FurnitureOptions::max_triangles`] is skipped before parsing. [`FurnitureLibrary::load_filtered`]
//! loads only the entries a generator needs.

pub mod classify;
pub mod properties;

pub use classify::FurnitureClass;

use super::texture::{Texture, TextureLibrary};
use super::trimesh::{MeshMaterial, TriMesh, Triangle};
use crate::pano::srgb_to_linear;
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use std::collections::{BTreeMap, HashMap};
use std::io::BufReader;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// File name of a library's catalogue.
pub const CATALOG_FILE: &str = "PluginFurnitureCatalog.properties";

/// Triangle limit of a model by default: the five libraries' ~820 models hold about 5.5 M
/// faces, most under 20 000; the few above 60 000 (detailed trees, flowers, a chandelier)
/// would each cost as much memory as a hundred ordinary models (~180 bytes per triangle with
/// its BVH).
pub const MAX_TRIANGLES: usize = 60_000;

/// Largest texture side by default. Frames are 512 px per 360° by default (`synth --size`),
/// where a 1 m piece of furniture 1 m away spans about 75 px, so 256 texels leave detail to
/// spare even at 2048 px; at 12 bytes per texel plus a third for the mip levels, the
/// libraries' 633 images (mostly 256 and 512 px) take about 1.2 GB at full size.
pub const MAX_TEXTURE_SIZE: u32 = 256;

/// Fraction of transparent texels (alpha < ½) above which a texture is an alpha cut-out.
/// A few percent of soft edges are normal in opaque images; leaf cards are mostly empty.
pub const CUTOUT_FRACTION: f64 = 0.05;

/// Dissolve below which a material counts as transparent (glass) and is dropped.
const OPAQUE_DISSOLVE: f32 = 0.5;

/// Why the furniture (or one model of it) could not be loaded. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum FurnitureError {
    /// No catalogue under the assets folder.
    #[error(
        "{}: no furniture catalogues (expected furniture/*/{CATALOG_FILE} inside it); \
         run `scripts/fetch-synth-assets.sh {}` to fetch them",
        dir.display(),
        dir.display()
    )]
    MissingAssets {
        /// The assets folder.
        dir: PathBuf,
    },
    /// A file or folder could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A catalogue is not a valid properties file.
    #[error("{}: {source}", path.display())]
    Properties {
        /// The catalogue.
        path: PathBuf,
        /// Where and what.
        source: properties::PropertiesError,
    },
    /// A catalogue entry lacks a key or has a malformed value.
    #[error("{}: model #{index}: {reason}", path.display())]
    Entry {
        /// The catalogue.
        path: PathBuf,
        /// The entry's `N`.
        index: u32,
        /// What is wrong.
        reason: String,
    },
    /// The OBJ (or its MTL) could not be parsed.
    #[error("{}: cannot read OBJ: {reason}", path.display())]
    Obj {
        /// The OBJ.
        path: PathBuf,
        /// What the parser said.
        reason: String,
    },
    /// The model is over the triangle limit.
    #[error("{}: {count} triangles, over the limit of {limit}", path.display())]
    TooManyTriangles {
        /// The OBJ.
        path: PathBuf,
        /// Its triangles (after triangulating polygons).
        count: usize,
        /// The limit.
        limit: usize,
    },
    /// The model has no opaque, non-degenerate triangle.
    #[error("{}: no opaque triangles", path.display())]
    Empty {
        /// The OBJ.
        path: PathBuf,
    },
    /// A texture of a material could not be used (a warning: the material stays untextured).
    #[error("{}: texture {}: {reason}", mtl.display(), texture.display())]
    Texture {
        /// The MTL naming it (or the OBJ, when the MTL is named by the OBJ).
        mtl: PathBuf,
        /// The texture's path as resolved.
        texture: PathBuf,
        /// Why.
        reason: String,
    },
}

/// One model of a catalogue.
#[derive(Debug, Clone, PartialEq)]
pub struct CatalogEntry {
    /// Library folder name (`BlendSwap-CC-0`, `Scopia`, …).
    pub library: String,
    /// Licence of the library, from its folder name ([`licence_of`]).
    pub licence: String,
    /// The entry's `N` in its catalogue.
    pub index: u32,
    /// Catalogue id (`Kator Legaz#screen-door`), empty if absent.
    pub id: String,
    /// Display name.
    pub name: String,
    /// Sweet Home 3D category (`Living room`, `Exterior`, …).
    pub category: String,
    /// Tags (may be empty).
    pub tags: Vec<String>,
    /// The OBJ file on disk.
    pub obj: PathBuf,
    /// Width along X (m).
    pub width_m: f64,
    /// Depth along Z (m).
    pub depth_m: f64,
    /// Height (m).
    pub height_m: f64,
    /// Height of its base above the floor (m).
    pub elevation_m: f64,
    /// Whether Sweet Home 3D treats it as a door or window (cut into walls).
    pub door_or_window: bool,
    /// Rotation applied to the OBJ before sizing, 3×3 by rows.
    pub model_rotation: Option<[f64; 9]>,
    /// Author, if given.
    pub creator: Option<String>,
    /// Whether Sweet Home 3D draws back faces (no effect here: the tracer hits both sides).
    pub back_face_shown: bool,
}

/// A loaded model.
#[derive(Debug, Clone)]
pub struct FurnitureItem {
    /// Its catalogue entry.
    pub entry: CatalogEntry,
    /// Its class.
    pub class: FurnitureClass,
    /// The normalised mesh (see the [module docs](self)); texture indices are into the
    /// [`TextureLibrary`] passed to the loader.
    pub mesh: Arc<TriMesh>,
    /// Whether a texture of it relies on alpha cut-outs, which the tracer draws opaque.
    pub cutout: bool,
}

/// A model that was not loaded, and why.
#[derive(Debug)]
pub struct SkippedModel {
    /// Library folder name.
    pub library: String,
    /// Catalogue name (empty when the entry had none).
    pub name: String,
    /// Why.
    pub error: FurnitureError,
}

/// Loader limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FurnitureOptions {
    /// Models with more triangles are skipped ([`MAX_TRIANGLES`]).
    pub max_triangles: usize,
    /// Textures are downscaled to at most this many texels on their long side
    /// ([`MAX_TEXTURE_SIZE`]).
    pub max_texture_size: u32,
}

impl Default for FurnitureOptions {
    fn default() -> Self {
        Self { max_triangles: MAX_TRIANGLES, max_texture_size: MAX_TEXTURE_SIZE }
    }
}

/// The loaded models.
#[derive(Debug, Default)]
pub struct FurnitureLibrary {
    /// Models in library-name order, then catalogue order.
    pub items: Vec<FurnitureItem>,
    /// Entries that were not loaded.
    pub skipped: Vec<SkippedModel>,
    /// Problems that did not stop a model (textures that could not be used).
    pub warnings: Vec<FurnitureError>,
    /// Textures this load added to the library.
    pub textures_added: usize,
}

impl FurnitureLibrary {
    /// Loads every model of every library under `dir/furniture/`.
    pub fn load(dir: &Path, textures: &mut TextureLibrary) -> Result<Self, FurnitureError> {
        Self::load_with(dir, textures, &FurnitureOptions::default(), |_| true)
    }

    /// Loads the models `filter` accepts (it sees the catalogue entry before anything is read).
    pub fn load_filtered(
        dir: &Path,
        textures: &mut TextureLibrary,
        filter: impl Fn(&CatalogEntry) -> bool,
    ) -> Result<Self, FurnitureError> {
        Self::load_with(dir, textures, &FurnitureOptions::default(), filter)
    }

    /// [`Self::load_filtered`] with explicit limits.
    pub fn load_with(
        dir: &Path,
        textures: &mut TextureLibrary,
        options: &FurnitureOptions,
        filter: impl Fn(&CatalogEntry) -> bool,
    ) -> Result<Self, FurnitureError> {
        let (entries, mut skipped) = read_catalogs(dir)?;
        let entries: Vec<CatalogEntry> = entries.into_iter().filter(|e| filter(e)).collect();
        // Geometry in parallel; the order of `parsed` is the catalogue order.
        let parsed: Vec<Result<Parsed, FurnitureError>> =
            entries.par_iter().map(|e| parse_model(e, options.max_triangles)).collect();

        // Texture files in first-use order, read in parallel, pushed in that order.
        let mut order: Vec<PathBuf> = Vec::new();
        let mut slot: HashMap<PathBuf, usize> = HashMap::new();
        for p in parsed.iter().flatten() {
            for m in &p.materials {
                if let Some(t) = &m.texture
                    && !slot.contains_key(t)
                {
                    slot.insert(t.clone(), order.len());
                    order.push(t.clone());
                }
            }
        }
        let loaded: Vec<Result<(Texture, bool), String>> =
            order.par_iter().map(|t| read_texture(t, &dir.join("furniture"), options.max_texture_size)).collect();
        let mut index: Vec<Option<(u32, bool)>> = Vec::with_capacity(loaded.len());
        let mut failed: Vec<Option<String>> = Vec::with_capacity(loaded.len());
        let mut textures_added = 0;
        for r in loaded {
            match r {
                Ok((tex, cutout)) => {
                    index.push(Some((textures.push(tex), cutout)));
                    failed.push(None);
                    textures_added += 1;
                }
                Err(reason) => {
                    index.push(None);
                    failed.push(Some(reason));
                }
            }
        }

        let mut items = Vec::with_capacity(parsed.len());
        let mut warnings = Vec::new();
        for (entry, p) in entries.into_iter().zip(parsed) {
            let mut p = match p {
                Ok(p) => p,
                Err(error) => {
                    skipped.push(SkippedModel { library: entry.library.clone(), name: entry.name.clone(), error });
                    continue;
                }
            };
            warnings.append(&mut p.warnings);
            let mut cutout = false;
            let mesh = Arc::get_mut(&mut p.mesh).expect("mesh not shared yet");
            for (mm, lm) in mesh.materials.iter_mut().zip(&p.materials) {
                let Some(t) = &lm.texture else { continue };
                let k = slot[t];
                match index[k] {
                    Some((i, c)) => {
                        mm.texture = Some(i);
                        cutout |= c;
                    }
                    None => {
                        // The material falls back to its colour.
                        mm.color = lm.untextured;
                        let reason = failed[k].clone().unwrap_or_default();
                        warnings.push(FurnitureError::Texture { mtl: lm.mtl.clone(), texture: t.clone(), reason });
                    }
                }
            }
            let class = FurnitureClass::of(&entry);
            items.push(FurnitureItem { entry, class, mesh: p.mesh, cutout });
        }
        Ok(Self { items, skipped, warnings, textures_added })
    }

    /// Models whose category is `category` (case-insensitive).
    pub fn by_category(&self, category: &str) -> Vec<&FurnitureItem> {
        self.items.iter().filter(|i| i.entry.category.eq_ignore_ascii_case(category)).collect()
    }

    /// Models of `class`.
    pub fn by_class(&self, class: FurnitureClass) -> Vec<&FurnitureItem> {
        self.items.iter().filter(|i| i.class == class).collect()
    }

    /// How many models each class has (classes without models are left out).
    pub fn class_counts(&self) -> BTreeMap<FurnitureClass, usize> {
        let mut counts = BTreeMap::new();
        for i in &self.items {
            *counts.entry(i.class).or_insert(0) += 1;
        }
        counts
    }

    /// Triangles over all models.
    pub fn triangles(&self) -> usize {
        self.items.iter().map(|i| i.mesh.triangles.len()).sum()
    }
}

/// The licence of a library by its folder name, as Debian's `sweethome3d-furniture` records
/// it (SPDX-style); `None` for a library not from that package.
pub fn licence_of(library: &str) -> Option<&'static str> {
    match library {
        "BlendSwap-CC-0" => Some("CC0-1.0"),
        "BlendSwap-CC-BY" | "Scopia" => Some("CC-BY-3.0"),
        "KatorLegaz" | "Reallusion" => Some("CC-BY-3.0-US"),
        _ => None,
    }
}

/// Reads every `dir/furniture/*/PluginFurnitureCatalog.properties` (library folders in name
/// order) without loading models: the entries, and the entries that cannot be loaded.
pub fn read_catalogs(dir: &Path) -> Result<(Vec<CatalogEntry>, Vec<SkippedModel>), FurnitureError> {
    let root = dir.join("furniture");
    let missing = || FurnitureError::MissingAssets { dir: dir.to_owned() };
    let listing = std::fs::read_dir(&root).map_err(|_| missing())?;
    let mut libraries: Vec<PathBuf> =
        listing.filter_map(Result::ok).map(|e| e.path()).filter(|p| p.join(CATALOG_FILE).is_file()).collect();
    if libraries.is_empty() {
        return Err(missing());
    }
    libraries.sort();
    let (mut entries, mut skipped) = (Vec::new(), Vec::new());
    for lib in libraries {
        let path = lib.join(CATALOG_FILE);
        let bytes = std::fs::read(&path).map_err(|source| FurnitureError::Io { path: path.clone(), source })?;
        let name = lib.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        let (mut e, mut s) = parse_catalog(&name, &lib, &properties::latin1(&bytes))
            .map_err(|source| FurnitureError::Properties { path: path.clone(), source })?;
        entries.append(&mut e);
        skipped.append(&mut s);
    }
    Ok((entries, skipped))
}

/// Parses one library's catalogue text; `lib_dir` is the folder model paths are relative to.
pub fn parse_catalog(
    library: &str,
    lib_dir: &Path,
    text: &str,
) -> Result<(Vec<CatalogEntry>, Vec<SkippedModel>), properties::PropertiesError> {
    let pairs = properties::parse(text)?;
    let licence = licence_of(library)
        .map(str::to_owned)
        .or_else(|| properties::last(&pairs, "license").map(str::to_owned))
        .unwrap_or_else(|| "unknown".into());
    // Per-entry keys `key#N`; the last occurrence wins as in Java.
    let mut by_index: BTreeMap<u32, HashMap<&str, &str>> = BTreeMap::new();
    for (k, v) in &pairs {
        if let Some((key, n)) = k.rsplit_once('#')
            && let Ok(n) = n.parse::<u32>()
        {
            by_index.entry(n).or_default().insert(key, v.as_str());
        }
    }
    let catalog = lib_dir.join(CATALOG_FILE);
    let (mut entries, mut skipped) = (Vec::new(), Vec::new());
    for (index, keys) in by_index {
        let name = keys.get("name").map_or_else(String::new, |s| (*s).to_owned());
        match entry_from_keys(library, &licence, lib_dir, index, &keys) {
            Ok(e) => entries.push(e),
            Err(reason) => skipped.push(SkippedModel {
                library: library.to_owned(),
                name,
                error: FurnitureError::Entry { path: catalog.clone(), index, reason },
            }),
        }
    }
    Ok((entries, skipped))
}

fn entry_from_keys(
    library: &str,
    licence: &str,
    lib_dir: &Path,
    index: u32,
    keys: &HashMap<&str, &str>,
) -> Result<CatalogEntry, String> {
    let text = |k: &str| keys.get(k).map(|s| s.trim().to_owned());
    let required = |k: &str| text(k).filter(|s| !s.is_empty()).ok_or_else(|| format!("no {k}#{index}"));
    let number = |k: &str, default: Option<f64>| -> Result<f64, String> {
        match text(k) {
            Some(s) => {
                let v = s.parse::<f64>().ok().filter(|v| v.is_finite());
                v.ok_or_else(|| format!("{k}#{index}: not a number: {s:?}"))
            }
            None => default.ok_or_else(|| format!("no {k}#{index}")),
        }
    };
    let flag = |k: &str| text(k).is_some_and(|s| s.eq_ignore_ascii_case("true"));
    let model = required("model")?;
    if !model.to_ascii_lowercase().ends_with(".obj") {
        return Err(format!("model#{index} {model:?} is not an OBJ file"));
    }
    let model_rotation = match text("modelRotation") {
        None => None,
        Some(s) => {
            let v: Vec<f64> = s.split_whitespace().filter_map(|t| t.parse().ok()).collect();
            let m: [f64; 9] = v.try_into().map_err(|_| format!("modelRotation#{index}: not nine numbers: {s:?}"))?;
            Some(m)
        }
    };
    let cm = |v: f64| v / 100.0;
    let (w, d, h) = (number("width", None)?, number("depth", None)?, number("height", None)?);
    if w < 0.0 || d < 0.0 || h < 0.0 {
        return Err(format!("negative size {w} × {d} × {h} cm"));
    }
    Ok(CatalogEntry {
        library: library.to_owned(),
        licence: licence.to_owned(),
        index,
        id: text("id").unwrap_or_default(),
        name: required("name")?,
        category: text("category").unwrap_or_default(),
        tags: text("tags").map_or_else(Vec::new, |t| {
            t.split(',').map(str::trim).filter(|s| !s.is_empty()).map(str::to_owned).collect()
        }),
        obj: lib_dir.join(model.trim_start_matches('/')),
        width_m: cm(w),
        depth_m: cm(d),
        height_m: cm(h),
        elevation_m: cm(number("elevation", Some(0.0))?),
        door_or_window: flag("doorOrWindow"),
        model_rotation,
        creator: text("creator").filter(|s| !s.is_empty()),
        back_face_shown: flag("backFaceShown"),
    })
}

/// A material while loading: where its texture is and what colour it falls back to.
#[derive(Debug)]
struct LocalMaterial {
    texture: Option<PathBuf>,
    /// Colour to use if the texture cannot be read (the `Kd` as given).
    untextured: [f64; 3],
    /// The MTL that named the texture.
    mtl: PathBuf,
}

/// A model's geometry before textures have library indices.
#[derive(Debug)]
struct Parsed {
    mesh: Arc<TriMesh>,
    /// Parallel to `mesh.materials`.
    materials: Vec<LocalMaterial>,
    warnings: Vec<FurnitureError>,
}

/// Triangles the OBJ's faces make once triangulated, counted from the text (`f` lines with
/// `n` corners give `n − 2`), so an oversized model is refused before it is parsed.
fn count_triangles(text: &str) -> usize {
    text.lines()
        .filter_map(|l| l.trim_start().strip_prefix("f "))
        .map(|f| f.split_whitespace().count().saturating_sub(2))
        .sum()
}

/// Reads a text file as UTF-8, or as ISO-8859-1 where it is not valid UTF-8 (OBJ and MTL files
/// from Windows exporters carry Latin-1 names).
fn read_text(path: &Path) -> std::io::Result<String> {
    let bytes = std::fs::read(path)?;
    Ok(match String::from_utf8(bytes) {
        Ok(s) => s,
        Err(e) => properties::latin1(e.as_bytes()),
    })
}

fn parse_model(entry: &CatalogEntry, max_triangles: usize) -> Result<Parsed, FurnitureError> {
    let obj = &entry.obj;
    let text = read_text(obj).map_err(|source| FurnitureError::Io { path: obj.clone(), source })?;
    let count = count_triangles(&text);
    if count > max_triangles {
        return Err(FurnitureError::TooManyTriangles { path: obj.clone(), count, limit: max_triangles });
    }
    let base = obj.parent().unwrap_or(Path::new("")).to_owned();
    // The loader is an `Fn`, so the MTL paths it opens are recorded through a cell.
    let mtl_files: std::cell::RefCell<Vec<PathBuf>> = std::cell::RefCell::new(Vec::new());
    let options = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    let (models, materials) = tobj::load_obj_buf(&mut BufReader::new(text.as_bytes()), &options, |p| {
        let path = resolve_mtl(&base, p, obj);
        mtl_files.borrow_mut().push(path.clone());
        let mtl = read_text(&path).map_err(|_| tobj::LoadError::OpenFileFailed)?;
        tobj::load_mtl_buf(&mut BufReader::new(mtl.as_bytes()))
    })
    .map_err(|e| FurnitureError::Obj { path: obj.clone(), reason: e.to_string() })?;
    let mut warnings = Vec::new();
    let mtl_path = mtl_files.into_inner().first().cloned().unwrap_or_else(|| obj.clone());
    let materials = materials.unwrap_or_else(|e| {
        warnings.push(FurnitureError::Obj { path: mtl_path.clone(), reason: format!("materials: {e}") });
        Vec::new()
    });

    // Rotated positions, bounds over every face corner (glass included, as Sweet Home 3D sizes).
    let rot = entry.model_rotation.map(|m| glam::DMat3::from_cols_array(&m).transpose());
    let vertex = |m: &tobj::Mesh, i: u32| {
        let i = i as usize * 3;
        let p = DVec3::new(f64::from(m.positions[i]), f64::from(m.positions[i + 1]), f64::from(m.positions[i + 2]));
        rot.map_or(p, |r| r * p)
    };
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for m in &models {
        for &i in &m.mesh.indices {
            let p = vertex(&m.mesh, i);
            lo = lo.min(p);
            hi = hi.max(p);
        }
    }
    if !lo.is_finite() || !hi.is_finite() {
        return Err(FurnitureError::Empty { path: obj.clone() });
    }
    let extent = hi - lo;
    let size = DVec3::new(entry.width_m, entry.height_m, entry.depth_m);
    let scale = DVec3::select(extent.cmpgt(DVec3::ZERO), size / extent, DVec3::ONE);
    let centre = DVec3::new(0.5 * (lo.x + hi.x), lo.y, 0.5 * (lo.z + hi.z));
    // Sweet Home 3D (Y up, front +Z) → synth (Y down): the half turn about Z.
    let to_synth = |p: DVec3| {
        let q = (p - centre) * scale;
        DVec3::new(-q.x, -q.y, q.z)
    };

    // Mesh materials: one per (MTL material, whether the part has texture coordinates).
    let mut mesh_materials: Vec<MeshMaterial> = Vec::new();
    let mut local: Vec<LocalMaterial> = Vec::new();
    let mut material_of: HashMap<(Option<usize>, bool), u16> = HashMap::new();
    let mut triangles = Vec::new();
    for m in &models {
        let mesh = &m.mesh;
        let has_uv = mesh.texcoords.len() * 3 == mesh.positions.len() * 2 && !mesh.texcoords.is_empty();
        let mat = mesh.material_id.and_then(|i| materials.get(i));
        if mat.is_some_and(|mat| !is_opaque(mat)) {
            continue;
        }
        let key = (mesh.material_id.filter(|_| mat.is_some()), has_uv);
        let id = match material_of.get(&key) {
            Some(&id) => id,
            None => {
                let Ok(id) = u16::try_from(mesh_materials.len()) else {
                    return Err(FurnitureError::Obj { path: obj.clone(), reason: "more than 65 536 materials".into() });
                };
                let (mm, lm) = make_material(mat, has_uv, &mtl_path);
                mesh_materials.push(mm);
                local.push(lm);
                material_of.insert(key, id);
                id
            }
        };
        for tri in mesh.indices.chunks_exact(3) {
            let p = [0, 1, 2].map(|k| to_synth(vertex(mesh, tri[k])));
            let uv = [0, 1, 2].map(|k| {
                if has_uv {
                    let i = tri[k] as usize * 2;
                    DVec2::new(f64::from(mesh.texcoords[i]), 1.0 - f64::from(mesh.texcoords[i + 1]))
                } else {
                    DVec2::ZERO
                }
            });
            triangles.push(Triangle { p, uv, material: id });
        }
    }
    let mesh = TriMesh::new(triangles, mesh_materials);
    if mesh.triangles.is_empty() {
        return Err(FurnitureError::Empty { path: obj.clone() });
    }
    Ok(Parsed { mesh: Arc::new(mesh), materials: local, warnings })
}

fn is_opaque(m: &tobj::Material) -> bool {
    let tr = || m.unknown_param.get("Tr").and_then(|t| t.trim().parse::<f32>().ok()).map(|t| 1.0 - t);
    let d = m.dissolve.or_else(tr);
    d.is_none_or(|d| d >= OPAQUE_DISSOLVE)
}

/// sRGB-encoded colour → linear.
fn linear(c: [f32; 3]) -> [f64; 3] {
    c.map(|v| f64::from(srgb_to_linear(v)))
}

/// The mesh material (texture still unresolved) and its loading record.
fn make_material(mat: Option<&tobj::Material>, has_uv: bool, mtl: &Path) -> (MeshMaterial, LocalMaterial) {
    // No MTL material: Sweet Home 3D's default light grey.
    let kd = mat.and_then(|m| m.diffuse).unwrap_or([0.8; 3]);
    let untextured = linear(kd);
    let texture = mat
        .and_then(|m| m.diffuse_texture.as_deref())
        .filter(|_| has_uv)
        .and_then(|t| resolve_texture(mtl.parent().unwrap_or(Path::new("")), t));
    let color = match &texture {
        Some(_) => {
            let top = kd.iter().copied().fold(0.0f32, f32::max);
            if top > 0.0 { linear(kd.map(|v| v / top)) } else { [1.0; 3] }
        }
        None => untextured,
    };
    let lm = LocalMaterial { texture, untextured, mtl: mtl.to_owned() };
    (MeshMaterial { color, texture: None }, lm)
}

/// The MTL file an OBJ's `mtllib` names, relative to the OBJ's folder; when that file is
/// missing, `<obj stem>.mtl` beside the OBJ, else the folder's only `.mtl` (libraries renamed
/// files after export: Scopia's kids' shelves name `kids_shelves_sh3d.mtl` beside
/// `kids_shelves.mtl`). Returns the written path when nothing matches.
fn resolve_mtl(dir: &Path, written: &Path, obj: &Path) -> PathBuf {
    let direct = dir.join(written);
    if direct.is_file() {
        return direct;
    }
    let stem = obj.with_extension("mtl");
    if stem.is_file() {
        return stem;
    }
    let only = files_with_extension(dir, &["mtl"]);
    if let [one] = only.as_slice() { one.clone() } else { direct }
}

/// Files in `dir` whose extension is one of `exts` (lower case), sorted.
fn files_with_extension(dir: &Path, exts: &[&str]) -> Vec<PathBuf> {
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|list| {
            list.filter_map(Result::ok)
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| exts.contains(&x.to_string_lossy().to_lowercase().as_str())))
                .collect()
        })
        .unwrap_or_default();
    found.sort();
    found
}

/// The file a `map_Kd` value names, relative to the MTL's folder: the path as written
/// (options such as `-s 1 1 1` before it dropped, backslashes as separators), else its file
/// name alone in that folder (exporters leave absolute paths of the author's machine), else a
/// case-insensitive match of that name there, else the folder's only image (Kator Legaz's
/// oriental rug names `/Users/katorlegaz/3D/ TEXTURES/Living room rug.jpg` beside its
/// `rug.jpg`). Returns the written path when nothing matches, so the failure is reported
/// with it.
fn resolve_texture(dir: &Path, written: &str) -> Option<PathBuf> {
    let written = written.trim();
    let name = if written.starts_with('-') { written.split_whitespace().last()? } else { written };
    let name = name.replace('\\', "/");
    if name.is_empty() {
        return None;
    }
    let direct = dir.join(name.trim_start_matches('/'));
    if direct.is_file() {
        return Some(direct);
    }
    let file = Path::new(&name).file_name()?.to_owned();
    let beside = dir.join(&file);
    if beside.is_file() {
        return Some(beside);
    }
    let lower = file.to_string_lossy().to_lowercase();
    let found = std::fs::read_dir(dir).ok().and_then(|list| {
        let mut hits: Vec<PathBuf> = list
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| p.file_name().is_some_and(|f| f.to_string_lossy().to_lowercase() == lower))
            .collect();
        hits.sort();
        hits.into_iter().next()
    });
    if let Some(found) = found {
        return Some(found);
    }
    let images = files_with_extension(dir, &["jpg", "jpeg", "png", "gif", "bmp"]);
    Some(if let [one] = images.as_slice() { one.clone() } else { direct })
}

/// Reads a texture, downscaled to `max_size`, named by its path under `root`; also whether it
/// is an alpha cut-out.
fn read_texture(path: &Path, root: &Path, max_size: u32) -> Result<(Texture, bool), String> {
    let img = image::open(path).map_err(|e| e.to_string())?;
    let cutout = img.color().has_alpha() && {
        let rgba = img.to_rgba8();
        let clear = rgba.pixels().filter(|p| p[3] < 128).count();
        clear as f64 > CUTOUT_FRACTION * f64::from(rgba.width()) * f64::from(rgba.height())
    };
    let mut rgb = img.to_rgb8();
    let (w, h) = rgb.dimensions();
    let long = w.max(h);
    if long > max_size.max(1) {
        let s = f64::from(max_size.max(1)) / f64::from(long);
        let (nw, nh) = (((f64::from(w) * s).round() as u32).max(1), ((f64::from(h) * s).round() as u32).max(1));
        rgb = image::imageops::resize(&rgb, nw, nh, image::imageops::FilterType::Triangle);
    }
    let rel = path.strip_prefix(root).unwrap_or(path);
    let name = format!("furniture/{}", rel.to_string_lossy());
    Ok((Texture::from_srgb8(&name, rgb.width(), rgb.height(), rgb.as_raw()), cutout))
}

#[cfg(test)]
mod tests;
