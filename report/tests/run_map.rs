//! Run maps rendered to PNG files and decoded: sizes, marks in their status colours, the
//! envelope of long records, atomic writes and errors.

use std::fs;
use std::path::Path;

use image::RgbImage;
use weldcheck_assess::assessment::Status;
use weldcheck_report::run_map::{DEFAULT_ENVELOPE_BINS, DETAIL_PANELS, EnvelopeBuilder, status_rank};
use weldcheck_report::{
    EventDetail, EventRail, RailEnvelope, Rect, ReportError, RunEvent, RunMap, draw_run_map,
    worst_events,
};

mod common;
use common::{decode, scratch};

/// The status colours of `style.rs`, as drawn (markers are filled in them exactly).
const RED: [u8; 3] = [200, 0, 0];
const GREEN: [u8; 3] = [0, 150, 100];
/// The left rail's trace colour.
const LEFT_BLUE: [u8; 3] = [0, 90, 181];

/// The pixels of `rect` in exactly `colour`, as (x, y).
fn pixels_of(img: &RgbImage, rect: Rect, colour: [u8; 3]) -> Vec<(u32, u32)> {
    let mut out = Vec::new();
    for y in rect.y..rect.bottom().min(img.height()) {
        for x in rect.x..rect.right().min(img.width()) {
            if img.get_pixel(x, y).0 == colour {
                out.push((x, y));
            }
        }
    }
    out
}

fn inked(img: &RgbImage, rect: Rect) -> usize {
    let mut n = 0;
    for y in rect.y..rect.bottom() {
        for x in rect.x..rect.right() {
            if img.get_pixel(x, y).0.iter().any(|c| *c < 200) {
                n += 1;
            }
        }
    }
    n
}

fn names_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// ±1 m/s² of deterministic hiss.
fn hiss(i: u64) -> f64 {
    ((i.wrapping_mul(7919).wrapping_add(13) % 1009) as f64 / 1009.0 - 0.5) * 2.0
}

/// A damped impact of `peak` m/s² starting at `at_s`.
fn impact(t: f64, at_s: f64, peak: f64) -> f64 {
    if t < at_s {
        0.0
    } else {
        let u = t - at_s;
        peak * (-u / 0.004).exp() * (2.0 * std::f64::consts::PI * 600.0 * u).sin()
    }
}

/// A run of `length_m` at `speed_kmh`, sampled at `rate_hz`, both rails streamed into
/// envelope builders, with an impact on the left rail at each event's time.
struct Run {
    map: RunMap,
}

fn run(length_m: f64, speed_kmh: f64, rate_hz: f64, events: Vec<RunEvent>) -> Run {
    let v = speed_kmh / 3.6;
    let n = (length_m / v * rate_hz) as u64;
    let mut left = EnvelopeBuilder::default();
    let mut right = EnvelopeBuilder::default();
    // Events in time order, so each sample looks at the nearest ones only.
    let mut times: Vec<f64> = events.iter().map(|e| e.time_s).collect();
    times.sort_by(f64::total_cmp);
    let mut next = 0;
    for i in 0..n {
        let t = i as f64 / rate_hz;
        while next < times.len() && times[next] + 0.05 < t {
            next += 1;
        }
        let bump: f64 = times[next..]
            .iter()
            .take_while(|&&at| at <= t)
            .map(|&at| impact(t, at, 300.0))
            .sum();
        left.push(t * v, hiss(i) + bump).unwrap();
        right.push(t * v, hiss(i + 7) + 0.3 * bump).unwrap();
    }
    Run {
        map: RunMap {
            name: "test_run.csv".into(),
            speed_kmh,
            speed_assumed: false,
            left: Some(left.finish()),
            right: Some(right.finish()),
            events,
            details: Vec::new(),
            notes: vec!["a synthetic run".into()],
        },
    }
}

fn event(position_m: f64, speed_kmh: f64, status: Option<Status>, force_kn: f64) -> RunEvent {
    RunEvent {
        position_m,
        time_s: position_m / (speed_kmh / 3.6),
        rail: EventRail::Left,
        status,
        rank: status_rank(status),
        severity: Some(force_kn),
        label: format!("+0.30 mm convex L, {force_kn:.0} kN"),
        why: String::new(),
    }
}

