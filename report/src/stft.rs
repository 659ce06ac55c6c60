//! Short-time Fourier transform magnitude (the spectrogram).
//!
//! Each frame is a Hann-windowed segment of `window_len` samples centred on a sample of the
//! signal, `hop` samples after the last, zero-padded to `fft_len` points (a finer grid of bins;
//! the resolution stays `fs / window_len`), scaled like
//! [`amplitude_spectrum`](crate::spectrum::amplitude_spectrum) (a sinusoid of amplitude `A` shows
//! `A` at its frequency) and expressed in dB re 1 unit of the signal (dB re 1 m/s² for ABA):
//! `20·log10(amplitude)`. Each frame's own (Hann-weighted) mean is removed first, so an offset
//! or a slow drift does not leak through the short window's wide main lobe into the bands that
//! matter (a 2.5 ms frame's main lobe reaches 800 Hz).
//!
//! Frames are centred: the first on the first sample, the last within one hop of the last
//! sample, so the frames cover the whole record. Near the ends the half frame that falls outside
//! the signal is filled by mirroring the signal about its end sample (no step is invented where
//! the record is cut, so the edge frames do not smear a false broadband click).

use rustfft::{FftPlanner, num_complex::Complex};
use weldcheck_detect::signal::hann;

/// Amplitudes below this (in the signal's unit) are shown as this, so that silence is a finite
/// number of dB (−240 dB) rather than −∞.
const AMPLITUDE_FLOOR: f64 = 1e-12;
/// The most frames a default spectrogram has; more would not show on a page.
const MAX_FRAMES: usize = 400;
/// Longest default frame, s: 20 ms (512 samples, 50 Hz resolution, at 25.6 kHz).
const LONGEST_FRAME_S: f64 = 0.02;
/// A default frame is about this fraction of the record, so a short record still shows its
/// impact as it develops (a 28 ms record gets 2.5 ms frames).
const FRAME_FRACTION: f64 = 0.1;
/// Shortest frame, samples.
const SHORTEST_FRAME: usize = 16;
/// Fewest FFT points per frame (zero-padded): a smooth frequency axis for short frames.
const MIN_FFT_LEN: usize = 256;

/// Frame length, step and FFT length of a spectrogram.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StftParams {
    /// Samples per frame (the time resolution; the frequency resolution is `fs / window_len`).
    pub window_len: usize,
    /// Samples from one frame's centre to the next.
    pub hop: usize,
    /// FFT points per frame, at least `window_len` (the frame is zero-padded to it); the bins
    /// are `fs / fft_len` apart.
    pub fft_len: usize,
}

impl StftParams {
    /// Frames of `window_len` samples every `hop`, not zero-padded.
    pub fn new(window_len: usize, hop: usize) -> StftParams {
        StftParams {
            window_len,
            hop,
            fft_len: window_len,
        }
    }

    /// Parameters that read well on a page for a signal of `len` samples at `sample_rate_hz`:
    /// frames of about a tenth of the record, at most 20 ms (a power of two, at least 16
    /// samples: 512 samples at 25.6 kHz for a record of 0.2 s or more, 64 samples = 2.5 ms for a
    /// 28 ms record), a frame every `len / 400` samples (at most 400 frames; overlapping by 7/8 or
    /// more up to 400 windows/8 samples, a 1 s record at 25.6 kHz), zero-padded to at least 256
    /// FFT points. `None` if the signal is shorter than 16 samples.
    pub fn for_signal(len: usize, sample_rate_hz: f64) -> Option<StftParams> {
        if len < SHORTEST_FRAME || sample_rate_hz.is_nan() || sample_rate_hz <= 0.0 {
            return None;
        }
        let duration_s = len as f64 / sample_rate_hz;
        let target_s = (FRAME_FRACTION * duration_s).min(LONGEST_FRAME_S);
        let target = ((sample_rate_hz * target_s) as usize).max(SHORTEST_FRAME);
        // Nearest power of two to the target, no longer than the signal.
        let upper = target.next_power_of_two();
        let nearest = if upper - target <= target - upper / 2 {
            upper
        } else {
            upper / 2
        };
        let longest_fit = 1usize << (usize::BITS - 1 - len.leading_zeros());
        let window_len = nearest.min(longest_fit).max(SHORTEST_FRAME);
        // As many frames as the page can show: up to 400, one every sample at most.
        let hop = len.div_ceil(MAX_FRAMES).max(1);
        Some(StftParams {
            window_len,
            hop,
            fft_len: window_len.max(MIN_FFT_LEN),
        })
    }

