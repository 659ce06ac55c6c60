//! Finding wheel–rail impacts in a record of any length.
//!
//! Each available ABA channel is high-passed (removing offset and the slow bogie/car-body
//! motion), turned into a short moving-RMS envelope, and the two sides are combined by taking
//! the larger. The noise floor is robust: the median of that envelope plus its median absolute
//! deviation, so a record that is mostly quiet with a few impacts has a floor set by the quiet
//! part. A stretch where the envelope stays above `median + threshold·MAD` *and* above
//! `min_ratio·median` is one candidate; candidates closer than `min_separation_ms` are merged.

use weldcheck_record::{Record, Side};

use crate::error::DetectError;
#[cfg(doc)]
use crate::signal::{high_pass, moving_rms};
use crate::signal::{high_pass_gain, mad_sigma, median};

/// How impacts are found. The defaults suit 2–50 kHz records at 60–450 km/h.
#[derive(Clone, Debug, PartialEq)]
pub struct ImpactOptions {
    /// Length of the analysis window cut around each impact, ms.
    pub window_ms: f64,
    /// Fraction of the window placed before the impact time (0–1).
    pub pre_fraction: f64,
    /// Detection threshold, in robust standard deviations (1.4826·MAD) of the envelope above
    /// its median.
    pub threshold: f64,
    /// The envelope peak must also exceed this multiple of the envelope median.
    pub min_ratio: f64,
    /// Candidates closer than this are one impact, ms.
    pub min_separation_ms: f64,
    /// High-pass cut-off applied before the envelope, Hz.
    pub highpass_hz: f64,
    /// Moving-RMS envelope length, ms (at least 3 samples are used).
    pub envelope_ms: f64,
}

impl Default for ImpactOptions {
    fn default() -> Self {
        ImpactOptions {
            window_ms: 10.0,
            pre_fraction: 0.4,
            threshold: 12.0,
            min_ratio: 6.0,
            min_separation_ms: 20.0,
            highpass_hz: 30.0,
            envelope_ms: 1.0,
        }
    }
}

impl ImpactOptions {
    /// Checks every option once; errors name the option and its range.
    pub fn validate(&self) -> Result<(), DetectError> {
        let check = |name, value: f64, lo: f64, hi: f64, expected| {
            if value.is_finite() && value >= lo && value <= hi {
                Ok(())
            } else {
                Err(DetectError::Option { name, value, expected })
            }
        };
        check("window_ms", self.window_ms, 0.5, 10_000.0, "0.5–10000 ms")?;
        check("pre_fraction", self.pre_fraction, 0.0, 1.0, "0–1")?;
        check("threshold", self.threshold, 0.0, 1e6, "≥ 0")?;
        check("min_ratio", self.min_ratio, 1.0, 1e6, "≥ 1")?;
        check("min_separation_ms", self.min_separation_ms, 0.0, 1e6, "≥ 0 ms")?;
        check("highpass_hz", self.highpass_hz, 0.1, 1000.0, "0.1–1000 Hz")?;
        check("envelope_ms", self.envelope_ms, 0.01, 100.0, "0.01–100 ms")?;
        Ok(())
    }
}

/// One impact found in a record.
#[derive(Clone, Debug, PartialEq)]
pub struct Impact {
    /// Impact time, s (record time base): the first sample of the event whose high-passed
    /// |ABA| reaches half the event's largest.
    pub time_s: f64,
    /// Start of the analysis window, s (clipped to the record).
    pub start_s: f64,
    /// End of the analysis window, s (clipped to the record).
    pub end_s: f64,
    /// Distance travelled from the record start to the impact, m (needs the speed).
    pub position_m: Option<f64>,
    /// The side with the larger envelope peak (None when only... never None with a channel;
    /// kept optional for callers that build impacts by hand).
    pub side: Option<Side>,
    /// Envelope peak over the noise floor (envelope median); 0 for a fallback candidate.
    pub score: f64,
}

/// The largest upward and downward ABA of one side inside an impact's window, m/s².
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindowPeaks {
    /// Largest upward ABA, m/s² (positive when the signal goes up at all).
    pub max_up: f64,
    /// Largest downward ABA as a positive magnitude, m/s².
    pub max_down: f64,
}