/// Detail windows of ±15 ms for the worst events, cut from a regenerated stretch.
fn details_for(map: &RunMap, rate_hz: f64) -> Vec<EventDetail> {
    worst_events(&map.events, DETAIL_PANELS)
        .into_iter()
        .map(|i| {
            let e = &map.events[i];
            let t: Vec<f64> = (0..768)
                .map(|k| e.time_s - 0.015 + k as f64 / rate_hz)
                .collect();
            let l: Vec<f64> = t
                .iter()
                .enumerate()
                .map(|(k, t)| hiss(k as u64) + impact(*t, e.time_s, 300.0))
                .collect();
            let r: Vec<f64> = t
                .iter()
                .enumerate()
                .map(|(k, t)| hiss(k as u64 + 3) + 0.3 * impact(*t, e.time_s, 300.0))
                .collect();
            EventDetail::cut(i, e.time_s, 0.015, &t, Some(&l), Some(&r))
        })
        .collect()
}

#[test]
fn no_events_draws_the_envelope_and_says_so() {
    let tmp = scratch("none");
    let dir = tmp.path();
    let path = dir.join("map.png");
    let r = run(500.0, 300.0, 25_600.0, Vec::new());
    draw_run_map(&path, &r.map).unwrap();
    let img = decode(&path);
    let layout = r.map.layout();
    assert_eq!(img.dimensions(), (layout.width, layout.height));
    assert_eq!(layout.details.len(), 1, "one note instead of detail panels");
    assert!(inked(&img, layout.overview) > 5_000);
    assert!(inked(&img, layout.details[0]) > 200, "the note is drawn");
    // No event: nothing in a status colour on the map (the legend keeps its key).
    assert!(pixels_of(&img, layout.overview, RED).is_empty());
    assert!(pixels_of(&img, layout.overview, GREEN).is_empty());
    assert!(!pixels_of(&img, layout.legend, RED).is_empty());
    assert_eq!(names_in(&dir), vec!["map.png"]);
}

#[test]
fn one_exceeding_event_is_marked_at_its_place_and_detailed() {
    let tmp = scratch("one");
    let dir = tmp.path();
    let path = dir.join("map.png");
    let mut r = run(
        500.0,
        300.0,
        25_600.0,
        vec![event(250.0, 300.0, Some(Status::Exceeds), 210.0)],
    );
    r.map.details = details_for(&r.map, 25_600.0);
    assert_eq!(r.map.details.len(), 1);
    draw_run_map(&path, &r.map).unwrap();
    let img = decode(&path);
    let layout = r.map.layout();
    assert_eq!(img.dimensions(), (layout.width, layout.height));
    assert_eq!(layout.details.len(), 1);
    // The red marks (marker, label frame) sit over the middle of the plot, where 250 m of
    // 500 m is: the plot spans the overview less the y-axis room on the left.
    let red = pixels_of(&img, layout.overview, RED);
    assert!(red.len() > 100, "{} red pixels", red.len());
    let mean_x = red.iter().map(|p| p.0 as f64).sum::<f64>() / red.len() as f64;
    let plot = (
        layout.overview.x as f64 + 96.0,
        layout.overview.right() as f64 - 24.0,
    );
    let expected = 0.5 * (plot.0 + plot.1);
    assert!(
        (mean_x - expected).abs() < 20.0,
        "red marks at x {mean_x}, expected about {expected}"
    );
    // The detail panel is framed in red.
    assert!(pixels_of(&img, layout.details[0], RED).len() > 2 * layout.details[0].width as usize);
    assert_eq!(names_in(&dir), vec!["map.png"]);
}

