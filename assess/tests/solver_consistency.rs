//! The assessment against the solver it was calibrated on: records of known weld height and
//! speed, and the shipped calibration against a recomputation.

use weldcheck_assess::calibration::{fit_calibration, sweep_point};
use weldcheck_assess::relation::class_run;
use weldcheck_assess::root::critical_speed;
use weldcheck_assess::{AssessOptions, CalibrateOptions, Calibration, RecordAssessment, shipped_calibration};
use weldcheck_detect::verdict::shipped_model;
use weldcheck_solver::{RunParams, simulate};

fn assess_record(rec: &weldcheck_record::Record, cal: &Calibration, opts: &AssessOptions) -> Result<RecordAssessment, weldcheck_assess::AssessError> {
    weldcheck_assess::assess_record(rec, &shipped_model().unwrap(), cal, opts)
}

fn record_of(delta_mm: f64, speed_kmh: f64) -> (weldcheck_record::Record, f64) {
    let mut p = RunParams::default();
    p.speed_kmh = speed_kmh;
    p.left.weld_mm = delta_mm;
    p.right.weld_mm = delta_mm;
    let sim = simulate(&p.validate().unwrap()).unwrap();
    let truth = sim.summary.left.max_force_kn.max(sim.summary.right.max_force_kn);
    // Through the CSV writer and reader, as a user's record would arrive.
    let text = weldcheck_record::record_to_string(&sim.to_record());
    let rec = weldcheck_record::parse_record(&text, "sim.csv", &Default::default()).unwrap();
    (rec, truth)
}

/// At 250 km/h the wheel flies off these welds and lands about 0.45 m on: the chain must read
/// the ABA over the whole passage, as the calibration's runs do, or it misses the landing's
/// peak and the force comes out 14–19 % low.
#[test]
fn estimates_match_the_solver() {
    let cal = shipped_calibration().unwrap();
    for delta in [0.15, 0.3] {
        // The critical speed by direct root-finding on the solver.
        let direct = critical_speed(&cal.solver.base, delta, cal.force_limit_kn).unwrap();
        for speed in [250.0, 350.0] {
            let (rec, truth) = record_of(delta, speed);
            // The whole chain, the detector's λ included: the force and the status.
            let a = assess_record(&rec, &cal, &AssessOptions::default()).unwrap();
            for (side, s) in a.sides() {
                let rel = (s.max_force_kn - truth).abs() / truth;
                assert!(rel < 0.10, "δ {delta} at {speed}, {side}: force {:.1} vs true {truth:.1}", s.max_force_kn);
                let expect = if truth > cal.force_limit_kn { "exceeds" } else { "ok" };
                assert_eq!(s.status.as_str(), expect, "δ {delta} at {speed}: true {truth:.1} kN");
            }
            // The height and the allowable speed are read at the weld length: at the true one
            // (0.1 m) here, so the calibration is tested apart from the detector's λ estimate.
            let mut v = weldcheck_detect::judge(&rec, &shipped_model().unwrap()).unwrap();
            (v.left_lambda_m, v.right_lambda_m) = (Some(0.1), Some(0.1));
            let a = weldcheck_assess::assess_verdict(&rec, v, &cal, &AssessOptions::default()).unwrap();
            for (side, s) in a.sides() {
                let rel = (s.max_force_kn - truth).abs() / truth;
                assert!(rel < 0.10, "δ {delta} at {speed}, {side}: force {:.1} vs true {truth:.1}", s.max_force_kn);
                assert!(s.max_force_interval_kn.0 <= truth && truth <= s.max_force_interval_kn.1,
                    "δ {delta} at {speed}: true force {truth:.1} outside {:?}", s.max_force_interval_kn);
                assert!((s.weld_height_mm - delta).abs() / delta < 0.10, "height {} vs {delta}", s.weld_height_mm);
                match direct.speed_kmh {
                    Some(v) => assert!(
                        (s.allowable_speed_kmh - v).abs() / v < 0.10,
                        "δ {delta}: allowable {:.1} vs direct critical {v:.1}",
                        s.allowable_speed_kmh
                    ),
                    // Above the 500 km/h bracket: the allowable speed must be near the top.
                    None => assert!(s.allowable_speed_kmh >= 450.0, "δ {delta}: allowable {:.1}, direct {}", s.allowable_speed_kmh, direct.bound),
                }
                let expect = if truth > cal.force_limit_kn { "exceeds" } else { "ok" };
                assert_eq!(s.status.as_str(), expect, "δ {delta} at {speed}: true {truth:.1} kN");
            }
        }
    }
}

