//! `weldcheck simulate --welds` and `generate --runs`: whole runs with many welds.

use std::path::Path;

use crate::util::{path_str, scratch, weldcheck};

const WELDS: &str = "position_m,rail,height_mm,wavelength_m\n# three welds\n8.45,both,0.2,0.1\n21.2,left,-0.3,0.15\n33.0,right,0.15,0.2\n";

const CONFIG: &str = "run_length_m = 36.0\n\n[[welds]]\nposition_m = 8.45\nrail = \"both\"\nheight_mm = 0.2\nwavelength_m = 0.1\n\n[[welds]]\nposition_m = 21.2\nrail = \"left\"\nheight_mm = -0.3\nwavelength_m = 0.15\n\n[[welds]]\nposition_m = 33.0\nrail = \"right\"\nheight_mm = 0.15\nwavelength_m = 0.2\n";

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// The run's summary without its wall time.
fn summary(stdout: &str) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_str(stdout.trim()).expect("one JSON line");
    v.as_object_mut().unwrap().remove("wall_time_s");
    v
}

#[test]
fn simulate_a_run_from_a_welds_file_streams_a_record_that_reads_back() {
    let dir = scratch();
    let welds = write(dir.path(), "w.csv", WELDS);
    let out = dir.path().join("run.csv");
    let run = weldcheck(&["simulate", "--welds", &welds, "--run-length", "36", "--json", "--out", path_str(&out)]).expect_code(0);
    let v = summary(&run.stdout);
    let peaks = v["welds"].as_array().expect("a list of welds");
    assert_eq!(peaks.len(), 3);
    assert_eq!(peaks[1]["weld"]["rail"], "left");
    assert!((peaks[1]["weld"]["position_m"].as_f64().unwrap() - 21.2).abs() < 1e-12);
    // Each weld's own rail takes the impact.
    assert!(peaks[0]["left"]["max_force_kn"].as_f64().unwrap() > 120.0);
    assert!(peaks[1]["right"]["max_force_kn"].as_f64().unwrap() < 70.0);
    let rec = weldcheck_record::read_record(&out, &Default::default()).expect("the run's record reads back");
    assert!((rec.sample_rate_hz() - 25_600.0).abs() < 1.0);
    // 36 m at 300 km/h: 0.432 s, a sample at 0 s and every period to the end.
    assert_eq!(rec.len() as u64, v["samples"].as_u64().unwrap());
    assert_eq!(rec.len(), (0.432f64 * 25_600.0).ceil() as usize + 1);
    assert_eq!(rec.meta("run.welds"), Some("3"));
    let max_left = rec.force_left_kn.as_ref().unwrap().iter().copied().fold(0.0, f64::max);
    assert!((max_left - peaks[0]["left"]["max_force_kn"].as_f64().unwrap()).abs() < 5.0, "{max_left}");
}

#[test]
fn a_run_from_the_config_is_the_same_run_as_from_a_welds_file() {
    let dir = scratch();
    let welds = write(dir.path(), "w.csv", WELDS);
    let config = write(dir.path(), "run.toml", CONFIG);
    let a = weldcheck(&["simulate", "--welds", &welds, "--run-length", "36", "--json"]).expect_code(0);
    let b = weldcheck(&["simulate", "--config", &config, "--json"]).expect_code(0);
    assert_eq!(summary(&a.stdout), summary(&b.stdout));
    // Roughness with a seed: deterministic, and it changes the run.
    let r1 = weldcheck(&["simulate", "--config", &config, "--roughness", "--seed", "7", "--json"]).expect_code(0);
    let r2 = weldcheck(&["simulate", "--config", &config, "--roughness", "--seed", "7", "--json"]).expect_code(0);
    assert_eq!(summary(&r1.stdout), summary(&r2.stdout));
    assert_ne!(summary(&r1.stdout), summary(&a.stdout));
}

