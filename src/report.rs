//! Glue from the toolkit's types to the PNG reports of `weldcheck-report`: record reports for
//! `simulate`, `detect` and `assess`, the calibration report for `calibrate` (and for `assess
//! --calibration-png`, with the record's own point), and where each picture goes.

use std::path::{Path, PathBuf};

use weldcheck_assess::{Calibration, RecordAssessment, SideAssessment};
use weldcheck_detect::NoteCode;
use weldcheck_record::Record;
use weldcheck_report::{
    CalibrationReport, Caption, ComparisonFit, CriticalSpeedCurve, MasterLinePanel, PointSet, PredictionBand,
    RecordReport, render_calibration_report, render_record_report,
};

use crate::error::CliError;

/// Samples of the prediction band across the master line's ABA axis.
const BAND_SAMPLES: usize = 60;

/// A record's report with its channels, impact windows `(start_s, end_s)` and caption.
pub fn record_report(record: &Record, windows_s: Vec<(f64, f64)>, caption: Caption) -> RecordReport {
    let mut r = RecordReport::new(record.sample_rate_hz(), record.time_s.clone(), caption.title.clone());
    r.aba_left_ms2 = record.aba_left.clone();
    r.aba_right_ms2 = record.aba_right.clone();
    r.force_left_kn = record.force_left_kn.clone();
    r.force_right_kn = record.force_right_kn.clone();
    r.windows_s = windows_s;
    r.caption = caption;
    r
}

/// Renders a record report to `path`, the error naming the file.
pub fn write_record_png(path: &Path, report: &RecordReport) -> Result<(), CliError> {
    Ok(render_record_report(path, report)?)
}

/// Renders a calibration report to `path`, the error naming the file.
pub fn write_calibration_png(path: &Path, report: &CalibrationReport) -> Result<(), CliError> {
    Ok(render_calibration_report(path, report)?)
}

/// Where the pictures of a command over its inputs go.
///
/// A record file draws to `png` itself (or to `png/<stem>.png` when `png` is an existing
/// folder); a folder of records, a shard or several inputs draw one picture per record into
/// the folder `png`, made if absent, named `<stem><suffix>.png` (a `png` ending in `.png` is
/// refused there: it is meant as a file, and would become a folder of that name).
#[derive(Debug)]
pub struct PngTarget {
    dest: PathBuf,
    folder: bool,
    suffix: &'static str,
    /// The pictures this run has drawn or is drawing (folder mode).
    claimed: std::sync::Mutex<std::collections::HashSet<PathBuf>>,
    /// The folder is to be made ([`PngTarget::make`]), with the flag that named it.
    to_make: Option<String>,
}

impl PngTarget {
    /// Resolves and checks the destination before any work is done, so that a wrong path is
    /// one line at once, not after minutes of computing: the folder (folder mode: the inputs
    /// hold many records) is to be made by [`PngTarget::make`] once every other check has
    /// passed, or must take a new file; in file mode its folder must exist and take one.
    pub fn new(inputs: &[PathBuf], png: &Path, suffix: &'static str, flag: &str) -> Result<PngTarget, CliError> {
        let many = match inputs {
            [one] => holds_many(one).then(|| format!("{} holds many records", one.display())),
            _ => Some(format!("{} paths are given", inputs.len())),
        };
        let folder = many.is_some() || png.is_dir();
        if let Some(many) = &many {
            if png.extension().is_some_and(|e| e.eq_ignore_ascii_case("png")) {
                return Err(CliError::Usage(format!(
                    "{flag} {}: {many}, so {flag} must name a folder (one PNG per record), not a .png file",
                    png.display()
                )));
            }
            if png.exists() && !png.is_dir() {
                return Err(CliError::file(png, format!("{flag}: {many}, so {flag} must name a folder (one PNG per record), not a file")));
            }
        }
        let to_make = (many.is_some() && !png.is_dir()).then(|| flag.to_string());
        if png.is_dir() {
            check_writable(png, png, flag, "PNG")?;
        } else if many.is_none() {
            check_png_file(png, flag)?;
        }
        Ok(PngTarget { dest: png.to_path_buf(), folder, suffix, claimed: Default::default(), to_make })
    }

