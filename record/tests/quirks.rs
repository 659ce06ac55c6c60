//! Files from other tools: read as usual, with the same numbers as the plain file.

use weldcheck_record::{ReadOptions, Record, STANDARD_GRAVITY, Side, Units};

use crate::util::*;

fn plain() -> Record {
    parse(&valid()).unwrap()
}

fn same_data(a: &Record, b: &Record) {
    assert_eq!(a.time_s, b.time_s);
    assert_eq!(a.aba_left, b.aba_left);
    assert_eq!(a.aba_right, b.aba_right);
    assert_eq!(a.speed_kmh, b.speed_kmh);
}

#[test]
fn plain_file_reads_what_it_says() {
    let r = plain();
    assert_eq!(r.len(), 100);
    assert_eq!(r.time_s[1], 0.0005);
    assert_eq!(r.aba(Side::Left).unwrap()[3], aba(3, 0));
    assert_eq!(r.aba(Side::Right).unwrap()[3], aba(3, 1));
    assert_eq!(r.speed_kmh, Some(300.0));
    assert_eq!(r.meta("speed_kmh"), Some("300"));
    assert!((r.sample_rate_hz() - 2000.0).abs() < 1e-6);
    assert_eq!(r.name(), "x.csv");
    assert!(r.force_left_kn.is_none() && r.extra.is_empty());
}

#[test]
fn crlf_line_ends() {
    same_data(&parse(&valid().replace('\n', "\r\n")).unwrap(), &plain());
}

/// A bad row of a CRLF file is named by its own line, read whole and as a stream (the CSV layer
/// alone names a row after a CRLF row by the line before it).
#[test]
fn crlf_rows_are_named_by_their_own_line() {
    let text = replace_line(&valid(), 9, "0.002500,bad,1").replace('\n', "\r\n");
    assert_eq!(named_lines(&text), (Some(9), Some(9)));
    // CR-only line ends, blank and `#` lines before the bad row.
    let (text, line) = with_bad_row(Layout::Plain, &["\n", "# c\n", "\n"], "0.010000,bad,1");
    assert_eq!(named_lines(&text.replace('\n', "\r")), (Some(line), Some(line)));
    assert_eq!(named_lines(&text.replace('\n', "\r\n")), (Some(line), Some(line)));
}

/// Rows after blank and `#` lines (one or several, CRLF among them, after a row quoted over two
/// lines, after a quoted header) are named by their own line, read whole and as a stream (its
/// plain-line path and its CSV path), for every kind of row error. The CSV layer alone names a
/// row after skipped lines by the line before them.
#[test]
fn rows_after_blank_and_comment_lines_are_named_by_their_own_line() {
    // The issue's file: the bad value is on line 6.
    let text = "# speed_kmh = 300\ntime_s,aba_left\n0,1\n\n# c\n0.002,oops\n";
    assert_eq!(named_lines(text), (Some(6), Some(6)));
    let fillers: [&[&str]; 5] = [
        &["\n"],
        &["# operator note\n"],
        &["\n", "\n", "# a\n", "\n", "# \"quoted, note\n", "#\n"],
        &["\r\n", "# crlf note\r\n", "\n", "   \r\n"],
        &[],
    ];
    let bad_rows: [fn(f64) -> String; 6] = [
        |t| format!("{t:.6},oops,1"),       // not a number
        |t| format!("{t:.6},nan,1"),        // not finite
        |t| format!("{t:.6},1"),            // a field short
        |t| format!("{t:.6},1e9,1"),        // beyond 5000 g
        |t| format!("{:.6},1,1", t - 0.002), // time backwards
        |t| format!("{t:.6};1;1"),          // another delimiter
    ];
    for before in fillers {
        for bad in bad_rows {
            for layout in [Layout::Plain, Layout::QuotedRowBefore, Layout::QuotedHeader] {
                let (text, line) = with_bad_row(layout, before, &bad(20.0 / 2000.0));
                assert_eq!(named_lines(&text), (Some(line), Some(line)), "{layout:?}, {before:?}, {:?}", bad(0.01));
            }
        }
    }
}

/// A bad field of a row over several lines is named by the line its text starts on.
#[test]
fn a_bad_field_after_a_line_break_in_its_row_is_named_by_its_own_line() {
    for (bad, lines_on) in [
        ("0.010000,\"1.5\n\",oops", 1),
        ("0.010000,\"\noops\",1", 1),
        ("0.010000,\"1\n\n\",\" \nx\"", 3),
        ("\"0.010000\n\",1", 0), // a field short: named by the row's first line
    ] {
        for before in [&[][..], &["\n", "# c\n"][..]] {
            let (text, line) = with_bad_row(Layout::Plain, before, bad);
            assert_eq!(named_lines(&text), (Some(line + lines_on), Some(line + lines_on)), "{bad:?} after {before:?}");
        }
    }
}

