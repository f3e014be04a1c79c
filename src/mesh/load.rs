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
use crate::pano::{sample_bilinear, srgb_to_linear};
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
}

/// Loads `path` (`.obj`, `.gltf`, `.glb`) as one mesh in the camera frame.
pub fn load_mesh(path: &Path) -> Result<Mesh, LoadError> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let (parts, images) = match ext.as_deref() {
        Some("obj") => load_obj(path)?,
        Some("gltf" | "glb") => load_gltf(path)?,
        _ => return Err(LoadError::Format(path.to_path_buf())),
    };
    merge(path, parts, &images)
}

/// Reads an OBJ with its materials; textures are loaded relative to the OBJ's folder.
fn load_obj(path: &Path) -> Result<(Vec<Part>, Vec<RgbImage>), LoadError> {
    let err = |reason: String| LoadError::Obj { path: path.to_path_buf(), reason };
    let opts = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    let (models, materials) = tobj::load_obj(path, &opts).map_err(|e| err(e.to_string()))?;
    let materials = materials.map_err(|e| err(format!("material library: {e}")))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut images: Vec<RgbImage> = Vec::new();
    let mut image_of: Vec<Option<usize>> = Vec::with_capacity(materials.len());
    for m in &materials {
        image_of.push(match &m.diffuse_texture {
            Some(file) => {
                let tex_path = dir.join(file);
                let img = image::open(&tex_path).map_err(|e| LoadError::Texture {
                    path: path.to_path_buf(),
                    texture: tex_path.display().to_string(),
                    reason: e.to_string(),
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
        parts.push(Part { positions, colors, uvs, texture, indices: m.indices });
    }
    Ok((parts, images))
}

/// Reads a glTF or GLB with its buffers and images, applying the default scene's transforms.
fn load_gltf(path: &Path) -> Result<(Vec<Part>, Vec<RgbImage>), LoadError> {
    let err = |reason: String| LoadError::Gltf { path: path.to_path_buf(), reason };
    let (doc, buffers, gimages) = gltf::import(path).map_err(|e| err(e.to_string()))?;
    let images = gimages
        .iter()
        .enumerate()
        .map(|(i, im)| gltf_image_to_rgb(im).ok_or_else(|| LoadError::Texture {
            path: path.to_path_buf(),
            texture: format!("image {i}"),
            reason: format!("unsupported pixel format {:?}", im.format),
        }))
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
            parts.push(Part { positions, colors, uvs, texture: texture.filter(|_| info.is_some()), indices });
        }
    }
    Ok((parts, images))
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
        .map(|(i, img)| (keep.is_none() && parts.iter().any(|p| p.uvs.is_some() && p.texture == Some(i))).then(|| LinearTexture::new(img)))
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
            (Some(t), Some(tex)) => colors.extend(
                part.colors.iter().zip(t).map(|(c, &uv)| {
                    let s = tex.sample(uv);
                    [c[0] * s[0], c[1] * s[1], c[2] * s[2]]
                }),
            ),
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
