//! A generated world of any kind — a town, furnished rooms, a park — in the one form the
//! tracer, the lighting and the camera rigs read.
//!
//! Frame as in [`crate::synth`]: metres, X east, **Y down**, Z north. The ground is the plane
//! `Y = 0` ([`Ground::Streets`], [`Ground::Plane`]) or a height field ([`Ground::Terrain`]);
//! everything else is a list of [`Primitive`]s, static or carried by moving [`Actor`]s.

use super::actor::Actor;
use super::light::Lighting;
use super::material::Material;
use super::primitive::{Footprint, Primitive};
use super::road::RoadStyle;
use super::route::StreetGrid;
use super::terrain::Terrain;
use super::texture::TextureLibrary;
use super::trimesh::TriMesh;
use glam::DVec3;
use std::fmt;
use std::str::FromStr;
use std::sync::Arc;

/// The kinds of world `synth --worlds` mixes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WorldKind {
    /// Streets, squares, lanes and arcades, seen from a car or a bicycle.
    Town,
    /// Furnished rooms joined by doors and corridors, walked through with a handheld camera.
    Indoor,
    /// Parks, forest paths and gardens on uneven ground, walked through.
    Nature,
}

impl WorldKind {
    /// Every kind, in manifest order.
    pub const ALL: [WorldKind; 3] = [WorldKind::Town, WorldKind::Indoor, WorldKind::Nature];

    /// Its name on the command line and in the manifest.
    pub fn name(self) -> &'static str {
        match self {
            WorldKind::Town => "town",
            WorldKind::Indoor => "indoor",
            WorldKind::Nature => "nature",
        }
    }
}

impl fmt::Display for WorldKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for WorldKind {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        WorldKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| format!("unknown world kind {s:?} (expected one of: town, indoor, nature)"))
    }
}

/// What is under everything.
#[derive(Debug, Clone)]
pub enum Ground {
    /// The plane `Y = 0` with asphalt, markings and a field outside the town.
    Streets {
        /// Street centrelines.
        grid: StreetGrid,
        /// Colours.
        road: RoadStyle,
    },
    /// The plane `Y = 0` covered by one material (indexed into [`World::materials`]; top-face
    /// coordinates `u = x`, `v = z`).
    Plane {
        /// Material index.
        material: u16,
    },
    /// A height field.
    Terrain(Terrain),
}

impl Ground {
    /// Height of the ground above `Y = 0` at `(x, z)` (m; the ground point is `Y = −height`).
    pub fn height(&self, x: f64, z: f64) -> f64 {
        match self {
            Ground::Terrain(t) => t.height(x, z),
            _ => 0.0,
        }
    }

    /// Upward unit normal of the ground at `(x, z)` (world frame: `y < 0`).
    pub fn normal(&self, x: f64, z: f64) -> DVec3 {
        match self {
            Ground::Terrain(t) => t.normal(x, z),
            _ => DVec3::NEG_Y,
        }
    }
}

/// A path the camera may walk: a polyline of floor points (world frame, `y` = the floor's `Y`
/// there) with every point of the segments at least [`WALK_CLEARANCE`] from any static geometry
/// between 1.0 m and 2.0 m above the floor (the generator guarantees it; [`super::walk`]
/// checks it frame by frame).
pub type WalkPath = Vec<DVec3>;

/// Free space the generators keep around walking paths (m): a hand-held camera's 0.3 m plus
/// the rig's sway and the path's corner cutting.
pub const WALK_CLEARANCE: f64 = 0.5;

/// A generated world.
#[derive(Debug, Clone)]
pub struct World {
    /// Its kind.
    pub kind: WorldKind,
    /// `[x_min, z_min, x_max, z_max]` of its content (m).
    pub extent: Footprint,
    /// Everything that never moves.
    pub statics: Vec<Primitive>,
    /// Moving cars and people.
    pub movers: Vec<Actor>,
    /// Material table indexed by [`Primitive::material`].
    pub materials: Vec<Material>,
    /// Meshes indexed by [`super::primitive::MeshInstance::mesh`].
    pub meshes: Vec<Arc<TriMesh>>,
    /// Photo textures used by the materials (shared between worlds).
    pub textures: Arc<TextureLibrary>,
    /// The ground.
    pub ground: Ground,
    /// Sun, sky, lamps and ambient light.
    pub light: Lighting,
    /// Paths a walking camera may take (indoor and nature worlds; empty for towns, whose
    /// cameras drive along [`World::streets`]).
    pub walks: Vec<WalkPath>,
    /// Tallest point (m above `Y = 0`).
    pub max_height: f64,
    /// Grid cell side (m) of the tracer's acceleration grid: rooms need finer cells than
    /// streets.
    pub cell: f64,
    /// The seed it was made from.
    pub seed: u64,
}

impl World {
    /// The street grid of a town (cars and bicycles drive along it).
    pub fn streets(&self) -> Option<&StreetGrid> {
        match &self.ground {
            Ground::Streets { grid, .. } => Some(grid),
            _ => None,
        }
    }
}
