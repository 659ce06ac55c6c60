//! What the outside fuzz run of issue 13 found in the reader: inputs that took quadratic
//! time, physically impossible values, errors that echoed megabytes of input, special files.

use std::time::Duration;

use weldcheck_record::{
    MAX_ABA_G, MAX_ABA_MPS2, MAX_FORCE_KN, MAX_SPEED_KMH, ReadOptions, RecordError, Units,
    check_speed_kmh, read_record,
};

use crate::util::*;

/// Each big input below took the old reader 5 to 56 s in release (its lookups were
/// quadratic: 1.25·10⁹ to 2·10¹⁰ name comparisons); read in linear time it takes well under a
/// second. A bound of 2 s of this thread's CPU time (not wall time: tests share busy cores)
/// leaves room for a slow machine and still fails the quadratic code by far.
const LINEAR_BOUND: Duration = Duration::from_secs(2);

/// CPU time of the calling thread.
#[cfg(unix)]
fn thread_cpu_time() -> Duration {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `t` is a valid timespec to write; the clock id is a constant libc defines.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "clock_gettime");
    Duration::new(t.tv_sec as u64, t.tv_nsec as u32)
}

/// Elsewhere, wall time.
#[cfg(not(unix))]
fn thread_cpu_time() -> Duration {
    use std::sync::OnceLock;
    use std::time::Instant;
    static START: OnceLock<Instant> = OnceLock::new();
    START.get_or_init(Instant::now).elapsed()
}

fn timed<T>(what: &str, f: impl FnOnce() -> T) -> T {
    let start = thread_cpu_time();
    let out = f();
    let took = thread_cpu_time() - start;
    assert!(took < LINEAR_BOUND, "{what} took {took:?} of CPU time");
    out
}

#[test]
fn fifty_thousand_metadata_lines_read_in_linear_time() {
    let mut text = String::from("# weldcheck-record v1\n# speed_kmh = 300\n");
    for i in 0..50_000 {
        text.push_str(&format!("# k{i} = 1\n"));
    }
    text.push_str("time_s,aba_left,aba_right\n");
    text.push_str(&rows(100, 2000.0));
    let r = timed("50,000 metadata lines", || parse(&text).unwrap());
    assert_eq!(r.metadata.len(), 50_001);
    assert_eq!(r.metadata[0].0, "speed_kmh", "file order kept");
    assert_eq!(r.metadata[50_000], ("k49999".into(), "1".into()));
    assert_eq!(r.meta("K777"), Some("1"));
    // A repeated key among them is still found, naming its first line.
    let repeated = text.replace("# k49999 = 1", "# K3 = 2");
    assert!(matches!(
        fail(&repeated),
        RecordError::DuplicateMeta { first: 6, .. }
    ));
    timed("checking 50,000 metadata pairs", || r.check().unwrap());
}

#[test]
fn two_hundred_thousand_columns_are_refused_in_linear_time() {
    let names: Vec<String> = (0..199_997).map(|i| format!("c{i}")).collect();
    let text = format!(
        "time_s,aba_left,aba_right,{}\n{}",
        names.join(","),
        rows(100, 2000.0)
    );
    let e = timed("a 200,000-column header", || fail(&text));
    assert!(
        matches!(
            e,
            RecordError::FieldCount {
                expected: 200_000,
                found: 3,
                ..
            }
        ),
        "{e:?}"
    );
    // A duplicate at the end is found as fast, naming both columns.
    let dup = text.replacen("c199996\n", "C5\n", 1);
    let e = timed("a duplicate in 200,000 columns", || fail(&dup));
    assert!(
        matches!(
            e,
            RecordError::DuplicateColumn {
                first: 9,
                second: 200_000,
                ..
            }
        ),
        "{e:?}"
    );
}

#[test]
fn hundred_thousand_columns_by_seventy_rows_read_in_linear_time() {
    let width = 100_000;
    let mut text = String::from("# speed_kmh = 300\ntime_s,aba_left");
    for i in 0..width - 2 {
        text.push_str(&format!(",c{i}"));
    }
    text.push('\n');
    let tail = ",1".repeat(width - 2);
    for i in 0..70 {
        text.push_str(&format!("{:.6},0.5{tail}\n", i as f64 / 2000.0));
    }
    let r = timed("100,000 columns x 70 rows", || parse(&text).unwrap());
    assert_eq!(r.extra.len(), width - 2);
    assert_eq!(r.len(), 70);
    timed("checking 100,000 columns", || r.check().unwrap());
}

