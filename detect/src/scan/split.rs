//! Splitting a candidate stretch into its impacts.
//!
//! A stretch where the channels pass their thresholds (runs closer than [`super::MERGE_M`]
//! joined) can hold more than one impact: after a weld the roughness response and the matched
//! filters' statistic can stay near their thresholds for metres, so two welds 2.5 m apart
//! make one stretch. The stretch is read as a profile, each sample's largest channel value
//! over its block's threshold, and split at its impacts' peaks ([`split`]):
//!
//! - **At least the ring-down apart.** One impact rings down (the P2 resonance, damped within
//!   about 30 ms) within `merge_m` of track; inside it the profile can rise again without a new
//!   impact (modes beating, the matched filters' side lobes, roughness under the tail). A peak
//!   closer than that to a larger one is the same impact.
//! - **A real dip between them.** Past the ring-down, a ring-down's envelope only decays
//!   (exponential damping); a profile that falls to [`DIP_FRACTION`] of the smaller peak and
//!   rises again holds new energy, a second impact. Half is the level the onset rule uses (the
//!   first sample reaching half the event's largest) and the half-maximum width of a peak: two
//!   peaks are separate when their half-maximum stretches do not touch. A profile that stays
//!   above half of the smaller peak between them is one event: so small a dip cannot be told
//!   from roughness riding on a ring-down's tail.
//!
//! Peaks are taken highest first, each against the impacts already taken on either side, so
//! the result does not depend on the order along the track.

/// A peak is an impact of its own where the profile between it and each larger impact falls
/// to this fraction of it (see the module doc).
pub const DIP_FRACTION: f64 = 0.5;

/// Half a period of the slowest P2 resonance (50 Hz), s. The envelope, a 1 ms moving RMS,
/// follows each half cycle of a P2 ring-down (and the matched statistic each alignment with
/// it), dipping between the crests; crests of a 50 Hz ring come every 10 ms, so the profile
/// the stretch is split on is read as its largest over a window this long (half of it either
/// side of each sample) and has no dip inside one ring-down's cycles.
pub const P2_HALF_PERIOD_S: f64 = 0.5 / 50.0;

/// One impact's part of a stretch (indices into the profile).
#[derive(Clone, Debug, PartialEq)]
pub struct Part {
    /// The part `[lo, hi)`: from the deepest dip before its peak to the deepest dip after it
    /// (a dip's sample begins the next part; the stretch's ends for the first and last).
    pub lo: usize,
    pub hi: usize,
    /// The peak's sample.
    pub peak: usize,
}

/// The largest of `x` over a window of `half` samples either side of each sample: the
/// profile as the envelope's window sees it (the matched statistic, read on its 1 cm track
/// grid, swings with the ring's carrier from one grid point to the next; the envelope, a
/// moving RMS over the window, does not).
pub fn window_max(x: &[f64], half: usize) -> Vec<f64> {
    // Monotone deque of indices whose values decrease: the front is the window's largest.
    let n = x.len();
    let mut out = vec![f64::NAN; n];
    let mut q = std::collections::VecDeque::new();
    let mut next = 0;
    for (i, o) in out.iter_mut().enumerate() {
        let hi = (i + half + 1).min(n);
        while next < hi {
            while q.back().is_some_and(|&j: &usize| !(x[j] > x[next])) {
                q.pop_back();
            }
            q.push_back(next);
            next += 1;
        }
        while q.front().is_some_and(|&j| j + half < i) {
            q.pop_front();
        }
        *o = q.front().map_or(f64::NAN, |&j| x[j]);
    }
    out
}

/// The smallest value of a range, by a segment tree (a stretch can be long: a noisy record
/// whose channels pass for metres).
struct RangeMin {
    n: usize,
    tree: Vec<f64>,
}

impl RangeMin {
    fn new(x: &[f64]) -> RangeMin {
        let n = x.len();
        let mut tree = vec![f64::INFINITY; 2 * n];
        tree[n..].copy_from_slice(x);
        for i in (1..n).rev() {
            tree[i] = tree[2 * i].min(tree[2 * i + 1]);
        }
        RangeMin { n, tree }
    }

