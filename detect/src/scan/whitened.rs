//! The solver's own weld responses matched against the record's own background: a scan
//! channel for the welds that ring no harder than the rough rail around them.
//!
//! Why: a weld of 0.05–0.1 mm rings the wheelset no harder than the ISO 3095 roughness, so it
//! hides under the envelopes, and the model's matched filters ([`crate::features::matched`])
//! are whitened by a background averaged over every system and sensor of a training set,
//! while a record's own roughness response and noise floor differ by its system and sensor.
//! Detection theory's answer for a known shape s in Gaussian background of spectral matrix
//! P(f) is z = Σ_f sᴴP⁻¹x / √(Σ_f sᴴP⁻¹s) (in background standard deviations, a little under
//! them with the white floor and a background read off the record itself): here s is the
//! solver's response of its nominal wheelset, at the record's speed and sample rate, to
//! cosine welds of four lengths ([`LAMBDAS_M`]) on the left, the right, both rails alike or
//! opposite, and P is read off the record itself (Welch's average over the held track, the
//! impacts left out). A long record holds hundreds of metres of its own background, so the
//! whitening is the record's, not a training set's.
//!
//! The statistic is read on the track grid ([`Trace`]) in the band below [`BAND_HZ`] (and the
//! trace's and the record's anti-alias cut-offs), where a weld's response carries nearly all
//! its detectability ([`BAND_HZ`]) and the 2 kHz recordings hold it; a convex and a concave weld of one length give nearly opposite responses (the
//! wheel stays in contact over welds this small), so |z| stands for both signs.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use rustfft::FftPlanner;
use rustfft::num_complex::Complex;
use weldcheck_record::Record;
use weldcheck_solver::params::RunParams;

use crate::features::matched::{GRID_STEP_M, LOW_PASS_FRACTION, Trace, trace};

/// Weld lengths of the templates, m: 0.06–0.25 m in steps of ×1.6, across the 0.05–0.3 m the
/// detector is trained over (a template's response to a weld 1.6 times longer or shorter
/// keeps most of its match: the forced part's duration changes by that ratio, the ring the
/// wheelset's modes set does not).
pub const LAMBDAS_M: [f64; 4] = [0.06, 0.096, 0.154, 0.246];
/// Height of the templates' welds, mm: small enough that the wheel stays in contact (the
/// response is linear in the height, and the scale drops out of z).
const TEMPLATE_HEIGHT_MM: f64 = 0.1;
/// Track of a template before the weld centre, m (the approach, where the wheel feels a long
/// weld's rise), and after it (the ring, damped within about 0.6 m at 450 km/h).
const TEMPLATE_BEFORE_M: f64 = 0.4;
const TEMPLATE_AFTER_M: f64 = 0.9;
/// The band read, Hz: a weld's response below it holds nearly all its detectability in the
/// training draws (data/synthetic/README.md, the detectability bound read below 500 Hz and
/// whole), and the slowest recordings (2 kHz) hold it.
pub const BAND_HZ: f64 = 1_000.0;
/// Background segment of Welch's average, m (a power of two of grid points, 10.24 m): the
/// sleepers' passing (0.65 m, 1.54 cycles/m) and its harmonics stand as lines at 0.1 cycles/m.
const SEGMENT_POINTS: usize = 1024;
/// A segment whose power is above this many times the segments' median holds an impact, not
/// background, and is left out of the average.
const IMPACT_POWER_RATIO: f64 = 3.0;
/// White floor added to the background spectrum, a fraction of its median level over the band
/// read: the template is the nominal wheelset's, the record's is drawn around it, and where the
/// record's own background is near zero (a band the noise-free solver leaves empty) the
/// whitening would weigh the template's mismatch there above everything else. Chosen among
/// 0.01, 0.03, 0.05, 0.1 and 0.3 on the validation run sets (seeds 33 and 77: the welds of
/// 0.05–0.1 mm found and the false events differ by one or two between them,
/// data/synthetic/README.md).
pub const FLOOR_FRACTION: f64 = 0.03;

/// One template: the two boxes' response on the grid (the weld side's box, then the other's)
/// from [`TEMPLATE_BEFORE_M`] before the weld centre.
#[derive(Debug)]
pub struct Templates {
    /// Per weld length, the weld side's box and the other box.
    pub boxes: Vec<[Vec<f64>; 2]>,
    /// Grid points from a template's start to its weld centre.
    pub weld_index: usize,
    /// The boxes' spectra at the kept bins, per (transform length, kept bins): a record's
    /// pieces ([`PIECE_POINTS`]) are all of a length but the last (at most
    /// [`SPECTRA_KEPT`] lengths kept).
    spectra: Mutex<HashMap<(usize, usize), Arc<BoxSpectra>>>,
}

/// Per weld length, the spectra of the weld side's box and of the other box.
type BoxSpectra = Vec<[Vec<Complex<f64>>; 2]>;

impl Templates {
    /// Templates of the given boxes (per weld length, the weld side's box then the other's, of
    /// one length), whose weld centres lie `weld_index` grid points in.
    pub fn new(boxes: Vec<[Vec<f64>; 2]>, weld_index: usize) -> Templates {
        Templates { boxes, weld_index, spectra: Mutex::new(HashMap::new()) }
    }
}

/// Transform lengths whose template spectra a [`Templates`] keeps (a full piece's, a last
/// piece's: about 16 MB each at most).
const SPECTRA_KEPT: usize = 4;
/// Speeds and sample rates whose templates a process keeps.
const TEMPLATES_KEPT: usize = 16;

type Key = (u32, u32);

fn cache() -> &'static Mutex<HashMap<Key, Arc<Templates>>> {
    static CACHE: OnceLock<Mutex<HashMap<Key, Arc<Templates>>>> = OnceLock::new();
    CACHE.get_or_init(|| Mutex::new(HashMap::new()))
}

