//! A study of the training draws, run by hand (`detectability_of_the_draws` below; results in
//! data/synthetic/README.md): how far any detector could tell a drawn record's weld from its
//! background.
//!
//! For each case, the weld's own ABA s = pass(weld) − pass(the same case without it),
//! noise-free and cut as the sensor cuts the record; the background's cross-spectral matrix
//! P(f) from a weld-free run of the same case (its roughness response less the clean run's
//! deterministic sleeper passing; Welch, Hann, 50 % overlap) plus the white sensor noise; and
//! d'² = (1/N) Σ_k S_kᴴ P_k⁻¹ S_k, the detectability of a known signal in a stationary Gaussian
//! background observed without end (observing more only adds to it). A test with false-alarm
//! rate α detects the weld with probability at most Φ(d' − z_α) (Neyman–Pearson): an upper
//! bound, since a detector does not know the weld's waveform.

use std::io::Write;
use std::sync::Arc;

use rayon::prelude::*;
use rustfft::FftPlanner;
use rustfft::num_complex::Complex64;
use weldcheck_detect::label::{Class, DefectSide, Label};
use weldcheck_detect::synth::{self, Case, Channels};
use weldcheck_solver::irregularity::UniformProfile;
use weldcheck_solver::window::run_up_m;
use weldcheck_solver::{RunParams, RunSpec, simulate_run};

use super::{clip_samples, make_record, pass, run_params};

/// Cross-spectral matrices per frequency bin: `p[k][a][b]`, channels a and b.
type Spectra = Vec<Vec<Vec<Complex64>>>;

/// Length of the weld-free run the background is read from, s of travel (at least 5 m).
const BACKGROUND_S: f64 = 0.8;
/// Welch segment length, s (rounded up to a power of two of samples): 16 Hz resolution.
const SEGMENT_S: f64 = 0.064;
/// Samples dropped from the background run's start, s.
const SETTLE_S: f64 = 0.1;

/// The case's pass (its weld site, steady rolling), both boxes' ABA.
fn pass_aba(case: &Case) -> (pass::Pass, [Vec<f64>; 2]) {
    let p = run_params(case, false, &RunParams::default()).validate().expect("a drawn case is valid");
    let pass = pass::roll(case, &p).expect("a drawn case rolls");
    let aba = [pass.record.aba_left.clone().expect("left box"), pass.record.aba_right.clone().expect("right box")];
    (pass, aba)
}

/// A weld-free run of `length_m` of the case (its roughness, if any) after its run-up: both
/// boxes' ABA.
fn background(case: &Case, length_m: f64) -> [Vec<f64>; 2] {
    let p = run_params(case, false, &RunParams::default()).validate().expect("a drawn case is valid");
    let run_up = run_up_m(&p);
    let roughness = case.roughness.as_ref().map_or([None, None], |r| {
        [0, 1].map(|k| Some(Arc::new(UniformProfile { start_m: -run_up, step_m: synth::ROUGHNESS_STEP_M, height_mm: r[k].along(-run_up, run_up + length_m) })))
    });
    let spec = RunSpec { length_m, welds: vec![], roughness };
    let mut out = [Vec::new(), Vec::new()];
    let mut sink = |s: &weldcheck_solver::Sample| -> std::io::Result<()> {
        out[0].push(s.aba[0]);
        out[1].push(s.aba[1]);
        Ok(())
    };
    simulate_run(&p, &spec, &mut sink).expect("a drawn case runs");
    out
}

/// The case without its weld (the same roughness, system and sensor).
fn without_weld(case: &Case) -> Case {
    Case { class: Class::Smooth, side: DefectSide::None, delta_mm: [0.0, 0.0], ..case.clone() }
}

/// Welch cross-spectral matrices (Hann, 50 % overlap, each segment's mean taken off) of the
/// channels `x` (of one length) over segments of `l` samples: mean of X_a X_b* / Σw², so that
/// white noise of variance σ² reads σ² in every bin.
fn welch(x: &[Vec<f64>], l: usize) -> Spectra {
    let n = x[0].len();
    let w: Vec<f64> = (0..l).map(|i| 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / l as f64).cos()).collect();
    let w2: f64 = w.iter().map(|v| v * v).sum();
    let fft = FftPlanner::new().plan_fft_forward(l);
    let m = x.len();
    let mut p = vec![vec![vec![Complex64::new(0.0, 0.0); m]; m]; l];
    let mut segments = 0;
    let mut start = 0;
    while start + l <= n {
        let xs: Vec<Vec<Complex64>> = x
            .iter()
            .map(|c| {
                let mean = c[start..start + l].iter().sum::<f64>() / l as f64;
                let mut b: Vec<Complex64> = (0..l).map(|i| Complex64::new((c[start + i] - mean) * w[i], 0.0)).collect();
                fft.process(&mut b);
                b
            })
            .collect();
        for (k, pk) in p.iter_mut().enumerate() {
            for (a, row) in pk.iter_mut().enumerate() {
                for (b, v) in row.iter_mut().enumerate() {
                    *v += xs[a][k] * xs[b][k].conj();
                }
            }
        }
        segments += 1;
        start += l / 2;
    }
    p.iter_mut().flatten().flatten().for_each(|v| *v /= segments.max(1) as f64 * w2);
    p
}

