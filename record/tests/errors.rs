//! Every way a file can be wrong: the right variant, the right line, one line of message.

use weldcheck_record::{Location, ReadOptions, RecordError, Units, read_record};

use crate::util::*;

fn line_of(e: &RecordError) -> Option<usize> {
    use RecordError::*;
    match e {
        InvalidUtf8 { at } | Empty { at } | NoHeader { at } | NoData { at } => at.line,
        Version { at, .. }
        | DuplicateMeta { at, .. }
        | Delimiter { at, .. }
        | MissingColumn { at, .. } => at.line,
        DuplicateColumn { at, .. } | EmptyColumnName { at, .. } | FieldCount { at, .. } => at.line,
        NotANumber { at, .. }
        | NonFinite { at, .. }
        | TimeBackwards { at, .. }
        | TimeRepeats { at, .. } => at.line,
        TimeGap { at, .. } | TimeJitter { at, .. } | Units { at, .. } | Speed { at, .. } => at.line,
        Malformed { at, .. } | OutOfRange { at, .. } => at.line,
        _ => None,
    }
}

#[test]
fn missing_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("nope.csv");
    let e = read_record(&path, &ReadOptions::default()).unwrap_err();
    assert!(matches!(e, RecordError::NotFound { .. }), "{e:?}");
    assert_one_line(&e, &path.display().to_string());
    assert!(e.to_string().contains("no such file"), "{e}");
}

#[test]
fn folder_instead_of_file() {
    let dir = tempfile::tempdir().unwrap();
    let e = read_record(dir.path(), &ReadOptions::default()).unwrap_err();
    assert!(matches!(e, RecordError::NotAFile { .. }), "{e:?}");
}

#[test]
fn empty_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_file(dir.path(), "empty.csv", "");
    let e = read_record(&path, &ReadOptions::default()).unwrap_err();
    assert!(matches!(e, RecordError::Empty { .. }), "{e:?}");
    assert_one_line(&e, &path.display().to_string());
    for blank in ["\n\n  \r\n", "\u{feff}", " "] {
        assert!(
            matches!(fail(blank), RecordError::Empty { .. }),
            "{blank:?}"
        );
    }
}

#[test]
fn only_comments_no_header() {
    let e = fail("# weldcheck-record v1\n# speed_kmh = 300\n\n");
    assert!(matches!(e, RecordError::NoHeader { .. }), "{e:?}");
}

#[test]
fn header_only() {
    let e = fail("# speed_kmh = 300\ntime_s,aba_left,aba_right\n\n\n");
    assert!(matches!(e, RecordError::NoData { .. }), "{e:?}");
    assert_eq!(line_of(&e), Some(2));
    assert!(
        e.to_string()
            .starts_with("x.csv:2: header but no data rows"),
        "{e}"
    );
}

#[test]
fn not_a_number() {
    let text = replace_line(&valid(), 17, "0.006500,abc,1.0");
    let e = fail(&text);
    assert_eq!(
        e.to_string(),
        r#"x.csv:17: column aba_left: expected a number, found "abc""#
    );
    assert!(matches!(e, RecordError::NotANumber { .. }));
}

#[test]
fn empty_field_is_not_a_number() {
    let text = replace_line(&valid(), 10, "0.003000,,1.0");
    let e = fail(&text);
    assert!(
        matches!(&e, RecordError::NotANumber { column, found, .. } if column == "aba_left" && found.is_empty()),
        "{e:?}"
    );
    assert_eq!(line_of(&e), Some(10));
}

#[test]
fn nan_and_infinity() {
    for bad in ["NaN", "nan", "inf", "-Infinity", "1e999"] {
        let text = replace_line(&valid(), 20, &format!("0.008000,1.0,{bad}"));
        let e = fail(&text);
        assert!(
            matches!(&e, RecordError::NonFinite { column, .. } if column == "aba_right"),
            "{bad}: {e:?}"
        );
        assert_eq!(line_of(&e), Some(20), "{bad}");
    }
}

