//! The sampling phase: where a record's samples fall on the weld.
//!
//! A weld's impact lasts a few samples, so its sampled peaks (and the features read from them)
//! step as the weld moves by less than one sample along the track: the same weld reads a
//! different δ in two records that differ only in where their samples fall. Copies of a record
//! delayed by fractions of a sample are the records of the same passage sampled at other
//! phases, and the mean of the model's estimate over them does not depend on the phase the
//! record happened to have.

use std::sync::Arc;

use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use weldcheck_record::Record;

/// One channel's spectrum, from which copies delayed by any fraction of a sample are made: the
/// channel followed by its mirror image, so that the transform's wrap-around joins each end of
/// the channel to itself rather than to its far end, and scaled by a power of two so that the
/// transform's sums cannot overflow (exact while the scaled samples do not underflow).
struct Spectrum {
    bins: Vec<Complex<f64>>,
    scale: f64,
}

impl Spectrum {
    fn of(x: &[f64], forward: &dyn Fft<f64>) -> Spectrum {
        let largest = x.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        // 2^±1022 are normal floats: a wider exponent would make the scale 0 or infinite.
        let exponent = (largest.log2().ceil() as i32).clamp(-1022, 1022);
        let scale = if largest > 0.0 && largest.is_finite() { 2f64.powi(-exponent) } else { 1.0 };
        let mut bins: Vec<Complex<f64>> = x.iter().chain(x.iter().rev()).map(|&v| Complex::new(v * scale, 0.0)).collect();
        forward.process(&mut bins);
        Spectrum { bins, scale }
    }

    /// The channel delayed by `delay_samples`, band-limited: each frequency's phase moved.
    /// Out of the band the samples carry (above half the sample rate) nothing is known; the
    /// Nyquist bin of a channel followed by its mirror image is zero, and is left so.
    fn delayed(&self, delay_samples: f64, inverse: &dyn Fft<f64>) -> Vec<f64> {
        let len = self.bins.len();
        let n = len / 2;
        // Bin k turns by e^(−2πi·k·d/len) below Nyquist, by that times e^(2πi·d) above (its
        // frequency is k − len): a rotation per bin, renewed exactly every 64 bins.
        let angle = -2.0 * std::f64::consts::PI * delay_samples / len as f64;
        let step = Complex::from_polar(1.0, angle);
        let wrap = Complex::from_polar(1.0, 2.0 * std::f64::consts::PI * delay_samples);
        let mut y = self.bins.clone();
        let mut turn = Complex::new(1.0, 0.0);
        for (k, c) in y.iter_mut().enumerate() {
            if k % 64 == 0 {
                turn = Complex::from_polar(1.0, angle * k as f64);
            }
            *c *= match (2 * k).cmp(&len) {
                std::cmp::Ordering::Less => turn,
                std::cmp::Ordering::Equal => Complex::new(1.0, 0.0),
                std::cmp::Ordering::Greater => turn * wrap,
            };
            turn *= step;
        }
        inverse.process(&mut y);
        y[..n].iter().map(|c| c.re / len as f64 / self.scale).collect()
    }
}

/// A record's ABA channels, transformed once, and the copies of it delayed by fractions of a
/// sample made from them.
pub struct Shifter<'a> {
    record: &'a Record,
    channels: [Option<Spectrum>; 2],
    inverse: Arc<dyn Fft<f64>>,
}

