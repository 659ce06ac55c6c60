//! `assess` and `detect` on a folder: each error once, an unreadable record wins the exit code,
//! entries that are not regular files are refused (never opened), and picture folders.

use std::path::Path;
use std::time::Duration;

use crate::util::{json_lines, path_str, repo_root, scratch, weldcheck, weldcheck_within};

const EXAMPLE: &str = "data/synthetic/example_weld.csv";

/// `a.csv`: the example (exceeds 170 kN); `b.csv`: unreadable.
fn good_and_bad(dir: &Path) {
    std::fs::copy(repo_root().join(EXAMPLE), dir.join("a.csv")).unwrap();
    std::fs::write(dir.join("b.csv"), "time_s,aba_left,aba_right\n0.0,1.0,oops\n").unwrap();
}

#[test]
fn assess_folder_prints_each_error_once() {
    let d = scratch();
    good_and_bad(d.path());
    // Within limits (a limit no weld reaches): the unreadable record alone decides.
    let r = weldcheck(&["assess", path_str(d.path()), "--force-limit", "5000"]).expect_code(2);
    assert!(r.one_line_error().contains("b.csv"), "{}", r.stderr);
    assert!(r.stdout.contains("2 records (1 unreadable), 1 weld event: 1 within limits, 0 exceed, 0 not assessable"), "{}", r.stdout);
}

#[test]
fn assess_folder_unreadable_record_wins_over_an_exceedance() {
    let d = scratch();
    good_and_bad(d.path());
    let r = weldcheck(&["assess", path_str(d.path()), "--json"]).expect_code(2);
    assert!(r.one_line_error().contains("b.csv"), "{}", r.stderr);
    let lines = json_lines(&r.stdout);
    assert_eq!(lines.len(), 3, "{}", r.stdout);
    assert_eq!(lines[0]["status"], "exceeds", "the exceedance is still printed");
    assert_eq!(lines[1]["kind"], "error");
    assert_eq!(lines[2]["kind"], "summary");
    assert_eq!(lines[2]["exceeds"], 1);
    assert_eq!(lines[2]["errors"], 1);
    // Said where a user looks.
    let help = weldcheck(&["assess", "--help"]).expect_code(0).stdout;
    assert!(help.contains("makes it 2 even when another") && help.contains("exceeds: the run is incomplete"), "{help}");
}

#[test]
fn detect_folder_prints_each_error_once_with_exit_2() {
    let d = scratch();
    good_and_bad(d.path());
    let r = weldcheck(&["detect", path_str(d.path()), "--json"]).expect_code(2);
    assert!(r.one_line_error().contains("b.csv"), "{}", r.stderr);
    let kinds: Vec<_> = json_lines(&r.stdout).iter().map(|v| v["kind"].clone()).collect();
    assert_eq!(kinds, ["event", "error", "summary"], "{}", r.stdout);
    // In text, a closing line as assess gives.
    let r = weldcheck(&["detect", path_str(d.path())]).expect_code(2);
    assert!(r.stdout.contains("2 records (1 unreadable), 1 weld event: 0 not assessable"), "{}", r.stdout);
}

