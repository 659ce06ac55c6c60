//! The force's spread over systems and rails the calibration does not know.
//!
//! The class relations are solver runs of one vehicle on one clean track; a record comes from
//! some vehicle on some track with rough rail. The spread sweep reads records drawn as
//! `weldcheck generate` draws them (vehicle, track, contact, load, roughness, sensor noise,
//! sample rate, clips: [`weldcheck_detect::synth`]) with the relation of their true class,
//! side and λ, and compares the force read with the solver's. Per speed band, the equal-tailed
//! `level` quantiles of ln(read / solver) bound where the solver's force lay about the force
//! read for that share of the drawn rails: `assess` widens a force's interval to them (taken
//! at each band's middle speed, linear in speed between bands)
//! ([`Spread::error_quantiles`], [`widen`]). Computed once for a record whose static load is
//! stated and once read at the calibration's load (a record without its load).

use serde::{Deserialize, Serialize};

use crate::assessment::rate_covered;
use crate::calibration::{Calibration, Coverage};
use crate::relation::{ClassRelations, SPEED_BANDS_KMH, run_rail};
use weldcheck_detect::{Class, DefectSide};

/// Fewest rails a speed band needs for its own quantile; a band with fewer reads all bands'
/// rails together.
pub const MIN_BAND_RAILS: usize = 30;

/// How the spread sweep's records were drawn.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpreadDefinition {
    /// The draws' seed ([`weldcheck_detect::synth::draw`]) and how many records were drawn
    /// (smooth ones give no rail).
    pub seed: u64,
    pub records: usize,
    /// Vehicle, track and contact drawn too (else the calibration's own system, with the
    /// load, fastener stiffness, welds, rails and sensor drawn).
    pub drawn_systems: bool,
    /// [`weldcheck_detect::synth::DRAWS_VERSION`] of the draws.
    pub draws_version: u32,
}

/// One rail of a drawn record, as the sweep read it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpreadPoint {
    /// The record's index in the draws.
    pub record: u64,
    /// The true class and side (`weldcheck detect`'s names) and this rail, 0 left, 1 right.
    pub class: String,
    pub side: String,
    pub rail: usize,
    /// The weld length the rail is read at, m (the other rail's on a one-sided pair's smooth rail).
    pub wavelength_m: f64,
    pub speed_kmh: f64,
    pub sample_rate_hz: f64,
    /// Whether the record's rails were clean (no roughness, no noise).
    pub clean: bool,
    /// The record's ABA channels (1 or 2).
    pub channels: usize,
    /// The record's static wheel load, kN.
    pub wheel_load_kn: f64,
    /// Max upward ABA over the weld's passage, m/s².
    pub max_up_aba: f64,
    /// The solver's max contact force on this rail over the weld, kN.
    pub max_force_kn: f64,
}

/// The error of the force read, e = ln(read / solver), over a band's rails.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LogError {
    pub rms: f64,
    /// The (1 − level)/2 and (1 + level)/2 quantiles of e: the solver's force lay within
    /// read·exp(−high) … read·exp(−low) for `level` of the rails.
    pub low: f64,
    pub high: f64,
}

/// The factors on the force read between which the solver's force lay for error quantiles
/// (low, high) of ln(read / solver): (exp(−high), exp(−low)).
pub fn factors((low, high): (f64, f64)) -> (f64, f64) {
    ((-high).exp(), (-low).exp())
}

impl LogError {
    /// Its quantiles as [`factors`] on the force read.
    pub fn factors(&self) -> (f64, f64) {
        factors((self.low, self.high))
    }
}

/// One speed band's spread.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpreadBand {
    pub speed_band_kmh: (f64, f64),
    /// Rails read (a band with fewer than [`MIN_BAND_RAILS`] carries every band's rails).
    pub n: usize,
    /// With the record's static load stated.
    pub load_stated: LogError,
    /// Read at the calibration's load.
    pub load_unknown: LogError,
}

/// The spread sweep: its definition, every rail it read, and the bands computed from them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Spread {
    pub definition: SpreadDefinition,
    pub points: Vec<SpreadPoint>,
    pub bands: Vec<SpreadBand>,
}

