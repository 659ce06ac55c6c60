//! Writing a finished bitmap as a PNG, whole or not at all.
//!
//! The RGB buffer is encoded in memory, written to a temporary file in the destination's folder
//! (so the final rename stays on one file system and is atomic), flushed, and renamed over the
//! destination. A reader never sees a half-written PNG, and a failure leaves any earlier PNG of
//! the same name untouched.

use std::io::Write;
use std::path::Path;

use image::ImageEncoder;
use image::codecs::png::{CompressionType, FilterType, PngEncoder};

use crate::ReportError;

/// Encodes an 8-bit RGB buffer (`width × height × 3` bytes, rows top to bottom) as PNG.
pub(crate) fn encode_png(
    path: &Path,
    rgb: &[u8],
    width: u32,
    height: u32,
) -> Result<Vec<u8>, ReportError> {
    let expected = width as usize * height as usize * 3;
    if rgb.len() != expected {
        return Err(ReportError::Bitmap {
            path: path.to_path_buf(),
            len: rgb.len(),
            expected,
            width,
            height,
        });
    }
    let mut png = Vec::with_capacity(rgb.len() / 8);
    // Plots are mostly flat colour: fast deflate with adaptive filtering is within a few percent
    // of the best size at a fraction of the time.
    PngEncoder::new_with_quality(&mut png, CompressionType::Fast, FilterType::Adaptive)
        .write_image(rgb, width, height, image::ColorType::Rgb8)
        .map_err(|source| ReportError::Encode {
            path: path.to_path_buf(),
            source,
        })?;
    Ok(png)
}

/// Writes `bytes` to `path` through a temporary file beside it and a rename
/// ([`weldcheck_record::AtomicFile`], which an interrupted run's clean-up also removes).
pub(crate) fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    if path.file_name().is_none() {
        return Err(ReportError::Invalid {
            path: path.to_path_buf(),
            message: "the path names no file".to_string(),
        });
    }
    let write_err = |e: weldcheck_record::RecordError| ReportError::Write {
        path: path.to_path_buf(),
        source: match e {
            weldcheck_record::RecordError::Io { source, .. } => source,
            other => std::io::Error::other(other.to_string()),
        },
    };
    let mut file = weldcheck_record::AtomicFile::create(path).map_err(write_err)?;
    file.write_all(bytes).map_err(|e| write_err(file.error(e)))?;
    file.commit().map_err(write_err)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::fs;
    use std::path::PathBuf;

    fn scratch_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!(
            "weldcheck-report-png-{name}-{}",
            std::process::id()
        ));
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn round_trip_and_no_temporary_left() {
        let dir = scratch_dir("ok");
        let path = dir.join("a.png");
        let rgb: Vec<u8> = (0..4 * 3 * 3).map(|i| (i * 7) as u8).collect();
        let png = encode_png(&path, &rgb, 4, 3).unwrap();
        write_atomically(&path, &png).unwrap();
        let img = image::open(&path).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (4, 3));
        assert_eq!(img.into_raw(), rgb);
        let names: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("a.png")]);
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn missing_folder_is_a_write_error_naming_the_path() {
        let path = Path::new("/nonexistent-weldcheck-folder/x/report.png");
        let err = write_atomically(path, b"png").unwrap_err();
        assert!(matches!(err, ReportError::Write { .. }));
        let msg = err.to_string();
        assert!(
            msg.starts_with("/nonexistent-weldcheck-folder/x/report.png: cannot write"),
            "{msg}"
        );
        assert!(!msg.contains('\n'));
    }

    #[test]
    fn failed_write_keeps_the_earlier_file() {
        let dir = scratch_dir("keep");
        let path = dir.join("b.png");
        fs::write(&path, b"old").unwrap();
        // A buffer too short for the size given cannot be encoded.
        assert!(encode_png(&path, &[0u8; 5], 4, 3).is_err());
        assert_eq!(fs::read(&path).unwrap(), b"old");
        fs::remove_dir_all(dir).unwrap();
    }
}
