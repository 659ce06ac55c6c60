//! `weldcheck generate` and `weldcheck detect` end to end.

use crate::util::{field_dir, path_str, repo_root, scratch, weldcheck};

#[test]
fn generate_is_reproducible_and_shards_join_to_the_full_set() {
    let d = scratch();
    let full = d.path().join("full");
    let shards = d.path().join("shards");
    weldcheck(&["generate", "--count", "6", "--seed", "11", "--fast", "--out", path_str(&full)]).expect_code(0);
    for k in ["0/2", "1/2"] {
        weldcheck(&["generate", "--count", "6", "--seed", "11", "--fast", "--shard", k, "--out", path_str(&shards)]).expect_code(0);
    }
    for i in 0..6 {
        let name = format!("rec_{i:06}.csv");
        let a = std::fs::read(full.join(&name)).unwrap();
        let b = std::fs::read(shards.join(&name)).unwrap();
        assert!(a == b, "{name}: same (seed, i) gave different bytes");
    }
    // The manifests' `#` lines say which shard each is; the header and rows follow.
    let rows = |p: &std::path::Path| -> Vec<String> {
        std::fs::read_to_string(p).unwrap().lines().filter(|l| !l.starts_with('#')).map(str::to_string).collect()
    };
    let whole = rows(&full.join("manifest.csv"));
    let mut joined = rows(&shards.join("manifest_0_of_2.csv"));
    let second = rows(&shards.join("manifest_1_of_2.csv"));
    assert_eq!(joined[0], second[0], "shard headers differ");
    joined.extend(second.into_iter().skip(1));
    joined[1..].sort();
    assert_eq!(joined, whole);
    assert_eq!(whole.len(), 7);
    // Classes cycle: six records, six classes.
    let classes: std::collections::BTreeSet<&str> = whole[1..].iter().map(|r| r.split(',').nth(1).unwrap()).collect();
    assert_eq!(classes.len(), 6, "{classes:?}");
    // The set's folder is judged as generate wrote it: one verdict a record, manifests skipped.
    for dir in [&full, &shards] {
        let r = weldcheck(&["detect", path_str(dir), "--json"]).expect_answered();
        assert_eq!(crate::util::events(&r.stdout).len(), 6, "{}{}", r.stdout, r.stderr);
    }
    // `evaluate` scores the same verdicts against the manifest: its accuracy is the share of
    // detect's lines whose class and side are the manifest's.
    let verdicts = weldcheck(&["detect", path_str(&full), "--json"]).expect_answered().stdout;
    let right = crate::util::events(&verdicts)
        .into_iter()
        .filter(|v| {
            let file = std::path::Path::new(v["file"].as_str().unwrap()).file_name().unwrap().to_str().unwrap().to_string();
            let row = whole.iter().find(|r| r.starts_with(&format!("{file},"))).unwrap();
            let cols: Vec<&str> = row.split(',').collect();
            v["class"] == cols[1] && v["side"] == cols[2]
        })
        .count();
    let r = weldcheck(&["evaluate", path_str(&full)]).expect_code(0);
    let expect = format!("accuracy (class and side): {:.2} %", 100.0 * right as f64 / 6.0);
    assert!(r.stdout.contains("(6 records)") && r.stdout.contains(&expect), "{expect}\n{}", r.stdout);
    // `--as-detect` scores detect's own answers: the same classes, and the δ error of detect's
    // lines (phase-averaged) against the manifest, over the rails of |δ| ≥ 0.1 mm of the records
    // whose class and side are right.
    let as_detect = weldcheck(&["evaluate", path_str(&full), "--as-detect"]).expect_code(0).stdout;
    assert!(as_detect.contains("(6 records), judged as `detect` judges them") && as_detect.contains(&expect), "{as_detect}");
    assert!(!r.stdout.contains("judged as"), "{}", r.stdout);
    let mut err2 = Vec::new();
    for v in crate::util::events(&verdicts) {
        let file = std::path::Path::new(v["file"].as_str().unwrap()).file_name().unwrap().to_str().unwrap().to_string();
        let row = whole.iter().find(|r| r.starts_with(&format!("{file},"))).unwrap();
        let cols: Vec<&str> = row.split(',').collect();
        // A one-channel record is scored on the rail it has (`Sample::as_recorded`): left to
        // the unit tests here; seed 11's six are two-channel records.
        assert!(v["left_delta_mm"].is_f64() && v["right_delta_mm"].is_f64(), "{v}");
        if v["class"] != cols[1] || v["side"] != cols[2] {
            continue;
        }
        for (key, truth) in [("left_delta_mm", cols[3]), ("right_delta_mm", cols[4])] {
            let truth: f64 = truth.parse().unwrap();
            if truth.abs() >= 0.1 {
                err2.push(((v[key].as_f64().unwrap() - truth) / truth).powi(2));
            }
        }
    }
    assert!(!err2.is_empty());
    let rms = (err2.iter().sum::<f64>() / err2.len() as f64).sqrt();
    let line = format!("records classed right: {:.1} %", 100.0 * rms);
    assert!(as_detect.contains(&line), "{line}\n{as_detect}");
    let r = weldcheck(&["evaluate", path_str(&d.path().join("nowhere"))]).expect_code(2);
    assert!(r.stderr.contains("nowhere") && r.stderr.lines().count() == 1, "{}", r.stderr);
}

