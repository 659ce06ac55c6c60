//! Tests of the matched filters: the track grid, the covariance estimate, a fit on synthetic
//! welds and the joint fit.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use weldcheck_record::Record;

use super::fit::{Moments, ledoit_wolf};
use super::*;
use crate::features::vector::FeatureGroup;

fn record(fs: f64, speed: f64, left: impl Fn(f64) -> f64, right: impl Fn(f64) -> f64, seconds: f64) -> Record {
    let n = (seconds * fs) as usize;
    let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
    let mut rec = Record::new(t.clone());
    rec.aba_left = Some(t.iter().map(|&x| left(x)).collect());
    rec.aba_right = Some(t.iter().map(|&x| right(x)).collect());
    rec.speed_kmh = Some(speed);
    rec
}

#[test]
fn trace_is_on_the_track_grid_and_scaled_to_its_level() {
    // 300 km/h for 40 ms: 3.33 m of track, less 0.1 m at each end.
    let rec = record(25_600.0, 300.0, |t| (std::f64::consts::TAU * 400.0 * t).sin(), |t| 5.0 * (std::f64::consts::TAU * 400.0 * t).sin(), 0.04);
    let tr = trace(&rec, Some(300.0), None).expect("trace");
    let expected = ((0.04 - 1.0 / 25_600.0) * 300.0 / 3.6 - 0.2) / GRID_STEP_M;
    assert!((tr.sides[0].len() as f64 - expected.floor() - 1.0).abs() < 1.0, "{} {expected}", tr.sides[0].len());
    // Both sides in one unit, the levels' geometric mean: the 5× right channel reads 5×.
    let rms = |v: &[f64]| (v.iter().map(|a| a * a).sum::<f64>() / v.len() as f64).sqrt();
    assert!((rms(&tr.sides[1]) / rms(&tr.sides[0]) - 5.0).abs() < 1e-6);
    assert!((tr.level_mps2[1] / tr.level_mps2[0] - 5.0).abs() < 1e-6);
    // A 400 Hz tone at 83.3 m/s is a 0.208 m wave on the grid: zero crossings 0.104 m apart.
    let s = &tr.sides[0][20..tr.sides[0].len() - 20];
    let crossings = s.windows(2).filter(|w| w[0] * w[1] < 0.0).count() as f64;
    let span = s.len() as f64 * GRID_STEP_M;
    assert!((span / crossings - 0.104).abs() < 0.01, "{}", span / crossings);
    // Without a speed or ABA, no trace.
    assert!(trace(&rec, None, None).is_none());
    assert!(trace(&Record::new(rec.time_s.clone()), Some(300.0), None).is_none());
    // One channel: its box alone, in its own level's unit (the two-channel trace's left box
    // times the geometric mean over the left level, √5).
    let mut one = Record::new(rec.time_s.clone());
    one.aba_left = rec.aba_left.clone();
    let alone = trace(&one, Some(300.0), None).expect("one-channel trace");
    assert_eq!(alone.channels(), [true, false]);
    assert!(alone.sides[1].is_empty() && alone.level_mps2[1].is_nan() && alone.level() == alone.level_mps2[0]);
    assert_eq!(alone.len(), tr.len());
    let ratio = tr.sides[0][50] * 5f64.sqrt() / alone.sides[0][50];
    assert!((ratio - 1.0).abs() < 1e-9, "{ratio}");
    // Around a point, only the stretch the scan needs: a 3.33 m record is read whole, the
    // same trace; of a long one 2 × 3.1 m.
    let part = trace(&rec, Some(300.0), Some(1.0)).expect("trace");
    assert!(part.start_m == tr.start_m && part.sides == tr.sides);
    let long = record(25_600.0, 300.0, |t| (std::f64::consts::TAU * 400.0 * t).sin(), |t| (std::f64::consts::TAU * 400.0 * t).cos(), 0.5);
    let part = trace(&long, Some(300.0), Some(20.0)).expect("trace");
    assert!((part.start_m - (20.0 - SEGMENT_M + EDGE_M)).abs() < 0.02, "{}", part.start_m);
    assert!(((part.sides[0].len() as f64) * GRID_STEP_M - (2.0 * SEGMENT_M - 2.0 * EDGE_M)).abs() < 0.03);
}

