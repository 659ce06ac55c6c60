//! Finding the records a path names.

use std::io;
use std::path::{Path, PathBuf};

use crate::error::RecordError;

/// A file → `[file]` (whatever its extension); a folder → its `*.csv` files (extension ASCII
/// case-insensitive, not recursive, sorted by path) except a training set's manifest
/// (`manifest.csv`, `manifest_K_of_N.csv`: the labels `weldcheck generate` writes beside its
/// records, not a record), so a generated set's folder can be judged as it is.
///
/// # Errors
/// A missing path, an unreadable folder, or a folder without `*.csv` files.
pub fn list_records(path: &Path) -> Result<Vec<PathBuf>, RecordError> {
    let fail = |action, source: io::Error| match source.kind() {
        io::ErrorKind::NotFound => RecordError::NotFound {
            path: path.to_path_buf(),
        },
        _ => RecordError::Io {
            path: path.to_path_buf(),
            action,
            source,
        },
    };
    let meta = std::fs::metadata(path).map_err(|e| fail("read", e))?;
    if !meta.is_dir() {
        return Ok(vec![path.to_path_buf()]);
    }
    let mut found = Vec::new();
    for entry in std::fs::read_dir(path).map_err(|e| fail("list folder", e))? {
        let entry_path = entry.map_err(|e| fail("list folder", e))?.path();
        let is_csv = entry_path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
        if is_csv && entry_path.is_file() && !is_manifest(&entry_path) {
            found.push(entry_path);
        }
    }
    if found.is_empty() {
        return Err(RecordError::NoRecords {
            path: path.to_path_buf(),
        });
    }
    found.sort();
    Ok(found)
}

/// `manifest.csv` or `manifest_K_of_N.csv` (K, N decimal).
fn is_manifest(path: &Path) -> bool {
    let Some(stem) = path.file_stem().and_then(|s| s.to_str()) else {
        return false;
    };
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    match stem.strip_prefix("manifest") {
        Some("") => true,
        Some(rest) => rest
            .strip_prefix('_')
            .and_then(|r| r.split_once("_of_"))
            .is_some_and(|(k, n)| digits(k) && digits(n)),
        None => false,
    }
}
