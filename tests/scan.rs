//! `detect` and `assess` on records with many welds: every event found, located and judged on
//! its own window; a clip with one weld judged whole as before; a record read as a stream.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::util::{events, json_lines, path_str, repo_root, scratch, simulated, weldcheck};

const EXAMPLE: &str = "data/synthetic/example_weld.csv";


/// Records joined end to end into one (each clip's times shifted to follow the last, one
/// sample step apart), with the first clip's header lines but its weld time; `odometer_km`:
/// add a `position_km` column starting there (at 300 km/h).
fn joined(dir: &Path, name: &str, parts: &[PathBuf], odometer_km: Option<f64>) -> PathBuf {
    let mut header = String::new();
    let mut rows = String::new();
    let mut t0 = 0.0;
    for (k, p) in parts.iter().enumerate() {
        let text = std::fs::read_to_string(p).unwrap();
        let mut times = Vec::new();
        let mut columns = "";
        for line in text.lines() {
            if line.starts_with('#') {
                if k == 0 && !line.starts_with("# weld_time_s") {
                    header.push_str(line);
                    header.push('\n');
                }
            } else if line.starts_with("time_s") {
                columns = line;
            } else {
                let (t, rest) = line.split_once(',').unwrap();
                times.push((t.parse::<f64>().unwrap(), rest.to_string()));
            }
        }
        if k == 0 {
            header.push_str(columns);
            header.push_str(if odometer_km.is_some() { ",position_km\n" } else { "\n" });
        }
        let dt = times[1].0 - times[0].0;
        for (t, rest) in &times {
            let time = t0 + t;
            rows.push_str(&format!("{time:.8},{rest}"));
            if let Some(km) = odometer_km {
                rows.push_str(&format!(",{:.7}", km + time * 300.0 / 3.6 / 1000.0));
            }
            rows.push('\n');
        }
        t0 += times.last().unwrap().0 + dt;
    }
    let out = dir.join(name);
    std::fs::write(&out, header + &rows).unwrap();
    out
}

/// The track a clip takes in a joined record, m: its samples and the step to the next clip's
/// first, at its speed.
fn clip_span_m(clip: &Path) -> f64 {
    let r = weldcheck_record::read_record(clip, &Default::default()).unwrap();
    let dt = r.time_s[1] - r.time_s[0];
    (r.time_s[r.len() - 1] - r.time_s[0] + dt) * r.speed_kmh.unwrap() / 3.6
}

/// Four single-weld clips (the solver's default pass: 1.8 m before the weld, 1.0 m after, at
/// 300 km/h) joined into one record four clips long.
fn four_welds(dir: &Path, odometer_km: Option<f64>) -> PathBuf {
    let clips: Vec<PathBuf> = ["0.3", "0.2", "0.4", "0.25"].iter().map(|h| simulated(dir, &format!("clip_{h}.csv"), &["--weld", h])).collect();
    joined(dir, if odometer_km.is_some() { "four_odometer.csv" } else { "four.csv" }, &clips, odometer_km)
}

fn num(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} in {v}"))
}

#[test]
fn four_welds_joined_into_one_record_give_four_located_events() {
    let dir = scratch();
    let four = four_welds(dir.path(), None);
    let run = weldcheck(&["detect", path_str(&four), "--json"]).expect_code(0);
    let ev = events(&run.stdout);
    assert_eq!(ev.len(), 4, "{}", run.stdout);
    // Each clip's weld lies 1.8 m into it; each clip is 2.8 m (and one sample) long.
    let clip_m = clip_span_m(&dir.path().join("clip_0.3.csv"));
    assert!((clip_m - 2.8).abs() < 0.01, "{clip_m}");
    for (k, e) in ev.iter().enumerate() {
        assert_eq!(e["event"], k + 1);
        let want = 1.8 + k as f64 * clip_m;
        assert!((num(e, "position_m") - want).abs() < 0.3, "event {k}: {e}");
        assert!((num(e, "time_s") - want / (300.0 / 3.6)).abs() < 0.3 / (300.0 / 3.6), "{e}");
        assert_eq!(e["class"], "convex", "{e}");
        assert!(num(e, "left_delta_mm") > 0.1, "{e}");
        assert!(e["file"].as_str().unwrap().ends_with("four.csv"));
    }
    // The text table: a row per event, worst (largest |δ|) first on request.
    let text = weldcheck(&["detect", path_str(&four), "--order", "worst"]).expect_code(0).stdout;
    assert!(text.contains("4 weld events, worst first"), "{text}");
    let first_row = text.lines().nth(2).unwrap();
    let worst = ev.iter().max_by(|a, b| num(a, "left_delta_mm").total_cmp(&num(b, "left_delta_mm"))).unwrap();
    assert!(first_row.trim_start().starts_with(&format!("{} ", worst["event"])), "{text}");
}

#[test]
fn exit_codes_aggregate_over_events() {
    let dir = scratch();
    let four = four_welds(dir.path(), None);
    // Three of the four exceed 170 kN at 300 km/h: 1, and one JSON line per event.
    let run = weldcheck(&["assess", path_str(&four), "--json"]).expect_code(1);
    let ev = events(&run.stdout);
    assert_eq!(ev.len(), 4, "{}", run.stdout);
    assert!(ev.iter().any(|e| e["status"] == "exceeds") && ev.iter().any(|e| e["status"] == "ok"), "{}", run.stdout);
    assert!(ev.iter().all(|e| e["event"].is_u64() && e["position_m"].is_f64()), "{}", run.stdout);
    // The worst first: exceeding events by force.
    let text = weldcheck(&["assess", path_str(&four), "--order", "worst"]).expect_code(1).stdout;
    let rows: Vec<&str> = text.lines().skip(2).take(4).collect();
    assert!(rows[0].contains("exceeds") && rows[3].contains(" ok "), "{text}");
    // Outside the trained speeds (60–450 km/h) every event is not assessable: 3 for both commands.
    weldcheck(&["detect", path_str(&four), "--speed", "40"]).expect_code(3);
    weldcheck(&["assess", path_str(&four), "--speed", "40"]).expect_code(3);
    // With an unreadable record beside it, the folder's run is incomplete: 2; the summary counts
    // the records and their events.
    std::fs::write(dir.path().join("bad.csv"), "time_s,aba_left\n0,x\n").unwrap();
    for f in ["clip_0.3.csv", "clip_0.2.csv", "clip_0.4.csv", "clip_0.25.csv"] {
        std::fs::remove_file(dir.path().join(f)).unwrap();
    }
    let run = weldcheck(&["assess", path_str(dir.path()), "--json"]).expect_code(2);
    let summary = json_lines(&run.stdout).into_iter().find(|v| v["kind"] == "summary").expect("a summary line");
    assert_eq!((&summary["records"], &summary["events"], &summary["errors"]), (&2.into(), &4.into(), &1.into()), "{summary}");
}

