//! The JSON output contract of `assess --json` and `detect --json` (docs/output.md): one JSON
//! object per line, each in the same envelope — `schema`, `kind`, `command` — followed by the
//! kind's own fields. A folder run ends with one `summary` line.

use serde::Serialize;

/// The version of the JSON lines' shapes; raised when a field is renamed, removed or changes
/// meaning (a new field does not raise it).
pub const SCHEMA: u32 = 1;

/// What a line is.
#[derive(Clone, Copy, Debug, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// One record's answer.
    Event,
    /// The counts of a folder run.
    Summary,
    /// A record (or folder entry) that could not be read or judged.
    Error,
    /// A record read and scanned in which no weld event was found (so every record read has a
    /// line: its events, or this).
    #[serde(rename = "no-event")]
    NoEvent,
    /// A scanned record with events, part of whose track a rail could not be judged along (a
    /// flat channel): the answer for the track outside its events.
    Unjudged,
}

/// The body of a `no-event` line.
#[derive(Serialize)]
pub struct NoEventLine<'a> {
    pub file: &'a str,
    /// The record's weld events: 0 on a `no-event` line, their number on an `unjudged` one.
    pub events: usize,
    /// `judged`, or `not-assessable` with its `reasons` where the record lies outside what the
    /// detector was trained on, and what to know of the answer (`scan::no_event_verdict`).
    #[serde(flatten)]
    pub verdict: &'a weldcheck_detect::scan::NoEventVerdict,
}

/// One line: the envelope and its body's fields, flattened.
#[derive(Serialize)]
struct Line<'a, T: Serialize> {
    schema: u32,
    kind: Kind,
    command: &'a str,
    #[serde(flatten)]
    body: T,
}

/// A record without events as text output says it: the line (with the status where it is not
/// assessable), then each of its notes.
pub fn print_no_event_text(file: &str, verdict: &weldcheck_detect::scan::NoEventVerdict) {
    match verdict.status {
        weldcheck_detect::Judgement::Judged => println!("{file}: no weld event found"),
        weldcheck_detect::Judgement::NotAssessable => {
            println!("{file}: no weld event found, but not assessable: the record lies outside what the detector was trained on (see the notes), so a weld may have been missed")
        }
    }
    for note in &verdict.notes {
        println!("  note: {note}");
    }
}

/// The text answer for the track outside a record's events where a rail's channel is flat
/// along it (`scan::flat_stretch_verdict`).
pub fn print_unjudged_text(file: &str, verdict: &weldcheck_detect::scan::NoEventVerdict) {
    println!("{file}: outside its events, not assessable along part of the record: a rail's ABA is flat there (see the notes), so a weld on it may have been missed");
    for note in &verdict.notes {
        println!("  note: {note}");
    }
}

/// Serializes one line of `command`'s output.
pub fn line<T: Serialize>(command: &str, kind: Kind, body: T) -> String {
    // The bodies are plain structs of numbers, strings and options: serializing cannot fail.
    serde_json::to_string(&Line { schema: SCHEMA, kind, command, body }).expect("a JSON line serializes")
}

/// The body of an `error` line.
#[derive(Serialize)]
pub struct ErrorLine<'a> {
    /// The record or entry, as given; absent when the error is not about one file.
    pub file: Option<&'a str>,
    /// The same one-line message as on stderr.
    pub message: String,
}

/// The body of a `summary` line: the counts of a folder run, the same keys for both commands.
#[derive(Default, Serialize)]
pub struct Summary {
    /// Every record and refused entry.
    pub records: usize,
    /// Records answered (each with its events; a long record without a weld with none).
    pub judged: usize,
    /// Weld events found in them (one `event` line each).
    pub events: usize,
    /// Records and entries that could not be read or judged (an `error` line each).
    pub errors: usize,
    /// `assess`: events within the limit; `null` for `detect`, which judges no limit.
    pub ok: Option<usize>,
    /// `assess`: events over the limit; `null` for `detect`.
    pub exceeds: Option<usize>,
    /// Events answered `not-assessable` (outside what was calibrated or trained).
    pub not_assessable: usize,
    /// Records without events answered `not-assessable` (their `no-event` line's status).
    pub no_event_not_assessable: usize,
    /// Records with events whose track outside them is not assessable (an `unjudged` line).
    pub unjudged: usize,
}