/// The combined (both sides) high-passed signals and envelope of a record. Only the combined
/// envelope is held at the record's length; each side's high-passed signal and envelope are
/// recomputed on the windows asked for (see [`HighPassed`]).
pub(crate) struct Envelope<'a> {
    pub hp: [Option<HighPassed<'a>>; 2],
    pub env: Vec<f64>,
    /// Half the moving-RMS window, samples.
    half: usize,
}

/// Samples between the kept filter states of a [`HighPassed`] signal.
const CHECKPOINT_SAMPLES: usize = 4096;

/// One side's ABA high-passed as [`high_pass`] does it, held as the filter's state every
/// [`CHECKPOINT_SAMPLES`] samples instead of a copy of the record's length: a window is
/// recomputed from the state before it, with the same operations in the same order, so it
/// has the same bits as the one pass over the whole record.
pub(crate) struct HighPassed<'a> {
    x: &'a [f64],
    /// The filter's gain (see [`crate::signal::high_pass_gain`]).
    a: f64,
    /// For checkpoint c: the output before sample c·K (0 for c = 0) and the sum of the
    /// squared outputs before it, summed in order (the running sum of [`moving_rms`]).
    state: Vec<(f64, f64)>,
}

impl<'a> HighPassed<'a> {
    /// Runs the filter over `x` once, keeping the checkpoints; `visit(sum)` gets the sum of
    /// the squared outputs before each sample in turn. Returns the filter and the sum of all.
    fn new(x: &'a [f64], a: f64, mut visit: impl FnMut(f64)) -> (HighPassed<'a>, f64) {
        let mut state = Vec::with_capacity(x.len() / CHECKPOINT_SAMPLES + 1);
        let mut prev_y = 0.0;
        let total = filter(x, a, 0, (0.0, 0.0), x.len(), |i, y, sum| {
            if i % CHECKPOINT_SAMPLES == 0 {
                state.push((prev_y, sum));
            }
            prev_y = y;
            visit(sum);
        });
        (HighPassed { x, a, state }, total)
    }

    /// Runs the filter from the checkpoint at or before `from` up to `to` (see [`filter`]).
    fn replay(&self, from: usize, to: usize, visit: impl FnMut(usize, f64, f64)) -> f64 {
        let c = from / CHECKPOINT_SAMPLES;
        let start = self.state.get(c).copied().unwrap_or((0.0, 0.0));
        filter(self.x, self.a, c * CHECKPOINT_SAMPLES, start, to, visit)
    }

    /// The high-passed signal on samples `lo..hi`.
    pub fn window(&self, lo: usize, hi: usize) -> Vec<f64> {
        let mut out = Vec::with_capacity(hi.saturating_sub(lo));
        self.replay(lo, hi, |i, y, _| {
            if i >= lo {
                out.push(y);
            }
        });
        out
    }

    /// Largest moving RMS (as [`moving_rms`] with `half`) over samples `lo..hi`, at least 0.
    fn rms_max(&self, half: usize, lo: usize, hi: usize) -> f64 {
        let n = self.x.len();
        if lo >= hi || hi > n {
            return 0.0;
        }
        // The running sums before samples first..=last, which the windows of lo..hi span.
        let first = rms_window(lo, half, n).0;
        let last = rms_window(hi - 1, half, n).1;
        let mut sums = Vec::with_capacity(last + 1 - first);
        let end = self.replay(first, last, |i, _, sum| {
            if i >= first {
                sums.push(sum);
            }
        });
        sums.push(end);
        (lo..hi).fold(0.0f64, |m, i| {
            let (wlo, whi) = rms_window(i, half, n);
            m.max(rms(sums[wlo - first], sums[whi - first], whi - wlo))
        })
    }
}

/// [`high_pass`] from sample `start` (with `(y[start−1], Σ y² before start)`, zeros at 0)
/// up to `to`: `visit(i, y_i, Σ y² before i)` for each sample; returns Σ y² before `to`.
fn filter(
    x: &[f64],
    a: f64,
    start: usize,
    (mut prev_y, mut sum): (f64, f64),
    to: usize,
    mut visit: impl FnMut(usize, f64, f64),
) -> f64 {
    let Some(&x0) = x.first() else { return sum };
    let mut prev_x = if start == 0 { x0 } else { x[start - 1] };
    for (i, &xi) in x.iter().enumerate().take(to).skip(start) {
        let yi = a * (prev_y + xi - prev_x);
        visit(i, yi, sum);
        sum += yi * yi;
        prev_x = xi;
        prev_y = yi;
    }
    sum
}