    /// The smallest of `[lo, hi)`.
    fn min(&self, lo: usize, hi: usize) -> f64 {
        let (mut l, mut r) = (lo + self.n, hi + self.n);
        let mut m = f64::INFINITY;
        while l < r {
            if l & 1 == 1 {
                m = m.min(self.tree[l]);
                l += 1;
            }
            if r & 1 == 1 {
                r -= 1;
                m = m.min(self.tree[r]);
            }
            l /= 2;
            r /= 2;
        }
        m
    }

    /// The sample of the smallest of `[lo, hi)` (the first of equals).
    fn argmin(&self, lo: usize, hi: usize) -> usize {
        let m = self.min(lo, hi);
        (lo..hi).find(|&i| self.tree[self.n + i] <= m).unwrap_or(lo)
    }
}

/// The impacts of a stretch, in order along the track: `profile` (not empty, in thresholds:
/// above 1 passes; NaN counts as no signal) at samples `distance_m` (ascending, m), peaks
/// that pass, at least `merge_m` apart with a dip to [`DIP_FRACTION`] of the smaller between
/// them (see the module doc). One part at least: the whole stretch around its highest peak.
pub fn split(distance_m: &[f64], profile: &[f64], merge_m: f64) -> Vec<Part> {
    let n = profile.len();
    assert!(n > 0 && distance_m.len() == n, "a stretch's profile and distances");
    let p: Vec<f64> = profile.iter().map(|&v| if v.is_finite() { v } else { 0.0 }).collect();
    // Local maxima that pass (the first sample of a plateau), highest first; the stretch's
    // largest sample first of all, so a stretch has its peak whatever its profile.
    let highest = p.iter().copied().fold(f64::MIN, f64::max);
    let mut peaks: Vec<usize> = (0..n)
        .filter(|&i| (i == 0 || p[i] > p[i - 1]) && (p[i] > 1.0 || p[i] >= highest) && {
            let j = (i..n).find(|&j| p[j] != p[i]).unwrap_or(n);
            j == n || p[j] < p[i]
        })
        .collect();
    peaks.sort_by(|&a, &b| p[b].total_cmp(&p[a]).then(a.cmp(&b)));
    let mins = RangeMin::new(&p);
    // Impacts taken so far, in track order.
    let mut taken: Vec<usize> = Vec::new();
    for i in peaks {
        let k = taken.partition_point(|&t| t < i);
        let apart = |t: usize| {
            let (a, b) = (t.min(i), t.max(i));
            (distance_m[b] - distance_m[a]).abs() >= merge_m && mins.min(a, b + 1) <= DIP_FRACTION * p[i]
        };
        let left_ok = k == 0 || apart(taken[k - 1]);
        let right_ok = k == taken.len() || apart(taken[k]);
        if taken.is_empty() || (left_ok && right_ok) {
            taken.insert(k, i);
        }
    }
    // The parts: cut at the deepest dip between neighbouring impacts.
    let cuts: Vec<usize> = taken.windows(2).map(|w| mins.argmin(w[0], w[1] + 1)).collect();
    taken
        .iter()
        .enumerate()
        .map(|(k, &peak)| {
            let lo = if k == 0 { 0 } else { cuts[k - 1] };
            let hi = if k == cuts.len() { n } else { cuts[k] };
            Part { lo, hi, peak }
        })
        .collect()
}

/// The half-maximum core `[lo, hi)` of a part `[lo, hi)` of `profile`: the samples around its
/// largest where the profile stays at or above [`DIP_FRACTION`] of it (NaN counts as none).
pub fn half_max_core(profile: &[f64], lo: usize, hi: usize) -> (usize, usize) {
    let v = |i: usize| if profile[i].is_finite() { profile[i] } else { 0.0 };
    let peak = (lo..hi).fold(lo, |best, i| if v(i) > v(best) { i } else { best });
    let half_max = DIP_FRACTION * v(peak);
    let mut c_lo = peak;
    while c_lo > lo && v(c_lo - 1) >= half_max {
        c_lo -= 1;
    }
    let mut c_hi = peak + 1;
    while c_hi < hi && v(c_hi) >= half_max {
        c_hi += 1;
    }
    (c_lo, c_hi)
}