/// The property behind the tests above: whatever blank, `#`, blank-looking and CRLF lines and
/// quoted rows come before a bad row, both readers name the line it was written on.
mod line_property {
    use proptest::prelude::*;

    use crate::util::*;

    /// A line before the bad row: a row (plain or quoted over two lines) or one the reader skips.
    #[derive(Clone, Copy, Debug)]
    enum Filler {
        Blank,
        Comment,
        QuotedComment,
        Spaces,
        Row,
        QuotedRow,
    }

    fn filler() -> impl Strategy<Value = (Filler, bool)> {
        (
            prop_oneof![
                Just(Filler::Blank),
                Just(Filler::Comment),
                Just(Filler::QuotedComment),
                Just(Filler::Spaces),
                Just(Filler::Row),
                Just(Filler::Row),
                Just(Filler::QuotedRow),
            ],
            any::<bool>(),
        )
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]
        #[test]
        fn the_bad_row_is_named_by_the_line_it_was_written_on(
            fillers in prop::collection::vec(filler(), 0..60),
            bad in 0..4usize,
            crlf_header in any::<bool>(),
        ) {
            let mut text = format!("# weldcheck-record v1\n# speed_kmh = 300\ntime_s,aba_left,aba_right{}", if crlf_header { "\r\n" } else { "\n" });
            // Row 0 first, so that a row can repeat the time of the one before it.
            text += &format!("0.000000,{:.3},{:.3}\n", aba(0, 0), aba(0, 1));
            let mut line = 5;
            let mut row = 1usize;
            let t = |i: usize| i as f64 / 2000.0;
            for (f, crlf) in fillers {
                let end = if crlf { "\r\n" } else { "\n" };
                let (written, lines) = match f {
                    Filler::Blank => (String::new(), 1),
                    Filler::Comment => ("# note, 1".to_string(), 1),
                    Filler::QuotedComment => ("# \"half a quote".to_string(), 1),
                    Filler::Spaces => ("  \t ".to_string(), 1),
                    Filler::Row => (format!("{:.6},{:.3},{:.3}", t(row), aba(row, 0), aba(row, 1)), 1),
                    Filler::QuotedRow => (format!("{:.6},\"{:.3}{end}\",{:.3}", t(row), aba(row, 0), aba(row, 1)), 2),
                };
                if matches!(f, Filler::Row | Filler::QuotedRow) {
                    row += 1;
                }
                text += &written;
                text += end;
                line += lines;
            }
            let bad_row = [
                format!("{:.6},1,oops", t(row)),
                format!("{:.6},1", t(row)),
                format!("{:.6},1,-1e9", t(row)),
                format!("{:.6},1,1", t(row - 1)),
            ][bad].clone();
            text += &(bad_row + "\n");
            for i in row + 1..row + 60 {
                text += &format!("{:.6},{:.3},{:.3}\n", t(i), aba(i, 0), aba(i, 1));
            }
            prop_assert_eq!(named_lines(&text), (Some(line), Some(line)), "{:?}", text);
        }
    }
}
#[test]
fn cr_only_line_ends() {
    same_data(&parse(&valid().replace('\n', "\r")).unwrap(), &plain());
    let e = fail(&replace_line(&valid(), 9, "0.002500,bad,1").replace('\n', "\r"));
    assert!(e.to_string().starts_with("x.csv:9:"), "{e}");
}

#[test]
fn byte_order_mark() {
    let r = parse(&format!("\u{feff}{}", valid())).unwrap();
    same_data(&r, &plain());
    // A BOM before a header with no metadata lines too.
    let text = format!("\u{feff}time_s,aba_left,aba_right\n{}", rows(100, 2000.0));
    same_data(
        &parse(&text).unwrap(),
        &Record {
            speed_kmh: None,
            ..plain()
        },
    );
}

#[test]
fn quoted_fields() {
    let text: String = valid()
        .lines()
        .map(|l| {
            if l.starts_with('#') {
                format!("{l}\n")
            } else {
                format!("\"{}\"\n", l.replace(',', "\",\""))
            }
        })
        .collect();
    assert!(text.contains("\"time_s\",\"aba_left\""));
    same_data(&parse(&text).unwrap(), &plain());
}