/// The 9 m record (three welds 2.5 m apart, rough rail, seed 2) is three events at
/// their welds, and so is the same record at 200 and 400 km/h. Each weld rings for metres (the
/// wheelset's bending modes are lightly damped: the +0.3 mm weld's ring still stands at
/// 100 m/s² 5 m on, against 30–70 m/s² of rough rail before it), so nearly every block of the
/// ABA envelope rings and its threshold stands over the welds: the scan found 0 or 2 of the 3
/// on its envelopes and matched filters alone. It finds them on the prediction residual
/// (`scan::innovation`), which a free ring does not fill, and splits the stretch there.
/// Over roughness seeds 1–6 (README, "Long records"): at 200 km/h 3 of 3 in all six, at
/// 300 km/h in five (seed 3 loses the +0.15 mm weld), and in 50 m records of the same welds
/// likewise; at 400 km/h the +0.15 mm weld is placed 0.33–0.34 m early in three draws of six
/// (its window's impact is the first weld's ring) and two lose the −0.25 mm weld.
#[test]
fn three_welds_in_a_nine_metre_run_are_three_events() {
    let dir = scratch();
    let welds = dir.path().join("welds.csv");
    std::fs::write(&welds, "position_m,rail,height_mm,wavelength_m\n2.0,both,0.3,0.1\n4.5,both,0.15,0.1\n7.0,both,-0.25,0.1\n").unwrap();
    for speed in ["300", "200", "400"] {
        let run = simulated(dir.path(), &format!("run9_{speed}.csv"), &["--welds", path_str(&welds), "--run-length", "9", "--roughness", "--seed", "2", "--speed", speed]);
        let out = weldcheck(&["detect", path_str(&run), "--json"]).expect_answered();
        let ev = events(&out.stdout);
        assert_eq!(ev.len(), 3, "{speed} km/h: {}", out.stdout);
        for (e, (at, sign)) in ev.iter().zip([(2.0, 1.0), (4.5, 1.0), (7.0, -1.0)]) {
            assert!((num(e, "position_m") - at).abs() < 0.3, "{speed} km/h: {e}");
            assert!(num(e, "left_delta_mm") * sign > 0.05, "{speed} km/h: {e}");
        }
    }
}

/// One weld of `height_mm` (λ 0.1 m, both rails) at `speed_kmh` rolled twice in steady rolling
/// (each after its run-up, as a recording train passes it): as a clip of the training records'
/// geometry, a 2.95 m run with the weld 1.95 m in (1.0 m after it is what each event's window
/// of a long record is cut to), and in a 25 m record with 22.1 m before the weld. Both welds
/// lie over a sleeper. `config`, a parameter file, sets the run-up.
fn clip_and_record(dir: &Path, height_mm: &str, speed_kmh: &str, config: Option<&Path>) -> (PathBuf, PathBuf) {
    let run = |name: &str, at_m: f64, length_m: &str| {
        let welds = dir.join(format!("{name}_welds.csv"));
        std::fs::write(&welds, format!("position_m,rail,height_mm,wavelength_m\n{at_m},both,{height_mm},0.1\n")).unwrap();
        let mut args = vec!["--welds", path_str(&welds), "--run-length", length_m, "--speed", speed_kmh];
        if let Some(c) = config {
            args.extend(["--config", path_str(c)]);
        }
        simulated(dir, &format!("{name}.csv"), &args)
    };
    // 1.95 m = 3 and 22.1 m = 34 sleeper bays of 0.65 m.
    (run("clip", 1.95, "2.95"), run("long", 22.1, "25"))
}

/// One weld, in a clip and in a 25 m record: one event each, at the weld, of one class, δ of
/// its sign. That δ agrees within 2 % for only some of the sweep's welds below, so the 2 % is
/// checked there, open.
#[test]
fn a_weld_in_a_clip_and_in_a_25_m_record_is_one_event_of_one_class() {
    let dir = scratch();
    let (clip, long) = clip_and_record(dir.path(), "0.3", "300", None);
    let one = |f: &PathBuf| {
        let run = weldcheck(&["detect", path_str(f), "--json"]).expect_code(0);
        let mut ev = events(&run.stdout);
        assert_eq!(ev.len(), 1, "{}", run.stdout);
        ev.remove(0)
    };
    let (a, b) = (one(&clip), one(&long));
    assert!((num(&b, "position_m") - 22.1).abs() < 0.3, "{b}");
    for key in ["left_delta_mm", "right_delta_mm"] {
        let (x, y) = (num(&a, key), num(&b, key));
        assert!(x > 0.0 && y > 0.0, "{key}: clip {x}, 25 m record {y}");
    }
    assert_eq!(a["class"], b["class"]);
}

/// δ the same within 2 % over three welds at three speeds, both records rolled after a 0.3 s
/// run-up. The model's δ steps with where a record's samples fall on the weld (up to 8 % within
/// one sample for the single pass of a +0.3 mm weld at 200 km/h), so `detect` averages it over
/// four sampling phases (`phase::PHASE_COPIES`; read once, 3 of these 9 welds were off by
/// 2.4–4.6 %). The run-up is the one the default 0.15 s leaves short: on clean rail the start
/// from static equilibrium leaves a 94 Hz ring at 5 % of the rolling ABA level after 0.15 s at
/// 300 km/h (0.8 % after 0.3 s), and the clip, whose weld comes 1.95 m after its start, is then
/// a different passage from the record's: with 0.15 s its δ is off by up to 3.0 % (−0.2 mm at
/// 300 km/h), with 0.3 s by at most 1.1 %.
#[test]
fn a_welds_delta_is_the_same_in_a_clip_and_in_a_25_m_record_at_200_to_400_kmh() {
    let dir = scratch();
    let delta = |f: &PathBuf| num(&events(&weldcheck(&["detect", path_str(f), "--json"]).expect_answered().stdout)[0], "left_delta_mm");
    let config = dir.path().join("run_up.toml");
    std::fs::write(&config, "[numerics]\nrun_up_s = 0.3\n").unwrap();
    let mut off = Vec::new();
    for height in ["0.15", "-0.2", "0.3"] {
        for speed in ["200", "300", "400"] {
            let (clip, long) = clip_and_record(dir.path(), height, speed, Some(&config));
            let (x, y) = (delta(&clip), delta(&long));
            if (y / x - 1.0).abs() >= 0.02 {
                off.push(format!("{height} mm at {speed} km/h: clip {x:.4}, record {y:.4}"));
            }
        }
    }
    assert!(off.is_empty(), "{off:#?}");
}

