//! The calibration report: the two relations the assessment stands on, as the solver sweeps
//! give them.
//!
//! Left: the **master line**, max contact force (kN) against max upward ABA (m/s²), one point per
//! solver run coloured by speed, the fitted line and its prediction band, the force limit
//! (horizontal) and the ABA limit (vertical), optionally the same forces against max *downward*
//! ABA with that fit for comparison, and optionally where the record being judged lies.
//! Right: the **critical-speed curve**, critical speed (km/h) against weld height δ (mm) on
//! log–log axes, where the law `v = v0·A·(δ/δ0)^−B` is a straight line: the solver's points, the
//! fitted law, the reference study's law
//! ([`REFERENCE_LAW`](weldcheck_assess::study::REFERENCE_LAW)) and optionally this record.
//!
//! The fits and laws are assess's own types ([`MasterLine`], [`Law`]), drawn as they are.

use std::iter::once;
use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};
use weldcheck_assess::calibration::MasterLine;
use weldcheck_assess::powerlaw::Law;
use weldcheck_assess::relation::ClassMasterLine;
use weldcheck_assess::spread::SpreadBand;

use crate::style::HouseMesh;
use crate::canvas::write_report;
use crate::caption::{caption_lines, draw_caption};
use crate::check::{finite, finite_value, invalid, monotonic, not_empty, positive, same_len};
use crate::class_table::{self, class_colour, draw_class_table};
use crate::colormap::{category, viridis};
use crate::layout::{PageLayout, PanelKind, calibration_layout};
use crate::style::{
    Area, CHART_MARGIN, DrawResult, GRID_BOLD, INK, LIMIT, MUTED,
    PANEL_TITLE_PX, TICK_PX, X_LABEL_AREA, Y_LABEL_AREA, anchored, fit, log_ticks, round_sig,
    sub_area, text, text_width, tick,
};
use crate::{ReportError, font};

/// Colour of the fitted lines and the band.
const FIT: RGBColor = RGBColor(0, 90, 181);
/// Colour of "this record".
const HIGHLIGHT: RGBColor = RGBColor(170, 0, 120);
/// Distinct speeds listed in the legend; beyond this, speeds are coloured on a continuous
/// scale and the legend shows five of them.
const MAX_SPEED_ENTRIES: usize = 10;
/// Height of the strip above each calibration plot that holds the speed key, in pixels.
const KEY_STRIP: u32 = 30;
/// Height of a calibration panel's title line, in pixels.
const TITLE_STRIP: u32 = 30;

/// Calibration points, one per solver run: max ABA, max contact force and the run's speed.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointSet {
    /// Max ABA of each run, m/s² (upward or downward magnitude, as the set says).
    pub aba_ms2: Vec<f64>,
    /// Max contact force of each run, kN.
    pub force_kn: Vec<f64>,
    /// Speed of each run, km/h (sets the point's colour).
    pub speed_kmh: Vec<f64>,
}

/// The master line's prediction band, sampled: at each `aba_ms2` (increasing) the band runs from
/// `lower_kn` to `upper_kn`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PredictionBand {
    /// ABA samples, m/s², strictly increasing, at least two.
    pub aba_ms2: Vec<f64>,
    /// Lower edge, kN.
    pub lower_kn: Vec<f64>,
    /// Upper edge, kN.
    pub upper_kn: Vec<f64>,
}

/// The comparison set: the same runs' forces against max downward ABA, with its own fit.
#[derive(Debug, Clone, PartialEq)]
pub struct ComparisonFit {
    /// Points (ABA is the magnitude of the max downward ABA, m/s²).
    pub points: PointSet,
    /// The line fitted to them (its ABA limit is not drawn).
    pub fit: MasterLine,
}

/// The master-line panel.
#[derive(Debug, Clone, PartialEq)]
pub struct MasterLinePanel {
    /// Max contact force against max upward ABA, one point per solver run. At least one.
    pub upward: PointSet,
    /// The master line fitted to them. Its ABA limit, where it reaches `force_limit_kn`, is drawn
    /// vertically when it lies above zero ABA (a line that never reaches the limit has none).
    pub fit: MasterLine,
    /// Its prediction band, if computed.
    pub band: Option<PredictionBand>,
    /// Contact force limit, kN, the one the fit's ABA limit was found at (usually the study's
    /// [`FORCE_LIMIT_KN`](weldcheck_assess::study::FORCE_LIMIT_KN)).
    pub force_limit_kn: f64,
    /// Optional comparison against max downward ABA, drawn with hollow markers and a dashed fit.
    pub downward: Option<ComparisonFit>,
    /// The record being judged: (max upward ABA m/s², estimated force kN).
    pub this_record: Option<(f64, f64)>,
    /// Master lines per class and speed band (the class sweep's), each drawn over the ABA its
    /// runs reach and ended with a cross where the data run out; colour per class, stroke
    /// width rising with the band's speed.
    pub class_lines: Vec<ClassMasterLine>,
    /// The force's spread per speed band (the calibration's spread sweep), a row under the
    /// classes; empty: none.
    pub spread: Vec<SpreadBand>,
}

