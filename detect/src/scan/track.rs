//! The samples a scan holds: a stretch of the record with each sample's distance from the
//! record's first sample, fed block by block and dropped from the front as the scan moves on.

use weldcheck_record::{Block, Record};

use crate::error::Num;
use crate::flat::DeadStretches;

/// Half the stretch of track an odometer's speed is read over, m: half the span the detection
/// threshold is read over ([`super::floor::FLOOR_SPAN_M`]), so that a reading printed to 1 m is
/// within 4 % and a train's speed changes little within it.
pub const ODOMETER_SPAN_M: f64 = 25.0;

/// Most an odometer may move between two samples, or a moving train run while its reading
/// stands still, m. A train at 600 km/h moves 0.088 m between samples at 1900 Hz (the slowest
/// rate read), and the scan cuts each event's 2.8 m window and places it by this distance: a
/// reading held between fixes (a GPS position), or printed to 0.1 km, steps by tens of
/// metres, and every sample of a step would lie at one place.
pub const ODOMETER_MAX_STEP_M: f64 = 0.5;

/// Where the distance along the track comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Distance {
    /// An odometer column (`position_m`, `position_km`): the size of its change from the first
    /// sample (the distance run, whichever way it counts).
    Odometer,
    /// A `speed_kmh` column, integrated over time (trapezoids).
    SpeedColumn,
    /// One speed for the whole record (options or header): speed × time.
    Speed(f64),
    /// No speed: distances are at this assumed speed, for the scan's own spans only; no
    /// position is reported.
    Assumed(f64),
}

impl Distance {
    /// Whether positions may be reported (a measured distance, not an assumed speed).
    pub fn known(self) -> bool {
        !matches!(self, Distance::Assumed(_))
    }
}

/// What a scan covered, from its first sample to its last: how it measured distance, the
/// lowest and highest speed its samples were judged at (km/h: the record's one speed or its
/// speed column, else those an odometer read along it, [`Track::odometer_speed_kmh`]; None
/// where the speed is unknown), the sample rate (Hz: samples less one over
/// the time span; NaN for one sample) and which ABA channels [left, right] it has.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scanned {
    pub distance: Distance,
    pub speed_range_kmh: Option<(f64, f64)>,
    pub sample_rate_hz: f64,
    pub channels: [bool; 2],
    /// The spread of each channel present, over every sample fed and over its stretches (a
    /// dead one is flat).
    pub dead: [Option<DeadStretches>; 2],
}

/// A held stretch of samples. Index `i` of the vectors is sample `start + i` of the record.
#[derive(Debug, Default)]
pub struct Track {
    /// Record index of the first held sample.
    pub start: usize,
    pub time_s: Vec<f64>,
    /// ABA [left, right], m/s².
    pub aba: [Option<Vec<f64>>; 2],
    /// Speed per sample, km/h (NaN when unknown).
    pub speed_kmh: Vec<f64>,
    /// Distance from the record's first sample, m.
    pub distance_m: Vec<f64>,
    /// The last sample fed (time, speed, distance) and the first odometer reading.
    last: Option<(f64, f64, f64)>,
    odometer_origin_m: Option<f64>,
    /// The last odometer reading and the time it was first read at, s.
    odometer_since: Option<(f64, f64)>,
    /// How distances are made.
    pub source: Option<Distance>,
    /// Channels present, fixed by the first block.
    channels: Option<[bool; 2]>,
    /// The first sample's time, s.
    first_time_s: Option<f64>,
    /// The lowest and highest sample speed fed, km/h (NaN: one was unknown; see [`Scanned`]).
    speed_range_kmh: Option<(f64, f64)>,
    /// The lowest and highest speed an odometer without a speed read (`note_odometer_speed`).
    odometer_range_kmh: Option<(f64, f64)>,
    /// The spread of each channel over every sample fed and its stretches.
    dead: [DeadStretches; 2],
}

impl Track {
    /// Samples held.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// True when none is held.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// Record index one past the last held sample.
    pub fn end(&self) -> usize {
        self.start + self.len()
    }

