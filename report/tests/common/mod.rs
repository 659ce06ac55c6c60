//! What the report tests share: a scratch folder and a PNG decoder.

use std::path::Path;

use image::RgbImage;
use tempfile::TempDir;

/// A fresh, empty folder for one test, removed with everything in it when the test ends.
pub fn scratch(name: &str) -> TempDir {
    tempfile::Builder::new()
        .prefix(&format!("weldcheck-report-test-{name}-"))
        .tempdir()
        .expect("a scratch folder")
}

pub fn decode(path: &Path) -> RgbImage {
    image::open(path).expect("a decodable PNG").to_rgb8()
}
