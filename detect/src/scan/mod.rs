//! Scanning a record of any length for every weld event, on either rail.
//!
//! The record is fed block by block ([`Scanner::push`]) and held a stretch at a time: a core
//! of [`CORE_SAMPLES`] samples with [`CONTEXT_M`] of track either side, so memory does not
//! grow with the record. On the held stretch each side's ABA is high-passed at 30 Hz (from
//! its first period's mean level, [`crate::signal::high_pass_settled`]) and turned into a
//! 1 ms moving-RMS envelope (as [`crate::impact`] does), and so is what a linear predictor of
//! it does not predict ([`innovation`]: a weld's ring-down fills the envelope for metres, not
//! the residual); the threshold of each block of track comes from the quiet blocks around it
//! ([`floor`]). With the model's matched filters,
//! their detection statistic along the record (the strongest filter's response, in background
//! standard deviations) is a third channel with its own threshold: it finds the welds that
//! ring no harder than the roughness. So, beside them, is the solver's own weld responses at the
//! record's speed matched against the record's own background ([`whitened`]: a long record
//! holds hundreds of metres of it, while the model's filters are whitened by a training set's),
//! read away from the stretches the envelopes and residuals find. A stretch where any channel passes its threshold is a
//! candidate, candidates closer than [`MERGE_M`] are one stretch ([`candidates`]), and a
//! stretch holding more than one impact is split into one event per impact ([`split`]: two
//! welds 2.5 m apart whose ring-downs touch are two events).
//!
//! Each event is then judged on its own window, cut the same way whatever the record's
//! length: [`BEFORE_M`] of track before its onset and [`AFTER_M`] after it, the geometry of
//! the training records (the solver's run starts 1.8 m before the weld and `generate` ends
//! it 1.0 m after), so every statistic the features use (the envelope's median, the
//! high-pass's start, the paths' and matched filters' segments) is local to the window and
//! the event's features and δ do not depend on how much record lies before or after it.
//!
//! A record no longer than that window ([`is_one_window`]: every training clip, the README's
//! example) is not scanned: it is one event, judged whole exactly as before.
//!
//! Distances come from an odometer column (`position_m`, `position_km`) when the record has
//! one, else from a speed column (integrated), else from the record's speed; without any, the
//! scan works at an assumed speed and reports no position.

pub mod candidates;
pub mod floor;
pub mod innovation;
pub mod split;
pub mod track;
pub mod whitened;

use weldcheck_record::{Block, Record, Side};

use crate::error::DetectError;
use crate::features::matched::{FilterBank, Trace};
use crate::features::wheel_path::FALLBACK_SPEED_KMH;
use crate::impact::ImpactOptions;
use crate::note::{Note, NoteCode};
use crate::verdict::{Judgement, TrainedDomain};
use crate::signal::{high_pass_settled, moving_rms};
use candidates::{SideSignal, candidates};
use floor::Blocks;
pub use track::{Distance, Scanned, Track, record_blocks};

/// Track before an event's onset in its window, m: where the solver starts a training run
/// (`RunParams::start_before_weld_m`).
pub const BEFORE_M: f64 = 1.8;
/// Track after an event's onset in its window, m: where `generate` ends a training run
/// (`END_AFTER_WELD_M`).
pub const AFTER_M: f64 = 1.0;
/// Candidates closer than this are one stretch, and peaks of a stretch closer than this one
/// impact ([`split`]), m: the part of an event's window after its onset, so a second weld
/// within it lies inside the first's window anyway. The wheel–rail ring-down of one impact
/// (the P2 resonance, 50–100 Hz, damped within a few periods: about 30 ms) spans about 1 m of
/// track at 110 km/h and more above (2.5 m at 300 km/h); there the split's dip rule, not this
/// distance, tells a second impact from the first's tail.
pub const MERGE_M: f64 = AFTER_M;
/// Track held either side of the core, m: the floor's half span, an event's window and a
/// merge distance, so every candidate of the core sees the same blocks and window as in the
/// whole record.
pub const CONTEXT_M: f64 = 0.5 * floor::FLOOR_SPAN_M + BEFORE_M + AFTER_M + MERGE_M;
/// Samples of the core scanned at a time: 2¹⁹ (20 s at 25.6 kHz), about 40 MB held with its
/// context and work arrays.
pub const CORE_SAMPLES: usize = 1 << 19;
/// The most context held, samples (a train nearly at a stop covers little track per sample).
pub const MAX_CONTEXT_SAMPLES: usize = CORE_SAMPLES;
/// The slowest speed of the training records, km/h (`synth::SPEED_RANGE_KMH`): a record of
/// unknown speed is one window when it is at most the window's length at this speed.
pub const SLOWEST_KMH: f64 = crate::synth::SPEED_RANGE_KMH.0;
/// How far the stated speed may be from the true one (the reader's speed tolerance): a record
/// up to this much longer than one window is still one.
pub const LENGTH_TOLERANCE: f64 = weldcheck_record::SPEED_TOLERANCE;