/// What a folder run found, record by record.
#[derive(Clone, Copy, Default)]
pub struct Tally {
    /// Records answered.
    pub judged: usize,
    /// Events found in them.
    pub events: usize,
    /// `assess`: events `ok`.
    pub ok: usize,
    /// `assess`: events `exceeds`.
    pub exceeds: usize,
    /// Events `not-assessable`.
    pub not_assessable: usize,
    /// Records without events answered `not-assessable`.
    pub no_event_not_assessable: usize,
    /// Records with events and an `unjudged` line.
    pub unjudged: usize,
    /// Records that could not be read or judged, and refused entries.
    pub failed: usize,
}

impl Tally {
    /// The summary line's body; `with_limits`: `assess`'s `ok` and `exceeds` counts.
    pub fn summary_with(&self, with_limits: bool) -> Summary {
        Summary {
            records: self.judged + self.failed,
            judged: self.judged,
            events: self.events,
            errors: self.failed,
            ok: with_limits.then_some(self.ok),
            exceeds: with_limits.then_some(self.exceeds),
            not_assessable: self.not_assessable,
            no_event_not_assessable: self.no_event_not_assessable,
            unjudged: self.unjudged,
        }
    }

    /// Counts a record answered without events where it is not assessable, and one with events
    /// and an `unjudged` line.
    pub fn count_no_event(&mut self, verdict: Option<&weldcheck_detect::scan::NoEventVerdict>, unjudged: Option<&weldcheck_detect::scan::NoEventVerdict>) {
        self.no_event_not_assessable += usize::from(verdict.is_some_and(|v| v.status == weldcheck_detect::Judgement::NotAssessable));
        self.unjudged += usize::from(unjudged.is_some());
    }

    /// A folder run's closing line in text: the records and events, then `verdicts` (each
    /// command's counts of its events), then the records not assessable without events or
    /// along part of their track.
    pub fn text_line(&self, verdicts: &str) -> String {
        let (n, u) = (self.no_event_not_assessable, self.unjudged);
        let without = if n > 0 { format!("; {n} record(s) without a weld event not assessable") } else { String::new() };
        let part = if u > 0 { format!("; {u} record(s) not assessable along part of their track outside their events") } else { String::new() };
        let plural = if self.events == 1 { "" } else { "s" };
        format!("{} records ({} unreadable), {} weld event{plural}: {verdicts}{without}{part}", self.judged + self.failed, self.failed, self.events)
    }

    /// `detect`'s summary.
    pub fn summary(&self) -> Summary {
        self.summary_with(false)
    }

    /// 2 when any record was not judged (the run is incomplete, whatever the others say),
    /// else 1 when any weld event exceeds, else 3 when any event (or a record without events,
    /// or the track outside a record's events: an `unjudged` line) is not assessable, else 0.
    pub fn exit_code(&self) -> std::process::ExitCode {
        use std::process::ExitCode;
        if self.failed > 0 {
            ExitCode::from(2)
        } else if self.exceeds > 0 {
            ExitCode::from(1)
        } else if self.not_assessable + self.no_event_not_assessable + self.unjudged > 0 {
            ExitCode::from(3)
        } else {
            ExitCode::SUCCESS
        }
    }
}

/// Prints a folder run's error: one line on stderr, and an `error` line on stdout with --json.
pub fn print_error(command: &str, json: bool, file: Option<&str>, message: &dyn std::fmt::Display) {
    eprintln!("weldcheck: error: {message}");
    if json {
        println!("{}", line(command, Kind::Error, ErrorLine { file, message: message.to_string() }));
    }
}
