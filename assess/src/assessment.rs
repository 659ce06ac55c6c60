//! One record's verdict, per side: max upward ABA in the impact window → max contact force
//! with its interval → status against the limit → weld height → allowable speed with its
//! interval → what to do.

use serde::Serialize;
use weldcheck_record::{Record, Side};

use crate::calibration::Calibration;
use crate::error::AssessError;
use crate::estimator::AbaTable;
use crate::calibration::WAVELENGTH_RATIO;
use crate::root::BRACKET_KMH;
use crate::study;
use weldcheck_detect::error::Num;
use weldcheck_detect::impact::{passage_peaks, passage_window_s};
use weldcheck_detect::verdict::RATE_TOLERANCE;
use weldcheck_detect::{Class, DefectSide, Judgement, Model, Note, NoteCode, Verdict};
use crate::relation::{ClassRelations, Relation, class_signs, run_rail};

/// Settings of an assessment.
#[derive(Clone, Debug, Default)]
pub struct AssessOptions {
    /// Force limit, kN; `None`: the calibration's.
    pub force_limit_kn: Option<f64>,
    /// Static vertical load of one wheel of the vehicle that made the record, kN; `None`: the
    /// record's `wheel_load_kn` header, else the calibration's vehicle (see [`wheel_load`]).
    pub wheel_load_kn: Option<f64>,
}

/// Where the static wheel load an assessment used came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum WheelLoadSource {
    /// Given by the caller (`--wheel-load`).
    Option,
    /// The record's `wheel_load_kn` header.
    Record,
    /// Not given: the calibration's own vehicle.
    Calibration,
}

/// The static wheel load a record is assessed at, and the calibration's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelLoad {
    pub kn: f64,
    pub source: WheelLoadSource,
    /// The calibration vehicle's static wheel load, kN: (sprung + wheelset mass)·g/2.
    pub calibration_kn: f64,
}

/// The header key of a record's static wheel load, kN.
pub const WHEEL_LOAD_KEY: &str = "wheel_load_kn";

/// The record's static wheel load: `opts.wheel_load_kn`, else its `wheel_load_kn` header, else
/// the calibration's vehicle's. An input error when given and not a positive number.
///
/// The force is read off the calibration's runs, made at its vehicle's load. The dynamic part
/// of the peak force, F_max − P, and the ABA hardly move with the static load P (the solver:
/// sprung mass ×0.7 to ×2, P 33–84 kN, moves F_max − P by under 3 % and the upward ABA by a few
/// percent where the wheel stays in contact), so a record at another load is read as the
/// calibration's force plus the difference in static load (`assess/tests/wheel_load.rs`).
pub fn wheel_load(record: &Record, cal: &Calibration, opts: &AssessOptions) -> Result<WheelLoad, AssessError> {
    let calibration_kn = cal.wheel_load_kn(1.0);
    let file = record.name();
    let (kn, source) = match (opts.wheel_load_kn, record.meta_number(WHEEL_LOAD_KEY)) {
        (Some(p), _) => (p, WheelLoadSource::Option),
        (None, Some(read)) => {
            let p = read.map_err(|text| AssessError::Input { file: file.clone(), why: format!("header {WHEEL_LOAD_KEY} = {}: expected a number of kN", weldcheck_record::excerpt(text)) })?;
            (p, WheelLoadSource::Record)
        }
        (None, None) => (calibration_kn, WheelLoadSource::Calibration),
    };
    if !(kn.is_finite() && kn > 0.0) {
        let what = if source == WheelLoadSource::Option { "the wheel load".to_string() } else { format!("header {WHEEL_LOAD_KEY}") };
        return Err(AssessError::Input { file, why: format!("{what} {kn}: expected a positive number of kN") });
    }
    Ok(WheelLoad { kn, source, calibration_kn })
}

/// The static wheel loads the additive rule of [`wheel_load`] is checked over, kN: the
/// calibration vehicle's with its sprung mass scaled by the training draws' load factors.
pub fn validated_wheel_loads_kn(cal: &Calibration) -> (f64, f64) {
    let (lo, hi) = weldcheck_detect::synth::LOAD_FACTOR_RANGE;
    (cal.wheel_load_kn(lo), cal.wheel_load_kn(hi))
}

/// The largest weld height the calibration's relations are carried to, mm: the solver's weld
/// range (±2 mm, `RunParams::validate`); beyond it the ABA table's extrapolation has no physics.
pub const MAX_WELD_MM: f64 = 2.0;

/// Where the calibration's relations would give a number that is no answer: the side gets no
/// number (`null` in JSON) and the status `not-assessable`, with this as its note.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum OutOfDomain {
    #[error("train speed {} km/h: the force surface is validated to {top} km/h, the solver's range the calibration is made for", Num(*speed_kmh))]
    Speed { speed_kmh: f64, top: f64 },
    // A computed value: four decimals say what went wrong (an exponent where it is huge).
    #[error("{side} rail: {quantity} would be {}: expected {expected}", if value.abs() < 1e9 { format!("{value:.4}") } else { format!("{value:.4e}") })]
    Value { side: &'static str, quantity: &'static str, value: f64, expected: &'static str },
    /// A weld the class relation reads taller than the solver's 2 mm, at least `delta_lo_mm`
    /// (its height interval's lower end).
    #[error("{side} rail: the weld height (mm) from the class relation would be {delta_mm:.4}: expected at most 2 mm, the solver's weld range the relation extrapolates")]
    Taller { side: &'static str, delta_mm: f64, delta_lo_mm: f64 },
    #[error("{side} rail: force limit {limit_kn} kN: at δ {} mm the calibrated limit is passed at any speed, so the law cannot be scaled to it; assess with the calibration's limit", Num(*delta_mm))]
    Scaling { side: &'static str, limit_kn: f64, delta_mm: f64 },
}

/// `ok`, `exceeds` or `not-assessable`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    Ok,
    Exceeds,
    /// Outside what the calibration and the detector cover: no verdict (see `reasons`).
    NotAssessable,
}

impl Status {
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Exceeds => "exceeds",
            Status::NotAssessable => "not-assessable",
        }
    }
}

/// One side's answer.
#[derive(Clone, Debug, Serialize)]
pub struct SideAssessment {
    /// Max upward ABA in the impact window, m/s².
    pub max_up_aba: f64,
    /// Estimated max contact force, kN: the estimate the verdict (`status`) is judged on.
    pub max_force_kn: f64,
    /// Its interval, kN: the relations' own, widened to the spread (`force_spread_factors`).
    pub max_force_interval_kn: (f64, f64),
    /// The factors on the estimate the calibration's spread sweep put the solver's force
    /// within at this speed (with the load stated or not); None without a spread sweep.
    pub force_spread_factors: Option<(f64, f64)>,
    /// The study's route, for comparison only (not the verdict's): the master line's force at
    /// this ABA, kN.
    pub master_line_force_kn: f64,
    /// The calibration's weld height at this ABA and speed, mm: the force estimate's
    /// intermediate (the ABA table's), not the detector's δ (`detection`).
    pub weld_height_mm: f64,
    pub weld_height_interval_mm: (f64, f64),
    /// Speed at which the force reaches the limit (fitted law), km/h, capped at 500 (the
    /// solver's validated top).
    pub allowable_speed_kmh: f64,
    pub allowable_speed_interval_kmh: (f64, f64),
    /// The first speeds over which the estimated force at this height is above the limit,
    /// km/h: from the allowable speed to where it falls back under it (a dip flown over at
    /// speed) or the top speed; None when it stays within the limit at every speed.
    pub over_limit_kmh: Option<(f64, f64)>,
    /// Every range of speeds over which the estimated force at this height is above the limit,
    /// km/h, in order: `over_limit_kmh` first, then any the force enters again at higher
    /// speeds (over, under and over again as the speed rises); empty when it stays within.
    pub over_limit_ranges_kmh: Vec<(f64, f64)>,
    /// The same for the force interval's upper end, km/h: the speeds at which the force may
    /// be over the limit (from `allowable_speed_interval_kmh`'s lower end).
    pub may_exceed_kmh: Option<(f64, f64)>,
    /// The reference study's law at this height, km/h: its speed at its own 170 kN limit,
    /// NaN (none) under another force limit, which the study's law is not for.
    pub reference_allowable_speed_kmh: f64,
    pub status: Status,
    pub recommendation: String,
    pub notes: Vec<Note>,
    /// Where the class relation reads the weld taller than the solver's range (no numbers):
    /// its height and its interval's lower end, mm, for the detector's trained-height check.
    #[serde(skip)]
    pub taller_mm: Option<(f64, f64)>,
}

