//! The quiet stretches' statistics: per block of track, each channel's peak (its largest
//! finite value), and from the blocks around it the detection threshold.
//!
//! An impact's ring-down lasts well under a metre of track, and welds lie at least 25 m apart
//! (the shortest rail strings), so over the [`FLOOR_SPAN_M`] around a block nearly all blocks
//! are quiet: the median and robust spread of their peaks say how high quiet track reaches.
//! A block's threshold is that median peak plus `threshold_sigmas` spreads: set by the
//! roughness and noise of the stretch itself, not raised by the impacts in it — also where the
//! span is a short record crowded with welds and most of its blocks ring ([`quiet_threshold`]
//! first sets the loud blocks aside).

/// Length of a block of track, m: short against the span (a hundred blocks), long enough to
/// hold a few hundred samples at 25.6 kHz and 300 km/h, so that a block's peak is the largest
/// of many envelope values (a 1 ms window is 4 cm of track at 150 km/h).
pub const BLOCK_M: f64 = 0.5;

/// The span of track whose blocks set a block's threshold, m (the quiet floor's span): twice
/// the shortest rail string (25 m), so at most a few welds and a few percent of its blocks ring.
pub const FLOOR_SPAN_M: f64 = 50.0;

/// Blocks of the held track: sample ranges and each channel's peaks and thresholds.
#[derive(Debug, Default)]
pub struct Blocks {
    /// Sample range `[lo, hi)` of each block (vector indices of the held track).
    pub range: Vec<(usize, usize)>,
    /// Each block's number along the record: its distance over [`BLOCK_M`], rounded down.
    pub id: Vec<i64>,
    /// Per channel (the left and right envelopes, then the matched filters' statistic): largest
    /// finite value of each block (empty without the channel).
    pub peak: Vec<Vec<f64>>,
    /// Per channel: detection threshold.
    pub threshold: Vec<Vec<f64>>,
}

impl Blocks {
    /// Splits the held track at whole blocks of distance and measures each channel (a value
    /// per sample; NaN where it has none), its threshold `sigmas[k]` quiet spreads up.
    pub fn new(distance_m: &[f64], channels: &[Option<&[f64]>], sigmas: &[f64]) -> Blocks {
        let mut b = Blocks::default();
        let k = channels.len();
        (b.peak, b.threshold) = (vec![vec![]; k], vec![vec![]; k]);
        let mut lo = 0;
        while lo < distance_m.len() {
            let id = (distance_m[lo] / BLOCK_M).floor() as i64;
            let end_m = (id + 1) as f64 * BLOCK_M;
            let hi = lo + distance_m[lo..].partition_point(|&d| d < end_m).max(1);
            b.range.push((lo, hi));
            b.id.push(id);
            lo = hi;
        }
        for (k, e) in channels.iter().enumerate() {
            if let Some(e) = e {
                b.measure(k, e, sigmas[k], 1);
            }
        }
        b
    }
}

impl Blocks {
    /// Measures channel `k` (a value per held sample; NaN where it has none): its peak per
    /// block, and its threshold `sigmas` quiet spreads up over each block's span, NaN (the
    /// channel not read there) where fewer than `min_values` blocks of the span have a value:
    /// a channel left out around loud stretches ([`super::whitened`]) may keep only a few
    /// blocks of a span, and quantiles of a few peaks do not give a quiet level and spread.
    pub fn measure(&mut self, k: usize, e: &[f64], sigmas: f64, min_values: usize) {
        if self.range.is_empty() {
            return;
        }
        let half = (0.5 * FLOOR_SPAN_M / BLOCK_M).round() as i64;
        self.peak[k] = self.range.iter().map(|&(lo, hi)| finite_max(&e[lo..hi])).collect();
        self.threshold[k].clear();
        // The span around each block, by block number (two pointers: ids increase), its
        // finite peaks kept sorted as it slides.
        let (mut first, mut last) = (0usize, 0usize);
        let mut peaks = Sorted::default();
        peaks.insert(self.peak[k][0]);
        for j in 0..self.range.len() {
            while self.id[first] < self.id[j] - half {
                peaks.remove(self.peak[k][first]);
                first += 1;
            }
            while last + 1 < self.range.len() && self.id[last + 1] <= self.id[j] + half {
                last += 1;
                peaks.insert(self.peak[k][last]);
            }
            // The span's finite peaks are the sorted ones.
            self.threshold[k].push(if peaks.0.len() < min_values { f64::NAN } else { quiet_threshold_sorted(&peaks.0, sigmas) });
        }
    }

