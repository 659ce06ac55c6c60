//! A rail's ABA envelope along a run: the smallest and largest ABA over each stretch of track.
//!
//! A 10-minute record at 25.6 kHz holds 15 million samples per rail; the run map is about 1 500
//! pixels wide. [`EnvelopeBuilder`] takes the samples one at a time, as a scanner streams them,
//! and keeps at most a fixed number of bins: when the run outgrows them, neighbouring bins are
//! merged pairwise and the bin length doubles. Memory stays bounded whatever the run's length,
//! and every bin's extremes stay exact (a merge keeps the smaller minimum and the larger
//! maximum), so no impact is lost. [`column_extremes`] then folds an envelope (however fine or
//! coarse) into the plot's pixel columns.

use std::fmt;

/// Bins an [`EnvelopeBuilder`] keeps by default: more than twice the run map's plot width, so
/// that after the last merge (which leaves between half and all of them) there is still at
/// least one bin per pixel column.
pub const DEFAULT_ENVELOPE_BINS: usize = 4096;

/// Length of an [`EnvelopeBuilder`]'s bins before the first merge, m. Finer than the spacing of
/// samples at any speed and rate the toolkit reads (1 m/s at 51.2 kHz is 0.02 mm, but merges
/// are cheap: from 1 mm to the 12 m bins of a 50 km run is 14 doublings).
const FIRST_BIN_M: f64 = 1e-3;

/// The ABA envelope of one rail: entry `i` holds the smallest and largest ABA over the stretch
/// from `position_m[i]` to `position_m[i + 1]` (the last entry: at `position_m[i]` alone).
///
/// Either decimated (an [`EnvelopeBuilder`]'s bins) or full rate (one entry per sample, the
/// minimum equal to the maximum, [`RailEnvelope::from_samples`]); the drawing folds either
/// into its pixel columns.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RailEnvelope {
    /// Start of each stretch, m from the start of the record, strictly increasing.
    pub position_m: Vec<f64>,
    /// Smallest ABA over the stretch, m/s², upward positive.
    pub min_ms2: Vec<f64>,
    /// Largest ABA over the stretch, m/s², upward positive (not below `min_ms2`).
    pub max_ms2: Vec<f64>,
}

impl RailEnvelope {
    /// A full-rate envelope: one stretch per sample, its minimum and maximum the sample.
    pub fn from_samples(position_m: Vec<f64>, aba_ms2: Vec<f64>) -> RailEnvelope {
        RailEnvelope {
            position_m,
            min_ms2: aba_ms2.clone(),
            max_ms2: aba_ms2,
        }
    }

    /// Number of stretches.
    pub fn len(&self) -> usize {
        self.position_m.len()
    }

    /// Whether it holds no stretch.
    pub fn is_empty(&self) -> bool {
        self.position_m.is_empty()
    }
}

/// Why a sample was refused by [`EnvelopeBuilder::push`].
#[derive(Debug, Clone, PartialEq)]
pub enum EnvelopeError {
    /// The position or the ABA of sample `index` (zero-based, in push order) is NaN or infinite.
    NonFinite {
        index: u64,
        position_m: f64,
        aba_ms2: f64,
    },
    /// Sample `index` lies before the previous one: positions must not decrease.
    Backwards {
        index: u64,
        position_m: f64,
        previous_m: f64,
    },
}

impl fmt::Display for EnvelopeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EnvelopeError::NonFinite {
                index,
                position_m,
                aba_ms2,
            } => write!(
                f,
                "envelope sample {index}: position {position_m} m, ABA {aba_ms2} m/s², expected finite numbers"
            ),
            EnvelopeError::Backwards {
                index,
                position_m,
                previous_m,
            } => write!(
                f,
                "envelope sample {index}: position {position_m} m lies before the previous sample's {previous_m} m, expected positions that do not decrease"
            ),
        }
    }
}

impl std::error::Error for EnvelopeError {}

