//! The feature vector as named groups: each group is a struct whose fields are its features,
//! declared once with [`feature_group!`], so a feature's name, its place in the vector and
//! its value come from one definition. Adding a feature is one field in its group (and the
//! value in the group's constructor, which the compiler asks for); a change of meaning bumps
//! [`super::SCHEMA_VERSION`].
//!
//! Vector order: per side (`left.`, then `right.`) the window's peak, spectral, excursion and
//! motion groups, the box path's, and the matched filters' ([`super::matched::MatchedSide`]);
//! then the cross-side group (`cross.`); then the global group (no prefix).

use super::cross::Cross;
use super::excursion::{Excursion, Motion};
use super::matched::{Matched, MatchedSide};
use super::peak::Peaks;
use super::spectral::Spectrum;
use super::wheel_path::PathShape;

/// A group of features: a struct of `f64` fields that can be walked in declaration order.
pub trait FeatureGroup {
    /// Calls `f` with each feature's name and value, in declaration (schema) order.
    fn for_each_mut(&mut self, f: &mut dyn FnMut(&'static str, &mut f64));

    /// The group's values in declaration order.
    fn values(&self) -> Vec<f64>
    where
        Self: Copy,
    {
        let mut copy = *self;
        let mut values = Vec::new();
        copy.for_each_mut(&mut |_, v| values.push(*v));
        values
    }
}

/// Declares a group of features: a `Copy` struct of `f64` fields with an all-missing `NAN`
/// constant and a [`FeatureGroup`] walk. Each field's feature name is the field's own, or the
/// string after `=` where the name is not an identifier. Names and values are paired by the
/// one field list, so they cannot drift apart.
macro_rules! feature_group {
    (
        $(#[$meta:meta])*
        pub struct $group:ident {
            $( $(#[$fmeta:meta])* $field:ident $(= $name:literal)? ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct $group {
            $( $(#[$fmeta])* pub $field: f64, )+
        }

        impl $group {
            /// Every feature of the group missing.
            pub const NAN: $group = $group { $( $field: f64::NAN ),+ };
        }

        impl $crate::features::vector::FeatureGroup for $group {
            fn for_each_mut(&mut self, f: &mut dyn FnMut(&'static str, &mut f64)) {
                $( f(feature_group!(@name $field $($name)?), &mut self.$field); )+
            }
        }
    };
    (@name $field:ident) => { stringify!($field) };
    (@name $field:ident $name:literal) => { $name };
}

/// Sign of a value; NaN for zero or NaN.
fn sign(v: f64) -> f64 {
    if v.is_finite() && v != 0.0 { v.signum() } else { f64::NAN }
}

/// ln(|a| / |b|); NaN where either is zero.
fn log_ratio(a: f64, b: f64) -> f64 {
    if a != 0.0 && b != 0.0 { (a.abs() / b.abs()).ln() } else { f64::NAN }
}

feature_group! {
    /// How hard the wheel was thrown and how impulsive the window is ([`super::peak`]);
    /// amplitudes scaled to [`super::REFERENCE_SPEED_KMH`].
    pub struct PeakFeatures {
        /// Largest upward ABA, m/s².
        max_up_n,
        /// Largest downward ABA as a positive magnitude, m/s².
        max_down_n,
        /// Peak to peak, m/s².
        p2p_n,
        /// RMS, m/s².
        rms_n,
        /// Largest |ABA| over the RMS.
        crest,
        /// Fourth standardised moment.
        kurtosis,
        /// (up − down)/peak-to-peak: +1 all upward, −1 all downward (unscaled).
        asymmetry,
    }
}

impl PeakFeatures {
    /// From the window's peaks; `scale` is reference speed over the record's (NaN: unknown).
    pub fn new(p: &Peaks, scale: f64) -> PeakFeatures {
        PeakFeatures {
            max_up_n: p.max_up * scale,
            max_down_n: p.max_down * scale,
            p2p_n: p.peak_to_peak * scale,
            rms_n: p.rms * scale,
            crest: p.crest,
            kurtosis: p.kurtosis,
            asymmetry: (p.max_up - p.max_down) / p.peak_to_peak.max(1e-12),
        }
    }
}

feature_group! {
    /// Where the window's energy lies ([`super::spectral`], [`super::stft`]).
    pub struct SpectralFeatures {
        /// Energy fractions of the bands of [`super::spectral::BANDS_HZ`].
        band_50_250,
        band_250_900,
        band_900_2000,
        band_2000_5000,
        /// ln of the 250–900 Hz fraction over the 900–2000 Hz one.
        log_band_600_1500,
        /// Frequency of the largest power, Hz.
        dominant_hz,
        /// Time of the largest 900 Hz–5 kHz energy after the impact onset, ms.
        high_band_peak_ms,
    }
}

impl SpectralFeatures {
    pub fn new(s: &Spectrum, high_band_peak_ms: f64) -> SpectralFeatures {
        SpectralFeatures {
            band_50_250: s.band_fraction[0],
            band_250_900: s.band_fraction[1],
            band_900_2000: s.band_fraction[2],
            band_2000_5000: s.band_fraction[3],
            log_band_600_1500: ((s.band_fraction[1] + 1e-9) / (s.band_fraction[2] + 1e-9)).ln(),
            dominant_hz: s.dominant_hz,
            high_band_peak_ms,
        }
    }
}

feature_group! {
    /// The sign and order of the first large excursions ([`super::excursion`]).
    pub struct ExcursionFeatures {
        /// +1 first large excursion upward, −1 downward.
        first_sign,
        /// First large upward to first large downward excursion, ms.
        up_to_down_ms,
        /// Signed extremes of the first lobe and the one after it, m/s² (scaled).
        first_peak_n,
        second_peak_n,
        /// Second lobe's extreme over the first's.
        lobe_ratio,
        /// Width of the first lobe, ms, and as track length, m.
        first_lobe_ms,
        first_lobe_m,
        /// Start of the first lobe to its extreme, ms.
        rise_ms,
        /// The side's onset relative to the impact, ms.
        onset_ms,
    }
}

impl ExcursionFeatures {
    /// `scale` as for [`PeakFeatures::new`]; `onset_ms` the side's onset from the impact;
    /// `metres_per_ms` the track the train covers in 1 ms (NaN: speed unknown).
    pub fn new(e: &Excursion, scale: f64, onset_ms: f64, metres_per_ms: f64) -> ExcursionFeatures {
        ExcursionFeatures {
            first_sign: e.first_sign,
            up_to_down_ms: e.up_to_down_ms,
            first_peak_n: e.first_peak * scale,
            second_peak_n: e.second_peak * scale,
            lobe_ratio: e.second_peak / e.first_peak,
            first_lobe_ms: e.first_lobe_ms,
            first_lobe_m: e.first_lobe_ms * metres_per_ms,
            rise_ms: e.rise_ms,
            onset_ms,
        }
    }
}

feature_group! {
    /// The wheel's motion over the weld: the ABA integrated twice ([`super::excursion::motion`]).
    pub struct MotionFeatures {
        /// Largest upward and downward displacement, µm.
        disp_up_um,
        disp_down_um,
        /// (up − down)/(up + down).
        disp_asymmetry,
        /// Sign of the first large displacement and velocity excursions.
        disp_first_sign,
        vel_first_sign,
    }
}

impl MotionFeatures {
    pub fn new(m: &Motion) -> MotionFeatures {
        MotionFeatures {
            disp_up_um: m.disp_up_um,
            disp_down_um: m.disp_down_um,
            disp_asymmetry: (m.disp_up_um - m.disp_down_um) / (m.disp_up_um + m.disp_down_um).max(1e-12),
            disp_first_sign: m.disp_first_sign,
            vel_first_sign: m.vel_first_sign,
        }
    }
}

feature_group! {
    /// The axle box's vertical path around its event ([`super::wheel_path::PathShape`]).
    pub struct PathFeatures {
        /// Highest and lowest (positive) point, µm.
        path_up_um,
        path_down_um,
        /// (up − down)/(up + down).
        path_asymmetry,
        /// The larger excursion, signed, µm.
        path_main_um,
        /// log10 of |main| over the path's robust level.
        path_log_snr,
        /// Width of the main excursion at half its height, m.
        path_width_m,
        /// Main excursion's position from the event, m.
        path_offset_m,
        /// Lowest point's position less the highest's, m.
        path_order_m,
        /// The path over the larger of up and down at −0.20 … +0.20 m from the event
        /// ([`super::wheel_path::PROFILE_STEP_M`] apart).
        path_at_m0_20 = "path_at_m0.20",
        path_at_m0_15 = "path_at_m0.15",
        path_at_m0_10 = "path_at_m0.10",
        path_at_m0_05 = "path_at_m0.05",
        path_at_0_00 = "path_at_0.00",
        path_at_p0_05 = "path_at_p0.05",
        path_at_p0_10 = "path_at_p0.10",
        path_at_p0_15 = "path_at_p0.15",
        path_at_p0_20 = "path_at_p0.20",
    }
}

impl PathFeatures {
    pub fn new(s: &PathShape) -> PathFeatures {
        // One name per profile point: this pattern stops compiling if their number changes.
        let [m20, m15, m10, m05, at0, p05, p10, p15, p20] = s.profile;
        PathFeatures {
            path_up_um: s.up_um,
            path_down_um: s.down_um,
            path_asymmetry: s.asymmetry,
            path_main_um: s.main_um,
            path_log_snr: s.log_snr,
            path_width_m: s.width_m,
            path_offset_m: s.offset_m,
            path_order_m: s.order_m,
            path_at_m0_20: m20,
            path_at_m0_15: m15,
            path_at_m0_10: m10,
            path_at_m0_05: m05,
            path_at_0_00: at0,
            path_at_p0_05: p05,
            path_at_p0_10: p10,
            path_at_p0_15: p15,
            path_at_p0_20: p20,
        }
    }
}

feature_group! {
    /// How the two sides compare ([`super::cross`]); left over right where a ratio.
    pub struct CrossFeatures {
        /// ln(peak-to-peak left / right).
        log_amplitude_ratio,
        /// Lag of the right window behind the left, ms.
        lag_ms,
        /// Correlation at zero lag, and the largest over the lags.
        correlation,
        max_xcorr,
        /// Right onset less left onset, ms.
        onset_lead_ms,
        /// Product of the sides' first-lobe signs.
        first_sign_product,
        /// ln |left first peak / right first peak|.
        log_first_peak_ratio,
        /// ln |left / right| of the paths' main excursions, and the product of their signs.
        path_log_ratio,
        path_sign_product,
        /// Correlation of the two paths around the event.
        path_correlation,
    }
}

/// Cross-side features that change sign when left and right swap (the rest of the cross-side
/// and global features are symmetric; per-side features swap).
pub const ANTISYMMETRIC: [&str; 5] = [
    "cross.log_amplitude_ratio",
    "cross.lag_ms",
    "cross.onset_lead_ms",
    "cross.log_first_peak_ratio",
    "cross.path_log_ratio",
];

impl CrossFeatures {
    /// From the windows' comparison `c`, each side's onset (ms from the impact) and first
    /// peak, the paths' shapes and the paths' correlation.
    pub fn new(c: &Cross, onset_ms: [f64; 2], first_peak: [f64; 2], path: [&PathShape; 2], path_correlation: f64) -> CrossFeatures {
        CrossFeatures {
            log_amplitude_ratio: c.log_amplitude_ratio,
            lag_ms: c.lag_ms,
            correlation: c.correlation,
            max_xcorr: c.max_xcorr,
            onset_lead_ms: onset_ms[1] - onset_ms[0],
            first_sign_product: sign(first_peak[0]) * sign(first_peak[1]),
            log_first_peak_ratio: log_ratio(first_peak[0], first_peak[1]),
            path_log_ratio: log_ratio(path[0].main_um, path[1].main_um),
            path_sign_product: sign(path[0].main_um) * sign(path[1].main_um),
            path_correlation,
        }
    }
}

feature_group! {
    /// Features of the whole record.
    pub struct GlobalFeatures {
        /// log10 of the impact's score.
        log10_score,
        /// Train speed, km/h.
        speed_kmh,
        /// The paths' event from the impact, m.
        path_from_impact_m,
        /// The matched filters' strongest response from the impact, m ([`Matched`]).
        mf_from_impact_m,
    }
}

/// One side's features.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SideFeatures {
    pub peak: PeakFeatures,
    pub spectral: SpectralFeatures,
    pub excursion: ExcursionFeatures,
    pub motion: MotionFeatures,
    pub path: PathFeatures,
    pub matched: MatchedSide,
}

impl SideFeatures {
    /// Every feature of the side missing (a side without a channel).
    pub const NAN: SideFeatures = SideFeatures {
        peak: PeakFeatures::NAN,
        spectral: SpectralFeatures::NAN,
        excursion: ExcursionFeatures::NAN,
        motion: MotionFeatures::NAN,
        path: PathFeatures::NAN,
        matched: MatchedSide::NAN,
    };

    /// The side's groups in schema order (the one place that order is written; the pattern
    /// names every field, so a group added to the struct must be placed here too).
    #[deny(unused_variables)]
    fn groups(&mut self) -> [&mut dyn FeatureGroup; 6] {
        let SideFeatures { peak, spectral, excursion, motion, path, matched } = self;
        [peak, spectral, excursion, motion, path, matched]
    }
}

/// A record's features, by group: [`FeatureVector::values`] flattens them in schema order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FeatureVector {
    /// [left, right].
    pub side: [SideFeatures; 2],
    pub cross: CrossFeatures,
    pub global: GlobalFeatures,
}

/// The sides' name prefixes, in vector order.
const SIDE_PREFIXES: [&str; 2] = ["left.", "right."];

impl FeatureVector {
    /// Every feature missing.
    pub const NAN: FeatureVector =
        FeatureVector { side: [SideFeatures::NAN; 2], cross: CrossFeatures::NAN, global: GlobalFeatures::NAN };

    /// Calls `f` with each feature's name prefix, name and value, in schema order.
    #[deny(unused_variables)]
    pub fn for_each_mut(&mut self, f: &mut dyn FnMut(&'static str, &'static str, &mut f64)) {
        let FeatureVector { side, cross, global } = self;
        for (prefix, s) in SIDE_PREFIXES.into_iter().zip(side.iter_mut()) {
            for g in s.groups() {
                g.for_each_mut(&mut |name, v| f(prefix, name, v));
            }
        }
        cross.for_each_mut(&mut |name, v| f("cross.", name, v));
        global.for_each_mut(&mut |name, v| f("", name, v));
    }

    /// The features' full names (`left.p2p_n`, `cross.lag_ms`, `speed_kmh`), in schema order.
    pub fn names() -> Vec<String> {
        let mut names = Vec::new();
        let mut v = FeatureVector::NAN;
        v.for_each_mut(&mut |prefix, name, _| names.push(format!("{prefix}{name}")));
        names
    }

    /// The values in [`FeatureVector::names`] order; NaN where missing.
    pub fn values(&self) -> Vec<f64> {
        let mut values = Vec::new();
        let mut copy = *self;
        copy.for_each_mut(&mut |_, _, v| values.push(*v));
        values
    }

    /// The inverse of [`FeatureVector::values`]; None when `values` is not a vector's length.
    pub fn from_values(values: &[f64]) -> Option<FeatureVector> {
        let mut v = FeatureVector::NAN;
        let mut it = values.iter();
        let mut short = false;
        v.for_each_mut(&mut |_, _, x| match it.next() {
            Some(y) => *x = *y,
            None => short = true,
        });
        (!short && it.next().is_none()).then_some(v)
    }

    /// Puts in the matched filters' features.
    pub fn set_matched(&mut self, m: &Matched) {
        for (s, ms) in self.side.iter_mut().zip(&m.side) {
            s.matched = *ms;
        }
        self.global.mf_from_impact_m = m.from_impact_m;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_round_trip_and_names_pair_with_fields() {
        let mut v = FeatureVector::NAN;
        let mut k = 0.0;
        v.for_each_mut(&mut |_, _, x| {
            *x = k;
            k += 1.0;
        });
        let values = v.values();
        assert_eq!(values.len(), FeatureVector::names().len());
        assert_eq!(FeatureVector::from_values(&values), Some(v));
        assert_eq!(FeatureVector::from_values(&values[1..]), None);
        assert_eq!(FeatureVector::from_values(&[values.clone(), vec![0.0]].concat()), None);
        let at = |name: &str| values[FeatureVector::names().iter().position(|n| n == name).unwrap()];
        assert_eq!(at("right.path_at_p0.20"), v.side[1].path.path_at_p0_20);
        assert_eq!(at("left.mf_level_mps2"), v.side[0].matched.mf_level_mps2);
        assert_eq!(at("cross.path_correlation"), v.cross.path_correlation);
        assert_eq!(at("mf_from_impact_m"), v.global.mf_from_impact_m);
    }

    #[test]
    fn antisymmetric_features_are_cross_side_features() {
        let names = FeatureVector::names();
        for n in ANTISYMMETRIC {
            assert!(n.starts_with("cross.") && names.iter().any(|m| m == n), "{n}");
        }
    }
}
