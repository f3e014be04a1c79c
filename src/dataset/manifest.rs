//! `dataset.json`: what every dataset's manifest holds ([`Header`]: format, version, camera,
//! crops, frame rate), read and written here for every writer; a writer's own fields (the
//! worlds and drives of `synth`, the source of `prepare-video`) sit beside it in the same JSON
//! object through `#[serde(flatten)]`.

use crate::camera::x_to_theta;
use crate::io::{OutputError, write_atomic};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Name of the manifest at the root of a dataset folder.
pub const MANIFEST: &str = "dataset.json";

/// Which command wrote a dataset, and so which fields beside the [`Header`] it has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Format {
    /// `cylstereo synth`: rendered worlds with exact depth and poses.
    #[serde(rename = "cylstereo-synth")]
    Synth,
    /// `cylstereo prepare-video`: frames of a panoramic video, no ground truth.
    #[serde(rename = "cylstereo-video")]
    Video,
    /// The analytic room of the test scaffolding (`train::toy`, feature `testkit`).
    #[serde(rename = "cylstereo-toy")]
    Toy,
}

impl Format {
    /// Newest layout version of the format, the one this build writes.
    pub fn version(self) -> u32 {
        match self {
            // Version 2 added world kinds, equirectangular frames, shading and camera looks.
            Self::Synth => 2,
            Self::Video | Self::Toy => 1,
        }
    }

    /// The name in `dataset.json`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Synth => "cylstereo-synth",
            Self::Video => "cylstereo-video",
            Self::Toy => "cylstereo-toy",
        }
    }
}

/// The manifest fields every dataset has.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// The writer.
    pub format: Format,
    /// Layout version of the format (at most [`Format::version`]).
    pub version: u32,
    /// The full-360° frame every picture is a crop of.
    pub camera: CameraInfo,
    /// The field-of-view crops written for every frame.
    pub crops: Vec<CropInfo>,
    /// Frame rate (Hz) when known: frame `i` of a drive is at `i / fps` seconds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fps: Option<f64>,
}

/// The camera of the frames: a cylinder ([`crate::camera::Cylinder`]) or an equirectangular
/// sphere ([`crate::camera::Equirect`]), with the conventions spelt out for readers of the
/// JSON who have not read this crate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CameraInfo {
    /// `"cylinder"` or `"equirect"`.
    pub model: String,
    /// Width of the full frame (covers 360°).
    pub width: u32,
    /// Height.
    pub height: u32,
    /// `tan` of the half vertical field of view (cylinders; 0 for equirectangular frames).
    pub h_max: f64,
    /// Column → longitude, in words.
    #[serde(default)]
    pub theta: String,
    /// Row → height on the unit cylinder (or elevation), in words.
    #[serde(default)]
    pub h: String,
    /// What the depth maps hold, in words (empty without depth).
    #[serde(default)]
    pub depth: String,
    /// What the poses are, in words (empty without poses).
    #[serde(default)]
    pub pose: String,
}

/// Column → longitude, in words (both models).
const THETA_WORDS: &str = "column x of the full frame looks along theta = 2*pi*(x + 0.5)/width - pi (0 = forward, +Z)";

impl CameraInfo {
    /// A `width × height` cylinder of half-height `h_max`, without depth or poses.
    pub fn cylinder(width: u32, height: u32, h_max: f64) -> Self {
        Self {
            model: "cylinder".into(),
            width,
            height,
            h_max,
            theta: THETA_WORDS.into(),
            h: "row y has h = h_max*(2*(y + 0.5)/height - 1) (row 0 is up); point = d*(sin theta, h, cos theta), camera X right, Y down, Z forward".into(),
            depth: String::new(),
            pose: String::new(),
        }
    }

