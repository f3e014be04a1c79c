//! Mesh export: glTF 2.0 binary (GLB) and Wavefront OBJ + MTL.
//!
//! This is the only place the camera frame (X right, Y down, Z forward) is converted to glTF's
//! Y-up frame, with [`crate::camera::to_gltf_frame`] = `(X, −Y, −Z)`: a rotation, not a mirror, so
//! the panorama keeps its handedness and a default glTF camera at the origin (looking down −Z)
//! faces the panorama's centre column. OBJ has no defined frame; we write it in the same Y-up frame
//! (what Blender's OBJ importer assumes by default).
//!
//! Stereo images for headsets and photo apps: [`headset`] (player-ready names and JPEGs) with
//! [`xmp`] (Photo Sphere and Cardboard Camera metadata).

mod glb;
pub mod headset;
mod obj;
pub mod spherical;
pub mod video;
pub mod xmp;

pub use glb::{encode_glb, write_glb};
pub use obj::write_obj;

use std::path::PathBuf;

/// Why a mesh could not be exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The mesh has no triangles (everything was cut or had no depth).
    #[error("{}: the mesh has no triangles to export (is the depth all NaN, or the cut too strict?)", path.display())]
    Empty {
        /// Target file.
        path: PathBuf,
    },
    /// Writing the file failed.
    #[error(transparent)]
    Output(#[from] crate::io::OutputError),
}

/// Output format, from the file extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshFormat {
    /// `.glb`
    Glb,
    /// `.obj` (+ `.mtl`, + `.png` texture when textured)
    Obj,
}

impl MeshFormat {
    /// The format for `path`'s extension, if supported.
    pub fn from_path(path: &std::path::Path) -> Option<Self> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "glb" => Some(Self::Glb),
            "obj" => Some(Self::Obj),
            _ => None,
        }
    }
}
