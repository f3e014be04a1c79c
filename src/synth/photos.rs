//! Photo textures for surfaces: Sweet Home 3D's texture photographs (fetched by
//! `scripts/fetch-synth-assets.sh` into `ASSETS/textures/sh3d/`), classified by what they show
//! with their real-world size, and square crops of CC0 equirectangular panoramas.
//!
//! # Sizes
//! A texture spans `repeat_m = (u, v)` metres: `u` along the image's width, `v` along its
//! height (rows from the top), as [`super::material::Material::Photo`]'s `repeat` takes them.
//! Sizes come from Sweet Home 3D's own `DefaultTexturesCatalog.properties` (`width#N`,
//! `height#N` in centimetres; the fetch script copies it beside the images), so a brick is a
//! brick's size; without that file the built-in [`KNOWN`] table, which holds the same
//! values, is used, and an image neither names is classified by keywords with a
//! [`DEFAULT_REPEAT_M`] size. Sky images are backdrops: their size is the catalogue's nominal
//! one, not a real extent.
//!
//! # Panorama crops
//! [`crops_from_panorama`] cuts square patches from an equirectangular panorama: even-numbered
//! crops from the ground band (rows `0.60 H … 0.85 H`, from about 18° to 63° below the
//! horizon: close enough to the camera to be sharp, clear of the nadir's stretching and the
//! tripod), odd-numbered ones from the horizon band (centred within `±H/8` of the horizon
//! row: facades, hedges, tree lines). Positions are drawn from [`crate::rng::Rng`] by the
//! seed, so the crops are deterministic. Each crop is mirror-tiled 2 × 2 (the crop, and its
//! mirror images in x, y and both) so the texture repeats without seams.

use super::furniture::properties;
use super::texture::{Texture, TextureError, TextureLibrary};
use crate::rng::Rng;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Folder of the Sweet Home 3D textures under the assets folder.
pub const SH3D_DIR: &str = "textures/sh3d";

/// Sweet Home 3D's texture catalogue file.
pub const TEXTURE_CATALOG_FILE: &str = "DefaultTexturesCatalog.properties";

/// Size given to an image neither the catalogue nor [`KNOWN`] names (m): the order of the
/// catalogue's tiles and stones (0.2–0.76 m).
pub const DEFAULT_REPEAT_M: f64 = 0.5;

/// What a photo texture shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum SurfaceClass {
    /// Wooden floors and floor tiles.
    Floor,
    /// Plaster, roughcast, marble and wall tiles.
    Wall,
    /// Brick walls.
    Brick,
    /// Stone walls.
    Stone,
    /// Paving stones.
    Paving,
    /// Grass.
    Grass,
    /// Gravel and pebbles.
    Gravel,
    /// Clipped foliage (box hedge).
    Foliage,
    /// Skies (backdrops).
    Sky,
    /// Bark (none of Sweet Home 3D's; generators ask for it and fall back to procedural bark).
    Bark,
    /// A crop of a real photograph of any content ([`crops_from_panorama`]).
    Photo,
}

/// Sweet Home 3D's textures by file stem: class and `(u, v)` size in metres, as its catalogue
/// (`DefaultTexturesCatalog.properties` 6.5) gives them. The catalogue files blue tiles under
/// "Wall" (bathroom wall tiles), so they are `Wall` here too.
pub const KNOWN: [(&str, SurfaceClass, (f64, f64)); 26] = [
    ("woodenFloor", SurfaceClass::Floor, (0.425, 0.425)),
    ("oldWoodenFloor", SurfaceClass::Floor, (0.269, 0.269)),
    ("greyTile", SurfaceClass::Floor, (0.315, 0.315)),
    ("redTiles", SurfaceClass::Floor, (0.40, 0.40)),
    ("stoneTiles", SurfaceClass::Floor, (0.60, 0.40)),
    ("blackAndWhiteTiles", SurfaceClass::Floor, (0.70, 0.70)),
    ("beigeTile", SurfaceClass::Floor, (0.20, 0.20)),
    ("lightBlueTile", SurfaceClass::Floor, (0.335, 0.335)),
    ("darkBlueTile", SurfaceClass::Floor, (0.335, 0.335)),
    ("blueTiles", SurfaceClass::Wall, (0.20, 0.20)),
    ("wallBeigeTile", SurfaceClass::Wall, (0.20, 0.315)),
    ("roughcast", SurfaceClass::Wall, (0.20, 0.20)),
    ("marbleWall", SurfaceClass::Wall, (0.50, 0.50)),
    ("smallBricks", SurfaceClass::Brick, (0.23, 0.149)),
    ("smallRedBricks", SurfaceClass::Brick, (0.362, 0.149)),
    ("smallWhiteBricks", SurfaceClass::Brick, (0.353, 0.149)),
    ("stoneWall", SurfaceClass::Stone, (0.76, 0.35)),
    ("stone2Wall", SurfaceClass::Stone, (0.648, 0.40)),
    ("stone3Wall", SurfaceClass::Stone, (0.553, 0.35)),
    ("pavingStone", SurfaceClass::Paving, (0.423, 0.30)),
    ("pebbles", SurfaceClass::Gravel, (0.20, 0.20)),
    ("grass", SurfaceClass::Grass, (0.30, 0.30)),
    ("boxTree", SurfaceClass::Foliage, (0.20, 0.20)),
    ("blueSky", SurfaceClass::Sky, (1.0, 0.413)),
    ("cloudy", SurfaceClass::Sky, (1.0, 0.276)),
    ("veryCloudy", SurfaceClass::Sky, (1.0, 0.448)),
];