impl SideAssessment {
    /// A side whose estimate left its relation's range: its ABA, no numbers, not assessable.
    fn unavailable(max_up_aba: f64, why: &OutOfDomain) -> SideAssessment {
        let nan = f64::NAN;
        SideAssessment {
            max_up_aba,
            max_force_kn: nan,
            max_force_interval_kn: (nan, nan),
            force_spread_factors: None,
            master_line_force_kn: nan,
            weld_height_mm: nan,
            weld_height_interval_mm: (nan, nan),
            allowable_speed_kmh: nan,
            allowable_speed_interval_kmh: (nan, nan),
            over_limit_kmh: None,
            over_limit_ranges_kmh: vec![],
            may_exceed_kmh: None,
            reference_allowable_speed_kmh: nan,
            status: Status::NotAssessable,
            recommendation: NOT_ASSESSABLE.into(),
            notes: vec![Note::new(NoteCode::EstimateOutOfRange, why.to_string())],
            taller_mm: if let OutOfDomain::Taller { delta_mm, delta_lo_mm, .. } = why { Some((*delta_mm, *delta_lo_mm)) } else { None },
        }
    }

    /// The codes of this side's notes that make it not assessable.
    fn reasons(&self) -> impl Iterator<Item = NoteCode> + '_ {
        self.notes.iter().map(|n| n.code).filter(|c| matches!(c, NoteCode::EstimateOutOfRange | NoteCode::AbaBelowCalibrated))
    }
}

/// How much of the weld's passage (to `end_after_weld_m` past the weld centre) a record may
/// lack at its end and still be read whole, m, and the least track it must hold past the
/// impact: the ±0.3 m a weld's place is scored within (the detector places it from the impact,
/// a clip without a place from the impact itself); the latest impacts of 120 whole generated
/// records (seed 9) lie 0.66 m past the weld centre, 0.34 m before the record's end, while the
/// landing of a wheel that flew off the baseline weld comes 0.45 m past the centre.
pub const PASSAGE_SHORT_M: f64 = 0.3;

/// The recommendation of a record or side outside the domain.
const NOT_ASSESSABLE: &str = "not assessable: outside what the calibration covers (see the notes); measure within it or judge by other means";

/// One record's answer.
#[derive(Clone, Debug, Serialize)]
pub struct RecordAssessment {
    pub file: String,
    pub speed_kmh: f64,
    pub force_limit_kn: f64,
    /// The static wheel load the record was assessed at, kN, and where it came from.
    pub wheel_load_kn: f64,
    pub wheel_load_source: WheelLoadSource,
    /// `exceeds` when a side inside the domain exceeds; else `not-assessable` when the record
    /// or a side is outside it; else `ok`.
    pub status: Status,
    /// The codes of the notes (the record's and its sides') that make it not assessable.
    pub reasons: Vec<NoteCode>,
    /// The lower of the sides' allowable speeds, km/h.
    pub allowable_speed_kmh: f64,
    pub recommendation: String,
    pub impact_time_s: f64,
    /// Where the sides' ABA peaks were read, s (record time base): the impact window extended
    /// to the calibration runs' `end_after_weld_m` past the impact.
    pub aba_window_s: (f64, f64),
    /// The detector's verdict the assessment read: class, side, δ and λ per rail, the same as
    /// `weldcheck detect` gives.
    pub detection: Verdict,
    pub left: Option<SideAssessment>,
    pub right: Option<SideAssessment>,
    pub notes: Vec<Note>,
}

impl RecordAssessment {
    /// The sides present, with their names.
    pub fn sides(&self) -> impl Iterator<Item = (Side, &SideAssessment)> {
        [(Side::Left, &self.left), (Side::Right, &self.right)].into_iter().filter_map(|(s, a)| a.as_ref().map(|a| (s, a)))
    }
}

/// The whole chain on one record: the detector's verdict ([`weldcheck_detect::judge`]), then
/// the force and allowable speed ([`assess_verdict`]). The record must carry its speed.
pub fn assess_record(record: &Record, model: &Model, cal: &Calibration, opts: &AssessOptions) -> Result<RecordAssessment, AssessError> {
    assess_judged(record, cal, opts, |r| weldcheck_detect::judge(r, model))
}

/// [`assess_record`] on a scanned event's window, which the scan located at `onset_s` (the
/// detector's verdict from [`weldcheck_detect::judge_window`]).
pub fn assess_window(window: &Record, model: &Model, cal: &Calibration, opts: &AssessOptions, onset_s: f64, template_z: Option<&[f64]>) -> Result<RecordAssessment, AssessError> {
    assess_judged(window, cal, opts, |r| weldcheck_detect::judge_window(r, model, onset_s, template_z))
}

/// The chain with the detector's verdict from `judge`, once the record's speed is checked.
fn assess_judged(
    record: &Record,
    cal: &Calibration,
    opts: &AssessOptions,
    judge: impl FnOnce(&Record) -> Result<Verdict, weldcheck_detect::DetectError>,
) -> Result<RecordAssessment, AssessError> {
    check_speed(record)?;
    let mut verdict = judge(record).map_err(|source| AssessError::Detect { file: record.name(), source })?;
    // The verdict as `detect` gives it, its ABA level checked by this calibration.
    verdict.add_reasons(aba_level_notes(record, &verdict, cal));
    let mut a = assess_verdict(record, verdict, cal, opts)?;
    a.detection.add_reasons(height_above_trained_notes(&a));
    Ok(a)
}

/// The record's speed, km/h: an input error when absent or not a positive number.
fn check_speed(record: &Record) -> Result<f64, AssessError> {
    let file = record.name();
    let speed = record.speed_kmh.ok_or_else(|| AssessError::Input {
        file: file.clone(),
        why: "no train speed: give --speed KMH, a `# speed_kmh = 300` header line or a speed_kmh column".into(),
    })?;
    if !(speed.is_finite() && speed > 0.0) {
        return Err(AssessError::Input { file, why: format!("train speed {} km/h: expected a positive number", Num(speed)) });
    }
    Ok(speed)
}

/// The reasons `record`, judged as `verdict`, lies outside what `cal` covers.
pub fn outside_coverage(record: &Record, verdict: &Verdict, cal: &Calibration, speed: f64) -> Vec<Note> {
    let cov = cal.coverage();
    let mut reasons = vec![];
    // The ABA level (`aba_level_notes`) is each side's to judge here: a side over the limit
    // stays `exceeds` whatever its ABA, and a quieter one is not assessable on its own.
    // So is a weld taller than the detector was trained on: its force is read on the relation.
    let codes: Vec<String> =
        verdict.reasons.iter().filter(|c| !matches!(c, NoteCode::AbaBelowCalibrated | NoteCode::HeightAboveTrained)).map(|c| c.to_string()).collect();
    if verdict.status == Judgement::NotAssessable && !codes.is_empty() {
        reasons.push(Note::new(
            NoteCode::DetectorNotAssessable,
            format!("the detector cannot judge this record ({}): its class is not relied on", codes.join(", ")),
        ));
    }
    let (s_lo, s_hi) = cov.speed_kmh;
    if speed < s_lo || speed > s_hi {
        reasons.push(Note::new(NoteCode::SpeedOutsideCalibrated, format!("speed {speed} km/h is outside the calibrated {s_lo:.0}–{s_hi:.0} km/h")));
    }
    let fs = record.sample_rate_hz();
    if !rate_covered(fs, &cov.sample_rates_hz) {
        reasons.push(Note::new(
            NoteCode::SampleRateOutsideCalibrated,
            format!("sample rate {fs:.0} Hz: the calibration's records are at {} Hz (the ABA peak depends on the rate)", list(&cov.sample_rates_hz)),
        ));
    }
    let class = verdict.label.class;
    if class != Class::Smooth && !cov.classes.iter().any(|c| c == class.as_str()) {
        reasons.push(Note::new(
            NoteCode::ClassOutsideCalibrated,
            format!("detected {} (side {}): the calibration sweeps {} welds only", class, verdict.side, cov.classes.join(", ")),
        ));
    }
    for (name, lambda) in ["left", "right"].into_iter().zip(verdict.lambda_m()) {
        if let Some(l) = lambda {
            if !cov.wavelengths_m.iter().any(|c| (l / c).ln().abs() <= WAVELENGTH_RATIO.ln()) {
                reasons.push(Note::new(
                    NoteCode::WavelengthOutsideCalibrated,
                    format!("{name} rail: detected weld length {l:.3} m, the calibration's is {} m", list(&cov.wavelengths_m)),
                ));
            }
        }
    }
    let channels = usize::from(record.aba_left.is_some()) + usize::from(record.aba_right.is_some());
    if channels < cov.channels {
        reasons.push(Note::new(
            NoteCode::ChannelsFewer,
            format!("{channels} ABA channel(s): the calibration's records have {}, and which rails carry the weld is not known", cov.channels),
        ));
    }
    reasons
}