    /// Per sample, whether any of `channels` (those measured, as in [`Blocks::new`]) passes its
    /// block's threshold there, from sample `from[k]` of channel k on.
    pub fn above(&self, channels: &[Option<&[f64]>], from: &[usize]) -> Vec<bool> {
        let n = self.range.last().map_or(0, |r| r.1);
        let mut above = vec![false; n];
        for (k, c) in channels.iter().enumerate() {
            let Some(c) = c else { continue };
            for (j, &(lo, hi)) in self.range.iter().enumerate() {
                let thr = self.threshold[k][j];
                for i in lo.max(from[k])..hi {
                    above[i] |= c[i] > thr;
                }
            }
        }
        above
    }
}

/// The largest finite value of `x` (NaN when it has none): four running maxima side by side,
/// then theirs (the largest of a set does not depend on the order it is read in).
fn finite_max(x: &[f64]) -> f64 {
    let keep = |m: f64, v: f64| if v.is_finite() && !(v <= m) { v } else { m };
    let mut lanes = [f64::NAN; 4];
    let chunks = x.chunks_exact(4);
    let tail = chunks.remainder();
    for c in chunks {
        for l in 0..4 {
            lanes[l] = keep(lanes[l], c[l]);
        }
    }
    let m = tail.iter().fold(lanes[0], |m, &v| keep(m, v));
    lanes[1..].iter().fold(m, |m, &v| keep(m, v))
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
}

/// The threshold `sigmas` spreads above the quiet blocks' median peak, read in two steps so
/// that the loud blocks do not raise it even when they are most of a short span.
///
/// The quiet level and spread come from Gaussian quantiles of the sorted peaks: between the
/// quantiles p₁ < p₂ lie (z(p₂) − z(p₁)) standard deviations, and q(p₂) lies z(p₂) of them
/// from the median. Loud blocks (the impacts' ring-down) are the upper tail, so a pair of
/// lower quantiles reads quiet blocks only while the loud ones are fewer than 1 − p₂ of the
/// span: the pair (q₂₅, q₅₀) while they are under half of it. A long span has at most a
/// few percent loud blocks (welds lie 25 m or more apart), but a short record crowded with
/// welds does not: four 2.8 m clips joined, a weld every 2.8 m each ringing about 1.2 m, are
/// 23 blocks of which 13 are loud, and the median peak is an impact's.
///
/// 1. **Which blocks are quiet**: from the pair (q₁₀, q₂₅), which reads quiet blocks while the
///    loud ones are under three quarters of the span, σ₁ = (q₂₅ − q₁₀)/(z₇₅ − z₉₀) and the
///    median q₂₅ + z₇₅σ₁ give a first threshold `sigmas` σ₁ above it; the blocks below it
///    are the quiet ones (all of them when q₁₀ = q₂₅: tied lower quantiles, a dead channel's
///    zeros, have no spread to tell them by). This pair is not used for the threshold itself: from a quarter of
///    the blocks it scatters more than the median does, and it reads the lower tail of the
///    peaks, where a block's largest value (skewed to the right) is compressed.
/// 2. **The threshold**: the pair (q₂₅, q₅₀) of the quiet blocks alone, σ = (q₅₀ − q₂₅)/z₇₅
///    and the median q₂₅ + z₇₅σ, the threshold `sigmas` σ above it. On a long quiet span the
///    first step sets aside only the few loud blocks, so this is the pair of all the span's
///    peaks as before, less their loud upper tail.
///
/// z₇₅ = 0.6745 and z₉₀ = 1.2816 are the standard normal's 75 % and 90 % quantiles. On a quiet
/// span it is the median plus `sigmas` standard deviations.
pub fn quiet_threshold(peaks: &mut [f64], sigmas: f64) -> f64 {
    peaks.sort_unstable_by(f64::total_cmp);
    quiet_threshold_sorted(peaks, sigmas)
}

