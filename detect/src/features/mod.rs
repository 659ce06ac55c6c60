//! The feature vector of one record: what the classifier and the δ estimator see.
//!
//! Features are cut from the window of the record's strongest impact (or, in a record without
//! one, its loudest moment), from the 30 Hz high-passed ABA of each side. Amplitudes are scaled
//! to 300 km/h by speed (ABA grows about linearly with speed over a weld, physics.md) so one
//! model covers the speed range. The `path_*` features read the axle boxes' vertical path
//! instead (the ABA integrated twice, [`wheel_path`]) over ±0.4 m of track around where the
//! paths move most: a weld too low in slope to stand out of the ABA's roughness floor still
//! shows there as a bump or dip. The `mf_*` features are the outputs of matched filters learned
//! from the solver ([`matched`], stored in the model): the whole response of both boxes to a weld
//! of each sign, length band and speed band, read against the background's covariance over
//! ±1.5 m of track around the impact; they find welds that neither the ABA nor the path show
//! above their floors. A feature that cannot be measured (a side without a channel,
//! a band above Nyquist, an unknown speed) is NaN: the model imputes it and the caller reports
//! it as missing.
//!
//! The vector's names, order and values come from its groups' definitions ([`vector`]).

#[macro_use]
pub mod vector;
pub mod cross;
pub mod excursion;
pub mod matched;
pub mod peak;
pub mod spectral;
pub mod stft;
pub mod wheel_path;

use weldcheck_record::{Record, Side};

use crate::error::DetectError;
use crate::note::{Note, NoteCode};
use crate::impact::{Impact, ImpactOptions, strongest_or_loudest_envelope, window_range};
pub use vector::{ANTISYMMETRIC, FeatureVector};
use vector::{CrossFeatures, ExcursionFeatures, GlobalFeatures, MotionFeatures, PathFeatures, PeakFeatures, SideFeatures, SpectralFeatures};

/// Version of the feature schema: bump when a feature's meaning changes.
pub const SCHEMA_VERSION: u32 = 5;

/// The features' window around the impact onset, ms before and after.
pub const FEATURE_WINDOW_MS: (f64, f64) = (1.5, 8.0);

/// Reference speed for amplitude scaling, km/h.
pub const REFERENCE_SPEED_KMH: f64 = 300.0;

/// The names of the features, in vector order ([`FeatureVector::names`]: per side the
/// window's, the path's and the matched filters'; cross-side; global).
pub fn feature_names() -> Vec<String> {
    static NAMES: std::sync::OnceLock<Vec<String>> = std::sync::OnceLock::new();
    NAMES.get_or_init(FeatureVector::names).clone()
}

/// Puts the matched filters' features into a vector in [`feature_names`] order.
///
/// # Panics
/// When `values` is not a feature vector's length (not made by [`extract`]).
pub fn set_matched(values: &mut [f64], m: &matched::Matched) {
    let mut v = FeatureVector::from_values(values)
        .unwrap_or_else(|| panic!("a feature vector has {} values, the schema {}", values.len(), feature_names().len()));
    v.set_matched(m);
    values.copy_from_slice(&v.values());
}

/// What the matched filters read from a record: its track-grid trace, the speed and the
/// impact's track position (m from the first sample). None without ABA or a speed.
pub fn matched_input(record: &Record, features: &Features) -> Option<(matched::Trace, f64, f64)> {
    let speed = record.known_speed_kmh()?;
    let impact_m = (features.impact.time_s - record.time_s[0]) * speed / 3.6;
    let tr = matched::trace(record, Some(speed), Some(impact_m))?;
    Some((tr, speed, impact_m))
}

/// The features of one record, with the impact they were cut around.
#[derive(Clone, Debug)]
pub struct Features {
    /// Values in [`feature_names`] order; NaN where missing.
    pub values: Vec<f64>,
    /// The impact (or loudest moment) the window is cut around.
    pub impact: Impact,
    /// False when no impact passed the threshold and the loudest moment was used.
    pub impact_found: bool,
    /// Plain-language notes on what could not be measured.
    pub notes: Vec<Note>,
    /// The sides whose ABA the record has ([left, right]): a side without one has no features
    /// and no weld height can be said for it.
    pub channels: [bool; 2],
    /// Where each side's matched filters of each sign respond most (`[side][0 convex, 1
    /// concave]`; NaN without the filters): where they place a weld of that side and sign.
    pub matched_peaks: [[matched::ScanPeak; 2]; 2],
}

