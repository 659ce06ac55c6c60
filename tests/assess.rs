//! `weldcheck assess` and `weldcheck calibrate`'s file checks.

use weldcheck_assess::shipped_calibration;
use crate::util::{path_str, scratch, weldcheck};

const EXAMPLE: &str = "data/synthetic/example_weld.csv";

#[test]
fn example_record_exceeds_with_the_contract_keys() {
    let run = weldcheck(&["assess", EXAMPLE, "--json"]).expect_code(1);
    let lines: Vec<&str> = run.stdout.lines().collect();
    assert_eq!(lines.len(), 1, "{}", run.stdout);
    let v: serde_json::Value = serde_json::from_str(lines[0]).unwrap();
    assert_eq!((&v["schema"], &v["kind"], &v["command"]), (&serde_json::json!(1), &serde_json::json!("event"), &serde_json::json!("assess")), "{v}");
    assert_eq!(v["file"], EXAMPLE);
    assert!(v["sample_rate_hz"].as_f64().is_some_and(|f| f > 0.0), "{v}");
    assert_eq!(v["speed_kmh"], 300.0);
    assert_eq!(v["status"], "exceeds");
    assert!(v["allowable_speed_kmh"].as_f64().is_some_and(|x| x > 100.0 && x < 300.0), "{v}");
    // The peaks' window reaches 1.0 m (the calibration runs' end) past the impact at 300 km/h.
    let (w, t) = (v["aba_window_s"].as_array().unwrap(), v["impact_time_s"].as_f64().unwrap());
    let (w0, w1) = (w[0].as_f64().unwrap(), w[1].as_f64().unwrap());
    assert!(w0 < t && (w1 - t - 1.0 / (300.0 / 3.6)).abs() < 1e-9, "{v}");
    for side in ["left", "right"] {
        let s = &v[side];
        for key in ["max_up_aba", "max_force_kn", "weld_height_mm", "allowable_speed_kmh"] {
            assert!(s[key].as_f64().is_some_and(|x| x > 0.0), "{side}.{key}: {v}");
        }
        let iv = s["max_force_interval_kn"].as_array().unwrap();
        assert!(iv[0].as_f64().unwrap() < s["max_force_kn"].as_f64().unwrap());
        assert_eq!(s["status"], "exceeds");
        // A convex weld's force rises with speed: over the limit from the allowable speed up.
        assert_eq!(s["over_limit_kmh"][0], s["allowable_speed_kmh"], "{side}: {v}");
        assert_eq!(s["over_limit_kmh"][1].as_f64(), Some(450.0), "{side}: {v}");
        // Every range over the limit: that one alone.
        assert_eq!(s["over_limit_ranges_kmh"], serde_json::json!([s["over_limit_kmh"]]), "{side}: {v}");
        assert!(s["master_line_force_kn"].as_f64().is_some_and(|x| x > 0.0), "the comparison force, named: {v}");
    }
}

#[test]
fn text_mode_and_speed_override() {
    // A speed outside the calibrated range is used, with a note.
    let run = weldcheck(&["assess", EXAMPLE]).expect_code(1);
    assert!(run.stdout.contains("restrict speed to") || run.stdout.contains("grind"), "{}", run.stdout);
    let run = weldcheck(&["assess", EXAMPLE, "--speed", "480", "--json"]).expect_code(3);
    let v: serde_json::Value = serde_json::from_str(run.stdout.lines().next().unwrap()).unwrap();
    assert_eq!(v["speed_kmh"], 480.0);
    let note = v["notes"].as_array().unwrap().iter().find(|n| n["code"] == "speed-outside-calibrated").expect("the speed's note");
    assert!(note["message"].as_str().unwrap().contains("outside the calibrated"), "{v}");
}

#[test]
fn folder_gives_one_line_per_record_and_a_summary() {
    let dir = scratch();
    let text = std::fs::read_to_string(crate::util::repo_root().join(EXAMPLE)).unwrap();
    std::fs::write(dir.path().join("b.csv"), &text).unwrap();
    std::fs::write(dir.path().join("a.csv"), &text).unwrap();
    let run = weldcheck(&["assess", path_str(dir.path()), "--json"]).expect_code(1);
    let lines: Vec<&str> = run.stdout.lines().collect();
    assert_eq!(lines.len(), 3, "{}", run.stdout);
    assert!(lines[0].contains("a.csv") && lines[1].contains("b.csv"));
    let s: serde_json::Value = serde_json::from_str(lines[2]).unwrap();
    assert_eq!((&s["kind"], &s["exceeds"]), (&serde_json::json!("summary"), &serde_json::json!(2)), "{s}");
}

