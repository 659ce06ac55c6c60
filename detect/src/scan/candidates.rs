//! Candidate events of a held stretch: where any channel (either side's envelope, the matched
//! filters' statistic, either side's prediction residual) passes its block's threshold, the
//! stretches joined when closer than [`super::MERGE_M`], then split into one candidate per
//! impact ([`super::split`]: peaks of the profile channels at least the ring-down apart with a
//! dip to half between them). Each is located at its onset: the first sample whose prediction
//! residual on either side reaches half the largest (where the blow starts, which a ring does
//! not move), sought in the impact's half-maximum core (the
//! samples around its peak where the profile stays at half the peak or more, read over the
//! envelope's window), not over its whole part: the part's far ends hold roughness, or a
//! neighbour's tail, that in a part found by the matched filters (a weld ringing no harder
//! than the roughness) can be louder than the impact and pull the onset off it. Two impacts
//! within one ring-down are one candidate, at the stronger's onset.

use weldcheck_record::Side;

use super::floor::Blocks;
use super::split;

/// One side's signals over the held track: the high-passed ABA's moving-RMS envelope, its
/// prediction residual ([`super::innovation`]; NaN where the predictor has no full past) and
/// that residual's envelope.
pub struct SideSignal {
    pub env: Vec<f64>,
    pub residual: Vec<f64>,
    pub residual_env: Vec<f64>,
}

/// A candidate event (indices into the held track).
#[derive(Clone, Debug, PartialEq)]
pub struct Candidate {
    /// Onset sample.
    pub onset: usize,
    /// The side whose envelope passes its threshold by the larger ratio.
    pub side: Side,
    /// The envelope peak over its block's threshold (the larger side's), > 1.
    pub over_threshold: f64,
}

