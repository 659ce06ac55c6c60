//! The class sweep's relations against the solver's truth: records of every class the
//! detector names, of other weld lengths and at other sample rates, each read with its true
//! class, side and λ (what the detector is to name), so the calibration is tested apart from
//! the classifier. Force within 10 % (2 kHz: 15 % or not assessable), the height's sign right.

use weldcheck_assess::assessment::Status;
use weldcheck_assess::{AssessOptions, assess_verdict, shipped_calibration};
use weldcheck_detect::verdict::shipped_model;
use weldcheck_detect::{Class, DefectSide, Label};
use weldcheck_solver::{RunParams, simulate};

struct Case {
    name: &'static str,
    welds_mm: [f64; 2],
    wavelength_m: f64,
    speed_kmh: f64,
    rate_hz: f64,
    label: Label,
}

fn case(name: &'static str, welds_mm: [f64; 2], class: Class, side: DefectSide) -> Case {
    Case { name, welds_mm, wavelength_m: 0.1, speed_kmh: 300.0, rate_hz: 25_600.0, label: Label { class, side } }
}

/// The worst relative force error over the case's sides (checking each side's sign), or
/// `None` when a side, or the record's sample rate, is not assessable.
fn force_error(c: &Case) -> Option<f64> {
    let mut p = RunParams::default();
    p.speed_kmh = c.speed_kmh;
    p.numerics.sample_rate_hz = c.rate_hz;
    for (rail, d) in [&mut p.left, &mut p.right].into_iter().zip(c.welds_mm) {
        rail.weld_mm = d;
        rail.wavelength_m = c.wavelength_m;
    }
    let sim = simulate(&p.validate().unwrap()).unwrap();
    let truth = [sim.summary.left.max_force_kn, sim.summary.right.max_force_kn];
    let text = weldcheck_record::record_to_string(&sim.to_record());
    let rec = weldcheck_record::parse_record(&text, "sim.csv", &Default::default()).unwrap();
    let mut v = weldcheck_detect::judge(&rec, &shipped_model().unwrap()).unwrap();
    v.label = c.label;
    let lambda = c.welds_mm.map(|d| (d != 0.0).then_some(c.wavelength_m));
    (v.left_lambda_m, v.right_lambda_m) = (lambda[0], lambda[1]);
    let a = assess_verdict(&rec, v, &shipped_calibration().unwrap(), &AssessOptions::default()).unwrap();
    if a.reasons.contains(&weldcheck_detect::NoteCode::SampleRateOutsideCalibrated) {
        println!("{}: sample rate {} Hz outside the calibrated rates: not assessable", c.name, c.rate_hz);
        return None;
    }
    let mut worst: f64 = 0.0;
    for (k, (side, s)) in a.sides().enumerate() {
        if s.status == Status::NotAssessable {
            println!("{}: {side} not assessable", c.name);
            return None;
        }
        let err = (s.max_force_kn - truth[k]) / truth[k];
        println!("{}: {side} force {:.1} kN, true {:.1} kN ({:+.1} %), height {:+.3} mm (true {:+.2})", c.name, s.max_force_kn, truth[k], 100.0 * err, s.weld_height_mm, c.welds_mm[k]);
        assert_eq!(s.weld_height_mm.signum() * c.welds_mm[k].signum(), c.welds_mm[k].signum().abs(), "{}: {side} height's sign", c.name);
        worst = worst.max(err.abs());
    }
    Some(worst)
}

#[test]
fn every_class_within_10_percent_sign_right() {
    use Class::*;
    use DefectSide::*;
    let cases = [
        case("concave -0.2", [-0.2, -0.2], Concave, Both),
        case("concave -0.3", [-0.3, -0.3], Concave, Both),
        case("one-sided convex left 0.3", [0.3, 0.0], OneSidedConvex, Left),
        case("one-sided convex right 0.2", [0.0, 0.2], OneSidedConvex, Right),
        case("one-sided concave left -0.3", [-0.3, 0.0], OneSidedConcave, Left),
        case("mixed left convex 0.3/-0.3", [0.3, -0.3], Mixed, Left),
        case("mixed right convex -0.2/0.2", [-0.2, 0.2], Mixed, Right),
    ];
    for c in &cases {
        let e = force_error(c).unwrap_or_else(|| panic!("{}: not assessable", c.name));
        assert!(e < 0.10, "{}: force {:.1} % off", c.name, 100.0 * e);
    }
}

#[test]
fn weld_lengths_and_speeds_within_10_percent() {
    for (name, l, v) in [("λ 0.05 m", 0.05, 300.0), ("λ 0.2 m", 0.2, 300.0), ("λ 0.3 m", 0.3, 300.0), ("λ 0.15 m at 120 km/h", 0.15, 120.0), ("67 km/h", 0.1, 67.0)] {
        let mut c = case(name, [0.25, 0.25], Class::Convex, DefectSide::Both);
        (c.wavelength_m, c.speed_kmh) = (l, v);
        let e = force_error(&c).unwrap_or_else(|| panic!("{name}: not assessable"));
        assert!(e < 0.10, "{name}: force {:.1} % off", 100.0 * e);
    }
}

#[test]
fn sample_rates_5_and_10_khz_within_10_percent_2_khz_within_15_or_not_assessable() {
    for (rate, bound) in [(5_000.0, 0.10), (10_000.0, 0.10), (2_048.0, 0.15), (2_000.0, 0.15)] {
        for (welds, class) in [([0.2, 0.2], Class::Convex), ([-0.2, -0.2], Class::Concave)] {
            let mut c = case(if class == Class::Convex { "convex 0.2 mm" } else { "concave -0.2 mm" }, welds, class, DefectSide::Both);
            c.rate_hz = rate;
            match force_error(&c) {
                Some(e) => assert!(e < bound, "{rate} Hz {class}: force {:.1} % off", 100.0 * e),
                None => assert!(bound > 0.10, "{rate} Hz {class}: not assessable"),
            }
        }
    }
}
