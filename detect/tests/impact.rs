//! The impact finder against signals with known impact times.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use weldcheck_detect::{ImpactOptions, find_impacts, passage_peaks, window_peaks};
use weldcheck_record::{ReadOptions, Record, Side, read_record};

fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    // Box–Muller.
    let u1: f64 = rng.gen_range(1e-12..1.0);
    let u2: f64 = rng.gen_range(0.0..1.0);
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

/// A noisy record with decaying 1.5 kHz bursts starting at `bursts` (s).
fn record(fs: f64, duration_s: f64, noise: f64, bursts: &[(f64, f64)], sides: [bool; 2], seed: u64) -> Record {
    let n = (duration_s * fs) as usize;
    let time: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut channel = |sign: f64| -> Vec<f64> {
        time.iter()
            .map(|&t| {
                let mut v = noise * gauss(&mut rng);
                for &(t0, amp) in bursts {
                    if t >= t0 {
                        let tau = t - t0;
                        v += sign * amp * (-tau / 0.002).exp() * (2.0 * std::f64::consts::PI * 1500.0 * tau).sin();
                    }
                }
                v
            })
            .collect()
    };
    let mut r = Record::new(time.clone());
    if sides[0] {
        r.aba_left = Some(channel(1.0));
    }
    if sides[1] {
        r.aba_right = Some(channel(-1.0));
    }
    r.speed_kmh = Some(300.0);
    r
}

#[test]
fn finds_bursts_at_known_times_at_every_rate() {
    for &fs in &[2000.0, 5000.0, 10_240.0, 25_600.0, 50_000.0] {
        let times = [0.1, 0.35, 0.62];
        let bursts: Vec<(f64, f64)> = times.iter().map(|&t| (t, 200.0)).collect();
        let r = record(fs, 0.8, 3.0, &bursts, [true, true], 1);
        let found = find_impacts(&r, &ImpactOptions::default()).unwrap();
        assert_eq!(found.len(), 3, "fs {fs}: {found:?}");
        for (imp, &t) in found.iter().zip(&times) {
            // The half-peak onset lies within the first half-period of the 1.5 kHz burst.
            assert!((imp.time_s - t).abs() < 1e-3, "fs {fs}: found {} for {t}", imp.time_s);
            let pos = imp.position_m.unwrap();
            assert!((pos - imp.time_s * 300.0 / 3.6).abs() < 1e-9);
            assert!(imp.start_s < imp.time_s && imp.end_s > imp.time_s);
            assert!(imp.score > 6.0);
        }
    }
}

#[test]
fn one_side_only_and_side_named() {
    let r = record(25_600.0, 0.2, 2.0, &[(0.05, 150.0)], [false, true], 2);
    let found = find_impacts(&r, &ImpactOptions::default()).unwrap();
    assert_eq!(found.len(), 1);
    assert_eq!(found[0].side, Some(Side::Right));
    assert!((found[0].time_s - 0.05).abs() < 1e-3);
    // Left loud, right quiet: left named.
    let mut r = record(25_600.0, 0.2, 2.0, &[(0.05, 150.0)], [true, true], 3);
    for v in r.aba_right.as_mut().unwrap() {
        *v *= 0.3;
    }
    assert_eq!(find_impacts(&r, &ImpactOptions::default()).unwrap()[0].side, Some(Side::Left));
}

#[test]
fn none_in_noise_or_smooth_signal() {
    for (seed, &fs) in [2000.0, 10_240.0, 25_600.0, 51_200.0].iter().enumerate() {
        let r = record(fs, 1.0, 5.0, &[], [true, true], 10 + seed as u64);
        let found = find_impacts(&r, &ImpactOptions::default()).unwrap();
        assert!(found.is_empty(), "fs {fs}: {found:?}");
    }
    // A slow sinusoid (bogie motion) plus offset is not an impact.
    let fs = 25_600.0;
    let mut r = Record::new((0..25_600).map(|i| i as f64 / fs).collect());
    r.aba_left = Some(r.time_s.iter().map(|t| 9.0 + 20.0 * (2.0 * std::f64::consts::PI * 3.0 * t).sin()).collect());
    assert!(find_impacts(&r, &ImpactOptions::default()).unwrap().is_empty());
}

#[test]
fn window_peaks_read_raw_extremes() {
    let fs = 25_600.0;
    let mut r = Record::new((0..2560).map(|i| i as f64 / fs).collect());
    let mut x = vec![0.0; 2560];
    x[1000] = 250.0;
    x[1003] = -180.0;
    x[2500] = 999.0; // outside the window
    // Read about the channel's median (a sensor's offset is not ABA): here 0.
    let mean = 0.0;
    r.aba_left = Some(x.clone());
    let imp = weldcheck_detect::Impact { time_s: r.time_s[1000], start_s: r.time_s[990], end_s: r.time_s[1100], position_m: None, side: None, score: 1.0 };
    let p = window_peaks(&r, &imp);
    assert!((p[0].unwrap().max_up - (250.0 - mean)).abs() < 1e-12, "{:?}", p[0]);
    assert!((p[0].unwrap().max_down - (180.0 + mean)).abs() < 1e-12, "{:?}", p[0]);
    assert!(p[1].is_none());
    // An offset of 1 g moves neither.
    r.aba_left = Some(x.iter().map(|v| v + 9.80665).collect());
    let q = window_peaks(&r, &imp);
    assert!((q[0].unwrap().max_up - p[0].unwrap().max_up).abs() < 1e-9 && (q[0].unwrap().max_down - p[0].unwrap().max_down).abs() < 1e-9, "{q:?}");
}