/// [`quiet_threshold`] of peaks in ascending order.
fn quiet_threshold_sorted(peaks: &[f64], sigmas: f64) -> f64 {
    if peaks.is_empty() {
        return f64::NAN;
    }
    // The first step: the quiet blocks are a prefix of the sorted peaks.
    let (q10, q25) = (quantile(&peaks, 0.10), quantile(&peaks, 0.25));
    let sigma_1 = (q25 - q10) / (Z90 - Z75);
    let first = q25 + (Z75 + sigmas) * sigma_1;
    // Tied lower quantiles (a dead channel's zeros) have no spread to tell loud from quiet by:
    // every block is kept, as the pair of all the peaks reads them.
    let quiet = if sigma_1 > 0.0 { &peaks[..peaks.partition_point(|&p| p <= first).max(1)] } else { &peaks[..] };
    // The second: the threshold from the quiet blocks' quartile and median.
    let (q25, q50) = (quantile(quiet, 0.25), quantile(quiet, 0.5));
    let sigma = (q50 - q25) / Z75;
    q25 + (Z75 + sigmas) * sigma
}

/// The standard normal's 75 % quantile.
const Z75: f64 = 0.6745;
/// The standard normal's 90 % quantile.
const Z90: f64 = 1.2816;

/// The `p` quantile of `sorted` (not empty): its element nearest rank `(n − 1)·p`.
fn quantile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_blocks_peak_is_its_largest_finite_value() {
        let x: Vec<f64> = (0..23).map(|i| ((i * 7 % 11) as f64 - 5.0) * 0.5).collect();
        for n in 0..x.len() {
            let expected = x[..n].iter().copied().fold(f64::NAN, f64::max);
            assert_eq!(finite_max(&x[..n]).to_bits(), expected.to_bits(), "{n}");
        }
        assert_eq!(finite_max(&[f64::NAN, 2.0, f64::INFINITY, -1.0, f64::NAN]), 2.0);
        assert!(finite_max(&[f64::NAN, f64::NEG_INFINITY]).is_nan());
        assert_eq!(finite_max(&[-3.0, -2.0, -7.0, -1.5, -9.0]), -1.5);
    }

    #[test]
    fn no_track_is_no_blocks() {
        let b = Blocks::new(&[], &[Some(&[]), None], &[6.0, 6.0]);
        assert!(b.range.is_empty() && b.peak.iter().all(Vec::is_empty) && b.threshold.iter().all(Vec::is_empty));
    }

    #[test]
    fn blocks_follow_the_distance_and_an_impact_does_not_raise_its_threshold() {
        // 100 m at 1 cm a sample; a quiet envelope of 1 ± 0.1 with one loud metre at 40 m.
        let d: Vec<f64> = (0..10_000).map(|i| i as f64 * 0.01).collect();
        let e: Vec<f64> = d.iter().map(|&x| if (40.0..41.0).contains(&x) { 50.0 } else { 1.0 + 0.1 * (x * 37.0).sin() }).collect();
        let b = Blocks::new(&d, &[Some(&e), None], &[6.0, 6.0]);
        assert_eq!(b.range.len(), 200);
        assert!(b.range.iter().all(|&(lo, hi)| hi - lo == 50));
        assert_eq!(b.id[81], 81);
        assert!(b.peak[1].is_empty() && b.threshold[1].is_empty());
        // The loud blocks (80, 81) stand far above the threshold their span gives.
        assert!(b.peak[0][80] > 10.0 * b.threshold[0][80]);
        // The threshold near the impact is within a few percent of one far from it.
        let (near, far) = (b.threshold[0][80], b.threshold[0][150]);
        assert!((near / far - 1.0).abs() < 0.05, "{near} {far}");
        assert!(far > 1.0 && far < 2.0, "{far}");
    }

    /// The quiet spans' pair (q₂₅, q₅₀) of all the peaks, as the threshold read before the
    /// loud blocks were set aside.
    fn all_peaks_threshold(mut peaks: Vec<f64>, sigmas: f64) -> f64 {
        peaks.sort_unstable_by(f64::total_cmp);
        let (q25, q50) = (quantile(&peaks, 0.25), quantile(&peaks, 0.5));
        let sigma = (q50 - q25) / Z75;
        q25 + (Z75 + sigmas) * sigma
    }

    #[test]
    fn a_quiet_span_keeps_its_threshold_and_loud_blocks_do_not_raise_it() {
        // 100 quiet peaks of 1 ± 0.1: every one is quiet, the threshold is the pair of all.
        let quiet: Vec<f64> = (0..100).map(|i| 1.0 + 0.1 * (i as f64 * 1.7).sin()).collect();
        let t = quiet_threshold(&mut quiet.clone(), 6.0);
        assert_eq!(t, all_peaks_threshold(quiet.clone(), 6.0));
        // 60 of 100 blocks loud (a short record crowded with welds): set aside, the threshold
        // is that of the 40 quiet blocks alone; read from all the peaks it would be among them.
        let mut crowded: Vec<f64> = quiet[..40].to_vec();
        crowded.extend((0..60).map(|i| 20.0 + 5.0 * i as f64));
        let c = quiet_threshold(&mut crowded.clone(), 6.0);
        assert_eq!(c, quiet_threshold(&mut quiet[..40].to_vec(), 6.0));
        assert!(c > 1.1 && c < 2.0, "{c}");
        assert!(all_peaks_threshold(crowded, 6.0) > 20.0);
        // Three loud blocks in four are the most it sets aside.
        let mut most: Vec<f64> = quiet[..30].to_vec();
        most.extend((0..70).map(|i| 20.0 + 5.0 * i as f64));
        assert!(quiet_threshold(&mut most, 6.0) < 2.0);
        // A third of the blocks dead (zero): no spread below the quartile, all blocks kept, and
        // no quiet block passes.
        let mut dead = vec![0.0; 33];
        dead.extend_from_slice(&quiet[..67]);
        let d = quiet_threshold(&mut dead.clone(), 6.0);
        assert_eq!(d, all_peaks_threshold(dead, 6.0));
        assert!(d > 1.1, "{d}");
    }

    #[test]
    fn four_welds_in_eleven_metres_each_pass_the_threshold() {
        // Four 2.8 m clips joined: a weld 1.8 m into each, ringing (50 → 5, decaying) for 1.2 m.
        let clip_m = 2.8;
        let d: Vec<f64> = (0..1120).map(|i| i as f64 * 0.01).collect();
        let e: Vec<f64> = d
            .iter()
            .map(|&x| {
                let after = x % clip_m - 1.8;
                if (0.0..1.2).contains(&after) { 50.0 * (-after / 0.5).exp() } else { 1.0 + 0.1 * (x * 37.0).sin() }
            })
            .collect();
        let b = Blocks::new(&d, &[Some(&e)], &[6.0]);
        // More than half the blocks ring.
        let loud = b.peak[0].iter().filter(|&&p| p > 2.0).count();
        assert!(2 * loud > b.range.len(), "{loud} of {}", b.range.len());
        for k in 0..4 {
            let j = b.id.iter().position(|&id| id as f64 * BLOCK_M >= 1.8 + k as f64 * clip_m - BLOCK_M).unwrap();
            assert!(b.peak[0][j] > 10.0 * b.threshold[0][j], "weld {k}: block {j}");
        }
        // The threshold is the quiet track's: near the long quiet record's one.
        assert!(b.threshold.iter().flatten().all(|&t| t > 1.0 && t < 2.0), "{:?}", b.threshold[0]);
    }
}
