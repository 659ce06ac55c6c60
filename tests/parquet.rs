//! Parquet training sets end to end: `generate --format parquet`, then `train`, `evaluate`,
//! `detect` and `assess` reading it as they read the CSV form; incomplete sets refused; a
//! damaged shard named on one line.

use std::path::Path;

use crate::util::{path_str, scratch, weldcheck};

fn generate(out: &Path, seed: &str, count: &str, extra: &[&str]) {
    let mut args = vec!["generate", "--count", count, "--seed", seed, "--fast", "--out", path_str(out)];
    args.extend_from_slice(extra);
    weldcheck(&args).expect_code(0);
}

/// The lines with each record's name removed (the CSV and Parquet forms name it differently).
fn without_names(text: &str) -> Vec<String> {
    text.lines()
        .map(|l| match serde_json::from_str::<serde_json::Value>(l) {
            Ok(mut v) => {
                if let Some(o) = v.as_object_mut() {
                    o.remove("file");
                }
                v.to_string()
            }
            Err(_) => l.to_string(),
        })
        .collect()
}

#[test]
fn a_parquet_set_gives_what_its_csv_form_gives() {
    let d = scratch();
    let (csv, pq) = (d.path().join("csv/set"), d.path().join("pq/set"));
    generate(&csv, "11", "24", &[]);
    generate(&pq, "11", "24", &["--format", "parquet"]);
    let mut names: Vec<String> = std::fs::read_dir(&pq).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    names.retain(|n| !n.starts_with('.'));
    names.sort();
    assert_eq!(names, ["set.json", "set.parquet"]);
    // Reproducible: the same seed gives the same bytes.
    let again = d.path().join("again");
    generate(&again, "11", "24", &["--format", "parquet"]);
    assert!(std::fs::read(pq.join("set.parquet")).unwrap() == std::fs::read(again.join("set.parquet")).unwrap());
    // detect and assess: the same verdicts, the shard's rows named FILE.parquet#rec_NNNNNN.
    for cmd in ["detect", "assess"] {
        let a = weldcheck(&[cmd, path_str(&csv), "--json"]).stdout;
        let shard = pq.join("set.parquet");
        let b = weldcheck(&[cmd, path_str(&shard), "--json"]).stdout;
        assert_eq!(without_names(&a), without_names(&b), "{cmd}");
        assert!(b.contains(&format!("{}#rec_000023", path_str(&shard))), "{b}");
        let folder = weldcheck(&[cmd, path_str(&pq), "--json"]).stdout;
        assert_eq!(without_names(&folder), without_names(&b), "{cmd} on the folder");
        // A row named as the output names it is one record, the line the shard gave for it.
        let row = format!("{}#rec_000023", path_str(&shard));
        let one = weldcheck(&[cmd, &row, "--json"]).stdout;
        let line = b.lines().find(|l| l.contains(&format!("\"{row}\""))).unwrap();
        assert_eq!(one.trim(), line, "{cmd}");
        let missing = format!("{}#rec_000099", path_str(&shard));
        let err = weldcheck(&[cmd, &missing]).expect_code(2);
        assert!(err.one_line_error().contains("no row named \"rec_000099\" in this shard of 24 rows"), "{}", err.stderr);
    }
    // train: the same features give the same model, byte for byte (both folders are "set").
    let (m_csv, m_pq) = (d.path().join("csv.json"), d.path().join("pq.json"));
    for (set, model) in [(&csv, &m_csv), (&pq, &m_pq)] {
        let r = weldcheck(&["train", path_str(set), "--out", path_str(model), "--folds", "0", "--smooth-folds", "0"]).expect_code(0);
        assert!(r.stdout.contains("set: 24 records (read in "), "{}", r.stdout);
    }
    assert!(std::fs::read(&m_csv).unwrap() == std::fs::read(&m_pq).unwrap(), "the models differ");
    let a = weldcheck(&["evaluate", path_str(&csv)]).expect_code(0).stdout;
    let b = weldcheck(&["evaluate", path_str(&pq)]).expect_code(0).stdout;
    assert_eq!(a.lines().skip(1).collect::<Vec<_>>(), b.lines().skip(1).collect::<Vec<_>>());
    assert!(b.contains("(24 records)"), "{b}");
}

/// `evaluate DIR` fails with one line naming the folder and saying `what`.
fn assert_refused(dir: &Path, what: &str) {
    let r = weldcheck(&["evaluate", path_str(dir)]).expect_code(2);
    let line = r.one_line_error();
    assert!(line.contains(path_str(dir)) && line.contains(what) && line.contains("--allow-incomplete"), "{line}");
}

