//! Maps a request path to a file under the output folder, refusing anything outside it.

use std::path::{Path, PathBuf};

/// Why a request path was not served.
#[derive(Debug, PartialEq, Eq)]
pub enum Refusal {
    /// Malformed, or leading outside the folder (`..`, absolute, backslashes, NUL, a symlink out).
    Forbidden,
    /// No such file (or a folder).
    NotFound,
}

/// Decodes `%XX` escapes; `None` for a malformed escape or bytes that are not UTF-8.
pub fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let (mut out, mut i) = (Vec::with_capacity(b.len()), 0);
    while i < b.len() {
        if b[i] == b'%' {
            let hex = std::str::from_utf8(b.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// The file `rel` (a URL path below `/out/`, still percent-encoded) names under `root` (a
/// canonical folder). Every segment must be a plain name (no `.`, `..`, empty segments,
/// backslashes or NUL), and the file, once symlinks are resolved, must still lie under `root`
/// and be a regular file.
pub fn resolve(root: &Path, rel: &str) -> Result<PathBuf, Refusal> {
    resolve_decoded(root, &percent_decode(rel).ok_or(Refusal::Forbidden)?)
}

/// [`resolve`] of an already decoded relative path (a file name from a folder listing).
pub fn resolve_decoded(root: &Path, rel: &str) -> Result<PathBuf, Refusal> {
    let mut path = root.to_path_buf();
    for seg in rel.split('/') {
        if seg.is_empty() || seg == "." || seg == ".." || seg.contains(['\\', '\0']) || seg.contains(':') {
            return Err(Refusal::Forbidden);
        }
        path.push(seg);
    }
    let real = match path.canonicalize() {
        Ok(p) => p,
        // A dangling link or a missing file: only missing if nothing is there at all.
        Err(_) if path.symlink_metadata().is_ok() => return Err(Refusal::Forbidden),
        Err(_) => return Err(Refusal::NotFound),
    };
    if !real.starts_with(root) {
        return Err(Refusal::Forbidden);
    }
    if !real.is_file() {
        return Err(Refusal::NotFound);
    }
    Ok(real)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_under_the_folder_resolve_and_nothing_else() {
        let tmp = tempfile::tempdir().unwrap();
        std::fs::create_dir(tmp.path().join("out")).unwrap();
        let root = tmp.path().join("out").canonicalize().unwrap();
        std::fs::write(root.join("left.png"), b"x").unwrap();
        std::fs::create_dir(root.join("sub")).unwrap();
        std::fs::write(root.join("sub/a b.txt"), b"y").unwrap();
        std::fs::write(tmp.path().join("secret.txt"), b"s").unwrap();
        assert_eq!(resolve(&root, "left.png"), Ok(root.join("left.png")));
        assert_eq!(resolve(&root, "sub/a%20b.txt"), Ok(root.join("sub/a b.txt")));
        assert_eq!(resolve(&root, "nope.png"), Err(Refusal::NotFound));
        assert_eq!(resolve(&root, "sub"), Err(Refusal::NotFound));
        for bad in ["../secret.txt", "%2e%2e/secret.txt", "sub/../../secret.txt", "/etc/passwd", "", "a//b", "%ZZ"] {
            assert_eq!(resolve(&root, bad), Err(Refusal::Forbidden), "{bad}");
        }
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(tmp.path().join("secret.txt"), root.join("link.txt")).unwrap();
            std::os::unix::fs::symlink(tmp.path(), root.join("up")).unwrap();
            std::os::unix::fs::symlink(root.join("left.png"), root.join("inside.png")).unwrap();
            assert_eq!(resolve(&root, "link.txt"), Err(Refusal::Forbidden));
            assert_eq!(resolve(&root, "up/secret.txt"), Err(Refusal::Forbidden));
            assert_eq!(resolve(&root, "inside.png"), Ok(root.join("left.png")));
        }
    }
}
