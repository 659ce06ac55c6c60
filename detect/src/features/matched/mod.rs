//! Matched filters learned from the solver: the best linear detector of a weld's response
//! against the record's own background (roughness, sleeper passing, sensor noise).
//!
//! Why: a weld 0.05–0.1 mm high rings the wheelset no harder than the ISO 3095 roughness
//! does, so it hides below the ABA envelope and below the axle-box path's floor; but its
//! response has a shape (two boxes, a metre of track) the background does not. Detection
//! theory's answer for a known shape in Gaussian background of covariance Σ is the matched
//! filter w = Σ⁻¹μ, read as z = wᵀy / √(wᵀΣw) (background standard deviations). Here μ is the
//! mean response per millimetre of weld, and Σ the covariance of weld-free stretches, both
//! measured on a training set (the welds' true positions are in its records' headers); Σ is
//! shrunk towards a multiple of the identity by Ledoit and Wolf's (2004) rule, which needs no
//! tuning. Their outputs are features ([`MatchedSide`]) that the classifier weighs with the
//! others (what they find on the training sets: data/synthetic/README.md).
//!
//! The response is read on a *track* grid ([`GRID_STEP_M`]) so a filter covers welds of one
//! length at a range of speeds; the wheelset's dynamics are not scale-free in space, so there
//! is one filter per speed band, weld sign and length band ([`SPEED_EDGES_KMH`],
//! [`LAMBDA_EDGES_M`]). A filter reads both boxes: a weld on one rail rolls the wheelset, so
//! the other box moves too, less and the other way. The right-rail filters are the left ones
//! with the boxes swapped (the wheelset is symmetric).
//!
//! A weld on both rails is a sum of two responses. At the event each rail's filters are
//! fitted jointly with all the other rail's (least squares in whitened coordinates, from the
//! filters' stored correlations): a weak weld beside a strong one is then read against what
//! the strong one's response leaves over, and the fitted amplitude, times the record's level
//! over the filter's response to 1 mm, is a height in mm.
//!
//! One job a file: [`trace`] puts a record on the track grid, [`fit`] makes the filters from a
//! training set, [`bank`] holds and checks them, [`scan`] reads a record with them, [`fft`]
//! gives their detection statistic along a long record.

mod bank;
mod fft;
mod fit;
mod scan;
pub use scan::WELD_BEFORE_IMPACT_M;
#[cfg(test)]
mod tests;
mod trace;

pub use bank::{Boxes, Filter, FilterBank, FilterBankError, FilterSet};
pub use fit::Example;
pub use trace::{Trace, trace};

