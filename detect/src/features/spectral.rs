//! Spectral features: where the window's energy lies.
//!
//! Bands from the physics (physics.md): the wheelset/track band near 100–150 Hz
//! (50–250 Hz), the 500–600 Hz band that grows with speed (250–900 Hz), the 1300–1500 Hz band
//! that takes over above 300 km/h and marks mixed welds (900–2000 Hz), and short-wave content
//! (2–5 kHz). A band whose upper edge lies above the Nyquist frequency cannot be measured: its
//! fraction is NaN (missing), never zero.

use std::cell::RefCell;
use std::sync::Arc;

use rustfft::{Fft, FftPlanner, num_complex::Complex};

use crate::signal::hann;

thread_local! {
    /// The thread's FFT plans, kept by length: a plan's twiddle factors cost as much as a few
    /// transforms to compute, and the spectra's lengths are powers of two, so a thread holds
    /// a handful of plans (one per sample rate and window length it has seen).
    static PLANNER: RefCell<FftPlanner<f64>> = RefCell::new(FftPlanner::new());
}

/// The forward FFT of `len` points, planned once per thread ([`PLANNER`]).
fn forward(len: usize) -> Arc<dyn Fft<f64>> {
    PLANNER.with(|p| p.borrow_mut().plan_fft_forward(len))
}

/// The analysis bands, Hz.
pub const BANDS_HZ: [(f64, f64); 4] = [(50.0, 250.0), (250.0, 900.0), (900.0, 2000.0), (2000.0, 5000.0)];

/// One-sided power spectrum of a Hann-tapered, zero-padded segment: (frequency step Hz, power).
/// The taper is zero on the segment's first and last samples: [`hann`] over all samples but the
/// last, which is weighted zero (left to the zero padding).
pub fn power_spectrum(x: &[f64], sample_rate_hz: f64, min_nfft: usize) -> (f64, Vec<f64>) {
    let n = x.len();
    let nfft = n.max(min_nfft).max(2).next_power_of_two();
    let window = hann(n.saturating_sub(1));
    let mut buf: Vec<Complex<f64>> = Vec::with_capacity(nfft);
    buf.extend(x.iter().zip(&window).map(|(v, w)| Complex::new(v * w, 0.0)));
    buf.resize(nfft, Complex::new(0.0, 0.0));
    forward(nfft).process(&mut buf);
    let power = buf[..nfft / 2 + 1].iter().map(|c| c.norm_sqr()).collect();
    (sample_rate_hz / nfft as f64, power)
}

/// Band energy fractions and the dominant frequency of a window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spectrum {
    /// Energy of each of [`BANDS_HZ`] over the energy of all measurable bands (NaN: missing).
    pub band_fraction: [f64; 4],
    /// Frequency of the largest power between 50 Hz and min(5 kHz, Nyquist), Hz.
    pub dominant_hz: f64,
}

