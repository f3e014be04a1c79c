//! Sample lists: `<split>.txt` holds one sample `"<drive dir> <t>"` per line, the target frame
//! `t ≥ 1` (six digits) of a drive folder, whose sources are frames `t − 1` and `t + 1`.

use crate::io::{OutputError, write_atomic};
use std::path::{Path, PathBuf};

/// A sample list of a dataset.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Split {
    /// `train.txt`: what training draws from.
    Train,
    /// `val.txt`: whole drives of the training worlds, for validation during training.
    Val,
    /// `test.txt`: the held-out worlds.
    Test,
    /// Any other list, e.g. `test_indoor` (`test_indoor.txt`, one world kind's held-out drives).
    Named(String),
}

impl Split {
    /// The list's name: `train`, `val`, `test` or the other name.
    pub fn name(&self) -> &str {
        match self {
            Self::Train => "train",
            Self::Val => "val",
            Self::Test => "test",
            Self::Named(n) => n,
        }
    }

    /// The list's file inside the dataset folder, `<name>.txt`.
    pub fn file_name(&self) -> String {
        format!("{}.txt", self.name())
    }
}

impl From<&str> for Split {
    fn from(s: &str) -> Self {
        match s {
            "train" => Self::Train,
            "val" => Self::Val,
            "test" => Self::Test,
            other => Self::Named(other.to_owned()),
        }
    }
}

impl std::fmt::Display for Split {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One line of a sample list.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SampleRef {
    /// Drive folder, relative to the dataset root.
    pub drive: String,
    /// Target frame (≥ 1).
    pub target: usize,
}

impl SampleRef {
    /// The list line, `"<drive> <target as six digits>"`.
    pub fn line(&self) -> String {
        format!("{} {:06}", self.drive, self.target)
    }
}

/// Why a sample list cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum SplitError {
    /// The file exists but cannot be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The list.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// A line is not `"<drive dir> <frame>"` with a frame ≥ 1.
    #[error("{}:{line}: expected \"<drive dir> <frame>\" with a frame of at least 1, got {text:?}", path.display())]
    Line {
        /// The list.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// Its text.
        text: String,
    },
}

/// The samples of list `split` of dataset `dir` in file order (blank lines skipped), or `None`
/// when the dataset has no such list.
pub fn read_split(dir: &Path, split: &Split) -> Result<Option<Vec<SampleRef>>, SplitError> {
    let path = dir.join(split.file_name());
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(source) => return Err(SplitError::Io { path, source }),
    };
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let bad = || SplitError::Line { path: path.clone(), line: i + 1, text: line.to_owned() };
        let mut it = line.split_whitespace();
        let (Some(drive), Some(t), None) = (it.next(), it.next(), it.next()) else {
            return Err(bad());
        };
        let target: usize = t.parse().map_err(|_| bad())?;
        if target == 0 {
            return Err(bad());
        }
        out.push(SampleRef { drive: drive.to_owned(), target });
    }
    Ok(Some(out))
}

/// Writes list `split` of dataset `dir` (one [`SampleRef::line`] per sample), atomically; an
/// existing list is kept unless `force`.
pub fn write_split(dir: &Path, split: &Split, samples: &[SampleRef], force: bool) -> Result<(), OutputError> {
    let text: String = samples.iter().map(|s| s.line() + "\n").collect();
    write_atomic(&dir.join(split.file_name()), force, |w| w.write_all(text.as_bytes()).map_err(|e| e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_round_trip_and_names_map_to_splits() {
        let dir = tempfile::tempdir().unwrap();
        let s = vec![
            SampleRef { drive: "train/town00_drive00".into(), target: 1 },
            SampleRef { drive: "d".into(), target: 117 },
        ];
        for split in [Split::Train, Split::Val, Split::Test, Split::from("test_indoor")] {
            write_split(dir.path(), &split, &s, false).unwrap();
            assert_eq!(read_split(dir.path(), &split).unwrap().unwrap(), s);
        }
        assert_eq!(
            std::fs::read_to_string(dir.path().join("val.txt")).unwrap(),
            "train/town00_drive00 000001\nd 000117\n"
        );
        assert!(write_split(dir.path(), &Split::Val, &s, false).is_err(), "kept without force");
        assert_eq!(Split::from("test"), Split::Test);
        assert_eq!(Split::from("test_nature").file_name(), "test_nature.txt");
    }

    #[test]
    fn missing_lists_are_none_and_bad_lines_name_the_line() {
        let dir = tempfile::tempdir().unwrap();
        assert_eq!(read_split(dir.path(), &Split::Test).unwrap(), None);
        for (text, line) in [("a 000001\n\nb\n", 3), ("a 000000\n", 1), ("a 1 2\n", 1), ("a x\n", 1)] {
            std::fs::write(dir.path().join("train.txt"), text).unwrap();
            match read_split(dir.path(), &Split::Train) {
                Err(SplitError::Line { line: l, .. }) => assert_eq!(l, line, "{text:?}"),
                other => panic!("{text:?}: {other:?}"),
            }
        }
        // Blank lines only: an empty list, not an error.
        std::fs::write(dir.path().join("train.txt"), "\n \n").unwrap();
        assert_eq!(read_split(dir.path(), &Split::Train).unwrap(), Some(vec![]));
    }
}