/// Step of the track grid the ABA is read on, m. Its Nyquist (50 cycles/m) keeps the
/// anti-alias low-pass ([`LOW_PASS_FRACTION`]) at 1.8 kHz at 160 km/h and 5 kHz at
/// 450 km/h, above the 400–800 Hz band where the axle boxes ring on the journals and an
/// impact carries most of its energy; below about 110 km/h (667 Hz at 60 km/h) it cuts into
/// that band, where a weld's own excitation v/λ is below 600 Hz.
pub const GRID_STEP_M: f64 = 0.01;
/// Track read before and after the weld centre, m: the longest weld (0.3 m) with the
/// wheelset's ringing after it (about 5 ms, 0.6 m at 450 km/h) and the approach before it.
pub const BEFORE_M: f64 = 0.4;
pub const AFTER_M: f64 = 0.6;
/// Low-pass cut-off before resampling, as a fraction of the grid's Nyquist (cycles/m).
pub const LOW_PASS_FRACTION: f64 = 0.8;
/// Longest wavelength kept, m (the high-pass at speed / this): as for the box paths.
pub const HIGH_PASS_WAVELENGTH_M: f64 = 1.0;
/// Track at each end of the record left off the grid, m (filter edges).
pub const EDGE_M: f64 = 0.1;
/// Half-length of the track scanned around the record's strongest impact, m: where the
/// strongest impact is roughness the weld still lies near it (data/synthetic/README.md), and
/// a long record is not scanned end to end.
pub const SCAN_M: f64 = 1.5;
/// Track read either side of the impact for the scan, m: the scan, a window's longer side and
/// a metre for the filters to settle and the level to be read over (the high-pass's time
/// constant is 0.16 m of track). A training record (2.8 m) is read whole.
pub const SEGMENT_M: f64 = SCAN_M + AFTER_M + 1.0;
/// Speed bands of the filters, km/h: the training sets' 60–450 km/h in twelve bands of equal
/// ratio (×1.183, edges 60·7.5^(k/12) rounded to 0.1 km/h; a speed outside uses the nearest
/// band). Why so many: the wheelset rings at its own frequencies, so on the track grid its
/// ringing stretches with speed; across a band of ratio r a template averages oscillations
/// whose spacing differs by r, which blurs the ringing it can match. Why not more: each filter
/// is a mean over its band's one-sided welds of one sign and length band, and twelve bands
/// keep about a hundred of them a filter in a set of 24000 records (eight bands of ×1.128 over
/// 160–420 km/h served the first draws).
pub const SPEED_EDGES_KMH: [f64; 13] = [60.0, 71.0, 83.9, 99.3, 117.4, 138.9, 164.3, 194.4, 229.9, 271.9, 321.6, 380.4, 450.0];
/// Weld-length bands, m: the training sets' 0.05–0.3 m in three bands of equal ratio (×1.82).
pub const LAMBDA_EDGES_M: [f64; 4] = [0.05, 0.0909, 0.165, 0.3];
/// Training records a fit sums in one piece (the pieces are merged in order, so the sums do
/// not depend on the threads; 4096 keeps the pieces' moments of 192000 records near 60 MB).
const FIT_CHUNK: usize = 4096;
/// Background stretches drawn per smooth training record (each also read mirrored).
pub const BACKGROUND_PER_RECORD: usize = 4;

feature_group! {
    /// What the filters say about one side's rail (the filters read for a weld on it);
    /// responses in background standard deviations.
    pub struct MatchedSide {
        /// Strongest convex and concave response over the scan.
        mf_convex_z,
        mf_concave_z,
        /// Strongest convex and concave response at the event (where any filter of either
        /// side responds most).
        mf_convex_at_event,
        mf_concave_at_event,
        /// At the event, with the other rail's strongest filter's response taken out.
        mf_convex_partial,
        mf_concave_partial,
        /// Centre (geometric) of the strongest filter's length band, m.
        mf_lambda_m,
        /// At the event, fitted jointly with all the other rail's filters.
        mf_convex_joint,
        mf_concave_joint,
        /// Weld height the best joint fit says, mm (negative: sunk).
        mf_height_mm,
        /// The side's robust trace level, m/s².
        mf_level_mps2,
    }
}

/// Samples of one box in a filter's window.
pub fn window_len() -> usize {
    ((BEFORE_M + AFTER_M) / GRID_STEP_M).round() as usize
}

fn before_len() -> usize {
    (BEFORE_M / GRID_STEP_M).round() as usize
}

/// What the filters say about one record: per side ([left, right]), where their strongest
/// response lies from the impact, m, and each side's strongest response of each sign.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Matched {
    pub side: [MatchedSide; 2],
    pub from_impact_m: f64,
    /// `[side][0 convex, 1 concave]`: that side's filters of that sign at their strongest
    /// from [`WELD_BEFORE_IMPACT_M`] before the impact to [`crate::scan::MERGE_M`] after it
    /// (NaN for a side the trace lacks).
    pub strongest: [[ScanPeak; 2]; 2],
}

impl Matched {
    pub const NAN: Matched = Matched { side: [MatchedSide::NAN; 2], from_impact_m: f64::NAN, strongest: [[ScanPeak::NAN; 2]; 2] };
}

/// Where a group of filters (a rail's convex or concave ones) responds most near the impact,
/// and how strongly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScanPeak {
    /// The response, background standard deviations.
    pub z: f64,
    /// The weld centre that response places, from the impact, m (+ after it).
    pub from_impact_m: f64,
}

impl ScanPeak {
    pub const NAN: ScanPeak = ScanPeak { z: f64::NAN, from_impact_m: f64::NAN };
}

use crate::signal::dot;