/// A verdict relies on a rail's sign only where the model is sure of it: over six roughness
/// draws of a 20 m run with one long, low concave weld on the left rail (−0.15 mm, λ 0.3 m), every
/// judged event names it concave, and one the model names convex (seed 5, with the shipped
/// model; seed 9 with the one before) is `not-assessable` for `sign-uncertain`, exit 3, and
/// `assess` does not read a force on it.
#[test]
fn a_verdict_relies_only_on_a_sign_the_model_is_sure_of() {
    let dir = scratch();
    let welds = dir.path().join("welds.csv");
    std::fs::write(&welds, "position_m,rail,height_mm,wavelength_m\n12.0,left,-0.15,0.3\n").unwrap();
    let mut uncertain = 0;
    for seed in ["4", "5", "6", "7", "9", "10"] {
        let run = simulated(dir.path(), &format!("run_{seed}.csv"), &["--welds", path_str(&welds), "--run-length", "20", "--roughness", "--seed", seed]);
        let out = weldcheck(&["detect", path_str(&run), "--json"]).expect_answered();
        let ev = events(&out.stdout);
        assert_eq!(ev.len(), 1, "seed {seed}: {}", out.stdout);
        let e = &ev[0];
        let reasons: Vec<&str> = e["reasons"].as_array().unwrap().iter().filter_map(Value::as_str).collect();
        if e["status"] == "judged" {
            assert!(num(e, "left_delta_mm") < 0.0, "seed {seed}: judged with the wrong sign: {e}");
            assert_eq!(out.code, 0, "seed {seed}");
            continue;
        }
        assert_eq!(reasons, ["sign-uncertain"], "seed {seed}: {e}");
        assert_eq!(out.code, 3, "seed {seed}");
        let notes: Vec<&str> =
            e["notes"].as_array().unwrap().iter().filter(|n| n["code"] == "sign-uncertain").filter_map(|n| n["message"].as_str()).collect();
        assert!(!notes.is_empty() && notes.iter().all(|m| m.contains("below 0.95")), "{notes:?}");
        let assessed = events(&weldcheck(&["assess", path_str(&run), "--json"]).expect_code(3).stdout);
        assert_eq!(assessed[0]["status"], "not-assessable", "{}", assessed[0]);
        assert!(assessed[0]["reasons"].as_array().unwrap().iter().any(|r| r == "detector-not-assessable"), "{}", assessed[0]);
        uncertain += 1;
    }
    // The draw the model gets wrong is among them (seed 5 names it convex).
    assert!(uncertain >= 1);
}

/// A weld the scan found in a rough run is not said to have "no impact": the window's own test
/// (an impact 6 times its median envelope, which in a run is the roughness) fails on it, as the
/// library shows, but its features are cut within 0.3 m of the scan's onset, so `detect` adds no
/// `no-impact` note; judged whole, the same window would get one.
#[test]
fn a_scanned_weld_cut_at_its_onset_gets_no_no_impact_note() {
    let dir = scratch();
    let welds = dir.path().join("welds.csv");
    std::fs::write(&welds, "position_m,rail,height_mm,wavelength_m\n12.0,left,0.15,0.2\n").unwrap();
    let run = simulated(dir.path(), "run.csv", &["--welds", path_str(&welds), "--run-length", "20", "--roughness", "--seed", "1", "--speed", "344"]);
    let out = weldcheck(&["detect", path_str(&run), "--json"]).expect_code(0);
    let ev = events(&out.stdout);
    assert_eq!(ev.len(), 1, "{}", out.stdout);
    let cut_m = (num(&ev[0], "impact_time_s") - num(&ev[0], "time_s")) * 344.0 / 3.6;
    assert!(cut_m.abs() <= 0.3, "{}", ev[0]);
    assert!(ev[0]["notes"].as_array().unwrap().iter().all(|n| n["code"] != "no-impact"), "{}", ev[0]);
    // The library: the window's impact test fails, and judged whole the window gets the note.
    let rec = weldcheck_record::read_record(&run, &Default::default()).unwrap();
    let model = weldcheck_detect::verdict::shipped_model().unwrap();
    let (mut scanned, _, _) = weldcheck_detect::scan::scan_record(&rec, &Default::default(), model.matched_filters.as_ref()).unwrap();
    // The scan's candidates at the weld (others, in the roughness, the model calls smooth and
    // `detect` drops).
    scanned.retain(|e| (e.position_m.unwrap() - 12.0).abs() < 0.3);
    assert_eq!(scanned.len(), 1);
    let whole = weldcheck_detect::judge(&scanned[0].window, &model).unwrap();
    assert!(!whole.impact_found && whole.notes.iter().any(|n| n.code == weldcheck_detect::NoteCode::NoImpact));
    let window = weldcheck_detect::judge_window(&scanned[0].window, &model, scanned[0].time_s, scanned[0].template_z.as_deref()).unwrap();
    assert!(window.notes.iter().all(|n| n.code != weldcheck_detect::NoteCode::NoImpact), "{:?}", window.notes);
    assert_eq!((window.label, window.impact_time_s), (whole.label, whole.impact_time_s));
    // Had the scan put the onset 0.6 m earlier, the features would be cut within 0.3 m of that
    // onset (and half the 1 ms envelope), not at the weld 0.6 m on: an event is judged by what
    // lies at it, not by a louder impact elsewhere in its window.
    let early_s = scanned[0].time_s - 0.6 / (344.0 / 3.6);
    let early = weldcheck_detect::judge_window(&scanned[0].window, &model, early_s, None).unwrap();
    let cut_m = (early.impact_time_s - early_s) * 344.0 / 3.6;
    assert!(cut_m.abs() <= 0.3 + 0.5e-3 * 344.0 / 3.6, "cut {cut_m} m from the onset");
    assert!(early.notes.iter().all(|n| n.code != weldcheck_detect::NoteCode::NoImpact), "{:?}", early.notes);
}

/// A big weld's long ring-down is one event, not the weld and its tail: at 331 km/h a mixed
/// weld (+0.43 mm left, −0.36 mm right, as in a generated run that gave a tail event 2.7 m on)
/// rings for metres, and where the scan's split names a second candidate in the tail, that
/// candidate is judged by what lies at its onset (roughness and the fading tail: smooth), not by
/// the weld's impact that its window's 1.8 m before the onset may hold. Over five roughness draws
/// (seed 5 gave a second event 3.7 m on before the cut was held to the onset) one event each.
#[test]
fn a_big_welds_ring_down_is_one_event() {
    let dir = scratch();
    let welds = dir.path().join("welds.csv");
    std::fs::write(&welds, "position_m,rail,height_mm,wavelength_m\n20.0,left,0.43,0.07\n20.0,right,-0.36,0.05\n").unwrap();
    for seed in ["1", "2", "3", "4", "5"] {
        let run = simulated(dir.path(), &format!("run_{seed}.csv"), &["--welds", path_str(&welds), "--run-length", "40", "--roughness", "--seed", seed, "--speed", "331"]);
        let out = weldcheck(&["detect", path_str(&run), "--json"]).expect_answered();
        let ev = events(&out.stdout);
        assert_eq!(ev.len(), 1, "seed {seed}: {}", out.stdout);
        assert!((num(&ev[0], "position_m") - 20.0).abs() < 0.3, "seed {seed}: {}", ev[0]);
    }
}

