//! Loading arbitrary scenes as a [`Mesh`]: OBJ (+MTL) through `tobj`, glTF/GLB through `gltf`.
//!
//! Both formats are Y-up with −Z forward (glTF's frame, and what Blender and our own
//! exporters write); positions are converted to the camera frame (X right, Y down, Z forward)
//! by [`from_gltf_frame`], so the viewer sits at the file's origin looking along its −Z.
//! glTF node transforms of the default scene are applied.
//!
//! Colour, unlit: glTF `COLOR_0` × base-colour factor, or the base-colour texture with
//! `TEXCOORD_0`; OBJ vertex colours (`v x y z r g b`, sRGB) × `Kd`, or `map_Kd`. A [`Mesh`]
//! holds one texture: when all textured primitives share one image it is kept as a texture;
//! otherwise every vertex takes the colour of its texture at its UV (a per-vertex bake).

use super::Mesh;
use crate::camera::from_gltf_frame;
use crate::pano::{damaged, decode_jpeg_strict, is_jpeg, open_image_strict, sample_bilinear, srgb_to_linear};
use glam::{Mat4, Vec3};
use image::RgbImage;
use std::path::{Path, PathBuf};

/// Why a scene file could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The extension is not `.obj`, `.gltf` or `.glb`.
    #[error("{0}: unknown scene format (use .obj, .gltf or .glb)")]
    Format(PathBuf),
    /// The OBJ or its MTL could not be parsed.
    #[error("{path}: not a readable OBJ: {reason}")]
    Obj {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        reason: String,
    },
    /// The glTF could not be parsed or its buffers/images loaded.
    #[error("{path}: not a readable glTF: {reason}")]
    Gltf {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        reason: String,
    },
    /// A texture referenced by the file could not be read.
    #[error("{path}: texture {texture}: {reason}")]
    Texture {
        /// The scene file.
        path: PathBuf,
        /// The texture file or image index.
        texture: String,
        /// What went wrong.
        reason: String,
    },
    /// The file holds no triangles.
    #[error("{0}: no triangles to render")]
    Empty(PathBuf),
    /// An index points past the vertices, or a position is not finite.
    #[error("{path}: {reason}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

/// One primitive as loaded, before merging: camera-frame positions, linear colours, UVs and
/// the index of its texture in the file's image list.
struct Part {
    positions: Vec<[f32; 3]>,
    colors: Vec<[f32; 3]>,
    uvs: Option<Vec<[f32; 2]>>,
    texture: Option<usize>,
    indices: Vec<u32>,
    /// Marked as the far layer ([`super::layer::GLTF_EXTRAS`]).
    far: bool,
}

/// Loads `path` (`.obj`, `.gltf`, `.glb`) as one mesh in the camera frame; glTF primitives
/// marked as a far layer (as our GLB export writes [`Mesh::far`]) become its far layer.
pub fn load_mesh(path: &Path) -> Result<Mesh, LoadError> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let (parts, images) = match ext.as_deref() {
        Some("obj") => load_obj(path)?,
        Some("gltf" | "glb") => load_gltf(path)?,
        _ => return Err(LoadError::Format(path.to_path_buf())),
    };
    let (far, near): (Vec<Part>, Vec<Part>) = parts.into_iter().partition(|p| p.far);
    let mut mesh = merge(path, near, &images)?;
    if far.iter().any(|p| !p.indices.is_empty()) {
        mesh.far = Some(Box::new(merge(path, far, &images)?));
    }
    Ok(mesh)
}