#[test]
fn ledoit_wolf_shrinks_little_with_many_samples_and_fully_for_white_noise_of_equal_variance() {
    let p = 6;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut gauss = || {
        let mut v = [0.0];
        crate::synth::add_noise(&mut v, 1.0, &mut rng);
        v[0]
    };
    // Strongly correlated data: a common factor in every coordinate.
    let mut m = Moments::new(p);
    let rows: Vec<Vec<f64>> = (0..5000)
        .map(|_| {
            let c = gauss();
            (0..p).map(|_| 3.0 * c + 0.3 * gauss()).collect()
        })
        .collect();
    rows.iter().for_each(|r| m.add(r));
    let mean: Vec<f64> = m.sum.iter().map(|s| s / m.n as f64).collect();
    m.fourth = rows.iter().map(|r| r.iter().zip(&mean).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().powi(2)).sum();
    let (c, s) = ledoit_wolf(&m);
    assert!(s < 0.01, "{s}");
    assert!((c[(0, 1)] - 9.0).abs() < 0.6, "{}", c[(0, 1)]);
    // White noise of unit variance: the truth is m·I, so the shrinkage is large.
    let mut w = Moments::new(p);
    let rows: Vec<Vec<f64>> = (0..200).map(|_| (0..p).map(|_| gauss()).collect()).collect();
    rows.iter().for_each(|r| w.add(r));
    let mean: Vec<f64> = w.sum.iter().map(|s| s / w.n as f64).collect();
    w.fourth = rows.iter().map(|r| r.iter().zip(&mean).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().powi(2)).sum();
    let (_, s) = ledoit_wolf(&w);
    assert!(s > 0.5, "{s}");
}

/// Draws of `n` samples of unit-variance white noise, from a generator seeded by `seed`.
fn white_noise(seed: u64, n: usize) -> impl FnMut() -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    move || {
        let mut v = vec![0.0; n];
        crate::synth::add_noise(&mut v, 1.0, &mut rng);
        v
    }
}