/// The templates at a speed (km/h, read to 1 km/h) and sample rate (Hz, to 1 Hz), made once
/// per process (about 0.1–0.4 s: five solver passes). None where the solver refuses them.
pub fn templates(speed_kmh: f64, fs: f64) -> Option<Arc<Templates>> {
    if !(speed_kmh.is_finite() && fs.is_finite() && speed_kmh > 0.0 && fs > 0.0) {
        return None;
    }
    let key = (speed_kmh.round() as u32, fs.round() as u32);
    if let Some(t) = cache().lock().ok()?.get(&key) {
        return Some(t.clone());
    }
    let t = Arc::new(make_templates(key.0 as f64, key.1 as f64)?);
    let mut c = cache().lock().ok()?;
    // A process scanning records of many speeds keeps only its latest few.
    if c.len() >= TEMPLATES_KEPT {
        c.clear();
    }
    c.insert(key, t.clone());
    Some(t)
}

/// One solver pass of the nominal system at `speed_kmh` and `fs` with a left weld of `mm` and
/// length `lambda_m` (none on the right): its ABA, [left, right], and the weld's time, s.
fn pass(speed_kmh: f64, fs: f64, mm: f64, lambda_m: f64) -> Option<(Vec<f64>, [Vec<f64>; 2], f64)> {
    let mut p = RunParams { speed_kmh, ..RunParams::default() };
    p.numerics.sample_rate_hz = fs;
    p.left.weld_mm = mm;
    p.left.wavelength_m = lambda_m;
    let sim = weldcheck_solver::run::simulate(&p.validate().ok()?).ok()?;
    Some((sim.time_s, sim.aba, sim.weld_time_s))
}

fn make_templates(speed_kmh: f64, fs: f64) -> Option<Templates> {
    let (_, flat, _) = pass(speed_kmh, fs, 0.0, 0.1)?;
    let (before, after) = ((TEMPLATE_BEFORE_M / GRID_STEP_M).round() as usize, (TEMPLATE_AFTER_M / GRID_STEP_M).round() as usize);
    let mut boxes = Vec::new();
    for lambda in LAMBDAS_M {
        let (time_s, aba, weld_s) = pass(speed_kmh, fs, TEMPLATE_HEIGHT_MM, lambda)?;
        // The weld's own response: the pass less the weld-free one (the sleepers' passing and
        // the start are the same in both).
        let mut r = Record::new(time_s);
        r.aba_left = Some(aba[0].iter().zip(&flat[0]).map(|(a, b)| a - b).collect());
        r.aba_right = Some(aba[1].iter().zip(&flat[1]).map(|(a, b)| a - b).collect());
        let tr = trace(&r, Some(speed_kmh), None)?;
        let centre = ((weld_s * speed_kmh / 3.6 - tr.start_m) / GRID_STEP_M).round() as usize;
        let (lo, hi) = (centre.checked_sub(before)?, (centre + after).min(tr.len()));
        if lo + before + 1 >= hi {
            return None;
        }
        boxes.push([tr.sides[0][lo..hi].to_vec(), tr.sides[1][lo..hi].to_vec()]);
    }
    Some(Templates::new(boxes, before))
}

/// Blocks of the floor's span where the statistic has a value that its threshold needs (10 m
/// of track): around loud stretches it is left out, and the quiet level and spread are
/// quantiles of the rest ([`super::floor`]), which a few peaks do not give.
pub const MIN_BLOCKS: usize = 20;

/// How far a loud weld's answer spreads, as a fraction of its peak: the record's whitening,
/// read at the background's resolution (a [`SEGMENT_POINTS`]-point segment), spreads it over
/// half a segment ([`SIDELOBE_REACH_M`]) either side at a few per cent of the peak (impacts
/// of z in the hundreds gave events 3.5 m before them).
pub const SIDELOBE_FRACTION: f64 = 0.1;
/// At least half a segment either side (a point's reach is read by blocks of this length, so
/// up to a whole segment).
pub const SIDELOBE_REACH_M: f64 = 0.5 * SEGMENT_POINTS as f64 * GRID_STEP_M;

/// `z` with every point set to NaN where a loud stretch's peak (`loud`: the points [`gated`]
/// marks) within [`SIDELOBE_REACH_M`] spreads more than the background's own typical |z| (the
/// median over `z`) to it ([`SIDELOBE_FRACTION`] of that peak): whole stretches around a loud
/// weld are left out, not the points under a cut-off, which would keep the upper tail of the
/// background there. A weld the other channels do not find is not loud, and its own answer
/// stays, however strong.
pub fn without_sidelobes(z: &mut [f64], loud: &[bool]) {
    // The typical |z|: the median of every fourth finite value (a level, not a threshold).
    let mut finite: Vec<f64> = z.iter().step_by(4).copied().filter(|v| v.is_finite()).collect();
    if finite.is_empty() || loud.len() != z.len() {
        return;
    }
    let mid = finite.len() / 2;
    let typical = *finite.select_nth_unstable_by(mid, f64::total_cmp).1;
    let reach = ((SIDELOBE_REACH_M / GRID_STEP_M).round() as usize).max(1);
    // The loud peaks within reach: maxima of blocks of `reach` points, then of the three blocks
    // around each point's (a window at least ±reach wide, at most ±2·reach).
    let blocks: Vec<f64> = z.chunks(reach).zip(loud.chunks(reach)).map(|(c, l)| c.iter().zip(l).filter(|(_, l)| **l).map(|(v, _)| *v).fold(f64::NAN, f64::max)).collect();
    for (i, v) in z.iter_mut().enumerate() {
        let b = i / reach;
        let near = blocks[b.saturating_sub(1)..(b + 2).min(blocks.len())].iter().copied().fold(f64::NAN, f64::max);
        if SIDELOBE_FRACTION * near > typical {
            *v = f64::NAN;
        }
    }
}