/// Builds a [`RailEnvelope`] from samples streamed in track order, in bounded memory.
#[derive(Debug, Clone)]
pub struct EnvelopeBuilder {
    max_bins: usize,
    bin_m: f64,
    start_m: Option<f64>,
    previous_m: f64,
    pushed: u64,
    /// Per bin; an empty bin holds (+∞, −∞).
    min: Vec<f64>,
    max: Vec<f64>,
}

impl Default for EnvelopeBuilder {
    fn default() -> Self {
        EnvelopeBuilder::new(DEFAULT_ENVELOPE_BINS)
    }
}

impl EnvelopeBuilder {
    /// A builder that keeps at most `max_bins` bins (at least 2).
    pub fn new(max_bins: usize) -> EnvelopeBuilder {
        let max_bins = max_bins.max(2);
        EnvelopeBuilder {
            max_bins,
            bin_m: FIRST_BIN_M,
            start_m: None,
            previous_m: f64::NEG_INFINITY,
            pushed: 0,
            min: Vec::new(),
            max: Vec::new(),
        }
    }

    /// Length of each bin now, m.
    pub fn bin_m(&self) -> f64 {
        self.bin_m
    }

    /// Adds one sample: its position (m from the start of the record, not below the previous
    /// sample's) and its ABA (m/s²).
    pub fn push(&mut self, position_m: f64, aba_ms2: f64) -> Result<(), EnvelopeError> {
        let index = self.pushed;
        if !position_m.is_finite() || !aba_ms2.is_finite() {
            return Err(EnvelopeError::NonFinite {
                index,
                position_m,
                aba_ms2,
            });
        }
        if position_m < self.previous_m {
            return Err(EnvelopeError::Backwards {
                index,
                position_m,
                previous_m: self.previous_m,
            });
        }
        self.previous_m = position_m;
        self.pushed += 1;
        let start = *self.start_m.get_or_insert(position_m);
        let mut bin = self.bin_of(position_m - start);
        while bin >= self.max_bins {
            self.merge_pairs();
            bin = self.bin_of(position_m - start);
        }
        if bin >= self.min.len() {
            self.min.resize(bin + 1, f64::INFINITY);
            self.max.resize(bin + 1, f64::NEG_INFINITY);
        }
        self.min[bin] = self.min[bin].min(aba_ms2);
        self.max[bin] = self.max[bin].max(aba_ms2);
        Ok(())
    }

    /// The envelope so far: the bins that hold a sample, each at its start.
    pub fn finish(&self) -> RailEnvelope {
        let mut out = RailEnvelope::default();
        let Some(start) = self.start_m else {
            return out;
        };
        for (i, (&lo, &hi)) in self.min.iter().zip(&self.max).enumerate() {
            if lo <= hi {
                out.position_m.push(start + i as f64 * self.bin_m);
                out.min_ms2.push(lo);
                out.max_ms2.push(hi);
            }
        }
        out
    }

    fn bin_of(&self, offset_m: f64) -> usize {
        // Offsets are finite and not negative; the cast saturates for absurd ones.
        (offset_m / self.bin_m).floor() as usize
    }

    /// Halves the number of bins: bins 2k and 2k + 1 become bin k, twice as long.
    fn merge_pairs(&mut self) {
        let n = self.min.len().div_ceil(2);
        for k in 0..n {
            let (a, b) = (2 * k, (2 * k + 1).min(self.min.len() - 1));
            self.min[k] = self.min[a].min(self.min[b]);
            self.max[k] = self.max[a].max(self.max[b]);
        }
        self.min.truncate(n);
        self.max.truncate(n);
        self.bin_m *= 2.0;
    }
}

