//! A 360° video → a stereo 360° video (`cylstereo video`): every frame through the photo
//! pipeline ([`crate::pipeline`]) with one loaded network and one renderer, the depth held
//! still over time ([`temporal`]), encoded over-under (left eye on top) with the source's audio
//! and the Spherical Video V2 metadata ([`crate::export::video`]).
//!
//! Per frame `t`: the network's relative depth and the frame's ground-plane scale
//! ([`Converter::depth`]) → [`TemporalFilter`] (smoothed scale, colour-guided blend with the
//! last frame's depth) → the metric mesh (as [`Converter::mesh`], on the grid the network
//! saw) → both ODS eyes ([`Converter::eyes`]) → one over-under frame to the encoder. The
//! network's step of frame `t + 1` runs on its own thread beside the rest of frame `t`. The
//! frames are decoded and encoded by the system `ffmpeg` through pipes, so only a few frames
//! are ever in memory.

pub mod temporal;

pub use temporal::{TemporalFilter, TemporalOptions};

use crate::camera::OdsCamera;
use crate::export::spherical::SphericalLayout;
use crate::export::video::{AudioMode, Codec, EncodeError, EncodeOptions, Preset, VideoWriter};
use crate::mesh::Scale;
use crate::mesh::estimate_scale;
use crate::pano::Panorama;
use crate::pano::ffmpeg::{FfmpegError, FrameReader, Span, VideoInfo, probe_video};
use crate::pipeline::{Converter, Grid, PanoDepth, StereoOptions};
use crate::render::over_under;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// What `cylstereo video` does.
#[derive(Debug, Clone, PartialEq)]
pub struct VideoOptions {
    /// The conversion of each frame. `size` is each eye's; `None`: as wide as the video, at
    /// most [`MAX_EYE_WIDTH`]. The default's mesh budget is a photo's,
    /// [`crate::mesh::DEFAULT_MAX_TRIANGLES`].
    pub stereo: StereoOptions,
    /// How depth and scale are held over time ([`TemporalOptions::off`]: per frame).
    pub temporal: TemporalOptions,
    /// The part of the video to convert.
    pub span: Span,
    /// The output codec.
    pub codec: Codec,
    /// Constant rate factor; `None`: 18 for H.264, 22 for H.265 (each visually lossless).
    pub crf: Option<u8>,
    /// The encoder's speed/size trade-off.
    pub preset: Preset,
    /// Replace an existing output.
    pub force: bool,
}

impl Default for VideoOptions {
    fn default() -> Self {
        Self {
            stereo: StereoOptions::default(),
            temporal: TemporalOptions::default(),
            span: Span::default(),
            codec: Codec::H264,
            crf: None,
            preset: Preset::default(),
            force: false,
        }
    }
}

/// Widest default eye: over-under frames of 4096×4096 are what H.264 level 5.2 decoders and
/// today's standalone headsets play.
pub const MAX_EYE_WIDTH: u32 = 4096;