/// Track either side of a loud stretch (one the envelopes or the residuals find) where the
/// statistic is not read, m: the templates overlapping it reach [`TEMPLATE_AFTER_M`] before
/// it, and after it its ring-down, under those channels' thresholds but ringing as a weld
/// rings, answers them as a weld (at 1.0–2.0 m after five big welds of seed 33's runs with
/// 0.9 m). A weld there is the loud one's neighbour, which those channels split off or not.
pub const GATE_M: f64 = 3.0;

/// The grid points of `trace` within [`GATE_M`] of a loud point (`loud_m`: track positions
/// from the trace's record's first sample, m), true where the statistic is not read.
pub fn gated(trace: &Trace, loud_m: impl Iterator<Item = f64>) -> Vec<bool> {
    let m = trace.len();
    let reach = (GATE_M / GRID_STEP_M).round() as i64;
    // Each loud point's reach marked by a running count.
    let mut marks = vec![0i32; m + 1];
    for x in loud_m {
        let k = ((x - trace.start_m) / GRID_STEP_M).round();
        if !(k >= -(reach as f64) && k < (m as i64 + reach) as f64) {
            continue;
        }
        let k = k as i64;
        let (lo, hi) = ((k - reach).max(0) as usize, ((k + reach + 1) as usize).min(m));
        if lo < hi {
            marks[lo] += 1;
            marks[hi] -= 1;
        }
    }
    let mut count = 0;
    marks[..m]
        .iter()
        .map(|d| {
            count += d;
            count > 0
        })
        .collect()
}

/// How near a place the statistic is read for it, s of travel either side: a quarter of the
/// closest spacing of a ring's lobes (half a period of the fastest P2 resonance, 100 Hz:
/// 5 ms), so the reads of two candidates a lobe apart do not reach each other's place, and
/// more than twice the half period of the statistic's carrier (its band ends at 1 kHz at most:
/// 0.5 ms), at which |z|, the size of a correlation, falls to zero between its crests.
pub const READ_NEAR_S: f64 = 0.25 * 0.5 / 100.0;

/// The statistic `z` (at samples `distance_m`, m, ascending) at a place `at_m` on a record at
/// `speed_mps`: its largest within [`READ_NEAR_S`] of travel (NaN where it has no value there).
pub fn near(z: &[f64], distance_m: &[f64], at_m: f64, speed_mps: f64) -> f64 {
    let half_m = READ_NEAR_S * speed_mps;
    let lo = distance_m.partition_point(|&d| d < at_m - half_m);
    let hi = distance_m.partition_point(|&d| d <= at_m + half_m).min(z.len());
    z.get(lo..hi).unwrap_or(&[]).iter().copied().fold(f64::NAN, f64::max)
}

/// Grid points read at a time (1.3 km): each piece's background is its own, and its transforms
/// bounded whatever the record's rate (a held stretch of 2¹⁹ samples at 2 kHz is 21 km).
pub const PIECE_POINTS: usize = 1 << 17;

/// The strongest |z| of the templates at each grid point of `trace` taken as a weld centre
/// (NaN where a template does not fit): both boxes on a two-channel trace, the one box on a
/// one-channel trace, read in pieces of [`PIECE_POINTS`] from the trace's start, each with a
/// template and a background segment of the trace either side, over its first `end` points
/// alone (the rest NaN; `fs`: the record's sample rate, Hz, whose Nyquist bounds the band
/// read), and not within half a background segment of the trace's start or of `end` (NaN
/// there: the whitening's reach). None for a trace too short for a template or with a value
/// that is not finite.
pub fn statistic(trace: &Trace, end: usize, speed_kmh: f64, fs: f64, t: &Templates) -> Option<Vec<f64>> {
    let end = end.min(trace.len());
    let channels: Vec<&[f64]> = trace.sides.iter().filter(|s| !s.is_empty()).map(|s| &s[..end]).collect();
    let m = end;
    let tlen = t.boxes.first()?[0].len();
    if channels.is_empty() || m < tlen + 2 || channels.iter().any(|c| c.len() != m || c.iter().any(|v| !v.is_finite())) {
        return None;
    }
    let margin = tlen + SEGMENT_POINTS;
    let mut out = vec![f64::NAN; trace.len()];
    let mut lo = 0;
    while lo < m {
        let hi = (lo + PIECE_POINTS).min(m);
        let (a, b) = (lo.saturating_sub(margin), (hi + margin).min(m));
        let piece: Vec<&[f64]> = channels.iter().map(|c| &c[a..b]).collect();
        if let Some(z) = piece_statistic(&piece, speed_kmh, fs, t) {
            out[lo..hi].copy_from_slice(&z[lo - a..hi - a]);
        }
        lo = hi;
    }
    // Near the data's ends the whitening, a filter reaching about half a background segment
    // either side (its spectrum is read at a segment's resolution), reads the zeros beyond
    // them: the step from the record to nothing rings through it as a weld's answer (22 of the
    // 23 candidates within 3 m of the ends of seed 33's runs were this channel's, one kept as
    // a false event 1.7 m before a run's end). Read only where a template and that reach lie
    // inside the data.
    // A centre i reads the points from i − weld_index − reach to i − weld_index + tlen − 1 + reach.
    let reach = segment_points(m) / 2;
    let (first, last) = (t.weld_index + reach, (m + t.weld_index + 1).saturating_sub(tlen + reach));
    for (i, z) in out.iter_mut().enumerate().take(m) {
        if i < first || i >= last {
            *z = f64::NAN;
        }
    }
    Some(out)
}

