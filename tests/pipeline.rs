//! One pipeline from record to verdict: `detect` and `assess` show a weld the same way, and a
//! record outside what was calibrated or trained is `not-assessable` (exit 3) with reason
//! codes, never "ok".

use std::path::{Path, PathBuf};

use crate::util::{events, path_str, repo_root, scratch, simulated, weldcheck};

const EXAMPLE: &str = "data/synthetic/example_weld.csv";

/// The one event of a single-record `--json` run.
fn event(args: &[&str], code: i32) -> serde_json::Value {
    let run = weldcheck(args).expect_code(code);
    let mut e = events(&run.stdout);
    assert_eq!(e.len(), 1, "{}", run.stdout);
    e.remove(0)
}

fn reasons(v: &serde_json::Value) -> Vec<String> {
    v["reasons"].as_array().unwrap().iter().map(|c| c.as_str().unwrap().to_string()).collect()
}


/// The example record with each line passed through `edit` (header lines kept as they are).
fn edited_example(dir: &Path, name: &str, edit: impl Fn(&str) -> String) -> PathBuf {
    let text = std::fs::read_to_string(repo_root().join(EXAMPLE)).unwrap();
    let body: String = text.lines().map(|l| if l.starts_with('#') { format!("{l}\n") } else { format!("{}\n", edit(l)) }).collect();
    let f = dir.join(name);
    std::fs::write(&f, body).unwrap();
    f
}

#[test]
fn detect_and_assess_show_the_weld_the_same_way() {
    let d = event(&["detect", EXAMPLE, "--json"], 0);
    let a = event(&["assess", EXAMPLE, "--json"], 1);
    assert_eq!((&d["status"], &a["status"]), (&serde_json::json!("judged"), &serde_json::json!("exceeds")));
    let det = &a["detection"];
    for key in ["class", "side", "confidence", "left_delta_mm", "right_delta_mm", "left_lambda_m", "right_lambda_m", "impact_time_s"] {
        assert_eq!(d[key], det[key], "{key}: detect {d} / assess {a}");
    }
    assert_eq!(d["class"], "convex");
    assert_eq!(a["impact_time_s"], d["impact_time_s"], "one impact, found once");
    assert!(reasons(&a).is_empty() && reasons(&d).is_empty());
}

#[test]
fn a_weld_within_limits_inside_the_domain_is_ok_exit_0() {
    let dir = scratch();
    let f = simulated(dir.path(), "w01.csv", &["--weld", "0.1"]);
    let a = event(&["assess", path_str(&f), "--json"], 0);
    assert_eq!(a["status"], "ok", "{a}");
    assert!(reasons(&a).is_empty(), "{a}");
}

#[test]
fn a_field_like_record_67_kmh_2_khz_is_not_assessable() {
    // The field recordings (67 km/h, 2 kHz) are not shipped: a solver record like them.
    let dir = scratch();
    let f = simulated(dir.path(), "field_like.csv", &["--speed", "67", "--sample-rate", "2000", "--weld", "0.2"]);
    let a = event(&["assess", path_str(&f), "--json"], 3);
    assert_eq!(a["status"], "not-assessable", "{a}");
    let r = reasons(&a);
    // The detector was trained down to 2 kHz and 60 km/h; the calibration's lowest rate is 2048 Hz.
    assert!(r.contains(&"sample-rate-outside-calibrated".to_string()), "{r:?}");
    // 67 km/h is inside the calibration's 60–450 km/h; 2 kHz is below its lowest rate, 2048 Hz.
    assert!(!r.contains(&"speed-outside-calibrated".to_string()), "{r:?}");
    assert!(a["recommendation"].as_str().unwrap().starts_with("not assessable"), "{a}");
    let d = event(&["detect", path_str(&f), "--json"], 0);
    assert_eq!(d["status"], "judged", "{d}");
    assert!(reasons(&d).is_empty(), "inside the trained 60–450 km/h and 2–52 kHz: {d}");
    // Text output says so too.
    let text = weldcheck(&["assess", path_str(&f)]).expect_code(3).stdout;
    assert!(text.contains("not-assessable") && !text.contains(": ok ("), "{text}");
}

#[test]
fn a_clean_concave_weld_is_named_concave_and_assessed_with_its_sign() {
    // The model before the retrain called this clean concave weld convex (and the record's own
    // first excursion, a dip, flagged it not assessable); trained on clean records it names it.
    let dir = scratch();
    let f = simulated(dir.path(), "concave.csv", &["--weld", "-0.3"]);
    let a = event(&["assess", path_str(&f), "--json"], 0);
    assert_eq!(a["status"], "ok", "{a}");
    assert_eq!(a["detection"]["class"], "concave", "{a}");
    assert_eq!(a["detection"]["side"], "both", "{a}");
    for side in ["left", "right"] {
        assert!(a["detection"][format!("{side}_delta_mm")].as_f64().unwrap() < 0.0, "{a}");
        assert!(a[side]["weld_height_mm"].as_f64().unwrap() < 0.0, "{a}");
    }
}