    /// Makes the pictures' folder where it is to be made (and checks that it takes a file):
    /// called once every check of the run's arguments has passed, so a refused run makes
    /// nothing.
    pub fn make(&self) -> Result<(), CliError> {
        if let Some(flag) = &self.to_make {
            std::fs::create_dir_all(&self.dest).map_err(CliError::io(&self.dest, format!("{flag}: cannot make the folder")))?;
            check_writable(&self.dest, &self.dest, flag, "PNG")?;
        }
        Ok(())
    }

    /// The picture of the record at `record`.
    pub fn name_for(&self, record: &Path) -> PathBuf {
        if !self.folder {
            return self.dest.clone();
        }
        let stem = record.file_stem().map_or_else(|| "record".into(), |s| s.to_string_lossy().into_owned());
        self.dest.join(format!("{stem}{}.png", self.suffix))
    }

    /// The picture of the record at `record`, taken for it: an error where another record of
    /// this run has it already (two shards' rows of the same name), so no picture is drawn
    /// over another's.
    /// Which of two such rows is refused depends on the order the threads reach them.
    pub fn claim(&self, record: &Path) -> Result<PathBuf, CliError> {
        let path = self.name_for(record);
        if self.folder {
            let mut claimed = self.claimed.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
            if !claimed.insert(path.clone()) {
                let name = record.file_stem().unwrap_or_default().to_string_lossy();
                return Err(CliError::file(
                    &path,
                    format!("another record of this run named {name} is drawn as this picture: draw records of the same name in separate runs"),
                ));
            }
        }
        Ok(path)
    }
}

/// A folder of records or a Parquet shard: one picture per record.
fn holds_many(input: &Path) -> bool {
    input.is_dir() || crate::commands::is_parquet(input)
}

/// Checks that a PNG can be written at `png` (a file path, not a folder): its folder exists and
/// takes a new file. Nothing is left behind.
pub fn check_png_file(png: &Path, flag: &str) -> Result<(), CliError> {
    check_out_file(png, flag, "PNG")
}

/// Checks that the file `what` (a "PNG", a "record") can be written at `path`, a file path, not
/// a folder: its folder exists and takes a new file. Called before the work that makes it, so a
/// wrong path is one line at once, not after minutes of computing. Nothing is left behind.
pub fn check_out_file(path: &Path, flag: &str, what: &str) -> Result<(), CliError> {
    if path.is_dir() {
        return Err(CliError::file(path, format!("{flag}: is a folder, expected a {what} file name")));
    }
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !parent.is_dir() {
        return Err(CliError::file(path, format!("{flag}: cannot write the {what}: folder {} does not exist", parent.display())));
    }
    check_writable(parent, path, flag, what)
}

/// Creates and removes a probe file in `folder`; the error names `shown` and the file `what`.
fn check_writable(folder: &Path, shown: &Path, flag: &str, what: &str) -> Result<(), CliError> {
    let probe = folder.join(format!(".weldcheck-write-probe-{}", std::process::id()));
    match std::fs::OpenOptions::new().write(true).create_new(true).open(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(CliError::io(shown, format!("{flag}: cannot write the {what} in {}", folder.display()))(e)),
    }
}

/// The side that limits the record: the lowest allowable speed (ties: the larger force).
pub fn limiting_side(a: &RecordAssessment) -> Option<(&'static str, &SideAssessment)> {
    a.sides()
        .min_by(|(_, x), (_, y)| {
            x.allowable_speed_kmh.total_cmp(&y.allowable_speed_kmh).then(y.max_force_kn.total_cmp(&x.max_force_kn))
        })
        .map(|(side, s)| (side.as_str(), s))
}