/// [`statistic`] over one piece of a trace (its channels, of one length, finite).
fn piece_statistic(channels: &[&[f64]], speed_kmh: f64, fs: f64, t: &Templates) -> Option<Vec<f64>> {
    let m = channels[0].len();
    let tlen = t.boxes.first()?[0].len();
    if m < tlen + 2 {
        return None;
    }
    let c = channels.len();
    // Long enough that the whitening, which reaches about half a background segment, does not
    // wrap one end of the piece onto the other.
    let n = (m + tlen + SEGMENT_POINTS).next_power_of_two();
    // The band read: below BAND_HZ, the trace's anti-alias cut-off and the record's Nyquist,
    // in bins of the n-point transform, read back on a grid `q` points apart (an n/q-point
    // inverse).
    let v = speed_kmh / 3.6;
    let band_hz = BAND_HZ.min(LOW_PASS_FRACTION * 0.5 / GRID_STEP_M * v).min(0.45 * fs);
    let cycles_per_point = band_hz / v * GRID_STEP_M;
    let mut q = 1;
    while 4.0 * q as f64 * cycles_per_point <= 1.0 && 2 * q <= n / 2 {
        q *= 2;
    }
    let mm = n / q;
    let mut planner = FftPlanner::<f64>::new();
    let fwd = planner.plan_fft_forward(n);
    let inv = planner.plan_fft_inverse(mm);
    // Two real signals' spectra from one complex transform (a + i·b), at the kept bins.
    let kept = |j: usize| if j < mm / 2 { j } else { n - (mm - j) };
    let two_spectra = |a: &[f64], b: Option<&[f64]>| -> [Vec<Complex<f64>>; 2] {
        let mut s: Vec<Complex<f64>> = (0..n).map(|i| Complex::new(a.get(i).copied().unwrap_or(0.0), b.and_then(|b| b.get(i)).copied().unwrap_or(0.0))).collect();
        fwd.process(&mut s);
        let mut out = [Vec::with_capacity(mm), Vec::with_capacity(mm)];
        for j in 0..mm {
            let k = kept(j);
            let (z, zc) = (s[k], s[(n - k) % n].conj());
            out[0].push((z + zc) * 0.5);
            out[1].push((z - zc) * Complex::new(0.0, -0.5));
        }
        out
    };
    let p = background(&channels)?;
    let seg = p.len();
    // The spectral matrix at each kept bin, interpolated from the segments' bins, with its
    // white floor; then its whitening (the inverse of its Cholesky factor).
    // The floor's scale: the background's median level over the band read (a line, the
    // sleepers' passing, does not raise a median as it raises a mean; the bins above, which
    // the trace's and the record's anti-alias filters empty, do not lower it).
    let in_band = |k: usize| (k.min(seg - k) as f64) <= cycles_per_point * seg as f64;
    let level = {
        let mut d: Vec<f64> = p.iter().enumerate().filter(|(k, _)| in_band(*k)).map(|(_, b)| (0..c).map(|i| b[i][i].re).sum::<f64>() / c as f64).collect();
        if d.is_empty() {
            return None;
        }
        let mid = d.len() / 2;
        *d.select_nth_unstable_by(mid, f64::total_cmp).1
    };
    if !(level > 0.0 && level.is_finite()) {
        return None;
    }
    let whiten: Vec<[[Complex<f64>; 2]; 2]> = (0..mm)
        .map(|j| {
            let f = kept(j) as f64 * seg as f64 / n as f64;
            let (k0, w) = (f.floor() as usize % seg, f - f.floor());
            let k1 = (k0 + 1) % seg;
            let mut a = [[Complex::default(); 2]; 2];
            for r in 0..c {
                for s in 0..c {
                    a[r][s] = p[k0][r][s] * (1.0 - w) + p[k1][r][s] * w;
                }
                a[r][r] += FLOOR_FRACTION * level;
            }
            inverse_cholesky(a, c)
        })
        .collect();
    // P⁻¹ = L⁻ᴴL⁻¹ at each kept bin, and P⁻¹x: the whitened record read back through the
    // whitening, so a shape s's correlation is sᴴP⁻¹x and its energy sᴴP⁻¹s.
    let p_inv: Vec<[[Complex<f64>; 2]; 2]> = whiten
        .iter()
        .map(|w| {
            let mut a = [[Complex::default(); 2]; 2];
            for r in 0..c {
                for s in 0..c {
                    a[r][s] = (0..c).map(|k| w[k][r].conj() * w[k][s]).sum();
                }
            }
            a
        })
        .collect();
    let x = two_spectra(channels[0], channels.get(1).copied());
    let g: Vec<[Complex<f64>; 2]> = (0..mm).map(|j| {
        let a = &p_inv[j];
        [a[0][0] * x[0][j] + a[0][1] * x[1][j], a[1][0] * x[0][j] + a[1][1] * x[1][j]]
    }).collect();
    let spectra = {
        let key = (n, mm);
        let cached = t.spectra.lock().ok().and_then(|c| c.get(&key).cloned());
        match cached {
            Some(s) => s,
            None => {
                let s: Arc<BoxSpectra> = Arc::new(t.boxes.iter().map(|[own, other]| two_spectra(own, Some(other))).collect());
                if let Ok(mut c) = t.spectra.lock() {
                    if c.len() >= SPECTRA_KEPT {
                        c.clear();
                    }
                    c.insert(key, s.clone());
                }
                s
            }
        }
    };
    // The templates as the record's channels hold them: a weld on the left (the weld side's box
    // o on the left channel, the other box u on the right), on the right (swapped), on both
    // rails alike (o + u on each) and opposite (o − u, u − o). Their correlations are c_L,
    // c_R, c_L + c_R and c_L − c_R, so one transform (c_L + i·c_R) gives all four. One
    // channel: the box on the weld's rail (o), the other (u), their sum and difference.
    // The kept bins within the band read (the rest, up to the decimated grid's Nyquist, are
    // left out).
    let read: Vec<bool> = (0..mm).map(|j| (kept(j).min(n - kept(j)) as f64) <= cycles_per_point * n as f64).collect();
    let valid = m - tlen + 1;
    let mut zq = vec![f64::NAN; valid.div_ceil(q)];
    let mut y = vec![Complex::default(); mm];
    let i = Complex::new(0.0, 1.0);
    for [o, u] in spectra.iter() {
        // Energies sᴴP⁻¹s of the four shapes, summed over the band.
        let mut e = [0.0f64; 4];
        for j in 0..mm {
            if !read[j] {
                y[j] = Complex::default();
                continue;
            }
            let (o, u, a, g) = (o[j], u[j], &p_inv[j], &g[j]);
            let (a00, a11, a01) = (a[0][0].re, a[1][1].re, a[0][1]);
            let (oo, uu) = (o.norm_sqr(), u.norm_sqr());
            let (c_l, c_r) = if c == 2 {
                let cross = 2.0 * (o.conj() * a01 * u).re;
                let cross_r = 2.0 * (u.conj() * a01 * o).re;
                e[0] += a00 * oo + a11 * uu + cross;
                e[1] += a00 * uu + a11 * oo + cross_r;
                e[2] += (o + u).norm_sqr() * (a00 + a11 + 2.0 * a01.re);
                e[3] += (o - u).norm_sqr() * (a00 + a11 - 2.0 * a01.re);
                (o.conj() * g[0] + u.conj() * g[1], u.conj() * g[0] + o.conj() * g[1])
            } else {
                e[0] += a00 * oo;
                e[1] += a00 * uu;
                e[2] += a00 * (o + u).norm_sqr();
                e[3] += a00 * (o - u).norm_sqr();
                (o.conj() * g[0], u.conj() * g[0])
            };
            y[j] = c_l + i * c_r;
        }
        inv.process(&mut y);
        let scale = e.map(|e| 1.0 / ((e / n as f64).sqrt() * n as f64));
        for (z, v) in zq.iter_mut().zip(&y) {
            let best = (v.re.abs() * scale[0]).max(v.im.abs() * scale[1]).max((v.re + v.im).abs() * scale[2]).max((v.re - v.im).abs() * scale[3]);
            if !(*z >= best) {
                *z = best;
            }
        }
    }
    let mut best = vec![f64::NAN; m];
    for (tau_q, z) in zq.iter().enumerate() {
        let at = tau_q * q + t.weld_index;
        for b in best.iter_mut().take((at + q).min(m)).skip(at) {
            *b = *z;
        }
    }
    Some(best)
}

