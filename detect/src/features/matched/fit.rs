//! Fitting the filters on a training set: the background's covariance per speed band, the
//! mean weld response per band, sign and length, and the correlations between filters.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use super::{BACKGROUND_PER_RECORD, Boxes, FIT_CHUNK, Filter, FilterBank, FilterSet, LAMBDA_EDGES_M, SPEED_EDGES_KMH, Trace, band, before_len, window_len};
use crate::error::DetectError;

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

/// Accumulated first and second moments of background windows.
#[derive(Clone)]
pub(super) struct Moments {
    pub(super) n: usize,
    pub(super) sum: Vec<f64>,
    /// Σ x xᵀ (row-major, full).
    outer: Vec<f64>,
    /// Σ ‖x‖⁴ (about the final mean, second pass).
    pub(super) fourth: f64,
}

impl Moments {
    pub(super) fn new(p: usize) -> Self {
        Moments { n: 0, sum: vec![0.0; p], outer: vec![0.0; p * p], fourth: 0.0 }
    }
    pub(super) fn add(&mut self, x: &[f64]) {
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
    let len = trace.len();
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
pub(super) fn ledoit_wolf(m: &Moments) -> (nalgebra::DMatrix<f64>, f64) {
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

/// Per (speed band, sign, length band): the welds summed, and the sum of their windows per mm
/// of weld in trace units and in m/s² (the trace's level times its units).
type Responses = Vec<(usize, Vec<f64>, Vec<f64>)>;

/// Length bands of the filters.
const LAMBDA_BANDS: usize = LAMBDA_EDGES_M.len() - 1;

/// Index of a (speed band, sign, length band) in [`Responses`].
fn key(sb: usize, convex: bool, lb: usize) -> usize {
    (sb * 2 + convex as usize) * LAMBDA_BANDS + lb
}

impl FilterBank {
    /// Fits the filters on training records: background from the smooth ones, responses
    /// from those with a weld on one rail only and a known weld position; the two-box filters
    /// from the records with both channels, the one-box ones from every box of every record
    /// (a box rings the same whether or not the other was recorded).
    pub fn fit(examples: &[Example]) -> Result<FilterBank, DetectError> {
        let two_box = FilterSet::fit(examples, Boxes::Two)?;
        let one_box = FilterSet::fit(examples, Boxes::One)?;
        if two_box.filters.is_empty() && one_box.filters.is_empty() {
            // What a filter needs, counted per speed band: smooth records (its background) and
            // records with a weld on one rail at a known position.
            let bands = SPEED_EDGES_KMH.len() - 1;
            let in_band = |keep: &dyn Fn(&Example) -> bool| {
                let mut seen = vec![false; bands];
                let n = examples.iter().filter(|e| keep(e)).inspect(|e| seen[band(&SPEED_EDGES_KMH, e.speed_kmh)] = true).count();
                (n, seen)
            };
            let (smooth, with_bg) = in_band(&|e| e.delta_mm == [0.0, 0.0]);
            let (welded, with_weld) = in_band(&|e| (e.delta_mm[0] == 0.0) != (e.delta_mm[1] == 0.0) && e.weld_m.is_some());
            let shared = with_bg.iter().zip(&with_weld).filter(|(a, b)| **a && **b).count();
            return Err(DetectError::Training(format!(
                "no matched filter could be made: a filter needs, within one of its {bands} speed bands over {:.0}–{:.0} km/h, smooth records (its background) and records with a weld on one rail at a known weld_time_s, each spanning 1.2 m of track; this set's {smooth} smooth and {welded} one-rail records share {shared} band(s) (a few hundred records cover them all)",
                SPEED_EDGES_KMH[0],
                SPEED_EDGES_KMH[bands],
            )));
        }
        Ok(FilterBank {
            grid_step_m: super::GRID_STEP_M,
            before_m: super::BEFORE_M,
            after_m: super::AFTER_M,
            two_box,
            one_box: (!one_box.filters.is_empty()).then_some(one_box),
        })
    }
}

impl FilterSet {
    /// The filters of one layout, per speed band that has a background.
    fn fit(examples: &[Example], boxes: Boxes) -> Result<FilterSet, DetectError> {
        let moments = background_moments(examples, boxes);
        let responses = weld_responses(examples, boxes);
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
            let mut band_filters = whitened_filters(sb, &c, &responses)?;
            correlate(&mut band_filters, &c, boxes);
            filters.append(&mut band_filters);
        }
        Ok(FilterSet { shrinkage, background_windows: moments.iter().map(|m| m.n).collect(), filters })
    }
}

/// The window a filter of `boxes` reads at grid index `i` for a weld on `side`, into `out`;
/// false where the trace cannot give it.
fn window(trace: &Trace, boxes: Boxes, i: usize, side: usize, out: &mut Vec<f64>) -> bool {
    match boxes {
        Boxes::Two => trace.window(i, side, out),
        Boxes::One => trace.one_box_window(i, side, out),
    }
}

/// The level a filter of `boxes` reads a weld on `side` in, m/s² (the unit of [`window`]).
fn window_level(trace: &Trace, boxes: Boxes, side: usize) -> f64 {
    match boxes {
        Boxes::Two => trace.level(),
        Boxes::One => trace.level_mps2[side],
    }
}

/// The background's moments per speed band, from the smooth records' stretches: two passes,
/// since the fourth moments are taken about the mean of the first.
fn background_moments(examples: &[Example], boxes: Boxes) -> Vec<Moments> {
    let mut moments = moments_pass(examples, boxes, None);
    let means: Vec<Vec<f64>> = moments.iter().map(|m| m.sum.iter().map(|s| s / m.n.max(1) as f64).collect()).collect();
    for (m, f) in moments.iter_mut().zip(moments_pass(examples, boxes, Some(&means))) {
        m.fourth = f.fourth;
    }
    moments
}

/// One pass over the smooth records' background windows: without `mean` their sums and outer
/// products per speed band, with it their fourth moments about it. Sums over fixed chunks of
/// the set, merged in order: the same bits on any number of threads (a thread-scheduled
/// reduction would round differently from run to run).
fn moments_pass(examples: &[Example], boxes: Boxes, mean: Option<&[Vec<f64>]>) -> Vec<Moments> {
    let p = boxes.weights();
    let bands = SPEED_EDGES_KMH.len() - 1;
    examples
        .par_chunks(FIT_CHUNK)
        .enumerate()
        .map(|(c, chunk)| {
            let mut acc = vec![Moments::new(p); bands];
            let mut w = Vec::with_capacity(p);
            for (j, e) in chunk.iter().enumerate().filter(|(_, e)| e.delta_mm == [0.0, 0.0]) {
                let sb = band(&SPEED_EDGES_KMH, e.speed_kmh);
                for i in background_indices(e.trace, c * FIT_CHUNK + j) {
                    for side in 0..2 {
                        if window(e.trace, boxes, i, side, &mut w) {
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
}

/// The welds' responses per (speed band, sign, length band) ([`key`]), weld side first, from
/// the records with a weld on one rail and a known weld position (in fixed chunks, merged in
/// order, as [`moments_pass`]).
fn weld_responses(examples: &[Example], boxes: Boxes) -> Responses {
    let p = boxes.weights();
    let keys = (SPEED_EDGES_KMH.len() - 1) * 2 * LAMBDA_BANDS;
    examples
        .par_chunks(FIT_CHUNK)
        .map(|chunk| {
            let mut acc = vec![(0usize, vec![0.0; p], vec![0.0; p]); keys];
            let mut w = Vec::with_capacity(p);
            for e in chunk {
                let one_side = (e.delta_mm[0] == 0.0) != (e.delta_mm[1] == 0.0);
                let (true, Some(x)) = (one_side, e.weld_m) else { continue };
                let side = if e.delta_mm[0] != 0.0 { 0 } else { 1 };
                if let Some(i) = e.trace.index_of(x) {
                    if window(e.trace, boxes, i, side, &mut w) {
                        let d = e.delta_mm[side];
                        let k = key(band(&SPEED_EDGES_KMH, e.speed_kmh), d > 0.0, band(&LAMBDA_EDGES_M, e.lambda_m[side]));
                        acc[k].0 += 1;
                        acc[k].1.iter_mut().zip(&w).for_each(|(a, b)| *a += b / d.abs());
                        let level = window_level(e.trace, boxes, side);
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
        })
}

/// The filters of speed band `sb`, w = C⁻¹μ scaled to wᵀCw = 1, for each sign and length band
/// that had welds (their correlations still empty, [`correlate`] fills them).
fn whitened_filters(sb: usize, c: &nalgebra::DMatrix<f64>, responses: &Responses) -> Result<Vec<Filter>, DetectError> {
    let p = c.nrows();
    let Some(chol) = c.clone().cholesky() else {
        return Err(DetectError::Training(format!("speed band {sb}: background covariance is not positive definite")));
    };
    let mut filters = Vec::new();
    for convex in [true, false] {
        for lb in 0..LAMBDA_BANDS {
            let (count, sum, phys) = &responses[key(sb, convex, lb)];
            if *count == 0 {
                continue;
            }
            let mu = nalgebra::DVector::from_iterator(p, sum.iter().map(|v| v / *count as f64));
            let w = chol.solve(&mu);
            let norm = (w.dot(&(c * &w))).sqrt();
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
    Ok(filters)
}

/// The background correlations (under covariance `c`) of each filter of one speed band with
/// each of them read for the other rail (boxes swapped; none for one-box filters) and for the
/// same rail.
fn correlate(filters: &mut [Filter], c: &nalgebra::DMatrix<f64>, boxes: Boxes) {
    let p = c.nrows();
    let half = window_len();
    let sigma_swapped: Vec<nalgebra::DVector<f64>> = match boxes {
        Boxes::Two => filters
            .iter()
            .map(|g| c * nalgebra::DVector::from_iterator(p, g.weights[half..].iter().chain(&g.weights[..half]).copied()))
            .collect(),
        Boxes::One => Vec::new(),
    };
    let sigma_own: Vec<nalgebra::DVector<f64>> = filters.iter().map(|g| c * nalgebra::DVector::from_column_slice(&g.weights)).collect();
    for f in filters.iter_mut() {
        let w = nalgebra::DVector::from_column_slice(&f.weights);
        f.cross_rail = sigma_swapped.iter().map(|sg| w.dot(sg)).collect();
        f.same_rail = sigma_own.iter().map(|sg| w.dot(sg)).collect();
    }
}