#[test]
fn a_left_only_record_gets_no_right_rail_delta() {
    let dir = scratch();
    // time_s,aba_left,aba_right,force_left_kn,force_right_kn → time_s,aba_left
    let f = edited_example(dir.path(), "left_only.csv", |l| l.split(',').take(2).collect::<Vec<_>>().join(","));
    // The shipped model was trained on one-channel records too: judged, on the left alone.
    let d = event(&["detect", path_str(&f), "--json"], 0);
    assert!(d["right_delta_mm"].is_null() && d["right_lambda_m"].is_null(), "{d}");
    assert!(d["left_delta_mm"].is_number(), "{d}");
    assert!(!reasons(&d).contains(&"channels-fewer".to_string()), "{d}");
    // Read by the one-box matched filters: none missing.
    let codes: Vec<&str> = d["notes"].as_array().unwrap().iter().filter_map(|n| n["code"].as_str()).collect();
    assert!(codes.contains(&"channel-missing") && !codes.contains(&"matched-filters-missing"), "{d}");
    // The example's convex pair, seen on the left rail alone: the left rail's convex weld.
    assert_eq!((d["class"].as_str(), d["side"].as_str()), (Some("one-sided-convex"), Some("left")), "{d}");
    let right = edited_example(dir.path(), "right_only.csv", |l| {
        let c: Vec<&str> = l.split(',').collect();
        if c.len() > 2 { format!("{},{}", c[0], c[2]) } else { l.to_string() }
    });
    let r = event(&["detect", path_str(&right), "--json"], 0);
    assert_eq!((r["class"].as_str(), r["side"].as_str()), (Some("one-sided-convex"), Some("right")), "{r}");
    assert!(r["left_delta_mm"].is_null() && r["right_delta_mm"].is_number(), "{r}");
    // The calibration's relations are of two-channel records: not assessable there.
    let a = event(&["assess", path_str(&f), "--json"], 3);
    assert!(a["right"].is_null() && a["detection"]["right_delta_mm"].is_null(), "{a}");
    assert!(reasons(&a).contains(&"channels-fewer".to_string()), "{a}");
}

#[test]
fn a_record_in_g_read_as_ms2_is_not_assessable() {
    let dir = scratch();
    let g = 9.80665;
    let f = edited_example(dir.path(), "in_g.csv", |l| {
        let mut c: Vec<String> = l.split(',').map(String::from).collect();
        if let (Ok(a), Ok(b)) = (c[1].parse::<f64>(), c[2].parse::<f64>()) {
            c[1] = format!("{:.5}", a / g);
            c[2] = format!("{:.5}", b / g);
        }
        c.join(",")
    });
    let a = event(&["assess", path_str(&f), "--json"], 3);
    assert_eq!(a["status"], "not-assessable", "{a}");
    assert!(reasons(&a).contains(&"aba-below-calibrated".to_string()), "{a}");
    assert!(a["left"]["notes"].to_string().contains("check the units"), "{a}");
    // The detection inside says what `detect` says of the file, and the record gives no
    // allowable speed to clear it by.
    assert_eq!(a["detection"]["status"], "not-assessable", "{a}");
    assert!(a["allowable_speed_kmh"].is_null(), "{a}");
    let d = event(&["detect", path_str(&f), "--json"], 3);
    assert_eq!((&d["status"], &d["reasons"]), (&a["detection"]["status"], &a["detection"]["reasons"]), "{d}");
    // A side over the limit stays `exceeds` whatever its ABA (here a limit of 50 kN, under the
    // 58.6 kN this whisper reads): the ABA level is judged per side, not by the detector's word.
    let low = event(&["assess", path_str(&f), "--json", "--force-limit", "50"], 1);
    assert_eq!((&low["status"], &low["left"]["status"]), (&"exceeds".into(), &"exceeds".into()), "{low}");
    assert_eq!(low["detection"]["status"], "not-assessable", "{low}");
    // Read as g, it is the example again.
    event(&["assess", path_str(&f), "--json", "--units", "g"], 1);
}

#[test]
fn exit_codes_exceeds_over_not_assessable_over_ok_and_2_for_bad_input() {
    let dir = scratch();
    std::fs::copy(repo_root().join(EXAMPLE), dir.path().join("a.csv")).unwrap();
    // 40 km/h: below the speeds the detector was trained on and the calibration swept.
    simulated(dir.path(), "b.csv", &["--weld", "0.1", "--speed", "40"]);
    let run = weldcheck(&["assess", path_str(dir.path()), "--json"]).expect_code(1);
    let s = crate::util::json_lines(&run.stdout).pop().unwrap();
    assert_eq!((&s["exceeds"], &s["not_assessable"], &s["ok"]), (&serde_json::json!(1), &serde_json::json!(1), &serde_json::json!(0)), "{s}");
    std::fs::remove_file(dir.path().join("a.csv")).unwrap();
    weldcheck(&["assess", path_str(dir.path())]).expect_code(3);
    weldcheck(&["detect", path_str(dir.path())]).expect_code(3);
    // A bad input stays an input error.
    weldcheck(&["assess", EXAMPLE, "--speed", "-67"]).expect_code(2);
    weldcheck(&["detect", EXAMPLE, "--speed", "-67"]).expect_code(2);
}