/// The candidates of a held track, in order: where any of `channels` (the blocks' channels: the
/// sides' envelopes, then any other statistic) passes its block's threshold, split and their
/// onsets' cores read on the channels `profile` names, each `(index into channels, half the
/// window its split profile is read over, samples)`: half of [`split::P2_HALF_PERIOD_S`] for
/// a channel that follows a ring-down's cycles, the envelope's for one that does not. `half`:
/// the envelope's half window, samples. `from[k]`: the first sample at which channel `k` is
/// read (before it, as if it had no value: the record's start, where a channel has not
/// settled). `rails`: the left and right rail's profile channels, whose own split profiles
/// part two welds on opposite rails ([`split::split_by_rail`]).
pub fn candidates(distance_m: &[f64], sides: &[Option<SideSignal>; 2], channels: &[Option<&[f64]>], from: &[usize], profile: &[(usize, usize)], rails: Option<[usize; 2]>, blocks: &Blocks, merge_m: f64, half: usize) -> Vec<Candidate> {
    // Stretches where any channel is above its block's threshold.
    let n = distance_m.len();
    let mut above = blocks.above(channels, from);
    above.resize(n, false);
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let mut i = 0;
    while i < n {
        if above[i] {
            let start = i;
            while i < n && above[i] {
                i += 1;
            }
            runs.push((start, i));
        } else {
            i += 1;
        }
    }
    let mut merged: Vec<(usize, usize)> = Vec::new();
    for r in runs {
        match merged.last_mut() {
            Some(last) if distance_m[r.0] <= distance_m[last.1 - 1] + merge_m => last.1 = last.1.max(r.1),
            _ => merged.push(r),
        }
    }
    let block_of = |i: usize| blocks.range.partition_point(|&(_, hi)| hi <= i).min(blocks.range.len() - 1);
    let mut out = Vec::new();
    for (s, e) in merged {
        // The stretch's profiles: each sample's largest `profile` channel over its block's
        // threshold, read over the envelope's window (for the onset) and over the channel's
        // split window (for the split: an envelope follows the ring-down's half cycles).
        let ratio = |k: usize, c: &[f64]| -> Vec<f64> { (s..e).map(|i| if i < from[k] { f64::NAN } else { c[i] / blocks.threshold[k][block_of(i)] }).map(|r| if r.is_finite() { r } else { f64::NAN }).collect() };
        let (mut fine, mut ring) = (vec![f64::NAN; e - s], vec![f64::NAN; e - s]);
        // Each profile channel's split profile, kept for the split by rail.
        let mut rings: Vec<Option<Vec<f64>>> = vec![None; channels.len()];
        for &(k, split_half) in profile {
            let Some(c) = channels[k] else { continue };
            let r = ratio(k, c);
            let own = split::window_max(&r, split_half.max(half));
            for (acc, p) in [(&mut fine, split::window_max(&r, half)), (&mut ring, own.clone())] {
                for (a, v) in acc.iter_mut().zip(p) {
                    if v > *a || a.is_nan() {
                        *a = v;
                    }
                }
            }
            rings[k] = Some(own);
        }
        let mut parts = split::split(&distance_m[s..e], &ring, merge_m);
        // A part whose two rails peak apart is two welds on opposite rails (`rails`: each
        // rail's profile channel, left then right).
        if let Some([Some(left), Some(right)]) = rails.map(|[l, r]| [&rings[l], &rings[r]]) {
            parts = parts.into_iter().flat_map(|p| split::split_by_rail(&distance_m[s..e], left, right, &p, merge_m).map_or_else(|| vec![p], |two| two.to_vec())).collect();
        }
        let last = parts.len() - 1;
        for (k, part) in parts.iter().enumerate() {
            let (lo, hi) = (s + part.lo, s + part.hi);
            // The onset is sought around the impact's peak: its half-maximum core, widened by
            // the envelope's half window (beyond the stretch at its outer ends).
            let (c_lo, c_hi) = split::half_max_core(&fine, part.lo, part.hi);
            let (c_lo, c_hi) = (s + c_lo, s + c_hi);
            let s2 = if k == 0 { c_lo.saturating_sub(half) } else { c_lo.saturating_sub(half).max(lo) };
            let e2 = if k == last { (c_hi + half).min(n) } else { (c_hi + half).min(hi) };
            out.push(candidate(sides, channels, from, blocks, &block_of, (lo, hi), (s2, e2)));
        }
    }
    out
}

/// The candidate of one impact's part `[s, e)` of a stretch, its onset sought in `[s2, e2)`.
fn candidate(sides: &[Option<SideSignal>; 2], channels: &[Option<&[f64]>], from: &[usize], blocks: &Blocks, block_of: &dyn Fn(usize) -> usize, (s, e): (usize, usize), (s2, e2): (usize, usize)) -> Candidate {
    let peak = sides.iter().flatten().map(|x| x.residual[s2..e2].iter().fold(0.0f64, |m, v| if v.abs() > m { v.abs() } else { m })).fold(0.0, f64::max);
    let onset = (s2..e2).find(|&j| sides.iter().flatten().any(|x| x.residual[j].abs() >= 0.5 * peak)).unwrap_or(s);
    let mut best: Option<(Side, f64)> = None;
    for (k, side) in Side::BOTH.into_iter().enumerate() {
        let Some(x) = &sides[k] else { continue };
        let over_thr = (s.max(from[k])..e).fold(0.0f64, |m, i| m.max(x.env[i] / blocks.threshold[k][block_of(i)]));
        if best.is_none_or(|b| over_thr > b.1) {
            best = Some((side, over_thr));
        }
    }
    let (side, mut over_threshold) = best.expect("a candidate comes from a side's channel");
    // The other channels' margins count too (a weld the matched filters find).
    for (k, c) in channels.iter().enumerate().skip(2) {
        let Some(c) = c else { continue };
        for i in s.max(from[k])..e {
            over_threshold = over_threshold.max(c[i] / blocks.threshold[k][block_of(i)]);
        }
    }
    Candidate { onset, side, over_threshold }
}

