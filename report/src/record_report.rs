//! The record report: what one wheelset saw over one stretch of track, and the verdict on it.
//!
//! One column per rail (one column across the page for a one-sided record); rows, top to
//! bottom: ABA with the impact windows shaded and the ABA limit (if any) as a line on upward ABA; contact force
//! with its limit (only when the record carries forces, as simulated records do); the amplitude
//! spectrum of the first impact window; the spectrogram of the whole record. Both columns share
//! their y scales (and the spectrogram its colour scale) so the rails compare at a glance.
//! A simulate report is this same report fed with the simulated forces.

use std::borrow::Cow;
use std::path::Path;

use plotters::style::text_anchor::VPos;
use weldcheck_assess::study::FORCE_LIMIT_KN;
use weldcheck_record::Side;

use crate::canvas::write_report;
use crate::caption::{caption_lines, draw_caption};
use crate::check::{finite, finite_value, invalid, monotonic, not_empty, positive, same_len};
use crate::layout::{PageLayout, Panel, PanelKind, Rect, rail_title, record_layout};
use crate::panels::{
    LimitLine, SeriesPanel, SpectrogramPanel, SpectrumPanel, draw_series, draw_spectrogram,
    draw_spectrum,
};
use crate::spectrum::{AmplitudeSpectrum, amplitude_spectrum};
use crate::stft::{Spectrogram, StftParams, spectrogram};
use crate::style::{
    Area, DrawResult, draw_note, min_max, padded, round_sig, side_colour, sub_area, tick,
};
use crate::{ReportError, font};

/// Default top of the frequency axes, Hz: above the 100 Hz, 600 Hz and 1500 Hz bands that weld
/// impacts excite.
pub const DEFAULT_MAX_FREQUENCY_HZ: f64 = 3000.0;
/// Dynamic range of the spectrogram's colour scale, dB below its maximum.
const SPECTROGRAM_RANGE_DB: f64 = 60.0;
/// An ABA limit more than this many times the record's peak |ABA| is named, not drawn.
const ABA_LIMIT_OFF_SCALE: f64 = 3.0;
/// Dynamic range of the spectrum's amplitude axis (a factor of 10⁴, 80 dB).
const SPECTRUM_RANGE: f64 = 1e4;

/// The caption block: a title, then the verdict fields that are given, then free text. Every
/// field but the title is optional: what is `None` is not shown.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Caption {
    /// First line, in bold ("Record 17, km 12.345, 300 km/h").
    pub title: String,
    /// Detected defect class ("one-sided convex").
    pub class: Option<String>,
    /// Side where the defect matters ("left", "right", "both").
    pub side: Option<String>,
    /// Classifier confidence, 0 to 1 (shown as a percentage).
    pub confidence: Option<f64>,
    /// Estimated max contact force, kN (shown beside the force limit).
    pub max_force_kn: Option<f64>,
    /// Allowable speed, km/h.
    pub allowable_speed_kmh: Option<f64>,
    /// Free text lines, shown below, word-wrapped to the page width.
    pub lines: Vec<String>,
}

impl Caption {
    /// A caption with only a title.
    pub fn new(title: impl Into<String>) -> Caption {
        Caption {
            title: title.into(),
            ..Caption::default()
        }
    }

    /// The verdict fields as "Name: value" items, in display order.
    pub fn facts(&self, force_limit_kn: f64) -> Vec<String> {
        let mut facts = Vec::new();
        if let Some(class) = &self.class {
            facts.push(format!("Class: {class}"));
        }
        if let Some(side) = &self.side {
            facts.push(format!("Side: {side}"));
        }
        if let Some(c) = self.confidence {
            facts.push(format!("Confidence: {:.0} %", 100.0 * c));
        }
        if let Some(f) = self.max_force_kn {
            facts.push(format!(
                "Estimated max contact force: {f:.1} kN (limit {force_limit_kn:.0} kN)"
            ));
        }
        if let Some(v) = self.allowable_speed_kmh {
            facts.push(format!("Allowable speed: {v:.0} km/h"));
        }
        facts
    }