#[test]
fn the_fixed_system_test_sets_configs_are_valid() {
    // data/synthetic/README.md's other wheelset, track and build: each parses and changes
    // what it says it changes.
    let dir = repo_root().join("data/synthetic/systems");
    for (file, key) in [("other_wheelset.toml", "axle_box_mass_kg = 150.0"), ("other_track.toml", "fastener_damping_ns_per_m = 100000.0"), ("other_build.toml", "seat_spacing_m = 0.625")] {
        let r = weldcheck(&["simulate", "--config", path_str(&dir.join(file)), "--print-config"]).expect_code(0);
        assert!(r.stdout.contains(key), "{file}: {}", r.stdout);
    }
}

#[test]
fn generate_draws_its_cases_on_top_of_a_config_file() {
    let d = scratch();
    let cfg = d.path().join("vehicle.toml");
    std::fs::write(&cfg, "[vehicle.wheelset]\naxle_box_mass_kg = 150.0\n[left]\nmeasured = { position_m = [0.0, 0.05, 0.1], height_mm = [0.0, 0.3, 0.0] }\n").unwrap();
    let make = |name: &str, extra: &[&str]| {
        let out = d.path().join(name);
        let mut args = vec!["generate", "--count", "2", "--seed", "11", "--fast", "--out", path_str(&out)];
        args.extend_from_slice(extra);
        weldcheck(&args).expect_code(0);
        out
    };
    let fixed = make("fixed", &["--config", path_str(&cfg), "--fixed-system"]);
    let varied = make("varied", &["--config", path_str(&cfg)]);
    let plain = make("plain", &[]);
    let header = |dir: &std::path::Path, key: &str| -> f64 {
        let text = std::fs::read_to_string(dir.join("rec_000001.csv")).unwrap();
        let line = text.lines().find(|l| l.starts_with(&format!("# param.{key} = "))).unwrap_or_else(|| panic!("{key} not in the header"));
        line.rsplit(' ').next().unwrap().parse().unwrap()
    };
    assert_eq!(header(&fixed, "vehicle.wheelset.axle_box_mass_kg"), 150.0, "the base file's vehicle is used");
    assert_eq!(header(&fixed, "track.fastener_damping_ns_per_m"), 400e3, "a fixed system keeps the track");
    // By default the system is drawn about the base file's: axle boxes 60–200 kg about the
    // reference's 150 kg, as a factor on the file's 150 kg.
    let m = header(&varied, "vehicle.wheelset.axle_box_mass_kg");
    assert!(m != 150.0 && (60.0 - 1e-9..=200.0 + 1e-9).contains(&m), "{m}");
    assert_ne!(header(&varied, "track.fastener_damping_ns_per_m"), 400e3);
    let text = std::fs::read_to_string(fixed.join("rec_000001.csv")).unwrap();
    assert!(text.contains("# param.left.measured = none"), "the drawn weld replaces a measured one");
    // Same drawn cases (labels) in all three, other vehicles (records).
    let labels = |p: &std::path::Path| -> Vec<String> {
        std::fs::read_to_string(p.join("manifest.csv")).unwrap().lines().map(|l| l.split(',').take(8).collect::<Vec<_>>().join(",")).collect()
    };
    assert_eq!(labels(&fixed), labels(&plain));
    assert_eq!(labels(&varied), labels(&plain));
    let rec = |p: &std::path::Path| std::fs::read(p.join("rec_000001.csv")).unwrap();
    assert_ne!(rec(&fixed), rec(&plain));
    assert_ne!(rec(&varied), rec(&fixed));
    // A base file out of range fails once, up front, naming the parameter; nothing is written.
    std::fs::write(&cfg, "[vehicle.wheelset]\naxle_box_mass_kg = -1.0\n").unwrap();
    let bad = d.path().join("bad");
    let r = weldcheck(&["generate", "--count", "2", "--seed", "11", "--config", path_str(&cfg), "--out", path_str(&bad)]).expect_code(2);
    let line = r.one_line_error();
    assert!(line.contains("vehicle.toml") && line.contains("axle_box_mass_kg"), "{line}");
    assert!(!bad.exists(), "no folder for a set that cannot be made");
}

