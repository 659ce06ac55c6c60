//! The force interval widened to the calibration's spread over drawn vehicles, tracks and rough
//! rail (how often it holds the solver's force on other draws: tests/runs.rs,
//! `on_rough_rail_the_force_interval_holds_the_solvers_force`).

use weldcheck_assess::{AssessOptions, assess_record, shipped_calibration};
use weldcheck_detect::verdict::shipped_model;

fn example() -> weldcheck_record::Record {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../data/synthetic/example_weld.csv");
    weldcheck_record::read_record(std::path::Path::new(path), &Default::default()).unwrap()
}

/// The shipped example (300 km/h): its interval is the spread band's factors about the force
/// read, with the load stated or not, and the relations' own (narrower) without the spread.
#[test]
fn the_interval_is_the_spread_bands_about_the_force_read() {
    let cal = shipped_calibration().unwrap();
    let model = shipped_model().unwrap();
    // The example carries its load in its header; without it, the load is unknown.
    let rec = example();
    let mut bare_rec = rec.clone();
    bare_rec.metadata.retain(|(k, _)| k != "wheel_load_kn");
    let spread = cal.spread.as_ref().unwrap();
    for (rec, stated) in [(&rec, true), (&bare_rec, false)] {
        let (low, high) = spread.error_quantiles(300.0, stated).unwrap();
        let a = assess_record(rec, &model, &cal, &AssessOptions::default()).unwrap();
        let s = a.left.as_ref().unwrap();
        let (lo, hi) = s.max_force_interval_kn;
        let f = s.max_force_kn;
        assert!((lo - f * (-high).exp()).abs() < 1e-9 && (hi - f * (-low).exp()).abs() < 1e-9, "{f} [{lo}, {hi}] {low} {high}");
        assert_eq!(s.force_spread_factors, Some(((-high).exp(), (-low).exp())));
        // Without the load, a note says so and how to give it; the record stays assessable.
        let said = a.notes.iter().any(|n| n.code == weldcheck_detect::NoteCode::WheelLoadNotGiven);
        assert_eq!(said, !stated, "{:?}", a.notes);
        assert!(a.reasons.is_empty(), "{:?}", a.reasons);
        // The allowable speed's interval brackets it.
        let (a_lo, a_hi) = s.allowable_speed_interval_kmh;
        assert!(a_lo <= s.allowable_speed_kmh && s.allowable_speed_kmh <= a_hi, "{:?}", s.allowable_speed_interval_kmh);
    }
    let mut bare = cal.clone();
    bare.spread = None;
    let wide = assess_record(&rec, &model, &cal, &Default::default()).unwrap();
    let narrow = assess_record(&rec, &model, &bare, &Default::default()).unwrap();
    let (w, n) = (wide.left.unwrap(), narrow.left.unwrap());
    assert_eq!(w.max_force_kn, n.max_force_kn, "the spread moves the interval, not the estimate");
    assert!(w.max_force_interval_kn.0 < n.max_force_interval_kn.0 && w.max_force_interval_kn.1 > n.max_force_interval_kn.1);
    assert!(w.allowable_speed_interval_kmh.0 <= n.allowable_speed_interval_kmh.0);
}
