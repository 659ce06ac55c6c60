//! The quiet stretches' statistics: per block of track, each side's envelope level (median)
//! and peak (largest), and from the blocks around it the noise floor and the detection
//! threshold.
//!
//! An impact's ring-down lasts well under a metre of track, and welds lie at least 25 m apart
//! (the shortest rail strings), so over the [`FLOOR_SPAN_M`] around a block nearly all blocks
//! are quiet: the median of their levels is the floor, and the median and robust spread
//! (1.4826·MAD) of their peaks say how high quiet track reaches. A block's threshold is that
//! median peak plus `threshold_sigmas` spreads: set by the roughness and noise of the stretch
//! itself, not raised by the impacts in it.

use crate::signal::median_mut;

/// Length of a block of track, m: short against the span (a hundred blocks), long enough to
/// hold a few hundred samples at 25.6 kHz and 300 km/h for a stable median.
pub const BLOCK_M: f64 = 0.5;

/// The span of track whose blocks set a block's floor and threshold, m: twice the shortest
/// rail string (25 m), so at most a few welds and a few percent of its blocks ring.
pub const FLOOR_SPAN_M: f64 = 50.0;

/// Blocks of the held track: sample ranges and each side's statistics.
#[derive(Debug, Default)]
pub struct Blocks {
    /// Sample range `[lo, hi)` of each block (vector indices of the held track).
    pub range: Vec<(usize, usize)>,
    /// Each block's number along the record: its distance over [`BLOCK_M`], rounded down.
    pub id: Vec<i64>,
    /// Per channel (the left and right envelopes, then the matched filters' statistic): median
    /// of each block (empty without the channel).
    pub level: Vec<Vec<f64>>,
    /// Per channel: largest value of each block.
    pub peak: Vec<Vec<f64>>,
    /// Per channel: noise floor (median level over the span).
    pub floor: Vec<Vec<f64>>,
    /// Per channel: detection threshold.
    pub threshold: Vec<Vec<f64>>,
}

impl Blocks {
    /// Splits the held track at whole blocks of distance and measures each channel (a value
    /// per sample; NaN where it has none), its threshold `sigmas[k]` quiet spreads up.
    pub fn new(distance_m: &[f64], channels: &[Option<&[f64]>], sigmas: &[f64]) -> Blocks {
        let mut b = Blocks::default();
        let k = channels.len();
        (b.level, b.peak, b.floor, b.threshold) = (vec![vec![]; k], vec![vec![]; k], vec![vec![]; k], vec![vec![]; k]);
        let mut lo = 0;
        while lo < distance_m.len() {
            let id = (distance_m[lo] / BLOCK_M).floor() as i64;
            let end_m = (id + 1) as f64 * BLOCK_M;
            let hi = lo + distance_m[lo..].partition_point(|&d| d < end_m).max(1);
            b.range.push((lo, hi));
            b.id.push(id);
            lo = hi;
        }
        let half = (0.5 * FLOOR_SPAN_M / BLOCK_M).round() as i64;
        for (k, e) in channels.iter().enumerate() {
            let Some(e) = e else { continue };
            let mut scratch = Vec::new();
            for &(lo, hi) in &b.range {
                scratch.clear();
                scratch.extend(e[lo..hi].iter().copied().filter(|v| v.is_finite()));
                b.peak[k].push(scratch.iter().copied().fold(f64::NAN, f64::max));
                b.level[k].push(median_mut(&mut scratch));
            }
            // The span around each block, by block number (two pointers: ids increase), its
            // finite levels and peaks kept sorted as it slides.
            let (mut first, mut last) = (0usize, 0usize);
            let (mut levels, mut peaks) = (Sorted::default(), Sorted::default());
            levels.insert(b.level[k][0]);
            peaks.insert(b.peak[k][0]);
            for j in 0..b.range.len() {
                while b.id[first] < b.id[j] - half {
                    levels.remove(b.level[k][first]);
                    peaks.remove(b.peak[k][first]);
                    first += 1;
                }
                while last + 1 < b.range.len() && b.id[last + 1] <= b.id[j] + half {
                    last += 1;
                    levels.insert(b.level[k][last]);
                    peaks.insert(b.peak[k][last]);
                }
                b.floor[k].push(levels.median());
                b.threshold[k].push(quiet_threshold_sorted(&peaks.0, sigmas[k]));
            }
        }
        b
    }
}