/// The record's first stretch where the envelopes and the matched statistic are not read, in
/// time constants of the scan's high-pass (16 ms at 30 Hz): its start, read from the first
/// period's mean level, is the level only to within the vibration that does not average out
/// over that period, and what is left of that error, decaying, is 5 % of it after three time
/// constants. The prediction residuals are read there: a predictor reads that smooth decay as
/// the signal's own past.
pub const START_SETTLE_TIME_CONSTANTS: f64 = 3.0;

/// The cut-off of the scan's high-pass at sample rate `fs`, Hz: the impact finder's, at most a
/// fifth of the rate.
fn scan_highpass_hz(fs: f64) -> f64 {
    ImpactOptions::default().highpass_hz.min(0.2 * fs)
}

/// The time at a scanned record's start in which only the prediction residuals are read, s:
/// three time constants of the scan's high-pass ([`START_SETTLE_TIME_CONSTANTS`], 16 ms at
/// 30 Hz).
pub fn settling_start_s(fs: f64) -> f64 {
    START_SETTLE_TIME_CONSTANTS / (std::f64::consts::TAU * scan_highpass_hz(fs))
}

/// The envelope's half window at sample rate `fs`, samples (the impact finder's 1 ms envelope).
fn envelope_half(fs: f64) -> usize {
    ((ImpactOptions::default().envelope_ms * 1e-3 * fs * 0.5).round() as usize).max(1)
}

/// The samples at a scanned record's start in which no onset is sought: until the prediction
/// residuals' envelope has a full past ([`innovation::first_residual`] and half a window;
/// about 4.7 ms at 25.6 kHz, 4.4 ms at 2048 Hz).
pub fn unsearched_start_samples(fs: f64) -> usize {
    innovation::first_residual(fs) + envelope_half(fs)
}

/// How a record is scanned.
#[derive(Clone, Debug, PartialEq)]
pub struct ScanOptions {
    /// Threshold of the ABA envelopes above the quiet blocks' median peak, in their robust
    /// spreads ([`floor::quiet_threshold`]).
    pub threshold_sigmas: f64,
    /// The same for the matched filters' statistic.
    pub matched_sigmas: f64,
    /// The same for the prediction residuals' envelopes ([`innovation`]).
    pub residual_sigmas: f64,
    /// The same for the solver's templates matched against the record's own background
    /// ([`whitened`]).
    pub whitened_sigmas: f64,
}

impl Default for ScanOptions {
    fn default() -> Self {
        ScanOptions { threshold_sigmas: 6.0, matched_sigmas: 6.0, residual_sigmas: 7.0, whitened_sigmas: 6.0 }
    }
}

impl ScanOptions {
    /// Checks the options; the error names the option and its range.
    pub fn validate(&self) -> Result<(), DetectError> {
        for (name, t) in [("threshold_sigmas", self.threshold_sigmas), ("matched_sigmas", self.matched_sigmas), ("residual_sigmas", self.residual_sigmas), ("whitened_sigmas", self.whitened_sigmas)] {
            if !(t.is_finite() && (0.0..=1e6).contains(&t)) {
                return Err(DetectError::Option { name, value: t, expected: "0–1e6" });
            }
        }
        Ok(())
    }
}

/// One event found by the scan, with its window cut from the record.
#[derive(Clone, Debug)]
pub struct ScanEvent {
    /// Onset time, s (record time base).
    pub time_s: f64,
    /// Distance of the onset from the record's first sample, m; None when the record has no
    /// speed or odometer.
    pub position_m: Option<f64>,
    /// The side whose envelope passed its threshold by more.
    pub side: Side,
    /// The envelope peak over its threshold.
    pub over_threshold: f64,
    /// The event's window as a record (times as in the record, the window's mean speed).
    pub window: Record,
    /// Distance of each window sample from the record's first sample, m.
    pub window_distance_m: Vec<f64>,
    /// The solver's templates matched against the record's own background ([`whitened`]) at
    /// each window sample, taken as a weld centre, in background standard deviations: read
    /// there whatever the gates (a loud weld's own answer is what places it,
    /// [`crate::verdict::weld_by_templates`]); NaN where a template and the whitening's reach
    /// do not fit inside the held track (near a record's ends, [`whitened::statistic`]), None
    /// where the record's templates are not read (a varying speed, too short a record).
    pub template_z: Option<Vec<f64>>,
}

impl ScanEvent {
    /// The distance from the record's start of a time inside the window, m (None without a
    /// speed or odometer).
    pub fn position_at(&self, time_s: f64, known: bool) -> Option<f64> {
        let i = self.window.time_s.partition_point(|&t| t < time_s).min(self.window.len().saturating_sub(1));
        known.then(|| self.window_distance_m[i])
    }
}