/// A valid record with one field replaced: line 54 (row 50), column `col` (0 time, 1 left,
/// 2 right).
fn with_field(col: usize, value: &str) -> String {
    let line = valid().lines().nth(53).unwrap().to_string();
    let mut fields: Vec<&str> = line.split(',').collect();
    fields[col] = value;
    replace_line(&valid(), 54, &fields.join(","))
}

#[test]
fn aba_beyond_the_sensor_range_is_refused() {
    let e = fail(&with_field(1, "1e308"));
    assert!(
        matches!(&e, RecordError::OutOfRange { column, unit: "m/s^2", .. } if column == "aba_left"),
        "{e:?}"
    );
    let msg = e.to_string();
    assert!(msg.starts_with("x.csv:54: column aba_left: 1.000e308 m/s^2"), "{msg}");
    assert!(msg.contains("±49033 m/s^2"), "{msg}");
    assert!(msg.len() < 200, "{msg}");
    // The bound itself passes, a little above it does not; in g the bound is 5000 g.
    let at_bound = format!("{:.4}", MAX_ABA_MPS2 - 0.001);
    parse(&with_field(2, &at_bound)).unwrap();
    parse(&with_field(2, &format!("-{at_bound}"))).unwrap();
    assert!(matches!(
        fail(&with_field(2, "49034")),
        RecordError::OutOfRange { .. }
    ));
    let g = ReadOptions {
        units: Some(Units::G),
        ..ReadOptions::default()
    };
    parse_with(&with_field(1, &MAX_ABA_G.to_string()), &g).unwrap();
    let e = fail_with(&with_field(1, "-5001"), &g);
    assert!(e.to_string().contains("-5001 g is beyond the physical bound of ±5000 g"), "{e}");
    assert_eq!(MAX_ABA_MPS2, 5000.0 * 9.80665);
}

#[test]
fn force_beyond_a_wheel_rail_contact_is_refused() {
    let mut text = String::from("# speed_kmh = 300\ntime_s,aba_left,force_left_kn,force_right_kn\n");
    for i in 0..100 {
        let right = if i == 40 { "-1e12" } else { "80.5" };
        text.push_str(&format!("{:.6},1,{},{right}\n", i as f64 / 2000.0, MAX_FORCE_KN));
    }
    let e = fail(&text);
    assert!(
        matches!(&e, RecordError::OutOfRange { column, unit: "kN", .. } if column == "force_right_kn"),
        "{e:?}"
    );
    assert!(e.to_string().starts_with("x.csv:43: column force_right_kn: -1.000e12 kN"), "{e}");
    assert!(e.to_string().contains("±5000 kN"), "{e}");
}

#[test]
fn speed_beyond_the_rail_record_is_refused_from_every_source() {
    assert_eq!(MAX_SPEED_KMH, 600.0);
    for bad in ["1e308", "601", "10000"] {
        let e = fail(&valid().replace("# speed_kmh = 300", &format!("# speed_kmh = {bad}")));
        assert!(matches!(e, RecordError::Speed { .. }), "{bad}: {e:?}");
        assert!(e.to_string().starts_with("x.csv:2: metadata speed_kmh: expected a speed > 0 km/h and at most 600 km/h"), "{e}");
    }
    parse(&valid().replace("# speed_kmh = 300", "# speed_kmh = 600")).unwrap();
    for bad in [10_000.0, 600.5, 1e308] {
        let opts = ReadOptions {
            speed_kmh: Some(bad),
            ..ReadOptions::default()
        };
        let e = fail_with(&valid(), &opts);
        assert!(e.to_string().starts_with("x.csv: speed from the options: expected a speed > 0 km/h and at most 600 km/h"), "{e}");
        assert!(e.to_string().len() < 200, "{e}");
        assert!(check_speed_kmh(bad).is_err());
    }
    let mut text = String::from("time_s,aba_left,speed_kmh\n");
    for i in 0..100 {
        text.push_str(&format!("{:.6},1,700\n", i as f64 / 2000.0));
    }
    assert!(matches!(fail(&text), RecordError::Speed { .. }));
    assert_eq!(
        check_speed_kmh(10_000.0).unwrap_err().to_string(),
        "expected a speed > 0 km/h and at most 600 km/h (above the 574.8 km/h rail speed record), found 10000"
    );
}