    /// Checks the numbers (finite; confidence within 0–1, force and speed not negative).
    fn check(&self, path: &Path) -> Result<(), ReportError> {
        if let Some(c) = self.confidence {
            finite_value(path, "caption.confidence", c)?;
            if !(0.0..=1.0).contains(&c) {
                return Err(invalid(
                    path,
                    format!("caption.confidence is {c}, expected 0 to 1"),
                ));
            }
        }
        for (field, v) in [
            ("caption.max_force_kn", self.max_force_kn),
            ("caption.allowable_speed_kmh", self.allowable_speed_kmh),
        ] {
            if let Some(v) = v {
                finite_value(path, field, v)?;
                if v < 0.0 {
                    return Err(invalid(path, format!("{field} is {v}, expected 0 or more")));
                }
            }
        }
        Ok(())
    }
}

/// Everything a record report draws. Series are plain vectors sampled at the instants of
/// `time_s`; build one with [`RecordReport::new`] and set the fields the record has.
///
/// NaN and infinite values are rejected with [`ReportError::NonFinite`], not skipped.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordReport {
    /// Sample rate, Hz (used by the spectrum and spectrogram; the record reader has checked that
    /// `time_s` is uniform at this rate).
    pub sample_rate_hz: f64,
    /// Sample instants, s, strictly increasing. At least two.
    pub time_s: Vec<f64>,
    /// Track position of each sample, m, strictly monotonic (either direction). When given, the
    /// series and the spectrogram are drawn against position instead of time.
    pub position_m: Option<Vec<f64>>,
    /// Left axle box acceleration, m/s², upward positive.
    pub aba_left_ms2: Option<Vec<f64>>,
    /// Right axle box acceleration, m/s², upward positive.
    pub aba_right_ms2: Option<Vec<f64>>,
    /// Left wheel–rail contact force, kN (simulated records).
    pub force_left_kn: Option<Vec<f64>>,
    /// Right wheel–rail contact force, kN (simulated records).
    pub force_right_kn: Option<Vec<f64>>,
    /// Impact windows `(start, end)` in seconds on the `time_s` scale, shaded on the series
    /// panels. The spectrum panel shows the first; without windows it shows the whole record.
    pub windows_s: Vec<(f64, f64)>,
    /// ABA limit, m/s², drawn as a line at +limit on the ABA panels (the master line reads the
    /// upward peak; a downward peak past −limit means nothing).
    pub aba_limit_ms2: Option<f64>,
    /// Contact force limit, kN, drawn on the force panels (the study's [`FORCE_LIMIT_KN`]).
    pub force_limit_kn: f64,
    /// Top of the spectrum's and spectrogram's frequency axes, Hz
    /// ([`DEFAULT_MAX_FREQUENCY_HZ`]). If the Nyquist frequency is lower, the band above it is
    /// greyed out and marked.
    pub max_frequency_hz: f64,
    /// The caption block.
    pub caption: Caption,
}

impl RecordReport {
    /// A report of the record sampled at `time_s` with nothing drawn yet: no channels, no
    /// windows, no ABA limit, the study's force limit (170 kN), frequency axes to 3 kHz, a caption with
    /// only `title`.
    pub fn new(sample_rate_hz: f64, time_s: Vec<f64>, title: impl Into<String>) -> RecordReport {
        RecordReport {
            sample_rate_hz,
            time_s,
            position_m: None,
            aba_left_ms2: None,
            aba_right_ms2: None,
            force_left_kn: None,
            force_right_kn: None,
            windows_s: Vec::new(),
            aba_limit_ms2: None,
            force_limit_kn: FORCE_LIMIT_KN,
            max_frequency_hz: DEFAULT_MAX_FREQUENCY_HZ,
            caption: Caption::new(title),
        }
    }