/// Reads an OBJ with its materials; textures are loaded relative to the OBJ's folder.
fn load_obj(path: &Path) -> Result<(Vec<Part>, Vec<RgbImage>), LoadError> {
    let err = |reason: String| LoadError::Obj { path: path.to_path_buf(), reason };
    let opts = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    let file = std::fs::File::open(path).map_err(|e| err(e.to_string()))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let (models, materials) =
        tobj::load_obj_buf(&mut std::io::BufReader::new(file), &opts, |mtl| load_mtl_checked(&dir.join(mtl)))
            .map_err(|e| err(e.to_string()))?;
    let materials = materials.map_err(|e| err(format!("material library: {e}")))?;
    let mut images: Vec<RgbImage> = Vec::new();
    let mut image_of: Vec<Option<usize>> = Vec::with_capacity(materials.len());
    for m in &materials {
        image_of.push(match &m.diffuse_texture {
            Some(file) => {
                let tex_path = dir.join(file);
                let img = open_image_strict(&tex_path).map_err(|reason| LoadError::Texture {
                    path: path.to_path_buf(),
                    texture: tex_path.display().to_string(),
                    reason,
                })?;
                images.push(img.to_rgb8());
                Some(images.len() - 1)
            }
            None => None,
        });
    }
    let mut parts = Vec::with_capacity(models.len());
    for model in models {
        let m = model.mesh;
        let material = m.material_id.and_then(|i| materials.get(i));
        let kd = material.and_then(|mat| mat.diffuse).unwrap_or([1.0; 3]);
        let texture = m.material_id.and_then(|i| image_of.get(i).copied().flatten());
        let n = m.positions.len() / 3;
        let positions = m.positions.chunks_exact(3).map(|p| from_gltf_frame([p[0], p[1], p[2]])).collect();
        let colors = (0..n)
            .map(|i| {
                let c = m.vertex_color.get(3 * i..3 * i + 3).map_or([1.0; 3], |c| [c[0], c[1], c[2]]);
                [0, 1, 2].map(|k| srgb_to_linear(c[k]) * kd[k])
            })
            .collect();
        // OBJ's v runs up from the image's bottom; glTF's (and ours) runs down from the top.
        let uvs = (texture.is_some() && m.texcoords.len() == 2 * n)
            .then(|| m.texcoords.chunks_exact(2).map(|t| [t[0], 1.0 - t[1]]).collect());
        parts.push(Part { positions, colors, uvs, texture, indices: m.indices, far: false });
    }
    Ok((parts, images))
}

/// Reads an MTL file for tobj, refusing a colour statement (`Ka`, `Kd`, `Ks`, `Ke`) with fewer
/// than three values first: tobj 4.0.5 unwraps those and panics (found by tests/fuzz.rs).
fn load_mtl_checked(path: &Path) -> tobj::MTLLoadResult {
    let bytes = std::fs::read(path).map_err(|_| tobj::LoadError::OpenFileFailed)?;
    for line in String::from_utf8_lossy(&bytes).lines() {
        let mut words = line.split_whitespace();
        if matches!(words.next(), Some("Ka" | "Kd" | "Ks" | "Ke")) && words.count() < 3 {
            return Err(tobj::LoadError::MaterialParseError);
        }
    }
    tobj::load_mtl_buf(&mut bytes.as_slice())
}