impl MasterLinePanel {
    /// The ABA limit to draw, m/s²: the fit's, when it is above zero.
    fn aba_limit_ms2(&self) -> Option<f64> {
        let l = self.fit.aba_limit_ms2;
        (l.is_finite() && l > 0.0).then_some(l)
    }
}

/// "v = 200·2.06·(δ/0.2 mm)^−2.07"
fn formula(law: &Law) -> String {
    format!(
        "v = {}·{}·(δ/{} mm)^−{}",
        tick(law.v0_kmh),
        tick(round_sig(law.a)),
        tick(law.delta0_mm),
        tick(round_sig(law.b))
    )
}

/// The critical-speed panel.
#[derive(Debug, Clone, PartialEq)]
pub struct CriticalSpeedCurve {
    /// Solver results: (weld height δ mm, critical speed km/h), both above zero. May be empty.
    pub points_mm_kmh: Vec<(f64, f64)>,
    /// The law fitted to the points.
    pub fit: Law,
    /// The reference study's law, drawn dashed for comparison (usually
    /// [`REFERENCE_LAW`](weldcheck_assess::study::REFERENCE_LAW)).
    pub reference: Law,
    /// The record being judged: (estimated δ mm, allowable speed km/h).
    pub this_record: Option<(f64, f64)>,
}

/// Everything the calibration report draws.
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationReport {
    /// Caption title.
    pub title: String,
    /// Free caption lines (fit quality, sweep description), word-wrapped.
    pub lines: Vec<String>,
    /// Left panel.
    pub master_line: MasterLinePanel,
    /// Right panel.
    pub critical_speed: CriticalSpeedCurve,
}

impl CalibrationReport {
    /// The page layout: caption, then the two panels side by side.
    pub fn layout(&self) -> PageLayout {
        font::ensure_registered();
        let classes = class_table::classes(&self.master_line.class_lines).len();
        calibration_layout(caption_lines(&[], &self.lines).len(), class_table::table_height(classes, !self.master_line.spread.is_empty()))
    }

    fn check(&self, path: &Path) -> Result<(), ReportError> {
        let m = &self.master_line;
        check_points(path, "master_line.upward", &m.upward)?;
        check_fit(path, "master_line.fit", &m.fit)?;
        if let Some(band) = &m.band {
            let n = band.aba_ms2.len();
            if n < 2 {
                return Err(invalid(
                    path,
                    format!("master_line.band has {n} samples, expected at least 2"),
                ));
            }
            same_len(
                path,
                "master_line.band.lower_kn",
                &band.lower_kn,
                n,
                "master_line.band.aba_ms2",
            )?;
            same_len(
                path,
                "master_line.band.upper_kn",
                &band.upper_kn,
                n,
                "master_line.band.aba_ms2",
            )?;
            finite(path, "master_line.band.aba_ms2", &band.aba_ms2)?;
            finite(path, "master_line.band.lower_kn", &band.lower_kn)?;
            finite(path, "master_line.band.upper_kn", &band.upper_kn)?;
            monotonic(path, "master_line.band.aba_ms2", &band.aba_ms2, true)?;
            if let Some(i) = (0..n).find(|&i| band.lower_kn[i] > band.upper_kn[i]) {
                return Err(invalid(
                    path,
                    format!(
                        "master_line.band at {} m/s² runs from {} kN down to {} kN, expected lower ≤ upper",
                        band.aba_ms2[i], band.lower_kn[i], band.upper_kn[i]
                    ),
                ));
            }
        }
        positive(path, "master_line.force_limit_kn", m.force_limit_kn, "kN")?;
        check_limit(path, m)?;
        if let Some(d) = &m.downward {
            check_points(path, "master_line.downward.points", &d.points)?;
            check_fit(path, "master_line.downward.fit", &d.fit)?;
        }
        for (i, l) in m.class_lines.iter().enumerate() {
            for (what, v) in [("intercept_kn", l.intercept_kn), ("slope_kn_per_ms2", l.slope_kn_per_ms2), ("r2", l.r2), ("aba_range_ms2[0]", l.aba_range_ms2.0), ("aba_range_ms2[1]", l.aba_range_ms2.1)] {
                finite_value(path, &format!("master_line.class_lines[{i}].{what}"), v)?;
            }
            if l.aba_range_ms2.0 > l.aba_range_ms2.1 {
                return Err(invalid(
                    path,
                    format!("master_line.class_lines[{i}].aba_range_ms2 runs from {} down to {} m/s², expected lowest ≤ highest", l.aba_range_ms2.0, l.aba_range_ms2.1),
                ));
            }
        }
        if let Some((a, f)) = m.this_record {
            finite_value(path, "master_line.this_record.aba_ms2", a)?;
            finite_value(path, "master_line.this_record.force_kn", f)?;
        }
        let c = &self.critical_speed;
        for (i, (d, v)) in c.points_mm_kmh.iter().enumerate() {
            positive(
                path,
                &format!("critical_speed.points_mm_kmh[{i}].delta_mm"),
                *d,
                "mm",
            )?;
            positive(
                path,
                &format!("critical_speed.points_mm_kmh[{i}].speed_kmh"),
                *v,
                "km/h",
            )?;
        }
        for (name, law) in [
            ("critical_speed.fit", &c.fit),
            ("critical_speed.reference", &c.reference),
        ] {
            positive(path, &format!("{name}.a"), law.a, "")?;
            positive(path, &format!("{name}.b"), law.b, "")?;
            positive(path, &format!("{name}.delta0_mm"), law.delta0_mm, "mm")?;
            positive(path, &format!("{name}.v0_kmh"), law.v0_kmh, "km/h")?;
        }
        if let Some((d, v)) = c.this_record {
            positive(path, "critical_speed.this_record.delta_mm", d, "mm")?;
            positive(path, "critical_speed.this_record.speed_kmh", v, "km/h")?;
        }
        Ok(())
    }
}

