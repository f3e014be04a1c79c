//! Wavefront OBJ writer.
//!
//! Positions are written in glTF's Y-up frame (see the module docs). Vertex-coloured meshes use
//! the common `v x y z r g b` extension with **sRGB-encoded** colours (what Blender, MeshLab and
//! tobj users expect to see); textured meshes write `vt u v` (OBJ's `v` points up, so
//! `v_obj = 1 − v_gltf`), a `.mtl` beside the `.obj` and the texture as a `.png`.

use super::ExportError;
use crate::camera::to_gltf_frame;
use crate::io::write_atomic;
use crate::mesh::Mesh;
use crate::pano::linear_to_srgb;
use std::io::Write;
use std::path::Path;

/// Writes `mesh` to `path` as OBJ (plus `.mtl` and `.png` beside it when textured). Each file is
/// written atomically; if a later file fails, the earlier ones are removed again. The far layer
/// ([`Mesh::far`]) is not written: OBJ has no way to mark it (GLB does).
pub fn write_obj(path: &Path, mesh: &Mesh, force: bool) -> Result<(), ExportError> {
    if mesh.indices.is_empty() || mesh.positions.is_empty() {
        return Err(ExportError::Empty { path: path.to_owned() });
    }
    let textured = mesh.uvs.is_some() && mesh.texture.is_some();
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("mesh").to_owned();
    let mtl_path = path.with_extension("mtl");
    let png_path = path.with_extension("png");
    let mut written = Vec::new();
    let result = (|| -> Result<(), ExportError> {
        if textured {
            let tex = mesh.texture.as_ref().expect("checked above");
            crate::pano::write_png(&png_path, force, &image::DynamicImage::ImageRgb8(tex.clone()))?;
            written.push(png_path.clone());
            write_atomic(&mtl_path, force, |w| {
                write!(
                    w,
                    "# cylstereo material: unlit panorama texture\nnewmtl panorama\nKa 0 0 0\nKd 1 1 1\nKs 0 0 0\nillum 0\nmap_Kd {stem}.png\n"
                )
                .map_err(|e| e.to_string())
            })?;
            written.push(mtl_path.clone());
        }
        write_atomic(path, force, |w| write_body(w, mesh, textured, &stem).map_err(|e| e.to_string()))?;
        Ok(())
    })();
    if result.is_err() {
        for p in written {
            // Best effort: the primary error is what the user needs to see.
            let _ = std::fs::remove_file(p);
        }
    }
    result
}

fn write_body(w: &mut dyn Write, mesh: &Mesh, textured: bool, stem: &str) -> std::io::Result<()> {
    writeln!(w, "# cylstereo {} panorama mesh, Y-up frame", env!("CARGO_PKG_VERSION"))?;
    if textured {
        writeln!(w, "mtllib {stem}.mtl")?;
    }
    let colors = mesh.colors.as_ref().filter(|_| !textured);
    for (i, &p) in mesh.positions.iter().enumerate() {
        let [x, y, z] = to_gltf_frame(p);
        match colors {
            Some(c) => {
                let [r, g, b] = c[i].map(linear_to_srgb);
                writeln!(w, "v {x} {y} {z} {r:.4} {g:.4} {b:.4}")?;
            }
            None => writeln!(w, "v {x} {y} {z}")?,
        }
    }
    if let (true, Some(uvs)) = (textured, &mesh.uvs) {
        for [u, v] in uvs {
            writeln!(w, "vt {u} {}", 1.0 - v)?;
        }
        writeln!(w, "usemtl panorama")?;
    }
    for t in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [t[0] + 1, t[1] + 1, t[2] + 1];
        if textured {
            writeln!(w, "f {a}/{a} {b}/{b} {c}/{c}")?;
        } else {
            writeln!(w, "f {a} {b} {c}")?;
        }
    }
    Ok(())
}
