//! The static wheel load: records of vehicles lighter and heavier than the calibration's,
//! assessed with their load stated, against the solver's truth.

use weldcheck_assess::assessment::{Status, WheelLoadSource};
use weldcheck_assess::{AssessOptions, assess_record, shipped_calibration, wheel_load};
use weldcheck_detect::verdict::shipped_model;
use weldcheck_solver::params::GRAVITY;
use weldcheck_solver::{RunParams, simulate};

/// A solver record of `delta_mm` on both rails at `speed_kmh` with the sprung mass scaled by
/// `load_factor` (its `wheel_load_kn` header checked and dropped), its static wheel load (kN),
/// its true max force (kN) and whether a wheel left the rail.
fn record_of(delta_mm: f64, speed_kmh: f64, load_factor: f64) -> (weldcheck_record::Record, f64, f64, bool) {
    let mut p = RunParams::default();
    p.speed_kmh = speed_kmh;
    p.left.weld_mm = delta_mm;
    p.right.weld_mm = delta_mm;
    p.vehicle.sprung_mass_kg *= load_factor;
    let load_kn = (p.vehicle.sprung_mass_kg + p.vehicle.wheelset_mass_kg) * GRAVITY / 2.0 * 1e-3;
    let sim = simulate(&p.validate().unwrap()).unwrap();
    let truth = sim.summary.left.max_force_kn.max(sim.summary.right.max_force_kn);
    let flew = sim.summary.left.min_force_kn == 0.0 || sim.summary.right.min_force_kn == 0.0;
    let text = weldcheck_record::record_to_string(&sim.to_record());
    let mut rec = weldcheck_record::parse_record(&text, "sim.csv", &Default::default()).unwrap();
    // The solver's record says its vehicle's load; dropped, it is a record without one.
    let header: f64 = rec.meta("wheel_load_kn").unwrap().parse().unwrap();
    assert!((header - load_kn).abs() < 1e-9 * load_kn, "header {header} kN, vehicle {load_kn} kN");
    rec.metadata.retain(|(k, _)| k != "wheel_load_kn");
    (rec, load_kn, truth, flew)
}

fn worst_error(a: &weldcheck_assess::RecordAssessment, truth: f64) -> f64 {
    a.sides().map(|(_, s)| (s.max_force_kn - truth).abs() / truth).fold(0.0, f64::max)
}

/// Sprung masses ×0.7 to ×2 (static wheel loads 33–84 kN, the validated range): with the load
/// stated the force is within 10 % of the solver's where the wheels keep contact (0.1 mm at
/// 400 km/h: within 3.2 %). Where a wheel flies off the weld and lands, at 300 km/h, the
/// landing's ABA grows with the load (0.3 mm: +5 % at ×1.5, +16 % at ×2) and the force reads up
/// to 10.1 % high: within 12 % is asserted for the landings, an open gap that a calibration
/// swept over loads would close (at 160 km/h the landings read within 2.8 %).
/// Without the load, the heaviest reads more than 10 % off (39 kN more static load).
#[test]
fn a_stated_wheel_load_moves_the_force_by_the_static_difference() {
    let cal = shipped_calibration().unwrap();
    let model = shipped_model().unwrap();
    for (delta, speed) in [(0.2, 300.0), (0.3, 300.0), (0.3, 160.0), (0.1, 400.0)] {
        for factor in [0.7, 1.25, 1.5, 1.75, 2.0] {
            let (rec, load, truth, flew) = record_of(delta, speed, factor);
            let stated = assess_record(&rec, &model, &cal, &AssessOptions { wheel_load_kn: Some(load), ..Default::default() }).unwrap();
            assert_eq!(stated.wheel_load_source, WheelLoadSource::Option);
            assert_ne!(stated.status, Status::NotAssessable, "δ {delta} at {speed}, ×{factor}: {:?}", stated.reasons);
            let e = worst_error(&stated, truth);
            println!("δ {delta} at {speed} km/h, sprung mass ×{factor} (P {load:.1} kN, wheel flew: {flew}): force within {:.1} % with the load stated", 100.0 * e);
            let bound = if flew { 0.12 } else { 0.10 };
            assert!(e < bound, "δ {delta} at {speed}, ×{factor}: {:.1} % off with the load stated", 100.0 * e);
            if factor == 2.0 {
                let unstated = assess_record(&rec, &model, &cal, &AssessOptions::default()).unwrap();
                assert_eq!(unstated.wheel_load_source, WheelLoadSource::Calibration);
                if !flew {
                    assert!(worst_error(&unstated, truth) > 0.10, "δ {delta} at {speed}: the load should matter");
                }
            }
        }
    }
}

/// The record's header gives the load when the caller does not; the caller's wins; a load
/// outside the checked range is not assessable; a bad header is an input error naming it.
#[test]
fn the_load_comes_from_the_option_the_header_or_the_calibration() {
    let cal = shipped_calibration().unwrap();
    let model = shipped_model().unwrap();
    let (mut rec, load, _, _) = record_of(0.2, 300.0, 1.5);
    rec.set_meta("wheel_load_kn", load);
    let from_header = assess_record(&rec, &model, &cal, &AssessOptions::default()).unwrap();
    assert_eq!((from_header.wheel_load_source, from_header.wheel_load_kn), (WheelLoadSource::Record, load));
    let w = wheel_load(&rec, &cal, &AssessOptions { wheel_load_kn: Some(50.0), ..Default::default() }).unwrap();
    assert_eq!((w.source, w.kn), (WheelLoadSource::Option, 50.0));
    let heavy = assess_record(&rec, &model, &cal, &AssessOptions { wheel_load_kn: Some(150.0), ..Default::default() }).unwrap();
    assert_eq!(heavy.status, Status::NotAssessable);
    assert!(heavy.reasons.contains(&weldcheck_detect::NoteCode::WheelLoadOutsideValidated));
    rec.set_meta("wheel_load_kn", "heavy");
    let e = assess_record(&rec, &model, &cal, &AssessOptions::default()).unwrap_err().to_string();
    assert!(e.contains("sim.csv") && e.contains("wheel_load_kn = heavy") && !e.contains('\n'), "{e}");
}
