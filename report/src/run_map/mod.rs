//! The run map: every weld event along a long record on one page, so that a track engineer sees
//! at a glance where to send someone.
//!
//! Top: the ABA envelope of each rail against track position (left rail above, right rail
//! below, one y scale), every event marked above its rail's lane in its status colour, and the
//! worst events numbered and labelled in rows above the plot (never overlapping, see
//! [`labels`]). Below: a detail panel per worst event (both rails' ABA around it, its label and
//! status), in rank order. A legend counts the events of each status.
//!
//! The input is plain data: the envelopes (build them in bounded memory with
//! [`EnvelopeBuilder`], or give full-rate samples, which the drawing folds into pixel columns),
//! the events with their labels, and the detail windows of the worst ones
//! ([`worst_events`] ranks them).

mod draw;
pub mod envelope;
pub mod labels;

use std::path::Path;

use weldcheck_assess::assessment::Status;
use weldcheck_record::Side;

use crate::canvas::write_report;
use crate::check::{finite, finite_value, invalid, not_empty, positive, same_len};
use crate::layout::{PAGE_MARGIN, PAGE_WIDTH, PANEL_GAP, Rect, caption_height};
use crate::{ReportError, font};

pub use envelope::{DEFAULT_ENVELOPE_BINS, EnvelopeBuilder, EnvelopeError, RailEnvelope};

/// Detail panels a run map draws at most: the four worst events. Two panels side by side keep
/// each about 770 pixels wide, enough to show an impact's first oscillations across a window of
/// a few metres; four is two rows, a page a planner can take in whole. Further events are in
/// the scan's table, and the map labels twice as many ([`LABELLED_EVENTS`]).
pub const DETAIL_PANELS: usize = 4;

/// Events the map labels at most, worst first (those that find no free place are left out).
/// The four with detail panels and as many again: a shift's list of sites.
pub const LABELLED_EVENTS: usize = 2 * DETAIL_PANELS;

/// The rail (or rails) an event was seen on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventRail {
    Left,
    Right,
    /// A weld that shows on both rails.
    Both,
}

impl EventRail {
    /// The rails, left first.
    pub fn sides(self) -> &'static [Side] {
        match self {
            EventRail::Left => &[Side::Left],
            EventRail::Right => &[Side::Right],
            EventRail::Both => &Side::BOTH,
        }
    }

    /// `"left rail"`, `"right rail"`, `"both rails"`.
    pub fn name(self) -> &'static str {
        match self {
            EventRail::Left => "left rail",
            EventRail::Right => "right rail",
            EventRail::Both => "both rails",
        }
    }
}

impl From<Side> for EventRail {
    fn from(side: Side) -> EventRail {
        match side {
            Side::Left => EventRail::Left,
            Side::Right => EventRail::Right,
        }
    }
}

/// One weld event along the run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunEvent {
    /// Track position, m from the start of the record.
    pub position_m: f64,
    /// Time of the event in the record, s.
    pub time_s: f64,
    /// Where it was seen.
    pub rail: EventRail,
    /// The assessment's status; `None` for an event without a verdict (a detect-only scan).
    pub status: Option<Status>,
    /// Where it ranks among the worst, lower first, before its severity: [`status_rank`] of
    /// its status, or the finer rank of the text table's worst-first order (`assess`: an `ok`
    /// weld a slower train can take over the limit before one whose force interval reaches it,
    /// before the rest), so the map details the events the table lists first.
    pub rank: u8,
    /// Orders events of the same rank, larger is worse: the estimated max contact force (kN)
    /// of an assessed event, |δ| (mm) of a detect-only one. `None` ranks last.
    pub severity: Option<f64>,
    /// What the map and the detail panel say of it ("+0.31 mm convex L, 182 kN").
    pub label: String,
    /// Why it is not assessable ("weak-evidence, sign-uncertain"), which its detail panel and
    /// the caption's worst event add to the label; empty for none.
    pub why: String,
}

