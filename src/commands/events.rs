//! The weld events of one record, for `detect` and `assess`: a record one event window long
//! is judged whole, as it always was; a longer one is scanned (`weldcheck_detect::scan`) and
//! each event judged on its own window. A record file above [`STREAM_FROM_BYTES`] (or one
//! whose speed column varies along it) is read as a stream, block by block, so memory stays
//! bounded whatever its length and no file size cap applies.

use std::path::Path;

use rayon::prelude::*;
use weldcheck_detect::scan::{MERGE_M, NoEventVerdict, ScanEvent, ScanOptions, Scanned, Scanner, TracePoint, flat_stretch_verdict, is_one_window, no_event_verdict, scan_record};
use weldcheck_detect::{Model, TrainedDomain};
use weldcheck_detect::features::matched::WELD_BEFORE_IMPACT_M;
use weldcheck_record::{ReadOptions, Record, RecordError, RecordStream, read_record};

use crate::error::CliError;

/// Files above this size are read as a stream: 64 MiB of CSV is about 2 million rows (80 s
/// at 25.6 kHz), some 50 MB of parsed columns held whole.
pub const STREAM_FROM_BYTES: u64 = 64 * 1024 * 1024;
/// Rows read from a stream at a time.
pub const BLOCK_ROWS: usize = 1 << 16;

/// A record to judge: held whole, or a stream of blocks.
pub enum Input {
    Record(Record),
    Stream(Box<RecordStream>),
}

/// Opens a record file: read whole as today when it is small, else (or when its speed column
/// varies, or `stream` asks for it) as a stream.
pub fn open(path: &Path, opts: &ReadOptions, stream: bool) -> Result<Input, CliError> {
    let large = stream || std::fs::metadata(path).is_ok_and(|m| m.is_file() && m.len() > STREAM_FROM_BYTES);
    if !large {
        match read_record(path, opts) {
            Ok(r) => return Ok(Input::Record(r)),
            Err(RecordError::SpeedVaries { .. }) => {}
            Err(e) => return Err(e.into()),
        }
    }
    Ok(Input::Stream(Box::new(RecordStream::open(path, opts)?)))
}

/// An event to judge: the record it is judged on (the whole
/// record or the event's window) and where its samples lie along the track.
pub struct EventInput {
    /// The record the event is judged on.
    pub record: Record,
    /// Distance of each sample of `record` from the record's start, m; None without a speed
    /// or odometer.
    distance_m: Option<Vec<f64>>,
    /// A scanned event's onset, s: where the scan located it.
    onset_s: Option<f64>,
    /// A scanned event's templates' statistic at each sample of `record`
    /// ([`weldcheck_detect::scan::ScanEvent::template_z`]), for placing it.
    template_z: Option<Vec<f64>>,
}

impl EventInput {
    fn whole(record: Record) -> EventInput {
        let distance_m = whole_distance(&record);
        EventInput { record, distance_m, onset_s: None, template_z: None }
    }

    fn window(e: ScanEvent, known: bool) -> EventInput {
        EventInput { onset_s: Some(e.time_s), template_z: e.template_z, record: e.window, distance_m: known.then_some(e.window_distance_m) }
    }

    /// A scanned event's onset, s (where the scan located it); None for a record judged whole.
    pub fn scan_onset_s(&self) -> Option<f64> {
        self.onset_s
    }

    /// A scanned event's templates' statistic at each sample of its window, where the scan
    /// read them (for [`weldcheck_detect::judge_window`] to place it); None for a record judged
    /// whole.
    pub fn template_z(&self) -> Option<&[f64]> {
        self.template_z.as_deref()
    }

    /// Where the event lies, s: a scanned event's onset (as the scan located it, where the
    /// record's prediction residuals rise), else the judged impact time `impact_s`.
    pub fn time_s(&self, impact_s: f64) -> f64 {
        self.onset_s.unwrap_or(impact_s)
    }

    /// Where an event lies, as (`time_s`, `position_m`): the weld centre's time where the
    /// matched filters place it (`weld_from_impact_m` from the judged impact at `impact_s`, the
    /// candidate the solver's templates pick where the scan read them,
    /// turned into time at the record's speed, on whose track grid the filters read it), else
    /// [`EventInput::time_s`]; and that time's distance. A scanned event's weld lies at most
    /// [`WELD_BEFORE_IMPACT_M`] before the scan's onset, where its blow starts: placed farther
    /// before it (the window's impact test fell back on the loudest moment, the ring of the
    /// weld before), the event is at its onset.
    pub fn place(&self, impact_s: f64, weld_from_impact_m: Option<f64>) -> (f64, Option<f64>) {
        let speed_mps = self.record.known_speed_kmh().map(|v| v / 3.6);
        let t = match weld_from_impact_m.zip(speed_mps) {
            Some((dx, v)) => match self.onset_s {
                Some(onset) if impact_s + dx / v < onset - WELD_BEFORE_IMPACT_M / v => onset,
                _ => impact_s + dx / v,
            },
            None => self.time_s(impact_s),
        };
        (t, self.position_at(t))
    }

