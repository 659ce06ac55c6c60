//! What the report tests share: a scratch folder and a PNG decoder.

use std::fs;
use std::path::{Path, PathBuf};

use image::RgbImage;

/// A fresh, empty folder for one test (the process id keeps two test binaries apart).
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("weldcheck-report-test-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

pub fn decode(path: &Path) -> RgbImage {
    image::open(path).expect("a decodable PNG").to_rgb8()
}