#[test]
fn record_without_speed_is_a_usage_error() {
    let dir = scratch();
    let text = std::fs::read_to_string(crate::util::repo_root().join(EXAMPLE)).unwrap();
    let no_speed: String = text.lines().filter(|l| !l.starts_with("# speed_kmh")).map(|l| format!("{l}\n")).collect();
    let f = dir.path().join("nospeed.csv");
    std::fs::write(&f, no_speed).unwrap();
    let run = weldcheck(&["assess", path_str(&f)]).expect_code(2);
    let line = run.one_line_error();
    assert!(line.contains("nospeed.csv") && line.contains("--speed KMH"), "{line}");
    // Given on the command line, it works.
    weldcheck(&["assess", path_str(&f), "--speed", "300"]).expect_code(1);
}

#[test]
fn bad_calibration_file_is_one_line_naming_it() {
    let dir = scratch();
    let f = dir.path().join("cal.json");
    std::fs::write(&f, "{\"version\": 7}").unwrap();
    let run = weldcheck(&["assess", EXAMPLE, "--calibration", path_str(&f)]).expect_code(2);
    let line = run.one_line_error();
    assert!(line.contains("cal.json") && line.contains("version 7"), "{line}");
    std::fs::write(&f, "not json").unwrap();
    let run = weldcheck(&["assess", EXAMPLE, "--calibration", path_str(&f)]).expect_code(2);
    assert!(run.one_line_error().contains("cal.json"));
}

#[test]
fn bad_flags_are_usage_errors() {
    weldcheck(&["assess", EXAMPLE, "--speed", "-5"]).expect_code(2);
    weldcheck(&["assess", EXAMPLE, "--units", "furlongs"]).expect_code(2);
    weldcheck(&["assess", "no/such/file.csv"]).expect_code(2);
}

#[test]
fn out_of_range_calibration_values_and_speeds_are_refused_naming_them() {
    let dir = scratch();
    let mut cal: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(crate::util::repo_root().join("data/synthetic/calibration.json")).unwrap()).unwrap();
    cal["critical_speed_law"]["A"] = serde_json::json!(-1.0);
    let f = dir.path().join("cal.json");
    std::fs::write(&f, cal.to_string()).unwrap();
    let run = weldcheck(&["assess", EXAMPLE, "--calibration", path_str(&f)]).expect_code(2);
    let line = run.one_line_error();
    assert!(line.contains("cal.json: invalid calibration: critical_speed_law.A = -1: expected > 0"), "{line}");
    // A speed a train can run but the calibration does not reach: an answer, not-assessable
    // with no force (never a negative force reported "ok"); 10000 km/h is refused by the
    // reader's physical bound.
    let run = weldcheck(&["assess", EXAMPLE, "--speed", "550", "--json"]).expect_code(3);
    let v: serde_json::Value = serde_json::from_str(run.stdout.trim()).unwrap();
    assert_eq!(v["status"], "not-assessable", "{v}");
    assert!(v["reasons"].as_array().unwrap().contains(&serde_json::json!("speed-outside-calibrated")), "{v}");
    assert!(v["left"]["max_force_kn"].is_null(), "{v}");
    assert!(v["left"]["notes"][0]["message"].as_str().unwrap().contains("validated to 500 km/h"), "{v}");
    // Nor a record-level allowable speed, and the text has no NaN or infinity in it.
    assert!(v["allowable_speed_kmh"].is_null(), "{v}");
    let text = weldcheck(&["assess", EXAMPLE, "--speed", "550"]).expect_code(3).stdout;
    assert!(!text.contains("NaN") && !text.contains("inf"), "{text}");
    assert!(text.contains("no force estimate"), "{text}");
}