fn check_points(path: &Path, name: &str, p: &PointSet) -> Result<(), ReportError> {
    not_empty(path, &format!("{name}.aba_ms2"), &p.aba_ms2)?;
    let n = p.aba_ms2.len();
    let against = format!("{name}.aba_ms2");
    same_len(path, &format!("{name}.force_kn"), &p.force_kn, n, &against)?;
    same_len(
        path,
        &format!("{name}.speed_kmh"),
        &p.speed_kmh,
        n,
        &against,
    )?;
    finite(path, &format!("{name}.aba_ms2"), &p.aba_ms2)?;
    finite(path, &format!("{name}.force_kn"), &p.force_kn)?;
    finite(path, &format!("{name}.speed_kmh"), &p.speed_kmh)
}

fn check_fit(path: &Path, name: &str, f: &MasterLine) -> Result<(), ReportError> {
    finite_value(path, &format!("{name}.intercept_kn"), f.intercept_kn)?;
    finite_value(
        path,
        &format!("{name}.slope_kn_per_ms2"),
        f.slope_kn_per_ms2,
    )
}

/// Relative mismatch allowed between the force limit and the fit's force at its own ABA limit:
/// both come from one fit, so they differ by rounding only.
const LIMIT_ROUNDING: f64 = 1e-9;

/// The drawn ABA limit must be where the drawn line meets the drawn force limit.
fn check_limit(path: &Path, m: &MasterLinePanel) -> Result<(), ReportError> {
    let Some(l) = m.aba_limit_ms2() else { return Ok(()) };
    let at_limit = m.fit.line().predict(l);
    if (at_limit - m.force_limit_kn).abs() > LIMIT_ROUNDING * m.force_limit_kn {
        return Err(invalid(
            path,
            format!(
                "master_line.fit.aba_limit_ms2 {l} m/s² is where the line reaches {at_limit} kN, expected the force limit {} kN",
                m.force_limit_kn
            ),
        ));
    }
    Ok(())
}

/// Draws `data` as a PNG at `path`, written whole or not at all. NaN or infinite inputs are
/// rejected ([`ReportError::NonFinite`]), an empty master-line point set is
/// [`ReportError::Empty`]; see [`render_record_report`](crate::render_record_report) for the rest.
pub fn render_calibration_report(path: &Path, data: &CalibrationReport) -> Result<(), ReportError> {
    if !font::ensure_registered() {
        return Err(ReportError::Font {
            path: path.to_path_buf(),
        });
    }
    data.check(path)?;
    let layout = data.layout();
    write_report(path, layout.width, layout.height, |root| {
        draw_caption(
            root,
            layout.caption,
            &data.title,
            &caption_lines(&[], &data.lines),
        )?;
        for panel in &layout.panels {
            let area = sub_area(root, panel.rect);
            match panel.kind {
                PanelKind::MasterLine => draw_master_line(&area, &data.master_line)?,
                PanelKind::CriticalSpeed => draw_critical_speed(&area, &data.critical_speed)?,
                PanelKind::ClassTable => draw_class_table(&area, &data.master_line.class_lines, &data.master_line.spread, data.master_line.force_limit_kn)?,
                _ => {}
            }
        }
        Ok(())
    })
}

/// Speed groups: each distinct speed (to 0.1 km/h), its colour and whether it gets a legend entry.
struct SpeedColours {
    speeds: Vec<f64>,
    colours: Vec<RGBColor>,
    in_legend: Vec<bool>,
}