/// The force a point's rail reads at the calibration's load, kN, and its static load less
/// the calibration's (what `assess` adds when the load is stated); None where `assess` would
/// not read it (a sample rate or a channel count outside `cov`, the calibration's coverage, as
/// [`crate::assessment::outside_coverage`] judges) or no relation reads it.
fn read_point(p: &SpreadPoint, calibration_load_kn: f64, cov: &Coverage, rels: &ClassRelations) -> Option<(f64, f64)> {
    if p.channels < cov.channels || !rate_covered(p.sample_rate_hz, &cov.sample_rates_hz) {
        return None;
    }
    let class = Class::parse(&p.class)?;
    let side = DefectSide::parse(&p.side)?;
    let rail = run_rail(class, side, p.rail);
    let force = rels.force_kn(class.as_str(), rail, p.wavelength_m, p.sample_rate_hz, p.max_up_aba, p.speed_kmh)?;
    Some((force, p.wheel_load_kn - calibration_load_kn))
}

/// The `level` quantile of `v` (sorted in place; linear between order statistics); NaN when
/// `v` is empty.
pub fn quantile(v: &mut [f64], level: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let h = level * (v.len() - 1) as f64;
    let (i, t) = (h.floor() as usize, h.fract());
    if i + 1 < v.len() { v[i] + t * (v[i + 1] - v[i]) } else { v[i] }
}

/// The bands of `points` read with `cal`'s class relations at its confidence level (none
/// without a class sweep).
pub fn spread_bands(points: &[SpreadPoint], cal: &Calibration) -> Vec<SpreadBand> {
    let Some(rels) = cal.class_relations() else { return vec![] };
    let (level, cov, load_kn) = (cal.level, cal.coverage(), cal.wheel_load_kn(1.0));
    let read: Vec<(&SpreadPoint, f64, f64)> = points.iter().filter_map(|p| read_point(p, load_kn, &cov, &rels).map(|(f, shift)| (p, f, shift))).collect();
    // ln(read / solver) per rail with a positive finite force read, at the speed of its record.
    let errors = |stated: bool| -> Vec<(f64, f64)> {
        read.iter()
            .map(|(p, f, shift)| (p, f + if stated { *shift } else { 0.0 }))
            .filter(|(_, f)| f.is_finite() && *f > 0.0)
            .map(|(p, f)| (p.speed_kmh, (f / p.max_force_kn).ln()))
            .collect()
    };
    let (stated, unknown) = (errors(true), errors(false));
    let stats = |e: &[(f64, f64)], (lo, hi): (f64, f64)| {
        let in_band: Vec<f64> = e.iter().filter(|(v, _)| *v >= lo && *v <= hi).map(|x| x.1).collect();
        let mut pick = if in_band.len() >= MIN_BAND_RAILS { in_band } else { e.iter().map(|x| x.1).collect() };
        if pick.is_empty() {
            return (0, LogError { rms: f64::NAN, low: f64::NAN, high: f64::NAN });
        }
        let rms = (pick.iter().map(|x| x * x).sum::<f64>() / pick.len() as f64).sqrt();
        let (low, high) = (quantile(&mut pick, 0.5 * (1.0 - level)), quantile(&mut pick, 0.5 * (1.0 + level)));
        (pick.len(), LogError { rms, low, high })
    };
    SPEED_BANDS_KMH
        .iter()
        .map(|&band| {
            let (n, load_stated) = stats(&stated, band);
            let (_, load_unknown) = stats(&unknown, band);
            SpreadBand { speed_band_kmh: band, n, load_stated, load_unknown }
        })
        .collect()
}

