//! What a batch did with each photo: one JSON line per photo and run in the slice's log
//! (`OUTROOT/batch-logs/shard-I-of-N.jsonl`: one file per slice, so concurrent slices never
//! interleave writes, on shared file systems too), and `done.json` in the photo's folder,
//! written atomically after every output, which is what marks the photo complete.

use crate::io::{OutputError, write_atomic};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The completion marker in each photo's output folder.
pub const DONE: &str = "done.json";
/// The folder of the slices' logs under the output root.
pub const LOG_DIR: &str = "batch-logs";

/// What happened to a photo.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// Rendered, every output written.
    Done,
    /// Already complete from an earlier run (not redone).
    Skipped,
    /// Failed; `error` says why. The photo is tried again by the next run.
    Failed,
}

/// One line of the log (and, for a completed photo, its `done.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// The photo.
    pub input: PathBuf,
    /// Its output folder.
    pub output: PathBuf,
    /// What happened.
    pub status: Status,
    /// File names written into `output` (empty unless done).
    pub outputs: Vec<String>,
    /// `stereo`'s seconds per stage (`report.json`'s `timings_s`), if it got that far.
    pub timings_s: Option<serde_json::Value>,
    /// Wall time of this photo in this run, seconds.
    pub wall_s: f64,
    /// Why it failed.
    pub error: Option<String>,
    /// The slice that handled it, `i/n`.
    pub shard: String,
    /// When the record was made, seconds since the Unix epoch.
    pub unix_time: u64,
}

/// The log of slice `shard` under `root`.
pub fn log_path(root: &Path, shard: &super::Shard) -> PathBuf {
    root.join(LOG_DIR).join(format!("shard-{}-of-{}.jsonl", shard.index, shard.count))
}

/// Appends `record` as one line to `log` (created with its folder if missing); each line is
/// written whole and flushed, so a killed run leaves at most its last line unfinished.
pub fn append_log(log: &Path, record: &Record) -> Result<(), OutputError> {
    let io = |source| OutputError::Io { path: log.to_owned(), source };
    if let Some(dir) = log.parent() {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    let mut line =
        serde_json::to_vec(record).map_err(|e| OutputError::Encode { path: log.to_owned(), message: e.to_string() })?;
    line.push(b'\n');
    let mut file = std::fs::OpenOptions::new().create(true).append(true).open(log).map_err(io)?;
    file.write_all(&line).map_err(io)?;
    file.flush().map_err(io)
}

/// Writes `record` as the `done.json` of its output folder, atomically (temporary file, then
/// rename): the folder looks complete only once this exists.
pub fn write_done(record: &Record) -> Result<(), OutputError> {
    write_atomic(&record.output.join(DONE), true, |w| {
        serde_json::to_writer_pretty(&mut *w, record).map_err(|e| e.to_string())
    })
}

/// Whether `dir` holds a readable completion marker.
pub fn is_complete(dir: &Path) -> bool {
    std::fs::read(dir.join(DONE))
        .ok()
        .and_then(|b| serde_json::from_slice::<Record>(&b).ok())
        .is_some_and(|r| r.status == Status::Done)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(dir: &Path) -> Record {
        Record {
            input: "in.jpg".into(),
            output: dir.to_owned(),
            status: Status::Done,
            outputs: vec!["left.png".into()],
            timings_s: Some(serde_json::json!({"render": 1.5})),
            wall_s: 2.0,
            error: None,
            shard: "0/1".into(),
            unix_time: 1,
        }
    }

    #[test]
    fn a_folder_is_complete_only_with_a_valid_marker() {
        let dir = tempfile::tempdir().unwrap();
        assert!(!is_complete(dir.path()));
        std::fs::write(dir.path().join(DONE), b"{\"input\":").unwrap(); // a torn write
        assert!(!is_complete(dir.path()));
        write_done(&record(dir.path())).unwrap();
        assert!(is_complete(dir.path()));
        let failed = Record { status: Status::Failed, ..record(dir.path()) };
        write_done(&failed).unwrap();
        assert!(!is_complete(dir.path()));
    }

    #[test]
    fn log_lines_append_and_read_back() {
        let dir = tempfile::tempdir().unwrap();
        let log = log_path(dir.path(), &super::super::Shard { index: 1, count: 2 });
        assert!(log.ends_with("batch-logs/shard-1-of-2.jsonl"));
        append_log(&log, &record(dir.path())).unwrap();
        append_log(&log, &Record { status: Status::Skipped, ..record(dir.path()) }).unwrap();
        let text = std::fs::read_to_string(&log).unwrap();
        let lines: Vec<Record> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
        assert_eq!(lines.len(), 2);
        assert_eq!((lines[0].status, lines[1].status), (Status::Done, Status::Skipped));
    }
}