/// Why the photo textures could not be loaded. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum PhotoError {
    /// The texture folder is missing or holds no image.
    #[error(
        "{}: no photo textures (expected {SH3D_DIR}/*.jpg inside it); \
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
    /// The texture catalogue is malformed.
    #[error("{}: {source}", path.display())]
    Properties {
        /// The catalogue.
        path: PathBuf,
        /// Where and what.
        source: properties::PropertiesError,
    },
    /// An image could not be decoded.
    #[error(transparent)]
    Texture(#[from] TextureError),
}

/// One photo texture.
#[derive(Debug, Clone, PartialEq)]
pub struct PhotoTexture {
    /// Index into the [`TextureLibrary`] it was loaded into.
    pub texture: u32,
    /// File stem (`woodenFloor`).
    pub name: String,
    /// What it shows.
    pub class: SurfaceClass,
    /// Metres one repeat covers along the image's width and height.
    pub repeat_m: (f64, f64),
}

/// The loaded photo textures.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PhotoTextures {
    /// In file-name order.
    pub photos: Vec<PhotoTexture>,
    /// Images that could not be classified (file names), not loaded.
    pub unclassified: Vec<String>,
}

impl PhotoTextures {
    /// Reads `dir/textures/sh3d/*.jpg|jpeg|png` in file-name order into `textures`.
    pub fn load(dir: &Path, textures: &mut TextureLibrary) -> Result<Self, PhotoError> {
        let folder = dir.join(SH3D_DIR);
        let missing = || PhotoError::MissingAssets { dir: dir.to_owned() };
        let listing = std::fs::read_dir(&folder).map_err(|_| missing())?;
        let mut files: Vec<PathBuf> = listing
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| {
                let ext = p.extension().map(|x| x.to_string_lossy().to_lowercase());
                ext.is_some_and(|x| ["jpg", "jpeg", "png"].contains(&x.as_str()))
            })
            .collect();
        if files.is_empty() {
            return Err(missing());
        }
        files.sort();
        let catalog = read_texture_catalog(&folder)?;
        let mut out = Self::default();
        for path in files {
            let stem = path.file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned());
            let Some((class, repeat_m)) = classify_texture(&stem, catalog.get(&stem)) else {
                out.unclassified.push(stem);
                continue;
            };
            let mut t = Texture::load(&path)?;
            t.name = format!("sh3d/{stem}");
            out.photos.push(PhotoTexture { texture: textures.push(t), name: stem, class, repeat_m });
        }
        Ok(out)
    }

    /// The textures of `class`.
    pub fn of_class(&self, class: SurfaceClass) -> Vec<&PhotoTexture> {
        self.photos.iter().filter(|p| p.class == class).collect()
    }

    /// `(texture index, class, repeat metres)` of every texture.
    pub fn list(&self) -> Vec<(u32, SurfaceClass, (f64, f64))> {
        self.photos.iter().map(|p| (p.texture, p.class, p.repeat_m)).collect()
    }
}

