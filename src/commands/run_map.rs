//! The run map of a scanned record (`detect --png`, `assess --png` on a record longer than one
//! event window): both rails' ABA along the record, every event marked, the worst in detail.
//! A record held whole gives the exact ABA envelope and the detail panels; a record read as a
//! stream gives the scan's per-block RMS envelope (its memory stays bounded) and no panels.

use std::path::Path;

use weldcheck_assess::assessment::Status;
use weldcheck_detect::NoteCode;
use weldcheck_detect::scan::{NoEventVerdict, TracePoint};
use weldcheck_record::Record;
use weldcheck_report::run_map::{DEFAULT_ENVELOPE_BINS, DETAIL_PANELS, EnvelopeBuilder};
use weldcheck_report::{EventDetail, EventRail, RailEnvelope, RunEvent, RunMap, draw_run_map, worst_events};

use crate::commands::events::whole_distance;
use crate::error::CliError;

/// One event as the map shows it.
pub struct MapEvent {
    pub time_s: f64,
    /// From the record's start, m; `None` when the record gives no distance (then placed by the
    /// scan's own track positions).
    pub position_m: Option<f64>,
    /// The rails the verdict names a weld on: `left`, `right`, `both` (anything else: both;
    /// [`MapEvent::weld_rails`]).
    pub side: String,
    /// `None` for a judged `detect` event (no force, no status); `NotAssessable` for one the
    /// detector cannot judge.
    pub status: Option<Status>,
    /// Where it ranks among the worst, lower first ([`RunEvent::rank`]: the text table's
    /// worst-first order).
    pub rank: u8,
    /// Max force (kN) for `assess`, the larger |δ| (mm) for `detect`.
    pub severity: Option<f64>,
    pub label: String,
    /// [`MapEvent::why`] of its reasons.
    pub why: String,
}

impl MapEvent {
    /// The rails a verdict's label names a weld on, as [`MapEvent::side`] says them: a mixed pair's
    /// `side` is its convex rail's, but its concave rail has a weld too. A smooth verdict (a
    /// weak event's) is marked on both.
    pub fn weld_rails(label: weldcheck_detect::Label) -> String {
        match label.signs().map(|s| s != 0.0) {
            [true, false] => "left",
            [false, true] => "right",
            _ => "both",
        }
        .to_string()
    }

    /// The map's text for an event: both rails' δ, the class and, from `assess`, the force.
    pub fn label(left_mm: Option<f64>, right_mm: Option<f64>, class: &str, force_kn: Option<f64>) -> String {
        let mm = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:+.2}"));
        let force = force_kn.map_or(String::new(), |f| format!(", {f:.0} kN"));
        format!("{} L / {} R mm {class}{force}", mm(left_mm), mm(right_mm))
    }

    /// Why a not-assessable event is so, as its detail panel says it: its reason codes, each
    /// once, in order ("weak-evidence, sign-uncertain"); empty for none.
    pub fn why(reasons: &[NoteCode]) -> String {
        let mut codes: Vec<String> = Vec::new();
        for c in reasons.iter().map(ToString::to_string) {
            if !codes.contains(&c) {
                codes.push(c);
            }
        }
        codes.join(", ")
    }
}

/// Track either side of an event in its detail panel, m.
const DETAIL_HALF_M: f64 = 0.6;

