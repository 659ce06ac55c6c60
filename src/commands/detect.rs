//! `weldcheck detect PATH`: find every weld event in each record, locate it along the record
//! and name its defect class, side, a confidence and the weld height per side.
//!
//! A record one event window long (a clip around one weld) is judged whole as always; a longer
//! one is scanned for events on either rail (`weldcheck_detect::scan`, via
//! [`crate::commands::events`]) and each event judged on its own window. The chain lives in
//! `weldcheck_detect::verdict`; this command reads, calls and prints.
//! Records outside what the model was trained on (speed unknown or outside the trained
//! speeds, sample rate outside the trained rates, fewer ABA channels than it was trained on) are
//! still answered, with
//! the status `not-assessable`, reason codes, notes and a lowered confidence.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use weldcheck_detect::verdict::shipped_model;
use weldcheck_detect::{Judgement, Model, Verdict};
use weldcheck_assess::{Calibration, shipped_calibration};
use weldcheck_record::{ReadOptions, Record, Units, check_speed_kmh};
use weldcheck_report::Caption;

use crate::commands::Records;
use crate::commands::events::{EventInput, Input, Judged, judge_events};
use weldcheck_detect::scan::{NoEventVerdict, ScanOptions};
use crate::error::CliError;
use crate::output::{self, Kind, Tally};
use crate::report::PngTarget;

#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// One or more of: a record file, a Parquet shard of a training set (each row a record,
    /// named `FILE.parquet#rec_000123`, the name that judges the row alone), a folder of *.csv records and *.parquet shards
    /// (`weldcheck detect runs/*.csv` judges each file, in the order given). A record
    /// of any length: every weld event along it, on either rail, is found and judged (a record
    /// above 64 MiB is read as a stream, without a size cap). Exit status, over every event:
    /// 0 when every event is judged; 3 when any is `not-assessable` (outside the trained speeds
    /// or sample rates, speed unknown, one ABA channel where the model was trained on two
    /// only (the shipped model judges one-channel records), a sign the model is unsure of, a
    /// scanned event only likelier a weld than not, a weld's ABA below the shipped calibration's
    /// smallest weld's on every rail it is named on: check the units, or read as a weld taller
    /// than the trained ones, a flat ABA channel: a dead sensor), or when a record
    /// without a weld event lies outside the trained speeds, sample rates or channels, or has a
    /// flat channel (finding none there clears nothing), or a record with events has a channel
    /// dead along part of its track (an `unjudged` line); 2 when any record (or a folder's entry
    /// that is not a regular file or not a readable shard, or a PATH that is none of these)
    /// cannot be read: each is one error line on stderr, and the other records are still
    /// judged; 130 when interrupted (Ctrl-C, SIGTERM): a `--png` it was writing is removed.
    #[arg(required = true, value_name = "PATH")]
    paths: Vec<PathBuf>,
    /// Model file (default: the built-in data/synthetic/classifier.json).
    #[arg(long)]
    model: Option<PathBuf>,
    /// One JSON object per weld event and line (`file`, `event`, `time_s`, `position_m`, the
    /// verdict), in order along each record, and a summary line for a folder or several PATHs
    /// (docs/output.md, schema 1).
    #[arg(long)]
    json: bool,
    /// Add `features_used` (the names of the features the record had) to each JSON event.
    #[arg(long, requires = "json")]
    features: bool,
    /// Train speed, km/h (overrides the record).
    #[arg(long, value_name = "KMH")]
    speed: Option<f64>,
    /// Units of the ABA columns: m/s^2 or g (overrides the record).
    #[arg(long)]
    units: Option<String>,
    /// Negate the ABA (sensor mounted upside down).
    #[arg(long)]
    flip_sign: bool,
    /// Draw each record's report (ABA with the impact window and the shipped calibration's ABA
    /// limit, contact force when the record has it, spectrum, spectrograms, the detected class)
    /// as a PNG. For a folder of records or several PATHs, a folder (made if absent) that gets
    /// one `<record stem>.png` per record (records of the same name are refused).
    #[arg(long, value_name = "FILE.png|DIR")]
    png: Option<PathBuf>,
    /// Order of the text table's rows: `position` (along the record) or `worst` (the larger
    /// |δ| first). JSON lines are always in order along the record.
    #[arg(long, value_enum, default_value_t = Order::Position)]
    order: Order,
    /// Read every record file as a stream, block by block, whatever its size (a file above
    /// 64 MiB, or one whose speed column varies, always is): memory stays bounded; a record
    /// read so is drawn (--png) as a run map from the scan's blocks, without detail panels.
    #[arg(long)]
    stream: bool,
}