/// A weld response (a 2.5 ms burst on the weld side, half as much and inverted on the
/// other) in white background: the fitted filter finds it, of the right sign, where it is.
#[test]
fn a_fitted_filter_finds_a_burst_below_the_background_level() {
    let (fs, speed) = (12_800.0, 300.0);
    let v = speed / 3.6;
    let seconds = 0.036; // 3 m of track
    let weld_t = 0.018;
    let mut noise = white_noise(3, (seconds * fs) as usize);
    let burst = |t: f64, amp: f64| amp * (-((t - weld_t) / 0.0012).powi(2)).exp() * (std::f64::consts::TAU * 700.0 * t).sin();
    let make = |delta: [f64; 2], nl: Vec<f64>, nr: Vec<f64>| {
        let t: Vec<f64> = (0..nl.len()).map(|i| i as f64 / fs).collect();
        let l: Vec<f64> = t.iter().zip(&nl).map(|(&t, n)| n + burst(t, delta[0]) - 0.5 * burst(t, delta[1])).collect();
        let r: Vec<f64> = t.iter().zip(&nr).map(|(&t, n)| n + burst(t, delta[1]) - 0.5 * burst(t, delta[0])).collect();
        let mut rec = Record::new(t);
        rec.aba_left = Some(l);
        rec.aba_right = Some(r);
        trace(&rec, Some(speed), None).expect("trace")
    };
    let mut traces = Vec::new();
    for k in 0..300 {
        // Training welds of 2 (the response per mm is the burst's): a template averaged
        // over n noisy welds has ‖μ̂‖² ≈ ‖μ‖² + p/n in whitened units, so the height it
        // reads is low by about p/(n‖μ‖²): 14 % for welds of 1 here, 4 % for 2, and
        // negligible for a bank fitted on hundreds of welds a filter.
        let delta = match k % 3 {
            0 => [0.0, 0.0],
            1 => [2.0, 0.0],
            _ => [0.0, 2.0],
        };
        traces.push((make(delta, noise(), noise()), delta));
    }
    let examples: Vec<Example> = traces
        .iter()
        .map(|(tr, d)| Example { trace: tr, speed_kmh: speed, delta_mm: *d, lambda_m: [0.1, 0.1], weld_m: Some(weld_t * v) })
        .collect();
    let bank = FilterBank::fit(&examples).expect("fit");
    assert!(bank.check().is_ok());
    // Convex only (no concave training welds), one length band, one speed band.
    assert_eq!(bank.two_box.filters.len(), 1);
    assert!(bank.two_box.filters[0].convex && bank.two_box.filters[0].welds == 200);
    // A burst half the noise's peak level (1.5 σ against about 3 σ) on the right rail,
    // 0.3 m from where the impact was said to be: found there.
    let tr = make([0.0, 1.5], noise(), noise());
    let m = bank.features(&tr, speed, weld_t * v - 0.3).expect("features");
    assert!(m.side[1].mf_convex_z > 4.0, "{:?}", m);
    assert!(m.side[1].mf_convex_z > m.side[0].mf_convex_z + 2.0, "{:?}", m);
    assert!((m.from_impact_m - 0.3).abs() < 0.03, "{}", m.from_impact_m);
    assert!(m.side[0].mf_concave_z.is_nan() && m.side[1].mf_concave_z.is_nan());
    // The right rail's convex filters peak there too, as strongly as the features say; the
    // sign without filters has no peak.
    let right_convex = m.strongest[1][0];
    assert!((right_convex.from_impact_m - 0.3).abs() < 0.03 && right_convex.z == m.side[1].mf_convex_z, "{right_convex:?}");
    assert!(m.strongest[1][1].z.is_nan() && m.strongest[0][1].z.is_nan(), "{:?}", m.strongest);
    // The left box moves too, the other way: at the event the left filter reads the right
    // weld's response negatively; with it taken out, what is left on the left is
    // background, while the right keeps most of its own (ρ is near −0.8 here, √(1 − ρ²) near 0.6).
    let strong_trace = make([0.0, 3.0], noise(), noise());
    let strong = bank.features(&strong_trace, speed, weld_t * v).expect("features");
    assert!(strong.side[0].mf_convex_at_event < -4.0, "{strong:?}");
    assert!(strong.side[0].mf_convex_partial.abs() < 3.0, "{strong:?}");
    assert!(strong.side[1].mf_convex_partial > 4.0 && strong.side[1].mf_convex_partial < strong.side[1].mf_convex_at_event, "{strong:?}");
    // With one filter a band the joint fit is that same removal; the height it reads is
    // the burst's on average (one record's is noisy: the joint fit pays 1/√(1 − ρ²)).
    assert!((strong.side[0].mf_convex_joint - strong.side[0].mf_convex_partial).abs() < 1e-9 * strong.side[0].mf_convex_partial.abs(), "{strong:?}");
    let mean_height = (0..20).map(|_| bank.features(&make([0.0, 3.0], noise(), noise()), speed, weld_t * v).expect("features").side[1].mf_height_mm).sum::<f64>() / 20.0;
    assert!((mean_height / 3.0 - 1.0).abs() < 0.1, "{mean_height}");
    // The wheelset is symmetric: the same record with the boxes swapped reads swapped.
    let swapped = Trace {
        start_m: strong_trace.start_m,
        sides: [strong_trace.sides[1].clone(), strong_trace.sides[0].clone()],
        level_mps2: [strong_trace.level_mps2[1], strong_trace.level_mps2[0]],
    };
    let back = bank.features(&swapped, speed, weld_t * v).expect("features");
    let bits = |a: &MatchedSide| a.values().into_iter().map(f64::to_bits).collect::<Vec<_>>();
    assert_eq!(bits(&back.side[0]), bits(&strong.side[1]));
    assert_eq!(bits(&back.side[1]), bits(&strong.side[0]));
    assert_eq!(back.from_impact_m, strong.from_impact_m);
    // Background alone: of the order of the scan's extreme of unit-variance noise.
    let quiet = bank.features(&make([0.0, 0.0], noise(), noise()), speed, weld_t * v).expect("features");
    assert!(quiet.side[1].mf_convex_z < 4.0, "{:?}", quiet);
}

