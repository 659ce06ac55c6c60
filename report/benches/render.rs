//! Rendering speed: a record report for a one-second, two-channel 25.6 kHz record with forces
//! (goal: under 200 ms, spectrum, spectrogram, drawing, PNG encoding and the write included),
//! and the parts on their own (analysis only, and a calibration report); a run map of a
//! 10-minute, 50 km record with 640 events (its envelope streamed into builders, and the
//! drawing).
//!
//! `cargo bench -p weldcheck-report`

use std::f64::consts::PI;
use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use weldcheck_report::spectrum::amplitude_spectrum;
use weldcheck_report::stft::{StftParams, spectrogram};
use weldcheck_assess::calibration::MasterLine;
use weldcheck_assess::fit::LineFit;
use weldcheck_assess::study::{FORCE_LIMIT_KN, REFERENCE_LAW};
use weldcheck_assess::assessment::Status;
use weldcheck_report::run_map::{DETAIL_PANELS, EnvelopeBuilder, status_rank};
use weldcheck_report::{
    EventDetail, EventRail, RailEnvelope, RunEvent, RunMap, draw_run_map, worst_events,
};
use weldcheck_report::{
    CalibrationReport, Caption, CriticalSpeedCurve, MasterLinePanel, PointSet, PredictionBand,
    RecordReport, render_calibration_report, render_record_report,
};

/// One second at 25.6 kHz, both rails, forces, a damped 600 Hz burst at 0.5 s on hiss.
fn record() -> RecordReport {
    let fs = 25_600.0;
    let time: Vec<f64> = (0..25_600).map(|i| i as f64 / fs).collect();
    let burst = |t: f64, a: f64| {
        if t < 0.5 {
            0.0
        } else {
            a * (-(t - 0.5) / 0.005).exp() * (2.0 * PI * 600.0 * (t - 0.5)).sin()
        }
    };
    let hiss = |i: usize| (((i * 7919 + 13) % 1009) as f64 / 1009.0 - 0.5) * 6.0;
    let series = |a: f64, offset: f64, k: usize| -> Vec<f64> {
        time.iter()
            .enumerate()
            .map(|(i, t)| offset + hiss(i + k) + burst(*t, a))
            .collect()
    };
    RecordReport {
        aba_left_ms2: Some(series(250.0, 0.0, 0)),
        aba_right_ms2: Some(series(70.0, 0.0, 3)),
        force_left_kn: Some(series(110.0, 70.0, 7)),
        force_right_kn: Some(series(30.0, 70.0, 11)),
        windows_s: vec![(0.49, 0.53)],
        aba_limit_ms2: Some(180.0),
        caption: Caption {
            title: "Benchmark record".into(),
            class: Some("one-sided convex".into()),
            side: Some("left".into()),
            confidence: Some(0.9),
            max_force_kn: Some(185.0),
            allowable_speed_kmh: Some(260.0),
            lines: vec!["A free text line for the caption.".into()],
        },
        ..RecordReport::new(fs, time, "")
    }
}

/// The first 717 samples (28 ms, the length of a simulated record) of [`record`], with the burst
/// moved to 21 ms: 2.5 ms spectrogram frames, a few hundred of them.
fn short_record() -> RecordReport {
    let mut r = record();
    let n = 717;
    let shift = 12_800 - 538; // sample of the burst (0.5 s) → sample 538 (21 ms)
    let cut = |v: &Option<Vec<f64>>| v.as_ref().map(|v| v[shift..shift + n].to_vec());
    r.time_s.truncate(n);
    r.aba_left_ms2 = cut(&r.aba_left_ms2);
    r.aba_right_ms2 = cut(&r.aba_right_ms2);
    r.force_left_kn = cut(&r.force_left_kn);
    r.force_right_kn = cut(&r.force_right_kn);
    r.windows_s = vec![(0.0205, 0.025)];
    r
}

fn calibration() -> CalibrationReport {
    let aba: Vec<f64> = (0..60).map(|i| 30.0 + 10.0 * i as f64).collect();
    let force: Vec<f64> = aba.iter().map(|a| 60.0 + 0.5 * a).collect();
    let fit = MasterLine::from_fit(&LineFit::fit(&aba, &force).unwrap(), FORCE_LIMIT_KN, 0.95);
    let line = fit.line();
    let band_x: Vec<f64> = (0..=50).map(|i| 13.0 * i as f64).collect();
    CalibrationReport {
        title: "Benchmark calibration".into(),
        lines: vec![],
        master_line: MasterLinePanel {
            upward: PointSet {
                force_kn: force,
                speed_kmh: (0..60).map(|i| 200.0 + 50.0 * (i % 5) as f64).collect(),
                aba_ms2: aba,
            },
            fit,
            band: Some(PredictionBand {
                lower_kn: band_x.iter().map(|x| line.predict(*x) - 10.0).collect(),
                upper_kn: band_x.iter().map(|x| line.predict(*x) + 10.0).collect(),
                aba_ms2: band_x,
            }),
            force_limit_kn: FORCE_LIMIT_KN,
            downward: None,
            this_record: Some((240.0, 180.0)),
            class_lines: vec![],
            spread: vec![],
        },
        critical_speed: CriticalSpeedCurve {
            points_mm_kmh: [0.1, 0.2, 0.3, 0.5]
                .iter()
                .map(|d| (*d, REFERENCE_LAW.speed_kmh(*d)))
                .collect(),
            fit: REFERENCE_LAW,
            reference: REFERENCE_LAW,
            this_record: None,
        },
    }
}

