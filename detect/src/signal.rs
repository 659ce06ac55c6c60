//! Small signal helpers shared by the impact finder, the features and the report's spectra.

/// First-order IIR high-pass (RC) at `cutoff_hz`, run forward from a zero state that
/// starts at the first sample (so a constant offset gives no start transient).
pub fn high_pass(x: &[f64], sample_rate_hz: f64, cutoff_hz: f64) -> Vec<f64> {
    high_pass_from(x, sample_rate_hz, cutoff_hz, x.first().copied().unwrap_or(0.0))
}

/// [`high_pass`] started as if the signal had stood forever at its mean over the first period
/// of the cut-off (as [`Biquad::run`] starts), not at its first sample. A long record starts
/// at an arbitrary point of its vibration: started at that one sample, the filter reads the
/// sample's value as the signal's level, and the output carries minus that value, decaying over
/// the filter's time constant (5 ms at 30 Hz), as if an impact had rung at the record's start.
/// The period's mean is the level to within what of the vibration does not average out over
/// it (for a tone f, about its amplitude over π·f·period).
pub fn high_pass_settled(x: &[f64], sample_rate_hz: f64, cutoff_hz: f64) -> Vec<f64> {
    let n = Biquad::period(sample_rate_hz, cutoff_hz).min(x.len().max(1));
    let level = x.iter().take(n).sum::<f64>() / n as f64;
    high_pass_from(x, sample_rate_hz, cutoff_hz, level)
}

/// The first-order high-pass from a zero state, the input having stood at `level` before.
fn high_pass_from(x: &[f64], sample_rate_hz: f64, cutoff_hz: f64, level: f64) -> Vec<f64> {
    let a = high_pass_gain(sample_rate_hz, cutoff_hz);
    let (mut prev_x, mut prev_y) = (level, 0.0);
    x.iter()
        .map(|&xi| {
            prev_y = a * (prev_y + xi - prev_x);
            prev_x = xi;
            prev_y
        })
        .collect()
}

/// The gain `a` of [`high_pass`]: y[i] = a·(y[i−1] + x[i] − x[i−1]).
pub(crate) fn high_pass_gain(sample_rate_hz: f64, cutoff_hz: f64) -> f64 {
    let rc = 1.0 / (2.0 * std::f64::consts::PI * cutoff_hz);
    let dt = 1.0 / sample_rate_hz;
    rc / (rc + dt)
}

/// A second-order Butterworth section (bilinear transform, Q = 1/√2), high- or low-pass.
#[derive(Clone, Copy, Debug)]
pub struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
    /// Gain at 0 Hz: 0 for the high-pass, 1 for the low-pass.
    dc_gain: f64,
    /// Samples a pass's starting level is averaged over: one period of the cut-off.
    settle: usize,
}

impl Biquad {
    pub fn high_pass(sample_rate_hz: f64, cutoff_hz: f64) -> Self {
        let (cos, alpha, a0) = Self::prewarp(sample_rate_hz, cutoff_hz);
        let g = 0.5 * (1.0 + cos) / a0;
        Biquad { b: [g, -2.0 * g, g], a: [-2.0 * cos / a0, (1.0 - alpha) / a0], dc_gain: 0.0, settle: Self::period(sample_rate_hz, cutoff_hz) }
    }

    pub fn low_pass(sample_rate_hz: f64, cutoff_hz: f64) -> Self {
        let (cos, alpha, a0) = Self::prewarp(sample_rate_hz, cutoff_hz);
        let g = 0.5 * (1.0 - cos) / a0;
        Biquad { b: [g, 2.0 * g, g], a: [-2.0 * cos / a0, (1.0 - alpha) / a0], dc_gain: 1.0, settle: Self::period(sample_rate_hz, cutoff_hz) }
    }

    /// One period of `cutoff_hz` in samples (at least one).
    fn period(sample_rate_hz: f64, cutoff_hz: f64) -> usize {
        (sample_rate_hz / cutoff_hz).round().max(1.0) as usize
    }

