//! A dead ABA channel: one whose samples stay within a hair of a constant (a sensor or cable
//! gone, an input left open). Its rail cannot be judged, and a weld-free answer on it clears
//! nothing.

use weldcheck_record::Side;

use crate::note::{Note, NoteCode};

/// The ABA spread (rms about the mean, m/s²) below which a channel is dead. A running wheelset
/// is never this quiet: the quietest record the solver makes, a clean smooth rail at 60 km/h
/// (no roughness, no sensor noise: only the sleepers' passing), spreads by 0.23 m/s², and the
/// recording chain's own noise is 0.35 m/s² (`synth::NOISE_RMS_RANGE_MPS2`); an open 24-bit input
/// behind a 10 mV/g sensor reads about 10⁻³ m/s² (1 µV).
pub const FLAT_ABA_RMS_MPS2: f64 = 0.02;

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

    /// Rms about the mean, m/s² (0 for no sample).
    pub fn rms(&self) -> f64 {
        if self.n == 0 { 0.0 } else { (self.m2 / self.n as f64).max(0.0).sqrt() }
    }

    /// Whether the channel is dead ([`FLAT_ABA_RMS_MPS2`]).
    pub fn is_flat(&self) -> bool {
        self.rms() < FLAT_ABA_RMS_MPS2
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spread_is_the_rms_about_the_mean_even_far_from_zero() {
        let x: Vec<f64> = (0..10_000).map(|i| 1e6 + if i % 2 == 0 { 0.5 } else { -0.5 }).collect();
        assert!((Spread::of(&x).rms() - 0.5).abs() < 1e-9);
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
}