impl<'a> Shifter<'a> {
    /// The record's channels transformed; `None` when a channel's length is not the record's.
    pub fn new(record: &'a Record) -> Option<Shifter<'a>> {
        let n = record.time_s.len();
        if [&record.aba_left, &record.aba_right].iter().any(|c| c.as_ref().is_some_and(|x| x.len() != n)) {
            return None;
        }
        let mut planner = FftPlanner::new();
        let forward = planner.plan_fft_forward(2 * n);
        let spectrum = |c: &Option<Vec<f64>>| c.as_deref().map(|x| Spectrum::of(x, forward.as_ref()));
        Some(Shifter { record, channels: [spectrum(&record.aba_left), spectrum(&record.aba_right)], inverse: planner.plan_fft_inverse(2 * n) })
    }

    /// The record with each ABA channel delayed by `delay_samples` (time, speed and the other
    /// columns as they are); `None` where a delayed channel is not finite (samples near the
    /// largest float, whose band-limited copy overshoots it).
    pub fn delayed(&self, delay_samples: f64) -> Option<Record> {
        let shift = |c: &Option<Spectrum>| -> Option<Option<Vec<f64>>> {
            let Some(s) = c else { return Some(None) };
            let y = s.delayed(delay_samples, self.inverse.as_ref());
            y.iter().all(|v| v.is_finite()).then_some(Some(y))
        };
        Some(Record { aba_left: shift(&self.channels[0])?, aba_right: shift(&self.channels[1])?, ..self.record.clone() })
    }
}

/// How many sampling phases a weld's size is averaged over: the record and its copies delayed
/// by 1/4, 1/2 and 3/4 of a sample. The mean over K evenly spaced phases keeps of the
/// estimate's swing with the phase only what repeats every 1/K of a sample: a swing of one
/// cycle per sample (the sampled peak's) and its next two harmonics cancel. What four leave is
/// measured in data/synthetic/README.md; each copy costs one feature extraction.
pub const PHASE_COPIES: usize = 4;

/// The record with each ABA channel delayed by `delay_samples` ([`Shifter::delayed`]).
pub fn delayed(record: &Record, delay_samples: f64) -> Option<Record> {
    Shifter::new(record)?.delayed(delay_samples)
}

/// The delays of the copies [`PHASE_COPIES`] averages over, in samples: 0, 1/4, 1/2, 3/4.
pub fn phase_delays() -> impl Iterator<Item = f64> {
    (0..PHASE_COPIES).map(|k| k as f64 / PHASE_COPIES as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `x` delayed by `delay_samples` (a fraction of a sample, either sign), band-limited (see
    /// [`Shifter`]).
    fn fractional_delay(x: &[f64], delay_samples: f64) -> Vec<f64> {
        if x.len() < 2 || delay_samples == 0.0 {
            return x.to_vec();
        }
        let mut planner = FftPlanner::new();
        let spectrum = Spectrum::of(x, planner.plan_fft_forward(2 * x.len()).as_ref());
        spectrum.delayed(delay_samples, planner.plan_fft_inverse(2 * x.len()).as_ref())
    }

    /// A band-limited signal delayed by a fraction of a sample is the same signal sampled a
    /// fraction later: a Gaussian pulse well inside the band, delayed by 0.3 samples, matches
    /// the pulse evaluated at t − 0.3 to 1e-9 of its height; a whole-sample delay is the shift.
    #[test]
    fn a_fractional_delay_samples_a_band_limited_pulse_later() {
        let pulse = |t: f64| (-((t - 100.0) / 4.0).powi(2)).exp();
        let x: Vec<f64> = (0..200).map(|i| pulse(i as f64)).collect();
        let y = fractional_delay(&x, 0.3);
        let err = (0..200).map(|i| (y[i] - pulse(i as f64 - 0.3)).abs()).fold(0.0, f64::max);
        assert!(err < 1e-9, "largest error {err}");
        let z = fractional_delay(&x, 1.0);
        assert!((1..200).all(|i| (z[i] - x[i - 1]).abs() < 1e-9));
        assert_eq!(fractional_delay(&x, 0.0), x);
    }

    /// The mirrored ends carry no wrap-around: a record that is a ramp end to end (a jump of
    /// its whole height between its last and first samples, were it wrapped) keeps its ends
    /// within one step, and its middle within 1e-3 of the ramp delayed.
    #[test]
    fn a_delay_does_not_join_the_records_ends() {
        let x: Vec<f64> = (0..256).map(|i| i as f64).collect();
        let y = fractional_delay(&x, 0.5);
        assert!((y[0] - x[0]).abs() < 1.0 && (y[255] - x[255]).abs() < 1.0, "{} {}", y[0], y[255]);
        assert!((32..224).all(|i| (y[i] - (x[i] - 0.5)).abs() < 1e-3), "middle");
    }

    #[test]
    fn a_delayed_record_moves_only_its_aba() {
        let mut r = Record::new((0..64).map(|i| i as f64 * 1e-4).collect());
        r.aba_left = Some((0..64).map(|i| (i as f64 * 0.3).sin()).collect());
        r.speed_kmh = Some(300.0);
        let d = delayed(&r, 0.25).unwrap();
        assert_eq!(d.time_s, r.time_s);
        assert_eq!(d.speed_kmh, r.speed_kmh);
        assert!(d.aba_right.is_none());
        assert_ne!(d.aba_left, r.aba_left);
        assert_eq!(phase_delays().collect::<Vec<_>>(), [0.0, 0.25, 0.5, 0.75]);
        // A delay does not overflow on large samples, nor lose small ones, and a copy that
        // overshoots the largest float (a step to it rings past it) is none.
        let big: Vec<f64> = (0..64).map(|i| if i == 32 { 1e300 } else { 1.0 }).collect();
        assert!(fractional_delay(&big, 0.5).iter().all(|v| v.is_finite()));
        for level in [1e308, f64::MAX / 2.0, 1e-310] {
            let flat = fractional_delay(&[level; 64], 0.5);
            assert!(flat.iter().all(|v| (v / level - 1.0).abs() < 1e-9), "{level}: {flat:?}");
        }
        r.aba_left = Some((0..64).map(|i| if i < 32 { 0.0 } else { f64::MAX }).collect());
        assert!(delayed(&r, 0.5).is_none());
        r.aba_left = Some(vec![0.0; 63]);
        assert!(delayed(&r, 0.5).is_none(), "a channel shorter than the record");
    }
}
