//! The matched filters' detection statistic along a whole trace by FFT correlation.
//!
//! Along a long record the statistic reads every filter of the speed band for a weld on each
//! rail at every grid point: 4 correlations of `window_len()` taps per filter and point.
//! Overlap-save does them in blocks of [`FFT_LEN`] points: one forward transform of both
//! rails at once (left + i·right), then per filter one inverse transform that gives both
//! rails' responses at once (left's + i·right's, each real). The per-event features
//! ([`super::scan`]) keep the direct sums, so a verdict does not depend on this; the statistic
//! differs from the direct sums by rounding alone (a test bounds it). A one-channel record's
//! one-box filters go two to a transform instead (one's response + i·the other's).

use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

use super::{Filter, window_len};

/// Grid points a block transforms (a power of two): `FFT_LEN - window_len() + 1` responses a
/// block, 95 % of the block at 100 taps.
pub const FFT_LEN: usize = 2048;

/// Into `out[s]`, for every window start `s` in `0..=len - n` (n = [`window_len`]), the
/// larger of `out[s]` and every filter's response read for a weld on either rail: for the
/// left rail the own box on `left` and the other box on `right`, for the right rail the
/// boxes swapped. `left` and `right` are finite and of one length, at least n.
pub fn strongest_two_box(left: &[f64], right: &[f64], filters: &[&Filter], out: &mut [f64]) {
    let n = window_len();
    let mut blocks = Blocks::new(left.len());
    // Each filter's boxes as conjugate spectra.
    let spectra: Vec<[Vec<Complex<f64>>; 2]> = filters
        .iter()
        .map(|f| {
            let (own, other) = f.weights.split_at(n);
            [blocks.conj_spectrum(own), blocks.conj_spectrum(other)]
        })
        .collect();
    blocks.run(left, Some(right), out, spectra.len(), |j, xl, xr, y| {
        let [own, other] = &spectra[j];
        for k in 0..y.len() {
            let on_left = xl[k] * own[k] + xr[k] * other[k];
            let on_right = xr[k] * own[k] + xl[k] * other[k];
            // on_left + i·on_right
            y[k] = Complex::new(on_left.re - on_right.im, on_left.im + on_right.re);
        }
    });
}

/// As [`strongest_two_box`] for one-box filters on a one-channel record's ABA `own`: two
/// filters a transform (the first's response + i·the second's).
pub fn strongest_one_box(own: &[f64], filters: &[&Filter], out: &mut [f64]) {
    let mut blocks = Blocks::new(own.len());
    let spectra: Vec<Vec<Complex<f64>>> = filters.iter().map(|f| blocks.conj_spectrum(&f.weights)).collect();
    // Pairs of filters; an odd last one paired with itself.
    let pairs: Vec<[&Vec<Complex<f64>>; 2]> = spectra.chunks(2).map(|c| [&c[0], c.last().unwrap_or(&c[0])]).collect();
    blocks.run(own, None, out, pairs.len(), |j, x, _, y| {
        let [a, b] = pairs[j];
        for k in 0..y.len() {
            let (ra, rb) = (x[k] * a[k], x[k] * b[k]);
            // ra + i·rb
            y[k] = Complex::new(ra.re - rb.im, ra.im + rb.re);
        }
    });
}

/// Overlap-save over a trace of `len` grid points in blocks of m points.
struct Blocks {
    len: usize,
    m: usize,
    forward: Arc<dyn Fft<f64>>,
    inverse: Arc<dyn Fft<f64>>,
    scratch: Vec<Complex<f64>>,
}

impl Blocks {
    fn new(len: usize) -> Blocks {
        let m = if len < FFT_LEN { len.next_power_of_two() } else { FFT_LEN };
        let mut planner = FftPlanner::<f64>::new();
        let forward = planner.plan_fft_forward(m);
        let inverse = planner.plan_fft_inverse(m);
        let scratch = vec![Complex::default(); forward.get_inplace_scratch_len().max(inverse.get_inplace_scratch_len())];
        Blocks { len, m, forward, inverse, scratch }
    }

    /// conj(DFT(w zero-padded to m)) / m: a correlation, with the inverse's 1/m.
    fn conj_spectrum(&mut self, w: &[f64]) -> Vec<Complex<f64>> {
        let mut s: Vec<Complex<f64>> = (0..self.m).map(|i| Complex::new(w.get(i).copied().unwrap_or(0.0), 0.0)).collect();
        self.forward.process_with_scratch(&mut s, &mut self.scratch);
        let scale = 1.0 / self.m as f64;
        s.iter_mut().for_each(|c| *c = c.conj() * scale);
        s
    }