    /// Appends a block. `speed_kmh`: the record's one speed, if it has one; `assumed_kmh`: the
    /// speed distances are made at when it has none. The error (a message the caller puts
    /// the record's name to): channels that change, or an odometer that does not give each
    /// sample its place ([`ODOMETER_MAX_STEP_M`]).
    pub fn push(&mut self, block: Block, speed_kmh: Option<f64>, assumed_kmh: f64) -> Result<(), String> {
        let channels = [block.aba[0].is_some(), block.aba[1].is_some()];
        if *self.channels.get_or_insert(channels) != channels {
            return Err("a block's ABA channels differ from the record's".into());
        }
        let source = *self.source.get_or_insert(if block.odometer_m.is_some() {
            Distance::Odometer
        } else if speed_kmh.is_some() {
            Distance::Speed(speed_kmh.unwrap_or(f64::NAN))
        } else if block.speed_kmh.is_some() {
            Distance::SpeedColumn
        } else {
            Distance::Assumed(assumed_kmh)
        });
        let n = block.len();
        if self.first_time_s.is_none() {
            self.first_time_s = block.time_s.first().copied();
        }
        for i in 0..n {
            let t = block.time_s[i];
            // The sample's speed: the record's one speed, else its column, else unknown.
            let v = speed_kmh.or(block.speed_kmh.as_ref().map(|c| c[i])).unwrap_or(f64::NAN);
            // The speed distances are integrated at (the assumed one without a speed).
            let v_int = if let Distance::Assumed(a) = source { a } else { v };
            let d = match source {
                Distance::Odometer => {
                    let odo = block.odometer_m.as_ref().map_or(f64::NAN, |o| o[i]);
                    self.check_odometer(odo, t, v, self.end() + i)?;
                    (odo - *self.odometer_origin_m.get_or_insert(odo)).abs()
                }
                _ => match self.last {
                    None => 0.0,
                    Some((t0, v0, d0)) => d0 + 0.5 * (v0 + v_int) / 3.6 * (t - t0),
                },
            };
            self.last = Some((t, v_int, d));
            let (lo, hi) = self.speed_range_kmh.get_or_insert((v, v));
            (*lo, *hi) = if v.is_finite() && lo.is_finite() { (lo.min(v), hi.max(v)) } else { (f64::NAN, f64::NAN) };
            self.speed_kmh.push(v);
            self.distance_m.push(d);
        }
        self.time_s.extend_from_slice(&block.time_s);
        let at_m = &self.distance_m[self.distance_m.len() - n..];
        for ((held, new), dead) in self.aba.iter_mut().zip(block.aba).zip(&mut self.dead) {
            if let Some(new) = new {
                new.iter().zip(at_m).for_each(|(&x, &d)| dead.push(x, d));
                held.get_or_insert_with(Vec::new).extend_from_slice(&new);
            }
        }
        Ok(())
    }

    /// Checks that odometer reading `odo` (m) of sample `k`, at `t` s and a stated speed of
    /// `v` km/h (NaN: none), places the sample: it moved at most [`ODOMETER_MAX_STEP_M`] from
    /// the sample before, and a train moving at `v` has not run farther than that since the
    /// reading last changed.
    fn check_odometer(&mut self, odo: f64, t: f64, v: f64, k: usize) -> Result<(), String> {
        let limit = ODOMETER_MAX_STEP_M;
        let (held, since) = *self.odometer_since.get_or_insert((odo, t));
        if odo == held {
            let run_m = v / 3.6 * (t - since);
            if run_m > limit {
                return Err(format!(
                    "the odometer (position column) stands at {} m from t = {} s to {} s (sample {k}) while the stated speed is {} km/h: one of them is wrong — a reading held between fixes or counting whole metres (drop the column to place events by the speed) or a train that stopped (give no speed: the odometer reads it)",
                    Num(held), Num(since), Num(t), Num(v)
                ));
            }
            return Ok(());
        }
        let step = (odo - held).abs();
        if step > limit {
            return Err(format!(
                "the odometer (position column) moves {} m between samples {} and {k} (t = {} s): expected at most {limit} m a sample, a distance for every sample to cut each event's 2.8 m window by (a reading held between fixes, counting whole metres or printed to 0.1 km is not; drop the column to place events by the speed)",
                Num(step), k - 1, Num(t)
            ));
        }
        self.odometer_since = Some((odo, t));
        Ok(())
    }