#[test]
fn shipped_calibration_is_what_calibrate_makes() {
    let cal = shipped_calibration().unwrap();
    // Made with the default sweep and the solver's current defaults.
    let d = CalibrateOptions::default();
    let o = cal.options();
    assert_eq!((o.force_limit_kn, o.level, o.wavelength_m), (d.force_limit_kn, d.level, d.wavelength_m));
    assert_eq!(o.deltas_mm, d.deltas_mm);
    assert_eq!(o.speeds_kmh, d.speeds_kmh);
    assert_eq!(o.base, d.base, "solver defaults changed since the calibration was made: remake it");
    // A subset of sweep points, recomputed, matches to the bit.
    let n = cal.sweep.len();
    for k in [0, n / 2 + 3, n - 1] {
        let p = &cal.sweep[k];
        assert_eq!(&sweep_point(&cal.solver.base, p.delta_mm, p.speed_kmh).unwrap(), p, "sweep point {k}");
    }
    // One critical speed, re-found.
    let c = cal.critical_speeds.iter().find(|c| c.speed_kmh.is_some()).unwrap();
    assert_eq!(&critical_speed(&cal.solver.base, c.delta_mm, cal.force_limit_kn).unwrap(), c);
    // Every fit, recomputed from the shipped points, gives the shipped numbers.
    let mut refit = fit_calibration(&o, &cal.solver.base, cal.sweep.clone(), cal.critical_speeds.clone()).unwrap();
    // The class sweep: its definition the default, a few runs recomputed to the bit, its
    // master lines and coverage refitted from the shipped runs.
    let def = cal.class_sweep_definition.clone().expect("a class sweep");
    assert_eq!(Some(&def), d.classes.as_ref());
    let m = cal.class_runs.len();
    for k in [0, m / 3 + 7, m - 1] {
        let r = &cal.class_runs[k];
        assert_eq!(&class_run(&cal.solver.base, &def, &r.class, r.wavelength_m, r.delta_mm, r.speed_kmh).unwrap(), r, "class run {k}");
    }
    refit.set_class_sweep(def, cal.class_runs.clone()).unwrap();
    // The spread's bands, recomputed from its shipped points (its first points are remade by
    // `weldcheck calibrate` in tests/report.rs).
    let spread = cal.spread.as_ref().expect("a spread sweep");
    refit.set_spread(spread.definition.clone(), spread.points.clone()).unwrap();
    assert_eq!(refit, cal);
    assert_eq!(refit.to_json(), weldcheck_assess::SHIPPED_CALIBRATION);
}

#[test]
fn record_without_speed_says_how_to_give_one() {
    let (mut rec, _) = record_of(0.2, 300.0);
    rec.speed_kmh = None;
    let e = assess_record(&rec, &shipped_calibration().unwrap(), &AssessOptions::default()).unwrap_err().to_string();
    assert!(e.contains("sim.csv") && e.contains("--speed KMH") && e.contains("speed_kmh"), "{e}");
    assert!(!e.contains('\n'));
}

/// The allowable speed is where the force the assessment gives reaches the limit: a side over
/// the limit at its own speed has its allowable speed at or below that speed, one within has it
/// above or says a slower train can exceed. Convex and concave welds, small to well above the
/// largest swept (0.4 mm: the height and force extrapolated), at 150–400 km/h.
#[test]
fn the_status_and_the_allowable_speed_agree() {
    let cal = shipped_calibration().unwrap();
    for delta in [0.1, 0.3, 0.6, -0.2, -0.5] {
        for speed in [150.0, 300.0, 400.0] {
            let (rec, _) = record_of(delta, speed);
            let a = assess_record(&rec, &cal, &AssessOptions::default()).unwrap();
            for (side, s) in a.sides() {
                let (v, status) = (s.allowable_speed_kmh, s.status.as_str());
                let slower = s.notes.iter().any(|n| n.code == weldcheck_detect::NoteCode::AllowableSpeedBelowRunning);
                match status {
                    "exceeds" => assert!(v <= speed, "δ {delta} at {speed}, {side}: exceeds, allowable {v:.1}"),
                    "ok" => assert!(v >= speed || slower, "δ {delta} at {speed}, {side}: ok, allowable {v:.1}, no note"),
                    other => panic!("δ {delta} at {speed}, {side}: {other}"),
                }
            }
        }
    }
}

/// A weld above the largest swept (0.6 mm against 0.4): its height and force are extrapolated,
/// and its allowable speed is still where the solver's force at that height reaches the limit:
/// below it 10 % slower, above it 10 % faster. Read at the true weld length as in
/// `estimates_match_the_solver`. The force at the height read continues the relation's last
/// segment at every speed, as the reading itself does (before, held at the largest swept
/// weld's force, it gave 133–134 km/h; the solver's critical speed is about 83).
#[test]
fn a_weld_above_the_sweep_has_the_solvers_critical_speed() {
    let cal = shipped_calibration().unwrap();
    let delta = 0.6;
    let solver_force = |v: f64| weldcheck_assess::root::max_force_kn(&cal.solver.base, delta, v).unwrap();
    for speed in [150.0, 300.0] {
        let (rec, _) = record_of(delta, speed);
        let mut v = weldcheck_detect::judge(&rec, &shipped_model().unwrap()).unwrap();
        (v.left_lambda_m, v.right_lambda_m) = (Some(0.1), Some(0.1));
        let a = weldcheck_assess::assess_verdict(&rec, v, &cal, &AssessOptions::default()).unwrap();
        for (side, s) in a.sides() {
            assert!((s.weld_height_mm - delta).abs() / delta < 0.10, "at {speed}, {side}: height {}", s.weld_height_mm);
            let v = s.allowable_speed_kmh;
            let (slower, faster) = (solver_force(0.9 * v), solver_force(1.1 * v));
            assert!(slower < cal.force_limit_kn && faster > cal.force_limit_kn, "at {speed}, {side}: allowable {v:.1}, solver {slower:.1} kN at −10 %, {faster:.1} at +10 %");
        }
    }
}