#[test]
fn incomplete_sets_are_refused_unless_allowed() {
    let d = scratch();
    for form in [&["--format", "parquet"][..], &[]] {
        let name = if form.is_empty() { "csv" } else { "parquet" };
        let (set, other) = (d.path().join(name), d.path().join(format!("{name}-12")));
        for k in ["0/3", "2/3"] {
            generate(&set, "11", "9", &[&["--shard", k][..], form].concat());
        }
        generate(&other, "12", "9", &[&["--shard", "1/3"][..], form].concat());
        assert_refused(&set, "shard 1 of 3 missing");
        let r = weldcheck(&["evaluate", path_str(&set), "--allow-incomplete"]).expect_code(0);
        assert!(r.stdout.contains("(6 records)"), "{}", r.stdout);
        let (first, second) = if form.is_empty() { ("manifest_0_of_3.csv", "manifest_1_of_3.csv") } else { ("set_0_of_3.parquet", "set_1_of_3.parquet") };
        let copy = set.join(if form.is_empty() { "manifest_0_of_3x.csv" } else { "copy.parquet" });
        std::fs::copy(set.join(first), &copy).unwrap();
        assert_refused(&set, "shard 0 of 3 twice");
        std::fs::remove_file(&copy).unwrap();
        std::fs::copy(other.join(second), set.join(second)).unwrap();
        if form.is_empty() {
            // The records too, so that only the seed is wrong.
            for i in [1, 4, 7] {
                let rec = format!("rec_{i:06}.csv");
                std::fs::copy(other.join(&rec), set.join(&rec)).unwrap();
            }
        }
        assert_refused(&set, "seeds 11 and 12 mixed in one folder");
        let r = weldcheck(&["evaluate", path_str(&set), "--allow-incomplete"]).expect_code(0);
        assert!(r.stdout.contains("(9 records)"), "{}", r.stdout);
    }
    // Folders of different seeds given to train together are joined on purpose.
    let (a, b) = (d.path().join("a"), d.path().join("b"));
    generate(&a, "11", "12", &["--format", "parquet"]);
    generate(&b, "12", "12", &["--format", "parquet"]);
    let model = d.path().join("m.json");
    let r = weldcheck(&["train", path_str(&a), path_str(&b), "--out", path_str(&model), "--folds", "0", "--smooth-folds", "0"]).expect_code(0);
    assert!(r.stdout.contains("a: 12 records (read") && r.stdout.contains("b: 12 records (read"), "{}", r.stdout);
}

#[test]
fn a_damaged_shard_is_one_line_naming_the_file() {
    let d = scratch();
    let set = d.path().join("set");
    generate(&set, "11", "6", &["--format", "parquet"]);
    let bytes = std::fs::read(set.join("set.parquet")).unwrap();
    let bad = d.path().join("bad");
    std::fs::create_dir(&bad).unwrap();
    let truncated = bad.join("set.parquet");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let junk = d.path().join("junk.parquet");
    std::fs::write(&junk, "not parquet at all\n").unwrap();
    for args in [
        vec!["detect", path_str(&truncated)],
        vec!["assess", path_str(&junk)],
        vec!["evaluate", path_str(&bad)],
        vec!["train", path_str(&bad), "--out", "never.json"],
    ] {
        let r = weldcheck(&args).expect_code(2);
        let line = r.one_line_error();
        assert!(line.contains("not a readable Parquet file") && (line.contains(path_str(&truncated)) || line.contains(path_str(&junk))), "{args:?}: {line}");
    }
    // In a folder with good records a damaged shard is one error line; the rest are judged.
    std::fs::copy(set.join("set.parquet"), bad.join("good.parquet")).unwrap();
    let r = weldcheck(&["detect", path_str(&bad), "--json"]).expect_code(2);
    // Six events, the damaged shard's error line, the summary (docs/output.md).
    let kinds: Vec<String> = r.stdout.lines().map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap()["kind"].as_str().unwrap_or("").to_string()).collect();
    assert_eq!(kinds.iter().filter(|k| *k == "event").count(), 6, "{}", r.stdout);
    assert_eq!(kinds.iter().filter(|k| *k == "error").count(), 1, "{}", r.stdout);
    assert_eq!(kinds.last().map(String::as_str), Some("summary"), "{}", r.stdout);
    assert_eq!(r.stderr.lines().count(), 1, "{}", r.stderr);
}