/// [`dot`]`(&a[p..p + w.len()], w)` for the `L` positions p = 0, 1, …, each summed in
/// exactly `dot`'s order (the same bits): the `L` sums are independent, so they run side by
/// side (a vector across positions) instead of each waiting on its own additions. `a` holds
/// `w.len() + L - 1` values.
#[inline(always)]
fn dots<const L: usize>(a: &[f64], w: &[f64]) -> [f64; L] {
    let n = w.len();
    assert!(a.len() >= n + L - 1, "a window per position");
    let full = n - n % 8;
    let mut acc = [[0.0; 8]; L];
    for (c, y) in w[..full].chunks_exact(8).enumerate() {
        for (p, acc) in acc.iter_mut().enumerate() {
            let x = &a[p + 8 * c..p + 8 * c + 8];
            for k in 0..8 {
                acc[k] += x[k] * y[k];
            }
        }
    }
    let mut out = [0.0; L];
    for p in 0..L {
        let tail: f64 = a[p + full..p + n].iter().zip(&w[full..]).map(|(x, y)| x * y).sum();
        out[p] = acc[p].iter().sum::<f64>() + tail;
    }
    out
}

/// [`dots`]`::<4>` in AVX2 vectors, the same bits: each position's two vectors of partial
/// sums as `dot` keeps them, then turned (a 4 × 4 transpose per half) so that their final sum
/// and the tail run across the four positions side by side instead of lane by lane.
///
/// # Safety
/// The processor must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn dots4_avx2(a: &[f64], w: &[f64]) -> [f64; 4] {
    use std::arch::x86_64::*;
    let n = w.len();
    assert!(a.len() >= n + 3, "a window per position");
    let full = n - n % 8;
    let (pa, pw) = (a.as_ptr(), w.as_ptr());
    // SAFETY: every read is within a[..n + 3] and w[..n] (checked above); AVX2 is the caller's.
    unsafe {
        let (mut lo, mut hi) = ([_mm256_setzero_pd(); 4], [_mm256_setzero_pd(); 4]);
        let mut c = 0;
        while c < full {
            let (ylo, yhi) = (_mm256_loadu_pd(pw.add(c)), _mm256_loadu_pd(pw.add(c + 4)));
            for p in 0..4 {
                lo[p] = _mm256_add_pd(lo[p], _mm256_mul_pd(_mm256_loadu_pd(pa.add(p + c)), ylo));
                hi[p] = _mm256_add_pd(hi[p], _mm256_mul_pd(_mm256_loadu_pd(pa.add(p + c + 4)), yhi));
            }
            c += 8;
        }
        // v[k]: partial sum k of the four positions.
        let transpose = |r: [__m256d; 4]| {
            let (t0, t1) = (_mm256_unpacklo_pd(r[0], r[1]), _mm256_unpackhi_pd(r[0], r[1]));
            let (t2, t3) = (_mm256_unpacklo_pd(r[2], r[3]), _mm256_unpackhi_pd(r[2], r[3]));
            [_mm256_permute2f128_pd::<0x20>(t0, t2), _mm256_permute2f128_pd::<0x20>(t1, t3), _mm256_permute2f128_pd::<0x31>(t0, t2), _mm256_permute2f128_pd::<0x31>(t1, t3)]
        };
        let (vlo, vhi) = (transpose(lo), transpose(hi));
        // `Sum` for f64 folds from its empty sum (−0.0), in order, as `dot`'s sums do.
        let empty = _mm256_set1_pd(std::iter::empty::<f64>().sum());
        let mut out = empty;
        for v in vlo.iter().chain(&vhi) {
            out = _mm256_add_pd(out, *v);
        }
        let mut tail = empty;
        for j in full..n {
            tail = _mm256_add_pd(tail, _mm256_mul_pd(_mm256_loadu_pd(pa.add(j)), _mm256_set1_pd(*pw.add(j))));
        }
        let mut r = [0.0; 4];
        _mm256_storeu_pd(r.as_mut_ptr(), _mm256_add_pd(out, tail));
        r
    }
}

/// The band of `v` among `edges` (a value outside them falls in the nearest band).
fn band(edges: &[f64], v: f64) -> usize {
    edges[1..edges.len() - 1].iter().filter(|&&e| v >= e).count()
}