#[test]
fn generate_names_the_record_that_could_not_be_made() {
    // Valid as a base, but a wheel load factor above 40/39 takes the sprung mass past its range.
    let d = scratch();
    let cfg = d.path().join("heavy.toml");
    std::fs::write(&cfg, "[vehicle]\nsprung_mass_kg = 39000.0\n").unwrap();
    let out = d.path().join("set");
    let r = weldcheck(&["generate", "--count", "12", "--seed", "11", "--fast", "--config", path_str(&cfg), "--out", path_str(&out)]).expect_code(2);
    let line = r.one_line_error();
    assert!(line.contains("record ") && line.contains("vehicle.sprung_mass_kg"), "the failure itself, not that others stopped: {line}");
    assert!(!out.join("manifest.csv").exists(), "no manifest for a set that was not made whole");
}

#[test]
fn json_has_the_documented_keys() {
    let r = weldcheck(&["detect", "data/synthetic/example_weld.csv", "--json"]).expect_code(0);
    let lines: Vec<&str> = r.stdout.lines().collect();
    assert_eq!(lines.len(), 1, "{}", r.stdout);
    let v: serde_json::Value = serde_json::from_str(lines[0]).unwrap();
    for k in ["schema", "kind", "command", "file", "speed_kmh", "sample_rate_hz", "class", "side", "confidence", "left_delta_mm", "right_delta_mm", "impact_time_s", "notes"] {
        assert!(v.get(k).is_some(), "key {k} missing in {v}");
    }
    assert_eq!((&v["schema"], &v["kind"], &v["speed_kmh"]), (&serde_json::json!(1), &serde_json::json!("event"), &serde_json::json!(300.0)), "{v}");
    assert!(v.get("features_used").is_none(), "features_used only with --features: {v}");
    let r = weldcheck(&["detect", "data/synthetic/example_weld.csv", "--json", "--features"]).expect_code(0);
    let with: serde_json::Value = serde_json::from_str(r.stdout.trim()).unwrap();
    assert!(with["features_used"].as_array().is_some_and(|a| !a.is_empty() && a.iter().all(|n| n.is_string())), "{with}");
    // The example is a 0.3 mm convex weld on both rails at 300 km/h.
    assert_eq!(v["class"], "convex", "{v}");
    assert_eq!(v["side"], "both", "{v}");
    let conf = v["confidence"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&conf), "{v}");
    for k in ["left_delta_mm", "right_delta_mm"] {
        let d = v[k].as_f64().unwrap();
        assert!(d > 0.15 && d < 0.5, "{k} = {d}");
    }
}

#[test]
fn folder_gives_one_line_per_record() {
    let d = scratch();
    let src = repo_root().join("data/synthetic/example_weld.csv");
    for n in ["a.csv", "b.csv"] {
        std::fs::copy(&src, d.path().join(n)).unwrap();
    }
    let r = weldcheck(&["detect", path_str(d.path()), "--json"]).expect_code(0);
    let files: Vec<String> = crate::util::events(&r.stdout).iter().map(|v| v["file"].as_str().unwrap().to_string()).collect();
    assert_eq!(files.len(), 2, "{}", r.stdout);
    assert!(files[0].ends_with("a.csv") && files[1].ends_with("b.csv"), "{files:?}");
}

#[test]
fn bad_file_is_a_one_line_error_with_exit_2() {
    let d = scratch();
    let p = d.path().join("bad.csv");
    std::fs::write(&p, "time_s,aba_left,aba_right\n0.0,1.0,oops\n").unwrap();
    let r = weldcheck(&["detect", path_str(&p)]).expect_code(2);
    let line = r.one_line_error();
    assert!(line.contains("bad.csv"), "{line}");
}