/// One block of the scanned record, for a run map: where it lies and how loud each side is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TracePoint {
    /// Distance of the block's first sample from the record's start, m (at the assumed speed
    /// when the record has none).
    pub position_m: f64,
    /// Time of the block's first sample, s.
    pub time_s: f64,
    /// Per side [left, right]: largest envelope in the block, m/s² (NaN without a channel).
    pub envelope: [f64; 2],
    /// Per side: the detection threshold, m/s².
    pub threshold: [f64; 2],
    /// The matched filters' statistic: its largest in the block and its threshold, background
    /// standard deviations (NaN without the filters).
    pub matched: f64,
    pub matched_threshold: f64,
}

/// What to say of a scanned record in which no event was found ([`TracePoint`]s of its
/// blocks): where it spans less track than a block's threshold is read over
/// ([`floor::FLOOR_SPAN_M`]), its quiet blocks may be too few to read the threshold from, and
/// welds a few metres apart, ringing through most of it, can raise the envelopes' threshold
/// above themselves (the prediction residuals, [`innovation`], find most such welds).
pub fn no_event_notes(trace: &[TracePoint]) -> Vec<Note> {
    let (Some(first), Some(last)) = (trace.first(), trace.last()) else { return Vec::new() };
    let span_m = last.position_m - first.position_m;
    if span_m >= floor::FLOOR_SPAN_M {
        return Vec::new();
    }
    vec![Note::new(
        NoteCode::FloorSpanShort,
        format!(
            "the record spans {span_m:.1} m of track, less than the {:.0} m its detection threshold is read over: welds a few metres apart ring through most of so short a record and can raise the threshold above themselves, so one may be missed (a longer record around them reads them)",
            floor::FLOOR_SPAN_M
        ),
    )]
}

/// The answer for a scanned record in which no event was found ([`no_event_verdict`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct NoEventVerdict {
    /// `judged` where the scan covered a record inside the model's trained domain, else
    /// `not-assessable`.
    pub status: Judgement,
    /// Why it is not assessable (the codes of the domain's notes).
    pub reasons: Vec<NoteCode>,
    /// The domain's notes, a one-channel record's missing rail, then [`no_event_notes`].
    pub notes: Vec<Note>,
    /// Whether the record's positions are measured (a speed or an odometer), for its picture.
    #[serde(skip)]
    pub distance_known: bool,
}

/// The answer for a record in which the scan found no event: finding none is an answer only
/// where the detector could have found one, so a record outside `domain` (speed unknown or, at
/// any of its samples, outside the trained speeds; sample rate outside the trained rates;
/// fewer channels: the checks of every event, [`TrainedDomain::check_values`]) is
/// `not-assessable` with those reasons, not cleared; a one-channel record's answer is its
/// recorded rail's, and a note says the other was not scanned. `scanned`: what the scan
/// covered, `trace`: its blocks.
pub fn no_event_verdict(trace: &[TracePoint], scanned: &Scanned, domain: &TrainedDomain) -> NoEventVerdict {
    // The speed furthest outside the trained range (a speed column can leave it for a stretch).
    let speed = scanned.speed_range_kmh.map(|(lo, hi)| if lo < domain.speed_kmh.0 { lo } else { hi });
    let channels = scanned.channels.iter().filter(|&&c| c).count();
    let (mut notes, _) = domain.check_values(speed, scanned.sample_rate_hz, channels);
    notes.extend(crate::flat::scan_flat_notes(scanned.dead));
    let reasons: Vec<NoteCode> = notes.iter().map(|n| n.code).collect();
    let status = if reasons.is_empty() { Judgement::Judged } else { Judgement::NotAssessable };
    if channels == 1 {
        let missing = if scanned.channels[0] { Side::Right } else { Side::Left };
        notes.push(Note::new(NoteCode::ChannelMissing, format!("{missing} rail: no ABA in the record, so no weld on it was sought: the answer is the other rail's")));
    }
    notes.extend(no_event_notes(trace));
    let fs = scanned.sample_rate_hz;
    let (unsearched_s, settling_s) = (unsearched_start_samples(fs) as f64 / fs, settling_start_s(fs));
    let at = |s: f64| scanned.speed_range_kmh.map_or_else(String::new, |(lo, _)| format!(" ({:.1} m at {lo:.0} km/h)", lo / 3.6 * s));
    notes.push(Note::new(
        NoteCode::StartNotSearched,
        format!(
            "the record's first {:.1} ms{} were not searched for an impact, and its first {:.0} ms{} only on the prediction residuals, where the scan's high-pass settles: a weld there may be missed (a record started a few metres before the first weld reads it)",
            1e3 * unsearched_s,
            at(unsearched_s),
            1e3 * settling_s,
            at(settling_s)
        ),
    ));
    NoEventVerdict { status, reasons, notes, distance_known: scanned.distance.known() }
}