/// An event is placed at its weld's centre, where the matched filters find it, not at the
/// impact: on stiff fastenings (190 MN/m, the drawn systems' upper end) at 272 km/h the wheel
/// lands 0.1–0.25 m past a long one-sided convex weld, and the wheelset's ringing makes the
/// other rail's and the other sign's filters answer as strongly as the weld's own half a ring
/// period (about 0.37 m) later, so neither the impact nor the strongest filter is the weld.
#[test]
fn an_event_is_placed_at_its_weld_centre() {
    let dir = scratch();
    let welds = dir.path().join("welds.csv");
    for (height, lambda) in [("0.42", "0.29"), ("0.19", "0.3")] {
        std::fs::write(&welds, format!("position_m,rail,height_mm,wavelength_m\n12.0,left,{height},{lambda}\n")).unwrap();
        let flags = ["--welds", path_str(&welds), "--run-length", "20", "--roughness", "--seed", "3", "--speed", "272", "--fastener-stiffness", "190"];
        let run = simulated(dir.path(), &format!("run_{height}.csv"), &flags);
        let out = weldcheck(&["detect", path_str(&run), "--json"]).expect_answered();
        let ev = events(&out.stdout);
        assert_eq!(ev.len(), 1, "{height} mm: {}", out.stdout);
        assert!((num(&ev[0], "position_m") - 12.0).abs() < 0.1, "{height} mm: {}", ev[0]);
    }
}

/// A long record starts at an arbitrary point of its vibration, and its start is no impact: the
/// scan's high-pass starts at the first period's mean level, not at the first sample (which it
/// would read as the level, leaving minus that sample decaying over 5 ms), and in the record's
/// first 16 ms, where the filter has not settled, only the prediction residuals are read. Three roughness
/// draws of 40 m with one weld at 35 m whose first samples stand high (of 40 draws at 200 and
/// 331 km/h, the three that gave an event in the first 0.5 m before) give that weld alone.
#[test]
fn a_long_records_start_is_not_an_impact() {
    let dir = scratch();
    let welds = dir.path().join("welds.csv");
    std::fs::write(&welds, "position_m,rail,height_mm,wavelength_m\n35.0,both,0.2,0.1\n").unwrap();
    for (speed, seed) in [("200", "19"), ("331", "6"), ("331", "9")] {
        let run = simulated(dir.path(), &format!("run_{speed}_{seed}.csv"), &["--welds", path_str(&welds), "--run-length", "40", "--roughness", "--seed", seed, "--speed", speed]);
        let out = weldcheck(&["detect", path_str(&run), "--json"]).expect_answered();
        let ev = events(&out.stdout);
        assert_eq!(ev.len(), 1, "{speed} km/h, seed {seed}: {}", out.stdout);
        assert!((num(&ev[0], "position_m") - 35.0).abs() < 0.3, "{speed} km/h, seed {seed}: {}", ev[0]);
    }
}

#[test]
fn a_one_weld_clip_is_judged_whole_as_before() {
    let rec = weldcheck_record::read_record(&repo_root().join(EXAMPLE), &Default::default()).unwrap();
    let model = weldcheck_detect::verdict::shipped_model().unwrap();
    let verdict = weldcheck_detect::judge(&rec, &model).unwrap();
    let run = weldcheck(&["detect", EXAMPLE, "--json"]).expect_code(0);
    let lines = json_lines(&run.stdout);
    assert_eq!(lines.len(), 1, "{}", run.stdout);
    let line = lines[0].as_object().unwrap();
    // Every field of the verdict, as the library gives it on the whole record.
    let want = serde_json::to_value(&verdict).unwrap();
    for (k, v) in want.as_object().unwrap() {
        assert_eq!(line.get(k), Some(v), "{k}");
    }
    // And the event's place: the first, at the weld centre the matched filters find from the
    // impact, that far along at the record's speed; the solver put the weld 1.8 m from the
    // record's start (its header's `weld_time_s` at 300 km/h).
    assert_eq!(line["event"], 1);
    let dx = verdict.weld_from_impact_m.expect("the filters place the weld");
    assert!((line["time_s"].as_f64().unwrap() - (verdict.impact_time_s + dx / (300.0 / 3.6))).abs() < 1e-12, "{:?}", line["time_s"]);
    // The distance of that time's sample: the first at or after it, at most a sample on.
    let at = (verdict.impact_time_s - rec.time_s[0]) * 300.0 / 3.6 + dx;
    let sample_m = 300.0 / 3.6 / rec.sample_rate_hz();
    let past = line["position_m"].as_f64().unwrap() - at;
    assert!((-1e-9..=sample_m + 1e-9).contains(&past), "{:?} for {at}", line["position_m"]);
    assert!((at - 1.8).abs() < 0.02, "placed at {at} m, the weld is at 1.8 m");
    let mut keys: Vec<&str> = line.keys().map(String::as_str).collect();
    keys.sort_unstable();
    let mut expected: Vec<String> = want.as_object().unwrap().keys().cloned().collect();
    expected.extend(["schema", "kind", "command", "file", "speed_kmh", "sample_rate_hz", "event", "time_s", "position_m"].map(String::from));
    expected.sort_unstable();
    assert_eq!(keys, expected);
}

#[test]
fn a_record_read_as_a_stream_gives_the_same_events_and_reads_an_odometer() {
    let dir = scratch();
    let four = four_welds(dir.path(), Some(12.5));
    let whole = weldcheck(&["detect", path_str(&four), "--json"]).expect_code(0);
    let stream = weldcheck(&["detect", path_str(&four), "--json", "--stream"]).expect_code(0);
    let (a, b) = (events(&whole.stdout), events(&stream.stdout));
    assert_eq!(a.len(), 4, "{}", whole.stdout);
    assert_eq!(a, b, "whole:\n{}\nstream:\n{}", whole.stdout, stream.stdout);
    // Positions come from the odometer (its change from the first sample), the same as the speed gives.
    let plain = four_welds(dir.path(), None);
    let c = events(&weldcheck(&["detect", path_str(&plain), "--json"]).expect_code(0).stdout);
    for (x, y) in a.iter().zip(&c) {
        assert!((num(x, "position_m") - num(y, "position_m")).abs() < 1e-3, "{x} {y}");
    }
    // A bad row deep in a stream is one line naming its file and line.
    let text = std::fs::read_to_string(&four).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let broken: Vec<String> = lines.iter().enumerate().map(|(i, l)| if i == lines.len() - 10 { l.replacen(',', ",x", 1) } else { l.to_string() }).collect();
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, broken.join("\n") + "\n").unwrap();
    let run = weldcheck(&["detect", path_str(&bad), "--stream"]).expect_code(2);
    assert!(run.one_line_error().contains(&format!("bad.csv:{}", lines.len() - 9)), "{}", run.stderr);
}