#[test]
fn a_stated_wheel_load_moves_the_force_and_a_bad_one_is_refused() {
    let first = |run: crate::util::Run| serde_json::from_str::<serde_json::Value>(run.stdout.lines().next().unwrap()).unwrap();
    // A solver record carries its vehicle's static load (here the calibration's own).
    let base = first(weldcheck(&["assess", EXAMPLE, "--json"]).expect_code(1));
    assert_eq!(base["wheel_load_source"], "record", "{base}");
    let p0 = base["wheel_load_kn"].as_f64().unwrap();
    assert!((p0 - shipped_calibration().unwrap().wheel_load_kn(1.0)).abs() < 1e-6, "{p0}");
    let heavy = first(weldcheck(&["assess", EXAMPLE, "--json", "--wheel-load", "70"]).expect_code(1));
    assert_eq!((&heavy["wheel_load_kn"], &heavy["wheel_load_source"]), (&serde_json::json!(70.0), &serde_json::json!("option")));
    let (f0, f1) = (base["left"]["max_force_kn"].as_f64().unwrap(), heavy["left"]["max_force_kn"].as_f64().unwrap());
    assert!((f1 - f0 - (70.0 - p0)).abs() < 1e-6, "{f0} → {f1}");
    // The same load from the record's header.
    let dir = scratch();
    let rec = dir.path().join("heavy.csv");
    let text = std::fs::read_to_string(EXAMPLE).unwrap().replacen("# wheel_load_kn = 44.9536836\n", "# wheel_load_kn = 70\n", 1);
    assert!(text.contains("# wheel_load_kn = 70\n"));
    std::fs::write(&rec, text).unwrap();
    let from_header = first(weldcheck(&["assess", path_str(&rec), "--json"]).expect_code(1));
    assert_eq!(from_header["wheel_load_source"], "record");
    assert_eq!(from_header["left"]["max_force_kn"], heavy["left"]["max_force_kn"]);
    // Outside the checked loads: not assessable, with its reason.
    let out = first(weldcheck(&["assess", EXAMPLE, "--json", "--wheel-load", "150"]).expect_code(3));
    assert!(out["reasons"].as_array().unwrap().contains(&serde_json::json!("wheel-load-outside-validated")), "{out}");
    // Its sides keep their numbers for reference but judge nothing either.
    for side in ["left", "right"] {
        assert!(out[side]["max_force_kn"].is_number(), "{out}");
        assert_eq!(out[side]["status"], "not-assessable", "{out}");
        assert!(out[side]["recommendation"].as_str().unwrap().starts_with("not assessable"), "{out}");
    }
    // No vehicle's wheel: refused, from the option or the header (naming its line), by
    // `detect` too, which reads the record alike.
    for bad in ["-3", "0", "NaN", "1e6", "4"] {
        let run = weldcheck(&["assess", EXAMPLE, "--wheel-load", bad]).expect_code(2);
        assert!(run.stderr.contains("--wheel-load") && run.stderr.contains("5 to 250 kN") && run.stderr.trim().lines().count() == 1, "{}", run.stderr);
        let text = std::fs::read_to_string(EXAMPLE).unwrap().replacen("# wheel_load_kn = 44.9536836\n", &format!("# wheel_load_kn = {bad}\n"), 1);
        std::fs::write(&rec, text).unwrap();
        for cmd in [&["assess"][..], &["assess", "--stream"], &["detect"]] {
            let run = weldcheck(&[cmd, &[path_str(&rec)]].concat()).expect_code(2);
            let line = run.one_line_error();
            assert!(line.contains("heavy.csv:5:") && line.contains("wheel_load_kn") && line.contains(&format!("\"{bad}\"")), "{cmd:?}: {line}");
        }
    }
    // A heavy-haul wheel (200 kN, above the calibration's own 170 kN limit) is read, outside
    // the validated loads; a force limit given that a wheel at rest would pass is no limit.
    let heavy = first(weldcheck(&["assess", EXAMPLE, "--json", "--wheel-load", "200"]).expect_code(3));
    assert!(heavy["reasons"].as_array().unwrap().contains(&serde_json::json!("wheel-load-outside-validated")), "{heavy}");
    let run = weldcheck(&["assess", EXAMPLE, "--force-limit", "40"]).expect_code(2);
    let line = run.one_line_error();
    assert!(line.contains("40 kN is not above") && line.contains("45.0 kN"), "{line}");
}