impl SpeedColours {
    fn new(sets: &[&PointSet]) -> SpeedColours {
        let mut speeds: Vec<f64> = sets
            .iter()
            .flat_map(|s| s.speed_kmh.iter().map(|v| (v * 10.0).round() / 10.0))
            .collect();
        speeds.sort_by(f64::total_cmp);
        speeds.dedup();
        let n = speeds.len();
        let (colours, in_legend) = if n <= MAX_SPEED_ENTRIES {
            ((0..n).map(category).collect(), vec![true; n])
        } else {
            let colours = (0..n)
                .map(|i| viridis(0.9 * i as f64 / (n - 1) as f64))
                .collect();
            let picks: Vec<usize> = (0..5).map(|k| k * (n - 1) / 4).collect();
            (colours, (0..n).map(|i| picks.contains(&i)).collect())
        };
        SpeedColours {
            speeds,
            colours,
            in_legend,
        }
    }

    fn index(&self, speed: f64) -> usize {
        let key = (speed * 10.0).round() / 10.0;
        self.speeds.iter().position(|s| *s == key).unwrap_or(0)
    }
}

/// A panel title, centred at the top of `area`. (The plots leave room under it for the speed
/// key; both calibration panels keep the same room so that their plots line up.)
fn draw_title(area: &Area, title: &str) -> DrawResult {
    let (w, _) = area.dim_in_pixel();
    area.draw(&Text::new(
        title.to_string(),
        (w as i32 / 2, CHART_MARGIN as i32),
        anchored(text(PANEL_TITLE_PX), HPos::Center, VPos::Top),
    ))?;
    Ok(())
}

/// Draws the speed colours as one line of dots and numbers in the strip above the plot whose
/// pixel ranges (absolute, as plotters gives them) are `plot`.
fn draw_speed_key(
    area: &Area,
    plot: &(std::ops::Range<i32>, std::ops::Range<i32>),
    colours: &SpeedColours,
) -> DrawResult {
    let (base_x, base_y) = area.get_base_pixel();
    let (px, py) = plot;
    let y = py.start - base_y - KEY_STRIP as i32 / 2;
    let mut x = px.start - base_x;
    let name = if colours.in_legend.iter().all(|b| *b) {
        "Run speed (km/h):"
    } else {
        "Run speed (km/h, continuous scale):"
    };
    area.draw(&Text::new(
        name,
        (x, y),
        anchored(text(TICK_PX), HPos::Left, VPos::Center),
    ))?;
    x += text_width(name, TICK_PX) as i32 + 14;
    for (i, speed) in colours.speeds.iter().enumerate() {
        if !colours.in_legend[i] {
            continue;
        }
        let label = tick(speed.round());
        area.draw(&Circle::new((x + 5, y), 5, colours.colours[i].filled()))?;
        area.draw(&Text::new(
            label.clone(),
            (x + 14, y),
            anchored(text(TICK_PX), HPos::Left, VPos::Center),
        ))?;
        x += 14 + text_width(&label, TICK_PX) as i32 + 16;
    }
    Ok(())
}

/// Range of the given values with `frac` padding, or `fallback` if there are none.
fn span(values: impl Iterator<Item = f64>, frac: f64, fallback: (f64, f64)) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
        (l.min(v), h.max(v))
    });
    if lo > hi {
        return fallback;
    }
    crate::style::padded(lo, hi, frac)
}

/// A chart of a calibration panel, on linear or log axes of f64.
type Chart<'a, 'b, X, Y> = ChartContext<'a, BitMapBackend<'b>, Cartesian2d<X, Y>>;

fn draw_master_line(area: &Area, m: &MasterLinePanel) -> DrawResult {
    let aba_limit_ms2 = m.aba_limit_ms2();
    let all_sets: Vec<&PointSet> = once(&m.upward).chain(m.downward.as_ref().map(|d| &d.points)).collect();
    let colours = SpeedColours::new(&all_sets);
    let (x_range, y_range) = master_line_axes(m, &all_sets, aba_limit_ms2);
    let title_width = area.dim_in_pixel().0.saturating_sub(2 * CHART_MARGIN);
    draw_title(area, &fit("Master line: max contact force against max ABA", PANEL_TITLE_PX, title_width))?;
    let mut chart = ChartBuilder::on(area)
        .margin(CHART_MARGIN)
        .margin_top(CHART_MARGIN + TITLE_STRIP + KEY_STRIP)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(x_range.0..x_range.1, y_range.0..y_range.1)?;
    chart
        .configure_mesh()
        .x_desc(if m.downward.is_some() {
            "Max ABA (m/s²): upward (filled), downward magnitude (hollow)"
        } else {
            "Max upward ABA (m/s²)"
        })
        .y_desc("Max contact force (kN)")
        .house_style()
        .x_labels(9)
        .y_labels(9)
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .draw()?;
    if let Some(band) = &m.band {
        draw_band(&mut chart, band)?;
    }
    draw_fitted_line(&mut chart, m, x_range)?;
    draw_class_lines(&mut chart, &m.class_lines, x_range)?;
    if let Some(d) = &m.downward {
        draw_downward(&mut chart, d, x_range, &colours)?;
    }
    draw_upward_points(&mut chart, &m.upward, &colours)?;
    draw_speed_key(area, &chart.plotting_area().get_pixel_range(), &colours)?;
    draw_limits(&mut chart, m.force_limit_kn, aba_limit_ms2, x_range, y_range)?;
    if let Some((a, f)) = m.this_record {
        let label = format!("this record ({} m/s², {} kN)", tick(a.round()), tick(f.round()));
        draw_this_record(&mut chart, (a, f), label)?;
    }
    draw_legend(&mut chart, SeriesLabelPosition::LowerRight)
}

