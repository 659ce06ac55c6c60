//! `weldcheck train`: progress in a log, and a manifest read by column name.

use crate::util::{path_str, scratch, weldcheck, weldcheck_env};

/// Without a terminal, `train` prints plain progress lines on stderr: the set being read,
/// then each cross-validation fold's and the model's boosting rounds, each phase closed by a
/// `done in` line.
#[test]
fn train_progress_is_plain_lines_when_stderr_is_a_log() {
    let dir = scratch();
    let set = dir.path().join("set");
    weldcheck(&["generate", "--count", "80", "--seed", "9", "--fast", "--out", path_str(&set)]).expect_code(0);
    let model = dir.path().join("m.json");
    let run = weldcheck_env(
        &[
            "train", path_str(&set), "--out", path_str(&model), "--folds", "2", "--smooth-folds", "0", "--rounds", "3", "--height-rounds", "2",
        ],
        &[("WELDCHECK_PROGRESS_SECS", "0")],
    )
    .expect_code(0);
    let lines: Vec<&str> = run.stderr.lines().collect();
    for l in &lines {
        assert!(l.starts_with("train ") && (l.contains(" records (") || l.contains(" rounds (")) && l.contains("/s, "), "{l}");
    }
    let reading = format!("train reading {}: 80/80 records (100.0 %)", set.display());
    for closing in [
        reading.as_str(),
        "train cross-validation fold 1/2 classifier: 3/3 rounds (100.0 %)",
        "train cross-validation fold 2/2 height regressions: 4/4 rounds (100.0 %)",
        "train classifier: 3/3 rounds (100.0 %)",
        "train height regressions: 4/4 rounds (100.0 %)",
    ] {
        assert!(lines.iter().any(|l| l.starts_with(closing) && l.contains("done in")), "no {closing:?} line in\n{}", run.stderr);
    }
    // The interval is 0: a line for each round before the last as well.
    assert!(lines.iter().any(|l| l.starts_with("train classifier: 1/3 rounds")), "{}", run.stderr);
    assert!(!run.stderr.contains('\r'), "no terminal control in a log: {:?}", run.stderr);
}

/// An --out train cannot write is refused before the sets are read and the model trained
/// (minutes), not after: here the set folder holds no set, and the --out is what is named.
#[test]
fn train_refuses_an_unwritable_out_before_reading_the_set() {
    let dir = scratch();
    let out = dir.path().join("missing/m.json");
    let run = weldcheck(&["train", path_str(dir.path()), "--out", path_str(&out)]).expect_code(2);
    let line = run.one_line_error();
    assert!(line.contains(path_str(&out)) && line.contains("--out: cannot write the model: folder"), "{line}");
    assert!(run.stdout.is_empty(), "{}", run.stdout);
}

/// A manifest row that does not parse is refused on one line naming the file, line and column.
#[test]
fn a_bad_manifest_row_names_file_line_and_column() {
    let dir = scratch();
    let set = dir.path().join("set");
    weldcheck(&["generate", "--count", "12", "--seed", "9", "--fast", "--out", path_str(&set)]).expect_code(0);
    let manifest = set.join("manifest.csv");
    let text = std::fs::read_to_string(&manifest).unwrap();
    let (line, row) = text.lines().enumerate().find(|(_, l)| l.starts_with("rec_000003.csv,")).unwrap();
    let mut fields: Vec<&str> = row.split(',').collect();
    fields[7] = "fast";
    std::fs::write(&manifest, text.replace(row, &fields.join(","))).unwrap();
    let run = weldcheck(&["train", path_str(&set), "--out", path_str(&dir.path().join("m.json"))]).expect_code(2);
    let want = format!("{}:{}: column speed_kmh = \"fast\": invalid float literal", manifest.display(), line + 1);
    assert!(run.one_line_error().contains(&want), "{}", run.stderr);
}

/// A generated set of `count` records (seed 9, fast) in `dir` and a model trained on it in a
/// few rounds: the set's folder, the model's file and its JSON.
fn tiny_model(dir: &std::path::Path, count: u32) -> (std::path::PathBuf, std::path::PathBuf, serde_json::Value) {
    let set = dir.join("set");
    weldcheck(&["generate", "--count", &count.to_string(), "--seed", "9", "--fast", "--out", path_str(&set)]).expect_code(0);
    let model = dir.join("m.json");
    weldcheck(&["train", path_str(&set), "--out", path_str(&model), "--folds", "0", "--smooth-folds", "0", "--rounds", "3", "--height-rounds", "2"])
        .expect_code(0);
    let m = serde_json::from_str(&std::fs::read_to_string(&model).unwrap()).unwrap();
    (set, model, m)
}