    /// Block by block: the spectra of `a` and of `b` (zero without one), then for each
    /// output j < `outputs` the spectrum `fill(j, a's, b's, y)` sets, transformed back: its
    /// real and imaginary parts are two responses (real ones), and the larger of them and
    /// `out[s]` goes into `out[s]`.
    fn run(&mut self, a: &[f64], b: Option<&[f64]>, out: &mut [f64], outputs: usize, fill: impl Fn(usize, &[Complex<f64>], &[Complex<f64>], &mut [Complex<f64>])) {
        let (m, n) = (self.m, window_len());
        debug_assert!(b.is_none_or(|b| b.len() == self.len) && self.len >= n && out.len() == self.len - n + 1);
        let per_block = m - n + 1;
        let mut both = vec![Complex::default(); m];
        let (mut xa, mut xb) = (vec![Complex::default(); m], vec![Complex::default(); m]);
        let mut y = vec![Complex::default(); m];
        let mut s0 = 0;
        while s0 < out.len() {
            let count = per_block.min(out.len() - s0);
            let end = (s0 + m).min(self.len);
            for (i, z) in both.iter_mut().enumerate() {
                let t = s0 + i;
                *z = if t < end { Complex::new(a[t], b.map_or(0.0, |b| b[t])) } else { Complex::default() };
            }
            self.forward.process_with_scratch(&mut both, &mut self.scratch);
            // The two real signals' spectra from the one complex one.
            for k in 0..m {
                let (z, zc) = (both[k], both[(m - k) % m].conj());
                xa[k] = (z + zc) * 0.5;
                xb[k] = (z - zc) * Complex::new(0.0, -0.5);
            }
            for j in 0..outputs {
                fill(j, &xa, &xb, &mut y);
                self.inverse.process_with_scratch(&mut y, &mut self.scratch);
                for (o, v) in out[s0..s0 + count].iter_mut().zip(&y) {
                    let z = v.re.max(v.im);
                    if !(*o >= z) {
                        *o = z;
                    }
                }
            }
            s0 += per_block;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::{Filter, dot, window_len};
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn filter(rng: &mut ChaCha8Rng, boxes: usize) -> Filter {
        let weights = (0..boxes * window_len()).map(|_| rng.gen_range(-1.0..1.0)).collect();
        Filter { speed_band: 0, convex: true, lambda_band: 0, welds: 100, weights, cross_rail: vec![], same_rail: vec![], response_per_mm: 1.0 }
    }

    /// The direct sums: every filter on each rail, its own box there and its other box on the
    /// other rail, the largest.
    fn direct(left: &[f64], right: &[f64], filters: &[&Filter]) -> Vec<f64> {
        let n = window_len();
        (0..=left.len() - n)
            .map(|s| {
                let mut best = f64::NAN;
                for f in filters {
                    let (own, other) = f.weights.split_at(n);
                    for (a, b) in [(left, right), (right, left)] {
                        let z = dot(&a[s..s + n], own) + dot(&b[s..s + n], other);
                        if !(best >= z) {
                            best = z;
                        }
                    }
                }
                best
            })
            .collect()
    }

    #[test]
    fn the_fft_statistic_is_the_direct_sums_to_rounding_at_every_length_for_both_layouts() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let filters: Vec<Filter> = (0..6).map(|_| filter(&mut rng, 2)).collect();
        let refs: Vec<&Filter> = filters.iter().collect();
        let n = window_len();
        // One window; shorter than a block; a block; several blocks with a ragged last one.
        for len in [n, 1000, FFT_LEN, FFT_LEN + n - 1, 3 * FFT_LEN + 517] {
            let left: Vec<f64> = (0..len).map(|_| rng.gen_range(-3.0..3.0)).collect();
            let right: Vec<f64> = (0..len).map(|_| rng.gen_range(-3.0..3.0)).collect();
            let want = direct(&left, &right, &refs);
            let mut got = vec![f64::NAN; len - n + 1];
            strongest_two_box(&left, &right, &refs, &mut got);
            let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let worst = want.iter().zip(&got).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(worst <= 1e-12 * scale, "len {len}: {worst} against {scale}");
        }
        // One-box filters, an odd number of them, on one rail.
        let filters: Vec<Filter> = (0..5).map(|_| filter(&mut rng, 1)).collect();
        let refs: Vec<&Filter> = filters.iter().collect();
        for len in [n, 1500, 2 * FFT_LEN + 33] {
            let own: Vec<f64> = (0..len).map(|_| rng.gen_range(-3.0..3.0)).collect();
            let want: Vec<f64> = (0..=len - n).map(|s| refs.iter().map(|f| dot(&own[s..s + n], &f.weights)).fold(f64::NAN, f64::max)).collect();
            let mut got = vec![f64::NAN; len - n + 1];
            strongest_one_box(&own, &refs, &mut got);
            let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let worst = want.iter().zip(&got).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(worst <= 1e-12 * scale, "one box, len {len}: {worst} against {scale}");
        }
        // A value already larger is kept.
        let mut got = vec![1e9; 10];
        strongest_one_box(&vec![1.0; n + 9], &refs, &mut got);
        assert!(got.iter().all(|&v| v == 1e9));
    }
}
