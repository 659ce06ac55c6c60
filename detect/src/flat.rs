//! A dead ABA channel: one whose samples stay within a hair of a constant (a sensor or cable
//! gone, an input left open). Its rail cannot be judged, and a weld-free answer on it clears
//! nothing.

use weldcheck_record::Side;

use crate::note::{Note, NoteCode};

/// The ABA spread (rms about the mean, m/s²) below which a channel is dead. A running wheelset
/// is never this quiet: the quietest record the solver makes, a clean smooth rail at 60 km/h
/// (no roughness, no sensor noise: only the sleepers' passing), spreads by 0.23 m/s² (0.068
/// over its quietest 5 ms, the shortest clip a record may be), and the recording chain's own
/// noise is 0.35 m/s² (`synth::NOISE_RMS_RANGE_MPS2`); an open 24-bit input behind a 10 mV/g
/// sensor reads about 10⁻³ m/s² (1 µV). A dead channel that picks up hum louder than this is
/// not told from a live one by its level.
pub const FLAT_ABA_RMS_MPS2: f64 = 0.05;

/// Length of the stretches a scanned record's channels are checked over, m: a channel that
/// dies part way along a record is flat over each stretch after, whatever the rest spreads.
pub const FLAT_STRETCH_M: f64 = 5.0;

/// Shortest last stretch (the record's end, shorter than [`FLAT_STRETCH_M`]) that is checked,
/// m: at 60 km/h 60 ms, ten times the 5 ms over which the quietest running wheelset still
/// spreads above [`FLAT_ABA_RMS_MPS2`].
pub const FLAT_LAST_STRETCH_M: f64 = 1.0;

/// A running mean and spread of a channel's samples (Welford's update: no loss of precision
/// on a long record with an offset).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Spread {
    n: u64,
    mean: f64,
    m2: f64,
}

impl Spread {
    /// The spread of `x`.
    pub fn of(x: &[f64]) -> Spread {
        let mut s = Spread::default();
        x.iter().for_each(|&v| s.push(v));
        s
    }

    pub fn push(&mut self, x: f64) {
        self.n += 1;
        let d = x - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (x - self.mean);
    }

    /// The spread of this spread's samples and `other`'s together (Chan, Golub and LeVeque's
    /// pairwise update).
    pub fn merged(self, other: Spread) -> Spread {
        let n = self.n + other.n;
        if n == 0 {
            return self;
        }
        let d = other.mean - self.mean;
        let (a, b) = (self.n as f64, other.n as f64);
        Spread { n, mean: self.mean + d * b / n as f64, m2: self.m2 + other.m2 + d * d * a * b / n as f64 }
    }

    /// Rms about the mean, m/s² (0 for no sample).
    pub fn rms(&self) -> f64 {
        if self.n == 0 { 0.0 } else { (self.m2 / self.n as f64).max(0.0).sqrt() }
    }

    /// Whether the channel is dead ([`FLAT_ABA_RMS_MPS2`]).
    pub fn is_flat(&self) -> bool {
        self.rms() < FLAT_ABA_RMS_MPS2
    }
}

/// The dead stretches of one channel along a scan: its spread over each [`FLAT_STRETCH_M`]
/// of track in turn, and over all its samples (the stretches' spreads merged).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DeadStretches {
    stretch: Spread,
    from_m: Option<f64>,
    /// The finished stretches' samples.
    done: Spread,
    /// Where the first finished flat stretch began, m, and the length of all of them.
    first_m: Option<f64>,
    total_m: f64,
    /// The last sample's distance, m.
    last_m: f64,
}

impl DeadStretches {
    /// Adds a sample at distance `at_m` from the record's first.
    pub fn push(&mut self, x: f64, at_m: f64) {
        let from = *self.from_m.get_or_insert(at_m);
        if at_m - from >= FLAT_STRETCH_M {
            if self.stretch.is_flat() {
                self.first_m.get_or_insert(from);
                self.total_m += at_m - from;
            }
            self.done = self.done.merged(self.stretch);
            (self.stretch, self.from_m) = (Spread::default(), Some(at_m));
        }
        self.stretch.push(x);
        self.last_m = at_m;
    }

    /// Where the first flat stretch begins, m, and the length of all of them, m: the finished
    /// stretches, and the last, open one where it spans [`FLAT_LAST_STRETCH_M`] or more (a
    /// channel dead to the record's end is dead to its end).
    pub fn flat_span(&self) -> (Option<f64>, f64) {
        let (mut first, mut total) = (self.first_m, self.total_m);
        if let Some(from) = self.from_m.filter(|&f| self.last_m - f >= FLAT_LAST_STRETCH_M && self.stretch.is_flat()) {
            first.get_or_insert(from);
            total += self.last_m - from;
        }
        (first, total)
    }

    /// The spread of every sample pushed.
    pub fn whole(&self) -> Spread {
        self.done.merged(self.stretch)
    }
}