/// The moving RMS from the running sums before and after its window of `len` samples (as
/// [`moving_rms`]).
fn rms(sum_before: f64, sum_after: f64, len: usize) -> f64 {
    ((sum_after - sum_before).max(0.0) / len as f64).sqrt()
}

/// The samples `[lo, hi)` whose mean square is the moving RMS at sample `i` of `n` (as
/// [`moving_rms`]).
fn rms_window(i: usize, half: usize, n: usize) -> (usize, usize) {
    (i.saturating_sub(half), i.saturating_add(half).saturating_add(1).min(n))
}

pub(crate) fn check_record(record: &Record) -> Result<f64, DetectError> {
    if record.aba_left.is_none() && record.aba_right.is_none() {
        return Err(DetectError::record(record.name(), "no ABA channel, expected aba_left or aba_right"));
    }
    let fs = record.sample_rate_hz();
    if !fs.is_finite() || fs <= 0.0 {
        return Err(DetectError::record(record.name(), "sample rate unknown, expected at least two increasing times"));
    }
    if !(1.0..=1e7).contains(&fs) {
        return Err(DetectError::record(record.name(), format!("sample rate {fs:.3e} Hz, expected 1 Hz to 10 MHz")));
    }
    if record.len() < 16 {
        return Err(DetectError::record(
            record.name(),
            format!("{} samples is too short to hold an impact, expected at least 16", record.len()),
        ));
    }
    for side in Side::BOTH {
        if let Some(x) = record.aba(side) {
            if x.len() != record.len() {
                return Err(DetectError::record(record.name(), format!("aba_{side} has {} samples, expected {}", x.len(), record.len())));
            }
            if x.iter().any(|v| !v.is_finite()) {
                return Err(DetectError::record(record.name(), format!("aba_{side} holds a non-finite value")));
            }
        }
    }
    Ok(fs)
}

pub(crate) fn envelope<'a>(record: &'a Record, opts: &ImpactOptions, fs: f64) -> Envelope<'a> {
    let half = ((opts.envelope_ms * 1e-3 * fs * 0.5).round() as usize).max(1);
    let a = high_pass_gain(fs, opts.highpass_hz.min(0.2 * fs));
    let mut hp: [Option<HighPassed<'a>>; 2] = [None, None];
    let mut env = vec![0.0f64; record.len()];
    // One side's running sums of squares (as in `moving_rms`), reused for the other side.
    let mut sums = Vec::with_capacity(record.len() + 1);
    for (k, side) in Side::BOTH.into_iter().enumerate() {
        if let Some(x) = record.aba(side) {
            sums.clear();
            let (h, total) = HighPassed::new(x, a, |sum| sums.push(sum));
            sums.push(total);
            for (i, c) in env.iter_mut().enumerate().take(x.len()) {
                let (lo, hi) = rms_window(i, half, x.len());
                *c = (*c).max(rms(sums[lo], sums[hi], hi - lo));
            }
            hp[k] = Some(h);
        }
    }
    Envelope { hp, env, half }
}

/// Finds the impacts in a record, in time order. A smooth or noise-only record gives none.
///
/// # Errors
/// Invalid options, a record without ABA, with fewer than 16 samples or with non-finite values.
pub fn find_impacts(record: &Record, opts: &ImpactOptions) -> Result<Vec<Impact>, DetectError> {
    opts.validate()?;
    let fs = check_record(record)?;
    let en = envelope(record, opts, fs);
    Ok(impacts_in(record, opts, fs, &en))
}

/// The impacts of a checked record from its envelope.
fn impacts_in(record: &Record, opts: &ImpactOptions, fs: f64, en: &Envelope) -> Vec<Impact> {
    let med = median(&en.env);
    let sigma = mad_sigma(&en.env, med);
    let floor = med.max(1e-12);
    let thr = (med + opts.threshold * sigma).max(opts.min_ratio * floor);
    // Runs of samples above threshold.
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let mut i = 0;
    let n = en.env.len();
    while i < n {
        if en.env[i] > thr {
            let s = i;
            while i < n && en.env[i] > thr {
                i += 1;
            }
            runs.push((s, i));
        } else {
            i += 1;
        }
    }
    let sep = (opts.min_separation_ms * 1e-3 * fs).round() as usize;
    let mut merged: Vec<(usize, usize)> = Vec::new();
    for r in runs {
        match merged.last_mut() {
            Some(last) if r.0 <= last.1 + sep => last.1 = r.1,
            _ => merged.push(r),
        }
    }
    merged.into_iter().map(|(s, e)| build_impact(record, opts, fs, en, s, e, floor)).collect()
}