/// The master line's axes: from zero ABA (the fit's intercept shows) to beyond every point,
/// limit and band; from zero force unless some force is negative.
fn master_line_axes(m: &MasterLinePanel, all_sets: &[&PointSet], aba_limit_ms2: Option<f64>) -> ((f64, f64), (f64, f64)) {
    let line = m.fit.line();
    let xs = all_sets
        .iter()
        .flat_map(|s| s.aba_ms2.iter().copied())
        .chain(aba_limit_ms2)
        .chain(m.this_record.map(|r| r.0))
        .chain(m.band.iter().flat_map(|b| b.aba_ms2.iter().copied()))
        .chain(once(0.0));
    let (_, x_hi) = span(xs, 0.05, (0.0, 1.0));
    let ys = all_sets
        .iter()
        .flat_map(|s| s.force_kn.iter().copied())
        .chain(once(m.force_limit_kn))
        .chain(m.this_record.map(|r| r.1))
        .chain(
            m.band
                .iter()
                .flat_map(|b| b.lower_kn.iter().chain(&b.upper_kn).copied()),
        )
        .chain([line.predict(0.0), line.predict(x_hi)])
        .chain(once(0.0));
    let ys: Vec<f64> = ys.collect();
    let (y_lo, y_hi) = span(ys.iter().copied(), 0.06, (0.0, 1.0));
    let y_lo = if ys.iter().any(|y| *y < 0.0) { y_lo } else { 0.0 };
    ((0.0, x_hi), (y_lo, y_hi))
}

/// The prediction band as a shaded polygon.
fn draw_band<'a, 'b: 'a, X, Y>(chart: &mut Chart<'a, 'b, X, Y>, band: &PredictionBand) -> DrawResult
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let outline: Vec<(f64, f64)> = band
        .aba_ms2
        .iter()
        .zip(&band.lower_kn)
        .map(|(x, y)| (*x, *y))
        .chain(
            band.aba_ms2
                .iter()
                .zip(&band.upper_kn)
                .rev()
                .map(|(x, y)| (*x, *y)),
        )
        .collect();
    chart
        .draw_series(once(Polygon::new(outline, FIT.mix(0.15).filled())))?
        .label("prediction band")
        .legend(|(x, y)| {
            Rectangle::new([(x - 8, y - 6), (x + 8, y + 6)], FIT.mix(0.15).filled())
        });
    Ok(())
}

/// The master line across the x axis, its formula in the legend.
fn draw_fitted_line<'a, 'b: 'a, X, Y>(chart: &mut Chart<'a, 'b, X, Y>, m: &MasterLinePanel, x_range: (f64, f64)) -> DrawResult
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let line = m.fit.line();
    chart
        .draw_series(LineSeries::new(
            [
                (x_range.0, line.predict(x_range.0)),
                (x_range.1, line.predict(x_range.1)),
            ],
            FIT.stroke_width(2),
        ))?
        .label(format!(
            "master line: F = {} kN + {} kN/(m/s²) · ABA",
            tick(round_sig(m.fit.intercept_kn)),
            tick(round_sig(m.fit.slope_kn_per_ms2))
        ))
        .legend(|(x, y)| PathElement::new([(x - 10, y), (x + 10, y)], FIT.stroke_width(2)));
    Ok(())
}

/// The per-class, per-band master lines over their runs' ABA (clipped to the axes), each
/// ended with a cross where its data run out; one legend entry per class.
fn draw_class_lines<'a, 'b: 'a, X, Y>(chart: &mut Chart<'a, 'b, X, Y>, lines: &[ClassMasterLine], x_range: (f64, f64)) -> DrawResult
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    for (c, class) in class_table::classes(lines).iter().enumerate() {
        let colour = class_colour(c);
        let mine: Vec<&ClassMasterLine> = lines.iter().filter(|l| l.class == *class).collect();
        for (b, l) in mine.iter().enumerate() {
            let (x0, x1) = (l.aba_range_ms2.0.max(x_range.0), l.aba_range_ms2.1.min(x_range.1));
            let f = |x: f64| l.intercept_kn + l.slope_kn_per_ms2 * x;
            let series = chart.draw_series(LineSeries::new([(x0, f(x0)), (x1, f(x1))], colour.stroke_width(1 + b as u32)))?;
            if b == 0 {
                series
                    .label(format!("{class} (per speed band, thicker = faster)"))
                    .legend(move |(x, y)| PathElement::new([(x - 10, y), (x + 10, y)], colour.stroke_width(2)));
            }
            if l.aba_range_ms2.1 <= x_range.1 {
                chart.draw_series(once(Cross::new((x1, f(x1)), 5, colour.stroke_width(2))))?;
            }
        }
    }
    Ok(())
}

