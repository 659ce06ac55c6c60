//! The detector's verdict on one record: impact → features → class, side, weld height δ and
//! length λ per rail, and whether the record lies inside what the model was trained on.
//!
//! A record outside the trained domain (speed unknown or outside the trained speeds, sample
//! rate outside the trained rates, one ABA channel where the training had two) is still
//! answered, with a lowered confidence and the status `not-assessable`; each reason is a
//! [`NoteCode`] in `reasons` beside its human note.

use serde::Serialize;
use weldcheck_record::Record;

use crate::error::DetectError;
use crate::features::Features;
use crate::features::matched::ScanPeak;
use crate::features::wheel_path::FALLBACK_SPEED_KMH;
use crate::impact::{Impact, ImpactOptions};
use crate::label::{Class, Label};
use crate::model::{Model, Prediction};
use crate::note::{Note, NoteCode};

/// The shipped model (`data/synthetic/classifier.json`), built in so the binary works anywhere.
pub const SHIPPED_MODEL: &str = include_str!("../../data/synthetic/classifier.json");

/// The shipped model, parsed.
pub fn shipped_model() -> Result<Model, DetectError> {
    Model::from_json(SHIPPED_MODEL, std::path::Path::new("<built-in data/synthetic/classifier.json>"))
}

/// How far, relative, a record's sample rate may sit from a trained or calibrated one and
/// still count as that rate: 1 %. A logger's clock is within 100 ppm of its nominal rate, and
/// a rate computed from time stamps rounded to 10 ns over a few thousand samples is within
/// 0.01 %; 1 % holds both with room, while a different nominal rate (the common ones are at
/// least 20 % apart: 10 240, 12 800, 20 000, 25 600, 51 200 Hz) is a different measurement
/// chain with another anti-alias cut-off and another sampled peak.
pub const RATE_TOLERANCE: f64 = 0.01;

/// How far, relative, a record's speed may sit outside the trained speeds and still count as
/// inside: 0.1 %. The training draws' extremes lie within a hair of the generator's bounds
/// (60.00004 and 449.98 km/h of its 60–450: 72 000 log-uniform draws come within about
/// 3·10⁻⁵ of each end), so a record at 60 or 450 km/h is a speed the model saw; 0.1 % (0.06
/// and 0.45 km/h there) is far less than the speed changes a weld's response over.
pub const SPEED_TOLERANCE: f64 = 0.001;

/// The records a model was trained on: the ranges it may be trusted in.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct TrainedDomain {
    /// Train speeds, km/h.
    pub speed_kmh: (f64, f64),
    /// Sample rates, Hz (lowest and highest; the rates between are interpolated over).
    pub sample_rate_hz: (f64, f64),
    /// ABA channels every training record had.
    pub channels: usize,
}

impl TrainedDomain {
    /// What `weldcheck generate` drew before draws version 2 (`synth::DRAWS_VERSION`): speeds
    /// uniform in 160–420 km/h, sample rates 10.24, 12.8, 20, 25.6 and 51.2 kHz, both channels
    /// always. The shipped model was trained on such sets; the model file (format 3) records no
    /// coverage of its own, so this is the domain of every model it reads. It is fixed here, not
    /// taken from the generator's current ranges, which have since widened.
    pub const DRAWS_V1: TrainedDomain =
        TrainedDomain { speed_kmh: (160.0, 420.0), sample_rate_hz: (10_240.0, 51_200.0), channels: 2 };

    /// The domain of `model`: what its file records, else [`TrainedDomain::DRAWS_V1`].
    pub fn of(model: &Model) -> TrainedDomain {
        model.domain.clone().unwrap_or(TrainedDomain::DRAWS_V1)
    }

    /// The domain the training records span: (speed km/h, sample rate Hz, ABA channels) per
    /// record. The channels are the fewest any record had: a model that saw one-channel records
    /// was trained to judge them. None when there is no record or a value is not finite.
    pub fn of_records(records: impl IntoIterator<Item = (f64, f64, usize)>) -> Option<TrainedDomain> {
        let mut d: Option<TrainedDomain> = None;
        for (v, fs, ch) in records {
            if !(v.is_finite() && fs.is_finite()) {
                return None;
            }
            let e = d.get_or_insert(TrainedDomain { speed_kmh: (v, v), sample_rate_hz: (fs, fs), channels: ch });
            e.speed_kmh = (e.speed_kmh.0.min(v), e.speed_kmh.1.max(v));
            e.sample_rate_hz = (e.sample_rate_hz.0.min(fs), e.sample_rate_hz.1.max(fs));
            e.channels = e.channels.min(ch);
        }
        d
    }

    /// Whether the ranges are usable: finite, positive, low ≤ high, 1 or 2 channels.
    pub fn is_valid(&self) -> bool {
        let ok = |(lo, hi): (f64, f64)| lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi;
        ok(self.speed_kmh) && ok(self.sample_rate_hz) && (1..=2).contains(&self.channels)
    }