/// The finite values of a span of blocks, in ascending (total) order.
#[derive(Default)]
struct Sorted(Vec<f64>);

impl Sorted {
    fn insert(&mut self, v: f64) {
        if v.is_finite() {
            let i = self.0.partition_point(|x| x.total_cmp(&v).is_lt());
            self.0.insert(i, v);
        }
    }

    /// Removes one value equal to `v` (in the total order: the same bits).
    fn remove(&mut self, v: f64) {
        if v.is_finite() {
            let i = self.0.partition_point(|x| x.total_cmp(&v).is_lt());
            debug_assert!(self.0[i].total_cmp(&v).is_eq(), "a value of the span");
            self.0.remove(i);
        }
    }

    /// As [`crate::signal::median`] of the values: the middle one, or the mean of the two.
    fn median(&self) -> f64 {
        let v = &self.0;
        match v.len() {
            0 => f64::NAN,
            n if n % 2 == 1 => v[n / 2],
            n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
        }
    }
}

/// The threshold `sigmas` spreads above the quiet blocks' median peak, both read from the
/// lower half of the span's peaks only: the quartile q₂₅ and the median q₅₀ give the quiet
/// spread σ = (q₅₀ − q₂₅)/0.6745 and the quiet median q₂₅ + 0.6745σ (Gaussian quantiles). So
/// the events — loud blocks, the upper tail — do not raise it while they are fewer than half
/// the span's blocks (a short record crowded with welds: three in 9 m), and on a quiet span it
/// is the median plus `sigmas` standard deviations.
pub fn quiet_threshold(peaks: &mut [f64], sigmas: f64) -> f64 {
    peaks.sort_unstable_by(f64::total_cmp);
    quiet_threshold_sorted(peaks, sigmas)
}

/// [`quiet_threshold`] of peaks in ascending order.
fn quiet_threshold_sorted(peaks: &[f64], sigmas: f64) -> f64 {
    if peaks.is_empty() {
        return f64::NAN;
    }
    let q = |p: f64| peaks[((peaks.len() - 1) as f64 * p).round() as usize];
    let (q25, q50) = (q(0.25), q(0.5));
    const Z25: f64 = 0.6745;
    let sigma = (q50 - q25) / Z25;
    q25 + (Z25 + sigmas) * sigma
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_follow_the_distance_and_an_impact_does_not_raise_its_threshold() {
        // 100 m at 1 cm a sample; a quiet envelope of 1 ± 0.1 with one loud metre at 40 m.
        let d: Vec<f64> = (0..10_000).map(|i| i as f64 * 0.01).collect();
        let e: Vec<f64> = d.iter().map(|&x| if (40.0..41.0).contains(&x) { 50.0 } else { 1.0 + 0.1 * (x * 37.0).sin() }).collect();
        let b = Blocks::new(&d, &[Some(&e), None], &[6.0, 6.0]);
        assert_eq!(b.range.len(), 200);
        assert!(b.range.iter().all(|&(lo, hi)| hi - lo == 50));
        assert_eq!(b.id[81], 81);
        assert!(b.level[1].is_empty() && b.threshold[1].is_empty());
        // The loud blocks (80, 81) stand far above the threshold their span gives.
        assert!(b.peak[0][80] > 10.0 * b.threshold[0][80]);
        // The threshold near the impact is within a few percent of one far from it.
        let (near, far) = (b.threshold[0][80], b.threshold[0][150]);
        assert!((near / far - 1.0).abs() < 0.05, "{near} {far}");
        assert!(far > 1.0 && far < 2.0, "{far}");
        assert!((b.floor[0][80] - 1.0).abs() < 0.1);
    }
}