/// A bad value after a blank and a `#` line is named by its own line (6), read whole and as a
/// stream (the CSV layer alone names the row before the skipped lines, 4).
#[test]
fn a_bad_row_after_blank_and_comment_lines_is_named_by_its_own_line() {
    let d = scratch();
    let p = d.path().join("b.csv");
    std::fs::write(&p, "# speed_kmh = 300\ntime_s,aba_left\n0,1\n\n# c\n0.002,oops\n").unwrap();
    for stream in [false, true] {
        let args: &[&str] = if stream { &["detect", path_str(&p), "--stream"] } else { &["detect", path_str(&p)] };
        let r = weldcheck(args).expect_code(2);
        let line = r.one_line_error();
        assert!(line.contains("b.csv:6: column aba_left: expected a number, found \"oops\""), "stream {stream}: {line}");
    }
}

/// Open (issue 16): the shipped detector names all 20 events its scan finds in the twelve
/// field recordings a defect with confidence ≥ 0.5, 6 of them judged and 14 not assessable (an
/// uncertain sign, or a scanned event kept as the likelier weld, `weak-evidence`). Before the
/// scan's prediction residuals it was 21 of 21 (9 judged);
/// the model before this one (72000 records rolled from rest) named 19 of 22; before the
/// weak-evidence rule and each event's cut at its own impact it was 11 of 13. They carry no
/// weld labels; `assess` calls every one of them not assessable (for their sample rate,
/// 1987 Hz, below the calibration's lowest, 2048 Hz, among other reasons), exit 3, so no
/// verdict says ok or exceeds.
#[test]
#[ignore = "open: 20 of 20 field events named a confident defect by the shipped detector (issue 16)"]
fn field_recordings_are_not_confident_defects() {
    let Some(dir) = field_dir() else {
        eprintln!("no ../shared/field beside this checkout: skipped");
        return;
    };
    let r = weldcheck(&["detect", path_str(&dir), "--json"]);
    let mut n = 0;
    for v in crate::util::events(&r.stdout) {
        n += 1;
        let conf = v["confidence"].as_f64().unwrap();
        assert!(v["class"] == "smooth" || conf < 0.5, "field recording judged a confident defect: {v}");
    }
    assert!(n > 0, "no field verdicts: {}", r.stderr);
}

/// The boxes' paths over a weld on one rail, from the solver: the weld side's box follows the
/// weld (up over a proud one, down into a sunk one); the smooth side's box moves the other way
/// and less, as the wheelset rolls about the smooth wheel's contact (the boxes sit outside the
/// wheels).
#[test]
fn box_paths_follow_a_one_sided_weld() {
    use weldcheck_detect::{ImpactOptions, extract, feature_names};
    use weldcheck_solver::{RunParams, simulate};
    let names = feature_names();
    let get = |v: &[f64], n: &str| v[names.iter().position(|x| x == n).unwrap()];
    let run = |delta: f64| {
        let mut p = RunParams::default();
        p.speed_kmh = 250.0;
        p.left.weld_mm = delta;
        p.left.wavelength_m = 0.2;
        let sim = simulate(&p.validate().unwrap()).unwrap();
        extract(&sim.to_record(), &ImpactOptions::default()).unwrap()
    };
    let smooth = run(0.0);
    let smooth_um = get(&smooth.values, "left.path_main_um").abs().max(get(&smooth.values, "right.path_main_um").abs());
    for delta in [0.15, -0.15] {
        let f = run(delta);
        let (l, r) = (get(&f.values, "left.path_main_um"), get(&f.values, "right.path_main_um"));
        assert_eq!(l.signum(), delta.signum(), "left {l} µm, right {r} µm for δ {delta} mm");
        assert_eq!(r.signum(), -delta.signum(), "left {l} µm, right {r} µm for δ {delta} mm");
        // The far box rides the smooth rail: the wheelset rolls about that wheel's contact,
        // so the box moves the other way and less (how much less depends on the bounce that
        // comes with the roll: near half for a concave weld flown over).
        assert!(r.abs() < l.abs(), "left {l} µm, right {r} µm");
        // Against the same track without the weld (only the sleepers' passing moves the box).
        assert!(l.abs() > 5.0 * smooth_um, "left {l} µm, smooth rail {smooth_um} µm");
    }
}