    /// What the samples fed so far span (see [`Scanned`]).
    pub fn scanned(&self) -> Scanned {
        let distance = self.source.unwrap_or(Distance::Assumed(f64::NAN));
        let channels = self.channels.unwrap_or([false; 2]);
        // An odometer without a speed: the range of the speeds it read as the scan went.
        let speed_range_kmh = self.speed_range_kmh.filter(|(lo, hi)| lo.is_finite() && hi.is_finite()).or(self.odometer_range_kmh);
        let sample_rate_hz = match (self.first_time_s, self.last) {
            (Some(t0), Some((t1, _, _))) => (self.end() - 1) as f64 / (t1 - t0),
            _ => f64::NAN,
        };
        let dead = [0, 1].map(|k| channels[k].then_some(self.dead[k]));
        Scanned { distance, speed_range_kmh, sample_rate_hz, channels, dead }
    }

    /// The mean speed over the held samples `[lo, hi)`, km/h: of their speeds where all are
    /// known, else (an odometer and no speed) [`Track::odometer_speed_kmh`] around them; None
    /// where neither is.
    pub fn mean_speed_kmh(&self, lo: usize, hi: usize) -> Option<f64> {
        let v = &self.speed_kmh[lo..hi];
        let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
        if mean.is_finite() {
            return Some(mean);
        }
        let mid = 0.5 * (self.distance_m.get(lo)? + self.distance_m.get(hi.max(lo + 1) - 1)?);
        self.odometer_speed_kmh(mid)
    }

    /// The speed an odometer (with no speed stated) reads at distance `at_m`, km/h: the distance
    /// over the time of the held samples within [`ODOMETER_SPAN_M`] of it, so that an odometer
    /// printed to a metre reads within a few percent; None without an odometer, or where that
    /// is not a train's speed (above 0, at most 600 km/h: a standing train, a jump).
    pub fn odometer_speed_kmh(&self, at_m: f64) -> Option<f64> {
        if self.source != Some(Distance::Odometer) {
            return None;
        }
        let a = self.index_at(at_m - ODOMETER_SPAN_M);
        let b = self.index_at(at_m + ODOMETER_SPAN_M).min(self.len());
        if b < a + 2 {
            return None;
        }
        let v = (self.distance_m[b - 1] - self.distance_m[a]) / (self.time_s[b - 1] - self.time_s[a]) * 3.6;
        weldcheck_record::check_speed_kmh(v).ok()
    }

    /// Records the speed the odometer reads at `at_m` among those the scan covered.
    pub fn note_odometer_speed(&mut self, at_m: f64) {
        if let Some(v) = self.odometer_speed_kmh(at_m) {
            let (lo, hi) = self.odometer_range_kmh.get_or_insert((v, v));
            (*lo, *hi) = (lo.min(v), hi.max(v));
        }
    }

    /// Drops the samples before record index `keep_from`.
    pub fn drop_before(&mut self, keep_from: usize) {
        let k = keep_from.saturating_sub(self.start).min(self.len());
        self.time_s.drain(..k);
        self.speed_kmh.drain(..k);
        self.distance_m.drain(..k);
        for a in self.aba.iter_mut().flatten() {
            a.drain(..k);
        }
        self.start += k;
    }

    /// The first held index (into the vectors) whose distance is at least `d`.
    pub fn index_at(&self, d: f64) -> usize {
        self.distance_m.partition_point(|&x| x < d)
    }