/// The smallest and largest value falling into each of `columns` pixel columns spanning
/// `x_range` (`None` for a column no stretch reaches). Each entry of `env` covers its stretch,
/// up to the column before the next entry's, so a coarse envelope leaves no gaps and a fine
/// one puts each entry in its own column. Positions outside `x_range` fall into the edge
/// columns. Time O(entries + columns), memory O(columns).
pub(crate) fn column_extremes(
    env: &RailEnvelope,
    x_range: (f64, f64),
    columns: usize,
) -> Vec<Option<(f64, f64)>> {
    let columns = columns.max(1);
    let mut out: Vec<Option<(f64, f64)>> = vec![None; columns];
    let (x0, x1) = x_range;
    let span = x1 - x0;
    let column_of = |x: f64| -> usize {
        if span <= 0.0 {
            return 0;
        }
        let c = ((x - x0) / span * columns as f64).floor();
        if c.is_nan() || c < 0.0 {
            0
        } else {
            (c as usize).min(columns - 1)
        }
    };
    let n = env
        .position_m
        .len()
        .min(env.min_ms2.len())
        .min(env.max_ms2.len());
    for i in 0..n {
        let first = column_of(env.position_m[i]);
        let last = if i + 1 < n {
            column_of(env.position_m[i + 1])
                .saturating_sub(1)
                .max(first)
        } else {
            first
        };
        let (lo, hi) = (env.min_ms2[i], env.max_ms2[i]);
        for cell in &mut out[first..=last] {
            *cell = Some(match *cell {
                None => (lo, hi),
                Some((a, b)) => (a.min(lo), b.max(hi)),
            });
        }
    }
    out
}

