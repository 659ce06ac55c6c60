//! Writing an output file atomically: readers see the old file or the new one, never half.

use std::fs::{self, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard};

use crate::error::RecordError;

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// The temporary files of this process not yet renamed or removed: what an interrupted run
/// leaves behind unless [`remove_unfinished`] clears it.
static UNFINISHED: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn unfinished() -> MutexGuard<'static, Vec<PathBuf>> {
    UNFINISHED.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

fn forget(tmp: &Path) {
    unfinished().retain(|p| p != tmp);
}

/// Removes every temporary file of this process's unfinished outputs ([`AtomicFile`]s not yet
/// committed or dropped) and keeps them from being made again: for an interrupted run (Ctrl-C,
/// `kill`), whose outputs then are not there at all rather than half there beside litter.
/// Returns the guard that holds the list: while it is held no new temporary file is made, so
/// the caller ends the process holding it. The number of files removed is its length before.
pub fn remove_unfinished() -> (usize, MutexGuard<'static, Vec<PathBuf>>) {
    let mut live = unfinished();
    let n = live.len();
    for tmp in live.drain(..) {
        let _ = fs::remove_file(&tmp);
    }
    (n, live)
}

/// Writes `bytes` to `path` through a temporary file in the same folder (`.NAME.PID.N.tmp`),
/// flushed to disk and then renamed over `path`. On failure the temporary file is removed
/// and `path` is left as it was. Used for every output of the tool (records, JSON, PNG).
///
/// # Errors
/// [`RecordError::Io`] naming `path` when the folder is missing or not writable, the disk is
/// full, or `path` is a folder.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), RecordError> {
    let mut file = AtomicFile::create(path)?;
    file.write_all(bytes).map_err(|e| file.error(e))?;
    file.commit()
}

/// A file written in pieces that appears whole or not at all: a temporary file beside `path`
/// (named as [`write_atomic`]'s), renamed over `path` by [`AtomicFile::commit`]; dropped
/// uncommitted (an error on the way), the temporary file is removed.
#[derive(Debug)]
pub struct AtomicFile {
    path: PathBuf,
    tmp: PathBuf,
    file: Option<fs::File>,
}

impl AtomicFile {
    /// Creates the temporary file for `path`.
    ///
    /// # Errors
    /// [`RecordError::Io`] naming `path` when the folder is missing or not writable.
    pub fn create(path: &Path) -> Result<AtomicFile, RecordError> {
        let fail = |source| io_error(path, source);
        let file_name = path.file_name().ok_or_else(|| {
            fail(io::Error::new(
                io::ErrorKind::InvalidInput,
                "expected a file name",
            ))
        })?;
        let (tmp, file) = create_temp(parent(path), &file_name.to_string_lossy()).map_err(fail)?;
        Ok(AtomicFile {
            path: path.to_path_buf(),
            tmp,
            file: Some(file),
        })
    }

    /// The error of writing this file, naming its final path.
    pub fn error(&self, source: io::Error) -> RecordError {
        io_error(&self.path, source)
    }

    /// Flushes the file to disk and renames it over its path.
    ///
    /// # Errors
    /// [`RecordError::Io`] naming the path (the disk is full, the path is a folder); the
    /// temporary file is then removed and the path left as it was.
    pub fn commit(mut self) -> Result<(), RecordError> {
        let file = self.file.take().expect("an AtomicFile is committed once");
        let synced = file.sync_all();
        drop(file);
        let renamed = synced.and_then(|()| fs::rename(&self.tmp, &self.path));
        forget(&self.tmp);
        if let Err(e) = renamed {
            let _ = fs::remove_file(&self.tmp);
            return Err(io_error(&self.path, e));
        }
        // Make the rename itself durable where the platform allows; failure here loses nothing.
        if let Ok(d) = fs::File::open(parent(&self.path)) {
            let _ = d.sync_all();
        }
        Ok(())
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file.as_mut().map_or(Ok(0), |f| f.write(buf))
    }

    fn flush(&mut self) -> io::Result<()> {
        self.file.as_mut().map_or(Ok(()), |f| f.flush())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            let _ = fs::remove_file(&self.tmp);
            forget(&self.tmp);
        }
    }
}

fn io_error(path: &Path, source: io::Error) -> RecordError {
    RecordError::Io {
        path: path.to_path_buf(),
        action: "write",
        source,
    }
}

fn parent(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// A new temporary file for `file_name` in `dir`, listed as unfinished ([`remove_unfinished`];
/// made and listed under the list's lock, so an interrupt cannot fall between the two).
fn create_temp(dir: &Path, file_name: &str) -> io::Result<(PathBuf, fs::File)> {
    let mut live = unfinished();
    loop {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!(".{file_name}.{}.{n}.tmp", std::process::id()));
        match OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(file) => {
                live.push(tmp.clone());
                return Ok((tmp, file));
            }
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