impl Features {
    /// Names of the features that were measured (not NaN).
    pub fn used(&self) -> Vec<String> {
        feature_names().into_iter().zip(&self.values).filter(|(_, v)| v.is_finite()).map(|(n, _)| n).collect()
    }

    /// Names of the features that were missing (NaN).
    pub fn missing(&self) -> Vec<String> {
        feature_names().into_iter().zip(&self.values).filter(|(_, v)| !v.is_finite()).map(|(n, _)| n).collect()
    }
}

/// Extracts the feature vector of a record, the matched filters' features with `bank` (the
/// model's; NaN without one, where the record has no speed, or where the bank has no filters
/// for its channels and speed).
///
/// # Errors
/// What [`crate::find_impacts`] refuses (no ABA, too short, non-finite values, bad options).
pub fn extract_with(record: &Record, opts: &ImpactOptions, bank: Option<&matched::FilterBank>) -> Result<Features, DetectError> {
    extract_near(record, opts, bank, None)
}

/// [`extract_with`], cut around the impact whose onset lies in `near` (`[start_s, end_s]`),
/// or the loudest moment there when none passes the record's test: a scanned event's own.
///
/// # Errors
/// As [`extract_with`].
pub fn extract_near(record: &Record, opts: &ImpactOptions, bank: Option<&matched::FilterBank>, near: Option<(f64, f64)>) -> Result<Features, DetectError> {
    let mut f = extract_cut(record, opts, near)?;
    if let Some(bank) = bank {
        match matched_input(record, &f).and_then(|(tr, speed, impact_m)| bank.features(&tr, speed, impact_m)) {
            Some(m) => {
                set_matched(&mut f.values, &m);
                f.matched_peaks = m.strongest;
            }
            None => f.notes.push(Note::new(
                NoteCode::MatchedFiltersMissing,
                "matched filters: need a speed, 1.2 m of track, filters for the record's channels and a live ABA on each (a flat one has no level); missing",
            )),
        }
    }
    Ok(f)
}

/// Extracts the feature vector of a record without the matched filters (their features NaN;
/// [`extract_with`] fills them).
///
/// # Errors
/// What [`crate::find_impacts`] refuses (no ABA, too short, non-finite values, bad options).
pub fn extract(record: &Record, opts: &ImpactOptions) -> Result<Features, DetectError> {
    extract_cut(record, opts, None)
}