/// The longest message an input may produce: the file name, a line, a short excerpt.
const SHORT_MESSAGE_BYTES: usize = 300;

fn assert_short(e: &RecordError) {
    let msg = e.to_string();
    assert!(msg.len() < SHORT_MESSAGE_BYTES, "{} bytes: {}", msg.len(), &msg[..400.min(msg.len())]);
}

#[test]
fn errors_quote_a_short_excerpt_of_huge_input() {
    let big = "x".repeat(5_000_000);
    // A 5 MB header that lacks time_s: the found-columns list is cut.
    let e = fail(&format!("aba_left,{big}\n{}", rows(100, 2000.0)));
    assert!(matches!(e, RecordError::MissingColumn { .. }), "{e:?}");
    assert!(e.to_string().contains("(found: aba_left, xxxxxxxxx"), "{e}");
    assert!(e.to_string().contains("… (5000010 bytes))"), "{e}");
    assert_short(&e);
    // A 5 MB column name given twice, and one with a control character.
    assert_short(&fail(&format!("time_s,aba_left,{big},{big}\n{}", rows(100, 2000.0))));
    assert_short(&fail(&format!("time_s,aba_left,\"{big}\u{1}\"\n{}", rows(100, 2000.0))));
    // A 1 MB field, in a 1 MB column name's column.
    let e = fail(&with_field(1, &format!("{}x", "7".repeat(1_000_000))));
    assert!(matches!(e, RecordError::NotANumber { .. }), "{e:?}");
    assert!(e.to_string().contains("found \"7777777"), "{e}");
    assert!(e.to_string().ends_with("…\" (1000001 bytes)"), "{e}");
    assert_short(&e);
    let renamed = valid().replace("aba_right", &big);
    let line = renamed.lines().nth(53).unwrap().replace(",-", ",").replacen(",", ",x", 2);
    assert_short(&fail(&replace_line(&renamed, 54, &line)));
    // Metadata: a version, a repeated key, units, a speed, each 1 MB.
    let mb = "é".repeat(500_000);
    for header in [
        format!("# weldcheck-record {mb}"),
        format!("# speed_kmh = 300\n# {mb} = 1\n# {mb} = 2"),
        format!("# speed_kmh = 300\n# units = {mb}"),
        format!("# speed_kmh = {mb}"),
    ] {
        let text = valid().replace("# weldcheck-record v1\n# speed_kmh = 300", &header);
        assert_short(&fail(&text));
    }
    // A line of 5 MB split by semicolons.
    assert_short(&fail(&format!("time_s;aba_left;{big}\n1;2;3\n")));
    // An unterminated quote swallowing the rest of a big file.
    let text = replace_line(&valid(), 50, &format!("0.023000,\"1.0,{big}"));
    assert_short(&fail(&text));
}

#[test]
fn numbers_in_errors_stay_short() {
    // Time values near the top of f64: backwards, repeating, a gap.
    let mut text = String::from("time_s,aba_left\n");
    for i in 0..100 {
        text.push_str(&format!("{}e300,1\n", 100 - i));
    }
    let e = fail(&text);
    assert!(matches!(e, RecordError::TimeBackwards { .. }), "{e:?}");
    assert_short(&e);
    let mut text = String::from("time_s,aba_left\n");
    for i in 0..100 {
        let t = if i < 99 { i as f64 * 1e-300 } else { 1e300 };
        text.push_str(&format!("{t:e},1\n"));
    }
    let e = fail(&text);
    assert!(matches!(e, RecordError::TimeGap { .. }), "{e:?}");
    assert_short(&e);
    let mut text = String::from("time_s,aba_left\n");
    for i in 0..100 {
        text.push_str(&format!("{:e},1\n", i as f64 * 1e300));
    }
    let e = fail(&text);
    assert!(matches!(e, RecordError::SampleRate { .. } | RecordError::TimeJitter { .. }), "{e:?}");
    assert_short(&e);
}