/// Whether sample rate `fs` is one the calibration reads: one of its rates (within
/// [`RATE_TOLERANCE`]), or, where it swept several, between its lowest and highest (read by
/// interpolation in ln fs between the two nearest).
pub(crate) fn rate_covered(fs: f64, rates: &[f64]) -> bool {
    let near = rates.iter().any(|r| (fs - r).abs() <= RATE_TOLERANCE * r);
    let (lo, hi) = rates.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &r| (a.min(r), b.max(r)));
    near || (rates.len() > 1 && fs >= lo && fs <= hi)
}

fn list(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x}")).collect::<Vec<_>>().join(", ")
}

/// The force and allowable speed of a record the detector has judged: peaks read over the
/// weld's passage as the calibration's runs read them (the impact window, extended to the
/// runs' `end_after_weld_m` past the impact), the domain checked (`reasons`), then per side ABA → height →
/// force → status → allowable speed.
pub fn assess_verdict(record: &Record, verdict: Verdict, cal: &Calibration, opts: &AssessOptions) -> Result<RecordAssessment, AssessError> {
    let file = record.name();
    let speed = check_speed(record)?;
    let limit = opts.force_limit_kn.unwrap_or(cal.force_limit_kn);
    if !(limit.is_finite() && limit > 0.0) {
        return Err(AssessError::Param { name: "force limit".into(), why: format!("{limit} kN: expected a positive number") });
    }
    let table = cal.table()?;
    let load = wheel_load(record, cal, opts)?;
    // A limit given that a wheel at rest would pass is no limit. (The calibration's own is
    // kept for any load: a load above it lies outside the validated loads, not assessable.)
    if opts.force_limit_kn.is_some() && limit <= load.kn {
        let from = match load.source {
            WheelLoadSource::Option => "--wheel-load".to_string(),
            WheelLoadSource::Record => format!("{file}'s {WHEEL_LOAD_KEY}"),
            WheelLoadSource::Calibration => "the calibration vehicle's".to_string(),
        };
        return Err(AssessError::Param {
            name: "--force-limit".into(),
            why: format!("{limit} kN is not above the static wheel load of {:.1} kN ({from}): a wheel standing still would exceed it", load.kn),
        });
    }
    let shift_kn = load.kn - load.calibration_kn;
    if shift_kn != 0.0 && cal.class_relations().is_none() {
        return Err(AssessError::Param {
            name: "wheel load".into(),
            why: format!("{} kN differs from the calibration's {:.1} kN, and the calibration file has no class sweep to read it on: remake it with `weldcheck calibrate`", load.kn, load.calibration_kn),
        });
    }
    let after_m = cal.solver.base.end_after_weld_m;
    let peaks = passage_peaks(record, &verdict.impact, after_m, speed);
    let aba_window_s = passage_window_s(&verdict.impact, after_m, speed);
    let mut notes = outside_coverage(record, &verdict, cal, speed);
    let (p_lo, p_hi) = validated_wheel_loads_kn(cal);
    if load.kn < p_lo || load.kn > p_hi {
        notes.push(Note::new(
            NoteCode::WheelLoadOutsideValidated,
            format!("static wheel load {} kN is outside the {p_lo:.1}–{p_hi:.1} kN over which the force's shift with load is checked on the solver", load.kn),
        ));
    }
    if load.source == WheelLoadSource::Calibration && cal.spread.is_some() {
        notes.push(Note::new(
            NoteCode::WheelLoadNotGiven,
            format!(
                "static wheel load not given: read at the calibration vehicle's {:.1} kN, and the force interval is the spread's for an unknown load (wider); give --wheel-load KN or a `# wheel_load_kn` header to narrow it",
                load.kn
            ),
        ));
    }
    if limit != cal.force_limit_kn {
        notes.push(Note::new(
            NoteCode::ForceLimitDiffers,
            format!(
                "force limit {limit} kN differs from the calibration's {} kN: the allowable speed is scaled from the calibrated law{}",
                cal.force_limit_kn,
                if limit != study::FORCE_LIMIT_KN { format!(", and the study's law, for its {} kN, is not given", study::FORCE_LIMIT_KN) } else { String::new() }
            ),
        ));
    }
    let side = |k: usize| {
        let name = ["left", "right"][k];
        peaks[k].map(|p| {
            // The force surface is checked positive over 0–500 km/h only (Calibration::validate).
            let r = if speed > BRACKET_KMH.1 {
                Err(OutOfDomain::Speed { speed_kmh: speed, top: BRACKET_KMH.1 })
            } else if let Some(rels) = cal.class_relations() {
                let fs = record.sample_rate_hz();
                assess_side_by_class(&ClassSide { rail: k, name, verdict: &verdict, rate_hz: fs, shift_kn, load_stated: load.source != WheelLoadSource::Calibration }, p.max_up, speed, limit, cal, &rels)
            } else {
                assess_side(p.max_up, speed, limit, cal, &table, name)
            };
            r.unwrap_or_else(|e| SideAssessment::unavailable(p.max_up, &e))
        })
    };
    // Notes that inform, not make the record not assessable.
    let informs = |c: &NoteCode| matches!(c, NoteCode::ForceLimitDiffers | NoteCode::WheelLoadNotGiven);
    let mut reasons: Vec<NoteCode> = notes.iter().map(|n| n.code).filter(|c| !informs(c)).collect();
    let record_inside = reasons.is_empty();
    // A record outside the domain judges no side: each keeps its numbers (what the
    // calibration reads, for reference) but says not assessable, as the record does.
    let judged = |s: Option<SideAssessment>| {
        s.map(|mut s| {
            if !record_inside {
                s.status = Status::NotAssessable;
                s.recommendation = NOT_ASSESSABLE.into();
            }
            s
        })
    };
    let (mut left, mut right) = (judged(side(0)), judged(side(1)));
    if verdict.label.class == Class::Smooth {
        quiet_beside_louder(&mut left, &right, limit);
        quiet_beside_louder(&mut right, &left, limit);
    }
    for s in left.iter().chain(right.iter()) {
        for c in s.reasons() {
            if !reasons.contains(&c) {
                reasons.push(c);
            }
        }
    }
    // A record (or rail) that cannot name its weld still exceeds where a rail is over the limit
    // read as any weld the calibration swept.
    if !reasons.is_empty() && names_the_weld_only(&reasons, &verdict.reasons) {
        let quantiles = cal.spread.as_ref().and_then(|s| s.error_quantiles(speed, load.source != WheelLoadSource::Calibration));
        let sure = !verdict.reasons.iter().any(|c| matches!(c, NoteCode::SignUncertain | NoteCode::WeakEvidence));
        let signs = verdict.label.signs();
        // A rail is seen where its channel is there and not flat (the detector's rule).
        let seen = [&record.aba_left, &record.aba_right].map(|a| a.as_deref().is_some_and(|x| !weldcheck_detect::flat::Spread::of(x).is_flat()));
        for (k, s) in [(0, &mut left), (1, &mut right)] {
            let Some(s) = s.as_mut().filter(|s| s.status == Status::NotAssessable) else { continue };
            let may = Readings { sign: (sure && signs[k] != 0.0).then_some(signs[k]), other_unseen: !seen[1 - k] };
            if let Some((lo, what)) = lowest_force_any_reading(s.max_up_aba, speed, record.sample_rate_hz(), shift_kn, cal, quantiles, &may).filter(|(lo, _)| *lo > limit) {
                // Its allowable speed is the unknown weld's: not known.
                s.status = Status::Exceeds;
                s.recommendation = "grind".to_string();
                s.allowable_speed_kmh = f64::NAN;
                s.allowable_speed_interval_kmh = (f64::NAN, f64::NAN);
                s.over_limit_kmh = None;
                s.over_limit_ranges_kmh = vec![];
                s.may_exceed_kmh = None;
                s.reference_allowable_speed_kmh = f64::NAN;
                s.notes.push(Note::new(
                    NoteCode::ExceedsAnyReading,
                    format!("ABA {:.0} m/s² is over the {limit} kN limit read as any weld the calibration swept: {lo:.1} kN at the least ({what}, the force interval's lower end), though which weld it is is not known", s.max_up_aba),
                ));
            }
        }
    }
    // A record that ends before the weld's passage does (a triggered clip cut short: to
    // `after_m` past the weld centre, as the calibration's runs, where the detector places it,
    // else past the impact) read its peaks over part of it: a lower bound, so a side within the
    // limit is not assessable, while one over it exceeds all the more. A smooth record has no
    // weld to pass.
    let record_end_s = record.time_s.last().copied().unwrap_or(f64::NAN);
    let v_ms = speed / 3.6;
    let passage_end_s = verdict.impact_time_s + (verdict.weld_from_impact_m.unwrap_or(0.0) + after_m) / v_ms;
    let missing_s = passage_end_s - record_end_s;
    // Either way of reading it: the placed weld (which a cut record can place early), or the
    // impact itself, which a whole record holds at least 0.34 m of track after.
    let cut = missing_s * v_ms > PASSAGE_SHORT_M || (record_end_s - verdict.impact_time_s) * v_ms < PASSAGE_SHORT_M;
    if verdict.label.class != Class::Smooth && cut {
        let over = [&left, &right].into_iter().flatten().any(|s| s.status == Status::Exceeds);
        // The shortfall the message gives: the larger of the two readings'.
        let short_s = missing_s.max(verdict.impact_time_s + after_m / v_ms - record_end_s);
        notes.push(Note::new(
            NoteCode::PassageCut,
            format!(
                "the record ends {:.1} ms before the weld's passage does ({after_m} m past the weld centre, as the calibration's runs: a wheel that flew off the weld lands in it): its ABA peaks, and the forces, are lower bounds{}",
                1e3 * short_s,
                if over { "" } else { ", so within the limit is not known" }
            ),
        ));
        if !over {
            reasons.push(NoteCode::PassageCut);
            for s in [&mut left, &mut right].into_iter().flatten() {
                s.status = Status::NotAssessable;
                s.recommendation = NOT_ASSESSABLE.into();
            }
        }
    }
    let sides: Vec<&SideAssessment> = left.iter().chain(right.iter()).collect();
    let status = if sides.iter().any(|s| s.status == Status::Exceeds) {
        Status::Exceeds
    } else if !record_inside {
        Status::NotAssessable
    } else if sides.iter().any(|s| s.status == Status::NotAssessable) {
        Status::NotAssessable
    } else {
        Status::Ok
    };
    let worst = sides
        .iter()
        .filter(|s| s.status != Status::NotAssessable && s.allowable_speed_kmh.is_finite())
        .min_by(|a, b| a.allowable_speed_kmh.total_cmp(&b.allowable_speed_kmh));
    // The record's is its worst side's; not known when the record or a side is not
    // assessable (the sides keep theirs for reference).
    let allowable = if status == Status::NotAssessable { f64::NAN } else { worst.map_or(f64::NAN, |s| s.allowable_speed_kmh) };
    let recommendation = match status {
        // A side within the limit only at this speed says so.
        Status::Ok => sides
            .iter()
            .find(|s| s.notes.iter().any(|n| n.code == NoteCode::AllowableSpeedBelowRunning))
            .or_else(|| sides.iter().find(|s| s.recommendation == WATCH))
            .map_or_else(|| "within limits".to_string(), |s| s.recommendation.clone()),
        Status::NotAssessable => NOT_ASSESSABLE.to_string(),
        Status::Exceeds => sides
            .iter()
            .filter(|s| s.status == Status::Exceeds)
            .min_by(|a, b| a.allowable_speed_kmh.total_cmp(&b.allowable_speed_kmh))
            .map_or_else(|| "grind".into(), |s| s.recommendation.clone()),
    };
    Ok(RecordAssessment {
        file,
        speed_kmh: speed,
        force_limit_kn: limit,
        wheel_load_kn: load.kn,
        wheel_load_source: load.source,
        status,
        reasons,
        allowable_speed_kmh: allowable,
        recommendation,
        impact_time_s: verdict.impact_time_s,
        aba_window_s,
        detection: verdict,
        left,
        right,
        notes,
    })
}