    /// The rails that have a column: those with an ABA or a force channel, left first.
    pub fn sides(&self) -> Vec<Side> {
        Side::BOTH
            .into_iter()
            .filter(|s| self.aba(*s).is_some() || self.force(*s).is_some())
            .collect()
    }

    /// Whether the record carries any contact force (and so gets a force row).
    pub fn has_force(&self) -> bool {
        self.force_left_kn.is_some() || self.force_right_kn.is_some()
    }

    /// The page layout this report is drawn with: image size, caption block and one
    /// [`Panel`](crate::Panel) per side and row.
    pub fn layout(&self) -> PageLayout {
        font::ensure_registered();
        record_layout(&self.sides(), self.has_force(), self.caption_text().len())
    }

    fn aba(&self, side: Side) -> Option<&[f64]> {
        match side {
            Side::Left => self.aba_left_ms2.as_deref(),
            Side::Right => self.aba_right_ms2.as_deref(),
        }
    }

    fn force(&self, side: Side) -> Option<&[f64]> {
        match side {
            Side::Left => self.force_left_kn.as_deref(),
            Side::Right => self.force_right_kn.as_deref(),
        }
    }

    fn caption_text(&self) -> Vec<String> {
        caption_lines(
            &self.caption.facts(self.force_limit_kn),
            &self.caption.lines,
        )
    }

    /// Checks every field; the first problem found is the error.
    fn check(&self, path: &Path) -> Result<(), ReportError> {
        positive(path, "sample_rate_hz", self.sample_rate_hz, "Hz")?;
        not_empty(path, "time_s", &self.time_s)?;
        if self.time_s.len() < 2 {
            return Err(invalid(
                path,
                "time_s has 1 sample, expected at least 2".to_string(),
            ));
        }
        finite(path, "time_s", &self.time_s)?;
        monotonic(path, "time_s", &self.time_s, true)?;
        let n = self.time_s.len();
        if let Some(pos) = &self.position_m {
            same_len(path, "position_m", pos, n, "time_s")?;
            finite(path, "position_m", pos)?;
            monotonic(path, "position_m", pos, pos[1] > pos[0])?;
        }
        let channels = [
            ("aba_left_ms2", &self.aba_left_ms2),
            ("aba_right_ms2", &self.aba_right_ms2),
            ("force_left_kn", &self.force_left_kn),
            ("force_right_kn", &self.force_right_kn),
        ];
        if channels.iter().all(|(_, c)| c.is_none()) {
            return Err(ReportError::Empty {
                path: path.to_path_buf(),
                what: "the record's channel list (no ABA or force series given)".to_string(),
            });
        }
        for (field, channel) in channels {
            if let Some(values) = channel {
                same_len(path, field, values, n, "time_s")?;
                finite(path, field, values)?;
            }
        }
        let (t0, t1) = (self.time_s[0], self.time_s[n - 1]);
        for (i, &(a, b)) in self.windows_s.iter().enumerate() {
            finite_value(path, &format!("windows_s[{i}].start"), a)?;
            finite_value(path, &format!("windows_s[{i}].end"), b)?;
            if b <= a {
                return Err(invalid(
                    path,
                    format!(
                        "windows_s[{i}] runs from {a} s to {b} s, expected its end after its start"
                    ),
                ));
            }
            if b < t0 || a > t1 {
                return Err(invalid(
                    path,
                    format!("windows_s[{i}] ({a}–{b} s) lies outside the record ({t0}–{t1} s)"),
                ));
            }
        }
        if let Some(limit) = self.aba_limit_ms2 {
            positive(path, "aba_limit_ms2", limit, "m/s²")?;
        }
        positive(path, "force_limit_kn", self.force_limit_kn, "kN")?;
        positive(path, "max_frequency_hz", self.max_frequency_hz, "Hz")?;
        self.caption.check(path)
    }