#[test]
fn passage_peaks_reach_the_landing_past_the_window() {
    let fs = 25_600.0;
    let mut r = Record::new((0..2560).map(|i| i as f64 / fs).collect());
    let mut x = vec![0.0; 2560];
    x[1000] = 250.0;
    x[1400] = 400.0; // 400 samples (15.6 ms) on: 0.52 m at 120 km/h, 1.04 m at 240
    x[2500] = 999.0; // past the passage
    let mean = 0.0; // the channel's median
    r.aba_left = Some(x);
    let imp = weldcheck_detect::Impact { time_s: r.time_s[1000], start_s: r.time_s[990], end_s: r.time_s[1100], position_m: None, side: None, score: 1.0 };
    let up = |p: [Option<weldcheck_detect::WindowPeaks>; 2]| p[0].unwrap().max_up + mean;
    assert_eq!(up(window_peaks(&r, &imp)), 250.0);
    assert_eq!(up(passage_peaks(&r, &imp, 1.0, 120.0)), 400.0);
    assert_eq!(up(passage_peaks(&r, &imp, 1.0, 240.0)), 250.0);
    // Never shorter than the impact's own window.
    assert_eq!(up(passage_peaks(&r, &imp, 0.0, 120.0)), 250.0);
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let r = Record::new(vec![0.0, 1.0]);
    let e = find_impacts(&r, &ImpactOptions::default()).unwrap_err().to_string();
    assert!(e.contains("no ABA"), "{e}");
    let mut r = Record::new((0..10).map(|i| i as f64).collect());
    r.aba_left = Some(vec![0.0; 10]);
    assert!(find_impacts(&r, &ImpactOptions::default()).unwrap_err().to_string().contains("too short"));
    let opts = ImpactOptions { window_ms: -1.0, ..Default::default() };
    let r = record(25_600.0, 0.1, 1.0, &[], [true, true], 4);
    assert!(find_impacts(&r, &opts).unwrap_err().to_string().contains("window_ms"));
}

#[test]
fn field_recordings_do_not_crash() {
    let dir = std::path::Path::new("/work/shared/field");
    if !dir.is_dir() {
        eprintln!("note: {} absent, field test skipped", dir.display());
        return;
    }
    let files = weldcheck_record::list_records(dir).unwrap().records;
    assert!(!files.is_empty());
    for f in files {
        let r = read_record(&f, &ReadOptions::default()).unwrap();
        let found = find_impacts(&r, &ImpactOptions::default()).unwrap();
        for imp in &found {
            assert!(imp.time_s >= r.time_s[0] && imp.time_s <= *r.time_s.last().unwrap());
            let _ = window_peaks(&r, imp);
        }
        eprintln!("{}: {} impacts", f.display(), found.len());
    }
}

/// A scanned event's features are cut at its own impact: with the scan's onset given, the
/// strongest impact near it, or the loudest moment there, not a louder neighbour's elsewhere
/// in the window (the window holds 1.8 m of track before the onset).
#[test]
fn features_cut_near_an_onset_take_its_impact_not_a_louder_neighbours() {
    use weldcheck_detect::{extract, extract_near};
    // 2.8 m at 300 km/h: a loud impact 0.17 m in and a weak one 1.8 m in (21.6 ms).
    let (loud, weak) = (0.002, 0.0216);
    let r = record(25_600.0, 0.0336, 3.0, &[(loud, 400.0), (weak, 100.0)], [true, true], 3);
    let opts = ImpactOptions::default();
    let whole = extract(&r, &opts).unwrap();
    assert!(whole.impact_found && (whole.impact.time_s - loud).abs() < 1e-3, "{:?}", whole.impact);
    let half_s = 0.3 / (300.0 / 3.6);
    let near = extract_near(&r, &opts, None, Some((weak - half_s, weak + half_s))).unwrap();
    assert!((near.impact.time_s - weak).abs() < 1e-3, "{:?}", near.impact);
    // Its features are the weak impact's: its peak amplitude is well below the loud one's.
    let peak = weldcheck_detect::feature_names().iter().position(|n| n.starts_with("left") && n.ends_with("p2p_n")).unwrap();
    assert!(near.values[peak] < 0.5 * whole.values[peak], "{} {}", near.values[peak], whole.values[peak]);
    // Between the two only noise and the loud one's tail: no impact there, the loudest moment
    // inside the range is taken (its onset sought within half the 1 ms envelope of it).
    let quiet = 0.012;
    let q = extract_near(&r, &opts, None, Some((quiet - half_s, quiet + half_s))).unwrap();
    assert!(!q.impact_found && (q.impact.time_s - quiet).abs() <= half_s + 0.5e-3, "{:?}", q.impact);
}
