//! Builders for record text and helpers shared by the tests.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use weldcheck_record::{ReadOptions, Record, RecordError, parse_record};

/// An ABA value for sample `i`, m/s² (deterministic, sign-changing, exactly the f64 that its
/// one-decimal text parses to).
pub fn aba(i: usize, side: usize) -> f64 {
    (((i * 37 + side * 11) % 101) as f64 - 50.0) / 10.0
}

/// `n` rows of `time_s,aba_left,aba_right` at `rate_hz`, 6 decimals in time.
pub fn rows(n: usize, rate_hz: f64) -> String {
    (0..n)
        .map(|i| {
            format!(
                "{:.6},{:.3},{:.3}\n",
                i as f64 / rate_hz,
                aba(i, 0),
                aba(i, 1)
            )
        })
        .collect()
}

/// A valid record: version line, speed, header, 100 rows at 2 kHz.
pub fn valid() -> String {
    format!(
        "# weldcheck-record v1\n# speed_kmh = 300\ntime_s,aba_left,aba_right\n{}",
        rows(100, 2000.0)
    )
}

/// Header at line 3 of [`valid`]; row `i` (0-based) is on line 4 + i.
pub const FIRST_ROW_LINE: usize = 4;

/// Replaces line `line` (1-based) of `text` by `with`.
pub fn replace_line(text: &str, line: usize, with: &str) -> String {
    text.lines()
        .enumerate()
        .map(|(i, l)| {
            if i + 1 == line {
                with.to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

pub fn parse(text: &str) -> Result<Record, RecordError> {
    parse_record(text, "x.csv", &ReadOptions::default())
}

pub fn parse_with(text: &str, opts: &ReadOptions) -> Result<Record, RecordError> {
    parse_record(text, "x.csv", opts)
}

/// Parses text that must fail; returns the error after checking its message is one line that
/// starts with the file name.
pub fn fail(text: &str) -> RecordError {
    fail_with(text, &ReadOptions::default())
}

pub fn fail_with(text: &str, opts: &ReadOptions) -> RecordError {
    let e = parse_with(text, opts).expect_err("expected an error");
    assert_one_line(&e, "x.csv");
    e
}

/// Asserts the error's message is one line starting with `name`.
pub fn assert_one_line(e: &RecordError, name: &str) {
    let msg = e.to_string();
    assert!(
        !msg.contains('\n') && !msg.contains('\r'),
        "message spans lines: {msg:?}"
    );
    assert!(
        msg.starts_with(name),
        "message does not name {name:?}: {msg}"
    );
}

pub fn write_file(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

pub fn assert_close(a: &[f64], b: &[f64], tol: f64) {
    assert_eq!(a.len(), b.len(), "lengths differ");
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= tol,
            "sample {i}: {x} vs {y} (tolerance {tol})"
        );
    }
}

/// Where the rows of [`with_bad_row`] come from in the stream: plain lines all along, the CSV
/// layer from a row quoted over two lines just before the bad row's fillers, or from the header
/// on (a quoted header).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layout {
    Plain,
    QuotedRowBefore,
    QuotedHeader,
}

/// [`valid`] with row 20 (time 0.01 s) written as `bad`, after the lines `before` (blank, `#`
/// …, each with its line end); returns the text and the 1-based line `bad` starts on.
pub fn with_bad_row(layout: Layout, before: &[&str], bad: &str) -> (String, usize) {
    let header = match layout {
        Layout::QuotedHeader => "\"time_s\",aba_left,aba_right",
        _ => "time_s,aba_left,aba_right",
    };
    let row = |i: usize| {
        let (t, a, b) = (i as f64 / 2000.0, aba(i, 0), aba(i, 1));
        if i == 19 && layout == Layout::QuotedRowBefore {
            format!("{t:.6},\"{a:.3}\n\",{b:.3}\n")
        } else {
            format!("{t:.6},{a:.3},{b:.3}\n")
        }
    };
    let mut text = format!("# weldcheck-record v1\n# speed_kmh = 300\n{header}\n");
    text.extend((0..20).map(row));
    text.extend(before.iter().copied());
    let line = text.matches('\n').count() + 1;
    text += bad;
    text += "\n";
    text.extend((21..100).map(row));
    (text, line)
}

/// The line the error names of `text` read whole (as `x.csv`) and read as a stream (a file
/// `x.csv`); None where a reader accepts it or names no line.
pub fn named_lines(text: &str) -> (Option<usize>, Option<usize>) {
    let whole = parse(text).err().map(|e| e.to_string());
    let dir = tempfile::tempdir().unwrap();
    let path = write_file(dir.path(), "x.csv", text);
    let stream = (|| {
        let mut stream = weldcheck_record::RecordStream::open(&path, &ReadOptions::default()).map_err(|e| e.to_string())?;
        while stream.next_block(7).map_err(|e| e.to_string())?.is_some() {}
        Ok::<(), String>(())
    })()
    .err();
    (whole.as_deref().and_then(line_named), stream.as_deref().and_then(line_named))
}

/// The line a message names after `x.csv:`.
pub fn line_named(message: &str) -> Option<usize> {
    let rest = &message[message.find("x.csv:")? + "x.csv:".len()..];
    rest.split(':').next()?.parse().ok()
}
