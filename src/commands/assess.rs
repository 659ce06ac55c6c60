//! `weldcheck assess PATH`: is each weld of a record safe at this speed, and if not, how fast
//! may trains run. Every weld event of a record is found as `detect` finds it
//! ([`crate::commands::events`]) and assessed on its own.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use weldcheck_assess::assessment::{Status, WheelLoadSource};
use weldcheck_assess::{AssessOptions, Calibration, RecordAssessment, assess_record, assess_window, shipped_calibration};
use weldcheck_detect::{Model, NoteCode};
use weldcheck_record::{ReadOptions, Units, check_speed_kmh};

use crate::commands::Records;
use crate::commands::detect::Order;
use crate::commands::events::{Input, Judged, judge_events};
use weldcheck_detect::scan::{NoEventVerdict, ScanOptions};
use crate::commands::detect::load_model;
use crate::error::CliError;
use crate::output::{self, Kind, Tally};
use crate::report::PngTarget;

#[derive(Debug, clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// One or more of: a record (CSV), a Parquet shard of a training set (each row a record,
    /// named `FILE.parquet#rec_000123`, the name that judges the row alone), a folder of records and shards (`weldcheck assess
    /// field/*.csv` assesses each file, in the order given). A record of any length:
    /// every weld event along it, on either rail, is found and assessed (a record above 64 MiB
    /// is read as a stream, without a size cap). Exit status, over every event: 0 when every
    /// weld is within limits; 1 when any exceeds; else 3 when any is `not-assessable`
    /// (outside what the calibration and the detector cover: speed, sample rate, class and
    /// sign, weld length, channels, an ABA below the smallest calibrated weld's — see the
    /// reason codes), or a record without a weld event lies outside the detector's trained
    /// speeds, sample rates or channels (finding none there clears nothing), or a record's rail
    /// is dead along part of its track (an `unjudged` line); 2 for a usage or input error. A
    /// rail not assessable only because its weld is not known exceeds where it is over the
    /// limit read as any weld (`exceeds-any-reading`). For a folder or several PATHs, a record
    /// that cannot be read (or a `*.csv` entry that is not a regular file) makes it 2 even
    /// when another exceeds: the run is incomplete. Every exceedance is still printed and
    /// counted. 130 when interrupted (Ctrl-C, SIGTERM): a `--png` it was writing is removed.
    #[arg(required = true, value_name = "PATH")]
    pub paths: Vec<PathBuf>,
    /// Train speed, km/h (overrides the record's header, speed column and odometer's speed).
    #[arg(long, value_name = "KMH")]
    pub speed: Option<f64>,
    /// Detector model whose class, side, δ and λ the assessment reads (default: the built-in
    /// data/synthetic/classifier.json, as `weldcheck detect`).
    #[arg(long, value_name = "FILE")]
    pub model: Option<PathBuf>,
    /// Calibration file (default: the shipped data/synthetic/calibration.json, built in).
    #[arg(long, value_name = "FILE")]
    pub calibration: Option<PathBuf>,
    /// Vertical force limit, kN (default: the calibration's, 170).
    #[arg(long, value_name = "KN")]
    pub force_limit: Option<f64>,
    /// Static vertical load of one wheel of the recording vehicle, kN (default: the record's
    /// `wheel_load_kn` header, else the calibration's vehicle, 45.0 kN). The force is the
    /// calibration's plus the difference in static load; checked on the solver over 33–84 kN,
    /// outside that the record is not assessable. Without a load the force interval is the
    /// calibration's wider one for an unknown load.
    #[arg(long, value_name = "KN")]
    pub wheel_load: Option<f64>,
    /// One JSON line per weld event (`file`, `event`, `time_s`, `position_m`, the assessment),
    /// in order along each record, and a summary line for a folder or several PATHs
    /// (docs/output.md, schema 1).
    #[arg(long)]
    pub json: bool,
    /// Units of the ABA columns: m/s^2 or g (overrides the header).
    #[arg(long, value_name = "UNITS")]
    pub units: Option<String>,
    /// Negate the ABA (a sensor mounted upside down).
    #[arg(long)]
    pub flip_sign: bool,
    /// Draw each record's report (ABA with the impact window and the ABA limit, contact force
    /// when the record has it, spectrum, spectrograms, the verdict) as a PNG. For a folder of
    /// records or several PATHs, a folder (made if absent) that gets one `<record stem>.png`
    /// per record (records of the same name are refused).
    #[arg(long, value_name = "FILE.png|DIR")]
    pub png: Option<PathBuf>,
    /// Draw the calibration's report (master line, critical-speed curve, the table of master
    /// lines per class and speed band with the force spread's row) with this record's own
    /// point on both panels. For a folder of records or several PATHs, a folder that
    /// gets one `<record stem>.calibration.png` per record.
    #[arg(long, value_name = "FILE.png|DIR")]
    pub calibration_png: Option<PathBuf>,
    /// Order of the text table's rows: `position` (along the record) or `worst` (exceeding
    /// events first, then not-assessable, then ok, each by max force). JSON lines are always in
    /// order along the record.
    #[arg(long, value_enum, default_value_t = Order::Position)]
    pub order: Order,
    /// Read every record file as a stream, block by block, whatever its size (a file above
    /// 64 MiB, or one whose speed column varies, always is): memory stays bounded; a record
    /// read so is drawn (--png) as a run map from the scan's blocks, without detail panels.
    #[arg(long)]
    pub stream: bool,
}

