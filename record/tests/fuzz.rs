//! Fuzzing: no input panics the reader; what it accepts is a consistent record.

use proptest::prelude::*;
use weldcheck_record::{
    ReadOptions, Record, Units, parse_record, parse_record_bytes, record_to_string,
};

/// Checks one result: an error is one line naming the input, a record is consistent.
fn assert_sane(result: Result<Record, weldcheck_record::RecordError>) {
    match result {
        Ok(r) => assert_consistent(&r),
        Err(e) => {
            let msg = e.to_string();
            assert!(!msg.contains(['\n', '\r']), "message spans lines: {msg:?}");
            assert!(
                msg.starts_with("fuzz.csv"),
                "message does not name the file: {msg}"
            );
        }
    }
}

/// What every record the reader returns must satisfy.
fn assert_consistent(r: &Record) {
    let n = r.len();
    assert!(n >= weldcheck_record::MIN_SAMPLES);
    assert!(r.aba_left.is_some() || r.aba_right.is_some());
    for (name, values) in r.columns() {
        assert_eq!(values.len(), n, "{name}");
        assert!(values.iter().all(|v| v.is_finite()), "{name}");
    }
    assert!(r.time_s.windows(2).all(|w| w[1] > w[0]));
    // In range within the time column's printed rounding (the reader allows that much: a
    // nominal 1900 Hz printed to 10 ns reads back a few mHz low).
    let rate = r.sample_rate_hz();
    assert!(
        (weldcheck_record::MIN_ACCEPTED_SAMPLE_RATE_HZ * (1.0 - 1e-3)
            ..=weldcheck_record::MAX_ACCEPTED_SAMPLE_RATE_HZ * (1.0 + 1e-3))
            .contains(&rate),
        "{rate} Hz"
    );
    if let Some(v) = r.speed_kmh {
        assert!(v.is_finite() && v > 0.0);
    }
    r.check().unwrap();
}

/// Valid record text: `n` samples at `rate_hz`, with a few header variants.
fn valid_text(
    n: usize,
    rate_hz: f64,
    values: &[f64],
    with_force: bool,
    speed: Option<f64>,
) -> String {
    let mut text = String::from("# weldcheck-record v1\n");
    if let Some(v) = speed {
        text.push_str(&format!("# speed_kmh = {v}\n"));
    }
    text.push_str("time_s,aba_left,aba_right");
    text.push_str(if with_force {
        ",force_left_kn,position_km\n"
    } else {
        "\n"
    });
    for i in 0..n {
        let a = values[i % values.len()];
        text.push_str(&format!("{:.8},{a:.3},{:.3}", i as f64 / rate_hz, -a));
        if with_force {
            text.push_str(&format!(",{:.2},{}", 90.0 + a, i));
        }
        text.push('\n');
    }
    text
}

#[derive(Clone, Debug)]
enum Mutation {
    DeleteByte(usize),
    InsertByte(usize, u8),
    ReplaceByte(usize, u8),
    DuplicateLine(usize),
    DeleteLine(usize),
    SwapLines(usize, usize),
    ReplaceField(usize, usize, String),
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let interesting = prop::sample::select(vec![
        b',', b';', b'\t', b'"', b'\n', b'\r', b'#', b'=', b' ', b'-', b'.', b'e', b'0', b'9',
        0xef, 0xff, 0x00,
    ]);
    let field = prop::sample::select(vec![
        "",
        "NaN",
        "inf",
        "-inf",
        "1e999",
        "abc",
        "\"",
        "\"1\"",
        "0",
        "-0",
        "1e-320",
        "99999999999",
        "time_s",
        " ",
    ])
    .prop_map(String::from);
    prop_oneof![
        any::<usize>().prop_map(Mutation::DeleteByte),
        (any::<usize>(), interesting.clone()).prop_map(|(i, b)| Mutation::InsertByte(i, b)),
        (any::<usize>(), interesting).prop_map(|(i, b)| Mutation::ReplaceByte(i, b)),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        any::<usize>().prop_map(Mutation::DeleteLine),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        (any::<usize>(), any::<usize>(), field)
            .prop_map(|(l, f, s)| Mutation::ReplaceField(l, f, s)),
        any::<usize>().prop_map(Mutation::Truncate),
    ]
}