    /// A `width × height` equirectangular frame, without depth or poses.
    pub fn equirect(width: u32, height: u32) -> Self {
        Self {
            model: "equirect".into(),
            width,
            height,
            h_max: 0.0,
            theta: THETA_WORDS.into(),
            h: "row y has elevation phi = pi*(y + 0.5)/height - pi/2 (row 0 is up, phi > 0 below the horizon); direction = (cos phi sin theta, sin phi, cos phi cos theta), camera X right, Y down, Z forward".into(),
            depth: String::new(),
            pose: String::new(),
        }
    }
}

/// One field-of-view crop of the full frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CropInfo {
    /// Horizontal field of view (degrees).
    pub fov_deg: u32,
    /// Folder inside each drive.
    pub dir: String,
    /// First column of the full frame.
    pub x0: u32,
    /// Columns.
    pub width: u32,
    /// Rows (the full height).
    pub height: u32,
    /// Longitude of the centre of the crop's column 0 (rad): column `x` looks along
    /// `theta0 + 2π·x/W` with `W` the full width. Manifests that lack it (video and toy
    /// datasets before it was written) read it from `x0`.
    #[serde(default = "f64_nan")]
    pub theta0: f64,
}

fn f64_nan() -> f64 {
    f64::NAN
}

impl CropInfo {
    /// Columns `x0 … x0 + width − 1` of a full frame `full_width` wide, `height` rows, seen
    /// as `fov_deg`° and stored in folder `dir`.
    pub fn new(fov_deg: u32, dir: &str, x0: u32, width: u32, height: u32, full_width: u32) -> Self {
        Self { fov_deg, dir: dir.into(), x0, width, height, theta0: x_to_theta(f64::from(x0), full_width) }
    }
}

/// Why a manifest cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ManifestError {
    /// The file cannot be read.
    #[error("{}: cannot read dataset manifest: {reason}", path.display())]
    Io {
        /// The manifest file.
        path: PathBuf,
        /// Why.
        reason: std::io::Error,
    },
    /// The file is not a manifest (or lacks the fields of its format).
    #[error("{}: not a cylstereo dataset manifest: {reason}", path.display())]
    Parse {
        /// The manifest file.
        path: PathBuf,
        /// What the JSON parser said.
        reason: serde_json::Error,
    },
    /// A layout version newer than this build knows, or of another format than expected.
    #[error("{}: {format} version {version}; {expected}", path.display())]
    Version {
        /// The manifest file.
        path: PathBuf,
        /// Its format.
        format: String,
        /// Its version.
        version: u32,
        /// What would have been read.
        expected: String,
    },
}

impl Header {
    /// Reads the header of `DIR/dataset.json`, of any format.
    pub fn read(dir: &Path) -> Result<Self, ManifestError> {
        read_manifest(dir, None)
    }
}

/// Reads `DIR/dataset.json` as `T` (a [`Header`] or a writer's manifest that flattens one),
/// checking that its format is `format` (any when `None`) at a version this build reads
/// (1 to [`Format::version`]). Crops without `theta0` get it from their `x0`.
pub fn read_manifest<T: serde::de::DeserializeOwned + AsRef<Header> + AsMut<Header>>(
    dir: &Path,
    format: Option<Format>,
) -> Result<T, ManifestError> {
    let path = dir.join(MANIFEST);
    let text = std::fs::read_to_string(&path).map_err(|reason| ManifestError::Io { path: path.clone(), reason })?;
    // The format and version first, so a newer or foreign manifest says so rather than
    // failing on a field it lacks.
    #[derive(Deserialize)]
    struct Stamp {
        format: String,
        version: u32,
    }
    let stamp: Stamp =
        serde_json::from_str(&text).map_err(|reason| ManifestError::Parse { path: path.clone(), reason })?;
    let known = [Format::Synth, Format::Video, Format::Toy].into_iter().find(|f| f.name() == stamp.format);
    let expected = match format {
        Some(f) => format!("expected {} version 1 to {}", f.name(), f.version()),
        None => "this build reads cylstereo-synth 1–2, cylstereo-video 1 and cylstereo-toy 1".into(),
    };
    let fits = known.is_some_and(|k| format.is_none_or(|f| f == k) && (1..=k.version()).contains(&stamp.version));
    if !fits {
        return Err(ManifestError::Version { path, format: stamp.format, version: stamp.version, expected });
    }
    let mut m: T = serde_json::from_str(&text).map_err(|reason| ManifestError::Parse { path: path.clone(), reason })?;
    let h = m.as_mut();
    let full = h.camera.width;
    for c in &mut h.crops {
        if c.theta0.is_nan() {
            c.theta0 = x_to_theta(f64::from(c.x0), full);
        }
    }
    Ok(m)
}

