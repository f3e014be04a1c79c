//! GLB writer: one mesh, one unlit material, vertex colours or an embedded PNG texture, and a
//! camera node at the origin. A far layer ([`Mesh::far`]) is the mesh's second primitive, with
//! its own vertex-coloured unlit material and `extras` [`GLTF_EXTRAS`] (which [`crate::mesh::load_mesh`] reads back).
//!
//! Binary layout (each view 4-byte aligned), per primitive: POSITION `f32×3`, then COLOR_0
//! `f32×3` (linear) or TEXCOORD_0 `f32×2` and the PNG, then `u32` indices.

use super::ExportError;
use crate::camera::to_gltf_frame;
use crate::io::write_atomic;
use crate::mesh::Mesh;
use crate::mesh::layer::GLTF_EXTRAS;
use gltf_json as json;
use json::validation::Checked::Valid;
use json::validation::USize64;
use std::path::Path;

/// Vertical field of view of the camera node: a natural view on a phone or monitor.
const CAMERA_YFOV_DEG: f32 = 75.0;
/// Near plane of the camera node in scene units (the mesh is usually metres away).
const CAMERA_ZNEAR: f32 = 0.01;

fn align4(buf: &mut Vec<u8>) {
    while !buf.len().is_multiple_of(4) {
        buf.push(0);
    }
}

/// Appends `bytes` as a new buffer view and returns its index.
fn push_view(
    root: &mut json::Root,
    bin: &mut Vec<u8>,
    bytes: &[u8],
    target: Option<json::buffer::Target>,
) -> json::Index<json::buffer::View> {
    align4(bin);
    let offset = bin.len();
    bin.extend_from_slice(bytes);
    root.push(json::buffer::View {
        buffer: json::Index::new(0),
        byte_length: USize64::from(bytes.len()),
        byte_offset: Some(USize64::from(offset)),
        byte_stride: None,
        name: None,
        target: target.map(Valid),
        extensions: None,
        extras: Default::default(),
    })
}

fn push_accessor(
    root: &mut json::Root,
    view: json::Index<json::buffer::View>,
    count: usize,
    component: json::accessor::ComponentType,
    type_: json::accessor::Type,
    min_max: Option<(Vec<f32>, Vec<f32>)>,
) -> json::Index<json::Accessor> {
    let (min, max) = match min_max {
        Some((lo, hi)) => (Some(json::Value::from(lo)), Some(json::Value::from(hi))),
        None => (None, None),
    };
    root.push(json::Accessor {
        buffer_view: Some(view),
        byte_offset: None,
        count: USize64::from(count),
        component_type: Valid(json::accessor::GenericComponentType(component)),
        extensions: None,
        extras: Default::default(),
        type_: Valid(type_),
        min,
        max,
        name: None,
        normalized: false,
        sparse: None,
    })
}

/// Appends `mesh`'s arrays (and texture) to `bin` and returns its primitive: unlit material,
/// POSITION, COLOR_0 or TEXCOORD_0, indices; `far` names the material and marks the primitive
/// with [`GLTF_EXTRAS`].
fn push_primitive(
    root: &mut json::Root,
    bin: &mut Vec<u8>,
    mesh: &Mesh,
    path: &Path,
    far: bool,
) -> Result<json::mesh::Primitive, ExportError> {
    use json::accessor::{ComponentType, Type};
    let encode = |message: String| crate::io::OutputError::Encode { path: path.to_owned(), message };
    let positions: Vec<[f32; 3]> = mesh.positions.iter().map(|&p| to_gltf_frame(p)).collect();
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for p in &positions {
        for i in 0..3 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
    let array = Some(json::buffer::Target::ArrayBuffer);
    let view = push_view(root, bin, bytemuck::cast_slice(&positions), array);
    let pos =
        push_accessor(root, view, positions.len(), ComponentType::F32, Type::Vec3, Some((lo.to_vec(), hi.to_vec())));
    let mut attributes = std::collections::BTreeMap::new();
    attributes.insert(Valid(json::mesh::Semantic::Positions), pos);

    if let Some(colors) = &mesh.colors {
        let clamped: Vec<[f32; 3]> = colors.iter().map(|c| c.map(|v| v.clamp(0.0, 1.0))).collect();
        let view = push_view(root, bin, bytemuck::cast_slice(&clamped), array);
        let acc = push_accessor(root, view, clamped.len(), ComponentType::F32, Type::Vec3, None);
        attributes.insert(Valid(json::mesh::Semantic::Colors(0)), acc);
    }
    let mut base_color_texture = None;
    if let (Some(uvs), Some(texture)) = (&mesh.uvs, &mesh.texture) {
        let view = push_view(root, bin, bytemuck::cast_slice(uvs), array);
        let acc = push_accessor(root, view, uvs.len(), ComponentType::F32, Type::Vec2, None);
        attributes.insert(Valid(json::mesh::Semantic::TexCoords(0)), acc);

        let mut png = std::io::Cursor::new(Vec::new());
        texture.write_to(&mut png, image::ImageFormat::Png).map_err(|e| encode(e.to_string()))?;
        let view = push_view(root, bin, png.get_ref(), None);
        let image = root.push(json::Image {
            buffer_view: Some(view),
            mime_type: Some(json::image::MimeType("image/png".into())),
            name: Some("panorama".into()),
            uri: None,
            extensions: None,
            extras: Default::default(),
        });
        let sampler = root.push(json::texture::Sampler {
            mag_filter: Some(Valid(json::texture::MagFilter::Linear)),
            min_filter: Some(Valid(json::texture::MinFilter::LinearMipmapLinear)),
            // Longitude repeats (the seam column has u > 1); latitude does not.
            wrap_s: Valid(json::texture::WrappingMode::Repeat),
            wrap_t: Valid(json::texture::WrappingMode::ClampToEdge),
            name: None,
            extensions: None,
            extras: Default::default(),
        });
        let tex = root.push(json::Texture {
            name: None,
            sampler: Some(sampler),
            source: image,
            extensions: None,
            extras: Default::default(),
        });
        base_color_texture =
            Some(json::texture::Info { index: tex, tex_coord: 0, extensions: None, extras: Default::default() });
    }

    let view =
        push_view(root, bin, bytemuck::cast_slice(&mesh.indices), Some(json::buffer::Target::ElementArrayBuffer));
    let indices = push_accessor(root, view, mesh.indices.len(), ComponentType::U32, Type::Scalar, None);

    let material = root.push(json::Material {
        name: Some(if far { "far layer (unlit)" } else { "panorama (unlit)" }.into()),
        // Triangles face the viewer at the origin; from outside the mesh is see-through.
        double_sided: false,
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_texture,
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(1.0),
            ..Default::default()
        },
        extensions: Some(json::extensions::material::Material { unlit: Some(json::extensions::material::Unlit {}) }),
        ..Default::default()
    });
    let extras = if far {
        Some(json::extras::RawValue::from_string(GLTF_EXTRAS.to_owned()).map_err(|e| encode(e.to_string()))?)
    } else {
        None
    };
    Ok(json::mesh::Primitive {
        attributes,
        extensions: None,
        extras,
        indices: Some(indices),
        material: Some(material),
        mode: Valid(json::mesh::Mode::Triangles),
        targets: None,
    })
}