/// Pixels of exactly this colour.
fn pixels(path: &Path, rgb: [u8; 3]) -> usize {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: not a decodable PNG: {e}", path.display())).to_rgb8();
    img.pixels().filter(|p| p.0 == rgb).count()
}

#[test]
fn png_of_a_long_record_is_its_run_map_with_every_event_in_its_status_colour() {
    // The run map's status colours (report/src/style.rs): exceeds red, ok green, detected grey.
    const RED: [u8; 3] = [200, 0, 0];
    const GREEN: [u8; 3] = [0, 150, 100];
    const GREY: [u8; 3] = [140, 140, 140];
    let dir = scratch();
    let four = four_welds(dir.path(), None);
    let assessed = dir.path().join("assessed.png");
    weldcheck(&["assess", path_str(&four), "--png", path_str(&assessed)]).expect_code(1);
    // Three events exceed and one is within the limit: markers, dashed guides and panel frames.
    assert!(pixels(&assessed, RED) > 500, "{} red pixels", pixels(&assessed, RED));
    assert!(pixels(&assessed, GREEN) > 100, "{} green pixels", pixels(&assessed, GREEN));
    // detect gives no force: every (judged) event is marked as detected.
    let detected = dir.path().join("detected.png");
    weldcheck(&["detect", path_str(&four), "--png", path_str(&detected)]).expect_code(0);
    assert!(pixels(&detected, GREY) > 500, "{} grey pixels", pixels(&detected, GREY));
    // Green only in the legend's key, not on an event as in the assessed map.
    assert!(pixels(&detected, GREEN) < pixels(&assessed, GREEN) / 2, "{} green pixels", pixels(&detected, GREEN));
    // A record read as a stream is drawn too (from the scan's blocks, without detail panels).
    let streamed = dir.path().join("streamed.png");
    weldcheck(&["assess", path_str(&four), "--stream", "--png", path_str(&streamed)]).expect_code(1);
    assert!(pixels(&streamed, RED) > 100, "{} red pixels", pixels(&streamed, RED));
}

/// A weld-free run of `length_m` at 300 km/h with roughness (seed 3), `extra` flags added.
fn weld_free_run(dir: &Path, name: &str, length_m: &str, extra: &[&str]) -> PathBuf {
    let welds = dir.join("none.csv");
    std::fs::write(&welds, "position_m,rail,height_mm,wavelength_m\n").unwrap();
    let run = dir.join(name);
    let mut args = vec!["simulate", "--welds", path_str(&welds), "--run-length", length_m, "--roughness", "--seed", "3", "--out", path_str(&run)];
    args.extend_from_slice(extra);
    weldcheck(&args).expect_code(0);
    run
}

/// `src` rewritten to `dst` without its `# speed_kmh` line: its header line through `header`,
/// each data row (number, time s, text) through `row`, the comment lines as they are.
fn rewritten(src: &Path, dst: &Path, header: &dyn Fn(&str) -> String, row: &dyn Fn(usize, f64, &str) -> String) -> PathBuf {
    let text = std::fs::read_to_string(src).unwrap();
    let mut out = String::new();
    let mut i = 0;
    for line in text.lines().filter(|l| !l.starts_with("# speed_kmh")) {
        if line.starts_with('#') {
            out += line;
        } else if line.starts_with("time_s") {
            out += &header(line);
        } else {
            let t: f64 = line.split(',').next().unwrap().parse().unwrap();
            out += &row(i, t, line);
            i += 1;
        }
        out.push('\n');
    }
    std::fs::write(dst, out).unwrap();
    dst.to_path_buf()
}

#[test]
fn a_long_record_without_a_weld_still_has_its_line() {
    let dir = scratch();
    let run = weld_free_run(dir.path(), "smooth25.csv", "25", &[]);
    // 60 m spans more than the 50 m a threshold is read over; 25 m does not.
    let long = weld_free_run(dir.path(), "smooth60.csv", "60", &[]);
    for cmd in ["detect", "assess"] {
        let out = weldcheck(&[cmd, path_str(&run), "--json"]).expect_code(0);
        let lines = json_lines(&out.stdout);
        assert_eq!(lines.len(), 1, "{cmd}: {}", out.stdout);
        assert_eq!(lines[0]["kind"], "no-event", "{cmd}: {}", out.stdout);
        assert_eq!(lines[0]["events"], 0);
        assert!(lines[0]["file"].as_str().unwrap().ends_with("smooth25.csv"));
        // Too short a record to be sure of: said, the exit status left at 0; and the start
        // the scan does not search (4.7 ms, 0.4 m at the run's 300 km/h) or searches only on
        // the residuals (16 ms, 1.3 m).
        let notes = lines[0]["notes"].as_array().unwrap();
        assert_eq!(notes.len(), 2, "{cmd}: {}", out.stdout);
        assert_eq!(notes[0]["code"], "floor-span-short");
        assert_eq!(notes[1]["code"], "start-not-searched");
        assert!(notes[1]["message"].as_str().unwrap().starts_with("the record's first 4.7 ms (0.4 m at 300 km/h) were not searched for an impact, and its first 16 ms (1.3 m at 300 km/h) only on the prediction residuals"), "{}", notes[1]);
        assert!(notes[0]["message"].as_str().unwrap().contains("spans 25.0 m of track, less than the 50 m"), "{}", notes[0]);
        let text = weldcheck(&[cmd, path_str(&run)]).expect_code(0).stdout;
        assert!(text.contains("no weld event found") && text.contains("  note: the record spans 25.0 m"), "{cmd}: {text}");
        let out = weldcheck(&[cmd, path_str(&long), "--json"]).expect_code(0);
        let lines = json_lines(&out.stdout);
        assert_eq!((lines.len(), &lines[0]["kind"]), (1, &"no-event".into()), "{cmd}: {}", out.stdout);
        let codes: Vec<&str> = lines[0]["notes"].as_array().unwrap().iter().map(|n| n["code"].as_str().unwrap()).collect();
        assert_eq!(codes, ["start-not-searched"], "{cmd}: {}", out.stdout);
        // Inside the trained domain: finding nothing is an answer.
        assert_eq!((&lines[0]["status"], &lines[0]["reasons"]), (&"judged".into(), &serde_json::json!([])), "{cmd}: {}", out.stdout);
    }
}