/// The record report of an assessment: the ABA limit from the calibration, the window its
/// ABA peaks were read in shaded, and the caption with the estimated force and allowable speed of the limiting side.
pub fn assessment_report(record: &Record, a: &RecordAssessment, cal: &Calibration, window_s: (f64, f64)) -> RecordReport {
    // An `ok` whose recommendation asks for more says so in the title too.
    let side_note = |code: NoteCode| a.sides().any(|(_, s)| s.notes.iter().any(|n| n.code == code));
    let status = match a.status.as_str() {
        "exceeds" => "EXCEEDS the force limit",
        "ok" if side_note(NoteCode::AllowableSpeedBelowRunning) => "ok at this speed, but a slower train can exceed: grind it",
        "ok" if a.recommendation != "within limits" => "ok, but the force interval reaches the limit: watch it",
        other => other,
    };
    let mut caption = Caption::new(format!("weldcheck assess: {} at {:.0} km/h: {status}", file_name(&a.file), a.speed_kmh));
    let limiting = limiting_side(a);
    if let Some((side, s)) = limiting {
        caption.side = Some(format!("{side} (limiting)"));
        caption.max_force_kn = finite_nonneg(s.max_force_kn);
    }
    caption.allowable_speed_kmh = finite_nonneg(a.allowable_speed_kmh);
    caption.lines.push(detection_line(&a.detection));
    caption.lines.push(format!("Verdict: {}", a.recommendation));
    for (side, s) in a.sides() {
        if !s.max_force_kn.is_finite() {
            // No estimate (the notes say why): no numbers to show.
            caption.lines.push(format!("{}: max upward ABA {:.0} m/s² → no force estimate ({})", capitalised(side.as_str()), s.max_up_aba, s.status.as_str()));
            continue;
        }
        // A speed, or "-" where there is none (a weld over the limit read as any weld); the
        // study's law is for its own 170 kN only.
        let kmh = |v: f64| if v.is_finite() { format!("{v:.0}") } else { "-".to_string() };
        let study = if s.reference_allowable_speed_kmh.is_nan() && a.force_limit_kn != weldcheck_assess::study::FORCE_LIMIT_KN {
            format!("for {} kN only", weldcheck_assess::study::FORCE_LIMIT_KN)
        } else {
            format!("{} km/h", kmh(s.reference_allowable_speed_kmh))
        };
        caption.lines.push(format!(
            "{}: max upward ABA {:.0} m/s² → force {:.1} kN [{:.0}, {:.0}] ({}); the relation's height {:.3} mm [{:.3}, {:.3}]; allowable speed {} km/h [{}, {}], study's law {study}",
            capitalised(side.as_str()),
            s.max_up_aba,
            s.max_force_kn,
            s.max_force_interval_kn.0,
            s.max_force_interval_kn.1,
            s.status.as_str(),
            s.weld_height_mm,
            s.weld_height_interval_mm.0,
            s.weld_height_interval_mm.1,
            kmh(s.allowable_speed_kmh),
            kmh(s.allowable_speed_interval_kmh.0),
            kmh(s.allowable_speed_interval_kmh.1),
        ));
    }
    // Side notes: once if both rails say the same, else naming the rail.
    let sides: Vec<_> = a.sides().collect();
    for (i, (side, s)) in sides.iter().enumerate() {
        for n in &s.notes {
            let on_all = sides.len() > 1 && sides.iter().all(|(_, o)| o.notes.contains(n));
            if !on_all {
                caption.lines.push(format!("Note ({}): {n}", side.as_str()));
            } else if i == 0 {
                caption.lines.push(format!("Note (both rails): {n}"));
            }
        }
    }
    for n in &a.notes {
        caption.lines.push(format!("Note: {n}"));
    }
    // The ABA limit at the force limit the record was judged against (`--force-limit`, else
    // the calibration's), on the master line.
    let aba_limit = if a.force_limit_kn == cal.force_limit_kn { Some(cal.master_line.aba_limit_ms2) } else { cal.master_line.line().solve_for_x(a.force_limit_kn) };
    let aba_limit = aba_limit.and_then(positive);
    caption.lines.push(match aba_limit {
        Some(aba) => format!(
            "ABA limit +{aba:.0} m/s² = where the calibration's master line (on the upward peak) reaches {} kN; the ABA peaks' window {:.4}–{:.4} s shaded (the impact and the wheel's landing)",
            a.force_limit_kn, window_s.0, window_s.1
        ),
        None => format!("No ABA limit: the calibration's master line does not reach {} kN at a positive ABA; the ABA peaks' window {:.4}–{:.4} s shaded (the impact and the wheel's landing)", a.force_limit_kn, window_s.0, window_s.1),
    });
    let mut r = record_report(record, vec![window_s], caption);
    r.aba_limit_ms2 = aba_limit;
    r.force_limit_kn = a.force_limit_kn;
    r
}