/// A config file without a run's keys still sets the run's system and numerics (it was once
/// read only when it held `welds` or `run_length_m`, and a run took the defaults).
#[test]
fn a_system_config_sets_a_runs_parameters() {
    let dir = scratch();
    let welds = write(dir.path(), "w.csv", WELDS);
    let config = write(dir.path(), "system.toml", "[numerics]\nsample_rate_hz = 5120.0\n");
    let out = dir.path().join("run.csv");
    weldcheck(&["simulate", "--welds", &welds, "--run-length", "36", "--config", &config, "--out", path_str(&out)]).expect_code(0);
    let rec = weldcheck_record::read_record(&out, &Default::default()).expect("the run's record reads back");
    assert!((rec.sample_rate_hz() - 5120.0).abs() < 1.0, "{}", rec.sample_rate_hz());
    assert_eq!(rec.meta("param.numerics.sample_rate_hz"), Some("5120.0"));
}

/// A rough run's record starts in steady rolling: its first 0.5 m after the 0.15 s run-up
/// read as after a 0.4 s one, within a tenth of the ABA's level there, where a record taken
/// from the static start differs by over half of it. The roughness is drawn along the track,
/// so all three roll on the same rail.
#[test]
fn a_rough_runs_record_starts_in_steady_rolling() {
    let dir = scratch();
    let welds = write(dir.path(), "none.csv", "position_m,rail,height_mm,wavelength_m\n");
    let first_half_metre = |run_up_s: &str| -> Vec<f64> {
        let config = write(dir.path(), &format!("up{run_up_s}.toml"), &format!("[numerics]\nrun_up_s = {run_up_s}\n"));
        let out = dir.path().join(format!("up{run_up_s}.csv"));
        let flags = ["simulate", "--welds", &welds, "--run-length", "3", "--speed", "300", "--roughness", "--seed", "1", "--config", &config, "--out", path_str(&out)];
        weldcheck(&flags).expect_code(0);
        let rec = weldcheck_record::read_record(&out, &Default::default()).unwrap();
        let n = (0.5 / (300.0 / 3.6) * rec.sample_rate_hz()).round() as usize;
        rec.aba_left.unwrap()[..n].to_vec()
    };
    let rms = |x: &[f64]| (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt();
    let diff = |a: &[f64], b: &[f64]| rms(&a.iter().zip(b).map(|(p, q)| p - q).collect::<Vec<_>>());
    let (steady, run_up, from_rest) = (first_half_metre("0.4"), first_half_metre("0.15"), first_half_metre("0.0"));
    let level = rms(&steady);
    assert!(diff(&run_up, &steady) < 0.1 * level, "{} against a level of {level} m/s²", diff(&run_up, &steady));
    assert!(diff(&from_rest, &steady) > 0.5 * level, "{} against a level of {level} m/s²", diff(&from_rest, &steady));
}

#[test]
fn a_bad_welds_row_is_one_line_naming_the_file_and_line_and_writes_nothing() {
    let dir = scratch();
    let out = dir.path().join("never.csv");
    let cases = [
        ("rail", "position_m,rail,height_mm,wavelength_m\n8.45,both,0.2,0.1\n12.0,middle,0.2,0.1\n", "line 3", "rail `middle`"),
        ("number", "position_m,rail,height_mm,wavelength_m\n8.45,both,0.2mm,0.1\n", "line 2", "height_mm `0.2mm`"),
        ("short", "position_m,rail,height_mm,wavelength_m\n\n8.45,both\n", "line 3", "expected `position_m,rail,height_mm,wavelength_m`"),
        ("header", "pos,rail,h,l\n8.45,both,0.2,0.1\n", "line 1", "expected the header"),
        ("range", "position_m,rail,height_mm,wavelength_m\n8.45,both,0.2,0.1\n# far\n20.0,right,3.5,0.1\n", "line 4", "height_mm = 3.5 mm: expected -2 to 2 mm"),
        ("off the run", "position_m,rail,height_mm,wavelength_m\n40.0,left,0.2,0.1\n", "line 2", "position_m = 40 m"),
        ("overlap", "position_m,rail,height_mm,wavelength_m\n8.45,both,0.2,0.1\n8.5,left,0.2,0.1\n", "line 3", "overlaps"),
    ];
    for (name, text, line, what) in cases {
        let welds = write(dir.path(), &format!("{name}.csv"), text);
        let run = weldcheck(&["simulate", "--welds", &welds, "--run-length", "36", "--out", path_str(&out)]).expect_code(2);
        let msg = run.one_line_error();
        assert!(msg.contains(&welds) && msg.contains(line) && msg.contains(what), "{name}: {msg}");
        assert!(!out.exists(), "{name}");
    }
    // A run needs its length; the single-weld flags are refused in a run.
    let welds = write(dir.path(), "w.csv", WELDS);
    let msg = weldcheck(&["simulate", "--welds", &welds]).expect_code(2).one_line_error().to_string();
    assert!(msg.contains("--run-length"), "{msg}");
    let msg = weldcheck(&["simulate", "--welds", &welds, "--run-length", "36", "--weld", "0.2"]).expect_code(2).one_line_error().to_string();
    assert!(msg.contains("--weld") && msg.contains("--welds"), "{msg}");
    let msg = weldcheck(&["simulate", "--welds", &welds, "--run-length", "0.5"]).expect_code(2).one_line_error().to_string();
    assert!(msg.contains("--run-length") && msg.contains("run_length_m"), "{msg}");
    let config = write(dir.path(), "bad.toml", "run_length_m = 36.0\n[[welds]]\nposition_m = 8.0\nrail = \"up\"\nheight_mm = 0.2\nwavelength_m = 0.1\n");
    let msg = weldcheck(&["simulate", "--config", &config]).expect_code(2).one_line_error().to_string();
    assert!(msg.contains(&config) && msg.contains("welds"), "{msg}");
}

/// A run config's type error names its key, and a weld's its index: read through a JSON value,
/// they said only "invalid type: string …, expected f64" and "welds: unknown variant …".
#[test]
fn a_run_configs_type_error_names_its_key_and_weld() {
    let dir = scratch();
    let weld = |rail: &str| format!("[[welds]]\nposition_m = 8.0\nrail = \"{rail}\"\nheight_mm = 0.2\nwavelength_m = 0.1\n");
    let cases = [
        ("stiff.toml", "run_length_m = 50\n[track]\nfastener_stiffness_n_per_m = \"22e6\"\n".to_string(), "track.fastener_stiffness_n_per_m: invalid type: string \"22e6\", expected f64"),
        ("rail.toml", format!("run_length_m = 50\n{}{}{}", weld("left"), weld("right"), weld("lft")), "welds[2].rail: unknown variant `lft`, expected one of `left`, `right`, `both`"),
        ("rail.json", r#"{"run_length_m": 50, "welds": [{"position_m": 8, "rail": 3, "height_mm": 0.2, "wavelength_m": 0.1}]}"#.to_string(), "welds[0].rail: invalid type: integer `3`"),
        ("short.toml", "run_length_m = 50\n[[welds]]\nposition_m = 8.0\nrail = \"left\"\n".to_string(), "welds[0]: missing field `height_mm`"),
    ];
    for (name, text, want) in cases {
        let config = write(dir.path(), name, &text);
        let msg = weldcheck(&["simulate", "--config", &config]).expect_code(2).one_line_error().to_string();
        assert!(msg.contains(&format!("{config}: {want}")), "{name}: {msg}");
    }
}

#[test]
fn generate_runs_writes_labelled_runs_that_simulate_reads_back() {
    let dir = scratch();
    let out = dir.path().join("runs");
    weldcheck(&["generate", "--runs", "2", "--run-length", "150", "--seed", "5", "--fixed-system", "--fast", "--out", path_str(&out)]).expect_code(0);
    let manifest = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let rows: Vec<&str> = manifest.lines().filter(|l| !l.starts_with('#')).collect();
    assert!(rows[0].starts_with("file,welds_file,length_m,speed_kmh,events"), "{manifest}");
    assert_eq!(rows.len(), 3, "{manifest}");
    let mut events = 0;
    for row in &rows[1..] {
        let f: Vec<&str> = row.split(',').collect();
        let rec = weldcheck_record::read_record(&out.join(f[0]), &Default::default()).expect("each run's record reads back");
        let speed: f64 = f[3].parse().unwrap();
        assert!((160.0..=420.0).contains(&speed));
        assert!((rec.time_s.last().unwrap() - 150.0 / (speed / 3.6)).abs() < 2.0 / rec.sample_rate_hz());
        let welds = std::fs::read_to_string(out.join(f[1])).unwrap();
        let mut lines = welds.lines();
        assert_eq!(lines.next(), Some("position_m,rail,height_mm,wavelength_m,class,event,max_force_kn"));
        let n: usize = f[4].parse().unwrap();
        let last_event = lines.map(|l| l.split(',').nth(5).unwrap().parse::<usize>().unwrap()).max().unwrap_or(0);
        assert_eq!(last_event, n);
        events += n;
        // The welds file is a run's input as it stands.
        weldcheck(&["simulate", "--welds", path_str(&out.join(f[1])), "--run-length", "150", "--speed", f[3], "--print-config"]).expect_code(0);
    }
    assert!(events >= 2, "{manifest}");
    // Same seed, same runs: byte for byte.
    let again = dir.path().join("again");
    weldcheck(&["generate", "--runs", "2", "--run-length", "150", "--seed", "5", "--fixed-system", "--fast", "--out", path_str(&again)]).expect_code(0);
    for name in ["runs.csv", "run_000000.csv", "run_000001_welds.csv"] {
        assert_eq!(std::fs::read(out.join(name)).unwrap(), std::fs::read(again.join(name)).unwrap(), "{name}");
    }
}

/// `evaluate --runs` scores generated runs against their welds files, and `--list` names, under
/// each run's row, every weld site no event matched and every false event, as many of each as
/// the row counts. The truth is edited to know both: run 0's first weld is taken out of its
/// welds file (its event is then false) and a weld that was never rolled is put in at 75 m (a
/// miss). Without `--list` the report is the same less those lines.
#[test]
fn evaluate_runs_lists_each_missed_weld_and_false_event_its_rows_count() {
    let dir = scratch();
    let out = dir.path().join("runs");
    weldcheck(&["generate", "--runs", "2", "--run-length", "150", "--seed", "5", "--fixed-system", "--fast", "--out", path_str(&out)]).expect_code(0);
    let welds = out.join("run_000000_welds.csv");
    let text = std::fs::read_to_string(&welds).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    let first_event = lines[1].split(',').nth(5).unwrap().to_string();
    let taken_at: f64 = lines[1].split(',').next().unwrap().parse().unwrap();
    lines.retain(|l| l.split(',').nth(5) != Some(first_event.as_str()));
    assert!(lines.iter().skip(1).all(|l| (l.split(',').next().unwrap().parse::<f64>().unwrap() - 75.0).abs() > 1.0), "{text}");
    let never = "75.0,both,0.2,0.1,convex,99,0";
    std::fs::write(&welds, format!("{}\n{never}\n", lines.join("\n"))).unwrap();

    // Given to train, or to evaluate as a set, it is named for what it is.
    for cmd in [vec!["train", path_str(&out), "--out", "never.json"], vec!["evaluate", path_str(&out)]] {
        let r = weldcheck(&cmd).expect_code(2);
        assert!(r.one_line_error().contains("a folder of labelled runs") && r.stderr.contains("evaluate --runs"), "{cmd:?}: {}", r.stderr);
    }
    let plain = weldcheck(&["evaluate", "--runs", path_str(&out)]).expect_code(0).stdout;
    let text = weldcheck(&["evaluate", "--runs", path_str(&out), "--list"]).expect_code(0).stdout;
    let listed = |l: &str| l.starts_with("    missed at ") || l.starts_with("    false event at ");
    let unlisted: String = text.lines().filter(|l| !listed(l)).map(|l| format!("{l}\n")).collect();
    assert_eq!(unlisted, plain);
    let lines: Vec<&str> = text.lines().collect();
    let rows: Vec<usize> = (0..lines.len()).filter(|&i| lines[i].trim_start().starts_with("run_")).collect();
    assert_eq!(rows.len(), 2, "{text}");
    for &i in &rows {
        let f: Vec<&str> = lines[i].split_whitespace().collect();
        let under: Vec<&str> = lines[i + 1..].iter().take_while(|l| listed(l)).map(|l| l.trim_start()).collect();
        let (mut found, mut total) = (0, 0);
        for bin in &f[2..5] {
            let (a, b) = bin.split_once('/').unwrap();
            found += a.parse::<usize>().unwrap();
            total += b.parse::<usize>().unwrap();
        }
        let missed: Vec<&str> = under.iter().filter_map(|l| l.strip_prefix("missed at ")).collect();
        let false_at: Vec<f64> = under.iter().filter_map(|l| l.strip_prefix("false event at ")).map(|l| l.split(" m:").next().unwrap().parse().unwrap()).collect();
        assert_eq!(missed.len(), total - found, "{text}");
        assert_eq!(false_at.len(), f[5].parse::<usize>().unwrap(), "{text}");
        if f[0] == "run_000000" {
            assert!(missed.iter().any(|m| m.starts_with("75.00 m: convex, δ +0.200 / +0.200 mm, λ 0.100 / 0.100 m")), "{text}");
            assert!(false_at.iter().any(|p| (p - taken_at).abs() < 0.3), "no false event at {taken_at}: {text}");
        }
    }
}

/// A speed band holding no run reports its errors as "-", never a NaN or a signed zero
/// (`--speeds 500:600` holds none of these runs).
#[test]
fn evaluate_runs_reports_an_empty_speed_band_without_numbers() {
    let dir = scratch();
    let out = dir.path().join("runs");
    weldcheck(&["generate", "--runs", "1", "--run-length", "100", "--seed", "5", "--fixed-system", "--fast", "--out", path_str(&out)]).expect_code(0);
    let text = weldcheck(&["evaluate", "--runs", path_str(&out), "--speeds", "500:600"]).expect_code(0).stdout;
    let band: Vec<&str> = text.lines().skip_while(|l| !l.starts_with("runs at 500–600 km/h")).take_while(|l| !l.starts_with("all runs")).collect();
    assert!(band.first().is_some_and(|l| l.contains(": 0 runs")), "{text}");
    assert!(band.iter().any(|l| l.contains("position error (event − weld centre): - (no weld found)")), "{text}");
    assert!(band.iter().any(|l| l.contains("δ error (event − truth, welded rails of found sites): - (no welded rail found)")), "{text}");
    assert!(!text.contains("NaN") && !text.contains("-0.000"), "{text}");
    // `--assess` reads the run at its header's load; a welds file without the solver's force
    // (a run made before the column) is refused, naming it, rather than scored as no weld.
    let text = weldcheck(&["evaluate", "--runs", path_str(&out), "--assess"]).expect_code(0).stdout;
    assert!(text.contains("(a `wheel_load_kn` header): 1 of the 1 with events") && !text.contains("NaN"), "{text}");
    let welds = out.join("run_000000_welds.csv");
    let stripped: Vec<String> = std::fs::read_to_string(&welds).unwrap().lines().map(|l| l.rsplit_once(',').unwrap().0.to_string()).collect();
    std::fs::write(&welds, stripped.join("\n") + "\n").unwrap();
    let run = weldcheck(&["evaluate", "--runs", path_str(&out), "--assess"]).expect_code(2);
    assert!(run.stderr.contains("run_000000_welds.csv") && run.stderr.contains("max_force_kn"), "{}", run.stderr);
}

/// On rough rail the assessed force's 95 % interval holds the solver's force for about 95 %
/// of welds: the interval is widened to the calibration's spread sweep (drawn vehicles,
/// tracks, loads and rough rail, read with the class relations; data/synthetic/README.md),
/// whose draws (seed 5151, single welds) are not these. Twelve runs of 250 m (seed 88,
/// roughness and noise as `generate --runs` draws them, the shipped vehicle and track with
/// each run's drawn load, given to `assess` as `--wheel-load` from the run's median contact
/// force): each weld of |δ| ≥ 0.1 mm an event lies within 0.3 m of, the force interval of the
/// rail read highest against the solver's max force of the weld (54 of 56 held when written;
/// 28 with the clean relations' interval alone).
#[test]
fn on_rough_rail_the_force_interval_holds_the_solvers_force() {
    let dir = scratch();
    let out = dir.path().join("runs");
    weldcheck(&["generate", "--runs", "12", "--run-length", "250", "--seed", "88", "--fixed-system", "--out", path_str(&out)]).expect_code(0);
    let (mut held, mut read_welds) = (0, 0);
    for k in 0..12 {
        let run = out.join(format!("run_{k:06}.csv"));
        let rec = weldcheck_record::read_record(&run, &Default::default()).unwrap();
        let mut f: Vec<f64> = rec.force_left_kn.clone().unwrap();
        f.sort_by(f64::total_cmp);
        let load = format!("{:.2}", f[f.len() / 2]);
        let assessed = crate::util::events(&weldcheck(&["assess", path_str(&run), "--json", "--wheel-load", &load]).stdout);
        let welds = std::fs::read_to_string(out.join(format!("run_{k:06}_welds.csv"))).unwrap();
        for line in welds.lines().skip(1) {
            let c: Vec<&str> = line.split(',').collect();
            let (at, rail, height, truth): (f64, &str, f64, f64) = (c[0].parse().unwrap(), c[1], c[2].parse().unwrap(), c[6].parse().unwrap());
            if c[4] == "smooth" || height.abs() < 0.1 {
                continue;
            }
            let Some(e) = assessed.iter().find(|e| e["position_m"].as_f64().is_some_and(|p| (p - at).abs() < 0.3)) else { continue };
            let sides: &[&str] = if rail == "both" { &["left", "right"] } else { &[rail] };
            // The rail read highest: the weld's max force is the larger of its rails'.
            let read = sides.iter().filter_map(|s| e[*s]["max_force_interval_kn"].as_array().map(|iv| (e[*s]["max_force_kn"].as_f64().unwrap(), iv.clone()))).max_by(|a, b| a.0.total_cmp(&b.0));
            let Some((_, iv)) = read else { continue };
            read_welds += 1;
            held += usize::from(iv[0].as_f64().unwrap() <= truth && truth <= iv[1].as_f64().unwrap());
        }
    }
    assert!(read_welds >= 40, "{read_welds} welds read");
    assert!(held as f64 >= 0.9 * read_welds as f64, "the interval held the solver's force on {held} of {read_welds} welds");
    // `evaluate --runs --assess` scores the same, each run read at its header's static load.
    let text = weldcheck(&["evaluate", "--runs", path_str(&out), "--assess"]).expect_code(0).stdout;
    assert!(text.contains("(a `wheel_load_kn` header): 12 of the 12 with events"), "{text}");
    let line = text.lines().find(|l| l.contains("the solver's force within the interval:")).expect("the interval's line");
    let (k, n) = line.rsplit_once('(').and_then(|(_, r)| r.trim_end_matches(')').split_once('/')).map(|(a, b)| (a.parse::<f64>().unwrap(), b.parse::<f64>().unwrap())).unwrap();
    assert!(n >= 40.0 && k >= 0.9 * n, "{line}");
}