/// The answer for the track outside the events of a scanned record that has some, where a
/// rail's channel is flat over the whole record or a stretch of it
/// ([`crate::flat::scan_flat_notes`]): `not-assessable` with `channel-flat`, since no weld on
/// that rail there could be found; None where no channel is.
pub fn flat_stretch_verdict(scanned: &Scanned) -> Option<NoEventVerdict> {
    let notes = crate::flat::scan_flat_notes(scanned.dead);
    (!notes.is_empty()).then(|| NoEventVerdict { status: Judgement::NotAssessable, reasons: vec![NoteCode::ChannelFlat], notes, distance_known: scanned.distance.known() })
}

/// Whether a record is one event window long (see the module doc): judged whole, not scanned.
pub fn is_one_window(record: &Record) -> bool {
    let span_s = match (record.time_s.first(), record.time_s.last()) {
        (Some(a), Some(b)) => b - a,
        _ => return true,
    };
    let v = record.known_speed_kmh().unwrap_or(SLOWEST_KMH);
    span_s * v / 3.6 <= (BEFORE_M + AFTER_M) * (1.0 + LENGTH_TOLERANCE)
}

/// The held stretch on the track grid at its mean speed, and that speed, km/h. None without
/// ABA or a speed.
fn held_trace(tr: &mut Track) -> Option<(Trace, f64)> {
    let v = tr.mean_speed_kmh(0, tr.len()).unwrap_or(f64::NAN);
    if !(v.is_finite() && v > 0.0 && (tr.aba[0].is_some() || tr.aba[1].is_some())) {
        return None;
    }
    // The held samples lent to a record for the trace (moved, not copied) and moved back.
    let mut rec = Record::new(std::mem::take(&mut tr.time_s));
    rec.aba_left = tr.aba[0].take();
    rec.aba_right = tr.aba[1].take();
    let trace = crate::features::matched::trace(&rec, Some(v), None);
    (tr.time_s, tr.aba[0], tr.aba[1]) = (rec.time_s, rec.aba_left, rec.aba_right);
    Some((trace?, v))
}

/// The slowest and fastest speeds of the held stretch, km/h: its speed column's, else (an
/// odometer without a speed stated) what its odometer reads ([`Track::odometer_speed_kmh`])
/// every twice [`track::ODOMETER_SPAN_M`] along it (at its middle when it is shorter);
/// infinite (no reading) where it has neither.
fn held_speed_range(tr: &Track) -> (f64, f64) {
    let range = |v: &mut dyn Iterator<Item = f64>| v.filter(|v| v.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    let stated = range(&mut tr.speed_kmh.iter().copied());
    let (Some(&first), Some(&last)) = (tr.distance_m.first(), tr.distance_m.last()) else { return stated };
    if stated.0.is_finite() || tr.source != Some(Distance::Odometer) {
        return stated;
    }
    let step = 2.0 * track::ODOMETER_SPAN_M;
    let n = ((last - first) / step).floor().max(1.0) as usize;
    let at = |k: usize| if n == 1 { 0.5 * (first + last) } else { first + track::ODOMETER_SPAN_M + k as f64 * step };
    range(&mut (0..n).filter_map(|k| tr.odometer_speed_kmh(at(k))))
}

/// A statistic on the held stretch's grid (`held_trace`) read at each held sample.
fn on_held_samples(tr: &Track, trace: &Trace, v: f64, z: &[f64]) -> Vec<f64> {
    on_held_range(tr, trace, v, z, 0..tr.len())
}

/// [`on_held_samples`] over the held samples `range` only (an event's window).
fn on_held_range(tr: &Track, trace: &Trace, v: f64, z: &[f64], range: std::ops::Range<usize>) -> Vec<f64> {
    let t0 = tr.time_s[0];
    tr.time_s[range].iter().map(|t| trace.index_of((t - t0) * v / 3.6).map_or(f64::NAN, |k| z[k])).collect()
}

/// The scan of one record, fed block by block.
pub struct Scanner<'a> {
    /// The model's matched filters, read along the record beside the ABA envelope.
    bank: Option<&'a FilterBank>,
    opts: ScanOptions,
    /// Metadata and source the event windows carry.
    template: Record,
    speed_kmh: Option<f64>,
    track: Track,
    /// Record index of the first sample not yet scanned as a core.
    core_lo: usize,
    trace: Vec<TracePoint>,
    /// Envelope half window, samples (set by the first scan).
    half: Option<usize>,
    events: usize,
}