#[test]
fn many_events_on_a_ten_minute_record_in_bounded_memory() {
    // 10 minutes at 300 km/h (50 km) at 25.6 kHz: 15.4 million samples per rail, streamed.
    let speed = 300.0;
    let length = 50_000.0;
    let events: Vec<RunEvent> = (0..640)
        .map(|k| {
            let status = match k % 40 {
                0 => Some(Status::Exceeds),
                7 => Some(Status::NotAssessable),
                13 => None,
                _ => Some(Status::Ok),
            };
            let mut e = event(
                40.0 + 78.0 * k as f64,
                speed,
                status,
                60.0 + (k % 37) as f64 * 4.0,
            );
            if k % 3 == 1 {
                e.rail = EventRail::Both;
            }
            e
        })
        .collect();
    let mut r = run(length, speed, 25_600.0, events);
    for env in [&r.map.left, &r.map.right].into_iter().flatten() {
        assert!(env.len() <= DEFAULT_ENVELOPE_BINS, "{} bins", env.len());
        assert!(env.len() > DEFAULT_ENVELOPE_BINS / 2);
    }
    r.map.details = details_for(&r.map, 25_600.0);
    assert_eq!(r.map.details.len(), DETAIL_PANELS);
    let tmp = scratch("many");
    let dir = tmp.path();
    let path = dir.join("map.png");
    draw_run_map(&path, &r.map).unwrap();
    let img = decode(&path);
    let layout = r.map.layout();
    assert_eq!(img.dimensions(), (layout.width, layout.height));
    assert_eq!(layout.details.len(), DETAIL_PANELS);
    // Green (ok) and red (exceeds) markers on the map; every detail panel framed in red (the
    // worst four of 16 exceeding events).
    assert!(pixels_of(&img, layout.overview, GREEN).len() > 500);
    assert!(pixels_of(&img, layout.overview, RED).len() > 300);
    for rect in &layout.details {
        assert!(pixels_of(&img, *rect, RED).len() > 2 * rect.width as usize);
    }
    assert_eq!(names_in(&dir), vec!["map.png"]);
}

#[test]
fn a_full_rate_envelope_is_folded_and_its_spike_survives() {
    // 2 million samples given as they are, one spike of 1000 m/s² at 600 m of 1000 m.
    let n = 2_000_000usize;
    let x: Vec<f64> = (0..n).map(|i| i as f64 * 1000.0 / n as f64).collect();
    let mut y: Vec<f64> = (0..n as u64).map(hiss).collect();
    y[1_200_000] = 1000.0;
    let map = RunMap {
        name: "full_rate.csv".into(),
        speed_kmh: 200.0,
        speed_assumed: false,
        left: Some(RailEnvelope::from_samples(x, y)),
        right: None,
        events: Vec::new(),
        details: Vec::new(),
        notes: Vec::new(),
    };
    let tmp = scratch("full");
    let dir = tmp.path();
    let path = dir.join("map.png");
    draw_run_map(&path, &map).unwrap();
    let img = decode(&path);
    let layout = map.layout();
    // Left-rail pixels right of the lane title: the hiss is a thin band about zero, the spike
    // a line reaching far above it, at 60 % of the plot's width.
    let trace: Vec<(u32, u32)> = pixels_of(&img, layout.overview, LEFT_BLUE)
        .into_iter()
        .filter(|p| p.0 > layout.overview.x + 250)
        .collect();
    let (top, bottom) = trace
        .iter()
        .fold((u32::MAX, 0), |(t, b), p| (t.min(p.1), b.max(p.1)));
    assert!(bottom - top > 60, "trace spans {top}–{bottom}");
    let spike_x = trace.iter().find(|p| p.1 == top).unwrap().0 as f64;
    let plot = (
        layout.overview.x as f64 + 96.0,
        layout.overview.right() as f64 - 24.0,
    );
    let expected = plot.0 + 0.6 * (plot.1 - plot.0);
    assert!(
        (spike_x - expected).abs() < 12.0,
        "spike at x {spike_x}, expected about {expected}"
    );
}

#[test]
fn an_earlier_png_is_replaced_whole() {
    let tmp = scratch("replace");
    let dir = tmp.path();
    let path = dir.join("map.png");
    fs::write(&path, b"old").unwrap();
    let r = run(
        100.0,
        200.0,
        10_000.0,
        vec![event(50.0, 200.0, Some(Status::Ok), 90.0)],
    );
    draw_run_map(&path, &r.map).unwrap();
    assert_eq!(decode(&path).width(), 1600);
    assert_eq!(names_in(&dir), vec!["map.png"]);
    // A refused map leaves the earlier PNG as it was.
    let before = fs::read(&path).unwrap();
    let mut bad = r.map.clone();
    bad.speed_kmh = 0.0;
    assert!(draw_run_map(&path, &bad).is_err());
    assert_eq!(fs::read(&path).unwrap(), before);
    assert_eq!(names_in(&dir), vec!["map.png"]);
}

