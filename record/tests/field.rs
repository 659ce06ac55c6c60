//! The twelve field recordings in `shared/field/` (read in place, never copied).

use std::path::PathBuf;

use weldcheck_record::{ReadOptions, Side, list_records, read_record};

/// `../../shared/field` from this crate, or `None` (with a note) where it is absent.
pub fn field_dir() -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/field");
    if dir.is_dir() {
        Some(dir)
    } else {
        eprintln!(
            "note: {} not found; field-recording tests skipped",
            dir.display()
        );
        None
    }
}

#[test]
fn all_field_recordings_read() {
    let Some(dir) = field_dir() else { return };
    let files = list_records(&dir).unwrap().records;
    assert_eq!(files.len(), 12, "{files:?}");
    for path in &files {
        let r = read_record(path, &ReadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        let name = path.file_name().unwrap().to_string_lossy();
        let (rate, speed) = if name.starts_with("normal") {
            (1987.0, 67.0)
        } else {
            (2091.0, 68.0)
        };
        assert_eq!(r.len(), 2000, "{name}");
        assert!(
            (r.sample_rate_hz() - rate).abs() < 2.0,
            "{name}: {} Hz",
            r.sample_rate_hz()
        );
        assert_eq!(r.speed_kmh, Some(speed), "{name}");
        assert!(
            r.aba(Side::Left).is_some() && r.aba(Side::Right).is_some(),
            "{name}"
        );
        assert_eq!(r.extra.len(), 1, "{name}");
        assert_eq!(r.extra[0].0, "position_km");
        assert_eq!(r.meta("units"), Some("m/s^2"));
        assert!(r.meta("source").unwrap().contains("AVMD"));
        let peak = r
            .aba(Side::Left)
            .unwrap()
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(peak > 1.0 && peak < 1000.0, "{name}: peak {peak} m/s²");
    }
}

#[test]
fn first_field_samples_are_as_in_the_file() {
    let Some(dir) = field_dir() else { return };
    let r = read_record(&dir.join("normal_1.csv"), &ReadOptions::default()).unwrap();
    assert_eq!(&r.time_s[..3], &[0.0, 0.000503, 0.001007]);
    assert_eq!(&r.aba_left.as_ref().unwrap()[..2], &[2.480, 2.540]);
    assert_eq!(&r.aba_right.as_ref().unwrap()[..2], &[1.920, 0.130]);
    assert_eq!(r.extra[0].1[1], 1.000009);
    assert_eq!(r.meta("section"), Some("normal"));
}