/// Why a video could not be converted.
#[derive(Debug, thiserror::Error)]
pub enum VideoError {
    /// Reading the input failed.
    #[error(transparent)]
    Decode(#[from] FfmpegError),
    /// Writing the output failed.
    #[error(transparent)]
    Encode(#[from] EncodeError),
    /// A frame could not be converted.
    #[error("{}: frame {frame}: {source}", input.display())]
    Frame {
        /// The video.
        input: PathBuf,
        /// The frame's index in the span.
        frame: u64,
        /// Why (boxed: the crate's error is large).
        #[source]
        source: Box<crate::Error>,
    },
    /// The options cannot make a stereo pair (the eye size, IPD or pole merge).
    #[error("{}: {source}", input.display())]
    Options {
        /// The video.
        input: PathBuf,
        /// Why.
        #[source]
        source: Box<crate::Error>,
    },
    /// The span held no frame.
    #[error("{}: no frames to convert (is --start past the end?)", input.display())]
    Empty {
        /// The video.
        input: PathBuf,
    },
    /// Stopped by the user; nothing was written under the output's name.
    #[error("{}: interrupted after {frames} frames; nothing was written", output.display())]
    Interrupted {
        /// The output.
        output: PathBuf,
        /// Frames converted before.
        frames: u64,
    },
}

/// What a conversion did.
#[derive(Debug, Clone, PartialEq)]
pub struct VideoSummary {
    /// The input as probed.
    pub input: VideoInfo,
    /// Frames converted.
    pub frames: u64,
    /// Each eye's size.
    pub eye: (u32, u32),
    /// Wall time, seconds.
    pub seconds: f64,
}

/// Frames the span of `info` should hold, if the container says (for the progress bar).
pub fn expected_frames(info: &VideoInfo, span: &Span) -> Option<u64> {
    let total = info.frames.map(|n| n as f64).or(info.duration.map(|d| d * info.fps))?;
    let start = span.start.unwrap_or(0.0) * info.fps;
    let left = (total - start).max(0.0);
    let n = span.duration.map_or(left, |d| left.min(d * info.fps));
    Some(n.round() as u64)
}

/// Converts `input` into the stereo video `output` (see the module docs). `progress(done,
/// expected)` is called after each frame; setting `stop` ends the run at the next frame with
/// [`VideoError::Interrupted`], leaving no output.
pub fn convert_video(
    converter: &Converter,
    input: &Path,
    output: &Path,
    opts: &VideoOptions,
    progress: &mut dyn FnMut(u64, Option<u64>),
    stop: &AtomicBool,
) -> Result<VideoSummary, VideoError> {
    let interrupted = |frames| VideoError::Interrupted { output: output.to_owned(), frames };
    let mut frames = 0;
    match run(converter, input, output, opts, progress, stop, &mut frames) {
        Ok(Some(s)) => Ok(s),
        Ok(None) => Err(interrupted(frames)),
        // Whatever failed once the user asked to stop (a closed pipe, say) is the stop.
        Err(_) if stop.load(Ordering::SeqCst) => Err(interrupted(frames)),
        Err(e) => Err(e),
    }
}

/// [`convert_video`]'s work: `Ok(None)` when stopped; `frames` counts the frames done.
fn run(
    converter: &Converter,
    input: &Path,
    output: &Path,
    opts: &VideoOptions,
    progress: &mut dyn FnMut(u64, Option<u64>),
    stop: &AtomicBool,
    frames: &mut u64,
) -> Result<Option<VideoSummary>, VideoError> {
    let started = Instant::now();
    let info = probe_video(input)?;
    let expected = expected_frames(&info, &opts.span);
    let reader = FrameReader::open(input, &info, opts.span)?;
    let eye = opts.stereo.size.unwrap_or_else(|| {
        let w = info.size.0.min(MAX_EYE_WIDTH);
        (w, (w / 2).max(1))
    });
    // The eyes' camera checks the size, IPD and pole merge before the encoder starts.
    let (ipd, (from, to)) = (opts.stereo.ipd, opts.stereo.merge_deg);
    OdsCamera::new(eye.0, eye.1, ipd, from, to)
        .map_err(|e| VideoError::Options { input: input.to_owned(), source: Box::new(e.into()) })?;
    let audio = info.audio.as_deref().map(|c| (input.to_owned(), opts.span, AudioMode::for_codec(c)));
    let crf = opts.crf.unwrap_or(match opts.codec {
        Codec::H264 => 18,
        Codec::H265 => 22,
    });
    let encode = EncodeOptions {
        codec: opts.codec,
        preset: opts.preset,
        crf,
        rate: info.rate.clone(),
        audio,
        layout: SphericalLayout::TopBottom,
        force: opts.force,
    };
    let mut writer = VideoWriter::create(output, (eye.0, eye.1 * 2), encode)?;
    let stereo = StereoOptions { size: Some(eye), ..opts.stereo.clone() };
    // The filter's depth is metric: the mesh takes it as it is.
    let given =
        StereoOptions { scale: crate::mesh::ScaleOptions { scale: Some(1.0), ..stereo.scale }, ..stereo.clone() };
    let mut filter = TemporalFilter::new(opts.temporal);
    // Two stages overlap: a thread decodes frame t + 1 and runs the network on it while this
    // one filters, meshes, renders and encodes frame t. The render's front end is
    // single-threaded on lavapipe, so the network gets the other core.
    let (send, receive) = std::sync::mpsc::sync_channel::<Result<Estimated, VideoError>>(1);
    let completed = std::thread::scope(|scope| -> Result<bool, VideoError> {
        let stereo = &stereo;
        scope.spawn(move || {
            let mut reader = reader;
            let mut frame = 0;
            loop {
                let next = match reader.next_frame() {
                    Ok(Some(pano)) => estimate(converter, pano, stereo).map_err(|source| VideoError::Frame {
                        input: input.to_owned(),
                        frame,
                        source: Box::new(source),
                    }),
                    Ok(None) => return,
                    Err(e) => Err(e.into()),
                };
                frame += 1;
                let failed = next.is_err();
                if stop.load(Ordering::SeqCst) || send.send(next).is_err() || failed {
                    return;
                }
            }
        });
        for next in receive {
            if stop.load(Ordering::SeqCst) {
                return Ok(false);
            }
            let Estimated { grid, depth, scale } = next?;
            let frame = *frames;
            let at =
                |source: crate::Error| VideoError::Frame { input: input.to_owned(), frame, source: Box::new(source) };
            let metric = filter.filter(&grid.geometry().image, &depth, scale.metres_per_unit);
            // At the grid's size, which the mesh step takes as it is.
            let depth = PanoDepth { depth: metric, planes: None, scale: None };
            let scene = grid.mesh(depth, &given).map_err(at)?;
            let [left, right] = converter.eyes(&scene, &given, &mut ()).map_err(at)?;
            let ou = over_under(&left, &right).map_err(|e| at(e.into()))?;
            writer.push(&ou)?;
            *frames += 1;
            progress(*frames, expected);
        }
        Ok(!stop.load(Ordering::SeqCst))
    });
    if !completed? {
        return Ok(None);
    }
    if *frames == 0 {
        return Err(VideoError::Empty { input: input.to_owned() });
    }
    writer.finish()?;
    Ok(Some(VideoSummary { input: info, frames: *frames, eye, seconds: started.elapsed().as_secs_f64() }))
}

/// A decoded frame with the network's depth: what the first stage hands the second.
struct Estimated {
    /// The frame and, when coarser, its mesh grid (the network's input and the filter's guide).
    grid: Grid,
    /// The network's relative depth at the grid's size.
    depth: crate::pano::DepthMap,
    /// The frame's own scale.
    scale: Scale,
}

/// The first stage: the frame's grid, the network's depth on it and the frame's scale.
fn estimate(converter: &Converter, pano: Panorama, stereo: &StereoOptions) -> Result<Estimated, crate::Error> {
    let grid = Grid::new(pano, stereo)?;
    let on = grid.geometry();
    let d = converter.depth(on, stereo)?;
    let scale = match d.scale {
        Some(s) => s,
        None => estimate_scale(&on.camera, &d.depth, &stereo.scale).ok_or(crate::Error::NoDepth)?,
    };
    Ok(Estimated { grid, depth: d.depth, scale })
}
