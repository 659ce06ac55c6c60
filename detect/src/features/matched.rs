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
//! others; how often they find such welds is in data/synthetic/README.md.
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

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use weldcheck_record::{Record, Side};

use crate::error::{DetectError, Num};
use crate::signal::{Biquad, robust_sigma};

/// Step of the track grid the ABA is read on, m. Its Nyquist (50 cycles/m) keeps the
/// anti-alias low-pass ([`LOW_PASS_FRACTION`]) at 1.8 kHz at 160 km/h and 4.7 kHz at
/// 420 km/h, above the band that carries 74 % of an impact's energy (400–800 Hz, the axle
/// boxes on the journals); a 5 mm grid detected no better on held-out records.
pub const GRID_STEP_M: f64 = 0.01;
/// Track read before and after the weld centre, m: the longest weld (0.3 m) with the
/// wheelset's ringing after it (about 5 ms, 0.6 m at 420 km/h) and the approach before it.
pub const BEFORE_M: f64 = 0.4;
pub const AFTER_M: f64 = 0.6;
/// Low-pass cut-off before resampling, as a fraction of the grid's Nyquist (cycles/m).
pub const LOW_PASS_FRACTION: f64 = 0.8;
/// Longest wavelength kept, m (the high-pass at speed / this): as for the box paths.
pub const HIGH_PASS_WAVELENGTH_M: f64 = 1.0;
/// Track at each end of the record left off the grid, m (filter edges).
pub const EDGE_M: f64 = 0.1;
/// Half-length of the track scanned around the record's strongest impact, m: in all 2500
/// defective records of the held-out set the weld lay within 1.5 m of it, even where the
/// strongest impact was roughness, and a long record is not scanned end to end.
pub const SCAN_M: f64 = 1.5;
/// Track read either side of the impact for the scan, m: the scan, a window's longer side and
/// a metre for the filters to settle and the level to be read over (the high-pass's time
/// constant is 0.16 m of track). A training record (2.8 m) is read whole.
pub const SEGMENT_M: f64 = SCAN_M + AFTER_M + 1.0;
/// Speed bands of the filters, km/h: the training sets' 160–420 km/h in eight bands of equal
/// ratio (×1.128, edges 160·2.625^(k/8) rounded to 0.1 km/h; a speed outside uses the nearest
/// band). Why so many: the wheelset rings at its own frequencies, so on the track grid its
/// ringing stretches with speed; across a band of ratio r a template averages oscillations
/// whose spacing differs by r, which blurs the ringing it can match (four bands of equal width
/// had r = 1.18–1.41).
pub const SPEED_EDGES_KMH: [f64; 9] = [160.0, 180.5, 203.7, 229.8, 259.2, 292.5, 330.0, 372.3, 420.0];
/// Weld-length bands, m: pipeline.md's 0.05–0.3 m in three bands of equal ratio (×1.82).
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

/// A record's ABA on the track grid, both boxes.
#[derive(Clone, Debug)]
pub struct Trace {
    /// Track position of grid point 0 from the record's first sample, m.
    pub start_m: f64,
    /// Band-passed ABA per side ([left, right]) on the grid, in units of the two sides' robust
    /// levels' geometric mean over the stretch read (so a filter's output does not depend on
    /// the sensors' gain or the record's noise).
    pub sides: [Vec<f64>; 2],
    /// The robust level of each side, m/s² (band-passed ABA: roughness response and noise).
    pub level_mps2: [f64; 2],
}

impl Trace {
    /// The unit the sides are in: the geometric mean of their levels, m/s².
    pub fn level(&self) -> f64 {
        (self.level_mps2[0] * self.level_mps2[1]).sqrt()
    }

    /// Grid index nearest to a track position (m from the record's first sample).
    pub fn index_of(&self, x_m: f64) -> Option<usize> {
        let k = ((x_m - self.start_m) / GRID_STEP_M).round();
        (k >= 0.0 && (k as usize) < self.sides[0].len()).then_some(k as usize)
    }

    /// The two boxes' window centred (as [`BEFORE_M`]/[`AFTER_M`]) at grid index `i`, the
    /// `weld_side`'s box first, into `out`; false where it does not fit.
    fn window(&self, i: usize, weld_side: usize, out: &mut Vec<f64>) -> bool {
        let (b, n) = (before_len(), window_len());
        if i < b || i - b + n > self.sides[0].len() {
            return false;
        }
        out.clear();
        out.extend_from_slice(&self.sides[weld_side][i - b..i - b + n]);
        out.extend_from_slice(&self.sides[1 - weld_side][i - b..i - b + n]);
        true
    }
}