/// ±1 m/s² of deterministic hiss.
fn hiss(i: u64) -> f64 {
    ((i.wrapping_mul(7919).wrapping_add(13) % 1009) as f64 / 1009.0 - 0.5) * 2.0
}

/// The envelopes of `seconds` at 300 km/h and 25.6 kHz (10 minutes: 50 km, 15.4 million
/// samples per rail), an impact-sized sample every 78 m.
fn run_envelopes(seconds: f64) -> (RailEnvelope, RailEnvelope) {
    let (v, fs) = (300.0 / 3.6, 25_600.0);
    let n = (seconds * fs) as u64;
    let every = (78.0 / v * fs) as u64;
    let mut left = EnvelopeBuilder::default();
    let mut right = EnvelopeBuilder::default();
    for i in 0..n {
        let x = i as f64 / fs * v;
        let bump = if i % every == 0 { 250.0 } else { 0.0 };
        left.push(x, hiss(i) + bump).expect("finite, increasing");
        right.push(x, hiss(i + 7) - 0.3 * bump).expect("finite, increasing");
    }
    (left.finish(), right.finish())
}

fn run_map(left: RailEnvelope, right: RailEnvelope) -> RunMap {
    let statuses = [Some(Status::Exceeds), Some(Status::NotAssessable), None];
    let status = |k: usize| if k % 20 < 3 { statuses[k % 20] } else { Some(Status::Ok) };
    let events: Vec<RunEvent> = (0..640)
        .map(|k| {
            let x = 40.0 + 78.0 * k as f64;
            RunEvent {
                position_m: x,
                time_s: x / (300.0 / 3.6),
                rail: if k % 3 == 1 { EventRail::Both } else { EventRail::Left },
                status: status(k),
                rank: status_rank(status(k)),
                severity: Some(60.0 + (k % 37) as f64 * 4.0),
                label: "+0.30 mm convex L, 180 kN".into(),
                why: String::new(),
            }
        })
        .collect();
    let details = worst_events(&events, DETAIL_PANELS)
        .into_iter()
        .map(|i| {
            let t0 = events[i].time_s;
            let t: Vec<f64> = (0..1024).map(|k| t0 - 0.02 + k as f64 / 25_600.0).collect();
            let a: Vec<f64> = (0..1024u64).map(hiss).collect();
            EventDetail { event: i, time_s: t, aba_left_ms2: Some(a.clone()), aba_right_ms2: Some(a) }
        })
        .collect();
    RunMap {
        name: "bench_run.csv".into(),
        speed_kmh: 300.0,
        speed_assumed: false,
        left: Some(left),
        right: Some(right),
        events,
        details,
        notes: vec![],
    }
}

fn benches(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("weldcheck-report-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("bench folder");
    let data = record();

    c.bench_function("record_report_1s_2ch_25k6_forces", |b| {
        let path = dir.join("record.png");
        b.iter(|| render_record_report(black_box(&path), black_box(&data)).expect("render"))
    });
    let short = short_record();
    c.bench_function("record_report_28ms_2ch_25k6_forces", |b| {
        let path = dir.join("short.png");
        b.iter(|| render_record_report(black_box(&path), black_box(&short)).expect("render"))
    });
    c.bench_function("analysis_only_spectrum_and_stft_2ch", |b| {
        let aba = [
            data.aba_left_ms2.as_ref().unwrap(),
            data.aba_right_ms2.as_ref().unwrap(),
        ];
        let params = StftParams::for_signal(25_600, 25_600.0).unwrap();
        b.iter(|| {
            for a in aba {
                black_box(amplitude_spectrum(&a[12_544..13_568], 25_600.0));
                black_box(spectrogram(a, 25_600.0, params));
            }
        })
    });
    let cal = calibration();
    c.bench_function("calibration_report", |b| {
        let path = dir.join("calibration.png");
        b.iter(|| render_calibration_report(black_box(&path), black_box(&cal)).expect("render"))
    });
    let _ = std::fs::remove_dir_all(&dir);
}

fn run_map_benches(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("weldcheck-run-map-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("bench folder");
    // One minute (1.5 M samples per rail): the builder's cost per sample is the same for any
    // length, and a 10-minute iteration is too slow for criterion's sampling.
    c.bench_function("run_map_envelope_1min_2ch_25k6", |b| b.iter(|| black_box(run_envelopes(60.0))));
    let (left, right) = run_envelopes(600.0);
    let map = run_map(left, right);
    c.bench_function("run_map_50km_640_events_draw", |b| {
        let path = dir.join("run_map.png");
        b.iter(|| draw_run_map(black_box(&path), black_box(&map)).expect("render"))
    });
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group! {
    name = render;
    config = Criterion::default()
        .sample_size(20)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    targets = benches
}
criterion_group! {
    name = run_map_group;
    // Criterion 0.5's plotters back end panics drawing this group's density plots; the
    // figures are in the console output either way.
    config = Criterion::default()
        .sample_size(20)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4))
        .without_plots();
    targets = run_map_benches
}
criterion_main!(render, run_map_group);
