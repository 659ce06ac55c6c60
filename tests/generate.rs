//! `weldcheck generate` into a folder: one set a folder, two runs never mix, `--replace`, and a
//! killed run resumed.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::util::{Run, path_str, scratch, weldcheck, weldcheck_env};

fn generate(out: &Path, seed: &str, count: &str, extra: &[&str]) -> Vec<String> {
    let mut args: Vec<String> = ["generate", "--count", count, "--seed", seed, "--fast", "--out", path_str(out)].map(String::from).to_vec();
    args.extend(extra.iter().map(|s| s.to_string()));
    args
}

fn spawn(args: &[String]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_weldcheck"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the weldcheck binary runs")
}

/// Runs to the end; the result and how long it took.
fn timed(args: &[String]) -> (Run, Duration) {
    let started = Instant::now();
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let r = weldcheck(&refs);
    (r, started.elapsed())
}

/// A refusal: exit 2, one line naming the folder and saying `what`, under 2 s.
fn assert_refused(args: &[String], dir: &Path, what: &str) {
    let (r, took) = timed(args);
    let r = r.expect_code(2);
    let line = r.one_line_error();
    assert!(line.contains(path_str(dir)) && line.contains(what), "{args:?}: {line}");
    assert!(took < Duration::from_secs(2), "{args:?}: refused after {took:?}");
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

/// The folder holds exactly set `seed` of `count` records: its description, a manifest row for
/// each record, and each record's own label naming the seed.
fn assert_whole_set(dir: &Path, seed: u64, count: usize) {
    let info: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("set.json")).unwrap()).unwrap();
    assert_eq!(info["seed"], seed, "{info}");
    let records: Vec<String> = names(dir).into_iter().filter(|n| n.starts_with("rec_")).collect();
    let expected: Vec<String> = (0..count).map(|i| format!("rec_{i:06}.csv")).collect();
    assert_eq!(records, expected);
    let manifest = std::fs::read_to_string(dir.join("manifest.csv")).unwrap();
    let rows: Vec<&str> = manifest.lines().filter(|l| !l.starts_with('#')).skip(1).map(|l| l.split(',').next().unwrap()).collect();
    assert_eq!(rows, expected.iter().map(String::as_str).collect::<Vec<_>>());
    for name in &records {
        let text = std::fs::read_to_string(dir.join(name)).unwrap();
        assert!(text.contains(&format!("# label.set_seed = {seed}\n")), "{name} is not of set {seed}");
    }
}

#[test]
fn two_sets_started_at_once_into_one_folder_never_mix() {
    let d = crate::util::scratch();
    let out = d.path().join("set");
    let started = Instant::now();
    let runs = [spawn(&generate(&out, "7", "4", &[])), spawn(&generate(&out, "8", "4", &[]))];
    let done: Vec<(i32, String, Duration)> = runs
        .into_iter()
        .map(|c| {
            let o = c.wait_with_output().unwrap();
            (o.status.code().unwrap_or(-1), String::from_utf8_lossy(&o.stderr).into_owned(), started.elapsed())
        })
        .collect();
    let codes: Vec<i32> = done.iter().map(|r| r.0).collect();
    let winner = match codes.as_slice() {
        [0, 2] => 7,
        [2, 0] => 8,
        _ => panic!("expected one run to make the set and one refused: {done:?}"),
    };
    let (_, err, took) = done.iter().find(|r| r.0 == 2).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains(path_str(&out)) && (err.contains("another weldcheck generate holds") || err.contains("holds another set")), "{err}");
    assert!(*took < Duration::from_secs(2), "refused after {took:?}");
    assert_whole_set(&out, winner, 4);
}