/// The record's ABA band-passed (speed / [`HIGH_PASS_WAVELENGTH_M`] up to the grid's
/// anti-alias cut-off) and read on the track grid; with `around_m` (a track position from the
/// first sample) only the stretch the scan around it needs ([`SEGMENT_M`] either side — a
/// whole training record). None without both channels, a speed, or track for one window.
pub fn trace(record: &Record, speed_kmh: Option<f64>, around_m: Option<f64>) -> Option<Trace> {
    let v = speed_kmh.filter(|v| v.is_finite() && *v > 0.0)? / 3.6;
    let (l, r) = (record.aba(Side::Left)?, record.aba(Side::Right)?);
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
    let mut x: Vec<[f64; 2]> = l[a..b].iter().zip(&r[a..b]).map(|(&p, &q)| [p, q]).collect();
    let hp = Biquad::high_pass(fs, (v / HIGH_PASS_WAVELENGTH_M).min(0.2 * fs));
    let lp = Biquad::low_pass(fs, (LOW_PASS_FRACTION * 0.5 / GRID_STEP_M * v).min(0.45 * fs));
    for f in [hp, lp] {
        f.run(&mut x, false, None);
        f.run(&mut x, true, None);
    }
    let mut sides = [Vec::with_capacity(points as usize + 1), Vec::with_capacity(points as usize + 1)];
    for k in 0..=points as usize {
        let s = (EDGE_M + k as f64 * GRID_STEP_M) * samples_per_m;
        let i = (s.floor() as usize).min(n - 2);
        let t = s - i as f64;
        for (side, out) in sides.iter_mut().enumerate() {
            out.push(x[i][side] * (1.0 - t) + x[i + 1][side] * t);
        }
    }
    let level_mps2 = [robust_sigma(&sides[0]), robust_sigma(&sides[1])];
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

/// What is wrong with a bank of matched filters (field paths within `matched_filters`).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FilterBankError {
    #[error(
        "made on a {} m grid over −{}…+{} m: this weldcheck reads {GRID_STEP_M} m over −{BEFORE_M}…+{AFTER_M} m",
        Num(*grid_step_m), Num(*before_m), Num(*after_m)
    )]
    Grid { grid_step_m: f64, before_m: f64, after_m: f64 },
    #[error("{field} has {len} values: expected {expected}")]
    Length { field: String, len: usize, expected: usize },
    #[error(
        "shrinkage[{band}] = {}, from {windows} background stretches: expected a number in [0, 1] from 2 or more stretches, or null from fewer",
        shrinkage.map_or("null".to_string(), |s| Num(s).to_string())
    )]
    Shrinkage { band: usize, shrinkage: Option<f64>, windows: usize },
    #[error("filters[{filter}].{field} = {band}: expected a band that exists and has a background")]
    Band { filter: usize, field: &'static str, band: usize },
    #[error("filters[{filter}].welds = 0: expected at least 1")]
    Welds { filter: usize },
    #[error("filters[{filter}].weights: expected finite numbers whose squares sum to a finite number")]
    Weights { filter: usize },
    #[error("{field} = {}: expected a correlation within ±1", Num(*value))]
    Correlation { field: String, value: f64 },
    #[error("{field} = {}: expected 1 (a filter's correlation with itself)", Num(*value))]
    Normalisation { field: String, value: f64 },
    #[error("filters[{filter}].response_per_mm = {}: expected a positive finite number", Num(*value))]
    Response { filter: usize, value: f64 },
}

/// One matched filter: a weld of one sign and length band, at one speed band, on the first
/// box's rail.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Filter {
    pub speed_band: usize,
    pub convex: bool,
    pub lambda_band: usize,
    /// Training welds it was averaged over.
    pub welds: usize,
    /// Weights over the window, the weld side's box then the other's, scaled so that
    /// wᵀΣw = 1 (the output is in background standard deviations).
    pub weights: Vec<f64>,
    /// Background correlation of this filter's output with each filter of its speed band
    /// (bank order) read for the *other* rail: ρ = wᵀΣw′, w′ that filter with the boxes
    /// swapped. It lets a weld's response be told from the other rail's weld's.
    pub cross_rail: Vec<f64>,
    /// Background correlation with each filter of its speed band on the *same* rail, wᵀΣw″
    /// (bank order; 1 with itself): the Gram matrix of the other rail's filters, which the
    /// joint fit needs.
    pub same_rail: Vec<f64>,
    /// The filter's output for the mean weld of 1 mm in a record whose trace level is
    /// 1 m/s², wᵀμ_phys (μ_phys: the training welds' responses per mm in m/s²): a fitted
    /// amplitude in background standard deviations times the record's level, over this, is
    /// the weld's height in mm.
    pub response_per_mm: f64,
}

/// The filters of a model; the model file stores them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FilterBank {
    /// The grid and window they were made on (checked on load).
    pub grid_step_m: f64,
    pub before_m: f64,
    pub after_m: f64,
    /// Ledoit–Wolf shrinkage of each speed band's background covariance (None — `null` in
    /// the file — for a band with fewer than 2 background stretches, which has no filters),
    /// and how many background stretches it was measured on.
    pub shrinkage: Vec<Option<f64>>,
    pub background_windows: Vec<usize>,
    pub filters: Vec<Filter>,
}

/// What the filters say about one record: per side ([left, right]), and where their
/// strongest response lies from the impact, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Matched {
    pub side: [MatchedSide; 2],
    pub from_impact_m: f64,
}

impl Matched {
    pub const NAN: Matched = Matched { side: [MatchedSide::NAN; 2], from_impact_m: f64::NAN };
}

/// One training record as the filters need it.
pub struct Example<'a> {
    pub trace: &'a Trace,
    pub speed_kmh: f64,
    /// Signed weld height per side, mm, and length, m.
    pub delta_mm: [f64; 2],
    pub lambda_m: [f64; 2],
    /// Track position of the weld centre from the record's first sample, m (None: unknown,
    /// the record is used as background only if smooth).
    pub weld_m: Option<f64>,
}