    /// The distance from the record's start of a time in this event's record, m.
    pub fn position_at(&self, time_s: f64) -> Option<f64> {
        let d = self.distance_m.as_ref()?;
        let i = self.record.time_s.partition_point(|&t| t < time_s).min(d.len().saturating_sub(1));
        d.get(i).copied()
    }
}

/// A whole record's distances: its odometer column, else its speed × time.
pub fn whole_distance(record: &Record) -> Option<Vec<f64>> {
    for (name, values) in &record.extra {
        let unit = match name.to_ascii_lowercase().as_str() {
            "position_m" => 1.0,
            "position_km" => 1000.0,
            _ => continue,
        };
        let origin = *values.first()?;
        return Some(values.iter().map(|v| ((v - origin) * unit).abs()).collect());
    }
    let v = record.known_speed_kmh()? / 3.6;
    let t0 = *record.time_s.first()?;
    Some(record.time_s.iter().map(|t| (t - t0) * v).collect())
}

/// What one record gave: its events' answers in order, and the scan's trace (empty for a
/// record judged whole).
pub struct Judged<T> {
    pub events: Vec<T>,
    /// Each block's envelopes and thresholds along the record: the run map's envelope when
    /// the record was read as a stream.
    pub trace: Vec<TracePoint>,
    /// The record as held, when it was held whole (for its picture).
    pub record: Option<Record>,
    /// The answer for a record without events (`scan::no_event_verdict`); None when it has any.
    pub no_event: Option<NoEventVerdict>,
    /// For a scanned record with events, the answer for the track outside them where a rail's
    /// channel is flat along it (`scan::flat_stretch_verdict`): an `unjudged` line.
    pub unjudged: Option<NoEventVerdict>,
}

/// Judges every event of `input` with `judge` (in parallel), in order along the record.
/// `place_of` gives an answer's impact time and placed position: two events whose windows
/// settle on the same impact, or that are placed closer than the scan's [`MERGE_M`] (its own
/// distance for one impact), are one weld, and the first is kept (a weld's ring-down, whose
/// lobes a second window may settle on, comes after it). `is_weld`: whether an answer names a
/// weld (a class other than smooth); a scanned event that does not is dropped — the candidate
/// was the track's roughness, not a weld — while a record judged whole is always answered. A
/// record without events is answered against `model`'s trained domain (`scan::no_event_verdict`).
pub fn judge_events<T: Send>(
    input: Input,
    opts: &ScanOptions,
    model: &Model,
    judge: impl Fn(&EventInput) -> Result<T, CliError> + Sync,
    place_of: impl Fn(&T) -> (f64, Option<f64>),
    is_weld: impl Fn(&T) -> bool,
) -> Result<Judged<T>, CliError> {
    let bank = model.matched_filters.as_ref();
    let mut whole = false;
    type Raw<T> = (Vec<Result<T, CliError>>, Vec<TracePoint>, Option<Record>, Option<Scanned>);
    let (raw, trace, record, scanned): Raw<T> = match input {
        Input::Record(rec) if is_one_window(&rec) => {
            let e = EventInput::whole(rec);
            let r = judge(&e);
            whole = true;
            (vec![r], vec![], Some(e.record), None)
        }
        Input::Record(rec) => {
            let (events, trace, scanned) = scan_record(&rec, opts, bank)?;
            let known = scanned.distance.known();
            let inputs: Vec<EventInput> = events.into_iter().map(|e| EventInput::window(e, known)).collect();
            (inputs.par_iter().map(&judge).collect(), trace, Some(rec), Some(scanned))
        }
        Input::Stream(mut stream) => {
            let mut template = Record::new(vec![]);
            template.source = Some(stream.name().into());
            template.metadata = stream.metadata().to_vec();
            template.speed_kmh = stream.speed_kmh();
            // A record one window long is judged whole, as it is when read whole.
            let first = stream.next_block(BLOCK_ROWS)?;
            let second = if first.is_some() { stream.next_block(BLOCK_ROWS)? } else { None };
            if let (Some(block), None) = (&first, &second) {
                let rec = held(&template, block);
                // (The stream's end checked its length as a whole read checks it.)
                if is_one_window(&rec) {
                    return judge_events(Input::Record(rec), opts, model, judge, place_of, is_weld);
                }
            }
            let mut scanner = Scanner::new(&template, opts.clone(), bank)?;
            let mut out = Vec::new();
            let judge_batch = |events: Vec<ScanEvent>, known: bool, out: &mut Vec<Result<T, CliError>>| {
                let inputs: Vec<EventInput> = events.into_iter().map(|e| EventInput::window(e, known)).collect();
                out.extend(inputs.par_iter().map(&judge).collect::<Vec<_>>());
            };
            let mut blocks = first.into_iter().chain(second);
            loop {
                let block = match blocks.next() {
                    Some(b) => b,
                    None => match stream.next_block(BLOCK_ROWS)? {
                        Some(b) => b,
                        None => break,
                    },
                };
                let events = scanner.push(block)?;
                let known = scanner.distance().is_some_and(|d| d.known());
                judge_batch(events, known, &mut out);
            }
            let events = scanner.finish()?;
            let known = scanner.distance().is_some_and(|d| d.known());
            judge_batch(events, known, &mut out);
            (out, scanner.take_trace(), None, Some(scanner.scanned()))
        }
    };
    let mut events: Vec<T> = Vec::with_capacity(raw.len());
    for r in raw {
        let a = r?;
        if !whole && !is_weld(&a) {
            continue;
        }
        if events.last().is_some_and(|prev| same_weld(place_of(prev), place_of(&a))) {
            continue;
        }
        events.push(a);
    }
    let domain = TrainedDomain::of(model);
    let no_event = scanned.filter(|_| events.is_empty()).map(|s| no_event_verdict(&trace, &s, &domain));
    let unjudged = scanned.filter(|_| !events.is_empty()).and_then(|s| flat_stretch_verdict(&s));
    Ok(Judged { events, trace, record, no_event, unjudged })
}

