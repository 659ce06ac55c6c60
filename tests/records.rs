//! The record reader's limits as the CLI shows them (issue 13): impossible values and speeds,
//! huge input in errors, special files. Each is a one-line error with exit 2.

use std::time::{Duration, Instant};

use crate::util::*;

const EXAMPLE: &str = "data/synthetic/example_weld.csv";

/// The example record with line `line` (1-based) replaced.
fn example_with(dir: &std::path::Path, name: &str, line: usize, with: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(repo_root().join(EXAMPLE)).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines[line - 1] = with;
    let path = dir.join(name);
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    path
}

/// The line of the example's header.
fn header_line() -> usize {
    let text = std::fs::read_to_string(repo_root().join(EXAMPLE)).unwrap();
    1 + text.lines().position(|l| l.starts_with("time_s")).unwrap()
}

#[test]
fn a_speed_above_the_rail_record_is_a_usage_error() {
    for command in ["assess", "detect"] {
        for bad in ["10000", "1e308", "0", "-5"] {
            let run = weldcheck(&[command, EXAMPLE, "--speed", bad]).expect_code(2);
            let line = run.one_line_error();
            assert!(line.contains("--speed: expected a speed > 0 km/h and at most 600 km/h"), "{command} {bad}: {line}");
            assert!(line.len() < 200, "{line}");
        }
    }
}

#[test]
fn values_beyond_physical_bounds_are_refused_naming_the_line() {
    let dir = scratch();
    let first_row = header_line() + 1;
    let text = std::fs::read_to_string(repo_root().join(EXAMPLE)).unwrap();
    let row = text.lines().nth(first_row + 9).unwrap();
    let mut fields: Vec<&str> = row.split(',').collect();
    fields[1] = "1e308";
    let aba = example_with(dir.path(), "aba.csv", first_row + 10, &fields.join(","));
    for command in ["assess", "detect"] {
        let run = weldcheck(&[command, path_str(&aba), "--json"]).expect_code(2);
        let line = run.one_line_error();
        assert!(line.contains(&format!("aba.csv:{}: column aba_left: 1.000e308 m/s^2 is beyond the physical bound", first_row + 10)), "{line}");
        assert!(run.stdout.is_empty(), "no output with null in it: {}", run.stdout);
    }
    let speed_at = 1 + text.lines().position(|l| l.starts_with("# speed_kmh")).expect("the example has a speed line");
    let fast = example_with(dir.path(), "fast.csv", speed_at, "# speed_kmh = 1e308");
    let run = weldcheck(&["assess", path_str(&fast)]).expect_code(2);
    assert!(run.one_line_error().contains(&format!("fast.csv:{speed_at}: metadata speed_kmh: expected a speed > 0 km/h")), "{}", run.stderr);
}

#[test]
fn errors_quote_a_short_excerpt() {
    let dir = scratch();
    let header = format!("aba_left,{}", "x".repeat(5_000_000));
    let big = example_with(dir.path(), "big_header.csv", header_line(), &header);
    let run = weldcheck(&["assess", path_str(&big)]).expect_code(2);
    let line = run.one_line_error();
    assert!(line.contains("missing column time_s") && line.contains("bytes)"), "{}", &line[..line.len().min(400)]);
    assert!(run.stderr.len() < 300, "{} bytes", run.stderr.len());
}

#[cfg(unix)]
#[test]
fn a_fifo_is_refused_at_once() {
    let dir = scratch();
    let fifo = dir.path().join("pipe.csv");
    assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let start = Instant::now();
    for command in ["assess", "detect"] {
        let run = weldcheck(&[command, path_str(&fifo)]).expect_code(2);
        assert!(run.one_line_error().ends_with("pipe.csv: is a FIFO (named pipe), expected a regular record file"), "{}", run.stderr);
    }
    assert!(start.elapsed() < Duration::from_secs(60), "a FIFO with no writer must not block");
}
