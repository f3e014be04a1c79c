//! The photos of a batch: each INPUT is a photo, a folder (its photo files, sorted by name, not
//! recursive) or a text list (`.txt` / `.list`: one photo or folder per line, relative to the
//! list's folder; blank lines and `#` comments skipped). Every photo gets an output folder
//! named after its file stem, made unique over the whole list (`-2`, `-3`, … in list order),
//! so every slice of the list names the same photo's folder the same way.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

/// File extensions (lower case) taken from folders as photos.
const PHOTO_EXTENSIONS: [&str; 5] = ["jpg", "jpeg", "png", "exr", "hdr"];
/// Extensions (lower case) of text lists.
const LIST_EXTENSIONS: [&str; 2] = ["txt", "list"];

/// One photo of the batch and the name of its output folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Photo {
    /// Where the photo is.
    pub path: PathBuf,
    /// Its output folder's name under the output root.
    pub name: String,
}

/// Why the inputs cannot be listed.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// An INPUT (or a folder named by a list) does not exist or cannot be read.
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        /// The input.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The inputs hold no photo at all.
    #[error("no photos in the inputs (folders are searched for {PHOTO_EXTENSIONS:?} files)")]
    Empty,
}

fn extension_in(path: &Path, list: &[&str]) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| list.contains(&e.to_ascii_lowercase().as_str()))
}

/// The photo files of folder `dir`, sorted by name.
fn folder_photos(dir: &Path) -> Result<Vec<PathBuf>, InputError> {
    let read = |source| InputError::Read { path: dir.to_owned(), source };
    let mut photos = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(read)? {
        let path = entry.map_err(read)?.path();
        if path.is_file() && extension_in(&path, &PHOTO_EXTENSIONS) {
            photos.push(path);
        }
    }
    photos.sort();
    Ok(photos)
}

/// The photos of one INPUT (`in_list`: named by a text list, which are not expanded again).
fn expand(input: &Path, in_list: bool, out: &mut Vec<PathBuf>) -> Result<(), InputError> {
    if input.is_dir() {
        out.extend(folder_photos(input)?);
    } else if !in_list && extension_in(input, &LIST_EXTENSIONS) {
        let text =
            std::fs::read_to_string(input).map_err(|source| InputError::Read { path: input.to_owned(), source })?;
        let base = input.parent().unwrap_or(Path::new("."));
        for line in text.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with('#')) {
            expand(&base.join(line), true, out)?;
        }
    } else if in_list || input.is_file() {
        // A listed photo that is missing fails (and is logged) when its turn comes, like a
        // corrupt one, rather than stopping the other photos.
        out.push(input.to_owned());
    } else {
        let source = std::io::Error::new(std::io::ErrorKind::NotFound, "no such file or folder");
        return Err(InputError::Read { path: input.to_owned(), source });
    }
    Ok(())
}

/// Every photo of `inputs` in order (duplicates dropped), with unique output folder names.
pub fn collect_photos(inputs: &[PathBuf]) -> Result<Vec<Photo>, InputError> {
    let mut paths = Vec::new();
    for input in inputs {
        expand(input, false, &mut paths)?;
    }
    let mut seen = HashSet::new();
    paths.retain(|p| seen.insert(p.clone()));
    if paths.is_empty() {
        return Err(InputError::Empty);
    }
    let mut used: HashMap<String, u32> = HashMap::new();
    Ok(paths
        .into_iter()
        .map(|path| {
            let stem = path.file_stem().map_or_else(|| "photo".into(), |s| s.to_string_lossy().into_owned());
            // Folder names keep letters, digits, '-', '_' and '.'; anything else becomes '_'.
            let stem: String =
                stem.chars().map(|c| if c.is_alphanumeric() || "-_.".contains(c) { c } else { '_' }).collect();
            let count = used.entry(stem.clone()).or_insert(0);
            *count += 1;
            let name = if *count == 1 { stem } else { format!("{stem}-{count}") };
            Photo { path, name }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn files_folders_and_lists_expand_in_order_with_unique_names() {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        std::fs::create_dir(d.join("a")).unwrap();
        for f in ["a/x.jpg", "a/b.PNG", "a/notes.md", "x.exr", "y z.hdr"] {
            std::fs::write(d.join(f), b"").unwrap();
        }
        std::fs::write(d.join("list.txt"), "# photos\n\ny z.hdr\nmissing.jpg\na\n").unwrap();
        let photos = collect_photos(&[d.join("x.exr"), d.join("a"), d.join("list.txt")]).unwrap();
        let got: Vec<(PathBuf, &str)> =
            photos.iter().map(|p| (p.path.strip_prefix(d).unwrap().to_owned(), p.name.as_str())).collect();
        let want: Vec<(PathBuf, &str)> = vec![
            ("x.exr".into(), "x"),
            ("a/b.PNG".into(), "b"),
            ("a/x.jpg".into(), "x-2"),
            ("y z.hdr".into(), "y_z"),
            ("missing.jpg".into(), "missing"),
        ];
        assert_eq!(got, want); // the list's folder entry repeats a/b.PNG and a/x.jpg: dropped
    }

    #[test]
    fn missing_inputs_and_empty_batches_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let e = collect_photos(&[dir.path().join("nope.jpg")]).unwrap_err();
        assert!(e.to_string().contains("nope.jpg: cannot read"), "{e}");
        assert!(matches!(collect_photos(&[dir.path().to_owned()]), Err(InputError::Empty)));
    }
}