/// The strongest impact of a record, or — when [`find_impacts`] finds none — a fallback
/// candidate at the envelope maximum with `score` = its ratio to the noise floor (so the
/// caller can still look at the loudest moment of a quiet record).
pub fn strongest_or_loudest(record: &Record, opts: &ImpactOptions) -> Result<(Impact, bool), DetectError> {
    strongest_or_loudest_envelope(record, opts, None).map(|(i, found, _)| (i, found))
}

/// [`strongest_or_loudest`] with the record's envelope, so a caller needs not make it again.
/// With `near` (`[start_s, end_s]`), only an impact whose onset lies in it, or the loudest
/// moment in it, is taken: a scanned event's own impact, not a neighbour's in its window. The
/// test an impact must pass is the whole record's either way.
pub(crate) fn strongest_or_loudest_envelope<'a>(record: &'a Record, opts: &ImpactOptions, near: Option<(f64, f64)>) -> Result<(Impact, bool, Envelope<'a>), DetectError> {
    opts.validate()?;
    let fs = check_record(record)?;
    let en = envelope(record, opts, fs);
    let inside = |t: f64| near.is_none_or(|(lo, hi)| (lo..=hi).contains(&t));
    let found = impacts_in(record, opts, fs, &en).into_iter().filter(|i| inside(i.time_s));
    if let Some(best) = found.max_by(|a, b| a.score.total_cmp(&b.score)) {
        return Ok((best, true, en));
    }
    let floor = median(&en.env).max(1e-12);
    let (lo, hi) = near.map_or((0, en.env.len()), |(lo, hi)| window_range(record, lo, hi));
    let k = lo + argmax(&en.env[lo..hi]);
    let imp = build_impact(record, opts, fs, &en, k, k + 1, floor);
    Ok((imp, false, en))
}

fn argmax(x: &[f64]) -> usize {
    x.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).map(|(i, _)| i).unwrap_or(0)
}

fn build_impact(record: &Record, opts: &ImpactOptions, fs: f64, en: &Envelope, s: usize, e: usize, floor: f64) -> Impact {
    let n = record.len();
    // Extend the run by half an envelope window either side: the envelope is centred.
    let half = ((opts.envelope_ms * 1e-3 * fs * 0.5).round() as usize).max(1);
    let s2 = s.saturating_sub(half);
    let e2 = (e + half).min(n);
    // Largest |hp| of either side inside the run, then the first sample reaching half of it.
    let hp = en.hp.each_ref().map(|h| h.as_ref().map(|h| h.window(s2, e2)));
    let mut peak = 0.0f64;
    let mut peak_side = None;
    for (k, side) in Side::BOTH.into_iter().enumerate() {
        if let Some(h) = &hp[k] {
            let m = h.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            if m > peak || peak_side.is_none() {
                peak = peak.max(m);
                peak_side = Some(side);
            }
        }
    }
    let mut onset = e2 - 1;
    'outer: for j in s2..e2 {
        for h in hp.iter().flatten() {
            if h[j - s2].abs() >= 0.5 * peak {
                onset = j;
                break 'outer;
            }
        }
    }
    let env_peak = en.env[s..e].iter().copied().fold(0.0f64, f64::max);
    // The side whose own envelope peaks higher.
    let side = {
        let mut best: Option<(Side, f64)> = None;
        for (k, side) in Side::BOTH.into_iter().enumerate() {
            if let Some(h) = &en.hp[k] {
                let m = h.rms_max(en.half, s2, e2);
                if best.is_none_or(|(_, b)| m > b) {
                    best = Some((side, m));
                }
            }
        }
        best.map(|b| b.0).or(peak_side)
    };
    let t0 = record.time_s[0];
    let time_s = record.time_s[onset];
    let w = opts.window_ms * 1e-3;
    let start_s = (time_s - opts.pre_fraction * w).max(t0);
    let end_s = (time_s + (1.0 - opts.pre_fraction) * w).min(record.time_s[n - 1]);
    Impact {
        time_s,
        start_s,
        end_s,
        position_m: record.speed_kmh.map(|v| (time_s - t0) * v / 3.6),
        side,
        score: env_peak / floor,
    }
}