impl RunEvent {
    /// The label with why it is not assessable, for the detail panel and the caption.
    pub fn full_label(&self) -> String {
        match (self.label.is_empty(), self.why.is_empty()) {
            (_, true) => self.label.clone(),
            (true, false) => format!("({})", self.why),
            (false, false) => format!("{} ({})", self.label, self.why),
        }
    }
}

/// The ABA around one event, for its detail panel.
#[derive(Debug, Clone, PartialEq)]
pub struct EventDetail {
    /// Index of the event in [`RunMap::events`].
    pub event: usize,
    /// Sample instants, s on the record's time scale, strictly increasing, at least two.
    pub time_s: Vec<f64>,
    /// Left ABA, m/s², upward positive, one per instant.
    pub aba_left_ms2: Option<Vec<f64>>,
    /// Right ABA, m/s², upward positive, one per instant.
    pub aba_right_ms2: Option<Vec<f64>>,
}

impl EventDetail {
    /// The samples of a record within `half_width_s` of the event's time: `time_s` with the
    /// channels the record has, each as long as `time_s`.
    pub fn cut(
        event: usize,
        event_time_s: f64,
        half_width_s: f64,
        time_s: &[f64],
        aba_left_ms2: Option<&[f64]>,
        aba_right_ms2: Option<&[f64]>,
    ) -> EventDetail {
        let a = time_s.partition_point(|t| *t < event_time_s - half_width_s);
        let b = time_s.partition_point(|t| *t <= event_time_s + half_width_s);
        let cut = |c: Option<&[f64]>| c.map(|c| c[a.min(c.len())..b.min(c.len())].to_vec());
        EventDetail {
            event,
            time_s: time_s[a..b].to_vec(),
            aba_left_ms2: cut(aba_left_ms2),
            aba_right_ms2: cut(aba_right_ms2),
        }
    }
}

/// Everything a run map draws.
#[derive(Debug, Clone, PartialEq)]
pub struct RunMap {
    /// The record's name (its file name), in the title.
    pub name: String,
    /// Train speed, km/h (the mean where it varies), in the title.
    pub speed_kmh: f64,
    /// Whether `speed_kmh` is assumed (the record gives no speed and no odometer): the title
    /// says the speed is unknown.
    pub speed_assumed: bool,
    /// The left rail's ABA envelope (at least one rail has one).
    pub left: Option<RailEnvelope>,
    /// The right rail's ABA envelope.
    pub right: Option<RailEnvelope>,
    /// Every event, in any order.
    pub events: Vec<RunEvent>,
    /// Detail windows, at most [`DETAIL_PANELS`], each for a different event: normally those of
    /// [`worst_events`]`(&events, DETAIL_PANELS)`.
    pub details: Vec<EventDetail>,
    /// Free text lines for the caption.
    pub notes: Vec<String>,
}

/// Where things go on a run map page.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunMapLayout {
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Title and caption lines.
    pub caption: Rect,
    /// The legend row (status counts, rail colours).
    pub legend: Rect,
    /// The map: label rows, the left and right rail lanes, the position axis.
    pub overview: Rect,
    /// One rectangle per detail panel, in rank order (the order of [`RunMap::ranked_details`]);
    /// without details, one rectangle for the note that says so.
    pub details: Vec<Rect>,
}

const LEGEND_HEIGHT: u32 = 34;
const OVERVIEW_HEIGHT: u32 = 560;
const DETAIL_HEIGHT: u32 = 330;
const NO_DETAIL_HEIGHT: u32 = 90;
const DETAIL_COLUMNS: u32 = 2;

/// The rank of a status among the worst, lower first: exceeds, not assessable (someone must
/// look), ok, detected (no status).
pub fn status_rank(status: Option<Status>) -> u8 {
    match status {
        Some(Status::Exceeds) => 0,
        Some(Status::NotAssessable) => 1,
        Some(Status::Ok) => 2,
        None => 3,
    }
}