    /// The x value of each sample (time or position) and the axis name.
    fn x_axis(&self) -> (Cow<'_, [f64]>, &'static str) {
        match &self.position_m {
            Some(p) => (Cow::Borrowed(p.as_slice()), "Track position (m)"),
            None => (Cow::Borrowed(self.time_s.as_slice()), "Time (s)"),
        }
    }

    /// Maps a time (s, on the `time_s` scale) to the x axis, interpolating position linearly
    /// (and extrapolating with the end slopes).
    fn x_of_time(&self, t: f64) -> f64 {
        let Some(pos) = &self.position_m else {
            return t;
        };
        let ts = &self.time_s;
        let i = ts.partition_point(|v| *v < t).clamp(1, ts.len() - 1);
        let (ta, tb, pa, pb) = (ts[i - 1], ts[i], pos[i - 1], pos[i]);
        pa + (pb - pa) * (t - ta) / (tb - ta)
    }

    /// The samples of the first window, or the whole record, and how the panel names them.
    fn spectrum_segment(&self) -> (std::ops::Range<usize>, String) {
        let n = self.time_s.len();
        match self.windows_s.first() {
            None => (0..n, "whole record".to_string()),
            Some(&(a, b)) => {
                let start = self.time_s.partition_point(|t| *t < a);
                let end = self.time_s.partition_point(|t| *t <= b);
                let more = match self.windows_s.len() {
                    1 => String::new(),
                    k => format!(", first of {k}"),
                };
                (
                    start..end,
                    format!("window {}–{} s{more}", tick(round3(a)), tick(round3(b))),
                )
            }
        }
    }
}

/// Rounds to a millisecond for labels.
fn round3(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

/// Per-side results of the signal analysis.
struct Analysis {
    spectrum: Option<AmplitudeSpectrum>,
    spectrogram: Option<Spectrogram>,
}

/// Draws `data` as a PNG at `path`, written whole or not at all.
///
/// Errors: [`ReportError::Empty`] without samples or channels, [`ReportError::NonFinite`] for a
/// NaN or infinite value (nothing is skipped), [`ReportError::LengthMismatch`] for a series not
/// as long as `time_s`, [`ReportError::Invalid`] for a parameter out of range, and
/// [`ReportError::Write`] when the folder does not exist or cannot be written.
pub fn render_record_report(path: &Path, data: &RecordReport) -> Result<(), ReportError> {
    if !font::ensure_registered() {
        return Err(ReportError::Font {
            path: path.to_path_buf(),
        });
    }
    data.check(path)?;
    let layout = data.layout();
    write_report(path, layout.width, layout.height, |root| {
        draw_record(root, data, &layout)
    })
}

fn draw_record(root: &Area, data: &RecordReport, layout: &PageLayout) -> DrawResult {
    draw_caption(
        root,
        layout.caption,
        &data.caption.title,
        &data.caption_text(),
    )?;
    let page = RecordPage::new(data);
    for panel in &layout.panels {
        if let Some(side) = panel.side {
            page.draw_panel(root, panel, side)?;
        }
    }
    Ok(())
}

/// What every panel of a record report shares: the x axis, the impact windows on it, the
/// y and colour scales common to both rails, and each rail's spectrum and spectrogram.
struct RecordPage<'a> {
    data: &'a RecordReport,
    sides: Vec<Side>,
    x: Cow<'a, [f64]>,
    x_desc: &'static str,
    x_range: (f64, f64),
    windows_x: Vec<(f64, f64)>,
    /// The ABA limit when drawn as lines, and the note naming it when it is off the scale.
    aba_limit_drawn: Option<f64>,
    aba_limit_note: Option<String>,
    aba_range: (f64, f64),
    force_range: (f64, f64),
    /// How the spectrum panels name the samples they analyse.
    segment_desc: String,
    /// One per entry of `sides`.
    analyses: Vec<Analysis>,
    amplitude_range: (f64, f64),
    db_range: (f64, f64),
}

