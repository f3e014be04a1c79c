//! Video files through the system `ffmpeg`/`ffprobe` programs: what a video holds
//! ([`probe_video`]) and its frames as panoramas, decoded one at a time through a pipe
//! ([`FrameReader`]) so a video of any length needs one frame in memory.
//!
//! Frames come out as 8-bit sRGB (`-pix_fmt rgb24`), in decoding order, one per frame of the
//! stream (ffmpeg's default frame-rate mode for a raw pipe passes every frame through).

use crate::camera::{PanoCamera, ProjectionKind};
use crate::pano::Panorama;
use image::Rgb32FImage;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdout, Command, Stdio};

/// Why ffmpeg could not do its part.
#[derive(Debug, thiserror::Error)]
pub enum FfmpegError {
    /// The program is not installed.
    #[error(
        "{}: this needs the `{program}` program, which was not found on PATH; install it (e.g. `apt install ffmpeg`)",
        input.display()
    )]
    Missing {
        /// The file it was for.
        input: PathBuf,
        /// `ffmpeg` or `ffprobe`.
        program: &'static str,
    },
    /// It failed.
    #[error("{}: {program} failed: {message}", input.display())]
    Failed {
        /// The file it was for.
        input: PathBuf,
        /// `ffmpeg` or `ffprobe`.
        program: &'static str,
        /// The end of what it printed.
        message: String,
    },
    /// The file holds no video ffmpeg can use as a panorama.
    #[error("{}: {what}", input.display())]
    Unusable {
        /// The file.
        input: PathBuf,
        /// What is wrong.
        what: String,
    },
    /// Talking to it failed.
    #[error("{}: {program}: {source}", input.display())]
    Io {
        /// The file it was for.
        input: PathBuf,
        /// `ffmpeg` or `ffprobe`.
        program: &'static str,
        /// Why.
        source: std::io::Error,
    },
}

/// Starts `program` with `args` for `input`: stdin and stdout as given, stderr kept for the
/// error message. It runs in a process group of its own, so a Ctrl-C at the terminal reaches
/// only cylstereo, which stops it in order (and removes what it was writing).
pub fn spawn(
    program: &'static str,
    args: &[std::ffi::OsString],
    input: &Path,
    stdin: Stdio,
    stdout: Stdio,
) -> Result<Child, FfmpegError> {
    let mut cmd = Command::new(program);
    cmd.args(args).stdin(stdin).stdout(stdout).stderr(Stdio::piped());
    #[cfg(unix)]
    std::os::unix::process::CommandExt::process_group(&mut cmd, 0);
    cmd.spawn().map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => FfmpegError::Missing { input: input.to_owned(), program },
        _ => FfmpegError::Io { input: input.to_owned(), program, source: e },
    })
}

/// Waits for `child` and turns a failure into [`FfmpegError::Failed`] with the last lines it
/// printed.
pub fn finish(mut child: Child, program: &'static str, input: &Path) -> Result<(), FfmpegError> {
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        // What it printed is only for the message; a read error leaves it shorter.
        let _ = e.read_to_string(&mut err);
    }
    let status = child.wait().map_err(|source| FfmpegError::Io { input: input.to_owned(), program, source })?;
    if status.success() {
        return Ok(());
    }
    let tail: Vec<&str> = err.lines().rev().take(3).collect();
    let message =
        if tail.is_empty() { status.to_string() } else { tail.into_iter().rev().collect::<Vec<_>>().join(" | ") };
    Err(FfmpegError::Failed { input: input.to_owned(), program, message })
}

/// What a video file holds.
#[derive(Debug, Clone, PartialEq)]
pub struct VideoInfo {
    /// Frame width and height.
    pub size: (u32, u32),
    /// Frames per second (the stream's nominal rate).
    pub fps: f64,
    /// The nominal rate as ffmpeg writes it (`30000/1001`), for the encoder.
    pub rate: String,
    /// Duration in seconds, if known.
    pub duration: Option<f64>,
    /// Number of frames, if the container says.
    pub frames: Option<u64>,
    /// Codec of the first audio stream, if any (`aac`, `opus`, …).
    pub audio: Option<String>,
}