/// d'² of the signal `s` (one or two channels of one length) against the background spectra
/// `p` plus white noise of variance `noise_var` on each channel, over the frequencies up to
/// `f_max` (a fraction of the sample rate; 0.5 for all). The signal's spectrum is read on a
/// zero-padded grid, the background's interpolated onto it.
fn d2(s: &[Vec<f64>], p: &Spectra, noise_var: f64, f_max: f64) -> f64 {
    let l = p.len();
    let nfft = (4 * s[0].len().max(l)).next_power_of_two();
    let fft = FftPlanner::new().plan_fft_forward(nfft);
    let ss: Vec<Vec<Complex64>> = s
        .iter()
        .map(|c| {
            let mut b = vec![Complex64::new(0.0, 0.0); nfft];
            b.iter_mut().zip(c).for_each(|(b, v)| *b = Complex64::new(*v, 0.0));
            fft.process(&mut b);
            b
        })
        .collect();
    let mut sum = 0.0;
    for k in 0..nfft {
        if k.min(nfft - k) as f64 / nfft as f64 > f_max {
            continue;
        }
        let f = k as f64 * l as f64 / nfft as f64;
        let (k0, t) = (f.floor() as usize % l, f - f.floor());
        let k1 = (k0 + 1) % l;
        let at = |a: usize, b: usize| p[k0][a][b] * (1.0 - t) + p[k1][a][b] * t;
        sum += if s.len() == 1 {
            ss[0][k].norm_sqr() / (at(0, 0).re + noise_var)
        } else {
            // Sᴴ P⁻¹ S with P⁻¹ = [[d, −b], [−c, a]] / det.
            let (a, b, c, d) = (at(0, 0) + noise_var, at(0, 1), at(1, 0), at(1, 1) + noise_var);
            let (x, y) = (ss[0][k], ss[1][k]);
            ((x.conj() * (d * x - b * y) + y.conj() * (-c * x + a * y)) / (a * d - b * c)).re
        };
    }
    sum / nfft as f64
}

/// One case's detectability: d' with the background and noise (all frequencies, and up to
/// 500 Hz and 2 kHz), with the noise alone, and what the shipped detector says of the record.
struct Row {
    index: u64,
    label: String,
    detected: String,
    speed_kmh: f64,
    rate_hz: f64,
    noise_rms: f64,
    clean: bool,
    clip_ms: f64,
    channels: &'static str,
    min_delta_mm: f64,
    slope_mm_per_m: f64,
    d: f64,
    d_500: f64,
    d_2k: f64,
    d_noise: f64,
    weld_peak: f64,
    background_rms: f64,
}

fn study(seed: u64, index: u64, model: &weldcheck_detect::Model) -> Row {
    let case = synth::draw(seed, index, true);
    let recorded = match case.channels {
        Channels::Both => [true, true],
        Channels::LeftOnly => [true, false],
        Channels::RightOnly => [false, true],
    };
    let label = Label { class: case.class, side: case.side }.as_recorded(recorded);
    let (weld, a) = pass_aba(&case);
    let (_, b) = pass_aba(&without_weld(&case));
    let (lo, hi) = case.clip.map_or((0, a[0].len()), |c| clip_samples(&weld.record.time_s, c.span_s(weld.weld_time_s)));
    let chans: Vec<usize> = (0..2).filter(|&k| recorded[k]).collect();
    let s: Vec<Vec<f64>> = chans.iter().map(|&k| (lo..hi).map(|i| a[k][i] - b[k][i]).collect()).collect();
    let fs = case.sample_rate_hz;
    let noise_var = case.noise_rms * case.noise_rms;
    let (d, d_500, d_2k, d_noise, background_rms) = if case.roughness.is_none() {
        // No roughness, no noise: a known weld stands out of nothing.
        (f64::INFINITY, f64::INFINITY, f64::INFINITY, f64::INFINITY, 0.0)
    } else {
        let length_m = (case.speed_kmh / 3.6 * BACKGROUND_S).max(5.0);
        let clean = Case { roughness: None, ..without_weld(&case) };
        let (r, c) = (background(&without_weld(&case), length_m), background(&clean, length_m));
        let skip = (SETTLE_S * fs) as usize;
        let x: Vec<Vec<f64>> = chans.iter().map(|&k| (skip..r[k].len()).map(|i| r[k][i] - c[k][i]).collect()).collect();
        let background_rms = (x[0].iter().map(|v| v * v).sum::<f64>() / x[0].len() as f64).sqrt();
        let p = welch(&x, ((SEGMENT_S * fs) as usize).next_power_of_two());
        let none = vec![vec![vec![Complex64::new(0.0, 0.0); chans.len()]; chans.len()]; p.len()];
        let at = |f_max: f64| d2(&s, &p, noise_var, f_max).sqrt();
        (at(0.5), at(500.0 / fs), at(2000.0 / fs), d2(&s, &none, noise_var, 0.5).sqrt(), background_rms)
    };
    let (rec, _) = make_record(seed, index, false, true, &RunParams::default()).expect("a drawn case makes its record");
    let detected = weldcheck_detect::judge(&rec, model).map_or_else(|e| format!("error: {e}"), |v| v.label.name());
    let slope_mm_per_m = (0..2)
        .filter(|&k| recorded[k] && case.delta_mm[k] != 0.0)
        .map(|k| case.delta_mm[k].abs() / case.lambda_m[k])
        .fold(f64::INFINITY, f64::min);
    Row {
        index,
        label: label.name(),
        detected,
        speed_kmh: case.speed_kmh,
        rate_hz: fs,
        noise_rms: case.noise_rms,
        clean: case.roughness.is_none(),
        clip_ms: case.clip.map_or(0.0, |_| (hi - lo) as f64 / fs * 1e3),
        channels: case.channels.as_str(),
        min_delta_mm: chans.iter().map(|&k| case.delta_mm[k].abs()).filter(|d| *d > 0.0).fold(f64::INFINITY, f64::min),
        slope_mm_per_m,
        d,
        d_500,
        d_2k,
        d_noise,
        weld_peak: s.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs())),
        background_rms,
    }
}