impl<'a> RecordPage<'a> {
    fn new(data: &'a RecordReport) -> RecordPage<'a> {
        let (x, x_desc) = data.x_axis();
        let x_range = {
            let (a, b) = (x[0], x[x.len() - 1]);
            (a.min(b), a.max(b))
        };
        let windows_x = windows_on_x(data, x_range);
        let sides = data.sides();
        let (aba_limit_drawn, aba_limit_note) = aba_limit(data, &sides);
        let aba_range = aba_range(data, &sides, aba_limit_drawn);
        let force_range = force_range(data, &sides);
        let (segment, segment_desc) = data.spectrum_segment();
        let analyses = analyse(data, &sides, &segment);
        let amplitude_range = amplitude_range(&analyses, data.max_frequency_hz);
        let db_range = db_range(&analyses, data.max_frequency_hz);
        RecordPage {
            data,
            sides,
            x,
            x_desc,
            x_range,
            windows_x,
            aba_limit_drawn,
            aba_limit_note,
            aba_range,
            force_range,
            segment_desc,
            analyses,
            amplitude_range,
            db_range,
        }
    }

    /// Draws one rail's panel of `panel.kind`.
    fn draw_panel(&self, root: &Area, panel: &Panel, side: Side) -> DrawResult {
        let column = self.sides.iter().position(|s| *s == side).unwrap_or(0);
        let area = sub_area(root, panel.rect);
        match panel.kind {
            PanelKind::Aba => self.draw_aba(&area, side),
            PanelKind::Force => self.draw_force(&area, side),
            PanelKind::Spectrum => self.draw_spectrum(&area, side, &self.analyses[column]),
            PanelKind::Spectrogram => self.draw_spectrogram(root, panel.rect, &area, side, &self.analyses[column]),
            PanelKind::MasterLine | PanelKind::CriticalSpeed | PanelKind::ClassTable => Ok(()),
        }
    }

    /// The ABA trace, the impact windows shaded and the ABA limit line (or the note).
    fn draw_aba(&self, area: &Area, side: Side) -> DrawResult {
        let title = format!("{} — axle box acceleration", rail_title(side));
        let Some(aba) = self.data.aba(side) else {
            return draw_note(area, &title, "no ABA channel for this rail");
        };
        let shaded = if self.windows_x.is_empty() {
            ""
        } else {
            " (impact windows shaded)"
        };
        let panel = SeriesPanel {
            limits: self.aba_limit_drawn.map(aba_limit_lines).unwrap_or_default(),
            note: self.aba_limit_note.clone(),
            zero_line: true,
            ..self.series(side, format!("{title}{shaded}"), "ABA (m/s², upward +)", aba, self.aba_range)
        };
        draw_series(area, &panel)
    }

    /// The contact force with its limit line.
    fn draw_force(&self, area: &Area, side: Side) -> DrawResult {
        let title = format!("{} — wheel–rail contact force", rail_title(side));
        let Some(force) = self.data.force(side) else {
            return draw_note(area, &title, "no force channel for this rail");
        };
        let limit = LimitLine {
            y: self.data.force_limit_kn,
            label: format!("limit {} kN", tick(self.data.force_limit_kn)),
            label_side: VPos::Bottom,
        };
        let panel = SeriesPanel {
            limits: vec![limit],
            ..self.series(side, title, "Contact force (kN)", force, self.force_range)
        };
        draw_series(area, &panel)
    }

    /// A series panel of `side` against the page's x axis with its impact windows; no limit
    /// lines, note or zero line.
    fn series<'p>(&'p self, side: Side, title: String, y_desc: &'p str, y: &'p [f64], y_range: (f64, f64)) -> SeriesPanel<'p> {
        SeriesPanel {
            title,
            x_desc: self.x_desc,
            y_desc,
            x: &self.x,
            y,
            x_range: self.x_range,
            y_range,
            windows: &self.windows_x,
            limits: Vec::new(),
            note: None,
            zero_line: false,
            colour: side_colour(side),
        }
    }

    /// The amplitude spectrum of the first impact window (or the whole record).
    fn draw_spectrum(&self, area: &Area, side: Side, analysis: &Analysis) -> DrawResult {
        let title = format!(
            "{} — amplitude spectrum, {} (Hann)",
            rail_title(side),
            self.segment_desc
        );
        match &analysis.spectrum {
            Some(spectrum) => draw_spectrum(
                area,
                &SpectrumPanel {
                    title,
                    y_desc: "Amplitude (m/s²)",
                    spectrum,
                    max_frequency_hz: self.data.max_frequency_hz,
                    amplitude_range: self.amplitude_range,
                    colour: side_colour(side),
                },
            ),
            None if self.data.aba(side).is_none() => {
                draw_note(area, &title, "no ABA channel for this rail")
            }
            None => draw_note(area, &title, "the window holds fewer than 2 samples"),
        }
    }

    /// The spectrogram of the whole record, its frame length and resolution in the title.
    fn draw_spectrogram(&self, root: &Area, rect: Rect, area: &Area, side: Side, analysis: &Analysis) -> DrawResult {
        let title = format!("{} — ABA spectrogram", rail_title(side));
        let Some(s) = &analysis.spectrogram else {
            return match self.data.aba(side) {
                None => draw_note(area, &title, "no ABA channel for this rail"),
                Some(_) => draw_note(
                    area,
                    &title,
                    "the record is too short for a spectrogram (16 samples)",
                ),
            };
        };
        let data = self.data;
        let (f_max, nyquist) = (data.max_frequency_hz, data.sample_rate_hz / 2.0);
        let p = s.params;
        let to_nyquist = if nyquist < f_max {
            format!(", Nyquist {} Hz", tick(nyquist.round()))
        } else {
            String::new()
        };
        let title = format!(
            "{title}: {} ms frames ({} Hz resolution){to_nyquist}",
            tick(round_sig(p.window_s(data.sample_rate_hz) * 1000.0)),
            tick(p.resolution_hz(data.sample_rate_hz).round()),
        );
        let t0 = data.time_s[0];
        let x_of_frame = |t: f64| data.x_of_time(t0 + t);
        draw_spectrogram(
            root,
            rect,
            &SpectrogramPanel {
                title,
                x_desc: self.x_desc,
                spectrogram: s,
                x_of_time: &x_of_frame,
                x_range: self.x_range,
                duration_s: data.time_s[data.time_s.len() - 1] - t0,
                max_frequency_hz: f_max.min(nyquist),
                db_range: self.db_range,
                colour_bar_desc: "Amplitude (dB re 1 m/s²)",
            },
        )
    }
}