impl<'a> Scanner<'a> {
    /// A scan of the record whose metadata, source and speed (`None`: a speed or odometer
    /// column, or none) are `template`'s, with the model's matched filters when it has them.
    pub fn new(template: &Record, opts: ScanOptions, bank: Option<&'a FilterBank>) -> Result<Scanner<'a>, DetectError> {
        opts.validate()?;
        let mut t = Record::new(vec![]);
        t.source = template.source.clone();
        t.metadata = template.metadata.clone();
        Ok(Scanner { bank, opts, speed_kmh: template.speed_kmh, template: t, track: Track::default(), core_lo: 0, trace: Vec::new(), half: None, events: 0 })
    }

    /// How the scan measures distance (known after the first block).
    pub fn distance(&self) -> Option<Distance> {
        self.track.source
    }

    /// What the samples fed so far span: the distance's source, the speeds judged at, the
    /// sample rate and the channels.
    pub fn scanned(&self) -> Scanned {
        self.track.scanned()
    }

    /// The blocks scanned so far, in order.
    pub fn trace(&self) -> &[TracePoint] {
        &self.trace
    }

    /// Takes the trace gathered so far (a caller drawing as it goes keeps memory bounded).
    pub fn take_trace(&mut self) -> Vec<TracePoint> {
        std::mem::take(&mut self.trace)
    }

    /// Events found so far.
    pub fn events(&self) -> usize {
        self.events
    }

    /// Adds a block; returns the events of every core the held track now covers, in order.
    pub fn push(&mut self, block: Block) -> Result<Vec<ScanEvent>, DetectError> {
        for a in block.aba.iter().flatten() {
            if let Some(i) = a.iter().position(|v| !v.is_finite()) {
                return Err(DetectError::record(self.template.name(), format!("sample {}: ABA not finite", self.track.end() + i)));
            }
        }
        self.track.push(block, self.speed_kmh, FALLBACK_SPEED_KMH).map_err(|m| DetectError::record(self.template.name(), m))?;
        let mut out = Vec::new();
        loop {
            let core_hi = self.core_lo + CORE_SAMPLES;
            if self.track.end() <= core_hi {
                break;
            }
            // The context after the core: CONTEXT_M of track, or the most samples held.
            let d_end = self.track.distance_m[core_hi - 1 - self.track.start];
            let last = *self.track.distance_m.last().expect("held samples");
            if last < d_end + CONTEXT_M && self.track.end() - core_hi < MAX_CONTEXT_SAMPLES {
                break;
            }
            out.extend(self.scan_core(core_hi)?);
        }
        Ok(out)
    }

    /// Ends the record: the events of the rest of it.
    pub fn finish(&mut self) -> Result<Vec<ScanEvent>, DetectError> {
        if self.track.end() <= self.core_lo {
            return Ok(vec![]);
        }
        self.scan_core(self.track.end())
    }

    /// Scans the core `core_lo..core_hi` (record indices) on the held track, then drops what
    /// the next core does not need.
    fn scan_core(&mut self, core_hi: usize) -> Result<Vec<ScanEvent>, DetectError> {
        let n = self.track.len();
        if n < 16 {
            return Err(DetectError::record(self.template.name(), format!("{n} samples is too short to hold an impact, expected at least 16")));
        }
        let fs = (n - 1) as f64 / (self.track.time_s[n - 1] - self.track.time_s[0]);
        if !(fs.is_finite() && fs > 0.0) {
            return Err(DetectError::record(self.template.name(), "sample rate unknown, expected increasing times"));
        }
        let grid = held_trace(&mut self.track);
        let tr = &self.track;
        // The matched filters' detection statistic ([`FilterBank::strongest_response`]) at each
        // held sample.
        let z = grid.as_ref().and_then(|(trace, v)| Some(on_held_samples(tr, trace, *v, &self.bank?.strongest_response(trace, *v)?)));
        let half = *self.half.get_or_insert(envelope_half(fs));
        let cutoff_hz = scan_highpass_hz(fs);
        let sides: [Option<SideSignal>; 2] = tr.aba.each_ref().map(|a| {
            a.as_ref().map(|x| {
                let hp = high_pass_settled(x, fs, cutoff_hz);
                // The prediction residual ([`innovation`]) and its envelope: a channel that a
                // ring-down does not fill, and where an impact starts within one.
                let residual = innovation::prediction_residual(&hp, fs);
                SideSignal { env: moving_rms(&hp, half), residual_env: innovation::envelope(&residual, fs, half), residual }
            })
        });
        fn channel(s: &Option<SideSignal>, residual: bool) -> Option<&[f64]> {
            s.as_ref().map(|s| if residual { s.residual_env.as_slice() } else { s.env.as_slice() })
        }
        let t = self.opts.threshold_sigmas;
        let r = self.opts.residual_sigmas;
        // The record's first samples, where the high-pass has not settled: the envelopes and
        // the matched statistics are not read there, the residuals are (a predictor reads the
        // high-pass's decaying start as what it is, the signal's own slow past), and no onset
        // is sought before the residuals have a value.
        let settle = ((settling_start_s(fs) * fs).ceil() as usize).saturating_sub(tr.start);
        let from = [settle, settle, settle, 0, 0, settle];
        // The solver's templates against the record's own background ([`whitened`]), read
        // where no loud weld's answer spreads (its sidelobes, and the track within
        // [`whitened::GATE_M`] of a stretch the envelopes or the residuals find: a loud impact
        // is those channels' to find, and its ring-down answers the templates as a weld).
        let sigmas = [t, t, self.opts.matched_sigmas, r, r, self.opts.whitened_sigmas];
        let mut blocks = Blocks::new(&tr.distance_m, &[channel(&sides[0], false), channel(&sides[1], false), z.as_deref(), channel(&sides[0], true), channel(&sides[1], true), None], &sigmas);
        // The templates' statistic on the grid before its gates, for placing events
        // (`ScanEvent::template_z`, read at each event window's samples).
        let mut placing: Option<Vec<f64>> = None;
        let zw = {
            let loud = blocks.above(&[channel(&sides[0], false), channel(&sides[1], false), None, channel(&sides[0], true), channel(&sides[1], true)], &from);
            // Read over the core and the context after it, not over whatever more the stream
            // has brought in (the statistic's background is its pieces', and the same events
            // come of a record fed in any blocks).
            let core_end_s = tr.time_s[(core_hi - tr.start).min(tr.len()) - 1] - tr.time_s[0];
            // The templates are the wheelset's response at one speed, on a grid laid at the
            // held stretch's mean: not read where its speeds (a speed column's, else an
            // odometer's, read over each span of track it reads a speed over) spread more than
            // the reader's speed tolerance about it.
            let (slow, fast) = held_speed_range(tr);
            let steady = |v: f64| !(slow.is_finite() && fast.is_finite()) || (fast - slow) <= LENGTH_TOLERANCE * v;
            grid.as_ref().filter(|(_, v)| steady(*v)).and_then(|(trace, v)| {
                let keep = trace.index_of(core_end_s * v / 3.6 + CONTEXT_M).map_or(trace.len(), |k| k + 1);
                let mut zs = whitened::statistic(trace, keep, *v, fs, &*whitened::templates(*v, fs)?)?;
                placing = Some(zs.clone());
                let gated = whitened::gated(trace, tr.time_s.iter().zip(&loud).filter(|(_, l)| **l).map(|(t, _)| (t - tr.time_s[0]) * *v / 3.6));
                whitened::without_sidelobes(&mut zs, &gated);
                zs.iter_mut().zip(&gated).filter(|(_, g)| **g).for_each(|(z, _)| *z = f64::NAN);
                Some(on_held_samples(tr, trace, *v, &zs))
            })
        };
        let channels = [channel(&sides[0], false), channel(&sides[1], false), z.as_deref(), channel(&sides[0], true), channel(&sides[1], true), zw.as_deref()];
        if let Some(zw) = &zw {
            // The whitened channel is left out around loud stretches: where too little of a
            // span is left, its quiet level is not read.
            blocks.measure(5, zw, sigmas[5], whitened::MIN_BLOCKS);
        }
        let (lo, hi) = (self.core_lo - tr.start, core_hi - tr.start);
        let known = tr.source.is_some_and(Distance::known);
        let mut events = Vec::new();
        let ring_half = (0.5 * split::P2_HALF_PERIOD_S * fs).round() as usize;
        let residual_start = unsearched_start_samples(fs);
        // Stretches are split, and onsets sought, on the matched statistic and the residuals:
        // a ring-down fills the envelopes between two impacts, not the residuals. Each split
        // profile is read over half a P2 period (the statistic follows the ring's cycles; the
        // residuals' read over the envelope's window alone placed the +0.15 mm weld of the 9 m
        // three-weld record 0.76 m early, and split no more staggered welds).
        let profile = [(2, ring_half), (3, ring_half), (4, ring_half)];
        for c in candidates(&tr.distance_m, &sides, &channels, &from, &profile, Some([3, 4]), &blocks, MERGE_M, half) {
            if !(lo..hi).contains(&c.onset) || tr.start + c.onset < residual_start {
                continue;
            }
            let d = tr.distance_m[c.onset];
            let w_lo = tr.index_at(d - BEFORE_M);
            let w_hi = tr.distance_m.partition_point(|&x| x <= d + AFTER_M).max(w_lo + 1);
            events.push(ScanEvent {
                time_s: tr.time_s[c.onset],
                position_m: known.then_some(d),
                side: c.side,
                over_threshold: c.over_threshold,
                window: tr.cut(w_lo, w_hi, &self.template),
                window_distance_m: tr.distance_m[w_lo..w_hi].to_vec(),
                template_z: placing.as_deref().zip(grid.as_ref()).map(|(z, (trace, v))| on_held_range(tr, trace, *v, z, w_lo..w_hi)),
            });
        }
        for (j, &(b_lo, _)) in blocks.range.iter().enumerate() {
            if (lo..hi).contains(&b_lo) {
                let at = |v: &[f64]| v.get(j).copied().unwrap_or(f64::NAN);
                self.trace.push(TracePoint {
                    position_m: tr.distance_m[b_lo],
                    time_s: tr.time_s[b_lo],
                    envelope: [at(&blocks.peak[0]), at(&blocks.peak[1])],
                    threshold: [at(&blocks.threshold[0]), at(&blocks.threshold[1])],
                    matched: at(&blocks.peak[2]),
                    matched_threshold: at(&blocks.threshold[2]),
                });
            }
        }
        // An odometer without a speed: the speeds it reads along the core, every
        // ODOMETER_SPAN_M and at the core's middle (a record shorter than that span), for the
        // answer to a record without events.
        let every = (track::ODOMETER_SPAN_M / floor::BLOCK_M).round() as i64;
        let mut at_m: Vec<f64> = blocks.range.iter().zip(&blocks.id).filter(|((b_lo, _), id)| (lo..hi).contains(b_lo) && *id % every == 0).map(|((b_lo, _), _)| tr.distance_m[*b_lo]).collect();
        at_m.push(0.5 * (tr.distance_m[lo] + tr.distance_m[hi - 1]));
        // Keep CONTEXT_M of track (at most MAX_CONTEXT_SAMPLES) before the next core.
        let d_next = tr.distance_m.get(hi).or(tr.distance_m.last()).copied().unwrap_or(0.0);
        let keep = (tr.start + tr.index_at(d_next - CONTEXT_M)).max(core_hi.saturating_sub(MAX_CONTEXT_SAMPLES));
        for d in at_m {
            self.track.note_odometer_speed(d);
        }
        self.track.drop_before(keep);
        self.core_lo = core_hi;
        self.events += events.len();
        Ok(events)
    }
}

/// Scans a whole record held in memory (see [`Scanner`]); the events in order and the trace.
pub fn scan_record(record: &Record, opts: &ScanOptions, bank: Option<&FilterBank>) -> Result<(Vec<ScanEvent>, Vec<TracePoint>, Scanned), DetectError> {
    crate::impact::check_record(record)?;
    let mut s = Scanner::new(record, opts.clone(), bank)?;
    let mut events = Vec::new();
    for block in record_blocks(record, 1 << 16) {
        events.extend(s.push(block)?);
    }
    events.extend(s.finish()?);
    Ok((events, s.take_trace(), s.scanned()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_window_is_the_training_runs_geometry() {
        assert_eq!(BEFORE_M, weldcheck_solver::RunParams::default().start_before_weld_m);
        // A 2.3 m clip and a 2.8 m training record are one window; 9 m is not.
        let clip = |m: f64| {
            let fs = 25_600.0;
            let n = (m / (300.0 / 3.6) * fs) as usize + 1;
            let mut r = Record::new((0..n).map(|i| i as f64 / fs).collect());
            r.speed_kmh = Some(300.0);
            r
        };
        assert!(is_one_window(&clip(2.3)));
        assert!(!is_one_window(&clip(3.0)));
        assert!(is_one_window(&clip(2.8)));
        assert!(!is_one_window(&clip(9.0)));
    }

    /// Noise and a decaying 640 Hz ring at each of `at` (sample indices), both sides.
    fn impacts(n: usize, at: &[usize]) -> Record {
        let fs = 25_600.0;
        let mut x = vec![0.0; n];
        for (i, v) in x.iter_mut().enumerate() {
            *v = 3.0 * ((i as f64 * 12.9898).sin() * 43_758.545).fract() + 20.0 * (std::f64::consts::TAU * 140.0 * i as f64 / fs).sin();
        }
        for &a in at {
            for k in 0..(0.03 * fs) as usize {
                let tau = k as f64 / fs;
                if a + k < n {
                    x[a + k] += 300.0 * (-tau / 0.004).exp() * (std::f64::consts::TAU * 640.0 * tau).sin();
                }
            }
        }
        let mut r = Record::new((0..n).map(|i| i as f64 / fs).collect());
        r.aba_right = Some(x.iter().map(|v| 0.8 * v).collect());
        r.aba_left = Some(x);
        r.speed_kmh = Some(300.0);
        r
    }

    /// An odometer-only record (no speed stated) read at one steady speed has the templates
    /// read along it (each event carries their statistic); one whose odometer shows the train
    /// speeding up by a fifth over the held stretch does not: the templates are the response at
    /// one speed.
    #[test]
    fn the_templates_are_read_only_where_an_odometer_reads_a_steady_speed() {
        let n = 400_000;
        let at: Vec<usize> = (1..8).map(|k| k * 50_000).collect();
        for (accel, read) in [(0.0, true), (0.2, false)] {
            let mut rec = impacts(n, &at);
            rec.speed_kmh = None;
            // 300 km/h at the start, 300·(1 + accel) at the end, speed linear in time.
            let (v0, t_end) = (300.0 / 3.6, (n - 1) as f64 / 25_600.0);
            let pos: Vec<f64> = rec.time_s.iter().map(|t| v0 * (t + 0.5 * accel * t * t / t_end)).collect();
            rec.extra.push(("position_m".to_string(), pos));
            let (events, _, scanned) = scan_record(&rec, &ScanOptions::default(), None).unwrap();
            assert_eq!(scanned.distance, Distance::Odometer);
            assert!(!events.is_empty());
            assert!(events.iter().all(|e| e.template_z.is_some() == read), "accel {accel}: {:?}", events.iter().map(|e| e.template_z.is_some()).collect::<Vec<_>>());
        }
    }

    #[test]
    fn every_impact_is_one_event_across_the_cores_and_whatever_the_blocks() {
        // 1.2 M samples (47 s, 3.9 km at 300 km/h): three cores. Impacts every 25 m, one just
        // before and one just after the first core's end.
        let n = 1_200_000;
        let every = (25.0 / (300.0 / 3.6) * 25_600.0) as usize;
        let mut at: Vec<usize> = (1..n / every).map(|k| k * every).collect();
        at.extend([CORE_SAMPLES - 40, CORE_SAMPLES + 3_000]);
        at.sort_unstable();
        at.retain(|&a| a + 30_000 < n);
        let rec = impacts(n, &at);
        // The solver's templates read this record's background (a hash of a sine and a 140 Hz
        // tone, not a rolling wheelset's) at z of a tenth, and the candidates it names between
        // the impacts are the classifier's to drop, which a scan without a model does not run:
        // with it, every impact is an event among them; without it, the impacts alone.
        let (with, _, _) = scan_record(&rec, &ScanOptions::default(), None).unwrap();
        let opts = ScanOptions { whitened_sigmas: 1e6, ..ScanOptions::default() };
        let (events, trace, scanned) = scan_record(&rec, &opts, None).unwrap();
        let near = |e: &ScanEvent, a: usize| (e.position_m.unwrap() - a as f64 / 25_600.0 * 300.0 / 3.6).abs() < 0.05;
        assert!(at.iter().all(|&a| with.iter().filter(|e| near(e, a)).count() == 1), "{:?}", with.iter().map(|e| e.time_s).collect::<Vec<_>>());
        assert_eq!(scanned.distance, Distance::Speed(300.0));
        // What it covered: the record's speed, sample rate and channels.
        assert_eq!((scanned.speed_range_kmh, scanned.channels), (Some((300.0, 300.0)), [rec.aba_left.is_some(), rec.aba_right.is_some()]));
        assert!((scanned.sample_rate_hz / rec.sample_rate_hz() - 1.0).abs() < 1e-9, "{scanned:?}");
        assert_eq!(events.len(), at.len(), "{:?}", events.iter().map(|e| e.time_s).collect::<Vec<_>>());
        for (e, &a) in events.iter().zip(&at) {
            let want_m = a as f64 / 25_600.0 * 300.0 / 3.6;
            assert!((e.position_m.unwrap() - want_m).abs() < 0.05, "{} vs {want_m}", e.position_m.unwrap());
            // The window: 1.8 m before the onset, 1.0 m after.
            let span_m = (e.window.time_s.last().unwrap() - e.window.time_s[0]) * 300.0 / 3.6;
            assert!((span_m - (BEFORE_M + AFTER_M)).abs() < 0.01, "{span_m}");
            assert_eq!(e.window.speed_kmh, Some(300.0));
        }
        // One trace point per 0.5 m block, in order.
        assert!(trace.windows(2).all(|w| w[1].position_m > w[0].position_m));
        assert!((trace.len() as f64 - rec.len() as f64 / 25_600.0 * 300.0 / 3.6 / floor::BLOCK_M).abs() <= 2.0);
        // Fed in other blocks, the same events, with every channel and without the templates'.
        for (o, want) in [(ScanOptions::default(), &with), (opts.clone(), &events)] {
            let mut s = Scanner::new(&rec, o, None).unwrap();
            let mut again = Vec::new();
            for b in record_blocks(&rec, 7_777) {
                again.extend(s.push(b).unwrap());
            }
            again.extend(s.finish().unwrap());
            assert_eq!(again.iter().map(|e| e.time_s).collect::<Vec<_>>(), want.iter().map(|e| e.time_s).collect::<Vec<_>>());
        }
    }
}