/// The indices of the `count` worst events, worst first: by rank ([`RunEvent::rank`]: by
/// status, exceeds, not assessable, ok, detected, or the text's finer order), then by severity
/// (larger first, none last), then along the track.
pub fn worst_events(events: &[RunEvent], count: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..events.len()).collect();
    order.sort_by(|&a, &b| {
        let (ea, eb) = (&events[a], &events[b]);
        ea.rank
            .cmp(&eb.rank)
            .then_with(|| match (ea.severity, eb.severity) {
                (Some(x), Some(y)) => y.total_cmp(&x),
                (Some(_), None) => std::cmp::Ordering::Less,
                (None, Some(_)) => std::cmp::Ordering::Greater,
                (None, None) => std::cmp::Ordering::Equal,
            })
            .then_with(|| ea.position_m.total_cmp(&eb.position_m))
    });
    order.truncate(count);
    order
}

impl RunMap {
    /// The rails with an envelope, left first.
    pub fn sides(&self) -> Vec<Side> {
        Side::BOTH
            .into_iter()
            .filter(|s| self.envelope(*s).is_some())
            .collect()
    }

    fn envelope(&self, side: Side) -> Option<&RailEnvelope> {
        match side {
            Side::Left => self.left.as_ref(),
            Side::Right => self.right.as_ref(),
        }
    }

    /// The detail windows in rank order (worst event first).
    pub fn ranked_details(&self) -> Vec<&EventDetail> {
        let rank = worst_events(&self.events, self.events.len());
        let mut details: Vec<&EventDetail> = self.details.iter().collect();
        details.sort_by_key(|d| rank.iter().position(|&i| i == d.event));
        details
    }

    /// The page layout this run map is drawn with.
    pub fn layout(&self) -> RunMapLayout {
        font::ensure_registered();
        let content_width = PAGE_WIDTH - 2 * PAGE_MARGIN;
        let caption = Rect {
            x: PAGE_MARGIN,
            y: PAGE_MARGIN,
            width: content_width,
            height: caption_height(draw::caption_lines(self).len()),
        };
        let legend = Rect {
            y: caption.bottom() + PANEL_GAP / 2,
            height: LEGEND_HEIGHT,
            ..caption
        };
        let overview = Rect {
            y: legend.bottom() + PANEL_GAP / 2,
            height: OVERVIEW_HEIGHT,
            ..caption
        };
        let top = overview.bottom() + PANEL_GAP;
        let details: Vec<Rect> = if self.details.is_empty() {
            vec![Rect {
                y: top,
                height: NO_DETAIL_HEIGHT,
                ..caption
            }]
        } else {
            let width = (content_width - PANEL_GAP * (DETAIL_COLUMNS - 1)) / DETAIL_COLUMNS;
            (0..self.details.len() as u32)
                .map(|i| Rect {
                    x: PAGE_MARGIN + (i % DETAIL_COLUMNS) * (width + PANEL_GAP),
                    y: top + (i / DETAIL_COLUMNS) * (DETAIL_HEIGHT + PANEL_GAP),
                    width,
                    height: DETAIL_HEIGHT,
                })
                .collect()
        };
        let bottom = details.iter().map(|r| r.bottom()).max().unwrap_or(top);
        RunMapLayout {
            width: PAGE_WIDTH,
            height: bottom + PAGE_MARGIN,
            caption,
            legend,
            overview,
            details,
        }
    }

    /// Checks every field; the first problem found is the error.
    fn check(&self, path: &Path) -> Result<(), ReportError> {
        positive(path, "speed_kmh", self.speed_kmh, "km/h")?;
        if self.left.is_none() && self.right.is_none() {
            return Err(ReportError::Empty {
                path: path.to_path_buf(),
                what: "the run's envelopes (neither left nor right given)".to_string(),
            });
        }
        for (name, env) in [("left", &self.left), ("right", &self.right)] {
            if let Some(env) = env {
                check_envelope(path, name, env)?;
            }
        }
        for (i, e) in self.events.iter().enumerate() {
            finite_value(path, &format!("events[{i}].position_m"), e.position_m)?;
            finite_value(path, &format!("events[{i}].time_s"), e.time_s)?;
            if let Some(s) = e.severity {
                finite_value(path, &format!("events[{i}].severity"), s)?;
            }
        }
        if self.details.len() > DETAIL_PANELS {
            return Err(invalid(
                path,
                format!(
                    "details holds {} windows, expected at most {DETAIL_PANELS} (those of the worst events)",
                    self.details.len()
                ),
            ));
        }
        for (k, d) in self.details.iter().enumerate() {
            check_detail(path, k, d, self.events.len())?;
            if self.details[..k].iter().any(|o| o.event == d.event) {
                return Err(invalid(
                    path,
                    format!(
                        "details[{k}] is a second window for event {}, expected one per event",
                        d.event
                    ),
                ));
            }
        }
        Ok(())
    }
}