impl Spread {
    /// The error quantiles (low, high) of ln(read / solver) at speed v, with the record's load
    /// stated or not: each band's taken at its middle speed and linear in speed between
    /// neighbouring bands' (held beyond the first and last), so the interval does not jump
    /// at a band's edge.
    pub fn error_quantiles(&self, speed_kmh: f64, load_stated: bool) -> Option<(f64, f64)> {
        let nodes: Vec<(f64, f64, f64)> = self
            .bands
            .iter()
            .map(|b| {
                let e = if load_stated { &b.load_stated } else { &b.load_unknown };
                (0.5 * (b.speed_band_kmh.0 + b.speed_band_kmh.1), e.low, e.high)
            })
            .filter(|n| n.1.is_finite() && n.2.is_finite())
            .collect();
        let (first, last) = (nodes.first()?, nodes.last()?);
        if speed_kmh <= first.0 {
            return Some((first.1, first.2));
        }
        if speed_kmh >= last.0 {
            return Some((last.1, last.2));
        }
        let k = nodes.windows(2).position(|w| speed_kmh <= w[1].0)?;
        let (a, b) = (nodes[k], nodes[k + 1]);
        let t = (speed_kmh - a.0) / (b.0 - a.0);
        Some((a.1 + t * (b.1 - a.1), a.2 + t * (b.2 - a.2)))
    }
}

/// A force interval (kN) widened to hold where the spread puts the solver's force,
/// read·exp(−high) … read·exp(−low); the lower end not below 0.
pub fn widen(force_kn: f64, (lo, hi): (f64, f64), (low, high): (f64, f64)) -> (f64, f64) {
    let (below, above) = factors((low, high));
    ((lo.min(force_kn * below)).max(0.0), hi.max(force_kn * above))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantile_interpolates_between_order_statistics() {
        let mut v = vec![4.0, 1.0, 3.0, 2.0, 5.0];
        assert_eq!(quantile(&mut v, 0.5), 3.0);
        assert_eq!(quantile(&mut v, 1.0), 5.0);
        assert_eq!(quantile(&mut v, 0.0), 1.0);
        assert!((quantile(&mut v, 0.95) - 4.8).abs() < 1e-12);
        assert!(quantile(&mut [], 0.5).is_nan());
    }

    #[test]
    fn widen_keeps_a_wider_interval_and_reaches_the_spread_otherwise() {
        // Reads 20 % high to 10 % low: the solver's force lies in read/1.2 … read·1.1.
        let (low, high) = ((0.9f64).ln(), (1.2f64).ln());
        let (lo, hi) = widen(100.0, (95.0, 105.0), (low, high));
        assert!((lo - 100.0 / 1.2).abs() < 1e-9 && (hi - 100.0 / 0.9).abs() < 1e-9);
        assert_eq!(widen(100.0, (50.0, 150.0), (low, high)), (50.0, 150.0));
        assert_eq!(widen(100.0, (0.0, 105.0), (-5.0, 5.0)).0, 0.0);
    }

    fn band(lo: f64, hi: f64, q: f64) -> SpreadBand {
        let e = |k: f64| LogError { rms: k * q, low: -k * q, high: 2.0 * k * q };
        SpreadBand { speed_band_kmh: (lo, hi), n: 40, load_stated: e(1.0), load_unknown: e(2.0) }
    }

    #[test]
    fn error_quantiles_are_linear_between_the_bands_middles() {
        let def = SpreadDefinition { seed: 1, records: 10, drawn_systems: true, draws_version: 3 };
        let s = Spread { definition: def, points: vec![], bands: vec![band(60.0, 160.0, 0.1), band(160.0, 300.0, 0.2), band(300.0, 450.0, 0.3)] };
        // Middles 110, 230, 375 km/h; held outside them.
        assert_eq!(s.error_quantiles(100.0, true), Some((-0.1, 0.2)));
        assert_eq!(s.error_quantiles(30.0, true), Some((-0.1, 0.2)));
        assert_eq!(s.error_quantiles(500.0, true), Some((-0.3, 0.6)));
        assert_eq!(s.error_quantiles(230.0, false), Some((-0.4, 0.8)));
        let (low, high) = s.error_quantiles(170.0, true).unwrap();
        assert!((low + 0.15).abs() < 1e-12 && (high - 0.3).abs() < 1e-12, "{low} {high}");
        // No jump at a band's edge.
        let (a, b) = (s.error_quantiles(299.9, true).unwrap(), s.error_quantiles(300.1, true).unwrap());
        assert!((a.0 - b.0).abs() < 1e-3 && (a.1 - b.1).abs() < 1e-3, "{a:?} {b:?}");
    }
}
