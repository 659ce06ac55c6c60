//! Whatever the record and the calibration, an assessment never reports a non-finite number,
//! a negative force or a negative speed: what would give one is answered `not-assessable`
//! with no number (`null`) and a reason.

use weldcheck_assess::assessment::Status;
use weldcheck_assess::{AssessOptions, Calibration, RecordAssessment, shipped_calibration};
use weldcheck_detect::NoteCode;
use weldcheck_detect::verdict::shipped_model;
use weldcheck_record::{Record, parse_record};

fn assess_record(rec: &Record, cal: &Calibration, opts: &AssessOptions) -> Result<RecordAssessment, weldcheck_assess::AssessError> {
    weldcheck_assess::assess_record(rec, &shipped_model().unwrap(), cal, opts)
}

fn example() -> Record {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../data/synthetic/example_weld.csv")).unwrap();
    parse_record(&text, "example.csv", &Default::default()).unwrap()
}

/// Every number the assessment reports is finite, and forces and speeds are ≥ 0; a side with
/// no numbers (all NaN, written `null`) is `not-assessable` and says why.
fn all_physical(a: &RecordAssessment) {
    assert!(a.allowable_speed_kmh.is_nan() || (a.allowable_speed_kmh.is_finite() && a.allowable_speed_kmh >= 0.0), "{a:?}");
    for (_, s) in a.sides() {
        if s.max_force_kn.is_nan() {
            // Exceeds only when over the limit read as any weld.
            let exceeds_any = s.notes.iter().any(|n| n.code == NoteCode::ExceedsAnyReading);
            assert_eq!(s.status, if exceeds_any { Status::Exceeds } else { Status::NotAssessable }, "{s:?}");
            assert!(s.notes.iter().any(|n| n.code == NoteCode::EstimateOutOfRange), "{s:?}");
            continue;
        }
        let v = [
            s.max_up_aba,
            s.max_force_kn,
            s.max_force_interval_kn.0,
            s.max_force_interval_kn.1,
            s.master_line_force_kn,
            s.weld_height_mm,
            s.weld_height_interval_mm.0,
            s.weld_height_interval_mm.1,
            s.allowable_speed_kmh,
            s.allowable_speed_interval_kmh.0,
            s.allowable_speed_interval_kmh.1,
        ];
        assert!(v.iter().all(|x| x.is_finite() && *x >= 0.0), "{s:?}");
        // The study's law is given at its own limit only.
        let r = s.reference_allowable_speed_kmh;
        if a.force_limit_kn == weldcheck_assess::study::FORCE_LIMIT_KN {
            assert!(r.is_finite() && r >= 0.0, "{s:?}");
        } else {
            assert!(r.is_nan(), "{s:?}");
        }
    }
}

#[test]
fn a_speed_beyond_the_validated_range_is_not_assessable_without_numbers() {
    let cal = shipped_calibration().unwrap();
    for speed in [10_000.0, 1e308, 500.1] {
        let mut rec = example();
        rec.speed_kmh = Some(speed);
        let a = assess_record(&rec, &cal, &AssessOptions::default()).unwrap();
        assert_eq!(a.status, Status::NotAssessable);
        assert!(a.reasons.contains(&NoteCode::SpeedOutsideCalibrated), "{:?}", a.reasons);
        for (_, s) in a.sides() {
            assert!(s.max_force_kn.is_nan() && s.allowable_speed_kmh.is_nan(), "{s:?}");
            let m = &s.notes[0].message;
            assert!(m.starts_with("train speed") && m.contains("validated to 500 km/h") && m.len() < 200, "{m}");
        }
        all_physical(&a);
    }
    // Up to 500 km/h every number stays physical (the surface is validated to 500).
    for speed in [10.0, 100.0, 300.0, 450.0, 500.0] {
        let mut rec = example();
        rec.speed_kmh = Some(speed);
        all_physical(&assess_record(&rec, &cal, &AssessOptions::default()).unwrap());
    }
}

#[test]
fn an_aba_beyond_any_weld_is_not_assessable_without_numbers() {
    let cal = shipped_calibration().unwrap();
    let mut rec = example();
    let aba = rec.aba_right.as_mut().unwrap();
    let i = aba.len() / 2;
    aba[i] = 1e308;
    let a = assess_record(&rec, &cal, &AssessOptions::default()).unwrap();
    assert_ne!(a.status, Status::Ok);
    let right = a.right.as_ref().unwrap();
    // No numbers: not assessable, or (where only the weld is unknown) over the limit read as
    // any swept weld, `exceeds-any-reading`.
    assert!(right.max_force_kn.is_nan() && right.allowable_speed_kmh.is_nan(), "{right:?}");
    let exceeds_any = right.notes.iter().any(|n| n.code == NoteCode::ExceedsAnyReading);
    assert_eq!(right.status, if exceeds_any { Status::Exceeds } else { Status::NotAssessable }, "{right:?}");
    let m = &right.notes[0].message;
    assert!(m.starts_with("right rail: the weld height (mm) from the class relation would be ") && m.contains("expected at most 2 mm"), "{m}");
    assert!(a.reasons.contains(&NoteCode::EstimateOutOfRange), "{:?}", a.reasons);
    all_physical(&a);
}

#[test]
fn another_force_limit_gives_physical_numbers_or_a_refusal() {
    let cal = shipped_calibration().unwrap();
    let rec = example();
    for limit in [50.0, 60.0, 150.0, 250.0, 1e6] {
        all_physical(&assess_record(&rec, &cal, &AssessOptions { force_limit_kn: Some(limit), ..Default::default() }).unwrap());
    }
    // A limit just above the static wheel load (45 kN) is reached at any speed: allowable 0,
    // exceeds.
    let a = assess_record(&rec, &cal, &AssessOptions { force_limit_kn: Some(50.0), ..Default::default() }).unwrap();
    assert_eq!(a.allowable_speed_kmh, 0.0);
    assert_eq!(a.status.as_str(), "exceeds");
    // One at or below it is no limit: a wheel standing still would pass it.
    for limit in [20.0, 44.0] {
        let e = assess_record(&rec, &cal, &AssessOptions { force_limit_kn: Some(limit), ..Default::default() }).unwrap_err();
        assert!(e.to_string().contains("static wheel load"), "{e}");
    }
}

#[test]
fn a_quiet_record_has_a_force_interval_that_stops_at_zero() {
    // A calibration whose cross-validated spread is wider than the force: the interval's
    // lower end would be negative. (A file without the class sweep, read by the convex ABA
    // table and force surface, whose spread is `estimator.cv_rms_kn`.)
    let mut cal = shipped_calibration().unwrap();
    (cal.class_sweep_definition, cal.class_runs, cal.class_master_lines, cal.coverage) = (None, vec![], vec![], None);
    cal.estimator.cv_rms_kn = 100.0;
    let mut rec = example();
    for a in [rec.aba_left.as_mut().unwrap(), rec.aba_right.as_mut().unwrap()] {
        a.iter_mut().for_each(|v| *v *= 1e-3);
    }
    let a = assess_record(&rec, &cal, &AssessOptions::default()).unwrap();
    all_physical(&a);
    for (_, s) in a.sides() {
        assert_eq!(s.max_force_interval_kn.0, 0.0, "{s:?}");
    }
    // A thousandth of the example's ABA is below the smallest calibrated weld's: never "ok".
    assert_eq!(a.status, Status::NotAssessable);
    assert!(a.reasons.contains(&NoteCode::AbaBelowCalibrated), "{:?}", a.reasons);
}
