//! Camera trajectories in the TUM RGB-D format: one pose per line,
//! `timestamp tx ty tz qx qy qz qw`, camera-to-world (`p_world = R·p_cam + t`), with `#`
//! comment lines. Timestamps are seconds.

use super::Pose;
use crate::io::{OutputError, write_atomic};
use glam::{DQuat, DVec3};
use std::path::{Path, PathBuf};

/// A pose with its timestamp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StampedPose {
    /// Seconds.
    pub time: f64,
    /// Camera-to-world pose.
    pub pose: Pose,
}

/// Errors reading a trajectory.
#[derive(Debug, thiserror::Error)]
pub enum TrajectoryError {
    /// The file cannot be read.
    #[error("{}: cannot read trajectory", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A line is not `timestamp tx ty tz qx qy qz qw`.
    #[error("{}:{line}: {message} (expected `timestamp tx ty tz qx qy qz qw`)", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// Reads a TUM trajectory; quaternions are normalised (a zero quaternion is an error).
pub fn read_tum(path: &Path) -> Result<Vec<StampedPose>, TrajectoryError> {
    let text = std::fs::read_to_string(path).map_err(|source| TrajectoryError::Io { path: path.to_owned(), source })?;
    parse_tum(&text, path)
}

/// Parses TUM text; `path` names it in errors.
pub fn parse_tum(text: &str, path: &Path) -> Result<Vec<StampedPose>, TrajectoryError> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let err = |message: String| TrajectoryError::Parse { path: path.to_owned(), line: i + 1, message };
        let v: Vec<f64> = line
            .split_whitespace()
            .map(|w| w.parse::<f64>().map_err(|_| err(format!("`{w}` is not a number"))))
            .collect::<Result<_, _>>()?;
        if v.len() != 8 {
            return Err(err(format!("{} values", v.len())));
        }
        if v.iter().any(|x| !x.is_finite()) {
            return Err(err("non-finite value".into()));
        }
        let q = DQuat::from_xyzw(v[4], v[5], v[6], v[7]);
        // A quaternion this short cannot be normalised meaningfully.
        if q.length() < 1e-9 {
            return Err(err("zero quaternion".into()));
        }
        out.push(StampedPose { time: v[0], pose: Pose::new(q, DVec3::new(v[1], v[2], v[3])) });
    }
    Ok(out)
}

/// Formats poses as TUM text (nanosecond timestamps, 9 decimals for the pose).
pub fn format_tum(poses: &[StampedPose]) -> String {
    let mut s = String::from("# timestamp tx ty tz qx qy qz qw (camera-to-world)\n");
    for p in poses {
        let (t, q) = (p.pose.translation, p.pose.rotation);
        s.push_str(&format!(
            "{:.9} {:.9} {:.9} {:.9} {:.9} {:.9} {:.9} {:.9}\n",
            p.time, t.x, t.y, t.z, q.x, q.y, q.z, q.w
        ));
    }
    s
}

/// Writes a TUM trajectory atomically.
pub fn write_tum(path: &Path, poses: &[StampedPose], force: bool) -> Result<(), OutputError> {
    let text = format_tum(poses);
    write_atomic(path, force, |w| w.write_all(text.as_bytes()).map_err(|e| e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_errors() {
        let poses = vec![
            StampedPose { time: 0.0, pose: Pose::IDENTITY },
            StampedPose { time: 0.2, pose: Pose::from_yaw_pitch_roll(0.3, 0.01, -0.02, DVec3::new(1.0, -1.6, 2.0)) },
        ];
        let back = parse_tum(&format_tum(&poses), Path::new("t.txt")).unwrap();
        assert_eq!(back.len(), 2);
        assert!((back[1].pose.translation - poses[1].pose.translation).length() < 1e-8);
        assert!(back[1].pose.rotation.angle_between(poses[1].pose.rotation) < 1e-8);
        let e = parse_tum("0 1 2 3\n", Path::new("t.txt")).unwrap_err().to_string();
        assert!(e.contains("t.txt:1") && e.contains("4 values"), "{e}");
        assert!(parse_tum("0 0 0 0 0 0 0 0", Path::new("t")).is_err());
        assert!(parse_tum("0 0 0 x 0 0 0 1", Path::new("t")).is_err());
    }
}
