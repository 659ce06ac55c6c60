//! `weldcheck simulate`.

use crate::util::{path_str, scratch, weldcheck};

#[test]
fn baseline_json_summary_has_the_contract_keys() {
    let run = weldcheck(&["simulate", "--weld", "0.2", "--speed", "300", "--json"]).expect_code(0);
    let v: serde_json::Value = serde_json::from_str(run.stdout.trim()).expect("one JSON line");
    for side in ["left", "right"] {
        for key in ["max_force_kn", "max_up_aba", "max_down_aba"] {
            assert!(v[side][key].as_f64().is_some_and(|x| x > 0.0), "{side}.{key}: {v}");
        }
    }
    for key in ["dt_s", "element_length_m", "wall_time_s"] {
        assert!(v[key].as_f64().is_some_and(|x| x > 0.0), "{key}");
    }
    // Symmetric welds: both sides alike.
    let (l, r) = (v["left"]["max_force_kn"].as_f64().unwrap(), v["right"]["max_force_kn"].as_f64().unwrap());
    assert!((l - r).abs() < 1e-6 * l);
}

#[test]
fn same_inputs_give_the_same_bytes_and_the_record_reads_back() {
    let dir = scratch();
    let a = dir.path().join("a.csv");
    let b = dir.path().join("b.csv");
    for out in [&a, &b] {
        weldcheck(&["simulate", "--left-weld", "-0.15", "--right-weld", "0.1", "--speed", "250", "--out", path_str(out)]).expect_code(0);
    }
    let (ta, tb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert_eq!(ta, tb);
    let rec = weldcheck_record::read_record(&a, &Default::default()).expect("the record reads back");
    assert_eq!(rec.speed_kmh, Some(250.0));
    assert!((rec.sample_rate_hz() - 25_600.0).abs() < 1.0);
    assert_eq!(rec.meta("param.left.weld_mm"), Some("-0.15"));
    assert!(rec.force_left_kn.is_some() && rec.aba_right.is_some());
}

#[test]
fn sample_rate_flag_sets_the_record_rate() {
    let dir = scratch();
    let out = dir.path().join("r.csv");
    weldcheck(&["simulate", "--weld", "0.1", "--sample-rate", "10240", "--out", path_str(&out)]).expect_code(0);
    let rec = weldcheck_record::read_record(&out, &Default::default()).unwrap();
    assert!((rec.sample_rate_hz() - 10_240.0).abs() < 1.0);
}

#[test]
fn out_of_range_parameter_is_one_line_naming_it_and_writes_nothing() {
    let dir = scratch();
    let out = dir.path().join("never.csv");
    let run = weldcheck(&["simulate", "--fastener-stiffness", "-3", "--out", path_str(&out)]).expect_code(2);
    let line = run.one_line_error();
    assert!(line.contains("track.fastener_stiffness_n_per_m") && line.contains("N/m"), "{line}");
    assert!(!out.exists());
}

#[test]
fn measured_profile_and_config_files() {
    let dir = scratch();
    let prof = dir.path().join("weld.csv");
    std::fs::write(&prof, "position_m,height_mm\n-0.05,0\n0,0.2\n0.05,0\n").unwrap();
    let run = weldcheck(&["simulate", "--profile", path_str(&prof), "--json"]).expect_code(0);
    let v: serde_json::Value = serde_json::from_str(run.stdout.trim()).unwrap();
    assert!(v["left"]["max_force_kn"].as_f64().unwrap() > 100.0, "a 0.2 mm measured weld hits hard");

    std::fs::write(&prof, "position_m,height_mm\n-0.05,0\n0,abc\n").unwrap();
    let run = weldcheck(&["simulate", "--profile", path_str(&prof)]).expect_code(2);
    let line = run.one_line_error();
    assert!(line.contains("weld.csv") && line.contains("line 3"), "{line}");
    // A header in other names could be in other units; a profile past the cosine weld's ±2 mm
    // is outside what the solver is checked over.
    std::fs::write(&prof, "x_mm,y\n-50,0\n0,0.2\n50,0\n").unwrap();
    let line = weldcheck(&["simulate", "--profile", path_str(&prof)]).expect_code(2).one_line_error().to_string();
    assert!(line.contains("line 1: header `x_mm,y`: expected `position_m,height_mm`"), "{line}");
    std::fs::write(&prof, "-0.05,0\n0,3\n0.05,0\n").unwrap();
    let line = weldcheck(&["simulate", "--profile", path_str(&prof)]).expect_code(2).one_line_error().to_string();
    assert!(line.contains("height 3 mm is outside ±2 mm"), "{line}");

    let cfg = dir.path().join("run.toml");
    std::fs::write(&cfg, "speed_kmh = 250\n[left]\nweld_mm = 0.3\n").unwrap();
    let run = weldcheck(&["simulate", "--config", path_str(&cfg), "--json"]).expect_code(0);
    let v: serde_json::Value = serde_json::from_str(run.stdout.trim()).unwrap();
    assert!(v["left"]["max_force_kn"].as_f64().unwrap() > 2.0 * v["right"]["max_force_kn"].as_f64().unwrap());

    std::fs::write(&cfg, "speed_kmh = 250\nbogus = 1\n").unwrap();
    let run = weldcheck(&["simulate", "--config", path_str(&cfg)]).expect_code(2);
    assert!(run.one_line_error().contains("run.toml"));
}

#[test]
fn print_config_round_trips_through_config() {
    let dir = scratch();
    let cfg = dir.path().join("all.toml");
    let printed = weldcheck(&["simulate", "--weld", "-0.15", "--speed", "280", "--print-config"]).expect_code(0);
    assert!(printed.stdout.contains("fastener_stiffness_n_per_m"), "every parameter is listed");
    std::fs::write(&cfg, &printed.stdout).unwrap();
    let a = weldcheck(&["simulate", "--config", path_str(&cfg), "--json"]).expect_code(0);
    let b = weldcheck(&["simulate", "--weld", "-0.15", "--speed", "280", "--json"]).expect_code(0);
    let strip = |s: &str| {
        let mut v: serde_json::Value = serde_json::from_str(s.trim()).unwrap();
        v.as_object_mut().unwrap().remove("wall_time_s");
        v
    };
    assert_eq!(strip(&a.stdout), strip(&b.stdout));
}

/// Runs `weldcheck ARGS`, expecting a one-line refusal (exit 2) within 2 s; returns the line.
fn quick_refusal(args: &[&str]) -> String {
    let started = std::time::Instant::now();
    let run = weldcheck(args).expect_code(2);
    let took = started.elapsed().as_secs_f64();
    assert!(took < 2.0, "{args:?} took {took} s");
    run.one_line_error().to_string()
}

#[test]
fn zero_sprung_mass_runs_as_a_bare_wheelset() {
    let dir = scratch();
    let cfg = dir.path().join("bare.toml");
    std::fs::write(&cfg, "[vehicle]\nsprung_mass_kg = 0.0\n").unwrap();
    let started = std::time::Instant::now();
    let run = weldcheck(&["simulate", "--config", path_str(&cfg), "--weld", "0.2", "--json"]).expect_code(0);
    assert!(started.elapsed().as_secs_f64() < 5.0);
    let v: serde_json::Value = serde_json::from_str(run.stdout.trim()).unwrap();
    // The bare wheelset (1168 kg) loads each wheel with 5.7 kN; the weld raises the force.
    let f = v["left"]["max_force_kn"].as_f64().unwrap();
    assert!(f > 1168.0 * 9.80665 / 2.0 * 1e-3, "{f}");
}

#[test]
fn runs_too_long_or_too_large_are_refused_in_one_line_within_2_s() {
    let dir = scratch();
    let prof = dir.path().join("wide.csv");
    std::fs::write(&prof, "-1e6,0\n0,0.3\n1e6,0\n").unwrap();
    let line = quick_refusal(&["simulate", "--profile", path_str(&prof)]);
    assert!(line.contains("wide.csv") && line.contains("off the rail") && line.contains("-4.8 to 4 m"), "{line}");

    let line = quick_refusal(&["simulate", "--speed", "10", "--dt", "1e-8"]);
    assert!(line.contains("run refused") && line.contains("dof-steps") && line.contains("numerics.dt_s"), "{line}");

    let cfg = dir.path().join("long.toml");
    std::fs::write(&cfg, "[numerics]\ntrack_margin_m = 100.0\nelement_length_m = 0.002\n").unwrap();
    let line = quick_refusal(&["simulate", "--config", path_str(&cfg)]);
    assert!(line.contains("run refused") && line.contains("numerics.track_margin_m"), "{line}");

    std::fs::write(&cfg, "[vehicle]\nsprung_mass_kg = 1e-9\n").unwrap();
    let line = quick_refusal(&["simulate", "--config", path_str(&cfg)]);
    assert!(line.contains("run refused") && line.contains("stable step"), "{line}");
}

#[test]
fn the_top_of_the_sample_rate_range_writes_a_record_that_reads_back() {
    let dir = scratch();
    let out = dir.path().join("fast.csv");
    weldcheck(&["simulate", "--sample-rate", "52500", "--out", path_str(&out)]).expect_code(0);
    let rec = weldcheck_record::read_record(&out, &Default::default()).unwrap();
    assert!((rec.sample_rate_hz() - 52_500.0).abs() < 1.0);
}

/// A rate the solver runs at but no record reads back at is refused before the solve when a
/// record is to be written (pass and run alike), naming the flag; without `--out` it runs.
#[test]
fn a_sample_rate_no_record_reads_back_at_is_refused_before_solving() {
    let dir = scratch();
    let out = dir.path().join("fast.csv");
    let welds = dir.path().join("welds.csv");
    std::fs::write(&welds, "position_m,rail,height_mm,wavelength_m
2.0,both,0.2,0.1
").unwrap();
    for rate in ["102400", "1500"] {
        let line = quick_refusal(&["simulate", "--sample-rate", rate, "--out", path_str(&out)]);
        assert!(line.contains(&format!("--sample-rate {rate}")) && line.contains("1900 to 52500 Hz"), "{line}");
        let line = quick_refusal(&["simulate", "--welds", path_str(&welds), "--run-length", "4", "--sample-rate", rate, "--out", path_str(&out)]);
        assert!(line.contains(&format!("--sample-rate {rate}")), "{line}");
        assert!(!out.exists());
    }
    weldcheck(&["simulate", "--sample-rate", "102400"]).expect_code(0);
}

#[test]
fn negative_numbers_reach_the_range_check_naming_the_flag() {
    let line = quick_refusal(&["simulate", "--dt", "-1"]);
    assert!(line.contains("--dt -1: numerics.dt_s = -1 s: expected"), "{line}");
    let line = quick_refusal(&["simulate", "--sample-rate", "-5"]);
    assert!(line.contains("--sample-rate -5") && line.contains("expected 1000 to 200000 Hz"), "{line}");
    for args in [["--count", "-1", "--seed", "1"], ["--count", "3", "--seed", "-1"]] {
        let line = quick_refusal(&[&["generate", "--out", "never"][..], &args[..]].concat());
        let flag = if args[1] == "-1" { "--count" } else { "--seed" };
        assert!(line.contains(flag) && line.contains("whole number from 0") && !line.contains("unexpected argument"), "{line}");
    }
    let line = quick_refusal(&["generate", "--count", "3", "--seed", "1", "--out", "never", "--shard", "-1/2"]);
    assert!(line.contains("--shard") && line.contains("K/N"), "{line}");
    let line = quick_refusal(&["train", "never", "--out", "never.json", "--folds", "-1"]);
    assert!(line.contains("--folds") && line.contains("whole number from 0"), "{line}");
}

#[test]
fn a_config_files_range_error_names_the_file() {
    let dir = scratch();
    let cfg = dir.path().join("bad.toml");
    std::fs::write(&cfg, "[vehicle]\nsprung_mass_kg = -1.0\n").unwrap();
    let line = quick_refusal(&["simulate", "--config", path_str(&cfg)]);
    assert!(line.contains("bad.toml: vehicle.sprung_mass_kg = -1 kg: expected 0 to 40000 kg"), "{line}");
    // A flag over the file is named instead of it.
    std::fs::write(&cfg, "speed_kmh = 250\n").unwrap();
    let line = quick_refusal(&["simulate", "--config", path_str(&cfg), "--speed", "600"]);
    assert!(line.contains("--speed 600: speed_kmh = 600 km/h: expected 10 to 500 km/h") && !line.contains("bad.toml"), "{line}");
}

#[test]
fn a_wheelset_too_light_for_its_parts_is_named_as_its_mass_not_as_a_profile() {
    let dir = scratch();
    let cfg = dir.path().join("light.toml");
    std::fs::write(&cfg, "[vehicle]\nwheelset_mass_kg = 400.0\n").unwrap();
    let line = quick_refusal(&["simulate", "--config", path_str(&cfg)]);
    assert!(line.contains("light.toml: vehicle.wheelset_mass_kg = 400 kg leaves"), "{line}");
    assert!(line.contains("expected at least 50 kg") && !line.contains("parameter vehicle:"), "{line}");
}

/// The record's and the picture's destinations are checked before the solver runs: a --png in
/// a missing folder overwrote the file at --out (written first) and then failed.
#[test]
fn a_bad_png_or_out_path_is_refused_before_solving_leaving_the_record_as_it_was() {
    let dir = scratch();
    let keep = dir.path().join("keep.csv");
    std::fs::write(&keep, "old\n").unwrap();
    let png = dir.path().join("missing/x.png");
    let line = quick_refusal(&["simulate", "--weld", "0.3", "--out", path_str(&keep), "--png", path_str(&png)]);
    assert!(line.contains(path_str(&png)) && line.contains("--png: cannot write the PNG: folder"), "{line}");
    assert_eq!(std::fs::read_to_string(&keep).unwrap(), "old\n", "the record was overwritten");
    let out = dir.path().join("missing/r.csv");
    let line = quick_refusal(&["simulate", "--weld", "0.3", "--out", path_str(&out)]);
    assert!(line.contains(path_str(&out)) && line.contains("--out: cannot write the record: folder"), "{line}");
    let line = quick_refusal(&["simulate", "--weld", "0.3", "--out", path_str(dir.path())]);
    assert!(line.contains("--out: is a folder, expected a record file name"), "{line}");
}

/// At 2048 Hz the record's own columns peak below the solver's (its force 174 kN, the force
/// column 150 kN: an impact spans a few samples), and simulate says so beside the solver's
/// peaks; at the default 25.6 kHz they agree within 1 % and no such line is printed.
#[test]
fn a_record_at_a_low_rate_prints_its_own_lower_peaks() {
    let dir = scratch();
    let low = dir.path().join("low.csv");
    let out = weldcheck(&["simulate", "--weld", "0.3", "--speed", "200", "--sample-rate", "2048", "--out", path_str(&low)]).expect_code(0).stdout;
    let line = out.lines().position(|l| l.contains("the record's columns, at 2048 Hz")).unwrap_or_else(|| panic!("{out}"));
    let field = |l: &str, after: &str| -> f64 { l.split(after).nth(1).unwrap().split_whitespace().next().unwrap().parse().unwrap() };
    let solver = out.lines().find(|l| l.trim_start().starts_with("left ") && l.contains("min force")).unwrap();
    let record = out.lines().skip(line + 1).find(|l| l.trim_start().starts_with("left")).unwrap();
    let (f_solver, f_record) = (field(solver, "max force"), field(record, "max force"));
    assert!(f_record < 0.95 * f_solver, "{f_record} against {f_solver}: {out}");
    // The record's peak is its force column's.
    let text = std::fs::read_to_string(&low).unwrap();
    let header: Vec<&str> = text.lines().find(|l| l.starts_with("time_s")).unwrap().split(',').collect();
    let col = header.iter().position(|c| *c == "force_left_kn").unwrap();
    let peak = text.lines().filter(|l| !l.starts_with('#') && !l.starts_with("time_s")).map(|l| l.split(',').nth(col).unwrap().parse::<f64>().unwrap()).fold(f64::MIN, f64::max);
    assert!((peak - f_record).abs() < 0.01, "{peak} against {f_record}");
    let high = dir.path().join("high.csv");
    let out = weldcheck(&["simulate", "--weld", "0.3", "--speed", "200", "--out", path_str(&high)]).expect_code(0).stdout;
    assert!(!out.contains("the record's columns"), "{out}");
}

/// A flag that does nothing without its partner is refused, not ignored: --seed without
/// --roughness, detect --features without --json.
#[test]
fn a_flag_without_its_partner_is_refused() {
    for args in [vec!["simulate", "--weld", "0.2", "--seed", "3"], vec!["detect", "data/synthetic/example_weld.csv", "--features"]] {
        let r = weldcheck(&args).expect_code(2);
        assert!(r.stderr.contains("required arguments were not provided"), "{args:?}: {}", r.stderr);
    }
}

/// Interrupted while it writes a long run (Ctrl-C's SIGINT, or `kill`'s SIGTERM), `simulate`
/// leaves neither its output nor the hidden temporary file it was writing it through, says so
/// in one line, and exits 130.
#[cfg(unix)]
#[test]
fn an_interrupted_simulate_leaves_neither_its_output_nor_a_temporary_file() {
    use std::process::{Command, Stdio};
    use std::time::{Duration, Instant};
    let temps = |dir: &std::path::Path| -> Vec<String> { std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).filter(|n| n.ends_with(".tmp")).collect() };
    for signal in ["INT", "TERM"] {
        let dir = scratch();
        let out = dir.path().join("long.csv");
        // 3 km at 300 km/h: tens of seconds of solving and writing.
        let mut child = Command::new(env!("CARGO_BIN_EXE_weldcheck"))
            .args(["simulate", "--run-length", "3000", "--speed", "300", "--out", path_str(&out)])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the weldcheck binary runs");
        // Interrupted once it is writing the run (its temporary file is there).
        let started = Instant::now();
        while temps(dir.path()).is_empty() {
            assert!(child.try_wait().unwrap().is_none() && started.elapsed() < Duration::from_secs(60), "simulate ended or wrote nothing");
            std::thread::sleep(Duration::from_millis(5));
        }
        let sent = Command::new("kill").args([format!("-{signal}"), child.id().to_string()]).status().expect("kill runs");
        assert!(sent.success());
        let o = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(130), "SIG{signal}: {stderr}");
        assert_eq!(stderr.trim_end(), "weldcheck: interrupted: 1 unfinished output removed", "SIG{signal}");
        assert!(temps(dir.path()).is_empty() && !out.exists(), "SIG{signal}: {:?}", std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect::<Vec<_>>());
    }
}