/// What `ffprobe` says of `input`.
pub fn probe_video(input: &Path) -> Result<VideoInfo, FfmpegError> {
    let unusable = |what: String| FfmpegError::Unusable { input: input.to_owned(), what };
    let args: Vec<std::ffi::OsString> = ["-v", "error", "-of", "json", "-show_streams", "-show_format"]
        .iter()
        .map(Into::into)
        .chain([input.as_os_str().to_owned()])
        .collect();
    let mut child = spawn("ffprobe", &args, input, Stdio::null(), Stdio::piped())?;
    let mut json = String::new();
    let read = child.stdout.take().expect("piped").read_to_string(&mut json);
    finish(child, "ffprobe", input)?;
    read.map_err(|source| FfmpegError::Io { input: input.to_owned(), program: "ffprobe", source })?;
    let v: serde_json::Value = serde_json::from_str(&json).map_err(|e| unusable(format!("ffprobe's answer: {e}")))?;
    let streams = v["streams"].as_array().cloned().unwrap_or_default();
    let video = streams
        .iter()
        .find(|s| s["codec_type"] == "video" && s["disposition"]["attached_pic"] != 1)
        .ok_or_else(|| unusable("no video stream".into()))?;
    let dim = |k: &str| video[k].as_u64().and_then(|d| u32::try_from(d).ok()).filter(|&d| d > 0);
    let (Some(w), Some(h)) = (dim("width"), dim("height")) else {
        return Err(unusable("the video stream has no frame size".into()));
    };
    let rate = video["r_frame_rate"].as_str().unwrap_or("0/0").to_owned();
    let fps = rate
        .split_once('/')
        .and_then(|(n, d)| Some(n.parse::<f64>().ok()? / d.parse::<f64>().ok()?))
        .filter(|f| f.is_finite() && *f > 0.0)
        .ok_or_else(|| unusable(format!("the video stream has no usable frame rate ({rate})")))?;
    let number =
        |x: &serde_json::Value| x.as_str().and_then(|s| s.parse::<f64>().ok()).filter(|d| d.is_finite() && *d > 0.0);
    let duration = number(&video["duration"]).or_else(|| number(&v["format"]["duration"]));
    let frames = video["nb_frames"].as_str().and_then(|s| s.parse().ok()).filter(|&n: &u64| n > 0);
    let audio =
        streams.iter().find(|s| s["codec_type"] == "audio").and_then(|s| s["codec_name"].as_str()).map(str::to_owned);
    Ok(VideoInfo { size: (w, h), fps, rate, duration, frames, audio })
}

/// Which part of a video to read.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Span {
    /// Start, seconds from the beginning.
    pub start: Option<f64>,
    /// Length, seconds.
    pub duration: Option<f64>,
}

impl Span {
    /// ffmpeg's input options for this span (`-ss` before `-i` seeks, `-t` limits).
    pub fn input_args(&self) -> Vec<std::ffi::OsString> {
        let mut a = Vec::new();
        if let Some(s) = self.start {
            a.extend(["-ss".into(), format!("{s}").into()]);
        }
        if let Some(d) = self.duration {
            a.extend(["-t".into(), format!("{d}").into()]);
        }
        a
    }
}

/// The frames of a video, decoded by an `ffmpeg` child process and read from its stdout.
/// Dropping it stops the process.
#[derive(Debug)]
pub struct FrameReader {
    child: Option<Child>,
    stdout: ChildStdout,
    input: PathBuf,
    camera: PanoCamera,
    buf: Vec<u8>,
}

impl FrameReader {
    /// Starts decoding `span` of `input`, whose frames are `info.size` equirectangular panoramas.
    pub fn open(input: &Path, info: &VideoInfo, span: Span) -> Result<Self, FfmpegError> {
        let (w, h) = info.size;
        let camera = PanoCamera::new(ProjectionKind::Equirect, w, h).map_err(|e| FfmpegError::Unusable {
            input: input.to_owned(),
            what: format!("a {w}x{h} frame is not an equirectangular panorama ({e})"),
        })?;
        let mut args: Vec<std::ffi::OsString> =
            ["-nostdin", "-hide_banner", "-loglevel", "error"].iter().map(Into::into).collect();
        args.extend(span.input_args());
        args.extend(["-i".into(), input.as_os_str().to_owned()]);
        args.extend(["-map", "0:v:0", "-f", "rawvideo", "-pix_fmt", "rgb24", "pipe:1"].iter().map(Into::into));
        let mut child = spawn("ffmpeg", &args, input, Stdio::null(), Stdio::piped())?;
        let stdout = child.stdout.take().expect("piped");
        Ok(Self {
            child: Some(child),
            stdout,
            input: input.to_owned(),
            camera,
            buf: vec![0; w as usize * h as usize * 3],
        })
    }

    /// The next frame, `None` at the end (after checking that ffmpeg ended well).
    pub fn next_frame(&mut self) -> Result<Option<Panorama>, FfmpegError> {
        let io = |source| FfmpegError::Io { input: self.input.clone(), program: "ffmpeg", source };
        let mut filled = 0;
        while filled < self.buf.len() {
            match self.stdout.read(&mut self.buf[filled..]) {
                Ok(0) => break,
                Ok(n) => filled += n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(io(e)),
            }
        }
        if filled < self.buf.len() {
            let child = self.child.take().expect("running until the end");
            finish(child, "ffmpeg", &self.input)?;
            if filled > 0 {
                return Err(FfmpegError::Unusable {
                    input: self.input.clone(),
                    what: format!("the last frame ended after {filled} of {} bytes", self.buf.len()),
                });
            }
            return Ok(None);
        }
        let (w, h) = self.camera.size();
        let image = Rgb32FImage::from_raw(w, h, self.buf.iter().map(|&b| f32::from(b) / 255.0).collect())
            .expect("w·h·3 samples");
        let mut pano = Panorama::from_srgb(self.camera, image);
        pano.source.clone_from(&self.input);
        Ok(Some(pano))
    }
}

impl Drop for FrameReader {
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            // Stopping early: the process may have ended already.
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}
