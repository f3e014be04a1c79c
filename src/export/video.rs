//! Stereo 360° video files: frames encoded by the system `ffmpeg` (H.264 or H.265 in MP4, the
//! audio of the source copied), then the Spherical Video V2 boxes added ([`super::spherical`]),
//! written atomically: the encoder fills a temporary file beside the output, which replaces the
//! output only when complete, so an interrupted run leaves no partial file under its name.

use super::spherical::{SphericalError, SphericalLayout, inject_spherical};
use crate::io::{OutputError, temp_beside, write_atomic};
use crate::pano::ffmpeg::{FfmpegError, Span, finish, spawn};
use image::RgbImage;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Stdio};

/// The video codec.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Codec {
    /// H.264 (libx264): every player and headset decodes it, up to 4096 pixels a side on most.
    H264,
    /// H.265 (libx265, tagged `hvc1` as Apple's and Meta's players expect): half the bit rate
    /// for the same quality, frames up to 8192 pixels a side.
    H265,
}

/// The encoder's speed/size trade-off: x264's and x265's `-preset`, fastest first. At the same
/// CRF a slower preset gives a smaller file of about the same quality; it does not change the
/// quality the CRF asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Preset {
    /// `ultrafast`.
    Ultrafast,
    /// `superfast`.
    Superfast,
    /// `veryfast`.
    Veryfast,
    /// `faster`: the default. On the 2-core machine it takes half `medium`'s CPU time for a
    /// 2048×2048 frame (0.22 against 0.44 CPU-seconds), time the conversion itself needs
    /// (`docs/video.md`).
    #[default]
    Faster,
    /// `fast`.
    Fast,
    /// `medium`: ffmpeg's own default.
    Medium,
    /// `slow`.
    Slow,
    /// `slower`.
    Slower,
    /// `veryslow`.
    Veryslow,
}

impl Preset {
    /// Every preset, fastest first.
    pub const ALL: [Self; 9] = [
        Self::Ultrafast,
        Self::Superfast,
        Self::Veryfast,
        Self::Faster,
        Self::Fast,
        Self::Medium,
        Self::Slow,
        Self::Slower,
        Self::Veryslow,
    ];

    /// The preset named `name` (x264's names), if there is one.
    ///
    /// ```
    /// use cylstereo::export::video::Preset;
    /// assert_eq!(Preset::from_name("veryfast"), Some(Preset::Veryfast));
    /// assert_eq!(Preset::from_name("quick"), None);
    /// assert!(Preset::ALL.iter().all(|p| Preset::from_name(p.name()) == Some(*p)));
    /// ```
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The name x264 and x265 know it by.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ultrafast => "ultrafast",
            Self::Superfast => "superfast",
            Self::Veryfast => "veryfast",
            Self::Faster => "faster",
            Self::Fast => "fast",
            Self::Medium => "medium",
            Self::Slow => "slow",
            Self::Slower => "slower",
            Self::Veryslow => "veryslow",
        }
    }
}

/// How to encode.
#[derive(Debug, Clone, PartialEq)]
pub struct EncodeOptions {
    /// The codec.
    pub codec: Codec,
    /// The encoder preset.
    pub preset: Preset,
    /// Constant rate factor: 0 lossless … 51 worst; 18 (H.264) is visually lossless.
    pub crf: u8,
    /// The frame rate as ffmpeg writes it (`30`, `30000/1001`).
    pub rate: String,
    /// The file whose first audio stream is copied, and the span of it the video covers.
    pub audio: Option<(PathBuf, Span, AudioMode)>,
    /// How the eyes share a frame (written in the spherical metadata).
    pub layout: SphericalLayout,
    /// Replace an existing output.
    pub force: bool,
}

/// What happens to the source's audio.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AudioMode {
    /// Copied as it is (the codec fits MP4).
    Copy,
    /// Re-encoded to AAC (a codec MP4 does not take, e.g. PCM).
    Aac,
}

impl AudioMode {
    /// Copy for the audio codecs MP4 holds, AAC for the rest.
    pub fn for_codec(codec: &str) -> Self {
        match codec {
            "aac" | "mp3" | "ac3" | "eac3" | "opus" | "alac" | "flac" => Self::Copy,
            _ => Self::Aac,
        }
    }
}