    /// The notes of every way `record` lies outside this domain, and the factor its
    /// confidence is lowered by (1 inside).
    pub fn check(&self, record: &Record) -> (Vec<Note>, f64) {
        let channels = usize::from(record.aba_left.is_some()) + usize::from(record.aba_right.is_some());
        self.check_values(record.speed_kmh, record.sample_rate_hz(), channels)
    }

    /// [`TrainedDomain::check`] of a record's speed (km/h; None when unknown), sample rate (Hz)
    /// and number of ABA channels.
    pub fn check_values(&self, speed_kmh: Option<f64>, fs: f64, channels: usize) -> (Vec<Note>, f64) {
        let mut reasons = vec![];
        let mut factor = 1.0;
        let (lo, hi) = self.speed_kmh;
        match speed_kmh {
            None => {
                reasons.push(Note::new(NoteCode::SpeedUnknown, "speed unknown (give --speed): outside what the model can judge"));
                factor *= 0.25;
            }
            Some(v) if v < lo * (1.0 - SPEED_TOLERANCE) || v > hi * (1.0 + SPEED_TOLERANCE) => {
                reasons.push(Note::new(
                    NoteCode::SpeedOutsideTrained,
                    format!("speed {v:.0} km/h outside the trained {lo:.0}–{hi:.0} km/h: not judged reliably"),
                ));
                factor *= 0.25;
            }
            Some(_) => {}
        }
        let (r_lo, r_hi) = self.sample_rate_hz;
        if fs < r_lo * (1.0 - RATE_TOLERANCE) {
            reasons.push(Note::new(
                NoteCode::SampleRateLow,
                format!("sample rate {fs:.0} Hz is below the trained {r_lo:.0}–{r_hi:.0} Hz: the high bands are lost, not judged reliably"),
            ));
            factor *= 0.5;
        } else if fs > r_hi * (1.0 + RATE_TOLERANCE) {
            reasons.push(Note::new(
                NoteCode::SampleRateHigh,
                format!("sample rate {fs:.0} Hz is above the trained {r_lo:.0}–{r_hi:.0} Hz: not judged reliably"),
            ));
            factor *= 0.5;
        }
        if channels < self.channels {
            reasons.push(Note::new(
                NoteCode::ChannelsFewer,
                format!("{channels} ABA channel(s), the model was trained on {}: the other rail is not judged", self.channels),
            ));
            factor *= 0.5;
        }
        (reasons, factor)
    }
}

/// Whether a verdict can be relied on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Judgement {
    /// Inside the trained domain.
    Judged,
    /// Outside it: see `reasons`.
    NotAssessable,
}

/// The detector's verdict on one record.
#[derive(Clone, Debug, Serialize)]
pub struct Verdict {
    /// `judged`, or `not-assessable` when the record is outside the trained domain.
    pub status: Judgement,
    /// The codes of the notes that make it not assessable (empty when judged).
    pub reasons: Vec<NoteCode>,
    /// `smooth`, `convex`, `concave`, `one-sided-convex`, `one-sided-concave` or `mixed`.
    pub class: String,
    /// `none`, `both`, `left` or `right`.
    pub side: String,
    /// The class's probability, lowered outside the trained domain.
    pub confidence: f64,
    /// Signed weld height per rail, mm: + convex, − concave, 0 where the class leaves the rail
    /// smooth; `None` for a rail without an ABA channel.
    pub left_delta_mm: Option<f64>,
    pub right_delta_mm: Option<f64>,
    /// Weld length per rail, m; `None` where the class leaves the rail smooth or it has no
    /// channel.
    pub left_lambda_m: Option<f64>,
    pub right_lambda_m: Option<f64>,
    pub impact_time_s: f64,
    /// Where the matched filters place the weld centre, m from the impact (+ after it): where
    /// a scanned event or a clip is said to lie. Of their candidates ([`weld_candidates_m`]),
    /// the one the solver's templates answer most strongly where the scan read them over the
    /// window ([`weld_by_templates`]), else the earliest ([`weld_from_impact_m`]). None for a
    /// smooth class or without the filters (no speed, too little track).
    #[serde(skip)]
    pub weld_from_impact_m: Option<f64>,
    /// Every note: what could not be measured or was assumed, and the reasons.
    pub notes: Vec<Note>,
    /// The class and side, typed.
    #[serde(skip)]
    pub label: Label,
    /// The impact the features were cut around (the one `assess` reads its peaks in).
    #[serde(skip)]
    pub impact: Impact,
    /// False when no impact stood out and the loudest moment was taken.
    #[serde(skip)]
    pub impact_found: bool,
    /// The names of the features the record had.
    #[serde(skip)]
    pub features_used: Vec<String>,
    /// The model's answer as the chain left it (every label's probability, δ and λ per rail as
    /// averaged over the sampling phases): what `evaluate --as-detect` scores.
    #[serde(skip)]
    pub prediction: Prediction,
}