impl AsRef<Header> for Header {
    fn as_ref(&self) -> &Header {
        self
    }
}

impl AsMut<Header> for Header {
    fn as_mut(&mut self) -> &mut Header {
        self
    }
}

/// Writes `manifest` (pretty JSON and a newline) as `DIR/dataset.json`, atomically; an
/// existing manifest is kept unless `force`.
pub fn write_manifest(dir: &Path, manifest: &impl Serialize, force: bool) -> Result<(), OutputError> {
    let json = serde_json::to_string_pretty(manifest).expect("a manifest serialises");
    write_atomic(&dir.join(MANIFEST), force, |w| {
        w.write_all(json.as_bytes()).and_then(|()| w.write_all(b"\n")).map_err(|e| e.to_string())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(format: Format) -> Header {
        Header {
            format,
            version: format.version(),
            camera: CameraInfo::cylinder(64, 16, 1.0),
            crops: vec![CropInfo::new(360, "fov360", 0, 64, 16, 64)],
            fps: None,
        }
    }

    #[test]
    fn headers_round_trip_and_old_crops_get_their_longitude() {
        let dir = tempfile::tempdir().unwrap();
        for f in [Format::Synth, Format::Video, Format::Toy] {
            write_manifest(dir.path(), &header(f), true).unwrap();
            assert_eq!(Header::read(dir.path()).unwrap(), header(f));
            assert!(read_manifest::<Header>(dir.path(), Some(f)).is_ok());
        }
        // A prepare-video manifest from before theta0 and the camera's words.
        let old = r#"{"format": "cylstereo-video", "version": 1, "source": "a.mp4",
            "camera": {"model": "cylinder", "width": 64, "height": 16, "h_max": 1.0},
            "crops": [{"fov_deg": 360, "dir": "fov360", "x0": 0, "width": 64, "height": 16}]}"#;
        std::fs::write(dir.path().join(MANIFEST), old).unwrap();
        let h = Header::read(dir.path()).unwrap();
        assert_eq!(h.crops[0].theta0, x_to_theta(0.0, 64));
        assert_eq!((h.format, h.fps), (Format::Video, None));
    }

    #[test]
    fn foreign_newer_or_broken_manifests_say_what_they_are() {
        let dir = tempfile::tempdir().unwrap();
        assert!(matches!(Header::read(dir.path()), Err(ManifestError::Io { .. })));
        std::fs::write(dir.path().join(MANIFEST), "{").unwrap();
        assert!(matches!(Header::read(dir.path()), Err(ManifestError::Parse { .. })));
        write_manifest(dir.path(), &Header { version: 3, ..header(Format::Synth) }, true).unwrap();
        let e = Header::read(dir.path()).unwrap_err();
        assert!(matches!(e, ManifestError::Version { version: 3, .. }), "{e}");
        write_manifest(dir.path(), &header(Format::Video), true).unwrap();
        let e = read_manifest::<Header>(dir.path(), Some(Format::Synth)).unwrap_err();
        assert!(e.to_string().contains("cylstereo-video version 1; expected cylstereo-synth"), "{e}");
        std::fs::write(dir.path().join(MANIFEST), r#"{"format": "cylstereo-video", "version": 1}"#).unwrap();
        assert!(matches!(Header::read(dir.path()), Err(ManifestError::Parse { .. })));
    }
}