/// Where the pictures go.
struct Pictures {
    record: Option<PngTarget>,
    calibration: Option<PngTarget>,
}

pub fn run(args: Args) -> Result<ExitCode, CliError> {
    // The reader's own rule (above 0, at most MAX_SPEED_KMH), checked before any file is read.
    if let Some(v) = args.speed {
        check_speed_kmh(v).map_err(|e| CliError::Usage(format!("--speed: {e}")))?;
    }
    if let Some(f) = args.force_limit {
        if !(f.is_finite() && f > 0.0) {
            return Err(CliError::Usage(format!("--force-limit {f}: expected a positive number of kN")));
        }
    }
    let units = match &args.units {
        None => None,
        Some(u) => Some(Units::parse(u).ok_or_else(|| CliError::Usage(format!("--units {u}: expected m/s^2 or g")))?),
    };
    let cal = match &args.calibration {
        Some(p) => Calibration::load(p),
        None => shipped_calibration(),
    }?;
    let read = ReadOptions { units, flip_sign: args.flip_sign, speed_kmh: args.speed, max_bytes: None };
    if let Some(p) = args.wheel_load {
        let (lo, hi) = weldcheck_record::WHEEL_LOAD_RANGE_KN;
        if !(lo..=hi).contains(&p) {
            return Err(CliError::Usage(format!("--wheel-load {p}: expected a static wheel load of {lo} to {hi} kN")));
        }
    }
    let opts = AssessOptions { force_limit_kn: args.force_limit, wheel_load_kn: args.wheel_load };
    let model = load_model(args.model.as_deref())?;
    let mut records = Records::list_all(&args.paths)?;
    records.stream = args.stream;
    for (png, flag, suffix) in [(&args.png, "--png", ""), (&args.calibration_png, "--calibration-png", ".calibration")] {
        if png.is_some() {
            records.check_picture_names(flag, suffix)?;
        }
    }
    let pictures = Pictures {
        record: args.png.as_deref().map(|p| PngTarget::new(&args.paths, p, "", "--png")).transpose()?,
        calibration: args
            .calibration_png
            .as_deref()
            .map(|p| PngTarget::new(&args.paths, p, ".calibration", "--calibration-png"))
            .transpose()?,
    };
    if let (Some(a), Some(b), Some(first)) = (&pictures.record, &pictures.calibration, records.first_picture_key()) {
        if a.name_for(&first) == b.name_for(&first) {
            return Err(CliError::Usage("--png and --calibration-png name the same file: give each its own".into()));
        }
    }
    for t in [&pictures.record, &pictures.calibration].into_iter().flatten() {
        t.make()?;
    }
    let results = records.judge_each(&read, |input, key| assess_one(input, key, &model, &cal, &opts, &pictures));
    let mut tally = Tally { failed: records.print_refused(COMMAND, args.json), ..Tally::default() };
    for (file, r) in results {
        match r {
            Ok((events, no_event, unjudged)) => {
                tally.judged += 1;
                for a in &events {
                    count(&mut tally, &a.assessment);
                }
                tally.count_no_event(no_event.as_ref(), unjudged.as_ref());
                if args.json {
                    if let Some(nv) = &no_event {
                        println!("{}", output::line(COMMAND, Kind::NoEvent, output::NoEventLine { file: &file, events: 0, verdict: nv }));
                    }
                    for a in &events {
                        println!("{}", output::line(COMMAND, Kind::Event, a));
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
            Err(e) if !records.folder => return Err(e),
            Err(e) => {
                output::print_error(COMMAND, args.json && records.folder, Some(&file), &e);
                tally.failed += 1;
            }
        }
    }
    if records.folder {
        print_summary(&tally, args.json);
    }
    Ok(tally.exit_code())
}

fn count(tally: &mut Tally, a: &RecordAssessment) {
    tally.events += 1;
    match a.status {
        Status::Ok => tally.ok += 1,
        Status::Exceeds => tally.exceeds += 1,
        Status::NotAssessable => tally.not_assessable += 1,
    }
}

fn print_summary(tally: &Tally, json: bool) {
    if json {
        println!("{}", output::line(COMMAND, Kind::Summary, tally.summary_with(true)));
    } else {
        let Tally { ok, exceeds, not_assessable, .. } = *tally;
        println!("{}", tally.text_line(&format!("{ok} within limits, {exceeds} exceed, {not_assessable} not assessable")));
    }
}

/// Every event of a record as `assess` judges it ([`judge_events`] scanned with `scan`:
/// detected, then its force and allowable speed), numbered in order along it.
pub fn assess_events(input: Input, scan: &ScanOptions, model: &Model, cal: &Calibration, opts: &AssessOptions) -> Result<Judged<Assessed>, CliError> {
    let mut judged = judge_events(
        input,
        scan,
        model,
        |e| {
            let a = match e.scan_onset_s() {
                Some(onset_s) => assess_window(&e.record, model, cal, opts, onset_s, e.template_z())?,
                None => assess_record(&e.record, model, cal, opts)?,
            };
            let (time_s, position_m) = e.place(a.impact_time_s, a.detection.weld_from_impact_m);
            Ok(Assessed { event: 0, time_s, position_m, sample_rate_hz: e.record.sample_rate_hz(), assessment: a })
        },
        |a| (a.assessment.impact_time_s, a.position_m),
        |a| a.assessment.detection.label.class != weldcheck_detect::label::Class::Smooth,
    )?;
    for (k, a) in judged.events.iter_mut().enumerate() {
        a.event = k + 1;
    }
    Ok(judged)
}

/// Assesses every event of one record and draws its pictures, named after `path`: the
/// record's report with the worst event's window, and that event against the calibration.
fn assess_one(input: Input, path: &Path, model: &Model, cal: &Calibration, opts: &AssessOptions, pictures: &Pictures) -> Result<(Vec<Assessed>, Option<NoEventVerdict>, Option<NoEventVerdict>), CliError> {
    let record_png = pictures.record.as_ref().map(|t| t.claim(path)).transpose()?;
    let calibration_png = pictures.calibration.as_ref().map(|t| t.claim(path)).transpose()?;
    let judged = assess_events(input, &ScanOptions::default(), model, cal, opts)?;
    let events = &judged.events;
    let worst = worst_first(&events).into_iter().next();
    if let Some(target) = &record_png {
        match (&judged.record, worst) {
            (Some(rec), Some(a)) if judged.trace.is_empty() => {
                let w = a.assessment.aba_window_s;
                let end = w.1.min(rec.time_s.last().copied().unwrap_or(w.1));
                let report = crate::report::assessment_report(rec, &a.assessment, cal, (w.0, end));
                crate::report::write_record_png(target, &report)?;
            }
            // A scanned record, with its events or without any.
            (rec, worst) => {
                let name = crate::report::file_name(&worst.map_or_else(|| path.to_string_lossy().into_owned(), |a| a.assessment.file.clone()));
                crate::commands::run_map::draw(target, &name, rec.as_ref(), &judged.trace, events.iter().map(map_event).collect(), judged.no_event.as_ref())?;
            }
        }
    }
    if let (Some(target), Some(a)) = (&calibration_png, worst) {
        let title = format!("weldcheck assess: {} against the calibration", crate::report::file_name(&a.assessment.file));
        let report = crate::report::calibration_report(cal, title, Some(&a.assessment));
        crate::report::write_calibration_png(target, &report)?;
    }
    Ok((judged.events, judged.no_event, judged.unjudged))
}

/// An event as the run map shows it: its status, ranked as the text's worst-first order ranks
/// it, then by the larger side's max force.
fn map_event(a: &Assessed) -> crate::commands::run_map::MapEvent {
    let r = &a.assessment;
    let v = &r.detection;
    // The larger force of the sides that have one, as the text table shows it.
    let force = r.sides().map(|(_, s)| s.max_force_kn).filter(|f| f.is_finite()).reduce(f64::max);
    // The detector's reasons say why it could not judge; `detector-not-assessable` only that.
    let reasons: Vec<NoteCode> = v.reasons.iter().chain(r.reasons.iter().filter(|c| **c != NoteCode::DetectorNotAssessable)).copied().collect();
    crate::commands::run_map::MapEvent {
        time_s: a.time_s,
        position_m: a.position_m,
        side: crate::commands::run_map::MapEvent::weld_rails(v.label),
        status: Some(r.status),
        rank: worst_rank(r),
        severity: force,
        label: format!("{}{}", crate::commands::run_map::MapEvent::label(v.left_delta_mm, v.right_delta_mm, &v.class, force), advice(r)),
        why: crate::commands::run_map::MapEvent::why(&reasons),
    }
}

/// What an `ok` event asks for beyond "within limits", as its map label says it: a slower
/// train can exceed (grind it: its recommendation says why), or its force interval reaches the
/// limit (watch it).
fn advice(r: &RecordAssessment) -> &'static str {
    let has = |code: NoteCode| r.sides().any(|(_, s)| s.notes.iter().any(|n| n.code == code));
    match r.status {
        Status::Ok if has(NoteCode::AllowableSpeedBelowRunning) => ": grind it",
        Status::Ok if has(NoteCode::ForceIntervalReachesLimit) => ": watch",
        _ => "",
    }
}

/// Where an assessment ranks in the worst-first order, lower first: exceeding, not assessable,
/// then ok: a slower train can take it over the limit ("grind it"), its force interval reaches
/// the limit ("watch"), the rest. The text table and the run map's detail panels both follow it.
fn worst_rank(a: &RecordAssessment) -> u8 {
    match (a.status, advice(a)) {
        (Status::Exceeds, _) => 0,
        (Status::NotAssessable, _) => 1,
        (Status::Ok, ": grind it") => 2,
        (Status::Ok, ": watch") => 3,
        (Status::Ok, _) => 4,
    }
}

/// The events, worst first: exceeding, then not assessable, then ok (those a slower train can
/// take over the limit, "grind it", before those whose force interval reaches it, "watch",
/// before the rest); each by the larger side's max force, then along the record.
fn worst_first(events: &[Assessed]) -> Vec<&Assessed> {
    let force = |a: &Assessed| a.assessment.sides().map(|(_, s)| s.max_force_kn).fold(f64::NEG_INFINITY, f64::max);
    let mut v: Vec<&Assessed> = events.iter().collect();
    v.sort_by(|a, b| {
        worst_rank(&a.assessment).cmp(&worst_rank(&b.assessment)).then(force(b).total_cmp(&force(a))).then(a.event.cmp(&b.event))
    });
    v
}

/// The command's name in its JSON lines.
const COMMAND: &str = "assess";

/// An `event` line's body: the assessment as its type serializes it, with the record's sample
/// rate beside the speed it already carries.
#[derive(serde::Serialize)]
pub struct Assessed {
    /// 1, 2, … in order along the record.
    pub event: usize,
    /// Where the event lies, s (the record's time base): as `detect` places it (the weld
    /// centre the matched filters find, else a scanned event's onset or a whole record's
    /// impact time).
    pub time_s: f64,
    /// That time's distance from the record's first sample, m; `None` without a speed or
    /// odometer.
    pub position_m: Option<f64>,
    #[serde(flatten)]
    pub assessment: RecordAssessment,
    /// The record's sample rate, Hz.
    pub sample_rate_hz: f64,
}

/// One record's events as a table, a row per event, then each event's per-side detail and
/// notes (or the answer for a record without any).
fn print_text(file: &str, events: &[Assessed], no_event: Option<&NoEventVerdict>, order: Order) {
    if let Some(nv) = no_event {
        output::print_no_event_text(file, nv);
        return;
    }
    let rows: Vec<&Assessed> = match order {
        Order::Position => events.iter().collect(),
        Order::Worst => worst_first(events),
    };
    let n = events.len();
    let first = &events[0].assessment;
    let load = match first.wheel_load_source {
        WheelLoadSource::Calibration => format!(", wheel load not given (read at the calibration's {:.1} kN)", first.wheel_load_kn),
        WheelLoadSource::Option => format!(", wheel load {:.1} kN (--wheel-load)", first.wheel_load_kn),
        WheelLoadSource::Record => format!(", wheel load {:.1} kN (the record's)", first.wheel_load_kn),
    };
    println!(
        "{file} at {:.0} km/h{load}: {n} weld event{}{}",
        first.speed_kmh,
        if n == 1 { "" } else { "s" },
        if order == Order::Worst && n > 1 { ", worst first" } else { "" }
    );
    let mm = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:+.3}"));
    println!(
        "  {:>5} {:>10} {:>10}  {:<18} {:<5} {:>8} {:>8} {:>9} {:>9}  {:<14}  {}",
        "event", "time_s", "position_m", "class", "side", "δL_mm", "δR_mm", "F_max_kN", "v_allow", "status", "recommendation"
    );
    for e in &rows {
        let a = &e.assessment;
        let d = &a.detection;
        let force = a.sides().map(|(_, s)| s.max_force_kn).filter(|f| f.is_finite()).reduce(f64::max);
        println!(
            "  {:>5} {:>10.5} {:>10} {:<18} {:<5} {:>8} {:>8} {:>9} {:>9}  {:<14}  {}",
            e.event,
            e.time_s,
            e.position_m.map_or("-".to_string(), |p| format!("{p:.2}")),
            d.class,
            d.side,
            mm(d.left_delta_mm),
            mm(d.right_delta_mm),
            number(force, 1),
            number(Some(a.allowable_speed_kmh), 0),
            a.status.as_str(),
            a.recommendation
        );
    }
    for e in &rows {
        let a = &e.assessment;
        for (side, s) in a.sides() {
            if !s.max_force_kn.is_finite() {
                // No estimate (the notes say why): no numbers to print.
                println!("  event {} {:5}: max upward ABA {:.0} m/s² → no force estimate: {}; {}", e.event, side.as_str(), s.max_up_aba, s.status.as_str(), s.recommendation);
            } else {
                print_side_numbers(e.event, side.as_str(), s, a.force_limit_kn);
            }
            for n in &s.notes {
                println!("  event {} {:5} note: {n}", e.event, side.as_str());
            }
        }
        // The load not given is said once, in the header line.
        // The ABA level is said under each side it concerns.
        let detection = a.detection.notes.iter().filter(|n| n.code != NoteCode::AbaBelowCalibrated);
        for n in detection.chain(a.notes.iter().filter(|n| n.code != NoteCode::WheelLoadNotGiven)) {
            println!("  event {} note: {n}", e.event);
        }
    }
}

/// A number for the text table with `decimals` digits, `-` when there is none (not finite).
fn number(x: Option<f64>, decimals: usize) -> String {
    x.filter(|v| v.is_finite()).map_or_else(|| "-".to_string(), |v| format!("{v:.decimals$}"))
}

/// A side's numbers, one line: force and interval against the limit, status, the relation's
/// height, allowable speed and interval, the study's law and what to do.
fn print_side_numbers(event: usize, side: &str, s: &weldcheck_assess::SideAssessment, limit_kn: f64) {
    let kmh = |v: f64| number(Some(v), 0);
    // A side over the limit read as any weld: its force is the detected class's reading, for
    // reference, and its allowable speed is not known.
    let read_as = if s.notes.iter().any(|n| n.code == NoteCode::ExceedsAnyReading) { " (read as the detected class)" } else { "" };
    println!(
        "  event {} {:5}: max upward ABA {:.0} m/s² → max force {:.1} kN [{:.1}, {:.1}]{read_as} vs {} kN: {}; the relation's height {:.3} mm [{:.3}, {:.3}]; allowable speed {} km/h [{}, {}] (study's law: {}); {}",
        event,
        side,
        s.max_up_aba,
        s.max_force_kn,
        s.max_force_interval_kn.0,
        s.max_force_interval_kn.1,
        limit_kn,
        s.status.as_str(),
        s.weld_height_mm,
        s.weld_height_interval_mm.0,
        s.weld_height_interval_mm.1,
        kmh(s.allowable_speed_kmh),
        kmh(s.allowable_speed_interval_kmh.0),
        kmh(s.allowable_speed_interval_kmh.1),
        if s.reference_allowable_speed_kmh.is_nan() && limit_kn != weldcheck_assess::study::FORCE_LIMIT_KN {
            format!("for {} kN only", weldcheck_assess::study::FORCE_LIMIT_KN)
        } else {
            kmh(s.reference_allowable_speed_kmh)
        },
        s.recommendation
    );
}