/// Splits `part` in two where the two rails' profiles (`left`, `right`: each rail's own
/// channel over its threshold, as [`split`]'s profile is read) peak at least `merge_m` apart,
/// each standing at under half its own peak where the other rail peaks: welds on opposite rails
/// (staggered joints) whose impacts the first wheel's landing and ring join into one stretch
/// with no dip of the rails' larger profile between them. A weld on both rails, or on one (whose
/// blow the other rail's box feels at the same moment), peaks on both rails at one place and
/// is not split. The split is at the lowest sum of the two rails' profiles between the peaks,
/// each half's peak its rail's.
pub fn split_by_rail(distance_m: &[f64], left: &[f64], right: &[f64], part: &Part, merge_m: f64) -> Option<[Part; 2]> {
    let argmax = |x: &[f64]| (part.lo..part.hi).filter(|&i| x[i].is_finite()).max_by(|&a, &b| x[a].total_cmp(&x[b]));
    let (l, r) = (argmax(left)?, argmax(right)?);
    let apart = (distance_m[l] - distance_m[r]).abs() >= merge_m;
    let own = |x: &[f64], at: usize, other: usize| !(x[other] >= 0.5 * x[at]);
    if !(apart && own(left, l, r) && own(right, r, l)) {
        return None;
    }
    let (first, second) = (l.min(r), l.max(r));
    let sum = |i: usize| left[i].max(0.0) + right[i].max(0.0);
    let cut = (first + 1..second).filter(|&i| sum(i).is_finite()).min_by(|&a, &b| sum(a).total_cmp(&sum(b)))?;
    Some([Part { lo: part.lo, hi: cut, peak: first }, Part { lo: cut, hi: part.hi, peak: second }])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 1 cm samples over `m` metres.
    fn grid(m: f64) -> Vec<f64> {
        (0..(m * 100.0) as usize).map(|i| i as f64 * 0.01).collect()
    }

    /// A ring-down's envelope starting at `at_m`: a 1 cm rise, then decaying by `e` every `decay_m`.
    fn ring(x: f64, at_m: f64, peak: f64, decay_m: f64) -> f64 {
        if x < at_m { 0.0 } else { peak * (-(x - at_m) / decay_m).exp() }
    }

    #[test]
    fn two_impacts_apart_with_a_dip_are_two_parts_each_with_its_own_peak() {
        // Impacts at 1.0 and 3.5 m over a floor of 0.6 (the stretch never falls below it).
        let d = grid(6.0);
        let p: Vec<f64> = d.iter().map(|&x| 0.6 + ring(x, 1.0, 3.0, 0.3) + ring(x, 3.5, 1.6, 0.3)).collect();
        let parts = split(&d, &p, 1.0);
        assert_eq!(parts.len(), 2, "{parts:?}");
        assert_eq!((d[parts[0].peak], d[parts[1].peak]), (1.0, 3.5));
        // Cut at the dip between them, the parts covering the stretch.
        assert_eq!((parts[0].lo, parts[1].hi), (0, d.len()));
        assert_eq!(parts[0].hi, parts[1].lo);
        assert!(d[parts[1].lo] > 1.5 && d[parts[1].lo] < 3.5, "{}", d[parts[1].lo]);
        // Each core is its peak's half maximum: from the peak to where the ring falls to half.
        for part in &parts {
            let (a, b) = half_max_core(&p, part.lo, part.hi);
            assert_eq!(a, part.peak);
            assert!(p[b - 1] >= 0.5 * p[part.peak] && p[b] < 0.5 * p[part.peak]);
        }
    }

    #[test]
    fn one_ring_down_stays_one_part_whatever_rides_on_its_tail() {
        let d = grid(6.0);
        // A slow ring-down (1 m decay) with a ripple: peaks every 0.3 m, none a new impact.
        let p: Vec<f64> = d.iter().map(|&x| 0.5 + ring(x, 1.0, 3.0, 1.0) * (1.0 + 0.3 * (x * 20.0).sin())).collect();
        assert_eq!(split(&d, &p, 1.0).len(), 1);
        // A second peak without a dip to half of it between: one event.
        let q: Vec<f64> = d.iter().map(|&x| 1.0 + ring(x, 1.0, 2.0, 0.3) + ring(x, 3.5, 0.9, 0.3)).collect();
        assert!(q[300] > 0.5 * 1.9, "no dip to half: {}", q[300]);
        assert_eq!(split(&d, &q, 1.0).len(), 1);
        // A dip to half, but closer than the ring-down length: one event.
        let r: Vec<f64> = d.iter().map(|&x| ring(x, 1.0, 3.0, 0.1) + ring(x, 1.6, 2.0, 0.1)).collect();
        assert_eq!(split(&d, &r, 1.0).len(), 1);
        assert_eq!(split(&d, &r, 0.5).len(), 2);
        // A second bump far off with a deep dip, but under the threshold (1): not an impact.
        let u: Vec<f64> = d.iter().map(|&x| ring(x, 1.0, 3.0, 0.1) + ring(x, 3.5, 0.9, 0.1)).collect();
        assert_eq!(split(&d, &u, 1.0).len(), 1);
    }

    #[test]
    fn three_impacts_are_found_whatever_their_order_of_height() {
        let d = grid(9.0);
        for heights in [[3.0, 1.5, 2.5], [1.5, 3.0, 2.5], [2.5, 1.5, 3.0]] {
            let p: Vec<f64> = d.iter().map(|&x| 0.5 + (0..3).map(|k| ring(x, 2.0 + 2.5 * k as f64, heights[k], 0.25)).sum::<f64>()).collect();
            let parts = split(&d, &p, 1.0);
            let at: Vec<f64> = parts.iter().map(|q| d[q.peak]).collect();
            assert_eq!(at, vec![2.0, 4.5, 7.0], "{heights:?}");
        }
        // NaN (no channel there) is no signal; a flat stretch is one part.
        let flat = vec![f64::NAN; 5];
        assert_eq!(split(&d[..5], &flat, 1.0).len(), 1);
    }

    #[test]
    fn window_max_is_the_largest_within_half_either_side() {
        let x = [1.0, 5.0, 2.0, 0.0, 0.0, 3.0, 1.0];
        assert_eq!(window_max(&x, 1), vec![5.0, 5.0, 5.0, 2.0, 3.0, 3.0, 3.0]);
        assert_eq!(window_max(&x, 0), x.to_vec());
        let naive: Vec<f64> = (0..x.len()).map(|i| x[i.saturating_sub(2)..(i + 3).min(x.len())].iter().copied().fold(f64::MIN, f64::max)).collect();
        assert_eq!(window_max(&x, 2), naive);
    }

    #[test]
    fn two_rails_peaking_apart_are_split_and_one_weld_on_both_is_not() {
        // 3 m at 1 cm; each rail's profile a peak of 10 over a floor of 1, 0.4 m wide.
        let d: Vec<f64> = (0..300).map(|i| i as f64 * 0.01).collect();
        let bump = |at: f64, h: f64| -> Vec<f64> { d.iter().map(|&x| 1.0 + h * (-((x - at) / 0.2).powi(2)).exp()).collect() };
        let whole = Part { lo: 0, hi: 300, peak: 100 };
        // Left peaks at 1.0 m, right at 2.5 m, each feeling the other's weld at a fifth.
        let add = |a: &[f64], b: &[f64]| -> Vec<f64> { a.iter().zip(b).map(|(x, y)| x + y - 1.0).collect() };
        let (left, right) = (add(&bump(1.0, 10.0), &bump(2.5, 2.0)), add(&bump(2.5, 10.0), &bump(1.0, 2.0)));
        let [a, b] = split_by_rail(&d, &left, &right, &whole, 1.0).expect("two welds");
        assert_eq!((a.lo, a.peak, b.peak, b.hi), (0, 100, 250, 300));
        assert!(a.hi == b.lo && (150..=200).contains(&a.hi), "{a:?} {b:?}");
        // Peaks closer than the merge distance, or a weld on both rails: not split.
        assert!(split_by_rail(&d, &bump(1.0, 10.0), &bump(1.8, 10.0), &whole, 1.0).is_none());
        assert!(split_by_rail(&d, &bump(1.0, 10.0), &bump(1.0, 8.0), &whole, 1.0).is_none());
        // A rail that stands at half its peak or more where the other peaks: one stretch of two
        // impacts on it, not two rails' welds.
        let (l2, r2) = (add(&bump(1.0, 10.0), &bump(2.5, 6.0)), bump(2.5, 10.0));
        assert!(split_by_rail(&d, &l2, &r2, &whole, 1.0).is_none());
    }
}