fn apply(bytes: &mut Vec<u8>, m: &Mutation) {
    let len = bytes.len().max(1);
    let split_lines = |bytes: &[u8]| -> Vec<Vec<u8>> {
        bytes.split(|&b| b == b'\n').map(<[u8]>::to_vec).collect()
    };
    let join = |lines: Vec<Vec<u8>>| lines.join(&b'\n');
    match m {
        Mutation::DeleteByte(i) if !bytes.is_empty() => {
            bytes.remove(i % bytes.len());
        }
        Mutation::InsertByte(i, b) => bytes.insert(i % (bytes.len() + 1), *b),
        Mutation::ReplaceByte(i, b) if !bytes.is_empty() => bytes[i % len] = *b,
        Mutation::DuplicateLine(i) => {
            let mut lines = split_lines(bytes);
            let i = i % lines.len();
            lines.insert(i, lines[i].clone());
            *bytes = join(lines);
        }
        Mutation::DeleteLine(i) => {
            let mut lines = split_lines(bytes);
            lines.remove(i % lines.len());
            *bytes = join(lines);
        }
        Mutation::SwapLines(a, b) => {
            let mut lines = split_lines(bytes);
            let n = lines.len();
            lines.swap(a % n, b % n);
            *bytes = join(lines);
        }
        Mutation::ReplaceField(l, f, s) => {
            let mut lines = split_lines(bytes);
            let n = lines.len();
            let line = &mut lines[l % n];
            let mut fields: Vec<Vec<u8>> = line.split(|&b| b == b',').map(<[u8]>::to_vec).collect();
            let k = f % fields.len();
            fields[k] = s.as_bytes().to_vec();
            *line = fields.join(&b',');
            *bytes = join(lines);
        }
        Mutation::Truncate(i) => bytes.truncate(i % len),
        _ => {}
    }
}

fn options() -> impl Strategy<Value = ReadOptions> {
    (
        prop::option::of(prop::sample::select(vec![
            Units::G,
            Units::MetresPerSecondSquared,
        ])),
        any::<bool>(),
        prop::option::of(prop::sample::select(vec![-1.0, 0.0, 67.0, 300.0, f64::NAN])),
        prop::option::of(0u64..5000),
    )
        .prop_map(|(units, flip_sign, speed_kmh, max_bytes)| ReadOptions {
            units,
            flip_sign,
            speed_kmh,
            max_bytes,
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_strings_never_panic(text in any::<String>(), opts in options()) {
        assert_sane(parse_record(&text, "fuzz.csv", &opts));
    }

    #[test]
    fn csv_like_strings_never_panic(text in "[ -~\t\r\n]{0,400}", prefix in "(# weldcheck-record v1\n)?(time_s,aba_left(,aba_right)?\n)?") {
        assert_sane(parse_record(&format!("{prefix}{text}"), "fuzz.csv", &ReadOptions::default()));
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..600), opts in options()) {
        assert_sane(parse_record_bytes(&bytes, "fuzz.csv", &opts));
    }

    #[test]
    fn mutated_records_never_panic(
        n in 60usize..140,
        rate in prop::sample::select(vec![1900.0, 2000.0, 25_000.0, 52_000.0]),
        values in prop::collection::vec(-500.0f64..500.0, 1..8),
        with_force in any::<bool>(),
        speed in prop::option::of(1.0f64..400.0),
        mutations in prop::collection::vec(mutation(), 1..5),
        opts in options(),
    ) {
        let mut bytes = valid_text(n, rate, &values, with_force, speed).into_bytes();
        for m in &mutations {
            apply(&mut bytes, m);
        }
        assert_sane(parse_record_bytes(&bytes, "fuzz.csv", &opts));
    }

    #[test]
    fn valid_records_read_and_round_trip(
        n in 64usize..300,
        rate in 1900.0f64..52_000.0,
        values in prop::collection::vec(-500.0f64..500.0, 1..8),
        with_force in any::<bool>(),
        speed in prop::option::of(1.0f64..400.0),
    ) {
        let n = n.max((weldcheck_record::MIN_DURATION_S * rate).ceil() as usize + 2);
        let text = valid_text(n, rate, &values, with_force, speed);
        let r = parse_record(&text, "ok.csv", &ReadOptions::default()).unwrap();
        assert_consistent(&r);
        prop_assert_eq!(r.len(), n);
        prop_assert_eq!(r.speed_kmh, speed);
        let written = record_to_string(&r);
        let back = parse_record(&written, "ok.csv", &ReadOptions::default()).unwrap();
        prop_assert_eq!(&back.metadata, &r.metadata);
        prop_assert_eq!(&back.aba_left, &r.aba_left, "3-decimal values survive 4-decimal writing");
        prop_assert_eq!(record_to_string(&back), written);
    }
}
