//! The calibration over every class, weld length, speed and sample rate the detector names
//! (issue 16 item 3), through the whole pipeline as a user runs it, against the solver's
//! truth: records made with `weldcheck simulate`, whose printed max force per rail is the
//! truth the assessed force is held to.

use std::path::{Path, PathBuf};

use crate::util::{events, path_str, scratch, weldcheck};

/// A solver record and its true max contact force per rail, kN, [left, right].
fn simulated(dir: &Path, name: &str, flags: &[&str]) -> (PathBuf, [f64; 2]) {
    let out = dir.join(name);
    let mut args = vec!["simulate"];
    args.extend_from_slice(flags);
    args.extend_from_slice(&["--out", path_str(&out)]);
    let run = weldcheck(&args).expect_code(0);
    let force = |side: &str| {
        let line = run.stdout.lines().find(|l| l.split_whitespace().next() == Some(side) && l.contains("max force")).expect("a max force line");
        line.split_whitespace().nth(3).unwrap().parse::<f64>().unwrap()
    };
    (out, [force("left"), force("right")])
}

/// The one event `assess --json` gives for `f`, with the exit code `code`.
fn assessed(f: &Path, code: i32) -> serde_json::Value {
    let run = weldcheck(&["assess", path_str(f), "--json"]).expect_code(code);
    events(&run.stdout).remove(0)
}

fn reasons(v: &serde_json::Value) -> Vec<String> {
    v["reasons"].as_array().unwrap().iter().map(|c| c.as_str().unwrap().to_string()).collect()
}

/// The assessed force's relative error per rail against `truth`, after checking each rail's
/// weld height has the sign of `welds_mm` (0: the smooth rail of a one-sided pair).
fn errors(a: &serde_json::Value, truth: [f64; 2], welds_mm: [f64; 2]) -> [f64; 2] {
    let mut e = [0.0; 2];
    for (k, side) in ["left", "right"].into_iter().enumerate() {
        let s = &a[side];
        let f = s["max_force_kn"].as_f64().unwrap_or_else(|| panic!("{side}: no force: {a}"));
        let h = s["weld_height_mm"].as_f64().unwrap();
        assert_eq!(h.signum() * welds_mm[k].signum().abs(), welds_mm[k].signum(), "{side}: height {h} for a {} mm weld: {a}", welds_mm[k]);
        e[k] = (f - truth[k]) / truth[k];
    }
    e
}

fn within(e: [f64; 2], bound: f64) -> bool {
    e.iter().all(|x| x.abs() < bound)
}

#[test]
fn a_concave_weld_is_assessed_within_10_percent_with_its_sign() {
    let dir = scratch();
    let (f, truth) = simulated(dir.path(), "concave.csv", &["--weld", "-0.2"]);
    let a = assessed(&f, 0);
    assert_eq!((a["status"].as_str(), a["detection"]["class"].as_str()), (Some("ok"), Some("concave")), "{a}");
    let e = errors(&a, truth, [-0.2, -0.2]);
    assert!(within(e, 0.10), "{e:?}: {a}");
}

#[test]
fn long_welds_and_67_kmh_are_inside_the_calibration_within_10_percent() {
    let dir = scratch();
    for (name, flags, weld) in [
        ("l02.csv", &["--weld", "0.2", "--wavelength", "0.2"][..], 0.2),
        ("l03.csv", &["--weld", "0.3", "--wavelength", "0.3"][..], 0.3),
        ("v67.csv", &["--weld", "0.2", "--speed", "67"][..], 0.2),
    ] {
        let (f, truth) = simulated(dir.path(), name, flags);
        let run = weldcheck(&["assess", path_str(&f), "--json"]);
        let a = events(&run.stdout).remove(0);
        let r = reasons(&a);
        for code in ["wavelength-outside-calibrated", "speed-outside-calibrated", "class-outside-calibrated"] {
            assert!(!r.contains(&code.to_string()), "{name}: {code}: {a}");
        }
        let e = errors(&a, truth, [weld, weld]);
        assert!(within(e, 0.10), "{name}: {e:?}: {a}");
    }
}

/// Through the classifier, at the rates of common loggers. (The 10 kHz record read 10.9 % off
/// while the assessment read the ABA in the 10 ms impact window only, before the wheel's
/// landing 0.45 m past the weld.)
#[test]
fn records_at_5_and_10_khz_within_10_percent_and_2_khz_within_15_or_not_assessable() {
    let dir = scratch();
    for rate in ["5000", "10000"] {
        let (f, truth) = simulated(dir.path(), &format!("r{rate}.csv"), &["--weld", "0.2", "--sample-rate", rate]);
        // Inside the classifier's trained rates (2–52 kHz) and the calibration's.
        let a = assessed(&f, 0);
        assert!(!reasons(&a).contains(&"sample-rate-outside-calibrated".to_string()), "{rate}: {a}");
        let e = errors(&a, truth, [0.2, 0.2]);
        assert!(within(e, 0.10), "{rate}: {e:?}: {a}");
    }
    for rate in ["2000", "2048"] {
        let (f, truth) = simulated(dir.path(), &format!("r{rate}.csv"), &["--weld", "0.2", "--sample-rate", rate]);
        let run = weldcheck(&["assess", path_str(&f), "--json"]);
        let a = events(&run.stdout).remove(0);
        if a["status"] != "not-assessable" {
            let e = errors(&a, truth, [0.2, 0.2]);
            assert!(within(e, 0.15), "{rate}: {e:?}: {a}");
        }
    }
    // 2 kHz is below the lowest swept rate (2048 Hz): named as such.
    let (f, _) = simulated(dir.path(), "r2000b.csv", &["--weld", "0.2", "--sample-rate", "2000", "--speed", "200"]);
    assert!(reasons(&assessed(&f, 3)).contains(&"sample-rate-outside-calibrated".to_string()));
}

/// Through the shipped classifier: on these clean records it names the wrong class or side
/// (a one-sided weld as concave on both rails, a −0.3 mm dip as convex, the convex rail of a
/// mixed pair as the other, a λ 0.05 m bump as concave), so the force is read with the wrong
/// relation. With the true class the calibration is within 10 % (assess/tests/class_sweep.rs);
/// this passes since the classifier was retrained on clean records (issue 16 item 4). The
/// one-sided −0.3 mm dip is read with λ 0.075 m, between the 0.05 and 0.1 m relations; at
/// 0.05 m its ABA is above the largest swept weld's, where the ABA saturates in depth, and the
/// force is extrapolated along the relation's master line (it was 16.6 % off along the
/// saturated last segment).
#[test]
fn one_sided_mixed_deep_concave_and_short_welds_through_the_classifier() {
    let dir = scratch();
    for (name, flags, welds) in [
        ("os.csv", &["--left-weld", "0.3"][..], [0.3, 0.0]),
        ("osc.csv", &["--left-weld", "-0.3"][..], [-0.3, 0.0]),
        ("mixed.csv", &["--left-weld", "0.3", "--right-weld", "-0.3"][..], [0.3, -0.3]),
        ("concave.csv", &["--weld", "-0.3"][..], [-0.3, -0.3]),
        ("l005.csv", &["--weld", "0.2", "--wavelength", "0.05"][..], [0.2, 0.2]),
    ] {
        let (f, truth) = simulated(dir.path(), name, flags);
        let run = weldcheck(&["assess", path_str(&f), "--json"]);
        let a = events(&run.stdout).remove(0);
        assert_ne!(a["status"], "not-assessable", "{name}: {a}");
        let e = errors(&a, truth, welds);
        assert!(within(e, 0.10), "{name}: {e:?}: {a}");
    }
}