/// A trained model records the speeds, sample rates and channels of its training records, and
/// `detect` judges by them: a record inside the set's speeds is not refused for its speed, one
/// outside them is.
#[test]
fn a_model_records_the_domain_it_was_trained_on() {
    let dir = scratch();
    let (set, model, m) = tiny_model(dir.path(), 80);
    let manifest = std::fs::read_to_string(set.join("manifest.csv")).unwrap();
    let rows: Vec<&str> = manifest.lines().filter(|l| !l.starts_with('#')).collect();
    let col = rows[0].split(',').position(|c| c == "speed_kmh").unwrap();
    let speeds: Vec<f64> = rows[1..].iter().map(|r| r.split(',').nth(col).unwrap().parse().unwrap()).collect();
    let (lo, hi) = speeds.iter().fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    let d = &m["domain"];
    assert_eq!(d["speed_kmh"][0].as_f64().unwrap(), lo, "{d}");
    assert_eq!(d["speed_kmh"][1].as_f64().unwrap(), hi, "{d}");
    let rates = (d["sample_rate_hz"][0].as_f64().unwrap(), d["sample_rate_hz"][1].as_f64().unwrap());
    assert!(rates.0 >= 1_900.0 && rates.0 <= rates.1 && rates.1 <= 52_500.0, "{d}");
    // A record at a speed between the set's extremes, and one far below them.
    let inside = 0.5 * (lo + hi);
    for (speed, refused) in [(inside, false), (0.5 * lo, true)] {
        let rec = dir.path().join(format!("r{speed:.0}.csv"));
        weldcheck(&["simulate", "--weld", "0.2", "--speed", &format!("{speed}"), "--out", path_str(&rec)]).expect_code(0);
        let r = weldcheck(&["detect", "--json", "--model", path_str(&model), path_str(&rec)]);
        let event: serde_json::Value = serde_json::from_str(r.stdout.lines().next().unwrap()).unwrap();
        let reasons: Vec<&str> = event["reasons"].as_array().unwrap().iter().map(|c| c.as_str().unwrap()).collect();
        assert_eq!(reasons.contains(&"speed-outside-trained"), refused, "{speed} km/h: {reasons:?}");
    }
}

/// A shard of a set read alone (`--allow-incomplete`) can lack whole classes: record i is of
/// class i mod 6, so shard 0 of 2 holds only smooth, concave and one-sided concave records. A
/// model trained on it never names the others (trained on the 12000 records of seed 1's shard
/// 0 of 2: 40 % balanced accuracy on the steady validation set): refused, naming the classes,
/// no file written.
#[test]
fn a_set_without_every_class_is_refused() {
    let dir = scratch();
    let set = dir.path().join("set");
    weldcheck(&["generate", "--count", "24", "--seed", "9", "--fast", "--shard", "0/2", "--out", path_str(&set)]).expect_code(0);
    let model = dir.path().join("m.json");
    let run = weldcheck(&["train", path_str(&set), "--out", path_str(&model), "--allow-incomplete", "--folds", "0", "--rounds", "3"]).expect_code(2);
    // The reading's progress line, then the error.
    let line = run.stderr.lines().last().unwrap_or_default();
    assert!(line.starts_with("weldcheck: error: no training record is convex, one-sided-convex, mixed") && line.contains("i mod 6"), "{}", run.stderr);
    assert!(!model.exists());
}

/// A model records the sets it was trained on; `evaluate` on a set that draws the same records
/// (same generator, seed, mesh and system draws: a remade or smaller one) says its figures are
/// training figures, and on another seed says nothing. The shipped model names its three.
#[test]
fn evaluate_warns_on_a_set_the_model_was_trained_on() {
    let dir = scratch();
    let (_, model, m) = tiny_model(dir.path(), 60);
    let t = &m["training_sets"][0];
    assert_eq!((t["seed"].as_u64(), t["count"].as_u64(), t["fast"].as_bool(), t["fixed_system"].as_bool()), (Some(9), Some(60), Some(true), Some(false)), "{t}");
    // A smaller set of the same seed holds the first records of the training set.
    let part = dir.path().join("part");
    weldcheck(&["generate", "--count", "12", "--seed", "9", "--fast", "--out", path_str(&part)]).expect_code(0);
    let other = dir.path().join("other");
    weldcheck(&["generate", "--count", "12", "--seed", "10", "--fast", "--out", path_str(&other)]).expect_code(0);
    let warned = |set: &std::path::Path, model: Option<&std::path::Path>| {
        let mut args = vec!["evaluate", path_str(set)];
        if let Some(m) = model {
            args.extend(["--model", path_str(m)]);
        }
        let run = weldcheck(&args).expect_code(0);
        let w = run.stdout.lines().any(|l| l.starts_with("warning: ") && l.contains("training figures, not a held-out score"));
        assert_eq!(w, run.stderr.contains("training figures"), "{}", run.stderr);
        w
    };
    assert!(warned(&part, Some(&model)));
    assert!(!warned(&other, Some(&model)));
    // The shipped model was trained on seeds 1, 3 and 5 (full mesh, drawn systems).
    let shipped: Vec<u64> = serde_json::from_str::<serde_json::Value>(&std::fs::read_to_string(crate::util::repo_root().join("data/synthetic/classifier.json")).unwrap()).unwrap()["training_sets"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t["seed"].as_u64().unwrap())
        .collect();
    assert_eq!(shipped, vec![1, 3, 5]);
    let seed3 = dir.path().join("seed3");
    weldcheck(&["generate", "--count", "6", "--seed", "3", "--out", path_str(&seed3)]).expect_code(0);
    assert!(warned(&seed3, None));
    assert!(!warned(&other, None), "another seed, and a --fast set of it");
}