/// Sample index range `[lo, hi)` of a record covering `start_s..=end_s`.
pub fn window_range(record: &Record, start_s: f64, end_s: f64) -> (usize, usize) {
    let t = &record.time_s;
    let lo = t.partition_point(|&x| x < start_s);
    let hi = t.partition_point(|&x| x <= end_s).max(lo + 1).min(t.len());
    (lo.min(t.len().saturating_sub(1)), hi)
}

/// Largest up and down ABA of each side inside the impact's window, [left, right]; a side
/// without a channel is None. Raw ABA (not high-passed), as the assessment's master line uses.
pub fn window_peaks(record: &Record, impact: &Impact) -> [Option<WindowPeaks>; 2] {
    peaks_between(record, impact.start_s, impact.end_s)
}

/// Largest up and down ABA of each side over the weld's whole passage: from the impact
/// window's start to `after_m` of track past the impact (at the record's speed `speed_kmh`),
/// or the window's end if that is later. A wheel that flies off a weld lands again up to
/// about half a metre on, and the landing is often the largest upward ABA; the solver's runs
/// that calibrate the assessment end `after_m` past the weld for that reason.
pub fn passage_peaks(record: &Record, impact: &Impact, after_m: f64, speed_kmh: f64) -> [Option<WindowPeaks>; 2] {
    let (start_s, end_s) = passage_window_s(impact, after_m, speed_kmh);
    peaks_between(record, start_s, end_s)
}

/// The window [`passage_peaks`] reads, s (record time base; not clipped to the record).
pub fn passage_window_s(impact: &Impact, after_m: f64, speed_kmh: f64) -> (f64, f64) {
    (impact.start_s, impact.end_s.max(impact.time_s + after_m / (speed_kmh / 3.6)))
}

/// Largest up and down ABA of each side over `start_s..=end_s` (clipped to the record), about
/// the channel's median over the whole record: a wheelset's ABA swings about zero, so an offset
/// is the sensor's (a DC-coupled accelerometer reading 1 g at rest), which would add to the
/// peak the force is read from. The median, not the mean, since an impact's excursions are a
/// few samples of the record but move its mean: over the solver's standard clip the median
/// lies within about 1 m/s² of zero (0.95 m/s² at the baseline, 1.0 for a 1.0 mm weld at
/// 300 km/h, whose mean is −15.5 against a 1460 m/s² peak).
fn peaks_between(record: &Record, start_s: f64, end_s: f64) -> [Option<WindowPeaks>; 2] {
    let (lo, hi) = window_range(record, start_s, end_s);
    Side::BOTH.map(|side| {
        record.aba(side).map(|x| {
            let offset = if x.is_empty() { 0.0 } else { median(x) };
            let w = &x[lo..hi.min(x.len())];
            WindowPeaks {
                max_up: (w.iter().copied().fold(f64::NEG_INFINITY, f64::max) - offset).max(0.0),
                max_down: (offset - w.iter().copied().fold(f64::INFINITY, f64::min)).max(0.0),
            }
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::{high_pass, moving_rms};

    /// The checkpointed filter gives the same bits as one pass over the whole record, on any
    /// window, across checkpoints and at both ends.
    #[test]
    fn high_passed_windows_are_the_full_pass_bit_for_bit() {
        let n = 3 * CHECKPOINT_SAMPLES + 123;
        let x: Vec<f64> = (0..n).map(|i| ((i * 7919) % 1013) as f64 * 0.37 - 180.0 + (i as f64 * 0.01).sin()).collect();
        let (fs, cutoff, half) = (25_600.0, 50.0, 13);
        let full = high_pass(&x, fs, cutoff);
        let env = moving_rms(&full, half);
        let (hp, _) = HighPassed::new(&x, high_pass_gain(fs, cutoff), |_| {});
        let k = CHECKPOINT_SAMPLES;
        for (lo, hi) in [(0, 1), (0, n), (5, 40), (k - 3, k + 3), (k, 2 * k), (2 * k + 7, n), (n - 1, n), (n - 20, n)] {
            assert_eq!(hp.window(lo, hi), full[lo..hi], "{lo}..{hi}");
            let want = env[lo..hi].iter().copied().fold(0.0f64, f64::max);
            assert_eq!(hp.rms_max(half, lo, hi).to_bits(), want.to_bits(), "{lo}..{hi}");
        }
    }
}