/// Encodes `mesh` as GLB bytes, its far layer ([`Mesh::far`]) as a second primitive; `path`
/// only names the file in errors.
pub fn encode_glb(mesh: &Mesh, path: &Path) -> Result<Vec<u8>, ExportError> {
    if mesh.indices.is_empty() || mesh.positions.is_empty() {
        return Err(ExportError::Empty { path: path.to_owned() });
    }
    let mut root = json::Root {
        asset: json::Asset {
            generator: Some(format!("cylstereo {}", env!("CARGO_PKG_VERSION"))),
            ..Default::default()
        },
        ..Default::default()
    };
    let far = mesh.far.as_deref();
    let vertices = mesh.positions.len() + far.map_or(0, |f| f.positions.len());
    let indices = mesh.indices.len() + far.map_or(0, |f| f.indices.len());
    let mut bin = Vec::with_capacity(vertices * 24 + indices * 4);
    let mut primitives = vec![push_primitive(&mut root, &mut bin, mesh, path, false)?];
    if let Some(far) = far.filter(|f| !f.indices.is_empty()) {
        primitives.push(push_primitive(&mut root, &mut bin, far, path, true)?);
    }
    root.extensions_used.push("KHR_materials_unlit".into());

    let gmesh = root.push(json::Mesh {
        extensions: None,
        extras: Default::default(),
        name: Some("panorama".into()),
        primitives,
        weights: None,
    });
    let camera = root.push(json::Camera {
        name: Some("viewer".into()),
        orthographic: None,
        perspective: Some(json::camera::Perspective {
            aspect_ratio: None,
            yfov: CAMERA_YFOV_DEG.to_radians(),
            zfar: None,
            znear: CAMERA_ZNEAR,
            extensions: None,
            extras: Default::default(),
        }),
        type_: Valid(json::camera::Type::Perspective),
        extensions: None,
        extras: Default::default(),
    });
    let mesh_node = root.push(json::Node { mesh: Some(gmesh), name: Some("panorama".into()), ..Default::default() });
    let camera_node = root.push(json::Node { camera: Some(camera), name: Some("viewer".into()), ..Default::default() });
    let scene = root.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: Some("cylstereo".into()),
        nodes: vec![mesh_node, camera_node],
    });
    root.scene = Some(scene);

    align4(&mut bin);
    root.push(json::Buffer {
        byte_length: USize64::from(bin.len()),
        name: None,
        uri: None,
        extensions: None,
        extras: Default::default(),
    });
    let json_bytes = json::serialize::to_vec(&root)
        .map_err(|e| crate::io::OutputError::Encode { path: path.to_owned(), message: e.to_string() })?;
    let glb = gltf::binary::Glb {
        header: gltf::binary::Header { magic: *b"glTF", version: 2, length: 0 },
        json: json_bytes.into(),
        bin: Some(bin.into()),
    };
    glb.to_vec().map_err(|e| crate::io::OutputError::Encode { path: path.to_owned(), message: e.to_string() }.into())
}

/// Writes `mesh` to `path` as GLB (atomically; `force` allows overwriting).
pub fn write_glb(path: &Path, mesh: &Mesh, force: bool) -> Result<(), ExportError> {
    let bytes = encode_glb(mesh, path)?;
    write_atomic(path, force, |w| w.write_all(&bytes).map_err(|e| e.to_string()))?;
    Ok(())
}