fn check_envelope(path: &Path, name: &str, env: &RailEnvelope) -> Result<(), ReportError> {
    let field = |f: &str| format!("{name}.{f}");
    not_empty(path, &field("position_m"), &env.position_m)?;
    let n = env.position_m.len();
    same_len(
        path,
        &field("min_ms2"),
        &env.min_ms2,
        n,
        &field("position_m"),
    )?;
    same_len(
        path,
        &field("max_ms2"),
        &env.max_ms2,
        n,
        &field("position_m"),
    )?;
    finite(path, &field("position_m"), &env.position_m)?;
    finite(path, &field("min_ms2"), &env.min_ms2)?;
    finite(path, &field("max_ms2"), &env.max_ms2)?;
    crate::check::monotonic(path, &field("position_m"), &env.position_m, true)?;
    if let Some(i) = (0..n).find(|&i| env.min_ms2[i] > env.max_ms2[i]) {
        return Err(invalid(
            path,
            format!(
                "{name}.min_ms2[{i}] = {} is above {name}.max_ms2[{i}] = {}, expected min ≤ max",
                env.min_ms2[i], env.max_ms2[i]
            ),
        ));
    }
    Ok(())
}

fn check_detail(path: &Path, k: usize, d: &EventDetail, events: usize) -> Result<(), ReportError> {
    let field = |f: &str| format!("details[{k}].{f}");
    if d.event >= events {
        return Err(invalid(
            path,
            format!(
                "{} is {}, but the run has {events} events",
                field("event"),
                d.event
            ),
        ));
    }
    if d.time_s.len() < 2 {
        return Err(invalid(
            path,
            format!(
                "{} has {} samples, expected at least 2",
                field("time_s"),
                d.time_s.len()
            ),
        ));
    }
    finite(path, &field("time_s"), &d.time_s)?;
    crate::check::monotonic(path, &field("time_s"), &d.time_s, true)?;
    if d.aba_left_ms2.is_none() && d.aba_right_ms2.is_none() {
        return Err(ReportError::Empty {
            path: path.to_path_buf(),
            what: format!("{} and {}", field("aba_left_ms2"), field("aba_right_ms2")),
        });
    }
    for (name, c) in [
        ("aba_left_ms2", &d.aba_left_ms2),
        ("aba_right_ms2", &d.aba_right_ms2),
    ] {
        if let Some(c) = c {
            same_len(path, &field(name), c, d.time_s.len(), &field("time_s"))?;
            finite(path, &field(name), c)?;
        }
    }
    Ok(())
}