/// Why a video could not be written.
#[derive(Debug, thiserror::Error)]
pub enum EncodeError {
    /// ffmpeg failed.
    #[error(transparent)]
    Ffmpeg(#[from] FfmpegError),
    /// The metadata could not be added.
    #[error(transparent)]
    Spherical(#[from] SphericalError),
    /// The output could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A frame of another size than the first.
    #[error("{}: frame {index} is {got:?}, the video is {want:?}", path.display())]
    FrameSize {
        /// The output.
        path: PathBuf,
        /// The frame's index.
        index: u64,
        /// Its size.
        got: (u32, u32),
        /// The video's.
        want: (u32, u32),
    },
}

/// A video being encoded: [`VideoWriter::push`] frames, then [`VideoWriter::finish`]. Dropped
/// unfinished, it stops the encoder and removes the temporary file.
#[derive(Debug)]
pub struct VideoWriter {
    child: Option<Child>,
    stdin: Option<ChildStdin>,
    tmp: tempfile::TempPath,
    path: PathBuf,
    size: (u32, u32),
    frames: u64,
    opts: EncodeOptions,
}

impl VideoWriter {
    /// Starts encoding `w×h` frames into `path` (refused at once if it exists without `force`).
    pub fn create(path: &Path, (w, h): (u32, u32), opts: EncodeOptions) -> Result<Self, EncodeError> {
        crate::io::check_output(path, opts.force)?;
        let tmp = temp_beside(path)?.into_temp_path();
        let mut args: Vec<std::ffi::OsString> =
            ["-nostdin", "-hide_banner", "-loglevel", "error", "-y"].iter().map(Into::into).collect();
        let size = format!("{w}x{h}");
        let raw = ["-f", "rawvideo", "-pix_fmt", "rgb24", "-s", &size, "-r", &opts.rate, "-i", "pipe:0"];
        args.extend(raw.iter().map(Into::into));
        if let Some((src, span, _)) = &opts.audio {
            args.extend(span.input_args());
            args.extend(["-i".into(), src.as_os_str().to_owned()]);
        }
        args.extend(["-map", "0:v:0"].iter().map(Into::into));
        match &opts.audio {
            Some((_, _, AudioMode::Copy)) => args.extend(["-map", "1:a:0", "-c:a", "copy"].iter().map(Into::into)),
            Some((_, _, AudioMode::Aac)) => {
                args.extend(["-map", "1:a:0", "-c:a", "aac", "-b:a", "192k"].iter().map(Into::into));
            }
            None => {}
        }
        let crf = opts.crf.to_string();
        let codec: &[&str] = match opts.codec {
            Codec::H264 => &["-c:v", "libx264"],
            Codec::H265 => &["-c:v", "libx265", "-tag:v", "hvc1", "-x265-params", "log-level=error"],
        };
        args.extend(codec.iter().map(Into::into));
        args.extend(["-preset", opts.preset.name()].iter().map(Into::into));
        // 4:2:0: what hardware decoders (headsets, phones) take; the audio may be longer or
        // shorter than the frames given, the video's length wins.
        args.extend(["-crf", &crf, "-pix_fmt", "yuv420p", "-shortest", "-f", "mp4"].iter().map(Into::into));
        args.push(tmp.as_os_str().to_owned());
        let mut child = spawn("ffmpeg", &args, path, Stdio::piped(), Stdio::null())?;
        let stdin = child.stdin.take();
        Ok(Self { child: Some(child), stdin, tmp, path: path.to_owned(), size: (w, h), frames: 0, opts })
    }

    /// Encodes the next frame.
    pub fn push(&mut self, frame: &RgbImage) -> Result<(), EncodeError> {
        if frame.dimensions() != self.size {
            return Err(EncodeError::FrameSize {
                path: self.path.clone(),
                index: self.frames,
                got: frame.dimensions(),
                want: self.size,
            });
        }
        let stdin = self.stdin.as_mut().expect("open until finish");
        if let Err(source) = stdin.write_all(frame.as_raw()) {
            // The encoder ended: its own message says why.
            self.stdin = None;
            let child = self.child.take().expect("running");
            finish(child, "ffmpeg", &self.path)?;
            return Err(FfmpegError::Io { input: self.path.clone(), program: "ffmpeg", source }.into());
        }
        self.frames += 1;
        Ok(())
    }

    /// Frames pushed so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Ends the encoding, adds the spherical metadata and puts the file in place.
    pub fn finish(mut self) -> Result<(), EncodeError> {
        drop(self.stdin.take());
        finish(self.child.take().expect("running"), "ffmpeg", &self.path)?;
        let tmp: &Path = &self.tmp;
        write_atomic(&self.path, self.opts.force, |w| {
            inject_spherical(tmp, w, self.opts.layout).map_err(|e| e.to_string())
        })?;
        Ok(())
    }
}

impl Drop for VideoWriter {
    fn drop(&mut self) {
        drop(self.stdin.take());
        if let Some(mut c) = self.child.take() {
            // Unfinished: the temporary file is removed with `tmp`.
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}