/// The comparison against max downward ABA: its fit dashed, its points hollow.
fn draw_downward<'a, 'b: 'a, X, Y>(chart: &mut Chart<'a, 'b, X, Y>, d: &ComparisonFit, x_range: (f64, f64), colours: &SpeedColours) -> DrawResult
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    chart
        .draw_series(DashedLineSeries::new(
            [
                (x_range.0, d.fit.line().predict(x_range.0)),
                (x_range.1, d.fit.line().predict(x_range.1)),
            ],
            10,
            6,
            MUTED.stroke_width(2),
        ))?
        .label("fit against max downward ABA")
        .legend(|(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new([(-11, 0), (-3, 0)], MUTED.stroke_width(2))
                + PathElement::new([(3, 0), (11, 0)], MUTED.stroke_width(2))
        });
    chart
        .draw_series(
            d.points
                .aba_ms2
                .iter()
                .zip(&d.points.force_kn)
                .zip(&d.points.speed_kmh)
                .map(|((a, f), v)| {
                    Circle::new(
                        (*a, *f),
                        5,
                        colours.colours[colours.index(*v)].stroke_width(2),
                    )
                }),
        )?
        .label("against max downward ABA (hollow)")
        .legend(|(x, y)| Circle::new((x, y), 5, INK.stroke_width(2)));
    Ok(())
}

/// The upward points, filled, one series per speed colour.
fn draw_upward_points<'a, 'b: 'a, X, Y>(chart: &mut Chart<'a, 'b, X, Y>, up: &PointSet, colours: &SpeedColours) -> DrawResult
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    for i in 0..colours.speeds.len() {
        let colour = colours.colours[i];
        let points: Vec<(f64, f64)> = (0..up.aba_ms2.len())
            .filter(|&k| colours.index(up.speed_kmh[k]) == i)
            .map(|k| (up.aba_ms2[k], up.force_kn[k]))
            .collect();
        chart.draw_series(
            points
                .into_iter()
                .map(|p| Circle::new(p, 5, colour.filled())),
        )?;
    }
    Ok(())
}

/// The force limit (horizontal, labelled at the right) and the ABA limit (vertical, labelled
/// at its top, where the force is above every run's and the legend is not).
fn draw_limits<'a, 'b: 'a, X, Y>(
    chart: &mut Chart<'a, 'b, X, Y>,
    force_limit_kn: f64,
    aba_limit_ms2: Option<f64>,
    x_range: (f64, f64),
    y_range: (f64, f64),
) -> DrawResult
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    let dash =
        |a: (f64, f64), b: (f64, f64)| DashedLineSeries::new([a, b], 12, 6, LIMIT.stroke_width(2));
    chart.draw_series(dash((x_range.0, force_limit_kn), (x_range.1, force_limit_kn)))?;
    chart.draw_series(once(Text::new(
        format!("force limit {} kN", tick(force_limit_kn)),
        (x_range.1 - 0.01 * (x_range.1 - x_range.0), force_limit_kn),
        anchored(text(TICK_PX).color(&LIMIT), HPos::Right, VPos::Bottom),
    )))?;
    if let Some(l) = aba_limit_ms2 {
        chart.draw_series(dash((l, y_range.0), (l, y_range.1)))?;
        let label = format!("ABA limit {} m/s²", tick(round_sig(l)));
        let w = text_width(&label, TICK_PX) as i32;
        chart.draw_series(once(
            EmptyElement::at((l, y_range.1 - 0.01 * (y_range.1 - y_range.0)))
                + Rectangle::new([(2, 0), (w + 10, TICK_PX as i32 + 6)], WHITE.mix(0.85).filled())
                + Text::new(
                    label,
                    (6, 3),
                    anchored(text(TICK_PX).color(&LIMIT), HPos::Left, VPos::Top),
                ),
        ))?;
    }
    Ok(())
}

/// The record being judged: a ring around a dot, `label` in the legend.
fn draw_this_record<'a, 'b: 'a, X, Y>(chart: &mut Chart<'a, 'b, X, Y>, at: (f64, f64), label: String) -> DrawResult
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    chart
        .draw_series([
            Circle::new(at, 11, HIGHLIGHT.stroke_width(3)),
            Circle::new(at, 4, HIGHLIGHT.filled()),
        ])?
        .label(label)
        .legend(|(x, y)| Circle::new((x, y), 7, HIGHLIGHT.stroke_width(3)));
    Ok(())
}