    fn prewarp(sample_rate_hz: f64, cutoff_hz: f64) -> (f64, f64, f64) {
        let w0 = std::f64::consts::TAU * cutoff_hz / sample_rate_hz;
        let (sin, cos) = w0.sin_cos();
        let alpha = sin / std::f64::consts::SQRT_2;
        (cos, alpha, 1.0 + alpha)
    }

    /// Filters `L` channels (one per lane) in place, forward or backward in time. The pass
    /// starts as if each channel had stood forever at its mean over its first period of the
    /// cut-off, so a constant offset gives no edge transient, and the edge sample's own
    /// ringing is not taken for a level (a single sample of a rough record's ABA is tens of
    /// m/s² off its mean: read as a level, the step it makes, integrated twice, is hundreds of
    /// µm of path reaching a metre into the record). With `integrate_dt` each channel is first
    /// integrated (running trapezoid from zero, step `dt`), in the same pass, and the level is
    /// the integral's.
    pub fn run<const L: usize>(&self, x: &mut [[f64; L]], backward: bool, integrate_dt: Option<f64>) {
        let (b, a) = (self.b, self.a);
        let Some(&first) = (if backward { x.last() } else { x.first() }) else { return };
        let n = self.settle.min(x.len());
        let mut start = [0.0; L];
        let mut head = PassInput::new(first, integrate_dt);
        for k in 0..n {
            let v = head.next(x[if backward { x.len() - 1 - k } else { k }]);
            for l in 0..L {
                start[l] += v[l] / n as f64;
            }
        }
        let dc = self.dc_gain;
        if integrate_dt.is_none() {
            return self.run_plain(x, backward, start, start.map(|v| v * dc));
        }
        let mut inputs = PassInput::new(first, integrate_dt);
        let (mut x1, mut x2) = (start, start);
        let (mut y1, mut y2) = (start.map(|v| v * dc), start.map(|v| v * dc));
        let mut step = |v: &mut [f64; L]| {
            let input = inputs.next(*v);
            for l in 0..L {
                // The feed-forward part and the older feedback term first: only one multiply
                // and one subtraction wait on the previous output.
                let t = b[0] * input[l] + b[1] * x1[l] + b[2] * x2[l] - a[1] * y2[l];
                let y = t - a[0] * y1[l];
                x2[l] = x1[l];
                x1[l] = input[l];
                y2[l] = y1[l];
                y1[l] = y;
                v[l] = y;
            }
        };
        if backward { x.iter_mut().rev().for_each(&mut step) } else { x.iter_mut().for_each(&mut step) }
    }

    /// The pass of [`Biquad::run`] over the samples as they are, its state started at `input`
    /// (the past inputs) and `output` (the past outputs): the same operations in the same order,
    /// the state held in whole arrays so that the lanes run side by side (no per-sample test of
    /// an integration that is not there).
    fn run_plain<const L: usize>(&self, x: &mut [[f64; L]], backward: bool, input: [f64; L], output: [f64; L]) {
        let ([b0, b1, b2], [a0, a1]) = (self.b, self.a);
        let (mut x1, mut x2, mut y1, mut y2) = (input, input, output, output);
        let mut step = |v: &mut [f64; L]| {
            let now = *v;
            let mut y = [0.0; L];
            for l in 0..L {
                let t = b0 * now[l] + b1 * x1[l] + b2 * x2[l] - a1 * y2[l];
                y[l] = t - a0 * y1[l];
            }
            (x2, x1, y2, y1) = (x1, now, y1, y);
            *v = y;
        };
        if backward { x.iter_mut().rev().for_each(&mut step) } else { x.iter_mut().for_each(&mut step) }
    }
}

/// What a pass filters, sample by sample: each sample as it is, or with `dt` its running
/// trapezoid integral from zero (as if the channel had stood at its first sample before).
struct PassInput<const L: usize> {
    dt: Option<f64>,
    prev: [f64; L],
    acc: [f64; L],
}