#[cfg(test)]
mod tests {
    use super::super::MERGE_M;
    use super::*;

    /// 60 m of track at 1 cm a sample; one side's envelope, quiet (1 ± 0.1) with a ring-down
    /// at each `(position m, peak, decay length m)`, rippled by `ripple` (a fraction) every 0.6 m.
    fn track(rings: &[(f64, f64, f64)], ripple: f64) -> (Vec<f64>, Vec<f64>) {
        let d: Vec<f64> = (0..6000).map(|i| i as f64 * 0.01).collect();
        let env = d
            .iter()
            .map(|&x| {
                let ring: f64 = rings.iter().filter(|r| x >= r.0).map(|&(at, peak, decay)| peak * (-(x - at) / decay).exp()).sum();
                1.0 + 0.1 * (x * 37.0).sin() + ring * (1.0 + ripple * (std::f64::consts::TAU * x / 0.6).sin())
            })
            .collect();
        (d, env)
    }

    fn scan(d: &[f64], env: &[f64]) -> (Vec<Candidate>, Blocks) {
        let channels = [Some(env), None, None];
        let blocks = Blocks::new(d, &channels, &[6.0, 6.0, 6.0]);
        // The envelope stands in for the prediction residual: the onset is where it reaches half.
        let sides = [Some(SideSignal { env: env.to_vec(), residual: env.to_vec(), residual_env: env.to_vec() }), None];
        (candidates(d, &sides, &channels, &[0, 0, 0], &[(0, 10)], None, &blocks, MERGE_M, 2), blocks)
    }

    #[test]
    fn two_impacts_whose_stretches_touch_are_two_candidates_each_at_its_onset() {
        // Welds 2.5 m apart, each ringing down over metres: the first is still far above the
        // threshold when the second strikes, so one stretch holds both.
        let (d, env) = track(&[(30.0, 40.0, 1.2), (32.5, 30.0, 1.2)], 0.0);
        let (c, blocks) = scan(&d, &env);
        let j = blocks.range.iter().position(|&(lo, _)| d[lo] >= 32.0).unwrap();
        assert!(env[3249] > 3.0 * blocks.threshold[0][j], "the stretches touch: {} vs {}", env[3249], blocks.threshold[0][j]);
        assert_eq!(c.len(), 2, "{c:?}");
        for (cand, at) in c.iter().zip([30.0, 32.5]) {
            assert!((d[cand.onset] - at).abs() < 0.03, "onset {} for {at}", d[cand.onset]);
            assert!(cand.over_threshold > 10.0 && cand.side == Side::Left, "{cand:?}");
        }
        // Each part's margin is its own impact's: the second's, 30 over the first's tail.
        assert!(c[1].over_threshold < c[0].over_threshold, "{c:?}");
    }

    #[test]
    fn one_impacts_ring_down_stays_one_candidate() {
        // One weld ringing for metres with a ripple on its tail (peaks 0.6 m apart, each well
        // above the threshold): one event at its onset.
        let (d, env) = track(&[(30.0, 40.0, 1.2)], 0.25);
        let (c, _) = scan(&d, &env);
        assert_eq!(c.len(), 1, "{c:?}");
        assert!((d[c[0].onset] - 30.0).abs() < 0.03, "{}", d[c[0].onset]);
        // Two welds 0.6 m apart, within one ring-down: one event, at the stronger's onset.
        for (peaks, at) in [((40.0, 20.0), 30.0), ((20.0, 40.0), 30.6)] {
            let (d, env) = track(&[(30.0, peaks.0, 0.2), (30.6, peaks.1, 0.2)], 0.0);
            let (c, _) = scan(&d, &env);
            assert_eq!(c.len(), 1, "{c:?}");
            assert!((d[c[0].onset] - at).abs() < 0.03, "{peaks:?}: {}", d[c[0].onset]);
        }
    }
}
