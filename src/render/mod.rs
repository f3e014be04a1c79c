//! Rendering novel views and stereo output.
//!
//! * [`over_under`], [`side_by_side`], [`anaglyph`], [`psnr`]: eye layouts, red–cyan
//!   anaglyphs and image comparison.
//! * [`raycast`]: exact CPU ray casting of analytic scenes, the ground truth for tests.

mod compose;
pub mod raycast;

pub use compose::{AnaglyphMode, ComposeError, anaglyph, over_under, psnr, side_by_side};
