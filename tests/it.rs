//! All integration tests but `fuzz` (whose global allocator counts memory for itself) in one
//! binary, so the library, burn and wgpu are linked once instead of twenty times. Each module is
//! one file of `tests/`, as it was when each file was its own binary: `cargo test --release --test
//! it NAME::` runs one file's tests.

mod common;

#[path = "architecture.rs"]
mod architecture;
#[path = "batch.rs"]
mod batch;
#[path = "camera_props.rs"]
mod camera_props;
#[path = "cli_errors.rs"]
mod cli_errors;
#[path = "crash_safety.rs"]
mod crash_safety;
#[path = "depth.rs"]
mod depth;
#[path = "eval.rs"]
mod eval;
#[path = "headset_files.rs"]
mod headset_files;
#[path = "large_photos.rs"]
mod large_photos;
#[path = "library.rs"]
mod library;
#[path = "mesh_export.rs"]
mod mesh_export;
#[path = "reliability.rs"]
mod reliability;
#[path = "render_truth.rs"]
mod render_truth;
#[path = "resample.rs"]
mod resample;
#[path = "samples.rs"]
mod samples;
#[path = "stereo_cli.rs"]
mod stereo_cli;
#[path = "synth.rs"]
mod synth;
#[path = "train.rs"]
mod train;
#[path = "video.rs"]
mod video;
#[path = "view_cli.rs"]
mod view_cli;