/// Spectral features of `x` at `sample_rate_hz`.
pub fn spectrum(x: &[f64], sample_rate_hz: f64) -> Spectrum {
    // Frequency step at most 10 Hz so the lowest band holds many bins.
    let (df, p) = power_spectrum(x, sample_rate_hz, (sample_rate_hz / 10.0).ceil() as usize);
    let nyquist = 0.5 * sample_rate_hz;
    let band_energy = |lo: f64, hi: f64| -> f64 {
        let a = (lo / df).ceil() as usize;
        let b = ((hi / df).floor() as usize).min(p.len() - 1);
        if a > b { 0.0 } else { p[a..=b].iter().sum() }
    };
    let mut e = [f64::NAN; 4];
    for (k, &(lo, hi)) in BANDS_HZ.iter().enumerate() {
        if hi <= nyquist {
            e[k] = band_energy(lo, hi - 1e-9);
        }
    }
    let total: f64 = e.iter().filter(|v| v.is_finite()).sum();
    let band_fraction = e.map(|v| if v.is_finite() && total > 0.0 { v / total } else { f64::NAN });
    let lo = (50.0 / df).ceil() as usize;
    let hi = ((5000.0f64.min(nyquist) / df).floor() as usize).min(p.len() - 1);
    let dominant_hz = if lo <= hi {
        let k = (lo..=hi).max_by(|&a, &b| p[a].total_cmp(&p[b])).unwrap_or(lo);
        k as f64 * df
    } else {
        f64::NAN
    };
    Spectrum { band_fraction, dominant_hz }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The taper as the features were first written: ½(1 − cos(2πi/(n − 1))) on every sample.
    fn power_spectrum_symmetric_taper(x: &[f64], sample_rate_hz: f64, min_nfft: usize) -> (f64, Vec<f64>) {
        let n = x.len();
        let nfft = n.max(min_nfft).max(2).next_power_of_two();
        let denom = (n.max(2) - 1) as f64;
        let mut buf: Vec<Complex<f64>> = x
            .iter()
            .enumerate()
            .map(|(i, &v)| Complex::new(v * (0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / denom).cos()), 0.0))
            .collect();
        buf.resize(nfft, Complex::new(0.0, 0.0));
        FftPlanner::new().plan_fft_forward(nfft).process(&mut buf);
        (sample_rate_hz / nfft as f64, buf[..nfft / 2 + 1].iter().map(|c| c.norm_sqr()).collect())
    }

    #[test]
    fn taper_gives_the_same_spectrum_bit_for_bit_as_the_symmetric_window() {
        // The shipped classifier was trained on these features: not one bit may move.
        let fs = 25_600.0;
        let mut lengths: Vec<usize> = (0..300).collect();
        lengths.extend([511, 512, 513, 1000, 2560, 2561, 4096, 9999]);
        for n in lengths {
            let x: Vec<f64> =
                (0..n).map(|i| (0.37 * i as f64).sin() * 40.0 - 3.0 + (i % 7) as f64 * (-1f64).powi(i as i32)).collect();
            let (df, p) = power_spectrum(&x, fs, 2560);
            let (df_old, p_old) = power_spectrum_symmetric_taper(&x, fs, 2560);
            assert_eq!(df.to_bits(), df_old.to_bits());
            assert_eq!(p.len(), p_old.len());
            for (k, (a, b)) in p.iter().zip(&p_old).enumerate() {
                assert_eq!(a.to_bits(), b.to_bits(), "n {n}, bin {k}: {a} vs {b}");
            }
        }
    }

    fn tone(f: f64, fs: f64, n: usize) -> Vec<f64> {
        (0..n).map(|i| (2.0 * std::f64::consts::PI * f * i as f64 / fs).sin()).collect()
    }

    #[test]
    fn tone_lands_in_its_band() {
        let fs = 25_600.0;
        for (f, band) in [(120.0, 0), (600.0, 1), (1500.0, 2), (3000.0, 3)] {
            let s = spectrum(&tone(f, fs, 2560), fs);
            assert!(s.band_fraction[band] > 0.99, "{f} Hz: {:?}", s.band_fraction);
            assert!((s.dominant_hz - f).abs() <= 10.0, "{f} Hz: dominant {}", s.dominant_hz);
        }
    }

    #[test]
    fn two_tones_split_energy() {
        let fs = 25_600.0;
        let x: Vec<f64> = tone(600.0, fs, 2560).iter().zip(tone(1500.0, fs, 2560)).map(|(a, b)| a + b).collect();
        let s = spectrum(&x, fs);
        assert!((s.band_fraction[1] - 0.5).abs() < 0.02, "{:?}", s.band_fraction);
        assert!((s.band_fraction[2] - 0.5).abs() < 0.02, "{:?}", s.band_fraction);
    }

    #[test]
    fn bands_above_nyquist_are_missing_not_zero() {
        let fs = 2000.0;
        let s = spectrum(&tone(600.0, fs, 400), fs);
        assert!(s.band_fraction[2].is_nan() && s.band_fraction[3].is_nan());
        assert!(s.band_fraction[1] > 0.95);
        assert!((s.dominant_hz - 600.0).abs() <= 10.0);
    }
}
