//! `weldcheck detect` on one record: a one-second, two-channel 25.6 kHz record (a weld impact
//! in noise and roughness-like ringing) parsed from CSV text, its impact found, its features
//! extracted and judged by the shipped model. The model is parsed once, outside the timed loop,
//! as the CLI does once per process (its parse is timed on its own as `model_parse`).
//! `judge_phase_averaged` is the verdict's whole chain, δ averaged over sampling phases.

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use weldcheck_detect::{ImpactOptions, Model, extract_with, judge};
use weldcheck_record::{ReadOptions, Record, parse_record, record_to_string};

const MODEL: &str = include_str!("../../data/synthetic/classifier.json");

fn one_second_record() -> String {
    let fs = 25_600.0;
    let n = fs as usize;
    let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
    let sig = |side: f64| -> Vec<f64> {
        t.iter()
            .enumerate()
            .map(|(i, &ti)| {
                let tau = ti - 0.5;
                let ring = if tau < 0.0 { 0.0 } else { side * 300.0 * (-tau / 0.004).exp() * (2.0 * std::f64::consts::PI * 640.0 * tau).sin() };
                ring + 20.0 * (2.0 * std::f64::consts::PI * 140.0 * ti).sin() + 3.0 * ((i as f64 * 12.9898).sin() * 43_758.545).fract()
            })
            .collect()
    };
    let mut r = Record::new(t.clone());
    r.aba_left = Some(sig(1.0));
    r.aba_right = Some(sig(0.8));
    r.speed_kmh = Some(300.0);
    record_to_string(&r)
}

fn bench(c: &mut Criterion) {
    let text = one_second_record();
    let model = Model::from_json(MODEL, std::path::Path::new("classifier.json")).expect("shipped model");
    c.bench_function("detect_1s_2ch_25k6_parse_features_predict", |b| {
        b.iter(|| {
            let rec = parse_record(black_box(&text), "bench.csv", &ReadOptions::default()).expect("parses");
            let f = extract_with(&rec, &ImpactOptions::default(), model.matched_filters.as_ref()).expect("features");
            black_box(model.predict(&f.values))
        })
    });
    // The split: CSV parsing (the record crate) and detection on a parsed record.
    c.bench_function("parse_only", |b| b.iter(|| parse_record(black_box(&text), "bench.csv", &ReadOptions::default()).expect("parses")));
    let rec = parse_record(&text, "bench.csv", &ReadOptions::default()).expect("parses");
    c.bench_function("features_predict_only", |b| {
        b.iter(|| {
            let f = extract_with(black_box(&rec), &ImpactOptions::default(), model.matched_filters.as_ref()).expect("features");
            black_box(model.predict(&f.values))
        })
    });
    // The verdict's chain as `detect` runs it: the features and prediction, and δ and λ read
    // again on three copies delayed by fractions of a sample (`phase::PHASE_COPIES`).
    c.bench_function("judge_phase_averaged", |b| b.iter(|| judge(black_box(&rec), &model).expect("judged")));
    // A clip as the training records and a long record's event windows are: the solver's
    // single pass of a +0.3 mm weld at 300 km/h (1.8 m before it, 1.0 m after; 25.6 kHz).
    let mut p = weldcheck_solver::RunParams::default();
    p.left.weld_mm = 0.3;
    p.right.weld_mm = 0.3;
    let clip = weldcheck_solver::simulate(&p.validate().expect("valid")).expect("simulates").to_record();
    c.bench_function("judge_clip_2p8m_phase_averaged", |b| b.iter(|| judge(black_box(&clip), &model).expect("judged")));
    c.bench_function("model_parse", |b| b.iter(|| Model::from_json(black_box(MODEL), std::path::Path::new("m.json")).expect("parses")));
}

criterion_group!(benches, bench);
criterion_main!(benches);