#[test]
fn calibrate_refuses_a_bad_system_file_before_any_run() {
    let dir = scratch();
    let cfg = dir.path().join("system.toml");
    std::fs::write(&cfg, "[vehicle]\nsprung_mass_kg = -5\n").unwrap();
    let out = dir.path().join("cal.json");
    let run = weldcheck(&["calibrate", "--config", path_str(&cfg), "--out", path_str(&out)]).expect_code(2);
    assert!(run.stderr.contains("system.toml") && run.stderr.contains("vehicle.sprung_mass_kg") && run.stderr.trim().lines().count() == 1, "{}", run.stderr);
    assert!(!out.exists(), "nothing written");
}

/// An --out calibrate cannot write is refused before the sweep (a minute), not after it.
#[test]
fn calibrate_refuses_an_unwritable_out_before_any_run() {
    let dir = scratch();
    let out = dir.path().join("missing/c.json");
    let (run, took) = crate::util::weldcheck_within(&["calibrate", "--out", path_str(&out)], std::time::Duration::from_secs(30));
    let line = run.expect_code(2).one_line_error().to_string();
    assert!(line.contains(path_str(&out)) && line.contains("--out: cannot write the calibration: folder"), "{line}");
    assert!(took < std::time::Duration::from_secs(2), "refused after {took:?}");
}

/// Deep dips (λ 0.1 m) at 400 km/h: the wheel flies over them and the force stays within the
/// limit (the solver: 112.6 and 114 kN), so the welds are `ok`, but at a lower speed the force
/// at their height reaches it (the solver: 171.4 kN at 100 km/h for −0.4 mm, 212.0 for
/// −0.6 mm). The −0.6 mm dip's estimate reaches the limit there too, and its side says a
/// slower train can exceed; the −0.4 mm one's stays under it (the relations' blend peaks
/// below 170 kN, 5 % under the solver), but its interval does not, and its side says that.
#[test]
fn a_dip_within_the_limit_at_speed_says_a_slower_train_can_exceed() {
    let dir = scratch();
    let side_of = |depth: &str| {
        let rec = dir.path().join(format!("dip{depth}.csv"));
        weldcheck(&["simulate", "--weld", depth, "--speed", "400", "--out", path_str(&rec)]).expect_code(0);
        let run = weldcheck(&["assess", path_str(&rec), "--json"]).expect_code(0);
        let v: serde_json::Value = serde_json::from_str(run.stdout.lines().next().unwrap()).unwrap();
        assert_eq!((v["status"].as_str(), v["detection"]["class"].as_str()), (Some("ok"), Some("concave")), "{v}");
        let left = v["left"].clone();
        let codes: Vec<String> = left["notes"].as_array().unwrap().iter().map(|n| n["code"].as_str().unwrap().to_string()).collect();
        // An interval's end below the lowest swept speed (60 km/h) is 0: no swept speed known safe.
        let lower = left["allowable_speed_interval_kmh"][0].as_f64().unwrap();
        assert!(lower == 0.0 || lower >= 60.0, "{lower}");
        (v, left, codes)
    };
    let (v, left, codes) = side_of("-0.6");
    let allowable = left["allowable_speed_kmh"].as_f64().unwrap();
    assert!(allowable < 400.0, "{left}");
    assert!(codes.iter().any(|c| c == "allowable-speed-below-running"), "{codes:?}");
    // The speeds it is over the limit at: from the allowable speed to below the running one.
    let over = &left["over_limit_kmh"];
    let (from, to) = (over[0].as_f64().unwrap(), over[1].as_f64().unwrap());
    assert!(from == allowable && from < to && to < 400.0, "{over}");
    assert_eq!(left["over_limit_ranges_kmh"][0], *over, "{left}");
    let range = format!("{from:.0}–{to:.0} km/h");
    assert!(v["recommendation"].as_str().unwrap().contains(&format!("a slower train can exceed ({range};")), "{v}");
    // Within the force interval it may be over the limit over every speed the solver puts
    // it over at (199 kN at 60 km/h, 173.0 at 170, 168.4 at 180), and the recommendation says so.
    let may = &left["may_exceed_kmh"];
    assert!(may[0].as_f64().unwrap() <= 60.0 && may[1].as_f64().unwrap() >= 175.0, "{may}");
    assert!(v["recommendation"].as_str().unwrap().contains("within the force interval"), "{v}");
    let (v, left, codes) = side_of("-0.4");
    assert!(left["allowable_speed_interval_kmh"][0].as_f64().unwrap() < 400.0, "{left}");
    assert!(left["max_force_interval_kn"][1].as_f64().unwrap() < 170.0, "{left}");
    let note = left["notes"].as_array().unwrap().iter().find(|n| n["code"] == "force-interval-reaches-limit").expect("the interval's note");
    assert!(note["message"].as_str().unwrap().contains("at lower speeds (up to "), "{note}");
    assert!(left["may_exceed_kmh"][1].as_f64().unwrap() >= 100.0, "{left}");
    assert!(!codes.iter().any(|c| c == "allowable-speed-below-running") && v["recommendation"].as_str().unwrap().starts_with("within limits, but the force interval reaches the limit"), "{v}");
    assert!(left["over_limit_kmh"].is_null(), "{left}");
    assert_eq!(left["over_limit_ranges_kmh"], serde_json::json!([]), "{left}");
}