/// The command's name in its JSON lines.
const COMMAND: &str = "detect";

/// An `event` line's body: one weld event of a record — where it lies along the record and
/// the detector's verdict on it — with the record's name, speed and rate.
#[derive(serde::Serialize)]
pub struct Detected {
    pub file: String,
    /// 1, 2, … in order along the record.
    pub event: usize,
    /// Where the event lies, s (the record's time base): the weld centre where the matched
    /// filters place it ([`EventInput::place`]); where they place none, for an event of a
    /// scanned record its onset as the scan located it, for a record judged whole its impact
    /// time.
    pub time_s: f64,
    /// That time's distance from the record's first sample, m (from its odometer column, its
    /// speed column or its speed); `None` when the record has none.
    pub position_m: Option<f64>,
    /// The train speed the event was judged at, km/h (the record's, or its mean over the
    /// event's window); `None` when unknown.
    pub speed_kmh: Option<f64>,
    /// The record's sample rate, Hz.
    pub sample_rate_hz: f64,
    #[serde(flatten)]
    pub verdict: Verdict,
    /// The features the event had; only with `--features`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub features_used: Option<Vec<String>>,
}

/// Judges one event: a scanned event on its window ([`weldcheck_detect::judge_window`]), a
/// record judged whole ([`weldcheck_detect::judge`]); placed at the weld centre the matched
/// filters find, else where the scan located it ([`EventInput::place`]).
/// A weld whose ABA is below the shipped calibration's smallest weld of its class is not
/// assessable, as `assess` says of its side (units read wrong look like this), and so is one
/// the relation reads taller than the detector was trained on (`level_notes`).
pub fn judge_event(e: &EventInput, model: &Model, cal: &Calibration) -> Result<Detected, CliError> {
    let verdict = match e.scan_onset_s() {
        Some(onset_s) => weldcheck_detect::judge_window(&e.record, model, onset_s, e.template_z()),
        None => weldcheck_detect::judge(&e.record, model),
    };
    let mut verdict = verdict.map_err(|err| CliError::file(e.record.name(), err))?;
    verdict.add_reasons(weldcheck_assess::assessment::level_notes(&e.record, &verdict, cal));
    let mut d = detected(&e.record, verdict);
    (d.time_s, d.position_m) = e.place(d.verdict.impact_time_s, d.verdict.weld_from_impact_m);
    Ok(d)
}

/// A verdict on `rec` as `detect` gives it (numbered and placed by the caller).
fn detected(rec: &Record, verdict: weldcheck_detect::Verdict) -> Detected {
    Detected {
        file: rec.name(),
        event: 0,
        time_s: verdict.impact_time_s,
        position_m: None,
        speed_kmh: rec.speed_kmh,
        sample_rate_hz: rec.sample_rate_hz(),
        verdict,
        features_used: None,
    }
}

/// Every event of a record as `detect` judges it ([`judge_events`] with [`judge_event`]), in
/// order along it, scanned with `opts`, the ABA level checked against `cal`.
pub fn judge_record(input: Input, opts: &ScanOptions, model: &Model, cal: &Calibration) -> Result<Judged<Detected>, CliError> {
    judge_events(
        input,
        opts,
        model,
        |e| judge_event(e, model, cal),
        |d| (d.verdict.impact_time_s, d.position_m),
        |d| d.verdict.label.class != weldcheck_detect::label::Class::Smooth,
    )
}

/// Judges every event of a record, numbered along it, and draws the record's report to `png`:
/// the events, and the answer for a record without any (`scan::no_event_verdict`).
fn detect_record(input: Input, path: &Path, model: &Model, cal: &Calibration, png: Option<&Path>, aba_limit_ms2: Option<f64>) -> Result<(Vec<Detected>, Option<NoEventVerdict>, Option<NoEventVerdict>), CliError> {
    let judged = judge_record(input, &ScanOptions::default(), model, cal)?;
    let mut events = judged.events;
    for (k, d) in events.iter_mut().enumerate() {
        d.event = k + 1;
    }
    if let Some(png) = png {
        match &judged.record {
            Some(rec) if judged.trace.is_empty() => draw(rec, &events, png, aba_limit_ms2)?,
            rec => {
                let name = rec.as_ref().map_or_else(|| events.first().map_or_else(|| path.to_string_lossy().into_owned(), |d| d.file.clone()), |r| r.name());
                crate::commands::run_map::draw(png, &crate::report::file_name(&name), rec.as_ref(), &judged.trace, events.iter().map(map_event).collect(), judged.no_event.as_ref())?;
            }
        }
    }
    Ok((events, judged.no_event, judged.unjudged))
}