/// The one-box filters, fitted on each box of two-channel records, read a one-channel record
/// on the box it has: a burst below the background level is found where it is, its height read
/// without bias, and the side without ABA has no features. A bank made before them (none)
/// reads nothing on one channel.
#[test]
fn one_box_filters_read_a_one_channel_record_on_its_box() {
    let (fs, speed) = (12_800.0, 300.0);
    let v = speed / 3.6;
    let (seconds, weld_t) = (0.036, 0.018);
    let mut noise = white_noise(11, (seconds * fs) as usize);
    let burst = |t: f64, amp: f64| amp * (-((t - weld_t) / 0.0012).powi(2)).exp() * (std::f64::consts::TAU * 700.0 * t).sin();
    // `keep`: the channels the record has.
    let make = |delta: [f64; 2], nl: Vec<f64>, nr: Vec<f64>, keep: [bool; 2]| {
        let t: Vec<f64> = (0..nl.len()).map(|i| i as f64 / fs).collect();
        let l: Vec<f64> = t.iter().zip(&nl).map(|(&t, n)| n + burst(t, delta[0]) - 0.5 * burst(t, delta[1])).collect();
        let r: Vec<f64> = t.iter().zip(&nr).map(|(&t, n)| n + burst(t, delta[1]) - 0.5 * burst(t, delta[0])).collect();
        let mut rec = Record::new(t);
        rec.aba_left = keep[0].then_some(l);
        rec.aba_right = keep[1].then_some(r);
        trace(&rec, Some(speed), None).expect("trace")
    };
    let traces: Vec<_> = (0..300)
        .map(|k| {
            let delta = [[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]][k % 3];
            (make(delta, noise(), noise(), [true, true]), delta)
        })
        .collect();
    let examples: Vec<Example> = traces
        .iter()
        .map(|(tr, d)| Example { trace: tr, speed_kmh: speed, delta_mm: *d, lambda_m: [0.1, 0.1], weld_m: Some(weld_t * v) })
        .collect();
    let bank = FilterBank::fit(&examples).expect("fit");
    assert!(bank.check().is_ok());
    let one = bank.one_box.as_ref().expect("one-box filters");
    // Both rails' welds make the one filter (a box is a box), over one box's window.
    assert_eq!(one.filters.len(), 1);
    assert!(one.filters[0].welds == 200 && one.filters[0].weights.len() == window_len() && one.filters[0].cross_rail.is_empty());
    // Both sides of the 100 smooth records' 4 stretches.
    assert_eq!(one.background_windows.iter().sum::<usize>(), 800);
    // A right-only record, a burst below the noise's peak (2 against about 3 σ) 0.3 m from the
    // impact said (one box has less to go on than two: the other box's answer is missing).
    let m = bank.features(&make([0.0, 2.0], noise(), noise(), [false, true]), speed, weld_t * v - 0.3).expect("features");
    assert!(m.side[1].mf_convex_z > 4.0, "{m:?}");
    assert!((m.from_impact_m - 0.3).abs() < 0.03, "{}", m.from_impact_m);
    assert!(m.side[0].values().iter().all(|v| v.is_nan()), "{m:?}");
    assert!((m.strongest[1][0].from_impact_m - 0.3).abs() < 0.03 && m.strongest[0][0].z.is_nan(), "{:?}", m.strongest);
    // Nothing to take out: the partial and joint responses are those at the event.
    assert!(m.side[1].mf_convex_partial == m.side[1].mf_convex_at_event && m.side[1].mf_convex_joint == m.side[1].mf_convex_at_event);
    let mean_height = (0..20)
        .map(|_| bank.features(&make([3.0, 0.0], noise(), noise(), [true, false]), speed, weld_t * v).expect("features").side[0].mf_height_mm)
        .sum::<f64>()
        / 20.0;
    assert!((mean_height / 3.0 - 1.0).abs() < 0.1, "{mean_height}");
    let quiet = bank.features(&make([0.0, 0.0], noise(), noise(), [true, false]), speed, weld_t * v).expect("features");
    assert!(quiet.side[0].mf_convex_z < 4.0, "{quiet:?}");
    // Along a whole one-channel trace, the statistic peaks at the weld.
    let tr = make([0.0, 3.0], noise(), noise(), [false, true]);
    let z = bank.strongest_response(&tr, speed).expect("statistic");
    let peak = (0..z.len()).filter(|&i| z[i].is_finite()).max_by(|&a, &b| z[a].total_cmp(&z[b])).expect("a peak");
    assert!((tr.start_m + peak as f64 * GRID_STEP_M - weld_t * v).abs() < 0.03, "{peak}");
    let old = FilterBank { one_box: None, ..bank.clone() };
    assert!(old.features(&tr, speed, weld_t * v).is_none() && old.strongest_response(&tr, speed).is_none());
}