/// The background segment of a trace of `m` points: [`SEGMENT_POINTS`], or on a short trace
/// the largest power of two up to half its length, at least 64.
fn segment_points(m: usize) -> usize {
    SEGMENT_POINTS.min(1 << (usize::BITS - 1 - (m / 2).max(1).leading_zeros())).max(64)
}

/// The background's spectral matrix per bin of a [`SEGMENT_POINTS`]-point segment (fewer on a
/// short trace: half its length, at least 64), per-point units: Welch's average of
/// Hann-windowed half-overlapping segments, those holding an impact ([`IMPACT_POWER_RATIO`])
/// left out. None for a trace shorter than 128 points.
fn background(channels: &[&[f64]]) -> Option<Vec<[[Complex<f64>; 2]; 2]>> {
    let m = channels[0].len();
    if m < 128 {
        return None;
    }
    let seg = segment_points(m);
    let hann: Vec<f64> = (0..seg).map(|i| 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / seg as f64).cos()).collect();
    let wsum: f64 = hann.iter().map(|w| w * w).sum();
    let fft = FftPlanner::<f64>::new().plan_fft_forward(seg);
    let c = channels.len();
    // Each segment's channel spectra and power; the cross-spectra only of those kept.
    let cross = |spectra: &[Vec<Complex<f64>>], k: usize, r: usize, s: usize| spectra[r][k] * spectra[s][k].conj() / wsum;
    let mut segments: Vec<(f64, Vec<Vec<Complex<f64>>>)> = Vec::new();
    let mut s0 = 0;
    while s0 + seg <= m {
        let spectra: Vec<Vec<Complex<f64>>> = channels
            .iter()
            .map(|ch| {
                let mut s: Vec<Complex<f64>> = (0..seg).map(|i| Complex::new(ch[s0 + i] * hann[i], 0.0)).collect();
                fft.process(&mut s);
                s
            })
            .collect();
        let power = (0..seg).flat_map(|k| (0..c).map(move |r| (k, r))).fold(0.0, |p, (k, r)| p + cross(&spectra, k, r, r).re);
        segments.push((power, spectra));
        s0 += seg / 2;
    }
    let mut powers: Vec<f64> = segments.iter().map(|s| s.0).collect();
    powers.sort_by(f64::total_cmp);
    let median = powers[powers.len() / 2];
    let mut acc = vec![[[Complex::default(); 2]; 2]; seg];
    let mut used = 0;
    for (power, spectra) in &segments {
        if *power <= IMPACT_POWER_RATIO * median {
            for (k, a) in acc.iter_mut().enumerate() {
                for r in 0..c {
                    for s in 0..c {
                        a[r][s] += cross(spectra, k, r, s);
                    }
                }
            }
            used += 1;
        }
    }
    acc.iter_mut().flatten().flatten().for_each(|v| *v /= used as f64);
    Some(acc)
}