/// An event as the run map shows it: no status (detect gives no force), ranked by the larger |δ|.
fn map_event(d: &Detected) -> crate::commands::run_map::MapEvent {
    let v = &d.verdict;
    let severity = [v.left_delta_mm, v.right_delta_mm].into_iter().flatten().map(f64::abs).reduce(f64::max);
    // No force: a judged event is marked "detected"; one the detector cannot judge as not assessable.
    let status = (v.status == Judgement::NotAssessable).then_some(weldcheck_assess::assessment::Status::NotAssessable);
    crate::commands::run_map::MapEvent {
        time_s: d.time_s,
        position_m: d.position_m,
        side: crate::commands::run_map::MapEvent::weld_rails(v.label),
        status,
        rank: weldcheck_report::run_map::status_rank(status),
        severity,
        label: crate::commands::run_map::MapEvent::label(v.left_delta_mm, v.right_delta_mm, &v.class, None),
        why: crate::commands::run_map::MapEvent::why(&v.reasons),
    }
}

/// Draws a record's report with every event's window shaded.
fn draw(rec: &Record, events: &[Detected], png: &Path, aba_limit_ms2: Option<f64>) -> Result<(), CliError> {
    let mut caption = Caption::new(format!("weldcheck detect: {}", crate::report::file_name(&rec.name())));
    let mm = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:+.3} mm"));
    let speed = rec.speed_kmh.map_or("speed unknown".to_string(), |s| format!("{s} km/h"));
    if let [d] = events {
        let v = &d.verdict;
        caption.class = Some(v.class.clone());
        caption.side = Some(v.side.clone());
        caption.confidence = Some(v.confidence.clamp(0.0, 1.0));
        caption.lines.push(format!(
            "Estimated weld height δ: left {}, right {}; {speed}; impact at {:.4} s (window {:.4}–{:.4} s shaded)",
            mm(v.left_delta_mm),
            mm(v.right_delta_mm),
            v.impact_time_s,
            v.impact.start_s,
            v.impact.end_s
        ));
    } else {
        caption.lines.push(format!("{} weld events; {speed}; each event's impact window shaded", events.len()));
        for d in events.iter().take(MAX_CAPTION_EVENTS) {
            let v = &d.verdict;
            caption.lines.push(format!(
                "Event {} at {:.4} s: {} side {} (confidence {:.2}), δ left {}, right {}",
                d.event,
                d.time_s,
                v.class,
                v.side,
                v.confidence,
                mm(v.left_delta_mm),
                mm(v.right_delta_mm)
            ));
        }
    }
    if let Some(l) = aba_limit_ms2 {
        caption.lines.push(format!("ABA limit +{l:.0} m/s² on the upward peak: the shipped calibration's (where its master line reaches the force limit); `weldcheck assess` gives the force and allowable speed"));
    }
    if let [d] = events {
        for n in &d.verdict.notes {
            caption.lines.push(format!("Note: {n}"));
        }
    }
    let windows = events.iter().map(|d| (d.verdict.impact.start_s, d.verdict.impact.end_s)).collect();
    let mut report = crate::report::record_report(rec, windows, caption);
    report.aba_limit_ms2 = aba_limit_ms2;
    crate::report::write_record_png(png, &report)
}

/// The most events a picture's caption lists.
const MAX_CAPTION_EVENTS: usize = 8;

/// The model to use: a file, or the built-in one.
pub fn load_model(path: Option<&Path>) -> Result<Model, CliError> {
    match path {
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| CliError::file(p, format!("cannot read model: {e}")))?;
            Ok(Model::from_json(&text, p)?)
        }
        None => Ok(shipped_model()?),
    }
}

/// Which order the text table lists a record's events in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Order {
    /// Along the record.
    Position,
    /// The worst first: `assess` exceeding events first, then not-assessable, then ok, each by
    /// the larger side's max force; `detect` by the larger |δ|.
    Worst,
}

/// The larger |δ| of an event's rails, mm (0 without any).
fn worst_delta_mm(v: &Verdict) -> f64 {
    v.delta_mm().iter().flatten().fold(0.0f64, |m, d| m.max(d.abs()))
}