/// Two weld lengths, two filters: a strong weld on the right rail whose response is
/// neither filter's (half of each) leaves the left box nothing the joint fit calls a weld,
/// and a weak left weld beside it still stands out of it.
#[test]
fn the_joint_fit_takes_out_the_other_rails_weld_of_any_length() {
    let (fs, speed) = (12_800.0, 300.0);
    let v = speed / 3.6;
    let (seconds, weld_t) = (0.036, 0.018);
    let mut noise = white_noise(5, (seconds * fs) as usize);
    // Short welds ring fast and briefly, long ones slowly; the other box answers with a
    // different shape (a lag) so the cross-rail coupling is not a plain copy.
    let short = |t: f64| (-((t - weld_t) / 0.0008).powi(2)).exp() * (std::f64::consts::TAU * 900.0 * t).sin();
    let long = |t: f64| (-((t - weld_t) / 0.0025).powi(2)).exp() * (std::f64::consts::TAU * 450.0 * t).sin();
    let response = |t: f64, amp: f64, mix: f64| amp * ((1.0 - mix) * short(t) + mix * long(t));
    // delta per side with a mix (0: short, 1: long) per side.
    let make = |delta: [f64; 2], mix: [f64; 2], nl: Vec<f64>, nr: Vec<f64>| {
        let t: Vec<f64> = (0..nl.len()).map(|i| i as f64 / fs).collect();
        let side = |own: usize, n: &[f64]| -> Vec<f64> {
            t.iter()
                .zip(n)
                .map(|(&t, n)| n + response(t, delta[own], mix[own]) - 0.6 * response(t - 0.0004, delta[1 - own], mix[1 - own]))
                .collect()
        };
        let mut rec = Record::new(t.clone());
        rec.aba_left = Some(side(0, &nl));
        rec.aba_right = Some(side(1, &nr));
        trace(&rec, Some(speed), None).expect("trace")
    };
    let mut traces = Vec::new();
    for k in 0..500 {
        let (delta, lambda, mix) = match k % 5 {
            0 => ([0.0, 0.0], 0.1, 0.0),
            1 => ([1.0, 0.0], 0.06, 0.0),
            2 => ([0.0, 1.0], 0.06, 0.0),
            3 => ([1.0, 0.0], 0.25, 1.0),
            _ => ([0.0, 1.0], 0.25, 1.0),
        };
        traces.push((make(delta, [mix; 2], noise(), noise()), delta, lambda));
    }
    let examples: Vec<Example> = traces
        .iter()
        .map(|(tr, d, l)| Example { trace: tr, speed_kmh: speed, delta_mm: *d, lambda_m: [*l; 2], weld_m: Some(weld_t * v) })
        .collect();
    let bank = FilterBank::fit(&examples).expect("fit");
    assert_eq!(bank.two_box.filters.len(), 2);
    assert!(bank.check().is_ok());
    let f = &bank.two_box.filters[0];
    assert!((f.same_rail[0] - 1.0).abs() < 1e-9 && f.same_rail[1].abs() < 1.0);
    // A strong right weld of neither length, nothing on the left: the joint fit leaves the
    // left box background in every one of 20 records.
    for _ in 0..20 {
        let m = bank.features(&make([0.0, 6.0], [0.5; 2], noise(), noise()), speed, weld_t * v).expect("features");
        assert!(m.side[1].mf_convex_joint > 8.0, "{m:?}");
        assert!(m.side[0].mf_convex_joint < 3.5, "{m:?}");
    }
    // A weak left weld beside it is seen, and its height read without bias (the mean of
    // 20 records: the estimate is linear in the record and the response is a template's).
    let mut heights = 0.0;
    for _ in 0..20 {
        let m = bank.features(&make([2.0, 6.0], [0.0, 0.5], noise(), noise()), speed, weld_t * v).expect("features");
        assert!(m.side[0].mf_convex_joint > 3.0, "{m:?}");
        heights += m.side[0].mf_height_mm / 20.0;
    }
    assert!((heights / 2.0 - 1.0).abs() < 0.1, "{heights}");
}