/// A missing argument is named on the one error line (clap lists them below its first line).
#[test]
fn missing_arguments_are_named_on_the_error_line() {
    let r = weldcheck(&["train"]).expect_code(2);
    let line = r.one_line_error();
    assert!(line.contains("<DIRS>") && line.contains("--out"), "{line}");
    let r = weldcheck(&["detect"]).expect_code(2);
    assert!(r.one_line_error().contains("<PATH>"), "{}", r.one_line_error());
}

#[test]
fn a_model_trained_on_a_small_set_without_folds_is_one_detect_reads() {
    // 60 records leave speed bands without smooth records (no background for their filters):
    // their Ledoit–Wolf shrinkage was NaN, written as null, and detect refused the model.
    let dir = scratch();
    let set = dir.path().join("set");
    weldcheck(&["generate", "--count", "60", "--seed", "3", "--out", path_str(&set), "--fast"]).expect_code(0);
    let model = dir.path().join("m.json");
    let run = weldcheck(&[
        "train", path_str(&set), "--out", path_str(&model), "--folds", "0", "--smooth-folds", "0", "--rounds", "5", "--height-rounds", "5",
    ])
    .expect_code(0);
    assert!(!run.stdout.contains("NaN"), "{}", run.stdout);
    let run = weldcheck(&["detect", "--model", path_str(&model), "data/synthetic/example_weld.csv", "--json"]);
    assert_ne!(run.code, 2, "{}", run.stderr);
    assert!(run.stderr.is_empty(), "{}", run.stderr);
}

/// Notes are `{code, message}` objects (docs/output.md); text output prints the message.
#[test]
fn notes_are_codes_and_messages() {
    // 40 km/h is outside the trained speeds (60–450 km/h): not assessable, exit 3, with the reason's code.
    let r = weldcheck(&["detect", "data/synthetic/example_weld.csv", "--json", "--speed", "40"]).expect_code(3);
    let v: serde_json::Value = serde_json::from_str(r.stdout.trim()).unwrap();
    let notes = v["notes"].as_array().unwrap();
    assert!(notes.iter().all(|n| n["code"].is_string() && n["message"].is_string()), "{v}");
    let n = notes.iter().find(|n| n["code"] == "speed-outside-trained").expect("the speed's note");
    assert_eq!(v["status"], "not-assessable", "{v}");
    assert_eq!(v["reasons"], serde_json::json!(["speed-outside-trained"]), "{v}");
    let text = weldcheck(&["detect", "data/synthetic/example_weld.csv", "--speed", "40"]).expect_code(3).stdout;
    assert!(text.contains(&format!("note: {}", n["message"].as_str().unwrap())), "{text}");
}

/// A record in g read as m/s² (its header says m/s²): a +0.3 mm weld at 300 km/h looks like a
/// weld of under 0.1 mm, its ABA peak (43 m/s²) below the smallest calibrated weld's (60.6).
/// `detect` says not assessable (exit 3) with `aba-below-calibrated` on both rails, as
/// `assess` says of each side; read in g (`--units g`) it is judged, +0.3 mm or more.
#[test]
fn a_record_in_g_read_as_m_s2_is_not_assessable_and_says_check_the_units() {
    let dir = scratch();
    let rec = crate::util::simulated(dir.path(), "weld.csv", &["--weld", "0.3", "--speed", "300"]);
    let text = std::fs::read_to_string(&rec).unwrap();
    let mut lines = text.lines();
    let mut out: Vec<String> = lines.by_ref().take_while(|l| l.starts_with('#')).map(str::to_string).collect();
    let header: Vec<&str> = text.lines().find(|l| !l.starts_with('#')).unwrap().split(',').collect();
    out.push(header.join(","));
    for l in lines {
        let v: Vec<String> = l.split(',').zip(&header).map(|(x, h)| if h.starts_with("aba_") { format!("{}", x.parse::<f64>().unwrap() / 9.81) } else { x.to_string() }).collect();
        out.push(v.join(","));
    }
    let in_g = dir.path().join("in_g.csv");
    std::fs::write(&in_g, out.join("\n") + "\n").unwrap();
    let v = &crate::util::events(&weldcheck(&["detect", path_str(&in_g), "--json"]).expect_code(3).stdout)[0];
    assert_eq!(v["status"], "not-assessable", "{v}");
    let notes: Vec<&str> = v["notes"].as_array().unwrap().iter().filter(|n| n["code"] == "aba-below-calibrated").map(|n| n["message"].as_str().unwrap()).collect();
    assert_eq!(notes.len(), 2, "{v}");
    assert!(notes.iter().all(|m| m.contains("check the units")), "{notes:?}");
    let a = &crate::util::events(&weldcheck(&["assess", path_str(&in_g), "--json"]).expect_code(3).stdout)[0];
    for side in ["left", "right"] {
        assert_eq!(a[side]["status"], "not-assessable", "{a}");
    }
    let v = &crate::util::events(&weldcheck(&["detect", path_str(&in_g), "--json", "--units", "g"]).expect_code(0).stdout)[0];
    assert_eq!(v["status"], "judged", "{v}");
    assert!(v["left_delta_mm"].as_f64().unwrap() > 0.25, "{v}");
}