impl Verdict {
    /// Signed weld height per rail, mm, [left, right].
    pub fn delta_mm(&self) -> [Option<f64>; 2] {
        [self.left_delta_mm, self.right_delta_mm]
    }

    /// Weld length per rail, m, [left, right].
    pub fn lambda_m(&self) -> [Option<f64>; 2] {
        [self.left_lambda_m, self.right_lambda_m]
    }

    /// Makes the verdict not assessable for `reasons`, notes of a domain check made outside
    /// the model (the ABA level against the calibration's smallest weld, in
    /// `weldcheck_assess::assessment::aba_level_notes`); none leaves it as it is.
    pub fn add_reasons(&mut self, reasons: Vec<Note>) {
        for n in reasons {
            if !self.reasons.contains(&n.code) {
                self.reasons.push(n.code);
            }
            self.status = Judgement::NotAssessable;
            self.notes.push(n);
        }
    }
}

/// The least probability the model must give a rail's sign for the verdict to rely on it: the
/// sign picks the relation `assess` reads the force on (convex or concave), so a sign the model
/// itself holds at less than 19 to 1 is not known. (How often this flags a rail, and how often
/// the sign is wrong on the rails it passes, `weldcheck evaluate` prints.)
pub const SIGN_CONFIDENCE: f64 = 0.95;

/// The rails whose sign the model is not sure of (see [`SIGN_CONFIDENCE`]), each a
/// `sign-uncertain` reason; only the rails the record has ABA for.
fn sign_uncertain(p: &Prediction, present: [bool; 2]) -> Vec<Note> {
    let mut notes = vec![];
    for (k, rail) in ["left", "right"].into_iter().enumerate() {
        let Some(q) = p.sign_probability(k).filter(|q| present[k] && *q < SIGN_CONFIDENCE) else { continue };
        let word = if p.label.signs()[k] > 0.0 { "convex" } else { "concave" };
        notes.push(Note::new(
            NoteCode::SignUncertain,
            format!("{rail} rail: the model gives its {word} sign a probability of {q:.3}, below {SIGN_CONFIDENCE}: the sign is not known"),
        ));
    }
    notes
}

/// Judges one record with a model: the one chain from the record to class, side, δ and λ.
///
/// # Errors
/// What feature extraction refuses (no ABA, too short, non-finite values).
pub fn judge(record: &Record, model: &Model) -> Result<Verdict, DetectError> {
    judge_cut(record, model, None)
}

/// How far from the scan's onset a scanned event's features are cut, at most, m: the ±0.3 m a
/// located event must lie within of its weld.
pub const CUT_FROM_ONSET_M: f64 = 0.3;

/// Judges a scanned event on its window (`scan::ScanEvent::window`), which the scan located at
/// `onset_s` against the record's quiet stretches: as [`judge`], except where the features are
/// cut. They are cut at the event's own impact: the strongest impact of the window whose onset
/// lies within [`CUT_FROM_ONSET_M`] of the scan's (at the scan's assumed speed when the record
/// has none), else the loudest moment there. (Sought only from 1 ms before the scan's onset,
/// the cut moved to a long one-sided weld's landing, whose residual rises more than the first
/// contact's, and its class was lost.) The window holds 1.8 m of track before the onset,
/// where a neighbour's impact (or the ring-down of the weld before, when this event is its
/// tail) may be the window's loudest, and the event must not be judged by it. In a rough run
/// the window's median envelope is the roughness the event rings in, so the test that a clip's
/// impact must stand 6 times above it often fails on a real weld, and the features are then cut
/// at the loudest moment near the onset without a `no-impact` note. An event the smooth
/// threshold calls smooth at a probability below [`WELD_ODDS`] is its likeliest weld,
/// `weak-evidence` and not assessable. The event is placed at the filters' candidate the
/// solver's templates answer most strongly where the scan read them over the window
/// (`template_z`: `scan::ScanEvent::template_z`, a value per window sample;
/// [`weld_by_templates`]), else at the earliest ([`weld_from_impact_m`]).
///
/// # Errors
/// As [`judge`].
pub fn judge_window(window: &Record, model: &Model, onset_s: f64, template_z: Option<&[f64]>) -> Result<Verdict, DetectError> {
    judge_cut(window, model, Some((onset_s, template_z)))
}

/// The smooth probability below which a scanned event is reported as a weld, though the
/// model's smooth threshold calls it smooth: even odds, where a weld becomes the likelier
/// answer. The threshold is set for a record cut at a weld site, so that at most 0.5 % of
/// smooth sites are called defective; a scanned event has already stood out of its record's
/// quiet stretches, and a track engineer would rather see the doubtful ones, marked
/// `weak-evidence` and not assessable, than lose them.
pub const WELD_ODDS: f64 = 0.5;