/// A one-sided pair's smooth rail has no weld height of its own: its study's-law speed is the
/// law's at a vanishing height (capped at 500 km/h), not the other rail's weld's.
#[test]
fn a_one_sided_pairs_smooth_rail_has_no_study_speed_of_the_other_rails_weld() {
    let dir = scratch();
    let rec = dir.path().join("one.csv");
    weldcheck(&["simulate", "--left-weld", "0.3", "--right-weld", "0", "--speed", "300", "--out", path_str(&rec)]).expect_code(0);
    // The welded rail exceeds (the solver: 209.3 kN).
    let run = weldcheck(&["assess", path_str(&rec), "--json"]).expect_code(1);
    let v: serde_json::Value = serde_json::from_str(run.stdout.lines().next().unwrap()).unwrap();
    assert_eq!((v["detection"]["class"].as_str(), v["detection"]["side"].as_str()), (Some("one-sided-convex"), Some("left")), "{v}");
    assert_eq!(v["right"]["weld_height_mm"].as_f64(), Some(0.0), "{v}");
    assert_eq!(v["right"]["reference_allowable_speed_kmh"].as_f64(), Some(500.0), "{v}");
    assert!(v["left"]["reference_allowable_speed_kmh"].as_f64().unwrap() < 500.0, "{v}");
    // A 0.6 mm one (the sweep's largest is 0.4 mm): the smooth rail's extrapolation note names
    // what its relation is, the rail beside the weld, not a weld of its own.
    weldcheck(&["simulate", "--left-weld", "0.6", "--right-weld", "0", "--speed", "300", "--out", path_str(&rec)]).expect_code(0);
    let run = weldcheck(&["assess", path_str(&rec), "--json"]).expect_code(1);
    let v: serde_json::Value = serde_json::from_str(run.stdout.lines().next().unwrap()).unwrap();
    let note = v["right"]["notes"].as_array().unwrap().iter().find(|n| n["code"] == "height-extrapolated").expect("the smooth rail's note");
    assert!(note["message"].as_str().unwrap().contains("the smooth rail's beside the largest swept one-sided-convex weld"), "{note}");
}

/// A smooth record whose left rail reads quieter than the smallest calibrated weld while its
/// right rail does not (set seed 5's record 6, 388 km/h): units read wrong would quieten both,
/// so the left rail is a quiet smooth rail, within limits with a `quiet-rail` note, not `not
/// assessable` beside an `ok` right rail. A clean smooth pass, both rails that quiet, stays not
/// assessable: nothing tells its units.
#[test]
fn a_smooth_rail_quieter_than_any_weld_beside_a_louder_one_is_within_limits() {
    let dir = scratch();
    let set = dir.path().join("set");
    weldcheck(&["generate", "--count", "7", "--seed", "5", "--out", path_str(&set)]).expect_code(0);
    let rec = set.join("rec_000006.csv");
    let a = &crate::util::events(&weldcheck(&["assess", path_str(&rec), "--json"]).expect_code(0).stdout)[0];
    assert_eq!((&a["detection"]["class"], &a["status"]), (&"smooth".into(), &"ok".into()), "{a}");
    let codes = |side: &str| -> Vec<String> { a[side]["notes"].as_array().unwrap().iter().map(|n| n["code"].as_str().unwrap().to_string()).collect() };
    assert!(codes("left").contains(&"quiet-rail".to_string()) && !codes("right").contains(&"quiet-rail".to_string()), "{a}");
    assert_eq!((&a["left"]["status"], &a["right"]["status"]), (&"ok".into(), &"ok".into()), "{a}");
    let clean = crate::util::simulated(dir.path(), "clean.csv", &["--speed", "300"]);
    let a = &crate::util::events(&weldcheck(&["assess", path_str(&clean), "--json"]).expect_code(3).stdout)[0];
    for side in ["left", "right"] {
        assert_eq!(a[side]["status"], "not-assessable", "{a}");
    }
}