/// The columns drawn as one continuous trace: each column's range widened, where it and the
/// column before do not overlap, to reach that column's nearest extreme (the ABA passes
/// through every value between two samples). A dense envelope's neighbouring columns overlap
/// and are left as they are; a record with fewer samples than the plot has columns (a short
/// record, a low sample rate) would otherwise draw each sample as a level dash, unconnected.
pub(crate) fn joined(cells: &[Option<(f64, f64)>]) -> Vec<Option<(f64, f64)>> {
    let mut prev: Option<(f64, f64)> = None;
    cells
        .iter()
        .map(|cell| {
            let (lo, hi) = (*cell)?;
            let joined = prev.map_or((lo, hi), |(p_lo, p_hi)| (lo.min(p_hi), hi.max(p_lo)));
            prev = *cell;
            Some(joined)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic stand-in for noise, ±1.
    fn hiss(i: u64) -> f64 {
        ((i.wrapping_mul(7919).wrapping_add(13) % 1009) as f64 / 1009.0 - 0.5) * 2.0
    }

    #[test]
    fn builder_stays_bounded_and_keeps_every_extreme() {
        // 50 km at 0.0033 m per sample (300 km/h, 25.6 kHz) would be 15 M samples; 2 km
        // (600 k samples) exercise the same merges.
        let dx = 300.0 / 3.6 / 25_600.0;
        let n = 600_000u64;
        let mut b = EnvelopeBuilder::new(1000);
        let spike_at = 451_234u64;
        for i in 0..n {
            let aba = if i == spike_at {
                900.0
            } else if i == spike_at + 3 {
                -700.0
            } else {
                hiss(i)
            };
            b.push(i as f64 * dx, aba).unwrap();
        }
        let env = b.finish();
        assert!(env.len() <= 1000 && env.len() > 500, "{}", env.len());
        assert!(env.position_m.windows(2).all(|w| w[1] > w[0]));
        let hi = env.max_ms2.iter().cloned().fold(f64::MIN, f64::max);
        let lo = env.min_ms2.iter().cloned().fold(f64::MAX, f64::min);
        assert_eq!((lo, hi), (-700.0, 900.0));
        // The spike sits in the bin that covers its position.
        let k = env.max_ms2.iter().position(|v| *v == 900.0).unwrap();
        let x = spike_at as f64 * dx;
        assert!(env.position_m[k] <= x && x < env.position_m[k] + b.bin_m());
        // Every other bin holds only hiss.
        assert!(
            env.max_ms2
                .iter()
                .enumerate()
                .all(|(i, v)| i == k || *v <= 1.0)
        );
    }

    #[test]
    fn builder_refuses_bad_samples_with_their_index() {
        let mut b = EnvelopeBuilder::default();
        b.push(0.0, 1.0).unwrap();
        b.push(1.0, 1.0).unwrap();
        let e = b.push(0.5, 1.0).unwrap_err();
        assert_eq!(
            e,
            EnvelopeError::Backwards {
                index: 2,
                position_m: 0.5,
                previous_m: 1.0
            }
        );
        assert!(
            e.to_string()
                .starts_with("envelope sample 2: position 0.5 m lies before")
        );
        let e = b.push(2.0, f64::NAN).unwrap_err();
        assert!(
            matches!(e, EnvelopeError::NonFinite { index: 2, .. }),
            "{e:?}"
        );
        // Refused samples leave the envelope as it was.
        assert_eq!(b.finish().len(), 2);
        assert!(EnvelopeBuilder::default().finish().is_empty());
    }

    #[test]
    fn columns_fold_fine_envelopes_and_spread_coarse_ones() {
        // Fine: 10 000 samples into 100 columns; column extremes are the samples' extremes.
        let x: Vec<f64> = (0..10_000).map(|i| i as f64 * 0.01).collect();
        let y: Vec<f64> = (0..10_000u64).map(hiss).collect();
        let env = RailEnvelope::from_samples(x.clone(), y.clone());
        let cols = column_extremes(&env, (0.0, 100.0), 100);
        for (c, cell) in cols.iter().enumerate() {
            let (lo, hi) = cell.unwrap();
            let ys = &y[c * 100..(c + 1) * 100];
            assert_eq!(lo, ys.iter().cloned().fold(f64::MAX, f64::min));
            assert_eq!(hi, ys.iter().cloned().fold(f64::MIN, f64::max));
        }
        // Coarse: 5 stretches over 100 columns fill every column, each with its stretch.
        let coarse = RailEnvelope {
            position_m: vec![0.0, 20.0, 40.0, 60.0, 80.0],
            min_ms2: vec![-1.0, -2.0, -3.0, -4.0, -5.0],
            max_ms2: vec![1.0, 2.0, 3.0, 4.0, 5.0],
        };
        let cols = column_extremes(&coarse, (0.0, 100.0), 100);
        assert!(cols[..80].iter().all(|c| c.is_some()));
        assert_eq!(cols[19], Some((-1.0, 1.0)));
        assert_eq!(cols[20], Some((-2.0, 2.0)));
        assert_eq!(cols[80], Some((-5.0, 5.0)));
        // The last stretch ends at its start: nothing beyond it is invented.
        assert!(cols[81..].iter().all(|c| c.is_none()));
    }

    #[test]
    fn joined_columns_reach_their_neighbour_and_keep_overlapping_ones() {
        // Single samples, one a column (min = max): each column reaches back to the one
        // before, so the trace has no breaks; a column's own extremes are always inside it.
        let cells = [None, Some((1.0, 1.0)), Some((5.0, 5.0)), Some((-2.0, -2.0)), Some((-1.0, 3.0)), None, Some((4.0, 4.0))];
        let j = joined(&cells);
        assert_eq!(j, [None, Some((1.0, 1.0)), Some((1.0, 5.0)), Some((-2.0, 5.0)), Some((-2.0, 3.0)), None, Some((3.0, 4.0))]);
        for (c, (a, b)) in cells.iter().zip(&j).enumerate() {
            if let (Some((lo, hi)), Some((jl, jh))) = (a, b) {
                assert!(jl <= lo && jh >= hi, "{c}");
            }
        }
        // Dense columns that overlap are drawn as they are.
        let dense = [Some((-3.0, 2.0)), Some((-1.0, 4.0)), Some((-5.0, 0.5))];
        assert_eq!(joined(&dense), dense);
    }
}