/// The one chain, with the scan's onset and the templates' statistic for a window.
fn judge_cut(record: &Record, model: &Model, scanned: Option<(f64, Option<&[f64]>)>) -> Result<Verdict, DetectError> {
    let onset_s = scanned.map(|s| s.0);
    let speed_kmh = record.known_speed_kmh().unwrap_or(FALLBACK_SPEED_KMH);
    let near = onset_s.map(|t| (t - CUT_FROM_ONSET_M * 3.6 / speed_kmh, t + CUT_FROM_ONSET_M * 3.6 / speed_kmh));
    let f = crate::features::extract_near(record, &ImpactOptions::default(), model.matched_filters.as_ref(), near)?;
    let mut p = model.predict(&f.values);
    let (mut reasons, factor) = TrainedDomain::of(model).check(record);
    let p_smooth = p.probabilities[crate::model::smooth_index()];
    if onset_s.is_some() && p.label.class == Class::Smooth && p_smooth < WELD_ODDS {
        p = model.as_weld(&f.values, p);
        reasons.push(Note::new(
            NoteCode::WeakEvidence,
            format!(
                "the model calls the event smooth at a probability of only {p_smooth:.2}, below even odds ({WELD_ODDS}): more likely a weld than the track's roughness, so reported as its likeliest weld, whose class and δ are uncertain"
            ),
        ));
    }
    average_over_phases(&mut p, record, model, &f, near)?;
    let mut notes = f.notes.clone();
    if !f.impact_found && onset_s.is_none() {
        let why = format!("no impact passed the detection threshold (envelope peak {:.1}× the noise floor)", f.impact.score);
        notes.push(Note::new(NoteCode::NoImpact, format!("{why}: features cut at the loudest moment")));
    }
    let signs = p.label.signs();
    let present = [record.aba_left.is_some(), record.aba_right.is_some()];
    reasons.extend(sign_uncertain(&p, present));
    let flat = crate::flat::flat_notes([&record.aba_left, &record.aba_right].map(|c| c.as_deref().map(crate::flat::Spread::of)), if onset_s.is_some() { "the event's window" } else { "the record" });
    let factor = if flat.is_empty() { factor } else { factor * 0.25 };
    reasons.extend(flat);
    let status = if reasons.is_empty() { Judgement::Judged } else { Judgement::NotAssessable };
    let mut codes: Vec<NoteCode> = reasons.iter().map(|n| n.code).collect();
    codes.dedup();
    notes.extend(reasons);
    let delta = |k: usize| present[k].then(|| if signs[k] == 0.0 { 0.0 } else { p.delta_mm[k] }).filter(|v| v.is_finite());
    let lambda = |k: usize| (present[k] && signs[k] != 0.0).then_some(p.lambda_m[k]).filter(|v| v.is_finite());
    let idx = p.label.index().unwrap_or(0);
    Ok(Verdict {
        status,
        reasons: codes,
        class: p.label.class.to_string(),
        side: p.label.side.to_string(),
        confidence: p.probabilities[idx] * factor,
        left_delta_mm: delta(0),
        right_delta_mm: delta(1),
        left_lambda_m: lambda(0),
        right_lambda_m: lambda(1),
        impact_time_s: f.impact.time_s,
        weld_from_impact_m: (p.label.class != Class::Smooth).then(|| place_weld(&record.time_s, record.known_speed_kmh().map(|v| v / 3.6), f.impact.time_s, &f.matched_peaks, scanned.and_then(|s| s.1))).flatten(),
        notes,
        label: p.label,
        impact_found: f.impact_found,
        features_used: f.used(),
        impact: f.impact,
        prediction: p,
    })
}

/// A matched filters' peak may be the weld's when it is at least this fraction of the
/// strongest of the four filter groups' (each rail's convex and concave filters).
///
/// Why: the wheelset rings after a weld at its P2 resonance (50–100 Hz), and a filter of the
/// other sign, or the other rail's, answers that ringing about as strongly as the weld's own
/// filters answer the weld, half a ring period off it (0.3–0.4 m at 200–280 km/h on stiff
/// fastenings): the strongest peak of all is then often a lobe of the ring, not the weld.
/// Lobes before the weld answer less, their window reaching into the quiet track before it,
/// so without the solver's templates the weld is the earliest peak that stands within this
/// fraction of the strongest ([`weld_from_impact_m`]; with them, [`weld_by_templates`]). Chosen
/// among 0–0.95 on the runs of seeds 33, 44 and 66 (validation) and confirmed on a fresh seed
/// 77 (data/synthetic/README.md).
pub const LOBE_RATIO: f64 = 0.8;