/// A stream's only block as the record a whole read gives: its times, ABA (already in m/s²,
/// as the metadata then say), the stream's speed (else its speed column's mean) and its
/// odometer (in metres).
fn held(template: &Record, block: &weldcheck_record::Block) -> Record {
    let mut rec = template.clone();
    rec.time_s = block.time_s.clone();
    [rec.aba_left, rec.aba_right] = block.aba.clone();
    if rec.speed_kmh.is_none() {
        rec.speed_kmh = block.speed_kmh.as_ref().filter(|v| !v.is_empty()).map(|v| v.iter().sum::<f64>() / v.len() as f64);
    }
    if let Some(odo) = &block.odometer_m {
        rec.extra.push(("position_m".to_string(), odo.clone()));
    }
    if rec.meta("units").is_some() {
        rec.set_meta("units", "m/s^2");
    }
    rec
}

/// Whether two events, each (impact time s, placed position m), are one weld: the same impact,
/// or placed closer than [`MERGE_M`].
fn same_weld((t_a, p_a): (f64, Option<f64>), (t_b, p_b): (f64, Option<f64>)) -> bool {
    t_a == t_b || p_a.zip(p_b).is_some_and(|(a, b)| (a - b).abs() < MERGE_M)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 1 s at 1 kHz and 72 km/h (20 m/s): a sample every 2 cm.
    fn record(speed_kmh: Option<f64>) -> Record {
        let mut r = Record::new((0..1000).map(|i| i as f64 * 1e-3).collect());
        r.speed_kmh = speed_kmh;
        r
    }

    /// An event lies at the weld centre the filters place from its impact, turned into time at
    /// the record's speed; without a place (a smooth class, no filters) at a scanned event's
    /// onset or a whole record's impact; without a speed, nowhere along the track.
    #[test]
    fn an_event_lies_where_the_filters_place_its_weld_else_at_its_onset_or_impact() {
        let whole = EventInput::whole(record(Some(72.0)));
        let (t, x) = whole.place(0.5, Some(-0.2));
        assert!((t - 0.49).abs() < 1e-12 && (x.unwrap() - 9.8).abs() < 1e-9, "{t} {x:?}");
        let (t, x) = whole.place(0.5, None);
        assert!(t == 0.5 && (x.unwrap() - 10.0).abs() < 1e-9, "{t} {x:?}");
        let onset = EventInput { onset_s: Some(0.3), ..EventInput::whole(record(Some(72.0))) };
        assert_eq!(onset.place(0.5, None).0, 0.3);
        assert!((onset.place(0.5, Some(0.1)).0 - 0.505).abs() < 1e-12);
        let unknown = EventInput::whole(record(None));
        assert_eq!(unknown.place(0.5, Some(-0.2)), (0.5, None));
    }

    /// Two events are one weld when they settle on one impact, or are placed closer than the
    /// scan's one-impact distance (seed 33's run 19 at 66 km/h: a concave weld at 125.88 m and a
    /// second window's event 0.71 m after it); without positions only the impact tells.
    #[test]
    fn events_placed_within_one_impacts_distance_are_one_weld() {
        assert!(same_weld((1.0, Some(125.88)), (1.0, Some(140.0))));
        assert!(same_weld((1.0, Some(125.88)), (1.04, Some(126.59))));
        assert!(!same_weld((1.0, Some(125.88)), (1.06, Some(125.88 + MERGE_M))));
        assert!(!same_weld((1.0, None), (1.04, None)));
        assert!(!same_weld((1.0, Some(125.88)), (1.04, None)));
    }
}