/// A weld taller than any the detector was trained on (1.2 mm against `generate`'s 0.05–0.5
/// mm): its trees hold δ near 0.5 mm, so `detect` says not assessable with
/// `height-above-trained` on each rail, naming the relation's taller height; `assess` reads the
/// force on the relation (exceeds, exit 1) and carries the same note in its detection. A weld
/// inside the trained heights gets no such note.
#[test]
fn a_weld_taller_than_the_trained_ones_is_not_assessable_by_detect_and_exceeds_by_assess() {
    let dir = scratch();
    let tall = crate::util::simulated(dir.path(), "tall.csv", &["--weld", "1.2", "--speed", "300"]);
    let v = &crate::util::events(&weldcheck(&["detect", path_str(&tall), "--json"]).expect_code(3).stdout)[0];
    assert_eq!(v["status"], "not-assessable", "{v}");
    assert_eq!(v["reasons"], serde_json::json!(["height-above-trained"]), "{v}");
    let notes: Vec<&str> = v["notes"].as_array().unwrap().iter().filter(|n| n["code"] == "height-above-trained").map(|n| n["message"].as_str().unwrap()).collect();
    assert_eq!(notes.len(), 2, "{v}");
    assert!(v["left_delta_mm"].as_f64().unwrap() <= 0.6, "the trees hold δ near the trained top: {v}");
    let a = &crate::util::events(&weldcheck(&["assess", path_str(&tall), "--json"]).expect_code(1).stdout)[0];
    assert_eq!(a["status"], "exceeds", "{a}");
    assert_eq!(a["detection"]["reasons"], serde_json::json!(["height-above-trained"]), "{a}");
    for side in ["left", "right"] {
        let h = a[side]["weld_height_mm"].as_f64().unwrap();
        assert!(h > 0.8 && notes.iter().any(|m| m.contains(&format!("{h:.2} mm weld"))), "{side}: {h} {notes:?}");
    }
    // A weld the relation reads beyond the solver's 2 mm: no numbers on the side, and still
    // the note (it was dropped with the numbers).
    let taller = crate::util::simulated(dir.path(), "taller.csv", &["--weld", "2.0", "--speed", "300"]);
    let v = &crate::util::events(&weldcheck(&["detect", path_str(&taller), "--json"]).expect_code(3).stdout)[0];
    let notes: Vec<&str> = v["notes"].as_array().unwrap().iter().filter(|n| n["code"] == "height-above-trained").map(|n| n["message"].as_str().unwrap()).collect();
    assert!(notes.len() == 2 && notes.iter().all(|m| m.contains("beyond the solver's 2 mm")), "{v}");
    let inside = crate::util::simulated(dir.path(), "inside.csv", &["--weld", "0.4", "--speed", "300"]);
    let v = &crate::util::events(&weldcheck(&["detect", path_str(&inside), "--json"]).expect_code(0).stdout)[0];
    assert!(!v["notes"].to_string().contains("height-above-trained"), "{v}");
}

/// A clip one event window long is judged whole whether it is read whole or as a stream: the
/// same JSON line from both, for `detect` and `assess` (a stream judged it on a scanned
/// window before, and gave δ 0.3785 mm against 0.3805 and another sample rate).
#[test]
fn a_clip_read_as_a_stream_gives_the_same_answer_as_read_whole() {
    let example = repo_root().join("data/synthetic/example_weld.csv");
    for (cmd, code) in [("detect", 0), ("assess", 1)] {
        let whole = weldcheck(&[cmd, path_str(&example), "--json"]).expect_code(code).stdout;
        let stream = weldcheck(&[cmd, path_str(&example), "--json", "--stream"]).expect_code(code).stdout;
        assert_eq!(whole, stream, "{cmd}");
    }
}
