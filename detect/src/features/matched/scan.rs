//! Reading a record with the bank: the filters' responses over the scan around the impact,
//! the event, and each rail's filters read against the other rail's.

use super::{Boxes, Filter, FilterBank, GRID_STEP_M, LAMBDA_EDGES_M, Matched, MatchedSide, SCAN_M, ScanPeak, SPEED_EDGES_KMH, Trace, band, before_len, dot, dots, window_len};
#[cfg(target_arch = "x86_64")]
use super::dots4_avx2;

/// How far before its impact a weld's centre may lie, m: a long convex weld's wheel lands past
/// it, and landings have been read up to 0.63 m past the centre (a λ 0.3 m, 0.4–0.5 mm weld
/// at 258 km/h, README *Long records*; 0.41–0.46 m for a λ 0.3 m, 0.5 mm one at 200–220 km/h).
/// A filter peak farther before the impact answers the ring of the weld before it (in a 9 m
/// record of welds 2.5 m apart, 0.81 m before the second weld's impact).
pub const WELD_BEFORE_IMPACT_M: f64 = 0.65;

impl FilterBank {
    /// The filters' responses over the track within [`SCAN_M`] of the impact (track
    /// position `impact_m` from the record's first sample), for the record's speed band: the
    /// two-box filters on a record with both channels, the one-box ones on the side a
    /// one-channel record has (the other side's features NaN). None where no filter reads the
    /// trace (none for its channels or speed band, or too little track).
    pub fn features(&self, trace: &Trace, speed_kmh: f64, impact_m: f64) -> Option<Matched> {
        let (set, boxes) = self.set_for(trace.channels())?;
        let filters = set.filters.iter().filter(|f| f.speed_band == band(&SPEED_EDGES_KMH, speed_kmh)).collect();
        let scan = Scan::new(filters, boxes, trace, impact_m)?;
        let gram_pinv = if boxes == Boxes::Two { scan.gram_pinv() } else { None };
        let mut out = Matched::NAN;
        let channels = trace.channels();
        for side in (0..2).filter(|&s| channels[s]) {
            out.side[side] = scan.side(side, gram_pinv.as_ref(), trace);
        }
        let from_impact = |i: usize| trace.start_m + (scan.lo + i) as f64 * GRID_STEP_M - impact_m;
        out.from_impact_m = from_impact(scan.event);
        // The weld's own peaks lie within a merge distance after its impact and at most
        // WELD_BEFORE_IMPACT_M before it; farther, a peak may be a neighbouring weld's, which
        // the scan makes an event of its own, or the ring of the weld before.
        let near = (0..scan.len()).filter(|&i| (-WELD_BEFORE_IMPACT_M..=crate::scan::MERGE_M).contains(&from_impact(i)));
        let within = near.clone().next().zip(near.last()).map_or(0..0, |(a, b)| a..b + 1);
        for side in (0..2).filter(|&s| channels[s]) {
            for (sign, convex) in [true, false].into_iter().enumerate() {
                if let Some((i, z)) = scan.peak(side, convex, within.clone()) {
                    out.strongest[side][sign] = ScanPeak { z, from_impact_m: from_impact(i) };
                }
            }
        }
        Some(out)
    }
}

/// One speed band's filters read over the scan of a record.
struct Scan<'a> {
    filters: Vec<&'a Filter>,
    /// What the filters read: both boxes, or a one-channel record's one.
    boxes: Boxes,
    /// z[side][filter][position − lo]: each filter's response read for a weld on that side,
    /// in background standard deviations (no filters for a side the trace lacks).
    z: Vec<Vec<Vec<f64>>>,
    /// Grid index of the scan's first position.
    lo: usize,
    /// Position in the scan of the event: where any filter of either side responds most.
    event: usize,
}