/// Which rail of which record a class relation is read for.
struct ClassSide<'a> {
    /// 0 left, 1 right.
    rail: usize,
    name: &'static str,
    verdict: &'a Verdict,
    rate_hz: f64,
    /// The record's static wheel load less the calibration's, kN: added to the force read.
    shift_kn: f64,
    /// Whether the record's load was given (by option or header) rather than assumed.
    load_stated: bool,
}

/// One side's reading: its ABA peak (m/s²), the force estimated from it and its interval's upper
/// end (kN), against the force limit (kN).
struct SideReading {
    side: &'static str,
    aba: f64,
    force: f64,
    interval_hi: f64,
    limit: f64,
    /// The detector calls the record smooth (its ABA was read on the convex relation).
    smooth: bool,
}

/// The smallest weld a relation was made from: its ABA at the record's speed (m/s²), its
/// height (mm), and what the relation is (`calibrated`, `swept convex`) for the note.
struct Smallest {
    aba: f64,
    delta_mm: f64,
    what: String,
}

impl Smallest {
    /// The smallest swept weld of the relations `used` (blended by their weights) at speed v.
    fn of(used: &[(f64, Relation)], speed_kmh: f64, rels: &ClassRelations, class: Class) -> Smallest {
        let aba = used.iter().map(|(w, r)| w * r.smallest_weld_aba(speed_kmh)).sum();
        Smallest { aba, delta_mm: rels.def.deltas_mm[0], what: format!("swept {class}") }
    }

    /// The note for a rail whose ABA peak `aba` (m/s²) is below this weld's.
    fn note(&self, side: &str, aba: f64, smooth: bool) -> Note {
        let why = if smooth {
            "the detector calls the record smooth, and no calibrated weld is this quiet, so there is no force to read (or check the units: a record in g read as m/s² is 9.81 times too small and looks like this too)"
        } else {
            "check the units (a record in g read as m/s² is 9.81 times too small and looks like this)"
        };
        Note::new(
            NoteCode::AbaBelowCalibrated,
            format!("{side} rail: ABA peak {aba:.1} m/s² is below the {:.1} m/s² of the smallest {} weld ({} mm) at this speed: {why}", self.aba, self.what, self.delta_mm),
        )
    }
}

/// The class relations a record's rail `k` (0 left, 1 right) is read on.
struct RailRelations {
    /// The detected class; a smooth verdict is read as a convex pair.
    class: Class,
    /// The class's sign on this rail's run rail (0 on a one-sided pair's smooth rail).
    sign: f64,
    /// The swept relations around the rail's λ (the detector's, else the other rail's, else
    /// the convex sweep's) and the record's rate, with their weights.
    used: Vec<(f64, Relation)>,
}

fn rail_relations(verdict: &Verdict, k: usize, rate_hz: f64, cal: &Calibration, rels: &ClassRelations) -> RailRelations {
    let (class, det_side) = match verdict.label.class {
        Class::Smooth => (Class::Convex, DefectSide::Both),
        c => (c, verdict.label.side),
    };
    let rail = run_rail(class, det_side, k);
    let sign = class_signs(class).map_or(1.0, |s| s[rail]);
    let lambdas = verdict.lambda_m();
    let lambda = lambdas[k].or(lambdas[1 - k]).unwrap_or(cal.sweep_definition.wavelength_m);
    RailRelations { class, sign, used: rels.around(class.as_str(), rail, lambda, rate_hz) }
}