/// Where the matched filters place the weld centre, from the impact, m (+ after it): the
/// earliest of the four filter groups' peaks from
/// [`crate::features::matched::WELD_BEFORE_IMPACT_M`] before the impact to
/// [`crate::scan::MERGE_M`] after it ([`ScanPeak`]: each rail's convex and concave filters)
/// that reaches [`LOBE_RATIO`] of the
/// strongest. Not the strongest of all (the feature `mf_from_impact_m`), which can be a lobe
/// of the wheelset's ringing. None without the filters or where none answers (no positive
/// response).
pub fn weld_from_impact_m(peaks: &[[ScanPeak; 2]; 2]) -> Option<f64> {
    weld_candidates_m(peaks).first().copied()
}

/// The filter groups' peaks that may be the weld's, m from the impact, in order along the
/// track, each place once: those reaching [`LOBE_RATIO`] of the strongest (see
/// [`weld_from_impact_m`]). Empty without the filters or where none answers.
pub fn weld_candidates_m(peaks: &[[ScanPeak; 2]; 2]) -> Vec<f64> {
    let found = || peaks.iter().flatten().filter(|p| p.z.is_finite() && p.from_impact_m.is_finite());
    let Some(strongest) = found().map(|p| p.z).reduce(f64::max).filter(|z| *z > 0.0) else { return Vec::new() };
    let mut at: Vec<f64> = found().filter(|p| p.z >= LOBE_RATIO * strongest).map(|p| p.from_impact_m).collect();
    at.sort_by(f64::total_cmp);
    at.dedup();
    at
}

/// Which of the matched filters' candidate places (`candidates_m`, [`weld_candidates_m`]) is
/// the weld's, where the solver's templates matched against the record's own background
/// answer (`template_z`: their statistic, [`crate::scan::whitened`], with the place's
/// distance from the impact, m; NaN where not read): the candidate they answer most strongly.
///
/// Why: the wheelset rings at its P2 resonance after a weld, and a filter of the other sign
/// answers that ring half a period off the weld (0.3–0.4 m) about as strongly as the weld's
/// own filters answer the weld ([`LOBE_RATIO`]), so the earliest candidate is sometimes a
/// lobe. A template is the whole response, approach, blow and ring, of a weld of one sign, so
/// a half-period shift of it does not match as the weld's own place does. The templates are
/// not searched beyond the candidates: their nominal wheelset's ring differs from a drawn
/// system's, and a template shifted by a whole ring period can match a loud weld better than
/// in place (0.3–0.5 m early at 433 km/h on the validation runs, data/synthetic/README.md).
/// Where the templates do not answer every candidate (NaN: near a record's ends, where they
/// are not read), the earliest candidate ([`weld_from_impact_m`]): a lobe they read against
/// an unread weld would win by default.
pub fn weld_by_templates(candidates_m: &[f64], template_z: impl Fn(f64) -> f64) -> Option<f64> {
    let scored: Option<Vec<(f64, f64)>> = candidates_m.iter().map(|&x| Some((x, template_z(x))).filter(|(_, z)| z.is_finite())).collect();
    match scored {
        Some(s) => s.into_iter().reduce(|a, b| if b.1 > a.1 { b } else { a }).map(|(x, _)| x),
        None => candidates_m.first().copied(),
    }
}

/// Where a record's weld lies, m from its impact at `impact_s` ([`Verdict::weld_from_impact_m`]),
/// given its filters' `peaks`: for a scanned window with the templates' statistic at each of
/// its samples (`template_z`; the samples' times are `time_s`, at `speed_mps`), the candidate
/// [`weld_by_templates`] picks, each read within
/// [`crate::scan::whitened::READ_NEAR_S`] of travel on the window's own time base at its speed
/// (on which the scan mapped the statistic); for a record judged whole, the earliest. (A pick
/// more than [`crate::features::matched::WELD_BEFORE_IMPACT_M`] before the onset says the
/// window's impact is not this event's, and the event is put at its onset by whoever places
/// it: candidates that far are not left out first, which would place it by a wrong impact.)
fn place_weld(time_s: &[f64], speed_mps: Option<f64>, impact_s: f64, peaks: &[[ScanPeak; 2]; 2], template_z: Option<&[f64]>) -> Option<f64> {
    let all = weld_candidates_m(peaks);
    let (Some(z), Some(v)) = (template_z, speed_mps) else { return all.first().copied() };
    let t0 = time_s.first().copied().unwrap_or(0.0);
    let track_m: Vec<f64> = time_s.iter().map(|t| (t - t0) * v).collect();
    weld_by_templates(&all, |dx| crate::scan::whitened::near(z, &track_m, (impact_s + dx / v - t0) * v, v))
}