#[test]
fn invalid_utf8_past_the_first_piece_names_its_line() {
    // Far beyond the reader's 64 KiB pieces, and a multi-byte character on every line so that
    // pieces end inside one.
    let mut text = String::from("# note = é\ntime_s,aba_left,aba_right\n");
    let rows = rows(20_000, 25_600.0);
    for (i, row) in rows.lines().enumerate() {
        text.push_str(row);
        text.push_str(if i % 2 == 0 { "\n#é€\n" } else { "\n" });
    }
    let mut bytes = text.clone().into_bytes();
    let dir = tempfile::tempdir().unwrap();
    let good = write_file(dir.path(), "good.csv", &bytes);
    let r = read_record(&good, &ReadOptions::default()).unwrap();
    assert_eq!(r.len(), 20_000);
    assert_eq!(r, parse(&text).map(|mut r| {
        r.source = Some(good.clone());
        r
    }).unwrap());
    let line = 25_000;
    let at = text.split_inclusive('\n').take(line - 1).map(str::len).sum::<usize>() + 2;
    bytes[at] = 0xff;
    let bad = write_file(dir.path(), "bad.csv", &bytes);
    let e = read_record(&bad, &ReadOptions::default()).unwrap_err();
    assert!(
        e.to_string().ends_with(&format!("bad.csv:{line}: invalid UTF-8, expected a UTF-8 (or ASCII) text file")),
        "{e}"
    );
}

#[test]
fn cr_only_and_bom_files_read_from_disk_as_from_text() {
    let dir = tempfile::tempdir().unwrap();
    for (name, text) in [
        ("cr.csv", valid().replace('\n', "\r")),
        ("bom.csv", format!("\u{feff}{}", valid().replace('\n', "\r\n"))),
    ] {
        let path = write_file(dir.path(), name, &text);
        let mut from_text = parse(&text).unwrap();
        from_text.source = Some(path.clone());
        assert_eq!(read_record(&path, &ReadOptions::default()).unwrap(), from_text, "{name}");
    }
    let bad = replace_line(&valid(), 9, "0.002500,bad,1").replace('\n', "\r");
    let path = write_file(dir.path(), "crbad.csv", &bad);
    let e = read_record(&path, &ReadOptions::default()).unwrap_err();
    assert!(e.to_string().contains("crbad.csv:9: column aba_left"), "{e}");
}

#[cfg(unix)]
#[test]
fn a_fifo_is_refused_at_once_without_blocking() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe.csv");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success());
    let (tx, rx) = std::sync::mpsc::channel();
    let path = fifo.clone();
    std::thread::spawn(move || tx.send(read_record(&path, &ReadOptions::default())));
    // With no writer, opening the FIFO to read it would block forever.
    let e = rx
        .recv_timeout(Duration::from_secs(10))
        .expect("read_record blocked on a FIFO")
        .unwrap_err();
    assert!(matches!(e, RecordError::NotARegularFile { .. }), "{e:?}");
    assert_one_line(&e, &fifo.display().to_string());
    assert!(e.to_string().ends_with("is a FIFO (named pipe), expected a regular record file"), "{e}");
}

#[cfg(target_os = "linux")]
#[test]
fn a_device_is_refused() {
    let e = read_record(std::path::Path::new("/dev/zero"), &ReadOptions::default()).unwrap_err();
    assert_eq!(e.to_string(), "/dev/zero: is a character device, expected a regular record file");
}

#[test]
fn metadata_keys_the_writer_refuses_are_refused_on_reading() {
    // Found by the fuzzer: a key with a tab was read, and the record then failed its own check.
    let body = "time_s,aba_left\n".to_string() + &(0..100).map(|i| format!("{:.8},1\n", i as f64 / 2000.0)).collect::<String>();
    for (line, problem) in [("# bore\t_m = 1\n", "has a control character"), ("# weldcheck-recordx = 1\n", "would read as the version line"), ("# units = m/s^2\r x\n", "has a line break in it")] {
        let e = weldcheck_record::parse_record(&format!("{line}{body}"), "k.csv", &weldcheck_record::ReadOptions::default()).unwrap_err();
        let m = e.to_string();
        assert!(m.starts_with("k.csv:1: metadata") && m.contains(problem), "{m}");
    }
}

#[test]
fn column_names_the_writer_refuses_are_refused_on_reading() {
    // Found by the fuzzer: a quote inside a column name was read, and the record then failed
    // its own check.
    let body: String = (0..100).map(|i| format!("{:.8},1,2\n", i as f64 / 2000.0)).collect();
    let e = weldcheck_record::parse_record(&format!("time_s,aba_left,\"x\"\"y\"\n{body}"), "q.csv", &weldcheck_record::ReadOptions::default()).unwrap_err();
    assert!(e.to_string().starts_with("q.csv:1: column 3 name") && e.to_string().contains("reserves"), "{e}");
}
