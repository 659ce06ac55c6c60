//! Single-sided amplitude spectrum with a (periodic) Hann window, detect's [`hann`].
//!
//! Scaling: amplitude-corrected, so that a sinusoid `A·sin(2πft)` shows a peak of height `A` (in
//! the signal's unit, m/s² for ABA) at `f`. The window's coherent gain (Σw) is divided out and
//! the two halves of the two-sided spectrum are folded together. For a transient such as an
//! impact the value is the window-weighted average amplitude of each frequency over the segment:
//! compare spectra of segments of the same length.
//!
//! The segment's mean is removed before windowing (ABA carries no information at 0 Hz, and an
//! offset would leak into the lowest bins), and the windowed segment is zero-padded to at least
//! four times its length, which interpolates the spectrum finely enough that a peak between bins
//! loses under 1 % of its height to the Hann window's scalloping.

use rustfft::{FftPlanner, num_complex::Complex};
use weldcheck_detect::signal::hann;

/// Smallest transform length, so that very short segments still give a smooth curve.
const MIN_FFT_LEN: usize = 1024;
/// Largest transform length (about 2 M points); longer segments are not zero-padded further.
const MAX_FFT_LEN: usize = 1 << 21;

/// An amplitude spectrum from 0 Hz to the Nyquist frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct AmplitudeSpectrum {
    /// Bin frequencies, Hz, from 0 to the Nyquist frequency, evenly spaced.
    pub frequency_hz: Vec<f64>,
    /// Amplitude at each frequency, in the signal's unit (a sinusoid's peak value).
    pub amplitude: Vec<f64>,
    /// Half the sample rate, Hz: nothing above it is in the data.
    pub nyquist_hz: f64,
}

impl AmplitudeSpectrum {
    /// The frequency and amplitude of the largest bin above 0 Hz, if any.
    pub fn peak(&self) -> Option<(f64, f64)> {
        self.frequency_hz
            .iter()
            .zip(&self.amplitude)
            .skip(1)
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(f, a)| (*f, *a))
    }
}