/// An entry of Sweet Home 3D's texture catalogue.
#[derive(Debug, Clone, PartialEq)]
pub struct CatalogTexture {
    /// Its category (`Floor`, `Wall`, `Sky`).
    pub category: String,
    /// Display name.
    pub name: String,
    /// `(width, height)` in metres.
    pub size_m: (f64, f64),
}

/// Reads `folder/DefaultTexturesCatalog.properties` by image file stem (empty if absent).
pub fn read_texture_catalog(folder: &Path) -> Result<HashMap<String, CatalogTexture>, PhotoError> {
    let path = folder.join(TEXTURE_CATALOG_FILE);
    let bytes = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(HashMap::new()),
        Err(source) => return Err(PhotoError::Io { path, source }),
    };
    let pairs =
        properties::parse(&properties::latin1(&bytes)).map_err(|source| PhotoError::Properties { path, source })?;
    let mut by_index: HashMap<u32, HashMap<&str, &str>> = HashMap::new();
    for (k, v) in &pairs {
        if let Some((key, n)) = k.rsplit_once('#')
            && let Ok(n) = n.parse::<u32>()
        {
            by_index.entry(n).or_default().insert(key, v.as_str());
        }
    }
    let mut out = HashMap::new();
    for keys in by_index.values() {
        let number = |k: &str| keys.get(k).and_then(|v| v.trim().parse::<f64>().ok()).filter(|v| *v > 0.0);
        let (Some(image), Some(w), Some(h)) = (keys.get("image"), number("width"), number("height")) else { continue };
        let stem = Path::new(image.trim()).file_stem().map_or_else(String::new, |s| s.to_string_lossy().into_owned());
        let text = |k: &str| keys.get(k).map_or_else(String::new, |s| s.trim().to_owned());
        let entry = CatalogTexture { category: text("category"), name: text("name"), size_m: (w / 100.0, h / 100.0) };
        out.insert(stem, entry);
    }
    Ok(out)
}

/// Class and size of the texture with file stem `stem`: [`KNOWN`]'s class (else keywords of
/// the stem and catalogue name, else the catalogue category `Floor`/`Wall`/`Sky`), and the
/// catalogue's size (else [`KNOWN`]'s, else [`DEFAULT_REPEAT_M`] square). `None` when nothing
/// says what it shows.
pub fn classify_texture(stem: &str, catalog: Option<&CatalogTexture>) -> Option<(SurfaceClass, (f64, f64))> {
    use SurfaceClass as S;
    let known = KNOWN.iter().find(|(k, _, _)| *k == stem);
    let class = known.map(|k| k.1).or_else(|| {
        let text = format!("{stem} {}", catalog.map_or("", |c| c.name.as_str())).to_lowercase();
        let rules: [(&[&str], S); 9] = [
            (&["sky", "cloud"], S::Sky),
            (&["brick"], S::Brick),
            (&["paving", "cobble"], S::Paving),
            (&["pebble", "gravel"], S::Gravel),
            (&["grass", "lawn"], S::Grass),
            (&["hedge", "leaf", "leaves", "foliage", "boxtree"], S::Foliage),
            (&["wall", "plaster", "roughcast", "marble"], S::Wall),
            (&["stone"], S::Stone),
            (&["floor", "wood", "parquet", "tile"], S::Floor),
        ];
        rules.iter().find(|(ks, _)| ks.iter().any(|k| text.contains(k))).map(|r| r.1).or_else(|| {
            match catalog.map(|c| c.category.to_lowercase()).as_deref() {
                Some("floor") => Some(S::Floor),
                Some("wall") => Some(S::Wall),
                Some("sky") => Some(S::Sky),
                _ => None,
            }
        })
    })?;
    let size = catalog.map(|c| c.size_m).or(known.map(|k| k.2)).unwrap_or((DEFAULT_REPEAT_M, DEFAULT_REPEAT_M));
    Some((class, size))
}