/// Finding no weld is an answer only where the detector could have found one: a weld-free run
/// sampled below the trained rates (1950 Hz against 2000), or read without a speed, is
/// `not-assessable` with its reason, exit 3, not cleared with exit 0.
#[test]
fn a_record_without_a_weld_outside_the_trained_domain_is_not_assessable() {
    let dir = scratch();
    let low = weld_free_run(dir.path(), "smooth1950.csv", "60", &["--sample-rate", "1950"]);
    for cmd in ["detect", "assess"] {
        let out = weldcheck(&[cmd, path_str(&low), "--json"]).expect_code(3);
        let lines = json_lines(&out.stdout);
        assert_eq!((lines.len(), &lines[0]["kind"]), (1, &"no-event".into()), "{cmd}: {}", out.stdout);
        assert_eq!((&lines[0]["status"], &lines[0]["reasons"]), (&"not-assessable".into(), &serde_json::json!(["sample-rate-low"])), "{cmd}: {}", out.stdout);
        assert!(lines[0]["notes"][0]["message"].as_str().unwrap().contains("1950 Hz is below the trained"), "{cmd}: {}", out.stdout);
        let text = weldcheck(&[cmd, path_str(&low)]).expect_code(3).stdout;
        assert!(text.contains("no weld event found, but not assessable"), "{cmd}: {text}");
        // Its run map is drawn, by assess as by detect (assess drew none for a record without events).
        let png = dir.path().join(format!("{cmd}.png"));
        weldcheck(&[cmd, path_str(&low), "--png", path_str(&png)]).expect_code(3);
        assert!(std::fs::metadata(&png).is_ok_and(|m| m.len() > 10_000), "{cmd}: no run map");
    }
    // Read as a stream, the same answer.
    let out = weldcheck(&["detect", path_str(&low), "--json", "--stream"]).expect_code(3);
    assert_eq!(json_lines(&out.stdout)[0]["reasons"], serde_json::json!(["sample-rate-low"]), "{}", out.stdout);
    // The summary of a folder counts it apart from the events (the folder's other file, the
    // empty welds file, is an unreadable record).
    let out = weldcheck(&["detect", path_str(dir.path()), "--json"]);
    let summary = json_lines(&out.stdout).into_iter().find(|l| l["kind"] == "summary").unwrap();
    assert_eq!((&summary["no_event_not_assessable"], &summary["not_assessable"], &summary["events"]), (&1.into(), &0.into(), &0.into()), "{summary}");
    // Without a speed (its header line dropped): detect scans at an assumed speed and says so.
    let unknown = rewritten(&low, &dir.path().join("nospeed.csv"), &|h| h.to_string(), &|_, _, l| l.to_string());
    let out = weldcheck(&["detect", path_str(&unknown), "--json"]).expect_code(3);
    let lines = json_lines(&out.stdout);
    assert_eq!(lines[0]["reasons"], serde_json::json!(["speed-unknown", "sample-rate-low"]), "{}", out.stdout);
}

/// A record with an odometer and no speed (a recording car logging its position) is judged at
/// the speed the odometer reads, read whole and as a stream, as the same record with its speed
/// stated: before, its events were `speed-unknown` and `assess` refused it for want of a speed.
#[test]
fn a_record_with_an_odometer_and_no_speed_is_judged_at_the_odometers_speed() {
    let dir = scratch();
    let welds = dir.path().join("welds.csv");
    std::fs::write(&welds, "position_m,rail,height_mm,wavelength_m\n30,both,0.3,0.1\n").unwrap();
    let run = simulated(dir.path(), "run.csv", &["--welds", path_str(&welds), "--run-length", "60", "--roughness", "--seed", "3"]);
    let odometer = rewritten(&run, &dir.path().join("odometer.csv"), &|h| format!("{h},position_km"), &|_, t, l| format!("{l},{:.6}", 12.0 + t * 300.0 / 3.6 / 1000.0));
    let stated = &events(&weldcheck(&["detect", path_str(&run), "--json"]).expect_code(0).stdout)[0];
    for stream in [false, true] {
        let args: &[&str] = if stream { &["detect", path_str(&odometer), "--json", "--stream"] } else { &["detect", path_str(&odometer), "--json"] };
        let ev = events(&weldcheck(args).expect_code(0).stdout);
        assert_eq!(ev.len(), 1, "stream {stream}: {ev:?}");
        let e = &ev[0];
        assert_eq!((&e["status"], &e["class"]), (&"judged".into(), &stated["class"]), "stream {stream}: {e}");
        assert!((num(e, "speed_kmh") - 300.0).abs() < 0.5 && (num(e, "position_m") - 30.0).abs() < 0.3, "stream {stream}: {e}");
        let (d, d0) = (num(e, "left_delta_mm"), num(stated, "left_delta_mm"));
        assert!((d / d0 - 1.0).abs() < 0.03, "stream {stream}: δ {d} against {d0} with the speed stated");
    }
    weldcheck(&["assess", path_str(&odometer)]).expect_code(1);
}

/// A weld-free run at 300 km/h and 25.6 kHz, inside the trained domain, rewritten: with an
/// odometer and no speed (judged at the odometer's speed, as its events are), with a speed
/// column that leaves the trained speeds for half the record, and with one channel (judged,
/// its answer the recorded rail's, the other rail named as not scanned).
#[test]
fn a_record_without_a_weld_is_judged_at_every_speed_it_runs_at_and_on_the_rails_it_has() {
    let dir = scratch();
    let run = weld_free_run(dir.path(), "run.csv", "60", &[]);
    let rewrite = |name: &str, header: &dyn Fn(&str) -> String, row: &dyn Fn(usize, f64, &str) -> String| rewritten(&run, &dir.path().join(name), header, row);
    let no_event = |p: &Path, code: i32| {
        let out = weldcheck(&["detect", path_str(p), "--json"]).expect_code(code);
        let lines = json_lines(&out.stdout);
        assert_eq!((lines.len(), &lines[0]["kind"]), (1, &"no-event".into()), "{}", out.stdout);
        lines.into_iter().next().unwrap()
    };
    let odometer = rewrite("odometer.csv", &|h| format!("{h},position_m"), &|_, t, l| format!("{l},{}", t * 300.0 / 3.6));
    assert_eq!((&no_event(&odometer, 0)["status"], &no_event(&odometer, 0)["reasons"]), (&"judged".into(), &serde_json::json!([])));
    let rows = std::fs::read_to_string(&run).unwrap().lines().filter(|l| l.starts_with(char::is_numeric)).count();
    let varying = rewrite("varying.csv", &|h| format!("{h},speed_kmh"), &|i, _, l| format!("{l},{}", if 2 * i < rows { 150 } else { 500 }));
    let v = no_event(&varying, 3);
    assert_eq!(v["reasons"], serde_json::json!(["speed-outside-trained"]), "{v}");
    assert!(v["notes"][0]["message"].as_str().unwrap().contains("speed 500 km/h"), "{v}");
    let one = rewrite("left.csv", &|h| h.replace(",aba_right", ""), &|_, _, l| {
        let f: Vec<&str> = l.split(',').collect();
        [&f[..2], &f[3..]].concat().join(",")
    });
    // Read at the run's speed (its header line dropped with the others').
    let out = weldcheck(&["detect", path_str(&one), "--speed", "300", "--json"]).expect_code(0);
    let v = &json_lines(&out.stdout)[0];
    assert_eq!((&v["kind"], &v["status"]), (&"no-event".into(), &"judged".into()), "{v}");
    assert!(v["notes"].as_array().unwrap().iter().any(|n| n["code"] == "channel-missing" && n["message"].as_str().unwrap().starts_with("right rail")), "{v}");
}