    /// Frame length in seconds at `sample_rate_hz`.
    pub fn window_s(&self, sample_rate_hz: f64) -> f64 {
        self.window_len as f64 / sample_rate_hz
    }

    /// Frequency resolution (the frame's bin width before zero-padding), Hz.
    pub fn resolution_hz(&self, sample_rate_hz: f64) -> f64 {
        sample_rate_hz / self.window_len as f64
    }
}

/// A spectrogram: amplitude in dB on a grid of frames (time) × frequency bins.
#[derive(Debug, Clone, PartialEq)]
pub struct Spectrogram {
    /// Centre of each frame, seconds from the first sample of the signal: 0, hop/fs, 2·hop/fs,
    /// … up to within one hop of the last sample.
    pub time_s: Vec<f64>,
    /// Bin frequencies, Hz, 0 to the Nyquist frequency, `fs / fft_len` apart.
    pub frequency_hz: Vec<f64>,
    /// Amplitude in dB re 1 signal unit, row-major: frame `i`, bin `k` at `i * n_bins + k`.
    pub amplitude_db: Vec<f64>,
    /// The parameters used.
    pub params: StftParams,
    /// The signal's sample rate, Hz.
    pub sample_rate_hz: f64,
}

impl Spectrogram {
    /// Number of frequency bins per frame.
    pub fn n_bins(&self) -> usize {
        self.frequency_hz.len()
    }

    /// The dB values of frame `i`.
    pub fn frame(&self, i: usize) -> &[f64] {
        let n = self.n_bins();
        &self.amplitude_db[i * n..(i + 1) * n]
    }

    /// Largest dB value, if the spectrogram has any frame.
    pub fn max_db(&self) -> Option<f64> {
        self.amplitude_db.iter().copied().reduce(f64::max)
    }

    /// The time span each frame's cell covers on a picture, s from the first sample: from the
    /// midpoint with the previous frame's centre to the midpoint with the next, the first cell
    /// starting at 0 and the last ending at `end_s` (the last sample's time), so the cells tile
    /// the whole record without gaps.
    pub fn cell_edges_s(&self, end_s: f64) -> Vec<(f64, f64)> {
        let t = &self.time_s;
        (0..t.len())
            .map(|i| {
                let a = if i == 0 { 0.0 } else { 0.5 * (t[i - 1] + t[i]) };
                let b = if i + 1 == t.len() {
                    end_s.max(t[i])
                } else {
                    0.5 * (t[i] + t[i + 1])
                };
                (a, b)
            })
            .collect()
    }
}

/// Index `j` of a signal of `n` samples, mirrored about the end samples when it falls outside
/// (`-1 → 1`, `n → n − 2`).
fn mirrored(j: isize, n: usize) -> usize {
    let last = n as isize - 1;
    let j = if j < 0 { -j } else { j };
    let j = if j > last { 2 * last - j } else { j };
    j.clamp(0, last) as usize
}