/// A `channel-flat` note for each channel [left, right] present (Some) and dead.
pub fn flat_notes(spreads: [Option<Spread>; 2], over: &str) -> Vec<Note> {
    Side::BOTH
        .into_iter()
        .zip(spreads)
        .filter_map(|(side, s)| s.filter(Spread::is_flat).map(|s| (side, s)))
        .map(|(side, s)| {
            Note::new(
                NoteCode::ChannelFlat,
                format!(
                    "{side} rail: its ABA is flat over {over} ({:.3} m/s² rms about its mean, under the {FLAT_ABA_RMS_MPS2} m/s² no running wheelset is below): a dead sensor or cable, so that rail cannot be judged",
                    s.rms()
                ),
            )
        })
        .collect()
}

/// A scan's `channel-flat` notes for its channels [left, right] present (Some): a channel
/// flat over the whole record, else over some of its stretches.
pub fn scan_flat_notes(dead: [Option<DeadStretches>; 2]) -> Vec<Note> {
    let mut notes = flat_notes(dead.map(|d| d.map(|d| d.whole())), "the record");
    for (side, d) in Side::BOTH.into_iter().zip(dead) {
        // A channel flat over the whole record has its note already.
        let Some(d) = d.filter(|d| !d.whole().is_flat()) else { continue };
        let (Some(first), total_m) = d.flat_span() else { continue };
        notes.push(Note::new(
            NoteCode::ChannelFlat,
            format!(
                "{side} rail: its ABA is flat over {total_m:.0} m of the record, from {first:.1} m on (under {FLAT_ABA_RMS_MPS2} m/s² rms about its mean over each {FLAT_STRETCH_M} m): a sensor or cable dead there, so no weld on that rail there can be found"
            ),
        ));
    }
    notes
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spread_is_the_rms_about_the_mean_even_far_from_zero() {
        let x: Vec<f64> = (0..10_000).map(|i| 1e6 + if i % 2 == 0 { 0.5 } else { -0.5 }).collect();
        assert!((Spread::of(&x).rms() - 0.5).abs() < 1e-9);
        // Two halves merged are the whole.
        let y: Vec<f64> = (0..1000).map(|i| (i as f64 * 0.37).sin() * 3.0 + if i < 400 { 5.0 } else { -1.0 }).collect();
        let merged = Spread::of(&y[..400]).merged(Spread::of(&y[400..]));
        assert!((merged.rms() - Spread::of(&y).rms()).abs() < 1e-12);
        assert_eq!(Spread::default().merged(Spread::default()), Spread::default());
        assert!(Spread::of(&vec![3.2; 100]).is_flat());
        assert!(!Spread::of(&x).is_flat());
        assert_eq!(Spread::default().rms(), 0.0);
    }

    #[test]
    fn only_a_present_dead_channel_gets_a_note() {
        let dead = Spread::of(&[0.0; 50]);
        let live = Spread::of(&[1.0, -1.0, 2.0]);
        let notes = flat_notes([Some(live), Some(dead)], "the record");
        assert_eq!(notes.len(), 1);
        assert!(notes[0].message.starts_with("right rail"), "{}", notes[0].message);
        assert!(flat_notes([None, Some(live)], "the record").is_empty());
    }

    /// A channel alive for 20 m and dead for the 30 m after: its whole spread is a live one's,
    /// but its stretches after 20 m are flat.
    #[test]
    fn a_channel_dead_part_way_is_flat_over_the_stretches_after() {
        let (mut whole, mut dead) = (Spread::default(), DeadStretches::default());
        for i in 0..5000 {
            let at_m = i as f64 * 0.01;
            let x = if at_m < 20.0 { if i % 2 == 0 { 1.0 } else { -1.0 } } else { 0.0 };
            whole.push(x);
            dead.push(x, at_m);
        }
        assert!(!whole.is_flat());
        assert!((dead.whole().rms() - whole.rms()).abs() < 1e-12);
        // To the record's end: the last, open stretch (45–49.99 m) counts.
        let (first, total) = dead.flat_span();
        assert!((first.unwrap() - 20.0).abs() < 0.02 && (total - 30.0).abs() < 0.1, "{dead:?}");
        let notes = scan_flat_notes([Some(dead), None]);
        assert_eq!(notes.len(), 1);
        assert!(notes[0].message.starts_with("left rail: its ABA is flat over 30 m of the record, from 20.0 m on"), "{}", notes[0].message);
        // Dead over the last 0.5 m only: too short a stretch to tell.
        let mut end = DeadStretches::default();
        for i in 0..1050 {
            end.push(if i < 1000 { if i % 2 == 0 { 1.0 } else { -1.0 } } else { 0.0 }, i as f64 * 0.01);
        }
        assert_eq!(end.flat_span(), (None, 0.0));
    }
}
