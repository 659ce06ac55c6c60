//! A short pass of each fuzz target, so the harness and the oracles stay in working order;
//! the long runs (10⁶ inputs) are `cargo run --release -p weldcheck-fuzz -- --cases 1000000`.

use weldcheck_fuzz::{Target, run};

#[test]
fn record_reader_survives_mutations() {
    let t = run(Target::Record, 1500, 7).unwrap_or_else(|f| panic!("{f}"));
    assert_eq!(t.accepted + t.refused, 1500);
    assert!(t.refused > 0 && t.accepted > 0, "{t:?}: mutations should both break and keep records");
}

#[test]
fn calibration_loader_survives_mutations() {
    let t = run(Target::Calibration, 400, 7).unwrap_or_else(|f| panic!("{f}"));
    assert_eq!(t.accepted + t.refused, 400);
    assert!(t.refused > 0, "{t:?}");
}

#[test]
fn model_loader_survives_mutations() {
    let t = run(Target::Model, 400, 7).unwrap_or_else(|f| panic!("{f}"));
    assert_eq!(t.accepted + t.refused, 400);
    assert!(t.refused > 0, "{t:?}");
}