/// The detector's side of the ABA-level check `assess` makes (a record in g read as m/s² looks
/// like a smaller weld): for each rail `verdict` names a weld on, its max upward ABA over the
/// weld's passage against the smallest swept weld's of the detected class at the record's
/// speed, weld length and rate; a note (`aba-below-calibrated`) per rail when every such rail
/// is below it (units read wrong scale both channels; one quiet rail beside a loud one is a
/// small weld, which `assess` judges per side). None where the speed is unknown, the verdict
/// is smooth or the calibration has no class sweep.
pub fn aba_level_notes(record: &Record, verdict: &Verdict, cal: &Calibration) -> Vec<Note> {
    let (Some(speed), Some(rels)) = (record.speed_kmh, cal.class_relations()) else { return vec![] };
    if verdict.label.class == Class::Smooth || !(speed.is_finite() && speed > 0.0) {
        return vec![];
    }
    let peaks = passage_peaks(record, &verdict.impact, cal.solver.base.end_after_weld_m, speed);
    let (mut notes, mut welded) = (vec![], 0);
    for (k, name) in ["left", "right"].into_iter().enumerate() {
        let Some(p) = peaks[k] else { continue };
        let RailRelations { class, sign, used } = rail_relations(verdict, k, record.sample_rate_hz(), cal, &rels);
        if sign == 0.0 || used.is_empty() {
            continue;
        }
        welded += 1;
        let smallest = Smallest::of(&used, speed, &rels, class);
        if p.max_up < smallest.aba {
            notes.push(smallest.note(name, p.max_up, false));
        }
    }
    if notes.len() < welded { vec![] } else { notes }
}

/// The detector's δ is learnt over the training draws' heights
/// ([`weldcheck_detect::synth::HEIGHT_RANGE_MM`]) and its trees hold at the tallest they saw, so
/// a taller weld reads as about that. A note (`height-above-trained`) for each rail the
/// detection names a convex weld on whose ABA the calibration's relation reads as a weld
/// wholly taller than the trained heights (its height interval clear of them: on the five run
/// sets, whose welds are within them, the central height passes 0.5 mm on 142 of 1517 weld
/// rails, the interval on none of the convex ones), saying the detector's δ is then a lower
/// bound and giving the relation's height and interval. A weld read at 0.8 mm whose interval
/// still reaches 0.5 mm is not flagged, nor is any dip.
pub fn height_above_trained_notes(a: &RecordAssessment) -> Vec<Note> {
    let top = weldcheck_detect::synth::HEIGHT_RANGE_MM.1;
    let deltas = a.detection.delta_mm();
    a.sides()
        .filter_map(|(side, s)| {
            // Convex rails only: a dip's ABA saturates with depth, so the relation reads dips
            // within the trained depths as deeper (on the run sets, 9 of their concave weld
            // rails wholly beyond 0.5 mm, none of them deeper than 0.5 mm).
            let d = deltas[usize::from(side == Side::Right)].filter(|d| *d > 0.0)?;
            // Read taller than the solver's 2 mm, the side has no numbers but its lower end.
            if let Some((height, lo)) = s.taller_mm.filter(|(_, lo)| *lo > top) {
                return Some(Note::new(
                    NoteCode::HeightAboveTrained,
                    format!(
                        "{side} rail: ABA {:.0} m/s² reads as a {height:.2} mm weld (beyond the solver's 2 mm; its interval from {lo:.2} mm) on the calibration's relation, taller than the tallest weld the detector was trained on ({top} mm): its δ of {d:+.3} mm stays near that height (its size a lower bound)",
                        s.max_up_aba
                    ),
                ));
            }
            let (lo, hi) = s.weld_height_interval_mm;
            (lo > top).then(|| {
                Note::new(
                    NoteCode::HeightAboveTrained,
                    format!(
                        "{side} rail: ABA {:.0} m/s² reads as a {:.2} mm weld ({lo:.2}–{hi:.2} mm) on the calibration's relation, taller than the tallest weld the detector was trained on ({top} mm): its δ of {d:+.3} mm stays near that height (its size a lower bound)",
                        s.max_up_aba, s.weld_height_mm
                    ),
                )
            })
        })
        .collect()
}

/// The detector's verdict on `record` checked against the calibration's relations, as `detect`
/// and `assess` both give it: the ABA below the smallest calibrated weld's
/// ([`aba_level_notes`]), else a weld taller than the trained ones
/// ([`height_above_trained_notes`], read at the record's own wheel load or the calibration's).
pub fn level_notes(record: &Record, verdict: &Verdict, cal: &Calibration) -> Vec<Note> {
    let below = aba_level_notes(record, verdict, cal);
    if !below.is_empty() || record.speed_kmh.is_none() {
        return below;
    }
    // An assessment error is an input `assess` names (detect judges the class without it).
    assess_verdict(record, verdict.clone(), cal, &AssessOptions::default()).map_or(vec![], |a| height_above_trained_notes(&a))
}

/// A record the detector calls smooth has no weld on either rail. Units read wrong scale both
/// channels alike, so a rail quieter than the smallest calibrated weld beside one that is not
/// is a quiet rail, not a units slip (as [`aba_level_notes`] reads a weld's rails): `quiet`
/// is then within limits, its force below that weld's, with a note (`quiet-rail`) instead of
/// its `aba-below-calibrated`. Left as it is when `louder` is itself that quiet or not
/// assessable, or the quiet rail's force interval reaches `limit`.
fn quiet_beside_louder(quiet: &mut Option<SideAssessment>, louder: &Option<SideAssessment>, limit: f64) {
    let below = |s: &SideAssessment| s.notes.iter().any(|n| n.code == NoteCode::AbaBelowCalibrated);
    let (Some(q), Some(l)) = (quiet.as_mut(), louder.as_ref()) else { return };
    if !below(q) || below(l) || l.status == Status::NotAssessable || q.status != Status::NotAssessable || !(q.max_force_interval_kn.1 <= limit) {
        return;
    }
    for n in q.notes.iter_mut().filter(|n| n.code == NoteCode::AbaBelowCalibrated) {
        *n = Note::new(
            NoteCode::QuietRail,
            format!(
                "{} at this speed, but the other rail's is not, so the units are right: a smooth rail, quieter than any calibrated weld",
                n.message.split(" at this speed").next().unwrap_or(&n.message)
            ),
        );
    }
    q.status = Status::Ok;
    q.recommendation = "within limits".to_string();
}

/// A side's status: exceeds above the limit; not assessable below the smallest weld's ABA (no
/// relation reaches there, and units read wrong look like this); else ok, with a note when the
/// force interval reaches the limit.
fn side_status(r: SideReading, smallest: &Smallest, notes: &mut Vec<Note>) -> Status {
    let SideReading { side, aba, force, interval_hi, limit, smooth } = r;
    if force > limit {
        return Status::Exceeds;
    }
    if aba < smallest.aba {
        notes.push(smallest.note(side, aba, smooth));
        return Status::NotAssessable;
    }
    if interval_hi > limit {
        notes.push(Note::new(NoteCode::ForceIntervalReachesLimit, format!("{side} rail: the force interval reaches the {limit} kN limit: re-measure or watch this weld")));
    }
    Status::Ok
}

/// `value` as an answer: finite and ≥ 0, else the side's out-of-domain error naming `quantity`
/// and what was `expected`.
fn non_negative(
    quantity: &'static str,
    value: f64,
    expected: &'static str,
    out: &dyn Fn(&'static str, f64, &'static str) -> OutOfDomain,
) -> Result<(), OutOfDomain> {
    if value.is_finite() && value >= 0.0 { Ok(()) } else { Err(out(quantity, value, expected)) }
}

/// The half-width of the force read on the relations `used`, kN: every cross-validation
/// residual of the relations read, pooled, at the calibration's level (NaN where too few).
fn chain_half_width(used: &[(f64, Relation)], cal: &Calibration) -> f64 {
    let resid: Vec<f64> = used.iter().flat_map(|(_, r)| r.cross_validate()).collect();
    let n = resid.len() as f64;
    let rms = (resid.iter().map(|r| r * r).sum::<f64>() / n).sqrt();
    let t = crate::stats::t_two_sided(cal.level, n - 1.0).unwrap_or(f64::NAN);
    t * rms * (1.0 + 1.0 / n).sqrt()
}