/// A dead sensor (its ABA column all zeros) clears nothing: a clip with its right channel dead
/// is not assessable with `channel-flat` on the right rail alone; one with both dead, which
/// the model would call smooth, is not assessable on both; and a weld-free 60 m run with its
/// right channel dead, all along or from 30 m on, gives a `not-assessable` no-event line, read
/// whole and as a stream; with a weld at 10 m, its event and an `unjudged` line.
#[test]
fn a_dead_aba_channel_is_not_assessable_and_clears_nothing() {
    let dir = scratch();
    // `cols` of `src` zeroed from `from_s` on.
    let dead_from = |src: &Path, name: &str, cols: &[&str], from_s: f64| {
        let header: Vec<String> = std::fs::read_to_string(src).unwrap().lines().find(|l| l.starts_with("time_s")).unwrap().split(',').map(str::to_string).collect();
        let zero: Vec<usize> = cols.iter().map(|c| header.iter().position(|h| h == c).unwrap()).collect();
        let keep = |l: &str| l.to_string();
        let row = |_: usize, t: f64, l: &str| l.split(',').enumerate().map(|(i, v)| if zero.contains(&i) && t >= from_s { "0".to_string() } else { v.to_string() }).collect::<Vec<_>>().join(",");
        let out = rewritten(src, &dir.path().join(name), &keep, &row);
        // `rewritten` drops the speed line: put it back.
        let text = std::fs::read_to_string(src).unwrap();
        let speed = text.lines().find(|l| l.starts_with("# speed_kmh")).unwrap();
        std::fs::write(&out, format!("{speed}\n{}", std::fs::read_to_string(&out).unwrap())).unwrap();
        out
    };
    let dead = |src: &Path, name: &str, cols: &[&str]| dead_from(src, name, cols, f64::NEG_INFINITY);
    let flat_rails = |v: &Value| -> Vec<String> {
        v["notes"].as_array().unwrap().iter().filter(|n| n["code"] == "channel-flat").map(|n| n["message"].as_str().unwrap().split(' ').next().unwrap().to_string()).collect()
    };
    let clip = simulated(dir.path(), "clip.csv", &["--weld", "0.3", "--speed", "300"]);
    for (cols, rails) in [(&["aba_right"][..], vec!["right"]), (&["aba_left", "aba_right"][..], vec!["left", "right"])] {
        let rec = dead(&clip, &format!("dead{}.csv", cols.len()), cols);
        let v = &events(&weldcheck(&["detect", path_str(&rec), "--json"]).expect_code(3).stdout)[0];
        assert_eq!(v["status"], "not-assessable", "{v}");
        assert!(v["reasons"].as_array().unwrap().contains(&"channel-flat".into()), "{v}");
        assert_eq!(flat_rails(v), rails, "{v}");
    }
    // `detect --json` on a record read whole or as a stream: its lines (exit 3).
    let detect_json = |rec: &Path, stream: bool| {
        let mut args = vec!["detect", path_str(rec), "--json"];
        if stream {
            args.push("--stream");
        }
        json_lines(&weldcheck(&args).expect_code(3).stdout)
    };
    let live = weld_free_run(dir.path(), "smooth60.csv", "60", &[]);
    // Dead from 30 m on (at the run's 300 km/h): its whole spread is a live channel's, its
    // stretches after 30 m are flat.
    let half = dead_from(&live, "half60.csv", &["aba_right"], 30.0 / (300.0 / 3.6));
    for stream in [false, true] {
        let lines = detect_json(&half, stream);
        assert_eq!((&lines[0]["status"], &lines[0]["reasons"]), (&"not-assessable".into(), &serde_json::json!(["channel-flat"])), "stream {stream}: {lines:?}");
        let m = lines[0]["notes"][0]["message"].as_str().unwrap();
        // The 5 m stretches from 30 m to the record's end, the last one too: 30 m.
        assert!(m.starts_with("right rail: its ABA is flat over 30 m of the record, from 30.0 m on"), "stream {stream}: {m}");
    }
    let run = dead(&live, "dead60.csv", &["aba_right"]);
    for stream in [false, true] {
        let lines = detect_json(&run, stream);
        assert_eq!((lines.len(), &lines[0]["kind"], &lines[0]["status"]), (1, &"no-event".into(), &"not-assessable".into()), "stream {stream}: {lines:?}");
        assert_eq!(lines[0]["reasons"], serde_json::json!(["channel-flat"]), "stream {stream}: {lines:?}");
        assert_eq!(flat_rails(&lines[0]), ["right"], "stream {stream}: {lines:?}");
    }
    // A weld before the channel dies: its event is judged, and the track after 30 m, where
    // the right rail could not be read, is not cleared (an `unjudged` line, exit 3).
    let welds = dir.path().join("one.csv");
    std::fs::write(&welds, "position_m,rail,height_mm,wavelength_m\n10,both,0.3,0.1\n").unwrap();
    let welded = dir.path().join("welded60.csv");
    weldcheck(&["simulate", "--welds", path_str(&welds), "--run-length", "60", "--roughness", "--seed", "3", "--out", path_str(&welded)]).expect_code(0);
    let part = dead_from(&welded, "part60.csv", &["aba_right"], 30.0 / (300.0 / 3.6));
    for stream in [false, true] {
        let lines = detect_json(&part, stream);
        let kinds: Vec<&str> = lines.iter().map(|l| l["kind"].as_str().unwrap()).collect();
        assert_eq!(kinds, ["event", "unjudged"], "stream {stream}: {lines:?}");
        assert_eq!(lines[0]["status"], "judged", "stream {stream}: {lines:?}");
        assert_eq!((&lines[1]["events"], &lines[1]["reasons"]), (&1.into(), &serde_json::json!(["channel-flat"])), "stream {stream}: {lines:?}");
        assert_eq!(flat_rails(&lines[1]), ["right"], "stream {stream}: {lines:?}");
    }
    let text = weldcheck(&["detect", path_str(&part)]).expect_code(3).stdout;
    assert!(text.contains("outside its events, not assessable along part of the record") && text.contains("from 30.0 m on"), "{text}");
}