impl<const L: usize> PassInput<L> {
    fn new(first: [f64; L], dt: Option<f64>) -> Self {
        PassInput { dt, prev: first, acc: [0.0; L] }
    }

    #[inline(always)]
    fn next(&mut self, v: [f64; L]) -> [f64; L] {
        let Some(dt) = self.dt else { return v };
        for l in 0..L {
            self.acc[l] += 0.5 * (self.prev[l] + v[l]) * dt;
            self.prev[l] = v[l];
        }
        self.acc
    }
}

/// [`Biquad::high_pass`] at `cutoff_hz` run forward and then backward over one channel (zero phase,
/// fourth-order magnitude).
pub fn high_pass_zero_phase(x: &[f64], sample_rate_hz: f64, cutoff_hz: f64) -> Vec<f64> {
    let hp = Biquad::high_pass(sample_rate_hz, cutoff_hz);
    let mut y: Vec<[f64; 1]> = x.iter().map(|&v| [v]).collect();
    hp.run(&mut y, false, None);
    hp.run(&mut y, true, None);
    y.into_iter().map(|[v]| v).collect()
}

/// Periodic Hann window of `n` points, `w[i] = ½(1 − cos(2πi/n))`, whose sum is `n/2`: one
/// period of a raised cosine, the point after the last being the next zero. This is the
/// DFT-even form that spectral estimates need: over an `n`-point transform its spectrum has
/// exactly three non-zero bins, so a sinusoid on a bin keeps its amplitude once the sum is
/// divided out, and frames `n/2` apart add up to a constant. A taper that is zero on both end
/// samples of an `m`-sample segment is `hann(m − 1)` with the last sample weighted zero.
pub fn hann(n: usize) -> Vec<f64> {
    (0..n).map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos()).collect()
}

/// Robust level of a signal: 1.4826 × its median absolute deviation from its median (σ for
/// Gaussian data), with one scratch copy.
pub fn robust_sigma(x: &[f64]) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    let mut v = x.to_vec();
    let mid = v.len() / 2;
    let med = *v.select_nth_unstable_by(mid, f64::total_cmp).1;
    for e in &mut v {
        *e = (*e - med).abs();
    }
    1.4826 * *v.select_nth_unstable_by(mid, f64::total_cmp).1
}

/// Centred moving RMS over `half` samples either side (window 2·half+1, shortened at the ends).
pub fn moving_rms(x: &[f64], half: usize) -> Vec<f64> {
    let n = x.len();
    let mut prefix = vec![0.0; n + 1];
    let mut acc = 0.0;
    for (p, &v) in prefix[1..].iter_mut().zip(x) {
        acc += v * v;
        *p = acc;
    }
    let rms = |lo: usize, hi: usize| ((prefix[hi] - prefix[lo]).max(0.0) / (hi - lo) as f64).sqrt();
    let whole = half.saturating_mul(2).saturating_add(1);
    if whole > n {
        return (0..n).map(|i| rms(i.saturating_sub(half), i.saturating_add(half).saturating_add(1).min(n))).collect();
    }
    // The windows that fit whole (samples half..n−half) in one pass over two offset slices of the
    // sums, the same operations as at the ends (and so the same bits), which the compiler can
    // run several at a time.
    let mut out = Vec::with_capacity(n);
    out.extend((0..half).map(|i| rms(0, i + half + 1)));
    let w = whole as f64;
    out.extend(prefix[whole..].iter().zip(&prefix[..=n - whole]).map(|(hi, lo)| ((hi - lo).max(0.0) / w).sqrt()));
    out.extend((n - half..n).map(|i| rms(i - half, n)));
    out
}

/// Median of a slice (NaN when empty); does not reorder the input.
pub fn median(x: &[f64]) -> f64 {
    median_mut(&mut x.to_vec())
}

/// [`median`] of values that may be reordered (no copy).
pub fn median_mut(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    let m = *m;
    if v.len() % 2 == 1 {
        m
    } else {
        let lower = v[..mid].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        0.5 * (lower + m)
    }
}