/// The interval about `force` (kN) of half-width `half`, widened to the spread over drawn
/// systems and rough rail (`quantiles`, where the calibration file has it).
fn force_interval(force: f64, half: f64, quantiles: Option<(f64, f64)>) -> (f64, f64) {
    let interval = ((force - half).max(0.0), force + half);
    quantiles.map_or(interval, |q| crate::spread::widen(force, interval, q))
}

/// Why a record may be not assessable and still exceed: every reason is about which weld it
/// is (its sign, class, length, the other rail or its channel), not about whether its ABA
/// reads on the calibration (speed, sample rate, wheel load, units, an unknown speed).
fn names_the_weld_only(reasons: &[NoteCode], detector: &[NoteCode]) -> bool {
    use NoteCode as C;
    let weld_only = |c: &NoteCode| {
        matches!(
            c,
            C::DetectorNotAssessable
                | C::ClassOutsideCalibrated
                | C::WavelengthOutsideCalibrated
                | C::ChannelsFewer
                | C::EstimateOutOfRange
                | C::HeightAboveTrained
        )
    };
    let detector_weld_only = |c: &NoteCode| matches!(c, C::SignUncertain | C::WeakEvidence | C::ChannelsFewer | C::ChannelFlat | C::HeightAboveTrained);
    reasons.iter().all(weld_only) && detector.iter().all(detector_weld_only)
}

/// What a rail's weld may be, for [`lowest_force_any_reading`].
struct Readings {
    /// The sign of the rail's weld where the detector is sure of it (no `sign-uncertain` or
    /// `weak-evidence`, a weld named on this rail): only classes of that sign on it.
    sign: Option<f64>,
    /// Whether the other rail is unseen (no channel, or a flat one): then this rail may be the
    /// smooth rail beside the other's weld, a one-sided pair's.
    other_unseen: bool,
}

/// The lowest force the calibration reads off a rail's max upward ABA `aba` (m/s²) at speed
/// v and rate fs, whatever weld it is, kN (at the record's load: `shift_kn` added), with the
/// reading it came from: over every swept class with a weld on this rail (of `may.sign`, else
/// either, a pair, one-sided or mixed; and where the other rail is unseen, the smooth rail of a
/// one-sided pair) and every swept weld length, the relation's lowest force
/// ([`Relation::lowest_force`]) at its interval's lower end. None where the class sweep has
/// no relation or a width is not finite.
fn lowest_force_any_reading(aba: f64, speed: f64, rate_hz: f64, shift_kn: f64, cal: &Calibration, quantiles: Option<(f64, f64)>, may: &Readings) -> Option<(f64, String)> {
    let rels = cal.class_relations()?;
    let mut lowest: Option<(f64, String)> = None;
    for (class, signs) in crate::relation::CLASSES {
        let possible = |s: f64| if s == 0.0 { may.other_unseen } else { may.sign.is_none_or(|k| k == s) };
        for rail in (0..2).filter(|&r| possible(signs[r])) {
            for &lambda in &rels.def.wavelengths_m {
                let used = rels.around(class.as_str(), rail, lambda, rate_hz);
                if used.is_empty() {
                    continue;
                }
                let force = used.iter().map(|(w, r)| w * r.lowest_force(aba, speed)).sum::<f64>() + shift_kn;
                let lo = force_interval(force, chain_half_width(&used, cal), quantiles).0;
                if !lo.is_finite() {
                    return None;
                }
                if lowest.as_ref().is_none_or(|(f, _)| lo < *f) {
                    let role = match (class, signs[rail]) {
                        (_, 0.0) => " (its smooth rail, the weld on the other)",
                        (Class::Mixed, s) if s > 0.0 => " (its convex rail)",
                        (Class::Mixed, _) => " (its concave rail)",
                        _ => "",
                    };
                    lowest = Some((lo, format!("{class}{role}, λ {lambda} m")));
                }
            }
        }
    }
    lowest
}

/// What to do with a side within the limit whose force interval reaches it (at this speed or,
/// for a dip, a lower one): the note (`force-interval-reaches-limit`) says where.
const WATCH: &str = "within limits, but the force interval reaches the limit: re-measure or watch it";

/// What to do with a side: within limits (or watch it, when `watch`: its interval reaches the
/// limit), not assessable, or grind with the speed restricted to the allowable speed
/// interval's lower end rounded down to 5 km/h (grind alone below `lowest_kmh`).
fn recommend(status: Status, watch: bool, allowable_lo_kmh: f64, lowest_kmh: f64) -> String {
    match status {
        Status::Ok if watch => WATCH.to_string(),
        Status::Ok => "within limits".to_string(),
        Status::NotAssessable => NOT_ASSESSABLE.to_string(),
        Status::Exceeds => {
            let v = (allowable_lo_kmh / 5.0).floor() * 5.0;
            if v >= lowest_kmh { format!("restrict speed to {v:.0} km/h and grind") } else { "grind".to_string() }
        }
    }
}