/// A 1.6 mm convex weld at 300 km/h (the solver's force about 1000 kN) whose sign the
/// detector is not sure of (0.93 < 0.95) exceeds: read as any swept weld, of either sign
/// and any length, its rails are over the 170 kN limit, so the answer is `exceeds` (exit 1)
/// with `exceeds-any-reading`, not `not-assessable`, and no allowable speed is given.
#[test]
fn a_weld_over_the_limit_read_as_any_weld_exceeds_though_its_sign_is_uncertain() {
    let dir = scratch();
    let tall = crate::util::simulated(dir.path(), "tall.csv", &["--weld", "1.6", "--speed", "300"]);
    let a = &crate::util::events(&weldcheck(&["assess", path_str(&tall), "--json"]).expect_code(1).stdout)[0];
    assert_eq!(a["status"], "exceeds", "{a}");
    let detector: Vec<&str> = a["detection"]["reasons"].as_array().unwrap().iter().map(|c| c.as_str().unwrap()).collect();
    assert!(detector.contains(&"sign-uncertain"), "the case this checks: {a}");
    for side in ["left", "right"] {
        assert_eq!(a[side]["status"], "exceeds", "{a}");
        assert!(a[side]["notes"].as_array().unwrap().iter().any(|n| n["code"] == "exceeds-any-reading"), "{a}");
        assert!(a[side]["allowable_speed_kmh"].is_null(), "{a}");
    }
    // Its sign known, a 2.0 mm weld at 450 km/h (the relation reads it beyond the solver's
    // 2 mm: no numbers) exceeds read as any convex weld.
    let taller = crate::util::simulated(dir.path(), "taller.csv", &["--weld", "2.0", "--speed", "450"]);
    let a = &crate::util::events(&weldcheck(&["assess", path_str(&taller), "--json"]).expect_code(1).stdout)[0];
    assert!(a["left"]["notes"].as_array().unwrap().iter().any(|n| n["code"] == "exceeds-any-reading"), "{a}");
    // A rail whose other rail is unseen may be the smooth rail beside the other's weld: a
    // 2.0 mm weld on the right at 150 km/h read on the left channel alone (the solver's left
    // force 147 kN) is not called over the limit.
    let one = crate::util::simulated(dir.path(), "one.csv", &["--left-weld", "0", "--right-weld", "2.0", "--speed", "150"]);
    let text = std::fs::read_to_string(&one).unwrap();
    let left_only: String = text
        .lines()
        .map(|l| if l.starts_with('#') { l.to_string() } else { l.split(',').enumerate().filter(|(i, _)| *i != 2).map(|(_, c)| c).collect::<Vec<_>>().join(",") })
        .collect::<Vec<_>>()
        .join("\n");
    let path = dir.path().join("left_only.csv");
    std::fs::write(&path, left_only).unwrap();
    let a = &crate::util::events(&weldcheck(&["assess", path_str(&path), "--json"]).expect_code(3).stdout)[0];
    assert_eq!(a["status"], "not-assessable", "{a}");
}

/// A DC-coupled sensor's offset (1 g at rest, here added to both channels of the example) is
/// the record's mean, not ABA: the force is read about it, as without it (before, 210.0 kN
/// became 213.6 and the allowable speed fell by 5 km/h).
#[test]
fn an_aba_offset_is_not_read_as_force() {
    let dir = scratch();
    let src = crate::util::repo_root().join("data/synthetic/example_weld.csv");
    let text = std::fs::read_to_string(&src).unwrap();
    let header = text.lines().find(|l| l.starts_with("time_s")).unwrap();
    let cols: Vec<usize> = header.split(',').enumerate().filter(|(_, c)| c.starts_with("aba_")).map(|(i, _)| i).collect();
    let shifted: String = text
        .lines()
        .map(|l| {
            if l.starts_with('#') || l.starts_with("time_s") {
                return l.to_string();
            }
            l.split(',').enumerate().map(|(i, v)| if cols.contains(&i) { format!("{}", v.parse::<f64>().unwrap() + 9.80665) } else { v.to_string() }).collect::<Vec<_>>().join(",")
        })
        .collect::<Vec<_>>()
        .join("\n");
    let path = dir.path().join("offset.csv");
    std::fs::write(&path, shifted).unwrap();
    let force = |p: &std::path::Path| crate::util::events(&weldcheck(&["assess", path_str(p), "--json"]).expect_code(1).stdout)[0]["left"]["max_force_kn"].as_f64().unwrap();
    let (a, b) = (force(&src), force(&path));
    assert!((a - b).abs() < 0.05, "{a} kN without the offset, {b} with it");
}