/// Dot product in eight independent partial sums (so it vectorises; the sum's order is fixed).
fn dot(a: &[f64], b: &[f64]) -> f64 {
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

fn band(edges: &[f64], v: f64) -> usize {
    edges[1..edges.len() - 1].iter().filter(|&&e| v >= e).count()
}

/// Accumulated first and second moments of background windows.
#[derive(Clone)]
struct Moments {
    n: usize,
    sum: Vec<f64>,
    /// Σ x xᵀ (row-major, full).
    outer: Vec<f64>,
    /// Σ ‖x‖⁴ (about the final mean, second pass).
    fourth: f64,
}

impl Moments {
    fn new(p: usize) -> Self {
        Moments { n: 0, sum: vec![0.0; p], outer: vec![0.0; p * p], fourth: 0.0 }
    }
    fn add(&mut self, x: &[f64]) {
        let p = x.len();
        self.n += 1;
        for i in 0..p {
            self.sum[i] += x[i];
            let row = &mut self.outer[i * p..(i + 1) * p];
            let xi = x[i];
            for (o, &xj) in row.iter_mut().zip(x) {
                *o += xi * xj;
            }
        }
    }
    fn merge(mut self, o: Moments) -> Self {
        self.n += o.n;
        self.sum.iter_mut().zip(&o.sum).for_each(|(a, b)| *a += b);
        self.outer.iter_mut().zip(&o.outer).for_each(|(a, b)| *a += b);
        self.fourth += o.fourth;
        self
    }
}

/// The background stretches of one smooth record: grid indices drawn from a generator seeded
/// by the record's place in the set (reproducible), each read as is and mirrored.
fn background_indices(trace: &Trace, index: usize) -> Vec<usize> {
    let (b, n) = (before_len(), window_len());
    let len = trace.sides[0].len();
    if len < n {
        return Vec::new();
    }
    let mut rng = ChaCha8Rng::seed_from_u64(0x6d66_0000 + index as u64);
    (0..BACKGROUND_PER_RECORD).map(|_| b + rng.gen_range(0..=len - n)).collect()
}

/// Ledoit–Wolf shrinkage estimate of a covariance from its moments: (1 − s)·S + s·m·I with
/// S the sample covariance, m = tr S / p and s = min(b̄², d²) / d², d² = ‖S − mI‖²/p and
/// b̄² = (Σ‖x − x̄‖⁴ / n − ‖S‖²) / (n·p) (Ledoit & Wolf 2004, lemmas 3.2–3.4; the norm
/// ‖A‖² = tr AAᵀ).
fn ledoit_wolf(m: &Moments) -> (nalgebra::DMatrix<f64>, f64) {
    let p = m.sum.len();
    let n = m.n as f64;
    let mean: Vec<f64> = m.sum.iter().map(|s| s / n).collect();
    let s = nalgebra::DMatrix::from_fn(p, p, |i, j| m.outer[i * p + j] / n - mean[i] * mean[j]);
    let mu = s.trace() / p as f64;
    let frob2 = s.iter().map(|v| v * v).sum::<f64>();
    let d2 = (frob2 - 2.0 * mu * s.trace() + mu * mu * p as f64) / p as f64;
    let b2 = ((m.fourth / n - frob2) / (n * p as f64)).max(0.0);
    let shrink = if d2 > 0.0 { (b2.min(d2) / d2).clamp(0.0, 1.0) } else { 1.0 };
    let mut c = s * (1.0 - shrink);
    for i in 0..p {
        c[(i, i)] += shrink * mu;
    }
    (c, shrink)
}

impl FilterBank {
    /// Fits the filters on training records: background from the smooth ones, responses
    /// from those with a weld on one rail only and a known weld position.
    pub fn fit(examples: &[Example]) -> Result<FilterBank, DetectError> {
        let p = 2 * window_len();
        let bands = SPEED_EDGES_KMH.len() - 1;
        let smooth = |e: &Example| e.delta_mm == [0.0, 0.0];
        // Sums over fixed chunks of the set, merged in order: the same bits on any number of
        // threads (a thread-scheduled reduction would round differently from run to run).
        // Pass 1: moments per speed band (the mean is needed before the fourth moments).
        let pass = |mean: Option<&[Vec<f64>]>| -> Vec<Moments> {
            examples
                .par_chunks(FIT_CHUNK)
                .enumerate()
                .map(|(c, chunk)| {
                    let mut acc = vec![Moments::new(p); bands];
                    let mut w = Vec::with_capacity(p);
                    for (j, e) in chunk.iter().enumerate().filter(|(_, e)| smooth(e)) {
                        let sb = band(&SPEED_EDGES_KMH, e.speed_kmh);
                        for i in background_indices(e.trace, c * FIT_CHUNK + j) {
                            for side in 0..2 {
                                if e.trace.window(i, side, &mut w) {
                                    match mean {
                                        None => acc[sb].add(&w),
                                        Some(m) => {
                                            let d2: f64 = w.iter().zip(&m[sb]).map(|(a, b)| (a - b) * (a - b)).sum();
                                            acc[sb].fourth += d2 * d2;
                                        }
                                    }
                                }
                            }
                        }
                    }
                    acc
                })
                .collect::<Vec<_>>()
                .into_iter()
                .fold(vec![Moments::new(p); bands], |a, b| a.into_iter().zip(b).map(|(x, y)| x.merge(y)).collect())
        };
        let mut moments = pass(None);
        let means: Vec<Vec<f64>> = moments.iter().map(|m| m.sum.iter().map(|s| s / m.n.max(1) as f64).collect()).collect();
        for (m, f) in moments.iter_mut().zip(pass(Some(&means))) {
            m.fourth = f.fourth;
        }
        // Mean response per mm of weld, per (speed band, sign, length band), weld side first.
        let keys = bands * 2 * (LAMBDA_EDGES_M.len() - 1);
        let key = |sb: usize, convex: bool, lb: usize| (sb * 2 + convex as usize) * (LAMBDA_EDGES_M.len() - 1) + lb;
        let responses = examples
            .par_chunks(FIT_CHUNK)
            .map(|chunk| {
                let mut acc = vec![(0usize, vec![0.0; p], vec![0.0; p]); keys];
                let mut w = Vec::with_capacity(p);
                for e in chunk {
                    let one_side = (e.delta_mm[0] == 0.0) != (e.delta_mm[1] == 0.0);
                    let (true, Some(x)) = (one_side, e.weld_m) else { continue };
                    let side = if e.delta_mm[0] != 0.0 { 0 } else { 1 };
                    if let Some(i) = e.trace.index_of(x) {
                        if e.trace.window(i, side, &mut w) {
                            let d = e.delta_mm[side];
                            let k = key(band(&SPEED_EDGES_KMH, e.speed_kmh), d > 0.0, band(&LAMBDA_EDGES_M, e.lambda_m[side]));
                            acc[k].0 += 1;
                            acc[k].1.iter_mut().zip(&w).for_each(|(a, b)| *a += b / d.abs());
                            let level = e.trace.level();
                            acc[k].2.iter_mut().zip(&w).for_each(|(a, b)| *a += b * level / d.abs());
                        }
                    }
                }
                acc
            })
            .collect::<Vec<_>>()
            .into_iter()
            .fold(vec![(0usize, vec![0.0; p], vec![0.0; p]); keys], |a, b| {
                let add = |u: &[f64], v: &[f64]| u.iter().zip(v).map(|(p, q)| p + q).collect::<Vec<f64>>();
                a.into_iter().zip(b).map(|(x, y)| (x.0 + y.0, add(&x.1, &y.1), add(&x.2, &y.2))).collect()
            });
        let mut filters = Vec::new();
        let mut shrinkage = Vec::new();
        for (sb, m) in moments.iter().enumerate() {
            if m.n < 2 {
                // No covariance to whiten with: this band gets no filters.
                shrinkage.push(None);
                continue;
            }
            let (c, s) = ledoit_wolf(m);
            shrinkage.push(Some(s));
            let Some(chol) = c.clone().cholesky() else {
                return Err(DetectError::Training(format!("speed band {sb}: background covariance is not positive definite")));
            };
            let first = filters.len();
            for convex in [true, false] {
                for lb in 0..LAMBDA_EDGES_M.len() - 1 {
                    let (count, sum, phys) = &responses[key(sb, convex, lb)];
                    if *count == 0 {
                        continue;
                    }
                    let mu = nalgebra::DVector::from_iterator(p, sum.iter().map(|v| v / *count as f64));
                    let w = chol.solve(&mu);
                    let norm = (w.dot(&(&c * &w))).sqrt();
                    if !(norm > 0.0 && norm.is_finite()) {
                        continue;
                    }
                    filters.push(Filter {
                        speed_band: sb,
                        convex,
                        lambda_band: lb,
                        welds: *count,
                        weights: w.iter().map(|v| v / norm).collect(),
                        cross_rail: Vec::new(),
                        same_rail: Vec::new(),
                        response_per_mm: w.iter().zip(phys.iter()).map(|(a, b)| a * b).sum::<f64>() / norm / *count as f64,
                    });
                }
            }
            // ρ between each filter and each other one read for the other rail.
            let half = window_len();
            let swapped: Vec<nalgebra::DVector<f64>> = filters[first..]
                .iter()
                .map(|g| nalgebra::DVector::from_iterator(p, g.weights[half..].iter().chain(&g.weights[..half]).copied()))
                .collect();
            let sigma_w: Vec<nalgebra::DVector<f64>> = swapped.iter().map(|g| &c * g).collect();
            let sigma_own: Vec<nalgebra::DVector<f64>> =
                filters[first..].iter().map(|g| &c * nalgebra::DVector::from_column_slice(&g.weights)).collect();
            for f in &mut filters[first..] {
                let w = nalgebra::DVector::from_column_slice(&f.weights);
                f.cross_rail = sigma_w.iter().map(|sg| w.dot(sg)).collect();
                f.same_rail = sigma_own.iter().map(|sg| w.dot(sg)).collect();
            }
        }
        if filters.is_empty() {
            return Err(DetectError::Training(
                "no matched filter could be made: the set needs smooth records and records with a weld on one rail (and their weld_time_s)".into(),
            ));
        }
        Ok(FilterBank {
            grid_step_m: GRID_STEP_M,
            before_m: BEFORE_M,
            after_m: AFTER_M,
            shrinkage,
            background_windows: moments.iter().map(|m| m.n).collect(),
            filters,
        })
    }

    /// Checks a bank read from a file (or just fitted) against this build's grid and window,
    /// and every value in it: lengths, band indexes, finite numbers, correlations within ±1.
    pub fn check(&self) -> Result<(), FilterBankError> {
        use FilterBankError as E;
        if self.grid_step_m != GRID_STEP_M || self.before_m != BEFORE_M || self.after_m != AFTER_M {
            return Err(E::Grid { grid_step_m: self.grid_step_m, before_m: self.before_m, after_m: self.after_m });
        }
        let bands = SPEED_EDGES_KMH.len() - 1;
        if self.shrinkage.len() != bands {
            return Err(E::Length { field: "shrinkage".into(), len: self.shrinkage.len(), expected: bands });
        }
        if self.background_windows.len() != bands {
            return Err(E::Length { field: "background_windows".into(), len: self.background_windows.len(), expected: bands });
        }
        for (b, (s, &n)) in self.shrinkage.iter().zip(&self.background_windows).enumerate() {
            match s {
                None if n < 2 => {}
                Some(s) if n >= 2 && (0.0..=1.0).contains(s) => {}
                _ => return Err(E::Shrinkage { band: b, shrinkage: *s, windows: n }),
            }
        }
        // The bands first: the correlations' lengths follow from them.
        for (k, f) in self.filters.iter().enumerate() {
            if f.speed_band >= bands || self.shrinkage[f.speed_band].is_none() {
                return Err(E::Band { filter: k, field: "speed_band", band: f.speed_band });
            }
            if f.lambda_band >= LAMBDA_EDGES_M.len() - 1 {
                return Err(E::Band { filter: k, field: "lambda_band", band: f.lambda_band });
            }
        }
        let p = 2 * window_len();
        for (k, f) in self.filters.iter().enumerate() {
            let field = |name: &str| format!("filters[{k}].{name}");
            if f.welds == 0 {
                return Err(E::Welds { filter: k });
            }
            if f.weights.len() != p {
                return Err(E::Length { field: field("weights"), len: f.weights.len(), expected: p });
            }
            // The outputs are dot products of the weights with windows of unit level: a
            // sum of squares that overflows would overflow them.
            if !f.weights.iter().map(|w| w * w).sum::<f64>().is_finite() {
                return Err(E::Weights { filter: k });
            }
            let in_band: Vec<usize> = (0..self.filters.len()).filter(|&j| self.filters[j].speed_band == f.speed_band).collect();
            for (name, rho, open) in [("cross_rail", &f.cross_rail, true), ("same_rail", &f.same_rail, false)] {
                if rho.len() != in_band.len() {
                    return Err(E::Length { field: field(name), len: rho.len(), expected: in_band.len() });
                }
                // A correlation of the filter with a different one is inside ±1 (1 only with
                // itself, allowing for rounding).
                if let Some((i, &r)) = rho.iter().enumerate().find(|(_, r)| !(if open { r.abs() < 1.0 } else { r.abs() <= 1.0 + 1e-9 })) {
                    return Err(E::Correlation { field: format!("{}[{i}]", field(name)), value: r });
                }
            }
            // Scaled so that wᵀΣw = 1: its correlation with itself.
            let own = in_band.iter().position(|&j| j == k).unwrap_or(0);
            if (f.same_rail[own] - 1.0).abs() > 1e-6 {
                return Err(E::Normalisation { field: format!("{}[{own}]", field("same_rail")), value: f.same_rail[own] });
            }
            if !(f.response_per_mm > 0.0 && f.response_per_mm.is_finite()) {
                return Err(E::Response { filter: k, value: f.response_per_mm });
            }
        }
        Ok(())
    }

    /// The filters' responses over the track within [`SCAN_M`] of the impact (track
    /// position `impact_m` from the record's first sample), for the record's speed band.
    pub fn features(&self, trace: &Trace, speed_kmh: f64, impact_m: f64) -> Matched {
        let sb = band(&SPEED_EDGES_KMH, speed_kmh);
        let filters: Vec<&Filter> = self.filters.iter().filter(|f| f.speed_band == sb).collect();
        let (b, n) = (before_len(), window_len());
        let len = trace.sides[0].len();
        if filters.is_empty() || len < n {
            return Matched::NAN;
        }
        let centre = ((impact_m - trace.start_m) / GRID_STEP_M).round();
        let reach = (SCAN_M / GRID_STEP_M).round();
        let lo = (centre - reach).max(b as f64) as usize;
        let hi = ((centre + reach) as usize).min(len - n + b);
        if lo > hi {
            return Matched::NAN;
        }
        // z[side][filter][position - lo]
        let z: Vec<Vec<Vec<f64>>> = (0..2)
            .map(|side| {
                let (own, other) = (&trace.sides[side], &trace.sides[1 - side]);
                filters
                    .iter()
                    .map(|f| {
                        let (wo, wt) = f.weights.split_at(n);
                        (lo..=hi)
                            .map(|i| {
                                let a = &own[i - b..i - b + n];
                                let c = &other[i - b..i - b + n];
                                dot(a, wo) + dot(c, wt)
                            })
                            .collect()
                    })
                    .collect()
            })
            .collect();
        let best_at = |side: usize, convex: bool, i: usize| -> f64 {
            filters.iter().zip(&z[side]).filter(|(f, _)| f.convex == convex).map(|(_, zs)| zs[i]).fold(f64::NAN, f64::max)
        };
        // The event: where any filter on either side responds most.
        let mut event = (0, f64::NEG_INFINITY);
        for zs in z.iter().flatten() {
            for (i, &v) in zs.iter().enumerate() {
                if v > event.1 {
                    event = (i, v);
                }
            }
        }
        // At the event, each filter's response with the other rail's strongest one taken out:
        // the whitened response's part orthogonal to that filter's, (z − ρz′)/√(1 − ρ²).
        let partial = |side: usize, convex: bool| -> f64 {
            let other = &z[1 - side];
            let Some(g) = (0..filters.len()).max_by(|&a, &b| other[a][event.0].total_cmp(&other[b][event.0])) else {
                return f64::NAN;
            };
            filters
                .iter()
                .zip(&z[side])
                .filter(|(f, _)| f.convex == convex)
                .map(|(f, zs)| {
                    let rho = f.cross_rail[g];
                    (zs[event.0] - rho * other[g][event.0]) / (1.0 - rho * rho).sqrt()
                })
                .fold(f64::NAN, f64::max)
        };
        // At the event, each filter's response fitted jointly with every filter of the band on
        // the other rail: a weld there of any sign and length, not only its strongest filter's
        // (a strong weld's response is fitted by none of them exactly, and what one leaves
        // over hides a weak weld beside it). In whitened coordinates the other rail's filters
        // span U, with Gram matrix G (`same_rail`) and r = Uᵀu (`cross_rail`); least squares
        // of y = a·u + U·b gives â = (z − rᵀG⁺z′)/(1 − rᵀG⁺r), in background standard
        // deviations â·√(1 − rᵀG⁺r). G⁺: the pseudo-inverse (neighbouring length bands' filters
        // are nearly parallel; the cut-off is rounding, not a tuning).
        let gram = nalgebra::DMatrix::from_fn(filters.len(), filters.len(), |j, k| filters[j].same_rail[k]);
        let gram_pinv = gram.pseudo_inverse(1e-10).ok();
        let joint = |side: usize| -> Vec<(f64, f64)> {
            let Some(gp) = &gram_pinv else { return vec![(f64::NAN, f64::NAN); filters.len()] };
            let other = nalgebra::DVector::from_iterator(filters.len(), z[1 - side].iter().map(|zs| zs[event.0]));
            let g_other = gp * other;
            filters
                .iter()
                .zip(&z[side])
                .map(|(f, zs)| {
                    let r = nalgebra::DVector::from_column_slice(&f.cross_rail);
                    let left_over = 1.0 - r.dot(&(gp * &r));
                    if !(left_over > 1e-9) {
                        return (f64::NAN, f64::NAN);
                    }
                    let a = (zs[event.0] - r.dot(&g_other)) / left_over;
                    (a * left_over.sqrt(), a * trace.level() / f.response_per_mm)
                })
                .collect()
        };
        let mut out = Matched::NAN;
        for side in 0..2 {
            let fits = joint(side);
            let best_joint = |convex: bool| {
                filters.iter().zip(&fits).filter(|(f, _)| f.convex == convex).map(|(_, j)| j.0).fold(f64::NAN, f64::max)
            };
            // The height of the weld the best-fitting filter says (a concave filter's template
            // is a sunk weld's response per mm of depth).
            let height_mm = filters
                .iter()
                .zip(&fits)
                .filter(|(_, j)| j.0.is_finite())
                .max_by(|a, b| a.1.0.total_cmp(&b.1.0))
                .map_or(f64::NAN, |(f, j)| if f.convex { j.1 } else { -j.1 });
            let mut best = [(f64::NAN, f64::NAN); 2]; // (z, λ band centre) per sign
            for (f, zs) in filters.iter().zip(&z[side]) {
                let m = zs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let slot = &mut best[usize::from(!f.convex)];
                if !(m <= slot.0) {
                    *slot = (m, (LAMBDA_EDGES_M[f.lambda_band] * LAMBDA_EDGES_M[f.lambda_band + 1]).sqrt());
                }
            }
            let lambda = if best[0].0 >= best[1].0 || best[1].0.is_nan() { best[0].1 } else { best[1].1 };
            out.side[side] = MatchedSide {
                mf_convex_z: best[0].0,
                mf_concave_z: best[1].0,
                mf_convex_at_event: best_at(side, true, event.0),
                mf_concave_at_event: best_at(side, false, event.0),
                mf_convex_partial: partial(side, true),
                mf_concave_partial: partial(side, false),
                mf_lambda_m: lambda,
                mf_convex_joint: best_joint(true),
                mf_concave_joint: best_joint(false),
                mf_height_mm: height_mm,
                mf_level_mps2: trace.level_mps2[side],
            };
        }
        out.from_impact_m = trace.start_m + (lo + event.0) as f64 * GRID_STEP_M - impact_m;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::vector::FeatureGroup;

    fn record(fs: f64, speed: f64, left: impl Fn(f64) -> f64, right: impl Fn(f64) -> f64, seconds: f64) -> Record {
        let n = (seconds * fs) as usize;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
        let mut rec = Record::new(t.clone());
        rec.aba_left = Some(t.iter().map(|&x| left(x)).collect());
        rec.aba_right = Some(t.iter().map(|&x| right(x)).collect());
        rec.speed_kmh = Some(speed);
        rec
    }

    #[test]
    fn trace_is_on_the_track_grid_and_scaled_to_its_level() {
        // 300 km/h for 40 ms: 3.33 m of track, less 0.1 m at each end.
        let rec = record(25_600.0, 300.0, |t| (std::f64::consts::TAU * 400.0 * t).sin(), |t| 5.0 * (std::f64::consts::TAU * 400.0 * t).sin(), 0.04);
        let tr = trace(&rec, Some(300.0), None).expect("trace");
        let expected = ((0.04 - 1.0 / 25_600.0) * 300.0 / 3.6 - 0.2) / GRID_STEP_M;
        assert!((tr.sides[0].len() as f64 - expected.floor() - 1.0).abs() < 1.0, "{} {expected}", tr.sides[0].len());
        // Both sides in one unit, the levels' geometric mean: the 5× right channel reads 5×.
        let rms = |v: &[f64]| (v.iter().map(|a| a * a).sum::<f64>() / v.len() as f64).sqrt();
        assert!((rms(&tr.sides[1]) / rms(&tr.sides[0]) - 5.0).abs() < 1e-6);
        assert!((tr.level_mps2[1] / tr.level_mps2[0] - 5.0).abs() < 1e-6);
        // A 400 Hz tone at 83.3 m/s is a 0.208 m wave on the grid: zero crossings 0.104 m apart.
        let s = &tr.sides[0][20..tr.sides[0].len() - 20];
        let crossings = s.windows(2).filter(|w| w[0] * w[1] < 0.0).count() as f64;
        let span = s.len() as f64 * GRID_STEP_M;
        assert!((span / crossings - 0.104).abs() < 0.01, "{}", span / crossings);
        // Without a speed or a channel, no trace.
        assert!(trace(&rec, None, None).is_none());
        let mut one = Record::new(rec.time_s.clone());
        one.aba_left = rec.aba_left.clone();
        assert!(trace(&one, Some(300.0), None).is_none());
        // Around a point, only the stretch the scan needs: a 3.33 m record is read whole, the
        // same trace; of a long one 2 × 3.1 m.
        let part = trace(&rec, Some(300.0), Some(1.0)).expect("trace");
        assert!(part.start_m == tr.start_m && part.sides == tr.sides);
        let long = record(25_600.0, 300.0, |t| (std::f64::consts::TAU * 400.0 * t).sin(), |t| (std::f64::consts::TAU * 400.0 * t).cos(), 0.5);
        let part = trace(&long, Some(300.0), Some(20.0)).expect("trace");
        assert!((part.start_m - (20.0 - SEGMENT_M + EDGE_M)).abs() < 0.02, "{}", part.start_m);
        assert!(((part.sides[0].len() as f64) * GRID_STEP_M - (2.0 * SEGMENT_M - 2.0 * EDGE_M)).abs() < 0.03);
    }

    #[test]
    fn ledoit_wolf_shrinks_little_with_many_samples_and_fully_for_white_noise_of_equal_variance() {
        let p = 6;
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut gauss = || {
            let mut v = [0.0];
            crate::synth::add_noise(&mut v, 1.0, &mut rng);
            v[0]
        };
        // Strongly correlated data: a common factor in every coordinate.
        let mut m = Moments::new(p);
        let rows: Vec<Vec<f64>> = (0..5000)
            .map(|_| {
                let c = gauss();
                (0..p).map(|_| 3.0 * c + 0.3 * gauss()).collect()
            })
            .collect();
        rows.iter().for_each(|r| m.add(r));
        let mean: Vec<f64> = m.sum.iter().map(|s| s / m.n as f64).collect();
        m.fourth = rows.iter().map(|r| r.iter().zip(&mean).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().powi(2)).sum();
        let (c, s) = ledoit_wolf(&m);
        assert!(s < 0.01, "{s}");
        assert!((c[(0, 1)] - 9.0).abs() < 0.6, "{}", c[(0, 1)]);
        // White noise of unit variance: the truth is m·I, so the shrinkage is large.
        let mut w = Moments::new(p);
        let rows: Vec<Vec<f64>> = (0..200).map(|_| (0..p).map(|_| gauss()).collect()).collect();
        rows.iter().for_each(|r| w.add(r));
        let mean: Vec<f64> = w.sum.iter().map(|s| s / w.n as f64).collect();
        w.fourth = rows.iter().map(|r| r.iter().zip(&mean).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().powi(2)).sum();
        let (_, s) = ledoit_wolf(&w);
        assert!(s > 0.5, "{s}");
    }

    /// A weld response (a 2.5 ms burst on the weld side, half as much and inverted on the
    /// other) in white background: the fitted filter finds it, of the right sign, where it is.
    #[test]
    fn a_fitted_filter_finds_a_burst_below_the_background_level() {
        let (fs, speed) = (12_800.0, 300.0);
        let v = speed / 3.6;
        let seconds = 0.036; // 3 m of track
        let weld_t = 0.018;
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut noise = move || -> Vec<f64> {
            let mut v = vec![0.0; (seconds * fs) as usize];
            crate::synth::add_noise(&mut v, 1.0, &mut rng);
            v
        };
        let burst = |t: f64, amp: f64| amp * (-((t - weld_t) / 0.0012).powi(2)).exp() * (std::f64::consts::TAU * 700.0 * t).sin();
        let make = |delta: [f64; 2], nl: Vec<f64>, nr: Vec<f64>| {
            let t: Vec<f64> = (0..nl.len()).map(|i| i as f64 / fs).collect();
            let l: Vec<f64> = t.iter().zip(&nl).map(|(&t, n)| n + burst(t, delta[0]) - 0.5 * burst(t, delta[1])).collect();
            let r: Vec<f64> = t.iter().zip(&nr).map(|(&t, n)| n + burst(t, delta[1]) - 0.5 * burst(t, delta[0])).collect();
            let mut rec = Record::new(t);
            rec.aba_left = Some(l);
            rec.aba_right = Some(r);
            trace(&rec, Some(speed), None).expect("trace")
        };
        let mut traces = Vec::new();
        for k in 0..300 {
            // Training welds of 2 (the response per mm is the burst's): a template averaged
            // over n noisy welds has ‖μ̂‖² ≈ ‖μ‖² + p/n in whitened units, so the height it
            // reads is low by about p/(n‖μ‖²) — 14 % for welds of 1 here, 4 % for 2, and
            // under 10⁻³ for the shipped bank (≥ 388 welds a filter, 25–190 σ per mm over
            // the held-out records' levels).
            let delta = match k % 3 {
                0 => [0.0, 0.0],
                1 => [2.0, 0.0],
                _ => [0.0, 2.0],
            };
            traces.push((make(delta, noise(), noise()), delta));
        }
        let examples: Vec<Example> = traces
            .iter()
            .map(|(tr, d)| Example { trace: tr, speed_kmh: speed, delta_mm: *d, lambda_m: [0.1, 0.1], weld_m: Some(weld_t * v) })
            .collect();
        let bank = FilterBank::fit(&examples).expect("fit");
        assert!(bank.check().is_ok());
        // Convex only (no concave training welds), one length band, one speed band.
        assert_eq!(bank.filters.len(), 1);
        assert!(bank.filters[0].convex && bank.filters[0].welds == 200);
        // A burst half the noise's peak level (1.5 σ against about 3 σ) on the right rail,
        // 0.3 m from where the impact was said to be: found there.
        let tr = make([0.0, 1.5], noise(), noise());
        let m = bank.features(&tr, speed, weld_t * v - 0.3);
        assert!(m.side[1].mf_convex_z > 4.0, "{:?}", m);
        assert!(m.side[1].mf_convex_z > m.side[0].mf_convex_z + 2.0, "{:?}", m);
        assert!((m.from_impact_m - 0.3).abs() < 0.03, "{}", m.from_impact_m);
        assert!(m.side[0].mf_concave_z.is_nan() && m.side[1].mf_concave_z.is_nan());
        // The left box moves too, the other way: at the event the left filter reads the right
        // weld's response negatively; with it taken out, what is left on the left is
        // background, while the right keeps most of its own (ρ is near −0.8 here, √(1 − ρ²) near 0.6).
        let strong_trace = make([0.0, 3.0], noise(), noise());
        let strong = bank.features(&strong_trace, speed, weld_t * v);
        assert!(strong.side[0].mf_convex_at_event < -4.0, "{strong:?}");
        assert!(strong.side[0].mf_convex_partial.abs() < 3.0, "{strong:?}");
        assert!(strong.side[1].mf_convex_partial > 4.0 && strong.side[1].mf_convex_partial < strong.side[1].mf_convex_at_event, "{strong:?}");
        // With one filter a band the joint fit is that same removal; the height it reads is
        // the burst's on average (one record's is noisy: the joint fit pays 1/√(1 − ρ²)).
        assert!((strong.side[0].mf_convex_joint - strong.side[0].mf_convex_partial).abs() < 1e-9 * strong.side[0].mf_convex_partial.abs(), "{strong:?}");
        let mean_height = (0..20).map(|_| bank.features(&make([0.0, 3.0], noise(), noise()), speed, weld_t * v).side[1].mf_height_mm).sum::<f64>() / 20.0;
        assert!((mean_height / 3.0 - 1.0).abs() < 0.1, "{mean_height}");
        // The wheelset is symmetric: the same record with the boxes swapped reads swapped.
        let swapped = Trace {
            start_m: strong_trace.start_m,
            sides: [strong_trace.sides[1].clone(), strong_trace.sides[0].clone()],
            level_mps2: [strong_trace.level_mps2[1], strong_trace.level_mps2[0]],
        };
        let back = bank.features(&swapped, speed, weld_t * v);
        let bits = |a: &MatchedSide| a.values().into_iter().map(f64::to_bits).collect::<Vec<_>>();
        assert_eq!(bits(&back.side[0]), bits(&strong.side[1]));
        assert_eq!(bits(&back.side[1]), bits(&strong.side[0]));
        assert_eq!(back.from_impact_m, strong.from_impact_m);
        // Background alone: of the order of the scan's extreme of unit-variance noise.
        let quiet = bank.features(&make([0.0, 0.0], noise(), noise()), speed, weld_t * v);
        assert!(quiet.side[1].mf_convex_z < 4.0, "{:?}", quiet);
    }

    /// Two weld lengths, two filters: a strong weld on the right rail whose response is
    /// neither filter's (half of each) leaves the left box nothing the joint fit calls a weld,
    /// and a weak left weld beside it still stands out of it.
    #[test]
    fn the_joint_fit_takes_out_the_other_rails_weld_of_any_length() {
        let (fs, speed) = (12_800.0, 300.0);
        let v = speed / 3.6;
        let (seconds, weld_t) = (0.036, 0.018);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut noise = move || -> Vec<f64> {
            let mut v = vec![0.0; (seconds * fs) as usize];
            crate::synth::add_noise(&mut v, 1.0, &mut rng);
            v
        };
        // Short welds ring fast and briefly, long ones slowly; the other box answers with a
        // different shape (a lag) so the cross-rail coupling is not a plain copy.
        let short = |t: f64| (-((t - weld_t) / 0.0008).powi(2)).exp() * (std::f64::consts::TAU * 900.0 * t).sin();
        let long = |t: f64| (-((t - weld_t) / 0.0025).powi(2)).exp() * (std::f64::consts::TAU * 450.0 * t).sin();
        let response = |t: f64, amp: f64, mix: f64| amp * ((1.0 - mix) * short(t) + mix * long(t));
        // delta per side with a mix (0: short, 1: long) per side.
        let make = |delta: [f64; 2], mix: [f64; 2], nl: Vec<f64>, nr: Vec<f64>| {
            let t: Vec<f64> = (0..nl.len()).map(|i| i as f64 / fs).collect();
            let side = |own: usize, n: &[f64]| -> Vec<f64> {
                t.iter()
                    .zip(n)
                    .map(|(&t, n)| n + response(t, delta[own], mix[own]) - 0.6 * response(t - 0.0004, delta[1 - own], mix[1 - own]))
                    .collect()
            };
            let mut rec = Record::new(t.clone());
            rec.aba_left = Some(side(0, &nl));
            rec.aba_right = Some(side(1, &nr));
            trace(&rec, Some(speed), None).expect("trace")
        };
        let mut traces = Vec::new();
        for k in 0..500 {
            let (delta, lambda, mix) = match k % 5 {
                0 => ([0.0, 0.0], 0.1, 0.0),
                1 => ([1.0, 0.0], 0.06, 0.0),
                2 => ([0.0, 1.0], 0.06, 0.0),
                3 => ([1.0, 0.0], 0.25, 1.0),
                _ => ([0.0, 1.0], 0.25, 1.0),
            };
            traces.push((make(delta, [mix; 2], noise(), noise()), delta, lambda));
        }
        let examples: Vec<Example> = traces
            .iter()
            .map(|(tr, d, l)| Example { trace: tr, speed_kmh: speed, delta_mm: *d, lambda_m: [*l; 2], weld_m: Some(weld_t * v) })
            .collect();
        let bank = FilterBank::fit(&examples).expect("fit");
        assert_eq!(bank.filters.len(), 2);
        assert!(bank.check().is_ok());
        let f = &bank.filters[0];
        assert!((f.same_rail[0] - 1.0).abs() < 1e-9 && f.same_rail[1].abs() < 1.0);
        // A strong right weld of neither length, nothing on the left: the joint fit leaves the
        // left box background in every one of 20 records.
        for _ in 0..20 {
            let m = bank.features(&make([0.0, 6.0], [0.5; 2], noise(), noise()), speed, weld_t * v);
            assert!(m.side[1].mf_convex_joint > 8.0, "{m:?}");
            assert!(m.side[0].mf_convex_joint < 3.5, "{m:?}");
        }
        // A weak left weld beside it is seen, and its height read without bias (the mean of
        // 20 records: the estimate is linear in the record and the response is a template's).
        let mut heights = 0.0;
        for _ in 0..20 {
            let m = bank.features(&make([2.0, 6.0], [0.0, 0.5], noise(), noise()), speed, weld_t * v);
            assert!(m.side[0].mf_convex_joint > 3.0, "{m:?}");
            heights += m.side[0].mf_height_mm / 20.0;
        }
        assert!((heights / 2.0 - 1.0).abs() < 0.1, "{heights}");
    }
}