#[test]
fn conversion_overflow_is_not_a_silent_infinity() {
    let text = replace_line(&valid(), 20, "0.008000,1e308,1");
    let opts = ReadOptions {
        units: Some(Units::G),
        ..ReadOptions::default()
    };
    let e = fail_with(&text, &opts);
    // Refused as beyond the ABA bound (which it is, long before it overflows).
    assert!(
        matches!(e, RecordError::OutOfRange { unit: "g", .. }),
        "{e:?}"
    );
    assert_eq!(line_of(&e), Some(20));
}

#[test]
fn too_few_fields() {
    let e = fail(&replace_line(&valid(), 30, "0.013000,1.0"));
    assert!(
        matches!(
            e,
            RecordError::FieldCount {
                expected: 3,
                found: 2,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(
        e.to_string().starts_with("x.csv:30: expected 3 fields"),
        "{e}"
    );
}

#[test]
fn too_many_fields() {
    let e = fail(&replace_line(&valid(), 30, "0.013000,1.0,2.0,3.0"));
    assert!(
        matches!(
            e,
            RecordError::FieldCount {
                expected: 3,
                found: 4,
                ..
            }
        ),
        "{e:?}"
    );
    assert_eq!(line_of(&e), Some(30));
}

#[test]
fn time_runs_backwards() {
    // Row 40 (line 44) at 0.0195 s would be 0.0200 s; row 39 is at 0.0195 s.
    let text = replace_line(&valid(), 44, "0.019000,1,1");
    let e = fail(&text);
    assert!(
        matches!(e, RecordError::TimeBackwards { time_s, previous_s, .. } if time_s == 0.019 && previous_s == 0.0195),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        "x.csv:44: time runs backwards (0.019 s after 0.0195 s), expected increasing time_s"
    );
}

#[test]
fn time_repeats() {
    let text = replace_line(&valid(), 44, "0.019500,1,1");
    let e = fail(&text);
    assert!(matches!(e, RecordError::TimeRepeats { .. }), "{e:?}");
    assert_eq!(line_of(&e), Some(44));
}

#[test]
fn time_jumps() {
    // Drop one row: a 1 ms step among 0.5 ms steps.
    let text: String = valid()
        .lines()
        .enumerate()
        .filter(|&(i, _)| i + 1 != 50)
        .map(|(_, l)| format!("{l}\n"))
        .collect();
    let e = fail(&text);
    assert!(matches!(e, RecordError::TimeGap { .. }), "{e:?}");
    assert_eq!(
        line_of(&e),
        Some(50),
        "the row after the gap, which is now line 50"
    );
    assert!(e.to_string().contains("2.00x the median step"), "{e}");
}

#[test]
fn time_step_not_uniform() {
    // From row 50 on, the step is 6 % longer: not a gap, but 3 % off the mean step.
    let mut text = String::from("time_s,aba_left\n");
    let mut t = 0.0;
    for i in 0..100 {
        text.push_str(&format!("{t:.8},1\n"));
        t += if i < 50 { 5e-4 } else { 5.3e-4 };
    }
    let e = fail(&text);
    assert!(matches!(e, RecordError::TimeJitter { .. }), "{e:?}");
    assert!(e.to_string().contains("expected a uniform step"), "{e}");
}

#[test]
fn jitter_of_one_percent_is_accepted() {
    // Steps alternate 1 % above and below 0.5 ms (time printed to 10 ns).
    let mut text = String::from("time_s,aba_left\n");
    for i in 0..200 {
        let t = i as f64 * 5e-4 + if i % 2 == 1 { 5e-6 } else { 0.0 };
        text.push_str(&format!("{t:.8},1\n"));
    }
    parse(&text).unwrap();
}

#[test]
fn coarse_printed_time_is_not_jitter() {
    // 48 kHz printed with 6 decimals: steps of 20 or 21 µs (±2.4 %) are rounding, not jitter.
    let mut text = String::from("time_s,aba_left\n");
    for i in 0..2000 {
        text.push_str(&format!("{:.6},1\n", i as f64 / 48_000.0));
    }
    let r = parse(&text).unwrap();
    assert!(
        (r.sample_rate_hz() - 48_000.0).abs() < 30.0,
        "{}",
        r.sample_rate_hz()
    );
}

#[test]
fn missing_time_column() {
    let e = fail("aba_left,aba_right\n1,2\n");
    assert!(
        matches!(&e, RecordError::MissingColumn { column, .. } if column == "time_s"),
        "{e:?}"
    );
    assert!(e.to_string().contains("found: aba_left, aba_right"), "{e}");
    assert_eq!(line_of(&e), Some(1));
}

#[test]
fn missing_aba_columns() {
    let e = fail("time_s,force_left_kn\n0,1\n");
    assert!(
        matches!(&e, RecordError::MissingColumn { column, .. } if column == "aba_left or aba_right"),
        "{e:?}"
    );
}

#[test]
fn semicolon_delimiter() {
    let text = "# weldcheck-record v1\n# speed_kmh = 300\n\ntime_s;aba_left;aba_right\n0;1;2\n";
    let e = fail(text);
    assert_eq!(
        e.to_string(),
        "x.csv:4: expected ',' delimiter, found ';' (the header has one column)"
    );
}

#[test]
fn tab_delimiter() {
    let e = fail("time_s\taba_left\taba_right\n0\t1\t2\n");
    assert!(
        matches!(&e, RecordError::Delimiter { found, .. } if found == "a tab"),
        "{e:?}"
    );
    assert_eq!(line_of(&e), Some(1));
}

#[test]
fn semicolon_row_under_comma_header() {
    let e = fail(&replace_line(&valid(), 12, "0.004000;1;2"));
    assert!(matches!(e, RecordError::Delimiter { .. }), "{e:?}");
    assert_eq!(line_of(&e), Some(12));
}

#[test]
fn duplicate_column() {
    let e = fail("time_s,aba_left,ABA_Left\n0,1,2\n");
    assert!(
        matches!(
            e,
            RecordError::DuplicateColumn {
                first: 2,
                second: 3,
                ..
            }
        ),
        "{e:?}"
    );
}

#[test]
fn column_name_with_a_line_break() {
    let e = fail("time_s,\"aba\nleft\"\n0,1\n");
    assert!(
        matches!(e, RecordError::BadColumnName { index: 2, .. }),
        "{e:?}"
    );
}

#[test]
fn file_name_with_a_line_break_stays_one_line() {
    let e =
        weldcheck_record::parse_record("", "bad\nname.csv", &ReadOptions::default()).unwrap_err();
    assert_one_line(&e, "bad\\nname.csv");
}

#[test]
fn unnamed_column() {
    let e = fail("time_s,aba_left,\n0,1,\n");
    assert!(
        matches!(e, RecordError::EmptyColumnName { index: 3, .. }),
        "{e:?}"
    );
}

#[test]
fn text_in_an_extra_column() {
    let mut text = String::from("time_s,aba_left,note\n");
    for i in 0..100 {
        text.push_str(&format!(
            "{:.6},1,{}\n",
            i as f64 / 2000.0,
            if i == 5 { "bump" } else { "0" }
        ));
    }
    let e = fail(&text);
    assert_eq!(
        e.to_string(),
        r#"x.csv:7: column note: expected a number, found "bump""#
    );
}

#[test]
fn sample_rate_too_low() {
    let text = format!("time_s,aba_left,aba_right\n{}", rows(100, 1000.0));
    let e = fail(&text);
    assert!(
        matches!(e, RecordError::SampleRate { rate_hz, .. } if (rate_hz - 1000.0).abs() < 1e-6),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .contains("expected 2 to 50 kHz (1900 to 52500 Hz accepted)"),
        "{e}"
    );
}

#[test]
fn sample_rate_too_high() {
    let mut text = String::from("time_s,aba_left\n");
    for i in 0..5000 {
        text.push_str(&format!("{:.8},1\n", i as f64 / 100_000.0));
    }
    assert!(matches!(fail(&text), RecordError::SampleRate { .. }));
}

#[test]
fn sample_rate_edges_with_tolerance() {
    for (rate, ok) in [
        (1890.0, false),
        (1910.0, true),
        (1988.0, true),
        (52_000.0, true),
        (53_000.0, false),
    ] {
        let mut text = String::from("time_s,aba_left\n");
        for i in 0..2000 {
            text.push_str(&format!("{:.9},1\n", i as f64 / rate));
        }
        assert_eq!(parse(&text).is_ok(), ok, "{rate} Hz");
    }
}

/// At the accepted range's edge the reader read whole and the stream agree: a 1900 Hz record
/// whose times are printed to 10 ns steps 526.32 µs (1899.99 Hz), which both take as within
/// their printed resolution of 1900 Hz (the stream refused it, reading its median step alone);
/// and with times printed to 0.1 ms, 1800 Hz is refused by both, as a mean over many steps
/// tells it from 1900 where one step does not.
#[test]
fn a_record_at_the_lowest_accepted_rate_reads_whole_and_as_a_stream() {
    let stream_ok = |text: &str| {
        let dir = tempfile::tempdir().unwrap();
        let path = write_file(dir.path(), "x.csv", text);
        let mut stream = weldcheck_record::RecordStream::open(&path, &ReadOptions::default()).unwrap();
        let mut result = Ok(());
        loop {
            match stream.next_block(64) {
                Ok(Some(_)) => {}
                Ok(None) => break,
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
        }
        result
    };
    // Times to 10 ns, and to 0.1 ms (a step of 0.5–0.6 ms known only to ± 18 %: 1800 Hz must
    // not pass for 1900 within one step's resolution).
    // And over 20000 rows to 0.1 ms, 1899 Hz is told from 1900 by a whole record's span, which
    // the stream's first steps alone do not tell: the stream checks the span at its end too.
    for (rate, decimals, rows, ok) in [(1900.0, 8, 2000, true), (1890.0, 8, 2000, false), (1900.0, 4, 2000, true), (1800.0, 4, 2000, false), (1700.0, 4, 2000, false), (1899.0, 4, 20_000, false)] {
        let mut text = String::from("time_s,aba_left\n");
        for i in 0..rows {
            text.push_str(&format!("{:.*},1\n", decimals, i as f64 / rate));
        }
        assert_eq!(parse(&text).is_ok(), ok, "whole, {rate} Hz to {decimals} decimals");
        let streamed = stream_ok(&text);
        assert_eq!(streamed.is_ok(), ok, "stream, {rate} Hz to {decimals} decimals: {streamed:?}");
    }
}

#[test]
fn too_few_samples() {
    let e = fail(&format!("time_s,aba_left,aba_right\n{}", rows(15, 2000.0)));
    assert!(
        matches!(e, RecordError::TooShort { samples: 15, .. }),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .contains("expected at least 16 samples and 5 ms"),
        "{e}"
    );
    parse(&format!("time_s,aba_left,aba_right\n{}", rows(16, 2000.0))).unwrap();
}

#[test]
fn too_short_a_span() {
    // 200 samples at 50 kHz: enough samples, but only 4 ms; 251 span the 5 ms.
    let text = |n: usize| {
        let mut text = String::from("time_s,aba_left\n");
        for i in 0..n {
            text.push_str(&format!("{:.8},1\n", i as f64 / 50_000.0));
        }
        text
    };
    assert!(matches!(
        fail(&text(200)),
        RecordError::TooShort { samples: 200, .. }
    ));
    parse(&text(251)).unwrap();
}

#[test]
fn single_row() {
    assert!(matches!(
        fail("time_s,aba_left\n0,1\n"),
        RecordError::TooShort { samples: 1, .. }
    ));
}

#[test]
fn larger_than_max_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let text = valid();
    let path = write_file(dir.path(), "big.csv", &text);
    let opts = ReadOptions {
        max_bytes: Some(100),
        ..ReadOptions::default()
    };
    let e = read_record(&path, &opts).unwrap_err();
    assert!(
        matches!(e, RecordError::TooLarge { size, max: 100, .. } if size == text.len() as u64),
        "{e:?}"
    );
    assert_one_line(&e, &path.display().to_string());
    assert!(matches!(
        parse_with(&text, &opts),
        Err(RecordError::TooLarge { .. })
    ));
    // At the limit exactly it is read.
    let opts = ReadOptions {
        max_bytes: Some(text.len() as u64),
        ..ReadOptions::default()
    };
    read_record(&path, &opts).unwrap();
}

#[test]
fn default_limit_is_checked_before_reading() {
    // A sparse 600 MiB file of zero bytes: were it read, it would fail later and differently.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("huge.csv");
    std::fs::File::create(&path)
        .unwrap()
        .set_len(600 << 20)
        .unwrap();
    let e = read_record(&path, &ReadOptions::default()).unwrap_err();
    assert!(
        matches!(e, RecordError::TooLarge { max, .. } if max == 512 << 20),
        "{e:?}"
    );
}

#[test]
fn invalid_utf8() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = valid().into_bytes();
    let at = valid().lines().take(6).map(|l| l.len() + 1).sum::<usize>() + 3; // inside line 7
    bytes[at] = 0xff;
    let path = write_file(dir.path(), "latin1.csv", &bytes);
    let e = read_record(&path, &ReadOptions::default()).unwrap_err();
    assert!(
        matches!(
            e,
            RecordError::InvalidUtf8 {
                at: Location { line: Some(7), .. }
            }
        ),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .ends_with(":7: invalid UTF-8, expected a UTF-8 (or ASCII) text file"),
        "{e}"
    );
}

#[test]
fn unsupported_version() {
    let text = valid().replace("weldcheck-record v1", "weldcheck-record v2");
    let e = fail(&text);
    assert!(
        matches!(&e, RecordError::Version { found, .. } if found == "v2"),
        "{e:?}"
    );
    assert_eq!(line_of(&e), Some(1));
}

#[test]
fn unknown_units() {
    let text = valid().replace("# speed_kmh = 300", "# speed_kmh = 300\n# units = mg");
    let e = fail(&text);
    assert_eq!(
        e.to_string(),
        r#"x.csv:3: unknown units "mg", expected "m/s^2" or "g""#
    );
    // An explicit option wins over the header.
    let opts = ReadOptions {
        units: Some(Units::MetresPerSecondSquared),
        ..ReadOptions::default()
    };
    parse_with(&text, &opts).unwrap();
}

#[test]
fn duplicate_metadata_key() {
    let text = valid().replace("# speed_kmh = 300", "# speed_kmh = 300\n# Speed_kmh = 250");
    let e = fail(&text);
    assert!(
        matches!(e, RecordError::DuplicateMeta { first: 2, .. }),
        "{e:?}"
    );
    assert_eq!(line_of(&e), Some(3));
}

#[test]
fn speed_not_positive_in_header() {
    for bad in ["0", "-300", "fast", "NaN", ""] {
        let text = valid().replace("# speed_kmh = 300", &format!("# speed_kmh = {bad}"));
        let e = fail(&text);
        assert!(matches!(e, RecordError::Speed { .. }), "{bad}: {e:?}");
        assert_eq!(line_of(&e), Some(2), "{bad}");
    }
}

#[test]
fn speed_not_positive_in_options() {
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let opts = ReadOptions {
            speed_kmh: Some(bad),
            ..ReadOptions::default()
        };
        let e = fail_with(&valid(), &opts);
        assert!(
            e.to_string()
                .starts_with("x.csv: speed from the options: expected a speed > 0 km/h"),
            "{e}"
        );
    }
}

#[test]
fn speed_column_varies() {
    let mut text = String::from("time_s,aba_left,speed_kmh\n");
    for i in 0..100 {
        text.push_str(&format!(
            "{:.6},1,{}\n",
            i as f64 / 2000.0,
            100.0 + i as f64 * 0.2
        ));
    }
    let e = fail(&text);
    assert!(matches!(e, RecordError::SpeedVaries { .. }), "{e:?}");
    // Given explicitly, the speed no longer comes from the column.
    let opts = ReadOptions {
        speed_kmh: Some(110.0),
        ..ReadOptions::default()
    };
    assert_eq!(parse_with(&text, &opts).unwrap().speed_kmh, Some(110.0));
}

#[test]
fn speed_column_not_positive() {
    let mut text = String::from("time_s,aba_left,speed_kmh\n");
    for i in 0..100 {
        text.push_str(&format!("{:.6},1,0\n", i as f64 / 2000.0));
    }
    assert!(matches!(fail(&text), RecordError::Speed { .. }));
}

#[test]
fn unterminated_quote_is_an_error_not_a_panic() {
    let text = replace_line(&valid(), 50, "0.023000,\"1.0,2");
    let e = fail(&text);
    assert!(line_of(&e).is_some(), "{e:?}");
}