#[test]
fn trailing_blank_lines() {
    same_data(
        &parse(&format!("{}\n\n   \n\r\n", valid())).unwrap(),
        &plain(),
    );
}

#[test]
fn spaces_around_fields() {
    let text: String = valid()
        .lines()
        .map(|l| {
            if l.starts_with('#') {
                format!("{l}\n")
            } else {
                format!("  {} \n", l.replace(',', " ,\t "))
            }
        })
        .collect();
    same_data(&parse(&text).unwrap(), &plain());
}

#[test]
fn spaces_then_quotes() {
    let text = valid().replace(",", ", ").replace(
        "time_s, aba_left, aba_right",
        "\"time_s\", \"aba_left\", \"aba_right\"",
    );
    same_data(&parse(&text).unwrap(), &plain());
}

#[test]
fn everything_at_once() {
    let text: String = valid()
        .lines()
        .map(|l| {
            if l.starts_with('#') {
                format!("{l}\r\n")
            } else {
                format!(" \"{}\" \r\n", l.replace(',', "\" , \""))
            }
        })
        .collect();
    same_data(
        &parse(&format!("\u{feff}{text}\r\n\r\n")).unwrap(),
        &plain(),
    );
}

#[test]
fn blank_and_comment_lines_among_rows_keep_line_numbers() {
    let mut lines: Vec<String> = valid().lines().map(String::from).collect();
    lines.insert(10, String::new());
    lines.insert(20, "# operator note".into());
    let mut text = lines.join("\n") + "\n";
    same_data(&parse(&text).unwrap(), &plain());
    // Row 30 is now on file line 4 + 30 + 2; an error there names that line.
    text = replace_line(&text, 36, "0.015000,oops,1");
    assert!(
        fail(&text).to_string().starts_with("x.csv:36:"),
        "{}",
        fail(&text)
    );
}

#[test]
fn columns_in_any_order_and_case() {
    let mut text = String::from("  ABA_Right , Position_km,Time_S,aba_left,FORCE_LEFT_KN\n");
    for i in 0..100 {
        text.push_str(&format!(
            "{},{},{:.6},{},{}\n",
            aba(i, 1),
            1.0 + i as f64 * 1e-5,
            i as f64 / 2000.0,
            aba(i, 0),
            45.0
        ));
    }
    let r = parse(&text).unwrap();
    same_data(
        &r,
        &Record {
            speed_kmh: None,
            ..plain()
        },
    );
    assert_eq!(r.force_kn(Side::Left).unwrap()[7], 45.0);
    assert!(r.force_right_kn.is_none());
    assert_eq!(r.extra.len(), 1);
    assert_eq!(r.extra[0].0, "Position_km");
    assert_eq!(r.extra[0].1[2], 1.0 + 2.0 * 1e-5);
}

#[test]
fn one_sided_record() {
    let mut text = String::from("time_s,aba_right\n");
    for i in 0..100 {
        text.push_str(&format!("{:.6},{}\n", i as f64 / 2000.0, aba(i, 1)));
    }
    let r = parse(&text).unwrap();
    assert!(r.aba(Side::Left).is_none());
    assert_eq!(
        r.aba(Side::Right).unwrap(),
        plain().aba_right.unwrap().as_slice()
    );
}

#[test]
fn no_metadata_no_speed() {
    let r = parse(&format!("time_s,aba_left,aba_right\n{}", rows(100, 2000.0))).unwrap();
    assert_eq!(r.speed_kmh, None);
    assert!(r.metadata.is_empty());
}

#[test]
fn metadata_in_file_order_and_comments_ignored() {
    let text = valid().replace(
        "# speed_kmh = 300",
        "# site = Km 12 + 300, left = curve inside\n# plain comment\n# speed_kmh = 300\n# sensor=ICP 352C33",
    );
    let r = parse(&text).unwrap();
    let keys: Vec<&str> = r.metadata.iter().map(|(k, _)| k.as_str()).collect();
    assert_eq!(keys, ["site", "speed_kmh", "sensor"]);
    assert_eq!(r.meta("site"), Some("Km 12 + 300, left = curve inside"));
    assert_eq!(r.meta("sensor"), Some("ICP 352C33"));
}