/// The impact windows on the x axis (time or position), clipped to it.
fn windows_on_x(data: &RecordReport, x_range: (f64, f64)) -> Vec<(f64, f64)> {
    data.windows_s
        .iter()
        .map(|&(a, b)| {
            let (xa, xb) = (data.x_of_time(a), data.x_of_time(b));
            (xa.min(xb).max(x_range.0), xa.max(xb).min(x_range.1))
        })
        .collect()
}

/// The ABA limit to draw as lines, or the note that names it instead. It is drawn only if it is
/// near the data: a limit many times the record's peak would squash the trace flat.
fn aba_limit(data: &RecordReport, sides: &[Side]) -> (Option<f64>, Option<String>) {
    let aba_peak = sides
        .iter()
        .filter_map(|s| data.aba(*s))
        .map(|a| {
            let (l, h) = min_max(a);
            l.abs().max(h.abs())
        })
        .fold(0.0f64, f64::max);
    let drawn = data
        .aba_limit_ms2
        .filter(|l| *l <= ABA_LIMIT_OFF_SCALE * aba_peak);
    let note = match (data.aba_limit_ms2, drawn) {
        (Some(l), None) => Some(format!(
            "ABA limit +{} m/s² is off this scale ({}× the record's peak {} m/s²)",
            tick(round_sig(l)),
            tick(round_sig(l / aba_peak.max(f64::MIN_POSITIVE)).min(1e5).round()),
            tick(round_sig(aba_peak))
        )),
        _ => None,
    };
    (drawn, note)
}