/// The inverse of the lower Cholesky factor of a Hermitian positive definite `c`×`c` matrix
/// (c = 1 or 2): L⁻¹ with L·Lᴴ = a, so that L⁻¹x has unit covariance.
fn inverse_cholesky(a: [[Complex<f64>; 2]; 2], c: usize) -> [[Complex<f64>; 2]; 2] {
    let mut out = [[Complex::default(); 2]; 2];
    let l00 = a[0][0].re.max(f64::MIN_POSITIVE).sqrt();
    out[0][0] = Complex::new(1.0 / l00, 0.0);
    if c == 2 {
        let l10 = a[1][0] / l00;
        let l11 = (a[1][1].re - l10.norm_sqr()).max(f64::MIN_POSITIVE).sqrt();
        out[1][1] = Complex::new(1.0 / l11, 0.0);
        out[1][0] = -l10 / (l00 * l11);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::add_noise;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// `n` samples of white Gaussian noise of `rms`.
    fn noise(rng: &mut ChaCha8Rng, n: usize, rms: f64) -> Vec<f64> {
        let mut x = vec![0.0; n];
        add_noise(&mut x, rms, rng);
        x
    }

    /// A weld-like response on the grid: a 300 Hz ring at 300 km/h (3.6 cycles/m) under a
    /// Gaussian envelope 0.15 m wide; on the other box, a third of it, opposite.
    fn boxes() -> [Vec<f64>; 2] {
        let own: Vec<f64> = (0..130)
            .map(|i| {
                let x = (i as f64 - 40.0) * GRID_STEP_M;
                (-(x / 0.15).powi(2)).exp() * (std::f64::consts::TAU * 3.6 * x).sin()
            })
            .collect();
        let other = own.iter().map(|v| -v / 3.0).collect();
        [own, other]
    }

    fn trace_of(sides: [Vec<f64>; 2]) -> Trace {
        Trace { start_m: 0.0, sides, level_mps2: [1.0, 1.0] }
    }

    /// White noise through a resonance at `f` cycles a point (two poles of radius `r`), so
    /// that most of the background's power lies in one narrow band.
    fn coloured(rng: &mut ChaCha8Rng, n: usize, f: f64, r: f64) -> Vec<f64> {
        let white = noise(rng, n, 1.0);
        let (a1, a2) = (2.0 * r * (std::f64::consts::TAU * f).cos(), -r * r);
        let mut y = vec![0.0; n + 2];
        for i in 2..n + 2 {
            y[i] = a1 * y[i - 1] + a2 * y[i - 2] + white[i - 2];
        }
        y.split_off(2)
    }

    /// Adds `a` times the weld's boxes for a weld on `side` (0 left, 1 right) centred at grid
    /// point `at`.
    fn add_weld(sides: &mut [Vec<f64>; 2], side: usize, at: usize, a: f64) {
        let [own, other] = boxes();
        for i in 0..own.len() {
            sides[side][at - 40 + i] += a * own[i];
            sides[1 - side][at - 40 + i] += a * other[i];
        }
    }

    /// The largest value within 5 points of `at`.
    fn at(z: &[f64], at: usize) -> f64 {
        z[at - 5..at + 5].iter().copied().fold(f64::NAN, f64::max)
    }

    /// The z a weld of whitened SNR `snr` should read, with the white floor added to a white
    /// background of unit level (the floor raises the background's level by its fraction).
    fn expected(snr: f64) -> f64 {
        snr / (1.0 + FLOOR_FRACTION).sqrt()
    }

    #[test]
    fn a_template_in_white_noise_reads_its_own_snr_and_the_background_reads_one() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let n = 60_000;
        let mut sides = [(); 2].map(|_| noise(&mut rng, n, 1.0));
        let t = Templates::new(vec![boxes()], 40);
        // Eight welds on the right rail, each scaled to an SNR of 10 on unit white noise
        // (z = a·‖s‖): their mean read within three of its standard errors (1/√8).
        let [own, other] = boxes();
        let norm = (own.iter().chain(&other).map(|v| v * v).sum::<f64>()).sqrt();
        let welds: Vec<usize> = (1..=8).map(|k| k * 7_000).collect();
        for &w in &welds {
            add_weld(&mut sides, 1, w, 10.0 / norm);
        }
        let z = statistic(&trace_of(sides), usize::MAX, 300.0, 25_600.0, &t).unwrap();
        let mean = welds.iter().map(|&w| at(&z, w)).sum::<f64>() / welds.len() as f64;
        assert!((mean - expected(10.0)).abs() < 3.0 / (welds.len() as f64).sqrt(), "mean z at the welds {mean}, expected {}", expected(10.0));
        // Away from them, |z| is the largest size of the four shapes' responses: Gaussians of
        // variance 1/(1 + the floor) correlated as the shapes are (−0.6 between the left and
        // right weld's, with the other box a third of the weld's, opposite), whose median is
        // 1.11 (two million draws), rarely above 4.5; the background read off the record with
        // its welds in it reads a little lower.
        let mut away: Vec<f64> = z.iter().enumerate().filter(|(i, v)| v.is_finite() && welds.iter().all(|&w| (*i as i64 - w as i64).abs() > 200)).map(|(_, v)| *v).collect();
        away.sort_by(f64::total_cmp);
        let median = away[away.len() / 2];
        assert!((median - 1.11).abs() < 0.1, "background median |z| {median}");
        assert!(away[away.len() * 999 / 1000] < 4.5, "background 99.9 % {}", away[away.len() * 999 / 1000]);
        // The ends, where a template and the whitening's reach (half a segment) do not fit, are
        // NaN, and inside them every point is read.
        // A template's 130 points, 40 of them before its centre: the first centre read is
        // 40 + reach in, the last 89 + reach before the end.
        let reach = SEGMENT_POINTS / 2;
        assert!(z[..40 + reach].iter().all(|v| v.is_nan()) && z[n - 89 - reach..].iter().all(|v| v.is_nan()));
        assert!(z[40 + reach..n - 89 - reach].iter().all(|v| v.is_finite()));
    }

    #[test]
    fn the_records_ends_do_not_ring_as_welds() {
        // A loud line (the sleepers' passing, 0.65 m apart, 30 times the white floor) stopping
        // at the record's ends: its whitening, a notch as long as a background segment,
        // cancels the line only where it reads the line on both sides, and read within its
        // reach of the ends the leftover answered the templates at up to 6.4 times the
        // background's median |z| (7.0 against 1.1). Read only where that reach lies inside
        // the record, no point stands out.
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        let n = 20_000;
        let sides = [0.0, 1.0].map(|phase| {
            let floor = noise(&mut rng, n, 1.0);
            floor.iter().enumerate().map(|(i, w)| w + 30.0 * (std::f64::consts::TAU * 0.0154 * i as f64 + phase).sin()).collect::<Vec<f64>>()
        });
        let t = Templates::new(vec![boxes()], 40);
        let z = statistic(&trace_of(sides), usize::MAX, 300.0, 25_600.0, &t).unwrap();
        let read: Vec<f64> = z.iter().copied().filter(|v| v.is_finite()).collect();
        let mut sorted = read.clone();
        sorted.sort_by(f64::total_cmp);
        let median = sorted[sorted.len() / 2];
        // Each end on its own: the first and the last 2000 points read.
        for (end, part) in [("start", &read[..2_000]), ("end", &read[read.len() - 2_000..])] {
            let largest = part.iter().copied().fold(0.0, f64::max);
            assert!(read.len() > n / 2 && largest < 5.0 * median, "{end}: largest {largest} against a median {median} over {} points", read.len());
        }
    }

    #[test]
    fn correlated_channels_are_whitened_jointly() {
        // The right box reads the left's background nine tenths over (the wheelset's axle
        // couples them), plus a noise of its own: the channels' joint whitening, not each
        // alone, leaves a unit background, and a weld on each rail reads its own SNR.
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let n = 70_000;
        let left = noise(&mut rng, n, 1.0);
        let right: Vec<f64> = left.iter().zip(noise(&mut rng, n, 0.3)).map(|(l, e)| 0.9 * l + e).collect();
        let mut sides = [left, right];
        // The whitened SNR of a weld on `side` with this background (covariance
        // [[1, 0.9], [0.9, 0.9² + 0.3²]]): a·√(sᴴΣ⁻¹s) over the two boxes.
        let [own, other] = boxes();
        let (c00, c01, c11) = (1.0, 0.9, 0.81 + 0.09);
        let quad = |l: &[f64], r: &[f64], floor: f64| {
            let (a, b) = (c00 + floor, c11 + floor);
            let det = a * b - c01 * c01;
            l.iter().zip(r).map(|(x, y)| (b * x * x - 2.0 * c01 * x * y + a * y * y) / det).sum::<f64>()
        };
        let (q_left, q_right) = (quad(&own, &other, 0.0), quad(&other, &own, 0.0));
        // With the white floor (a fraction of the channels' mean level, white: their median
        // over the band) in the whitening, the weld's mean z is a·√(sᴴ(Σ + floor)⁻¹s): the
        // weld lies mostly along the background's weak direction (the boxes opposite, the
        // background alike), which the floor fills most.
        let floor = FLOOR_FRACTION * 0.5 * (c00 + c11);
        let want = [10.0 * (quad(&own, &other, floor) / q_left).sqrt(), 10.0 * (quad(&other, &own, floor) / q_right).sqrt()];
        let (left_at, right_at): (Vec<usize>, Vec<usize>) = ((1..=4).map(|k| k * 15_000).collect(), (1..=4).map(|k| k * 15_000 + 7_000).collect());
        for &w in &left_at {
            add_weld(&mut sides, 0, w, 10.0 / q_left.sqrt());
        }
        for &w in &right_at {
            add_weld(&mut sides, 1, w, 10.0 / q_right.sqrt());
        }
        let t = Templates::new(vec![boxes()], 40);
        let z = statistic(&trace_of(sides), usize::MAX, 300.0, 25_600.0, &t).unwrap();
        for ((name, welds), want) in [("left", &left_at), ("right", &right_at)].into_iter().zip(want) {
            let mean = welds.iter().map(|&w| at(&z, w)).sum::<f64>() / 4.0;
            // Four welds: the mean within three standard errors (a z's sd is at most 1).
            assert!((mean - want).abs() < 1.5, "{name}: mean z {mean}, expected {want}");
        }
    }

    #[test]
    fn the_records_own_background_is_whitened_away_so_a_weld_under_a_loud_resonance_stands_out() {
        // A loud narrow resonance at 0.02 cycles a point (the P2 band at 300 km/h, about
        // 170 Hz) that the weld's 300 Hz ring does not share, plus a weak white floor.
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let n = 60_000;
        let mut sides = [(); 2].map(|_| {
            let floor = noise(&mut rng, n, 0.3);
            coloured(&mut rng, n, 0.02, 0.995).into_iter().zip(floor).map(|(v, w)| v + w).collect::<Vec<f64>>()
        });
        let rms = (sides[0].iter().map(|v| v * v).sum::<f64>() / n as f64).sqrt();
        let [own, other] = boxes();
        // A weld on the left whose largest sample is half the background's rms.
        let peak = own.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        add_weld(&mut sides, 0, 30_000, rms / 2.0 / peak);
        let t = Templates::new(vec![boxes()], 40);
        let z = statistic(&trace_of(sides.clone()), usize::MAX, 300.0, 25_600.0, &t).unwrap();
        let weld = at(&z, 30_000);
        let away = z.iter().enumerate().filter(|(i, v)| v.is_finite() && (*i as i64 - 30_000).abs() > 200).map(|(_, v)| *v).fold(0.0, f64::max);
        assert!(weld > away, "whitened: the weld {weld} against the weld-free track's largest {away}");
        // The same template unwhitened (a plain correlation, in its own background's spread)
        // cannot tell it from the resonance.
        let plain: Vec<f64> = (0..n - 130).map(|s| (0..130).map(|i| sides[0][s + i] * own[i] + sides[1][s + i] * other[i]).sum::<f64>()).collect();
        let sd = crate::signal::robust_sigma(&plain);
        let plain_at = plain[30_000 - 45..30_000 - 35].iter().fold(0.0f64, |m, v| m.max(v.abs())) / sd;
        let plain_away = plain.iter().enumerate().filter(|(i, _)| (*i as i64 - 29_960).abs() > 200).fold(0.0f64, |m, (_, v)| m.max(v.abs())) / sd;
        assert!(plain_at < plain_away, "unwhitened: {plain_at} against {plain_away}");
    }

    #[test]
    fn one_channel_reads_the_box_it_has_and_too_short_or_broken_traces_give_none() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let n = 50_000;
        let mut x = noise(&mut rng, n, 1.0);
        let [own, other] = boxes();
        // Welds on the other rail: this box feels the other box's response.
        let a = 8.0 / (other.iter().map(|v| v * v).sum::<f64>()).sqrt();
        let welds: Vec<usize> = (1..=6).map(|k| k * 7_000).collect();
        for &w in &welds {
            for i in 0..130 {
                x[w - 40 + i] += a * other[i];
            }
        }
        let t = Templates::new(vec![[own, other]], 40);
        let z = statistic(&trace_of([Vec::new(), x.clone()]), usize::MAX, 300.0, 25_600.0, &t).unwrap();
        let mean = welds.iter().map(|&w| at(&z, w)).sum::<f64>() / welds.len() as f64;
        assert!((mean - expected(8.0)).abs() < 3.0 / (welds.len() as f64).sqrt(), "{mean}");
        assert!(statistic(&trace_of([Vec::new(), x[..100].to_vec()]), usize::MAX, 300.0, 25_600.0, &t).is_none());
        x[7] = f64::NAN;
        assert!(statistic(&trace_of([Vec::new(), x]), usize::MAX, 300.0, 25_600.0, &t).is_none());
    }

    #[test]
    fn a_long_trace_is_read_in_pieces_as_it_is_read_whole() {
        // Three pieces and a ragged end: each point's z from its own piece, whose background is
        // the same noise's, within the background estimate's own scatter.
        let mut rng = ChaCha8Rng::seed_from_u64(13);
        let n = 2 * PIECE_POINTS + 40_000;
        let mut sides = [(); 2].map(|_| noise(&mut rng, n, 1.0));
        let [own, other] = boxes();
        let norm = (own.iter().chain(&other).map(|v| v * v).sum::<f64>()).sqrt();
        // Welds either side of the pieces' joins and in the middle of one.
        let welds = [PIECE_POINTS - 60, PIECE_POINTS + 60, PIECE_POINTS + PIECE_POINTS / 2, 2 * PIECE_POINTS - 30];
        for &w in &welds {
            add_weld(&mut sides, 0, w, 12.0 / norm);
        }
        let t = Templates::new(vec![boxes()], 40);
        let z = statistic(&trace_of(sides), usize::MAX, 300.0, 25_600.0, &t).unwrap();
        assert_eq!(z.len(), n);
        for &w in &welds {
            assert!((at(&z, w) - expected(12.0)).abs() < 3.5, "the weld at {w}: {}", at(&z, w));
        }
        // No NaN at the joins: every piece reads its ends from its neighbours' margins.
        assert!(z[40 + SEGMENT_POINTS / 2..n - 90 - SEGMENT_POINTS / 2].iter().all(|v| v.is_finite()));
    }

    #[test]
    fn a_loud_welds_sidelobes_are_left_out_and_a_strong_quiet_weld_stays() {
        // A quiet stretch of |z| about 1 with a loud weld's peak of 200 (in a gated stretch)
        // and a weld of 30 that no other channel found, 40 m away.
        let m = 8_000;
        let mut z: Vec<f64> = (0..m).map(|i| 1.0 + 0.3 * ((i as f64) * 0.37).sin()).collect();
        z[2_000] = 200.0;
        z[6_000] = 30.0;
        let loud: Vec<bool> = (0..m).map(|i| (i as i64 - 2_000).abs() < 300).collect();
        let mut out = z.clone();
        without_sidelobes(&mut out, &loud);
        // Within half a segment of the loud peak nothing is read; a segment and more away,
        // everything; the strong quiet weld and its surroundings stay.
        let reach = (SIDELOBE_REACH_M / GRID_STEP_M) as usize;
        assert!(out[2_000 - reach..2_000 + reach].iter().all(|v| v.is_nan()));
        assert!(out[2_000 + 2 * reach + 1..].iter().all(|v| v.is_finite()));
        assert_eq!(out[6_000], 30.0);
        // The gate: a loud point marks GATE_M either side of it.
        let tr = trace_of([vec![0.0; m], vec![0.0; m]]);
        let g = gated(&tr, [20.0].into_iter());
        let k = (GATE_M / GRID_STEP_M) as usize;
        assert!(g[2_000 - k..=2_000 + k].iter().all(|&b| b) && !g[2_000 - k - 1] && !g[2_000 + k + 1]);
        assert!(gated(&tr, [f64::NAN, -1e9, 1e9].into_iter()).iter().all(|&b| !b));
    }

    #[test]
    fn the_solvers_templates_feel_the_weld_on_its_own_rail_most() {
        let t = templates(300.0, 25_600.0).expect("the nominal system rolls at 300 km/h");
        assert_eq!(t.boxes.len(), LAMBDAS_M.len());
        for [own, other] in &t.boxes {
            let energy = |b: &[f64]| b.iter().map(|v| v * v).sum::<f64>();
            assert!(energy(own) > 2.0 * energy(other), "{} against {}", energy(own), energy(other));
            // The response is largest past the weld's rise, not on the approach.
            let peak = own.iter().enumerate().max_by(|a, b| a.1.abs().total_cmp(&b.1.abs())).unwrap().0;
            assert!(peak + 10 > t.weld_index, "largest {} m from the weld centre", (peak as f64 - t.weld_index as f64) * GRID_STEP_M);
        }
        // Made once: the same templates again.
        assert!(Arc::ptr_eq(&t, &templates(300.2, 25_600.2).unwrap()));
    }
}
