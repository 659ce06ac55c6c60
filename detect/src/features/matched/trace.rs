//! A record's ABA on the track grid, the input every filter reads.

use weldcheck_record::{Record, Side};

use super::{EDGE_M, GRID_STEP_M, HIGH_PASS_WAVELENGTH_M, LOW_PASS_FRACTION, SEGMENT_M, before_len, window_len};
use crate::signal::{Biquad, robust_sigma};

/// A record's ABA on the track grid: both boxes, or the one box a one-channel record has.
#[derive(Clone, Debug)]
pub struct Trace {
    /// Track position of grid point 0 from the record's first sample, m.
    pub start_m: f64,
    /// Band-passed ABA per side ([left, right]) on the grid, in units of the sides' robust
    /// levels' geometric mean over the stretch read (so a filter's output does not depend on
    /// the sensors' gain or the record's noise); empty for a side the record has no ABA of.
    pub sides: [Vec<f64>; 2],
    /// The robust level of each side, m/s² (band-passed ABA: roughness response and noise);
    /// NaN for a side without ABA.
    pub level_mps2: [f64; 2],
}

impl Trace {
    /// The unit the sides are in: the geometric mean of their levels (a one-channel trace's
    /// own level), m/s².
    pub fn level(&self) -> f64 {
        match self.channels() {
            [true, true] => (self.level_mps2[0] * self.level_mps2[1]).sqrt(),
            [true, false] => self.level_mps2[0],
            _ => self.level_mps2[1],
        }
    }

    /// The sides the trace has ([left, right]).
    pub fn channels(&self) -> [bool; 2] {
        [!self.sides[0].is_empty(), !self.sides[1].is_empty()]
    }

    /// Grid points.
    pub fn len(&self) -> usize {
        self.sides[0].len().max(self.sides[1].len())
    }

    /// Grid index nearest to a track position (m from the record's first sample).
    pub fn index_of(&self, x_m: f64) -> Option<usize> {
        let k = ((x_m - self.start_m) / GRID_STEP_M).round();
        (k >= 0.0 && (k as usize) < self.len()).then_some(k as usize)
    }

    /// The two boxes' window centred (as [`BEFORE_M`](super::BEFORE_M)/[`AFTER_M`](super::AFTER_M)) at grid index `i`, the
    /// `weld_side`'s box first, into `out`; false where it does not fit or a box is missing.
    pub(super) fn window(&self, i: usize, weld_side: usize, out: &mut Vec<f64>) -> bool {
        let (b, n) = (before_len(), window_len());
        if self.channels() != [true, true] || i < b || i - b + n > self.len() {
            return false;
        }
        out.clear();
        out.extend_from_slice(&self.sides[weld_side][i - b..i - b + n]);
        out.extend_from_slice(&self.sides[1 - weld_side][i - b..i - b + n]);
        true
    }

    /// One box's window at grid index `i`, in units of that box's own level (as a one-channel
    /// record's trace is, whether or not the record has the other box), into `out`; false
    /// where it does not fit or the box is missing.
    pub(super) fn one_box_window(&self, i: usize, side: usize, out: &mut Vec<f64>) -> bool {
        let (b, n) = (before_len(), window_len());
        let s = &self.sides[side];
        if i < b || i - b + n > s.len() {
            return false;
        }
        let scale = self.level() / self.level_mps2[side];
        out.clear();
        out.extend(s[i - b..i - b + n].iter().map(|v| v * scale));
        true
    }
}

/// The record's ABA band-passed (speed / [`HIGH_PASS_WAVELENGTH_M`] up to the grid's
/// anti-alias cut-off) and read on the track grid; with `around_m` (a track position from the
/// first sample) only the stretch the scan around it needs ([`SEGMENT_M`] either side — a
/// whole training record). None without ABA, a speed, or track for one window.
pub fn trace(record: &Record, speed_kmh: Option<f64>, around_m: Option<f64>) -> Option<Trace> {
    let v = speed_kmh.filter(|v| v.is_finite() && *v > 0.0)? / 3.6;
    let aba = Side::BOTH.map(|s| record.aba(s));
    let present = aba.map(|a| a.is_some());
    if present == [false, false] {
        return None;
    }
    let fs = record.sample_rate_hz();
    let samples_per_m = fs / v;
    let (a, b) = match around_m {
        Some(x) if x.is_finite() => {
            let c = x * samples_per_m;
            let reach = SEGMENT_M * samples_per_m;
            (((c - reach).max(0.0) as usize).min(record.len()), ((c + reach).ceil().max(0.0) as usize).min(record.len()))
        }
        _ => (0, record.len()),
    };
    let n = b.saturating_sub(a);
    let length_m = n.saturating_sub(1) as f64 / samples_per_m;
    let points = ((length_m - 2.0 * EDGE_M) / GRID_STEP_M).floor();
    if !(points >= window_len() as f64) {
        return None;
    }
    // A missing box is run through the filters as zeros and left off the grid.
    let mut x: Vec<[f64; 2]> = (a..b).map(|i| aba.map(|s| s.map_or(0.0, |s| s[i]))).collect();
    let hp = Biquad::high_pass(fs, (v / HIGH_PASS_WAVELENGTH_M).min(0.2 * fs));
    let lp = Biquad::low_pass(fs, (LOW_PASS_FRACTION * 0.5 / GRID_STEP_M * v).min(0.45 * fs));
    for f in [hp, lp] {
        f.run(&mut x, false, None);
        f.run(&mut x, true, None);
    }
    let mut sides = present.map(|p| Vec::with_capacity(if p { points as usize + 1 } else { 0 }));
    for k in 0..=points as usize {
        let s = (EDGE_M + k as f64 * GRID_STEP_M) * samples_per_m;
        let i = (s.floor() as usize).min(n - 2);
        let t = s - i as f64;
        for (side, out) in sides.iter_mut().enumerate().filter(|(s, _)| present[*s]) {
            out.push(x[i][side] * (1.0 - t) + x[i + 1][side] * t);
        }
    }
    let level_mps2 = [0, 1].map(|s| if present[s] { robust_sigma(&sides[s]) } else { f64::NAN });
    // Both boxes in one unit, the levels' geometric mean: a weld's response keeps the ratio
    // between the boxes its template has (a level per box would rescale one box against the
    // other by the record's roughness, and a strong weld's response would no longer lie along
    // any template: what the joint fit could not take out would read as a weld beside it).
    let mut tr = Trace { start_m: a as f64 / samples_per_m + EDGE_M, sides, level_mps2 };
    let level = tr.level();
    if !(level > 0.0 && level.is_finite()) {
        return None;
    }
    for s in &mut tr.sides {
        s.iter_mut().for_each(|v| *v /= level);
    }
    Some(tr)
}