/// Draws the run map of one scanned record to `path`.
pub fn draw(path: &Path, name: &str, record: Option<&Record>, trace: &[TracePoint], events: Vec<MapEvent>, no_event: Option<&NoEventVerdict>) -> Result<(), CliError> {
    let speed_kmh = speed_of(record, trace);
    // Positions are measured with a speed or an odometer. A streamed record is not held: its
    // events (or its no-event answer) say whether the scan knew them.
    let speed_assumed = match (record, no_event) {
        (Some(r), _) => whole_distance(r).is_none(),
        (None, Some(v)) => !v.distance_known,
        (None, None) => !events.is_empty() && events.iter().all(|e| e.position_m.is_none()),
    };
    let (left, right, mut notes) = match record {
        Some(rec) => envelopes_of_record(rec, speed_kmh)?,
        None => (
            trace_envelope(trace, 0),
            trace_envelope(trace, 1),
            vec!["Envelope: the scan's 1 ms RMS ABA per 0.5 m block (the record was read as a stream, so it is not held for detail panels)".to_string()],
        ),
    };
    let events: Vec<RunEvent> = events
        .into_iter()
        .map(|e| RunEvent {
            position_m: e.position_m.unwrap_or_else(|| trace_position(trace, e.time_s)),
            time_s: e.time_s,
            rail: match e.side.as_str() {
                "left" => EventRail::Left,
                "right" => EventRail::Right,
                _ => EventRail::Both,
            },
            status: e.status,
            rank: e.rank,
            severity: e.severity,
            label: e.label,
            why: e.why,
        })
        .collect();
    let details = match record {
        Some(rec) => {
            let half_s = (DETAIL_HALF_M / (speed_kmh / 3.6)).clamp(0.005, 0.05);
            worst_events(&events, DETAIL_PANELS)
                .into_iter()
                .map(|k| EventDetail::cut(k, events[k].time_s, half_s, &rec.time_s, rec.aba_left.as_deref(), rec.aba_right.as_deref()))
                .filter(|d| d.time_s.len() >= 2)
                .collect()
        }
        None => vec![],
    };
    if speed_assumed {
        notes.push("Positions assume the scan's speed: the record gives none".to_string());
    }
    // A record without events: what its answer is worth (docs/output.md, `no-event`).
    if let Some(v) = no_event {
        if v.status == weldcheck_detect::Judgement::NotAssessable {
            let why: Vec<String> = v.reasons.iter().map(ToString::to_string).collect();
            notes.push(format!("No weld event found, but not assessable ({}): a weld may have been missed", why.join(", ")));
        }
        if v.notes.iter().any(|n| n.code == NoteCode::FloorSpanShort) {
            notes.push(format!("The record spans less track than the {:.0} m its detection threshold is read over: a weld may have been missed", weldcheck_detect::scan::floor::FLOOR_SPAN_M));
        }
    }
    let map = RunMap { name: name.to_string(), speed_kmh, speed_assumed, left, right, events, details, notes };
    Ok(draw_run_map(path, &map)?)
}

/// The record's speed, else the scan's track over its time (km/h).
fn speed_of(record: Option<&Record>, trace: &[TracePoint]) -> f64 {
    if let Some(v) = record.and_then(Record::known_speed_kmh) {
        return v;
    }
    match (trace.first(), trace.last()) {
        (Some(a), Some(b)) if b.time_s > a.time_s && b.position_m > a.position_m => 3.6 * (b.position_m - a.position_m) / (b.time_s - a.time_s),
        _ => weldcheck_detect::scan::SLOWEST_KMH,
    }
}

type Envelopes = (Option<RailEnvelope>, Option<RailEnvelope>, Vec<String>);

/// Both rails' exact ABA envelope along a record held whole, in bounded bins.
fn envelopes_of_record(rec: &Record, speed_kmh: f64) -> Result<Envelopes, CliError> {
    let distance = whole_distance(rec).unwrap_or_else(|| {
        let t0 = rec.time_s.first().copied().unwrap_or(0.0);
        rec.time_s.iter().map(|t| (t - t0) * speed_kmh / 3.6).collect()
    });
    let build = |aba: Option<&Vec<f64>>| -> Result<Option<RailEnvelope>, CliError> {
        let Some(aba) = aba else { return Ok(None) };
        let mut b = EnvelopeBuilder::new(DEFAULT_ENVELOPE_BINS);
        let mut last = f64::NEG_INFINITY;
        for (&x, &a) in distance.iter().zip(aba) {
            // An odometer that stands still or steps back adds nothing new to the map.
            if x > last {
                b.push(x, a).map_err(|e| CliError::file(rec.name(), format!("run map: {e}")))?;
                last = x;
            }
        }
        Ok(Some(b.finish()))
    };
    Ok((build(rec.aba_left.as_ref())?, build(rec.aba_right.as_ref())?, vec![]))
}