/// A weld in a record's first metre is found beside a later one: the first 16 ms, where the
/// scan's high-pass settles (1.3 m at 300 km/h), are read on the prediction residuals. Before,
/// they were not searched, and a record with other events lost such a weld without a word.
#[test]
fn a_weld_in_the_records_first_metre_is_found() {
    let dir = scratch();
    let welds = dir.path().join("welds.csv");
    std::fs::write(&welds, "position_m,rail,height_mm,wavelength_m\n0.6,both,0.2,0.1\n20.0,left,0.3,0.1\n").unwrap();
    for speed in ["200", "300", "400"] {
        let run = simulated(dir.path(), &format!("start_{speed}.csv"), &["--welds", path_str(&welds), "--run-length", "30", "--roughness", "--seed", "4", "--speed", speed]);
        let ev = events(&weldcheck(&["detect", path_str(&run), "--json"]).expect_answered().stdout);
        let at: Vec<f64> = ev.iter().map(|e| num(e, "position_m")).collect();
        assert_eq!(at.len(), 2, "{speed} km/h: {at:?}");
        assert!((at[0] - 0.6).abs() < 0.3 && (at[1] - 20.0).abs() < 0.3, "{speed} km/h: {at:?}");
    }
}

/// `assess --order worst` ranks, among `ok` events, one a slower train can take over the limit
/// ("grind it") before those whose force interval only reaches it ("watch"): a −0.3 mm dip at
/// 300 km/h whose force passes 170 kN at 64–209 km/h came fourth of five, below two "watch"
/// welds of larger force.
#[test]
fn worst_first_puts_grind_it_before_watch() {
    let dir = scratch();
    let welds = dir.path().join("welds.csv");
    std::fs::write(&welds, "position_m,rail,height_mm,wavelength_m\n10.0,left,0.3,0.1\n11.2,right,0.3,0.1\n20.0,right,0.25,0.1\n22.0,left,-0.3,0.1\n30.0,left,0.2,0.1\n33.0,right,0.2,0.1\n").unwrap();
    let run = simulated(dir.path(), "b300.csv", &["--welds", path_str(&welds), "--run-length", "40", "--roughness", "--seed", "7"]);
    let text = weldcheck(&["assess", path_str(&run), "--order", "worst"]).expect_answered().stdout;
    let rows: Vec<&str> = text.lines().skip(2).take_while(|l| !l.starts_with("  event ")).collect();
    let grind = rows.iter().position(|r| r.contains("a slower train can exceed"));
    let watch = rows.iter().position(|r| r.contains("watch it"));
    assert!(grind.is_some() && watch.is_some() && grind < watch, "{text}");
}

/// Staggered joints: +0.3 mm welds on opposite rails 1.2 and 1.5 m apart at 300 km/h, whose
/// impacts the first wheel's landing and ring join into one stretch, are two events, each on
/// its rail (`scan::split::split_by_rail`); before, the first was lost. On one rail, that close,
/// they stay one event (README, *Long records*).
#[test]
fn welds_on_opposite_rails_a_metre_and_a_half_apart_are_two_events() {
    let dir = scratch();
    for gap in ["1.2", "1.5"] {
        let welds = dir.path().join(format!("welds_{gap}.csv"));
        let second: f64 = 10.0 + gap.parse::<f64>().unwrap();
        std::fs::write(&welds, format!("position_m,rail,height_mm,wavelength_m\n10.0,left,0.3,0.1\n{second},right,0.3,0.1\n")).unwrap();
        let run = simulated(dir.path(), &format!("staggered_{gap}.csv"), &["--welds", path_str(&welds), "--run-length", "20"]);
        let ev = events(&weldcheck(&["detect", path_str(&run), "--json"]).expect_answered().stdout);
        let got: Vec<(f64, &str)> = ev.iter().map(|e| (num(e, "position_m"), e["side"].as_str().unwrap())).collect();
        assert_eq!(got.len(), 2, "{gap} m: {got:?}");
        assert!((got[0].0 - 10.0).abs() < 0.3 && got[0].1 == "left", "{gap} m: {got:?}");
        assert!((got[1].0 - second).abs() < 0.3 && got[1].1 == "right", "{gap} m: {got:?}");
    }
}

/// Welds that ring no louder than the rough rail around them are found by the solver's
/// templates matched against the record's own background (`scan::whitened`): two welds of
/// 0.06 mm, 0.25 m long (a curvature of 0.96 mm/m², under the 1.33 mm/m² below which none of
/// seed 33's small welds was found before), on opposite rails of a rough 110 m run at 200 km/h,
/// recorded at 5 kHz with 3 m/s² of sensor noise. Before, the envelopes, the residuals and the
/// model's matched filters found neither with roughness seed 1 and one with seed 2 (2 with seed
/// 3). Each is placed within the ±0.3 m issue 15 asks: the concave one was placed 0.33 m early
/// by the matched filters' earliest candidate (a lobe of the ring); both are now within 0.1 m,
/// where the templates say which candidate is the weld's.
#[test]
fn welds_that_ring_no_louder_than_the_rough_rail_are_found() {
    use rand::SeedableRng;
    let dir = scratch();
    let welds = dir.path().join("small.csv");
    std::fs::write(&welds, "position_m,rail,height_mm,wavelength_m\n30,left,0.06,0.25\n60,right,-0.06,0.25\n").unwrap();
    for seed in ["1", "2"] {
        let clean = simulated(dir.path(), &format!("small_run_{seed}.csv"), &["--welds", path_str(&welds), "--run-length", "110", "--roughness", "--seed", seed, "--speed", "200", "--sample-rate", "5000"]);
        // The sensor's noise, white, on each channel.
        let rng = std::cell::RefCell::new(rand_chacha::ChaCha8Rng::seed_from_u64(2));
        let run = rewritten(&clean, &dir.path().join(format!("noisy_{seed}.csv")), &|h| h.to_string(), &|_, _, line| {
            let mut f: Vec<String> = line.split(',').map(str::to_string).collect();
            let mut noise = [0.0; 2];
            weldcheck_detect::synth::add_noise(&mut noise, 3.0, &mut rng.borrow_mut());
            for (k, n) in [(1, noise[0]), (2, noise[1])] {
                f[k] = (f[k].parse::<f64>().unwrap() + n).to_string();
            }
            f.join(",")
        });
        let ev = events(&weldcheck(&["detect", path_str(&run), "--speed", "200", "--json"]).expect_answered().stdout);
        let at: Vec<f64> = ev.iter().map(|e| num(e, "position_m")).collect();
        for weld in [30.0, 60.0] {
            assert!(at.iter().any(|x| (x - weld).abs() < 0.3), "seed {seed}, the weld at {weld} m: events at {at:?}");
        }
    }
}