/// The legend box at `position`.
fn draw_legend<'a, 'b: 'a, X, Y>(chart: &mut Chart<'a, 'b, X, Y>, position: SeriesLabelPosition) -> DrawResult
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    chart
        .configure_series_labels()
        .position(position)
        .label_font(text(TICK_PX))
        .background_style(WHITE.mix(0.9))
        .border_style(GRID_BOLD)
        .margin(12)
        .draw()?;
    Ok(())
}

/// Points of `law` on log-spaced δ between `d0` and `d1`, kept inside `[v_lo, v_hi]` exactly
/// (the curve is cut where it leaves the axes, analytically, since it falls monotonically).
fn law_curve(law: &Law, (d0, d1): (f64, f64), (v_lo, v_hi): (f64, f64)) -> Vec<(f64, f64)> {
    let start = d0.max(law.delta_mm(v_hi));
    let end = d1.min(law.delta_mm(v_lo));
    if start.is_nan() || end.is_nan() || start >= end {
        return Vec::new();
    }
    let n = 200;
    (0..=n)
        .map(|i| {
            let d = start * (end / start).powf(i as f64 / n as f64);
            (d, law.speed_kmh(d).clamp(v_lo, v_hi))
        })
        .collect()
}

fn draw_critical_speed(area: &Area, c: &CriticalSpeedCurve) -> DrawResult {
    let ((d_lo, d_hi), (v_lo, v_hi)) = critical_speed_axes(c);
    let (d_major, d_minor) = log_ticks(d_lo, d_hi);
    let (v_major, v_minor) = log_ticks(v_lo, v_hi);
    let title_width = area.dim_in_pixel().0.saturating_sub(2 * CHART_MARGIN);
    draw_title(area, &fit("Critical speed against weld height (log–log)", PANEL_TITLE_PX, title_width))?;
    let mut chart = ChartBuilder::on(area)
        .margin(CHART_MARGIN)
        .margin_top(CHART_MARGIN + TITLE_STRIP + KEY_STRIP)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA)
        .build_cartesian_2d(
            (d_lo..d_hi)
                .log_scale()
                .with_key_points(d_major)
                .with_light_points(d_minor),
            (v_lo..v_hi)
                .log_scale()
                .with_key_points(v_major)
                .with_light_points(v_minor),
        )?;
    chart
        .configure_mesh()
        .x_desc("Weld height δ (mm)")
        .y_desc("Critical speed (km/h)")
        .house_style()
        .x_labels(10)
        .y_labels(10)
        .x_label_formatter(&|v| tick(round_sig(*v)))
        .y_label_formatter(&|v| tick(round_sig(*v)))
        .draw()?;
    draw_laws(&mut chart, c, (d_lo, d_hi), (v_lo, v_hi))?;
    if !c.points_mm_kmh.is_empty() {
        chart
            .draw_series(
                c.points_mm_kmh
                    .iter()
                    .map(|p| Circle::new(*p, 5, INK.filled())),
            )?
            .label("solver: critical speed of each height")
            .legend(|(x, y)| Circle::new((x, y), 5, INK.filled()));
    }
    if let Some((d, v)) = c.this_record {
        let label = format!("this record (δ ≈ {} mm, {} km/h)", tick(round_sig(d)), tick(v.round()));
        draw_this_record(&mut chart, (d, v), label)?;
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight)
}

/// The critical-speed axes (δ mm, speed km/h), a factor 1.3 beyond the points and this record.
/// Without any, δ spans the practical weld range 0.05–0.5 mm and the speed the fitted law over
/// it (the laws are cut at the axes otherwise).
fn critical_speed_axes(c: &CriticalSpeedCurve) -> ((f64, f64), (f64, f64)) {
    let ds: Vec<f64> = c
        .points_mm_kmh
        .iter()
        .map(|p| p.0)
        .chain(c.this_record.map(|r| r.0))
        .collect();
    let (d_lo, d_hi) = if ds.is_empty() {
        (0.05, 0.5)
    } else {
        let (lo, hi) = ds
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(l, h), d| (l.min(*d), h.max(*d)));
        (lo / 1.3, hi * 1.3)
    };
    let mut vs: Vec<f64> = c
        .points_mm_kmh
        .iter()
        .map(|p| p.1)
        .chain(c.this_record.map(|r| r.1))
        .collect();
    if vs.is_empty() {
        vs = vec![c.fit.speed_kmh(d_lo), c.fit.speed_kmh(d_hi)];
    }
    let (v_lo, v_hi) = vs
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), v| (l.min(*v), h.max(*v)));
    ((d_lo, d_hi), (v_lo / 1.3, v_hi * 1.3))
}