/// `count` square crops of the equirectangular panorama `rgb` (sRGB), alternately from the
/// ground band and the horizon band (see the [module docs](self)), each mirror-tiled to a
/// seamless texture twice the crop's side; the side is a quarter of the panorama's height.
/// Named `NAME/ground-I` and `NAME/horizon-I`. Deterministic in `seed`; empty for a panorama
/// under 8 × 8 pixels.
pub fn crops_from_panorama(name: &str, rgb: &image::RgbImage, count: usize, seed: u64) -> Vec<Texture> {
    let (w, h) = (rgb.width() as usize, rgb.height() as usize);
    if w < 8 || h < 8 {
        return Vec::new();
    }
    let side = (h / 4).min(w);
    let hf = h as f64;
    (0..count)
        .map(|i| {
            let mut rng = Rng::derive(seed, i as u64);
            let ground = i % 2 == 0;
            let (lo, hi) = if ground {
                (0.60 * hf, 0.85 * hf - side as f64)
            } else {
                (0.5 * hf - 0.5 * side as f64 - hf / 8.0, 0.5 * hf - 0.5 * side as f64 + hf / 8.0)
            };
            let y0 = rng.range(lo, hi.max(lo)).round().clamp(0.0, (h - side) as f64) as usize;
            // Equirectangular panoramas wrap in x, so a crop may straddle the seam.
            let x0 = rng.below(w);
            let mut px = Vec::with_capacity(4 * side * side * 3);
            for ty in 0..2 * side {
                // Mirror: rows 0..side as they are, then the same rows backwards.
                let sy = if ty < side { ty } else { 2 * side - 1 - ty };
                for tx in 0..2 * side {
                    let sx = if tx < side { tx } else { 2 * side - 1 - tx };
                    let p = rgb.get_pixel(((x0 + sx) % w) as u32, (y0 + sy) as u32);
                    px.extend_from_slice(&p.0);
                }
            }
            let band = if ground { "ground" } else { "horizon" };
            Texture::from_srgb8(&format!("{name}/{band}-{i}"), (2 * side) as u32, (2 * side) as u32, &px)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write_jpeg(path: &Path, rgb: [u8; 3]) {
        image::RgbImage::from_pixel(8, 8, image::Rgb(rgb)).save(path).unwrap();
    }

    #[test]
    fn textures_are_classified_and_sized_from_the_catalogue() {
        let dir = tempfile::tempdir().unwrap();
        let folder = dir.path().join(SH3D_DIR);
        std::fs::create_dir_all(&folder).unwrap();
        for stem in ["woodenFloor", "smallRedBricks", "grass", "mystery", "redCobbles"] {
            write_jpeg(&folder.join(format!("{stem}.jpg")), [200, 100, 50]);
        }
        // The catalogue overrides the built-in size of woodenFloor and names redCobbles.
        let catalog = "id#1=eTeks#woodenFloor\nimage#1=/com/eteks/textures/woodenFloor.jpg\nwidth#1=50\n\
                       height#1=25\ncategory#1=Floor\n\nimage#2=/x/redCobbles.jpg\nwidth#2=30\nheight#2=30\n";
        std::fs::write(folder.join(TEXTURE_CATALOG_FILE), catalog).unwrap();
        let mut textures = TextureLibrary::default();
        textures.push(Texture::from_srgb8("before", 1, 1, &[0, 0, 0]));
        let photos = PhotoTextures::load(dir.path(), &mut textures).unwrap();
        let list = photos.list();
        assert_eq!(
            list,
            [
                (1, SurfaceClass::Grass, (0.30, 0.30)),
                (2, SurfaceClass::Paving, (0.30, 0.30)),
                (3, SurfaceClass::Brick, (0.362, 0.149)),
                (4, SurfaceClass::Floor, (0.50, 0.25)),
            ]
        );
        assert_eq!(photos.unclassified, ["mystery"]);
        assert_eq!(textures.textures[4].name, "sh3d/woodenFloor");
        assert_eq!(photos.of_class(SurfaceClass::Brick)[0].name, "smallRedBricks");
    }

    #[test]
    fn every_known_texture_has_a_class_and_a_size() {
        for (stem, class, size) in KNOWN {
            assert_eq!(classify_texture(stem, None), Some((class, size)));
        }
    }

    #[test]
    fn a_missing_folder_says_how_to_fetch_it() {
        let dir = tempfile::tempdir().unwrap();
        let e = PhotoTextures::load(dir.path(), &mut TextureLibrary::default()).unwrap_err();
        assert!(e.to_string().contains("scripts/fetch-synth-assets.sh"), "{e}");
        // An image that does not decode names its file.
        let folder = dir.path().join(SH3D_DIR);
        std::fs::create_dir_all(&folder).unwrap();
        std::fs::write(folder.join("grass.jpg"), b"not a jpeg").unwrap();
        let e = PhotoTextures::load(dir.path(), &mut TextureLibrary::default()).unwrap_err();
        assert!(e.to_string().contains("grass.jpg"), "{e}");
    }

    #[test]
    fn panorama_crops_come_from_their_bands_and_repeat_seamlessly() {
        // Sky rows red, the horizon band green, the ground (from 0.58 H) blue; blue also grows
        // with x above the ground, so mirror tiling in x is tested on varying texels.
        let (w, h) = (64u32, 32u32);
        let pano = image::RgbImage::from_fn(w, h, |x, y| {
            let f = y as f64 / h as f64;
            let base = if f < 0.2 {
                [255, 0, 0]
            } else if f < 0.58 {
                [0, 255, 0]
            } else {
                [0, 0, 255]
            };
            image::Rgb([base[0], base[1], base[2].max((x * 3) as u8)])
        });
        let crops = crops_from_panorama("test", &pano, 4, 7);
        assert_eq!(crops.len(), 4);
        assert_eq!(crops[0].name, "test/ground-0");
        assert_eq!(crops[1].name, "test/horizon-1");
        for (i, c) in crops.iter().enumerate() {
            assert_eq!(c.size(), (16, 16));
            let mean = c.mean();
            if i % 2 == 0 {
                assert!(mean[2] > 0.9 && mean[1] < 0.05, "ground crop {i}: {mean:?}");
            } else {
                assert!(mean[0] < 0.01 && mean[1] > 0.3, "horizon crop {i}: {mean:?}");
            }
            // Mirror tiling: texel (x, y) equals texel (2s − 1 − x, y) and (x, 2s − 1 − y).
            let s = 16.0;
            for (x, y) in [(0.5, 0.5), (3.5, 6.5), (7.5, 2.5)] {
                let a = c.sample(x / s, y / s, 0.0);
                assert_eq!(a, c.sample((s - x) / s, y / s, 0.0));
                assert_eq!(a, c.sample(x / s, (s - y) / s, 0.0));
            }
        }
        assert_eq!(crops, crops_from_panorama("test", &pano, 4, 7), "deterministic");
        assert_ne!(crops, crops_from_panorama("test", &pano, 4, 8));
        assert!(crops_from_panorama("tiny", &image::RgbImage::new(4, 4), 3, 1).is_empty());
    }

    #[test]
    fn crops_of_a_bundled_cc0_panorama() {
        // The way a generator gets crops: read the HDR panorama, tone-map it (read_panorama
        // does), take its 8-bit sRGB image.
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/samples/forest.exr");
        let pano = crate::pano::read_panorama(&path, &crate::pano::ReadOptions::default()).unwrap();
        let rgb = crate::pano::srgb8(&pano.image).to_rgb8();
        let crops = crops_from_panorama("forest", &rgb, 6, 1);
        assert_eq!(crops.len(), 6);
        // 512 × 256: 64-pixel crops, mirror-tiled to 128.
        assert!(crops.iter().all(|c| c.size() == (128, 128)));
        let distinct: std::collections::HashSet<String> = crops.iter().map(|c| format!("{:?}", c.mean())).collect();
        assert_eq!(distinct.len(), 6, "crops from different places differ");
    }

    /// Loads the fetched textures when `CYLSTEREO_SYNTH_ASSETS` names the folder and prints them.
    #[test]
    fn real_photo_textures_report() {
        let Some(dir) = std::env::var_os("CYLSTEREO_SYNTH_ASSETS") else { return };
        let mut textures = TextureLibrary::default();
        let photos = PhotoTextures::load(Path::new(&dir), &mut textures).unwrap();
        for p in &photos.photos {
            let (w, h) = textures.textures[p.texture as usize].size();
            println!("  {:>2} {:<20} {:?} {:?} m, {w}×{h} px", p.texture, p.name, p.class, p.repeat_m);
        }
        println!("unclassified: {:?}", photos.unclassified);
        assert_eq!(photos.photos.len(), KNOWN.len());
        for (stem, class, size) in KNOWN {
            let p = photos.photos.iter().find(|p| p.name == stem).unwrap();
            let close = (p.repeat_m.0 - size.0).abs() < 1e-9 && (p.repeat_m.1 - size.1).abs() < 1e-9;
            assert!(p.class == class && close, "{stem}: the catalogue and the built-in table agree");
        }
    }
}