#[test]
fn a_bad_path_is_a_one_line_error_naming_it() {
    let r = run(100.0, 200.0, 10_000.0, Vec::new());
    let path = Path::new("/nonexistent-weldcheck-folder/maps/run.png");
    let err = draw_run_map(path, &r.map).unwrap_err();
    assert!(matches!(err, ReportError::Write { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(
        msg.starts_with("/nonexistent-weldcheck-folder/maps/run.png: cannot write the PNG"),
        "{msg}"
    );
    assert!(!msg.contains('\n'));
    // A folder where the file should be.
    let tmp = scratch("dirpath");
    let dir = tmp.path();
    let err = draw_run_map(&dir, &r.map).unwrap_err();
    assert!(
        err.to_string().starts_with(&dir.display().to_string()),
        "{err}"
    );
}

#[test]
fn bad_input_names_the_field() {
    let tmp = scratch("bad");
    let dir = tmp.path();
    let path = dir.join("map.png");
    let good = run(
        100.0,
        200.0,
        10_000.0,
        vec![event(50.0, 200.0, Some(Status::Ok), 90.0)],
    )
    .map;
    let msg = |m: &RunMap| draw_run_map(&path, m).unwrap_err().to_string();

    let mut m = good.clone();
    m.left.as_mut().unwrap().max_ms2[3] = f64::NAN;
    let e = draw_run_map(&path, &m).unwrap_err();
    assert!(
        matches!(&e, ReportError::NonFinite { field, index: 3, .. } if field == "left.max_ms2"),
        "{e:?}"
    );

    let mut m = good.clone();
    m.right.as_mut().unwrap().min_ms2[0] = 1e9;
    assert!(
        msg(&m).contains("right.min_ms2[0] = 1000000000 is above right.max_ms2[0]"),
        "{}",
        msg(&m)
    );

    let mut m = good.clone();
    m.left.as_mut().unwrap().position_m.swap(1, 2);
    assert!(
        msg(&m).contains("left.position_m must increase"),
        "{}",
        msg(&m)
    );

    let mut m = good.clone();
    m.left.as_mut().unwrap().min_ms2.pop();
    assert!(matches!(
        draw_run_map(&path, &m).unwrap_err(),
        ReportError::LengthMismatch { .. }
    ));

    let mut m = good.clone();
    m.left = None;
    m.right = None;
    assert!(matches!(
        draw_run_map(&path, &m).unwrap_err(),
        ReportError::Empty { .. }
    ));

    let mut m = good.clone();
    m.speed_kmh = -5.0;
    assert!(msg(&m).contains("speed_kmh is -5 km/h"), "{}", msg(&m));

    let mut m = good.clone();
    m.events[0].position_m = f64::INFINITY;
    assert!(
        msg(&m).contains("events[0].position_m[0] is inf"),
        "{}",
        msg(&m)
    );

    let detail = |event| EventDetail {
        event,
        time_s: vec![0.0, 0.001],
        aba_left_ms2: Some(vec![0.0, 1.0]),
        aba_right_ms2: None,
    };
    let mut m = good.clone();
    m.details = vec![detail(1)];
    assert!(
        msg(&m).contains("details[0].event is 1, but the run has 1 events"),
        "{}",
        msg(&m)
    );
    let mut m = good.clone();
    m.details = vec![detail(0), detail(0)];
    assert!(
        msg(&m).contains("details[1] is a second window for event 0"),
        "{}",
        msg(&m)
    );
    let mut m = good.clone();
    m.details = vec![detail(0); DETAIL_PANELS + 1];
    assert!(
        msg(&m).contains("details holds 5 windows, expected at most 4"),
        "{}",
        msg(&m)
    );
    let mut m = good.clone();
    m.details = vec![EventDetail {
        aba_left_ms2: Some(vec![0.0]),
        ..detail(0)
    }];
    assert!(
        msg(&m).contains("details[0].aba_left_ms2 has 1 values, expected 2"),
        "{}",
        msg(&m)
    );

    // Nothing was written by any refused map.
    assert!(names_in(&dir).is_empty());
}