/// One rail's envelope from the scan's blocks: ± the block's largest RMS envelope.
fn trace_envelope(trace: &[TracePoint], side: usize) -> Option<RailEnvelope> {
    let points: Vec<&TracePoint> = trace.iter().filter(|p| p.envelope[side].is_finite()).collect();
    if points.is_empty() {
        return None;
    }
    let mut env = RailEnvelope::default();
    for p in points {
        if env.position_m.last().is_some_and(|&x| p.position_m <= x) {
            continue;
        }
        env.position_m.push(p.position_m);
        env.min_ms2.push(-p.envelope[side]);
        env.max_ms2.push(p.envelope[side]);
    }
    Some(env)
}

/// Where the scan put a time on the track (its blocks' positions, linearly between them).
fn trace_position(trace: &[TracePoint], time_s: f64) -> f64 {
    let k = trace.partition_point(|p| p.time_s <= time_s);
    match (k.checked_sub(1).and_then(|i| trace.get(i)), trace.get(k)) {
        (Some(a), Some(b)) if b.time_s > a.time_s => a.position_m + (b.position_m - a.position_m) * (time_s - a.time_s) / (b.time_s - a.time_s),
        (Some(a), _) => a.position_m,
        (None, Some(b)) => b.position_m,
        (None, None) => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(time_s: f64, position_m: f64, left: f64) -> TracePoint {
        TracePoint { position_m, time_s, envelope: [left, f64::NAN], threshold: [0.0; 2], matched: f64::NAN, matched_threshold: f64::NAN }
    }

    /// A mixed pair and a convex one are marked on both rails, a one-sided weld on its own.
    #[test]
    fn an_event_is_marked_on_every_rail_its_class_names_a_weld_on() {
        use weldcheck_detect::{Class, DefectSide, Label};
        let rails = |class, side| MapEvent::weld_rails(Label { class, side });
        assert_eq!(rails(Class::Mixed, DefectSide::Left), "both");
        assert_eq!(rails(Class::Mixed, DefectSide::Right), "both");
        assert_eq!(rails(Class::Convex, DefectSide::Both), "both");
        assert_eq!(rails(Class::OneSidedConcave, DefectSide::Right), "right");
        assert_eq!(rails(Class::OneSidedConvex, DefectSide::Left), "left");
        assert_eq!(rails(Class::Smooth, DefectSide::None), "both");
    }

    #[test]
    fn the_scans_blocks_place_a_time_and_give_a_symmetric_envelope() {
        let trace = [point(0.0, 0.0, 2.0), point(0.01, 0.5, 9.0), point(0.02, 1.0, 3.0)];
        assert!((trace_position(&trace, 0.015) - 0.75).abs() < 1e-12);
        assert_eq!(trace_position(&trace, 0.5), 1.0);
        let env = trace_envelope(&trace, 0).unwrap();
        assert_eq!(env.max_ms2, [2.0, 9.0, 3.0]);
        assert_eq!(env.min_ms2, [-2.0, -9.0, -3.0]);
        assert!(trace_envelope(&trace, 1).is_none(), "no right channel");
        assert!((speed_of(None, &trace) - 180.0).abs() < 1e-9, "1 m in 20 ms");
    }

    #[test]
    fn why_names_each_reason_once_in_order() {
        use NoteCode::{SignUncertain, WeakEvidence};
        assert_eq!(MapEvent::why(&[]), "");
        assert_eq!(MapEvent::why(&[WeakEvidence, SignUncertain, SignUncertain]), "weak-evidence, sign-uncertain");
    }
}