impl<'a> Scan<'a> {
    /// The scan by one speed band's `filters` (of layout `boxes`) of the track within
    /// [`SCAN_M`] of `impact_m` where a whole window fits; None where it is empty or the band
    /// has no filters.
    fn new(filters: Vec<&'a Filter>, boxes: Boxes, trace: &Trace, impact_m: f64) -> Option<Scan<'a>> {
        let (b, n) = (before_len(), window_len());
        let len = trace.len();
        if filters.is_empty() || len < n {
            return None;
        }
        let centre = ((impact_m - trace.start_m) / GRID_STEP_M).round();
        let reach = (SCAN_M / GRID_STEP_M).round();
        let lo = (centre - reach).max(b as f64) as usize;
        let hi = ((centre + reach) as usize).min(len - n + b);
        if lo > hi {
            return None;
        }
        let channels = trace.channels();
        let z: Vec<Vec<Vec<f64>>> =
            (0..2).map(|side| if channels[side] { responses(trace, side, &filters, boxes, lo, hi) } else { Vec::new() }).collect();
        let mut event = (0, f64::NEG_INFINITY);
        for zs in z.iter().flatten() {
            for (i, &v) in zs.iter().enumerate() {
                if v > event.1 {
                    event = (i, v);
                }
            }
        }
        Some(Scan { filters, boxes, z, lo, event: event.0 })
    }

    /// Positions in the scan.
    fn len(&self) -> usize {
        self.z.iter().flatten().map(Vec::len).next().unwrap_or(0)
    }

    /// Where over the scan positions `within` the side's filters of one sign respond most, and
    /// that response.
    fn peak(&self, side: usize, convex: bool, within: std::ops::Range<usize>) -> Option<(usize, f64)> {
        let mut best: Option<(usize, f64)> = None;
        for (_, zs) in self.filters.iter().zip(&self.z[side]).filter(|(f, _)| f.convex == convex) {
            for (i, &v) in zs.iter().enumerate().take(within.end).skip(within.start) {
                if v.is_finite() && best.is_none_or(|b| v > b.1) {
                    best = Some((i, v));
                }
            }
        }
        best
    }

    /// The strongest response at the event of the side's filters of one sign.
    fn best_at_event(&self, side: usize, convex: bool) -> f64 {
        let i = self.event;
        self.filters.iter().zip(&self.z[side]).filter(|(f, _)| f.convex == convex).map(|(_, zs)| zs[i]).fold(f64::NAN, f64::max)
    }

    /// At the event, the strongest of the side's filters of one sign with the other rail's
    /// strongest filter taken out: the whitened response's part orthogonal to that filter's,
    /// (z − ρz′)/√(1 − ρ²).
    fn partial(&self, side: usize, convex: bool) -> f64 {
        let (e, other) = (self.event, &self.z[1 - side]);
        let Some(g) = (0..self.filters.len()).max_by(|&a, &b| other[a][e].total_cmp(&other[b][e])) else {
            return f64::NAN;
        };
        self.filters
            .iter()
            .zip(&self.z[side])
            .filter(|(f, _)| f.convex == convex)
            .map(|(f, zs)| {
                let rho = f.cross_rail[g];
                (zs[e] - rho * other[g][e]) / (1.0 - rho * rho).sqrt()
            })
            .fold(f64::NAN, f64::max)
    }

    /// The pseudo-inverse of the band's filters' Gram matrix (`same_rail`): neighbouring length
    /// bands' filters are nearly parallel; the cut-off is rounding, not a tuning.
    fn gram_pinv(&self) -> Option<nalgebra::DMatrix<f64>> {
        let k = self.filters.len();
        nalgebra::DMatrix::from_fn(k, k, |j, i| self.filters[j].same_rail[i]).pseudo_inverse(1e-10).ok()
    }

    /// At the event, each of the side's filters fitted jointly with every filter of the band on
    /// the other rail — a weld there of any sign and length, not only its strongest filter's (a
    /// strong weld's response is fitted by none of them exactly, and what one leaves over hides
    /// a weak weld beside it). In whitened coordinates the other rail's filters span U, with
    /// Gram matrix G and r = Uᵀu (`cross_rail`); least squares of y = a·u + U·b gives
    /// â = (z − rᵀG⁺z′)/(1 − rᵀG⁺r). Per filter: â in background standard deviations,
    /// â·√(1 − rᵀG⁺r), and the height it says, mm.
    fn joint(&self, side: usize, gram_pinv: Option<&nalgebra::DMatrix<f64>>, level: f64) -> Vec<(f64, f64)> {
        let (e, k) = (self.event, self.filters.len());
        let Some(gp) = gram_pinv else { return vec![(f64::NAN, f64::NAN); k] };
        let other = nalgebra::DVector::from_iterator(k, self.z[1 - side].iter().map(|zs| zs[e]));
        let g_other = gp * other;
        self.filters
            .iter()
            .zip(&self.z[side])
            .map(|(f, zs)| {
                let r = nalgebra::DVector::from_column_slice(&f.cross_rail);
                let left_over = 1.0 - r.dot(&(gp * &r));
                if !(left_over > 1e-9) {
                    return (f64::NAN, f64::NAN);
                }
                let a = (zs[e] - r.dot(&g_other)) / left_over;
                (a * left_over.sqrt(), a * level / f.response_per_mm)
            })
            .collect()
    }

    /// Per sign (convex, concave): the strongest response over the whole scan of the side's
    /// filters, and the geometric centre of that filter's length band, m.
    fn strongest_over_scan(&self, side: usize) -> [(f64, f64); 2] {
        let mut best = [(f64::NAN, f64::NAN); 2];
        for (f, zs) in self.filters.iter().zip(&self.z[side]) {
            let m = zs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let slot = &mut best[usize::from(!f.convex)];
            if !(m <= slot.0) {
                *slot = (m, (LAMBDA_EDGES_M[f.lambda_band] * LAMBDA_EDGES_M[f.lambda_band + 1]).sqrt());
            }
        }
        best
    }

    /// Per filter, the response at the event and the height it says, mm: a one-box filter's
    /// own, with no other rail's response to take out (its fit is the response itself).
    fn alone(&self, side: usize, level: f64) -> Vec<(f64, f64)> {
        let e = self.event;
        self.filters.iter().zip(&self.z[side]).map(|(f, zs)| (zs[e], zs[e] * level / f.response_per_mm)).collect()
    }

    /// What the filters say about one side's rail. A one-box filter has no other rail to be
    /// read against, so its partial and joint responses are its responses at the event.
    fn side(&self, side: usize, gram_pinv: Option<&nalgebra::DMatrix<f64>>, trace: &Trace) -> MatchedSide {
        let fits = match self.boxes {
            Boxes::Two => self.joint(side, gram_pinv, trace.level()),
            Boxes::One => self.alone(side, trace.level()),
        };
        let partial = |convex: bool| match self.boxes {
            Boxes::Two => self.partial(side, convex),
            Boxes::One => self.best_at_event(side, convex),
        };
        let best_joint = |convex: bool| {
            self.filters.iter().zip(&fits).filter(|(f, _)| f.convex == convex).map(|(_, j)| j.0).fold(f64::NAN, f64::max)
        };
        // The height of the weld the best-fitting filter says (a concave filter's template is a
        // sunk weld's response per mm of depth).
        let height_mm = self
            .filters
            .iter()
            .zip(&fits)
            .filter(|(_, j)| j.0.is_finite())
            .max_by(|a, b| a.1.0.total_cmp(&b.1.0))
            .map_or(f64::NAN, |(f, j)| if f.convex { j.1 } else { -j.1 });
        let best = self.strongest_over_scan(side);
        let lambda = if best[0].0 >= best[1].0 || best[1].0.is_nan() { best[0].1 } else { best[1].1 };
        MatchedSide {
            mf_convex_z: best[0].0,
            mf_concave_z: best[1].0,
            mf_convex_at_event: self.best_at_event(side, true),
            mf_concave_at_event: self.best_at_event(side, false),
            mf_convex_partial: partial(true),
            mf_concave_partial: partial(false),
            mf_lambda_m: lambda,
            mf_convex_joint: best_joint(true),
            mf_concave_joint: best_joint(false),
            mf_height_mm: height_mm,
            mf_level_mps2: trace.level_mps2[side],
        }
    }
}

/// Each filter's response, read for a weld on `side`, at grid positions `lo..=hi`: per
/// position the box's (a two-box filter's: both boxes') dot products, four positions at a time,
/// compiled for AVX2 where the processor has it (the same arithmetic, no fused multiply–add, so
/// the same bits).
fn responses(trace: &Trace, side: usize, filters: &[&Filter], boxes: Boxes, lo: usize, hi: usize) -> Vec<Vec<f64>> {
    let own = &trace.sides[side][..];
    let other = match boxes {
        Boxes::Two => Some(&trace.sides[1 - side][..]),
        Boxes::One => None,
    };
    let mut out = Vec::with_capacity(filters.len());
    for f in filters {
        let mut z = vec![0.0; hi + 1 - lo];
        #[cfg(target_arch = "x86_64")]
        if weldcheck_solver::simd::has_avx2() {
            // SAFETY: the processor supports AVX2 (checked at run time).
            unsafe { responses_avx2(own, other, &f.weights, lo, &mut z) };
            out.push(z);
            continue;
        }
        filter_responses::<4>(own, other, &f.weights, lo, &mut z, dots::<4>);
        out.push(z);
    }
    out
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn responses_avx2(own: &[f64], other: Option<&[f64]>, weights: &[f64], lo: usize, z: &mut [f64]) {
    // Four positions at a time, in vectors of four doubles.
    // SAFETY: AVX2 is the caller's.
    filter_responses::<4>(own, other, weights, lo, z, |a, w| unsafe { dots4_avx2(a, w) });
}

/// One filter's responses (`weights`: the own box's, then the other's where `other` is given)
/// at grid positions `lo`, `lo + 1`, … into `z`, `L` positions at a time (`dots`:
/// [`dots`]`::<L>`, or its AVX2 form).
#[inline(always)]
fn filter_responses<const L: usize>(own: &[f64], other: Option<&[f64]>, weights: &[f64], lo: usize, z: &mut [f64], dots: impl Fn(&[f64], &[f64]) -> [f64; L]) {
    let (b, n) = (before_len(), window_len());
    let (wo, wt) = weights.split_at(n);
    let mut k = 0;
    while k + L <= z.len() {
        let s = lo + k - b;
        let zo = dots(&own[s..s + n + L - 1], wo);
        let zt = other.map_or([0.0; L], |other| dots(&other[s..s + n + L - 1], wt));
        for p in 0..L {
            z[k + p] = zo[p] + zt[p];
        }
        k += L;
    }
    for k in k..z.len() {
        let s = lo + k - b;
        z[k] = dot(&own[s..s + n], wo) + other.map_or(0.0, |other| dot(&other[s..s + n], wt));
    }
}

impl FilterBank {
    /// The filters' detection statistic along a whole trace: at each grid point, the
    /// strongest response of the speed band's filters read for a weld on either rail, in
    /// background standard deviations (NaN where a window does not fit); a one-channel
    /// trace's by the one-box filters on its side. None where the band has no filters. What
    /// the scan thresholds, beside the ABA envelope, to find the welds that ring no harder than
    /// the roughness.
    pub fn strongest_response(&self, trace: &Trace, speed_kmh: f64) -> Option<Vec<f64>> {
        let channels = trace.channels();
        let (set, boxes) = self.set_for(channels)?;
        let sb = band(&SPEED_EDGES_KMH, speed_kmh);
        let filters: Vec<&Filter> = set.filters.iter().filter(|f| f.speed_band == sb).collect();
        let (b, n) = (before_len(), window_len());
        let len = trace.len();
        if filters.is_empty() || len < n {
            return None;
        }
        let (lo, hi) = (b, len - n + b);
        let mut out = vec![f64::NAN; len];
        let [left, right] = [&trace.sides[0][..], &trace.sides[1][..]];
        let finite = |x: &[f64]| x.iter().all(|v| v.is_finite());
        match (boxes, channels) {
            (Boxes::Two, _) if finite(left) && finite(right) => {
                super::fft::strongest_two_box(left, right, &filters, &mut out[lo..=hi]);
                return Some(out);
            }
            (Boxes::One, [true, false]) if finite(left) => {
                super::fft::strongest_one_box(left, &filters, &mut out[lo..=hi]);
                return Some(out);
            }
            (Boxes::One, [false, true]) if finite(right) => {
                super::fft::strongest_one_box(right, &filters, &mut out[lo..=hi]);
                return Some(out);
            }
            // A non-finite value would spread over its whole block: the direct sums.
            _ => {}
        }
        for side in (0..2).filter(|&s| channels[s]) {
            for zs in responses(trace, side, &filters, boxes, lo, hi) {
                for (o, z) in out[lo..=hi].iter_mut().zip(zs) {
                    if !(*o >= z) {
                        *o = z;
                    }
                }
            }
        }
        Some(out)
    }
}