#[test]
fn units_g_in_header_converts() {
    let text = valid().replace("# speed_kmh = 300", "# speed_kmh = 300\n# units = g");
    let r = parse(&text).unwrap();
    let plain = plain();
    for side in Side::BOTH {
        let expect: Vec<f64> = plain
            .aba(side)
            .unwrap()
            .iter()
            .map(|v| v * STANDARD_GRAVITY)
            .collect();
        assert_close(r.aba(side).unwrap(), &expect, 1e-12);
    }
    assert_eq!(
        r.meta("units"),
        Some("m/s^2"),
        "metadata describes the data as held"
    );
}

#[test]
fn units_spellings_in_header() {
    for units in ["m/s^2", "m/s2", "m/s²", "M/S^2"] {
        let text = valid().replace("# speed_kmh = 300", &format!("# units = {units}"));
        assert_eq!(parse(&text).unwrap().aba_left, plain().aba_left, "{units}");
    }
}

#[test]
fn units_option_wins_over_header() {
    let text = valid().replace("# speed_kmh = 300", "# speed_kmh = 300\n# units = g");
    let opts = ReadOptions {
        units: Some(Units::MetresPerSecondSquared),
        ..ReadOptions::default()
    };
    assert_eq!(parse_with(&text, &opts).unwrap().aba_left, plain().aba_left);
    let opts = ReadOptions {
        units: Some(Units::G),
        ..ReadOptions::default()
    };
    let r = parse_with(&valid(), &opts).unwrap();
    assert_eq!(r.aba_left.unwrap()[5], aba(5, 0) * 9.80665);
}

#[test]
fn flip_sign_negates_aba_only() {
    let mut text = String::from("time_s,aba_left,aba_right,force_left_kn\n");
    for i in 0..100 {
        text.push_str(&format!(
            "{:.6},{},{},50\n",
            i as f64 / 2000.0,
            aba(i, 0),
            aba(i, 1)
        ));
    }
    let opts = ReadOptions {
        flip_sign: true,
        units: Some(Units::G),
        ..ReadOptions::default()
    };
    let r = parse_with(&text, &opts).unwrap();
    assert_eq!(r.aba_left.as_ref().unwrap()[4], -aba(4, 0) * 9.80665);
    assert_eq!(r.aba_right.as_ref().unwrap()[4], -aba(4, 1) * 9.80665);
    assert_eq!(r.force_left_kn.as_ref().unwrap()[4], 50.0);
}

#[test]
fn speed_precedence_option_header_column() {
    let mut text = String::from("# speed_kmh = 71\ntime_s,aba_left,speed_kmh\n");
    for i in 0..100 {
        text.push_str(&format!(
            "{:.6},1,{}\n",
            i as f64 / 2000.0,
            70.0 + (i % 3) as f64
        ));
    }
    assert_eq!(parse(&text).unwrap().speed_kmh, Some(71.0));
    // A header the column disagrees with (a mean of 71 km/h against 67, over 5 %) is an error that
    // names both; the option overrides both.
    let e = parse(&text.replace("speed_kmh = 71", "speed_kmh = 67")).unwrap_err().to_string();
    assert!(e.contains("column speed_kmh reads a mean of 70.99 km/h where the metadata speed_kmh says 67 km/h"), "{e}");
    let opts = ReadOptions {
        speed_kmh: Some(80.0),
        ..ReadOptions::default()
    };
    let r = parse_with(&text, &opts).unwrap();
    assert_eq!(r.speed_kmh, Some(80.0));
    assert_eq!(
        r.meta("speed_kmh"),
        Some("80"),
        "metadata follows the speed used"
    );
    let r = parse(&text.replace("# speed_kmh = 71\n", "")).unwrap();
    let mean = (0..100).map(|i| 70.0 + (i % 3) as f64).sum::<f64>() / 100.0;
    assert!((r.speed_kmh.unwrap() - mean).abs() < 1e-12);
    assert!(
        r.extra.is_empty(),
        "the speed column is the speed, not an extra"
    );
}

#[test]
fn version_line_optional_and_case_insensitive() {
    same_data(
        &parse(&valid().replace("# weldcheck-record v1\n", "")).unwrap(),
        &plain(),
    );
    same_data(
        &parse(&valid().replace("weldcheck-record v1", "WeldCheck-Record V1")).unwrap(),
        &plain(),
    );
}

#[test]
fn exponent_notation_numbers() {
    let mut text = String::from("time_s,aba_left\n");
    for i in 0..100 {
        text.push_str(&format!("{:e},{:e}\n", i as f64 / 2000.0, aba(i, 0)));
    }
    let r = parse(&text).unwrap();
    assert_eq!(r.aba_left.unwrap(), plain().aba_left.unwrap());
}
