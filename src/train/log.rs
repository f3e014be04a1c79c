//! The run's JSONL log (`RUN/log.jsonl`): one object per line, `{"step", "kind": "train", ...}`
//! with the losses of every step and `{"step", "kind": "val", ...}` with validation metrics.

use crate::io::{OutputError, write_atomic};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::io::Write;
use std::path::{Path, PathBuf};

/// File name inside the run folder.
pub const LOG_FILE: &str = "log.jsonl";

/// One log line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LogEntry {
    /// Steps completed when it was written.
    pub step: u64,
    /// `"train"` or `"val"`.
    pub kind: String,
    /// The values (losses or metrics).
    #[serde(flatten)]
    pub values: serde_json::Map<String, Value>,
}

/// Log errors.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    /// Reading or appending failed.
    #[error("{path}")]
    Io {
        /// The log.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Rewriting failed.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// An open log, appended line by line.
#[derive(Debug)]
pub struct RunLog {
    path: PathBuf,
    file: std::fs::File,
}

impl RunLog {
    /// Opens `run/log.jsonl` for appending; with `resume_at = Some(step)`, first drops lines
    /// written after `step` (by a run interrupted after its last checkpoint), so the log holds
    /// each step once. Without it the log starts empty.
    pub fn open(run: &Path, resume_at: Option<u64>) -> Result<Self, LogError> {
        let path = run.join(LOG_FILE);
        let io = |source| LogError::Io { path: path.clone(), source };
        let kept = match resume_at {
            Some(step) if path.exists() => {
                let text = std::fs::read_to_string(&path).map_err(io)?;
                text.lines()
                    .filter(|l| serde_json::from_str::<LogEntry>(l).is_ok_and(|e| e.step <= step))
                    .map(|l| format!("{l}\n"))
                    .collect()
            }
            _ => String::new(),
        };
        write_atomic(&path, true, |w| w.write_all(kept.as_bytes()).map_err(|e| e.to_string()))?;
        let file = std::fs::OpenOptions::new().append(true).open(&path).map_err(io)?;
        Ok(Self { path, file })
    }

    /// Appends one entry.
    pub fn write(&mut self, step: u64, kind: &str, values: impl Serialize) -> Result<(), LogError> {
        let values = match serde_json::to_value(values) {
            Ok(Value::Object(m)) => m,
            _ => serde_json::Map::new(),
        };
        let line =
            serde_json::to_string(&LogEntry { step, kind: kind.to_string(), values }).expect("log entries serialise");
        writeln!(self.file, "{line}").map_err(|source| LogError::Io { path: self.path.clone(), source })
    }
}

/// Reads every entry of a log file (lines that do not parse are skipped).
pub fn read_log(path: &Path) -> Result<Vec<LogEntry>, LogError> {
    let text = std::fs::read_to_string(path).map_err(|source| LogError::Io { path: path.to_owned(), source })?;
    Ok(text.lines().filter_map(|l| serde_json::from_str(l).ok()).collect())
}