/// The reference study's law (dashed) and the fitted law, cut at the axes.
fn draw_laws<'a, 'b: 'a, X, Y>(chart: &mut Chart<'a, 'b, X, Y>, c: &CriticalSpeedCurve, d_range: (f64, f64), v_range: (f64, f64)) -> DrawResult
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    chart
        .draw_series(DashedLineSeries::new(
            law_curve(&c.reference, d_range, v_range),
            12,
            7,
            MUTED.stroke_width(2),
        ))?
        .label(format!("reference study: {}", formula(&c.reference)))
        .legend(|(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new([(-11, 0), (-3, 0)], MUTED.stroke_width(2))
                + PathElement::new([(3, 0), (11, 0)], MUTED.stroke_width(2))
        });
    chart
        .draw_series(LineSeries::new(
            law_curve(&c.fit, d_range, v_range),
            FIT.stroke_width(2),
        ))?
        .label(format!("fitted law: {}", formula(&c.fit)))
        .legend(|(x, y)| PathElement::new([(x - 10, y), (x + 10, y)], FIT.stroke_width(2)));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use weldcheck_assess::fit::LineFit;
    use weldcheck_assess::study::REFERENCE_LAW;

    #[test]
    fn reference_law_at_its_reference_height() {
        let law = REFERENCE_LAW;
        assert!((law.speed_kmh(0.2) - 412.0).abs() < 1e-9);
        // Doubling δ divides the speed by 2^2.07.
        assert!((law.speed_kmh(0.4) - 412.0 / 2f64.powf(2.07)).abs() < 1e-9);
        assert!((law.delta_mm(law.speed_kmh(0.33)) - 0.33).abs() < 1e-12);
    }

    #[test]
    fn law_curve_stays_inside_the_axes() {
        let law = REFERENCE_LAW;
        let pts = law_curve(&law, (0.05, 0.6), (100.0, 1000.0));
        assert!(!pts.is_empty());
        for (d, v) in &pts {
            assert!((0.05..=0.6).contains(d));
            assert!((100.0..=1000.0).contains(v));
        }
        // Cut where the law crosses 1000 km/h and 100 km/h.
        assert!((pts[0].0 - law.delta_mm(1000.0)).abs() < 1e-9);
        assert!((pts.last().unwrap().0 - law.delta_mm(100.0)).abs() < 1e-9);
    }

    /// A master line through (0, 60 kN) and (220 m/s², 170 kN), its limit at 170 kN.
    fn line_60_plus_half_aba() -> MasterLinePanel {
        let aba = [0.0, 100.0, 220.0, 300.0];
        let force: Vec<f64> = aba.iter().map(|a| 60.0 + 0.5 * a).collect();
        let fit = MasterLine::from_fit(&LineFit::fit(&aba, &force).unwrap(), 170.0, 0.95);
        let upward = PointSet { aba_ms2: aba.to_vec(), force_kn: force, speed_kmh: vec![300.0; 4] };
        MasterLinePanel { upward, fit, band: None, force_limit_kn: 170.0, downward: None, this_record: None, class_lines: vec![], spread: vec![] }
    }

    #[test]
    fn aba_limit_is_drawn_only_above_zero_aba() {
        let mut m = line_60_plus_half_aba();
        assert!((m.aba_limit_ms2().unwrap() - 220.0).abs() < 1e-9);
        m.fit.aba_limit_ms2 = f64::NAN;
        assert_eq!(m.aba_limit_ms2(), None);
        m.fit.aba_limit_ms2 = -10.0;
        assert_eq!(m.aba_limit_ms2(), None);
    }

    #[test]
    fn aba_limit_of_another_force_limit_is_refused() {
        let path = Path::new("cal.png");
        let mut m = line_60_plus_half_aba();
        assert!(check_limit(path, &m).is_ok());
        m.force_limit_kn = 200.0;
        let e = check_limit(path, &m).unwrap_err().to_string();
        assert!(e.contains("master_line.fit.aba_limit_ms2") && e.contains("200 kN") && !e.contains('\n'), "{e}");
    }

    #[test]
    fn many_speeds_get_a_short_legend() {
        let set = PointSet {
            aba_ms2: vec![1.0; 30],
            force_kn: vec![1.0; 30],
            speed_kmh: (0..30).map(|i| 200.0 + 10.0 * i as f64).collect(),
        };
        let c = SpeedColours::new(&[&set]);
        assert_eq!(c.speeds.len(), 30);
        assert_eq!(c.in_legend.iter().filter(|b| **b).count(), 5);
        let few = SpeedColours::new(&[&PointSet {
            speed_kmh: vec![300.0, 200.0, 300.04],
            ..set.clone()
        }]);
        assert_eq!(few.speeds, vec![200.0, 300.0]);
        assert_eq!(few.index(300.04), 1);
    }
}