/// The output contract (docs/output.md): every line of a folder run's --json stdout is one
/// JSON object in the same envelope; an unreadable record is an `error` line with its file and
/// the stderr message; the last line is the `summary`, the same keys for both commands.
#[test]
fn folder_json_lines_share_one_envelope() {
    let d = scratch();
    good_and_bad(d.path());
    for cmd in ["assess", "detect"] {
        let r = weldcheck(&[cmd, path_str(d.path()), "--json"]).expect_code(2);
        let lines = json_lines(&r.stdout);
        for v in &lines {
            assert_eq!(v["schema"], 1, "{cmd}: {v}");
            assert_eq!(v["command"], cmd, "{v}");
            assert!(["event", "summary", "error"].contains(&v["kind"].as_str().unwrap()), "{v}");
        }
        let error = lines.iter().find(|v| v["kind"] == "error").expect("an error line");
        assert!(error["file"].as_str().unwrap().ends_with("b.csv"), "{error}");
        assert!(r.stderr.contains(error["message"].as_str().unwrap()), "{error}
{}", r.stderr);
        let event = lines.iter().find(|v| v["kind"] == "event").expect("an event line");
        assert_eq!(event["speed_kmh"], 300.0, "{event}");
        assert!(event["sample_rate_hz"].as_f64().is_some_and(|f| f > 0.0), "{event}");
        let last = lines.last().unwrap();
        assert_eq!(last["kind"], "summary", "{}", r.stdout);
        let keys: Vec<&String> = last.as_object().unwrap().keys().collect();
        for k in ["records", "judged", "errors", "ok", "exceeds"] {
            assert!(keys.iter().any(|x| *x == k), "{cmd}: {k} missing in {last}");
        }
        assert_eq!((last["records"].as_u64(), last["judged"].as_u64(), last["errors"].as_u64()), (Some(2), Some(1), Some(1)), "{last}");
    }
}

/// `*.csv` entries that are not regular files: each refused on one line naming it and why,
/// never opened (the FIFO has no writer: opening it would block), the rest judged, exit 2.
#[cfg(unix)]
#[test]
fn special_entries_are_refused_one_line_each() {
    use std::os::unix::fs::symlink;
    let d = scratch();
    let dir = d.path();
    std::fs::copy(repo_root().join(EXAMPLE), dir.join("a.csv")).unwrap();
    symlink(dir.join("gone.csv"), dir.join("dangling.csv")).unwrap();
    symlink(dir.join("loop.csv"), dir.join("loop.csv")).unwrap();
    assert!(std::process::Command::new("mkfifo").arg(dir.join("pipe.csv")).status().unwrap().success());
    std::fs::create_dir(dir.join("x.csv")).unwrap();
    let expected = [
        ("dangling.csv", "symbolic link to"),
        ("loop.csv", "symbolic link that cannot be followed"),
        ("pipe.csv", "FIFO"),
        ("x.csv", "a folder"),
    ];
    for cmd in ["assess", "detect"] {
        let (r, took) = weldcheck_within(&[cmd, path_str(dir), "--json"], Duration::from_secs(60));
        let r = r.expect_code(2);
        let lines: Vec<&str> = r.stderr.lines().collect();
        assert_eq!(lines.len(), expected.len(), "{cmd}: {}", r.stderr);
        for (line, (name, why)) in lines.iter().zip(expected) {
            assert!(line.contains(name) && line.contains(why), "{cmd}: {line}");
        }
        let out = json_lines(&r.stdout);
        assert!(out.iter().any(|v| v["kind"] == "event" && v["file"].as_str().unwrap().ends_with("a.csv")), "{cmd}: {}", r.stdout);
        let errors: Vec<_> = out.iter().filter(|v| v["kind"] == "error").collect();
        assert_eq!(errors.len(), expected.len(), "{cmd}: {}", r.stdout);
        eprintln!("{cmd} on the folder: {took:?}");
    }
    let r = weldcheck(&["assess", path_str(dir)]).expect_code(2);
    assert!(r.stdout.contains("5 records (4 unreadable), 1 weld event: 0 within limits, 1 exceed, 0 not assessable"), "{}", r.stdout);
    // Named directly, the FIFO is one refusal at once.
    for cmd in ["assess", "detect"] {
        let (r, took) = weldcheck_within(&[cmd, path_str(&dir.join("pipe.csv"))], Duration::from_secs(10));
        assert!(r.expect_code(2).one_line_error().contains("pipe.csv: is a FIFO (named pipe), expected a regular record file"));
        assert!(took < Duration::from_secs(2), "{cmd}: {took:?}");
    }
}

/// For a folder of records, a picture flag ending in `.png` is a file name where a folder is
/// expected: refused before any work, nothing made.
#[test]
fn folder_run_refuses_a_png_file_name() {
    let d = scratch();
    let records = d.path().join("records");
    std::fs::create_dir(&records).unwrap();
    std::fs::copy(repo_root().join(EXAMPLE), records.join("a.csv")).unwrap();
    let png = d.path().join("report.png");
    for (cmd, flag) in [("assess", "--png"), ("assess", "--calibration-png"), ("detect", "--png")] {
        let r = weldcheck(&[cmd, path_str(&records), flag, path_str(&png)]).expect_code(2);
        let line = r.one_line_error();
        assert!(line.contains(flag) && line.contains("report.png") && line.contains("must name a folder"), "{line}");
        assert!(r.stdout.is_empty(), "{}", r.stdout);
        assert!(!png.exists(), "{cmd} {flag} made {}", png.display());
    }
}

/// Several PATHs (`weldcheck assess field/*.csv`): each record judged in the order given, a
/// PATH that is not there one error line of its own while the others are still judged, and
/// one summary over them all.
#[test]
fn several_paths_are_judged_in_the_order_given_with_one_summary() {
    let d = scratch();
    let (a, b) = (d.path().join("a.csv"), d.path().join("b.csv"));
    std::fs::copy(repo_root().join(EXAMPLE), &a).unwrap();
    std::fs::copy(repo_root().join(EXAMPLE), &b).unwrap();
    let missing = d.path().join("gone.csv");
    let r = weldcheck(&["detect", path_str(&b), path_str(&missing), path_str(&a), "--json"]).expect_code(2);
    assert!(r.one_line_error().contains("gone.csv"), "{}", r.stderr);
    let lines = json_lines(&r.stdout);
    let files: Vec<String> = lines.iter().filter(|l| l["kind"] == "event").map(|l| l["file"].as_str().unwrap().to_string()).collect();
    assert_eq!(files.len(), 2, "{}", r.stdout);
    assert!(files[0].ends_with("b.csv") && files[1].ends_with("a.csv"), "not in the order given: {files:?}");
    let summary = lines.last().unwrap();
    assert_eq!(summary["kind"], "summary", "{}", r.stdout);
    assert_eq!((summary["records"].as_u64(), summary["errors"].as_u64()), (Some(3), Some(1)), "{summary}");
    // Without the missing one: both judged, the exit status is the records' own (the example
    // exceeds 170 kN).
    let r = weldcheck(&["assess", path_str(&a), path_str(&b)]).expect_code(1);
    assert!(r.stdout.contains("2 records (0 unreadable), 2 weld events: 0 within limits, 2 exceed, 0 not assessable"), "{}", r.stdout);
}

/// Pictures of several PATHs go into a folder, one per record, named by its stem; two records
/// of the same name in different folders would be one picture: refused before any work,
/// nothing made.
#[test]
fn several_paths_draw_into_a_folder_and_refuse_records_of_one_name() {
    let d = scratch();
    let (x, y) = (d.path().join("x"), d.path().join("y"));
    std::fs::create_dir(&x).unwrap();
    std::fs::create_dir(&y).unwrap();
    for p in [x.join("a.csv"), y.join("a.csv"), y.join("b.csv")] {
        std::fs::copy(repo_root().join(EXAMPLE), p).unwrap();
    }
    let pics = d.path().join("pics");
    for (cmd, flag) in [("detect", "--png"), ("assess", "--png"), ("assess", "--calibration-png")] {
        let r = weldcheck(&[cmd, path_str(&x.join("a.csv")), path_str(&y.join("a.csv")), flag, path_str(&pics)]).expect_code(2);
        let line = r.one_line_error();
        let picture = if flag == "--png" { "drawn as a.png" } else { "drawn as a.calibration.png" };
        assert!(line.contains(flag) && line.contains("x/a.csv") && line.contains("y/a.csv") && line.contains(picture), "{line}");
        assert!(r.stdout.is_empty(), "{}", r.stdout);
        assert!(!pics.exists(), "{cmd} {flag} made {}", pics.display());
    }
    let r = weldcheck(&["detect", path_str(&x.join("a.csv")), path_str(&y.join("b.csv")), "--png", path_str(&pics)]).expect_code(0);
    let mut drawn: Vec<String> = std::fs::read_dir(&pics).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    drawn.sort();
    assert_eq!(drawn, ["a.png", "b.png"], "{}", r.stdout);
    // A .png file name is refused for several PATHs as for a folder; the other picture flag's
    // folder is then not made either.
    let r = weldcheck(&["detect", path_str(&x.join("a.csv")), path_str(&y.join("b.csv")), "--png", path_str(&d.path().join("one.png"))]).expect_code(2);
    assert!(r.one_line_error().contains("2 paths are given, so --png must name a folder"), "{}", r.stderr);
    let other = d.path().join("other");
    let (a, b) = (x.join("a.csv"), y.join("b.csv"));
    let r = weldcheck(&["assess", path_str(&a), path_str(&b), "--png", path_str(&other), "--calibration-png", path_str(&d.path().join("one.png"))]).expect_code(2);
    assert!(r.one_line_error().contains("--calibration-png"), "{}", r.stderr);
    assert!(!other.exists(), "--png's folder made for a refused run");
}

/// A folder's subfolders are not read (the listing is not recursive) and the run says so on
/// stderr, naming them; a folder holding only subfolders is an error that says it.
#[test]
fn subfolders_are_named_as_not_read() {
    let d = scratch();
    std::fs::copy(repo_root().join(EXAMPLE), d.path().join("a.csv")).unwrap();
    for sub in ["day1", "day2"] {
        std::fs::create_dir(d.path().join(sub)).unwrap();
        std::fs::copy(repo_root().join(EXAMPLE), d.path().join(sub).join("b.csv")).unwrap();
    }
    let r = weldcheck(&["detect", path_str(d.path()), "--json"]).expect_code(0);
    assert_eq!(json_lines(&r.stdout).iter().filter(|l| l["kind"] == "event").count(), 1, "{}", r.stdout);
    assert!(r.stderr.contains("2 subfolders not read (day1, day2): folders are not searched recursively, name them as PATHs"), "{}", r.stderr);
    // Named as PATHs, they are read.
    let (one, two) = (d.path().join("day1"), d.path().join("day2"));
    let r = weldcheck(&["detect", path_str(&one), path_str(&two), "--json"]).expect_code(0);
    assert_eq!(json_lines(&r.stdout).iter().filter(|l| l["kind"] == "event").count(), 2, "{}", r.stdout);
    assert!(!r.stderr.contains("not read"), "{}", r.stderr);
    // Named beside their folder, they are read once each and not said to be unread; the one
    // not named still is.
    let top = d.path().to_path_buf();
    let r = weldcheck(&["detect", path_str(&one), path_str(&top), "--json"]).expect_code(0);
    assert_eq!(json_lines(&r.stdout).iter().filter(|l| l["kind"] == "event").count(), 2, "{}", r.stdout);
    assert!(r.stderr.contains("1 subfolder not read (day2)") && !r.stderr.contains("day1"), "{}", r.stderr);
    let only = scratch();
    std::fs::create_dir(only.path().join("day1")).unwrap();
    let r = weldcheck(&["assess", path_str(only.path())]).expect_code(2);
    assert!(r.one_line_error().contains("no *.csv record files or *.parquet shards in this folder (its one subfolder is not read"), "{}", r.stderr);
}