/// What the detector found, as `detect` gives it: class, side, confidence, δ and λ per rail
/// with a channel, and its status.
fn detection_line(v: &weldcheck_detect::Verdict) -> String {
    let rail = |name: &str, d: Option<f64>, l: Option<f64>| {
        d.map(|d| format!("{name} δ {d:+.3} mm{}", l.map_or(String::new(), |l| format!(", λ {l:.3} m"))))
    };
    let rails: Vec<String> = [rail("left", v.left_delta_mm, v.left_lambda_m), rail("right", v.right_delta_mm, v.right_lambda_m)].into_iter().flatten().collect();
    let status = match v.status {
        weldcheck_detect::Judgement::Judged => "judged".to_string(),
        weldcheck_detect::Judgement::NotAssessable => format!("not assessable ({})", v.reasons.iter().map(|c| c.to_string()).collect::<Vec<_>>().join(", ")),
    };
    format!("Detected: {}, side {}, confidence {:.2}; {}; {status}", v.class, v.side, v.confidence, rails.join("; "))
}

/// The calibration's report: master line (points by speed, fit, prediction band, limits,
/// downward-ABA comparison) and critical-speed curve (solver points, fitted law, the study's
/// law). With `assessed`, the record's own point on both panels (the limiting side).
pub fn calibration_report(cal: &Calibration, title: String, assessed: Option<&RecordAssessment>) -> CalibrationReport {
    let points = |aba: fn(&weldcheck_assess::calibration::SweepPoint) -> f64| PointSet {
        aba_ms2: cal.sweep.iter().map(aba).collect(),
        force_kn: cal.sweep.iter().map(|p| p.max_force_kn).collect(),
        speed_kmh: cal.sweep.iter().map(|p| p.speed_kmh).collect(),
    };
    let upward = points(|p| p.max_up_aba);
    let downward = points(|p| p.max_down_aba);
    let limiting = assessed.and_then(limiting_side);
    let band = prediction_band(cal, &upward, &downward, limiting.map(|(_, s)| s.max_up_aba));
    let (critical, unbounded) = critical_points(cal);
    let mut lines = calibration_lines(cal);
    if !unbounded.is_empty() {
        lines.push(format!("Not drawn (no critical speed in the solver's bracket): {}", unbounded.join(", ")));
    }
    // The class sweep's master lines are the table under this caption (drawn by the report).
    let (mut this_master, mut this_speed) = (None, None);
    if let (Some(a), Some((side, s))) = (assessed, limiting.filter(|(_, s)| s.max_force_kn.is_finite())) {
        (this_master, this_speed) = record_points(s);
        lines.push(format!(
            "This record ({}, {} rail, the limiting side, at {} km/h): max upward ABA {:.0} m/s², estimated force {:.0} kN [{:.0}, {:.0}] (the force spread row's factors read at this speed), the relation's height {:.3} mm, allowable speed {:.0} km/h [{:.0}, {:.0}]{}",
            file_name(&a.file),
            side,
            a.speed_kmh,
            s.max_up_aba,
            s.max_force_kn,
            s.max_force_interval_kn.0,
            s.max_force_interval_kn.1,
            s.weld_height_mm,
            s.allowable_speed_kmh,
            s.allowable_speed_interval_kmh.0,
            s.allowable_speed_interval_kmh.1,
            if this_speed.is_none() { " (no height above zero: not on the critical-speed panel)" } else { "" }
        ));
    }
    CalibrationReport {
        title,
        lines,
        master_line: MasterLinePanel {
            upward,
            fit: cal.master_line.clone(),
            band,
            force_limit_kn: cal.force_limit_kn,
            downward: Some(ComparisonFit { points: downward, fit: cal.master_line_down.clone() }),
            this_record: this_master,
            class_lines: cal.class_master_lines.clone(),
            spread: cal.spread.as_ref().map_or_else(Vec::new, |s| s.bands.clone()),
        },
        critical_speed: CriticalSpeedCurve {
            points_mm_kmh: critical,
            fit: cal.critical_speed_law.law(),
            reference: cal.reference_law,
            this_record: this_speed,
        },
    }
}