/// Shards of one set may be made at once into one folder (a job array).
#[test]
fn shards_of_one_set_run_at_once_into_one_folder() {
    let d = crate::util::scratch();
    let out = d.path().join("set");
    let runs = [spawn(&generate(&out, "7", "4", &["--shard", "0/2"])), spawn(&generate(&out, "7", "4", &["--shard", "1/2"]))];
    for c in runs {
        let o = c.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let rows = |k: u64| std::fs::read_to_string(out.join(format!("manifest_{k}_of_2.csv"))).unwrap().lines().filter(|l| l.starts_with("rec_")).count();
    assert_eq!((rows(0), rows(1)), (2, 2));
    assert_eq!(names(&out).iter().filter(|n| n.starts_with("rec_")).count(), 4);
}

/// While a run holds the folder (stopped here, so that it surely does), the same shard, another
/// set and a `--replace` are refused at once; killed, it leaves temporary files that the next
/// run of the set removes as it remakes the set.
#[cfg(unix)]
#[test]
fn a_busy_folder_is_refused_and_a_killed_run_is_resumed() {
    let d = crate::util::scratch();
    let out = d.path().join("set");
    let args = generate(&out, "7", "4", &[]);
    let mut first = spawn(&args);
    let started = Instant::now();
    // Claimed: set.json written and the short claim lock released (the run holds only its
    // shard's lock from then on).
    let claimed = || {
        out.join("set.json").exists()
            && std::fs::File::open(out.join(".weldcheck-generate.lock")).is_ok_and(|f| f.try_lock().is_ok())
    };
    while !claimed() {
        assert!(started.elapsed() < Duration::from_secs(30), "the first run never claimed the folder");
        std::thread::sleep(Duration::from_millis(2));
    }
    let pid = first.id().to_string();
    assert!(Command::new("kill").args(["-STOP", &pid]).status().unwrap().success());
    assert_refused(&args, &out, "another weldcheck generate is making shard 0/1 of this set");
    assert_refused(&generate(&out, "8", "4", &[]), &out, "another weldcheck generate holds this folder (making set seed 7, count 4)");
    assert_refused(&generate(&out, "8", "4", &["--replace"]), &out, "another weldcheck generate holds this folder");
    first.kill().unwrap();
    let _ = first.wait();
    // What a killed writer leaves (`.NAME.PID.N.tmp`), and files that are not the set's.
    std::fs::write(out.join(".rec_000003.csv.4242.0.tmp"), "half a record").unwrap();
    std::fs::write(out.join(".manifest.csv.4242.1.tmp"), "half a manifest").unwrap();
    std::fs::write(out.join(".notes.txt.4242.2.tmp"), "not the set's").unwrap();
    std::fs::write(out.join("notes.txt"), "not the set's").unwrap();
    let (r, _) = timed(&args);
    r.expect_code(0);
    assert_whole_set(&out, 7, 4);
    let left: Vec<String> = names(&out).into_iter().filter(|n| n.ends_with(".tmp")).collect();
    assert_eq!(left, [".notes.txt.4242.2.tmp"]);
    assert!(out.join("notes.txt").exists());
}

#[test]
fn another_set_is_refused_unless_replace_and_the_same_set_is_remade() {
    let d = crate::util::scratch();
    let out = d.path().join("set");
    weldcheck(&generate(&out, "7", "3", &[]).iter().map(String::as_str).collect::<Vec<_>>()).expect_code(0);
    let before = std::fs::read(out.join("rec_000001.csv")).unwrap();
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    // The same set again (a repeated run): made again, byte for byte.
    let (r, _) = timed(&generate(&out, "7", "3", &[]));
    r.expect_code(0);
    assert_eq!(std::fs::read(out.join("rec_000001.csv")).unwrap(), before);
    // Another seed, count, partition or config: refused, nothing touched.
    let listing = names(&out);
    assert_refused(&generate(&out, "8", "3", &[]), &out, "holds another set (seed 7, count 3); this run has seed 8, not 7: give --replace");
    assert_refused(&generate(&out, "7", "2", &[]), &out, "count 2, not 3");
    assert_refused(&generate(&out, "7", "3", &["--shard", "0/2"]), &out, "2 shards, not 1");
    assert_refused(&generate(&out, "7", "3", &["--fixed-system"]), &out, "with --fixed-system, not without");
    let cfg = d.path().join("heavier.toml");
    std::fs::write(&cfg, "[vehicle]\nsprung_mass_kg = 9000.0\n").unwrap();
    assert_refused(&generate(&out, "7", "3", &["--config", path_str(&cfg)]), &out, "other base parameters (--config)");
    assert_eq!(names(&out), listing);
    // --replace removes the old set's files, and only those.
    weldcheck(&generate(&out, "8", "2", &["--replace"]).iter().map(String::as_str).collect::<Vec<_>>()).expect_code(0);
    assert_whole_set(&out, 8, 2);
    assert_eq!(std::fs::read_to_string(out.join("notes.txt")).unwrap(), "mine");
    // Records without a set.json (an older weldcheck's set): refused unless --replace.
    let old = d.path().join("old");
    std::fs::create_dir(&old).unwrap();
    std::fs::copy(out.join("rec_000000.csv"), old.join("rec_000000.csv")).unwrap();
    std::fs::write(old.join("manifest_0_of_4.csv"), "x").unwrap();
    assert_refused(&generate(&old, "7", "1", &[]), &old, "without a set.json");
    weldcheck(&generate(&old, "7", "1", &["--replace"]).iter().map(String::as_str).collect::<Vec<_>>()).expect_code(0);
    assert!(!old.join("manifest_0_of_4.csv").exists());
    assert_whole_set(&old, 7, 1);
}

#[test]
fn progress_is_plain_lines_when_stderr_is_a_log() {
    let dir = scratch();
    let out = dir.path().join("p");
    let run = weldcheck_env(
        &["generate", "--count", "6", "--seed", "5", "--fast", "--out", path_str(&out)],
        &[("WELDCHECK_PROGRESS_SECS", "0")],
    )
    .expect_code(0);
    let lines: Vec<&str> = run.stderr.lines().collect();
    // One line a record (the interval is 0) and the closing line, each with count, rate and time.
    assert!(lines.len() >= 6, "{}", run.stderr);
    for l in &lines {
        assert!(l.starts_with("generate: ") && l.contains("/6 records (") && l.contains("records/s"), "{l}");
    }
    assert!(lines.last().is_some_and(|l| l.contains("6/6 records (100.0 %)") && l.contains("done in")), "{}", run.stderr);
    assert!(!run.stderr.contains('\r'), "no terminal control in a log: {:?}", run.stderr);
}

/// A count above a set's 1 000 000 records (six-digit names) is one line at once, before the
/// folder is made: 10^15 wrote set.json and then aborted allocating its index list, and a
/// count just above the bound started hours of work.
#[test]
fn a_count_above_the_bound_is_refused_before_the_folder_is_made() {
    let d = scratch();
    let out = d.path().join("big");
    for (flag, count, what) in [("--count", "1000000000000000", "records"), ("--count", "1000001", "records"), ("--runs", "1000001", "runs")] {
        let mut args = vec!["generate", flag, count, "--seed", "1", "--out", path_str(&out)];
        if flag == "--runs" {
            args.extend(["--run-length", "50"]);
        }
        let (r, took) = crate::util::weldcheck_within(&args, Duration::from_secs(30));
        let line = r.expect_code(2).one_line_error().to_string();
        assert!(line.contains(&format!("{flag} {count}: expected at most 1000000 {what}")), "{line}");
        assert!(took < Duration::from_secs(2), "{args:?}: refused after {took:?}");
        assert!(!out.exists(), "{args:?}: the folder was made");
    }
}

/// A shard count above the readers' 1 000 000 shards is refused, so no set is made that train
/// would refuse to read.
#[test]
fn a_shard_count_above_the_bound_is_refused() {
    let d = scratch();
    let out = d.path().join("s");
    let r = weldcheck(&["generate", "--count", "4", "--seed", "1", "--shard", "0/1000001", "--out", path_str(&out)]).expect_code(2);
    assert!(r.one_line_error().contains("--shard \"0/1000001\": expected K/N with 0 ≤ K < N ≤ 1000000"), "{}", r.stderr);
    assert!(!out.exists());
}
