//! Dataset folders, as `synth`, `prepare-video` and the test scaffolding write them and
//! `train`, `predict` and `eval` read them: the manifest every dataset starts with
//! ([`manifest`]) and its sample lists ([`split`]).
//!
//! ```text
//! DIR/
//!   dataset.json           the manifest: format, version, camera, crops, frame rate (+ what the
//!                          writer adds: worlds and drives for `synth`, the source for video)
//!   train.txt val.txt …    sample lists: one "<drive dir> <t>" per line (frames t − 1, t, t + 1)
//!   <drive dir>/<crop>/rgb/<t>.png        frames, `<t>` as six digits
//!   <drive dir>/<crop>/depth/<t>.exr      ground-truth depth, when known
//! ```
//!
//! The layout of a synthetic dataset in full (poses, masks, crops) is in [`crate::synth`]'s
//! `dataset` module.

pub mod manifest;
pub mod split;

pub use manifest::{CameraInfo, CropInfo, Format, Header, MANIFEST, ManifestError, write_manifest};
pub use split::{SampleRef, Split, SplitError, read_split, write_split};
