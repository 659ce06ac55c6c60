//! Writing an output file atomically: readers see the old file or the new one, never half.

use std::fs::{self, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::RecordError;

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes `bytes` to `path` through a temporary file in the same folder (`.NAME.PID.N.tmp`),
/// flushed to disk and then renamed over `path`. On failure the temporary file is removed
/// and `path` is left as it was. Used for every output of the tool (records, JSON, PNG).
///
/// # Errors
/// [`RecordError::Io`] naming `path` when the folder is missing or not writable, the disk is
/// full, or `path` is a folder.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), RecordError> {
    let fail = |source: io::Error| RecordError::Io {
        path: path.to_path_buf(),
        action: "write",
        source,
    };
    let file_name = path.file_name().ok_or_else(|| {
        fail(io::Error::new(
            io::ErrorKind::InvalidInput,
            "expected a file name",
        ))
    })?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let (tmp, mut file) = create_temp(dir, &file_name.to_string_lossy()).map_err(fail)?;
    let written = file.write_all(bytes).and_then(|()| file.sync_all());
    drop(file);
    if let Err(e) = written.and_then(|()| fs::rename(&tmp, path)) {
        let _ = fs::remove_file(&tmp);
        return Err(fail(e));
    }
    // Make the rename itself durable where the platform allows; failure here loses nothing.
    if let Ok(d) = fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

fn create_temp(dir: &Path, file_name: &str) -> io::Result<(PathBuf, fs::File)> {
    loop {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(".{file_name}.{}.{n}.tmp", std::process::id()));
        match OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(file) => return Ok((tmp, file)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {}
            Err(e) => return Err(e),
        }
    }
}

/// The file a temporary file of [`write_atomic`] was to become: `.rec_000001.csv.4242.0.tmp` →
/// `rec_000001.csv`; `None` for any other name. A killed writer leaves such files behind.
pub fn temp_target(file_name: &str) -> Option<&str> {
    let inner = file_name.strip_prefix('.')?.strip_suffix(".tmp")?;
    let mut parts = inner.rsplitn(3, '.');
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let (n, pid, name) = (parts.next()?, parts.next()?, parts.next()?);
    (digits(n) && digits(pid) && !name.is_empty()).then_some(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temp_names_give_their_target() {
        let dir = std::env::temp_dir();
        let (tmp, _file) = create_temp(&dir, "rec_000001.csv").unwrap();
        let name = tmp.file_name().unwrap().to_str().unwrap().to_string();
        let _ = fs::remove_file(&tmp);
        assert_eq!(temp_target(&name), Some("rec_000001.csv"));
        for other in ["rec_000001.csv", ".rec.csv.tmp", ".x.12.tmp", ".x.a.1.tmp", "..1.2.tmp", "x.1.2.tmp"] {
            assert_eq!(temp_target(other), None, "{other}");
        }
    }
}