/// Median absolute deviation from the median, scaled by 1.4826 (σ for Gaussian data).
pub fn mad_sigma(x: &[f64], med: f64) -> f64 {
    let dev: Vec<f64> = x.iter().map(|v| (v - med).abs()).collect();
    1.4826 * median(&dev)
}

/// Dot product in eight independent partial sums (so it vectorises; the sum's order is fixed).
#[inline(always)]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 8];
    let (ca, cb) = (a.chunks_exact(8), b.chunks_exact(8));
    let tail: f64 = ca.remainder().iter().zip(cb.remainder()).map(|(x, y)| x * y).sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    acc.iter().sum::<f64>() + tail
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hann_is_periodic_and_sums_to_half_its_length() {
        let w = hann(512);
        assert!((w.iter().sum::<f64>() - 256.0).abs() < 1e-9);
        assert_eq!(w[0], 0.0);
        assert!((w[256] - 1.0).abs() < 1e-12);
        // Symmetric about n/2: w[i] = w[n − i].
        assert!((1..512).all(|i| (w[i] - w[512 - i]).abs() < 1e-12));
        assert!(hann(0).is_empty());
    }

    #[test]
    fn median_odd_even() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(&[]).is_nan());
    }

    /// A record that starts on the crest of its vibration: started at that sample, the high-pass
    /// takes the crest for the level and its output swings to twice the amplitude over the
    /// first milliseconds; started at its first period's mean it follows the vibration from the
    /// first sample. Both remove a constant offset without a transient.
    #[test]
    fn a_settled_high_pass_has_no_start_transient_from_the_first_sample() {
        let (fs, f, amp) = (25_600.0, 200.0, 100.0);
        let x: Vec<f64> = (0..2560).map(|i| 3.0 + amp * (std::f64::consts::TAU * f * i as f64 / fs).cos()).collect();
        let first_5_ms = |y: &[f64]| y[..128].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let plain = high_pass(&x, fs, 30.0);
        let settled = high_pass_settled(&x, fs, 30.0);
        assert!(first_5_ms(&plain) > 1.6 * amp, "{}", first_5_ms(&plain));
        assert!(first_5_ms(&settled) < 1.1 * amp, "{}", first_5_ms(&settled));
        // Past the transient (10 time constants) the two agree.
        assert!(plain[2000..].iter().zip(&settled[2000..]).all(|(a, b)| (a - b).abs() < 1e-3 * amp));
        let flat = vec![7.0; 1000];
        assert!(high_pass(&flat, fs, 30.0).iter().chain(&high_pass_settled(&flat, fs, 30.0)).all(|v| *v == 0.0));
    }

    #[test]
    fn high_pass_removes_offset_keeps_fast_signal() {
        let fs = 10_000.0;
        let x: Vec<f64> = (0..10_000).map(|i| 5.0 + (2.0 * std::f64::consts::PI * 1000.0 * i as f64 / fs).sin()).collect();
        let y = high_pass(&x, fs, 30.0);
        let tail = &y[5000..];
        let mean = tail.iter().sum::<f64>() / tail.len() as f64;
        let rms = (tail.iter().map(|v| v * v).sum::<f64>() / tail.len() as f64).sqrt();
        assert!(mean.abs() < 0.01, "{mean}");
        assert!((rms - 0.5f64.sqrt()).abs() < 0.02, "{rms}");
    }

    #[test]
    fn butterworth_zero_phase_is_half_power_at_cutoff_and_lanes_are_independent() {
        let (fs, fc) = (10_000.0, 100.0);
        let gain = |f: f64| {
            let x: Vec<f64> = (0..20_000).map(|i| (std::f64::consts::TAU * f * i as f64 / fs).sin()).collect();
            let y = high_pass_zero_phase(&x, fs, fc);
            let rms = |v: &[f64]| (v.iter().map(|a| a * a).sum::<f64>() / v.len() as f64).sqrt();
            rms(&y[5000..15_000]) / rms(&x[5000..15_000])
        };
        // Forward and back: |H|² of a second-order Butterworth, 1/2 at the cut-off.
        assert!((gain(fc) - 0.5).abs() < 0.01, "{}", gain(fc));
        assert!((gain(20.0 * fc) - 1.0).abs() < 0.01, "{}", gain(20.0 * fc));
        assert!(gain(0.2 * fc) < 0.002, "{}", gain(0.2 * fc));
        // Two lanes give each channel exactly what one lane gives it.
        let hp = Biquad::high_pass(fs, fc);
        let a: Vec<f64> = (0..500).map(|i| ((i * 37) % 11) as f64).collect();
        let b: Vec<f64> = (0..500).map(|i| ((i * 13) % 7) as f64 - 3.0).collect();
        let mut two: Vec<[f64; 2]> = a.iter().zip(&b).map(|(&x, &y)| [x, y]).collect();
        let mut one: Vec<[f64; 1]> = b.iter().map(|&y| [y]).collect();
        for backward in [false, true] {
            hp.run(&mut two, backward, Some(1e-4));
            hp.run(&mut one, backward, Some(1e-4));
        }
        assert!(two.iter().zip(&one).all(|(t, o)| t[1] == o[0]));
    }

    #[test]
    fn butterworth_low_pass_keeps_offsets_and_halves_power_at_cutoff() {
        let (fs, fc) = (10_000.0, 500.0);
        let lp = Biquad::low_pass(fs, fc);
        let run = |x: &[f64]| {
            let mut y: Vec<[f64; 1]> = x.iter().map(|&v| [v]).collect();
            lp.run(&mut y, false, None);
            lp.run(&mut y, true, None);
            y.into_iter().map(|[v]| v).collect::<Vec<f64>>()
        };
        // A constant comes through unchanged from the first sample on (no edge transient).
        assert!(run(&[3.0; 400]).iter().all(|v| (v - 3.0).abs() < 1e-9));
        let gain = |f: f64| {
            let x: Vec<f64> = (0..20_000).map(|i| (std::f64::consts::TAU * f * i as f64 / fs).sin()).collect();
            let y = run(&x);
            let rms = |v: &[f64]| (v.iter().map(|a| a * a).sum::<f64>() / v.len() as f64).sqrt();
            rms(&y[5000..15_000]) / rms(&x[5000..15_000])
        };
        assert!((gain(fc) - 0.5).abs() < 0.01, "{}", gain(fc));
        assert!((gain(0.05 * fc) - 1.0).abs() < 0.01, "{}", gain(0.05 * fc));
        assert!(gain(5.0 * fc) < 0.002, "{}", gain(5.0 * fc));
    }

    #[test]
    fn moving_rms_of_constant() {
        let r = moving_rms(&[2.0; 20], 3);
        assert!(r.iter().all(|v| (v - 2.0).abs() < 1e-12));
    }

    #[test]
    fn moving_rms_is_each_windows_rms_bit_for_bit() {
        // Each sample's window, shortened at the ends, summed from the running sum of squares:
        // the same bits whether the window fits whole or not, for windows longer than the signal too.
        let x: Vec<f64> = (0..50).map(|i| (i as f64 * 0.77).sin() * 10.0 + 0.1 * i as f64).collect();
        for n in [0, 1, 2, 6, 7, 8, 50] {
            for half in [0, 1, 3, 4, 30] {
                let x = &x[..n];
                let mut prefix = vec![0.0];
                for v in x {
                    prefix.push(prefix.last().unwrap() + v * v);
                }
                let expected: Vec<u64> = (0..n)
                    .map(|i| {
                        let (lo, hi) = (i.saturating_sub(half), (i + half + 1).min(n));
                        ((prefix[hi] - prefix[lo]).max(0.0) / (hi - lo) as f64).sqrt().to_bits()
                    })
                    .collect();
                assert_eq!(moving_rms(x, half).iter().map(|v| v.to_bits()).collect::<Vec<_>>(), expected, "n {n}, half {half}");
            }
        }
    }
}