/// The study over the defective cases of a set (`DETECTABILITY_SEED`, default 2: the
/// validation set; `DETECTABILITY_COUNT`, 3000; every `DETECTABILITY_EVERY`-th cycle of the six
/// classes, 4), one CSV row a case to `DETECTABILITY_OUT` (default /tmp/detectability.csv):
/// `cargo test --release --bin weldcheck detectability_of_the_draws -- --ignored`. About 1.7 s of
/// one core a case.
#[test]
#[ignore = "a study, run by hand (about 9 min on two cores): not a check"]
fn detectability_of_the_draws() {
    let var = |name: &str, default: u64| std::env::var(name).map_or(default, |s| s.parse().expect("a whole number"));
    let (seed, count, every) = (var("DETECTABILITY_SEED", 2), var("DETECTABILITY_COUNT", 3000), var("DETECTABILITY_EVERY", 4));
    let out = std::env::var("DETECTABILITY_OUT").unwrap_or_else(|_| "/tmp/detectability.csv".into());
    let model = weldcheck_detect::verdict::shipped_model().expect("the shipped model");
    let cases: Vec<u64> = (0..count).filter(|i| i % 6 != 0 && (i / 6) % every == 0).collect();
    let rows: Vec<Row> = cases.par_iter().map(|&i| study(seed, i, &model)).collect();
    let mut f = std::io::BufWriter::new(std::fs::File::create(&out).expect("the output file"));
    writeln!(f, "index,label,detected,speed_kmh,rate_hz,noise_rms,clean,clip_ms,channels,min_delta_mm,slope_mm_per_m,d,d_500,d_2k,d_noise,weld_peak,background_rms").unwrap();
    for r in rows {
        writeln!(
            f,
            "{},{},{},{:.2},{},{:.3},{},{:.2},{},{:.4},{:.4},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3}",
            r.index, r.label, r.detected, r.speed_kmh, r.rate_hz, r.noise_rms, r.clean, r.clip_ms, r.channels, r.min_delta_mm, r.slope_mm_per_m, r.d, r.d_500, r.d_2k, r.d_noise, r.weld_peak, r.background_rms
        )
        .unwrap();
    }
}

/// White noise of variance σ² reads σ² in every Welch bin, and against it d'² is ‖s‖²/σ²
/// (Parseval), whatever the signal's length against the segments'; two independent channels
/// add their d'².
#[test]
fn detectability_against_white_noise_is_the_signals_energy_over_its_variance() {
    use rand::SeedableRng;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut x = vec![0.0; 1 << 16];
    synth::add_noise(&mut x, 2.0, &mut rng);
    let p = welch(&[x], 256);
    let mean = p.iter().map(|pk| pk[0][0].re).sum::<f64>() / 256.0;
    assert!((mean - 4.0).abs() < 0.08, "{mean}");
    let white = vec![vec![vec![Complex64::new(4.0, 0.0)]]; 256];
    for n in [10, 300, 5000] {
        let s: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin() * 3.0).collect();
        let energy: f64 = s.iter().map(|v| v * v).sum();
        let got = d2(&[s], &white, 0.0, 0.5);
        assert!((got - energy / 4.0).abs() < 1e-9 * energy, "{n}: {got} against {}", energy / 4.0);
    }
    let two = vec![vec![vec![Complex64::new(4.0, 0.0), Complex64::new(0.0, 0.0)], vec![Complex64::new(0.0, 0.0), Complex64::new(1.0, 0.0)]]; 64];
    let (a, b) = (vec![1.0, -2.0, 0.5], vec![0.0, 3.0, 1.0]);
    let want = (1.0 + 4.0 + 0.25) / 4.0 + (9.0 + 1.0) / 1.0;
    assert!((d2(&[a, b], &two, 0.0, 0.5) - want).abs() < 1e-9);
}