/// One side by the class sweep's relation for the detected class, side and λ at the record's
/// sample rate: ABA → the class's weld height and the rail's max force (bilinear in ln λ and
/// ln fs between the swept ones) → status → allowable speed, the speed at which the
/// relation's force at that height reaches the limit. A record the detector calls smooth is
/// read as a convex pair of the convex sweep's weld length (`sweep_definition.wavelength_m`).
fn assess_side_by_class(
    at: &ClassSide,
    aba: f64,
    speed: f64,
    limit: f64,
    cal: &Calibration,
    rels: &ClassRelations,
) -> Result<SideAssessment, OutOfDomain> {
    let side = at.name;
    let out = |quantity: &'static str, value: f64, expected: &'static str| OutOfDomain::Value { side, quantity, value, expected };
    if !(aba.is_finite() && aba >= 0.0) {
        return Err(out("the max upward ABA", aba, "a finite peak ≥ 0 m/s²"));
    }
    let RailRelations { class, sign, used } = rail_relations(at.verdict, at.rail, at.rate_hz, cal, rels);
    if used.is_empty() {
        return Err(out("the number of class relations around this weld", 0.0, "at least one swept relation"));
    }
    let blend = |f: &dyn Fn(&Relation) -> f64| used.iter().map(|(w, r)| w * f(r)).sum::<f64>();
    let readings: Vec<(f64, crate::relation::Reading)> = used.iter().map(|(w, r)| (*w, r.read(aba, speed))).collect();
    let delta = readings.iter().map(|(w, r)| w * r.delta_mm).sum::<f64>().max(0.0);
    // The calibration's force at its own load, moved by the difference in static load.
    let shift = at.shift_kn;
    let force = readings.iter().map(|(w, r)| w * r.force_kn).sum::<f64>() + shift;
    let mut notes = vec![];
    // The reading's weight carried by relations (the swept weld lengths and rates around this
    // one) whose largest weld stays below this ABA.
    let extrapolated: f64 = readings.iter().filter(|(_, r)| r.above).map(|(w, _)| w).sum();
    if extrapolated > 0.0 {
        let share = match 100.0 * extrapolated {
            p if p < 0.5 => "under 1".to_string(),
            p => format!("{p:.0}"),
        };
        // A one-sided pair's smooth rail carries no weld (no height): its relation is the rail
        // beside one.
        let (whose, what) = if sign == 0.0 {
            (format!("the smooth rail's beside the largest swept {class} weld"), "force")
        } else {
            (format!("the largest swept {class} weld's"), "height and force")
        };
        let how = if extrapolated < 1.0 {
            format!("on some of the swept weld lengths and sample rates the reading is blended from ({share} % of its weight)")
        } else {
            String::new()
        };
        notes.push(Note::new(
            NoteCode::HeightExtrapolated,
            format!("{side} rail: ABA {aba:.0} m/s² is above {whose} at this speed{}{how}: {what} extrapolated", if how.is_empty() { "" } else { " " }),
        ));
    }
    let half = chain_half_width(&used, cal);
    let quantiles_at = |v: f64| cal.spread.as_ref().and_then(|s| s.error_quantiles(v, at.load_stated));
    let spread = quantiles_at(speed);
    let interval = force_interval(force, half, spread);
    let d_lo = blend(&|r| r.delta_for_force(interval.0 - shift, speed));
    if !(delta <= MAX_WELD_MM) {
        return Err(if delta.is_finite() { OutOfDomain::Taller { side, delta_mm: delta, delta_lo_mm: d_lo } } else { out("the weld height (mm) from the class relation", delta, "at most 2 mm, the solver's weld range the relation extrapolates") });
    }
    if !(force.is_finite() && force >= 0.0) {
        return Err(out("the max contact force from the class relation", force, "a finite force ≥ 0 kN"));
    }
    if !half.is_finite() {
        return Err(out("the force interval's half-width", half, "a finite width from the cross-validated spread"));
    }
    let d_hi = blend(&|r| r.delta_for_force(interval.1 - shift, speed));
    let smallest = Smallest::of(&used, speed, rels, class);
    let status = side_status(SideReading { side, aba, force, interval_hi: interval.1, limit, smooth: at.verdict.label.class == Class::Smooth }, &smallest, &mut notes);
    // Allowable speed: where the force at this height reaches the limit (with the interval's
    // margins for its ends); not reached by the top swept speed: capped. The force at speed v
    // is the relations' blend, each at the height it reads, moved by what the reading at the
    // running speed adds to its own table (an ABA above the largest swept weld extrapolates
    // the force, where the table holds at its largest height): the curve passes through the
    // estimate, so a side over the limit has its allowable speed at or below its own.
    let top = rels.def.speeds_kmh.last().copied().unwrap_or(BRACKET_KMH.1);
    let tables = |v: f64| readings.iter().zip(&used).map(|((w, rd), (_, r))| w * r.force_at(rd.delta_mm, v)).sum::<f64>();
    let beyond = force - shift - tables(speed);
    let force_at = |v: f64| tables(v) + beyond + shift;
    let reach = |margin: &dyn Fn(f64) -> f64| crate::relation::first_speed_reaching(&rels.def.speeds_kmh, &|v| force_at(v) + margin(v) - limit);
    // The status compares the force read with the limit, the curve its recomputed blend: at
    // the limit they may differ in the last bits, and a side over it reaches it by its speed.
    let reached = match reach(&|_| 0.0) {
        Some(v) if status == Status::Exceeds => Some(v.min(speed)),
        None if status == Status::Exceeds => Some(speed),
        v => v,
    };
    // The first range over the limit from `from`: to where `excess` falls back under it, or the
    // top swept speed.
    let range_from = |from: f64, excess: &dyn Fn(f64) -> f64| (from, crate::relation::first_speed_leaving(&rels.def.speeds_kmh, excess, from).unwrap_or(top));
    // Every range over the limit: the first from where the side reaches it (a side over the
    // limit by its own speed), then those the curve enters again at higher speeds.
    let first = reached.map(|from| range_from(from, &|v| force_at(v) - limit));
    let curve = crate::relation::speed_ranges_reaching(&rels.def.speeds_kmh, &|v| force_at(v) - limit);
    let over_limit_ranges_kmh = crate::relation::over_limit_ranges(first, &curve);
    let over_limit_kmh = over_limit_ranges_kmh.first().copied();
    let was_capped = reached.is_none();
    let allowable = reached.unwrap_or(top);
    let lowest = rels.def.speeds_kmh[0];
    // The ends: the speeds at which the force, were it the interval's margin above (below)
    // the estimate, reaches the limit. With the spread (its quantiles at each speed tried), the
    // solver's force may reach the limit from an estimate of limit·exp(low) (its upper end
    // read·exp(−low)), and surely does at limit·exp(high): margins limit·(1 − exp(low)) above
    // and limit·(exp(high) − 1) below.
    let above = |v: f64| quantiles_at(v).map_or(half, |(low, _)| half.max(limit * (1.0 - low.exp())));
    let below = |v: f64| quantiles_at(v).map_or(half, |(_, high)| half.max(limit * (high.exp() - 1.0)));
    let reached_above = reach(&above);
    let a_int = (reached_above.unwrap_or(top), reach(&|v| -below(v)).unwrap_or(top));
    // The first speeds at which the force, were it the interval's margin above the estimate,
    // is over the limit: where the force may exceed.
    // (The margin varies with speed, so its first range could end before the estimate's:
    // it is taken to cover that at least.)
    let may_exceed_kmh = reached_above.map(|from| {
        let (from, to) = range_from(from, &|v| force_at(v) + above(v) - limit);
        (from, to.max(over_limit_kmh.map_or(0.0, |o| o.1)))
    });
    if was_capped {
        notes.push(Note::new(NoteCode::AllowableSpeedCapped, format!("allowable speed above the swept {top} km/h: reported as {top}")));
    }
    // "93–113 km/h", "up to 113 km/h" (from the lowest swept speed).
    let range = |(from, to): (f64, f64)| if from == 0.0 { format!("up to {to:.0} km/h") } else { format!("{from:.0}–{to:.0} km/h") };
    // Within the limit here but not at a lower speed: the force is not monotonic in speed.
    let slower_exceeds = status == Status::Ok && over_limit_kmh.is_some_and(|(from, to)| from < to && to < speed);
    let mut watch = notes.iter().any(|n| n.code == NoteCode::ForceIntervalReachesLimit);
    if status == Status::Ok && !slower_exceeds && !watch && a_int.0 < speed {
        watch = true;
        // The interval reaches the limit only at a lower speed (a dip read at speed).
        let at = may_exceed_kmh.map_or_else(String::new, |r| format!(" ({})", range(r)));
        notes.push(Note::new(
            NoteCode::ForceIntervalReachesLimit,
            format!("{side} rail: the force interval at this weld height reaches the {limit} kN limit at lower speeds{at}: a slower train may exceed; re-measure or watch this weld"),
        ));
    }
    // The speeds a slower train exceeds at (the first range over the limit, which ends below
    // the running speed since the side is within it there), and those it may exceed at.
    let slower_range = slower_exceeds.then(|| {
        let may = may_exceed_kmh.map_or_else(String::new, |m| format!("; within the force interval {}", range(m)));
        let below: Vec<String> = over_limit_ranges_kmh.iter().filter(|r| r.1 < speed).map(|&r| range(r)).collect();
        format!("{}{may}", below.join(" and "))
    });
    if let Some(ranges) = &slower_range {
        let from = if allowable == 0.0 { format!("at or below the lowest swept {lowest:.0} km/h") } else { format!("at {allowable:.0} km/h") };
        notes.push(Note::new(
            NoteCode::AllowableSpeedBelowRunning,
            format!(
                "{side} rail: within the limit at {speed:.0} km/h, but the force at this weld height reaches it {from} and is over it at {ranges}: the force of a weld the wheel flies over at speed (a dip) can fall again as the speed rises, so a train running slower over it can exceed; the height read at speed, where a dip's ABA saturates with depth, can be short of the dip's, so the interval's speeds are the safer ones to go by"
            ),
        ));
    }
    // The study's law at this rail's own height: a one-sided pair's smooth rail has none (the
    // law's speed at a vanishing height, capped as the law's speeds are).
    let reference = study_speed_kmh(cal, limit, if sign == 0.0 { 0.0 } else { delta }, BRACKET_KMH.1);
    let recommendation = if let Some(ranges) = &slower_range {
        format!("within limits at {speed:.0} km/h, but a slower train can exceed ({ranges}): grind it")
    } else {
        recommend(status, watch, a_int.0, lowest)
    };
    let master_line_force_kn = cal.master_line.line().predict(aba) + shift;
    for (quantity, value) in [
        ("the allowable speed", allowable),
        ("the allowable speed interval's lower end", a_int.0),
        ("the allowable speed interval's upper end", a_int.1),
        ("the master line's force", master_line_force_kn),
        ("the weld height interval's lower end", d_lo),
        ("the weld height interval's upper end", d_hi),
        ("the force interval's upper end", interval.1),
    ] {
        non_negative(quantity, value, "a finite value ≥ 0", &out)?;
    }
    if let Some(r) = reference {
        non_negative("the reference law's allowable speed", r, "a finite value ≥ 0", &out)?;
    }
    // The rail's own signed height: the class's sign on this rail (0 on a one-sided pair's
    // smooth rail, whose ABA was read against the weld's height on the other).
    let signed = |d: f64| sign * d;
    let (h_lo, h_hi) = if sign < 0.0 { (signed(d_hi), signed(d_lo)) } else { (signed(d_lo), signed(d_hi)) };
    Ok(SideAssessment {
        max_up_aba: aba,
        max_force_kn: force,
        max_force_interval_kn: interval,
        force_spread_factors: spread.map(crate::spread::factors),
        master_line_force_kn,
        weld_height_mm: signed(delta),
        weld_height_interval_mm: (h_lo, h_hi),
        allowable_speed_kmh: allowable,
        allowable_speed_interval_kmh: a_int,
        over_limit_kmh,
        over_limit_ranges_kmh,
        may_exceed_kmh,
        reference_allowable_speed_kmh: reference.unwrap_or(f64::NAN),
        status,
        recommendation,
        notes,
        taller_mm: None,
    })
}