/// Replaces `p`'s δ and λ by their mean over the record and its copies delayed by fractions of
/// a sample ([`crate::phase::PHASE_COPIES`]), sized as `p`'s class and side: the record's own
/// sampling phase no longer steps the size. Every reading averaged is of the record's own
/// impact, cut the same way: a copy is cut at the impact whose onset lies within 1.5 samples
/// of the record's (`f`, the record's features), or, where the record's impact test found none,
/// at the loudest moment of the range the record's was sought in (`near`); a copy whose impact
/// test comes out otherwise than the record's, whose cut lies more than 1.5 samples from the
/// record's, or whose ABA overflows ([`crate::phase::Shifter::delayed`]) is left out. The
/// class, side and probabilities stay the record's as sampled: the smooth threshold and the
/// confidences were set on records read once.
fn average_over_phases(p: &mut Prediction, record: &Record, model: &Model, f: &Features, near: Option<(f64, f64)>) -> Result<(), DetectError> {
    if p.label.class == Class::Smooth {
        return Ok(());
    }
    let Some(shifter) = crate::phase::Shifter::new(record) else { return Ok(()) };
    let sample_s = 1.0 / record.sample_rate_hz();
    let at = if f.impact_found { Some((f.impact.time_s - 1.5 * sample_s, f.impact.time_s + 1.5 * sample_s)) } else { near };
    let (mut delta, mut lambda, mut copies) = (p.delta_mm, p.lambda_m, 1.0);
    for d in crate::phase::phase_delays().skip(1) {
        let Some(copy) = shifter.delayed(d) else { continue };
        let fc = crate::features::extract_near(&copy, &ImpactOptions::default(), model.matched_filters.as_ref(), at)?;
        if fc.impact_found != f.impact_found || (fc.impact.time_s - f.impact.time_s).abs() > 1.5 * sample_s {
            continue;
        }
        let (dc, lc) = model.size(&fc.values, p.label);
        for k in 0..2 {
            delta[k] += dc[k];
            lambda[k] += lc[k];
        }
        copies += 1.0;
    }
    p.delta_mm = delta.map(|v| v / copies);
    p.lambda_m = lambda.map(|v| v / copies);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shipped model's domain is its draws' extremes, a hair inside 60–450 km/h: a record
    /// at 60 or 450 km/h is inside it, one at 59 or 451 km/h is not.
    #[test]
    fn the_trained_speeds_ends_are_inside_and_a_kilometre_an_hour_beyond_is_not() {
        let d = TrainedDomain { speed_kmh: (60.00004, 449.981), sample_rate_hz: (2_000.0, 51_200.0), channels: 1 };
        let outside = |v: f64| d.check_values(Some(v), 25_600.0, 2).0.iter().any(|n| n.code == NoteCode::SpeedOutsideTrained);
        assert!(!outside(60.0) && !outside(450.0) && !outside(200.0));
        assert!(outside(59.0) && outside(451.0));
    }
    use crate::label::{Class, DefectSide};

    /// A quiet two-channel record at `fs` Hz and `speed` km/h.
    fn record(fs: f64, speed: Option<f64>, channels: usize) -> Record {
        let n = 2048;
        let mut r = Record::new((0..n).map(|i| i as f64 / fs).collect());
        r.aba_left = Some(vec![0.0; n]);
        r.aba_right = (channels == 2).then(|| vec![0.0; n]);
        r.speed_kmh = speed;
        r
    }

    fn codes(r: &Record) -> Vec<NoteCode> {
        TrainedDomain::DRAWS_V1.check(r).0.iter().map(|n| n.code).collect()
    }

    /// The weld is the earliest filter group's peak within [`LOBE_RATIO`] of the strongest: a
    /// strongest peak that is a ring's lobe after the weld does not place it, a weaker earlier
    /// one below the ratio does not either; a group the trace lacks (NaN) is no peak, and a
    /// record no filter answers has no place.
    #[test]
    fn the_weld_is_the_earliest_peak_near_the_strongest() {
        let pk = |from_impact_m: f64, z: f64| ScanPeak { z, from_impact_m };
        let lobe = [[pk(-0.17, 41.8), pk(0.21, 41.8)], [pk(0.21, 42.4), pk(-0.14, 39.0)]];
        assert_eq!(weld_from_impact_m(&lobe), Some(-0.17));
        let weak_early = [[pk(-0.5, 0.7 * 20.0), pk(0.02, 20.0)], [ScanPeak::NAN, pk(0.4, 19.0)]];
        assert_eq!(weld_from_impact_m(&weak_early), Some(0.02));
        let one_rail = [[pk(0.1, 5.0), pk(-0.2, 4.5)], [ScanPeak::NAN; 2]];
        assert_eq!(weld_from_impact_m(&one_rail), Some(-0.2));
        assert_eq!(weld_from_impact_m(&[[pk(0.1, -3.0), pk(0.2, -1.0)], [ScanPeak::NAN; 2]]), None);
        assert_eq!(weld_from_impact_m(&[[ScanPeak::NAN; 2]; 2]), None);
    }

    /// The candidates are the peaks within [`LOBE_RATIO`] of the strongest, in order, each
    /// place once; the templates pick the one they answer most strongly, and where they do not
    /// answer every one (NaN), the earliest stands.
    #[test]
    fn the_templates_pick_among_the_peaks_near_the_strongest() {
        let pk = |from_impact_m: f64, z: f64| ScanPeak { z, from_impact_m };
        let lobe = [[pk(0.21, 41.8), pk(-0.17, 41.8)], [pk(0.21, 42.4), pk(-0.5, 20.0)]];
        assert_eq!(weld_candidates_m(&lobe), vec![-0.17, 0.21]);
        let answer = |at: f64| move |x: f64| if (x - at).abs() < 1e-9 { 9.0 } else { 4.0 };
        assert_eq!(weld_by_templates(&[-0.17, 0.21], answer(0.21)), Some(0.21));
        assert_eq!(weld_by_templates(&[-0.17, 0.21], answer(-0.17)), Some(-0.17));
        assert_eq!(weld_by_templates(&[-0.17, 0.21], |_| f64::NAN), Some(-0.17));
        assert_eq!(weld_by_templates(&[-0.17, 0.21], |x| if x > 0.0 { 9.0 } else { f64::NAN }), Some(-0.17));
        assert_eq!(weld_by_templates(&[], |_| 1.0), None);
        assert!(weld_candidates_m(&[[ScanPeak::NAN; 2]; 2]).is_empty());
    }

    /// A scanned window's weld is the candidate its templates answer, read on the window's own
    /// time base (a window 3.7 s into its record, at 20 m/s, 2 cm a sample); a record judged
    /// whole, or a window without the templates, takes the earliest.
    #[test]
    fn a_scanned_window_is_placed_where_its_templates_answer() {
        let time_s: Vec<f64> = (0..200).map(|i| 3.7 + i as f64 * 1e-3).collect();
        // The impact 1.5 m into the window (3.775 s); the templates peak 0.2 m after it.
        let z: Vec<f64> = (0..200).map(|i| 10.0 - (i as f64 * 0.02 - 1.7).abs()).collect();
        let pk = |from_impact_m: f64| ScanPeak { z: 10.0, from_impact_m };
        let peaks = [[pk(-0.15), pk(0.2)], [ScanPeak::NAN; 2]];
        assert_eq!(place_weld(&time_s, Some(20.0), 3.775, &peaks, Some(&z)), Some(0.2));
        assert_eq!(place_weld(&time_s, Some(20.0), 3.775, &peaks, None), Some(-0.15));
        // (Read on the record's time base, not the window's, both would lie 74 m past the
        // statistic and neither be answered: the first assertion fails.) Templates answering
        // the earlier candidate pick it; without a speed, the earliest.
        let z_early: Vec<f64> = (0..200).map(|i| 10.0 - (i as f64 * 0.02 - 1.35).abs()).collect();
        assert_eq!(place_weld(&time_s, Some(20.0), 3.775, &peaks, Some(&z_early)), Some(-0.15));
        assert_eq!(place_weld(&time_s, None, 3.775, &peaks, Some(&z)), Some(-0.15));
    }

    #[test]
    fn a_domain_spans_its_records_and_takes_their_fewest_channels() {
        let d = TrainedDomain::of_records([(200.0, 25_600.0, 2), (80.0, 51_200.0, 1), (300.0, 2_000.0, 2)]).unwrap();
        assert_eq!(d, TrainedDomain { speed_kmh: (80.0, 300.0), sample_rate_hz: (2_000.0, 51_200.0), channels: 1 });
        assert!(d.is_valid());
        assert_eq!(TrainedDomain::of_records([]), None);
        assert_eq!(TrainedDomain::of_records([(f64::NAN, 25_600.0, 2)]), None);
        assert!(!TrainedDomain { channels: 3, ..d.clone() }.is_valid());
        assert!(!TrainedDomain { speed_kmh: (300.0, 80.0), ..d }.is_valid());
        // The shipped model records the second draws' domain: 60–450 km/h, 2–52 kHz, one channel.
        let shipped = TrainedDomain::of(&shipped_model().unwrap());
        assert_ne!(shipped, TrainedDomain::DRAWS_V1);
        assert!(shipped.speed_kmh.0 < 61.0 && shipped.speed_kmh.1 > 449.0, "{shipped:?}");
        assert!(shipped.sample_rate_hz.0 <= 2_000.0 && shipped.sample_rate_hz.1 > 51_200.0, "{shipped:?}");
        assert_eq!(shipped.channels, 1);
    }

    #[test]
    fn the_trained_domain_is_that_of_the_first_draws() {
        assert_eq!(TrainedDomain::DRAWS_V1.speed_kmh, (160.0, 420.0));
        assert_eq!(TrainedDomain::DRAWS_V1.sample_rate_hz, (10_240.0, 51_200.0));
        assert!(codes(&record(25_600.0, Some(300.0), 2)).is_empty());
        // The trained rates' ends, and a clock 0.5 % off, are inside.
        assert!(codes(&record(10_240.0 * 0.995, Some(160.0), 2)).is_empty());
        assert!(codes(&record(51_200.0, Some(420.0), 2)).is_empty());
    }

    #[test]
    fn each_way_out_of_the_domain_has_its_code() {
        assert_eq!(codes(&record(25_600.0, None, 2)), [NoteCode::SpeedUnknown]);
        assert_eq!(codes(&record(25_600.0, Some(67.0), 2)), [NoteCode::SpeedOutsideTrained]);
        assert_eq!(codes(&record(25_600.0, Some(430.0), 2)), [NoteCode::SpeedOutsideTrained]);
        assert_eq!(codes(&record(2_000.0, Some(300.0), 2)), [NoteCode::SampleRateLow]);
        assert_eq!(codes(&record(10_000.0, Some(300.0), 2)), [NoteCode::SampleRateLow]);
        assert_eq!(codes(&record(96_000.0, Some(300.0), 2)), [NoteCode::SampleRateHigh]);
        assert_eq!(codes(&record(25_600.0, Some(300.0), 1)), [NoteCode::ChannelsFewer]);
        let (_, factor) = TrainedDomain::DRAWS_V1.check(&record(2_000.0, Some(67.0), 1));
        assert_eq!(factor, 0.25 * 0.5 * 0.5);
    }

    /// A prediction of `label` with these probabilities (by [`Label::all`] order).
    fn prediction(label: Label, probabilities: Vec<f64>) -> Prediction {
        Prediction { label, probabilities, delta_mm: [0.0; 2], lambda_m: [f64::NAN; 2] }
    }

    #[test]
    fn a_rail_whose_sign_the_model_is_unsure_of_is_not_assessable() {
        let all = Label::all();
        let at = |class: Class, side: DefectSide| all.iter().position(|l| *l == Label { class, side }).unwrap();
        let convex = all[at(Class::Convex, DefectSide::Both)];
        let mut q = vec![0.0; all.len()];
        // Convex on both rails 0.6; a left one-sided convex weld 0.3 (convex on the left only);
        // concave on both 0.1. Left: convex 0.9; right: convex 0.6.
        q[at(Class::Convex, DefectSide::Both)] = 0.6;
        q[at(Class::OneSidedConvex, DefectSide::Left)] = 0.3;
        q[at(Class::Concave, DefectSide::Both)] = 0.1;
        let p = prediction(convex, q.clone());
        assert!((p.sign_probability(0).unwrap() - 0.9).abs() < 1e-12);
        assert!((p.sign_probability(1).unwrap() - 0.6).abs() < 1e-12);
        let codes = |p: &Prediction, present| sign_uncertain(p, present).iter().map(|n| n.code).collect::<Vec<_>>();
        assert_eq!(codes(&p, [true, true]), [NoteCode::SignUncertain, NoteCode::SignUncertain]);
        // A rail without ABA is not judged, so not flagged.
        assert_eq!(codes(&p, [true, false]), [NoteCode::SignUncertain]);
        // Sure of both signs: nothing. A mixed pair's rails are checked each on its own sign.
        let mut sure = vec![0.0; all.len()];
        sure[at(Class::Convex, DefectSide::Both)] = 0.97;
        sure[at(Class::OneSidedConvex, DefectSide::Right)] = 0.03;
        assert!(codes(&prediction(convex, sure), [true, true]).is_empty());
        let mixed = all[at(Class::Mixed, DefectSide::Left)];
        let mut m = vec![0.0; all.len()];
        m[at(Class::Mixed, DefectSide::Left)] = 0.9;
        m[at(Class::Convex, DefectSide::Both)] = 0.1;
        let p = prediction(mixed, m);
        // The convex pair's 0.1 backs the mixed pair's convex rail only.
        for k in 0..2 {
            let want = if mixed.signs()[k] > 0.0 { 1.0 } else { 0.9 };
            assert!((p.sign_probability(k).unwrap() - want).abs() < 1e-12, "rail {k}");
        }
        // So only the concave rail (0.9) is in doubt.
        let notes = sign_uncertain(&p, [true, true]);
        let concave_rail = if mixed.signs()[0] < 0.0 { "left" } else { "right" };
        assert!(notes.len() == 1 && notes[0].message.starts_with(concave_rail), "{notes:?}");
        // A smooth rail has no sign to doubt.
        let one = all[at(Class::OneSidedConvex, DefectSide::Left)];
        assert_eq!(prediction(one, q).sign_probability(1), None);
    }
}
