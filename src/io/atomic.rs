//! Atomic, overwrite-checked output files.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Why an output file could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The target exists and overwriting was not allowed.
    #[error("{}: output file already exists (pass --force to overwrite)", path.display())]
    Exists {
        /// The target path.
        path: PathBuf,
    },
    /// The target's folder is missing or not writable, or writing failed.
    #[error("{}: cannot write output", path.display())]
    Io {
        /// The target path.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The encoder reported an error while producing the bytes.
    #[error("{}: cannot encode output: {message}", path.display())]
    Encode {
        /// The target path.
        path: PathBuf,
        /// What the encoder said.
        message: String,
    },
}

/// Fails early if `path` exists and `force` is false, or its folder does not exist.
pub fn check_output(path: &Path, force: bool) -> Result<(), OutputError> {
    if path.exists() && !force {
        return Err(OutputError::Exists { path: path.to_owned() });
    }
    let dir = parent_dir(path);
    if !dir.is_dir() {
        return Err(OutputError::Io {
            path: path.to_owned(),
            source: std::io::Error::new(
                std::io::ErrorKind::NotFound,
                format!("folder {} does not exist", dir.display()),
            ),
        });
    }
    Ok(())
}

/// Writes `path` atomically: `write` fills a temporary file in the same folder, which then
/// replaces `path`. On any error the temporary file is removed and `path` is untouched.
/// `write`'s error message is reported as an encoding error naming `path`.
pub fn write_atomic<F>(path: &Path, force: bool, write: F) -> Result<(), OutputError>
where
    F: FnOnce(&mut dyn Write) -> Result<(), String>,
{
    check_output(path, force)?;
    let io_err = |source| OutputError::Io { path: path.to_owned(), source };
    let tmp = temp_beside(path)?;
    {
        let mut w = BufWriter::new(tmp.as_file());
        write(&mut w).map_err(|message| OutputError::Encode { path: path.to_owned(), message })?;
        w.flush().map_err(io_err)?;
    }
    if force {
        tmp.persist(path).map_err(|e| io_err(e.error))?;
    } else {
        // Refuses to replace a file that appeared since the check above.
        tmp.persist_noclobber(path).map_err(|e| {
            if e.error.kind() == std::io::ErrorKind::AlreadyExists {
                OutputError::Exists { path: path.to_owned() }
            } else {
                io_err(e.error)
            }
        })?;
    }
    Ok(())
}

/// A temporary file in `path`'s folder (`.cylstereo-*.partial`, removed when dropped), with an
/// output's permissions: what [`write_atomic`] fills, and what a writer that needs a file of its
/// own first (an encoder) can fill before the output takes its place.
pub fn temp_beside(path: &Path) -> Result<tempfile::NamedTempFile, OutputError> {
    let mut builder = tempfile::Builder::new();
    builder.prefix(".cylstereo-").suffix(".partial");
    // Temporary files are owner-only by default; outputs get the usual 0666 minus the umask.
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    builder.tempfile_in(parent_dir(path)).map_err(|source| OutputError::Io { path: path.to_owned(), source })
}

fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failed_write_leaves_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("x.bin");
        let err = write_atomic(&out, false, |w| {
            w.write_all(b"half").map_err(|e| e.to_string())?;
            Err("boom".into())
        });
        assert!(matches!(err, Err(OutputError::Encode { .. })));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn refuses_existing_without_force() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("x.bin");
        write_atomic(&out, false, |w| w.write_all(b"a").map_err(|e| e.to_string())).unwrap();
        assert!(matches!(write_atomic(&out, false, |_| Ok(())), Err(OutputError::Exists { .. })));
        write_atomic(&out, true, |w| w.write_all(b"b").map_err(|e| e.to_string())).unwrap();
        assert_eq!(std::fs::read(&out).unwrap(), b"b");
    }

    #[cfg(unix)]
    #[test]
    fn outputs_are_readable_by_others() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("x.bin");
        write_atomic(&out, false, |w| w.write_all(b"a").map_err(|e| e.to_string())).unwrap();
        // Group and others can read unless the umask forbids it (CI umasks are 022 or 002).
        assert_eq!(std::fs::metadata(&out).unwrap().permissions().mode() & 0o044, 0o044);
    }

    #[test]
    fn missing_folder_is_an_error() {
        let err = check_output(Path::new("/nonexistent-cylstereo-dir/x.png"), false);
        assert!(matches!(err, Err(OutputError::Io { .. })));
    }
}