/// One record's events as a table, a row per event, then each event's notes (or the answer for
/// a record without any).
fn print_text(file: &str, events: &[Detected], no_event: Option<&NoEventVerdict>, order: Order) {
    if let Some(nv) = no_event {
        output::print_no_event_text(file, nv);
        return;
    }
    let mut rows: Vec<&Detected> = events.iter().collect();
    if order == Order::Worst {
        rows.sort_by(|a, b| worst_delta_mm(&b.verdict).total_cmp(&worst_delta_mm(&a.verdict)).then(a.event.cmp(&b.event)));
    }
    let mm = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:+.3}"));
    let m = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.3}"));
    let n = events.len();
    println!("{file}: {n} weld event{}{}", if n == 1 { "" } else { "s" }, if order == Order::Worst && n > 1 { ", worst first" } else { "" });
    println!(
        "  {:>5} {:>10} {:>10}  {:<18} {:<5} {:>5} {:>8} {:>8} {:>7} {:>7}  {}",
        "event", "time_s", "position_m", "class", "side", "conf", "δL_mm", "δR_mm", "λL_m", "λR_m", "status"
    );
    for d in &rows {
        let v = &d.verdict;
        let status = match v.status {
            Judgement::Judged => "judged",
            Judgement::NotAssessable => "not-assessable",
        };
        println!(
            "  {:>5} {:>10.5} {:>10} {:<18} {:<5} {:>5.2} {:>8} {:>8} {:>7} {:>7}  {status}",
            d.event,
            d.time_s,
            d.position_m.map_or("-".to_string(), |p| format!("{p:.2}")),
            v.class,
            v.side,
            v.confidence,
            mm(v.left_delta_mm),
            mm(v.right_delta_mm),
            m(v.left_lambda_m),
            m(v.right_lambda_m)
        );
    }
    for d in &rows {
        for note in &d.verdict.notes {
            println!("  event {} note: {note}", d.event);
        }
    }
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    let units = match &args.units {
        Some(u) => Some(Units::parse(u).ok_or_else(|| CliError::Usage(format!("--units {u:?}: expected m/s^2 or g")))?),
        None => None,
    };
    // The reader's own rule (above 0, at most MAX_SPEED_KMH), checked before any file is read.
    if let Some(v) = args.speed {
        check_speed_kmh(v).map_err(|e| CliError::Usage(format!("--speed: {e}")))?;
    }
    let opts = ReadOptions { units, flip_sign: args.flip_sign, speed_kmh: args.speed, ..ReadOptions::default() };
    let model = load_model(args.model.as_deref())?;
    let mut records = Records::list_all(&args.paths)?;
    records.stream = args.stream;
    if args.png.is_some() {
        records.check_picture_names("--png", "")?;
    }
    let png = args.png.as_deref().map(|p| PngTarget::new(&args.paths, p, "", "--png")).transpose()?;
    if let Some(t) = &png {
        t.make()?;
    }
    // The ABA level is checked, and the ABA limit drawn on the pictures, by the shipped
    // calibration.
    let cal = shipped_calibration()?;
    let aba_limit = png.as_ref().and(Some(cal.master_line.aba_limit_ms2).filter(|l| l.is_finite() && *l > 0.0));
    let results = records.judge_each(&opts, |input, key| {
        let target = png.as_ref().map(|t| t.claim(key)).transpose()?;
        detect_record(input, key, &model, &cal, target.as_deref(), aba_limit)
    });
    let mut tally = Tally { failed: records.print_refused(COMMAND, args.json), ..Tally::default() };
    for (file, r) in results {
        match r {
            Ok((mut events, no_event, unjudged)) => {
                tally.judged += 1;
                tally.events += events.len();
                tally.not_assessable += events.iter().filter(|d| d.verdict.status == Judgement::NotAssessable).count();
                tally.count_no_event(no_event.as_ref(), unjudged.as_ref());
                if args.json {
                    if let Some(nv) = &no_event {
                        println!("{}", output::line(COMMAND, Kind::NoEvent, output::NoEventLine { file: &file, events: 0, verdict: nv }));
                    }
                    for d in &mut events {
                        if args.features {
                            d.features_used = Some(std::mem::take(&mut d.verdict.features_used));
                        }
                        println!("{}", output::line(COMMAND, Kind::Event, &*d));
                    }
                    if let Some(u) = &unjudged {
                        println!("{}", output::line(COMMAND, Kind::Unjudged, output::NoEventLine { file: &file, events: events.len(), verdict: u }));
                    }
                } else {
                    print_text(&file, &events, no_event.as_ref(), args.order);
                    if let Some(u) = &unjudged {
                        output::print_unjudged_text(&file, u);
                    }
                }
            }
            Err(e) => {
                output::print_error(COMMAND, args.json && records.folder, Some(&file), &e);
                tally.failed += 1;
            }
        }
    }
    if records.folder && args.json {
        println!("{}", output::line(COMMAND, Kind::Summary, tally.summary()));
    } else if records.folder {
        println!("{}", tally.text_line(&format!("{} not assessable", tally.not_assessable)));
    }
    Ok(tally.exit_code())
}