/// Draws `map` as a PNG at `path`, written whole or not at all (a temporary file beside it,
/// then a rename).
///
/// Errors: [`ReportError::Empty`] without an envelope, [`ReportError::NonFinite`] for a NaN or
/// infinite value, [`ReportError::LengthMismatch`] for an envelope or window whose series differ
/// in length, [`ReportError::Invalid`] for a parameter out of range (speed, order of positions,
/// too many or duplicate detail windows), [`ReportError::Write`] when the folder does not exist
/// or cannot be written. Every message starts with `path`.
pub fn draw_run_map(path: &Path, map: &RunMap) -> Result<(), ReportError> {
    if !font::ensure_registered() {
        return Err(ReportError::Font {
            path: path.to_path_buf(),
        });
    }
    map.check(path)?;
    let layout = map.layout();
    write_report(path, layout.width, layout.height, |root| {
        draw::draw_page(root, map, &layout)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn event(position_m: f64, status: Option<Status>, severity: Option<f64>) -> RunEvent {
        RunEvent {
            position_m,
            time_s: position_m / 80.0,
            rail: EventRail::Left,
            status,
            rank: status_rank(status),
            severity,
            label: String::new(),
            why: String::new(),
        }
    }

    #[test]
    fn the_full_label_adds_why_an_event_is_not_assessable() {
        let mut e = event(10.0, Some(Status::NotAssessable), None);
        assert_eq!(e.full_label(), "");
        e.why = "weak-evidence".into();
        assert_eq!(e.full_label(), "(weak-evidence)");
        e.label = "+0.00 L / -0.20 R mm one-sided-concave".into();
        assert_eq!(e.full_label(), "+0.00 L / -0.20 R mm one-sided-concave (weak-evidence)");
        e.why.clear();
        assert_eq!(e.full_label(), e.label);
    }

    #[test]
    fn worst_is_status_first_then_severity_then_position() {
        let events = vec![
            event(10.0, Some(Status::Ok), Some(160.0)),
            event(20.0, Some(Status::Exceeds), Some(175.0)),
            event(30.0, None, Some(0.4)),
            event(40.0, Some(Status::NotAssessable), None),
            event(50.0, Some(Status::Exceeds), Some(240.0)),
            event(60.0, Some(Status::Ok), None),
            event(70.0, Some(Status::Ok), Some(160.0)),
        ];
        assert_eq!(worst_events(&events, 10), vec![4, 1, 3, 0, 6, 5, 2]);
        assert_eq!(worst_events(&events, 2), vec![4, 1]);
        assert!(worst_events(&[], 4).is_empty());
    }

    /// A finer rank (the text's worst-first order: an `ok` weld to grind before one to watch)
    /// comes before the force: the map details the events the table lists first.
    #[test]
    fn a_finer_rank_comes_before_the_force() {
        let mut watch = event(10.0, Some(Status::Ok), Some(168.0));
        let mut grind = event(20.0, Some(Status::Ok), Some(120.0));
        (watch.rank, grind.rank) = (3, 2);
        assert_eq!(worst_events(&[watch, grind, event(30.0, Some(Status::Exceeds), Some(171.0))], 3), vec![2, 1, 0]);
    }

    #[test]
    fn cut_takes_the_samples_around_the_event() {
        let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
        let l: Vec<f64> = (0..100).map(|i| i as f64).collect();
        let d = EventDetail::cut(3, 0.5, 0.1, &t, Some(&l), None);
        assert_eq!(d.event, 3);
        assert_eq!(d.time_s.len(), d.aba_left_ms2.as_ref().unwrap().len());
        assert!((d.time_s[0] - 0.4).abs() < 1e-9 && (d.time_s.last().unwrap() - 0.6).abs() < 1e-9);
        assert_eq!(d.aba_left_ms2.unwrap()[0], 40.0);
        assert!(d.aba_right_ms2.is_none());
    }

    #[test]
    fn detail_panels_follow_the_rank() {
        let map = RunMap {
            name: "r".into(),
            speed_kmh: 300.0,
            speed_assumed: false,
            left: Some(RailEnvelope::from_samples(vec![0.0, 1.0], vec![0.0, 0.0])),
            right: None,
            events: vec![
                event(10.0, Some(Status::Ok), Some(100.0)),
                event(20.0, Some(Status::Exceeds), Some(200.0)),
                event(30.0, Some(Status::Ok), Some(150.0)),
            ],
            details: [0, 1, 2]
                .map(|event| EventDetail {
                    event,
                    time_s: vec![0.0, 1.0],
                    aba_left_ms2: Some(vec![0.0, 0.0]),
                    aba_right_ms2: None,
                })
                .to_vec(),
            notes: vec![],
        };
        let order: Vec<usize> = map.ranked_details().iter().map(|d| d.event).collect();
        assert_eq!(order, vec![1, 2, 0]);
        let layout = map.layout();
        assert_eq!(layout.details.len(), 3);
        assert_eq!(layout.details[0].y, layout.details[1].y);
        assert!(layout.details[2].y > layout.details[0].bottom());
        assert!(layout.details.iter().all(|r| r.bottom() <= layout.height));
    }
}