    /// The held samples `lo..hi` (vector indices) as a record: the times and ABA, the mean
    /// speed over them, `metadata` and `source` as given.
    pub fn cut(&self, lo: usize, hi: usize, template: &Record) -> Record {
        let mut r = Record::new(self.time_s[lo..hi].to_vec());
        r.source = template.source.clone();
        r.metadata = template.metadata.clone();
        r.aba_left = self.aba[0].as_ref().map(|a| a[lo..hi].to_vec());
        r.aba_right = self.aba[1].as_ref().map(|a| a[lo..hi].to_vec());
        r.speed_kmh = self.mean_speed_kmh(lo, hi);
        if let Some(s) = r.speed_kmh {
            r.set_meta("speed_kmh", s);
        }
        r
    }
}

/// A record's samples as blocks of at most `rows` samples, with its odometer column
/// (`position_m` or `position_km`) when it has one.
pub fn record_blocks(record: &Record, rows: usize) -> impl Iterator<Item = Block> + '_ {
    let odometer = record.extra.iter().find_map(|(name, values)| match name.to_ascii_lowercase().as_str() {
        "position_m" => Some((values, 1.0)),
        "position_km" => Some((values, 1000.0)),
        _ => None,
    });
    let n = record.len();
    (0..n).step_by(rows.max(1)).map(move |lo| {
        let hi = (lo + rows.max(1)).min(n);
        Block {
            time_s: record.time_s[lo..hi].to_vec(),
            aba: [record.aba_left.as_ref().map(|a| a[lo..hi].to_vec()), record.aba_right.as_ref().map(|a| a[lo..hi].to_vec())],
            speed_kmh: None,
            odometer_m: odometer.map(|(v, unit)| v[lo..hi].iter().map(|x| x * unit).collect()),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A block of `n` samples at 10 kHz from `t0`, both channels quiet, with these odometer
    /// readings (m).
    fn block(t0: f64, odometer_m: Vec<f64>) -> Block {
        let n = odometer_m.len();
        let time_s: Vec<f64> = (0..n).map(|i| t0 + i as f64 * 1e-4).collect();
        Block { time_s, aba: [Some(vec![0.5; n]), Some(vec![0.5; n])], speed_kmh: None, odometer_m: Some(odometer_m) }
    }

    #[test]
    fn an_odometer_that_places_every_sample_is_read_and_a_held_or_coarse_one_is_refused() {
        // 300 km/h at 10 kHz: 8.3 mm a sample, printed to the millimetre, read in two blocks.
        let step = 300.0 / 3.6 * 1e-4;
        let fine = |k: usize| ((1000.0 + k as f64 * step) * 1e3).round() / 1e3;
        let mut t = Track::default();
        t.push(block(0.0, (0..500).map(fine).collect()), Some(300.0), 10.0).unwrap();
        t.push(block(0.05, (500..1000).map(fine).collect()), Some(300.0), 10.0).unwrap();
        assert!((t.distance_m[999] - 999.0 * step).abs() < 1e-3, "{}", t.distance_m[999]);

        // Printed to 1 m: it stands while the stated speed runs the train past 0.5 m.
        let coarse: Vec<f64> = (0..1000).map(|k| (1000.0 + k as f64 * step).floor()).collect();
        let e = Track::default().push(block(0.0, coarse.clone()), Some(300.0), 10.0).unwrap_err();
        assert!(e.contains("stands at 1000 m") && e.contains("300 km/h"), "{e}");
        // Without a stated speed the step itself gives it away.
        let e = Track::default().push(block(0.0, coarse), None, 10.0).unwrap_err();
        assert!(e.contains("moves 1 m between samples 119 and 120"), "{e}");
        // A column that never moves, with a stated speed.
        let e = Track::default().push(block(0.0, vec![5.0; 1000]), Some(300.0), 10.0).unwrap_err();
        assert!(e.contains("stands at 5 m"), "{e}");
        // A standing train (no speed stated, the reading still) is not refused.
        Track::default().push(block(0.0, vec![5.0; 1000]), None, 10.0).unwrap();
    }
}