/// The master line's prediction band across the ABA range of the points, the limit and the
/// record's `record_aba` (not down to zero ABA, where it would run below zero force); none
/// where the fit or the range gives no finite band.
fn prediction_band(cal: &Calibration, upward: &PointSet, downward: &PointSet, record_aba: Option<f64>) -> Option<PredictionBand> {
    let aba_bottom = upward.aba_ms2.iter().copied().filter(|v| v.is_finite()).fold(f64::INFINITY, f64::min) * 0.95;
    let aba_top = upward
        .aba_ms2
        .iter()
        .chain(&downward.aba_ms2)
        .copied()
        .chain(positive(cal.master_line.aba_limit_ms2))
        .chain(record_aba)
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max)
        * 1.05;
    let line = cal.master_line.line();
    let band = (aba_bottom.is_finite() && aba_top > aba_bottom && line.n > 2 && line.sxx > 0.0).then(|| {
        let xs: Vec<f64> =
            (0..BAND_SAMPLES).map(|i| aba_bottom + (aba_top - aba_bottom) * i as f64 / (BAND_SAMPLES - 1) as f64).collect();
        let iv: Vec<(f64, f64)> = xs.iter().map(|x| line.prediction_interval(*x, cal.level)).collect();
        PredictionBand { aba_ms2: xs, lower_kn: iv.iter().map(|p| p.0).collect(), upper_kn: iv.iter().map(|p| p.1).collect() }
    });
    band.filter(|b| b.lower_kn.iter().chain(&b.upper_kn).all(|v| v.is_finite()))
}

/// The sweep's critical speeds as (δ mm, km/h) points, and the heights without one inside the
/// solver's bracket, as the caption names them.
fn critical_points(cal: &Calibration) -> (Vec<(f64, f64)>, Vec<String>) {
    let critical = cal
        .critical_speeds
        .iter()
        .filter_map(|c| c.speed_kmh.filter(|v| v.is_finite() && *v > 0.0).map(|v| (c.delta_mm, v)))
        .filter(|(d, _)| *d > 0.0)
        .collect();
    let unbounded = cal
        .critical_speeds
        .iter()
        .filter(|c| c.speed_kmh.is_none())
        .map(|c| format!("{:.2} mm: {} km/h", c.delta_mm, c.bound))
        .collect();
    (critical, unbounded)
}

/// The caption's lines on the fits: the master line, the ABA limit and the force estimate, the
/// critical-speed law against the study's.
fn calibration_lines(cal: &Calibration) -> Vec<String> {
    let (m, md) = (&cal.master_line, &cal.master_line_down);
    let (law, r) = (&cal.critical_speed_law, &cal.reference_law);
    vec![
        format!(
            "Master line (convex welds, both rails, λ {} m, {} runs): F = {:.1} + {:.4}·ABA kN, R² {:.3}, sd {:.1} kN; shaded: {:.0} % prediction band",
            cal.sweep_definition.wavelength_m, m.n, m.intercept_kn, m.slope_kn_per_ms2, m.r2, m.residual_sd_kn, cal.level * 100.0
        ),
        format!(
            "ABA limit: {:.0} m/s², where the master line reaches {} kN.   Downward-ABA fit (hollow, dashed): R² {:.3}, sd {:.1} kN.   assess's force estimate: cross-validated rms {:.1} kN",
            m.aba_limit_ms2, cal.force_limit_kn, md.r2, md.residual_sd_kn, cal.estimator.cv_rms_kn
        ),
        format!(
            "Law v = {}·A·(δ/{} mm)^−B: A {:.3} [{:.3}, {:.3}], B {:.3} [{:.3}, {:.3}]; reference study A {}, B {} (dashed)",
            law.v0_kmh, law.delta0_mm, law.a, law.a_ci.0, law.a_ci.1, law.b, law.b_ci.0, law.b_ci.1, r.a, r.b
        ),
    ]
}