/// `dots` (and its AVX2 form) gives each position `dot`'s bits: taps of very different sizes and signs (any other
/// order of the additions rounds differently), every tail length, windows shorter than eight.
#[test]
fn dots_are_dot_at_each_position_bit_for_bit() {
    use rand::Rng;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let value = |rng: &mut ChaCha8Rng| rng.gen_range(-1.0..1.0) * 10f64.powi(rng.gen_range(-8..8));
    for n in [1, 3, 7, 8, 9, 15, 16, 17, 100, 101] {
        let w: Vec<f64> = (0..n).map(|_| value(&mut rng)).collect();
        let a: Vec<f64> = (0..n + 3).map(|_| value(&mut rng)).collect();
        let four = dots::<4>(&a, &w);
        for p in 0..4 {
            assert_eq!(four[p].to_bits(), dot(&a[p..p + n], &w).to_bits(), "n {n} position {p}");
        }
        assert_eq!(dots::<1>(&a, &w)[0].to_bits(), dot(&a[..n], &w).to_bits(), "n {n}");
        #[cfg(target_arch = "x86_64")]
        if weldcheck_solver::simd::has_avx2() {
            // SAFETY: the processor supports AVX2 (checked at run time).
            let vector = unsafe { dots4_avx2(&a, &w) };
            assert_eq!(vector.map(f64::to_bits), four.map(f64::to_bits), "n {n}");
        }
    }
    // And the orders differ: summed in one chain, some of these windows round otherwise.
    let differs = (0..50).any(|_| {
        let w: Vec<f64> = (0..100).map(|_| value(&mut rng)).collect();
        let a: Vec<f64> = (0..100).map(|_| value(&mut rng)).collect();
        dot(&a, &w).to_bits() != a.iter().zip(&w).map(|(x, y)| x * y).sum::<f64>().to_bits()
    });
    assert!(differs, "the test's values tell summation orders apart");
}