/// Amplitude spectrum of `signal` sampled at `sample_rate_hz` (see the module notes for the
/// scaling). A signal shorter than two samples, or a sample rate that is not positive, gives an
/// empty spectrum. The caller keeps NaN out: one NaN spoils every bin.
pub fn amplitude_spectrum(signal: &[f64], sample_rate_hz: f64) -> AmplitudeSpectrum {
    let n = signal.len();
    let nyquist_hz = sample_rate_hz / 2.0;
    if n < 2 || sample_rate_hz.is_nan() || sample_rate_hz <= 0.0 {
        return AmplitudeSpectrum {
            frequency_hz: Vec::new(),
            amplitude: Vec::new(),
            nyquist_hz,
        };
    }
    let nfft = (4 * n)
        .next_power_of_two()
        .clamp(MIN_FFT_LEN, MAX_FFT_LEN)
        .max(n);
    let mean = signal.iter().sum::<f64>() / n as f64;
    let window = hann(n);
    let gain: f64 = window.iter().sum();

    let mut buffer = vec![Complex::new(0.0, 0.0); nfft];
    for ((b, x), w) in buffer.iter_mut().zip(signal).zip(&window) {
        b.re = (x - mean) * w;
    }
    FftPlanner::new()
        .plan_fft_forward(nfft)
        .process(&mut buffer);

    let bins = nfft / 2 + 1;
    let df = sample_rate_hz / nfft as f64;
    let frequency_hz = (0..bins).map(|k| k as f64 * df).collect();
    let amplitude = buffer[..bins]
        .iter()
        .enumerate()
        .map(|(k, c)| {
            // DC and Nyquist have no mirror image to fold in.
            let fold = if k == 0 || 2 * k == nfft { 1.0 } else { 2.0 };
            fold * c.norm() / gain
        })
        .collect();
    AmplitudeSpectrum {
        frequency_hz,
        amplitude,
        nyquist_hz,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn sine(amplitude: f64, f: f64, fs: f64, n: usize, phase: f64) -> Vec<f64> {
        (0..n)
            .map(|i| amplitude * (2.0 * PI * f * i as f64 / fs + phase).sin())
            .collect()
    }

    /// A slow, obviously right DFT of the windowed signal at one frequency, for cross-checking.
    fn dft_amplitude(signal: &[f64], fs: f64, f: f64) -> f64 {
        let n = signal.len();
        let mean = signal.iter().sum::<f64>() / n as f64;
        let w = hann(n);
        let (mut re, mut im) = (0.0, 0.0);
        for (i, (x, wi)) in signal.iter().zip(&w).enumerate() {
            let arg = -2.0 * PI * f * i as f64 / fs;
            re += (x - mean) * wi * arg.cos();
            im += (x - mean) * wi * arg.sin();
        }
        2.0 * (re * re + im * im).sqrt() / w.iter().sum::<f64>()
    }

    #[test]
    fn sinusoid_on_a_bin_has_its_amplitude_at_its_frequency() {
        let fs = 25_600.0;
        let n = 2560; // 0.1 s: 600 Hz is exactly 60 periods.
        let s = amplitude_spectrum(&sine(7.5, 600.0, fs, n, 0.3), fs);
        let (f, a) = s.peak().unwrap();
        let df = s.frequency_hz[1];
        assert!((f - 600.0).abs() <= df / 2.0, "peak at {f} Hz");
        assert!((a - 7.5).abs() / 7.5 < 0.01, "amplitude {a}");
        assert_eq!(s.nyquist_hz, 12_800.0);
        assert_eq!(*s.frequency_hz.last().unwrap(), 12_800.0);
    }

    #[test]
    fn sinusoid_between_bins_keeps_its_amplitude_within_two_percent() {
        // 2 kHz field-like rate, 0.2 s segment, a frequency that is not a multiple of fs/n.
        let fs = 1987.0;
        let n = 397;
        for f in [103.7, 151.3, 611.1] {
            let s = amplitude_spectrum(&sine(3.0, f, fs, n, 1.1), fs);
            let (fp, a) = s.peak().unwrap();
            assert!((fp - f).abs() < 2.0, "peak at {fp} Hz for {f} Hz");
            assert!((a - 3.0).abs() / 3.0 < 0.02, "amplitude {a} for {f} Hz");
        }
    }

    #[test]
    fn fft_agrees_with_a_direct_dft() {
        let fs = 10_000.0;
        let n = 300;
        let x: Vec<f64> = sine(2.0, 800.0, fs, n, 0.0)
            .iter()
            .zip(sine(0.5, 2300.0, fs, n, 0.7))
            .map(|(a, b)| a + b + 0.25)
            .collect();
        let s = amplitude_spectrum(&x, fs);
        for k in [0usize, 17, 96, 235, 611] {
            let direct = dft_amplitude(&x, fs, s.frequency_hz[k]);
            let fold = if k == 0 { 0.5 } else { 1.0 };
            assert!(
                (s.amplitude[k] - fold * direct).abs() < 1e-9,
                "bin {k}: {} vs {}",
                s.amplitude[k],
                fold * direct
            );
        }
    }

    #[test]
    fn offset_is_removed() {
        let s = amplitude_spectrum(&[4.0; 64], 1000.0);
        assert!(s.amplitude.iter().all(|a| a.abs() < 1e-12));
    }

    #[test]
    fn degenerate_inputs_give_an_empty_spectrum() {
        assert!(amplitude_spectrum(&[1.0], 1000.0).frequency_hz.is_empty());
        assert!(amplitude_spectrum(&[1.0, 2.0], 0.0).frequency_hz.is_empty());
        assert!(
            amplitude_spectrum(&[1.0, 2.0], f64::NAN)
                .frequency_hz
                .is_empty()
        );
    }
}
