//! Synthetic panoramic driving video with exact ground truth (the paper's CARLA/SYNTHIA role).
//!
//! # World frame
//! Metres; **X east, Y down, Z north** (right-handed; a level camera with identity rotation
//! looks north with the camera frame's X right / Y down / Z forward aligned with the world's).
//! The ground is the plane `Y = 0`, so heights above it are negative `Y`; the origin is the
//! town's south-west corner. Camera poses are camera-to-world ([`crate::camera::Pose`]).
//!
//! # Pipeline
//! [`town`] generates a town from a seed (streets, [`material`]-textured buildings, furniture,
//! [`actor`]s), [`scene`] puts it in a [`grid`] for tracing, [`drive`] simulates the camera's
//! trip along a [`route`] ([`clearance`] keeps traffic from driving through it), [`mod@render`] ray-traces each frame through [`crate::camera::Cylinder`]
//! with ground-truth depth, and [`dataset`] writes everything in the training layout
//! ([`split`] picks the samples, [`crop`] the fields of view, [`manifest`] describes it all). All
//! randomness comes from [`crate::rng`], so a seed gives byte-identical output on any thread count.

pub mod actor;
pub mod assets;
pub mod clearance;
pub mod crop;
pub mod dataset;
pub mod drive;
pub mod effects;
pub mod furniture;
pub mod grid;
pub mod indoor;
pub mod light;
pub mod manifest;
pub mod material;
pub mod nature;
pub mod pattern;
pub mod photos;
pub mod primitive;
pub mod render;
pub mod road;
pub mod route;
pub mod scene;
pub mod shade;
pub mod split;
pub mod terrain;
pub mod texture;
pub mod town;
pub mod trimesh;
pub mod walk;
pub mod world;

pub use assets::Assets;
pub use dataset::{DatasetConfig, DatasetSummary, SynthError, write_dataset, write_dataset_with};
pub use drive::{DriveConfig, DriveSample, Rig, simulate};
pub use manifest::Manifest;
pub use render::{Frame, RenderOptions, render};
pub use scene::{Scene, Snapshot};
pub use town::TownConfig;
pub use world::{Ground, World, WorldKind};