/// The line of an ABA limit `l`, m/s²: upward only, as the master line reads the upward peak.
fn aba_limit_lines(l: f64) -> Vec<LimitLine> {
    vec![LimitLine {
        y: l,
        label: format!("ABA limit +{} m/s² (upward peak)", tick(round_sig(l))),
        label_side: VPos::Bottom,
    }]
}

/// The ABA scale both rails share: the data, and the limit line if drawn, with a margin.
fn aba_range(data: &RecordReport, sides: &[Side], limit_drawn: Option<f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for side in sides {
        if let Some(a) = data.aba(*side) {
            let (l, h) = min_max(a);
            lo = lo.min(l);
            hi = hi.max(h);
        }
    }
    if let Some(limit) = limit_drawn {
        hi = hi.max(limit);
    }
    padded(lo, hi, 0.08)
}

/// The force scale both rails share: from zero (or below, if the data is) to above the data
/// and the limit.
fn force_range(data: &RecordReport, sides: &[Side]) -> (f64, f64) {
    let (mut lo, mut hi) = (0.0f64, data.force_limit_kn);
    for side in sides {
        if let Some(f) = data.force(*side) {
            let (l, h) = min_max(f);
            lo = lo.min(l);
            hi = hi.max(h);
        }
    }
    (lo, hi * 1.12)
}

/// Each rail's spectrum of `segment` and spectrogram of the whole record.
fn analyse(data: &RecordReport, sides: &[Side], segment: &std::ops::Range<usize>) -> Vec<Analysis> {
    sides
        .iter()
        .map(|side| match data.aba(*side) {
            None => Analysis {
                spectrum: None,
                spectrogram: None,
            },
            Some(a) => Analysis {
                spectrum: (segment.len() >= 2)
                    .then(|| amplitude_spectrum(&a[segment.clone()], data.sample_rate_hz)),
                spectrogram: StftParams::for_signal(a.len(), data.sample_rate_hz)
                    .map(|p| spectrogram(a, data.sample_rate_hz, p)),
            },
        })
        .collect()
}

/// The amplitude axis both spectra share: [`SPECTRUM_RANGE`] down from twice the highest
/// amplitude up to `f_max`.
fn amplitude_range(analyses: &[Analysis], f_max: f64) -> (f64, f64) {
    let top = analyses
        .iter()
        .filter_map(|a| a.spectrum.as_ref())
        .flat_map(|s| {
            s.frequency_hz
                .iter()
                .zip(&s.amplitude)
                .filter(|(f, _)| **f <= f_max && **f > 0.0)
        })
        .map(|(_, a)| *a)
        .fold(0.0f64, f64::max);
    if top > 0.0 {
        (top * 2.0 / SPECTRUM_RANGE, top * 2.0)
    } else {
        (1e-4, 1.0)
    }
}

/// The colour scale both spectrograms share: [`SPECTROGRAM_RANGE_DB`] down from their highest
/// cell up to `f_max`, rounded up to 10 dB.
fn db_range(analyses: &[Analysis], f_max: f64) -> (f64, f64) {
    let top = analyses
        .iter()
        .filter_map(|a| a.spectrogram.as_ref())
        .flat_map(|s| {
            let bins = s.frequency_hz.iter().take_while(|f| **f <= f_max).count();
            (0..s.time_s.len()).flat_map(move |i| s.frame(i)[..bins].iter().copied())
        })
        .fold(f64::NEG_INFINITY, f64::max);
    let hi = if top.is_finite() {
        (top / 10.0).ceil() * 10.0
    } else {
        0.0
    };
    (hi - SPECTROGRAM_RANGE_DB, hi)
}