/// A triggered clip that ends before the weld's passage does (8 ms around a +0.3 mm weld at
/// 200 km/h, cut 4.8 ms past its centre, before the wheel lands): its peaks are lower bounds,
/// so its force within the limit is not an answer (`passage-cut`, not assessable, exit 3; it
/// read 158 kN `ok` against the solver's 174 kN). The whole record says exceeds, with no such
/// note.
#[test]
fn a_clip_cut_before_the_wheel_lands_is_not_judged_within_the_limit() {
    let dir = scratch();
    let whole = crate::util::simulated(dir.path(), "whole.csv", &["--weld", "0.3", "--speed", "200"]);
    let a = &crate::util::events(&weldcheck(&["assess", path_str(&whole), "--json"]).expect_code(1).stdout)[0];
    assert!(a["notes"].as_array().unwrap().iter().all(|n| n["code"] != "passage-cut"), "{a}");
    let text = std::fs::read_to_string(&whole).unwrap();
    let weld_s: f64 = text.lines().find_map(|l| l.strip_prefix("# weld_time_s = ")).unwrap().trim().parse().unwrap();
    // Cut 3.2 ms before the weld, and kept from the record's start (where the detector places
    // the weld 0.5 m early: the impact's own place still says it is cut).
    for from_s in [weld_s - 3.2e-3, 0.0] {
        let clip: String = text
            .lines()
            .filter(|l| l.starts_with('#') || l.starts_with("time_s") || l.split(',').next().unwrap().parse::<f64>().is_ok_and(|t| (from_s..=weld_s + 4.8e-3).contains(&t)))
            .collect::<Vec<_>>()
            .join("\n");
        let path = dir.path().join("clip.csv");
        std::fs::write(&path, clip).unwrap();
        let a = &crate::util::events(&weldcheck(&["assess", path_str(&path), "--json"]).expect_code(3).stdout)[0];
        assert_eq!(a["status"], "not-assessable", "from {from_s} s: {a}");
        assert!(a["reasons"].as_array().unwrap().contains(&"passage-cut".into()), "from {from_s} s: {a}");
    }
}

/// The study's critical-speed law is for its 170 kN limit: under another `--force-limit` it is
/// not given (JSON null, and the text says so), while the calibrated law is scaled.
#[test]
fn the_studys_law_is_given_only_at_its_own_limit() {
    // The example's 209.7 kN exceeds 170 kN (exit 1) and not 250 (exit 0).
    let at = |limit: &str, code: i32| {
        let run = weldcheck(&["assess", EXAMPLE, "--json", "--force-limit", limit]).expect_code(code);
        crate::util::events(&run.stdout).remove(0)
    };
    let own = at("170", 1);
    assert!(own["left"]["reference_allowable_speed_kmh"].as_f64().is_some_and(|v| v > 60.0), "{own}");
    let other = at("250", 0);
    assert!(other["left"]["reference_allowable_speed_kmh"].is_null() && other["right"]["reference_allowable_speed_kmh"].is_null(), "{other}");
    assert!(other["left"]["allowable_speed_kmh"].as_f64().is_some_and(|v| v > own["left"]["allowable_speed_kmh"].as_f64().unwrap()), "{other}");
    assert!(other["notes"].to_string().contains("the study's law, for its 170 kN, is not given"), "{other}");
    let text = weldcheck(&["assess", EXAMPLE, "--force-limit", "250"]).expect_code(0);
    assert!(text.stdout.contains("(study's law: for 170 kN only)"), "{}", text.stdout);
}