/// Reads a glTF or GLB with its buffers and images, applying the default scene's transforms.
fn load_gltf(path: &Path) -> Result<(Vec<Part>, Vec<RgbImage>), LoadError> {
    let err = |reason: String| LoadError::Gltf { path: path.to_path_buf(), reason };
    let bytes = std::fs::read(path).map_err(|e| err(e.to_string()))?;
    let gltf::Gltf { document, blob } =
        gltf::Gltf::from_slice_without_validation(&bytes).map_err(|e| err(e.to_string()))?;
    let json = document.into_json();
    check_position_accessors(&json).map_err(err)?;
    let doc = gltf::Document::from_json(json).map_err(|e| err(e.to_string()))?;
    let base = path.parent().unwrap_or(Path::new("."));
    let buffers = gltf::import_buffers(&doc, Some(base), blob).map_err(|e| err(e.to_string()))?;
    check_buffer_views(&doc, &buffers).map_err(err)?;
    check_gltf_jpegs(path, &doc, base, &buffers)?;
    let gimages = gltf::import_images(&doc, Some(base), &buffers).map_err(|e| err(e.to_string()))?;
    let images = gimages
        .iter()
        .enumerate()
        .map(|(i, im)| {
            gltf_image_to_rgb(im).ok_or_else(|| LoadError::Texture {
                path: path.to_path_buf(),
                texture: format!("image {i}"),
                reason: format!("unsupported pixel format {:?}", im.format),
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let scene = doc.default_scene().or_else(|| doc.scenes().next()).ok_or_else(|| err("no scene".into()))?;
    let mut parts = Vec::new();
    let mut stack: Vec<(gltf::Node, Mat4)> = scene.nodes().map(|n| (n, Mat4::IDENTITY)).collect();
    while let Some((node, parent)) = stack.pop() {
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        for child in node.children() {
            stack.push((child, world));
        }
        let Some(mesh) = node.mesh() else { continue };
        for prim in mesh.primitives() {
            if prim.mode() != gltf::mesh::Mode::Triangles {
                continue;
            }
            check_read_accessors(&prim)
                .map_err(|e| err(format!("mesh {} primitive {}: {e}", mesh.index(), prim.index())))?;
            let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
            let Some(pos) = reader.read_positions() else { continue };
            let positions: Vec<[f32; 3]> =
                pos.map(|p| from_gltf_frame(world.transform_point3(Vec3::from(p)).to_array())).collect();
            let n = positions.len();
            let pbr = prim.material().pbr_metallic_roughness();
            let factor = pbr.base_color_factor();
            let base: Vec<[f32; 3]> = match reader.read_colors(0) {
                Some(c) => c.into_rgb_f32().collect(),
                None => vec![[1.0; 3]; n],
            };
            let colors = base.iter().map(|c| [0, 1, 2].map(|k| c[k] * factor[k])).collect();
            let info = pbr.base_color_texture();
            let texture = info.as_ref().map(|t| t.texture().source().index());
            let uvs = match (&info, texture) {
                (Some(t), Some(_)) => reader.read_tex_coords(t.tex_coord()).map(|u| u.into_f32().collect()),
                _ => None,
            };
            let indices = match reader.read_indices() {
                Some(i) => i.into_u32().collect(),
                None => (0..n as u32).collect(),
            };
            let far = prim.extras().as_ref().is_some_and(|e| e.get() == super::layer::GLTF_EXTRAS);
            parts.push(Part { positions, colors, uvs, texture: texture.filter(|_| info.is_some()), indices, far });
        }
    }
    Ok((parts, images))
}

/// Checks that every primitive's `POSITION` accessor exists, which gltf-json 1.4.1's validator
/// assumes (it indexes the accessor list unchecked and panics; found by tests/fuzz.rs).
fn check_position_accessors(json: &gltf::json::Root) -> Result<(), String> {
    use gltf::json::validation::Checked;
    for (m, mesh) in json.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let pos = prim.attributes.get(&Checked::Valid(gltf::json::mesh::Semantic::Positions));
            if let Some(index) = pos.filter(|i| i.value() >= json.accessors.len()) {
                return Err(format!(
                    "mesh {m} primitive {p}: POSITION accessor {} does not exist ({} accessors)",
                    index.value(),
                    json.accessors.len()
                ));
            }
        }
    }
    Ok(())
}

/// Checks that every buffer view lies inside its buffer's data, which `gltf::import_images`
/// assumes for images (it slices unchecked and panics; found by tests/fuzz.rs).
fn check_buffer_views(doc: &gltf::Document, buffers: &[gltf::buffer::Data]) -> Result<(), String> {
    for view in doc.views() {
        let (start, len) = (view.offset(), view.length());
        let data = buffers.get(view.buffer().index()).map_or(0, |b| b.0.len());
        if start.checked_add(len).is_none_or(|end| end > data) {
            return Err(format!(
                "buffer view {} (bytes {start}..{start}+{len}) lies outside its {data}-byte buffer",
                view.index()
            ));
        }
    }
    Ok(())
}

/// Checks the accessors the loader reads from `prim` (POSITION, COLOR_0, the base-colour
/// texture's TEXCOORD set, indices): a component type and shape glTF 2.0 allows for them, at
/// least one element, and a byte stride no shorter than one element. gltf 1.4.1's reader hits
/// `unreachable!` on other component types and an assertion on short strides (found by
/// tests/fuzz.rs).
fn check_read_accessors(prim: &gltf::Primitive) -> Result<(), String> {
    use gltf::accessor::{DataType as T, Dimensions as D};
    use gltf::mesh::Semantic;
    let texcoord = prim.material().pbr_metallic_roughness().base_color_texture().map(|t| t.tex_coord());
    let read = [
        ("POSITION", prim.get(&Semantic::Positions), &[T::F32][..], &[D::Vec3][..]),
        ("COLOR_0", prim.get(&Semantic::Colors(0)), &[T::U8, T::U16, T::F32], &[D::Vec3, D::Vec4]),
        (
            "TEXCOORD",
            texcoord.and_then(|set| prim.get(&Semantic::TexCoords(set))),
            &[T::U8, T::U16, T::F32],
            &[D::Vec2],
        ),
        ("indices", prim.indices(), &[T::U8, T::U16, T::U32], &[D::Scalar]),
    ];
    for (what, accessor, types, dims) in read {
        let Some(a) = accessor else { continue };
        let (t, d) = (a.data_type(), a.dimensions());
        if !types.contains(&t) || !dims.contains(&d) {
            return Err(format!("{what} accessor {} is {t:?} {d:?}, which glTF does not allow there", a.index()));
        }
        if a.count() == 0 {
            return Err(format!("{what} accessor {} has no elements", a.index()));
        }
        let element = t.size() * d.multiplicity();
        if let Some(stride) = a.view().and_then(|v| v.stride()).filter(|&s| s < element) {
            return Err(format!(
                "{what} accessor {}: byte stride {stride} is shorter than its {element}-byte elements",
                a.index()
            ));
        }
    }
    Ok(())
}

/// Refuses damaged JPEG images of a glTF (in a buffer view or a file beside it): `gltf` decodes
/// them leniently, filling a truncated one with grey. Data URIs are left to `gltf`'s decoder.
/// First checks each image names a source the way `gltf::Image::source` expects: a buffer view
/// with a MIME type, or a URI. gltf 1.4.1 does not validate that and unwraps (found by
/// tests/fuzz.rs).
fn check_gltf_jpegs(
    path: &Path,
    doc: &gltf::Document,
    base: &Path,
    buffers: &[gltf::buffer::Data],
) -> Result<(), LoadError> {
    for (i, image) in doc.as_json().images.iter().enumerate() {
        let sound = match &image.buffer_view {
            Some(view) => image.mime_type.is_some() && view.value() < doc.views().len(),
            None => image.uri.is_some(),
        };
        if !sound {
            return Err(LoadError::Gltf {
                path: path.to_path_buf(),
                reason: format!("image {i} needs a bufferView with a mimeType, or a uri"),
            });
        }
    }
    for image in doc.images() {
        let bytes = match image.source() {
            gltf::image::Source::View { view, .. } => buffers
                .get(view.buffer().index())
                .and_then(|b| b.0.get(view.offset()..view.offset().saturating_add(view.length())))
                .map(<[u8]>::to_vec),
            gltf::image::Source::Uri { uri, .. } if !uri.starts_with("data:") => std::fs::read(base.join(uri)).ok(),
            gltf::image::Source::Uri { .. } => None,
        };
        if let Some(bytes) = bytes.filter(|b| is_jpeg(b)) {
            decode_jpeg_strict(&bytes).map_err(|problem| LoadError::Texture {
                path: path.to_path_buf(),
                texture: format!("image {}", image.index()),
                reason: damaged(problem),
            })?;
        }
    }
    Ok(())
}

/// An sRGB 8-bit RGB copy of a decoded glTF image (8-bit formats only).
fn gltf_image_to_rgb(im: &gltf::image::Data) -> Option<RgbImage> {
    use gltf::image::Format;
    let channels = match im.format {
        Format::R8 => 1,
        Format::R8G8 => 2,
        Format::R8G8B8 => 3,
        Format::R8G8B8A8 => 4,
        _ => return None,
    };
    let px = im.pixels.chunks_exact(channels);
    let rgb: Vec<u8> = px
        .flat_map(|p| match channels {
            1 | 2 => [p[0]; 3],
            _ => [p[0], p[1], p[2]],
        })
        .collect();
    RgbImage::from_raw(im.width, im.height, rgb)
}

/// A texture decoded to linear RGB `f32`, for baking per-vertex colours.
struct LinearTexture {
    width: u32,
    height: u32,
    data: Vec<f32>,
}

impl LinearTexture {
    fn new(img: &RgbImage) -> Self {
        let data = img.as_raw().iter().map(|&c| srgb_to_linear(f32::from(c) / 255.0)).collect();
        Self { width: img.width(), height: img.height(), data }
    }

    /// Bilinear linear-RGB lookup at `uv` (u wraps, v clamps; texel centres at `(i + ½)/size`).
    fn sample(&self, uv: [f32; 2]) -> [f32; 3] {
        let x = f64::from(uv[0]) * f64::from(self.width) - 0.5;
        let y = f64::from(uv[1]) * f64::from(self.height) - 0.5;
        sample_bilinear::<3>(&self.data, self.width, self.height, x, y)
    }
}

/// Concatenates `parts` into one mesh, checking indices and positions.
fn merge(path: &Path, parts: Vec<Part>, images: &[RgbImage]) -> Result<Mesh, LoadError> {
    let invalid = |reason: String| LoadError::Invalid { path: path.to_path_buf(), reason };
    let textures: std::collections::BTreeSet<usize> =
        parts.iter().filter(|p| p.uvs.is_some()).filter_map(|p| p.texture).collect();
    // One shared texture is kept as a texture (only if every part uses it); else bake.
    let keep = match (textures.len(), parts.iter().all(|p| p.uvs.is_some())) {
        (1, true) => textures.first().copied(),
        _ => None,
    };
    // Baking needs each texture in linear light; decode each one once.
    let linear: Vec<Option<LinearTexture>> = images
        .iter()
        .enumerate()
        .map(|(i, img)| {
            (keep.is_none() && parts.iter().any(|p| p.uvs.is_some() && p.texture == Some(i)))
                .then(|| LinearTexture::new(img))
        })
        .collect();
    let mut mesh = Mesh { colors: Some(Vec::new()), ..Default::default() };
    let mut uvs = Vec::new();
    for part in parts {
        let base = mesh.positions.len() as u32;
        let n = part.positions.len();
        if let Some(&bad) = part.indices.iter().find(|&&i| i as usize >= n) {
            return Err(invalid(format!("index {bad} points past the {n} vertices of its primitive")));
        }
        if part.positions.iter().flatten().any(|v| !v.is_finite()) {
            return Err(invalid("a vertex position is not finite".into()));
        }
        let colors = mesh.colors.as_mut().expect("set above");
        match (&part.uvs, part.texture.and_then(|t| linear.get(t)).and_then(Option::as_ref)) {
            (Some(t), Some(tex)) => colors.extend(part.colors.iter().zip(t).map(|(c, &uv)| {
                let s = tex.sample(uv);
                [c[0] * s[0], c[1] * s[1], c[2] * s[2]]
            })),
            _ => colors.extend(&part.colors),
        }
        if keep.is_some() {
            uvs.extend(part.uvs.as_deref().unwrap_or(&[]));
        }
        mesh.positions.extend(part.positions);
        mesh.indices.extend(part.indices.chunks_exact(3).flatten().map(|i| i + base));
    }
    if mesh.indices.is_empty() {
        return Err(LoadError::Empty(path.to_path_buf()));
    }
    if let Some(t) = keep {
        mesh.uvs = Some(uvs);
        mesh.texture = images.get(t).cloned();
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texture_lookup_wraps_in_u_and_clamps_in_v() {
        let img = RgbImage::from_fn(4, 2, |x, _| image::Rgb([if x == 0 { 255 } else { 0 }, 0, 0]));
        // u = 0 sits between the last and the first column: half red.
        let tex = LinearTexture::new(&img);
        let c = tex.sample([0.0, 0.5]);
        assert!((c[0] - 0.5).abs() < 1e-6, "{c:?}");
        // v beyond the image clamps to the edge row.
        assert_eq!(tex.sample([0.125, 3.0]), [1.0, 0.0, 0.0]);
    }

    #[test]
    fn unknown_extension_is_an_error() {
        assert!(matches!(load_mesh(Path::new("scene.ply")), Err(LoadError::Format(_))));
    }
}