fn extract_cut(record: &Record, opts: &ImpactOptions, near: Option<(f64, f64)>) -> Result<Features, DetectError> {
    let (impact, impact_found, en) = strongest_or_loudest_envelope(record, opts, near)?;
    let fs = record.sample_rate_hz();
    // The features' own window: from FEATURE_WINDOW_MS.0 before the onset (little of the
    // roughness ringing before the weld) to FEATURE_WINDOW_MS.1 after it.
    let (lo, hi) = window_range(record, impact.time_s - FEATURE_WINDOW_MS.0 * 1e-3, impact.time_s + FEATURE_WINDOW_MS.1 * 1e-3);
    let mut notes = Vec::new();
    let speed = record.known_speed_kmh();
    let scale = match speed {
        Some(v) => REFERENCE_SPEED_KMH / v,
        None => {
            notes.push(Note::new(NoteCode::AmplitudeUnscaled, "speed unknown: amplitude features not scaled, treated as missing"));
            f64::NAN
        }
    };
    if 0.5 * fs < spectral::BANDS_HZ[3].1 {
        let lost: Vec<String> = spectral::BANDS_HZ
            .iter()
            .filter(|b| b.1 > 0.5 * fs)
            .map(|b| format!("{}–{} Hz", b.0, b.1))
            .collect();
        notes.push(Note::new(NoteCode::BandsAboveNyquist, format!("sample rate {:.0} Hz: band(s) {} reach above its Nyquist frequency ({:.0} Hz), so their features are missing", fs, lost.join(", "), 0.5 * fs)));
    }
    // The boxes' paths and the stretch of track where they move most: near the impact when
    // one was found, anywhere in the record when not (a low weld slope hides below the ABA
    // envelope's floor but not below the path's).
    // With an impact, the paths of the track around it only (`matched::SEGMENT_M` either side:
    // a whole training record, a few metres of a long one).
    let samples_per_m = fs / (speed.unwrap_or(wheel_path::FALLBACK_SPEED_KMH) / 3.6);
    let metres_per_sample = if speed.is_some() { 1.0 / samples_per_m } else { f64::NAN };
    let impact_at = record.time_s.partition_point(|&t| t < impact.time_s).min(record.len() - 1);
    let (seg_lo, seg_hi) = if impact_found {
        let r = (matched::SEGMENT_M * samples_per_m).ceil() as usize;
        (impact_at.saturating_sub(r), (impact_at + r + 1).min(record.len()))
    } else {
        (0, record.len())
    };
    // A record spanning less track than the paths need (a triggered clip) has none.
    let track_m = (seg_hi - seg_lo).saturating_sub(1) as f64 / samples_per_m;
    let paths = if track_m >= wheel_path::PATH_MIN_TRACK_M {
        wheel_path::box_paths(Side::BOTH.map(|side| record.aba(side).map(|a| &a[seg_lo..seg_hi])), fs, speed)
    } else {
        notes.push(Note::new(
            NoteCode::RecordShort,
            format!("record spans {track_m:.2} m of track: path features need {} m; missing", wheel_path::PATH_MIN_TRACK_M),
        ));
        [None, None]
    };
    // Indices below are into the segment.
    let n = seg_hi - seg_lo;
    let impact_idx = impact_at - seg_lo;
    let reach = (wheel_path::PATH_WINDOW_M * samples_per_m).round() as usize;
    let (search_lo, search_hi) =
        if impact_found { (impact_idx.saturating_sub(reach), (impact_idx + reach).min(n)) } else { (0, n) };
    let edge = (wheel_path::PATH_EDGE_M * samples_per_m).round() as usize;
    let event = wheel_path::path_event([paths[0].as_deref(), paths[1].as_deref()], search_lo, search_hi, edge)
        .unwrap_or(impact_idx);
    let (plo, phi) = (event.saturating_sub(reach), (event + reach + 1).min(n));
    let path_shape = paths.each_ref().map(|p| {
        p.as_ref().map_or(wheel_path::PathShape::NAN, |p| wheel_path::shape(p, plo, phi, event, metres_per_sample, samples_per_m))
    });
    let mut side = [SideFeatures::NAN; 2];
    let mut onset_ms = [f64::NAN; 2];
    let mut first = [f64::NAN; 2];
    let mut p2p = [f64::NAN; 2];
    let metres_per_ms = speed.map_or(f64::NAN, |v| v / 3.6 * 1e-3);
    for (k, name) in Side::BOTH.into_iter().enumerate() {
        let Some(h) = &en.hp[k] else {
            notes.push(Note::new(NoteCode::ChannelMissing, format!("no {name} channel: {name} and cross-side features missing; the class is the other rail's alone, the {name} rail is not judged")));
            continue;
        };
        let w = &h.window(lo, hi)[..];
        let p = peak::peaks(w);
        p2p[k] = p.peak_to_peak;
        let e = excursion::excursion(w, fs, 0.3);
        onset_ms[k] = e.onset.map_or(f64::NAN, |i| (record.time_s[lo + i] - impact.time_s) * 1e3);
        first[k] = e.first_peak;
        // The wheel's motion over the weld: from 1 ms before the onset to 5 ms after.
        let (mlo, mhi) = window_range(record, impact.time_s - 1e-3, impact.time_s + 5e-3);
        let t_hi = stft::high_band_peak_time_ms(w, &record.time_s[lo..hi], fs, impact.time_s);
        side[k] = SideFeatures {
            peak: PeakFeatures::new(&p, scale),
            spectral: SpectralFeatures::new(&spectral::spectrum(w, fs), t_hi),
            excursion: ExcursionFeatures::new(&e, scale, onset_ms[k], metres_per_ms),
            motion: MotionFeatures::new(&excursion::motion(&h.window(mlo, mhi), fs)),
            path: PathFeatures::new(&path_shape[k]),
            matched: matched::MatchedSide::NAN,
        };
    }
    let cross = match (&en.hp[0], &en.hp[1]) {
        (Some(l), Some(r)) => {
            let c = cross::cross(&l.window(lo, hi), &r.window(lo, hi), (p2p[0], p2p[1]), fs, 3.0);
            let path_correlation = match (&paths[0], &paths[1]) {
                (Some(zl), Some(zr)) => cross::cross(&zl[plo..phi], &zr[plo..phi], (f64::NAN, f64::NAN), fs, 0.0).correlation,
                _ => f64::NAN,
            };
            CrossFeatures::new(&c, onset_ms, first, [&path_shape[0], &path_shape[1]], path_correlation)
        }
        _ => CrossFeatures::NAN,
    };
    let global = GlobalFeatures {
        log10_score: impact.score.max(1e-12).log10(),
        speed_kmh: speed.unwrap_or(f64::NAN),
        path_from_impact_m: if paths.iter().any(Option::is_some) { (event as f64 - impact_idx as f64) * metres_per_sample } else { f64::NAN },
        mf_from_impact_m: f64::NAN,
    };
    let values = FeatureVector { side, cross, global }.values();
    let channels = Side::BOTH.map(|s| record.aba(s).is_some());
    Ok(Features { values, impact, impact_found, notes, channels, matched_peaks: [[matched::ScanPeak::NAN; 2]; 2] })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn burst_record(fs: f64, sign: f64, right_scale: f64, speed: Option<f64>) -> Record {
        let n = (0.05 * fs) as usize;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / fs).collect();
        let x: Vec<f64> = t
            .iter()
            .map(|&ti| {
                let tau = ti - 0.03;
                let noise = 0.5 * (ti * 7919.0).sin();
                if tau < 0.0 { noise } else { noise + sign * 200.0 * (-tau / 0.002).exp() * (2.0 * std::f64::consts::PI * 600.0 * tau).sin() }
            })
            .collect();
        let mut r = Record::new(t);
        r.aba_right = Some(x.iter().map(|v| v * right_scale).collect());
        r.aba_left = Some(x);
        r.speed_kmh = speed;
        r
    }

    fn get(f: &Features, name: &str) -> f64 {
        let i = feature_names().iter().position(|n| n == name).unwrap();
        f.values[i]
    }

    #[test]
    fn schema_names_are_unique_and_match_values() {
        let names = feature_names();
        let mut sorted = names.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), names.len());
        let f = extract(&burst_record(25_600.0, 1.0, 1.0, Some(300.0)), &ImpactOptions::default()).unwrap();
        assert_eq!(f.values.len(), names.len());
    }

    #[test]
    fn sign_ratio_and_speed_scaling() {
        let opts = ImpactOptions::default();
        let up = extract(&burst_record(25_600.0, 1.0, 0.5, Some(300.0)), &opts).unwrap();
        assert!(up.impact_found);
        assert_eq!(get(&up, "left.first_sign"), 1.0);
        assert!((get(&up, "cross.log_amplitude_ratio") - 2f64.ln()).abs() < 0.05);
        assert!(get(&up, "cross.lag_ms").abs() < 0.05);
        assert!(get(&up, "left.band_250_900") > 0.8, "{}", get(&up, "left.band_250_900"));
        let down = extract(&burst_record(25_600.0, -1.0, 1.0, Some(150.0)), &opts).unwrap();
        assert_eq!(get(&down, "left.first_sign"), -1.0);
        // Same signal at half the speed reads twice as large once scaled to 300 km/h.
        let r = get(&down, "left.p2p_n") / get(&up, "left.p2p_n");
        assert!((r - 2.0).abs() < 0.05, "{r}");
        assert!(up.notes.is_empty(), "{:?}", up.notes);
    }

    /// Samples `from_s..to_s` of a record (a triggered logger's clip; times kept).
    fn clip(r: &Record, from_s: f64, to_s: f64) -> Record {
        let (lo, hi) = window_range(r, from_s, to_s);
        let mut c = Record::new(r.time_s[lo..hi].to_vec());
        c.aba_left = r.aba_left.as_ref().map(|x| x[lo..hi].to_vec());
        c.aba_right = r.aba_right.as_ref().map(|x| x[lo..hi].to_vec());
        c.speed_kmh = r.speed_kmh;
        c
    }

    fn all_nan(f: &Features, part: &str) -> bool {
        feature_names().iter().zip(&f.values).filter(|(n, _)| n.contains(part)).all(|(_, v)| v.is_nan())
    }

    /// A triggered clip of 15 ms around the impact is judged as the whole record is: the
    /// impact found where it is, the window's features read. A 5 ms clip is judged too (its
    /// window features read on the part of the window it holds); its path features (which
    /// need 1 m of track, 0.42 m here) are missing by name, and a note says why.
    #[test]
    fn a_short_clip_is_judged_and_says_what_it_lacks() {
        let whole = burst_record(25_600.0, 1.0, 0.5, Some(300.0));
        let full = extract(&whole, &ImpactOptions::default()).unwrap();
        assert!(full.notes.iter().all(|n| n.code != NoteCode::RecordShort), "{:?}", full.notes);
        let f = extract(&clip(&whole, 0.0235, 0.0385), &ImpactOptions::default()).unwrap();
        assert!((f.impact.time_s - full.impact.time_s).abs() < 1e-4, "{} vs {}", f.impact.time_s, full.impact.time_s);
        assert_eq!(get(&f, "left.first_sign"), 1.0);
        assert!((get(&f, "cross.log_amplitude_ratio") - 2f64.ln()).abs() < 0.1);
        assert!(get(&f, "left.path_up_um").is_finite(), "15 ms at 300 km/h is 1.25 m of track");
        let f = extract(&clip(&whole, 0.0285, 0.0335), &ImpactOptions::default()).unwrap();
        assert!((f.impact.time_s - 0.03).abs() < 1.5e-3, "{}", f.impact.time_s);
        assert!(get(&f, "left.p2p_n").is_finite() && get(&f, "right.p2p_n").is_finite());
        assert!(all_nan(&f, "path_"), "path features of a 5 ms clip");
        assert!(f.notes.iter().any(|n| n.code == NoteCode::RecordShort && n.message.contains("path features need 1 m")), "{:?}", f.notes);
        assert_eq!(f.channels, [true, true]);
    }

    /// At 2 kHz a 16-sample clip (8 ms, the shortest record the reader takes) is judged; the
    /// bands above 1 kHz are missing by name, the ones below are read.
    #[test]
    fn a_2_khz_clip_gives_the_features_its_band_allows() {
        let whole = burst_record(2000.0, 1.0, 1.0, Some(100.0));
        let c = clip(&whole, 0.026, 0.0335);
        assert_eq!(c.len(), 16);
        let f = extract(&c, &ImpactOptions::default()).unwrap();
        assert!(get(&f, "left.band_900_2000").is_nan() && get(&f, "left.band_2000_5000").is_nan());
        assert!(get(&f, "left.band_250_900").is_finite() && get(&f, "left.p2p_n").is_finite());
        assert!(f.notes.iter().any(|n| n.code == NoteCode::BandsAboveNyquist));
    }

    /// A one-channel record: features for the side it has, none for the other or across.
    #[test]
    fn a_one_channel_record_gives_features_for_its_side_only() {
        for keep in [Side::Left, Side::Right] {
            let mut r = burst_record(25_600.0, 1.0, 1.0, Some(300.0));
            match keep {
                Side::Left => r.aba_right = None,
                Side::Right => r.aba_left = None,
            }
            let f = extract(&r, &ImpactOptions::default()).unwrap();
            let (has, lacks) = if keep == Side::Left { ("left.", "right.") } else { ("right.", "left.") };
            assert_eq!(f.channels, [keep == Side::Left, keep == Side::Right]);
            assert!(all_nan(&f, lacks) && all_nan(&f, "cross."), "{keep:?}");
            assert!(get(&f, &format!("{has}p2p_n")).is_finite() && get(&f, &format!("{has}path_up_um")).is_finite());
        }
    }

    #[test]
    fn missing_is_reported() {
        let mut r = burst_record(2000.0, 1.0, 1.0, None);
        r.aba_right = None;
        let f = extract(&r, &ImpactOptions::default()).unwrap();
        assert!(get(&f, "left.band_900_2000").is_nan());
        assert!(get(&f, "left.max_up_n").is_nan());
        assert!(get(&f, "cross.lag_ms").is_nan());
        assert!(get(&f, "left.first_sign").is_finite());
        assert!(f.missing().contains(&"right.p2p_n".to_string()));
        assert_eq!(f.notes.len(), 3, "{:?}", f.notes);
    }
}