/// The spectrogram of `signal` sampled at `sample_rate_hz`, with centred frames (see the module
/// notes). A signal shorter than one window, a window shorter than 2 samples, a zero hop or an
/// FFT shorter than the window gives a spectrogram with no frames.
pub fn spectrogram(signal: &[f64], sample_rate_hz: f64, params: StftParams) -> Spectrogram {
    let StftParams {
        window_len,
        hop,
        fft_len,
    } = params;
    let bins = fft_len / 2 + 1;
    let frequency_hz = (0..bins)
        .map(|k| k as f64 * sample_rate_hz / fft_len as f64)
        .collect();
    let mut out = Spectrogram {
        time_s: Vec::new(),
        frequency_hz,
        amplitude_db: Vec::new(),
        params,
        sample_rate_hz,
    };
    let n = signal.len();
    if window_len < 2
        || hop == 0
        || fft_len < window_len
        || n < window_len
        || sample_rate_hz.is_nan()
        || sample_rate_hz <= 0.0
    {
        return out;
    }

    let window = hann(window_len);
    let gain: f64 = window.iter().sum();
    let fft = FftPlanner::new().plan_fft_forward(fft_len);
    let mut buffer = vec![Complex::new(0.0, 0.0); fft_len];
    let mut scratch = vec![Complex::new(0.0, 0.0); fft.get_inplace_scratch_len()];

    // Frame i is centred on sample i·hop: it starts half a window earlier.
    let half = (window_len / 2) as isize;
    let mut segment = vec![0.0; window_len];
    let frames = (n - 1) / hop + 1;
    out.time_s.reserve(frames);
    out.amplitude_db.reserve(frames * bins);
    for i in 0..frames {
        let centre = (i * hop) as isize;
        let start = centre - half;
        for (k, v) in segment.iter_mut().enumerate() {
            *v = signal[mirrored(start + k as isize, n)];
        }
        let mean = segment.iter().zip(&window).map(|(x, w)| x * w).sum::<f64>() / gain;
        for (k, b) in buffer.iter_mut().enumerate() {
            *b = match segment.get(k) {
                Some(x) => Complex::new((x - mean) * window[k], 0.0),
                None => Complex::new(0.0, 0.0),
            };
        }
        fft.process_with_scratch(&mut buffer, &mut scratch);
        out.time_s.push(centre as f64 / sample_rate_hz);
        out.amplitude_db
            .extend(buffer[..bins].iter().enumerate().map(|(k, c)| {
                let fold = if k == 0 || 2 * k == fft_len { 1.0 } else { 2.0 };
                20.0 * (fold * c.norm() / gain).max(AMPLITUDE_FLOOR).log10()
            }));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn default_params_fit_the_signal_and_the_page() {
        let p = StftParams::for_signal(25_600, 25_600.0).unwrap();
        assert_eq!(p.window_len, 512);
        assert_eq!(p.fft_len, 512);
        assert!(25_600 / p.hop <= 400);
        let p = StftParams::for_signal(2007, 1987.0).unwrap();
        assert_eq!(p.window_len, 32);
        // A 28 ms simulated record at 25.6 kHz: 2.5 ms frames, a few hundred of them.
        let p = StftParams::for_signal(717, 25_600.0).unwrap();
        assert_eq!(p.window_len, 64);
        assert_eq!(p.fft_len, 256);
        assert!(716 / p.hop + 1 >= 200, "{p:?}");
        let p = StftParams::for_signal(100, 50_000.0).unwrap();
        assert_eq!(p.window_len, 16);
        assert!(StftParams::for_signal(15, 25_600.0).is_none());
    }

    #[test]
    fn stationary_sinusoid_peaks_in_its_bin_at_its_amplitude_in_every_interior_frame() {
        let fs = 25_600.0;
        let (a, f) = (5.0, 600.0); // 600 Hz = bin 12 of a 512-sample frame (50 Hz bins).
        let x: Vec<f64> = (0..12_800)
            .map(|i| a * (2.0 * PI * f * i as f64 / fs).sin())
            .collect();
        // Zero-padding to 4× (12.5 Hz bins) leaves the amplitude where it was.
        for fft_len in [512, 2048] {
            let params = StftParams {
                window_len: 512,
                hop: 128,
                fft_len,
            };
            let s = spectrogram(&x, fs, params);
            assert_eq!(s.time_s.len(), 12_799 / 128 + 1);
            assert_eq!(s.time_s[0], 0.0);
            let expected_db = 20.0 * a.log10();
            let interior = s
                .time_s
                .iter()
                .enumerate()
                .filter(|(_, t)| **t >= 256.0 / fs && **t <= (12_799.0 - 256.0) / fs);
            for (i, _) in interior {
                let frame = s.frame(i);
                let (k, db) = frame
                    .iter()
                    .enumerate()
                    .max_by(|x, y| x.1.total_cmp(y.1))
                    .unwrap();
                assert_eq!(s.frequency_hz[k], 600.0, "frame {i}, fft {fft_len}");
                // Within 0.2 dB, i.e. about 2 % in amplitude.
                assert!(
                    (db - expected_db).abs() < 0.2,
                    "frame {i}, fft {fft_len}: {db} dB vs {expected_db}"
                );
            }
        }
    }

    #[test]
    fn burst_shows_up_only_in_the_frames_that_contain_it() {
        let fs = 10_000.0;
        let x: Vec<f64> = (0..10_000)
            .map(|i| {
                let t = i as f64 / fs;
                if (0.5..0.55).contains(&t) {
                    (2.0 * PI * 1000.0 * t).sin()
                } else {
                    0.0
                }
            })
            .collect();
        let s = spectrogram(&x, fs, StftParams::new(100, 50));
        let k = 10; // 1000 Hz with 100 Hz bins.
        for (i, t) in s.time_s.iter().enumerate() {
            let db = s.frame(i)[k];
            if (0.5..0.55).contains(t) {
                assert!(db > -10.0, "frame at {t} s: {db} dB");
            } else if !(0.49..0.56).contains(t) {
                assert!(db < -100.0, "frame at {t} s: {db} dB");
            }
        }
    }

    /// The short simulated record: 28 ms at 25.6 kHz, quiet, then an impact ringing at 700 Hz
    /// from 21 ms. The default frames reach the end of the record and show the impact there.
    #[test]
    fn short_record_frames_cover_it_and_catch_a_late_impact() {
        let fs = 25_600.0;
        let n = 717;
        let t_imp = 0.021;
        let x: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 / fs;
                if t < t_imp {
                    0.0
                } else {
                    300.0 * (2.0 * PI * 700.0 * (t - t_imp)).sin()
                }
            })
            .collect();
        let p = StftParams::for_signal(n, fs).unwrap();
        let s = spectrogram(&x, fs, p);
        let end_s = (n - 1) as f64 / fs;
        assert_eq!(s.time_s[0], 0.0);
        assert!(end_s - s.time_s.last().unwrap() < p.hop as f64 / fs);
        let cells = s.cell_edges_s(end_s);
        assert_eq!(cells[0].0, 0.0);
        assert_eq!(cells.last().unwrap().1, end_s);
        for w in cells.windows(2) {
            assert_eq!(w[0].1, w[1].0, "cells tile the record");
        }
        let k = s
            .frequency_hz
            .iter()
            .position(|f| (*f - 700.0).abs() <= 50.0)
            .unwrap();
        let half_frame = p.window_s(fs) / 2.0;
        for (i, t) in s.time_s.iter().enumerate() {
            let db = s.frame(i)[k];
            if *t > t_imp + half_frame {
                // 300 m/s² is about 50 dB; the short frame spreads it a little.
                assert!(db > 35.0, "frame at {t} s: {db} dB");
            } else if *t < t_imp - half_frame {
                assert!(db < -100.0, "frame at {t} s: {db} dB");
            }
        }
    }

    #[test]
    fn mirroring_stays_inside_the_signal() {
        assert_eq!(mirrored(-1, 5), 1);
        assert_eq!(mirrored(-4, 5), 4);
        assert_eq!(mirrored(5, 5), 3);
        assert_eq!(mirrored(8, 5), 0);
        assert_eq!(mirrored(2, 5), 2);
    }

    #[test]
    fn too_short_signal_has_no_frames() {
        let s = spectrogram(&[1.0; 10], 1000.0, StftParams::new(16, 4));
        assert!(s.time_s.is_empty());
        assert!(s.max_db().is_none());
        assert!(s.cell_edges_s(0.009).is_empty());
    }
}
