//! Finding the records a path names.

use std::io;
use std::path::{Path, PathBuf};

use crate::error::RecordError;
use crate::read::special_kind;

/// The records a path names, and the entries that looked like records but are not regular
/// files (never opened, so a FIFO without a writer cannot block the run).
#[derive(Debug, Default)]
pub struct Listing {
    /// Regular files (or links to them), sorted by path.
    pub records: Vec<PathBuf>,
    /// Entries refused, sorted by path: each is one line when displayed.
    pub refused: Vec<Refused>,
    /// A folder's subfolders (not named as records), sorted by path: not read, since the
    /// listing is not recursive, and a caller says so.
    pub subfolders: Vec<PathBuf>,
}

/// A path named as a record (or a folder's `*.csv` entry) that is not a regular file.
#[derive(Debug, thiserror::Error)]
#[error("{}: {reason}", shown_path(path))]
pub struct Refused {
    pub path: PathBuf,
    pub reason: NotRegular,
}

/// Why an entry is not a regular file.
#[derive(Debug, thiserror::Error)]
pub enum NotRegular {
    #[error("is a folder, expected a record file")]
    Folder,
    /// A FIFO, a device, a socket: the kind as [`RecordError::NotARegularFile`] names it.
    #[error("is a {0}, expected a regular record file")]
    Special(&'static str),
    /// A symbolic link whose target does not exist.
    #[error("is a symbolic link to {}, which does not exist", shown_path(target))]
    DanglingLink { target: PathBuf },
    /// A symbolic link that cannot be followed (a loop, or a target that cannot be read).
    #[error("is a symbolic link that cannot be followed: {0}")]
    BrokenLink(io::Error),
    /// Not a link, yet its metadata cannot be read.
    #[error("cannot be examined: {0}")]
    Unreadable(io::Error),
}

/// A file → itself (whatever its extension); a folder → its `*.csv` entries and its `*.parquet`
/// entries (training-set shards, each holding many records; extension ASCII case-insensitive,
/// not recursive, sorted by path) except the label files `weldcheck generate` writes beside its
/// records (a training set's `manifest.csv` and `manifest_K_of_N.csv`, a run set's `runs.csv`
/// and `run_N_welds.csv`: not records), so a generated folder can be judged as it is. A named file or
/// `*.csv` entry that is not a regular file (a folder, a FIFO, a device, a dangling or looping
/// symbolic link) goes to [`Listing::refused`] without being opened; the folder's other
/// subfolders go to [`Listing::subfolders`].
///
/// # Errors
/// A missing path, an unreadable folder, or a folder without `*.csv` or `*.parquet` entries.
pub fn list_records(path: &Path) -> Result<Listing, RecordError> {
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
        return Ok(classify_all(vec![path.to_path_buf()]));
    }
    let (mut named, mut subfolders) = (Vec::new(), Vec::new());
    for entry in std::fs::read_dir(path).map_err(|e| fail("list folder", e))? {
        let entry_path = entry.map_err(|e| fail("list folder", e))?.path();
        let is_listed = entry_path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("csv") || e.eq_ignore_ascii_case("parquet"));
        if is_listed && !is_label_file(&entry_path) {
            named.push(entry_path);
        } else if entry_path.is_dir() {
            subfolders.push(entry_path);
        }
    }
    subfolders.sort();
    if named.is_empty() {
        return Err(RecordError::NoRecords {
            path: path.to_path_buf(),
            subfolders: subfolders.len(),
        });
    }
    named.sort();
    Ok(Listing { subfolders, ..classify_all(named) })
}

fn classify_all(paths: Vec<PathBuf>) -> Listing {
    let mut listing = Listing::default();
    for path in paths {
        match not_regular(&path) {
            None => listing.records.push(path),
            Some(reason) => listing.refused.push(Refused { path, reason }),
        }
    }
    listing
}

/// Why `path` is not a regular file (after following links), or `None` if it is one. Only
/// metadata is read: nothing is opened.
fn not_regular(path: &Path) -> Option<NotRegular> {
    match std::fs::metadata(path) {
        Ok(meta) if meta.is_file() => None,
        Ok(meta) if meta.is_dir() => Some(NotRegular::Folder),
        Ok(meta) => Some(NotRegular::Special(special_kind(&meta.file_type()))),
        Err(e) => Some(match std::fs::read_link(path) {
            Ok(target) if e.kind() == io::ErrorKind::NotFound => NotRegular::DanglingLink { target },
            Ok(_) => NotRegular::BrokenLink(e),
            Err(_) => NotRegular::Unreadable(e),
        }),
    }
}

/// A path as shown in a message: control characters escaped so the message stays one line.
fn shown_path(path: &Path) -> String {
    let s = path.display().to_string();
    if s.contains(char::is_control) {
        s.escape_debug().to_string()
    } else {
        s
    }
}

/// A generated folder's label file: named `manifest.csv`, `manifest_K_of_N.csv`, `runs.csv` or
/// `run_N_welds.csv` (K, N decimal; ASCII case-insensitive) and read as one
/// ([`has_label_header`]), so a record given such a name is still a record.
fn is_label_file(path: &Path) -> bool {
    let Some(stem) = path.file_stem().and_then(|s| s.to_str()) else {
        return false;
    };
    is_label_name(&stem.to_ascii_lowercase()) && has_label_header(path)
}

/// Whether the first line after the `#` lines (within the first 100) is a label file's header:
/// a manifest's or a run set's (`file,…`) or a run's welds (`position_m,rail,…`), where a record
/// has its `time_s` column. Only a regular file is opened: any other entry (a FIFO without a
/// writer would block the open) is not a label file, so the listing refuses it as it refuses
/// any entry that is not a regular file.
fn has_label_header(path: &Path) -> bool {
    use std::io::BufRead;
    if not_regular(path).is_some() {
        return false;
    }
    let Ok(f) = std::fs::File::open(path) else { return false };
    std::io::BufReader::new(f)
        .lines()
        .take(100)
        .map_while(Result::ok)
        .map(|l| l.trim().to_ascii_lowercase())
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .is_some_and(|l| l.starts_with("file,") || l.starts_with("position_m,rail,"))
}

/// A label file's name, `stem` in lower case.
fn is_label_name(stem: &str) -> bool {
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let run_welds = stem.strip_prefix("run_").and_then(|r| r.strip_suffix("_welds")).is_some_and(digits);
    run_welds
        || stem == "runs"
        || match stem.strip_prefix("manifest") {
            Some("") => true,
            Some(rest) => rest
                .strip_prefix('_')
                .and_then(|r| r.split_once("_of_"))
                .is_some_and(|(k, n)| digits(k) && digits(n)),
            None => false,
        }
}