/// The study's law at height `delta_mm` (a vanishing height's at 0), capped at `top_kmh`, for
/// comparison: none under a force limit other than the study's own, which its law is not for.
fn study_speed_kmh(cal: &Calibration, limit: f64, delta_mm: f64, top_kmh: f64) -> Option<f64> {
    (limit == study::FORCE_LIMIT_KN).then(|| cal.reference_law.speed_kmh(delta_mm.max(1e-9)).min(top_kmh))
}

fn assess_side(
    aba: f64,
    speed: f64,
    limit: f64,
    cal: &Calibration,
    table: &AbaTable,
    side: &'static str,
) -> Result<SideAssessment, OutOfDomain> {
    let out = |quantity: &'static str, value: f64, expected: &'static str| OutOfDomain::Value { side, quantity, value, expected };
    if !(aba.is_finite() && aba >= 0.0) {
        return Err(out("the max upward ABA", aba, "a finite peak ≥ 0 m/s²"));
    }
    let surf = &cal.force_surface;
    let reading = table.height_for(aba, speed);
    let mut notes = reading.notes;
    let delta = reading.delta_mm.max(0.0);
    if !(delta <= MAX_WELD_MM) {
        return Err(out("the weld height (mm) from the ABA table", delta, "at most 2 mm, the solver's weld range the table extrapolates"));
    }
    let force = surf.force_kn(delta, speed);
    // Positive for a validated surface at δ ≥ 0 and 0–500 km/h; finite unless δ is huge.
    if !(force.is_finite() && force >= 0.0) {
        return Err(out("the max contact force from the force surface", force, "a finite force ≥ 0 kN"));
    }
    let t = crate::stats::t_two_sided(cal.level, cal.estimator.cv_n as f64 - 1.0).unwrap_or(f64::NAN);
    let half = t * cal.estimator.cv_rms_kn * (1.0 + 1.0 / cal.estimator.cv_n as f64).sqrt();
    if !half.is_finite() {
        return Err(out("the force interval's half-width", half, "a finite width from the cross-validated spread"));
    }
    // A contact force is compressive: the interval's lower end stops at 0.
    let interval = ((force - half).max(0.0), force + half);
    let d_lo = surf.delta_for_force(interval.0, speed).max(0.0);
    let d_hi = surf.delta_for_force(interval.1, speed).max(0.0);
    let smallest = Smallest { aba: table.smallest_weld_aba(speed), delta_mm: table.deltas[0], what: "calibrated".into() };
    let status = side_status(SideReading { side, aba, force, interval_hi: interval.1, limit, smooth: false }, &smallest, &mut notes);

    // Allowable speed: the fitted law at the estimated height; a limit other than the
    // calibrated one is handled by the force surface (the speed where F(δ, v) = limit) scaled
    // onto the law.
    let law = &cal.critical_speed_law;
    let top = BRACKET_KMH.1;
    let (law_lo, law_hi) = cal.law_range_mm();
    let law_at = |d: f64| if d > 0.0 { law.speed_at(d) } else { f64::INFINITY };
    let pi_at = |d: f64| if d > 0.0 { law.speed_interval(d) } else { (f64::INFINITY, f64::INFINITY) };
    let scale = if limit == cal.force_limit_kn {
        1.0
    } else {
        let at = |lim: f64| {
            let c = &surf.coefficients;
            (lim - c[0] - c[1] * delta) / (c[2] + c[3] * delta)
        };
        let (v_new, v_cal) = (at(limit), at(cal.force_limit_kn));
        if surf.coefficients[2] + surf.coefficients[3] * delta <= 0.0 {
            // The force does not rise with speed at this height: it is at most its value at
            // rest, so the limit is reached at no speed (∞) or at any (0).
            if surf.force_kn(delta, 0.0) < limit { f64::INFINITY } else { 0.0 }
        } else if v_new <= 0.0 {
            0.0
        } else if v_cal > 0.0 && v_new.is_finite() {
            v_new / v_cal
        } else {
            // The calibrated limit is passed at any speed but the new one is not: no ratio.
            return Err(OutOfDomain::Scaling { side, limit_kn: limit, delta_mm: delta });
        }
    };
    // A scale of 0 (the limit is reached at any speed) holds even where the law says ∞.
    let scaled = |v: f64| if scale == 0.0 { 0.0 } else { v * scale };
    let mut allowable = scaled(law_at(delta));
    let mut a_int = (scaled(pi_at(d_hi).0), scaled(pi_at(d_lo).1));
    if delta > 0.0 && (delta < law_lo || delta > law_hi) {
        notes.push(Note::new(
            NoteCode::HeightOutsideLaw,
            format!("weld height {delta:.3} mm is outside the {law_lo}–{law_hi} mm the critical-speed law was fitted on"),
        ));
    }
    if allowable > top {
        notes.push(Note::new(NoteCode::AllowableSpeedCapped, format!("allowable speed above {top} km/h (the solver's validated range): reported as {top}")));
        allowable = top;
    }
    a_int = (a_int.0.min(top), a_int.1.min(top));
    let reference = study_speed_kmh(cal, limit, delta, top);
    let recommendation = recommend(status, notes.iter().any(|n| n.code == NoteCode::ForceIntervalReachesLimit), a_int.0, BRACKET_KMH.0);
    let master_line_force_kn = cal.master_line.line().predict(aba);
    for (quantity, value) in [
        ("the allowable speed", allowable),
        ("the allowable speed interval's lower end", a_int.0),
        ("the allowable speed interval's upper end", a_int.1),
    ] {
        // 0 is an answer (the limit is reached at any speed: grind); below or NaN is not.
        non_negative(quantity, value, "a speed ≥ 0 km/h", &out)?;
    }
    if let Some(r) = reference {
        non_negative("the reference law's allowable speed", r, "a speed ≥ 0 km/h", &out)?;
    }
    if !(master_line_force_kn.is_finite() && master_line_force_kn >= 0.0) {
        return Err(out("the master line's force", master_line_force_kn, "a finite force ≥ 0 kN"));
    }
    for (quantity, value) in [("the weld height interval's lower end", d_lo), ("the weld height interval's upper end", d_hi)] {
        if !value.is_finite() {
            return Err(out(quantity, value, "a finite height in mm"));
        }
    }
    if !interval.1.is_finite() {
        return Err(out("the force interval's upper end", interval.1, "a finite force"));
    }
    Ok(SideAssessment {
        max_up_aba: aba,
        max_force_kn: force,
        max_force_interval_kn: interval,
        force_spread_factors: None,
        master_line_force_kn,
        weld_height_mm: delta,
        weld_height_interval_mm: (d_lo, d_hi),
        allowable_speed_kmh: allowable,
        allowable_speed_interval_kmh: a_int,
        // The fitted law's force rises with speed: over the limit from the allowable speed on.
        over_limit_kmh: (allowable < BRACKET_KMH.1).then_some((allowable, BRACKET_KMH.1)),
        over_limit_ranges_kmh: (allowable < BRACKET_KMH.1).then_some((allowable, BRACKET_KMH.1)).into_iter().collect(),
        may_exceed_kmh: (a_int.0 < BRACKET_KMH.1).then_some((a_int.0, BRACKET_KMH.1)),
        reference_allowable_speed_kmh: reference.unwrap_or(f64::NAN),
        status,
        recommendation,
        notes,
        taller_mm: None,
    })
}
