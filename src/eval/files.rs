//! Finding ground-truth files and the predictions that belong to them.
//!
//! Ground truth is every file with one of the wanted extensions under the ground-truth folder
//! (recursively, sorted by relative path). A prediction belongs to a ground-truth file when it
//! has the same relative path, with any of the accepted extensions for predictions.

use super::EvalError;
use std::path::{Path, PathBuf};

/// A ground-truth file and its prediction.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Pair {
    /// Path relative to both folders, as found in the ground truth.
    pub name: PathBuf,
    /// The ground-truth file.
    pub gt: PathBuf,
    /// The prediction.
    pub pred: PathBuf,
}

/// Files under `dir` whose extension is one of `exts` (lower case), as paths relative to `dir`,
/// sorted.
pub fn list_files(dir: &Path, exts: &[&str]) -> Result<Vec<PathBuf>, EvalError> {
    if !dir.is_dir() {
        return Err(EvalError::NotAFolder { path: dir.to_owned() });
    }
    let mut out = Vec::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        let entries = std::fs::read_dir(&d).map_err(|reason| EvalError::Io { path: d.clone(), reason })?;
        for e in entries {
            let path = e.map_err(|reason| EvalError::Io { path: d.clone(), reason })?.path();
            if path.is_dir() {
                stack.push(path);
            } else if has_ext(&path, exts) {
                out.push(path.strip_prefix(dir).expect("listed under dir").to_owned());
            }
        }
    }
    out.sort();
    Ok(out)
}

fn has_ext(path: &Path, exts: &[&str]) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| exts.contains(&e.to_ascii_lowercase().as_str()))
}

/// Pairs every ground-truth file (`gt_exts`) under `gt_dir` — only those below a folder named
/// `within`, when given — with the prediction of the same relative path under `pred_dir` and
/// one of `pred_exts` (tried in order). Fails when there is no ground truth or a prediction is
/// missing.
pub fn pair_files(
    gt_dir: &Path,
    pred_dir: &Path,
    gt_exts: &[&str],
    pred_exts: &[&str],
    within: Option<&str>,
) -> Result<Vec<Pair>, EvalError> {
    if !pred_dir.is_dir() {
        return Err(EvalError::NotAFolder { path: pred_dir.to_owned() });
    }
    let mut names = list_files(gt_dir, gt_exts)?;
    if let Some(folder) = within {
        names.retain(|n| n.parent().is_some_and(|p| p.iter().any(|c| c == folder)));
    }
    if names.is_empty() {
        return Err(EvalError::NoGroundTruth { path: gt_dir.to_owned(), exts: gt_exts.join(", ") });
    }
    let mut pairs = Vec::with_capacity(names.len());
    let mut missing = Vec::new();
    for name in names {
        let found = pred_exts.iter().map(|e| pred_dir.join(&name).with_extension(e)).find(|p| p.is_file());
        match found {
            Some(pred) => pairs.push(Pair { gt: gt_dir.join(&name), pred, name }),
            None => missing.push(name),
        }
    }
    if let Some(first) = missing.first() {
        return Err(EvalError::MissingPrediction {
            count: missing.len(),
            total: pairs.len() + missing.len(),
            example: pred_dir.join(first).with_extension(pred_exts[0]),
            exts: pred_exts.join(" or ."),
        });
    }
    Ok(pairs)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_by_relative_path_and_reports_missing() {
        let gt = tempfile::tempdir().unwrap();
        let pred = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(gt.path().join("a")).unwrap();
        std::fs::create_dir_all(pred.path().join("a")).unwrap();
        for f in ["a/1.exr", "a/2.exr", "skip.txt"] {
            std::fs::write(gt.path().join(f), b"").unwrap();
        }
        std::fs::write(pred.path().join("a/1.png"), b"").unwrap();
        let err = pair_files(gt.path(), pred.path(), &["exr"], &["exr", "png"], None).unwrap_err().to_string();
        assert!(err.contains("1 of 2") && err.contains("2.exr"), "{err}");
        std::fs::write(pred.path().join("a/2.exr"), b"").unwrap();
        let pairs = pair_files(gt.path(), pred.path(), &["exr"], &["exr", "png"], None).unwrap();
        assert_eq!(pairs.len(), 2);
        assert_eq!(pairs[0].name, PathBuf::from("a/1.exr"));
        assert!(pairs[0].pred.ends_with("a/1.png"));
        let only_a = pair_files(gt.path(), pred.path(), &["exr"], &["exr", "png"], Some("a")).unwrap();
        assert_eq!(only_a.len(), 2);
        let only_b = pair_files(gt.path(), pred.path(), &["exr"], &["exr", "png"], Some("b")).unwrap_err().to_string();
        assert!(only_b.contains("no ground-truth"), "{only_b}");
        let none = pair_files(pred.path(), gt.path(), &["jpg"], &["jpg"], None).unwrap_err().to_string();
        assert!(none.contains("no ground-truth"), "{none}");
    }
}