/// The limiting side's point on the master line (ABA, force) and on the critical-speed curve
/// (height, allowable speed), each where it can be drawn (finite; on the log–log curve, above 0).
fn record_points(s: &SideAssessment) -> (Option<(f64, f64)>, Option<(f64, f64)>) {
    let master = (s.max_up_aba.is_finite() && s.max_force_kn.is_finite()).then_some((s.max_up_aba, s.max_force_kn));
    let speed = (s.weld_height_mm.is_finite() && s.weld_height_mm > 0.0 && s.allowable_speed_kmh.is_finite() && s.allowable_speed_kmh > 0.0)
        .then_some((s.weld_height_mm, s.allowable_speed_kmh));
    (master, speed)
}

fn positive(v: f64) -> Option<f64> {
    (v.is_finite() && v > 0.0).then_some(v)
}

fn finite_nonneg(v: f64) -> Option<f64> {
    (v.is_finite() && v >= 0.0).then_some(v)
}

/// The file name of a path as the records are named, for titles.
pub fn file_name(path: &str) -> String {
    Path::new(path).file_name().map_or_else(|| path.to_string(), |n| n.to_string_lossy().into_owned())
}

fn capitalised(s: &str) -> String {
    let mut c = s.chars();
    match c.next() {
        Some(f) => f.to_uppercase().chain(c).collect(),
        None => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two shards' rows of one name are known only when read: the second is refused its
    /// picture instead of drawing over the first's; a record drawn to one file claims nothing.
    #[test]
    fn a_picture_is_claimed_by_one_record_only() {
        let d = tempfile::tempdir().unwrap();
        let inputs = [d.path().join("a.parquet"), d.path().join("b.parquet")];
        let target = PngTarget::new(&inputs, &d.path().join("pics"), "", "--png").unwrap();
        assert!(!d.path().join("pics").exists(), "made before the run's checks passed");
        target.make().unwrap();
        assert!(d.path().join("pics").is_dir());
        let first = target.claim(Path::new("rec_000001.parquet")).unwrap();
        assert_eq!(first, d.path().join("pics").join("rec_000001.png"));
        assert!(target.claim(Path::new("rec_000002.parquet")).is_ok());
        let err = target.claim(Path::new("rec_000001.parquet")).unwrap_err().to_string();
        assert!(err.contains("rec_000001.png") && err.contains("another record of this run"), "{err}");
        let one = PngTarget::new(&[d.path().join("a.csv")], &d.path().join("one.png"), "", "--png").unwrap();
        assert_eq!(one.claim(Path::new("a.csv")).unwrap(), one.claim(Path::new("a.csv")).unwrap());
    }

    /// The example weld (+0.3 mm at 300 km/h, over the limit): the caption names the status in
    /// its title, the detector's class and δ as `detect` gives them, and the force to a tenth
    /// of a kN beside the limit.
    #[test]
    fn an_assessment_caption_says_what_was_detected_and_its_status() {
        let model = weldcheck_detect::verdict::shipped_model().unwrap();
        let cal = weldcheck_assess::shipped_calibration().unwrap();
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/synthetic/example_weld.csv");
        let rec = weldcheck_record::read_record(&path, &Default::default()).unwrap();
        let a = weldcheck_assess::assessment::assess_record(&rec, &model, &cal, &weldcheck_assess::assessment::AssessOptions::default()).unwrap();
        let r = assessment_report(&rec, &a, &cal, a.aba_window_s);
        assert!(r.caption.title.ends_with("EXCEEDS the force limit"), "{}", r.caption.title);
        let detected = r.caption.lines.iter().find(|l| l.starts_with("Detected: ")).expect("a detection line");
        assert!(detected.contains(&format!("{}, side {}", a.detection.class, a.detection.side)), "{detected}");
        assert!(detected.contains(&format!("left δ {:+.3} mm", a.detection.left_delta_mm.unwrap())), "{detected}");
        let (_, limiting) = limiting_side(&a).unwrap();
        assert_eq!(r.caption.max_force_kn, Some(limiting.max_force_kn));
        assert!(r.caption.facts(a.force_limit_kn).iter().any(|f| f == &format!("Estimated max contact force: {:.1} kN (limit 170 kN)", limiting.max_force_kn)));
    }
}
